//! Commands to the simulation, from the lab or any other front end, and the simulation's answers.
//!
//! A front end never changes the simulation's state itself: it writes [`SimCommand`] messages, which
//! [`apply_commands`] applies before the next frame's ticks (phase changes then happen on the next exact
//! tick through the drive), and reads [`ControlStatus`] for what happened — errors included, so a bad
//! file never stops the app.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};

use bevy::prelude::*;

use crate::demonstration::Demonstration;
use crate::experiment::history::HistorySeries;
use crate::experiment::stage::{self, CurrentScene};
use crate::params::Params;
use crate::plan::{Drive, DriveRequest, Phase, PhaseStep};
use crate::scene::Scene;
use crate::schedule::{SimClock, SimControl};

pub mod session;

/// What a front end can ask of the simulation (and what a session file logs).
#[derive(Message, Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum SimCommand {
    /// Follow the scene's plan from its start.
    RunPlan,
    Observe {
        repetitions: u32,
    },
    Reproduce {
        cycles: u32,
    },
    Stop,
    SetPaused(bool),
    TogglePause,
    /// Run this many ticks (pauses first).
    StepTicks(u64),
    /// Run to the next `n` step onsets of the demonstration (pauses first).
    StepDemonstrationSteps(u32),
    /// Run to the end of the current phase and `n − 1` more (pauses first).
    StepPhases(u32),
    /// Simulated seconds per real second.
    SetSpeed(f64),
    SetParameter {
        name: String,
        value: f64,
    },
    /// Every parameter back to its default (the paper's values).
    ResetParameters,
    /// PM and cerebellum back to their innate state.
    Forget,
    /// Observe a skill of the scene (its demonstration) this many times.
    ObserveSkill {
        skill: String,
        repetitions: u32,
    },
    /// Reproduce a learned skill by name.
    RecallSkill {
        skill: String,
        cycles: u32,
    },
    /// Show the first `steps` steps of a skill of the scene and let the imitator recognise it (and,
    /// with `complete`, perform the rest).
    RecognizeSkill {
        skill: String,
        steps: u32,
        complete: bool,
    },
    /// Forget one learned skill (its cerebellar chain).
    ForgetSkill(String),
    RenameSkill {
        from: String,
        to: String,
    },
    /// Save the learned network (creating the file's folder if needed).
    SaveNetwork(PathBuf),
    LoadNetwork(PathBuf),
    OpenScene(PathBuf),
    /// Write the lab's recorded history of these channels as CSV.
    ExportHistory {
        path: PathBuf,
        series: HistorySeries,
    },
    /// Write the last measured demonstration and reproduction into a folder: `demonstration.bvh`,
    /// `reproduction.bvh` and `imitation.gif`, as `mimesis run --out` does.
    ExportMotion(PathBuf),
    /// A teacher's command: pose, keyframes, record, show, teach, save the lesson.
    Teach(crate::experiment::teaching::TeachCommand),
    /// Write the session logged so far ([`session`]).
    SaveSession(PathBuf),
}

/// A line of the status log.
#[derive(Clone, Debug, PartialEq)]
pub struct StatusLine {
    pub error: bool,
    pub text: String,
}

/// What the simulation reports back.
#[derive(Resource, Debug, Default)]
pub struct ControlStatus {
    pub log: VecDeque<StatusLine>,
    /// Lines posted since the start (the log keeps the last [`ControlStatus::CAPACITY`]).
    pub posted: u64,
    /// The last network file saved or loaded.
    pub network_path: Option<PathBuf>,
    /// Simulated seconds per real second.
    pub speed: f64,
}

impl ControlStatus {
    /// Most recent lines kept.
    pub const CAPACITY: usize = 50;

    pub fn info(&mut self, text: impl Into<String>) {
        self.push(false, text.into());
    }

    pub fn error(&mut self, text: impl Into<String>) {
        self.push(true, text.into());
    }

    fn push(&mut self, error: bool, text: String) {
        self.posted += 1;
        if self.log.len() == Self::CAPACITY {
            self.log.pop_front();
        }
        self.log.push_back(StatusLine { error, text });
    }
}

/// Applies [`SimCommand`]s every frame.
pub struct ControlPlugin;

impl Plugin for ControlPlugin {
    fn build(&self, app: &mut App) {
        app.add_message::<SimCommand>()
            .insert_resource(ControlStatus {
                speed: 1.0,
                ..Default::default()
            })
            .add_plugins(crate::experiment::teaching::TeachingPlugin)
            .add_systems(PreUpdate, apply_commands)
            .add_systems(
                FixedUpdate,
                (
                    session::replay_due.before(crate::schedule::TickSystems::Clock),
                    session::count_tick.in_set(crate::schedule::TickSystems::End),
                ),
            );
    }
}

/// Ticks from now to the next `n` onsets of the demonstration's steps (counting repetitions).
fn ticks_to_onsets(world: &World, n: u32) -> u64 {
    let drive = world.resource::<Drive>();
    let clock = world.resource::<SimClock>();
    let Some(demo) = world.get_resource::<Demonstration>() else {
        return 1;
    };
    let onsets = demo.onset_ticks();
    let rep = drive.repetition_ticks.max(1);
    // a pending observe or reproduce starts on the next tick, at the repetition's start
    let starting = matches!(
        drive.request,
        Some(DriveRequest::Observe { .. } | DriveRequest::Reproduce { .. } | DriveRequest::RunPlan)
    );
    if onsets.is_empty() || !(starting || matches!(drive.phase, Phase::Observe | Phase::Reproduce))
    {
        return 1;
    }
    // the next tick's position in the repetition
    let mut t = if starting {
        0
    } else {
        drive.elapsed(clock) + 1
    };
    let mut ahead = 0u64;
    for _ in 0..n.max(1) {
        let within = t % rep;
        let next = onsets
            .iter()
            .copied()
            .find(|&o| o >= within)
            .map(|o| o - within)
            .unwrap_or(rep - within + onsets[0]);
        ahead += next + 1;
        t += next + 1;
    }
    ahead
}

/// Ticks from now to the end of the current phase and `n − 1` more of the plan.
fn ticks_to_phase_ends(world: &World, n: u32) -> u64 {
    let drive = world.resource::<Drive>();
    let clock = world.resource::<SimClock>();
    let skill = Some(drive.skill_name().to_string());
    let length = |p: Phase| match p {
        Phase::Observe => drive.step_ticks(&PhaseStep::Observe {
            repetitions: drive.count,
            skill: skill.clone(),
        }),
        Phase::Rest => drive.rest_ticks,
        Phase::Reproduce => drive.step_ticks(&PhaseStep::Reproduce {
            cycles: drive.count,
            skill: skill.clone(),
        }),
        Phase::Recognize => drive.reproduce_ticks(1),
        Phase::Idle | Phase::Pose => 1,
    };
    let mut ahead = length(drive.phase)
        .saturating_sub(drive.elapsed(clock))
        .max(1);
    if drive.following_plan {
        for step in drive
            .plan
            .iter()
            .skip(drive.next_step)
            .take(n.saturating_sub(1) as usize)
        {
            ahead += drive.step_ticks(step);
        }
    }
    ahead
}

/// Apply every pending command.
pub fn apply_commands(world: &mut World) {
    let commands: Vec<SimCommand> = world
        .resource_mut::<Messages<SimCommand>>()
        .drain()
        .collect();
    for command in commands {
        session::log(world, &command);
        apply(world, command);
    }
}

fn request(world: &mut World, r: DriveRequest) {
    world.resource_mut::<Drive>().request = Some(r);
}

fn step(world: &mut World, ticks: u64) {
    let mut control = world.resource_mut::<SimControl>();
    control.paused = true;
    control.pending_ticks += ticks;
}

/// Apply one command now.
pub fn apply(world: &mut World, command: SimCommand) {
    match command {
        SimCommand::RunPlan => request(world, DriveRequest::RunPlan),
        SimCommand::Observe { repetitions } => {
            request(world, DriveRequest::Observe { repetitions })
        }
        SimCommand::Reproduce { cycles } => {
            let units = learned_units(world);
            if units == 0 {
                world
                    .resource_mut::<ControlStatus>()
                    .error("nothing learned yet: observe first, or load a network");
            } else {
                request(world, DriveRequest::Reproduce { cycles });
            }
        }
        SimCommand::Stop => request(world, DriveRequest::Stop),
        SimCommand::SetPaused(p) => {
            let mut c = world.resource_mut::<SimControl>();
            c.paused = p;
            c.pending_ticks = 0;
        }
        SimCommand::TogglePause => {
            let mut c = world.resource_mut::<SimControl>();
            c.paused = !c.paused;
            c.pending_ticks = 0;
        }
        SimCommand::StepTicks(n) => step(world, n.max(1)),
        SimCommand::StepDemonstrationSteps(n) => {
            let t = ticks_to_onsets(world, n);
            step(world, t);
        }
        SimCommand::StepPhases(n) => {
            let t = ticks_to_phase_ends(world, n);
            step(world, t);
        }
        SimCommand::SetSpeed(s) => {
            let s = s.clamp(0.05, 20.0);
            world
                .resource_mut::<Time<Virtual>>()
                .set_relative_speed_f64(s);
            world.resource_mut::<ControlStatus>().speed = s;
        }
        SimCommand::SetParameter { name, value } => {
            let result = world.resource_mut::<Params>().set(&name, value);
            if let Err(e) = result {
                world.resource_mut::<ControlStatus>().error(e.to_string());
            }
        }
        SimCommand::ResetParameters => {
            *world.resource_mut::<Params>() = Params::default();
            world
                .resource_mut::<ControlStatus>()
                .info("parameters reset to the paper's values");
        }
        SimCommand::ObserveSkill { skill, repetitions } => {
            if scene_has_skill(world, &skill) {
                request(
                    world,
                    DriveRequest::Step(PhaseStep::Observe {
                        repetitions: repetitions.max(1),
                        skill: Some(skill),
                    }),
                );
            }
        }
        SimCommand::RecallSkill { skill, cycles } => {
            let learned = world
                .query::<&crate::brain::cerebellum::Cerebellum>()
                .iter(world)
                .next()
                .is_some_and(|c| c.skill_for(&skill).is_some());
            if !learned {
                world
                    .resource_mut::<ControlStatus>()
                    .error(format!("no skill `{skill}` learned yet"));
            } else if scene_has_skill(world, &skill) {
                request(
                    world,
                    DriveRequest::Step(PhaseStep::Reproduce {
                        cycles: cycles.max(1),
                        skill: Some(skill),
                    }),
                );
            }
        }
        SimCommand::RecognizeSkill {
            skill,
            steps,
            complete,
        } => {
            let drive = world.resource::<Drive>();
            let onsets = drive
                .skills
                .iter()
                .find(|s| s.name == skill)
                .map(|s| s.onsets.len());
            match onsets {
                Some(n) if steps >= 1 && steps as usize <= n => request(
                    world,
                    DriveRequest::Step(PhaseStep::Recognize {
                        skill,
                        steps,
                        complete,
                    }),
                ),
                Some(n) => world.resource_mut::<ControlStatus>().error(format!(
                    "a cue of {steps} steps, but `{skill}` has {n} steps"
                )),
                None => {
                    scene_has_skill(world, &skill);
                }
            }
        }
        SimCommand::ForgetSkill(name) => {
            if crate::brain::forget_skill(world, &name) {
                world
                    .resource_mut::<ControlStatus>()
                    .info(format!("forgot the skill `{name}`"));
            } else {
                world
                    .resource_mut::<ControlStatus>()
                    .error(format!("no skill `{name}` to forget"));
            }
        }
        SimCommand::RenameSkill { from, to } => {
            match crate::brain::rename_skill(world, &from, &to) {
                Ok(()) => world
                    .resource_mut::<ControlStatus>()
                    .info(format!("renamed `{from}` to `{}`", to.trim())),
                Err(e) => world.resource_mut::<ControlStatus>().error(e),
            }
        }
        SimCommand::Forget => {
            crate::brain::forget(world);
            world
                .resource_mut::<ControlStatus>()
                .info("forgot what was learned: PM and the cerebellum are innate again");
        }
        SimCommand::SaveNetwork(path) => save_network(world, &path),
        SimCommand::ExportHistory { path, series } => export_history(world, &path, &series),
        SimCommand::ExportMotion(dir) => export_motion(world, &dir),
        SimCommand::SaveSession(path) => {
            let outcome = session::save(world, &path);
            let mut status = world.resource_mut::<ControlStatus>();
            match outcome {
                Ok(text) => status.info(text),
                Err(e) => status.error(e),
            }
        }
        SimCommand::Teach(command) => {
            let outcome = crate::experiment::teaching::apply(world, command);
            let mut status = world.resource_mut::<ControlStatus>();
            match outcome {
                Ok(text) if !text.is_empty() => status.info(text),
                Ok(_) => {}
                Err(e) => status.error(e),
            }
        }
        SimCommand::LoadNetwork(path) => load_network(world, &path),
        SimCommand::OpenScene(path) => {
            match Scene::load(&path).and_then(|scene| stage::prepare(scene, &path, &[])) {
                Ok(staging) => {
                    stage::install(world, staging);
                    world
                        .resource_mut::<ControlStatus>()
                        .info(format!("opened {}", path.display()));
                }
                Err(e) => world.resource_mut::<ControlStatus>().error(e.to_string()),
            }
        }
    }
}

/// Whether the scene has a demonstration of `skill` (else the status line says so).
fn scene_has_skill(world: &mut World, skill: &str) -> bool {
    let drive = world.resource::<Drive>();
    if drive.skills.iter().any(|s| s.name == skill) {
        return true;
    }
    let names: Vec<String> = drive.skills.iter().map(|s| s.name.clone()).collect();
    world.resource_mut::<ControlStatus>().error(format!(
        "the scene has no demonstration of `{skill}` (its skills: {}); open the scene it was learned from",
        names.join(", ")
    ));
    false
}

fn learned_units(world: &mut World) -> usize {
    let mut q = world.query::<(
        &crate::drama::DramaNetwork,
        &crate::brain::cerebellum::Cerebellum,
    )>();
    q.iter(world)
        .next()
        .map(|(n, _)| n.connections.units())
        .unwrap_or(0)
}

fn save_network(world: &mut World, path: &Path) {
    let origin = world
        .get_resource::<CurrentScene>()
        .map(CurrentScene::origin);
    let result = match crate::persist::take(world, origin) {
        Some(file) => crate::persist::save(path, &file).map_err(|e| e.to_string()),
        None => Err("no network to save".to_string()),
    };
    let mut status = world.resource_mut::<ControlStatus>();
    match result {
        Ok(()) => {
            status.info(format!("saved the network to {}", path.display()));
            status.network_path = Some(path.to_path_buf());
        }
        Err(e) => status.error(e),
    }
}

fn export_history(world: &mut World, path: &Path, series: &HistorySeries) {
    let about = world
        .get_resource::<CurrentScene>()
        .map(|c| {
            format!(
                "mimesis lab: scene \"{}\", seed {}",
                c.scene.name, c.scene.seed
            )
        })
        .unwrap_or_else(|| "mimesis lab".into());
    let model = world.resource::<crate::body::BodyModel>();
    let muscles = model.skeleton.muscle_names();
    let cells = crate::body::pose::cell_names(&model.skeleton);
    let (text, rows) = world
        .resource::<crate::experiment::recorder::Recorder>()
        .history
        .csv(series, &muscles, &cells, &about);
    let result = crate::fsutil::write_atomic(path, text.as_bytes());
    let mut status = world.resource_mut::<ControlStatus>();
    match result {
        Ok(()) => status.info(format!("exported {rows} rows to {}", path.display())),
        Err(e) => status.error(format!("{}: {e}", path.display())),
    }
}

fn export_motion(world: &mut World, dir: &Path) {
    let title = world
        .get_resource::<CurrentScene>()
        .map(|c| format!("{} (seed {})", c.scene.name, c.scene.seed))
        .unwrap_or_else(|| "mimesis lab".into());
    let measures = crate::experiment::report::measures(world);
    let result = crate::experiment::motion_out::write_motion(
        world,
        &measures,
        &title,
        dir,
        crate::demonstration::avatar_bvh::DEFAULT_FPS,
    );
    let mut status = world.resource_mut::<ControlStatus>();
    match result {
        Ok(lines) => status.info(format!("exported the motion: {}", lines.join("; "))),
        Err(e) => status.error(e),
    }
}

fn load_network(world: &mut World, path: &Path) {
    match crate::persist::load(path) {
        Ok(file) => {
            crate::persist::install(world, &file);
            let mut status = world.resource_mut::<ControlStatus>();
            status.info(format!(
                "loaded {} ({} PM nodes, {} cerebellar units); Reproduce replays it",
                path.display(),
                file.premotor.units,
                file.cerebellum.units
            ));
            status.network_path = Some(path.to_path_buf());
        }
        Err(e) => world.resource_mut::<ControlStatus>().error(e.to_string()),
    }
}
