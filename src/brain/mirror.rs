//! Recognising a learned skill from its start — the "mirror" side of the model (Billard & Matarić, the
//! journal version: the same PM nodes fire when the imitator observes a movement and when it performs
//! it). While a cue is shown with learning off ([`crate::plan::Phase::Recognize`]), each posture
//! attention reports activates the PM nodes it is near (within
//! [`SAME_OCCURRENCE`](super::premotor::SAME_OCCURRENCE), as two repetitions of one moment of a
//! movement agree), and through each node's PM → cerebellum links
//! (`pm.down`) the cerebellar units — of whichever skills — that lead to it. A skill's chain is its
//! units in the order of their moments, each with the node its `pm.down` link comes from; the observed
//! postures are matched to it in order.
//!
//! # The measure
//! * The **similarity** of an observed posture to a chain position: `1 − d/SAME_OCCURRENCE`, d the RMS
//!   cell difference, where either is significant, from the nearest point of the **learned segment**
//!   that ends in the position's node — the straight path from the previous position's node (rest for
//!   the first) to it — each cell's difference less what its noise explains ([`segment_distance`],
//!   [`cell_slack`]; 0 beyond the tolerance: the node is not activated). Why the slack: under noise a
//!   fine joint's seen angle can be held 15–20° off (a little finger's middle phalanx at 3 mm), and as
//!   one of a posture's three or four significant cells it alone put every node out of reach —
//!   measured on `repertoire` at 3 mm over seven seeds, 9 of 21 cues went unrecognised; with the slack
//!   none. Why the segment and not only its end: attention cuts a movement where it bends, and in
//!   noise the cuts fall a tick or two elsewhere than while learning — on a fast approach many degrees
//!   from the learned node but still on the learned path (with the slack alone the same 21 cues were
//!   recognised at confidence 0.89–1.0; with the segment too, 0.995–1.0).
//! * A skill's **evidence**: its chain positions matched in order — each observed posture matches the
//!   first chain position from the last matched one (the same posture seen again: attention splits a
//!   pause differently in noise) to [`SKIP`] past the next expected one (a segment split differently
//!   this time) whose unit an activated node leads to, with that position's best similarity.
//! * Its **confidence**: the sum of the matched similarities over the postures seen (so a posture that
//!   matches nothing counts against every skill). Postures at rest (no M1 cell at a significant
//!   amplitude) are not counted: every skill starts and ends there.
//! * The answer: the most confident skill, if its confidence reaches [`THRESHOLD`] and leads the next by
//!   [`MARGIN`]; otherwise *unknown*. `decided_after` is the number of postures seen when the final
//!   answer first stood (as early as it could tell).
//!
//! With *complete*, the cerebellum then fires the recognised skill's next unit — the first whose moment
//! is where the cue ended — and the rest of its chain replays as in a reproduction
//! ([`super::cerebellum`]).

use bevy::prelude::*;

use super::cerebellum::Cerebellum;
use super::premotor::{Premotor, SAME_OCCURRENCE, SIGNIFICANT};

/// A skill is recognised when its confidence reaches this.
pub const THRESHOLD: f64 = 0.5;
/// … and exceeds every other skill's by this much.
pub const MARGIN: f64 = 0.15;
/// Chain positions an observed posture may skip ahead of the next expected one.
pub const SKIP: usize = 4;

/// One skill's evidence during a cue.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Evidence {
    /// The chain position expected next.
    pub next: usize,
    /// The sum of the matched postures' similarities.
    pub sum: f64,
    /// Postures matched.
    pub matched: usize,
}

impl Evidence {
    /// One observed posture, which activates the chain positions `candidates` (position, similarity):
    /// the first at or after the next expected one, at most [`SKIP`] on, is matched.
    pub fn observe(&mut self, candidates: &[(usize, f64)]) {
        // the posture last matched seen again (attention split a pause in noise) counts for it
        let from = self.next.saturating_sub(usize::from(self.matched > 0));
        let in_reach = |p: usize| p >= from && p <= self.next + SKIP;
        // the most similar position in reach (the nearer on a tie: a held posture has several)
        let Some((p, sim)) = candidates
            .iter()
            .copied()
            .filter(|&(p, s)| in_reach(p) && s > 0.0)
            .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))
        else {
            return;
        };
        self.next = self.next.max(p + 1);
        self.sum += sim;
        self.matched += 1;
    }

    /// The confidence after `seen` postures.
    pub fn confidence(&self, seen: usize) -> f64 {
        if seen == 0 {
            0.0
        } else {
            (self.sum / seen as f64).clamp(0.0, 1.0)
        }
    }
}

/// The answer from every skill's confidence: the most confident one when it reaches [`THRESHOLD`] and
/// leads the next by [`MARGIN`].
pub fn decide(confidences: &[f64]) -> Option<(usize, f64)> {
    let (best, &c) = confidences
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))?;
    let second = confidences
        .iter()
        .enumerate()
        .filter(|&(k, _)| k != best)
        .map(|(_, &v)| v)
        .fold(0.0, f64::max);
    (c >= THRESHOLD && c - second >= MARGIN).then_some((best, c))
}

/// The similarity of observed cells to a node at distance `d` (the largest cell difference).
pub fn similarity(d: f64) -> f64 {
    (1.0 - d / SAME_OCCURRENCE).max(0.0)
}

/// A node's learned posture as M1 cells: each cell's τ on the node's strongest `m1.up` links (those
/// of at least half the strongest weight).
pub fn stored_posture(pm: &Premotor, node: usize, stored: &mut Vec<f64>, cells: usize) {
    stored.clear();
    stored.resize(cells, 0.0);
    let links = pm.m1.up.incoming(node);
    let max = links.iter().map(|l| l.weight).fold(0.0, f64::max);
    for l in links.iter().filter(|l| l.weight >= max / 2.0) {
        if l.from < stored.len() {
            stored[l.from] = l.tau;
        }
    }
}

/// How far observed cells `c` are from the straight segment between two learned postures `a` → `b`:
/// at the segment's nearest point `p = a + λ(b − a)`, `λ = clamp(Σ(c−a)(b−a) / Σ(b−a)², 0, 1)` (over
/// the cells significant in any of the three), the RMS of `max(0, |c − p| − slack)` over the cells
/// either `c` or `p` holds at a significant amplitude (0 when neither holds any: both rest). `slack`
/// (per cell; empty: none) is what the cell's noise explains; a cell with infinite slack (a joint not
/// seen well enough to judge) is left out. With `a = b`, the distance to that posture.
pub fn segment_distance(c: &[f64], a: &[f64], b: &[f64], slack: &[f64]) -> f64 {
    let n = c.len().min(a.len()).min(b.len());
    let slack = |i: usize| slack.get(i).copied().unwrap_or(0.0);
    let judged = |i: usize| slack(i).is_finite();
    let any = |i: usize| c[i] >= SIGNIFICANT || a[i] >= SIGNIFICANT || b[i] >= SIGNIFICANT;
    let (mut dot, mut len2) = (0.0, 0.0);
    for i in (0..n).filter(|&i| judged(i) && any(i)) {
        let ab = b[i] - a[i];
        dot += (c[i] - a[i]) * ab;
        len2 += ab * ab;
    }
    let lambda = if len2 > 0.0 {
        (dot / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (mut sum, mut count) = (0.0, 0usize);
    for i in (0..n).filter(|&i| judged(i)) {
        let p = a[i] + lambda * (b[i] - a[i]);
        if c[i] >= SIGNIFICANT || p >= SIGNIFICANT {
            sum += ((c[i] - p).abs() - slack(i)).max(0.0).powi(2);
            count += 1;
        }
    }
    if count == 0 {
        0.0
    } else {
        (sum / count as f64).sqrt()
    }
}

/// Each M1 cell's slack: what noise explains of the difference between a posture seen now and one
/// learned — [`HYSTERESIS`](super::constancy::HYSTERESIS) standard deviations of the DOF's seen angle
/// (the band within which what is seen holds), times √2 for the two readings; infinite for a joint not
/// seen well enough to judge. In cell units (rad/π, the cells' scale). Why: a fine joint under noise
/// (a little finger's middle phalanx at 3 mm: 3° of noise on its seen angle) can be held 15–20° off
/// its true angle, and as one of the three or four cells of a posture it alone put every node out of
/// reach.
pub fn cell_slack(tc: &super::temporal_cortex::TemporalCortex, slack: &mut Vec<f64>) {
    let c = &tc.constancy;
    slack.clear();
    for d in 0..c.jitter.len() {
        let s = if c.resolved(d, &tc.filtered) {
            super::constancy::HYSTERESIS
                * std::f64::consts::SQRT_2
                * tc.filtered.mean[c.span[d]]
                * c.jitter[d]
                / std::f64::consts::PI
        } else {
            f64::INFINITY
        };
        slack.extend([s, s]);
    }
}

/// What the imitator recognises while a cue is shown (its one writer is this module's system).
#[derive(Resource, Clone, Debug, Default)]
pub struct Recognition {
    /// A cue is being watched (or was last).
    pub watching: bool,
    /// Postures seen in the cue.
    pub seen: usize,
    /// Each learned skill's chain (cerebellar units in moment order) and evidence, by skill index.
    pub chains: Vec<Vec<usize>>,
    /// The PM node each chain position's unit leads to (its strongest `pm.down` link).
    pub chain_nodes: Vec<Vec<Option<usize>>>,
    pub evidence: Vec<Evidence>,
    /// The answer now: skill index and confidence.
    pub answer: Option<(usize, f64)>,
    /// Postures seen when the final answer first stood.
    pub decided_after: Option<usize>,
    /// The PM nodes the last posture activated.
    pub active_nodes: Vec<usize>,
    /// Per PM node, the cerebellar units its PM → cerebellum links lead to.
    pub leads: Vec<Vec<usize>>,
}

impl Recognition {
    /// The confidences of every skill now.
    pub fn confidences(&self) -> Vec<f64> {
        self.evidence
            .iter()
            .map(|e| e.confidence(self.seen))
            .collect()
    }

    /// The unit a completion of the recognised skill starts from: the first of its chain whose moment
    /// (ticks into the repetition) is at or after `now`, within the cerebellum's
    /// [`SAME_MOMENT_TICKS`](super::cerebellum::SAME_MOMENT_TICKS) — the step the cue reached.
    pub fn next_unit(&self, moments: &[f64], now: u64) -> Option<usize> {
        let (skill, _) = self.answer?;
        self.chains.get(skill)?.iter().copied().find(|&u| {
            moments.get(u).copied().unwrap_or(f64::NEG_INFINITY)
                >= now as f64 - super::cerebellum::SAME_MOMENT_TICKS
        })
    }
}

/// Watches cues.
pub struct MirrorPlugin;

impl Plugin for MirrorPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<Recognition>().add_systems(
            FixedUpdate,
            recognize
                .before(super::AssociateSystems::Cerebellum)
                .in_set(crate::schedule::TickSystems::Associate),
        );
    }
}

/// The recognising system's buffers, kept between ticks.
#[derive(Default)]
struct Scratch {
    layer1: Vec<f64>,
    cells: Vec<f64>,
    /// The learned segment's ends, as cells.
    from: Vec<f64>,
    to: Vec<f64>,
    slack: Vec<f64>,
}

#[allow(clippy::too_many_arguments)] // a Bevy system: one parameter per resource or query it reads
fn recognize(
    drive: Res<crate::plan::Drive>,
    attention: Query<&super::attention::Attention>,
    m1: Query<&super::motor_cortex::MotorCortex>,
    tc: Query<&super::temporal_cortex::TemporalCortex>,
    pm_q: Query<&Premotor>,
    cb_q: Query<(&crate::drama::DramaNetwork, &Cerebellum)>,
    layers: crate::neural::Layers,
    mut recognition: ResMut<Recognition>,
    mut scratch: Local<Scratch>,
) {
    let (Ok(pm), Ok((cb_net, cb))) = (pm_q.single(), cb_q.single()) else {
        return;
    };
    let r = &mut *recognition;
    if drive.new_trial && drive.phase == crate::plan::Phase::Recognize {
        let theta = cb_net.params.theta;
        let chains: Vec<Vec<usize>> = (0..cb.skills.len()).map(|s| cb.chain(s, theta)).collect();
        let mut leads = vec![Vec::new(); pm.kinds.len()];
        for unit in 0..cb.pm.down.units() {
            for l in cb.pm.down.incoming(unit) {
                if let Some(v) = leads.get_mut(l.from) {
                    v.push(unit);
                }
            }
        }
        let node_of = |unit: usize| {
            (unit < cb.pm.down.units())
                .then(|| cb.pm.down.incoming(unit))
                .and_then(|links| links.iter().max_by(|a, b| a.weight.total_cmp(&b.weight)))
                .map(|l| l.from)
                .filter(|&n| n < pm.kinds.len())
        };
        let chain_nodes = chains
            .iter()
            .map(|c| c.iter().map(|&u| node_of(u)).collect())
            .collect();
        *r = Recognition {
            watching: true,
            evidence: vec![Evidence::default(); chains.len()],
            chains,
            chain_nodes,
            leads,
            ..Default::default()
        };
    }
    if !drive.recognizing() {
        r.watching = false;
        return;
    }
    let (Ok(attention), Ok(m1), Ok(tc)) = (attention.single(), m1.single(), tc.single()) else {
        return;
    };
    if attention.event != Some(super::attention::AttentionEvent::Posture) {
        return;
    }
    let Scratch {
        layer1,
        cells,
        from,
        to,
        slack,
    } = &mut *scratch;
    layers.activities(m1.layer1, layer1);
    super::motor_cortex::principal(layer1, cells);
    // rest is where every skill starts and ends: it tells none of them apart
    if !cells.iter().any(|&c| c >= SIGNIFICANT) {
        return;
    }
    r.seen += 1;
    // the chain positions whose learned segment this posture lies near, and the nodes they end in
    cell_slack(tc, slack);
    let mut candidates: Vec<Vec<(usize, f64)>> = vec![Vec::new(); r.chains.len()];
    r.active_nodes.clear();
    for (skill, nodes) in r.chain_nodes.iter().enumerate() {
        let mut previous = None;
        for (position, &node) in nodes.iter().enumerate() {
            let Some(node) = node else { continue };
            match previous {
                Some(p) => stored_posture(pm, p, from, cells.len()),
                None => {
                    from.clear();
                    from.resize(cells.len(), 0.0);
                }
            }
            stored_posture(pm, node, to, cells.len());
            previous = Some(node);
            let sim = similarity(segment_distance(cells, from, to, slack));
            if sim <= 0.0 {
                continue;
            }
            if !r.active_nodes.contains(&node) {
                r.active_nodes.push(node);
            }
            candidates[skill].push((position, sim));
        }
    }
    for (e, c) in r.evidence.iter_mut().zip(&candidates) {
        e.observe(c);
    }
    let answer = decide(&r.confidences());
    if answer.map(|a| a.0) != r.answer.map(|a| a.0) {
        r.decided_after = answer.map(|_| r.seen);
    }
    r.answer = answer;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn postures_match_a_chain_in_order() {
        let mut e = Evidence::default();
        e.observe(&[(0, 0.9)]);
        e.observe(&[(0, 0.7), (1, 0.8)]);
        assert_eq!((e.next, e.matched), (2, 2));
        // a posture far ahead is not matched; a skipped one is, with its position's best similarity
        e.observe(&[(2 + SKIP + 1, 1.0)]);
        assert_eq!(e.matched, 2);
        e.observe(&[(3, 0.5), (3, 0.6), (4, 0.6)]);
        assert_eq!((e.next, e.matched), (4, 3));
        // the last matched posture seen again counts without moving on
        e.observe(&[(3, 0.7)]);
        assert_eq!((e.next, e.matched), (4, 4));
        assert!((e.confidence(5) - (0.9 + 0.8 + 0.6 + 0.7) / 5.0).abs() < 1e-12);
    }

    #[test]
    fn the_answer_needs_confidence_and_a_lead() {
        assert_eq!(decide(&[0.9, 0.2]), Some((0, 0.9)));
        assert_eq!(decide(&[0.9, 0.85]), None, "ambiguous");
        assert_eq!(decide(&[0.3, 0.0]), None, "too weak");
        assert_eq!(decide(&[]), None);
        assert_eq!(similarity(0.0), 1.0);
        assert_eq!(similarity(SAME_OCCURRENCE * 2.0), 0.0);
    }
    #[test]
    fn a_posture_on_the_learned_path_is_near_it_though_far_from_its_ends() {
        let deg = |d: f64| d / 180.0;
        // a learned segment: one joint from 20° to 80°, another held at 30°
        let a = [deg(20.0), 0.0, deg(30.0), 0.0];
        let b = [deg(80.0), 0.0, deg(30.0), 0.0];
        let mid = [deg(50.0), 0.0, deg(30.0), 0.0];
        assert!(segment_distance(&mid, &a, &b, &[]) < 1e-12);
        assert!(
            similarity(segment_distance(&mid, &b, &b, &[])) == 0.0,
            "30° from the node"
        );
        // beyond the segment's end: the distance to the end
        let past = [deg(90.0), 0.0, deg(30.0), 0.0];
        let to_end = segment_distance(&past, &b, &b, &[]);
        assert!((segment_distance(&past, &a, &b, &[]) - to_end).abs() < 1e-12);
        assert!(to_end > 0.0);
        // off the path in another joint: not near
        let off = [deg(50.0), 0.0, deg(30.0), deg(0.0)];
        let other = [deg(50.0), deg(40.0), deg(30.0), 0.0];
        assert!(segment_distance(&off, &a, &b, &[]) < 1e-12);
        assert!(similarity(segment_distance(&other, &a, &b, &[])) < 0.1);
    }

    #[test]
    fn what_noise_explains_is_no_difference_and_an_unjudged_joint_none() {
        let deg = |d: f64| d / 180.0;
        let node = [deg(60.0), 0.0, 0.0, 0.0];
        // a little finger held 17° off by noise beside the learned 60°
        let seen = [deg(60.0), 0.0, deg(17.0), 0.0];
        let none = segment_distance(&seen, &node, &node, &[]);
        assert!(
            similarity(none) < 0.2,
            "without slack the finger decides: {none}"
        );
        let slack = [deg(1.0), deg(1.0), deg(20.0), deg(20.0)];
        assert!(segment_distance(&seen, &node, &node, &slack) < 1e-12);
        // beyond its slack a joint counts again, by the excess
        let far = [deg(60.0), 0.0, deg(50.0), 0.0];
        let d = segment_distance(&far, &node, &node, &slack);
        assert!((d - deg(30.0) / 2f64.sqrt()).abs() < 1e-9, "{d}");
        // a joint not seen well enough to judge is left out, not counted as agreeing
        let unjudged = [deg(1.0), deg(1.0), f64::INFINITY, f64::INFINITY];
        let d = segment_distance(&far, &node, &node, &unjudged);
        assert!(d < 1e-12, "{d}");
    }
}
