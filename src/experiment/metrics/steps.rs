//! Steps: where a window's steps start (onsets on motor neurons, or the motion's own segmentation for
//! recordings), the posture each step reaches, which DOF a demonstration involves, and how reproduced
//! steps match demonstrated ones (the longest common subsequence of their order).

use super::{INVOLVED_DEG, MATCH_TOLERANCE_DEG, QUIET_TICKS, TIE_DEG};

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

pub fn rms_deg(a: &[f64], b: &[f64], dofs: &[usize]) -> f64 {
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

/// For each reproduced step posture, the demonstrated step it matches: the nearest demonstrated
/// posture within [`MATCH_TOLERANCE_DEG`]; among demonstrated postures as near as the nearest (within
/// [`TIE_DEG`]: a posture that recurs), the first after the previous match.
pub fn match_steps(
    demonstrated: &[Vec<f64>],
    reproduced: &[Vec<f64>],
    dofs: &[usize],
) -> Vec<Option<usize>> {
    let mut matches = Vec::with_capacity(reproduced.len());
    let mut previous: Option<usize> = None;
    for rp in reproduced {
        let dist: Vec<f64> = demonstrated.iter().map(|dp| rms_deg(rp, dp, dofs)).collect();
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
    matches
}
