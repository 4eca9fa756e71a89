//! Asking for a file: a small window where the path is typed (always there: a machine may have no file
//! dialog at all — no desktop portal, no zenity — and then the native dialog silently does nothing), with
//! the desktop's own dialog one click away where there is one. A chosen path becomes a
//! [`SimCommand`]; the control module does the file-system work and reports in the status line.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use bevy::prelude::*;
use bevy::tasks::{AsyncComputeTaskPool, Task, block_on, poll_once};
use bevy_egui::egui;

use super::state::{LabIntent, UiState};
use crate::control::{ControlStatus, SimCommand};
use crate::experiment::history::HistorySeries;

/// What a file is asked for.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum FilePurpose {
    OpenScene,
    LoadNetwork,
    SaveNetwork,
    /// A CSV export of the plotted history.
    Export(HistorySeries),
    /// The lesson being taught, as a scene file.
    SaveLesson,
    /// The session so far (every command on its tick).
    SaveSession,
    /// A folder for the last demonstration and reproduction as BVH and GIF.
    ExportMotion,
}

impl FilePurpose {
    fn title(&self) -> &'static str {
        match self {
            FilePurpose::OpenScene => "Open a scene",
            FilePurpose::LoadNetwork => "Load a network",
            FilePurpose::SaveNetwork => "Save the network as",
            FilePurpose::Export(_) => "Export the plot as CSV",
            FilePurpose::SaveLesson => "Save the lesson as a scene",
            FilePurpose::SaveSession => "Save the session",
            FilePurpose::ExportMotion => "Export the motion (BVH, GIF) into the folder",
        }
    }

    fn action(&self) -> &'static str {
        match self {
            FilePurpose::OpenScene => "Open",
            FilePurpose::LoadNetwork => "Load",
            FilePurpose::SaveNetwork
            | FilePurpose::Export(_)
            | FilePurpose::SaveLesson
            | FilePurpose::SaveSession
            | FilePurpose::ExportMotion => "Save",
        }
    }

    fn saves(&self) -> bool {
        matches!(
            self,
            FilePurpose::SaveNetwork
                | FilePurpose::Export(_)
                | FilePurpose::SaveLesson
                | FilePurpose::SaveSession
                | FilePurpose::ExportMotion
        )
    }

    /// The command that does it.
    pub fn command(&self, path: PathBuf) -> SimCommand {
        match self {
            FilePurpose::OpenScene => SimCommand::OpenScene(path),
            FilePurpose::LoadNetwork => SimCommand::LoadNetwork(path),
            FilePurpose::SaveNetwork => SimCommand::SaveNetwork(path),
            FilePurpose::Export(series) => SimCommand::ExportHistory {
                path,
                series: series.clone(),
            },
            FilePurpose::SaveLesson => {
                SimCommand::Teach(crate::experiment::teaching::TeachCommand::SaveScene(path))
            }
            FilePurpose::SaveSession => SimCommand::SaveSession(path),
            FilePurpose::ExportMotion => SimCommand::ExportMotion(path),
        }
    }
}

/// The open file question, if any.
#[derive(Resource, Default)]
pub struct FileQuestion {
    pub open: Option<(FilePurpose, String)>,
    native: Option<(Task<Option<rfd::FileHandle>>, Instant)>,
    /// The window has just opened (its field takes the keyboard).
    fresh: bool,
}

/// Whether the desktop's file dialog can be shown here: rfd asks the XDG desktop portal over the
/// session D-Bus, else zenity.
pub fn native_dialog_available() -> bool {
    let dbus = std::env::var_os("DBUS_SESSION_BUS_ADDRESS").is_some_and(|v| !v.is_empty());
    let zenity = std::env::var_os("PATH")
        .is_some_and(|paths| std::env::split_paths(&paths).any(|p| p.join("zenity").is_file()));
    dbus || zenity
}

const NO_DIALOG: &str =
    "no file dialog is available here (no desktop portal, no zenity): type the path instead";

/// Turns [`LabIntent::AskForFile`] into an open question (and the native dialog, where there is one).
pub fn ask(
    mut intents: MessageReader<LabIntent>,
    mut question: ResMut<FileQuestion>,
    mut ui: ResMut<UiState>,
    status: Res<ControlStatus>,
) {
    for intent in intents.read() {
        let LabIntent::AskForFile(purpose) = intent else {
            continue;
        };
        let default = match purpose {
            FilePurpose::OpenScene => "scenes/".to_string(),
            FilePurpose::LoadNetwork => ui.network_path.clone(),
            FilePurpose::SaveNetwork => "saves/".to_string(),
            FilePurpose::Export(_) => "saves/plot.csv".to_string(),
            FilePurpose::SaveLesson => format!("scenes/{}.ron", ui.teach.skill.trim()),
            FilePurpose::SaveSession => "saves/session.ron".to_string(),
            FilePurpose::ExportMotion => "saves/motion/".to_string(),
        };
        question.open = Some((purpose.clone(), default));
        question.native = None;
        question.fresh = true;
        if native_dialog_available() {
            question.native = Some((start_native(purpose), Instant::now()));
        } else {
            ui.notify(&status, NO_DIALOG, true);
        }
    }
}

fn start_native(purpose: &FilePurpose) -> Task<Option<rfd::FileHandle>> {
    let folder = if matches!(purpose, FilePurpose::OpenScene | FilePurpose::SaveLesson) {
        "scenes"
    } else {
        "saves"
    };
    let dir = std::env::current_dir()
        .map(|d| d.join(folder))
        .unwrap_or_else(|_| PathBuf::from(folder));
    let (filter, ext): (&str, &[&str]) = match purpose {
        FilePurpose::Export(_) => ("CSV", &["csv"]),
        _ => ("RON", &["ron"]),
    };
    let dialog = rfd::AsyncFileDialog::new().set_directory(dir);
    let folder = *purpose == FilePurpose::ExportMotion;
    let dialog = if folder {
        dialog
    } else {
        dialog.add_filter(filter, ext)
    };
    let saves = purpose.saves();
    AsyncComputeTaskPool::get().spawn(async move {
        if folder {
            dialog.pick_folder().await
        } else if saves {
            dialog.save_file().await
        } else {
            dialog.pick_file().await
        }
    })
}

/// A finished native dialog answers the question; one that gives up at once had no backend.
pub fn poll_native(
    mut question: ResMut<FileQuestion>,
    mut commands: MessageWriter<SimCommand>,
    mut ui: ResMut<UiState>,
    status: Res<ControlStatus>,
) {
    let Some((task, started)) = question.native.as_mut() else {
        return;
    };
    let Some(result) = block_on(poll_once(task)) else {
        return;
    };
    let quick = started.elapsed() < Duration::from_millis(400);
    question.native = None;
    match result {
        Some(handle) => {
            if let Some((purpose, _)) = question.open.take() {
                commands.write(purpose.command(handle.path().to_path_buf()));
            }
        }
        None if quick => ui.notify(&status, NO_DIALOG, true),
        None => {}
    }
}

/// The question's window: the path, typed; the desktop's dialog where there is one.
pub fn show(
    ctx: &egui::Context,
    question: &mut FileQuestion,
    commands: &mut MessageWriter<SimCommand>,
) {
    let FileQuestion {
        open: asked,
        native: pending,
        fresh,
    } = question;
    let Some((purpose, text)) = asked.as_mut() else {
        return;
    };
    let mut open = true;
    let mut done = None;
    egui::Window::new(purpose.title())
        .open(&mut open)
        .collapsible(false)
        .resizable(false)
        .anchor(egui::Align2::CENTER_CENTER, egui::Vec2::ZERO)
        .show(ctx, |ui| {
            ui.label("Path (relative to the folder the lab was started in):");
            let field = ui.add(egui::TextEdit::singleline(text).desired_width(360.0));
            if *fresh {
                // (a window's first frame only sizes it: ask until the field has the keyboard)
                field.request_focus();
                *fresh = !field.has_focus();
            }
            let entered = field.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
            ui.horizontal(|ui| {
                if (ui.button(purpose.action()).clicked() || entered) && !text.trim().is_empty() {
                    done = Some(PathBuf::from(text.trim()));
                }
                let native = native_dialog_available();
                let browse = ui
                    .add_enabled(native && pending.is_none(), egui::Button::new("Browse…"))
                    .on_disabled_hover_text(if native {
                        "the file dialog is open"
                    } else {
                        NO_DIALOG
                    });
                if browse.clicked() {
                    *pending = Some((start_native(purpose), Instant::now()));
                }
            });
        });
    if let Some(path) = done {
        let command = purpose.command(path);
        *asked = None;
        commands.write(command);
    } else if !open {
        *asked = None;
    }
}
