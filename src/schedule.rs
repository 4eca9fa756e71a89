//! The order of one simulation tick, declared once.
//!
//! One neural tick (10 ms, [`TICK`]) runs these sets in `FixedUpdate`, top to bottom — the data flow of the
//! paper's Fig. 1: the drive picks the phase (and a new trial starts afresh); the demonstration moves
//! the imitatee; the imitator's eyes
//! sample the imitatee's joint positions; the temporal cortex recognises joint angles; attention gates
//! the flow; M1 layer 1 encodes them; PM and the cerebellum (DRAMA) learn or recall; M1 layer 2 commands;
//! the spinal cord drives the motor neurons; the muscles turn activation into spring-damper drives; the
//! body integrates its dynamics in [`SUBSTEPS`] substeps of 1 ms (dynamics → kinematics); the
//! recorder writes the tick.

use std::time::Duration;

use bevy::prelude::*;

/// The neural tick: an exact number of nanoseconds.
pub const TICK: Duration = Duration::from_millis(10);
/// Body substeps per neural tick.
pub const SUBSTEPS: u32 = 10;
/// The tick in seconds.
pub const TICK_SECONDS: f64 = 0.01;

/// The chained sets of one tick.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TickSystems {
    /// Advance the simulation clock.
    Clock,
    /// Lab and batch commands are applied; the drive's if-then rules pick the phase.
    Drive,
    /// A new trial (a repetition of the demonstration, or a reproduction) starts afresh, before anything
    /// moves or is seen: each module resets its own state; parameters reach the networks.
    Trial,
    /// The demonstration (motor program or recording) moves the imitatee.
    Demonstrate,
    /// The imitator's vision samples the imitatee's joint and marker positions.
    Observe,
    /// Temporal cortex (joint angles and their cells), then attention (the gate) and M1 layer 1.
    Recognize,
    /// Inputs and learning gates of PM and the cerebellum.
    Associate,
    /// Every DRAMA network steps (eqs. 1–4).
    Drama,
    /// Winner-take-all, projection learning, M1 layer 2 readout.
    Command,
    /// Spinal cord: postural hold, CPGs, motor neurons.
    Spinal,
    /// Muscles: motor-neuron activation to spring-damper drives.
    Muscles,
    /// Body dynamics, substepped.
    Body,
    /// Forward kinematics: world poses of every segment.
    Kinematics,
    /// Record the tick.
    Record,
    /// Bookkeeping after everything else.
    End,
}

/// The simulation's own clock: ticks since the scene started.
#[derive(Resource, Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct SimClock {
    pub tick: u64,
}

impl SimClock {
    /// Simulated seconds at the current tick.
    pub fn seconds(&self) -> f64 {
        self.tick as f64 * TICK_SECONDS
    }
}

/// Pause and single-stepping, for the lab. Headless runs leave it running.
#[derive(Resource, Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct SimControl {
    pub paused: bool,
    /// Ticks still to run while paused.
    pub pending_ticks: u64,
}

/// Run condition: the simulation advances this fixed step.
pub fn simulation_running(control: Res<SimControl>) -> bool {
    !control.paused || control.pending_ticks > 0
}

fn advance_clock(mut clock: ResMut<SimClock>) {
    clock.tick += 1;
}

/// Last system of a tick: one pending single-step is used up. (It runs last because run conditions of
/// later sets are evaluated when they are reached.)
fn finish_tick(mut control: ResMut<SimControl>) {
    if control.paused && control.pending_ticks > 0 {
        control.pending_ticks -= 1;
    }
}

/// Declares the chain of [`TickSystems`] and the fixed timestep.
pub struct TickSchedulePlugin;

impl Plugin for TickSchedulePlugin {
    fn build(&self, app: &mut App) {
        use TickSystems::*;
        app.init_resource::<SimClock>()
            .init_resource::<SimControl>()
            .insert_resource(Time::<Fixed>::from_duration(TICK))
            .configure_sets(
                FixedUpdate,
                (
                    Clock,
                    Drive,
                    Trial,
                    Demonstrate,
                    Observe,
                    Recognize,
                    Associate,
                    Drama,
                    Command,
                    Spinal,
                    Muscles,
                    Body,
                    Kinematics,
                    Record,
                    End,
                )
                    .chain()
                    .run_if(simulation_running),
            )
            .add_systems(FixedUpdate, advance_clock.in_set(Clock))
            .add_systems(FixedUpdate, finish_tick.in_set(End));
    }
}
