//! Steps: where a window's steps start (onsets on motor neurons, or the motion's own segmentation for
//! recordings), the posture each step reaches, which DOF a demonstration involves, and how reproduced
//! steps match demonstrated ones (the longest common subsequence of their order).

use super::{INVOLVED_DEG, MATCH_TOLERANCE_DEG, QUIET_RATE, QUIET_TICKS, TIE_DEG};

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
    let speed = motion_speed(angles, mask);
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
        let local = local_peak(&speed, t);
        if speed[t] < 0.5 * local
            && local > 0.2 * peak
            && onsets.last().is_none_or(|&o| t >= o + MOTION_MIN_STEP)
        {
            onsets.push(t);
        }
    }
    onsets
}

/// A reproduced step boundary is looked for this near (ticks) to where the demonstration's is.
pub const GUIDE_TICKS: usize = 15;

/// Steps of a reproduced recording, looked for where the demonstration's are (`demonstrated`, at the
/// trajectory's best `lag`): the reproduction's own motion start (as [`segment_motion`]); for each later
/// demonstrated boundary t, the moment within ±[`GUIDE_TICKS`] of t + lag (after the previous one) at
/// which the reproduction is nearest the demonstrated posture at t (over the DOF of `mask`) — the
/// moment it reproduces that step's end, if it does (whether it is near enough is the posture match's
/// to decide); then the reproduction's own boundaries ([`segment_motion`]) that none of those is near:
/// extra steps. Guided, because the speed minima of a pause or reversal a faithful reproduction shares
/// can fall either side of a fixed depth threshold or a few ticks apart in fast motion, where a few
/// ticks are many degrees.
pub fn segment_guided(
    angles: &[Vec<f64>],
    demo: &[Vec<f64>],
    mask: &[bool],
    demonstrated: &[usize],
    lag: i64,
) -> Vec<usize> {
    let own = segment_motion(angles, mask);
    let n = angles.len();
    if own.is_empty() || n < 3 {
        return own;
    }
    let dofs: Vec<usize> = (0..angles[0].len())
        .filter(|&d| mask.get(d).copied().unwrap_or(true))
        .collect();
    let mut out = vec![own[0]];
    for &t in demonstrated.iter().skip(1) {
        let Some(target) = t.checked_sub(1).and_then(|k| demo.get(k)) else {
            continue;
        };
        let centre = t as i64 + lag;
        let (a, b) = (
            (centre - GUIDE_TICKS as i64).max(1) as usize,
            ((centre + GUIDE_TICKS as i64 + 1).max(0) as usize).min(n),
        );
        let found = (a..b)
            .filter(|&u| out.last().is_none_or(|&o| u > o))
            .min_by(|&x, &y| {
                rms_deg(&angles[x - 1], target, &dofs).total_cmp(&rms_deg(
                    &angles[y - 1],
                    target,
                    &dofs,
                ))
            });
        out.extend(found);
    }
    let guided = out.clone();
    for &u in own.iter().skip(1) {
        if guided.iter().all(|&g| g.abs_diff(u) >= MOTION_MIN_STEP) {
            out.push(u);
        }
    }
    out.sort_unstable();
    out
}

/// The largest speed within ±[`MOTION_NEIGHBOURHOOD`] of `t`.
fn local_peak(speed: &[f64], t: usize) -> f64 {
    let (a, b) = (
        t.saturating_sub(MOTION_NEIGHBOURHOOD),
        (t + MOTION_NEIGHBOURHOOD + 1).min(speed.len()),
    );
    speed[a..b].iter().cloned().fold(0.0, f64::max)
}

/// The joint speed of [`segment_motion`]: `|q(t) − q(t−1)|` over the DOF of `mask`, smoothed by a
/// centred moving average of [`MOTION_SMOOTHING`] ticks.
pub fn motion_speed(angles: &[Vec<f64>], mask: &[bool]) -> Vec<f64> {
    let n = angles.len();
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
    (0..n)
        .map(|t| {
            let (a, b) = (t.saturating_sub(h), (t + h + 1).min(n));
            raw[a..b].iter().sum::<f64>() / (b - a) as f64
        })
        .collect()
}

/// Onset ticks of a motor pattern and the joint angles it moves: a step is a displacement of some
/// joint's angle by at least `change` (rad) from where it was when the pattern was last quiet
/// ([`QUIET_TICKS`] ticks with every channel's rate under [`QUIET_RATE`]; the window's start counts as
/// quiet), and its onset the first tick after that quiet on which the pattern moved. Dated back to where
/// the pattern left the quiet, so a step commanded at once and one ramped over a segment start on the
/// same tick. The size is judged on the angles, not on the motor neurons: a neuron's change per degree
/// depends on the joint's range (a 5° step of an elbow, whose range is 150°, changes its neurons by
/// 0.01, a 5° turn of the waist, whose range is 40°, by nearly four times that).
pub fn onsets(pattern: &[Vec<f64>], angles: &[Vec<f64>], change: f64) -> Vec<usize> {
    let mut out = Vec::new();
    let (mut quiet, mut armed, mut reference, mut moved) = (QUIET_TICKS, true, 0usize, None);
    for t in 1..pattern.len() {
        let rate = pattern[t]
            .iter()
            .zip(&pattern[t - 1])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        if rate < QUIET_RATE {
            quiet += 1;
            if quiet >= QUIET_TICKS {
                armed = true;
                reference = t;
                moved = None;
            }
        } else {
            quiet = 0;
            if armed && moved.is_none() {
                moved = Some(t);
            }
        }
        let displaced = match (angles.get(t), angles.get(reference)) {
            (Some(now), Some(then)) => now
                .iter()
                .zip(then)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max),
            _ => 0.0,
        };
        if let (true, Some(onset)) = (armed, moved)
            && displaced >= change
        {
            out.push(onset);
            armed = false;
            moved = None;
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
        let dist: Vec<f64> = demonstrated
            .iter()
            .map(|dp| rms_deg(rp, dp, dofs))
            .collect();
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
