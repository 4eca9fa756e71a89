//! Expectation: what the previous repetitions of a demonstration showed at the same moment of it.
//!
//! A demonstration is shown several times (Billard & Matarić 2000 §3: each sequence "three times"), each
//! repetition from rest. What the eyes see of one joint at one moment of a repetition is the joint's
//! angle plus noise; the same moment of the previous repetitions saw the same angle with noise of its
//! own. So the temporal cortex reads each recovered angle as the running mean, over the repetitions so
//! far, of the angle recovered at that tick of the repetition: in the k-th repetition its noise is
//! 1/√k of one repetition's, and a small movement that one repetition shows at 4 σ the third shows at
//! 7 σ. Without noise every repetition recovers the same angles bit for bit and the mean is each of
//! them (the running form `m + (x − m)/k` returns `x` exactly when `x = m`).
//!
//! The pooling starts afresh at the first repetition of every observation, and holds only while the
//! repetition is no longer than [`MAX_TICKS`] (memory: 65 DOF × 8 B a tick). A plain kernel: the
//! temporal cortex owns one and pools through it every observed tick.

/// The longest repetition pooled, in ticks (60 s).
pub const MAX_TICKS: usize = 6000;

/// The running mean, tick by tick of a repetition, of the angles recovered in the repetitions so far.
#[derive(Clone, Debug, Default)]
pub struct Expectation {
    /// Row per tick of the repetition, one column per DOF.
    mean: Vec<f64>,
    dofs: usize,
    /// Ticks of the first repetition held (the rows that are the mean of every repetition so far).
    ticks: usize,
    /// The observation pooled: the tick it started.
    observation: Option<u64>,
}

impl Expectation {
    /// Forget every repetition (a new demonstration).
    pub fn clear(&mut self) {
        self.mean.clear();
        self.ticks = 0;
        self.observation = None;
    }

    /// The angles to read at `tick` of `repetition` (both from 0) of the observation that started at
    /// tick `observation`, given the ones recovered now: their running mean with the previous
    /// repetitions' at that tick, written into `out`. Returns how many repetitions that mean is of.
    pub fn pool(
        &mut self,
        observation: u64,
        repetition: u32,
        tick: usize,
        raw: &[f64],
        out: &mut Vec<f64>,
    ) -> u32 {
        out.clear();
        out.extend_from_slice(raw);
        if self.observation != Some(observation) || self.dofs != raw.len() {
            self.clear();
            self.observation = Some(observation);
            self.dofs = raw.len();
        }
        if tick >= MAX_TICKS {
            return 1;
        }
        if repetition == 0 {
            // (a tick the eyes skipped holds the next one seen)
            while self.ticks <= tick {
                self.mean.extend_from_slice(raw);
                self.ticks += 1;
            }
            return 1;
        }
        if tick >= self.ticks {
            return 1;
        }
        let k = f64::from(repetition) + 1.0;
        let row = &mut self.mean[tick * self.dofs..][..self.dofs];
        for (m, o) in row.iter_mut().zip(out.iter_mut()) {
            *m += (*o - *m) / k;
            *o = *m;
        }
        repetition + 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repetitions_are_averaged_tick_by_tick_and_equal_ones_are_kept_exactly() {
        let mut e = Expectation::default();
        let mut out = Vec::new();
        let reps = [[0.3, 1.0], [0.5, 1.0], [0.1, 1.0]];
        for (r, row) in reps.iter().enumerate() {
            for t in 0..3 {
                let x = [row[0] * t as f64, 0.1 + row[1]];
                assert_eq!(e.pool(0, r as u32, t, &x, &mut out), r as u32 + 1);
                let mean: f64 =
                    reps[..=r].iter().map(|q| q[0] * t as f64).sum::<f64>() / (r + 1) as f64;
                assert!((out[0] - mean).abs() < 1e-12, "rep {r} tick {t}: {out:?}");
                assert_eq!(out[1].to_bits(), (0.1f64 + 1.0).to_bits());
            }
        }
        // a new observation starts afresh
        e.pool(50, 0, 0, &[7.0, 7.0], &mut out);
        e.pool(50, 1, 0, &[9.0, 7.0], &mut out);
        assert_eq!(out, vec![8.0, 7.0]);
        // past what the first repetition showed, what is seen is read alone
        assert_eq!(e.pool(50, 1, 5, &[9.0, 7.0], &mut out), 1);
        assert_eq!(out, vec![9.0, 7.0]);
    }
}
