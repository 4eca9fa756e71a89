//! Primary motor cortex (M1), Billard & Matarić (2000) §2: "The primary motor cortex (M1) contains a motor
//! map of the body. It is divided into two layers of three-neuron networks, each activating distinct
//! (extensor-flexor) muscle pairs. The first layer of neurons gets excited by the output of the visual
//! system (TC module) for the recognition of specific limb movements in the imitatee's behaviors. The
//! second layer of nodes gets activated by the outputs of the premotor area for activating a motor command
//! ordered by the drive module through the cerebellum and the premotor cortex." And: "M1 can also activate
//! spinal cord neurons."
//!
//! # The three-neuron network
//! One per DOF (per flexor/extensor pair) in each layer: a *flexion* and an *extension* principal neuron
//! and an inhibitory interneuron excited by both, which inhibits both by the same amount (reciprocal
//! inhibition): `inh = min(f, e)`, outputs `f − inh`, `e − inh`, each firing only above
//! [`FIRING_THRESHOLD`]. At most one principal neuron of a pair is active, so a pair codes one signed
//! angle — the same `+`/`−` code as the TC cells and the spinal postural interneurons.
//!
//! * Layer 1 (recognition) is excited by TC's two cells of its DOF; its principal neurons are the *M1
//!   cells* PM learns from.
//! * Layer 2 (command) is excited by PM's readout; when a learned PM posture is active it commands the
//!   spinal postural interneurons (the whole posture — to move to by when the cerebellum says it is due,
//!   else at once), and its trigger neurons — one per spinal primitive
//!   — fire the spinal circuits that innate PM nodes are wired to.

use bevy::prelude::*;

use super::premotor::PremotorReadout;
use super::temporal_cortex::{RecognizeSystems, TemporalCortex};
use crate::body::spinal_cord::SpinalCord;
use crate::body::{Avatars, BodyModel};
use crate::neural::Layers;
use crate::schedule::TickSystems;

/// Principal neurons fire only above this (0.01 × 180° ≈ 2°): the sag of a joint under gravity is not a
/// movement worth learning.
pub const FIRING_THRESHOLD: f64 = 0.01;

/// One three-neuron network: inputs (flexion, extension) → (flexion, extension, inhibitory).
pub fn reciprocal(flexion: f64, extension: f64) -> [f64; 3] {
    let inhibition = flexion.min(extension).max(0.0);
    let fire = |v: f64| if v >= FIRING_THRESHOLD { v } else { 0.0 };
    [
        fire(flexion - inhibition),
        fire(extension - inhibition),
        inhibition,
    ]
}

/// Neuron names of one layer: `left_elbow.flexion/flexion`, `…/extension`, `…/inhibitory`.
pub fn layer_names(skeleton: &crate::body::skeleton::Skeleton) -> Vec<String> {
    skeleton
        .dofs
        .iter()
        .flat_map(|d| ["flexion", "extension", "inhibitory"].map(|k| format!("{}/{k}", d.name)))
        .collect()
}

/// Run every trio of a layer: `cells` (two per DOF) → `layer` (three per DOF).
pub fn run_layer(cells: &[f64], layer: &mut Vec<f64>) {
    debug_assert!(cells.len().is_multiple_of(2), "two cells per DOF");
    layer.clear();
    layer.resize(cells.len() / 2 * 3, 0.0);
    for (trio, pair) in layer.chunks_exact_mut(3).zip(cells.chunks_exact(2)) {
        trio.copy_from_slice(&reciprocal(pair[0], pair[1]));
    }
}

/// The principal neurons of a layer (two per DOF, the M1 cells).
pub fn principal(layer: &[f64], cells: &mut Vec<f64>) {
    cells.clear();
    for trio in layer.chunks(3) {
        cells.push(trio[0]);
        cells.push(trio[1]);
    }
}

/// M1's layers.
#[derive(Component, Debug, Clone)]
pub struct MotorCortex {
    /// Recognition layer (three per DOF), excited by TC.
    pub layer1: Entity,
    /// Command layer (three per DOF), excited by PM.
    pub layer2: Entity,
    /// One trigger neuron per spinal primitive.
    pub triggers: Entity,
    /// Layer 2 carries a posture command this tick (a learned PM posture is active).
    pub commanding: bool,
}

/// Layer 1 from TC every tick; layer 2 to the spinal cord when PM commands.
pub struct MotorCortexPlugin;

impl Plugin for MotorCortexPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(
            FixedUpdate,
            (
                recognize_layer1
                    .in_set(TickSystems::Recognize)
                    .in_set(RecognizeSystems::MotorCortex),
                // (CommandSystems lie inside TickSystems::Command)
                command_layer2.in_set(super::CommandSystems::MotorCortex),
            ),
        );
    }
}

fn recognize_layer1(
    tc: Query<Entity, With<TemporalCortex>>,
    m1: Query<&MotorCortex>,
    mut layers: Layers,
    mut scratch: Local<(Vec<f64>, Vec<f64>)>,
) {
    let (Ok(tc), Ok(m1)) = (tc.single(), m1.single()) else {
        return;
    };
    let (cells, layer) = &mut *scratch;
    layers.activities(tc, cells);
    run_layer(cells, layer);
    layers.set_activities(m1.layer1, layer);
}

/// Layer 2: PM's readout through the trios (M1 lays it out, three neurons per DOF); when PM commands a
/// posture, the imitator's spinal postural interneurons take it and the trigger neurons fire their
/// primitive.
#[allow(clippy::too_many_arguments)]
fn command_layer2(
    model: Res<BodyModel>,
    avatars: Option<Res<Avatars>>,
    mut m1: Query<&mut MotorCortex>,
    pm: Query<&PremotorReadout>,
    mut cords: Query<&mut SpinalCord>,
    mut layers: Layers,
    mut scratch: Local<crate::neural::ScratchBuffers>,
) {
    let (Ok(mut m1), Ok(readout)) = (m1.single_mut(), pm.single()) else {
        return;
    };
    let dofs = model.skeleton.dof_count();
    let (inputs, layer, cells, drives) = &mut *scratch;
    m1.commanding = readout.commanding;
    drives.clear();
    if readout.commanding {
        drives.extend_from_slice(&readout.cells);
    }
    drives.resize(2 * dofs, 0.0);
    // the layer's inputs: the two principal drives of each trio (its interneuron has none)
    inputs.clear();
    inputs.extend(drives.chunks(2).flat_map(|p| [p[0], p[1], 0.0]));
    layers.set_inputs(m1.layer2, inputs);
    run_layer(drives, layer);
    layers.set_activities(m1.layer2, layer);
    layers.set_inputs(m1.triggers, &readout.triggers);
    layers.set_activities(m1.triggers, &readout.triggers);
    let Some(mut cord) = avatars.and_then(|a| cords.get_mut(a.imitator).ok()) else {
        return;
    };
    if m1.commanding {
        principal(layer, cells);
        match readout.arrival {
            // a posture due later: the spinal cord moves there, arriving when it is due
            Some(ticks) => cord.move_to(cells, ticks),
            None => {
                cord.goal.clear();
                layers.set_activities(cord.posture, cells);
            }
        }
    }
    if readout.triggers.iter().any(|&t| t > 0.0) {
        layers.set_inputs(cord.commands, &readout.triggers);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reciprocal_inhibition_keeps_the_net_direction() {
        assert_eq!(reciprocal(0.7, 0.0), [0.7, 0.0, 0.0]);
        assert_eq!(reciprocal(0.0, 0.4), [0.0, 0.4, 0.0]);
        let [f, e, i] = reciprocal(0.7, 0.2);
        assert!((f - 0.5).abs() < 1e-12 && e == 0.0 && (i - 0.2).abs() < 1e-12);
    }

    #[test]
    fn principal_cells_round_trip() {
        let cells = vec![0.3, 0.0, 0.0, 0.8];
        let mut layer = Vec::new();
        run_layer(&cells, &mut layer);
        assert_eq!(layer.len(), 6);
        let mut back = Vec::new();
        principal(&layer, &mut back);
        assert_eq!(back, cells);
    }
}
