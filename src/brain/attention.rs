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
//! threshold in force is at least [`BACKGROUND_FACTOR`] times the speed noise alone shows, estimated
//! from the median *jitter* (third difference of the seen positions, [`super::vision::jitter`]) of the
//! last two seconds — zero for a clean demonstration, the noise's own level for a noisy one, so that
//! noise alone does not pass for movement. Jitter, unlike speed, stays at the noise level while the
//! body moves smoothly, so continuous motion does not raise the threshold. When [`CONFIRM_TICKS`] consecutive ticks show a movement starting,
//! the inhibition lifts: the gate opens for a window of `attention_window` seconds. The tick the window opens is the movement's **onset** (it pulses
//! the cerebellum); the window's last tick is the **posture** event: the limbs have come to rest in the
//! movement's new posture, which PM learns while the flow is still open. Then the inhibition returns until
//! the next significant change. Two consecutive ticks are required so that a single noisy sample does not
//! open the gate; a fixed window (rather than "open while moving") makes the delay from a movement's onset
//! to its posture the same for every movement, so the cerebellum → PM link replays every posture at the
//! same lag after its onset. A movement that outlasts the window (real, continuous motion) is cut into
//! successive windows, one per movement: a body still speeding up when its window closes is making the
//! same movement, and a new one starts only after it has slowed below [`SLOWED_FRACTION`] of its peak
//! speed (the reversal of an oscillation, the end of a reach) — so an oscillation is cut at its
//! reversals, the same way in every repetition.

use bevy::prelude::*;

use super::vision::{BASELINE_TICKS, Vision, jitter, noise_gain, smoothing_factor};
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

/// A movement has slowed down once its speed falls below this fraction of its peak.
pub const SLOWED_FRACTION: f64 = 0.8;

/// The movement that opened the last window, followed until it slows down: a body in continuous
/// motion that is still speeding up when the window closes is still making the *same* movement, and
/// starts a new one only after it has slowed (a reversal of an oscillation, the end of a reach).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Movement {
    /// Fastest speed since the onset (m/s).
    pub peak: f64,
    /// The movement is still speeding up or at its peak speed (no new movement may start).
    pub ongoing: bool,
}

impl Movement {
    /// A window opened on a movement at this speed.
    pub fn began(&mut self, speed: f64) {
        *self = Self {
            peak: speed,
            ongoing: true,
        };
    }

    /// Follow the movement one tick; returns whether a new movement may start.
    pub fn observe(&mut self, speed: f64, threshold: f64) -> bool {
        self.peak = self.peak.max(speed);
        if speed <= threshold || speed < SLOWED_FRACTION * self.peak {
            self.ongoing = false;
        }
        !self.ongoing
    }
}

/// Ticks of jitter history attention adapts to (2 s).
pub const ADAPTATION_TICKS: usize = 200;
/// The effective threshold is at least this many times the background: the speed that noise alone
/// shows, estimated from the median jitter of the last two seconds (see [`background_speed`]).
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
    /// Recent jitters (m, bounded to [`ADAPTATION_TICKS`]; [`super::vision::jitter`]).
    pub recent: std::collections::VecDeque<f64>,
    /// The threshold in force this tick (m/s).
    pub threshold: f64,
    /// The movement that opened the last window.
    pub movement: Movement,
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

/// The median of `recent`.
pub fn median(recent: &std::collections::VecDeque<f64>) -> f64 {
    if recent.is_empty() {
        return 0.0;
    }
    let mut v: Vec<f64> = recent.iter().copied().collect();
    let k = v.len() / 2;
    *v.select_nth_unstable_by(k, f64::total_cmp).1
}

/// The speed (m/s) noise alone makes the fastest point show: the median recent jitter, turned into
/// a displacement over [`BASELINE_TICKS`] ticks by the filter's [`noise_gain`] (`a`: the eyes'
/// smoothing factor), per second.
pub fn background_speed(recent: &std::collections::VecDeque<f64>, a: f64) -> f64 {
    median(recent) * noise_gain(a) / (BASELINE_TICKS as f64 * TICK_SECONDS)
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
    a.recent.push_back(jitter(vision));
    let background = background_speed(&a.recent, smoothing_factor(params.visual_smoothing));
    a.threshold = params
        .attention_threshold
        .max(BACKGROUND_FACTOR * background);
    let may_start = a.movement.observe(speed, a.threshold);
    let start = may_start && starting(speed, a.speed, a.threshold);
    let (open, event) = step_gate(&mut a.gate, start, window_ticks(&params));
    if event == Some(AttentionEvent::Onset) {
        a.movement.began(speed);
    }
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

    /// Observed points of a body: still, or swinging smoothly (amplitude 0.4 m, period 1.2 s).
    fn points(t: usize, swinging: bool) -> Vec<nalgebra::Vector3<f64>> {
        (0..40)
            .map(|i| {
                let phase = i as f64 * 0.3;
                let swing = if swinging {
                    0.4 * (std::f64::consts::TAU * t as f64 * TICK_SECONDS / 1.2 + phase).sin()
                } else {
                    0.0
                };
                nalgebra::Vector3::new(0.1 * i as f64, 1.0 + swing, 0.2 * swing)
            })
            .collect()
    }

    /// Speeds, thresholds and starting ticks seen by attention over `ticks` of a body with noise.
    fn watch(sigma: f64, smoothing: f64, swinging: bool, ticks: usize) -> (Vec<f64>, Vec<f64>) {
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal};
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(7);
        let normal = Normal::new(0.0, sigma.max(1e-300)).unwrap();
        let a = smoothing_factor(smoothing);
        let mut v = Vision::new();
        let mut recent = std::collections::VecDeque::new();
        let (mut speeds, mut thresholds) = (Vec::new(), Vec::new());
        for t in 0..ticks {
            let mut raw = points(t, swinging);
            if sigma > 0.0 {
                for p in raw.iter_mut() {
                    for k in 0..3 {
                        p[k] += normal.sample(&mut rng);
                    }
                }
            }
            super::super::vision::see(&mut v, &raw, a);
            let (base, back) = v.baseline();
            speeds.push(max_speed(base, &v.smoothed, back));
            if recent.len() == ADAPTATION_TICKS {
                recent.pop_front();
            }
            recent.push_back(jitter(&v));
            thresholds.push(0.02f64.max(BACKGROUND_FACTOR * background_speed(&recent, a)));
        }
        (speeds, thresholds)
    }

    #[test]
    fn noise_alone_never_passes_for_movement() {
        for sigma in [0.003, 0.01, 0.03] {
            for smoothing in [0.0, 0.02, 0.1] {
                let (speeds, thresholds) = watch(sigma, smoothing, false, 4000);
                let passing = (200..speeds.len())
                    .filter(|&t| speeds[t] > thresholds[t])
                    .count();
                assert_eq!(
                    passing, 0,
                    "σ {sigma} smoothing {smoothing}: noise passed {passing} times"
                );
            }
        }
    }

    #[test]
    fn a_smooth_movement_does_not_raise_the_threshold() {
        let (speeds, thresholds) = watch(0.0, 0.02, true, 1000);
        let peak = speeds.iter().cloned().fold(0.0, f64::max);
        let highest = thresholds.iter().cloned().fold(0.0, f64::max);
        assert!(peak > 1.0, "{peak}");
        assert!(
            highest < 0.05 * peak,
            "threshold {highest} against a peak speed of {peak}"
        );
        // with noise, the threshold follows the noise, not the movement
        let (_, still) = watch(0.01, 0.02, false, 1000);
        let (_, moving) = watch(0.01, 0.02, true, 1000);
        let (s, m) = (still[999], moving[999]);
        assert!(
            (m / s - 1.0).abs() < 0.3,
            "noise threshold still {s}, moving {m}"
        );
    }

    #[test]
    fn the_median_of_recent_values() {
        let recent: std::collections::VecDeque<f64> = [5.0, 1.0, 3.0, 2.0, 4.0].into();
        assert_eq!(median(&recent), 3.0);
        assert_eq!(median(&std::collections::VecDeque::new()), 0.0);
    }

    #[test]
    fn a_movement_still_speeding_up_starts_no_new_one() {
        let mut m = Movement::default();
        assert!(
            m.observe(0.1, 0.05),
            "nothing under way: a movement may start"
        );
        m.began(0.1);
        // still speeding up after its window: the same movement
        for v in [0.2, 0.4, 0.6, 0.65] {
            assert!(!m.observe(v, 0.05));
        }
        // past its peak by less than a fifth: still the same
        assert!(!m.observe(0.55, 0.05));
        // slowed down (reversal): the next speeding up is a new movement
        assert!(m.observe(0.3, 0.05));
        assert!(m.observe(0.5, 0.05));
        // a quiet moment also ends it
        m.began(0.2);
        assert!(m.observe(0.04, 0.05));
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
