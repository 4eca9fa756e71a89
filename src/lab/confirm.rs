//! Unsaved teaching work is not silently replaced: opening a scene, loading a network or quitting while
//! the lesson has edits not kept in a file asks first (a small window: go on, or cancel). The question
//! holds the commands until answered; nothing of the simulation changes meanwhile.

use bevy::app::AppExit;
use bevy::prelude::*;
use bevy::window::WindowCloseRequested;
use bevy_egui::egui;

use crate::control::SimCommand;
use crate::experiment::teaching::Teaching;

/// What waits for the teacher's answer.
#[derive(Clone, Debug, PartialEq)]
pub enum Pending {
    Commands(Vec<SimCommand>),
    Quit,
}

/// The open question: its text and what follows a yes.
#[derive(Resource, Debug, Default)]
pub struct Confirm {
    pub open: Option<(String, Pending)>,
    /// Commands the teacher agreed to: let through once.
    pub agreed: Vec<SimCommand>,
}

/// Whether a command would replace the teacher's work.
fn replaces_work(c: &SimCommand) -> bool {
    matches!(c, SimCommand::OpenScene(_) | SimCommand::LoadNetwork(_))
}

/// Before the commands are applied: hold back those that would replace unsaved work.
pub fn hold_back(
    mut messages: ResMut<Messages<SimCommand>>,
    teaching: Res<Teaching>,
    mut confirm: ResMut<Confirm>,
) {
    if !teaching.unsaved || messages.is_empty() {
        confirm.agreed.clear();
        return;
    }
    let all: Vec<SimCommand> = messages.drain().collect();
    let mut held = Vec::new();
    for c in all {
        if let Some(i) = confirm.agreed.iter().position(|a| *a == c) {
            confirm.agreed.remove(i);
            messages.write(c);
        } else if replaces_work(&c) {
            held.push(c);
        } else {
            messages.write(c);
        }
    }
    if !held.is_empty() && confirm.open.is_none() {
        confirm.open = Some((
            "The lesson has changes not saved as a scene. Go on and replace the scene or network \
             (the keyframes and the recording stay in the Teach panel)?"
                .into(),
            Pending::Commands(held),
        ));
    }
}

/// The window's close button: ask when work is unsaved, else quit.
pub fn on_close(
    mut requests: MessageReader<WindowCloseRequested>,
    teaching: Res<Teaching>,
    mut confirm: ResMut<Confirm>,
    mut exit: MessageWriter<AppExit>,
) {
    if requests.read().count() == 0 {
        return;
    }
    if teaching.unsaved {
        confirm.open = Some((
            "The lesson has changes not saved as a scene. Quit anyway?".into(),
            Pending::Quit,
        ));
    } else {
        exit.write(AppExit::Success);
    }
}

/// The question's window.
pub fn show(
    ctx: &egui::Context,
    confirm: &mut Confirm,
    commands: &mut Vec<SimCommand>,
    quit: &mut bool,
) {
    let Some((text, pending)) = confirm.open.clone() else {
        return;
    };
    let mut answer = None;
    egui::Window::new("Unsaved lesson")
        .collapsible(false)
        .resizable(false)
        .anchor(egui::Align2::CENTER_CENTER, egui::Vec2::ZERO)
        .show(ctx, |ui| {
            ui.label(text);
            ui.horizontal(|ui| {
                if ui.button("Go on").clicked() {
                    answer = Some(true);
                }
                if ui.button("Cancel").clicked() {
                    answer = Some(false);
                }
            });
        });
    match answer {
        Some(true) => {
            confirm.open = None;
            match pending {
                Pending::Commands(c) => {
                    confirm.agreed.extend(c.iter().cloned());
                    commands.extend(c);
                }
                Pending::Quit => *quit = true,
            }
        }
        Some(false) => confirm.open = None,
        None => {}
    }
}
