//! Cerebellum, Billard & Matarić (2000) §2: "The cerebellum module in our model is used to learn temporal
//! combinations of movements encoded in PM", "the time delay between the steps in the sequence"; "In
//! DRAMA, learning is bidirectional. Thus, activation of nodes in the cerebellum after learning
//! reactivates the learned sequences of node activation in the PM, which further activates nodes in the
//! M1 and finally the motor neurons."
//!
//! # The network
//! A DRAMA network with **one unit per movement segment** of the demonstrated sequence, identified by
//! its **moment** — when in the repetition the segment starts. A segment (attention's onset, dated to
//! when the movement actually started) pulses the unit whose learned moment is within
//! [`SAME_MOMENT_TICKS`] of it, not pulsed yet in this trial and after the last one pulsed; otherwise a
//! new unit is recruited. So the same segment seen in every repetition strengthens one unit, a segment
//! seen in one repetition only (a slip of attention) gets its own, and a posture that recurs within a
//! sequence (the same PM node) has one unit per occurrence, so replay cannot loop back on it.
//!
//! The pulse is `x = d^a` for a segment that started `a` ticks before it was seen (what the unit would
//! have decayed to since), then the unit decays with `cerebellum_decay` `d` per tick. When the next
//! unit is pulsed, this one's activity is `d^Δ` (Δ ticks between the segments' starts) and DRAMA learns
//! `τ = d^Δ` (eq. 4: the running mean over repetitions). When PM learns the posture the segment ends in
//! (timed to its arrival, `arrival_ago` ticks back: [`super::attention::arrival`]), the unit is linked
//! to that posture's node in both directions by a [`Projection`] (eqs. 3–4) with the unit's activity
//! *then*: `unit → node` learns `τ = d^L`, L the segment's length to its arrival. Every unit's links
//! are therefore its segment's timing.
//!
//! # Replay
//! The drive starts a replay; the earliest **consolidated** unit (seen in at least 1/θ of the
//! repetitions the most-seen one was, and more than once when more than one was seen: noise seen once
//! is not replayed — unless apart from the others in time and leading to a posture of its own, see
//! below) fires at its learned moment in
//! the repetition, eq. 2 fires each next unit when the current one's activity enters `τ(1 ± ε)`, and
//! while a unit is active PM is told which posture it leads to ([`next_posture`]: its strongest
//! `unit → node` link) and **when** — the ticks until that link's window opens from the unit's activity
//! now ([`ticks_to_window`]). The spinal cord moves there in a straight line arriving then, so each
//! segment is replayed at its demonstrated speed, and the postures arrive on time rather than a fixed
//! lag after each onset. A unit whose learned successors are all slips (a step segmented differently in
//! different repetitions forks the chain) is **bridged** to the chain's next unit, which fires at its
//! moment ([`bridge`]): the replay does not stop there. And a replayed chain only moves **forward**
//! ([`forward_only`]): no unit fires from the current one unless its moment is later, because two units
//! of one step, cut a tick differently in different repetitions, can learn links both ways and then
//! fired each other for the rest of the replay.
//!
//! # Choices, and the traps they solve
//! * **Winner-take-all** ("inhibition by the next step"), with links used in one direction per phase: a
//!   unit that fires — driven by its onset pulse while watching, by its learned link while replaying —
//!   inhibits every other cerebellar unit, and while watching the cerebellum follows the world (a unit
//!   its links would recall is inhibited; only the latest observed segment's unit stays active). Only
//!   the immediately preceding unit is active at an onset, so only the chain k → k+1 is learned (no long
//!   links that would hold a replayed unit on), each replayed unit decays from its own firing, and the
//!   replayed activity ends with the last unit, which has no successor. Units driven together would
//!   learn τ = 1 both ways and hold each other at 1 forever; with one pulse per onset no two units are
//!   ever driven on the same tick.
//! * **Decay, floor and tick.** With the 10 ms tick, `cerebellum_decay` = 0.94 and `cerebellum_floor` =
//!   1e-13 the longest learnable interval is `ln(floor/(1−ε))/|ln d|` ≈ 480 ticks ≈ 4.8 s ("several
//!   seconds"), while eq. 2 fires a link at most `ln(1+ε)/|ln d|` ≈ 1.5 ticks early (under 3 % of a
//!   0.5 s interval). A slower decay would learn longer intervals and replay them less precisely.
//! * **A step seen once.** A small move in heavy noise (a phalanx's 15–25° at 3 mm, 10° of noise a
//!   tick) is often seen in one repetition of three; in the others the next step's posture takes its
//!   joint in. Seen once, it was not replayed, and the scene lost a step. It is now, when its moment
//!   is [`APART_TICKS`] or more from every unit seen often enough and no other unit leads to its
//!   posture ([`Cerebellum::consolidated`]): noise returns to the posture held, and a step cut in two
//!   in one repetition only lies within its step's time (without the second condition such halves
//!   competed with the chain the other repetitions learned: 3 mm 172 → 180 of 216 generated scenes,
//!   but 10 mm 206 → 202). With both, over generated scenes 6000–6215 and 7000–7215: 3 mm 172 → 181
//!   (none lost), 10 mm 206 → 209 (none lost); on 216 held-out seeds of each (6216–6431,
//!   7216–7431) 185 → 195 and 198 → 199, none lost; every shipped scene and corpus clip unchanged.
//!   One step can also be dated more than [`SAME_MOMENT_TICKS`] apart in two repetitions (a finger's
//!   start in 3 mm of noise, 32 ticks apart): two units seen once each, leading to one posture, so
//!   neither led to a posture of its own. The first of them now does — the one with the earliest
//!   moment, as long as no unit seen often enough leads there too — and is replayed; the other is
//!   not: 3 mm 181 → 182 and held-out 195 → 196, 10 mm unchanged, none lost. Nor is a unit seen once
//!   an **echo** ([`Cerebellum::refresh_echoes`]): one whose posture agrees within two sightings'
//!   noise ([`super::premotor::SAME_OCCURRENCE`]) on every cell with the posture of the unit seen
//!   often enough before it — the posture held, seen again in one repetition's noise (seed 7161 at
//!   10 mm: a shoulder rotation's 7° read at neutral in one repetition, 0.35 s after its step). Such a
//!   unit did no harm while segments cut at the window were replayed as ramps to the window's end; timed
//!   to their arrival ([`super::attention::arrival`]) the replay holds before it, and its few degrees
//!   were counted as an extra step. Over generated scenes 6000–6215, 6216–6431 and 6432–6647 at 3 mm
//!   and 7000–7647 at 10 mm: 620 → 620 and 630 → 632 of 648, none lost, every shipped scene the same.
//! * **Capacity.** At most [`CAPACITY`] units; onsets past it are counted in `refused`, never stored.
//! * At the start of each demonstrated repetition the drive resets the activities (a new trial), so one
//!   repetition's last step does not learn a link to the next one's first.

use bevy::prelude::*;

use crate::drama::kernel::{DramaParams, Projection};

/// Largest number of cerebellar units: the network grows one unit per new moment of a movement up to
/// this; an onset beyond it is refused (counted in [`Cerebellum::refused`]), never given a unit that
/// already means something else.
pub const CAPACITY: usize = 4096;

impl crate::params::Params {
    /// DRAMA parameters of the cerebellum and its projection with PM.
    pub fn cerebellum(&self) -> DramaParams {
        DramaParams {
            epsilon: self.epsilon,
            theta: self.theta,
            increment: self.increment,
            floor: self.cerebellum_floor,
            decay: self.cerebellum_decay,
            adaptive: self.adaptive_epsilon(),
        }
    }
}

/// An onset within this many ticks of a unit's learned onset, in another repetition, is that unit's.
pub const SAME_MOMENT_TICKS: f64 = 15.0;

/// A unit seen in one repetition only is replayed when it started this far (ticks) from every
/// replayed unit and leads to a posture of its own ([`Cerebellum::consolidated`]).
pub const APART_TICKS: f64 = 30.0;

/// The cerebellum's state beyond its DRAMA network, on the network entity.
#[derive(Component, Debug, Clone, Default)]
pub struct Cerebellum {
    /// Cerebellar units (lower) ↔ PM nodes (upper).
    pub pm: Projection,
    /// Each unit's moment: when its movement starts within the repetition (ticks; the mean over the
    /// repetitions it was seen in).
    pub moment: Vec<f64>,
    /// In how many repetitions each unit's movement was seen.
    pub seen: Vec<u32>,
    /// The units pulsed in this trial, and the moment of the last.
    pub pulsed: Vec<bool>,
    pub last_moment: Option<f64>,
    /// The unit pulsed by this tick's onset.
    pub onset_unit: Option<usize>,
    /// Activities before this tick's step (to see which unit rose to 1).
    pub previous: Vec<f64>,
    /// The unit that fired last (the one the competition keeps).
    pub current: Option<usize>,
    /// Onsets refused because the network was full.
    pub refused: u32,
    /// While replaying: ticks until the first unit fires.
    pub replay_in: Option<u64>,
    /// The skills learned, in the order learned: each unit belongs to one ([`Cerebellum::skill_of`]),
    /// so a new skill recruits its own units and replays its own chain.
    pub skills: Vec<Skill>,
    /// Each unit's skill (an index into `skills`).
    pub skill_of: Vec<usize>,
    /// The skill the current trial observes or replays (None: one not learned).
    pub active: Option<usize>,
    /// While completing a recognised skill: the unit to fire and the ticks until it fires.
    pub complete_from: Option<(usize, u64)>,
    /// While replaying from a unit whose learned successors are all slips ([`bridge`]): the next unit of
    /// the chain and the ticks until it fires.
    pub bridge: Option<(usize, u64)>,
    /// Each unit whose posture is, within two sightings' noise, the one the unit seen often enough
    /// before it leads to ([`Cerebellum::refresh_echoes`]): seen once, it is no step of its own.
    /// Derived from the units and PM's nodes, so not saved: refreshed whenever PM learns a posture
    /// and when a replay starts.
    pub echo: Vec<bool>,
}

/// A skill the cerebellum has learned: its name and the scene it was learned from.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Skill {
    pub name: String,
    #[serde(default)]
    pub learned_from: String,
}

impl Cerebellum {
    /// The unit whose moment `t` (ticks into the repetition) is: a unit not yet pulsed in this trial,
    /// after the last one pulsed, within [`SAME_MOMENT_TICKS`] of its learned moment (the nearest).
    pub fn unit_at(&self, t: f64) -> Option<usize> {
        (0..self.moment.len())
            .filter(|&u| self.in_active(u))
            .filter(|&u| !self.pulsed.get(u).copied().unwrap_or(false))
            .filter(|&u| self.last_moment.is_none_or(|m| self.moment[u] > m))
            .map(|u| (u, (self.moment[u] - t).abs()))
            .filter(|&(_, d)| d <= SAME_MOMENT_TICKS)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(u, _)| u)
    }

    /// A unit's movement was seen at moment `t` in this trial.
    pub fn saw(&mut self, unit: usize, t: f64) {
        let n = self.seen[unit] as f64;
        self.moment[unit] = (self.moment[unit] * n + t) / (n + 1.0);
        self.seen[unit] += 1;
        self.pulsed[unit] = true;
        self.last_moment = Some(self.moment[unit]);
    }

    /// Whether unit `u` belongs to the active skill.
    pub fn in_active(&self, u: usize) -> bool {
        self.active.is_some() && self.skill_of.get(u).copied() == self.active
    }

    /// The index of the skill named `name`, if learned.
    pub fn skill_named(&self, name: &str) -> Option<usize> {
        self.skills.iter().position(|s| s.name == name)
    }

    /// The skill a phase naming `name` means: the skill of that name; a single-demonstration scene's
    /// `"main"` also means a network's only skill (a network saved before skills had names is one
    /// skill named after its scene).
    pub fn skill_for(&self, name: &str) -> Option<usize> {
        self.skill_named(name)
            .or_else(|| (name == crate::plan::MAIN_SKILL && self.skills.len() == 1).then_some(0))
    }

    /// The skill a phase naming `name` teaches ([`Cerebellum::skill_for`]), added (with no units yet)
    /// if new.
    pub fn skill_or_new(&mut self, name: &str, learned_from: &str) -> usize {
        self.skill_for(name).unwrap_or_else(|| {
            self.skills.push(Skill {
                name: name.to_string(),
                learned_from: learned_from.to_string(),
            });
            self.skills.len() - 1
        })
    }

    /// A skill's consolidated units in the order of their moments: its cerebellar chain, what a
    /// replay of it goes through.
    pub fn chain(&self, skill: usize, theta: f64) -> Vec<usize> {
        let most = self.most_seen(Some(skill)) as f64;
        let mut units: Vec<usize> = (0..self.moment.len())
            .filter(|&u| self.skill_of.get(u) == Some(&skill) && self.seen_enough(u, most, theta))
            .collect();
        units.sort_by(|&a, &b| self.moment[a].total_cmp(&self.moment[b]));
        units
    }

    /// A new trial: nothing pulsed yet.
    pub fn new_trial(&mut self) {
        self.pulsed.iter_mut().for_each(|p| *p = false);
        self.last_moment = None;
        self.current = None;
        self.bridge = None;
    }

    /// A unit is part of the learned sequence when its movement was seen often enough: in at least
    /// 1/θ of the repetitions its most-seen unit was (θ: the network's, as eq. 2's B asks of
    /// confidences), and more than once of several ([`often_enough`]): a movement seen in one
    /// repetition of two or three — noise, or a slip of attention — is not replayed.
    /// Or when it was seen at least once, **apart** in time from every unit so consolidated (no
    /// moment within [`APART_TICKS`]) and leading to a posture **no other unit leads to**: a small
    /// step seen in one repetition only (a finger's 15° in 3 mm of noise), which the others took into
    /// the next step's posture. Noise is neither: it returns to the posture held, and a slip of
    /// attention (a step cut in two in one repetition) lies within its step's time.
    /// (Within the unit's skill: each skill is consolidated over its own repetitions.)
    pub fn consolidated(&self, unit: usize, theta: f64) -> bool {
        let most = self.most_seen(self.skill_of.get(unit).copied());
        self.seen_enough(unit, most as f64, theta)
    }

    /// [`Cerebellum::consolidated`] given the sightings of the unit's skill's most-seen unit.
    fn seen_enough(&self, unit: usize, most: f64, theta: f64) -> bool {
        self.seen.get(unit).is_some_and(|&s| {
            often_enough(s, most, theta)
                || (s >= 1
                    && !self.echo.get(unit).copied().unwrap_or(false)
                    && self.apart(unit, most, theta)
                    && self.leads_first(unit, most, theta))
        })
    }

    /// Which units are echoes: their posture agrees within [`super::premotor::SAME_OCCURRENCE`] (two
    /// sightings of one moment) on every cell with the posture of the latest unit of their skill seen
    /// often enough (at the network's θ) that started before them — the posture held, seen again in one
    /// repetition's noise (a joint near neutral read at neutral, a settle's last degrees), not a step.
    pub fn refresh_echoes(&mut self, pm: &super::premotor::Premotor, theta: f64) {
        let n = self.moment.len();
        let mut echo = vec![false; n];
        // once per call, not per unit (a 63 s recording's thousand units made this quadratic scan
        // most of its run): each skill's most-seen count, and its units seen often enough in the
        // order of their moments (ties by index, so the latest of equal moments is the last)
        let mut most_of: Vec<(Option<usize>, f64)> = Vec::new();
        let mut most = |skill: Option<usize>| {
            if let Some(&(_, m)) = most_of.iter().find(|(s, _)| *s == skill) {
                return m;
            }
            let m = self.most_seen(skill) as f64;
            most_of.push((skill, m));
            m
        };
        let mut often: Vec<(Option<usize>, Vec<usize>)> = Vec::new();
        for v in 0..n {
            let skill = self.skill_of.get(v).copied();
            let m = most(skill);
            if self.seen.get(v).is_some_and(|&s| often_enough(s, m, theta)) {
                match often.iter_mut().find(|(s, _)| *s == skill) {
                    Some((_, list)) => list.push(v),
                    None => often.push((skill, vec![v])),
                }
            }
        }
        let leads = self.leads_all();
        for (_, list) in &mut often {
            list.sort_by(|&a, &b| self.moment[a].total_cmp(&self.moment[b]).then(a.cmp(&b)));
        }
        for (u, e) in echo.iter_mut().enumerate() {
            let skill = self.skill_of.get(u).copied();
            let m = most(skill);
            if self.seen.get(u).is_none_or(|&s| often_enough(s, m, theta)) {
                continue;
            }
            let at = self.moment[u];
            // the latest unit of its skill seen often enough that started before it
            let before = often
                .iter()
                .find(|(s, _)| *s == skill)
                .and_then(|(_, list)| {
                    let k = list.partition_point(|&v| self.moment[v] < at);
                    k.checked_sub(1).map(|k| list[k])
                });
            if let (Some(mine), Some(held)) = (leads[u], before.and_then(|v| leads[v])) {
                *e = super::premotor::node_distance(pm, mine, held)
                    <= super::premotor::SAME_OCCURRENCE;
            }
        }
        self.echo = echo;
    }

    /// No unit of `unit`'s skill seen often enough started within [`APART_TICKS`] of it.
    fn apart(&self, unit: usize, most: f64, theta: f64) -> bool {
        let skill = self.skill_of.get(unit).copied();
        let at = self.moment.get(unit).copied().unwrap_or(f64::NAN);
        !(0..self.seen.len()).any(|u| {
            u != unit
                && self.skill_of.get(u).copied() == skill
                && often_enough(self.seen[u], most, theta)
                && self
                    .moment
                    .get(u)
                    .is_some_and(|&m| (m - at).abs() < APART_TICKS)
        })
    }

    /// `unit` is the first of its skill to lead to the posture it leads to (its strongest
    /// `unit → node` link), and no unit seen often enough leads there: a step seen in one repetition
    /// and missed in the others, where the next posture took its joint in — not noise, whose posture
    /// is the one held before it. Two such units leading to one posture are one step dated apart in
    /// two repetitions (more than [`SAME_MOMENT_TICKS`], a finger's move in 3 mm of noise): the first
    /// is replayed, the other not.
    fn leads_first(&self, unit: usize, most: f64, theta: f64) -> bool {
        let up = &self.pm.up;
        let Some(node) = self.leads_to(unit) else {
            return false;
        };
        let skill = self.skill_of.get(unit).copied();
        let at = self.moment.get(unit).copied().unwrap_or(f64::NAN);
        // (at one moment, the unit learned first counts as first)
        let earlier = |u: usize| {
            self.moment
                .get(u)
                .is_some_and(|&m| m < at || (m == at && u < unit))
        };
        !up.incoming(node).iter().any(|l| {
            let u = l.from;
            u != unit
                && self.skill_of.get(u).copied() == skill
                && (self
                    .seen
                    .get(u)
                    .is_some_and(|&s| often_enough(s, most, theta))
                    || earlier(u))
        })
    }

    /// The PM node (the posture) `unit` leads to: its strongest `unit → node` link.
    pub fn leads_to(&self, unit: usize) -> Option<usize> {
        let up = &self.pm.up;
        (0..up.units())
            .filter_map(|n| up.get(unit, n).map(|l| (n, l.weight)))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(n, _)| n)
    }

    /// [`Cerebellum::leads_to`] of every unit, in one pass over the links (the last node of equal
    /// weights wins, as there).
    fn leads_all(&self) -> Vec<Option<usize>> {
        let up = &self.pm.up;
        let mut best: Vec<Option<(usize, f64)>> = vec![None; self.moment.len()];
        for n in 0..up.units() {
            for l in up.incoming(n) {
                if let Some(b) = best.get_mut(l.from)
                    && b.is_none_or(|(_, w)| l.weight.total_cmp(&w).is_ge())
                {
                    *b = Some((n, l.weight));
                }
            }
        }
        best.into_iter().map(|b| b.map(|(n, _)| n)).collect()
    }

    /// The sightings of a skill's most-seen unit (`skill` None: the units no skill claims).
    fn most_seen(&self, skill: Option<usize>) -> u32 {
        self.seen
            .iter()
            .enumerate()
            .filter(|&(u, _)| self.skill_of.get(u).copied() == skill)
            .map(|(_, &s)| s)
            .max()
            .unwrap_or(0)
    }

    /// The units of the active skill that are consolidated (see [`Cerebellum::consolidated`]), as a
    /// mask over all units: one pass, for the per-tick competition.
    pub fn active_consolidated(&self, theta: f64) -> Vec<bool> {
        let most = self.most_seen(self.active) as f64;
        (0..self.seen.len())
            .map(|u| self.in_active(u) && self.seen_enough(u, most, theta))
            .collect()
    }

    /// The PM nodes the given units lead to (their `unit → node` links), sorted, each once.
    pub fn nodes_of(&self, units: &[usize]) -> Vec<usize> {
        let mut nodes: Vec<usize> = units
            .iter()
            .flat_map(|&u| (0..self.pm.up.units()).filter(move |&n| self.pm.up.get(u, n).is_some()))
            .collect();
        nodes.sort_unstable();
        nodes.dedup();
        nodes
    }

    /// The unit a replay of the active skill starts from: its earliest consolidated one. (Asked every
    /// tick of a reproduction: the skill's most-seen count is found once, not once per unit.)
    pub fn first(&self, theta: f64) -> Option<usize> {
        let most = self.most_seen(self.active) as f64;
        (0..self.moment.len())
            .filter(|&u| self.in_active(u) && self.seen_enough(u, most, theta))
            .min_by(|&a, &b| self.moment[a].total_cmp(&self.moment[b]))
    }

    /// Units with no moment or sighting yet (a restored network of an older format): each its index,
    /// of the first skill.
    pub fn fill_moments(&mut self, units: usize) {
        while self.moment.len() < units {
            self.moment.push(self.moment.len() as f64);
            self.seen.push(1);
        }
        self.pulsed.resize(units, false);
        if self.skill_of.len() < units {
            if self.skills.is_empty() {
                self.skills.push(Skill {
                    name: crate::plan::MAIN_SKILL.into(),
                    learned_from: String::new(),
                });
            }
            self.skill_of.resize(units, 0);
        }
    }
}

/// A unit seen in `seen` repetitions is seen often enough to be part of the learned sequence when
/// that is at least 1/θ of the `most` repetitions its skill's most-seen unit was (θ: the network's, as
/// eq. 2's B asks of confidences) — and more than once when more than one repetition was seen,
/// whatever θ: of two repetitions 1/θ = 1/2 is one, and every movement seen once (a slip of attention,
/// noise) was replayed, forking the chain. Seen once of several, a unit is replayed only as a step seen
/// once is ([`Cerebellum::consolidated`]). Over the first 144 generated scenes observed twice
/// (`MIMESIS_GENERATED_OBSERVE=2`): 3 mm 134 → 136, 10 mm 139 → 142; three or more repetitions at the
/// default θ = 2 are as before (1/θ of three is two).
fn often_enough(seen: u32, most: f64, theta: f64) -> bool {
    seen as f64 >= (most / theta).max(most.min(2.0))
}

/// Ticks until a link learned at delay τ (the value its source's activity had decayed to) is retrieved,
/// from its source's activity `y` now: eq. 2's window opens when the activity falls to τ(1 + ε), which
/// it does by the factor `decay` per tick (0 once inside or past it).
pub fn ticks_to_window(y: f64, tau: f64, decay: f64, epsilon: f64) -> f64 {
    let open = tau * (1.0 + epsilon);
    if y <= open || decay <= 0.0 || decay >= 1.0 {
        return 0.0;
    }
    (y / open).ln() / decay.ln().abs()
}

/// The PM node the cerebellar `unit` leads to — its strongest link among those passing eq. 2's B — and
/// the ticks until that link is retrieved, from the unit's activity `y`.
pub fn next_posture(pm: &Projection, unit: usize, y: f64, p: &DramaParams) -> Option<(usize, f64)> {
    if y <= 0.0 {
        return None;
    }
    let links: Vec<(usize, crate::drama::kernel::Link)> = (0..pm.up.units())
        .filter_map(|n| pm.up.get(unit, n).map(|l| (n, l)))
        .collect();
    let max = links.iter().map(|(_, l)| l.weight).fold(0.0, f64::max);
    links
        .iter()
        .filter(|(_, l)| l.weight >= max / p.theta && l.weight > 0.0)
        .max_by(|a, b| a.1.weight.total_cmp(&b.1.weight))
        .map(|(n, l)| {
            let epsilon = crate::drama::kernel::window(l, p);
            (*n, ticks_to_window(y, l.tau, p.decay, epsilon))
        })
}

/// Where a replay goes from `unit` when none of its learned successors may fire: the next replayable
/// unit in the order of the moments, and the ticks until its moment comes (`now`: ticks into the
/// repetition; at least 1).
/// `None` when some replayable unit later than `unit` has a link from it that eq. 2 can fire
/// (`successors`; see [`crate::drama::kernel::reachable`]) or `unit` is the chain's last.
///
/// Why: a step seen with a different segmentation in different repetitions forks the chain — A → S → B
/// in one, A → S′ → B in another — and when the slips S, S′ are each seen once they are not replayed, so
/// A has no successor that may fire although B was seen every time. The units' moments (learned as the
/// mean onset over the repetitions) still order the chain and time the gap: the next unit fires at its
/// moment in the repetition, as the first one does, so the replay's small lead on its links is not
/// carried over the bridge.
///
/// A successor that cannot fire is a slip too: one no later than `unit` ([`forward_only`] silences it),
/// or one whose link's window lies wholly above 1, the most a firing unit's activity is. Two units of
/// one step, dated a few ticks apart and in a different order in different repetitions, learn such a
/// link (τ > 1: the later unit was pulsed below the earlier one's activity, dated before it); it
/// held the replay at the earlier unit for good (seed 6081 at 3 mm: a shoulder's step cut at 2.80 and
/// 2.82 s, and the step 2.3 s later never came).
pub fn bridge(
    unit: usize,
    now: u64,
    moment: &[f64],
    replayable: &[bool],
    successors: impl Fn(usize) -> bool,
) -> Option<(usize, u64)> {
    let at = *moment.get(unit)?;
    let can = |v: usize| replayable.get(v).copied().unwrap_or(false);
    if (0..moment.len()).any(|v| v != unit && can(v) && moment[v] > at && successors(v)) {
        return None;
    }
    (0..moment.len())
        .filter(|&v| v != unit && can(v) && moment[v] > at)
        .min_by(|&a, &b| moment[a].total_cmp(&moment[b]))
        .map(|v| (v, (moment[v] - now as f64).round().max(1.0) as u64))
}

/// Winner-take-all after a step. While watching (`recall = false`) the cerebellum follows the world:
/// only the unit of the latest onset (`pulsed` this tick, else `current`) stays active, and units its
/// links recall are inhibited. While replaying (`recall = true`) a unit its links fire (its activity
/// rises to 1) becomes the winner. Every other unit is inhibited. Returns the unit kept.
pub fn competition(
    activity: &mut [f64],
    previous: &[f64],
    pulsed: Option<usize>,
    current: Option<usize>,
    recall: bool,
) -> Option<usize> {
    let risen = || {
        (0..activity.len())
            .rev()
            .find(|&u| activity[u] >= 1.0 && previous.get(u).copied().unwrap_or(0.0) < 1.0)
    };
    let keep = pulsed
        .or_else(|| if recall { risen() } else { None })
        .or(current);
    for (u, y) in activity.iter_mut().enumerate() {
        if Some(u) != keep {
            *y = 0.0;
        }
    }
    keep
}

/// A replayed chain only moves forward in the repetition: no unit fires from the `current` one unless
/// its moment is later (the unit `pulsed` by its input — the chain's first, a bridge — always may).
/// Two units of one step, cut a tick differently in different repetitions, can learn links both ways;
/// followed both ways they held each other for the rest of the replay (a generated scene at 10 mm
/// replayed 1 of its 7 steps).
pub fn forward_only(
    activity: &mut [f64],
    current: Option<usize>,
    pulsed: Option<usize>,
    moment: &[f64],
) {
    let Some(now) = current.and_then(|c| moment.get(c).copied()) else {
        return;
    };
    for (u, y) in activity.iter_mut().enumerate() {
        if Some(u) != current && Some(u) != pulsed && moment.get(u).is_some_and(|&m| m <= now) {
            *y = 0.0;
        }
    }
}

/// Pulses the unit of each onset while watching (and the first unit when the drive starts a replay);
/// after the DRAMA step, the firing unit inhibits the others; at each posture PM learns, the cerebellum's
/// projection with PM learns it too.
pub struct CerebellumPlugin;

impl Plugin for CerebellumPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(
            FixedUpdate,
            cerebellum_inputs.in_set(super::AssociateSystems::Cerebellum),
        )
        .add_systems(
            FixedUpdate,
            cerebellum_competition.in_set(super::CommandSystems::Cerebellum),
        )
        .add_systems(
            FixedUpdate,
            learn_projection.in_set(super::CommandSystems::Projection),
        );
    }
}

/// The cerebellum ↔ PM projection, its one writer: it grows with PM's node pool, and on PM's posture
/// event every active cerebellar unit learns its link with the driven PM node in both directions
/// (eqs. 3–4; the unit of the movement's onset, decayed over the attention window, is the one active).
fn learn_projection(
    pm_q: Query<(Entity, &super::premotor::Premotor)>,
    mut cb_q: Query<(Entity, &crate::drama::DramaNetwork, &mut Cerebellum)>,
    attention: Query<&super::attention::Attention>,
    layers: crate::neural::Layers,
    mut scratch: Local<(Vec<f64>, Vec<f64>, Vec<f64>)>,
) {
    let (Ok((pm_e, pm)), Ok((cb_e, network, mut cb))) = (pm_q.single(), cb_q.single_mut()) else {
        return;
    };
    while cb.pm.up.units() < pm.kinds.len() {
        cb.pm.add_upper();
    }
    if pm.posture_event.is_none() {
        return;
    }
    let (cb_y, pm_x, pm_y) = &mut *scratch;
    layers.activities(cb_e, cb_y);
    // the segment arrived at its posture `arrival_ago` ticks back: the units' activities then
    let back = attention
        .single()
        .map(|a| network.params.decay.powi(-(a.arrival_ago as i32)))
        .unwrap_or(1.0);
    cb_y.iter_mut().for_each(|y| *y = (*y * back).min(1.0));
    layers.inputs(pm_e, pm_x);
    layers.activities(pm_e, pm_y);
    cb.pm.learn(cb_y, pm_x, pm_y, network.params.increment);
    cb.refresh_echoes(pm, network.params.theta);
}

#[allow(clippy::too_many_arguments)] // a Bevy system: one parameter per resource or query it reads
fn cerebellum_inputs(
    mut commands: Commands,
    clock: Res<crate::schedule::SimClock>,
    drive: Res<super::drive::Drive>,
    recognition: Res<super::mirror::Recognition>,
    attention: Query<&super::attention::Attention>,
    pm: Query<&super::premotor::Premotor>,
    mut cb_q: Query<(Entity, &mut crate::drama::DramaNetwork, &mut Cerebellum)>,
    mut layers: crate::neural::Layers,
) {
    let Ok((entity, mut network, mut cb)) = cb_q.single_mut() else {
        return;
    };
    let Ok(attention) = attention.single() else {
        return;
    };
    let cb = &mut *cb;
    layers.activities(entity, &mut cb.previous);
    let mut x = vec![0.0; network.connections.units()];
    cb.onset_unit = None;
    network.learning_gate = false;
    if drive.new_trial {
        // the trial's skill: observing one teaches it (a new skill gets its own units); replaying or
        // recognising reads only what was learned
        let name = drive.skill_name().to_string();
        cb.active = if drive.observing() {
            Some(cb.skill_or_new(&name, &drive.scene))
        } else {
            cb.skill_for(&name)
        };
        cb.complete_from = None;
    }
    if drive.completion_pulse {
        // complete the recognised skill from the step reached: its next unit fires at its moment
        let now = drive.phase_ticks();
        let next = recognition.next_unit(&cb.moment, now);
        cb.complete_from = recognition.answer.zip(next).map(|((skill, _), u)| {
            cb.active = Some(skill);
            let due = cb.moment.get(u).copied().unwrap_or(0.0) - now as f64;
            (u, due.max(0.0).round() as u64)
        });
    }
    if drive.observing() {
        network.learning_gate = attention.open;
        if attention.event == Some(super::attention::AttentionEvent::Onset) {
            // the pulse of a movement seen late is what its unit would have decayed to since the
            // movement's start: its delays are learned from when movements start
            let pulse = network.params.decay.powi(attention.started_ago as i32);
            let moment = drive.repetition_tick(&clock) as f64 - attention.started_ago as f64;
            let units = network.connections.units();
            cb.fill_moments(units);
            if let Some(k) = cb.unit_at(moment) {
                x[k] = pulse;
                cb.saw(k, moment);
                cb.onset_unit = Some(k);
            } else if units < CAPACITY {
                let e = crate::drama::add_unit(
                    &mut commands,
                    entity,
                    &mut network,
                    format!("cb_{units}"),
                );
                commands.entity(e).insert(crate::neural::Input(pulse));
                cb.pm.add_lower();
                cb.previous.push(0.0);
                cb.moment.push(moment);
                cb.seen.push(0);
                cb.pulsed.push(false);
                let skill = cb.active.unwrap_or(0);
                cb.skill_of.push(skill);
                cb.saw(units, moment);
                cb.onset_unit = Some(units);
            } else {
                cb.refused += 1;
            }
        }
    } else if drive.motor_output() && !x.is_empty() {
        // the drive starts the sequence; its first unit fires at its moment in the repetition
        cb.fill_moments(x.len());
        if drive.replay_pulse
            && let Ok(pm) = pm.single()
        {
            // (a loaded network's echoes, from its units and PM's nodes)
            cb.refresh_echoes(pm, network.params.theta);
        }
        let first = cb.first(network.params.theta);
        if drive.replay_pulse {
            cb.replay_in = first.map(|u| cb.moment[u].max(0.0).round() as u64);
        }
        if cb.replay_in == Some(0)
            && let Some(first) = first
        {
            x[first] = 1.0;
            cb.onset_unit = Some(first);
        }
        cb.replay_in = cb.replay_in.and_then(|t| t.checked_sub(1));
        // completing a recognised skill: its next unit fires at its moment
        if let Some((unit, 0)) = cb.complete_from
            && unit < x.len()
        {
            x[unit] = 1.0;
            cb.onset_unit = Some(unit);
        }
        cb.complete_from = cb
            .complete_from
            .and_then(|(u, t)| t.checked_sub(1).map(|t| (u, t)));
        // a chain bridged over its slips: the next unit fires when its moment comes
        if let Some((unit, 1)) = cb.bridge
            && unit < x.len()
        {
            x[unit] = 1.0;
            cb.onset_unit = Some(unit);
        }
        cb.bridge = cb
            .bridge
            .and_then(|(u, t)| t.checked_sub(1).filter(|&t| t > 0).map(|t| (u, t)));
    }
    if drive.new_trial {
        cb.new_trial();
    }
    layers.set_inputs(entity, &x);
}

fn cerebellum_competition(
    clock: Res<crate::schedule::SimClock>,
    drive: Res<super::drive::Drive>,
    mut cb_q: Query<(Entity, &crate::drama::DramaNetwork, &mut Cerebellum)>,
    mut layers: crate::neural::Layers,
) {
    let Ok((entity, network, mut cb)) = cb_q.single_mut() else {
        return;
    };
    let mut y = layers.activity_vec(entity);
    let cb = &mut *cb;
    let mut replayable = Vec::new();
    if drive.motor_output() {
        // a unit not part of the skill's learned sequence never fires
        cb.fill_moments(y.len());
        replayable = cb.active_consolidated(network.params.theta);
        for (u, v) in y.iter_mut().enumerate() {
            if !replayable.get(u).copied().unwrap_or(false) {
                *v = 0.0;
            }
        }
        forward_only(&mut y, cb.current, cb.onset_unit, &cb.moment);
    }
    let before = cb.current;
    cb.current = competition(
        &mut y,
        &cb.previous,
        cb.onset_unit,
        cb.current,
        drive.motor_output(),
    );
    if drive.motor_output()
        && cb.current != before
        && let Some(u) = cb.current
    {
        // a newly fired unit: bridged if nothing it learned may follow it (it counts from this tick)
        let now = drive.repetition_tick(&clock);
        cb.bridge = bridge(u, now, &cb.moment, &replayable, |v| {
            network
                .connections
                .incoming(v)
                .iter()
                .any(|l| l.from == u && crate::drama::kernel::reachable(l, &network.params))
        });
    }
    layers.set_activities(entity, &y);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::drama::kernel::{DramaParams, Network, retrieval_sum};

    /// The cerebellum's rules on a plain network: pulses at onsets, WTA, replay.
    fn teach(intervals: &[usize], repetitions: usize, p: DramaParams) -> Network {
        let n = intervals.len() + 1;
        let mut net = Network::new(n, p);
        for _ in 0..repetitions {
            net.reset_activity();
            let mut current = None;
            let mut onset = 0usize;
            let mut onsets = vec![0usize];
            for i in intervals {
                onset += i;
                onsets.push(onset);
            }
            for t in 0..=onset {
                let mut x = vec![0.0; n];
                let pulsed = onsets.iter().position(|&o| o == t);
                if let Some(k) = pulsed {
                    x[k] = 1.0;
                }
                let prev = net.activity().to_vec();
                net.step(&x, true);
                let mut y = net.activity().to_vec();
                current = competition(&mut y, &prev, pulsed, current, false);
                set(&mut net, &y);
            }
        }
        net
    }

    fn set(net: &mut Network, y: &[f64]) {
        net.set_activity(y);
    }

    fn replay(net: &mut Network, ticks: usize) -> Vec<usize> {
        replay_forward(net, ticks, None).0
    }

    /// [`replay`], with the units' moments to keep the chain going forward (None: not), and the units
    /// fired in order.
    fn replay_forward(
        net: &mut Network,
        ticks: usize,
        moment: Option<&[f64]>,
    ) -> (Vec<usize>, Vec<usize>) {
        net.reset_activity();
        let mut units = Vec::new();
        let n = net.units();
        let mut fired = Vec::new();
        let mut current = None;
        for t in 0..ticks {
            let mut x = vec![0.0; n];
            if t == 0 {
                x[0] = 1.0;
            }
            let prev = net.activity().to_vec();
            net.step(&x, false);
            let mut y = net.activity().to_vec();
            let pulsed = if t == 0 { Some(0) } else { None };
            if let Some(moment) = moment {
                forward_only(&mut y, current, pulsed, moment);
            }
            let kept = competition(&mut y, &prev, pulsed, current, true);
            if kept != current || t == 0 {
                fired.push(t);
                units.extend(kept);
            }
            current = kept;
            net.set_activity(&y);
        }
        (fired, units)
    }

    /// Units at `moment`s, seen in `seen` repetitions, each leading to its PM node of `nodes`.
    fn units_to_postures(moment: &[f64], seen: &[u32], node: &[usize], nodes: usize) -> Cerebellum {
        let mut pm = Projection::new(moment.len(), nodes);
        for (u, &n) in node.iter().enumerate() {
            pm.up.set(u, n, 0.5, 1.0);
        }
        Cerebellum {
            pm,
            moment: moment.to_vec(),
            seen: seen.to_vec(),
            ..Default::default()
        }
    }

    #[test]
    fn every_unit_s_posture_in_one_pass_is_each_unit_s_own() {
        // leads_all against leads_to, over projections with ties, units without links and links
        // learned one way only
        for seed in 0..50u64 {
            let mut x = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let mut next = |m: u64| {
                x = x
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (x >> 33) % m
            };
            let (units, nodes) = (1 + next(12) as usize, 1 + next(9) as usize);
            let mut pm = Projection::new(units, nodes);
            for _ in 0..next(40) {
                let (u, n) = (next(units as u64) as usize, next(nodes as u64) as usize);
                pm.up.set(u, n, 0.5, (1 + next(3)) as f64);
            }
            let cb = Cerebellum {
                pm,
                moment: vec![0.0; units],
                ..Default::default()
            };
            let one_by_one: Vec<Option<usize>> = (0..units).map(|u| cb.leads_to(u)).collect();
            assert_eq!(cb.leads_all(), one_by_one, "seed {seed}");
        }
    }

    #[test]
    fn seen_once_of_two_repetitions_is_seen_once() {
        // of two repetitions, 1/θ is one: still, a unit seen in one of them is replayed only as a
        // step seen once is (apart, to a posture of its own); of one repetition, every unit is
        let two = units_to_postures(&[50.0, 300.0, 60.0, 600.0], &[2, 1, 1, 2], &[0, 1, 2, 3], 4);
        let replayed: Vec<bool> = (0..4).map(|u| two.consolidated(u, 2.0)).collect();
        // 1: seen once, apart; 2: seen once, 10 ticks after 0 (a slip)
        assert_eq!(replayed, [true, true, false, true]);
        // θ = 4 asks a quarter of the repetitions: seen twice of four is in, once is still once
        let mut four = two.clone();
        four.seen = vec![4, 1, 1, 2];
        let replayed: Vec<bool> = (0..4).map(|u| four.consolidated(u, 4.0)).collect();
        assert_eq!(replayed, [true, true, false, true]);
        let mut one = two.clone();
        one.seen = vec![1, 1, 1, 1];
        assert!((0..4).all(|u| one.consolidated(u, 2.0)));
    }

    #[test]
    fn a_step_seen_once_is_replayed_only_apart_and_first_to_a_posture_of_its_own() {
        // units by moment; seen in 3, 1, 1, 3, 1, 1 and 0 repetitions; each unit's posture (PM node)
        let moment = [50.0, 300.0, 320.0, 600.0, 610.0, 450.0, 800.0];
        let seen = [3, 1, 1, 3, 1, 1, 0];
        let cb = units_to_postures(&moment, &seen, &[0, 1, 2, 3, 4, 0, 5], 6);
        let replayed: Vec<bool> = (0..moment.len()).map(|u| cb.consolidated(u, 2.0)).collect();
        // 0 and 3: seen every time. 1 and 2: seen once, 250 ticks from either, postures their own.
        // 4: seen once 10 ticks after 3 (its step cut in two). 5: seen once, back at 0's posture
        // (noise). 6: never seen.
        assert_eq!(
            replayed,
            [true, true, true, true, false, false, false],
            "{replayed:?}"
        );
        // the same unit 1 sharing its posture with 3 is not replayed either
        let mut shared = cb.clone();
        shared.pm.up.set(1, 1, 0.5, 0.0);
        shared.pm.up.set(1, 3, 0.5, 1.0);
        assert!(!shared.consolidated(1, 2.0));
        // nor, with its own posture, 20 ticks from unit 0
        let mut near = cb.clone();
        near.moment[1] = 70.0;
        assert!(!near.consolidated(1, 2.0));
        // one step dated 30 ticks apart in two repetitions: units 1 and 2 both seen once, leading to
        // one posture — the first is replayed, the other not, whichever was learned first
        let mut twice = cb.clone();
        twice.pm.up.set(2, 2, 0.5, 0.0);
        twice.pm.up.set(2, 1, 0.5, 1.0);
        assert_eq!(
            [twice.consolidated(1, 2.0), twice.consolidated(2, 2.0)],
            [true, false]
        );
        twice.moment.swap(1, 2);
        assert_eq!(
            [twice.consolidated(1, 2.0), twice.consolidated(2, 2.0)],
            [false, true]
        );
        // and the chain goes through the first only
        twice.skill_of = vec![0; moment.len()];
        assert_eq!(twice.chain(0, 2.0), [0, 2, 3]);

        // an echo: unit 1's posture (node 1) within two sightings' noise of the posture of unit 0,
        // the unit seen often enough before it, on every cell — the posture held, seen again
        use crate::brain::premotor::{NodeKind, Premotor, SAME_OCCURRENCE};
        let premotor = |apart: f64| {
            let mut m1 = Projection::new(4, 6);
            for n in 0..6 {
                m1.up.set(0, n, 0.2 + 0.1 * n as f64, 1.0);
            }
            m1.up.set(1, 1, 0.3 + apart, 1.0);
            m1.up.set(1, 0, 0.3, 1.0);
            Premotor {
                m1,
                triggers: Default::default(),
                kinds: vec![NodeKind::Learned; 6],
                posture_event: None,
                refused: 0,
            }
        };
        let mut echo = cb.clone();
        // node 1 is 0.1 from node 0 on cell 0: bring it within the noise
        let mut near_pm = premotor(0.5 * SAME_OCCURRENCE);
        near_pm.m1.up.set(0, 1, 0.2 + 0.5 * SAME_OCCURRENCE, 1.0);
        echo.refresh_echoes(&near_pm, 2.0);
        // (unit 5, back at unit 0's very posture, is one too; unit 4 moves on from unit 3's)
        assert_eq!(echo.echo, [false, true, false, false, false, true, false]);
        assert!(!echo.consolidated(1, 2.0), "an echo is no step of its own");
        assert!(
            echo.consolidated(2, 2.0),
            "unit 2 moves on from unit 0's posture"
        );
        // one cell beyond the noise: a step of its own, replayed
        let mut far_pm = near_pm.clone();
        far_pm.m1.up.set(1, 1, 0.3 + 2.0 * SAME_OCCURRENCE, 1.0);
        echo.refresh_echoes(&far_pm, 2.0);
        assert!(echo.consolidated(1, 2.0));
    }

    #[test]
    fn two_units_linked_both_ways_do_not_hold_the_replay() {
        // units by moment: 0 at 55, 1 at 70, 2 at 68 (step 0's approach cut a tick differently in one
        // repetition), 3 at 335; 1 and 2 learned links both ways, 4 ticks apart
        let p = DramaParams {
            decay: 0.94,
            floor: 1e-13,
            ..Default::default()
        };
        let mut net = Network::new(4, p);
        let tau = |ticks: i32| 0.94f64.powi(ticks);
        for (from, to, ticks, weight) in [
            (0, 1, 14, 2.0),
            (0, 2, 13, 1.0),
            (1, 2, 4, 1.0),
            (2, 1, 4, 1.0),
            (1, 3, 265, 2.0),
            (2, 3, 267, 1.0),
        ] {
            net.connections.set(from, to, tau(ticks), weight);
        }
        let moment = [55.0, 70.0, 68.0, 335.0];
        // followed both ways, 1 and 2 fire each other for as long as the replay lasts
        let (_, units) = replay_forward(&mut net, 600, None);
        assert!(!units.contains(&3), "{units:?}");
        assert!(units.len() > 20, "{units:?}");
        // forward only, the chain goes on to its next step and ends there
        let (_, units) = replay_forward(&mut net, 600, Some(&moment));
        assert_eq!(units.last(), Some(&3), "{units:?}");
        assert!(units.len() <= 4, "{units:?}");
    }

    #[test]
    fn a_chain_forked_by_slips_is_bridged_to_its_next_unit_at_its_moment() {
        // units by moment: A 100, S 130 (a slip, not replayable), B 160, S' 140 (another), C 220
        let moment = [100.0, 130.0, 160.0, 140.0, 220.0];
        let replayable = [true, false, true, false, true];
        // A's learned successors are the slips only: bridged to B, due at B's moment
        let links =
            |from: usize, to: usize| matches!((from, to), (0, 1) | (0, 3) | (1, 2) | (3, 2));
        assert_eq!(
            bridge(0, 100, &moment, &replayable, |v| links(0, v)),
            Some((2, 60))
        );
        // counted from now, not from A's moment: a replay running 3 ticks early keeps B's moment
        assert_eq!(
            bridge(0, 97, &moment, &replayable, |v| links(0, v)),
            Some((2, 63))
        );
        // a unit with a replayable successor is left to eq. 2
        let b_to_c = |v: usize| v == 4;
        assert_eq!(bridge(2, 160, &moment, &replayable, b_to_c), None);
        // the chain's last unit goes nowhere; a moment already past fires on the next tick
        assert_eq!(bridge(4, 220, &moment, &replayable, |_| false), None);
        assert_eq!(
            bridge(2, 250, &moment, &replayable, |_| false),
            Some((4, 1))
        );
        // a successor no later than the unit is silenced by `forward_only`: a slip, bridged over
        assert_eq!(
            bridge(2, 160, &moment, &replayable, |v| v == 0),
            Some((4, 60))
        );
    }

    #[test]
    fn a_link_whose_window_lies_above_a_firing_unit_is_never_retrieved() {
        let p = DramaParams::default();
        let d = p.decay;
        // learned where the later unit was pulsed 2.6 ticks' decay below the earlier one's activity
        let above = |tau: f64| crate::drama::kernel::Link {
            from: 0,
            tau,
            weight: 3.0 * p.increment,
            spread: 0.0,
        };
        let dead = above(d.powf(-2.6));
        assert!(!crate::drama::kernel::reachable(&dead, &p));
        // no activity of its source, which fires at 1 and then only decays, retrieves it
        let mut y = 1.0;
        for _ in 0..50 {
            assert!(!crate::drama::kernel::temporal_match(&dead, y, p.epsilon));
            y *= d;
        }
        // a link of one tick or more, and even one a little above 1 inside its window, can fire
        assert!(crate::drama::kernel::reachable(&above(d.powi(2)), &p));
        assert!(crate::drama::kernel::reachable(&above(1.05), &p));
        assert!(crate::drama::kernel::temporal_match(
            &above(1.05),
            1.0,
            p.epsilon
        ));
        // without confidence, never
        assert!(!crate::drama::kernel::reachable(
            &crate::drama::kernel::Link {
                weight: 0.0,
                ..above(d)
            },
            &p
        ));
    }

    #[test]
    fn a_chain_replays_every_interval_slightly_early_and_ends() {
        let p = DramaParams {
            decay: 0.96,
            floor: 1e-9,
            ..Default::default()
        };
        let intervals = [50usize, 120, 300, 80];
        let mut net = teach(&intervals, 3, p);
        // only the chain k → k+1 is learned
        assert_eq!(net.connections.count(), intervals.len());
        let fired = replay(&mut net, 800);
        assert_eq!(fired.len(), intervals.len() + 1, "{fired:?}");
        let bound = (1.1f64.ln() / 0.96f64.ln().abs()).ceil() as i64;
        for (k, w) in fired.windows(2).enumerate() {
            let replayed = (w[1] - w[0]) as i64;
            let learned = intervals[k] as i64 + 1; // retrieval reads the previous tick
            assert!(
                replayed <= learned && learned - replayed <= bound,
                "interval {k}: {replayed} vs {learned}"
            );
        }
        // activity ends: nothing fires after the last unit, and it decays to the floor
        assert!(net.activity().iter().all(|&y| y < 1.0));
        for _ in 0..600 {
            net.step(&vec![0.0; net.units()], false);
        }
        assert!(net.activity().iter().all(|&y| y == 0.0));
        let _ = retrieval_sum;
    }

    #[test]
    fn five_seconds_is_still_learnable() {
        let p = DramaParams {
            decay: 0.96,
            floor: 1e-9,
            ..Default::default()
        };
        let mut net = teach(&[490], 1, p);
        assert_eq!(net.connections.count(), 1);
        let fired = replay(&mut net, 600);
        assert_eq!(fired.len(), 2, "{fired:?}");
    }
}
