//! Installing a scene: the one way a scene enters a world — at the lab's start, in every headless run and
//! test, and when the lab opens another scene. [`prepare`] compiles and checks everything the scene needs
//! (parameters and overrides, the demonstration with its recording) without touching the world, so a bad
//! scene is refused before anything of the current one is lost; [`install`] then clears the previous
//! scene's entities ([`crate::scope`]), sets the scene's parameters, seed, demonstration and plan, and
//! spawns the avatars, their spinal cords and the imitator's brain with the same functions every time.

use std::path::{Path, PathBuf};

use bevy::prelude::*;

use super::recorder::Recorder;
use crate::body::BodyModel;
use crate::demonstration::Demonstration;
use crate::params::Params;
use crate::plan::{Drive, DriveRequest};
use crate::rng::SimRng;
use crate::scene::{Scene, SceneError};
use crate::schedule::SimClock;

/// The installed scene and the file it came from.
#[derive(Resource, Clone, Debug)]
pub struct CurrentScene {
    pub scene: Scene,
    pub path: PathBuf,
}

impl CurrentScene {
    /// The scene file's name without its extension (`sequence1`).
    pub fn stem(&self) -> String {
        self.path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    }

    /// Where a network learned from this scene came from, for a save file (the scene file's text as it
    /// is now).
    pub fn origin(&self) -> crate::persist::SceneOrigin {
        crate::persist::SceneOrigin {
            name: self.scene.name.clone(),
            path: self.path.display().to_string(),
            seed: self.scene.seed,
            text: std::fs::read_to_string(&self.path).unwrap_or_default(),
        }
    }
}

/// A scene compiled and checked, ready to install.
#[derive(Clone, Debug)]
pub struct Staging {
    pub scene: Scene,
    pub path: PathBuf,
    pub params: Params,
    pub demonstration: Demonstration,
}

/// Compile a scene: its parameters with `overrides` (`name=value`, as `--set` gives them) and its
/// demonstration. Nothing is installed.
pub fn prepare(scene: Scene, path: &Path, overrides: &[String]) -> Result<Staging, SceneError> {
    let file = path.display().to_string();
    let mut params = scene.params(&file)?;
    for o in overrides {
        params.apply_assignment(o).map_err(|e| SceneError {
            file: "--set".into(),
            location: String::new(),
            message: e.to_string(),
        })?;
    }
    let model = BodyModel::default();
    let demonstration = scene.demonstration(&file, &model.skeleton)?;
    Ok(Staging {
        scene,
        path: path.to_path_buf(),
        params,
        demonstration,
    })
}

/// Install a prepared scene: the previous scene's entities go, the scene's parameters, seed,
/// demonstration and plan (requested to run from its start) come in, the clock restarts, the recorder
/// starts afresh (keeping whether it keeps the lab's history), and the avatars, their spinal cords and
/// the brain are spawned and put at rest.
pub fn install(world: &mut World, staging: Staging) {
    crate::scope::despawn_scene(world);
    let Staging {
        scene,
        path,
        params,
        demonstration,
    } = staging;
    world.get_resource_or_init::<BodyModel>();
    let keep_history = world
        .get_resource::<Recorder>()
        .is_some_and(|r| r.keep_history);
    let mut drive = Drive::new(demonstration.repetition_seconds, scene.phases.clone());
    drive.request = Some(DriveRequest::RunPlan);
    world.insert_resource(params);
    world.insert_resource(SimRng::seeded(scene.seed));
    world.insert_resource(demonstration);
    world.insert_resource(drive);
    world.insert_resource(SimClock::default());
    world.insert_resource(Recorder {
        keep_history,
        ..Default::default()
    });
    world.insert_resource(CurrentScene { scene, path });
    crate::body::spawn_avatars(world);
    crate::body::spinal_cord::spawn_spinal_cords(world);
    crate::brain::spawn_brain(world);
    crate::body::spinal_cord::rest_avatars(world);
}
