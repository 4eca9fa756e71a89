//! The one layout system: it places the panels (the status bar along the window's foot, the plots
//! above it, the drive, parameters, network and log on the left, the connectivity on the right), the
//! help and file windows, and gives the 3D view what they leave — its camera's viewport and the
//! rectangle in which the camera may take the pointer. What the panels produce is sent on as
//! [`SimCommand`]s and [`LabIntent`]s.

use bevy::camera::Viewport;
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

/// The 3D view fills what the panels leave: the camera's viewport, and the rectangle where the pointer
/// is the camera's when egui neither uses it nor has a window or popup under it.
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
    let scale = window.scale_factor();
    let pos = UVec2::new((free.min.x * scale) as u32, (free.min.y * scale) as u32);
    let full = UVec2::new(window.physical_width(), window.physical_height());
    let size = UVec2::new(
        (free.width() * scale) as u32,
        (free.height() * scale) as u32,
    )
    .min(full.saturating_sub(pos));
    if size.x > 10 && size.y > 10 {
        let same = cam
            .viewport
            .as_ref()
            .is_some_and(|v| v.physical_position == pos && v.physical_size == size);
        if !same {
            cam.viewport = Some(Viewport {
                physical_position: pos,
                physical_size: size,
                ..default()
            });
        }
    }
}

/// The lab's own intents that only the UI's state answers.
pub fn toggle_help(mut intents: MessageReader<LabIntent>, mut state: ResMut<UiState>) {
    for intent in intents.read() {
        if *intent == LabIntent::ToggleHelp {
            state.show_help = !state.show_help;
        }
    }
}
