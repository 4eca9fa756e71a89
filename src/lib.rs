//! Mimesis: a lab for learning motor skills by imitation, after Billard & Matarić (2000), "A biologically
//! inspired robotic model for learning by imitation".
//!
//! # Layers
//! Each module uses only modules of the layers below it (enforced by the `architecture` integration
//! test, through `use`, `crate::…` and `super::…` paths alike), top to bottom:
//!
//! 1. `cli` — the `mimesis` command line;
//! 2. `lab` — the window, the 3D view and the egui panels (the only module that knows egui, rfd or
//!    rendering); it reads resources and queries and sends [`control::SimCommand`]s;
//! 3. `control` — applies those commands to the simulation, reports in [`control::ControlStatus`];
//! 4. `experiment` — installing a scene (`stage`), headless runs, the recorder, the measures, figures,
//!    `mimesis import`;
//! 5. `scene` (the scene format) and `persist` (the save format, snapshots and installs);
//! 6. `demonstration` (the imitatee's side: motor programs, recordings, retargeting) and `brain` (the
//!    imitator's side: vision, attention, TC, M1, PM, cerebellum, drive) — one layer, never reaching each
//!    other;
//! 7. `body` — both avatars: skeleton, kinematics, muscles, the ± angle code (`pose`), the spinal cord
//!    and its primitives;
//! 8. `drama` — the DRAMA kernel and its networks as entities;
//! 9. `plan` (phases, plan, drive state and rules), `neural` (layers of neuron entities);
//! 10. `schedule`, `rng`, `fsutil`, `par`, `params`, `scope`.

pub mod body;
pub mod brain;
pub mod cli;
pub mod control;
pub mod demonstration;
pub mod drama;
pub mod experiment;
pub mod fsutil;
pub mod lab;
pub mod neural;
pub mod par;
pub mod params;
pub mod persist;
pub mod plan;
pub mod rng;
pub mod scene;
pub mod schedule;
pub mod scope;

use bevy::prelude::*;

/// Everything that simulates, without a window: the tick schedule, DRAMA, the bodies, the brain and the
/// demonstration. Headless runs and tests add these to `MinimalPlugins`; the lab adds them to a window.
pub struct SimulationPlugins;

impl Plugin for SimulationPlugins {
    fn build(&self, app: &mut App) {
        app.add_plugins((
            schedule::TickSchedulePlugin,
            drama::DramaPlugin,
            body::BodyPlugin,
            body::spinal_cord::SpinalCordPlugin,
            brain::BrainPlugin,
            demonstration::DemonstrationPlugin,
        ));
    }
}
