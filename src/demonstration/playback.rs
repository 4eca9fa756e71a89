//! A recorded demonstration (motion capture or a 2D keypoint track, [`super::recording`]) retargeted onto
//! the avatar ([`super::retarget`]), resampled to the 10 ms tick and played kinematically: the imitatee's
//! joints follow it tick by tick. The imitator still sees only the imitatee's joint positions.

use std::collections::BTreeMap;

use bevy::prelude::*;
use serde::{Deserialize, Serialize};

use super::{Demonstration, recording, retarget};
use crate::body::{Avatar, Avatars, BodyModel, JointState, Kinematic};
use crate::plan::{Drive, Phase};
use crate::schedule::{SimClock, TICK_SECONDS};

/// How a recording is played as a demonstration (the scene's `Recording((…))`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordingSpec {
    /// The recording (BVH, DeepMimic clip, keypoint CSV, or a folder of OpenPose frames); relative
    /// paths are looked up from the working folder, then from the scene's folder and its parent.
    pub path: String,
    /// Part of the clip used (s).
    #[serde(default)]
    pub start: f64,
    #[serde(default)]
    pub end: Option<f64>,
    /// Playback speed (1: as recorded).
    #[serde(default = "one")]
    pub speed: f64,
    /// Times the clip (or its part) is played in a row to make one repetition (for short loops).
    #[serde(default = "one_u32")]
    pub repeat: u32,
    /// The clip is a loop: playback wraps around its end, so a repetition may start anywhere in it
    /// (`start`) and last `repeat` loops.
    #[serde(default)]
    pub wrap: bool,
    /// Frame rate of an OpenPose folder (its frames carry no time).
    #[serde(default)]
    pub fps: Option<f64>,
    /// The plane a 2D track was seen in.
    #[serde(default)]
    pub plane: crate::demonstration::retarget::Plane,
    /// Overrides of the joint mapping: recording joint → avatar landmark.
    #[serde(default)]
    pub retarget: BTreeMap<String, String>,
    /// Seconds the imitatee takes to move from its rest posture into the recording's first frame
    /// before playing it, and back to rest after its last frame (each followed by a quarter of that
    /// still), so that every repetition starts and ends at rest as a scripted one does; 0 plays the
    /// recording alone.
    #[serde(default = "default_transition")]
    pub transition: f64,
    /// Which avatar's columns a joint-angle table (a run's `joints.csv`) plays.
    #[serde(default)]
    pub avatar: super::angles::Avatar,
}

fn default_transition() -> f64 {
    0.5
}

fn one() -> f64 {
    1.0
}

fn one_u32() -> u32 {
    1
}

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

impl Demonstration {
    /// A recorded demonstration.
    pub fn recording(
        r: &recording::Recording,
        spec: &RecordingSpec,
        skeleton: &crate::body::skeleton::Skeleton,
    ) -> Result<Self, String> {
        let plane = r.planar.then_some(spec.plane);
        let angles = if let Some(track) = &r.angles {
            // the avatar's own angles: nothing to retarget
            let (angles, mapped) =
                super::angles::to_skeleton(&r.source, track, spec.avatar, skeleton)?;
            retarget::Retargeted {
                angles,
                mapped,
                frame_time: r.frame_time,
            }
        } else {
            let mut r = r.clone();
            recording::interpolate_missing(&mut r);
            let mapping =
                retarget::map(&r, &spec.retarget).map_err(|e| format!("{}: {e}", r.source))?;
            retarget::retarget(&r, &mapping, skeleton, spec.plane)
        };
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
}

/// A recording drives the imitatee's joints directly while observing, and holds its first posture
/// otherwise (so that observing starts without a jump). A motor program, or a teacher posing the
/// imitatee, hands its joints back to the body's dynamics.
#[allow(clippy::too_many_arguments)] // a Bevy system: one parameter per resource or query it reads
pub(super) fn play_recording(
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
    let Ok((avatar, kinematic)) = avatar_q.get(avatars.imitatee) else {
        return;
    };
    let Some(playback) = demo
        .playback
        .as_ref()
        .filter(|_| drive.phase != Phase::Pose)
    else {
        if kinematic {
            commands.entity(avatars.imitatee).remove::<Kinematic>();
        }
        return;
    };
    if !kinematic {
        commands.entity(avatars.imitatee).insert(Kinematic);
    }
    let sk = &model.skeleton;
    let n = playback.ticks.len();
    let (now, next): (Vec<f64>, Vec<f64>) =
        if matches!(drive.phase, Phase::Observe | Phase::Recognize) {
            // a cue holds where it was cut
            let shown = if drive.showing() {
                drive.repetition_tick(&clock)
            } else {
                drive.cue_ticks.saturating_sub(1)
            };
            let t = (shown as usize).min(n - 1);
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
