//! Drive, Billard & Matarić (2000) §2: "The drive module controls the passage between observing and
//! reproducing the motor sequences. It is implemented as a set of if-then rules and has no direct
//! biological inspiration."
//!
//! The phase is a resource ([`Drive`], with the plan and the rules, in [`crate::plan`]: the
//! demonstration reads it too) changed only inside `FixedUpdate` (Bevy applies `State` transitions once
//! per frame, not per fixed tick), so every phase change happens on an exact tick; [`PhaseState`] mirrors
//! it for the UI.

use bevy::prelude::*;

pub use crate::plan::{Drive, DriveRequest, Phase, PhaseStep};
use crate::schedule::{SimClock, TickSystems};

/// The phase, mirrored as a Bevy state for the UI (set once per frame; the tick-exact phase is
/// [`Drive::phase`]).
#[derive(States, Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum PhaseState {
    #[default]
    Idle,
    Observe,
    Rest,
    Reproduce,
    Recognize,
}

/// Runs the drive's rules every tick.
pub struct DrivePlugin;

impl Plugin for DrivePlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<Drive>()
            .add_systems(FixedUpdate, apply_rules.in_set(TickSystems::Drive));
        if app.is_plugin_added::<bevy::state::app::StatesPlugin>() {
            app.init_state::<PhaseState>()
                .add_systems(Update, mirror_phase);
        }
    }
}

fn apply_rules(clock: Res<SimClock>, mut drive: ResMut<Drive>) {
    drive.rules(clock.tick);
}

fn mirror_phase(
    drive: Res<Drive>,
    state: Res<State<PhaseState>>,
    mut next: ResMut<NextState<PhaseState>>,
) {
    let want = match drive.phase {
        Phase::Idle => PhaseState::Idle,
        Phase::Observe => PhaseState::Observe,
        Phase::Rest => PhaseState::Rest,
        Phase::Reproduce => PhaseState::Reproduce,
        Phase::Recognize => PhaseState::Recognize,
        Phase::Pose => PhaseState::Idle,
    };
    if *state.get() != want {
        next.set(want);
    }
}
