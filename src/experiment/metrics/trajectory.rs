//! The movement as a whole, not step by step: how far the imitator's joint angles are from the
//! demonstration's over time, and how unevenly its timing runs.
//!
//! * **Trajectory RMSE at the best lag** ([`best_lag`]): the reproduction may run a constant time late or
//!   early (its cue, the motor neurons' lag); over lags ℓ from −0.5 to +1 s (a tick at a time) the RMS
//!   over the involved DOF and ticks of `repro[t + ℓ] − demo[t]`, taken where both exist (at least half
//!   of the demonstration), is smallest at the reported lag.
//! * **Time warp** ([`warp_rms`]): at that lag, dynamic time warping of the two (distance: the Euclidean
//!   distance between postures over the involved DOF; Sakoe–Chiba band of ±0.5 s) finds the best
//!   monotone pairing of ticks; the RMS of `i − j` along its path, in seconds, is how far the
//!   reproduction's timing strays from a constant lag (0: it keeps the demonstration's rhythm).

/// The lag ℓ (ticks, positive: the reproduction later) in `[min_lag, max_lag]` at which the RMS of
/// `repro[t + ℓ] − demo[t]` over `dofs` is smallest, with that RMS (radians). Lags whose overlap is
/// shorter than half the demonstration are not considered. None without DOF or overlap.
pub fn best_lag(
    demo: &[Vec<f64>],
    repro: &[Vec<f64>],
    dofs: &[usize],
    min_lag: i64,
    max_lag: i64,
) -> Option<(i64, f64)> {
    if dofs.is_empty() || demo.is_empty() {
        return None;
    }
    let mut best: Option<(i64, f64)> = None;
    for lag in min_lag..=max_lag {
        let (from, to) = overlap(demo.len(), repro.len(), lag);
        if to <= from || 2 * (to - from) < demo.len() {
            continue;
        }
        let mut sq = 0.0;
        for t in from..to {
            let r = &repro[(t as i64 + lag) as usize];
            for &d in dofs {
                sq += (r[d] - demo[t][d]).powi(2);
            }
        }
        let rms = (sq / ((to - from) * dofs.len()) as f64).sqrt();
        if best.is_none_or(|(_, b)| rms < b) {
            best = Some((lag, rms));
        }
    }
    best
}

/// The ticks `t` of the demonstration for which `t + lag` is a tick of the reproduction.
pub fn overlap(demo: usize, repro: usize, lag: i64) -> (usize, usize) {
    let from = (-lag).max(0) as usize;
    let to = (demo as i64).min(repro as i64 - lag).max(0) as usize;
    (from, to)
}

/// Pairs `(demo[t], repro[t + lag])` over the overlap, as two aligned series.
pub fn aligned(demo: &[Vec<f64>], repro: &[Vec<f64>], lag: i64) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let (from, to) = overlap(demo.len(), repro.len(), lag);
    (
        demo[from..to].to_vec(),
        (from..to)
            .map(|t| repro[(t as i64 + lag) as usize].clone())
            .collect(),
    )
}

/// The RMS distance (ticks) from the diagonal of the dynamic-time-warping path between `a` and `b`
/// (equally long), within a Sakoe–Chiba band of `band` ticks; distances between rows over `dofs`.
pub fn warp_rms(a: &[Vec<f64>], b: &[Vec<f64>], dofs: &[usize], band: usize) -> f64 {
    let n = a.len().min(b.len());
    if n < 2 || dofs.is_empty() {
        return 0.0;
    }
    let width = 2 * band + 1;
    // cost[i][k] is the cell (i, j = i + k − band)
    let mut cost = vec![f64::INFINITY; n * width];
    let at = |i: usize, j: usize| -> Option<usize> {
        let k = j as i64 - i as i64 + band as i64;
        (0..width as i64)
            .contains(&k)
            .then(|| i * width + k as usize)
    };
    let dist = |i: usize, j: usize| -> f64 {
        dofs.iter()
            .map(|&d| (a[i][d] - b[j][d]).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    for i in 0..n {
        let lo = i.saturating_sub(band);
        let hi = (i + band).min(n - 1);
        for j in lo..=hi {
            let previous = if i == 0 && j == 0 {
                0.0
            } else {
                let mut p = f64::INFINITY;
                if i > 0
                    && let Some(c) = at(i - 1, j)
                {
                    p = p.min(cost[c]);
                }
                if j > 0
                    && let Some(c) = at(i, j - 1)
                {
                    p = p.min(cost[c]);
                }
                if i > 0
                    && j > 0
                    && let Some(c) = at(i - 1, j - 1)
                {
                    p = p.min(cost[c]);
                }
                p
            };
            let c = at(i, j).expect("inside the band");
            cost[c] = previous + dist(i, j);
        }
    }
    // back from (n − 1, n − 1) to (0, 0)
    let (mut i, mut j) = (n - 1, n - 1);
    let (mut sum, mut count) = (0.0, 0usize);
    loop {
        sum += (i as f64 - j as f64).powi(2);
        count += 1;
        if i == 0 && j == 0 {
            break;
        }
        let mut next = (i, j, f64::INFINITY);
        for (di, dj) in [(1, 1), (1, 0), (0, 1)] {
            if i >= di
                && j >= dj
                && let Some(c) = at(i - di, j - dj)
                && cost[c] < next.2
            {
                next = (i - di, j - dj, cost[c]);
            }
        }
        (i, j) = (next.0, next.1);
    }
    (sum / count as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wave(n: usize, shift: f64, warp: impl Fn(f64) -> f64) -> Vec<Vec<f64>> {
        (0..n)
            .map(|t| {
                let s = warp(t as f64 - shift);
                vec![(s * 0.05).sin(), 0.5 * (s * 0.031).cos(), 7.0]
            })
            .collect()
    }

    #[test]
    fn a_late_copy_is_found_at_its_lag_with_no_error() {
        let demo = wave(400, 0.0, |t| t);
        let repro = wave(480, 30.0, |t| t);
        let (lag, rms) = best_lag(&demo, &repro, &[0, 1], -50, 100).unwrap();
        assert_eq!(lag, 30);
        assert!(rms < 1e-12);
        // an offset in one DOF is its RMSE share
        let off: Vec<Vec<f64>> = repro.iter().map(|r| vec![r[0] + 0.2, r[1], r[2]]).collect();
        let (_, rms) = best_lag(&demo, &off, &[0, 1], -50, 100).unwrap();
        assert!((rms - (0.04f64 / 2.0).sqrt()).abs() < 1e-3, "{rms}");
        assert!(best_lag(&demo, &repro, &[], -5, 5).is_none());
    }

    #[test]
    fn a_constant_rhythm_has_no_warp_and_an_uneven_one_has() {
        let a = wave(300, 0.0, |t| t);
        assert!(warp_rms(&a, &a, &[0, 1], 50) < 1e-12);
        // the second half runs 20 % slow: the path strays from the diagonal by up to 30 ticks
        let b = wave(300, 0.0, |t| {
            if t < 150.0 {
                t
            } else {
                150.0 + (t - 150.0) / 1.2
            }
        });
        let w = warp_rms(&a, &b, &[0, 1], 50);
        assert!(w > 5.0 && w < 30.0, "{w}");
        // the band bounds it
        assert!(warp_rms(&a, &b, &[0, 1], 3) <= 3.0);
    }

    #[test]
    fn overlaps_at_any_lag() {
        assert_eq!(overlap(100, 120, 0), (0, 100));
        assert_eq!(overlap(100, 120, 30), (0, 90));
        assert_eq!(overlap(100, 120, -10), (10, 100));
        assert_eq!(overlap(100, 5, 50), (0, 0));
    }
}
