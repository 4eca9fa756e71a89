//! Perceptual constancy: what the temporal cortex reports of each joint is stable when the joint is
//! still and follows it when it moves, whatever the noise in what the eyes see.
//!
//! Noise in the observed positions becomes noise in the recovered angles in inverse proportion to the
//! lever of the points that reveal them: a few millimetres are a fraction of a degree at the elbow
//! (a 26 cm forearm) and several degrees at a fingertip (a 2 cm phalanx) or in the twist of an upper arm
//! (seen by a 3.5 cm epicondyle). So each DOF is judged on its own scale:
//!
//! * **its noise**: the standard deviation of the third difference of its recovered angle,
//!   `θ(t) − 3θ(t−1) + 3θ(t−2) − θ(t−3)`, from the median of its absolute value over the last
//!   [`NOISE_TICKS`] ticks (a smooth movement has almost no third difference, noise plenty; the median
//!   ignores the jerk of a movement's start); the eyes' low-pass filter shapes how that noise shows in
//!   every average ([`Filtered`], which also skips the filter's start-up after a reset). The noise of
//!   an angle depends on the pose — a shoulder's flexion is eight times noisier with the arm raised
//!   sideways — so each third difference is taken in units of the angle's **gain** at its tick
//!   ([`super::angle_noise`]: how the points' noise propagates into it), the median is of those, and
//!   the noise now is that scale times the present gain. A DOF noisier than [`UNRESOLVED_NOISE`] per
//!   tick is not [`resolved`](Constancy::resolved): nothing is read from it. In units of its gain
//!   every joint's noise is the same one, the eyes', so while the window fills (the first
//!   [`NOISE_TICKS`] ticks ever seen) no joint's estimate is taken below the median of all the joints'
//!   (those with a gain): the median of some sixty estimates of a dozen samples each is far steadier
//!   than any one, and a joint whose own young estimate came out low — often 30 % low, the
//!   false starts at a first repetition's start — is judged against it instead. Where the first-order
//!   gains underrate a joint's noise (fingertips) its own estimate is the higher and stands; once the
//!   window is full, each joint's own, though no lower than [`POOLED_FLOOR`] of that median. Over 72
//!   generated scenes: 51 → 54 met the bar at 3 mm, 46 → 50 at 10 mm;
//! * **its movement** ([`Constancy::motion`]): every split of the ticks since its last posture into
//!   *before* and *after* — the likelihood-ratio test of a change in its mean — in units of `sigmas`
//!   standard deviations of that difference under noise alone, each side's noise from its own ticks'
//!   gains (so a joint whose noise just fell is not taken to move by its noisier past), and of a floor
//!   rate. Big moves are seen at once, small moves in heavy noise later; the maximum-likelihood split
//!   **dates** the movement's start, so one seen late is known to have started earlier;
//! * **what is seen** of it: the mean of the last `span` angles (the fewest ticks, at most [`MAX_SPAN`],
//!   that bring the mean's noise down to [`TARGET_NOISE`]), which what is seen follows only when they
//!   differ by more than [`HYSTERESIS`] standard deviations of that mean: noise alone almost never moves
//!   it, a real movement does at once;
//! * **the shape of a movement** ([`Constancy::bend`]): how far its smoothed angle strays from the
//!   straight line in time between a segment's ends, against a [`tolerance`](Constancy::tolerance) of
//!   [`BEND_SIGMAS`] standard deviations (and no less than what attention asks). Where the angles are
//!   the mean of several repetitions ([`super::expectation`]), a bend is judged against the tolerance
//!   one repetition's noise gives (its noise when last read alone, over the span it had then), so that
//!   the first repetition and the sharper later ones cut a movement alike: cut finer, the later ones
//!   learned segments of their own that the replay then ramped through (held-out seeds at 10 mm 202 →
//!   206, none lost);
//! * **a posture** ([`Constancy::posture_at`]): each DOF's angle where a segment ended, read centred
//!   (without the smoothing's lag) where the later angles are seen; kept at the previous posture's
//!   value for a DOF that did not move meanwhile, and at the joint's neutral angle (0) when it is within
//!   its noise of it — the first posture of a trial too, though its mean is short: before, a still
//!   joint kept its first short mean (up to 9° off under 10 mm) in every posture learned, and the
//!   imitator replayed it (spurious motion over 864 generated scenes a level 0.43° → 0.26° at 3 mm,
//!   0.62° → 0.30° at 10 mm; the bar 832 → 830 and 841 → 843).

/// A posture's angle within [`POSTURE_SIGMAS`] of its `noise` of the joint's neutral angle (0) is at
/// neutral.
fn at_neutral_within(angle: f64, noise: f64) -> f64 {
    if angle.abs() < POSTURE_SIGMAS * noise {
        0.0
    } else {
        angle
    }
}

/// The fewest ticks, at most [`MAX_SPAN`], whose mean brings a noise of `jitter` a tick down to
/// [`TARGET_NOISE`].
fn span_for(jitter: f64, filtered: &Filtered) -> usize {
    let mut m = 1;
    while m < MAX_SPAN && filtered.mean[m] * jitter > TARGET_NOISE {
        m += 1;
    }
    m
}

/// The last [`HISTORY`] angles of every DOF, one column per DOF, each column written twice (at `p`
/// and `p + HISTORY`) so that any run of recent angles is one contiguous slice, oldest first: the
/// per-tick tests read columns, and a row per tick would be a pointer per angle.
#[derive(Clone, Debug, Default)]
struct Columns {
    data: Vec<f64>,
    dofs: usize,
    /// Where the next angle goes (0..HISTORY).
    next: usize,
    /// Angles held (at most HISTORY).
    len: usize,
}

/// The distance between two columns: two histories and a cache line more, because at exactly two
/// histories (4 KiB) every column's slot of the same tick maps to the same set of the L1 cache, and
/// the 65 writes of a tick evicted one another.
const COLUMN_STRIDE: usize = 2 * HISTORY + 8;

impl Columns {
    fn push(&mut self, row: &[f64]) {
        if self.dofs != row.len() {
            *self = Columns {
                data: vec![0.0; row.len() * COLUMN_STRIDE],
                dofs: row.len(),
                ..Default::default()
            };
        }
        let p = self.next;
        for (d, &v) in row.iter().enumerate() {
            self.data[d * COLUMN_STRIDE + p] = v;
            self.data[d * COLUMN_STRIDE + p + HISTORY] = v;
        }
        self.next = (p + 1) % HISTORY;
        self.len = (self.len + 1).min(HISTORY);
    }

    /// DOF `d`'s angles held, oldest first.
    /// Push a row equal to every angle held (a full history of one row): only the position moves.
    fn push_same(&mut self) {
        self.next = (self.next + 1) % HISTORY;
    }

    fn column(&self, d: usize) -> &[f64] {
        // the newest is at `next − 1 (+ HISTORY)`
        let end = self.next + HISTORY;
        &self.data[d * COLUMN_STRIDE..][end - self.len..end]
    }
}

/// Every DOF's last [`NOISE_TICKS`] absolute third differences (in units of their gain), as bit
/// patterns: DOF-major, written round robin. They are ≥ 0, so their bits order as their values, and a
/// median needs no order among them: the slots held are read as they lie.
#[derive(Clone, Debug, Default)]
struct Thirds {
    bits: Vec<u64>,
    next: usize,
    len: usize,
}

impl Thirds {
    fn new(dofs: usize) -> Thirds {
        Thirds {
            bits: vec![0; dofs * NOISE_TICKS],
            ..Default::default()
        }
    }

    /// DOF `d`'s value of the row being written.
    fn set(&mut self, d: usize, value: f64) {
        self.bits[d * NOISE_TICKS + self.next] = value.to_bits();
    }

    /// The row written: the oldest is forgotten once [`NOISE_TICKS`] are held.
    fn advance(&mut self) {
        self.next = (self.next + 1) % NOISE_TICKS;
        self.len = (self.len + 1).min(NOISE_TICKS);
    }

    /// DOF `d`'s values held, in no order.
    fn of(&self, d: usize) -> &[u64] {
        &self.bits[d * NOISE_TICKS..][..self.len]
    }
}

/// A double-ended queue of (tick number, value) for [`Extremes`]: a vector and the index of its front,
/// compacted once the popped front is as long as the rest — contiguous, with no wrap-around to
/// test at every access as a ring's.
#[derive(Clone, Debug, Default)]
struct Monotone {
    items: Vec<(usize, f64)>,
    head: usize,
}

impl Monotone {
    #[inline]
    fn front(&self) -> Option<&(usize, f64)> {
        self.items.get(self.head)
    }

    #[inline]
    fn back(&self) -> Option<&(usize, f64)> {
        self.items[self.head..].last()
    }

    #[inline]
    fn back_mut(&mut self) -> Option<&mut (usize, f64)> {
        self.items[self.head..].last_mut()
    }

    #[inline]
    fn pop_front(&mut self) {
        if self.head < self.items.len() {
            self.head += 1;
        }
    }

    #[inline]
    fn pop_back(&mut self) {
        if self.head < self.items.len() {
            self.items.pop();
        }
    }

    #[inline]
    fn push_back(&mut self, item: (usize, f64)) {
        if self.head >= 64 && 2 * self.head >= self.items.len() {
            self.items.drain(..self.head);
            self.head = 0;
        }
        self.items.push(item);
    }

    fn iter(&self) -> std::slice::Iter<'_, (usize, f64)> {
        self.items[self.head..].iter()
    }
}

/// The least and greatest of a DOF's angles, and the least of its squared gains, over the ticks its
/// movement is judged over (those since its last posture): monotone queues of (tick number, value),
/// so that [`Constancy::motion`]'s bound costs a lookup per DOF instead of a pass over its window.
/// Each queue's front, once entries older than the window are skipped, is the window's extreme.
#[derive(Clone, Debug, Default)]
struct Extremes {
    low: Monotone,
    high: Monotone,
    quietest: Monotone,
}

impl Extremes {
    fn push(&mut self, seq: usize, angle: f64, gain2: f64) {
        // NaN is skipped, as `f64::min` and `max` skip it
        fn push_least(q: &mut Monotone, seq: usize, v: f64) {
            if v.is_nan() {
                return;
            }
            while q.back().is_some_and(|&(_, b)| b >= v) {
                q.pop_back();
            }
            q.push_back((seq, v));
        }
        push_least(&mut self.low, seq, angle);
        push_least(&mut self.quietest, seq, gain2);
        if !angle.is_nan() {
            while self.high.back().is_some_and(|&(_, b)| b <= angle) {
                self.high.pop_back();
            }
            self.high.push_back((seq, angle));
        }
    }

    /// Push the value every entry held has had (the window's extremes are that one entry): only its
    /// tick number moves.
    fn push_same(&mut self, seq: usize) {
        for q in [&mut self.low, &mut self.high, &mut self.quietest] {
            if let Some(back) = q.back_mut() {
                back.0 = seq;
            }
        }
    }

    /// Forget the entries before tick number `start`.
    fn forget_before(&mut self, start: usize) {
        for q in [&mut self.low, &mut self.high, &mut self.quietest] {
            while q.front().is_some_and(|&(s, _)| s < start) {
                q.pop_front();
            }
        }
    }

    /// The window's (least angle, greatest angle, least squared gain) from tick number `start` on.
    fn from(&self, start: usize) -> (f64, f64, f64) {
        // (the front, unless a posture moved the window's start since the last push)
        let first = |q: &Monotone, empty: f64| match q.front() {
            Some(&(s, v)) if s >= start => v,
            _ => q
                .iter()
                .find(|&&(s, _)| s >= start)
                .map_or(empty, |&(_, v)| v),
        };
        (
            first(&self.low, f64::INFINITY),
            first(&self.high, f64::NEG_INFINITY),
            first(&self.quietest, f64::INFINITY),
        )
    }
}

/// Ticks of third differences the noise estimate looks back over (2 s).
pub const NOISE_TICKS: usize = 200;
/// The noise estimate is refreshed every this many ticks.
pub const NOISE_EVERY: usize = 20;
/// Angles kept (ticks): the longest stretch a movement's change is judged over.
pub const HISTORY: usize = 256;
/// Angles seen since a reset before motion is judged.
pub const SETTLE_TICKS: usize = 4;
/// A joint noisier than this per tick (rad, 17°) is not attended ([`Constancy::resolved`]): a distal
/// phalanx at 3 mm of noise has 11–13° a tick and must be attended (the bar asks for fingers up to
/// 3 mm), at 5 mm about 20°, at 10 mm about 40°, its errors far from Gaussian. At 11.5° (0.2, before)
/// a fingertip's estimate crossed the line from one repetition to the next, so its step was seen in
/// one of three and lost: over 72 generated scenes 57 → 60 met the bar at 3 mm and 51 → 60 at 10 mm
/// (wrists and ankles near the line), on 72 others 62 → 62 and 45 → 56; 0.4 changed nothing more.
pub const UNRESOLVED_NOISE: f64 = 0.3;
/// Third differences the first noise estimate needs.
pub const NOISE_SAMPLES: usize = 12;
/// The mean a DOF is seen through is taken over enough ticks for its noise to fall to this (rad, 1°).
pub const TARGET_NOISE: f64 = 0.0175;
/// The longest mean for what is seen (ticks).
pub const MAX_SPAN: usize = 32;
/// What is seen follows its mean when they differ by more than this many standard deviations.
pub const HYSTERESIS: f64 = 5.0;
/// A DOF is part of a new posture when its mean moved since the last posture by more than this many
/// standard deviations of the difference.
pub const POSTURE_SIGMAS: f64 = 4.0;
/// A movement bends where a DOF strays from a straight line by more than this many standard deviations
/// of the difference of two smoothed angles (and more than the least tolerance attention asks for):
/// judged at every tick of every segment, on every DOF, so far out in the noise's tail.
pub const BEND_SIGMAS: f64 = 6.0;

/// How white noise on the observed positions, low-pass filtered by the eyes (smoothing factor `a`),
/// shows in the quantities constancy uses, relative to the standard deviation of its third difference:
/// the standard deviation of the mean of `n` consecutive samples (`mean[n]`, n ≤ [`HISTORY`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Filtered {
    pub mean: Vec<f64>,
    /// `mean[n]²`, read by the change-point test at every split.
    pub mean2: Vec<f64>,
    /// Per length `len`, the least `mean[a]² + mean[len − a]²` over the splits `0 < a < len`: the
    /// test's tightest bound, which tells when a DOF's range cannot beat the strongest so far.
    pub least_spread2: Vec<f64>,
    /// Samples after the filter restarts (from one raw sample) before its output's noise is the
    /// stationary one these ratios describe (the start's excess variance, `(1 − a)^{2t}`, under 1 %).
    pub transient: usize,
}

impl Filtered {
    /// The ratios for smoothing factor `a` (1: no filter).
    pub fn new(a: f64) -> Filtered {
        let a = a.clamp(1e-3, 1.0);
        let len = ((30.0 / a).ceil() as usize).clamp(8, 30_000);
        // the filter's impulse response
        let h: Vec<f64> = (0..len).map(|k| a * (1.0 - a).powi(k as i32)).collect();
        // the variance of a sum over the filtered noise of `c` (consecutive coefficients), from the
        // autocorrelation of the filtered noise
        let acf: Vec<f64> = (0..2 * HISTORY + 4)
            .map(|lag| {
                (0..len.saturating_sub(lag))
                    .map(|k| h[k] * h[k + lag])
                    .sum()
            })
            .collect();
        let sd = |c: &[f64]| -> f64 {
            let mut v = 0.0;
            for (i, ci) in c.iter().enumerate() {
                for (j, cj) in c.iter().enumerate() {
                    v += ci * cj * acf[i.abs_diff(j)];
                }
            }
            v.max(0.0).sqrt()
        };
        let third = sd(&[1.0, -3.0, 3.0, -1.0]);
        // a mean of n: Σᵢⱼ acf(|i − j|) / n² = (n·acf(0) + 2 Σₗ (n − l)·acf(l)) / n², in O(n)
        let mean = (0..=HISTORY)
            .map(|n| {
                let n = n.max(1);
                let v =
                    n as f64 * acf[0] + 2.0 * (1..n).map(|l| (n - l) as f64 * acf[l]).sum::<f64>();
                (v / (n * n) as f64).max(0.0).sqrt() / third
            })
            .collect::<Vec<f64>>();
        let mean2: Vec<f64> = mean.iter().map(|m| m.powi(2)).collect();
        let least_spread2 = (0..=HISTORY)
            .map(|len| {
                (1..len)
                    .map(|a| mean2[a] + mean2[len - a])
                    .fold(f64::INFINITY, f64::min)
            })
            .collect();
        let transient = if a >= 1.0 {
            0
        } else {
            (0.01f64.ln() / (2.0 * (1.0 - a).ln())).ceil() as usize
        };
        Filtered {
            mean,
            mean2,
            least_spread2,
            transient,
        }
    }
}

/// The median of `v` (0 when empty).
pub fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let k = v.len() / 2;
    *v.select_nth_unstable_by(k, f64::total_cmp).1
}

/// [`median`] of values that are all ≥ 0 (or NaN without a sign), through their bit patterns: for
/// them the order of `f64::total_cmp` is the order of the bits as integers, which are cheaper to
/// select among. The same value as [`median`]; any other input goes to it.
pub fn median_of_magnitudes(v: &[f64], bits: &mut Vec<u64>) -> f64 {
    bits.clear();
    bits.extend(v.iter().map(|x| x.to_bits()));
    if bits.iter().any(|&b| b >> 63 != 0) {
        let mut v = v.to_vec();
        return median(&mut v);
    }
    if bits.is_empty() {
        return 0.0;
    }
    let k = bits.len() / 2;
    f64::from_bits(*bits.select_nth_unstable(k).1)
}

/// [`median_of_magnitudes`] of the values whose bit patterns are `v` (in any order).
pub fn median_of_magnitude_bits(v: &[u64], scratch: &mut Vec<u64>) -> f64 {
    median_of_magnitude_bits_near(v, None, scratch)
}

/// [`median_of_magnitude_bits`], found from a `guess` near it (the last median of a window that has
/// since changed by a tenth): the same value, whatever the guess.
pub fn median_of_magnitude_bits_near(v: &[u64], guess: Option<u64>, scratch: &mut Vec<u64>) -> f64 {
    let signed = || {
        let mut values: Vec<f64> = v.iter().map(|&b| f64::from_bits(b)).collect();
        median(&mut values)
    };
    if v.is_empty() {
        return 0.0;
    }
    let k = v.len() / 2;
    let Some(guess) = guess else {
        if v.iter().any(|&b| b >> 63 != 0) {
            return signed();
        }
        scratch.clear();
        scratch.extend_from_slice(v);
        return f64::from_bits(*scratch.select_nth_unstable(k).1);
    };
    let (below, equal, any) = count_around(v, guess);
    if any >> 63 != 0 {
        return signed();
    }
    f64::from_bits(kth_from_counts(v, k, guess, below, equal, scratch))
}

/// How near the guess the `k`-th value must lie for [`kth_near`] to keep it in a short sorted buffer.
const NEAR: usize = 16;

/// The `k`-th smallest (from 0) of `v`, from a guess near it. One pass counts the values below and equal
/// to the guess: if the `k`-th is the guess, that is it; otherwise it is the `j`-th nearest to the guess
/// on the side it lies, kept in a sorted buffer of `j` while the side is read once more — a few hundred
/// comparisons where a selection moves every value several times. A `j` beyond [`NEAR`] is selected.
pub fn kth_near(v: &[u64], k: usize, guess: u64, scratch: &mut Vec<u64>) -> u64 {
    let (below, equal, _) = count_around(v, guess);
    kth_from_counts(v, k, guess, below, equal, scratch)
}

/// One pass over `v`: how many values lie below the guess, how many equal it, and every value's bits
/// or-ed together (whose top bit tells whether any has a sign).
fn count_around(v: &[u64], guess: u64) -> (usize, usize, u64) {
    let (mut below, mut equal, mut any) = (0usize, 0usize, 0u64);
    for &b in v {
        below += usize::from(b < guess);
        equal += usize::from(b == guess);
        any |= b;
    }
    (below, equal, any)
}

/// [`kth_near`] once the values below and equal to the guess are counted.
fn kth_from_counts(
    v: &[u64],
    k: usize,
    guess: u64,
    below: usize,
    equal: usize,
    scratch: &mut Vec<u64>,
) -> u64 {
    if below <= k && k < below + equal {
        return guess;
    }
    scratch.clear();
    if k < below {
        let j = below - k;
        if j <= NEAR {
            return nearest(v, j, |b| b < guess, |a, b| a > b);
        }
        scratch.extend(v.iter().copied().filter(|&b| b < guess));
        *scratch.select_nth_unstable(k).1
    } else {
        let j = k - below - equal + 1;
        if j <= NEAR {
            return nearest(v, j, |b| b > guess, |a, b| a < b);
        }
        scratch.extend(v.iter().copied().filter(|&b| b > guess));
        *scratch.select_nth_unstable(j - 1).1
    }
}

/// The `j`-th nearest (from 1, at most [`NEAR`]) of the values on one `side` of a guess, where
/// `nearer(a, b)`: `a` is nearer the guess than `b`. There are at least `j` of them.
#[inline]
fn nearest(
    v: &[u64],
    j: usize,
    side: impl Fn(u64) -> bool,
    nearer: impl Fn(u64, u64) -> bool,
) -> u64 {
    let mut buf = [0u64; NEAR];
    let mut held = 0;
    for &b in v {
        if !side(b) || (held == j && !nearer(b, buf[j - 1])) {
            continue;
        }
        let mut i = held.min(j - 1);
        while i > 0 && nearer(b, buf[i - 1]) {
            buf[i] = buf[i - 1];
            i -= 1;
        }
        buf[i] = b;
        held = (held + 1).min(j);
    }
    buf[j - 1]
}

/// Running sums for the movement test ([`Constancy::dof_motion`]), kept between calls for their
/// allocations.
#[derive(Clone, Debug, Default)]
pub struct Sums {
    angle: Vec<f64>,
    gain2: Vec<f64>,
}

/// The change-point test's squared ratio at one split of the `len` ticks whose sums `sums` holds,
/// `after` of them on the after side: the squared change of the two sides' means over its squared
/// bound (`noise2` times each side's spread — each side's mean is as noisy as its ticks' mean
/// squared gain says, `m2` the filtered noise of a mean — and no less than `least2`).
#[inline(always)]
fn split_ratio(sums: &Sums, m2: &[f64], len: usize, after: usize, noise2: f64, least2: f64) -> f64 {
    let (angle, gain2) = (&sums.angle, &sums.gain2);
    let before = len - after;
    let recent = angle[after];
    let change = recent / after as f64 - (angle[len] - recent) / before as f64;
    let spread = m2[after] * (gain2[after] / after as f64)
        + m2[before] * ((gain2[len] - gain2[after]) / before as f64);
    let bound2 = (noise2 * spread).max(least2);
    change * change / bound2
}

/// The maximum-likelihood split of a step in the mean of the `len` ticks whose sums `sums` holds
/// ([`Constancy::split_sums`]): the number of ticks after it, which dates a movement's start.
/// `|Δmean|·√(n₁n₂/n)`, compared squared.
fn likeliest_split(sums: &Sums, len: usize) -> usize {
    if len < 2 {
        return 0;
    }
    let total = sums.angle[len];
    let mut likeliest = (f64::NEG_INFINITY, 1);
    for (after, &recent) in sums.angle.iter().enumerate().take(len).skip(1) {
        let before = len - after;
        let change = recent / after as f64 - (total - recent) / before as f64;
        let score2 = change * change * (after * before) as f64 / len as f64;
        if score2 > likeliest.0 {
            likeliest = (score2, after);
        }
    }
    likeliest.1
}

/// How much a noise estimate from `n` third differences is raised: the median's standard error is
/// about `1.25 σ/√n`, so an estimate from the dozen samples the first judgement waits for is often 30 %
/// low — and a bound 30 % low, tested at every split of every DOF, sees movements in noise (the false
/// starts of a first repetition). The factor `1 + 1.5/√n − 1.5/√NOISE_TICKS` raises a young estimate
/// and is exactly 1 once the whole window ([`NOISE_TICKS`]) is seen. It is short of the estimate's upper
/// 90 % bound: consecutive third differences are correlated (they share three of four angles, and the
/// eyes' filter smooths them), so the median of n of them varies 1.5–1.8 times as much as that of n
/// independent ones — simulated, one estimate in ten from 12 samples is below 0.57–0.60 of the truth,
/// from 60 below 0.78. Raising it to that bound (`3/√n`) was measured and not kept: over 72 generated
/// scenes it met the bar on as many at 3 mm (one more, one fewer) and on one more at 10 mm.
pub fn young_estimate(n: usize) -> f64 {
    let n = n.clamp(1, NOISE_TICKS) as f64;
    1.0 + 1.5 / n.sqrt() - 1.5 / (NOISE_TICKS as f64).sqrt()
}

/// Once the noise window is full, no joint's noise estimate (in units of its gain) is taken below this
/// fraction of the median of every joint's: the gains are first-order and agree with Monte Carlo
/// within about 20 %, so an estimate further below the joints' common noise is more likely a low
/// draw of its window (the false starts of later repetitions) than a quieter joint. Measured over
/// generated scenes (seeds 6000–6071 and 7000–7071, and 72 more of each not used to choose it): 1.0
/// met the bar on 56 and 45 of the first, lost small moves at 10 mm; 0.7 changed nothing; 0.85 met
/// it on 54 and 50 (52 and 49 without a floor), and on 62 and 41 of the others (58 and 41).
pub const POOLED_FLOOR: f64 = 0.85;

/// Per-DOF constancy state.
#[derive(Clone, Debug, Default)]
pub struct Constancy {
    /// What is seen of each DOF (rad).
    pub seen: Vec<f64>,
    /// The standard deviation of each DOF's third difference: its noise (rad).
    pub jitter: Vec<f64>,
    /// Each DOF's span for what is seen (ticks).
    pub span: Vec<usize>,
    /// How many repetitions the angles read are a mean of (0 or 1: one): a bend is judged against one
    /// repetition's noise, so that every repetition of a movement is cut alike.
    pub pooled: u32,
    /// Each DOF's noise scale when last read from one repetition alone.
    one_scale: Vec<f64>,
    /// The last posture taken ([`Constancy::posture_at`]).
    pub held: Vec<f64>,
    /// The last angles (at most [`HISTORY`]), one column per DOF: see [`Columns`].
    history: Columns,
    /// The square of each DOF's noise gain at the same ticks ([`Constancy::update_with_gains`]).
    gains2: Columns,
    /// Each DOF's noise in units of its gain: the noise per tick is `scale · gain`.
    scale: Vec<f64>,
    /// Each DOF's recent absolute third differences, in units of their gain.
    thirds: Thirds,
    /// Per DOF, ticks since a posture last changed it (or the last reset): its movement is judged over
    /// these only, so a movement taken into a posture is not seen again while a joint that took no part
    /// keeps its whole history as the baseline a small move of it is seen against.
    since_change: Vec<usize>,
    /// Per DOF, the extremes of the ticks its movement is judged over.
    extremes: Vec<Extremes>,
    /// Angles pushed into the history since the state began (the tick numbers of [`Extremes`]).
    pushed: usize,
    since_reset: usize,
    ticks: usize,
    scratch: Vec<f64>,
    bits: Vec<u64>,
    /// Each DOF's last median third difference (bits): where the next one is looked for.
    medians: Vec<u64>,
    /// The last row of angles and of squared gains pushed, and how many pushes in a row have been
    /// bit for bit the same as the one before: see [`Constancy::steady`].
    last_raw: Vec<f64>,
    last_gain2: Vec<f64>,
    repeated: usize,
    /// Tests compare the steady shortcut with the whole update.
    #[cfg(test)]
    never_steady: bool,
    #[cfg(test)]
    shortcuts: usize,
}

impl Constancy {
    /// Forget the recent angles (a new trial): what is seen follows the mean freely until a whole span
    /// of new angles has been seen, no motion is judged until then, and the next posture starts from
    /// what is then seen. The noise estimate, a property of the eyes, is kept.
    pub fn reset(&mut self) {
        self.history.len = 0;
        self.gains2.len = 0;
        self.held.clear();
        self.since_change.iter_mut().for_each(|s| *s = 0);
        self.since_reset = 0;
        self.repeated = 0;
    }

    /// Every angle held, every squared gain and every third difference is one value per DOF, the
    /// same bit for bit as the row pushed now (an avatar seen at rest without noise, for longer than
    /// the history): pushing the row changes nothing but the tick numbers, and the noise estimate
    /// taken from those third differences is the one already taken (a refresh came at least
    /// [`NOISE_EVERY`] ticks after the third differences became one value). So none of it is redone.
    fn steady(&self) -> bool {
        #[cfg(test)]
        if self.never_steady {
            return false;
        }
        self.repeated >= HISTORY
            && self.history.len == HISTORY
            && self.ticks >= NOISE_EVERY
            && self.thirds.len == NOISE_TICKS
            && self
                .last_raw
                .iter()
                .chain(&self.last_gain2)
                .all(|v| v.is_finite())
    }

    /// Angles seen since the last reset (at most [`HISTORY`]).
    pub fn seen_ticks(&self) -> usize {
        self.history.len
    }

    /// The mean of DOF `d` over the last `n` angles (the latest angle when `n` is 0).
    pub fn mean(&self, d: usize, n: usize) -> f64 {
        let h = self.history.len;
        let n = n.clamp(1, h.max(1));
        if h == 0 {
            return 0.0;
        }
        self.history.column(d)[h - n..].iter().sum::<f64>() / n as f64
    }

    /// One tick of recovered angles `raw`, whose noise does not depend on the pose.
    pub fn update(&mut self, raw: &[f64], filtered: &Filtered) {
        self.update_with_gains(raw, &[], filtered);
    }

    /// One tick of recovered angles `raw`, whose noise is in proportion to `gains` (one per DOF, at
    /// the pose seen now: [`super::angle_noise`]; empty: all 1). The noise is estimated in units of
    /// the gains and scaled to the present pose, and the movement test weighs each tick's angles by the
    /// noise it had: a joint whose noise changed because another moved (a shoulder's flexion with the
    /// arm raised sideways) is judged by the noise it has, not by the last two seconds' average.
    pub fn update_with_gains(&mut self, raw: &[f64], gains: &[f64], filtered: &Filtered) {
        let n = raw.len();
        if self.scale.len() != n {
            *self = Constancy {
                thirds: Thirds::new(n),
                jitter: vec![0.0; n],
                scale: vec![0.0; n],
                span: vec![1; n],
                #[cfg(test)]
                never_steady: self.never_steady,
                ..Default::default()
            };
        }
        let gain = |d: usize| gains.get(d).map_or(1.0, |&g| g.max(1e-12));
        // the eyes' filter restarted at the reset: its first samples are noisier than the rest
        self.since_reset += 1;
        if self.since_reset <= filtered.transient {
            self.seen.clear();
            self.seen.extend_from_slice(raw);
            return;
        }
        self.scratch.clear();
        self.scratch.extend((0..n).map(|d| gain(d) * gain(d)));
        let same = !self.last_raw.is_empty()
            && crate::body::kinematics::same_bits(raw, &self.last_raw)
            && crate::body::kinematics::same_bits(&self.scratch, &self.last_gain2);
        self.repeated = if same { self.repeated + 1 } else { 0 };
        if same && self.steady() {
            #[cfg(test)]
            {
                self.shortcuts += 1;
            }
            self.history.push_same();
            self.gains2.push_same();
            self.ticks += 1;
            self.since_change.iter_mut().for_each(|s| *s += 1);
            self.pushed += 1;
            for e in &mut self.extremes {
                e.push_same(self.pushed);
            }
            self.follow(gains, filtered);
            return;
        }
        self.last_raw.clear();
        self.last_raw.extend_from_slice(raw);
        self.last_gain2.clone_from(&self.scratch);
        self.history.push(raw);
        self.gains2.push(&self.scratch);
        let h = self.history.len;
        if h >= 4 {
            for d in 0..n {
                let c = &self.history.column(d)[h - 4..];
                let j = c[3] - 3.0 * c[2] + 3.0 * c[1] - c[0];
                self.thirds.set(d, j.abs() / gain(d));
            }
            self.thirds.advance();
        }
        self.ticks += 1;
        self.since_change.resize(n, 0);
        self.since_change.iter_mut().for_each(|s| *s += 1);
        self.pushed += 1;
        self.extremes.resize(n, Extremes::default());
        for (d, (&angle, &gain2)) in raw.iter().zip(&self.scratch).enumerate() {
            let start = self.window_start(d);
            let e = &mut self.extremes[d];
            e.push(self.pushed, angle, gain2);
            e.forget_before(start);
        }
        if self.ticks % NOISE_EVERY == 1 || self.ticks < NOISE_EVERY {
            // (the scratch's squared gains are pushed by now: it holds the joints' own estimates)
            self.scratch.clear();
            for d in 0..n {
                // the median of |x| of a Gaussian is 0.6745 σ; from few samples the estimate is
                // raised to a conservative one (see `young_estimate`)
                let last = self.medians.get(d).copied();
                let median = median_of_magnitude_bits_near(self.thirds.of(d), last, &mut self.bits);
                self.medians.resize(n, 0);
                self.medians[d] = median.to_bits();
                let own = median / 0.6745;
                self.scale[d] = own * young_estimate(self.thirds.len);
                if gain(d) < super::angle_noise::MAX_GAIN {
                    self.scratch.push(own);
                }
            }
            // in units of their gains every joint's noise is the eyes' one noise: no joint's is taken
            // below the median of them all while the window fills, nor far below it after (module
            // doc: its noise)
            if !gains.is_empty() {
                let k = if self.thirds.len < NOISE_TICKS {
                    1.0
                } else {
                    POOLED_FLOOR
                };
                let pooled = k * median(&mut self.scratch);
                for s in &mut self.scale {
                    *s = s.max(pooled);
                }
            }
            if self.pooled <= 1 {
                self.one_scale.clone_from(&self.scale);
            }
        }
        self.follow(gains, filtered);
    }

    /// Each DOF's noise now, its span, and what is seen of it, from the angles held.
    fn follow(&mut self, gains: &[f64], filtered: &Filtered) {
        let n = self.scale.len();
        let gain = |d: usize| gains.get(d).map_or(1.0, |&g| g.max(1e-12));
        let h = self.history.len;
        for d in 0..n {
            self.jitter[d] = self.scale[d] * gain(d);
            self.span[d] = span_for(self.jitter[d], filtered);
        }
        self.seen.resize(n, 0.0);
        for d in 0..n {
            let mean = self.mean(d, self.span[d]);
            let band = HYSTERESIS * filtered.mean[self.span[d]] * self.jitter[d];
            // until a whole span has been seen since a reset, what is seen follows the mean
            if h <= self.span[d] || (mean - self.seen[d]).abs() > band {
                self.seen[d] = mean;
            }
        }
        if self.held.is_empty() && self.settled() {
            self.first_posture(filtered);
        }
    }

    /// Enough angles have been seen since the last reset to judge motion: a few ticks, and a first
    /// noise estimate (from as many third differences).
    pub fn settled(&self) -> bool {
        self.history.len >= SETTLE_TICKS && self.ticks >= SETTLE_TICKS + NOISE_SAMPLES
    }

    /// The strongest evidence that some DOF moved since the last posture (or reset): for each DOF,
    /// every split of the ticks since then into *before* and *after* (the likelihood-ratio test of a
    /// change in its mean, with any lengths on either side), `|mean(after) − mean(before)|` in units
    /// of its significance bound — `sigmas` standard deviations of that difference under the DOF's
    /// noise alone, and no less than `floor` (rad per tick) times the time between the two halves'
    /// centres. Returns the largest (above 1: something moves), its DOF, and how many ticks ago that
    /// DOF's movement started (the length of *after* at the maximum-likelihood split of a step in its
    /// mean, `|Δmean|·√(n₁n₂/(n₁+n₂))`). A movement taken into a posture is not seen
    /// again: only ticks since the last posture count.
    pub fn motion(&self, filtered: &Filtered, sigmas: f64, floor: f64) -> (f64, usize, usize) {
        let mut best = (0.0, 0);
        let mut sums = Sums::default();
        // no split can show more change than the DOF's range: a DOF whose bound cannot beat the
        // strongest so far cannot win (a bound is a little above its strength, so an equal strength is
        // never skipped either), whatever order the DOF are judged in. The widest bound is judged
        // first, which leaves only the few whose bound beats its strength, judged widest first.
        let mut order: Vec<(f64, usize)> = Vec::with_capacity(self.jitter.len());
        let mut widest: Option<(f64, usize)> = None;
        for d in 0..self.jitter.len() {
            if !self.resolved(d, filtered) {
                continue;
            }
            let bound = self.motion_bound(d, filtered, sigmas, floor);
            if bound > 0.0 {
                order.push((bound, d));
                if widest.is_none_or(|(b, _)| bound > b) {
                    widest = Some((bound, d));
                }
            }
        }
        let mut judge = |d: usize, best: &mut (f64, usize)| {
            let m = self.strength(d, filtered, sigmas, floor, &mut sums);
            // equal strengths go to the first DOF, as in DOF order
            if m > best.0 || (m == best.0 && m > 0.0 && d < best.1) {
                *best = (m, d);
            }
        };
        if let Some((_, first)) = widest {
            judge(first, &mut best);
            order.retain(|&(bound, d)| d != first && bound > best.0);
            order.sort_unstable_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
            for (bound, d) in order {
                if bound <= best.0 {
                    break;
                }
                judge(d, &mut best);
            }
        }
        if best.0 == 0.0 {
            return (0.0, 0, 0);
        }
        // (its strength is known: only the dating is worked out)
        let len = self.split_sums(best.1, &mut sums);
        (best.0, best.1, likeliest_split(&sums, len))
    }

    /// How many of the last ticks (at most `most`) show no movement: no resolved DOF's angles over
    /// them split into a before and an after whose means differ by more than the test of
    /// [`motion`](Self::motion) allows. Where a movement still creeps on within its noise, that is
    /// where it arrived.
    pub fn quiet_for(&self, filtered: &Filtered, sigmas: f64, floor: f64, most: usize) -> usize {
        let most = most.min(self.history.len);
        let dofs: Vec<usize> = (0..self.jitter.len())
            .filter(|&d| self.resolved(d, filtered))
            .collect();
        let mut sums = Sums::default();
        let mut quiet = 0;
        for len in 2..=most {
            let h = self.history.len;
            let moved = dofs.iter().any(|&d| {
                // the range over the last `len` ticks against the tightest bound first
                let column = &self.history.column(d)[h - len..h];
                let (lo, hi) = column
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                        (lo.min(v), hi.max(v))
                    });
                let quietest = self.gains2.column(d)[h - len..h]
                    .iter()
                    .fold(f64::INFINITY, |m, &g| m.min(g));
                if (hi - lo) * (hi - lo)
                    <= self.tightest2(d, len, quietest, filtered, sigmas, floor)
                {
                    return false;
                }
                let n = self.split_sums_over(d, len, &mut sums);
                self.strength_of_sums(d, n, filtered, sigmas, floor, &sums) > 1.0
            });
            if moved {
                break;
            }
            quiet = len;
        }
        quiet
    }

    /// The ticks DOF `d`'s movement is judged over, and their sums newest first (`sums.angle[k]`:
    /// the sum of the last k angles; `sums.gain2[k]`, of their squared gains).
    fn split_sums(&self, d: usize, sums: &mut Sums) -> usize {
        self.split_sums_over(d, self.judged_len(d), sums)
    }

    /// [`split_sums`](Self::split_sums) over the last `len` ticks (at most the angles held).
    fn split_sums_over(&self, d: usize, len: usize, sums: &mut Sums) -> usize {
        let h = self.history.len;
        let len = len.min(h);
        if len < 2 {
            return len;
        }
        let fill = |out: &mut Vec<f64>, column: &[f64]| {
            out.clear();
            // (at once: grown a push at a time, a fresh `Sums` reallocated a dozen times per DOF)
            out.reserve(len + 1);
            out.push(0.0);
            let mut sum = 0.0;
            for &v in column[h - len..].iter().rev() {
                sum += v;
                out.push(sum);
            }
        };
        fill(&mut sums.angle, self.history.column(d));
        fill(&mut sums.gain2, self.gains2.column(d));
        len
    }

    /// The tick number ([`Extremes`]) of the first tick DOF `d`'s movement is judged over.
    fn window_start(&self, d: usize) -> usize {
        self.pushed + 1 - self.judged_len(d)
    }

    /// How many of the last ticks DOF `d`'s movement is judged over: those since its last posture.
    pub fn judged_len(&self, d: usize) -> usize {
        self.history
            .len
            .min(self.since_change.get(d).copied().unwrap_or(0))
    }

    /// The squared noise (in units of the gain: times a tick's squared gain, its noise) and floor
    /// bounds of DOF `d`'s test over `len` ticks.
    fn bounds2(&self, d: usize, len: usize, sigmas: f64, floor: f64) -> (f64, f64) {
        let noise2 = (sigmas * self.scale[d]).powi(2);
        let least2 = (floor * 0.5 * len as f64).powi(2).max(1e-24);
        (noise2, least2)
    }

    /// An upper bound of [`strength`](Self::strength): the DOF's range over the ticks judged against
    /// the test's tightest bound.
    fn motion_bound(&self, d: usize, filtered: &Filtered, sigmas: f64, floor: f64) -> f64 {
        let len = self.judged_len(d);
        if len < 2 {
            return 0.0;
        }
        let (lo, hi, quietest) = match self.extremes.get(d) {
            Some(e) => e.from(self.window_start(d)),
            None => return f64::INFINITY,
        };
        let range = hi - lo;
        let tightest2 = self.tightest2(d, len, quietest, filtered, sigmas, floor);
        // a little above the exact ratio's largest value, so rounding never skips a DOF that would win
        (range * range / tightest2).sqrt() * (1.0 + 1e-9)
    }

    /// The tightest squared bound of DOF `d`'s test over `len` ticks whose least squared gain is
    /// `quietest`: no split's change can pass the test unless the range exceeds its square root.
    fn tightest2(
        &self,
        d: usize,
        len: usize,
        quietest: f64,
        filtered: &Filtered,
        sigmas: f64,
        floor: f64,
    ) -> f64 {
        let (noise2, least2) = self.bounds2(d, len, sigmas, floor);
        (noise2 * quietest * filtered.least_spread2[len]).max(least2)
    }

    /// [`dof_motion`](Self::dof_motion)'s strength alone (the same value), in four independent lanes.
    fn strength(
        &self,
        d: usize,
        filtered: &Filtered,
        sigmas: f64,
        floor: f64,
        sums: &mut Sums,
    ) -> f64 {
        let len = self.split_sums(d, sums);
        self.strength_of_sums(d, len, filtered, sigmas, floor, sums)
    }

    /// [`strength`](Self::strength) from the sums of the last `len` ticks.
    fn strength_of_sums(
        &self,
        d: usize,
        len: usize,
        filtered: &Filtered,
        sigmas: f64,
        floor: f64,
        sums: &Sums,
    ) -> f64 {
        if len < 2 {
            return 0.0;
        }
        let (noise2, least2) = self.bounds2(d, len, sigmas, floor);
        let ratio = |after: usize| split_ratio(sums, &filtered.mean2, len, after, noise2, least2);
        let mut lanes = [0.0f64; 4];
        let mut after = 1;
        while after + 4 <= len {
            for (i, lane) in lanes.iter_mut().enumerate() {
                *lane = lane.max(ratio(after + i));
            }
            after += 4;
        }
        while after < len {
            lanes[0] = lanes[0].max(ratio(after));
            after += 1;
        }
        lanes.iter().fold(0.0f64, |a, &b| a.max(b)).sqrt()
    }

    /// The strength of DOF `d`'s change at one split — `after` of the ticks it is judged over on the
    /// after side — in [`motion`](Self::motion)'s units (`sigmas` standard deviations, the floor):
    /// how well a movement starting there explains its angles (0 outside the window).
    pub fn strength_at(
        &self,
        d: usize,
        after: usize,
        filtered: &Filtered,
        sigmas: f64,
        floor: f64,
        sums: &mut Sums,
    ) -> f64 {
        let len = self.split_sums(d, sums);
        if after == 0 || after >= len {
            return 0.0;
        }
        let (noise2, least2) = self.bounds2(d, len, sigmas, floor);
        split_ratio(sums, &filtered.mean2, len, after, noise2, least2).sqrt()
    }

    /// DOF `d` is seen to have moved since its last posture: [`dof_motion`](Self::dof_motion)'s
    /// strength is above 1. Its bound (the window's range against its tightest noise) settles most
    /// DOF without the test, and no movement is dated.
    pub fn moved(
        &self,
        d: usize,
        filtered: &Filtered,
        sigmas: f64,
        floor: f64,
        sums: &mut Sums,
    ) -> bool {
        self.motion_bound(d, filtered, sigmas, floor) > 1.0
            && self.strength(d, filtered, sigmas, floor, sums) > 1.0
    }

    /// [`motion`](Self::motion) of one DOF: its strength and dated start.
    pub fn dof_motion(
        &self,
        d: usize,
        filtered: &Filtered,
        sigmas: f64,
        floor: f64,
        sums: &mut Sums,
    ) -> (f64, usize) {
        let strength = self.strength(d, filtered, sigmas, floor, sums);
        let len = self.judged_len(d);
        if len < 2 {
            return (0.0, 0);
        }
        (strength, likeliest_split(sums, len))
    }

    /// DOF `d`'s smoothed angle `ago` ticks back: the mean of its [`span`](Constancy::span) angles
    /// ending there (fewer where the history is shorter). It lags the angle by half a span.
    pub fn smoothed(&self, d: usize, ago: usize) -> f64 {
        let h = self.history.len;
        if h == 0 {
            return 0.0;
        }
        let end = h - ago.min(h - 1);
        let n = self.span[d].clamp(1, end);
        self.history.column(d)[end - n..end].iter().sum::<f64>() / n as f64
    }

    /// [`smoothed`](Self::smoothed)`(d, a)` for every `a` in `0..=len` (`len` under the angles
    /// held), the column looked up once. A span of one is the angles themselves (a sum of one value
    /// is that value, divided by one the same).
    fn smoothed_series(&self, d: usize, len: usize, series: &mut Vec<f64>) {
        let (h, column, span) = (self.history.len, self.history.column(d), self.span[d]);
        series.clear();
        if h == 0 {
            series.resize(len + 1, 0.0);
            return;
        }
        if span <= 1 {
            series.extend(column[h - 1 - len..h].iter().rev());
            return;
        }
        series.extend((0..=len).map(|a| {
            let end = h - a;
            let n = span.clamp(1, end);
            column[end - n..end].iter().sum::<f64>() / n as f64
        }));
    }

    /// DOF `d`'s angle `ago` ticks back without the lag where it can be: the mean of a span of angles
    /// centred there, or, nearer now than half a span, of the last span (the later angles are not
    /// seen yet).
    pub fn centred(&self, d: usize, ago: usize) -> f64 {
        let h = self.history.len;
        if h == 0 {
            return 0.0;
        }
        let n = self.span[d].clamp(1, h);
        let end = (h - ago.min(h - 1) + n / 2).min(h);
        let start = end.saturating_sub(n);
        self.history.column(d)[start..end].iter().sum::<f64>() / (end - start) as f64
    }

    /// The lag of DOF `d`'s smoothed angle (ticks).
    pub fn lag(&self, d: usize) -> usize {
        self.span.get(d).map_or(0, |s| s.saturating_sub(1) / 2)
    }

    /// DOF `d` is seen well enough to be judged: its per-tick noise (through the eyes' filter) is under
    /// [`UNRESOLVED_NOISE`]. A joint seen worse (a fingertip's phalanx under a centimetre of noise, tens
    /// of degrees per tick, its errors far from Gaussian) is not attended: no movement, bend or
    /// departure is read from it, and postures hold it at its neutral angle.
    pub fn resolved(&self, d: usize, filtered: &Filtered) -> bool {
        filtered.mean[1] * self.jitter.get(d).copied().unwrap_or(0.0) <= UNRESOLVED_NOISE
    }

    /// How far DOF `d` may stray from a straight line before the movement is said to bend (rad): the
    /// larger of `least` and [`BEND_SIGMAS`] standard deviations of the difference of two of its
    /// smoothed angles.
    pub fn tolerance(&self, d: usize, filtered: &Filtered, least: f64) -> f64 {
        // one repetition's noise: its scale when last measured alone, against the scale now, by no
        // more than the pooling's 1/√k (a signal without noise is no quieter pooled)
        let k = f64::from(self.pooled.max(1)).sqrt();
        let one = match (self.one_scale.get(d), self.scale.get(d)) {
            (Some(&o), Some(&s)) if k > 1.0 && s > 0.0 => (o / s).clamp(1.0, k),
            _ => 1.0,
        };
        // that noise read over the span it would have had (what `follow` takes for it)
        let jitter = self.jitter[d] * one;
        let span = if one == 1.0 {
            self.span[d]
        } else {
            span_for(jitter, filtered)
        };
        (BEND_SIGMAS * std::f64::consts::SQRT_2 * filtered.mean[span] * jitter).max(least)
    }

    /// Where the movement of the last `len` ticks bends: the tick (ticks ago, strictly inside the
    /// segment, corrected for the smoothing's lag) at which some DOF's smoothed angle strays farthest
    /// from the straight line, in time, between its values `len` ticks ago and now — in units of that
    /// DOF's [`tolerance`](Self::tolerance) — if that is more than 1. A movement that speeds up, slows
    /// down, stops or turns bends; one at a steady rate does not. A DOF that stays within twice its
    /// noise's share of the tolerance of where the segment started did not move in it, and its noise
    /// is no bend.
    pub fn bend(&self, len: usize, filtered: &Filtered, least: f64) -> Option<usize> {
        let h = self.history.len;
        let len = len.min(h.saturating_sub(1));
        if len < 2 {
            return None;
        }
        let mut best = (1.0, None);
        let mut series = Vec::with_capacity(len + 1);
        for d in (0..self.jitter.len()).filter(|&d| self.resolved(d, filtered)) {
            self.smoothed_series(d, len, &mut series);
            let (now, then) = (series[0], series[len]);
            let tol = self.tolerance(d, filtered, least);
            let noise = self.tolerance(d, filtered, 0.0);
            if series.iter().all(|&v| (v - then).abs() <= 2.0 * noise) {
                continue;
            }
            let line = |a: usize| now + (then - now) * a as f64 / len as f64;
            // division by the tolerance keeps the order of the distances: a DOF whose farthest is no
            // bend beyond the best so far has none
            let farthest = (1..len).fold(0.0f64, |m, a| m.max((series[a] - line(a)).abs()));
            if farthest / tol <= best.0 {
                continue;
            }
            for (a, &v) in series.iter().enumerate().take(len).skip(1) {
                let excess = (v - line(a)).abs() / tol;
                if excess > best.0 {
                    best = (excess, Some(a + self.lag(d)));
                }
            }
        }
        best.1
    }

    /// The longest span among the DOF that moved over the last `len` ticks (whose smoothed angle
    /// ranged beyond its noise's share of the tolerance): how far back a posture of theirs can be read
    /// centred.
    pub fn moving_span(&self, len: usize, filtered: &Filtered) -> usize {
        let len = len.min(self.history.len.saturating_sub(1));
        let mut series = Vec::with_capacity(len + 1);
        (0..self.jitter.len())
            .filter(|&d| self.resolved(d, filtered))
            .filter(|&d| {
                let noise = self.tolerance(d, filtered, 0.0);
                self.smoothed_series(d, len, &mut series);
                let (lo, hi) = series
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                        (lo.min(v), hi.max(v))
                    });
                hi - lo > noise && hi - lo > 0.0
            })
            .map(|d| self.span[d])
            .max()
            .unwrap_or(1)
    }

    /// Every DOF's smoothed angle `ago` ticks back.
    pub fn smoothed_posture(&self, ago: usize) -> Vec<f64> {
        (0..self.jitter.len())
            .map(|d| self.smoothed(d, ago))
            .collect()
    }

    /// Some DOF's smoothed angle now differs from `from` by more than its tolerance.
    pub fn departed(&self, from: &[f64], filtered: &Filtered, least: f64) -> bool {
        from.len() == self.jitter.len()
            && (0..from.len())
                .filter(|&d| self.resolved(d, filtered))
                .any(|d| (self.smoothed(d, 0) - from[d]).abs() > self.tolerance(d, filtered, least))
    }

    /// The posture `ago` ticks back, where a segment ended: each DOF's [centred](Self::centred) angle
    /// there where it is seen to have moved (`moved`: by [`motion`](Self::motion)'s test, so that a
    /// movement once detected is taken and not detected again) or moved since the last posture by more
    /// than [`POSTURE_SIGMAS`] standard deviations (or any amount without noise); elsewhere the last
    /// posture's value; at neutral within its noise of it. Becomes the last posture.
    pub fn posture_at(&mut self, filtered: &Filtered, ago: usize, moved: &[bool]) -> &[f64] {
        let n_dof = self.jitter.len();
        if self.held.len() != n_dof {
            self.first_posture(filtered);
        }
        for d in 0..n_dof {
            let value = self.centred(d, ago);
            let noise = filtered.mean[self.span[d]] * self.jitter[d];
            if !self.resolved(d, filtered) {
                // a joint not seen well is taken to be at its neutral angle
                self.held[d] = 0.0;
                continue;
            }
            if moved.get(d).copied().unwrap_or(false) {
                self.held[d] = value;
                self.since_change[d] = 0;
            } else {
                self.keep(d, value, noise);
            }
        }
        self.seen.clone_from(&self.held);
        &self.held
    }

    /// The posture a trial starts from: what is seen once settled — each DOF's mean over the few ticks
    /// seen so far (its span, or fewer) — but at neutral where it is within [`POSTURE_SIGMAS`] of
    /// that mean's noise of it, as [`keep`](Self::keep) takes every later posture. Why: the first
    /// mean is short, so in noise it is far off (a wrist's pronation read at 9° under 10 mm, where
    /// it held 0°), and a DOF that never moves keeps it: a later posture corrects it only past the
    /// noise of a whole span, so the error was learned into every posture and replayed.
    fn first_posture(&mut self, filtered: &Filtered) {
        let h = self.history.len;
        self.held.clone_from(&self.seen);
        for d in 0..self.held.len() {
            let n = self.span.get(d).copied().unwrap_or(1).clamp(1, h.max(1));
            let noise = filtered.mean[n] * self.jitter.get(d).copied().unwrap_or(0.0);
            self.held[d] = at_neutral_within(self.held[d], noise);
        }
    }

    /// DOF `d` of the last posture takes `value` if it differs by more than its noise allows.
    fn keep(&mut self, d: usize, value: f64, noise: f64) {
        let was = self.held[d];
        if (value - self.held[d]).abs() > POSTURE_SIGMAS * noise * std::f64::consts::SQRT_2 {
            self.held[d] = value;
        }
        self.held[d] = at_neutral_within(self.held[d], noise);
        if self.held[d] != was
            && let Some(s) = self.since_change.get_mut(d)
        {
            *s = 0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn the_median_of_magnitudes_is_the_median(
            v in proptest::collection::vec(prop_oneof![
                0.0..1e-3f64, 0.0..10.0f64, Just(0.0), Just(f64::INFINITY), Just(1e-300)
            ], 0..250),
            negative in proptest::option::of(-1.0..0.0f64),
        ) {
            let mut v = v;
            if let Some(x) = negative { v.push(x) }
            let mut copy = v.clone();
            let expected = median(&mut copy);
            let got = median_of_magnitudes(&v, &mut Vec::new());
            prop_assert_eq!(got.to_bits(), expected.to_bits());
            // from bit patterns, in any order (a round-robin buffer's)
            let mut bits: Vec<u64> = v.iter().map(|x| x.to_bits()).collect();
            let turn = bits.len() / 3;
            bits.rotate_left(turn);
            let got = median_of_magnitude_bits(&bits, &mut Vec::new());
            prop_assert_eq!(got.to_bits(), expected.to_bits());
            // from any guess: a value held, the median itself, or none of them
            for guess in [expected.to_bits(), 0, u64::MAX >> 1, bits.first().copied().unwrap_or(7)] {
                let near = median_of_magnitude_bits_near(&bits, Some(guess), &mut Vec::new());
                prop_assert_eq!(near.to_bits(), expected.to_bits());
            }
        }

        #[test]
        fn the_kth_value_is_found_from_any_guess(
            v in proptest::collection::vec(0u64..40, 1..250),
            k in 0usize..250,
            guess in 0u64..45,
        ) {
            let k = k % v.len();
            let mut sorted = v.clone();
            sorted.sort_unstable();
            prop_assert_eq!(kth_near(&v, k, guess, &mut Vec::new()), sorted[k]);
        }
    }

    #[test]
    fn a_young_noise_estimate_is_raised_until_the_window_is_full() {
        assert!(young_estimate(NOISE_SAMPLES) > 1.25);
        assert_eq!(young_estimate(NOISE_TICKS), 1.0);
        assert_eq!(young_estimate(10 * NOISE_TICKS), 1.0);
        let mut last = f64::INFINITY;
        for n in 1..=NOISE_TICKS {
            let f = young_estimate(n);
            assert!(f <= last && f >= 1.0, "{n}: {f}");
            last = f;
        }
    }

    #[test]
    fn a_young_noise_estimate_is_no_lower_than_every_joints_median() {
        // nine joints with noise 0.01 in units of their gains (gain 2: 0.02 rad a tick) and one whose
        // first samples happen to be quiet; with the gains given, its young estimate is the pooled one
        let f = Filtered::new(1.0);
        let (mut pooled, mut alone) = (Constancy::default(), Constancy::default());
        let mut noise = Noise(7);
        let gains = vec![2.0; 10];
        let young = NOISE_SAMPLES + SETTLE_TICKS + 8;
        for t in 0..NOISE_TICKS + 40 {
            let raw: Vec<f64> = (0..10)
                .map(|d| {
                    let sigma = if d == 0 && t < young { 0.002 } else { 0.02 };
                    sigma * noise.next()
                })
                .collect();
            pooled.update_with_gains(&raw, &gains, &f);
            // the same angles with no gains: each joint on its own
            alone.update(&raw, &f);
            if t + 1 == young {
                let mut others = pooled.scale[1..].to_vec();
                let median_of_others = median(&mut others);
                assert!(median_of_others > 0.005, "{median_of_others}");
                // (the others' own estimates are raised by the young factor, the pooled median is not)
                assert!(
                    pooled.scale[0] >= 0.7 * median_of_others,
                    "the quiet joint's young estimate {} is about the others' {}",
                    pooled.scale[0],
                    median_of_others
                );
                // alone, its own (low) estimate stands
                let least_other = alone.scale[1..]
                    .iter()
                    .cloned()
                    .fold(f64::INFINITY, f64::min);
                assert!(
                    alone.scale[0] < 0.5 * least_other,
                    "{} vs {least_other}",
                    alone.scale[0]
                );
            }
        }
        // the window full: each joint's own estimate again (the same with or without the pool, in
        // units of the gain), unless far below the others'
        let mut own: Vec<f64> = alone.scale.iter().map(|s| s / 2.0).collect();
        let floor = POOLED_FLOOR * median(&mut own.clone());
        for (d, own) in own.iter_mut().enumerate() {
            *own = own.max(floor);
            let ratio = pooled.scale[d] / *own;
            assert!((ratio - 1.0).abs() < 1e-9, "joint {d}: {ratio}");
        }
    }

    /// A Gaussian sample (Box–Muller on a xorshift).
    struct Noise(u64);
    impl Noise {
        fn next(&mut self) -> f64 {
            let mut u = || {
                self.0 ^= self.0 << 13;
                self.0 ^= self.0 >> 7;
                self.0 ^= self.0 << 17;
                ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
            };
            let (a, b) = (u(), u());
            (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
        }
    }

    /// Two DOF seen through noise of `sigma` (rad, white, then the eyes' filter `a`): one still, one
    /// that steps by `step` at tick 300. Returns the state and, per tick, what is seen and the motion.
    type Watched = (Constancy, Vec<[f64; 2]>, Vec<(f64, usize, usize)>);

    fn watch(sigma: f64, a: f64, step: f64) -> Watched {
        let f = Filtered::new(a);
        let mut c = Constancy::default();
        let mut noise = Noise(99);
        let mut smoothed = [0.0f64; 2];
        let (mut seen, mut motion) = (Vec::new(), Vec::new());
        for t in 0..700 {
            let truth = [0.3, if t >= 300 { 0.1 + step } else { 0.1 }];
            for k in 0..2 {
                let x = truth[k] + sigma * noise.next();
                smoothed[k] = if t == 0 {
                    x
                } else {
                    smoothed[k] + a * (x - smoothed[k])
                };
            }
            c.update(&smoothed, &f);
            seen.push([c.seen[0], c.seen[1]]);
            motion.push(if c.settled() {
                c.motion(&f, 5.0, 1e-4)
            } else {
                (0.0, 0, 0)
            });
        }
        (c, seen, motion)
    }

    /// Steps and ramps of several sizes (two DOF alike), in three noises: `each` sees the state after
    /// every tick, through the eyes' filter of smoothing 0.5.
    fn steps_and_ramps(mut each: impl FnMut(&Constancy, &Filtered, f64, &mut Sums)) {
        let f = Filtered::new(0.5);
        for (seed, sigma) in [(3u64, 0.0), (5, 0.002), (7, 0.02)] {
            let mut c = Constancy::default();
            let mut noise = Noise(seed);
            let mut sums = Sums::default();
            for t in 0..400 {
                let t = t as f64;
                let truth = [
                    0.2,
                    if t >= 150.0 { 0.05 } else { 0.0 },
                    (t - 200.0).max(0.0) * 1e-3,
                    if t >= 250.0 { 0.4 } else { -0.1 },
                    if t >= 250.0 { 0.4 } else { -0.1 },
                ];
                let raw: Vec<f64> = truth.iter().map(|x| x + sigma * noise.next()).collect();
                c.update(&raw, &f);
                each(&c, &f, t, &mut sums);
            }
        }
    }

    #[test]
    fn motion_is_the_strongest_dof_motion() {
        // whatever order the DOF are judged in, the strongest (the first of equals) and its dating
        let mut moving = 0;
        steps_and_ramps(|c, f, t, sums| {
            if !c.settled() {
                return;
            }
            // every DOF with a range to judge, in DOF order
            let mut best = (0.0, 0, 0);
            for d in (0..c.jitter.len())
                .filter(|&d| c.resolved(d, f) && c.motion_bound(d, f, 5.0, 1e-4) > 0.0)
            {
                let (m, dated) = c.dof_motion(d, f, 5.0, 1e-4, sums);
                if m > best.0 {
                    best = (m, d, dated);
                }
            }
            assert_eq!(c.motion(f, 5.0, 1e-4), best, "at {t}");
            moving += (best.0 > 1.0) as usize;
        });
        assert!(moving > 100, "the scenarios move: {moving}");
    }

    #[test]
    fn the_strength_at_the_strongest_split_is_the_strength() {
        // strength_at is the test's ratio at one split: its largest over every split is the strength
        let mut judged = 0;
        steps_and_ramps(|c, f, t, sums| {
            for d in (0..c.jitter.len()).filter(|&d| c.judged_len(d) >= 2) {
                let (m, _) = c.dof_motion(d, f, 5.0, 1e-4, sums);
                let best = (0..=c.judged_len(d))
                    .map(|after| c.strength_at(d, after, f, 5.0, 1e-4, sums))
                    .fold(0.0f64, f64::max);
                assert_eq!(best, m, "DOF {d} at {t}");
                judged += 1;
            }
        });
        assert!(judged > 100, "{judged}");
    }

    #[test]
    fn an_unchanging_sight_is_followed_as_the_whole_update_follows_it() {
        // clean angles (a body at rest seen without noise gives the same angles bit for bit): still
        // far longer than the history, then a move, a posture, still again, a reset
        let f = Filtered::new(0.5);
        let (mut fast, mut full) = (Constancy::default(), Constancy::default());
        full.never_steady = true;
        let moved = vec![true, false, true];
        for t in 0..2000usize {
            let x = |start: usize, to: f64| {
                if t < start {
                    0.1
                } else {
                    0.1 + (to - 0.1) * ((t - start) as f64 / 40.0).min(1.0)
                }
            };
            let raw = [x(700, 0.5), 0.25, x(1500, -0.3)];
            let gains = [1.0, 2.0, if t < 900 { 0.5 } else { 0.7 }];
            if t == 1200 {
                fast.reset();
                full.reset();
            }
            fast.update_with_gains(&raw, &gains, &f);
            full.update_with_gains(&raw, &gains, &f);
            if t % 300 == 160 {
                assert_eq!(
                    fast.posture_at(&f, 5, &moved),
                    full.posture_at(&f, 5, &moved)
                );
            }
            assert_eq!(fast.seen, full.seen, "at {t}");
            assert_eq!(
                (&fast.jitter, &fast.span),
                (&full.jitter, &full.span),
                "at {t}"
            );
            if fast.settled() {
                assert_eq!(
                    fast.motion(&f, 5.0, 1e-4),
                    full.motion(&f, 5.0, 1e-4),
                    "at {t}"
                );
                assert_eq!(fast.bend(30, &f, 1e-3), full.bend(30, &f, 1e-3), "at {t}");
                assert_eq!(fast.moving_span(30, &f), full.moving_span(30, &f), "at {t}");
            }
            if fast.history.data.is_empty() {
                continue;
            }
            assert_eq!(
                (fast.history.column(2), fast.since_change.clone()),
                (full.history.column(2), full.since_change.clone()),
                "at {t}"
            );
        }
        assert!(
            fast.shortcuts > 500,
            "the shortcut was taken: {}",
            fast.shortcuts
        );
        assert_eq!(full.shortcuts, 0);
    }

    #[test]
    fn moved_is_dof_motion_above_one() {
        // at every tick of steps and ramps of several sizes in several noises, for every DOF
        let mut agreed_moving = 0;
        steps_and_ramps(|c, f, t, sums| {
            for d in 0..c.jitter.len() {
                let full = c.dof_motion(d, f, 5.0, 1e-4, sums).0 > 1.0;
                assert_eq!(c.moved(d, f, 5.0, 1e-4, sums), full, "DOF {d} at {t}");
                agreed_moving += full as usize;
            }
        });
        assert!(agreed_moving > 100, "the scenarios move: {agreed_moving}");
    }

    #[test]
    fn the_noise_of_each_dof_is_estimated_through_the_eyes_filter() {
        for (sigma, a) in [(0.02, 1.0), (0.05, 0.39), (0.1, 0.2)] {
            let (c, _, _) = watch(sigma, a, 0.0);
            let f = Filtered::new(a);
            // the filtered noise's own standard deviation, from the estimate of its third difference
            let estimate = c.jitter[0] * f.mean[1];
            let expected = sigma * (a / (2.0 - a)).sqrt();
            assert!(
                (estimate / expected - 1.0).abs() < 0.2,
                "σ {sigma}, a {a}: {estimate} vs {expected}"
            );
        }
        let (low, _, _) = watch(0.005, 0.39, 0.0);
        let (high, _, _) = watch(0.1, 0.39, 0.0);
        assert!(
            high.span[0] > low.span[0],
            "noisier DOF average over more ticks"
        );
    }

    #[test]
    fn a_still_joint_is_seen_still_and_a_moving_one_moves() {
        // 6° of noise per tick, a 12° step: the still DOF's seen angle barely changes, the step is
        // seen, and noise alone never reads as motion
        let (_, seen, motion) = watch(0.1, 0.39, 0.21);
        let changes = seen[150..]
            .windows(2)
            .filter(|w| w[1][0] != w[0][0])
            .count();
        assert!(changes <= 3, "the still DOF changed {changes} times");
        assert!((seen[299][0] - 0.3).abs() < 0.05);
        assert!((seen[450][1] - 0.31).abs() < 0.05, "{}", seen[450][1]);
        assert!(
            motion[150..300].iter().all(|m| m.0 < 1.0),
            "noise read as motion"
        );
        let first = (300..400)
            .find(|&t| motion[t].0 > 1.0)
            .expect("the step read as motion");
        assert_eq!(motion[first].1, 1, "by the DOF that moved");
        // without noise, what is seen is what is recovered, and the step is seen at once, dated to
        // its tick; once the history holds only the new angle, nothing moves
        let (_, seen, motion) = watch(0.0, 1.0, 0.21);
        assert!((seen[305][1] - 0.31).abs() < 1e-12);
        assert!(
            motion[300].0 > 1.0 && motion[300].2 == 1,
            "{:?}",
            motion[300]
        );
        assert!(motion[300 + HISTORY].0 < 1.0);
    }

    #[test]
    fn a_joint_whose_noise_falls_is_not_taken_to_move() {
        // a still joint seen with 10° of noise per tick for 1.5 s, then (another joint moved: its gain
        // fell tenfold) with 1°: weighed by its gains no split reads as motion; judged by one noise
        // for the whole history (no gains), its noisier past does
        let watch = |with_gains: bool| {
            let f = Filtered::new(1.0);
            let mut c = Constancy::default();
            let mut noise = Noise(5);
            let mut strongest = 0.0f64;
            for t in 0..300 {
                let gain = if t < 150 { 10.0 } else { 1.0 };
                let raw = [1f64.to_radians() * gain * noise.next()];
                if with_gains {
                    c.update_with_gains(&raw, &[gain], &f);
                } else {
                    c.update(&raw, &f);
                }
                if t > 150 && c.settled() {
                    strongest = strongest.max(c.motion(&f, 6.0, 1e-4).0);
                }
            }
            strongest
        };
        assert!(watch(true) < 1.0, "{}", watch(true));
        assert!(watch(false) > 1.0, "{}", watch(false));
    }

    #[test]
    fn a_movement_is_dated_to_its_start() {
        // with noise the step is seen late, but its start is found within a few ticks
        for sigma in [0.0, 0.05, 0.1] {
            let f = Filtered::new(0.39);
            let mut c = Constancy::default();
            let mut noise = Noise(7);
            let mut x = 0.0;
            for t in 0..500 {
                let truth = if t >= 300 { 0.4 } else { 0.1 };
                x = if t == 0 {
                    truth
                } else {
                    x + 0.39 * (truth + sigma * noise.next() - x)
                };
                c.update(&[x], &f);
                let (m, _, after) = c.motion(&f, 6.0, 1e-4);
                if c.settled() && t >= 300 && m > 1.0 {
                    let started = t + 1 - after;
                    assert!(
                        (started as i64 - 300).abs() <= 4,
                        "σ {sigma}: dated {started} at {t}"
                    );
                    break;
                }
                assert!(t < 400, "σ {sigma}: never seen");
            }
        }
    }

    #[test]
    fn a_movement_taken_into_a_posture_is_not_seen_again() {
        let (mut c, _, motion) = watch(0.1, 0.39, 0.21);
        assert!(motion[300..420].iter().any(|m| m.0 > 1.0));
        let f = Filtered::new(0.39);
        c.posture_at(&f, 0, &[false, true]);
        assert!(c.motion(&f, 5.0, 1e-4).0 < 1.0);
    }

    #[test]
    fn a_posture_keeps_what_did_not_move() {
        let (mut c, _, _) = watch(0.1, 0.39, 0.21);
        let f = Filtered::new(0.39);
        let before = c.held.clone();
        let p = c.posture_at(&f, 0, &[false, false]).to_vec();
        assert_eq!(p[0], before[0], "the still DOF keeps its value");
        assert!(
            (p[1] - 0.31).abs() < 0.03,
            "the moved DOF takes its new mean: {}",
            p[1]
        );
    }

    #[test]
    fn the_first_posture_is_at_neutral_within_its_noise_of_it() {
        // a DOF still at neutral and one far from it, through 3° of noise a tick: the first mean is
        // short, so it sits off neutral; the first posture is at neutral all the same (and the far
        // DOF where it is seen)
        let (a, sigma) = (0.39, 0.05);
        let f = Filtered::new(a);
        let mut off = 0.0;
        for seed in 0..40u64 {
            let mut c = Constancy::default();
            let mut noise = Noise(seed * 7919 + 1);
            let mut smoothed = [0.0f64; 2];
            for t in 0.. {
                for (k, truth) in [0.0, 0.5].into_iter().enumerate() {
                    let x = truth + sigma * noise.next();
                    smoothed[k] = if t == 0 {
                        x
                    } else {
                        smoothed[k] + a * (x - smoothed[k])
                    };
                }
                c.update(&smoothed, &f);
                if !c.held.is_empty() {
                    break;
                }
                assert!(t < 200, "seed {seed}: never settled");
            }
            assert_eq!(c.held[0], 0.0, "seed {seed}: seen at {}", c.seen[0]);
            assert_eq!(c.held[1], c.seen[1], "seed {seed}");
            // the control: what is seen of the still DOF (the first posture before) is off neutral
            // (0.7° RMS)
            off += c.seen[0].powi(2);
        }
        let rms = (off / 40.0).sqrt();
        assert!(rms > 0.1 * sigma, "seen {rms} rad off neutral (RMS)");
    }

    /// Clean angles of one DOF, `f(t)` for t in 0..n, through constancy.
    fn clean(n: usize, f: impl Fn(usize) -> f64) -> (Constancy, Filtered) {
        let filtered = Filtered::new(1.0);
        let mut c = Constancy::default();
        for t in 0..n {
            c.update(&[f(t)], &filtered);
        }
        (c, filtered)
    }

    #[test]
    fn a_steady_movement_does_not_bend_and_a_stop_does() {
        let tol = 1.5f64.to_radians();
        // 1° per tick for 30 ticks: straight
        let (c, f) = clean(60, |t| (t.saturating_sub(30) as f64).to_radians());
        assert_eq!(c.bend(29, &f, tol), None);
        // a move that stops 10 ticks ago: the bend is there
        let (c, f) = clean(60, |t| (t.clamp(20, 50) as f64 - 20.0).to_radians());
        assert_eq!(c.bend(40, &f, tol), Some(9));
        // a reversal 15 ticks ago
        let (c, f) = clean(60, |t| {
            (15.0 - (t as f64 - 44.0).abs()).max(0.0).to_radians()
        });
        assert_eq!(c.bend(25, &f, tol), Some(15));
        // under the tolerance, a slight curve is no bend
        let (c, f) = clean(60, |t| (0.001 * (t as f64 - 30.0).powi(2)).to_radians());
        assert_eq!(c.bend(30, &f, tol), None);
    }

    #[test]
    fn departures_and_tolerances_follow_the_noise() {
        let (c, f) = clean(40, |_| 0.2);
        assert!(!c.departed(&[0.2], &f, 0.01));
        assert!(c.departed(&[0.2 + 0.011], &f, 0.01));
        // with noise, the tolerance grows with it
        let (noisy, _, _) = watch(0.1, 0.39, 0.0);
        let fn_ = Filtered::new(0.39);
        assert!(
            noisy.tolerance(1, &fn_, 0.01) > 0.05,
            "{}",
            noisy.tolerance(1, &fn_, 0.01)
        );
    }

    /// One DOF seen through noise of `sigma` (rad, then the eyes' filter 0.5), 400 ticks still at 0
    /// and then `path(t)` for `t` ticks since: the state after `ticks` of the path.
    fn seen_path(sigma: f64, ticks: usize, path: impl Fn(usize) -> f64) -> (Constancy, Filtered) {
        let (f, a) = (Filtered::new(0.5), 0.5);
        let mut c = Constancy::default();
        let mut noise = Noise(17);
        let mut smoothed = 0.0;
        for t in 0..400 + ticks {
            let truth = if t < 400 { 0.0 } else { path(t - 400) };
            smoothed += a * (truth + sigma * noise.next() - smoothed);
            c.update(&[smoothed, 0.0], &f);
        }
        (c, f)
    }

    #[test]
    fn a_settle_arrives_where_its_creep_sinks_into_the_noise() {
        // a 30° approach of a body's first-order lag (8 ticks), its last degrees creeping on: in 1° of
        // noise a tick the last of it is no movement, and the window's last ticks are quiet from about
        // where the remaining creep fell under the noise, not only at its very end
        let settle = |t: usize| 0.52 * (1.0 - (-(t as f64) / 8.0).exp());
        let (c, f) = seen_path(0.0175, 35, settle);
        let quiet = c.quiet_for(&f, 6.0, 2e-4, 35);
        assert!(
            (10..=30).contains(&quiet),
            "a settle's last {quiet} of 35 ticks read as quiet"
        );
        // the same 30° at a steady rate over the window moves to its end
        let (c, f) = seen_path(0.0175, 35, |t| 0.52 * t as f64 / 35.0);
        let quiet = c.quiet_for(&f, 6.0, 2e-4, 35);
        assert!(
            quiet < 10,
            "a steady movement's last {quiet} ticks read as quiet"
        );
        // without noise the creep is seen to its end: a change over the floor is movement
        let (c, f) = seen_path(0.0, 35, settle);
        let clean = c.quiet_for(&f, 6.0, 2e-4, 35);
        assert!(
            clean < 10,
            "a clean settle's last {clean} ticks read as quiet"
        );
        // and a joint that stands still is quiet over every tick asked
        let (c, f) = seen_path(0.0175, 35, |_| 0.0);
        assert_eq!(c.quiet_for(&f, 6.0, 2e-4, 35), 35);
    }

    #[test]
    fn a_bend_is_judged_against_one_repetitions_noise() {
        // a noisy joint (its span at MAX_SPAN, so its tolerance grows with its noise) read alone,
        // then as the mean of three repetitions: its noise 1/√3 of one's
        let sigma = 0.5;
        let mut noise = Noise(7);
        let f = Filtered::new(1.0);
        let mut c = Constancy::default();
        for _ in 0..400 {
            c.update(&[0.3 + sigma * noise.next()], &f);
        }
        let (alone, alone_noise) = (c.tolerance(0, &f, 0.0), c.jitter[0]);
        assert_eq!(c.span[0], MAX_SPAN);
        c.pooled = 3;
        for _ in 0..400 {
            c.update(&[0.3 + sigma / 3f64.sqrt() * noise.next()], &f);
        }
        let pooled_noise = c.jitter[0];
        assert!(
            (pooled_noise / alone_noise - 1.0 / 3f64.sqrt()).abs() < 0.15,
            "{pooled_noise} vs {alone_noise}"
        );
        let pooled = c.tolerance(0, &f, 0.0);
        assert!(
            (pooled / alone - 1.0).abs() < 0.15,
            "one repetition's tolerance {alone}, pooled {pooled}"
        );
        // the control: taken as read alone, the quieter noise would be the tolerance's
        c.pooled = 1;
        let quieter = c.tolerance(0, &f, 0.0);
        assert!(quieter < 0.75 * alone, "{quieter} vs {alone}");
        // a signal no quieter pooled (nothing to average out) keeps its own tolerance
        let mut same = Constancy::default();
        for _ in 0..400 {
            same.update(&[0.3 + sigma * noise.next()], &f);
        }
        let own = same.tolerance(0, &f, 0.0);
        same.pooled = 3;
        assert_eq!(own.to_bits(), same.tolerance(0, &f, 0.0).to_bits());
    }

    #[test]
    fn a_posture_is_read_centred_where_it_can_be() {
        // a ramp read 10 ticks back: centred, the value there; near now, the last span's mean
        let (mut c, f) = clean(60, |t| t as f64 * 0.01);
        c.span = vec![9];
        assert!((c.centred(0, 10) - 0.49).abs() < 1e-9);
        assert!((c.centred(0, 0) - 0.55).abs() < 1e-9);
        let _ = f;
    }
}
