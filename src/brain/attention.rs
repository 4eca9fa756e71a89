//! Attention, Billard & Matarić (2000) §2: "The attentional mechanism generates inhibition, preventing
//! information to flow from the primary motor cortex to the premotor cortex and further to the
//! cerebellum. The inhibition stops, thus allowing learning of new movements, whenever a significant
//! change of position (relative to the position at the previous time step) in one of the limbs is
//! observed."
//!
//! # The rule used here
//! A tick shows a *significant change* when some observed point (a joint centre or marker of the
//! imitatee, after the eyes' filter) moved faster than `attention_threshold` (m/s) since the previous
//! tick. When [`CONFIRM_TICKS`] consecutive ticks show one, the inhibition lifts: the gate opens for a
//! window of `attention_window` seconds. The tick the window opens is the movement's **onset** (it pulses
//! the cerebellum); the window's last tick is the **posture** event: the limbs have come to rest in the
//! movement's new posture, which PM learns while the flow is still open. Then the inhibition returns until
//! the next significant change. Two consecutive ticks are required so that a single noisy sample does not
//! open the gate; a fixed window (rather than "open while moving") makes the delay from a movement's onset
//! to its posture the same for every movement, so the cerebellum → PM link replays every posture at the
//! same lag after its onset. A movement that outlasts the window (real, continuous motion) is cut into
//! successive windows: a new onset follows as soon as the motion continues.

use bevy::prelude::*;

use super::vision::Vision;
use crate::params::Params;
use crate::schedule::{TICK_SECONDS, TickSystems};

/// Consecutive ticks of significant change that open the gate.
pub const CONFIRM_TICKS: u32 = 2;

/// What attention reports this tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AttentionEvent {
    /// The gate just opened: a movement started.
    Onset,
    /// The gate's last open tick: the posture the movement reached.
    Posture,
}

/// The gate's state machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Gate {
    /// Inhibition, ready for the next movement.
    #[default]
    Closed,
    /// Inhibition; this many consecutive ticks of significant change so far.
    Confirming(u32),
    /// Open; `remaining` ticks after this one.
    Open(u32),
    /// Inhibition after a window, until the limbs are still for a tick (re-arming).
    Settling,
}

/// One tick of the gate: returns whether it is open and the event, if any.
pub fn step_gate(gate: &mut Gate, significant: bool, window_ticks: u32) -> (bool, Option<AttentionEvent>) {
    match *gate {
        Gate::Closed | Gate::Confirming(_) => {
            let run = match *gate {
                Gate::Confirming(r) if significant => r + 1,
                Gate::Closed if significant => 1,
                _ => 0,
            };
            if run >= CONFIRM_TICKS {
                *gate = Gate::Open(window_ticks.max(1));
                (true, Some(AttentionEvent::Onset))
            } else {
                *gate = if run > 0 { Gate::Confirming(run) } else { Gate::Closed };
                (false, None)
            }
        }
        Gate::Open(remaining) => {
            if remaining <= 1 {
                *gate = Gate::Settling;
                (true, Some(AttentionEvent::Posture))
            } else {
                *gate = Gate::Open(remaining - 1);
                (true, None)
            }
        }
        Gate::Settling => {
            if !significant {
                *gate = Gate::Closed;
            }
            (false, None)
        }
    }
}

/// The largest speed (m/s) of any observed point between two samples.
pub fn max_speed(previous: &[nalgebra::Vector3<f64>], current: &[nalgebra::Vector3<f64>]) -> f64 {
    previous
        .iter()
        .zip(current)
        .map(|(a, b)| (b - a).norm())
        .fold(0.0, f64::max)
        / TICK_SECONDS
}

/// The attention module's state.
#[derive(Component, Debug, Clone, Default)]
pub struct Attention {
    pub gate: Gate,
    /// The gate is open this tick (inhibition lifted).
    pub open: bool,
    pub event: Option<AttentionEvent>,
    /// The fastest observed point this tick (m/s).
    pub speed: f64,
}

impl Attention {
    pub fn reset(&mut self) {
        *self = Self::default();
    }
}

/// Number of ticks in the attention window.
pub fn window_ticks(params: &Params) -> u32 {
    (params.attention_window / TICK_SECONDS).round().max(1.0) as u32
}

/// Opens and closes the gate every tick.
pub struct AttentionPlugin;

impl Plugin for AttentionPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(FixedUpdate, attend.in_set(TickSystems::Attend));
    }
}

fn attend(params: Res<Params>, vision: Query<&Vision>, mut attention: Query<&mut Attention>) {
    let (Ok(vision), Ok(mut attention)) = (vision.single(), attention.single_mut()) else {
        return;
    };
    let speed = max_speed(&vision.previous, &vision.smoothed);
    let a = &mut *attention;
    let (open, event) = step_gate(&mut a.gate, speed > params.attention_threshold, window_ticks(&params));
    a.open = open;
    a.event = event;
    a.speed = speed;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(pattern: &[bool], window: u32) -> Vec<(bool, Option<AttentionEvent>)> {
        let mut g = Gate::Closed;
        pattern.iter().map(|&s| step_gate(&mut g, s, window)).collect()
    }

    #[test]
    fn two_ticks_of_motion_open_a_fixed_window() {
        let out = run(&[false, true, true, true, false, false, false, false], 3);
        assert_eq!(out[1], (false, None));
        assert_eq!(out[2], (true, Some(AttentionEvent::Onset)));
        assert_eq!(out[3], (true, None));
        assert_eq!(out[4], (true, None));
        assert_eq!(out[5], (true, Some(AttentionEvent::Posture)));
        assert_eq!(out[6], (false, None));
    }

    #[test]
    fn a_single_noisy_tick_does_not_open_the_gate() {
        let out = run(&[true, false, true, false, true, false], 3);
        assert!(out.iter().all(|&(open, ev)| !open && ev.is_none()));
    }

    #[test]
    fn the_tail_of_a_movement_is_not_a_new_one() {
        let onsets = |pattern: &[bool]| -> Vec<usize> {
            run(pattern, 3).iter().enumerate().filter(|(_, o)| o.1 == Some(AttentionEvent::Onset)).map(|(t, _)| t).collect()
        };
        assert_eq!(onsets(&[true; 12]), vec![1]);
        // a pause of one tick re-arms the gate
        let mut p = vec![true; 8];
        p.extend([false, true, true, true]);
        assert_eq!(onsets(&p), vec![1, 10]);
    }
}
