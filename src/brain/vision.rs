//! The imitator's eyes: what reaches the temporal cortex and attention.
//!
//! The paper's TC "takes as input the Cartesian coordinates of each joint of the imitatee's limbs in an
//! extrinsic frame of reference". Each tick the eyes sample the world positions of the imitatee's joint
//! centres and marker sites (and nothing else: no angles, no motor neurons), add optional Gaussian noise
//! (σ = `observation_noise`, metres, per coordinate, from the scene's seeded generator) and low-pass
//! filter them with time constant `visual_smoothing` (`p̂ ← p̂ + (1 − e^(−Δt/T))(p − p̂)`), the persistence
//! of vision that keeps a noisy tracker from flickering. The filtered positions of the last
//! [`BASELINE_TICKS`] ticks are kept for attention's change detection.

use bevy::prelude::*;
use nalgebra::Vector3;
use rand_distr::{Distribution, Normal};

use crate::body::{Avatar, Avatars, BodyModel, Segment, SegmentPose, observed_points};
use crate::params::Params;
use crate::rng::SimRng;
use crate::schedule::{TICK_SECONDS, TickSystems};

/// How many ticks back attention compares positions with.
pub const BASELINE_TICKS: usize = 4;

/// The imitator's view of the imitatee.
#[derive(Component, Debug, Clone, Default)]
pub struct Vision {
    /// This tick's filtered positions (joint centres then markers).
    pub smoothed: Vec<Vector3<f64>>,
    /// Filtered positions of the previous ticks, oldest first (at most [`BASELINE_TICKS`]).
    pub past: std::collections::VecDeque<Vec<Vector3<f64>>>,
    /// No sample yet (the first sample initialises the filter).
    pub fresh: bool,
    /// This tick's sample was the first since a reset.
    restarted: bool,
}

impl Vision {
    pub fn new() -> Self {
        Self {
            fresh: true,
            ..Default::default()
        }
    }

    /// Forget the past (the next sample initialises the filter and shows no motion).
    pub fn reset(&mut self) {
        self.fresh = true;
    }

    /// This tick's sample is the first since a reset (what follows the eyes starts afresh too).
    pub fn fresh_since_reset(&self) -> bool {
        self.restarted
    }

    /// The positions [`BASELINE_TICKS`] ticks ago (or the oldest kept), and how many ticks back that is.
    pub fn baseline(&self) -> (&[Vector3<f64>], usize) {
        match self.past.front() {
            Some(p) => (p, self.past.len()),
            None => (&self.smoothed, 1),
        }
    }
}

/// Smoothing factor of the visual filter for time constant `t` (s).
pub fn smoothing_factor(t: f64) -> f64 {
    if t <= 0.0 {
        1.0
    } else {
        1.0 - (-TICK_SECONDS / t).exp()
    }
}

/// Samples the imitatee's joint positions every tick.
pub struct VisionPlugin;

impl Plugin for VisionPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(FixedUpdate, observe_imitatee.in_set(TickSystems::Observe));
    }
}

#[allow(clippy::too_many_arguments)] // a Bevy system: one parameter per resource or query it reads
fn observe_imitatee(
    model: Res<BodyModel>,
    params: Res<Params>,
    avatars: Option<Res<Avatars>>,
    avatar_q: Query<&Avatar>,
    poses: Query<(&Segment, &SegmentPose)>,
    mut vision: Query<&mut Vision>,
    mut rng: ResMut<SimRng>,
    mut raw: Local<Vec<Vector3<f64>>>,
    mut found: Local<Vec<Option<SegmentPose>>>,
) {
    let (Some(avatars), Ok(mut vision)) = (avatars, vision.single_mut()) else {
        return;
    };
    if avatar_q.get(avatars.imitatee).is_err() {
        return;
    }
    observed_points(
        &model.skeleton,
        avatars.imitatee,
        &poses,
        &mut found,
        &mut raw,
    );
    if params.observation_noise > 0.0 {
        let normal = Normal::new(0.0, params.observation_noise).expect("σ validated");
        for p in raw.iter_mut() {
            for k in 0..3 {
                p[k] += normal.sample(&mut rng.0);
            }
        }
    }
    see(&mut vision, &raw, smoothing_factor(params.visual_smoothing));
}

/// One sample through the eyes' filter (`a`: [`smoothing_factor`]); the first sample after a reset
/// initialises it.
pub fn see(v: &mut Vision, raw: &[Vector3<f64>], a: f64) {
    v.restarted = v.fresh || v.smoothed.len() != raw.len();
    if v.restarted {
        v.smoothed.clear();
        v.smoothed.extend_from_slice(raw);
        v.past.clear();
        v.fresh = false;
        return;
    }
    let mut recycled = if v.past.len() >= BASELINE_TICKS {
        v.past.pop_front().unwrap_or_default()
    } else {
        Vec::new()
    };
    recycled.clear();
    recycled.extend(
        v.smoothed
            .iter()
            .zip(raw.iter())
            .map(|(s, r)| s + (r - s) * a),
    );
    let previous = std::mem::replace(&mut v.smoothed, recycled);
    v.past.push_back(previous);
}

/// Jitter: the largest third difference `|p(t) − 3p(t−1) + 3p(t−2) − p(t−3)|` (m) of any filtered
/// point. A smooth movement has almost none (its jerk times Δt³), noise has plenty, so jitter measures
/// the noise in what is seen whether or not the body moves. 0 until three past samples exist.
pub fn jitter(v: &Vision) -> f64 {
    let n = v.past.len();
    if n < 3 {
        return 0.0;
    }
    let (p1, p2, p3) = (&v.past[n - 1], &v.past[n - 2], &v.past[n - 3]);
    v.smoothed
        .iter()
        .enumerate()
        .map(|(i, p)| (p - 3.0 * p1[i] + 3.0 * p2[i] - p3[i]).norm())
        .fold(0.0, f64::max)
}

/// How much larger the noise's displacement over [`BASELINE_TICKS`] ticks is than its third
/// difference, for white noise through the eyes' filter with factor `a`: the ratio of the
/// standard deviations of the two linear filters applied to the filter's impulse response.
pub fn noise_gain(a: f64) -> f64 {
    let a = a.clamp(1e-6, 1.0);
    // the filter's impulse response, long enough for its tail to vanish
    let len = ((20.0 / a).ceil() as usize).clamp(8, 100_000);
    let h: Vec<f64> = (0..len).map(|k| a * (1.0 - a).powi(k as i32)).collect();
    let power = |c: &[f64]| -> f64 {
        (0..len + c.len())
            .map(|t| {
                c.iter()
                    .enumerate()
                    .filter(|&(j, _)| t >= j && t - j < len)
                    .map(|(j, cj)| cj * h[t - j])
                    .sum::<f64>()
                    .powi(2)
            })
            .sum()
    };
    let mut displacement = vec![0.0; BASELINE_TICKS + 1];
    displacement[0] = 1.0;
    displacement[BASELINE_TICKS] = -1.0;
    (power(&displacement) / power(&[1.0, -3.0, 3.0, -1.0])).sqrt()
}
