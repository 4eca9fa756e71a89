//! Premotor cortex (PM), Billard & Matarić (2000) §2: "the PM module is the location of the first stage of
//! the learning of movement sequences. It learns combinations of excitation of the neurons in the first
//! layer of the M1, which encode the recognition of limb movements in the imitatee." Fig. 8: "Initially,
//! some nodes in M1 and PM are already connected. These connections encode the activation of the spinal
//! oscillatory movements for open-loop walking, the reaching movements (in the two frontal directions)
//! and grasping using each hand. During learning, new connections are created between the PM and M1 to
//! represent new coordinated activation of muscles."
//!
//! # The network
//! PM is a DRAMA network of *posture nodes*. It is bidirectionally connected with the M1 cells (the
//! principal neurons of M1 layer 1, two per DOF) by a [`Projection`] learned with eqs. 3–4: when a node is
//! driven (its input x > 0) on an open gate, every active M1 cell m learns `m → node` with
//! `τ = y_m / y_node` and `node → m` with `τ = y_node / y_m`. A recruited node is driven at 1, so
//! `τ(m → node)` is cell m's amplitude in the posture and `τ(node → m) = 1/amplitude`.
//!
//! # Choices, and the traps they solve
//! * **Recruitment** (a node learns only through its input, x > 0): at each posture event attention
//!   reports, PM recognises the posture by DRAMA's own retrieval rule over the `M1 → PM` links (those
//!   with confidence ≥ max/θ — eq. 2's B): a node is the posture when every M1 cell agrees with its link
//!   — a cell of at least [`SIGNIFICANT`] amplitude on both sides satisfies eq. 2's A,
//!   `|y_m − τ| < ε·τ`; any other cell differs by less than half the significance level (a small angle
//!   moving a few degrees is noise, not a new posture). The
//!   recognised node (the one with the most such links; the nearest) is driven again — a repeated posture
//!   strengthens its node, w grows and τ becomes the mean amplitude. Otherwise a free node is recruited; if
//!   the pool ([`CAPACITY`]) is full, the nearest node is reused. ε is therefore also PM's tolerance for
//!   "the same posture": the smaller ε, the more a noisy repetition is taken for a new posture — the
//!   trade-off the paper describes. Innate nodes with no significant link (`stand`) are never recognised.
//! * **Amplitude readout** (retrieval saturates activity at 1, so amplitude cannot ride on activity): M1
//!   layer 2 reads each cell's amplitude from the learned τ of the active node's `node → m` link,
//!   `amplitude = y_node/τ` (the confidence-weighted mean over the active nodes whose links pass eq. 2's B).
//!   A cell with no link is at rest, so a learned node commands a whole posture, which the spinal cord
//!   then holds.
//! * **PM has no time of its own** (units driven together learn τ = 1 both ways and hold each other at 1):
//!   PM's self-decay defaults to 0, so a node is active only on the ticks it is driven, and PM is
//!   winner-take-all — at most one node stays active per tick — so no two PM nodes are ever co-active and
//!   no PM ↔ PM link forms. Timing is the cerebellum's (see [`super::cerebellum`]). A user who raises
//!   `premotor_decay` lets PM learn its own short sequences again.
//! * **Innate nodes**, one per spinal primitive: their `M1 → PM` links hold the primitive's posture (for
//!   recognition), their only outgoing links go to M1's trigger neuron of that primitive, so activating
//!   one fires the spinal circuit (a reach, a grasp, the walking CPG). When a demonstrated posture is
//!   recognised as an innate node's, that node learns `node → M1` links like any other and from then on
//!   also commands the whole posture (learning builds on the primitives, as in Fig. 8).

use bevy::prelude::*;

use crate::body::pose::cells;
use crate::body::primitives::{PRIMITIVES, synergy, walking_offsets};
use crate::body::skeleton::Skeleton;
use crate::drama::kernel::{Connections, DramaParams, Projection};
use crate::drama::{DramaNetwork, add_unit};
use crate::neural::Input;

/// Largest number of PM nodes (innate included).
pub const CAPACITY: usize = 256;
/// A cell is part of a posture when its amplitude reaches this (0.05 × 180° = 9°).
pub const SIGNIFICANT: f64 = 0.05;

/// PM's floor: a posture node is active only while driven, so any activity it keeps is a memory.
pub const FLOOR: f64 = 0.01;

impl crate::params::Params {
    /// DRAMA parameters of the premotor cortex and its projections.
    pub fn premotor(&self) -> DramaParams {
        DramaParams {
            epsilon: self.epsilon,
            theta: self.theta,
            increment: self.increment,
            floor: FLOOR,
            decay: self.premotor_decay,
        }
    }
}

/// What PM commands this tick (written by PM's readout, read by M1 layer 2): each M1 cell's amplitude
/// (two per DOF, the ± cell code), whether a posture is commanded, and the primitives' triggers.
#[derive(Component, Debug, Clone, Default, PartialEq)]
pub struct PremotorReadout {
    pub cells: Vec<f64>,
    pub commanding: bool,
    pub triggers: Vec<f64>,
}

/// What a PM node is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum NodeKind {
    /// Pre-wired to the spinal primitive with this index in [`PRIMITIVES`].
    Innate(usize),
    /// Recruited by learning.
    Learned,
}

/// PM's connections with M1 and its node table, on the PM network entity.
#[derive(Component, Debug, Clone)]
pub struct Premotor {
    /// M1 cells (lower) ↔ PM nodes (upper).
    pub m1: Projection,
    /// PM node → M1 trigger neuron (innate wiring), indexed by trigger.
    pub triggers: Connections,
    pub kinds: Vec<NodeKind>,
    /// The node driven by this tick's posture event.
    pub posture_event: Option<usize>,
}

/// The innate wiring: for each primitive, its node's `M1 → PM` links (cell, amplitude) and its trigger.
pub fn innate_wiring(skeleton: &Skeleton) -> Premotor {
    let cells_n = 2 * skeleton.dof_count();
    let mut m1 = Projection::new(cells_n, PRIMITIVES.len());
    let mut triggers = Connections::new(PRIMITIVES.len());
    let mut kinds = Vec::new();
    let mut cell_values = Vec::new();
    for (k, name) in PRIMITIVES.iter().enumerate() {
        kinds.push(NodeKind::Innate(k));
        let mut angles = vec![0.0; skeleton.dof_count()];
        if *name == "walk" {
            for (dof, deg) in walking_offsets(1.0) {
                if let Some(d) = skeleton.dof_index(dof) {
                    angles[d] = deg.to_radians();
                }
            }
        } else {
            for (dof, deg) in synergy(name) {
                if let Some(d) = skeleton.dof_index(&dof) {
                    angles[d] = deg.to_radians();
                }
            }
        }
        cells(skeleton, &angles, &mut cell_values);
        for (c, &a) in cell_values.iter().enumerate() {
            if a > 0.0 {
                m1.up.set(c, k, a, 1.0);
            }
        }
        triggers.set(k, k, 1.0, 1.0);
    }
    Premotor {
        m1,
        triggers,
        kinds,
        posture_event: None,
    }
}

/// The node that *is* this posture, if any (see the module doc): every cell agrees with the node's link
/// from it (its τ, or 0 without a link; links weaker than max/θ — eq. 2's B — do not count): where both
/// are at least [`SIGNIFICANT`], within eq. 2's window `|y − τ| < ε·τ`; elsewhere closer than half of
/// [`SIGNIFICANT`] (a small angle moving a few degrees is not a different posture, one moving across
/// the significance level is). Among such nodes, the one with most window matches.
pub fn recognize(pm: &Premotor, cells: &[f64], epsilon: f64, theta: f64) -> Option<usize> {
    let mut best: Option<(usize, usize)> = None;
    let mut stored = vec![0.0; cells.len()];
    for node in 0..pm.m1.up.units() {
        let links = pm.m1.up.incoming(node);
        let max = links.iter().map(|l| l.weight).fold(0.0, f64::max);
        if pm.kinds[node] != NodeKind::Learned && !links.iter().any(|l| l.tau >= SIGNIFICANT) {
            continue;
        }
        stored.iter_mut().for_each(|v| *v = 0.0);
        for l in links.iter().filter(|l| l.weight >= max / theta) {
            stored[l.from] = l.tau;
        }
        let mut window_matches = 0usize;
        let agrees = cells.iter().zip(&stored).all(|(&c, &s)| {
            if s >= SIGNIFICANT && c >= SIGNIFICANT {
                let inside = (c - s).abs() < epsilon * s;
                window_matches += usize::from(inside);
                inside
            } else {
                (s - c).abs() < 0.5 * SIGNIFICANT
            }
        });
        if agrees && best.is_none_or(|(_, support)| window_matches > support) {
            best = Some((node, window_matches));
        }
    }
    best.map(|(node, _)| node)
}

/// The learned node whose posture is nearest to `cells` (squared distance of amplitudes), for a full pool.
pub fn nearest(pm: &Premotor, cells: &[f64]) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for node in 0..pm.m1.up.units() {
        if pm.kinds[node] != NodeKind::Learned {
            continue;
        }
        let mut stored = vec![0.0; cells.len()];
        for l in pm.m1.up.incoming(node) {
            stored[l.from] = l.tau;
        }
        let d: f64 = stored
            .iter()
            .zip(cells)
            .map(|(a, b)| (a - b) * (a - b))
            .sum();
        if best.is_none_or(|(_, bd)| d < bd) {
            best = Some((node, d));
        }
    }
    best.map(|(n, _)| n)
}

/// Whether a node commands a whole posture: a learned node always (a node with no link to any cell is
/// the rest posture), an innate node once it has learned links to M1 cells (it was recognised as a
/// demonstrated posture).
pub fn commands_posture(pm: &Premotor, node: usize) -> bool {
    match pm.kinds.get(node) {
        Some(NodeKind::Learned) => true,
        Some(NodeKind::Innate(_)) => {
            (0..pm.m1.down.units()).any(|m| pm.m1.down.get(node, m).is_some())
        }
        None => false,
    }
}

/// M1 layer 2's drive from the active PM nodes: each cell's amplitude `y_node/τ(node → m)`, the
/// confidence-weighted mean over the active nodes whose links pass eq. 2's B. Returns whether a posture
/// is commanded (see [`commands_posture`]).
pub fn readout(pm: &Premotor, pm_activity: &[f64], theta: f64, amplitudes: &mut Vec<f64>) -> bool {
    let cells_n = pm.m1.down.units();
    amplitudes.clear();
    amplitudes.resize(cells_n, 0.0);
    let commanding = pm_activity
        .iter()
        .enumerate()
        .any(|(n, &y)| y > 0.0 && commands_posture(pm, n));
    if !commanding {
        return false;
    }
    for (m, amp) in amplitudes.iter_mut().enumerate() {
        let links = pm.m1.down.incoming(m);
        let max = links
            .iter()
            .filter(|l| pm_activity.get(l.from).copied().unwrap_or(0.0) > 0.0)
            .map(|l| l.weight)
            .fold(0.0, f64::max);
        if max <= 0.0 {
            continue;
        }
        let (mut sum, mut weight) = (0.0, 0.0);
        for l in links {
            let y = pm_activity.get(l.from).copied().unwrap_or(0.0);
            if y > 0.0 && l.weight >= max / theta {
                sum += l.weight * (y / l.tau);
                weight += l.weight;
            }
        }
        if weight > 0.0 {
            *amp = (sum / weight).clamp(0.0, 1.0);
        }
    }
    true
}

/// M1 trigger drive from the active innate nodes.
pub fn trigger_readout(pm: &Premotor, pm_activity: &[f64], triggers: &mut Vec<f64>) {
    triggers.clear();
    triggers.extend((0..pm.triggers.units()).map(|t| {
        pm.triggers
            .incoming(t)
            .iter()
            .filter(|l| pm_activity.get(l.from).copied().unwrap_or(0.0) > 0.0)
            .map(|_| 1.0)
            .fold(0.0, f64::max)
    }));
}

/// Winner-take-all among PM nodes: keep the most active (ties: larger input, then lower index).
pub fn winner_take_all(activity: &mut [f64], input: &[f64]) -> Option<usize> {
    let mut best: Option<usize> = None;
    for n in 0..activity.len() {
        if activity[n] <= 0.0 {
            continue;
        }
        best = match best {
            None => Some(n),
            Some(b)
                if activity[n] > activity[b]
                    || (activity[n] == activity[b] && input[n] > input[b]) =>
            {
                Some(n)
            }
            keep => keep,
        };
    }
    for (n, y) in activity.iter_mut().enumerate() {
        if Some(n) != best {
            *y = 0.0;
        }
    }
    best
}

/// Recruit a node for a posture: the recognised one, a free one, or (pool full) the nearest. ε and θ
/// are the network's.
pub fn recruit(
    commands: &mut Commands,
    pm_entity: Entity,
    network: &mut DramaNetwork,
    pm: &mut Premotor,
    cells: &[f64],
) -> (usize, Option<Entity>) {
    let (epsilon, theta) = (network.params.epsilon, network.params.theta);
    if let Some(node) = recognize(pm, cells, epsilon, theta) {
        return (node, None);
    }
    if pm.kinds.len() >= CAPACITY
        && let Some(node) = nearest(pm, cells)
    {
        return (node, None);
    }
    let index = pm.kinds.len();
    let e = add_unit(commands, pm_entity, network, format!("pm_{index}"));
    pm.m1.add_upper();
    pm.kinds.push(NodeKind::Learned);
    (index, Some(e))
}

/// Spawn PM with its innate nodes; returns the network entity.
pub fn spawn_premotor(commands: &mut Commands, skeleton: &Skeleton, params: DramaParams) -> Entity {
    let pm = innate_wiring(skeleton);
    let network = crate::drama::spawn_network(commands, "premotor", params, pm.kinds.len(), |k| {
        format!("pm_{}", PRIMITIVES[k])
    });
    commands
        .entity(network)
        .insert((pm, PremotorReadout::default()));
    network
}

/// Names of PM nodes for display.
pub fn node_label(pm: &Premotor, node: usize) -> String {
    match pm.kinds.get(node) {
        Some(NodeKind::Innate(k)) => PRIMITIVES[*k].to_string(),
        _ => format!("pm_{node}"),
    }
}

/// Drives PM — its posture node at each posture event while watching, the nodes the cerebellum recalls
/// while replaying — then keeps one winner, learns the projections, and reads the posture out to M1.
pub struct PremotorPlugin;

impl Plugin for PremotorPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(
            FixedUpdate,
            premotor_inputs.in_set(super::AssociateSystems::Premotor),
        )
        .add_systems(
            FixedUpdate,
            premotor_learning.in_set(super::CommandSystems::Premotor),
        )
        .add_systems(
            FixedUpdate,
            premotor_readout.in_set(super::CommandSystems::Readout),
        );
    }
}

type PmQuery<'w, 's> = Query<'w, 's, (Entity, &'static mut DramaNetwork, &'static mut Premotor)>;
type CbQuery<'w, 's> = Query<
    'w,
    's,
    (
        Entity,
        &'static DramaNetwork,
        &'static super::cerebellum::Cerebellum,
    ),
    Without<Premotor>,
>;

#[allow(clippy::too_many_arguments)]
fn premotor_inputs(
    mut commands: Commands,
    drive: Res<super::drive::Drive>,
    attention: Query<&super::attention::Attention>,
    m1: Query<&super::motor_cortex::MotorCortex>,
    mut pm_q: PmQuery,
    cb_q: CbQuery,
    mut layers: crate::neural::Layers,
    mut scratch: Local<(Vec<f64>, Vec<f64>, Vec<f64>)>,
) {
    let (Ok((pm_e, mut network, mut pm)), Ok((cb_e, cb_net, cb))) =
        (pm_q.single_mut(), cb_q.single())
    else {
        return;
    };
    let (Ok(attention), Ok(m1)) = (attention.single(), m1.single()) else {
        return;
    };
    let (layer1, cells_v, cb_y) = &mut *scratch;
    pm.posture_event = None;
    network.learning_gate = false;
    let mut x = vec![0.0; pm.kinds.len()];
    if drive.observing() && attention.event == Some(super::attention::AttentionEvent::Posture) {
        layers.activities(m1.layer1, layer1);
        super::motor_cortex::principal(layer1, cells_v);
        let (node, spawned) = recruit(&mut commands, pm_e, &mut network, &mut pm, cells_v);
        x.resize(pm.kinds.len(), 0.0);
        x[node] = 1.0;
        if let Some(e) = spawned {
            commands.entity(e).insert(Input(1.0));
        }
        pm.posture_event = Some(node);
        network.learning_gate = true;
    } else if drive.motor_output() {
        // the cerebellum recalls postures through its projection, by its own window and threshold
        layers.activities(cb_e, cb_y);
        for (p, xp) in x.iter_mut().enumerate() {
            *xp = crate::drama::kernel::retrieval_sum(
                cb.pm.up.incoming(p),
                cb_y,
                cb_net.params.epsilon,
                cb_net.params.theta,
            );
        }
    }
    layers.set_inputs(pm_e, &x);
}

/// Winner-take-all among PM nodes, and the M1 projection learns the posture event (eqs. 3–4).
fn premotor_learning(
    m1: Query<&super::motor_cortex::MotorCortex>,
    mut pm_q: PmQuery,
    mut layers: crate::neural::Layers,
    mut scratch: Local<crate::neural::ScratchBuffers>,
) {
    let Ok((pm_e, network, mut pm)) = pm_q.single_mut() else {
        return;
    };
    let Ok(m1) = m1.single() else { return };
    let (y, x, layer1, cells_v) = &mut *scratch;
    layers.activities(pm_e, y);
    layers.inputs(pm_e, x);
    if y.iter().filter(|&&v| v > 0.0).count() > 1 {
        winner_take_all(y, x);
        layers.set_activities(pm_e, y);
    }
    if pm.posture_event.is_some() {
        layers.activities(m1.layer1, layer1);
        super::motor_cortex::principal(layer1, cells_v);
        pm.m1.learn(cells_v, x, y, network.params.increment);
    }
}

/// PM's readout while the drive lets the imitator move: the posture the active node commands and the
/// primitives its innate nodes trigger.
fn premotor_readout(
    drive: Res<super::drive::Drive>,
    mut pm_q: Query<(Entity, &DramaNetwork, &Premotor, &mut PremotorReadout)>,
    layers: crate::neural::LayersRead,
) {
    let Ok((pm_e, network, pm, mut out)) = pm_q.single_mut() else {
        return;
    };
    let out = &mut *out;
    let y = layers.activities(pm_e);
    out.commanding = false;
    out.cells.clear();
    out.triggers.clear();
    out.triggers.resize(PRIMITIVES.len(), 0.0);
    if drive.motor_output() {
        out.commanding = readout(pm, &y, network.params.theta, &mut out.cells);
        trigger_readout(pm, &y, &mut out.triggers);
    }
    if !out.commanding {
        out.cells.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup() -> (Skeleton, Premotor) {
        let s = Skeleton::humanoid();
        let pm = innate_wiring(&s);
        (s, pm)
    }

    fn posture(s: &Skeleton, targets: &[(&str, f64)]) -> Vec<f64> {
        let mut q = vec![0.0; s.dof_count()];
        for (d, deg) in targets {
            q[s.dof_index(d).unwrap()] = deg.to_radians();
        }
        let mut c = Vec::new();
        cells(s, &q, &mut c);
        c
    }

    fn learn(pm: &mut Premotor, cells: &[f64]) -> usize {
        let node = recognize(pm, cells, 0.1, 2.0).unwrap_or_else(|| {
            pm.m1.add_upper();
            pm.kinds.push(NodeKind::Learned);
            pm.kinds.len() - 1
        });
        let mut x = vec![0.0; pm.kinds.len()];
        x[node] = 1.0;
        pm.m1.learn(cells, &x, &x, 1.0);
        node
    }

    #[test]
    fn innate_nodes_recognise_their_primitive_posture() {
        let (s, pm) = setup();
        let reach = posture(
            &s,
            &[
                ("right_shoulder.flexion", 88.0),
                ("right_shoulder.abduction", 30.5),
            ],
        );
        assert_eq!(
            recognize(&pm, &reach, 0.1, 2.0),
            Some(5),
            "reach_outward_right"
        );
        // with ε = 0.01 a 2° sag is too far
        assert_eq!(recognize(&pm, &reach, 0.01, 2.0), None);
        // rest is not `stand`
        assert_eq!(recognize(&pm, &posture(&s, &[]), 0.1, 2.0), None);
    }

    #[test]
    fn repeated_postures_share_a_node_and_distinct_ones_do_not() {
        let (s, mut pm) = setup();
        let a = posture(
            &s,
            &[("left_elbow.flexion", 90.0), ("right_knee.flexion", 60.0)],
        );
        let a2 = posture(
            &s,
            &[("left_elbow.flexion", 92.0), ("right_knee.flexion", 59.0)],
        );
        let b = posture(
            &s,
            &[("left_elbow.flexion", 45.0), ("right_knee.flexion", 60.0)],
        );
        let c = posture(&s, &[("left_elbow.flexion", 90.0)]);
        let na = learn(&mut pm, &a);
        assert_eq!(learn(&mut pm, &a2), na);
        let nb = learn(&mut pm, &b);
        let nc = learn(&mut pm, &c);
        assert!(nb != na && nc != na && nc != nb);
        // the node's amplitude is the mean of what it saw
        let cell = 2 * s.dof_index("left_elbow.flexion").unwrap();
        let link = pm.m1.up.get(cell, na).unwrap();
        assert_eq!(link.weight, 2.0);
        assert!((link.tau - (a[cell] + a2[cell]) / 2.0).abs() < 1e-12);
    }

    #[test]
    fn readout_gives_back_the_amplitudes() {
        let (s, mut pm) = setup();
        let a = posture(
            &s,
            &[("left_elbow.flexion", 90.0), ("waist.rotation", -20.0)],
        );
        let node = learn(&mut pm, &a);
        let mut y = vec![0.0; pm.kinds.len()];
        y[node] = 1.0;
        let mut amp = Vec::new();
        assert!(readout(&pm, &y, 2.0, &mut amp));
        for (m, (&got, &want)) in amp.iter().zip(&a).enumerate() {
            assert!((got - want).abs() < 1e-12, "cell {m}: {got} vs {want}");
        }
        // no active learned node: no command
        assert!(!readout(&pm, &vec![0.0; pm.kinds.len()], 2.0, &mut amp));
        // an innate node that learned a posture commands it
        let retract = posture(
            &s,
            &[
                ("right_shoulder.flexion", 20.0),
                ("right_elbow.flexion", 110.0),
            ],
        );
        assert_eq!(learn(&mut pm, &retract), 7);
        let mut y = vec![0.0; pm.kinds.len()];
        y[7] = 1.0;
        assert!(readout(&pm, &y, 2.0, &mut amp));
        assert!(
            (amp[2 * s.dof_index("right_elbow.flexion").unwrap()] - 110.0 / 180.0).abs() < 1e-9
        );
    }

    #[test]
    fn innate_nodes_trigger_their_primitive() {
        let (_, pm) = setup();
        let mut y = vec![0.0; pm.kinds.len()];
        y[9] = 1.0; // grasp_right
        let mut t = Vec::new();
        trigger_readout(&pm, &y, &mut t);
        assert_eq!(t.iter().filter(|&&v| v > 0.0).count(), 1);
        assert_eq!(t[9], 1.0);
        let mut amp = Vec::new();
        assert!(
            !readout(&pm, &y, 2.0, &mut amp),
            "innate nodes command no posture"
        );
    }

    #[test]
    fn winner_take_all_keeps_one() {
        let mut y = vec![0.0, 1.0, 0.5, 1.0];
        let w = winner_take_all(&mut y, &[0.0, 1.0, 0.0, 2.0]);
        assert_eq!(w, Some(3));
        assert_eq!(y, vec![0.0, 0.0, 0.0, 1.0]);
    }
}
