//! The help window: the keyboard shortcuts and the mouse.

use bevy_egui::egui;

use crate::lab::input::SHORTCUTS;

/// The window, while `open`.
pub fn show(ctx: &egui::Context, open: &mut bool) {
    if !*open {
        return;
    }
    egui::Window::new("Help")
        .open(open)
        .resizable(false)
        .show(ctx, |ui| {
            egui::Grid::new("keys").show(ui, |ui| {
                for (key, what) in SHORTCUTS {
                    ui.monospace(*key);
                    ui.label(*what);
                    ui.end_row();
                }
            });
        });
}
