//! The avatars' material: Lambert shading under the view's key light, computed in a few lines of WGSL.
//!
//! Why not `StandardMaterial`: on a software rasteriser (lavapipe) its physically based fragment shader
//! costs microseconds per pixel — the two avatars, a few percent of the window, took two thirds of each
//! frame's CPU (measured with `lab --screenshot`: hiding them, or drawing them a few pixels tall, halved
//! the frame time; an unlit `StandardMaterial` did not). The lab's avatars need a readable shape and a
//! colour per role, which this gives on any adapter.

use bevy::asset::{load_internal_asset, uuid_handle};
use bevy::prelude::*;
use bevy::render::render_resource::AsBindGroup;
use bevy::shader::{Shader, ShaderRef};

const SHADER: Handle<Shader> = uuid_handle!("6f0c3d52-8a1e-4b7e-9a55-2f6b1c9d4e31");

/// One colour, lit by a fixed key and fill light.
#[derive(Asset, TypePath, AsBindGroup, Debug, Clone)]
pub struct FlatMaterial {
    /// Linear RGBA.
    #[uniform(0)]
    pub base_color: LinearRgba,
}

impl Material for FlatMaterial {
    fn fragment_shader() -> ShaderRef {
        ShaderRef::Handle(SHADER)
    }
}

pub fn plugin(app: &mut App) {
    load_internal_asset!(app, SHADER, "flat.wgsl", Shader::from_wgsl);
    app.add_plugins(MaterialPlugin::<FlatMaterial>::default());
}
