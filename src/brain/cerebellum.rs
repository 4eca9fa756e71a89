//! Cerebellum, Billard & Matarić (2000) §2: "The cerebellum module in our model is used to learn temporal
//! combinations of movements encoded in PM", "the time delay between the steps in the sequence"; "In
//! DRAMA, learning is bidirectional. Thus, activation of nodes in the cerebellum after learning
//! reactivates the learned sequences of node activation in the PM, which further activates nodes in the
//! M1 and finally the motor neurons."
//!
//! # The network
//! A DRAMA network with **one unit per occurrence of a step** in the demonstrated sequence: the k-th
//! movement onset of a repetition drives unit k (a posture that recurs within a sequence — the same PM
//! node — still has its own cerebellar unit per occurrence, so replay cannot loop back on it). The unit
//! gets a one-tick **pulse** at the onset attention reports (`x = 1`), then decays with
//! `cerebellum_decay` per tick. When unit k+1 is pulsed, unit k's activity is `d^Δ` (Δ ticks between the
//! onsets) and DRAMA learns `τ = d^Δ` (eq. 4: the running mean over repetitions). When PM recognises the
//! movement's posture (at the end of the attention window, a fixed W ticks after the onset) the unit is
//! linked to the posture node in both directions by a [`Projection`] (eqs. 3–4): `unit → node` with
//! `τ = d^W`, the same for every step.
//!
//! # Replay
//! The drive pulses the first unit; eq. 2 fires unit k+1 when unit k's activity enters `τ(1 ± ε)`, and
//! fires unit k's PM node W ticks after unit k (the `unit → node` link, by the same rule). Every
//! posture is therefore commanded at the same lag after its replayed onset, and the intervals between
//! onsets are the learned ones, each replayed up to `ln(1+ε)/|ln d|` ticks early (about 2 ticks at the
//! defaults: brief onset pulses keep this small).
//!
//! # Choices, and the traps they solve
//! * **Winner-take-all** ("inhibition by the next step"), with links used in one direction per phase: a
//!   unit that fires — driven by its onset pulse while watching, by its learned link while replaying —
//!   inhibits every other cerebellar unit, and while watching the cerebellum follows the world (a unit
//!   its links would recall is inhibited; only the latest observed onset's unit stays active). Only the
//!   immediately preceding unit is active at an onset, so only the chain k → k+1 is learned (no long
//!   links that would hold a replayed unit on), each replayed unit decays from its own firing, and the
//!   replayed activity ends with the last unit, which has no successor. Units driven together would
//!   learn τ = 1 both ways and hold each other at 1 forever; with one pulse per onset no two units are
//!   ever driven on the same tick.
//! * **Decay, floor and tick.** With the 10 ms tick, `cerebellum_decay` = 0.96 and `cerebellum_floor` =
//!   1e-9 the longest learnable interval is `ln(floor/(1−ε))/|ln d|` ≈ 505 ticks ≈ 5 s ("several
//!   seconds"), while replay fires at most `ln(1.1)/|ln 0.96|` ≈ 2.3 ticks early (under 5 % of a 0.5 s
//!   interval). A slower decay would learn longer intervals and replay shorter ones less precisely.
//! * At the start of each demonstrated repetition the drive resets the activities (a new trial), so one
//!   repetition's last step does not learn a link to the next one's first.

use bevy::prelude::*;

use crate::drama::kernel::{DramaParams, Projection};

/// Largest number of cerebellar units (occurrences per repetition).
pub const CAPACITY: usize = 256;

impl crate::params::Params {
    /// DRAMA parameters of the cerebellum and its projection with PM.
    pub fn cerebellum(&self) -> DramaParams {
        DramaParams {
            epsilon: self.epsilon,
            theta: self.theta,
            increment: self.increment,
            floor: self.cerebellum_floor,
            decay: self.cerebellum_decay,
        }
    }
}

/// The cerebellum's state beyond its DRAMA network, on the network entity.
#[derive(Component, Debug, Clone, Default)]
pub struct Cerebellum {
    /// Cerebellar units (lower) ↔ PM nodes (upper).
    pub pm: Projection,
    /// Onsets seen so far in this repetition.
    pub occurrence: usize,
    /// The unit pulsed by this tick's onset.
    pub onset_unit: Option<usize>,
    /// Activities before this tick's step (to see which unit rose to 1).
    pub previous: Vec<f64>,
    /// The unit that fired last (the one the competition keeps).
    pub current: Option<usize>,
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
    layers.inputs(pm_e, pm_x);
    layers.activities(pm_e, pm_y);
    cb.pm.learn(cb_y, pm_x, pm_y, network.params.increment);
}

fn cerebellum_inputs(
    mut commands: Commands,
    drive: Res<super::drive::Drive>,
    attention: Query<&super::attention::Attention>,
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
    if drive.observing() {
        network.learning_gate = attention.open;
        if attention.event == Some(super::attention::AttentionEvent::Onset) {
            let k = cb.occurrence.min(CAPACITY - 1);
            cb.occurrence += 1;
            if k >= network.connections.units() {
                let e =
                    crate::drama::add_unit(&mut commands, entity, &mut network, format!("cb_{k}"));
                commands.entity(e).insert(crate::neural::Input(1.0));
                cb.pm.add_lower();
                cb.previous.push(0.0);
            } else {
                x[k] = 1.0;
            }
            cb.onset_unit = Some(k);
        }
    } else if drive.replay_pulse && !x.is_empty() {
        x[0] = 1.0;
        cb.onset_unit = Some(0);
    }
    if drive.new_trial {
        cb.current = None;
    }
    layers.set_inputs(entity, &x);
}

fn cerebellum_competition(
    drive: Res<super::drive::Drive>,
    mut cb_q: Query<(Entity, &mut Cerebellum)>,
    mut layers: crate::neural::Layers,
) {
    let Ok((entity, mut cb)) = cb_q.single_mut() else {
        return;
    };
    let mut y = layers.activity_vec(entity);
    let cb = &mut *cb;
    cb.current = competition(
        &mut y,
        &cb.previous,
        cb.onset_unit,
        cb.current,
        drive.motor_output(),
    );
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
        net.reset_activity();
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
            let kept = competition(
                &mut y,
                &prev,
                if t == 0 { Some(0) } else { None },
                current,
                true,
            );
            if kept != current || t == 0 {
                fired.push(t);
            }
            current = kept;
            net.set_activity(&y);
        }
        fired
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
