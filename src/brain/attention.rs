//! Attention, Billard & Matarić (2000) §2: "The attentional mechanism generates inhibition, preventing
//! information to flow from the primary motor cortex to the premotor cortex and further to the
//! cerebellum. The inhibition stops, thus allowing learning of new movements, whenever a significant
//! change of position (relative to the position at the previous time step) in one of the limbs is
//! observed."
//!
//! # The rule used here
//! A tick shows a *significant change* when some observed point (a joint centre or marker of the
//! imitatee, after the eyes' filter) has moved faster than `attention_threshold` (m/s) — measured over
//! the last [`BASELINE_TICKS`](super::vision::BASELINE_TICKS) ticks (40 ms), which keeps position noise
//! from passing for motion; the change *starts a movement* when it is also faster than at the previous
//! tick (the slowing tail of a movement is not a new one). Attention adapts to its background: the
//! threshold in force is at least [`BACKGROUND_FACTOR`] times the tenth percentile of the speeds of the
//! last two seconds — zero for a clean demonstration, the noise's own level for a noisy one, so that
//! noise alone does not pass for movement. When [`CONFIRM_TICKS`] consecutive ticks show a movement starting,
//! the inhibition lifts: the gate opens for a window of `attention_window` seconds. The tick the window opens is the movement's **onset** (it pulses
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
    /// Inhibition; this many consecutive ticks of a starting movement so far.
    #[default]
    Closed,
    Confirming(u32),
    /// Open; `remaining` ticks after this one.
    Open(u32),
}

/// A tick shows a movement *starting*: a significant change (faster than `threshold`) that is growing.
/// The slowing tail of a movement is significant but not growing, so it starts nothing.
pub fn starting(speed: f64, previous_speed: f64, threshold: f64) -> bool {
    speed > threshold && speed > previous_speed
}

/// One tick of the gate: returns whether it is open and the event, if any.
pub fn step_gate(
    gate: &mut Gate,
    starting: bool,
    window_ticks: u32,
) -> (bool, Option<AttentionEvent>) {
    match *gate {
        Gate::Closed | Gate::Confirming(_) => {
            let run = match *gate {
                Gate::Confirming(r) if starting => r + 1,
                Gate::Closed if starting => 1,
                _ => 0,
            };
            if run >= CONFIRM_TICKS {
                *gate = Gate::Open(window_ticks.max(1));
                (true, Some(AttentionEvent::Onset))
            } else {
                *gate = if run > 0 {
                    Gate::Confirming(run)
                } else {
                    Gate::Closed
                };
                (false, None)
            }
        }
        Gate::Open(remaining) => {
            if remaining <= 1 {
                *gate = Gate::Closed;
                (true, Some(AttentionEvent::Posture))
            } else {
                *gate = Gate::Open(remaining - 1);
                (true, None)
            }
        }
    }
}

/// The largest mean speed (m/s) of any observed point between two samples `ticks` apart.
pub fn max_speed(
    previous: &[nalgebra::Vector3<f64>],
    current: &[nalgebra::Vector3<f64>],
    ticks: usize,
) -> f64 {
    previous
        .iter()
        .zip(current)
        .map(|(a, b)| (b - a).norm())
        .fold(0.0, f64::max)
        / (TICK_SECONDS * ticks.max(1) as f64)
}

/// Ticks of speed history attention adapts to (2 s).
pub const ADAPTATION_TICKS: usize = 200;
/// The effective threshold is at least this many times the background (the tenth percentile of recent
/// speeds: what noise alone produces, since even a body in continuous motion slows down that often).
pub const BACKGROUND_FACTOR: f64 = 3.0;

/// The attention module's state.
#[derive(Component, Debug, Clone, Default)]
pub struct Attention {
    pub gate: Gate,
    /// The gate is open this tick (inhibition lifted).
    pub open: bool,
    pub event: Option<AttentionEvent>,
    /// The fastest observed point this tick (m/s).
    pub speed: f64,
    /// Recent speeds (bounded to [`ADAPTATION_TICKS`]).
    pub recent: std::collections::VecDeque<f64>,
    /// The threshold in force this tick (m/s).
    pub threshold: f64,
}

impl Attention {
    pub fn reset(&mut self) {
        let recent = std::mem::take(&mut self.recent);
        *self = Self {
            recent,
            ..Self::default()
        };
    }
}

/// The background speed: the tenth percentile of `recent`.
pub fn background(recent: &std::collections::VecDeque<f64>) -> f64 {
    if recent.is_empty() {
        return 0.0;
    }
    let mut v: Vec<f64> = recent.iter().copied().collect();
    let k = v.len() / 10;
    *v.select_nth_unstable_by(k, f64::total_cmp).1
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
    let (baseline, ticks) = vision.baseline();
    let speed = max_speed(baseline, &vision.smoothed, ticks);
    let a = &mut *attention;
    if a.recent.len() == ADAPTATION_TICKS {
        a.recent.pop_front();
    }
    a.recent.push_back(speed);
    a.threshold = params
        .attention_threshold
        .max(BACKGROUND_FACTOR * background(&a.recent));
    let start = starting(speed, a.speed, a.threshold);
    let (open, event) = step_gate(&mut a.gate, start, window_ticks(&params));
    a.open = open;
    a.event = event;
    a.speed = speed;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(pattern: &[bool], window: u32) -> Vec<(bool, Option<AttentionEvent>)> {
        let mut g = Gate::Closed;
        pattern
            .iter()
            .map(|&s| step_gate(&mut g, s, window))
            .collect()
    }

    #[test]
    fn two_ticks_of_a_starting_movement_open_a_fixed_window() {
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
    fn the_threshold_adapts_to_the_background() {
        let mut recent: std::collections::VecDeque<f64> =
            (0..100).map(|k| 0.01 + 0.0001 * (k % 7) as f64).collect();
        recent.extend([1.0; 20]);
        let b = background(&recent);
        assert!((0.01..0.0107).contains(&b), "{b}");
        assert_eq!(background(&std::collections::VecDeque::new()), 0.0);
    }

    #[test]
    fn only_growing_significant_changes_start_a_movement() {
        // speed profile of one movement: up, peak, slow tail above the threshold
        let speeds = [0.0, 0.1, 0.5, 0.9, 0.7, 0.4, 0.2, 0.1, 0.06, 0.04];
        let starts: Vec<bool> = speeds
            .windows(2)
            .map(|w| starting(w[1], w[0], 0.05))
            .collect();
        assert_eq!(
            starts,
            vec![true, true, true, false, false, false, false, false, false]
        );
        // a second movement beginning during the tail is growing again
        assert!(starting(0.15, 0.1, 0.05));
    }
}
