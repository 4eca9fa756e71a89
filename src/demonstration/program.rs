//! A scripted demonstration (how the paper made sequences 1 and 3: "generated in simulation using the
//! imitatee's avatar"): a motor program of timed steps. At each step's onset — an exact tick within the
//! repetition — the imitatee's spinal postural interneurons take the step's whole posture and its
//! primitives are triggered, so the program drives the imitatee's own motor neurons through the same
//! spinal cord the imitator has.

use bevy::prelude::*;

use super::Demonstration;
use crate::body::pose::hold_angle;
use crate::body::primitives::{PRIMITIVES, primitive_index};
use crate::body::spinal_cord::SpinalCord;
use crate::body::{Avatars, BodyModel};
use crate::neural::Layers;
use crate::plan::{Drive, Phase};
use crate::schedule::{SimClock, TICK_SECONDS};

/// A compiled program step.
#[derive(Clone, Debug, PartialEq)]
pub struct ProgramStep {
    pub at: f64,
    pub label: String,
    /// The imitatee's whole commanded posture after this step (rad per DOF).
    pub posture: Vec<f64>,
    /// Primitive indices to trigger.
    pub primitives: Vec<usize>,
    /// DOF this step changes.
    pub moves: Vec<usize>,
}

/// A compiled motor program.
#[derive(Clone, Debug, PartialEq)]
pub struct MotorProgram {
    pub repetition_seconds: f64,
    pub steps: Vec<ProgramStep>,
}

/// Plays the motor program on the imitatee while the drive observes; returns it to rest when resting.
pub(super) fn perform(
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
        Phase::Observe | Phase::Recognize if drive.showing() => {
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
