//! The DRAMA kernel: equations 1–4 of Billard & Matarić (2000) on plain data, no Bevy.
//!
//! # The paper's equations
//!
//! Unit activation (eq. 1):
//! `y_i(t) = F(x_i(t) + τ_ii·y_i(t−1) + Σ_{j≠i} G(τ_ji, w_ji, y_j(t−1)))`,
//! "F is the identity function for input values less than 1 and saturates to 1 for input values greater
//! than 1".
//!
//! Retrieval (eq. 2): `G = A(τ_ji)·B(w_ji)`, `A = 1 − Θ(|y_j(t−1) − τ_ji|, ε)`, `B = Θ(w_ji, δ)`, where
//! Θ(x, H) "outputs 1 when x >= H and 0 otherwise"; ε "is equal to 0.1·τ in the simulations, allowing a 10%
//! imprecision in the record of the time delay of units coactivation"; δ "is max_{y_j>0}(w_ji)/θ" with
//! θ = 2, the maximum taken over "the connections between activated units j and unit i, which satisfy the
//! temporal condition encoded in A".
//!
//! Training (eqs. 3, 4): `w_ji(t) = w_ji(t−1) + a`;
//! `τ_ji(t) = (τ_ji(t−1)·w_ji/a + y_j(t)/y_i(t)) / (w_ji/a + 1)`.
//!
//! # The contract this module implements (the paper made precise)
//!
//! * N units; unit i has activity `y_i ∈ [0,1]`, external input `x_i(t) ≥ 0` and self-decay `d_i` (the
//!   paper's τ_ii), one value per network that a unit may override. Every ordered pair j→i (j ≠ i) has a
//!   time parameter τ_ji and a confidence w_ji, both 0 until learned; only learned links are stored, so a
//!   retrieval step costs O(N + learned connections).
//! * Start: every `y_i(−1) = 0`.
//! * **Synchronous retrieval.** Every unit reads the previous step's activities (the paper's `t−1` on the
//!   right-hand side of eq. 1):
//!   `A_ji = 1` iff `w_ji > 0`, `y_j(t−1) > 0` and `|y_j(t−1) − τ_ji| < ε·τ_ji` (A is 1 − Θ, so the
//!   window is strict); `δ_i = max{w_ji : A_ji = 1}/θ`; `B_ji = 1` iff `w_ji ≥ δ_i`;
//!   `y_i(t) = min(1, (x_i(t) + d_i·y_i(t−1)) + Σ_j A_ji·B_ji)`, summed in that order.
//! * **Activity floor.** If `y_i(t) < floor` (default 0.01) it is set to 0. The paper's decaying units
//!   never reach 0 exactly; without a floor every unit that ever fired would stay "activated" (y_j > 0)
//!   forever and keep learning spurious, ever longer delays. The floor is the shortest activity the
//!   network still treats as a memory, and so it bounds the longest learnable delay:
//!   `k_max = ln(floor/(1−ε)) / ln d` steps.
//! * **Learning** happens only on steps whose learning gate is open, after retrieval, for every `j ≠ i`
//!   with `x_i(t) > 0`, `y_j(t) > 0` and `y_i(t) > 0`: `n = w_ji/a`, `τ_ji ← (τ_ji·n + y_j(t)/y_i(t))/(n+1)`,
//!   `w_ji ← w_ji + a`. Requiring `x_i > 0` is how "learning of time series" is read here: a unit learns
//!   where its activity came from only when the world (its input) drives it, never from its own recalled
//!   activity. τ is therefore the running mean of the observed activity ratios.
//!
//! # What the contract implies
//!
//! Units driven together at full activity learn `τ = y_j/y_i = 1` in **both** directions; at retrieval each
//! then re-excites the other (|1 − 1| < ε) and the pair holds itself at 1 forever. That is a property of
//! the equations, not a bug to patch here; the brain modules design around it (see `brain::cerebellum`
//! and `brain::premotor`).
//!
//! A unit driven once to 1 and then left to decay reaches `d^k` after k steps; a link learned k steps
//! later has `τ = d^k` and at retrieval fires as soon as `y_j < τ(1+ε)`, i.e. up to
//! `ln(1+ε)/|ln d|` steps early.

use std::fmt;

/// Parameters shared by every unit of one network (the per-unit decay may override `decay`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DramaParams {
    /// ε: relative width of the temporal window of eq. 2 (paper: 0.1).
    pub epsilon: f64,
    /// θ: divisor of the weight threshold δ (paper: 2).
    pub theta: f64,
    /// a: the confidence increment of eq. 3 (paper: implicit 1).
    pub increment: f64,
    /// Activities below this are set to 0.
    pub floor: f64,
    /// d = τ_ii, the self-decay of every unit that does not override it.
    pub decay: f64,
    /// Each link's window follows the spread of the delays it observed ([`window`]) instead of ε.
    pub adaptive: bool,
}

impl Default for DramaParams {
    fn default() -> Self {
        Self {
            epsilon: 0.1,
            theta: 2.0,
            increment: 1.0,
            floor: 0.01,
            decay: 0.95,
            adaptive: false,
        }
    }
}

/// One learned connection j→i, stored in the incoming list of its target i.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Link {
    /// The source unit j.
    pub from: usize,
    /// τ_ji: the mean ratio y_j/y_i observed when i was driven.
    pub tau: f64,
    /// w_ji: the confidence (number of co-activations × a).
    pub weight: f64,
    /// The sum of squared deviations of the observed ratios from their running mean (Welford's M2,
    /// updated with τ): their spread, which the adaptive window reads. Learning and fixed-ε retrieval
    /// never read it.
    pub spread: f64,
}

/// The adaptive window is this many standard deviations of a link's observed ratios (relative to τ)…
pub const ADAPTIVE_SIGMAS: f64 = 3.0;
/// … and no narrower than this many ticks of decay either side (`d^−1.5 − 1`): delays are known to the
/// tick, and retrieval reads the previous tick, so a window must open a tick early to fire on time …
pub const ADAPTIVE_MIN_TICKS: f64 = 1.5;
/// … nor wider than this.
pub const ADAPTIVE_MAX: f64 = 0.3;

/// The relative width of link `j→i`'s temporal window in eq. 2's A. Fixed mode: ε. Adaptive mode (the
/// paper's open problem, "reducing the error margin … decreases the robustness of the system to noisy
/// inputs"): each link's own `ε_ji = clamp(K·σ_ji/τ_ji, d^−1.5 − 1, ε_max)`, σ_ji the standard
/// deviation of the ratios it observed (K = [`ADAPTIVE_SIGMAS`], [`ADAPTIVE_MIN_TICKS`],
/// [`ADAPTIVE_MAX`]): a delay that was the same in every repetition is recalled to the tick, a delay
/// that varied with the tolerance its variation asks for. A link observed once has shown no spread and
/// gets the narrowest window.
#[inline]
pub fn window(link: &Link, params: &DramaParams) -> f64 {
    window_above(link, params, narrowest_window(params))
}

/// The narrowest adaptive window, `d^−1.5 − 1` (ε where the decay gives no tick, and in fixed mode), at
/// most ε_max: the same for every link, so a unit's retrieval sum takes it once ([`window_above`]).
#[inline]
pub fn narrowest_window(params: &DramaParams) -> f64 {
    if !params.adaptive {
        return params.epsilon;
    }
    if params.decay > 0.0 && params.decay < 1.0 {
        params.decay.powf(-ADAPTIVE_MIN_TICKS) - 1.0
    } else {
        params.epsilon
    }
    .min(ADAPTIVE_MAX)
}

/// [`window`] given its [`narrowest_window`] `least`.
#[inline]
pub fn window_above(link: &Link, params: &DramaParams, least: f64) -> f64 {
    if !params.adaptive {
        return params.epsilon;
    }
    let n = link.weight / params.increment;
    if n < 1.5 || link.tau <= 0.0 {
        return least;
    }
    (ADAPTIVE_SIGMAS * (link.spread.max(0.0) / n).sqrt() / link.tau).clamp(least, ADAPTIVE_MAX)
}

/// The sparse connections of one network: for each target unit, its learned incoming links sorted by
/// source, stored contiguously (compressed rows) so that a retrieval step streams through memory.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Connections {
    /// `links[offsets[i]..offsets[i + 1]]` are the links into unit i.
    offsets: Vec<usize>,
    links: Vec<Link>,
}

impl Connections {
    /// No learned connection among `units` units.
    pub fn new(units: usize) -> Self {
        Self {
            offsets: vec![0; units + 1],
            links: Vec::new(),
        }
    }

    /// Number of units.
    pub fn units(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Add a unit (with no connection); returns its index.
    pub fn add_unit(&mut self) -> usize {
        if self.offsets.is_empty() {
            self.offsets.push(0);
        }
        self.offsets.push(self.links.len());
        self.units() - 1
    }

    /// The learned links into `to`, sorted by source.
    pub fn incoming(&self, to: usize) -> &[Link] {
        &self.links[self.offsets[to]..self.offsets[to + 1]]
    }

    fn find(&self, from: usize, to: usize) -> Result<usize, usize> {
        let start = self.offsets[to];
        match self.incoming(to).binary_search_by_key(&from, |l| l.from) {
            Ok(k) => Ok(start + k),
            Err(k) => Err(start + k),
        }
    }

    /// The learned link `from → to`, if any.
    pub fn get(&self, from: usize, to: usize) -> Option<Link> {
        if to >= self.units() {
            return None;
        }
        self.find(from, to).ok().map(|k| self.links[k])
    }

    /// Total number of learned connections.
    pub fn count(&self) -> usize {
        self.links.len()
    }

    /// Every learned connection as `(from, to, link)`, sorted by `from` then `to`.
    pub fn sorted(&self) -> Vec<(usize, usize, Link)> {
        let mut all: Vec<(usize, usize, Link)> = (0..self.units())
            .flat_map(|to| self.incoming(to).iter().map(move |l| (l.from, to, *l)))
            .collect();
        all.sort_by_key(|&(from, to, _)| (from, to));
        all
    }

    /// Set (or create) the link `from → to`. Used to restore saved networks and to pre-wire innate
    /// connections; a link with `weight <= 0` is removed. (Within one network `from == to` would be a
    /// self-connection, which DRAMA does not have — τ_ii is the decay; between two populations, as in a
    /// [`Projection`], the indices are in different spaces.)
    pub fn set(&mut self, from: usize, to: usize, tau: f64, weight: f64) {
        match self.find(from, to) {
            Ok(k) if weight > 0.0 => {
                let spread = self.links[k].spread;
                self.links[k] = Link {
                    from,
                    tau,
                    weight,
                    spread,
                }
            }
            Ok(k) => {
                self.links.remove(k);
                self.offsets[to + 1..].iter_mut().for_each(|o| *o -= 1);
            }
            Err(k) if weight > 0.0 => {
                self.links.insert(
                    k,
                    Link {
                        from,
                        tau,
                        weight,
                        spread: 0.0,
                    },
                );
                self.offsets[to + 1..].iter_mut().for_each(|o| *o += 1);
            }
            Err(_) => {}
        }
    }

    /// Set the spread of an existing link `from → to` (restoring a saved network).
    pub fn set_spread(&mut self, from: usize, to: usize, spread: f64) {
        if to < self.units()
            && let Ok(k) = self.find(from, to)
        {
            self.links[k].spread = spread;
        }
    }

    /// Forget every learned link.
    pub fn clear(&mut self) {
        self.links.clear();
        self.offsets.iter_mut().for_each(|o| *o = 0);
    }

    /// Apply the training rule (eqs. 3–4) to a batch of pairs `(from, to, y_from/y_to)`: existing links
    /// are updated in place, new ones merged in one pass.
    pub fn reinforce(&mut self, pairs: &[(usize, usize, f64)], increment: f64) {
        let mut fresh: Vec<(usize, usize, f64)> = Vec::new();
        for &(from, to, ratio) in pairs {
            match self.find(from, to) {
                Ok(k) => {
                    let link = &mut self.links[k];
                    let n = link.weight / increment;
                    let old = link.tau;
                    link.tau = (link.tau * n + ratio) / (n + 1.0);
                    link.spread += (ratio - old) * (ratio - link.tau);
                    link.weight += increment;
                }
                Err(_) => fresh.push((from, to, ratio)),
            }
        }
        if fresh.is_empty() {
            return;
        }
        fresh.sort_by_key(|&(from, to, _)| (to, from));
        let units = self.units();
        let mut links = Vec::with_capacity(self.links.len() + fresh.len());
        let mut offsets = Vec::with_capacity(units + 1);
        let mut f = 0;
        for to in 0..units {
            offsets.push(links.len());
            let old = &self.links[self.offsets[to]..self.offsets[to + 1]];
            let mut o = 0;
            while o < old.len() || (f < fresh.len() && fresh[f].1 == to) {
                let take_fresh = f < fresh.len()
                    && fresh[f].1 == to
                    && (o >= old.len() || fresh[f].0 < old[o].from);
                if take_fresh {
                    links.push(Link {
                        from: fresh[f].0,
                        tau: fresh[f].2,
                        weight: increment,
                        spread: 0.0,
                    });
                    f += 1;
                } else {
                    links.push(old[o]);
                    o += 1;
                }
            }
        }
        offsets.push(links.len());
        self.links = links;
        self.offsets = offsets;
    }
}

/// Whether eq. 2 can ever retrieve `link`: it has a confidence, and its temporal window reaches below
/// 1, the activity of a unit as it fires (from there it only decays). A link with `τ·(1 − ε) ≥ 1` was
/// learned where the target was driven below its source's activity, and no activity of the source
/// matches it.
#[inline]
pub fn reachable(link: &Link, params: &DramaParams) -> bool {
    link.weight > 0.0 && link.tau * (1.0 - window(link, params)) < 1.0
}

/// `A_ji` of eq. 2: the source's previous activity lies strictly inside the temporal window of the link
/// (of relative width `epsilon`: ε, or the link's own [`window`]).
#[inline]
pub fn temporal_match(link: &Link, y_from: f64, epsilon: f64) -> bool {
    link.weight > 0.0 && y_from > 0.0 && (y_from - link.tau).abs() < epsilon * link.tau
}

/// `Σ_j A_ji·B_ji` for one target: the number of links that satisfy the temporal condition and whose
/// confidence is at least `max w / θ` among those.
pub fn retrieval_sum(links: &[Link], previous: &[f64], params: &DramaParams) -> f64 {
    let theta = params.theta;
    // First pass: the confidences of the links that satisfy the temporal condition (kept on the stack
    // so the sources' activities are read once) and their maximum; then count those ≥ max/θ.
    const STACK: usize = 32;
    let mut matched = [0.0f64; STACK];
    let mut count = 0usize;
    let mut max_weight = f64::NEG_INFINITY;
    // (a silent source matches no window, so its link's window is not worked out; the narrowest
    // window, a power, once per unit and only if one of its sources is active)
    let mut least = None;
    let mut matches = |link: &Link| {
        let y = previous[link.from];
        if !(y > 0.0 && link.weight > 0.0) {
            return false;
        }
        let least = *least.get_or_insert_with(|| narrowest_window(params));
        temporal_match(link, y, window_above(link, params, least))
    };
    for link in links {
        if matches(link) {
            if count < STACK {
                matched[count] = link.weight;
            }
            count += 1;
            max_weight = max_weight.max(link.weight);
        }
    }
    if count == 0 {
        return 0.0;
    }
    let delta = max_weight / theta;
    if count <= STACK {
        matched[..count].iter().filter(|&&w| w >= delta).count() as f64
    } else {
        links
            .iter()
            .filter(|l| l.weight >= delta && matches(l))
            .count() as f64
    }
}

/// Eq. 1 with the floor for one unit.
#[inline]
pub fn activation(input: f64, decay: f64, previous: f64, retrieved: f64, floor: f64) -> f64 {
    let y = ((input + decay * previous) + retrieved).min(1.0);
    if y < floor { 0.0 } else { y }
}

/// Synchronous retrieval: `next[i] = y_i(t)` from `previous[i] = y_i(t−1)` and `input[i] = x_i(t)`.
/// `decay(i)` gives each unit's self-decay.
pub fn retrieve(
    conn: &Connections,
    previous: &[f64],
    input: &[f64],
    decay: impl Fn(usize) -> f64,
    params: &DramaParams,
    next: &mut [f64],
) {
    let n = conn.units();
    debug_assert!(previous.len() == n && input.len() == n && next.len() == n);
    for i in 0..n {
        let retrieved = retrieval_sum(conn.incoming(i), previous, params);
        next[i] = activation(input[i], decay(i), previous[i], retrieved, params.floor);
    }
}

/// The training rule applied after retrieval on a step whose gate is open: every pair j→i with
/// `x_i(t) > 0`, `y_j(t) > 0`, `y_i(t) > 0` (j ≠ i) is reinforced.
pub fn learn(conn: &mut Connections, input: &[f64], activity: &[f64], increment: f64) {
    let active: Vec<usize> = (0..activity.len()).filter(|&j| activity[j] > 0.0).collect();
    let mut pairs = Vec::new();
    for &i in &active {
        if input[i] <= 0.0 {
            continue;
        }
        for &j in &active {
            if j != i {
                pairs.push((j, i, activity[j] / activity[i]));
            }
        }
    }
    conn.reinforce(&pairs, increment);
}

/// Learned connections between two populations (a *lower* one, e.g. M1 cells or cerebellar units, and an
/// *upper* one, PM nodes), learned in both directions at once — the paper's "In DRAMA, learning is
/// bidirectional". `up` holds the links lower → upper (indexed by upper unit), `down` the links
/// upper → lower (indexed by lower unit); both follow eqs. 3–4.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Projection {
    pub up: Connections,
    pub down: Connections,
}

impl Projection {
    pub fn new(lower: usize, upper: usize) -> Self {
        Self {
            up: Connections::new(upper),
            down: Connections::new(lower),
        }
    }

    /// Grow the upper population by one unit.
    pub fn add_upper(&mut self) -> usize {
        self.up.add_unit()
    }

    /// Grow the lower population by one unit.
    pub fn add_lower(&mut self) -> usize {
        self.down.add_unit()
    }

    /// Number of learned links in both directions.
    pub fn count(&self) -> usize {
        self.up.count() + self.down.count()
    }

    /// Learning on an open gate: for every upper unit i with `x_i > 0` and `y_i > 0` and every lower
    /// unit j with `y_j > 0`, the link j→i learns the ratio `y_j/y_i` and the link i→j the ratio
    /// `y_i/y_j` (eqs. 3–4 in both directions).
    pub fn learn(&mut self, lower_y: &[f64], upper_x: &[f64], upper_y: &[f64], increment: f64) {
        let mut up = Vec::new();
        let mut down = Vec::new();
        for (i, (&x, &yi)) in upper_x.iter().zip(upper_y).enumerate() {
            if x <= 0.0 || yi <= 0.0 {
                continue;
            }
            for (j, &yj) in lower_y.iter().enumerate() {
                if yj > 0.0 {
                    up.push((j, i, yj / yi));
                    down.push((i, j, yi / yj));
                }
            }
        }
        self.up.reinforce(&up, increment);
        self.down.reinforce(&down, increment);
    }

    /// Forget every learned link, keeping the sizes.
    pub fn clear(&mut self) {
        self.up.clear();
        self.down.clear();
    }
}

/// A self-contained DRAMA network (connections, per-unit decay and activities), used by the
/// `mimesis drama` command, the benchmarks and the tests. The ECS keeps activities in unit entities
/// instead and calls [`retrieve`] and [`learn`] directly.
#[derive(Clone, Debug)]
pub struct Network {
    pub params: DramaParams,
    pub connections: Connections,
    /// Per-unit decay overrides (`None`: the network's `params.decay`).
    pub decay_override: Vec<Option<f64>>,
    activity: Vec<f64>,
    scratch: Vec<f64>,
}

impl Network {
    pub fn new(units: usize, params: DramaParams) -> Self {
        Self {
            params,
            connections: Connections::new(units),
            decay_override: vec![None; units],
            activity: vec![0.0; units],
            scratch: vec![0.0; units],
        }
    }

    pub fn units(&self) -> usize {
        self.activity.len()
    }

    /// y(t) after the last step (all 0 before the first).
    pub fn activity(&self) -> &[f64] {
        &self.activity
    }

    /// The decay of unit `i`.
    pub fn decay(&self, i: usize) -> f64 {
        self.decay_override[i].unwrap_or(self.params.decay)
    }

    /// One step: retrieval with `input` = x(t), then learning if `learn_gate`.
    pub fn step(&mut self, input: &[f64], learn_gate: bool) {
        assert_eq!(input.len(), self.units(), "one input per unit");
        let default_decay = self.params.decay;
        let overrides = &self.decay_override;
        retrieve(
            &self.connections,
            &self.activity,
            input,
            |i| overrides[i].unwrap_or(default_decay),
            &self.params,
            &mut self.scratch,
        );
        std::mem::swap(&mut self.activity, &mut self.scratch);
        if learn_gate {
            learn(
                &mut self.connections,
                input,
                &self.activity,
                self.params.increment,
            );
        }
    }

    /// Overwrite the activities (a module's inhibition acting on the network between steps).
    pub fn set_activity(&mut self, y: &[f64]) {
        self.activity.copy_from_slice(y);
    }

    /// Set every activity back to 0 (y(−1) = 0), keeping what was learned.
    pub fn reset_activity(&mut self) {
        self.activity.iter_mut().for_each(|y| *y = 0.0);
    }
}

/// Why a set of DRAMA parameters is refused.
#[derive(Clone, Debug, PartialEq)]
pub struct InvalidParams(pub String);

impl fmt::Display for InvalidParams {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for InvalidParams {}

impl DramaParams {
    /// Refuse values for which the equations are meaningless.
    pub fn validate(&self) -> Result<(), InvalidParams> {
        let check = |name: &str, v: f64, ok: bool, range: &str| {
            if v.is_finite() && ok {
                Ok(())
            } else {
                Err(InvalidParams(format!(
                    "{name} = {v} is out of range: {range}"
                )))
            }
        };
        check("epsilon", self.epsilon, self.epsilon > 0.0, "must be > 0")?;
        check("theta", self.theta, self.theta >= 1.0, "must be >= 1")?;
        check(
            "increment",
            self.increment,
            self.increment > 0.0,
            "must be > 0",
        )?;
        check(
            "floor",
            self.floor,
            (0.0..1.0).contains(&self.floor),
            "must be in [0, 1)",
        )?;
        check(
            "decay",
            self.decay,
            (0.0..=1.0).contains(&self.decay),
            "must be in [0, 1]",
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn params() -> DramaParams {
        DramaParams::default()
    }

    /// A network with one learned link 0 → 1.
    fn linked(tau: f64, weight: f64, p: DramaParams) -> Network {
        let mut net = Network::new(2, p);
        net.connections.set(0, 1, tau, weight);
        net
    }

    #[test]
    fn input_and_decay_add_and_saturate() {
        let mut net = Network::new(1, params());
        net.step(&[0.6], false);
        assert_eq!(net.activity(), &[0.6]);
        net.step(&[0.6], false);
        // 0.6 + 0.95·0.6 = 1.17 saturates to 1
        assert_eq!(net.activity(), &[1.0]);
        net.step(&[0.0], false);
        assert_eq!(net.activity(), &[0.95]);
    }

    #[test]
    fn floor_sets_small_activity_to_zero() {
        let mut net = Network::new(
            1,
            DramaParams {
                floor: 0.5,
                ..params()
            },
        );
        net.step(&[0.6], false);
        assert_eq!(net.activity(), &[0.6]);
        net.step(&[0.0], false); // 0.57
        assert_eq!(net.activity(), &[0.57]);
        net.step(&[0.0], false); // 0.5415
        net.step(&[0.0], false); // 0.514425
        net.step(&[0.0], false); // 0.48870375 < 0.5 → 0
        assert_eq!(net.activity(), &[0.0]);
        // an input exactly at the floor survives (the test is y < floor)
        net.step(&[0.5], false);
        assert_eq!(net.activity(), &[0.5]);
    }

    #[test]
    fn epsilon_window_is_strict_on_both_edges() {
        // τ = 0.5, ε = 0.25, ε·τ = 0.125 (all exact in binary): the window is (0.375, 0.625)
        let p = DramaParams {
            decay: 0.0,
            floor: 0.0,
            epsilon: 0.25,
            ..params()
        };
        for (y, fires) in [
            (0.5, true),
            (0.376, true),
            (0.624, true),
            (0.375, false),
            (0.625, false),
            (0.3, false),
        ] {
            let mut net = linked(0.5, 1.0, p);
            net.step(&[y, 0.0], false);
            net.step(&[0.0, 0.0], false);
            assert_eq!(net.activity()[1] == 1.0, fires, "y_j = {y}");
        }
    }

    #[test]
    fn retrieval_reads_the_previous_step() {
        let p = DramaParams {
            decay: 0.0,
            floor: 0.0,
            ..params()
        };
        let mut net = linked(0.5, 1.0, p);
        net.step(&[0.5, 0.0], false);
        assert_eq!(
            net.activity(),
            &[0.5, 0.0],
            "same step: unit 1 has not seen unit 0 yet"
        );
        net.step(&[0.0, 0.0], false);
        assert_eq!(net.activity(), &[0.0, 1.0]);
    }

    fn with_theta(theta: f64) -> DramaParams {
        DramaParams {
            epsilon: 0.1,
            theta,
            ..DramaParams::default()
        }
    }

    #[test]
    fn theta_selects_among_competing_connections() {
        let p = DramaParams {
            decay: 0.0,
            floor: 0.0,
            ..params()
        };
        // three sources into unit 3 with weights 4, 2, 1: δ = 4/2 = 2 → the first two count
        let mut net = Network::new(4, p);
        net.connections.set(0, 3, 0.5, 4.0);
        net.connections.set(1, 3, 0.5, 2.0);
        net.connections.set(2, 3, 0.5, 1.0);
        let probe = |net: &mut Network, y: [f64; 3]| {
            net.reset_activity();
            net.step(&[y[0], y[1], y[2], 0.0], false);
            net.step(&[0.0; 4], false);
            net.activity()[3]
        };
        // only the weakest active: it is the max among matching links, so it fires alone
        assert_eq!(probe(&mut net, [0.0, 0.0, 0.5]), 1.0);
        // the strongest out of its window: max among the matching ones is 2, so 2 and 1 both pass
        net.params.floor = 0.0;
        let mut small = net.clone();
        small.params.theta = 2.0;
        assert_eq!(probe(&mut small, [0.9, 0.5, 0.5]), 1.0);
        // with a small input on unit 3 the count becomes visible below saturation
        let mut counted = Network::new(
            4,
            DramaParams {
                decay: 0.0,
                floor: 0.0,
                theta: 2.0,
                ..params()
            },
        );
        counted.connections.set(0, 3, 0.5, 4.0);
        counted.connections.set(1, 3, 0.5, 2.0);
        counted.connections.set(2, 3, 0.5, 1.0);
        let y = [0.5, 0.5, 0.5];
        counted.step(&[y[0], y[1], y[2], 0.0], false);
        assert_eq!(
            retrieval_sum(
                counted.connections.incoming(3),
                counted.activity(),
                &with_theta(2.0)
            ),
            2.0
        );
        assert_eq!(
            retrieval_sum(
                counted.connections.incoming(3),
                counted.activity(),
                &with_theta(4.0)
            ),
            3.0
        );
        assert_eq!(
            retrieval_sum(
                counted.connections.incoming(3),
                counted.activity(),
                &with_theta(1.0)
            ),
            1.0
        );
        // a non-matching strong link does not raise δ
        let prev = [0.2, 0.5, 0.5, 0.0];
        assert_eq!(
            retrieval_sum(counted.connections.incoming(3), &prev, &with_theta(1.0)),
            1.0
        );
    }

    #[test]
    fn retrieval_adds_to_input_and_decay_then_saturates() {
        let p = DramaParams {
            decay: 0.5,
            floor: 0.0,
            ..params()
        };
        let mut net = linked(0.5, 1.0, p);
        net.step(&[0.5, 0.2], false);
        net.step(&[0.0, 0.0], false);
        // (0 + 0.5·0.2) + 1 = 1.1 → 1
        assert_eq!(net.activity()[1], 1.0);
    }

    #[test]
    fn learning_needs_input_on_the_target_and_activity_on_both() {
        let p = DramaParams {
            decay: 0.5,
            floor: 0.0,
            ..params()
        };
        let mut net = Network::new(3, p);
        net.step(&[1.0, 0.0, 0.0], true);
        assert_eq!(
            net.connections.count(),
            0,
            "a single active unit learns nothing"
        );
        net.step(&[0.0, 1.0, 0.0], true);
        // y0 = 0.5, y1 = 1, x1 > 0: 0→1 learned with τ = 0.5; 1→0 not (x0 = 0)
        assert_eq!(
            net.connections.get(0, 1),
            Some(Link {
                from: 0,
                tau: 0.5,
                weight: 1.0,
                spread: 0.0
            })
        );
        assert_eq!(net.connections.get(1, 0), None);
        assert_eq!(net.connections.count(), 1);
    }

    #[test]
    fn closed_gate_learns_nothing() {
        let mut net = Network::new(2, params());
        net.step(&[1.0, 0.0], false);
        net.step(&[0.0, 1.0], false);
        assert_eq!(net.connections.count(), 0);
    }

    #[test]
    fn tau_is_the_running_mean_of_ratios() {
        let p = DramaParams {
            decay: 0.0,
            floor: 0.0,
            ..params()
        };
        let mut net = Network::new(2, p);
        let ratios = [0.2, 0.5, 0.8];
        for r in ratios {
            net.reset_activity();
            net.step(&[r, 0.5], true); // y0 = r, y1 = 0.5 → ratio 2r, both have input: both directions learn
        }
        let l = net.connections.get(0, 1).unwrap();
        let mean = ratios.iter().map(|r| r / 0.5).sum::<f64>() / 3.0;
        assert!((l.tau - mean).abs() < 1e-12, "{} vs {mean}", l.tau);
        assert_eq!(l.weight, 3.0);
        // the reverse link: mean of 0.5/r
        let back = net.connections.get(1, 0).unwrap();
        let mean_back = ratios.iter().map(|r| 0.5 / r).sum::<f64>() / 3.0;
        assert!((back.tau - mean_back).abs() < 1e-12);
    }

    #[test]
    fn increment_scales_weight_and_the_mean_count() {
        let p = DramaParams {
            decay: 0.0,
            floor: 0.0,
            increment: 0.5,
            ..params()
        };
        let mut net = Network::new(2, p);
        net.step(&[0.4, 1.0], true);
        net.reset_activity();
        net.step(&[0.8, 1.0], true);
        let l = net.connections.get(0, 1).unwrap();
        assert_eq!(l.weight, 1.0);
        assert!((l.tau - 0.6).abs() < 1e-12);
    }

    #[test]
    fn units_driven_together_learn_tau_one_both_ways_and_hold_each_other() {
        // The property the brain modules design around (module doc).
        let p = DramaParams {
            decay: 0.9,
            ..params()
        };
        let mut net = Network::new(2, p);
        net.step(&[1.0, 1.0], true);
        assert_eq!(net.connections.get(0, 1).unwrap().tau, 1.0);
        assert_eq!(net.connections.get(1, 0).unwrap().tau, 1.0);
        for _ in 0..1000 {
            net.step(&[0.0, 0.0], false);
        }
        assert_eq!(net.activity(), &[1.0, 1.0]);
    }

    #[test]
    fn a_learned_delay_is_replayed_up_to_ln_1_plus_eps_over_ln_d_early() {
        let p = DramaParams {
            decay: 0.95,
            floor: 0.001,
            ..params()
        };
        let mut net = Network::new(2, p);
        let gap = 20;
        net.step(&[1.0, 0.0], true);
        for _ in 1..gap {
            net.step(&[0.0, 0.0], true);
        }
        net.step(&[0.0, 1.0], true);
        let tau = net.connections.get(0, 1).unwrap().tau;
        assert!((tau - 0.95f64.powi(gap)).abs() < 1e-12);
        net.reset_activity();
        net.step(&[1.0, 0.0], false);
        let mut fired = None;
        for t in 1..=gap + 5 {
            net.step(&[0.0, 0.0], false);
            if net.activity()[1] == 1.0 {
                fired = Some(t);
                break;
            }
        }
        let early_bound = (1.1f64.ln() / 0.95f64.ln().abs()).ceil() as i32;
        let t = fired.expect("replayed");
        assert!(
            t <= gap && t >= gap - early_bound,
            "fired at {t}, learned {gap}"
        );
    }

    #[test]
    fn adaptive_windows_follow_each_links_spread_and_fixed_ones_ignore_it() {
        let p = DramaParams {
            decay: 0.99,
            floor: 1e-6,
            adaptive: true,
            ..params()
        };
        // two links into unit 2: one always observed at the same ratio, one at varying ratios
        let mut c = Connections::new(3);
        for r in [0.5, 0.5, 0.5] {
            c.reinforce(&[(0, 2, r)], 1.0);
        }
        for r in [0.45, 0.5, 0.55] {
            c.reinforce(&[(1, 2, r)], 1.0);
        }
        let steady = c.get(0, 2).unwrap();
        let varied = c.get(1, 2).unwrap();
        assert_eq!(steady.spread, 0.0);
        // Welford: the spread of 0.45, 0.5, 0.55 about their mean is 2·0.05²
        assert!((varied.spread - 0.005).abs() < 1e-12, "{varied:?}");
        let least = 0.99f64.powf(-ADAPTIVE_MIN_TICKS) - 1.0;
        assert!((window(&steady, &p) - least).abs() < 1e-15);
        let sd = (0.005f64 / 3.0).sqrt();
        assert!((window(&varied, &p) - ADAPTIVE_SIGMAS * sd / 0.5).abs() < 1e-12);
        // fixed mode: ε for every link, whatever it observed
        let fixed = DramaParams {
            adaptive: false,
            ..p
        };
        assert_eq!(window(&steady, &fixed), fixed.epsilon);
        assert_eq!(window(&varied, &fixed), fixed.epsilon);
    }

    #[test]
    fn projections_learn_both_directions() {
        let mut p = Projection::new(3, 2);
        // upper unit 1 driven at 1, lower units 0 and 2 active at 0.5 and 0.25
        p.learn(&[0.5, 0.0, 0.25], &[0.0, 1.0], &[0.0, 1.0], 1.0);
        assert_eq!(p.up.get(0, 1).unwrap().tau, 0.5);
        assert_eq!(p.up.get(2, 1).unwrap().tau, 0.25);
        assert_eq!(p.down.get(1, 0).unwrap().tau, 2.0);
        assert_eq!(p.down.get(1, 2).unwrap().tau, 4.0);
        assert_eq!(p.count(), 4);
        // an upper unit without input learns nothing
        p.learn(&[0.5, 0.5, 0.5], &[0.0, 0.0], &[1.0, 1.0], 1.0);
        assert_eq!(p.count(), 4);
    }

    #[test]
    fn sparse_storage_counts_only_learned_links() {
        let mut c = Connections::new(100);
        c.set(3, 7, 0.5, 1.0);
        c.set(1, 7, 0.5, 1.0);
        c.set(9, 2, 0.5, 1.0);
        assert_eq!(c.count(), 3);
        let sorted: Vec<(usize, usize)> = c.sorted().iter().map(|&(f, t, _)| (f, t)).collect();
        assert_eq!(sorted, vec![(1, 7), (3, 7), (9, 2)]);
        c.set(3, 7, 0.5, 0.0);
        assert_eq!(c.count(), 2);
    }

    #[test]
    fn validation_names_the_parameter_and_range() {
        let e = DramaParams {
            theta: 0.5,
            ..params()
        }
        .validate()
        .unwrap_err();
        assert!(e.0.contains("theta") && e.0.contains(">= 1"), "{e}");
        assert!(
            DramaParams {
                epsilon: -0.1,
                ..params()
            }
            .validate()
            .is_err()
        );
        assert!(
            DramaParams {
                decay: f64::NAN,
                ..params()
            }
            .validate()
            .is_err()
        );
        assert!(params().validate().is_ok());
    }

    fn arb_params() -> impl Strategy<Value = DramaParams> {
        (
            0.01f64..0.5,
            1.0f64..5.0,
            0.1f64..3.0,
            0.0f64..0.2,
            0.0f64..1.0,
        )
            .prop_map(|(epsilon, theta, increment, floor, decay)| DramaParams {
                epsilon,
                theta,
                increment,
                floor,
                decay,
                adaptive: false,
            })
    }

    fn arb_series(units: usize) -> impl Strategy<Value = Vec<(bool, Vec<f64>)>> {
        prop::collection::vec(
            (
                any::<bool>(),
                prop::collection::vec(prop_oneof![3 => Just(0.0), 1 => 0.0f64..2.0], units),
            ),
            1..60,
        )
    }

    proptest! {
        #[test]
        fn activities_stay_in_unit_interval(p in arb_params(), series in arb_series(5)) {
            let mut net = Network::new(5, p);
            for (gate, x) in &series {
                net.step(x, *gate);
                for &y in net.activity() {
                    prop_assert!((0.0..=1.0).contains(&y), "y = {y}");
                }
            }
        }

        #[test]
        fn closed_gate_never_learns(p in arb_params(), series in arb_series(4)) {
            let mut net = Network::new(4, p);
            for (_, x) in &series {
                net.step(x, false);
            }
            prop_assert_eq!(net.connections.count(), 0);
        }

        #[test]
        fn tau_is_the_mean_of_observed_ratios(p in arb_params(), series in arb_series(3)) {
            // Replay the rule by hand: collect every ratio y_j/y_i seen on a learning step.
            let mut net = Network::new(3, p);
            let mut seen: std::collections::HashMap<(usize, usize), Vec<f64>> = Default::default();
            for (gate, x) in &series {
                net.step(x, *gate);
                if *gate {
                    let y = net.activity();
                    for i in 0..3 {
                        for j in 0..3 {
                            if i != j && x[i] > 0.0 && y[i] > 0.0 && y[j] > 0.0 {
                                seen.entry((j, i)).or_default().push(y[j] / y[i]);
                            }
                        }
                    }
                }
            }
            prop_assert_eq!(net.connections.count(), seen.len());
            for ((j, i), ratios) in &seen {
                let link = net.connections.get(*j, *i).unwrap();
                let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
                prop_assert!((link.tau - mean).abs() <= 1e-9 * mean.max(1.0), "τ {} vs mean {}", link.tau, mean);
                prop_assert!((link.weight - p.increment * ratios.len() as f64).abs() < 1e-9);
            }
        }
    }
}
