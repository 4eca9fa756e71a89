//! The paper's open problem, measured: "This problem can easily be overcome by reducing the error
//! margin. However, this decreases the robustness of the system to noisy inputs." (Billard & Matarić
//! 2000, §4). A DRAMA chain — the cerebellum of the paper, one unit per step, every unit linked to every
//! later one it is still active for — learns a sequence of onsets from a few repetitions whose onsets
//! are jittered, and is then replayed from its first unit. A narrow window (small ε) replays the delays
//! precisely but, when the repetitions disagreed, the links into a unit from different earlier units
//! recall it at different moments and it fires again, out of order; a wide window tolerates the
//! disagreement but fires every link up to `ln(1+ε)/|ln d|` ticks early, and the errors add up along
//! the chain. The adaptive window ([`crate::drama::kernel::window`]) gives each link the width its own
//! observed spread asks for.
//!
//! Pure: the DRAMA kernel on plain data, no Bevy. `mimesis epsilon` prints the table README shows.

use crate::drama::kernel::{DramaParams, Network};

/// The experiment's setting: the issue's, where the trade-off bites.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setting {
    /// Cerebellar decay per 10 ms tick.
    pub decay: f64,
    /// Shortest and longest interval between onsets (ticks).
    pub intervals: (u32, u32),
    /// Steps per sequence (units).
    pub steps: usize,
    /// Observed repetitions.
    pub repetitions: usize,
    /// Sequences (seeds) averaged per cell of the table.
    pub sequences: u64,
}

impl Default for Setting {
    fn default() -> Self {
        Setting {
            decay: 0.99,
            intervals: (20, 60),
            steps: 6,
            repetitions: 5,
            sequences: 40,
        }
    }
}

/// How a replay went.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Outcome {
    /// The replayed order against the demonstrated one: the longest common subsequence of the units as
    /// they fired and as they were shown, over the longer of the two (repeats and misses both count).
    pub order: f64,
    /// Mean |replayed − demonstrated| onset over the units that fired (s; the demonstrated onset is
    /// the mean over repetitions).
    pub timing_s: f64,
}

/// A small deterministic generator (xorshift).
struct Rng(u64);

impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    /// An integer in `lo..=hi`.
    fn int(&mut self, lo: i64, hi: i64) -> i64 {
        lo + ((self.unit() * (hi - lo + 1) as f64) as i64).min(hi - lo)
    }
}

fn lcs(a: &[usize], b: &[usize]) -> usize {
    let mut row = vec![0usize; b.len() + 1];
    for &x in a {
        let mut diag = 0;
        for (j, &y) in b.iter().enumerate() {
            let up = row[j + 1];
            row[j + 1] = if x == y {
                diag + 1
            } else {
                row[j + 1].max(row[j])
            };
            diag = up;
        }
    }
    row[b.len()]
}

/// Learn one sequence (seed `seed`, onsets jittered uniformly by up to ±`jitter` ticks in every
/// repetition) with `params`, then replay it from its first unit.
pub fn trial(setting: &Setting, params: DramaParams, jitter: u32, seed: u64) -> Outcome {
    let mut rng = Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);
    let n = setting.steps;
    let mut onsets = vec![0i64; n];
    for k in 1..n {
        onsets[k] = onsets[k - 1] + rng.int(setting.intervals.0 as i64, setting.intervals.1 as i64);
    }
    let span = onsets[n - 1] + setting.intervals.1 as i64 + 2 * jitter as i64 + 10;
    let mut net = Network::new(n, params);
    let mut shown = vec![0.0; n];
    let mut x = vec![0.0; n];
    for _ in 0..setting.repetitions {
        let j = jitter as i64;
        let at: Vec<i64> = onsets
            .iter()
            .enumerate()
            .map(|(k, &t)| if k == 0 { t } else { t + rng.int(-j, j) })
            .collect();
        for (k, &t) in at.iter().enumerate() {
            shown[k] += t as f64 / setting.repetitions as f64;
        }
        net.reset_activity();
        for t in 0..span {
            x.iter_mut()
                .enumerate()
                .for_each(|(k, v)| *v = if at[k] == t { 1.0 } else { 0.0 });
            net.step(&x, true);
        }
    }
    // replay: the first unit is pulsed, the rest is recall
    net.reset_activity();
    let mut fired: Vec<(usize, i64)> = Vec::new();
    let mut previous = vec![0.0; n];
    for t in 0..span + 200 {
        x.iter_mut().for_each(|v| *v = 0.0);
        if t == 0 {
            x[0] = 1.0;
        }
        net.step(&x, false);
        for (k, (&y, &p)) in net.activity().iter().zip(&previous).enumerate() {
            if k > 0 && y >= 1.0 && p < 1.0 {
                fired.push((k, t));
            }
        }
        previous.copy_from_slice(net.activity());
    }
    let order_seq: Vec<usize> = fired.iter().map(|&(k, _)| k).collect();
    let expected: Vec<usize> = (1..n).collect();
    let order = lcs(&order_seq, &expected) as f64 / order_seq.len().max(expected.len()) as f64;
    let mut errors = Vec::new();
    for (k, &at) in shown.iter().enumerate().skip(1) {
        if let Some(&(_, t)) = fired.iter().find(|&&(u, _)| u == k) {
            errors.push((t as f64 - at).abs() * crate::schedule::TICK_SECONDS);
        }
    }
    let timing_s = if errors.is_empty() {
        f64::NAN
    } else {
        errors.iter().sum::<f64>() / errors.len() as f64
    };
    Outcome { order, timing_s }
}

/// The mean outcome over the setting's sequences.
pub fn cell(setting: &Setting, epsilon: f64, adaptive: bool, jitter: u32) -> Outcome {
    let params = DramaParams {
        epsilon,
        theta: 2.0,
        increment: 1.0,
        floor: 1e-4,
        decay: setting.decay,
        adaptive,
    };
    let mut sum = Outcome::default();
    let mut timed = 0.0;
    for seed in 0..setting.sequences {
        let o = trial(setting, params, jitter, 1000 + seed);
        sum.order += o.order;
        if o.timing_s.is_finite() {
            sum.timing_s += o.timing_s;
            timed += 1.0;
        }
    }
    Outcome {
        order: sum.order / setting.sequences as f64,
        timing_s: if timed > 0.0 {
            sum.timing_s / timed
        } else {
            f64::NAN
        },
    }
}

/// The fixed ε grid of the experiment.
pub const FIXED_GRID: [f64; 5] = [0.01, 0.02, 0.05, 0.1, 0.2];
/// The jitters (± ticks).
pub const JITTERS: [u32; 4] = [0, 1, 2, 3];

/// The experiment as rows `(label, [outcome per jitter])`: every fixed ε, then adaptive (its ε is the
/// window of links observed once).
pub fn table(setting: &Setting) -> Vec<(String, Vec<Outcome>)> {
    let mut rows: Vec<(String, Vec<Outcome>)> = FIXED_GRID
        .iter()
        .map(|&e| {
            (
                format!("fixed ε = {e}"),
                JITTERS
                    .iter()
                    .map(|&j| cell(setting, e, false, j))
                    .collect(),
            )
        })
        .collect();
    rows.push((
        "adaptive".into(),
        JITTERS
            .iter()
            .map(|&j| cell(setting, 0.1, true, j))
            .collect(),
    ));
    rows
}

/// The table in Markdown: order and timing error per jitter.
pub fn markdown(setting: &Setting, rows: &[(String, Vec<Outcome>)]) -> String {
    let mut s = format!(
        "DRAMA chain, decay {}, {} steps {}–{} ms apart, {} repetitions, {} sequences per cell; order / timing error (s)\n\n| window |",
        setting.decay,
        setting.steps,
        setting.intervals.0 * 10,
        setting.intervals.1 * 10,
        setting.repetitions,
        setting.sequences
    );
    for j in JITTERS {
        s += &format!(" jitter ±{j} |");
    }
    s += "\n|---|";
    for _ in JITTERS {
        s += "---|";
    }
    s += "\n";
    for (label, cells) in rows {
        s += &format!("| {label} |");
        for c in cells {
            s += &format!(" {:.2} / {:.3} |", c.order, c.timing_s);
        }
        s += "\n";
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// At the model's cerebellar decay (0.94), where one tick of decay (6 %) is wider than the narrow
    /// windows of the grid: there the trade-off bites.
    fn small() -> Setting {
        Setting {
            decay: 0.94,
            ..Setting::default()
        }
    }

    #[test]
    fn adaptive_times_like_the_best_fixed_epsilon_without_jitter_and_keeps_order_with_it() {
        let s = small();
        let fixed_still: Vec<Outcome> = FIXED_GRID.iter().map(|&e| cell(&s, e, false, 0)).collect();
        let fixed_jitter: Vec<Outcome> =
            FIXED_GRID.iter().map(|&e| cell(&s, e, false, 3)).collect();
        let best_timing = fixed_still
            .iter()
            .map(|o| o.timing_s)
            .fold(f64::INFINITY, f64::min);
        let best_order = fixed_jitter.iter().map(|o| o.order).fold(0.0, f64::max);
        let adaptive_still = cell(&s, 0.1, true, 0);
        let adaptive_jitter = cell(&s, 0.1, true, 3);
        assert!(
            adaptive_still.timing_s <= best_timing + 0.002,
            "adaptive {adaptive_still:?}, best fixed timing {best_timing}"
        );
        assert!(
            adaptive_jitter.order >= best_order - 1e-9,
            "adaptive {adaptive_jitter:?}, best fixed order {best_order}"
        );
        // no single fixed ε does both: each times worse without jitter or keeps order worse with it
        for (k, e) in FIXED_GRID.iter().enumerate() {
            let both = fixed_still[k].timing_s <= adaptive_still.timing_s + 0.002
                && fixed_jitter[k].order >= adaptive_jitter.order - 1e-9;
            assert!(
                !both,
                "fixed ε = {e}: {:?} {:?}",
                fixed_still[k], fixed_jitter[k]
            );
        }
        // negative control: narrow fixed windows lose the order of jittered sequences
        assert!(fixed_jitter[0].order < 0.9, "{:?}", fixed_jitter[0]);
    }

    #[test]
    fn at_a_slow_decay_narrow_windows_are_safe() {
        // the setting, decay 0.99: a tick of decay is 1 %, within every window of the grid,
        // so no ε loses order and the narrowest times best; adaptive still times as well
        let s = Setting::default();
        let narrow = cell(&s, 0.02, false, 3);
        assert_eq!(narrow.order, 1.0);
        let adaptive = cell(&s, 0.1, true, 0);
        let best = FIXED_GRID
            .iter()
            .map(|&e| cell(&s, e, false, 0).timing_s)
            .fold(f64::INFINITY, f64::min);
        assert!(adaptive.timing_s <= best + 0.002, "{adaptive:?} vs {best}");
    }

    #[test]
    fn order_counts_repeats_and_misses() {
        assert_eq!(lcs(&[1, 2, 3], &[1, 2, 3]), 3);
        assert_eq!(lcs(&[1, 2, 2, 3], &[1, 2, 3]), 3);
        assert_eq!(lcs(&[2, 1, 3], &[1, 2, 3]), 2);
    }
}
