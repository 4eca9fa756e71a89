//! The interactive lab: the headless simulation plugins in a window, with a 3D view of both avatars
//! ([`view3d`]) and egui panels ([`panels`]) that read the simulation's resources and components and send
//! [`SimCommand`](crate::control::SimCommand)s. This module is the only one that knows egui, rfd or
//! rendering.

pub mod panels;
pub mod view3d;

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use bevy::prelude::*;
use bevy::render::view::screenshot::{Screenshot, save_to_disk};
use bevy::window::{PresentMode, WindowResolution};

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
}

/// Screenshot mode's progress.
#[derive(Resource, Debug)]
struct ScreenshotPlan {
    path: PathBuf,
    frames: u32,
    frame: u32,
    requested_at: Option<u32>,
    started: Option<Instant>,
}

/// The whole lab: simulation, view, panels.
pub struct LabPlugin;

impl Plugin for LabPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins((SimulationPlugins, RecorderPlugin, ControlPlugin))
            .add_plugins(bevy_egui::EguiPlugin::default())
            .add_plugins((view3d::ViewPlugin, panels::PanelsPlugin))
            .add_systems(Startup, |mut r: ResMut<Recorder>| r.keep_history = true);
    }
}

/// Open the lab.
pub fn run(options: LabOptions) -> ExitCode {
    let (scene, path, problem) = match &options.scene {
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
    };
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
        ..default()
    }))
    .add_plugins(LabPlugin);
    crate::experiment::stage::install(app.world_mut(), staging);
    if let Some(p) = problem {
        app.world_mut().resource_mut::<ControlStatus>().error(p);
    }
    if let Some(shot) = options.screenshot {
        app.insert_resource(ScreenshotPlan {
            path: shot,
            frames: options.frames.max(1),
            frame: 0,
            requested_at: None,
            started: None,
        })
        .add_systems(Last, take_screenshot);
    }
    match app.run() {
        AppExit::Success => ExitCode::SUCCESS,
        AppExit::Error(_) => ExitCode::FAILURE,
    }
}

fn take_screenshot(
    mut commands: Commands,
    mut plan: ResMut<ScreenshotPlan>,
    mut exit: MessageWriter<AppExit>,
) {
    plan.frame += 1;
    if plan.frame == 2 {
        plan.started = Some(Instant::now());
    }
    if plan.frame == plan.frames && plan.requested_at.is_none() {
        if let Some(start) = plan.started {
            let seconds = start.elapsed().as_secs_f64();
            println!(
                "rendered {} frames in {seconds:.1} s: {:.1} frames per second",
                plan.frames - 2,
                (plan.frames - 2) as f64 / seconds.max(1e-9)
            );
        }
        commands
            .spawn(Screenshot::primary_window())
            .observe(save_to_disk(plan.path.clone()));
        plan.requested_at = Some(plan.frame);
    }
    if let Some(at) = plan.requested_at {
        let written = std::fs::metadata(&plan.path)
            .map(|m| m.len() > 0)
            .unwrap_or(false);
        if written && plan.frame > at + 3 {
            exit.write(AppExit::Success);
        } else if plan.frame > at + 600 {
            eprintln!("error: the screenshot was not written");
            exit.write(AppExit::error());
        }
    }
}
