//! Correlations between a demonstration and its reproduction, channel by channel: each channel's own
//! Pearson r (centred on its own mean, so that differences between channels' means — an elbow at 90°
//! beside a hip at 10°, a flexor beside an extensor — never count as agreement), then the mean over
//! channels. A channel the reproduction holds constant scores 0. The pooled figure (every channel
//! concatenated into one series) is kept only under its own name.

/// Pearson correlation of two equally long series (0 when either is constant: a series whose values
/// are all equal has no variation to agree with, however its mean rounds).
pub fn pearson(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len().min(y.len());
    if n < 2 {
        return 0.0;
    }
    let constant = |v: &[f64]| v.iter().all(|&a| a == v[0]);
    if constant(&x[..n]) || constant(&y[..n]) {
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

/// The mean over `channels` of each channel's Pearson r between `demo[d0 + t]` and `repro[r0 + t]`,
/// `t < len`. 0 without channels.
pub fn per_channel(
    demo: &[Vec<f64>],
    repro: &[Vec<f64>],
    channels: &[usize],
    (d0, r0): (usize, usize),
    len: usize,
) -> f64 {
    if channels.is_empty() {
        return 0.0;
    }
    let len = len
        .min(demo.len().saturating_sub(d0))
        .min(repro.len().saturating_sub(r0));
    let mut total = 0.0;
    let (mut x, mut y) = (Vec::with_capacity(len), Vec::with_capacity(len));
    for &c in channels {
        x.clear();
        y.clear();
        for t in 0..len {
            x.push(demo[d0 + t][c]);
            y.push(repro[r0 + t][c]);
        }
        total += pearson(&x, &y);
    }
    total / channels.len() as f64
}

/// The pooled Pearson r: every channel's series concatenated, one after another (not centred per
/// channel: channels with different means agree with each other).
pub fn pooled(
    demo: &[Vec<f64>],
    repro: &[Vec<f64>],
    channels: &[usize],
    (d0, r0): (usize, usize),
    len: usize,
) -> f64 {
    let len = len
        .min(demo.len().saturating_sub(d0))
        .min(repro.len().saturating_sub(r0));
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for &c in channels {
        for t in 0..len {
            x.push(demo[d0 + t][c]);
            y.push(repro[r0 + t][c]);
        }
    }
    pearson(&x, &y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pearson_basics() {
        assert!((pearson(&[1.0, 2.0, 3.0], &[2.0, 4.0, 6.0]) - 1.0).abs() < 1e-12);
        assert!((pearson(&[1.0, 2.0, 3.0], &[3.0, 2.0, 1.0]) + 1.0).abs() < 1e-12);
        assert_eq!(pearson(&[1.0, 1.0], &[1.0, 2.0]), 0.0);
    }

    #[test]
    fn channel_means_do_not_count_as_agreement() {
        // two channels far apart in mean; the reproduction holds both constant at their means
        let demo: Vec<Vec<f64>> = (0..100)
            .map(|t| {
                vec![
                    1.5 + 0.1 * (t as f64 * 0.2).sin(),
                    0.2 + 0.1 * (t as f64 * 0.3).cos(),
                ]
            })
            .collect();
        let flat: Vec<Vec<f64>> = (0..100).map(|_| vec![1.5, 0.2]).collect();
        let noisy: Vec<Vec<f64>> = (0..100)
            .map(|t| {
                vec![
                    1.5 + 0.01 * ((t * 7919) % 13) as f64,
                    0.2 + 0.01 * ((t * 104729) % 11) as f64,
                ]
            })
            .collect();
        // pooled, the means alone give a high r; per channel, a constant or unrelated channel scores ~0
        assert!(pooled(&demo, &noisy, &[0, 1], (0, 0), 100) > 0.9);
        assert_eq!(per_channel(&demo, &flat, &[0, 1], (0, 0), 100), 0.0);
        assert!(per_channel(&demo, &noisy, &[0, 1], (0, 0), 100).abs() < 0.3);
        // a faithful copy, shifted in mean, scores 1
        let copy: Vec<Vec<f64>> = demo.iter().map(|r| vec![r[0] + 0.3, r[1] * 2.0]).collect();
        assert!((per_channel(&demo, &copy, &[0, 1], (0, 0), 100) - 1.0).abs() < 1e-9);
    }
}
