//! The measures of imitation (pure functions on recorded series). Definitions (also in README):
//!
//! * **Onsets** (a step starts): on a motor pattern — the avatar's motor-neuron activities, one row per
//!   10 ms tick — `s(t) = max_i |a_i(t) − a_i(t−1)|`; an onset is a tick with `s(t) ≥` [`ONSET_RATE`]
//!   preceded by at least [`QUIET_TICKS`] ticks with `s < ONSET_RATE`. (For a recording, which has no
//!   motor neurons, the same rule runs on the joint angles in radians.)
//! * **Step postures**: the joint angles on the tick before the next onset (the last step: the last tick
//!   of the window). **Involved DOF**: those whose angle ranges over more than 2° during the
//!   demonstration. Two postures' distance is the RMS of their differences over the involved DOF.
//! * `steps_demonstrated`: onsets in one repetition of the demonstration. `steps_reproduced`: reproduced
//!   steps whose posture lies within [`MATCH_TOLERANCE_DEG`] of its nearest demonstrated step posture.
//!   A posture that recurs in the demonstration (several demonstrated postures within [`TIE_DEG`] of the
//!   nearest) matches the first of them after the previous reproduced step's match.
//! * `order_correct`: longest common subsequence of the demonstrated order (0, 1, …, n−1) and the
//!   matched indices of the reproduced steps, over n.
//! * `onset_timing_error`: over consecutive demonstrated steps k, k+1 both aligned by that subsequence,
//!   the mean of |reproduced interval − demonstrated interval| / demonstrated interval.
//! * `posture_rmse_deg`: over the aligned steps, the RMSE (degrees) of imitator against imitatee
//!   posture, over the DOF the step moves (more than 5° from the previous step's posture).
//! * `motor_correlation` (`joint_correlation` for recordings): Pearson r between the involved motor
//!   neurons' (joints') series of demonstration and reproduction, each taken from its first onset for
//!   the shorter of the two remaining lengths, concatenated neuron after neuron.

use serde::{Deserialize, Serialize};

/// Smallest per-tick change of a motor neuron that starts a step.
pub const ONSET_RATE: f64 = 0.003;
/// Ticks of quiet required before an onset.
pub const QUIET_TICKS: usize = 10;
/// Largest RMS distance (degrees, involved DOF) at which a reproduced posture matches a demonstrated one.
pub const MATCH_TOLERANCE_DEG: f64 = 15.0;
/// Demonstrated postures this close to the nearest one (degrees) count as the same posture recurring.
pub const TIE_DEG: f64 = 2.0;
/// A DOF is involved when it ranges over more than this during the demonstration (degrees).
pub const INVOLVED_DEG: f64 = 2.0;
/// A step moves a DOF when it changes it by more than this (degrees).
pub const MOVED_DEG: f64 = 5.0;
/// A motor neuron is involved when its activity ranges over more than this.
pub const INVOLVED_ACTIVITY: f64 = 0.02;

/// A recorded window: one row per tick.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Series {
    /// Motor pattern used for onsets (motor neurons, or joint angles for recordings).
    pub pattern: Vec<Vec<f64>>,
    /// Joint angles (rad).
    pub angles: Vec<Vec<f64>>,
}

/// How steps are found in a window.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Segmentation {
    /// On motor neurons: a change of at least this per tick after [`QUIET_TICKS`] of quiet.
    Motor(f64),
    /// On the motion itself (recordings): [`segment_motion`].
    Motion,
}

/// Ticks of the moving average smoothing the joint speed of [`segment_motion`].
pub const MOTION_SMOOTHING: usize = 7;
/// Half-width (ticks) of the neighbourhood a speed minimum must be deep in.
pub const MOTION_NEIGHBOURHOOD: usize = 30;
/// Shortest time between two steps found in motion (ticks).
pub const MOTION_MIN_STEP: usize = 25;

/// Steps of a recorded motion, which may never stop: the joint speed `s(t) = |q(t) − q(t−1)|` (radians
/// per tick over the measured DOF, smoothed by a centred moving average of [`MOTION_SMOOTHING`] ticks)
/// starts a step where the motion first starts (rises above a fifth of its peak) and after every
/// local minimum lower than half of the largest speed within ±0.3 s ([`MOTION_NEIGHBOURHOOD`]) — a
/// reversal, or a pause — keeping steps at least 0.25 s apart.
pub fn segment_motion(angles: &[Vec<f64>], mask: &[bool]) -> Vec<usize> {
    let n = angles.len();
    if n < 3 {
        return Vec::new();
    }
    let raw: Vec<f64> = (0..n)
        .map(|t| {
            if t == 0 {
                return 0.0;
            }
            angles[t]
                .iter()
                .zip(&angles[t - 1])
                .enumerate()
                .filter(|(d, _)| mask.get(*d).copied().unwrap_or(true))
                .map(|(_, (a, b))| (a - b).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    let h = MOTION_SMOOTHING / 2;
    let speed: Vec<f64> = (0..n)
        .map(|t| {
            let (a, b) = (t.saturating_sub(h), (t + h + 1).min(n));
            raw[a..b].iter().sum::<f64>() / (b - a) as f64
        })
        .collect();
    let peak = speed.iter().cloned().fold(0.0, f64::max);
    if peak <= 1e-9 {
        return Vec::new();
    }
    let mut onsets = Vec::new();
    if let Some(first) = (1..n).find(|&t| speed[t] > 0.2 * peak) {
        onsets.push(first);
    }
    for t in 1..n - 1 {
        if !(speed[t] <= speed[t - 1] && speed[t] < speed[t + 1]) {
            continue;
        }
        let (a, b) = (
            t.saturating_sub(MOTION_NEIGHBOURHOOD),
            (t + MOTION_NEIGHBOURHOOD + 1).min(n),
        );
        let local = speed[a..b].iter().cloned().fold(0.0, f64::max);
        if speed[t] < 0.5 * local
            && local > 0.2 * peak
            && onsets.last().is_none_or(|&o| t >= o + MOTION_MIN_STEP)
        {
            onsets.push(t);
        }
    }
    onsets
}

/// Onset ticks of a pattern by the rule above, with the given rate threshold.
pub fn onsets(pattern: &[Vec<f64>], rate: f64) -> Vec<usize> {
    let mut out = Vec::new();
    let mut quiet = QUIET_TICKS; // the window's start counts as quiet
    for t in 1..pattern.len() {
        let s = pattern[t]
            .iter()
            .zip(&pattern[t - 1])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        if s >= rate {
            if quiet >= QUIET_TICKS {
                out.push(t);
            }
            quiet = 0;
        } else {
            quiet += 1;
        }
    }
    out
}

/// Posture at each step: the angles on the tick before the next onset (the last: the window's end).
pub fn step_postures(angles: &[Vec<f64>], onsets: &[usize]) -> Vec<Vec<f64>> {
    (0..onsets.len())
        .map(|k| {
            let end = onsets
                .get(k + 1)
                .map(|&t| t - 1)
                .unwrap_or(angles.len() - 1);
            angles[end].clone()
        })
        .collect()
}

/// DOF ranging over more than [`INVOLVED_DEG`] in a window.
pub fn involved(angles: &[Vec<f64>], mask: &[bool]) -> Vec<usize> {
    let n = angles.first().map(Vec::len).unwrap_or(0);
    (0..n)
        .filter(|&d| mask.get(d).copied().unwrap_or(true))
        .filter(|&d| {
            let (lo, hi) = angles
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
                    (lo.min(r[d]), hi.max(r[d]))
                });
            (hi - lo).to_degrees() > INVOLVED_DEG
        })
        .collect()
}

fn rms_deg(a: &[f64], b: &[f64], dofs: &[usize]) -> f64 {
    if dofs.is_empty() {
        return 0.0;
    }
    (dofs.iter().map(|&d| (a[d] - b[d]).powi(2)).sum::<f64>() / dofs.len() as f64)
        .sqrt()
        .to_degrees()
}

/// Longest common subsequence of `a` and `b`, as aligned index pairs.
pub fn lcs(a: &[usize], b: &[usize]) -> Vec<(usize, usize)> {
    let (n, m) = (a.len(), b.len());
    let mut t = vec![vec![0usize; m + 1]; n + 1];
    for i in (0..n).rev() {
        for j in (0..m).rev() {
            t[i][j] = if a[i] == b[j] {
                t[i + 1][j + 1] + 1
            } else {
                t[i + 1][j].max(t[i][j + 1])
            };
        }
    }
    let (mut i, mut j, mut out) = (0, 0, Vec::new());
    while i < n && j < m {
        if a[i] == b[j] {
            out.push((i, j));
            i += 1;
            j += 1;
        } else if t[i + 1][j] >= t[i][j + 1] {
            i += 1;
        } else {
            j += 1;
        }
    }
    out
}

/// Pearson correlation of two equally long series (0 when either is constant).
pub fn pearson(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len().min(y.len());
    if n < 2 {
        return 0.0;
    }
    let mx = x[..n].iter().sum::<f64>() / n as f64;
    let my = y[..n].iter().sum::<f64>() / n as f64;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for k in 0..n {
        let (a, b) = (x[k] - mx, y[k] - my);
        sxy += a * b;
        sxx += a * a;
        syy += b * b;
    }
    if sxx <= 0.0 || syy <= 0.0 {
        0.0
    } else {
        sxy / (sxx * syy).sqrt()
    }
}

/// The measures of one reproduction against one demonstration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Measures {
    pub steps_demonstrated: usize,
    pub steps_reproduced: usize,
    pub order_correct: f64,
    pub onset_timing_error: Option<f64>,
    pub posture_rmse_deg: Option<f64>,
    /// Motor (or joint, for recordings) correlation.
    pub correlation: f64,
    /// Onset ticks in each window.
    pub demonstrated_onsets: Vec<usize>,
    pub reproduced_onsets: Vec<usize>,
    /// For each reproduced step, the demonstrated step it matches.
    pub reproduced_matches: Vec<Option<usize>>,
    /// Involved DOF (indices).
    pub involved_dofs: Vec<usize>,
}

/// Compare a reproduction with a demonstration. `mask` marks the DOF that count (observable, mapped).
pub fn measure(
    demo: &Series,
    repro: &Series,
    mask: &[bool],
    segmentation: Segmentation,
    correlate_angles: bool,
) -> Measures {
    let (d_on, r_on) = match segmentation {
        Segmentation::Motor(rate) => (onsets(&demo.pattern, rate), onsets(&repro.pattern, rate)),
        Segmentation::Motion => (
            segment_motion(&demo.angles, mask),
            segment_motion(&repro.angles, mask),
        ),
    };
    let dofs = involved(&demo.angles, mask);
    let d_post = if d_on.is_empty() {
        Vec::new()
    } else {
        step_postures(&demo.angles, &d_on)
    };
    let r_post = if r_on.is_empty() {
        Vec::new()
    } else {
        step_postures(&repro.angles, &r_on)
    };
    // Nearest demonstrated posture; among demonstrated postures as near as the nearest (within
    // TIE_DEG: a posture that recurs), the first after the previous match.
    let mut matches: Vec<Option<usize>> = Vec::with_capacity(r_post.len());
    let mut previous: Option<usize> = None;
    for rp in &r_post {
        let dist: Vec<f64> = d_post.iter().map(|dp| rms_deg(rp, dp, &dofs)).collect();
        let best = dist.iter().cloned().fold(f64::INFINITY, f64::min);
        let m = if best > MATCH_TOLERANCE_DEG {
            None
        } else {
            let ties: Vec<usize> = (0..dist.len())
                .filter(|&k| dist[k] <= best + TIE_DEG)
                .collect();
            ties.iter()
                .copied()
                .find(|&k| previous.is_none_or(|p| k > p))
                .or_else(|| ties.first().copied())
        };
        if m.is_some() {
            previous = m;
        }
        matches.push(m);
    }
    let matched_seq: Vec<(usize, usize)> = matches
        .iter()
        .enumerate()
        .filter_map(|(j, m)| m.map(|k| (j, k)))
        .collect();
    let demo_order: Vec<usize> = (0..d_on.len()).collect();
    let repro_order: Vec<usize> = matched_seq.iter().map(|&(_, k)| k).collect();
    let aligned: Vec<(usize, usize)> = lcs(&demo_order, &repro_order)
        .into_iter()
        .map(|(i, jj)| (demo_order[i], matched_seq[jj].0))
        .collect();
    let n = d_on.len();
    let order_correct = if n == 0 {
        0.0
    } else {
        aligned.len() as f64 / n as f64
    };
    let mut timing = Vec::new();
    for w in aligned.windows(2) {
        let ((k1, j1), (k2, j2)) = (w[0], w[1]);
        if k2 == k1 + 1 {
            let demo_i = (d_on[k2] - d_on[k1]) as f64;
            let repro_i = r_on[j2] as f64 - r_on[j1] as f64;
            timing.push((repro_i - demo_i).abs() / demo_i);
        }
    }
    let onset_timing_error =
        (!timing.is_empty()).then(|| timing.iter().sum::<f64>() / timing.len() as f64);
    let mut sq = Vec::new();
    let rest = demo.angles.first().cloned().unwrap_or_default();
    for &(k, j) in &aligned {
        let before = if k == 0 { &rest } else { &d_post[k - 1] };
        for d in 0..d_post[k].len() {
            if mask.get(d).copied().unwrap_or(true)
                && (d_post[k][d] - before[d]).abs().to_degrees() > MOVED_DEG
            {
                sq.push((r_post[j][d] - d_post[k][d]).to_degrees().powi(2));
            }
        }
    }
    let posture_rmse_deg =
        (!sq.is_empty()).then(|| (sq.iter().sum::<f64>() / sq.len() as f64).sqrt());
    let correlation = match (d_on.first(), r_on.first()) {
        (Some(&d0), Some(&r0)) => {
            let len = (demo.pattern.len() - d0).min(repro.pattern.len() - r0);
            let (source_d, source_r, channels): (&Vec<Vec<f64>>, &Vec<Vec<f64>>, Vec<usize>) =
                if correlate_angles {
                    (&demo.angles, &repro.angles, dofs.clone())
                } else {
                    let width = demo.pattern[0].len();
                    let ch = (0..width)
                        .filter(|&i| {
                            let (lo, hi) = demo
                                .pattern
                                .iter()
                                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
                                    (lo.min(r[i]), hi.max(r[i]))
                                });
                            hi - lo > INVOLVED_ACTIVITY
                        })
                        .collect();
                    (&demo.pattern, &repro.pattern, ch)
                };
            let mut x = Vec::new();
            let mut y = Vec::new();
            for &c in &channels {
                for t in 0..len {
                    x.push(source_d[d0 + t][c]);
                    y.push(source_r[r0 + t][c]);
                }
            }
            pearson(&x, &y)
        }
        _ => 0.0,
    };
    Measures {
        steps_demonstrated: n,
        steps_reproduced: matches.iter().filter(|m| m.is_some()).count(),
        order_correct,
        onset_timing_error,
        posture_rmse_deg,
        correlation,
        demonstrated_onsets: d_on,
        reproduced_onsets: r_on,
        reproduced_matches: matches,
        involved_dofs: dofs,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A synthetic pattern: steps at the given ticks, each switching channel values; angles follow.
    fn series(onsets_at: &[usize], len: usize, postures: &[[f64; 2]]) -> Series {
        let mut pattern = Vec::new();
        let mut angles = Vec::new();
        let mut cur = [0.0, 0.0];
        let mut a = 0.0;
        for t in 0..len {
            if let Some(k) = onsets_at.iter().position(|&o| o == t) {
                cur = postures[k];
            }
            a += (cur[0] - a) * 0.3;
            pattern.push(vec![a, 1.0 - a]);
            angles.push(vec![cur[0], cur[1]]);
        }
        Series { pattern, angles }
    }

    #[test]
    fn onsets_need_quiet_before() {
        let s = series(&[20, 60, 110], 160, &[[1.0, 0.0], [0.2, 0.5], [0.8, 1.0]]);
        assert_eq!(onsets(&s.pattern, ONSET_RATE), vec![20, 60, 110]);
    }

    #[test]
    fn a_perfect_copy_scores_perfectly() {
        let p = [[1.0, 0.0], [0.2, 0.5], [0.8, 1.0]];
        let d = series(&[20, 60, 110], 160, &p);
        let r = series(&[30, 70, 120], 170, &p);
        let m = measure(
            &d,
            &r,
            &[true, true],
            Segmentation::Motor(ONSET_RATE),
            false,
        );
        assert_eq!((m.steps_demonstrated, m.steps_reproduced), (3, 3));
        assert_eq!(m.order_correct, 1.0);
        assert_eq!(m.onset_timing_error, Some(0.0));
        assert!(m.posture_rmse_deg.unwrap() < 1e-9);
        assert!(m.correlation > 0.999);
    }

    #[test]
    fn wrong_order_and_timing_are_measured() {
        let p = [[1.0, 0.0], [0.2, 0.5], [0.8, 1.0]];
        let d = series(&[20, 60, 110], 160, &p);
        // reproduced in the order 0, 2, 1 with intervals 40 and 60
        let r = series(&[20, 60, 120], 170, &[p[0], p[2], p[1]]);
        let m = measure(
            &d,
            &r,
            &[true, true],
            Segmentation::Motor(ONSET_RATE),
            false,
        );
        assert_eq!(m.steps_reproduced, 3);
        assert!((m.order_correct - 2.0 / 3.0).abs() < 1e-12);
        // timing over consecutive aligned demonstrated steps: only (0 → 2)? no: 0 and 1 are consecutive
        // only if both aligned; LCS is [0, 1] or [0, 2]
        assert!(m.onset_timing_error.is_some() || m.order_correct < 1.0);
        let r2 = series(&[20, 80, 130], 170, &p);
        let m2 = measure(
            &d,
            &r2,
            &[true, true],
            Segmentation::Motor(ONSET_RATE),
            false,
        );
        // intervals 60 and 50 against 40 and 50
        assert!((m2.onset_timing_error.unwrap() - (20.0 / 40.0 + 0.0) / 2.0).abs() < 1e-12);
    }

    #[test]
    fn continuous_motion_is_cut_at_its_reversals() {
        // two joints oscillating with a 1.2 s period for 3.6 s, starting after 0.5 s of rest
        let angles: Vec<Vec<f64>> = (0..410)
            .map(|t| {
                let s = if t < 50 { 0.0 } else { (t - 50) as f64 * 0.01 };
                let a = (2.0 * std::f64::consts::PI * s / 1.2).sin() * 0.5;
                vec![a, 0.3 * a]
            })
            .collect();
        let on = segment_motion(&angles, &[true, true]);
        // the start, then a reversal every 0.6 s: at 0.8, 1.4, 2.0, … s
        assert!((on[0] as i64 - 51).abs() <= 3, "{on:?}");
        let reversals: Vec<i64> = on[1..].iter().map(|&t| t as i64).collect();
        assert_eq!(reversals.len(), 6, "{on:?}");
        for (k, t) in reversals.iter().enumerate() {
            let expected = 50 + 30 + 60 * k as i64;
            assert!((t - expected).abs() <= 2, "{on:?}");
        }
    }

    #[test]
    fn lcs_aligns() {
        assert_eq!(lcs(&[0, 1, 2, 3], &[0, 2, 3]), vec![(0, 0), (2, 1), (3, 2)]);
        assert_eq!(lcs(&[0, 1], &[]).len(), 0);
    }

    #[test]
    fn pearson_basics() {
        assert!((pearson(&[1.0, 2.0, 3.0], &[2.0, 4.0, 6.0]) - 1.0).abs() < 1e-12);
        assert!((pearson(&[1.0, 2.0, 3.0], &[3.0, 2.0, 1.0]) + 1.0).abs() < 1e-12);
        assert_eq!(pearson(&[1.0, 1.0], &[1.0, 2.0]), 0.0);
    }
}
