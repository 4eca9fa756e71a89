//! Scene and drive: open a scene (the `scenes/` menu or any file), follow its plan, observe, reproduce,
//! pause, step (ticks, demonstration steps, phases), the speed, the simulated time and the frame rate.

use std::path::{Path, PathBuf};

use bevy_egui::egui;

use crate::control::SimCommand;
use crate::lab::dialogs::FilePurpose;
use crate::lab::state::{LabIntent, SimView, UiState};
use crate::plan::{Drive, Phase};

/// The scene files in `scenes/`, sorted.
pub fn scenes_in_folder() -> Vec<PathBuf> {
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

/// ` `name`` of the current skill in a scene of named skills (nothing for a single demonstration).
fn skill_label(drive: &Drive) -> String {
    if drive.skills.len() > 1 || drive.skill_name() != crate::plan::MAIN_SKILL {
        format!(" `{}`", drive.skill_name())
    } else {
        String::new()
    }
}

/// The drive's phase in words.
pub fn phase_text(drive: &Drive) -> String {
    match drive.phase {
        Phase::Observe => format!(
            "observing{}, repetition {} of {}",
            skill_label(drive),
            drive.repetition + 1,
            drive.count
        ),
        Phase::Reproduce => format!(
            "reproducing{}, cycle {} of {}",
            skill_label(drive),
            drive.repetition + 1,
            drive.count
        ),
        Phase::Rest => "resting".to_string(),
        Phase::Recognize if drive.completing() => format!("completing `{}`", drive.skill_name()),
        Phase::Recognize => format!("recognising (cue of `{}`)", drive.skill_name()),
        Phase::Idle if drive.finished => "idle (plan done)".to_string(),
        Phase::Idle => "idle".to_string(),
        Phase::Pose => "posing".to_string(),
    }
}

/// The panel.
pub fn show(
    ui: &mut egui::Ui,
    state: &mut UiState,
    view: &SimView,
    commands: &mut Vec<SimCommand>,
    intents: &mut Vec<LabIntent>,
) {
    scene_row(ui, view, commands, intents);
    run_rows(ui, state, view, commands);
    step_row(ui, state, commands);
    time_rows(ui, view, commands, intents);
}

/// The scene's name, the `scenes/` menu and *Open…*.
fn scene_row(
    ui: &mut egui::Ui,
    view: &SimView,
    commands: &mut Vec<SimCommand>,
    intents: &mut Vec<LabIntent>,
) {
    let current = view.scene.as_deref();
    ui.label(egui::RichText::new(current.map(|c| c.scene.name.as_str()).unwrap_or("")).strong());
    ui.horizontal(|ui| {
        let shown = current
            .and_then(|c| c.path.file_name())
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default();
        egui::ComboBox::from_id_salt("scene")
            .selected_text(shown)
            .show_ui(ui, |ui| {
                for p in scenes_in_folder() {
                    let selected = current.is_some_and(|c| same_file(&c.path, &p));
                    let name = p
                        .file_name()
                        .unwrap_or_default()
                        .to_string_lossy()
                        .into_owned();
                    if ui.selectable_label(selected, name).clicked() {
                        commands.push(SimCommand::OpenScene(p));
                    }
                }
            });
        if ui
            .button("Open…")
            .on_hover_text("open a scene file")
            .clicked()
        {
            intents.push(LabIntent::AskForFile(FilePurpose::OpenScene));
        }
    });
}

/// Follow the plan, stop, pause; observe and reproduce with their counts.
fn run_rows(
    ui: &mut egui::Ui,
    state: &mut UiState,
    view: &SimView,
    commands: &mut Vec<SimCommand>,
) {
    ui.horizontal(|ui| {
        if ui
            .button("Run plan")
            .on_hover_text("the scene's phases: observe, rest, reproduce")
            .clicked()
        {
            commands.push(SimCommand::RunPlan);
        }
        if ui.button("Stop").clicked() {
            commands.push(SimCommand::Stop);
        }
        let label = if view.control.paused {
            "Resume"
        } else {
            "Pause"
        };
        if ui.button(label).on_hover_text("Space").clicked() {
            commands.push(SimCommand::TogglePause);
        }
    });
    ui.horizontal(|ui| {
        if ui.button("Observe").on_hover_text("O").clicked() {
            commands.push(SimCommand::Observe {
                repetitions: state.repetitions,
            });
        }
        ui.add(
            egui::DragValue::new(&mut state.repetitions)
                .range(1..=100)
                .suffix(" ×"),
        );
        if ui.button("Reproduce").on_hover_text("R").clicked() {
            commands.push(SimCommand::Reproduce {
                cycles: state.cycles,
            });
        }
        ui.add(
            egui::DragValue::new(&mut state.cycles)
                .range(1..=100)
                .suffix(" ×"),
        );
    });
}

/// Step ticks, demonstration steps or phases.
fn step_row(ui: &mut egui::Ui, state: &mut UiState, commands: &mut Vec<SimCommand>) {
    ui.horizontal(|ui| {
        ui.label("Step");
        ui.add(
            egui::DragValue::new(&mut state.step_count)
                .range(1..=10_000)
                .suffix(" ×"),
        );
        if ui.button("tick").clicked() {
            commands.push(SimCommand::StepTicks(state.step_count as u64));
        }
        if ui
            .button("demo step")
            .on_hover_text("run to the next step onset of the demonstration")
            .clicked()
        {
            commands.push(SimCommand::StepDemonstrationSteps(state.step_count));
        }
        if ui.button("phase").clicked() {
            commands.push(SimCommand::StepPhases(state.step_count));
        }
    });
}

/// The speed, the simulated time and phase, and framing the avatars.
fn time_rows(
    ui: &mut egui::Ui,
    view: &SimView,
    commands: &mut Vec<SimCommand>,
    intents: &mut Vec<LabIntent>,
) {
    let mut speed = view.status.speed;
    if ui
        .add(
            egui::Slider::new(&mut speed, 0.05..=8.0)
                .logarithmic(true)
                .text("speed ×"),
        )
        .changed()
    {
        commands.push(SimCommand::SetSpeed(speed));
    }
    ui.horizontal(|ui| {
        ui.label(format!(
            "t = {:.2} s · {}{}",
            view.clock.seconds(),
            phase_text(&view.drive),
            if view.control.paused {
                " · paused"
            } else {
                ""
            }
        ));
        if ui
            .button("Frame avatars")
            .on_hover_text("F or Home: both avatars back in view")
            .clicked()
        {
            intents.push(LabIntent::FrameAvatars);
        }
    });
}

fn same_file(a: &Path, b: &Path) -> bool {
    a == b
        || a.canonicalize()
            .ok()
            .zip(b.canonicalize().ok())
            .is_some_and(|(x, y)| x == y)
}
