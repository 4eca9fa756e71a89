//! The 3D view: the avatars ([`avatars`]), the orbiting camera ([`camera`]), posing by dragging the
//! imitatee's limbs ([`drag`]), the ghost of the demonstration over a reproduction ([`ghost`]) and the
//! name labels ([`labels`]); the same camera draws the panels over them. The avatars are
//! lit in their material ([`flat`]): the scene has no light entities.

pub mod avatars;
pub mod camera;
pub mod drag;
pub mod flat;
pub mod ghost;
pub mod labels;
pub mod software;

use bevy::prelude::*;
use bevy_egui::EguiPrimaryContextPass;

use camera::{OrbitCamera, ViewportArea};

/// Meshes, cameras and lights of the view.
pub struct ViewPlugin;

impl Plugin for ViewPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins((flat::plugin, software::plugin))
            .init_resource::<ViewportArea>()
            .init_resource::<drag::LimbDrag>()
            .add_plugins(MeshPickingPlugin)
            // the limb drag casts its own ray (drag.rs): the picking backend need not hover-test every
            // mesh every frame
            .insert_resource(MeshPickingSettings {
                require_markers: true,
                ..default()
            })
            .insert_resource(ClearColor(Color::srgb(0.12, 0.13, 0.16)))
            .add_systems(Startup, setup)
            .add_systems(
                Update,
                (
                    avatars::dress_avatars,
                    (camera::frame_avatars, drag::drag_limbs, camera::orbit).chain(),
                    avatars::draw_ground,
                    ghost::draw_ghost,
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
    // One camera draws the view and, over it, the panels: a second camera for the panels cost a
    // full-window pass of its own (on lavapipe 20–30 ms of CPU a frame). The view still shows only
    // what the panels leave: the layout gives the camera a sub-view whose centre is that rectangle
    // (`layout::give_the_rest_to_the_view`).
    egui_settings.auto_create_primary_context = false;
    commands.spawn((
        Camera3d::default(),
        Msaa::Off,
        orbit.transform(),
        orbit,
        bevy_egui::PrimaryEguiContext,
        // egui's picking backend reports the pointer over egui, but egui counts the whole window (the
        // panels are laid out in a root `Ui` of the lab's, so egui never learns which part the panels
        // leave free): its hit must not hide the avatars. Whether a panel is under the pointer is the
        // layout's `ViewportArea::pointer_free`, which the limb drag obeys.
        Pickable {
            should_block_lower: false,
            is_hoverable: true,
        },
    ));
}
