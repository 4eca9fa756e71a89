//! The one layout system: it places the panels (the status bar along the window's foot, the plots
//! above it, the drive, parameters, network and log on the left, the connectivity on the right), the
//! help and file windows, and gives the 3D view what they leave — its camera's sub-view and the
//! rectangle in which the camera may take the pointer. What the panels produce is sent on as
//! [`SimCommand`]s and [`LabIntent`]s.

use bevy::camera::SubCameraView;
use bevy::prelude::*;
use bevy::window::PrimaryWindow;
use bevy_egui::{EguiContexts, egui};

use super::dialogs::{self, FileQuestion};
use super::panels::{connectivity, drive, help, network, parameters, plots, status, teach};
use super::state::{LabIntent, NetworkView, SimView, UiState};
use super::view::camera::{OrbitCamera, ViewportArea};
use crate::control::SimCommand;

/// Where the view's camera and pointer may go.
type ViewTarget<'w, 's> = (
    ResMut<'w, ViewportArea>,
    Query<'w, 's, &'static mut Camera, With<OrbitCamera>>,
    Query<'w, 's, &'static Window, With<PrimaryWindow>>,
);

#[allow(clippy::too_many_arguments)]
pub fn layout(
    mut contexts: EguiContexts,
    mut state: ResMut<UiState>,
    mut question: ResMut<FileQuestion>,
    mut confirm: ResMut<super::confirm::Confirm>,
    mut exit: MessageWriter<AppExit>,
    mut sim: MessageWriter<SimCommand>,
    mut lab: MessageWriter<LabIntent>,
    view: SimView,
    nets: NetworkView,
    target: ViewTarget,
) -> Result {
    let ctx = contexts.ctx_mut()?.clone();
    let dt = view.time.delta_secs_f64();
    state.pace.frame(dt, view.clock.tick, !view.control.paused);
    if dt > 0.0 {
        state.fps = if state.fps == 0.0 {
            1.0 / dt
        } else {
            0.95 * state.fps + 0.05 / dt
        };
    }
    let (mut commands, mut intents) = (Vec::new(), Vec::new());
    let mut root = egui::Ui::new(
        ctx.clone(),
        "lab".into(),
        egui::UiBuilder::new()
            .layer_id(egui::LayerId::background())
            .max_rect(ctx.viewport_rect()),
    );
    egui::Panel::bottom("status")
        .resizable(false)
        .show(&mut root, |ui| status::bar(ui, &state, &view.status));
    egui::Panel::bottom("plots")
        .resizable(true)
        .default_size(230.0)
        .min_size(170.0)
        .show(&mut root, |ui| {
            plots::show(
                ui,
                &mut state.plots,
                &view.recorder.history,
                &view.model,
                &mut intents,
            )
        });
    if view.drive.phase == crate::plan::Phase::Pose || !view.teaching.lesson.keyframes.is_empty() {
        egui::Panel::bottom("timeline")
            .resizable(false)
            .show(&mut root, |ui| {
                let playing = lesson_playing(&view, &state);
                teach::timeline(ui, &view.teaching, &view.params, playing, &mut commands)
            });
    }
    egui::Panel::left("left")
        .resizable(true)
        .default_size(330.0)
        .show(&mut root, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                left_column(ui, &mut state, &view, &nets, &mut commands, &mut intents)
            });
        });
    egui::Panel::right("right")
        .resizable(true)
        .default_size(380.0)
        .show(&mut root, |ui| connectivity::show(ui, &view.model, &nets));
    help::show(&ctx, &mut state.show_help);
    dialogs::show(&ctx, &mut question, &mut sim);
    let mut quit = false;
    super::confirm::show(&ctx, &mut confirm, &mut commands, &mut quit);
    if quit {
        exit.write(AppExit::Success);
    }
    give_the_rest_to_the_view(&ctx, root.available_rect_before_wrap(), target);
    sim.write_batch(commands);
    lab.write_batch(intents);
    Ok(())
}

fn left_column(
    ui: &mut egui::Ui,
    state: &mut UiState,
    view: &SimView,
    nets: &NetworkView,
    commands: &mut Vec<SimCommand>,
    intents: &mut Vec<LabIntent>,
) {
    egui::CollapsingHeader::new("Scene and drive")
        .default_open(true)
        .show(ui, |ui| drive::show(ui, state, view, commands, intents));
    egui::CollapsingHeader::new("Teach")
        .default_open(true)
        .show(ui, |ui| {
            let tv = teach::TeachView {
                teaching: &view.teaching,
                judgement: &view.judgement,
                model: &view.model,
                drive: &view.drive,
                params: &view.params,
            };
            teach::show(ui, state, &tv, commands, intents)
        });
    egui::CollapsingHeader::new("Parameters")
        .default_open(true)
        .show(ui, |ui| parameters::show(ui, &view.params, commands));
    egui::CollapsingHeader::new("Network")
        .default_open(true)
        .show(ui, |ui| {
            network::show(ui, state, view, nets, commands, intents)
        });
    egui::CollapsingHeader::new("Log")
        .default_open(true)
        .show(ui, |ui| status::log(ui, &view.status));
}

/// Where the imitatee is in the lesson's repetition while it shows the lesson's skill.
fn lesson_playing(view: &SimView, state: &UiState) -> Option<f64> {
    let d = &view.drive;
    (d.showing() && d.skill_name() == state.teach.skill.trim())
        .then(|| d.repetition_tick(&view.clock) as f64 * crate::schedule::TICK_SECONDS)
}

/// The 3D view fills what the panels leave: the camera draws the whole window (the panels cover the
/// rest) through a sub-view whose centre rectangle is exactly what a camera with that viewport would
/// show, and the pointer is the camera's there when egui neither uses it nor has a window or popup
/// under it.
fn give_the_rest_to_the_view(ctx: &egui::Context, free: egui::Rect, target: ViewTarget) {
    let (mut area, mut camera, window) = target;
    let floating = ctx
        .pointer_hover_pos()
        .and_then(|p| ctx.layer_id_at(p))
        .is_some_and(|l| l.order != egui::Order::Background);
    area.rect = Some(Rect::new(free.min.x, free.min.y, free.max.x, free.max.y));
    area.pointer_free = !ctx.egui_is_using_pointer() && !floating;
    let (Ok(mut cam), Ok(window)) = (camera.single_mut(), window.single()) else {
        return;
    };
    let full = UVec2::new(window.physical_width(), window.physical_height());
    if let Some(view) = view_of(free, window.scale_factor(), full)
        && cam.sub_camera_view != Some(view)
    {
        cam.sub_camera_view = Some(view);
    }
}

/// The sub-view that shows, over a window of `full` physical pixels, the picture a camera whose
/// viewport were `free` (logical) would draw: the "full" picture is `free`'s, and the window is the
/// part of its plane from the window's corner (a negative offset) over the window's size.
fn view_of(free: egui::Rect, scale: f32, full: UVec2) -> Option<SubCameraView> {
    let pos = Vec2::new(free.min.x * scale, free.min.y * scale).round();
    let size = UVec2::new(
        (free.width() * scale) as u32,
        (free.height() * scale) as u32,
    )
    .min(full.saturating_sub(pos.as_uvec2()));
    (size.x > 10 && size.y > 10).then_some(SubCameraView {
        full_size: size,
        offset: -pos,
        size: full,
    })
}

/// The lab's own intents that only the UI's state answers.
pub fn toggle_help(mut intents: MessageReader<LabIntent>, mut state: ResMut<UiState>) {
    for intent in intents.read() {
        if *intent == LabIntent::ToggleHelp {
            state.show_help = !state.show_help;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bevy::camera::{CameraProjection, PerspectiveProjection};

    /// A view-space point's pixel: through the sub-view over the whole window, and through a camera
    /// whose viewport is the free rectangle (its projection with that rectangle's aspect), offset to
    /// the rectangle's corner. They must be the same pixel.
    #[test]
    fn the_sub_view_shows_what_a_viewport_camera_would() {
        let full = UVec2::new(1280, 800);
        for (free, scale) in [
            (
                egui::Rect::from_min_max(egui::pos2(330.0, 0.0), egui::pos2(900.0, 570.0)),
                1.0,
            ),
            (
                egui::Rect::from_min_max(egui::pos2(10.0, 40.0), egui::pos2(600.0, 300.0)),
                2.0,
            ),
        ] {
            let full = full * scale as u32;
            let view = view_of(free, scale, full).expect("a view");
            let size = Vec2::new(free.width(), free.height()) * scale;
            let corner = Vec2::new(free.min.x, free.min.y) * scale;
            let mut p = PerspectiveProjection::default();
            p.update(size.x, size.y);
            let viewport_clip = p.get_clip_from_view();
            let window_clip = p.get_clip_from_view_for_sub(&view);
            let pixel = |clip: Mat4, at: Vec2, extent: Vec2, point: Vec3| {
                let ndc = clip.project_point3(point);
                at + Vec2::new((ndc.x + 1.0) / 2.0, (1.0 - ndc.y) / 2.0) * extent
            };
            for point in [
                Vec3::new(0.0, 0.0, -5.0),
                Vec3::new(1.2, -0.7, -4.0),
                Vec3::new(-3.0, 2.0, -9.0),
            ] {
                let through_viewport = pixel(viewport_clip, corner, size, point);
                let through_window = pixel(window_clip, Vec2::ZERO, full.as_vec2(), point);
                assert!(
                    (through_viewport - through_window).length() < 0.05,
                    "{point}: {through_viewport} vs {through_window}"
                );
            }
        }
        // a rectangle too small for a view gives none
        let tiny = egui::Rect::from_min_max(egui::pos2(5.0, 5.0), egui::pos2(12.0, 300.0));
        assert_eq!(view_of(tiny, 1.0, full), None);
    }
}
