//! *Teach*: pose the imitatee (every DOF as a slider in degrees, grouped by limb, with a mirror toggle
//! and rest per limb), keep keyframes with the primitives toggled, record live, show, teach and
//! reproduce the lesson as a named skill, compare (the last reproduction's measures, the ghost), and
//! keep the lesson as a scene. The timeline under the 3D view ([`timeline`]) places the keyframes.
//! Every widget sends a [`TeachCommand`]; the panel changes nothing itself.

use bevy_egui::egui;

use crate::body::BodyModel;
use crate::body::primitives::PRIMITIVES;
use crate::control::SimCommand;
use crate::experiment::metrics::criteria;
use crate::experiment::teaching::judge::Judgement;
use crate::experiment::teaching::lesson::intervals;
use crate::experiment::teaching::limbs::{LIMBS, Limb};
use crate::experiment::teaching::{Source, TeachCommand, Teaching};
use crate::lab::dialogs::FilePurpose;
use crate::lab::state::{ERROR_COLOR, LabIntent, UiState};
use crate::params::Params;
use crate::plan::{Drive, Phase};

/// The panel's own choices.
#[derive(Clone, Debug)]
pub struct TeachUi {
    pub skill: String,
    pub repetitions: u32,
    /// The ghost of the demonstration over the imitator while it reproduces.
    pub ghost: bool,
}

impl Default for TeachUi {
    fn default() -> Self {
        Self {
            skill: "wave".into(),
            repetitions: 3,
            ghost: true,
        }
    }
}

fn teach(commands: &mut Vec<SimCommand>, c: TeachCommand) {
    commands.push(SimCommand::Teach(c));
}

/// What the panel reads.
pub struct TeachView<'a> {
    pub teaching: &'a Teaching,
    pub judgement: &'a Judgement,
    pub model: &'a BodyModel,
    pub drive: &'a Drive,
    pub params: &'a Params,
}

/// The panel.
pub fn show(
    ui: &mut egui::Ui,
    state: &mut UiState,
    view: &TeachView,
    commands: &mut Vec<SimCommand>,
    intents: &mut Vec<LabIntent>,
) {
    let t = view.teaching;
    pose_rows(ui, t, view.drive, commands);
    egui::CollapsingHeader::new("Pose by limb")
        .default_open(false)
        .show(ui, |ui| sliders(ui, t, view.model, commands));
    ui.separator();
    keyframe_rows(ui, t, view.params, commands);
    ui.separator();
    record_rows(ui, t, commands);
    ui.separator();
    lesson_rows(ui, state, t, view.drive, commands, intents);
    ui.separator();
    compare_rows(ui, state, view.judgement);
}

fn pose_rows(ui: &mut egui::Ui, t: &Teaching, drive: &Drive, commands: &mut Vec<SimCommand>) {
    ui.horizontal(|ui| {
        let posing = drive.phase == Phase::Pose;
        if ui
            .add_enabled(!posing, egui::Button::new("Pose"))
            .on_hover_text("the imitatee takes the pose below and holds it (the drive stops)")
            .clicked()
        {
            teach(commands, TeachCommand::Pose);
        }
        let mut mirror = t.mirror;
        if ui
            .checkbox(&mut mirror, "mirror L ↔ R")
            .on_hover_text("a DOF set on one side is set on the other")
            .changed()
        {
            teach(commands, TeachCommand::SetMirror(mirror));
        }
        if ui.button("Rest").on_hover_text("the whole body").clicked() {
            teach(commands, TeachCommand::Rest(None));
        }
        if ui
            .add_enabled(t.can_undo(), egui::Button::new("⟲"))
            .on_hover_text("undo (Ctrl+Z)")
            .clicked()
        {
            teach(commands, TeachCommand::Undo);
        }
        if ui
            .add_enabled(t.can_redo(), egui::Button::new("⟳"))
            .on_hover_text("redo (Ctrl+Shift+Z)")
            .clicked()
        {
            teach(commands, TeachCommand::Redo);
        }
    });
    ui.add(
        egui::Label::new(
            egui::RichText::new(
                "or drag a hand, foot, elbow, knee or the head in the 3D view; the wheel over it turns its twist",
            )
            .small()
            .weak(),
        )
        .wrap(),
    );
}

fn sliders(ui: &mut egui::Ui, t: &Teaching, model: &BodyModel, commands: &mut Vec<SimCommand>) {
    let sk = &model.skeleton;
    for limb in LIMBS {
        egui::CollapsingHeader::new(limb.name())
            .id_salt(("limb", limb.name()))
            .default_open(matches!(limb, Limb::LeftArm))
            .show(ui, |ui| {
                if ui
                    .small_button(format!("rest the {}", limb.name()))
                    .clicked()
                {
                    teach(commands, TeachCommand::Rest(Some(limb)));
                }
                for d in limb.dofs(sk) {
                    let dof = &sk.dofs[d];
                    let mut deg = t.pose.get(d).copied().unwrap_or(0.0).to_degrees();
                    let slider =
                        egui::Slider::new(&mut deg, dof.min.to_degrees()..=dof.max.to_degrees())
                            .text(dof.name.split_once('_').map_or(
                                dof.name.as_str(),
                                |(side, rest)| {
                                    if side == "left" || side == "right" {
                                        rest
                                    } else {
                                        dof.name.as_str()
                                    }
                                },
                            ))
                            .suffix("°")
                            .fixed_decimals(0);
                    if ui.add(slider).changed() {
                        teach(
                            commands,
                            TeachCommand::SetAngle {
                                dof: dof.name.clone(),
                                degrees: deg,
                            },
                        );
                    }
                }
            });
    }
}

fn keyframe_rows(ui: &mut egui::Ui, t: &Teaching, params: &Params, commands: &mut Vec<SimCommand>) {
    let toggled = if t.primitives.is_empty() {
        "none".to_string()
    } else {
        t.primitives.join(", ")
    };
    egui::CollapsingHeader::new(format!("Primitives: {toggled}"))
        .id_salt("primitives")
        .default_open(false)
        .show(ui, |ui| {
            egui::Grid::new("primitives").num_columns(2).show(ui, |ui| {
                for (k, p) in PRIMITIVES.iter().enumerate() {
                    let mut on = t.primitives.iter().any(|x| x == p);
                    if ui.checkbox(&mut on, *p).changed() {
                        teach(commands, TeachCommand::TogglePrimitive(p.to_string()));
                    }
                    if k % 2 == 1 {
                        ui.end_row();
                    }
                }
            });
        });
    ui.horizontal(|ui| {
        if ui
            .button("Add keyframe")
            .on_hover_text(
                "the pose (and the primitives toggled) one second after the last keyframe",
            )
            .clicked()
        {
            teach(
                commands,
                TeachCommand::AddKeyframe {
                    at: None,
                    label: String::new(),
                },
            );
        }
        if ui
            .add_enabled(!t.lesson.keyframes.is_empty(), egui::Button::new("Clear"))
            .clicked()
        {
            teach(commands, TeachCommand::ClearLesson);
        }
        let (lo, hi) = intervals(params);
        ui.label(egui::RichText::new(format!("steps {lo:.2}–{hi:.1} s apart")).weak());
    });
    let problems = t.lesson.interval_problems(params);
    egui::Grid::new("keyframes")
        .num_columns(4)
        .striped(true)
        .show(ui, |ui| {
            for (i, k) in t.lesson.keyframes.iter().enumerate() {
                let selected = t.selected == Some(i);
                if ui
                    .selectable_label(selected, format!("{}", i + 1))
                    .on_hover_text("select to re-pose it (the sliders and drags change it)")
                    .clicked()
                {
                    teach(
                        commands,
                        TeachCommand::SelectKeyframe(if selected { None } else { Some(i) }),
                    );
                }
                let mut at = k.at;
                if ui
                    .add(
                        egui::DragValue::new(&mut at)
                            .speed(0.01)
                            .suffix(" s")
                            .fixed_decimals(2),
                    )
                    .changed()
                {
                    teach(commands, TeachCommand::MoveKeyframe { index: i, at });
                }
                let mut label = k.label.clone();
                if ui
                    .add(
                        egui::TextEdit::singleline(&mut label)
                            .desired_width(90.0)
                            .hint_text("label"),
                    )
                    .changed()
                {
                    teach(commands, TeachCommand::LabelKeyframe { index: i, label });
                }
                ui.horizontal(|ui| {
                    if ui.small_button("x").on_hover_text("delete").clicked() {
                        teach(commands, TeachCommand::DeleteKeyframe(i));
                    }
                    if !k.primitives.is_empty() {
                        ui.label(egui::RichText::new(k.primitives.join(" ")).small());
                    }
                    if let Some((_, _, why)) = problems.iter().find(|p| p.0 == i) {
                        ui.colored_label(ERROR_COLOR, "⚠").on_hover_text(why);
                    }
                });
                ui.end_row();
            }
        });
    if !t.lesson.keyframes.is_empty() {
        ui.horizontal(|ui| {
            ui.label("repetition");
            let mut custom = t.lesson.repetition_seconds.is_some();
            let mut seconds = t.lesson.repetition();
            if ui.checkbox(&mut custom, "").changed() {
                teach(
                    commands,
                    TeachCommand::SetRepetition(custom.then_some(seconds)),
                );
            }
            if ui
                .add_enabled(
                    custom,
                    egui::DragValue::new(&mut seconds)
                        .speed(0.05)
                        .suffix(" s")
                        .fixed_decimals(2),
                )
                .changed()
            {
                teach(commands, TeachCommand::SetRepetition(Some(seconds)));
            }
            if !custom {
                ui.label(egui::RichText::new("(last keyframe + 1 s)").weak());
            }
        });
    }
}

fn record_rows(ui: &mut egui::Ui, t: &Teaching, commands: &mut Vec<SimCommand>) {
    ui.horizontal(|ui| {
        let mut on = t.recording;
        let text = if on { "⏺ Recording" } else { "⏺ Record" };
        if ui
            .toggle_value(&mut on, text)
            .on_hover_text("sample the imitatee every tick while you move it (at most 60 s)")
            .changed()
        {
            teach(commands, TeachCommand::Record(on));
        }
        if !t.take.frames.is_empty() {
            ui.label(format!("{:.1} s", t.take.seconds()));
            if ui
                .add_enabled(!t.recording, egui::Button::new("To keyframes"))
                .on_hover_text("keyframes at the recording's pauses and reversals")
                .clicked()
            {
                teach(commands, TeachCommand::RecordingToKeyframes);
            }
        }
    });
}

fn lesson_rows(
    ui: &mut egui::Ui,
    state: &mut UiState,
    t: &Teaching,
    drive: &Drive,
    commands: &mut Vec<SimCommand>,
    intents: &mut Vec<LabIntent>,
) {
    let what = match t.source {
        Source::Keyframes => format!("the {} keyframes", t.lesson.keyframes.len()),
        Source::Recording => format!("the recording ({:.1} s)", t.take.seconds()),
    };
    ui.label(format!("teaches {what}"));
    ui.horizontal(|ui| {
        ui.label("skill");
        ui.add(egui::TextEdit::singleline(&mut state.teach.skill).desired_width(110.0));
        ui.add(
            egui::DragValue::new(&mut state.teach.repetitions)
                .range(1..=100)
                .suffix(" ×"),
        );
    });
    let skill = state.teach.skill.trim().to_string();
    let learned = drive.skills.iter().any(|s| s.name == skill);
    ui.horizontal(|ui| {
        if ui
            .button("Show")
            .on_hover_text("the imitatee performs it once; the imitator watches, learning off")
            .clicked()
        {
            teach(
                commands,
                TeachCommand::Show {
                    skill: skill.clone(),
                },
            );
        }
        if ui
            .button("Teach")
            .on_hover_text(
                "the imitator observes it and learns it as this skill (adds to what it knows)",
            )
            .clicked()
        {
            teach(
                commands,
                TeachCommand::Teach {
                    skill: skill.clone(),
                    repetitions: state.teach.repetitions,
                },
            );
        }
        if ui
            .add_enabled(learned, egui::Button::new("Reproduce"))
            .clicked()
        {
            commands.push(SimCommand::RecallSkill {
                skill: skill.clone(),
                cycles: 1,
            });
        }
        if ui
            .button("Save as scene…")
            .on_hover_text("the lesson as a scene file that `mimesis run` teaches from scratch")
            .clicked()
        {
            intents.push(LabIntent::AskForFile(FilePurpose::SaveLesson));
        }
    });
    ui.horizontal(|ui| {
        if ui
            .button("Save session…")
            .on_hover_text("every command since the lab started, on its tick: `mimesis run --session` replays and grades it")
            .clicked()
        {
            intents.push(LabIntent::AskForFile(FilePurpose::SaveSession));
        }
        if ui
            .button("Export motion…")
            .on_hover_text("the last measured demonstration and reproduction into a folder: demonstration.bvh, reproduction.bvh (Blender reads them) and imitation.gif")
            .clicked()
        {
            intents.push(LabIntent::AskForFile(FilePurpose::ExportMotion));
        }
    });
    if t.unsaved {
        ui.label(
            egui::RichText::new("the lesson is not saved")
                .small()
                .weak(),
        );
    }
}

fn compare_rows(ui: &mut egui::Ui, state: &mut UiState, judgement: &Judgement) {
    ui.checkbox(
        &mut state.teach.ghost,
        "ghost of the demonstration over the imitator",
    );
    let Some((skill, m, _)) = &judgement.last else {
        ui.label(egui::RichText::new("no reproduction yet").weak());
        return;
    };
    let c = criteria::criteria(m);
    let met = criteria::all_met(&c);
    ui.label(format!("last reproduction of `{skill}`:"));
    let f = |v: Option<f64>, unit: &str| v.map_or("–".into(), |v| format!("{v:.3}{unit}"));
    egui::Grid::new("compare").num_columns(2).show(ui, |ui| {
        for (name, value) in [
            (
                "steps",
                format!(
                    "{} of {}{}",
                    m.steps_reproduced,
                    m.steps_demonstrated,
                    if m.steps_extra > 0 {
                        format!(" (+{} extra)", m.steps_extra)
                    } else {
                        String::new()
                    }
                ),
            ),
            ("order", format!("{:.2}", m.order_correct)),
            ("timing error", f(m.onset_timing_error, "")),
            ("posture RMSE", f(m.posture_rmse_deg, "°")),
            ("motor correlation", f(m.motor_correlation, "")),
            ("trajectory RMSE", f(m.trajectory_rmse_deg, "°")),
        ] {
            ui.label(name);
            ui.label(value);
            ui.end_row();
        }
    });
    if met {
        ui.label("all criteria met");
    } else {
        let failed: Vec<&str> = c
            .iter()
            .filter(|x| !x.met)
            .map(|x| x.name.as_str())
            .collect();
        ui.colored_label(ERROR_COLOR, format!("not met: {}", failed.join(", ")));
    }
}

/// The timeline under the 3D view: one repetition of the lesson, its keyframes as markers (drag to
/// retime, click to select, right-click to delete), and after each the interval the model can learn
/// the next step in (green).
pub fn timeline(
    ui: &mut egui::Ui,
    t: &Teaching,
    params: &Params,
    playing: Option<f64>,
    commands: &mut Vec<SimCommand>,
) {
    let length = t.lesson.repetition().max(1.0);
    let (rect, _) =
        ui.allocate_exact_size(egui::vec2(ui.available_width(), 38.0), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    let margin = 12.0;
    let x_of = |s: f64| rect.left() + margin + (s / length) as f32 * (rect.width() - 2.0 * margin);
    let s_of =
        |x: f32| ((x - rect.left() - margin) / (rect.width() - 2.0 * margin)) as f64 * length;
    let mid = rect.center().y;
    let visuals = ui.visuals().clone();
    painter.rect_filled(rect, 3.0, visuals.extreme_bg_color);
    let (lo, hi) = intervals(params);
    let allowed = egui::Color32::from_rgba_unmultiplied(90, 180, 90, 50);
    for k in &t.lesson.keyframes {
        let a = x_of((k.at + lo).min(length));
        let b = x_of((k.at + hi).min(length));
        if b > a {
            painter.rect_filled(
                egui::Rect::from_x_y_ranges(a..=b, (mid - 6.0)..=(mid + 6.0)),
                2.0,
                allowed,
            );
        }
    }
    painter.line_segment(
        [egui::pos2(x_of(0.0), mid), egui::pos2(x_of(length), mid)],
        visuals.widgets.noninteractive.fg_stroke,
    );
    for s in 0..=(length.floor() as usize) {
        let x = x_of(s as f64);
        painter.line_segment(
            [egui::pos2(x, mid + 8.0), egui::pos2(x, mid + 12.0)],
            visuals.widgets.noninteractive.fg_stroke,
        );
        painter.text(
            egui::pos2(x, rect.bottom() - 1.0),
            egui::Align2::CENTER_BOTTOM,
            format!("{s}"),
            egui::FontId::proportional(9.0),
            visuals.weak_text_color(),
        );
    }
    if let Some(p) = playing {
        let x = x_of(p.min(length));
        painter.line_segment(
            [egui::pos2(x, rect.top()), egui::pos2(x, rect.bottom())],
            egui::Stroke::new(1.5, egui::Color32::from_rgb(240, 200, 60)),
        );
    }
    for (i, k) in t.lesson.keyframes.iter().enumerate() {
        let centre = egui::pos2(x_of(k.at), mid);
        let id = ui.id().with(("keyframe", i));
        let response = ui.interact(
            egui::Rect::from_center_size(centre, egui::vec2(14.0, 22.0)),
            id,
            egui::Sense::click_and_drag(),
        );
        let selected = t.selected == Some(i);
        let fill = if selected {
            visuals.selection.bg_fill
        } else if response.hovered() {
            visuals.widgets.hovered.fg_stroke.color
        } else {
            visuals.widgets.inactive.fg_stroke.color
        };
        painter.circle_filled(centre, if selected { 7.0 } else { 5.5 }, fill);
        if !k.label.is_empty() {
            painter.text(
                egui::pos2(centre.x, rect.top() + 1.0),
                egui::Align2::CENTER_TOP,
                &k.label,
                egui::FontId::proportional(9.0),
                visuals.text_color(),
            );
        }
        if response.dragged()
            && let Some(p) = response.interact_pointer_pos()
        {
            teach(
                commands,
                TeachCommand::MoveKeyframe {
                    index: i,
                    at: s_of(p.x),
                },
            );
        } else if response.clicked() {
            teach(
                commands,
                TeachCommand::SelectKeyframe(if selected { None } else { Some(i) }),
            );
        }
        response
            .on_hover_text(format!(
                "keyframe {} at {:.2} s{}",
                i + 1,
                k.at,
                if k.label.is_empty() {
                    String::new()
                } else {
                    format!(": {}", k.label)
                }
            ))
            .context_menu(|ui| {
                if ui.button("Delete").clicked() {
                    teach(commands, TeachCommand::DeleteKeyframe(i));
                    ui.close();
                }
            });
    }
}
