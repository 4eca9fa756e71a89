//! The learned network: what it holds, save it (to the typed path, or `saves/<scene>.ron`), save as,
//! load, forget.

use bevy_egui::egui;

use crate::brain::premotor::NodeKind;
use crate::control::SimCommand;
use crate::lab::dialogs::FilePurpose;
use crate::lab::state::{LabIntent, NetworkView, SimView, UiState};

/// The panel.
pub fn show(
    ui: &mut egui::Ui,
    state: &mut UiState,
    view: &SimView,
    nets: &NetworkView,
    commands: &mut Vec<SimCommand>,
    intents: &mut Vec<LabIntent>,
) {
    if let (Ok((_, p, _)), Ok((_, _, c))) = (nets.premotor.single(), nets.cerebellum.single()) {
        let learned = p.kinds.iter().filter(|k| **k == NodeKind::Learned).count();
        ui.label(format!(
            "{learned} learned PM postures, {} cerebellar units, {} M1–PM links",
            c.connections.units(),
            p.m1.count()
        ));
    }
    let target = state.network_target(view.scene.as_deref());
    ui.horizontal(|ui| {
        ui.label("file");
        ui.add(
            egui::TextEdit::singleline(&mut state.network_path)
                .hint_text(target.display().to_string())
                .desired_width(200.0),
        );
    });
    ui.horizontal(|ui| {
        if ui
            .button("Save")
            .on_hover_text(format!("Ctrl+S: to {}", target.display()))
            .clicked()
        {
            commands.push(SimCommand::SaveNetwork(target.clone()));
        }
        if ui.button("Save as…").clicked() {
            intents.push(LabIntent::AskForFile(FilePurpose::SaveNetwork));
        }
        if ui
            .button("Load")
            .on_hover_text(format!("from {}", target.display()))
            .clicked()
        {
            commands.push(SimCommand::LoadNetwork(target.clone()));
        }
        if ui.button("Load…").on_hover_text("Ctrl+O").clicked() {
            intents.push(LabIntent::AskForFile(FilePurpose::LoadNetwork));
        }
    });
    if ui
        .button("Forget what was learned")
        .on_hover_text("PM and the cerebellum back to their innate, pre-wired state")
        .clicked()
    {
        commands.push(SimCommand::Forget);
    }
    if let Some(p) = &view.status.network_path {
        ui.label(format!("last: {}", p.display()));
    }
    ui.separator();
    skills(ui, state, view, nets, commands);
}

/// The repertoire: each learned skill (its steps, PM nodes and the scene it came from) with *Recall*,
/// *Cue* (recognise it from its first two steps and complete it), *Rename* and *Forget*; and while a cue
/// is shown, what the imitator recognises.
fn skills(
    ui: &mut egui::Ui,
    state: &mut UiState,
    view: &SimView,
    nets: &NetworkView,
    commands: &mut Vec<SimCommand>,
) {
    let Ok((_, c, n)) = nets.cerebellum.single() else {
        return;
    };
    ui.label(egui::RichText::new("Skills").strong());
    let r = &nets.recognition;
    if r.watching || view.drive.phase == crate::plan::Phase::Recognize {
        let answer = r
            .answer
            .and_then(|(k, conf)| c.skills.get(k).map(|s| (s.name.clone(), conf)));
        ui.label(match answer {
            Some((name, conf)) => format!(
                "recognising: `{name}` (confidence {conf:.2}, after {} postures)",
                r.decided_after.unwrap_or(r.seen)
            ),
            None => format!("recognising: unknown so far ({} postures seen)", r.seen),
        });
    }
    if c.skills.is_empty() {
        ui.label("none learned yet: observe a demonstration");
    }
    let in_scene = |name: &str| view.drive.skills.iter().any(|s| s.name == name);
    egui::Grid::new("skills").striped(true).show(ui, |ui| {
        for h in ["skill", "units", "PM", "from", ""] {
            ui.label(h);
        }
        ui.end_row();
        for (k, skill) in c.skills.iter().enumerate() {
            let chain = c.chain(k, n.params.theta);
            let nodes = c.nodes_of(&chain);
            let renaming = state
                .renaming
                .as_ref()
                .is_some_and(|(f, _)| *f == skill.name);
            if renaming {
                let (_, text) = state.renaming.as_mut().expect("renaming");
                let edit = ui.add(egui::TextEdit::singleline(text).desired_width(90.0));
                if edit.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter)) {
                    commands.push(SimCommand::RenameSkill {
                        from: skill.name.clone(),
                        to: text.clone(),
                    });
                    state.renaming = None;
                }
            } else {
                ui.label(
                    egui::RichText::new(&skill.name)
                        .color(crate::lab::panels::connectivity::skill_color(k)),
                );
            }
            ui.label(chain.len().to_string());
            ui.label(nodes.len().to_string());
            ui.label(&skill.learned_from);
            ui.horizontal(|ui| {
                let playable = in_scene(&skill.name);
                let why =
                    "the scene has no demonstration of it: open the scene it was learned from";
                if ui
                    .add_enabled(playable, egui::Button::new("Recall"))
                    .on_hover_text("reproduce it")
                    .on_disabled_hover_text(why)
                    .clicked()
                {
                    commands.push(SimCommand::RecallSkill {
                        skill: skill.name.clone(),
                        cycles: state.cycles,
                    });
                }
                if ui
                    .add_enabled(playable, egui::Button::new("Cue"))
                    .on_hover_text(
                        "show its first two steps: the imitator recognises and completes it",
                    )
                    .on_disabled_hover_text(why)
                    .clicked()
                {
                    commands.push(SimCommand::RecognizeSkill {
                        skill: skill.name.clone(),
                        steps: 2,
                        complete: true,
                    });
                }
                if ui.button("Rename").clicked() {
                    state.renaming = Some((skill.name.clone(), skill.name.clone()));
                }
                if ui.button("Forget").clicked() {
                    commands.push(SimCommand::ForgetSkill(skill.name.clone()));
                }
            });
            ui.end_row();
        }
    });
    // the scene's skills not learned yet can be observed from here
    let unlearned: Vec<&str> = view
        .drive
        .skills
        .iter()
        .map(|s| s.name.as_str())
        .filter(|name| c.skill_for(name).is_none())
        .collect();
    if view.drive.skills.len() > 1 && !unlearned.is_empty() {
        ui.horizontal_wrapped(|ui| {
            ui.label("observe:");
            for name in unlearned {
                if ui.button(name).clicked() {
                    commands.push(SimCommand::ObserveSkill {
                        skill: name.to_string(),
                        repetitions: state.repetitions,
                    });
                }
            }
        });
    }
}
