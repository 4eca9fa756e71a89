//! Every parameter as a slider over its valid range (the one table, [`crate::params::PARAMETERS`]),
//! grouped; changes apply live; reset to the paper's values. Parameters that change the meaning of
//! what is already learned say so.

use bevy_egui::egui;

use crate::control::SimCommand;
use crate::params::{CHOICES, PARAMETERS, Params};

/// The panel.
pub fn show(ui: &mut egui::Ui, params: &Params, commands: &mut Vec<SimCommand>) {
    let mut group = "";
    for spec in PARAMETERS {
        if spec.group != group {
            group = spec.group;
            ui.label(egui::RichText::new(group).italics());
        }
        let mut v = params.get(spec.name).unwrap_or(spec.default);
        // a parameter with named choices is a row of buttons, not a slider
        if let Some((_, choices)) = CHOICES.iter().find(|(n, _)| *n == spec.name) {
            ui.horizontal(|ui| {
                ui.label(spec.name).on_hover_text(spec.doc);
                for &(word, value) in choices.iter() {
                    if ui.selectable_label(v == value, word).clicked() && v != value {
                        commands.push(SimCommand::SetParameter {
                            name: spec.name.to_string(),
                            value,
                        });
                    }
                }
            });
            continue;
        }
        let log = spec.min > 0.0 && spec.max / spec.min > 100.0;
        let mut slider = egui::Slider::new(&mut v, spec.min..=spec.max)
            .logarithmic(log)
            .text(spec.name)
            .clamping(egui::SliderClamping::Always);
        if !spec.unit.is_empty() {
            slider = slider.suffix(format!(" {}", spec.unit));
        }
        let mut hover = spec.doc.to_string();
        if spec.reinterprets_learning {
            hover.push_str(
                "\nChanging it changes what the learned τ and w mean: it applies to new learning.",
            );
        }
        if ui.add(slider).on_hover_text(hover).changed() && v.is_finite() {
            // the value is sent as set; the simulation checks it against the same range
            commands.push(SimCommand::SetParameter {
                name: spec.name.to_string(),
                value: v,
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
        commands.push(SimCommand::ResetParameters);
    }
}
