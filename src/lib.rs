//! Mimesis: a lab for learning motor skills by imitation, after Billard & Matarić (2000), "A biologically
//! inspired robotic model for learning by imitation".
//!
//! Layers, each using only those below it: `lab` (window and UI) → `experiment` (headless runs, metrics,
//! figures) → `persist`, `scene` → `brain` (one plugin per brain area) → `demonstration` → `body` →
//! `drama`, `neural`, `params`, `schedule`.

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
