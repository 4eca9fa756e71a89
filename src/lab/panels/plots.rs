//! The plots: motor neurons (imitatee dashed, imitator solid), TC cells and the attention gate with the
//! drive's phase, over the last seconds or the whole recorded history; each with its legend above it (not
//! over the data), a y range that noise at rest cannot inflate, and a CSV export.

use bevy_egui::egui;
use egui_plot::{Line, LineStyle, Plot, PlotPoints};

use crate::body::BodyModel;
use crate::experiment::history::{History, HistorySeries};
use crate::lab::dialogs::FilePurpose;
use crate::lab::state::{LabIntent, PlotChoice, color32};
use crate::lab::view::avatars::{IMITATEE_COLOR, IMITATOR_COLOR};
use crate::plan::Phase;
use crate::schedule::TICK_SECONDS;

/// Most points drawn per plotted line (a plot does not need more points than pixels).
pub const PLOT_POINTS: usize = 600;

/// The history indices a plot shows: the last `window_seconds` (following) or all of it, at most
/// [`PLOT_POINTS`] of them.
pub fn shown(len: usize, choice: &PlotChoice) -> std::iter::StepBy<std::ops::Range<usize>> {
    let range = if choice.follow {
        let n = ((choice.window_seconds / TICK_SECONDS) as usize).min(len);
        len - n..len
    } else {
        0..len
    };
    let step = range.len().div_ceil(PLOT_POINTS).max(1);
    range.step_by(step)
}

/// The colour of the k-th plotted channel.
fn channel_color(k: usize) -> egui::Color32 {
    egui::Color32::from(egui::ecolor::Hsva::new(
        k as f32 * 0.17 % 1.0,
        0.7,
        0.95,
        1.0,
    ))
}

/// The panel.
pub fn show(
    ui: &mut egui::Ui,
    choice: &mut PlotChoice,
    history: &History,
    model: &BodyModel,
    intents: &mut Vec<LabIntent>,
) {
    let muscles = model.skeleton.muscle_names();
    let cells = crate::body::pose::cell_names(&model.skeleton);
    ui.horizontal(|ui| {
        ui.heading("Plots");
        ui.checkbox(&mut choice.follow, "follow")
            .on_hover_text("off: the whole recorded history (drag and zoom to scroll back)");
        ui.add(egui::Slider::new(&mut choice.window_seconds, 2.0..=60.0).text("s shown"));
        ui.menu_button("muscles…", |ui| {
            pick(ui, &muscles, &mut choice.muscles, &mut choice.muscle_filter)
        });
        ui.menu_button("TC cells…", |ui| {
            pick(ui, &cells, &mut choice.cells, &mut choice.cell_filter)
        });
        for (label, series) in [
            ("CSV: motor", HistorySeries::Motor(choice.muscles.clone())),
            ("CSV: TC", HistorySeries::Cells(choice.cells.clone())),
            ("CSV: gate", HistorySeries::Gate),
        ] {
            if ui
                .button(label)
                .on_hover_text("export the plot's data")
                .clicked()
            {
                intents.push(LabIntent::AskForFile(FilePurpose::Export(series)));
            }
        }
    });
    let range = shown(history.len(), choice);
    let height = (ui.available_height() - 26.0).max(120.0);
    ui.columns(3, |cols| {
        motor_plot(
            &mut cols[0],
            choice,
            history,
            &muscles,
            range.clone(),
            height,
        );
        cells_plot(&mut cols[1], choice, history, &cells, range.clone(), height);
        gate_plot(&mut cols[2], history, range, height);
    });
}

/// A searchable checklist of channels.
fn pick(ui: &mut egui::Ui, names: &[String], chosen: &mut Vec<usize>, filter: &mut String) {
    ui.add(egui::TextEdit::singleline(filter).hint_text("filter"));
    egui::ScrollArea::vertical()
        .max_height(300.0)
        .show(ui, |ui| {
            for (i, n) in names.iter().enumerate() {
                if !filter.is_empty() && !n.contains(filter.as_str()) {
                    continue;
                }
                let mut on = chosen.contains(&i);
                if ui.checkbox(&mut on, n).changed() {
                    if on {
                        chosen.push(i);
                    } else {
                        chosen.retain(|&m| m != i);
                    }
                }
            }
        });
}

/// The legend: one coloured name per line, in a row above the plot.
fn legend(ui: &mut egui::Ui, entries: &[(String, egui::Color32)]) {
    egui::ScrollArea::horizontal()
        .id_salt(ui.next_auto_id())
        .max_height(16.0)
        .show(ui, |ui| {
            ui.horizontal(|ui| {
                for (name, color) in entries {
                    ui.label(
                        egui::RichText::new(format!("— {name}"))
                            .small()
                            .color(*color),
                    );
                }
            });
        });
}

type Range = std::iter::StepBy<std::ops::Range<usize>>;

fn series(range: &Range, history: &History, value: impl Fn(usize) -> f64) -> PlotPoints<'static> {
    let t = |k: usize| history.ticks[k] as f64 * TICK_SECONDS;
    PlotPoints::from(range.clone().map(|k| [t(k), value(k)]).collect::<Vec<_>>())
}

fn at(rows: &std::collections::VecDeque<Vec<f32>>, k: usize, i: usize) -> f64 {
    rows.get(k).and_then(|r| r.get(i)).copied().unwrap_or(0.0) as f64
}

fn motor_plot(
    ui: &mut egui::Ui,
    choice: &PlotChoice,
    h: &History,
    names: &[String],
    range: Range,
    height: f32,
) {
    let entries: Vec<_> = choice
        .muscles
        .iter()
        .enumerate()
        .map(|(c, &m)| (names.get(m).cloned().unwrap_or_default(), channel_color(c)))
        .collect();
    legend(ui, &entries);
    Plot::new("motor")
        .height(height)
        .include_y(0.0)
        .include_y(1.0)
        .show(ui, |p| {
            for (c, &m) in choice.muscles.iter().enumerate() {
                let color = channel_color(c);
                let name = names.get(m).cloned().unwrap_or_default();
                p.line(
                    Line::new(
                        format!("{name} (imitatee)"),
                        series(&range, h, |k| at(&h.motor[0], k, m)),
                    )
                    .color(color)
                    .style(LineStyle::dashed_dense()),
                );
                p.line(
                    Line::new(
                        format!("{name} (imitator)"),
                        series(&range, h, |k| at(&h.motor[1], k, m)),
                    )
                    .color(color)
                    .width(2.0),
                );
            }
        });
}

/// TC cells run from 0 to 1; the axis shows at least [0, 0.25] so that cells at rest stay flat.
fn cells_plot(
    ui: &mut egui::Ui,
    choice: &PlotChoice,
    h: &History,
    names: &[String],
    range: Range,
    height: f32,
) {
    let entries: Vec<_> = choice
        .cells
        .iter()
        .enumerate()
        .map(|(c, &i)| (names.get(i).cloned().unwrap_or_default(), channel_color(c)))
        .collect();
    legend(ui, &entries);
    Plot::new("cells")
        .height(height)
        .include_y(0.0)
        .include_y(0.25)
        .show(ui, |p| {
            for (c, &i) in choice.cells.iter().enumerate() {
                let name = names.get(i).cloned().unwrap_or_default();
                p.line(
                    Line::new(name, series(&range, h, |k| at(&h.tc_cells, k, i)))
                        .color(channel_color(c)),
                );
            }
        });
}

fn gate_plot(ui: &mut egui::Ui, h: &History, range: Range, height: f32) {
    legend(
        ui,
        &[
            ("attention gate".into(), color32(IMITATEE_COLOR)),
            (
                "phase: idle 0, rest ¼, observe ½, reproduce ¾, recognise 1".into(),
                color32(IMITATOR_COLOR),
            ),
        ],
    );
    Plot::new("gate")
        .height(height)
        .include_y(0.0)
        .include_y(1.1)
        .show(ui, |p| {
            let gate = series(&range, h, |k| {
                f64::from(u8::from(h.gate.get(k).copied().unwrap_or(false)))
            });
            p.line(Line::new("attention gate", gate).color(color32(IMITATEE_COLOR)));
            let phase = series(&range, h, |k| match h.phase.get(k) {
                Some(Phase::Observe) => 0.5,
                Some(Phase::Reproduce) => 0.75,
                Some(Phase::Recognize) => 1.0,
                Some(Phase::Rest) => 0.25,
                _ => 0.0,
            });
            p.line(Line::new("phase", phase).color(color32(IMITATOR_COLOR)));
        });
}
