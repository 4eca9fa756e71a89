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
    let Some((text, _)) = confirm.open.clone() else {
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
    if let Some(yes) = answer {
        reply(confirm, yes, commands, quit);
    }
}

/// The teacher's answer: a yes lets the held commands through (once) or quits; a no drops them.
pub fn reply(confirm: &mut Confirm, yes: bool, commands: &mut Vec<SimCommand>, quit: &mut bool) {
    let Some((_, pending)) = confirm.open.take() else {
        return;
    };
    if yes {
        match pending {
            Pending::Commands(c) => {
                confirm.agreed.extend(c.iter().cloned());
                commands.extend(c);
            }
            Pending::Quit => *quit = true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn app(unsaved: bool) -> App {
        let mut app = App::new();
        app.add_message::<SimCommand>()
            .add_message::<WindowCloseRequested>()
            .add_message::<AppExit>()
            .init_resource::<Teaching>()
            .init_resource::<Confirm>()
            .add_systems(Update, (hold_back, on_close));
        app.world_mut().resource_mut::<Teaching>().unsaved = unsaved;
        app
    }

    /// The commands that got through this update.
    fn through(app: &mut App) -> Vec<SimCommand> {
        app.world_mut()
            .resource_mut::<Messages<SimCommand>>()
            .drain()
            .collect()
    }

    fn send(app: &mut App, commands: Vec<SimCommand>) -> Vec<SimCommand> {
        for c in commands {
            app.world_mut().write_message(c);
        }
        app.update();
        through(app)
    }

    #[test]
    fn unsaved_work_holds_back_what_would_replace_it_until_the_teacher_agrees() {
        let open = SimCommand::OpenScene("scenes/sequence3.ron".into());
        let load = SimCommand::LoadNetwork("saves/a.ron".into());
        let mut app = app(true);
        // held: the scene and the network; the rest goes on
        let got = send(&mut app, vec![open.clone(), SimCommand::Stop, load.clone()]);
        assert_eq!(got, vec![SimCommand::Stop]);
        let pending = app.world().resource::<Confirm>().open.clone();
        assert_eq!(
            pending.map(|p| p.1),
            Some(Pending::Commands(vec![open.clone(), load.clone()]))
        );
        // "Cancel": nothing happens, the work stays
        let (mut commands, mut quit) = (Vec::new(), false);
        reply(
            &mut app.world_mut().resource_mut::<Confirm>(),
            false,
            &mut commands,
            &mut quit,
        );
        assert!(commands.is_empty() && !quit);
        assert!(app.world().resource::<Confirm>().open.is_none());
        // asked again, "Go on": the held commands are sent and pass, once
        send(&mut app, vec![open.clone()]);
        reply(
            &mut app.world_mut().resource_mut::<Confirm>(),
            true,
            &mut commands,
            &mut quit,
        );
        assert_eq!(commands, vec![open.clone()]);
        assert_eq!(send(&mut app, commands.clone()), vec![open.clone()]);
        assert!(app.world().resource::<Confirm>().open.is_none());
        assert!(
            send(&mut app, vec![open.clone()]).is_empty(),
            "agreeing once is not agreeing forever"
        );
        // saved work: nothing is asked
        let mut saved = self::app(false);
        assert_eq!(send(&mut saved, vec![open.clone()]), vec![open]);
        assert!(saved.world().resource::<Confirm>().open.is_none());
    }

    #[test]
    fn closing_the_window_with_unsaved_work_asks_first() {
        let close = WindowCloseRequested {
            window: Entity::PLACEHOLDER,
        };
        let exits = |app: &mut App| {
            app.world_mut()
                .resource_mut::<Messages<AppExit>>()
                .drain()
                .count()
        };
        let mut app = app(true);
        app.world_mut().write_message(close.clone());
        app.update();
        assert_eq!(exits(&mut app), 0, "not quit behind the teacher's back");
        let open = app.world().resource::<Confirm>().open.clone();
        assert_eq!(open.map(|p| p.1), Some(Pending::Quit));
        let (mut commands, mut quit) = (Vec::new(), false);
        reply(
            &mut app.world_mut().resource_mut::<Confirm>(),
            true,
            &mut commands,
            &mut quit,
        );
        assert!(quit);
        let mut saved = self::app(false);
        saved.world_mut().write_message(close);
        saved.update();
        assert_eq!(exits(&mut saved), 1);
    }
}
