//! The 3D view: the avatars ([`avatars`]), the orbiting camera ([`camera`]) and the name labels
//! ([`labels`]); a second camera draws the panels over the whole window.

pub mod avatars;
pub mod camera;
pub mod labels;

use bevy::prelude::*;
use bevy_egui::EguiPrimaryContextPass;

use camera::{OrbitCamera, ViewportArea};

/// Meshes, cameras and lights of the view.
pub struct ViewPlugin;

impl Plugin for ViewPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<ViewportArea>()
            .insert_resource(ClearColor(Color::srgb(0.12, 0.13, 0.16)))
            .insert_resource(GlobalAmbientLight {
                color: Color::WHITE,
                brightness: 400.0,
                ..default()
            })
            .add_systems(Startup, setup)
            .add_systems(
                Update,
                (
                    avatars::dress_avatars,
                    (camera::frame_avatars, camera::orbit).chain(),
                    avatars::draw_ground,
                ),
            )
            .add_systems(EguiPrimaryContextPass, labels::overlay_labels)
            .add_systems(
                PostUpdate,
                avatars::follow_joints.before(bevy::transform::TransformSystems::Propagate),
            );
    }
}

fn setup(mut commands: Commands, mut egui_settings: ResMut<bevy_egui::EguiGlobalSettings>) {
    let orbit = OrbitCamera::default();
    commands.spawn((Camera3d::default(), Msaa::Off, orbit.transform(), orbit));
    // The panels get a camera of their own, over the whole window (the 3D camera's viewport is only what
    // the panels leave).
    egui_settings.auto_create_primary_context = false;
    commands.spawn((
        bevy_egui::PrimaryEguiContext,
        Camera2d,
        bevy::camera::visibility::RenderLayers::none(),
        Msaa::Off,
        Camera {
            order: 1,
            clear_color: ClearColorConfig::None,
            ..default()
        },
    ));
    commands.spawn((
        DirectionalLight {
            illuminance: 9000.0,
            shadow_maps_enabled: false,
            ..default()
        },
        Transform::from_xyz(2.0, 4.0, 3.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
}
