//! What the panels do differently on a software rasteriser (lavapipe, llvmpipe, SwiftShader: wgpu's
//! `DeviceType::Cpu`), where every pixel egui covers is shaded on the CPU. A GPU keeps bevy_egui's
//! exact rendering.
//!
//! - No anti-aliasing feathers: a strip of extra translucent triangles along every edge of every shape,
//!   plot line and panel cost a fifth of each frame (4.0–4.3 → 4.9–5.3 fps under Xvfb).
//! - A cheaper egui shader ([`egui_software.wgsl`](egui_software.wgsl)): the colour's sRGB decoding once
//!   per vertex instead of a gamma round trip per pixel (`lab --screenshot`: 206–236 → 166–179 ms of CPU per
//!   frame).

use bevy::prelude::*;
use bevy::shader::Shader;

pub fn plugin(app: &mut App) {
    app.add_systems(bevy_egui::EguiPrimaryContextPass, on_a_software_rasteriser);
}

fn on_a_software_rasteriser(
    adapter: Option<Res<bevy::render::renderer::RenderAdapterInfo>>,
    mut contexts: bevy_egui::EguiContexts,
    mut shaders: ResMut<Assets<Shader>>,
    mut done: Local<bool>,
) {
    let (false, Some(adapter)) = (*done, adapter) else {
        return;
    };
    let Ok(ctx) = contexts.ctx_mut() else {
        return;
    };
    // wgpu's `DeviceType` is not re-exported by Bevy; its variant's name is
    if format!("{:?}", adapter.device_type) == "Cpu" {
        ctx.tessellation_options_mut(|o| o.feathering = false);
        // replacing the asset re-specialises bevy_egui's pipeline with it
        let shader = Shader::from_wgsl(include_str!("egui_software.wgsl"), file!());
        if let Err(e) = shaders.insert(bevy_egui::render::EGUI_SHADER_HANDLE.id(), shader) {
            warn!("the software rasteriser's egui shader was not installed: {e}");
        }
    }
    *done = true;
}
