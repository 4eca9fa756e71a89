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
use crate::plan::{Drive, DriveRequest, PhaseStep, SkillPlan};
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
    /// Every skill's demonstration, in the scene's order (the first is the one shown at the start).
    pub demonstrations: Vec<(String, Demonstration)>,
    /// The drive's view of the skills: repetition lengths and step onsets.
    pub skills: Vec<SkillPlan>,
}

impl Staging {
    /// The first skill's demonstration.
    pub fn demonstration(&self) -> &Demonstration {
        &self.demonstrations[0].1
    }
}

/// The onsets of a demonstration's steps within its repetition (ticks): a program's step times, a
/// recording's motion segmentation over its mapped DOF (what the measures find in it).
pub fn step_onsets(d: &Demonstration) -> Vec<u64> {
    match &d.playback {
        Some(p) => super::metrics::segment_motion(&p.ticks, &p.mapped)
            .into_iter()
            .map(|t| t as u64)
            .collect(),
        None => d.onset_ticks(),
    }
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
    let demonstrations = scene.demonstrations_compiled(&file, &model.skeleton)?;
    let skills: Vec<SkillPlan> = demonstrations
        .iter()
        .map(|(name, d)| SkillPlan {
            name: name.clone(),
            repetition_ticks: crate::plan::repetition_ticks(d.repetition_seconds),
            onsets: step_onsets(d),
        })
        .collect();
    for (k, p) in scene.phases.iter().enumerate() {
        if let PhaseStep::Recognize { skill, steps, .. } = p
            && let Some(s) = skills.iter().find(|s| s.name == *skill)
            && *steps as usize > s.onsets.len()
        {
            return Err(SceneError {
                file: file.clone(),
                location: format!(" (phases[{k}])"),
                message: format!(
                    "a cue of {steps} steps, but `{skill}` has {} steps",
                    s.onsets.len()
                ),
            });
        }
    }
    Ok(Staging {
        scene,
        path: path.to_path_buf(),
        params,
        demonstrations,
        skills,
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
        demonstrations,
        skills,
    } = staging;
    world.get_resource_or_init::<BodyModel>();
    let keep_history = world
        .get_resource::<Recorder>()
        .is_some_and(|r| r.keep_history);
    let mut drive = Drive::with_skills(skills, scene.phases.clone());
    drive.request = Some(DriveRequest::RunPlan);
    drive.scene = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let demonstration = demonstrations[0].1.clone();
    world.insert_resource(params);
    world.insert_resource(SimRng::seeded(scene.seed));
    world.insert_resource(demonstration);
    world.insert_resource(crate::demonstration::Demonstrations {
        skills: demonstrations,
        shown: 0,
    });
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

/// Add a skill to the installed scene, or replace the one of that name, without touching anything
/// learned: the scene (its `demonstrations`; a single `demonstration` becomes the skill `"main"`
/// beside it), the demonstrations the drive plays and the drive's skills. How a lesson taught in the
/// lab becomes a skill of the scene. Returns the skill's index.
pub fn add_skill(
    world: &mut World,
    name: &str,
    spec: crate::scene::DemonstrationSpec,
    demonstration: Demonstration,
) -> usize {
    if let Some(mut current) = world.get_resource_mut::<CurrentScene>() {
        let scene = &mut current.scene;
        if let Some(single) = scene.demonstration.take() {
            scene
                .demonstrations
                .0
                .push((crate::plan::MAIN_SKILL.to_string(), single));
        }
        match scene.demonstrations.0.iter_mut().find(|(n, _)| n == name) {
            Some(slot) => slot.1 = spec,
            None => scene.demonstrations.0.push((name.to_string(), spec)),
        }
    }
    let plan = SkillPlan {
        name: name.to_string(),
        repetition_ticks: crate::plan::repetition_ticks(demonstration.repetition_seconds),
        onsets: step_onsets(&demonstration),
    };
    let index = {
        let mut demos = world.get_resource_or_init::<crate::demonstration::Demonstrations>();
        let index = match demos.skills.iter().position(|(n, _)| n == name) {
            Some(i) => {
                demos.skills[i].1 = demonstration;
                i
            }
            None => {
                demos.skills.push((name.to_string(), demonstration));
                demos.skills.len() - 1
            }
        };
        if demos.shown == index {
            // the drive's current skill changed under it: shown again at its next phase
            demos.shown = usize::MAX;
        }
        index
    };
    let mut drive = world.resource_mut::<Drive>();
    match drive.skills.get_mut(index) {
        Some(s) => *s = plan,
        None => drive.skills.push(plan),
    }
    index
}
