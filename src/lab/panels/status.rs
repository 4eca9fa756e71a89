//! The status bar (always visible, at the window's foot: the latest message, an error in red, and the
//! frame rate) and the log of recent messages.

use bevy_egui::egui;

use crate::control::ControlStatus;
use crate::lab::state::{ERROR_COLOR, UiState};

/// The latest message: the lab's own notice if it is newer than the simulation's last line.
pub fn latest<'a>(state: &'a UiState, status: &'a ControlStatus) -> Option<(&'a str, bool)> {
    match (&state.notice, status.log.back()) {
        (Some(n), _) if n.after >= status.posted => Some((n.text.as_str(), n.error)),
        (_, Some(line)) => Some((line.text.as_str(), line.error)),
        (Some(n), None) => Some((n.text.as_str(), n.error)),
        (None, None) => None,
    }
}

/// The bar.
pub fn bar(ui: &mut egui::Ui, state: &UiState, status: &ControlStatus) {
    ui.horizontal(|ui| {
        ui.label(format!("{:.0} fps", state.fps))
            .on_hover_text("frames per second the lab draws");
        ui.separator();
        match latest(state, status) {
            Some((text, true)) => {
                ui.colored_label(ERROR_COLOR, text);
            }
            Some((text, false)) => {
                ui.label(text);
            }
            None => {
                ui.weak("ready");
            }
        }
    });
}

/// The log: the last lines, newest first.
pub fn log(ui: &mut egui::Ui, status: &ControlStatus) {
    for line in status.log.iter().rev().take(8) {
        if line.error {
            ui.colored_label(ERROR_COLOR, &line.text);
        } else {
            ui.label(&line.text);
        }
    }
}
