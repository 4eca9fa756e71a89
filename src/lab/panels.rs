//! The lab's egui panels. They read the simulation (resources, queries) and send
//! [`SimCommand`]s; they never change its state themselves.
//!
//! * left: scene and drive (open, observe, reproduce, pause, step, speed), parameters, network (save,
//!   load, forget), status;
//! * right: connectivity — the M1–PM network drawn as in the paper's Fig. 8 and the cerebellum ↔ PM graph,
//!   with the activity and links of the node under the pointer;
//! * bottom: plots of motor neurons (imitatee dashed, imitator solid), TC cells and the attention gate,
//!   scrollable back through the recorded history, each exportable to CSV;
//! * a help window with the keyboard shortcuts.

use std::path::{Path, PathBuf};

use bevy::camera::Viewport;
use bevy::prelude::*;
use bevy::tasks::{AsyncComputeTaskPool, Task, block_on, poll_once};
use bevy::window::PrimaryWindow;
use bevy_egui::{EguiContexts, EguiPrimaryContextPass, egui};
use egui_plot::{Legend, Line, LineStyle, Plot, PlotPoints};

use super::view3d::{IMITATEE_COLOR, IMITATOR_COLOR, OrbitCamera, PointerOverUi};
use crate::body::{Avatar, Avatars, BodyModel, SegmentPose};
use crate::brain::cerebellum::Cerebellum;
use crate::brain::premotor::{NodeKind, Premotor, node_label};
use crate::control::{ControlStatus, SimCommand};
use crate::drama::DramaNetwork;
use crate::experiment::recorder::Recorder;
use crate::neural::LayersRead;
use crate::params::{PARAMETERS, Params};
use crate::plan::{Drive, Phase};
use crate::schedule::{SimClock, SimControl, TICK_SECONDS};

/// The panels.
pub struct PanelsPlugin;

impl Plugin for PanelsPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<UiState>()
            .add_systems(EguiPrimaryContextPass, (panels, overlay_labels).chain());
    }
}

/// What a file dialog is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum DialogPurpose {
    OpenScene,
    SaveNetwork,
    LoadNetwork,
    ExportCsv(PlotKind),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum PlotKind {
    Motor,
    Cells,
    Gate,
}

/// The UI's own state (what is shown, not what is simulated).
#[derive(Resource)]
pub struct UiState {
    repetitions: u32,
    cycles: u32,
    step_count: u32,
    show_help: bool,
    muscles: Vec<usize>,
    cells: Vec<usize>,
    muscle_filter: String,
    follow: bool,
    window_seconds: f64,
    network_path: String,
    scene_choice: String,
    dialog: Option<(DialogPurpose, Task<Option<rfd::FileHandle>>)>,
    fps: f64,
    /// The outcome of the UI's own last action (a CSV export): text, and whether it failed.
    notice: Option<(String, bool)>,
}

impl Default for UiState {
    fn default() -> Self {
        let sk = crate::body::skeleton::Skeleton::humanoid();
        let m = |name: &str| sk.muscle_names().iter().position(|n| n == name);
        let c = |name: &str| {
            crate::body::pose::cell_names(&sk)
                .iter()
                .position(|n| n == name)
        };
        Self {
            repetitions: 3,
            cycles: 1,
            step_count: 1,
            show_help: false,
            notice: None,
            muscles: [
                "left_shoulder.abduction.flexor",
                "left_elbow.flexion.flexor",
                "right_hip.flexion.flexor",
                "right_knee.flexion.flexor",
            ]
            .iter()
            .filter_map(|n| m(n))
            .collect(),
            cells: [
                "left_shoulder.abduction+",
                "left_elbow.flexion+",
                "right_hip.flexion+",
            ]
            .iter()
            .filter_map(|n| c(n))
            .collect(),
            muscle_filter: String::new(),
            follow: true,
            window_seconds: 12.0,
            network_path: "saves/network.ron".into(),
            scene_choice: String::new(),
            dialog: None,
            fps: 0.0,
        }
    }
}

fn color32(c: Color) -> egui::Color32 {
    let s = c.to_srgba();
    egui::Color32::from_rgb(
        (s.red * 255.0) as u8,
        (s.green * 255.0) as u8,
        (s.blue * 255.0) as u8,
    )
}

fn scenes_in_folder() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir("scenes")
        .map(|d| {
            d.filter_map(|e| e.ok())
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|x| x == "ron"))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

fn start_dialog(purpose: DialogPurpose, default_name: &str) -> Task<Option<rfd::FileHandle>> {
    let folder = match purpose {
        DialogPurpose::OpenScene => "scenes",
        _ => "saves",
    };
    let dir = std::env::current_dir()
        .map(|d| d.join(folder))
        .unwrap_or_else(|_| PathBuf::from(folder));
    let _ = std::fs::create_dir_all(&dir);
    let dialog = rfd::AsyncFileDialog::new().set_directory(&dir);
    let name = default_name.to_string();
    AsyncComputeTaskPool::get().spawn(async move {
        match purpose {
            DialogPurpose::OpenScene | DialogPurpose::LoadNetwork => {
                dialog.add_filter("RON", &["ron"]).pick_file().await
            }
            DialogPurpose::SaveNetwork => {
                dialog
                    .add_filter("RON", &["ron"])
                    .set_file_name(name)
                    .save_file()
                    .await
            }
            DialogPurpose::ExportCsv(_) => {
                dialog
                    .add_filter("CSV", &["csv"])
                    .set_file_name(name)
                    .save_file()
                    .await
            }
        }
    })
}

/// The simulation's state the panels show (read only).
#[derive(bevy::ecs::system::SystemParam)]
struct SimView<'w> {
    time: Res<'w, Time<Real>>,
    clock: Res<'w, SimClock>,
    drive: Res<'w, Drive>,
    control: Res<'w, SimControl>,
    params: Res<'w, Params>,
    status: Res<'w, ControlStatus>,
    recorder: Res<'w, Recorder>,
    model: Res<'w, BodyModel>,
    current: Option<Res<'w, crate::experiment::stage::CurrentScene>>,
}

#[allow(clippy::too_many_arguments, clippy::type_complexity)]
fn panels(
    mut contexts: EguiContexts,
    mut ui_state: ResMut<UiState>,
    mut commands: MessageWriter<SimCommand>,
    mut over_ui: ResMut<PointerOverUi>,
    view: SimView,
    pm: Query<(Entity, &Premotor, &DramaNetwork)>,
    cb: Query<(Entity, &Cerebellum, &DramaNetwork), Without<Premotor>>,
    layers: LayersRead,
    mut camera: Query<&mut Camera, With<OrbitCamera>>,
    window: Query<&Window, With<PrimaryWindow>>,
) -> Result {
    let ctx = contexts.ctx_mut()?.clone();
    let SimView {
        time,
        clock,
        drive,
        control,
        params,
        status,
        recorder,
        model,
        current,
    } = view;
    let dt = time.delta_secs_f64();
    if dt > 0.0 {
        ui_state.fps = if ui_state.fps == 0.0 {
            1.0 / dt
        } else {
            0.95 * ui_state.fps + 0.05 / dt
        };
    }
    let state = &mut *ui_state;

    // Finished file dialogs.
    if let Some((purpose, task)) = state.dialog.as_mut()
        && let Some(result) = block_on(poll_once(task))
    {
        let purpose = *purpose;
        state.dialog = None;
        if let Some(handle) = result {
            let path = handle.path().to_path_buf();
            match purpose {
                DialogPurpose::OpenScene => {
                    commands.write(SimCommand::OpenScene(path));
                }
                DialogPurpose::SaveNetwork => {
                    state.network_path = path.display().to_string();
                    commands.write(SimCommand::SaveNetwork(path));
                }
                DialogPurpose::LoadNetwork => {
                    state.network_path = path.display().to_string();
                    commands.write(SimCommand::LoadNetwork(path));
                }
                DialogPurpose::ExportCsv(kind) => {
                    let about = current
                        .as_ref()
                        .map(|c| &c.scene)
                        .map(|s| format!("mimesis lab: scene \"{}\", seed {}", s.name, s.seed))
                        .unwrap_or_else(|| "mimesis lab".into());
                    state.notice = Some(
                        match export_csv(&path, kind, state, &recorder, &model, &about) {
                            Ok(rows) => {
                                (format!("exported {rows} rows to {}", path.display()), false)
                            }
                            Err(e) => (e, true),
                        },
                    );
                }
            }
        }
    }

    let scene_stem = current
        .as_ref()
        .map(|c| c.stem())
        .unwrap_or_else(|| "network".into());

    // Keyboard shortcuts (not while typing in a field).
    if !ctx.egui_wants_keyboard_input() {
        ctx.input(|i| {
            let ctrl = i.modifiers.command || i.modifiers.ctrl;
            if i.key_pressed(egui::Key::Space) {
                commands.write(SimCommand::TogglePause);
            }
            if i.key_pressed(egui::Key::S) && !ctrl {
                commands.write(SimCommand::StepTicks(state.step_count as u64));
            }
            if i.key_pressed(egui::Key::S) && ctrl {
                let path = PathBuf::from(if state.network_path.is_empty() {
                    format!("saves/{scene_stem}.ron")
                } else {
                    state.network_path.clone()
                });
                if let Some(dir) = path.parent() {
                    let _ = std::fs::create_dir_all(dir);
                }
                commands.write(SimCommand::SaveNetwork(path));
            }
            if i.key_pressed(egui::Key::O) && ctrl && state.dialog.is_none() {
                state.dialog = Some((
                    DialogPurpose::LoadNetwork,
                    start_dialog(DialogPurpose::LoadNetwork, ""),
                ));
            }
            if i.key_pressed(egui::Key::O) && !ctrl {
                commands.write(SimCommand::Observe {
                    repetitions: state.repetitions,
                });
            }
            if i.key_pressed(egui::Key::R) && !ctrl {
                commands.write(SimCommand::Reproduce {
                    cycles: state.cycles,
                });
            }
            if i.key_pressed(egui::Key::F1)
                || i.key_pressed(egui::Key::Questionmark)
                || (i.key_pressed(egui::Key::H) && !ctrl)
            {
                state.show_help = !state.show_help;
            }
        });
    }

    let mut root = egui::Ui::new(
        ctx.clone(),
        "lab".into(),
        egui::UiBuilder::new()
            .layer_id(egui::LayerId::background())
            .max_rect(ctx.viewport_rect()),
    );

    let bottom = egui::Panel::bottom("plots")
        .resizable(true)
        .default_size(230.0)
        .min_size(170.0)
        .show(&mut root, |ui| plots(ui, state, &recorder, &model))
        .response
        .rect
        .height();

    let left = egui::Panel::left("left")
        .resizable(true)
        .default_size(330.0)
        .show(&mut root, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                scene_and_drive(
                    ui,
                    state,
                    &mut commands,
                    (&clock, &drive, &control),
                    &status,
                    current.as_deref(),
                );
                ui.separator();
                parameters(ui, &mut commands, &params);
                ui.separator();
                network(ui, state, &mut commands, &status, &scene_stem, &pm, &cb);
                ui.separator();
                status_log(ui, state, &status);
            });
        })
        .response
        .rect
        .width();

    let right = egui::Panel::right("right")
        .resizable(true)
        .default_size(380.0)
        .show(&mut root, |ui| {
            ui.heading("Connectivity");
            if let (Ok(pm), Ok(cb)) = (pm.single(), cb.single()) {
                connectivity(ui, &model, pm, cb, &layers);
            }
        })
        .response
        .rect
        .width();

    if state.show_help {
        let mut open = true;
        egui::Window::new("Help")
            .open(&mut open)
            .resizable(false)
            .show(&ctx, |ui| {
                egui::Grid::new("keys").show(ui, |ui| {
                    for (k, what) in [
                        ("Space", "pause / resume"),
                        ("S", "step (the repeat count of the Drive panel, in ticks)"),
                        (
                            "Ctrl+S",
                            "save the network (to the path in the Network panel)",
                        ),
                        ("Ctrl+O", "load a network (file dialog)"),
                        ("O", "observe the demonstration"),
                        ("R", "reproduce what was learned"),
                        ("H, F1 or ?", "this help"),
                        ("left drag", "orbit the camera"),
                        ("right drag / shift + left drag", "pan"),
                        ("wheel", "zoom"),
                    ] {
                        ui.monospace(k);
                        ui.label(what);
                        ui.end_row();
                    }
                });
            });
        state.show_help = open && state.show_help;
    }

    over_ui.0 = ctx.egui_is_using_pointer() || ctx.is_pointer_over_egui();

    // The 3D view fills what the panels leave.
    if let (Ok(mut cam), Ok(window)) = (camera.single_mut(), window.single()) {
        let scale = window.scale_factor();
        let pos = UVec2::new((left * scale) as u32, 0);
        let full = UVec2::new(window.physical_width(), window.physical_height());
        let size =
            full.saturating_sub(pos + UVec2::new((right * scale) as u32, (bottom * scale) as u32));
        if size.x > 10 && size.y > 10 {
            cam.viewport = Some(Viewport {
                physical_position: pos,
                physical_size: size,
                ..default()
            });
        }
    }
    Ok(())
}

fn scene_and_drive(
    ui: &mut egui::Ui,
    state: &mut UiState,
    commands: &mut MessageWriter<SimCommand>,
    (clock, drive, control): (&SimClock, &Drive, &SimControl),
    status: &ControlStatus,
    current: Option<&crate::experiment::stage::CurrentScene>,
) {
    ui.heading("Scene and drive");
    let name = current.map(|c| c.scene.name.clone()).unwrap_or_default();
    ui.label(egui::RichText::new(name).strong());
    ui.horizontal(|ui| {
        let scenes = scenes_in_folder();
        let current = current
            .map(|c| c.path.display().to_string())
            .unwrap_or_default();
        if state.scene_choice.is_empty() {
            state.scene_choice = current.clone();
        }
        egui::ComboBox::from_id_salt("scene")
            .selected_text(
                Path::new(&state.scene_choice)
                    .file_name()
                    .map(|f| f.to_string_lossy().into_owned())
                    .unwrap_or_default(),
            )
            .show_ui(ui, |ui| {
                for p in scenes {
                    let s = p.display().to_string();
                    if ui
                        .selectable_label(
                            s == state.scene_choice,
                            p.file_name().unwrap_or_default().to_string_lossy(),
                        )
                        .clicked()
                    {
                        state.scene_choice = s.clone();
                        commands.write(SimCommand::OpenScene(p));
                    }
                }
            });
        if ui
            .button("Open…")
            .on_hover_text("open a scene file")
            .clicked()
            && state.dialog.is_none()
        {
            state.dialog = Some((
                DialogPurpose::OpenScene,
                start_dialog(DialogPurpose::OpenScene, ""),
            ));
        }
    });
    ui.horizontal(|ui| {
        if ui
            .button("Run plan")
            .on_hover_text("the scene's phases: observe, rest, reproduce")
            .clicked()
        {
            commands.write(SimCommand::RunPlan);
        }
        if ui.button("Stop").clicked() {
            commands.write(SimCommand::Stop);
        }
        let label = if control.paused { "Resume" } else { "Pause" };
        if ui.button(label).clicked() {
            commands.write(SimCommand::TogglePause);
        }
    });
    ui.horizontal(|ui| {
        if ui.button("Observe").clicked() {
            commands.write(SimCommand::Observe {
                repetitions: state.repetitions,
            });
        }
        ui.add(
            egui::DragValue::new(&mut state.repetitions)
                .range(1..=100)
                .suffix(" ×"),
        );
        if ui.button("Reproduce").clicked() {
            commands.write(SimCommand::Reproduce {
                cycles: state.cycles,
            });
        }
        ui.add(
            egui::DragValue::new(&mut state.cycles)
                .range(1..=100)
                .suffix(" ×"),
        );
    });
    ui.horizontal(|ui| {
        ui.label("Step");
        ui.add(
            egui::DragValue::new(&mut state.step_count)
                .range(1..=10_000)
                .suffix(" ×"),
        );
        if ui.button("tick").clicked() {
            commands.write(SimCommand::StepTicks(state.step_count as u64));
        }
        if ui
            .button("demo step")
            .on_hover_text("run to the next step onset of the demonstration")
            .clicked()
        {
            commands.write(SimCommand::StepDemonstrationSteps(state.step_count));
        }
        if ui.button("phase").clicked() {
            commands.write(SimCommand::StepPhases(state.step_count));
        }
    });
    let mut speed = status.speed;
    if ui
        .add(
            egui::Slider::new(&mut speed, 0.05..=8.0)
                .logarithmic(true)
                .text("speed ×"),
        )
        .changed()
    {
        commands.write(SimCommand::SetSpeed(speed));
    }
    let phase = match drive.phase {
        Phase::Observe => format!(
            "observing, repetition {} of {}",
            drive.repetition + 1,
            drive.count
        ),
        Phase::Reproduce => format!(
            "reproducing, cycle {} of {}",
            drive.repetition + 1,
            drive.count
        ),
        Phase::Rest => "resting".to_string(),
        Phase::Idle => {
            if drive.finished {
                "idle (plan done)".to_string()
            } else {
                "idle".to_string()
            }
        }
    };
    ui.label(format!(
        "t = {:.2} s · {phase}{}",
        clock.seconds(),
        if control.paused { " · paused" } else { "" }
    ));
    ui.label(format!("{:.0} frames per second", state.fps))
        .on_hover_text("rendering rate of the lab");
}

fn parameters(ui: &mut egui::Ui, commands: &mut MessageWriter<SimCommand>, params: &Params) {
    ui.heading("Parameters");
    let mut group = "";
    for spec in PARAMETERS {
        if spec.group != group {
            group = spec.group;
            ui.label(egui::RichText::new(group).italics());
        }
        let mut v = params.get(spec.name).unwrap_or(spec.default);
        let log = spec.min > 0.0 && spec.max / spec.min > 100.0;
        let slider = egui::Slider::new(&mut v, spec.min..=spec.max)
            .logarithmic(log)
            .text(spec.name)
            .clamping(egui::SliderClamping::Always);
        let slider = if spec.unit.is_empty() {
            slider
        } else {
            slider.suffix(format!(" {}", spec.unit))
        };
        let mut hover = spec.doc.to_string();
        if spec.reinterprets_learning {
            hover.push_str(
                "\nChanging it changes what the learned τ and w mean: it applies to new learning.",
            );
        }
        let response = ui.add(slider).on_hover_text(hover);
        if response.changed() && v.is_finite() {
            commands.write(SimCommand::SetParameter {
                name: spec.name.to_string(),
                value: v.clamp(spec.min, spec.max),
            });
        }
        if spec.reinterprets_learning && v != spec.default {
            ui.colored_label(
                egui::Color32::from_rgb(230, 180, 60),
                "⚠ reinterprets what was learned; applies to new learning",
            );
        }
    }
    if ui.button("Reset to the paper's values").clicked() {
        commands.write(SimCommand::ResetParameters);
    }
}

#[allow(clippy::type_complexity)]
fn network(
    ui: &mut egui::Ui,
    state: &mut UiState,
    commands: &mut MessageWriter<SimCommand>,
    status: &ControlStatus,
    scene_stem: &str,
    pm: &Query<(Entity, &Premotor, &DramaNetwork)>,
    cb: &Query<(Entity, &Cerebellum, &DramaNetwork), Without<Premotor>>,
) {
    ui.heading("Network");
    if let (Ok((_, p, _)), Ok((_, _, c))) = (pm.single(), cb.single()) {
        let learned = p.kinds.iter().filter(|k| **k == NodeKind::Learned).count();
        ui.label(format!(
            "{learned} learned PM postures, {} cerebellar units, {} M1–PM links",
            c.connections.units(),
            p.m1.count()
        ));
    }
    ui.horizontal(|ui| {
        ui.label("file");
        ui.text_edit_singleline(&mut state.network_path);
    });
    ui.horizontal(|ui| {
        if ui.button("Save").on_hover_text("Ctrl+S").clicked() {
            let path = PathBuf::from(&state.network_path);
            if let Some(dir) = path.parent() {
                let _ = std::fs::create_dir_all(dir);
            }
            commands.write(SimCommand::SaveNetwork(path));
        }
        if ui.button("Save as…").clicked() && state.dialog.is_none() {
            state.dialog = Some((
                DialogPurpose::SaveNetwork,
                start_dialog(DialogPurpose::SaveNetwork, &format!("{scene_stem}.ron")),
            ));
        }
        if ui.button("Load").clicked() {
            commands.write(SimCommand::LoadNetwork(PathBuf::from(&state.network_path)));
        }
        if ui.button("Load…").on_hover_text("Ctrl+O").clicked() && state.dialog.is_none() {
            state.dialog = Some((
                DialogPurpose::LoadNetwork,
                start_dialog(DialogPurpose::LoadNetwork, ""),
            ));
        }
    });
    if ui
        .button("Forget what was learned")
        .on_hover_text("PM and the cerebellum back to their innate, pre-wired state")
        .clicked()
    {
        commands.write(SimCommand::Forget);
    }
    if let Some(p) = &status.network_path {
        ui.label(format!("last: {}", p.display()));
    }
}

fn status_log(ui: &mut egui::Ui, state: &UiState, status: &ControlStatus) {
    if let Some((text, failed)) = &state.notice {
        if *failed {
            ui.colored_label(egui::Color32::from_rgb(240, 90, 80), text);
        } else {
            ui.label(text);
        }
    }
    for line in status.log.iter().rev().take(6) {
        if line.error {
            ui.colored_label(egui::Color32::from_rgb(240, 90, 80), &line.text);
        } else {
            ui.label(&line.text);
        }
    }
}

/// Fig. 8 (M1 cells along the bottom, PM nodes on top, links shaded by confidence) and the cerebellum ↔
/// PM graph below it; the node under the pointer shows its activity and links.
fn connectivity(
    ui: &mut egui::Ui,
    model: &BodyModel,
    (pm_e, pm, _): (Entity, &Premotor, &DramaNetwork),
    (cb_e, cb, cb_net): (Entity, &Cerebellum, &DramaNetwork),
    layers: &LayersRead,
) {
    let width = ui.available_width();
    let (rect, response) = ui.allocate_exact_size(egui::vec2(width, 260.0), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 4.0, egui::Color32::from_gray(24));
    let cells = 2 * model.skeleton.dof_count();
    let nodes = pm.kinds.len().max(1);
    let pm_y = layers.activities(pm_e);
    let cell_pos = |m: usize| {
        egui::pos2(
            rect.left() + 8.0 + m as f32 / (cells - 1) as f32 * (rect.width() - 16.0),
            rect.bottom() - 14.0,
        )
    };
    let node_pos = |n: usize| {
        egui::pos2(
            rect.left() + 8.0 + (n as f32 + 0.5) / nodes as f32 * (rect.width() - 16.0),
            rect.top() + 20.0,
        )
    };
    let max_w = (0..pm.m1.up.units())
        .flat_map(|n| pm.m1.up.incoming(n).iter().map(|l| l.weight))
        .fold(1.0, f64::max);
    for n in 0..pm.m1.up.units() {
        for l in pm.m1.up.incoming(n) {
            let a = (40.0 + 215.0 * (l.weight / max_w)) as u8;
            painter.line_segment(
                [cell_pos(l.from), node_pos(n)],
                egui::Stroke::new(1.0, egui::Color32::from_rgba_unmultiplied(200, 200, 210, a)),
            );
        }
    }
    for m in 0..cells {
        painter.circle_filled(cell_pos(m), 1.8, egui::Color32::from_gray(170));
    }
    for n in 0..pm.kinds.len() {
        let active = pm_y.get(n).copied().unwrap_or(0.0);
        let base = if matches!(pm.kinds[n], NodeKind::Innate(_)) {
            egui::Color32::from_rgb(70, 160, 80)
        } else {
            color32(IMITATOR_COLOR)
        };
        let color = if active > 0.0 {
            egui::Color32::WHITE
        } else {
            base
        };
        painter.circle_filled(node_pos(n), 4.5, color);
    }
    painter.text(
        rect.left_bottom() + egui::vec2(6.0, -2.0),
        egui::Align2::LEFT_BOTTOM,
        "M1 cells",
        egui::FontId::proportional(10.0),
        egui::Color32::GRAY,
    );
    painter.text(
        rect.left_top() + egui::vec2(6.0, 2.0),
        egui::Align2::LEFT_TOP,
        "PM",
        egui::FontId::proportional(10.0),
        egui::Color32::GRAY,
    );
    if let Some(pointer) = response.hover_pos() {
        let near_node = (0..pm.kinds.len()).min_by(|&a, &b| {
            node_pos(a)
                .distance(pointer)
                .total_cmp(&node_pos(b).distance(pointer))
        });
        let near_cell = (0..cells).min_by(|&a, &b| {
            cell_pos(a)
                .distance(pointer)
                .total_cmp(&cell_pos(b).distance(pointer))
        });
        let names = crate::body::pose::cell_names(&model.skeleton);
        if let Some(n) = near_node.filter(|&n| node_pos(n).distance(pointer) < 8.0) {
            let mut text = format!(
                "{} — activity {:.3}\n",
                node_label(pm, n),
                pm_y.get(n).copied().unwrap_or(0.0)
            );
            let mut links: Vec<_> = pm.m1.up.incoming(n).to_vec();
            links.sort_by(|a, b| b.tau.total_cmp(&a.tau));
            for l in links.iter().take(12) {
                text.push_str(&format!(
                    "{} → {}: τ {:.3}, w {:.0}\n",
                    names[l.from],
                    node_label(pm, n),
                    l.tau,
                    l.weight
                ));
            }
            if links.len() > 12 {
                text.push_str(&format!("… {} more\n", links.len() - 12));
            }
            for l in cb.pm.up.incoming(n) {
                text.push_str(&format!(
                    "cb_{} → {}: τ {:.3}, w {:.0}\n",
                    l.from,
                    node_label(pm, n),
                    l.tau,
                    l.weight
                ));
            }
            response.clone().on_hover_text_at_pointer(text);
        } else if let Some(m) = near_cell.filter(|&m| cell_pos(m).distance(pointer) < 5.0) {
            let mut text = format!("M1 cell {}\n", names[m]);
            for l in pm.m1.down.incoming(m) {
                text.push_str(&format!(
                    "{} → cell: τ {:.3} (amplitude {:.3}), w {:.0}\n",
                    node_label(pm, l.from),
                    l.tau,
                    1.0 / l.tau,
                    l.weight
                ));
            }
            response.clone().on_hover_text_at_pointer(text);
        }
    }

    ui.label("Cerebellum ↔ PM (the sequence and its timing)");
    let (rect, response) = ui.allocate_exact_size(egui::vec2(width, 150.0), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 4.0, egui::Color32::from_gray(24));
    let units = cb_net.connections.units().max(1);
    let cb_y = layers.activities(cb_e);
    let unit_pos = |u: usize| {
        egui::pos2(
            rect.left() + 14.0 + (u as f32 + 0.5) / units as f32 * (rect.width() - 28.0),
            rect.bottom() - 30.0,
        )
    };
    let node_pos2 = |n: usize| {
        egui::pos2(
            rect.left() + 8.0 + (n as f32 + 0.5) / nodes as f32 * (rect.width() - 16.0),
            rect.top() + 16.0,
        )
    };
    for n in 0..cb.pm.up.units() {
        for l in cb.pm.up.incoming(n) {
            painter.line_segment(
                [unit_pos(l.from), node_pos2(n)],
                egui::Stroke::new(1.0, egui::Color32::from_rgb(120, 150, 220)),
            );
        }
    }
    for to in 0..cb_net.connections.units() {
        for l in cb_net.connections.incoming(to) {
            let (a, b) = (unit_pos(l.from), unit_pos(to));
            let mid = egui::pos2((a.x + b.x) / 2.0, a.y + 18.0);
            painter.line_segment(
                [a, mid],
                egui::Stroke::new(1.5, egui::Color32::from_rgb(230, 200, 90)),
            );
            painter.line_segment(
                [mid, b],
                egui::Stroke::new(1.5, egui::Color32::from_rgb(230, 200, 90)),
            );
        }
    }
    for n in 0..pm.kinds.len() {
        painter.circle_filled(
            node_pos2(n),
            3.5,
            if pm_y.get(n).copied().unwrap_or(0.0) > 0.0 {
                egui::Color32::WHITE
            } else {
                egui::Color32::from_gray(150)
            },
        );
    }
    for u in 0..cb_net.connections.units() {
        let y = cb_y.get(u).copied().unwrap_or(0.0) as f32;
        let color = egui::Color32::from_rgb(60 + (195.0 * y) as u8, 60 + (140.0 * y) as u8, 200);
        painter.circle_filled(unit_pos(u), 6.0, color);
    }
    if let Some(pointer) = response.hover_pos()
        && let Some(u) =
            (0..cb_net.connections.units()).find(|&u| unit_pos(u).distance(pointer) < 8.0)
    {
        let mut text = format!(
            "cb_{u} — activity {:.3e}\n",
            cb_y.get(u).copied().unwrap_or(0.0)
        );
        for l in cb_net.connections.incoming(u) {
            let ticks = l.tau.ln() / cb_net.params.decay.ln();
            text.push_str(&format!(
                "cb_{} → cb_{u}: τ {:.3e} ({:.2} s), w {:.0}\n",
                l.from,
                l.tau,
                ticks * TICK_SECONDS,
                l.weight
            ));
        }
        for n in 0..cb.pm.up.units() {
            if let Some(l) = cb.pm.up.get(u, n) {
                text.push_str(&format!(
                    "cb_{u} → {}: τ {:.3}, w {:.0}\n",
                    node_label(pm, n),
                    l.tau,
                    l.weight
                ));
            }
        }
        response.on_hover_text_at_pointer(text);
    }
}

/// The history indices a plot shows: the last `window_seconds` (following) or all of it, at most
/// [`PLOT_POINTS`] of them (a plot does not need more points than pixels).
fn history_window(
    recorder: &Recorder,
    state: &UiState,
) -> std::iter::StepBy<std::ops::Range<usize>> {
    let len = recorder.history.len();
    let range = if state.follow {
        let n = ((state.window_seconds / TICK_SECONDS) as usize).min(len);
        len - n..len
    } else {
        0..len
    };
    let step = range.len().div_ceil(PLOT_POINTS).max(1);
    range.step_by(step)
}

/// Most points drawn per plotted line.
const PLOT_POINTS: usize = 600;

fn plots(ui: &mut egui::Ui, state: &mut UiState, recorder: &Recorder, model: &BodyModel) {
    let names = model.skeleton.muscle_names();
    let cell_names = crate::body::pose::cell_names(&model.skeleton);
    ui.horizontal(|ui| {
        ui.heading("Plots");
        ui.checkbox(&mut state.follow, "follow")
            .on_hover_text("off: the whole recorded history (drag and zoom to scroll back)");
        ui.add(egui::Slider::new(&mut state.window_seconds, 2.0..=60.0).text("s shown"));
        ui.menu_button("muscles…", |ui| {
            ui.text_edit_singleline(&mut state.muscle_filter);
            egui::ScrollArea::vertical()
                .max_height(300.0)
                .show(ui, |ui| {
                    for (i, n) in names.iter().enumerate() {
                        if !state.muscle_filter.is_empty() && !n.contains(&state.muscle_filter) {
                            continue;
                        }
                        let mut on = state.muscles.contains(&i);
                        if ui.checkbox(&mut on, n).changed() {
                            if on {
                                state.muscles.push(i);
                            } else {
                                state.muscles.retain(|&m| m != i);
                            }
                        }
                    }
                });
        });
        ui.menu_button("TC cells…", |ui| {
            egui::ScrollArea::vertical()
                .max_height(300.0)
                .show(ui, |ui| {
                    for (i, n) in cell_names.iter().enumerate() {
                        if !state.muscle_filter.is_empty() && !n.contains(&state.muscle_filter) {
                            continue;
                        }
                        let mut on = state.cells.contains(&i);
                        if ui.checkbox(&mut on, n).changed() {
                            if on {
                                state.cells.push(i);
                            } else {
                                state.cells.retain(|&m| m != i);
                            }
                        }
                    }
                });
        });
        for (label, kind) in [
            ("CSV: motor", PlotKind::Motor),
            ("CSV: TC", PlotKind::Cells),
            ("CSV: gate", PlotKind::Gate),
        ] {
            if ui
                .button(label)
                .on_hover_text("export the plot's data")
                .clicked()
                && state.dialog.is_none()
            {
                let name = format!(
                    "{}_{}.csv",
                    label.trim_start_matches("CSV: "),
                    recorder.history.ticks.back().copied().unwrap_or(0)
                );
                state.dialog = Some((
                    DialogPurpose::ExportCsv(kind),
                    start_dialog(DialogPurpose::ExportCsv(kind), &name),
                ));
            }
        }
    });
    let range = history_window(recorder, state);
    let h = &recorder.history;
    let t = |k: usize| h.ticks[k] as f64 * TICK_SECONDS;
    let height = (ui.available_height() - 8.0).max(150.0);
    ui.columns(3, |cols| {
        Plot::new("motor")
            .height(height)
            .legend(
                Legend::default()
                    .background_alpha(0.6)
                    .text_style(egui::TextStyle::Small),
            )
            .include_y(0.0)
            .include_y(1.0)
            .show(&mut cols[0], |p| {
                for (c, &m) in state.muscles.iter().enumerate() {
                    let color = egui::Color32::from(egui::ecolor::Hsva::new(
                        c as f32 * 0.17 % 1.0,
                        0.7,
                        0.95,
                        1.0,
                    ));
                    let demo: Vec<[f64; 2]> = range
                        .clone()
                        .map(|k| [t(k), h.motor[0][k].get(m).copied().unwrap_or(0.0) as f64])
                        .collect();
                    let imit: Vec<[f64; 2]> = range
                        .clone()
                        .map(|k| [t(k), h.motor[1][k].get(m).copied().unwrap_or(0.0) as f64])
                        .collect();
                    p.line(
                        Line::new(format!("{} (imitatee)", names[m]), PlotPoints::from(demo))
                            .color(color)
                            .style(LineStyle::dashed_dense()),
                    );
                    p.line(
                        Line::new(format!("{} (imitator)", names[m]), PlotPoints::from(imit))
                            .color(color)
                            .width(2.0),
                    );
                }
            });
        Plot::new("cells")
            .height(height)
            .legend(Legend::default().text_style(egui::TextStyle::Small))
            .include_y(0.0)
            .show(&mut cols[1], |p| {
                for &c in &state.cells {
                    let pts: Vec<[f64; 2]> = range
                        .clone()
                        .map(|k| [t(k), h.tc_cells[k].get(c).copied().unwrap_or(0.0) as f64])
                        .collect();
                    p.line(Line::new(cell_names[c].clone(), PlotPoints::from(pts)));
                }
            });
        Plot::new("gate")
            .height(height)
            .legend(Legend::default().text_style(egui::TextStyle::Small))
            .include_y(0.0)
            .include_y(1.1)
            .show(&mut cols[2], |p| {
                let pts: Vec<[f64; 2]> = range
                    .clone()
                    .map(|k| [t(k), if h.gate[k] { 1.0 } else { 0.0 }])
                    .collect();
                p.line(
                    Line::new("attention gate", PlotPoints::from(pts))
                        .color(color32(IMITATEE_COLOR)),
                );
                let phase: Vec<[f64; 2]> = range
                    .clone()
                    .map(|k| {
                        [
                            t(k),
                            match h.phase[k] {
                                Phase::Observe => 0.5,
                                Phase::Reproduce => 0.75,
                                Phase::Rest => 0.25,
                                Phase::Idle => 0.0,
                            },
                        ]
                    })
                    .collect();
                p.line(
                    Line::new(
                        "phase (idle 0, rest ¼, observe ½, reproduce ¾)",
                        PlotPoints::from(phase),
                    )
                    .color(color32(IMITATOR_COLOR)),
                );
            });
    });
}

fn export_csv(
    path: &Path,
    kind: PlotKind,
    state: &UiState,
    recorder: &Recorder,
    model: &BodyModel,
    about: &str,
) -> Result<usize, String> {
    let h = &recorder.history;
    let names = model.skeleton.muscle_names();
    let cell_names = crate::body::pose::cell_names(&model.skeleton);
    let mut out = format!("# {about}\ntime");
    match kind {
        PlotKind::Motor => {
            for &m in &state.muscles {
                out.push_str(&format!(",imitatee.{0},imitator.{0}", names[m]));
            }
        }
        PlotKind::Cells => {
            for &c in &state.cells {
                out.push_str(&format!(",{}", cell_names[c]));
            }
        }
        PlotKind::Gate => out.push_str(",attention_gate,phase"),
    }
    out.push('\n');
    for k in 0..h.len() {
        out.push_str(&format!("{}", h.ticks[k] as f64 * TICK_SECONDS));
        match kind {
            PlotKind::Motor => {
                for &m in &state.muscles {
                    out.push_str(&format!(",{},{}", h.motor[0][k][m], h.motor[1][k][m]));
                }
            }
            PlotKind::Cells => {
                for &c in &state.cells {
                    out.push_str(&format!(
                        ",{}",
                        h.tc_cells[k].get(c).copied().unwrap_or(0.0)
                    ));
                }
            }
            PlotKind::Gate => {
                out.push_str(&format!(",{},{}", u8::from(h.gate[k]), h.phase[k].name()))
            }
        }
        out.push('\n');
    }
    crate::fsutil::write_atomic(path, out.as_bytes())
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(h.len())
}

/// "imitatee" and "imitator" above each avatar's head, on the 3D view.
fn overlay_labels(
    mut contexts: EguiContexts,
    model: Res<BodyModel>,
    avatars: Option<Res<Avatars>>,
    avatar_q: Query<&Avatar>,
    poses: Query<&SegmentPose>,
    camera: Query<(&Camera, &GlobalTransform), With<OrbitCamera>>,
) -> Result {
    let ctx = contexts.ctx_mut()?;
    let (Some(avatars), Ok((camera, cam_t))) = (avatars, camera.single()) else {
        return Ok(());
    };
    let Some(head) = model.skeleton.segment_index("head") else {
        return Ok(());
    };
    let painter = ctx.layer_painter(egui::LayerId::new(
        egui::Order::Foreground,
        egui::Id::new("labels"),
    ));
    for (role, color, label) in [
        (
            crate::body::Role::Imitatee,
            IMITATEE_COLOR,
            "imitatee (demonstrator)",
        ),
        (
            crate::body::Role::Imitator,
            IMITATOR_COLOR,
            "imitator (learner)",
        ),
    ] {
        let Ok(avatar) = avatar_q.get(avatars.get(role)) else {
            continue;
        };
        let Ok(pose) = poses.get(avatar.segments[head]) else {
            continue;
        };
        let top = pose.origin + pose.rotation * nalgebra::Vector3::new(0.0, 0.32, 0.0);
        if let Ok(p) =
            camera.world_to_viewport(cam_t, Vec3::new(top.x as f32, top.y as f32, top.z as f32))
        {
            // logical window coordinates, as egui's
            let pos = egui::pos2(p.x, p.y);
            painter.text(
                pos,
                egui::Align2::CENTER_BOTTOM,
                label,
                egui::FontId::proportional(16.0),
                color32(color),
            );
        }
    }
    Ok(())
}
