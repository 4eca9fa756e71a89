//! Recognising a learned skill from its start — the "mirror" side of the model (Billard & Matarić, the
//! journal version: the same PM nodes fire when the imitator observes a movement and when it performs
//! it). While a cue is shown with learning off ([`crate::plan::Phase::Recognize`]), each posture
//! attention reports activates the PM nodes it is near (within
//! [`SAME_OCCURRENCE`](super::premotor::SAME_OCCURRENCE), as two repetitions of one moment of a
//! movement agree), and through each node's PM → cerebellum links
//! (`pm.down`) the cerebellar units — of whichever skills — that lead to it. A skill's chain is its
//! units in the order of their moments; the observed postures are matched to it in order.
//!
//! # The measure
//! * The **similarity** of an observed posture to a node: `1 − d/SAME_OCCURRENCE`, d the RMS cell
//!   difference where either is significant ([`posture_distance`]; 0 beyond the tolerance: the node
//!   is not activated).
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

/// How far observed cells are from a node's learned posture: the RMS difference over the cells either
/// holds at a significant amplitude ([`SIGNIFICANT`]; a node with none and an observation with none are
/// both rest, distance 0). RMS rather than the largest difference, and only where the posture is,
/// because observation noise makes a few fine joints (fingers, twists) several degrees off at rest.
pub fn posture_distance(pm: &Premotor, node: usize, cells: &[f64], stored: &mut Vec<f64>) -> f64 {
    stored.clear();
    stored.resize(cells.len(), 0.0);
    let links = pm.m1.up.incoming(node);
    let max = links.iter().map(|l| l.weight).fold(0.0, f64::max);
    for l in links.iter().filter(|l| l.weight >= max / 2.0) {
        if l.from < stored.len() {
            stored[l.from] = l.tau;
        }
    }
    let (mut sum, mut n) = (0.0, 0usize);
    for (&c, &s) in cells.iter().zip(stored.iter()) {
        if c >= SIGNIFICANT || s >= SIGNIFICANT {
            sum += (c - s).powi(2);
            n += 1;
        }
    }
    if n == 0 { 0.0 } else { (sum / n as f64).sqrt() }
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

#[allow(clippy::too_many_arguments)] // a Bevy system: one parameter per resource or query it reads
fn recognize(
    drive: Res<crate::plan::Drive>,
    attention: Query<&super::attention::Attention>,
    m1: Query<&super::motor_cortex::MotorCortex>,
    pm_q: Query<&Premotor>,
    cb_q: Query<(&crate::drama::DramaNetwork, &Cerebellum)>,
    layers: crate::neural::Layers,
    mut recognition: ResMut<Recognition>,
    mut scratch: Local<(Vec<f64>, Vec<f64>, Vec<f64>)>,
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
        *r = Recognition {
            watching: true,
            evidence: vec![Evidence::default(); chains.len()],
            chains,
            leads,
            ..Default::default()
        };
    }
    if !drive.recognizing() {
        r.watching = false;
        return;
    }
    let (Ok(attention), Ok(m1)) = (attention.single(), m1.single()) else {
        return;
    };
    if attention.event != Some(super::attention::AttentionEvent::Posture) {
        return;
    }
    let (layer1, cells, stored) = &mut *scratch;
    layers.activities(m1.layer1, layer1);
    super::motor_cortex::principal(layer1, cells);
    // rest is where every skill starts and ends: it tells none of them apart
    if !cells.iter().any(|&c| c >= SIGNIFICANT) {
        return;
    }
    r.seen += 1;
    // the nodes this posture activates, and through PM → cerebellum the chain positions they lead to
    let mut candidates: Vec<Vec<(usize, f64)>> = vec![Vec::new(); r.chains.len()];
    r.active_nodes.clear();
    for node in 0..r.leads.len() {
        if r.leads[node].is_empty() {
            continue;
        }
        let sim = similarity(posture_distance(pm, node, cells, stored));
        if sim <= 0.0 {
            continue;
        }
        r.active_nodes.push(node);
        for &unit in &r.leads[node] {
            let Some(&skill) = cb.skill_of.get(unit) else {
                continue;
            };
            if let Some(p) = r
                .chains
                .get(skill)
                .and_then(|c| c.iter().position(|&u| u == unit))
            {
                candidates[skill].push((p, sim));
            }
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
}
