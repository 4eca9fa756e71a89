//! The interactive lab: the headless simulation plugins in a window, with a 3D view of both avatars
//! ([`view`]) and egui panels ([`panels`], placed by [`layout`]) that read the simulation's resources
//! and components and send [`SimCommand`](crate::control::SimCommand)s; keys become commands in
//! [`input`], files are asked for in [`dialogs`]. This module is the only one that knows egui, rfd or
//! rendering.

pub mod confirm;
pub mod dialogs;
pub mod input;
pub mod layout;
pub mod panels;
pub mod screenshot;
pub mod state;
pub mod view;

use std::path::PathBuf;
use std::process::ExitCode;

use bevy::prelude::*;
use bevy::window::{PresentMode, WindowResolution};
use bevy_egui::EguiPrimaryContextPass;

use crate::SimulationPlugins;
use crate::control::{ControlPlugin, ControlStatus};
use crate::experiment::recorder::{Recorder, RecorderPlugin};
use crate::scene::Scene;

/// The scene the lab opens when none is given (also built in, for a lab started elsewhere).
pub const DEFAULT_SCENE: &str = "scenes/sequence1.ron";
const BUILT_IN_SCENE: &str = include_str!("../../scenes/sequence1.ron");

/// How the lab starts.
#[derive(Clone, Debug, Default)]
pub struct LabOptions {
    pub scene: Option<PathBuf>,
    /// Write a screenshot after `frames` frames and exit.
    pub screenshot: Option<PathBuf>,
    pub frames: u32,
    /// Replay this session in the window.
    pub session: Option<PathBuf>,
}

/// The whole lab: simulation, view, panels.
pub struct LabPlugin;

impl Plugin for LabPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins((SimulationPlugins, RecorderPlugin, ControlPlugin))
            .add_plugins(bevy_egui::EguiPlugin::default())
            .add_plugins((view::ViewPlugin, input::plugin))
            .init_resource::<state::UiState>()
            .init_resource::<dialogs::FileQuestion>()
            .init_resource::<confirm::Confirm>()
            .add_systems(
                PreUpdate,
                confirm::hold_back.before(crate::control::apply_commands),
            )
            .add_systems(Update, confirm::on_close)
            .add_message::<state::LabIntent>()
            .add_systems(
                Update,
                (dialogs::ask, dialogs::poll_native, layout::toggle_help),
            )
            .add_systems(EguiPrimaryContextPass, layout::layout)
            .add_systems(Startup, |mut r: ResMut<Recorder>| r.keep_history = true);
    }
}

/// Open the lab.
pub fn run(options: LabOptions) -> ExitCode {
    let replay = match &options.session {
        Some(file) => match crate::control::session::SessionFile::load(file) {
            Ok(s) => Some(s),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        },
        None => None,
    };
    let (scene, path, problem) = match (&replay, &options.scene) {
        (Some(s), _) => match crate::control::session::scene_of(s) {
            Ok(scene) => (scene, PathBuf::from(&s.scene.path), None),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        },
        (None, scene) => match scene {
            Some(p) => match Scene::load(p) {
                Ok(s) => (s, p.clone(), None),
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::FAILURE;
                }
            },
            None => match Scene::load(std::path::Path::new(DEFAULT_SCENE)) {
                Ok(s) => (s, PathBuf::from(DEFAULT_SCENE), None),
                Err(e) => (
                    Scene::parse("built-in sequence1.ron", BUILT_IN_SCENE)
                        .expect("the built-in scene is valid"),
                    PathBuf::from(DEFAULT_SCENE),
                    Some(format!("{e}; using the built-in sequence 1")),
                ),
            },
        },
    };
    // the session logged from the start: the scene as it is now (the built-in text when it was)
    let scene_text = std::fs::read_to_string(&path).unwrap_or_else(|_| {
        replay
            .as_ref()
            .map(|s| s.scene.text.clone())
            .unwrap_or_else(|| BUILT_IN_SCENE.to_string())
    });
    let staging = match crate::experiment::stage::prepare(scene, &path, &[]) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let mut app = App::new();
    app.add_plugins(DefaultPlugins.set(WindowPlugin {
        primary_window: Some(Window {
            title: format!("Mimesis — {}", staging.scene.name),
            resolution: WindowResolution::new(1280, 800),
            present_mode: PresentMode::AutoVsync,
            ..default()
        }),
        // the close button asks first when a lesson is unsaved (`confirm`)
        close_when_requested: false,
        ..default()
    }))
    .add_plugins(LabPlugin);
    crate::experiment::stage::install(app.world_mut(), staging);
    app.insert_resource(crate::control::session::SessionLog::starting(
        &path, scene_text,
    ));
    if let Some(s) = &replay {
        match crate::control::session::Replay::new(s, &crate::control::session::replay_dir()) {
            Ok(r) => {
                app.insert_resource(r);
            }
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    if let Some(p) = problem {
        app.world_mut().resource_mut::<ControlStatus>().error(p);
    }
    if let Some(shot) = options.screenshot {
        screenshot::plan(&mut app, shot, options.frames);
    }
    match app.run() {
        AppExit::Success => ExitCode::SUCCESS,
        AppExit::Error(_) => ExitCode::FAILURE,
    }
}
