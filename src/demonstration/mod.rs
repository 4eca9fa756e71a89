//! What the imitatee does. The paper: "movements of Sequence 1 and Sequence 3 … were generated in
//! simulation using the imitatee's avatar", and sequence 2 came from "video data of a human
//! demonstration".
//!
//! * A **motor program** (scripted demonstration): at each step's onset (an exact tick within the
//!   repetition) the imitatee's spinal postural interneurons take the step's posture and its primitives
//!   are triggered, so the program drives the imitatee's own motor neurons through the same spinal cord
//!   the imitator has.
//! * A **recording** (motion capture or a 2D keypoint track, [`recording`], [`bvh`], [`deepmimic`],
//!   [`keypoints`]) retargeted onto the avatar ([`retarget`]) and played kinematically: the imitatee's
//!   joints follow it tick by tick. The imitator still sees only the imitatee's joint positions.

pub mod bvh;
pub mod deepmimic;
pub mod import;
pub mod keypoints;
pub mod recording;
pub mod retarget;

use bevy::prelude::*;

use crate::body::{Avatar, Avatars, BodyModel, JointState, Kinematic};
use crate::brain::drive::{Drive, Phase};
use crate::brain::spinal_cord::{PRIMITIVES, SpinalCord, hold_angle, primitive_index};
use crate::neural::Layers;
use crate::scene::{MotorProgram, RecordingSpec};
use crate::schedule::{SimClock, TICK_SECONDS, TickSystems};

/// A recording, ready to play: the imitatee's joint angles for every tick of one repetition.
#[derive(Clone, Debug, PartialEq)]
pub struct Playback {
    pub ticks: Vec<Vec<f64>>,
    /// DOF the recording determines.
    pub mapped: Vec<bool>,
    /// The recording's format and source, for reports.
    pub format: recording::Format,
    pub source: String,
    pub plane: Option<retarget::Plane>,
}

/// The demonstration of the loaded scene.
#[derive(Resource, Debug, Clone)]
pub struct Demonstration {
    pub repetition_seconds: f64,
    pub program: Option<MotorProgram>,
    pub playback: Option<Playback>,
}

impl Demonstration {
    /// A scripted demonstration.
    pub fn program(program: MotorProgram) -> Self {
        Self {
            repetition_seconds: program.repetition_seconds,
            program: Some(program),
            playback: None,
        }
    }

    /// A recorded demonstration.
    pub fn recording(
        r: &recording::Recording,
        spec: &RecordingSpec,
        skeleton: &crate::body::skeleton::Skeleton,
    ) -> Result<Self, String> {
        let mut r = r.clone();
        recording::interpolate_missing(&mut r);
        let mapping =
            retarget::map(&r, &spec.retarget).map_err(|e| format!("{}: {e}", r.source))?;
        let plane = r.planar.then_some(spec.plane);
        let angles = retarget::retarget(&r, &mapping, skeleton, spec.plane);
        let played = retarget::resample(
            &angles,
            spec.start,
            spec.end,
            spec.speed,
            spec.repeat,
            spec.wrap,
            TICK_SECONDS,
        );
        let rest = vec![0.0; skeleton.dof_count()];
        let ticks = retarget::from_and_to_rest(&played, &rest, spec.transition, TICK_SECONDS);
        if ticks.len() < 10 {
            return Err(format!(
                "{}: the part played is shorter than 0.1 s",
                r.source
            ));
        }
        let repetition_seconds = ticks.len() as f64 * TICK_SECONDS;
        Ok(Self {
            repetition_seconds,
            program: None,
            playback: Some(Playback {
                ticks,
                mapped: angles.mapped,
                format: r.format,
                source: r.source.clone(),
                plane,
            }),
        })
    }

    /// Onset tick (within a repetition) of each scripted step (none for a recording).
    pub fn onset_ticks(&self) -> Vec<u64> {
        self.program
            .as_ref()
            .map(|p| {
                p.steps
                    .iter()
                    .map(|s| (s.at / TICK_SECONDS).round() as u64)
                    .collect()
            })
            .unwrap_or_default()
    }

    /// DOF the measures use: all for a program, the mapped ones for a recording.
    pub fn measured_dofs(&self, dofs: usize) -> Vec<bool> {
        self.playback
            .as_ref()
            .map(|p| p.mapped.clone())
            .unwrap_or_else(|| vec![true; dofs])
    }
}

/// Plays the demonstration on the imitatee while the drive observes; returns it to rest when resting.
pub struct DemonstrationPlugin;

impl Plugin for DemonstrationPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(
            FixedUpdate,
            (perform, play_recording).in_set(TickSystems::Demonstrate),
        );
    }
}

fn perform(
    clock: Res<SimClock>,
    drive: Res<Drive>,
    model: Res<BodyModel>,
    demonstration: Option<Res<Demonstration>>,
    avatars: Option<Res<Avatars>>,
    cords: Query<&SpinalCord>,
    mut layers: Layers,
) {
    let (Some(demo), Some(avatars)) = (demonstration, avatars) else {
        return;
    };
    let Ok(cord) = cords.get(avatars.imitatee) else {
        return;
    };
    let sk = &model.skeleton;
    let set_posture = |layers: &mut Layers, angles: &[f64]| {
        let mut cells = vec![0.0; 2 * sk.dof_count()];
        for (d, &a) in angles.iter().enumerate() {
            hold_angle(sk, &mut cells, d, a);
        }
        layers.set_activities(cord.posture, &cells);
    };
    match drive.phase {
        Phase::Observe => {
            let Some(program) = &demo.program else { return };
            let t = drive.repetition_tick(&clock);
            for step in &program.steps {
                if (step.at / TICK_SECONDS).round() as u64 == t {
                    set_posture(&mut layers, &step.posture);
                    if !step.primitives.is_empty() {
                        let mut x = vec![0.0; PRIMITIVES.len()];
                        for &p in &step.primitives {
                            x[p] = 1.0;
                        }
                        layers.set_inputs(cord.commands, &x);
                    }
                }
            }
        }
        Phase::Rest if drive.elapsed(&clock) == 0 => {
            set_posture(&mut layers, &vec![0.0; sk.dof_count()]);
            let mut x = vec![0.0; PRIMITIVES.len()];
            x[primitive_index("stand").expect("stand")] = 1.0;
            layers.set_inputs(cord.commands, &x);
        }
        _ => {}
    }
}

/// A recording drives the imitatee's joints directly while observing, and holds its first posture
/// otherwise (so that observing starts without a jump).
#[allow(clippy::too_many_arguments)] // a Bevy system: one parameter per resource or query it reads
fn play_recording(
    mut commands: Commands,
    clock: Res<SimClock>,
    drive: Res<Drive>,
    model: Res<BodyModel>,
    demonstration: Option<Res<Demonstration>>,
    avatars: Option<Res<Avatars>>,
    avatar_q: Query<(&Avatar, Has<Kinematic>)>,
    mut joints: Query<&mut JointState>,
) {
    let (Some(demo), Some(avatars)) = (demonstration, avatars) else {
        return;
    };
    let Some(playback) = &demo.playback else {
        return;
    };
    let Ok((avatar, kinematic)) = avatar_q.get(avatars.imitatee) else {
        return;
    };
    if !kinematic {
        commands.entity(avatars.imitatee).insert(Kinematic);
    }
    let sk = &model.skeleton;
    let n = playback.ticks.len();
    let (now, next): (Vec<f64>, Vec<f64>) = if drive.phase == Phase::Observe {
        let t = (drive.repetition_tick(&clock) as usize).min(n - 1);
        (
            playback.ticks[t].clone(),
            playback.ticks[(t + 1).min(n - 1)].clone(),
        )
    } else {
        (playback.ticks[0].clone(), playback.ticks[0].clone())
    };
    for (s, seg) in sk.segments.iter().enumerate() {
        let Ok(mut j) = joints.get_mut(avatar.segments[s]) else {
            continue;
        };
        for (slot, &d) in seg.dofs.iter().enumerate() {
            j.angle[slot] = now[d];
            j.velocity[slot] = (next[d] - now[d]) / TICK_SECONDS;
        }
    }
}
