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
}
