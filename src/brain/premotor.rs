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
//!   reports, PM looks for the node that already is this posture. First the node the current
//!   cerebellar unit already leads to — the same moment of the same movement in another repetition —
//!   if every cell agrees within [`SAME_OCCURRENCE`] (10°: repetitions differ by their noise); then any
//!   learned node whose every cell agrees within [`SAME_POSTURE`] (2.5°: a posture shared by two
//!   movements, or recurring within one, reuses its node, while a neighbouring one — 75° after 80° —
//!   gets its own, so learning a new movement never moves an old one's posture); then an innate node, by
//!   DRAMA's own retrieval rule (eq. 2's A, `|y_m − τ| < ε·τ` on the cells of at least
//!   [`SIGNIFICANT`] amplitude, links passing eq. 2's B). The node found is driven again — w grows and
//!   τ becomes the mean amplitude. Otherwise a free node is recruited; if the pool ([`CAPACITY`]) is
//!   full, the posture is refused and counted. Innate nodes with no significant link (`stand`) are never
//!   recognised.
//! * **Amplitude readout** (retrieval saturates activity at 1, so amplitude cannot ride on activity): M1
//!   layer 2 reads each cell's amplitude from the learned τ of a node's `node → m` links,
//!   `amplitude = y_node/τ`. While replaying, the node read is the one the active cerebellar unit leads
//!   to next, with the ticks until it is due ([`PremotorReadout::arrival`], from the cerebellum's
//!   learned delay): M1 commands the spinal cord to move there and arrive on time. Without a cerebellar
//!   lead it is the active nodes (confidence-weighted over links passing eq. 2's B), held at once. A cell
//!   with no link is at rest, so a learned node commands a whole posture.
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

/// Largest number of PM nodes (innate included): a new posture beyond it is refused (counted in
/// [`Premotor::refused`]), never merged into another.
pub const CAPACITY: usize = 4096;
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
            adaptive: false,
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
    /// The posture is the one the cerebellum leads to next, due in this many ticks (None: now).
    pub arrival: Option<f64>,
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
    /// New postures refused because the pool was full.
    pub refused: u32,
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
        refused: 0,
    }
}

/// Two postures are the same when every cell agrees within this (2.5° on the cells' scale): a posture
/// shared by two movements, or recurring within one, reuses its node; a neighbouring one gets its own.
pub const SAME_POSTURE: f64 = 2.5 / 180.0;

/// The node that *is* this posture, if any (see the module doc): a learned node whose every cell agrees
/// within [`SAME_POSTURE`] (links weaker than max/θ — eq. 2's B — do not count); an innate node whose
/// cells agree by DRAMA's window where both are at least [`SIGNIFICANT`] (eq. 2's A,
/// `|y − τ| < ε·τ`) and within half of [`SIGNIFICANT`] elsewhere — the primitives are postures
/// learning builds on, recognised with the network's tolerance. Among such nodes, the one with most
/// matching cells.
pub fn recognize(pm: &Premotor, cells: &[f64], epsilon: f64, theta: f64) -> Option<usize> {
    let mut best: Option<(usize, usize)> = None;
    let mut stored = vec![0.0; cells.len()];
    for node in 0..pm.m1.up.units() {
        let links = pm.m1.up.incoming(node);
        let max = links.iter().map(|l| l.weight).fold(0.0, f64::max);
        let learned = pm.kinds[node] == NodeKind::Learned;
        if !learned && !links.iter().any(|l| l.tau >= SIGNIFICANT) {
            continue;
        }
        stored.iter_mut().for_each(|v| *v = 0.0);
        for l in links.iter().filter(|l| l.weight >= max / theta) {
            stored[l.from] = l.tau;
        }
        let mut window_matches = 0usize;
        let agrees = cells.iter().zip(&stored).all(|(&c, &s)| {
            if learned {
                window_matches += usize::from(s > 0.0 && c > 0.0);
                (c - s).abs() <= SAME_POSTURE
            } else if s >= SIGNIFICANT && c >= SIGNIFICANT {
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

/// The largest difference between a node's stored posture and `cells` (on the cells' scale).
pub fn distance(pm: &Premotor, node: usize, cells: &[f64]) -> f64 {
    let mut stored = vec![0.0; cells.len()];
    for l in pm.m1.up.incoming(node) {
        if l.from < stored.len() {
            stored[l.from] = l.tau;
        }
    }
    stored
        .iter()
        .zip(cells)
        .map(|(s, c)| (s - c).abs())
        .fold(0.0, f64::max)
}

/// The largest difference of two nodes' postures over the M1 cells (a cell a node has no link to is
/// at rest, 0).
pub fn node_distance(pm: &Premotor, a: usize, b: usize) -> f64 {
    let cells = pm.m1.down.units();
    let stored = |node: usize| {
        let mut v = vec![0.0; cells];
        for l in pm.m1.up.incoming(node) {
            if l.from < cells {
                v[l.from] = l.tau;
            }
        }
        v
    };
    distance(pm, a, &stored(b))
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

/// Two observations of the same moment of a movement (one cerebellar unit, in another repetition) are
/// the same posture when every cell agrees within this (10°): noise differs between repetitions.
pub const SAME_OCCURRENCE: f64 = 10.0 / 180.0;

/// Recruit a node for a posture: the node already learned for this moment of the movement (one of
/// `occurrence`, the nodes the current cerebellar unit leads to) if it agrees within
/// [`SAME_OCCURRENCE`], else the recognised one, a free one, or (pool full) the nearest. ε and θ are the
/// network's.
pub fn recruit(
    commands: &mut Commands,
    pm_entity: Entity,
    network: &mut DramaNetwork,
    pm: &mut Premotor,
    cells: &[f64],
    occurrence: &[usize],
) -> (usize, Option<Entity>) {
    let (epsilon, theta) = (network.params.epsilon, network.params.theta);
    let own = occurrence
        .iter()
        .map(|&n| (n, distance(pm, n, cells)))
        .filter(|&(_, d)| d <= SAME_OCCURRENCE)
        .min_by(|a, b| a.1.total_cmp(&b.1));
    if let Some((node, _)) = own {
        return (node, None);
    }
    if let Some(node) = recognize(pm, cells, epsilon, theta) {
        return (node, None);
    }
    if pm.kinds.len() >= CAPACITY {
        pm.refused += 1;
        return (usize::MAX, None);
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
        // the nodes this moment of the movement already leads to (learned in earlier repetitions)
        let occurrence: Vec<usize> = cb
            .current
            .map(|unit| {
                (0..cb.pm.up.units())
                    .filter(|&n| cb.pm.up.get(unit, n).is_some())
                    .collect()
            })
            .unwrap_or_default();
        let (node, spawned) = recruit(
            &mut commands,
            pm_e,
            &mut network,
            &mut pm,
            cells_v,
            &occurrence,
        );
        if node < pm.kinds.len() {
            x.resize(pm.kinds.len(), 0.0);
            x[node] = 1.0;
            if let Some(e) = spawned {
                commands.entity(e).insert(Input(1.0));
            }
            pm.posture_event = Some(node);
            network.learning_gate = true;
        }
    } else if drive.motor_output() {
        // the cerebellum recalls postures through its projection, by its own window and threshold
        layers.activities(cb_e, cb_y);
        for (p, xp) in x.iter_mut().enumerate() {
            *xp = crate::drama::kernel::retrieval_sum(cb.pm.up.incoming(p), cb_y, &cb_net.params);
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

/// PM's readout while the drive lets the imitator move: the posture the cerebellum leads to next and
/// when it is due (the current cerebellar unit's link to its PM node: what the imitator moves toward,
/// so that it arrives when the node fires), else the posture the active node commands; and the
/// primitives its innate nodes trigger.
fn premotor_readout(
    drive: Res<super::drive::Drive>,
    mut pm_q: Query<(Entity, &DramaNetwork, &Premotor, &mut PremotorReadout)>,
    cb_q: CbQuery,
    layers: crate::neural::LayersRead,
    mut one: Local<Vec<f64>>,
) {
    let Ok((pm_e, network, pm, mut out)) = pm_q.single_mut() else {
        return;
    };
    let out = &mut *out;
    let y = layers.activities(pm_e);
    out.commanding = false;
    out.arrival = None;
    out.cells.clear();
    out.triggers.clear();
    out.triggers.resize(PRIMITIVES.len(), 0.0);
    if drive.motor_output() {
        let next = cb_q.single().ok().and_then(|(cb_e, cb_net, cb)| {
            let unit = cb.current?;
            let y_unit = layers.activities(cb_e).get(unit).copied()?;
            super::cerebellum::next_posture(&cb.pm, unit, y_unit, &cb_net.params)
        });
        match next.filter(|&(node, _)| node < pm.kinds.len() && commands_posture(pm, node)) {
            Some((node, ticks)) => {
                one.clear();
                one.resize(pm.kinds.len(), 0.0);
                one[node] = 1.0;
                out.commanding = readout(pm, &one, network.params.theta, &mut out.cells);
                out.arrival = Some(ticks);
            }
            None => out.commanding = readout(pm, &y, network.params.theta, &mut out.cells),
        }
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
