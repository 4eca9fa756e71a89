//! What the imitatee does. The paper: "movements of Sequence 1 and Sequence 3 … were generated in
//! simulation using the imitatee's avatar", and sequence 2 came from "video data of a human
//! demonstration".
//!
//! * A **motor program** ([`program`], a scripted demonstration): at each step's onset (an exact tick
//!   within the repetition) the imitatee's spinal postural interneurons take the step's posture and its
//!   primitives are triggered, so the program drives the imitatee's own motor neurons through the same
//!   spinal cord the imitator has.
//! * A **recording** ([`playback`]: motion capture or a 2D keypoint track, [`recording`], [`bvh`],
//!   [`deepmimic`], [`keypoints`]) retargeted onto the avatar ([`retarget`]) and played kinematically:
//!   the imitatee's joints follow it tick by tick. The imitator still sees only the imitatee's joint
//!   positions.
//!
//! This is the imitatee's side: it uses the body and the plan, never the imitator's brain.

pub mod angles;
pub mod avatar_bvh;
pub mod bvh;
pub mod cache;
pub mod deepmimic;
pub mod keypoints;
pub mod playback;
pub mod program;
pub mod recording;
pub mod retarget;

use bevy::prelude::*;

use crate::schedule::{TICK_SECONDS, TickSystems};
pub use playback::{Playback, RecordingSpec};
pub use program::{MotorProgram, ProgramStep};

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

/// Every skill's demonstration (the scene's `demonstrations`, or its one `demonstration` as `"main"`),
/// in the drive's skill order; [`Demonstration`] is the one the drive's current skill plays.
#[derive(Resource, Debug, Clone, Default)]
pub struct Demonstrations {
    pub skills: Vec<(String, Demonstration)>,
    /// The skill whose demonstration is [`Demonstration`] now.
    pub shown: usize,
}

/// Plays the demonstration of the drive's skill on the imitatee while the drive observes (or shows a
/// cue); returns it to rest when resting.
pub struct DemonstrationPlugin;

impl Plugin for DemonstrationPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(
            FixedUpdate,
            (select_skill, (program::perform, playback::play_recording))
                .chain()
                .in_set(TickSystems::Demonstrate),
        );
    }
}

/// The demonstration played is the current skill's: swapped in when a phase of another skill starts.
fn select_skill(
    drive: Res<crate::plan::Drive>,
    demos: Option<ResMut<Demonstrations>>,
    current: Option<ResMut<Demonstration>>,
) {
    let (Some(mut demos), Some(mut current)) = (demos, current) else {
        return;
    };
    if demos.shown != drive.skill
        && let Some((_, d)) = demos.skills.get(drive.skill)
    {
        *current = d.clone();
        demos.shown = drive.skill;
    }
}
