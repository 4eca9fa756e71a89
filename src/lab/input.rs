//! Keyboard shortcuts: keys become intents — [`SimCommand`]s for the simulation, [`LabIntent`]s for the
//! lab itself — and nothing else happens here. Keys typed into a text field are egui's.

use bevy::prelude::*;
use bevy_egui::input::egui_wants_any_keyboard_input;

use super::dialogs::FilePurpose;
use super::state::{LabIntent, UiState};
use crate::control::SimCommand;
use crate::experiment::stage::CurrentScene;

/// The shortcuts, as the help window lists them.
pub const SHORTCUTS: &[(&str, &str)] = &[
    ("Space", "pause / resume"),
    ("S", "step (the repeat count of the Drive panel, in ticks)"),
    ("O", "observe the demonstration"),
    ("R", "reproduce what was learned"),
    ("Ctrl+S", "save the network (the path in the Network panel)"),
    ("Ctrl+O", "load a network"),
    (
        "Ctrl+Z / Ctrl+Shift+Z",
        "undo / redo a teaching edit (pose, keyframes)",
    ),
    ("F or Home", "frame both avatars in the 3D view"),
    ("H, F1 or ?", "this help"),
    ("left drag (3D view)", "orbit the camera"),
    ("right drag / shift + left drag", "pan"),
    ("wheel (3D view)", "zoom"),
];

/// Adds the shortcut system.
pub fn plugin(app: &mut App) {
    app.add_systems(Update, shortcuts.run_if(not(egui_wants_any_keyboard_input)));
}

fn shortcuts(
    keys: Res<ButtonInput<KeyCode>>,
    ui: Res<UiState>,
    scene: Option<Res<CurrentScene>>,
    mut commands: MessageWriter<SimCommand>,
    mut intents: MessageWriter<LabIntent>,
) {
    let ctrl = keys.any_pressed([
        KeyCode::ControlLeft,
        KeyCode::ControlRight,
        KeyCode::SuperLeft,
        KeyCode::SuperRight,
    ]);
    let shift = keys.any_pressed([KeyCode::ShiftLeft, KeyCode::ShiftRight]);
    let pressed = |k: KeyCode| keys.just_pressed(k);
    if pressed(KeyCode::Space) {
        commands.write(SimCommand::TogglePause);
    }
    if pressed(KeyCode::KeyS) {
        commands.write(if ctrl {
            SimCommand::SaveNetwork(ui.network_target(scene.as_deref()))
        } else {
            SimCommand::StepTicks(ui.step_count as u64)
        });
    }
    if pressed(KeyCode::KeyO) {
        if ctrl {
            intents.write(LabIntent::AskForFile(FilePurpose::LoadNetwork));
        } else {
            commands.write(SimCommand::Observe {
                repetitions: ui.repetitions,
            });
        }
    }
    if pressed(KeyCode::KeyR) && !ctrl {
        commands.write(SimCommand::Reproduce { cycles: ui.cycles });
    }
    if pressed(KeyCode::KeyZ) && ctrl {
        use crate::experiment::teaching::TeachCommand;
        commands.write(SimCommand::Teach(if shift {
            TeachCommand::Redo
        } else {
            TeachCommand::Undo
        }));
    }
    if pressed(KeyCode::KeyF) && !ctrl || pressed(KeyCode::Home) {
        intents.write(LabIntent::FrameAvatars);
    }
    if pressed(KeyCode::F1) || pressed(KeyCode::KeyH) && !ctrl || pressed(KeyCode::Slash) && shift {
        intents.write(LabIntent::ToggleHelp);
    }
}
