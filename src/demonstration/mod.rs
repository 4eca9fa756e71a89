//! What the imitatee does. The paper: "movements of Sequence 1 and Sequence 3 … were generated in
//! simulation using the imitatee's avatar". A scripted demonstration is a timed motor program: at each
//! step's onset (an exact tick within the repetition) the imitatee's spinal postural interneurons take the
//! step's posture and its primitives are triggered, so the program drives the imitatee's own motor
//! neurons through the same spinal cord the imitator has.

use bevy::prelude::*;

use crate::body::{Avatars, BodyModel};
use crate::brain::drive::{Drive, Phase};
use crate::brain::spinal_cord::{PRIMITIVES, SpinalCord, hold_angle, primitive_index};
use crate::neural::Layers;
use crate::scene::MotorProgram;
use crate::schedule::{SimClock, TICK_SECONDS, TickSystems};

/// The demonstration of the loaded scene.
#[derive(Resource, Debug, Clone)]
pub struct Demonstration {
    pub program: MotorProgram,
}

impl Demonstration {
    /// Onset tick (within a repetition) of each step.
    pub fn onset_ticks(&self) -> Vec<u64> {
        self.program
            .steps
            .iter()
            .map(|s| (s.at / TICK_SECONDS).round() as u64)
            .collect()
    }
}

/// Plays the demonstration on the imitatee while the drive observes; returns it to rest when resting.
pub struct DemonstrationPlugin;

impl Plugin for DemonstrationPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(FixedUpdate, perform.in_set(TickSystems::Demonstrate));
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
            let t = drive.repetition_tick(&clock);
            for step in &demo.program.steps {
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
