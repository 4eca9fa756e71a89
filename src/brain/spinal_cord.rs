//! Spinal cord, Billard & Matarić (2000) §2: "composed of primary neural circuits made of motor neurons
//! (afferent to the muscles spindles and responsible for the muscle activation or inhibition) and
//! interneurons. The spinal circuits are built-in and encode extending and retracting arm primitives, as
//! well as rhythmic movements of legs and arms involved in locomotion, i.e., central pattern generators."
//!
//! # Circuits (both avatars have the same spinal cord)
//! * **Postural interneurons** (130, two per DOF, the same `+`/`−` code as TC and M1 cells): they hold
//!   the commanded posture — the balance each muscle pair must keep — until a new command arrives. This is
//!   where a posture's amplitude is held for the posture's duration: PM's activity is brief, the spinal
//!   hold is not. Commands come from M1 layer 2 (the imitator) or from the demonstration's motor program
//!   (the imitatee).
//! * **Motor neurons** (130, one per muscle; they live on the segment they actuate as
//!   [`MotorNeurons`](crate::body::MotorNeurons)): leaky integrators (time constant
//!   `motor_time_constant`) of the drive their pair's interneurons give them. The drive is the
//!   flexor/extensor activation whose equilibrium is the held angle with total `tone` (co-contraction),
//!   the inverse of the muscles' equilibrium-point model ([`crate::body::muscles::activations_for`]). The
//!   paper: "In order for a motor neuron to reach the maximum of its amplitude and hence to activate the
//!   muscle, it must receive an external excitation during a sufficiently long time delay."
//! * **Primitives**, each triggered by its command interneuron (M1 can "activate spinal cord neurons"):
//!   reaching in the two frontal directions (straight ahead, and 30° to the side) and retracting each arm,
//!   grasping and releasing with each hand — synergies that set the held posture of their joints — and
//!   open-loop **walking**, a half-centre central pattern generator (a Matsuoka oscillator: two mutually
//!   inhibiting neurons with adaptation) that swings hips, knees and arms in antiphase on top of the held
//!   posture until `stand` stops it.

use bevy::prelude::*;

use crate::body::muscles::{self};
use crate::body::skeleton::Skeleton;
use crate::body::{Avatar, BodyModel, MotorNeurons};
use crate::neural::Layers;
use crate::params::Params;
use crate::schedule::{TICK_SECONDS, TickSystems};

/// The spinal primitives, in the order of their command interneurons (and of M1's trigger neurons and
/// PM's innate nodes).
pub const PRIMITIVES: [&str; 12] = [
    "walk",
    "stand",
    "reach_forward_left",
    "reach_forward_right",
    "reach_outward_left",
    "reach_outward_right",
    "retract_left",
    "retract_right",
    "grasp_left",
    "grasp_right",
    "release_left",
    "release_right",
];

/// Index of a primitive by name.
pub fn primitive_index(name: &str) -> Option<usize> {
    PRIMITIVES.iter().position(|p| *p == name)
}

/// The joint targets (DOF name, degrees) a discrete primitive sets; `walk` has none (it is rhythmic),
/// `stand` returns the walking joints to rest.
pub fn synergy(primitive: &str) -> Vec<(String, f64)> {
    let (kind, side) = match primitive.rsplit_once('_') {
        Some((k, s)) if s == "left" || s == "right" => (k, s),
        _ => (primitive, ""),
    };
    let arm = |v: &[(&str, f64)]| -> Vec<(String, f64)> {
        v.iter().map(|(j, a)| (format!("{side}_{j}"), *a)).collect()
    };
    match kind {
        "reach_forward" => arm(&[
            ("shoulder.flexion", 90.0),
            ("shoulder.rotation", 0.0),
            ("shoulder.abduction", 0.0),
            ("elbow.flexion", 0.0),
        ]),
        "reach_outward" => arm(&[
            ("shoulder.flexion", 90.0),
            ("shoulder.rotation", 0.0),
            ("shoulder.abduction", 30.0),
            ("elbow.flexion", 0.0),
        ]),
        "retract" => arm(&[
            ("shoulder.flexion", 20.0),
            ("shoulder.rotation", 0.0),
            ("shoulder.abduction", 0.0),
            ("elbow.flexion", 110.0),
        ]),
        "grasp" | "release" => {
            let closed = kind == "grasp";
            let mut v = Vec::new();
            for finger in ["index", "middle", "ring", "little"] {
                for (j, a) in [(1, 70.0), (2, 90.0), (3, 60.0)] {
                    v.push((
                        format!("{side}_{finger}_{j}.flexion"),
                        if closed { a } else { 0.0 },
                    ));
                }
            }
            v.push((
                format!("{side}_thumb_1.flexion"),
                if closed { 45.0 } else { 0.0 },
            ));
            v.push((
                format!("{side}_thumb_2.flexion"),
                if closed { 60.0 } else { 0.0 },
            ));
            v
        }
        "stand" => ["left", "right"]
            .iter()
            .flat_map(|s| {
                [
                    format!("{s}_hip.flexion"),
                    format!("{s}_knee.flexion"),
                    format!("{s}_shoulder.flexion"),
                    format!("{s}_elbow.flexion"),
                ]
            })
            .map(|d| (d, 0.0))
            .collect(),
        _ => Vec::new(),
    }
}

/// A Matsuoka half-centre oscillator: `τ_r u̇_i = −u_i − β v_i − w y_j + s`, `τ_a v̇_i = −v_i + y_i`,
/// `y_i = max(0, u_i)`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct HalfCentre {
    pub u: [f64; 2],
    pub v: [f64; 2],
}

const CPG_TAU_R: f64 = 0.12;
const CPG_TAU_A: f64 = 0.24;
const CPG_BETA: f64 = 2.5;
const CPG_W: f64 = 2.0;
const CPG_TONIC: f64 = 1.0;
/// Amplitude of `y_0 − y_1` in the oscillator's limit cycle (measured), used to normalise the phase.
const CPG_AMPLITUDE: f64 = 0.35;

impl HalfCentre {
    /// A started oscillator (slightly asymmetric so it leaves the symmetric fixed point).
    pub fn started() -> Self {
        Self {
            u: [0.1, 0.0],
            v: [0.0, 0.0],
        }
    }

    /// Outputs y_0, y_1.
    pub fn outputs(&self) -> [f64; 2] {
        [self.u[0].max(0.0), self.u[1].max(0.0)]
    }

    /// One Euler step of `dt` (in substeps of 1 ms for accuracy).
    pub fn step(&mut self, dt: f64) {
        let n = (dt / 0.001).round().max(1.0) as usize;
        let h = dt / n as f64;
        for _ in 0..n {
            let y = self.outputs();
            for i in 0..2 {
                let du =
                    (-self.u[i] - CPG_BETA * self.v[i] - CPG_W * y[1 - i] + CPG_TONIC) / CPG_TAU_R;
                let dv = (-self.v[i] + y[i]) / CPG_TAU_A;
                self.u[i] += h * du;
                self.v[i] += h * dv;
            }
        }
    }

    /// The walking phase signal in about [−1, 1]: positive while the left leg swings forward.
    pub fn phase(&self) -> f64 {
        let y = self.outputs();
        ((y[0] - y[1]) / CPG_AMPLITUDE).clamp(-1.5, 1.5)
    }
}

/// Offsets (DOF name, degrees) the walking CPG adds for a phase signal.
pub fn walking_offsets(phase: f64) -> [(&'static str, f64); 8] {
    [
        ("left_hip.flexion", 25.0 * phase),
        ("right_hip.flexion", -25.0 * phase),
        ("left_knee.flexion", 35.0 * phase.max(0.0)),
        ("right_knee.flexion", 35.0 * (-phase).max(0.0)),
        ("left_shoulder.flexion", -20.0 * phase),
        ("right_shoulder.flexion", 20.0 * phase),
        ("left_elbow.flexion", 15.0),
        ("right_elbow.flexion", 15.0),
    ]
}

/// A motor neuron's next activity: exact update of a leaky integrator toward `drive` over one tick.
pub fn motor_neuron(activity: f64, drive: f64, time_constant: f64) -> f64 {
    let k = 1.0 - (-TICK_SECONDS / time_constant.max(1e-6)).exp();
    activity + (drive - activity) * k
}

/// An avatar's spinal cord: its interneuron layers and its CPG.
#[derive(Component, Debug, Clone)]
pub struct SpinalCord {
    /// Postural interneurons: two per DOF (`+`, `−`), holding the commanded posture.
    pub posture: Entity,
    /// One command interneuron per primitive ([`PRIMITIVES`]); an input > 0 triggers it.
    pub commands: Entity,
    /// The walking CPG's half-centre neurons.
    pub cpg: HalfCentre,
    /// The CPG runs.
    pub walking: bool,
}

/// Set a DOF's held posture (rad) in a posture vector (two cells per DOF, the TC code).
pub fn hold_angle(skeleton: &Skeleton, posture: &mut [f64], dof: usize, angle: f64) {
    let d = &skeleton.dofs[dof];
    let q = angle.clamp(d.min, d.max);
    let scale = crate::brain::temporal_cortex::CELL_SCALE;
    posture[2 * dof] = (q / scale).max(0.0);
    posture[2 * dof + 1] = (-q / scale).max(0.0);
}

/// Applies the spinal circuits of both avatars every tick.
pub struct SpinalCordPlugin;

impl Plugin for SpinalCordPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(
            Startup,
            (rest_motor_neurons, crate::body::update_kinematics).chain(),
        )
        .add_systems(FixedUpdate, run_spinal_cords.in_set(TickSystems::Spinal));
    }
}

/// Set a segment's motor neurons to their rest drive: each pair holding the rest angle with the tone.
pub fn rest_drive(model: &BodyModel, params: &Params, segment: usize, mn: &mut MotorNeurons) {
    let p = params.muscles();
    for (slot, &d) in model.skeleton.segments[segment].dofs.iter().enumerate() {
        let (f, e) = muscles::activations_for(&model.scales[d], &p, 0.0, params.tone);
        mn.flexor[slot] = f;
        mn.extensor[slot] = e;
    }
}

/// The rest state every avatar starts from (and every reproduction): the posture in which the rest drive
/// balances gravity, found by letting the body settle for two simulated seconds.
#[derive(Resource, Clone, Debug, PartialEq)]
pub struct RestState {
    pub angles: Vec<f64>,
}

impl RestState {
    /// Settle a body holding the rest drive.
    pub fn settle(model: &BodyModel, params: &Params) -> Self {
        let sk = &model.skeleton;
        let p = params.muscles();
        let drives: Vec<muscles::Drive> = (0..sk.dof_count())
            .map(|d| {
                let (f, e) = muscles::activations_for(&model.scales[d], &p, 0.0, params.tone);
                muscles::drive(&model.scales[d], &p, f, e)
            })
            .collect();
        let mut q = vec![0.0; sk.dof_count()];
        let mut w = vec![0.0; sk.dof_count()];
        let mut scratch = muscles::BodyScratch::default();
        for _ in 0..200 {
            muscles::step_body(
                sk,
                &model.scales,
                &p,
                &Default::default(),
                &drives,
                &mut q,
                &mut w,
                0.001,
                10,
                &mut scratch,
            );
        }
        Self { angles: q }
    }

    /// Put a segment's joint at rest.
    pub fn apply(&self, model: &BodyModel, segment: usize, joint: &mut crate::body::JointState) {
        *joint = crate::body::JointState::default();
        for (slot, &d) in model.skeleton.segments[segment].dofs.iter().enumerate() {
            joint.angle[slot] = self.angles[d];
        }
    }
}

/// At birth every motor neuron sits at its rest drive and every body in its settled rest posture, so
/// that nothing moves before a command.
pub fn rest_motor_neurons(
    mut commands: Commands,
    model: Res<BodyModel>,
    params: Res<Params>,
    mut segments: Query<(
        &crate::body::Segment,
        &mut MotorNeurons,
        &mut crate::body::JointState,
    )>,
) {
    let rest = RestState::settle(&model, &params);
    for (segment, mut mn, mut joint) in &mut segments {
        rest_drive(&model, &params, segment.index, &mut mn);
        rest.apply(&model, segment.index, &mut joint);
    }
    commands.insert_resource(rest);
}

#[derive(Default)]
struct SpinalScratch {
    posture: Vec<f64>,
    commands: Vec<f64>,
    targets: Vec<f64>,
}

/// Primitive triggers → synergies and CPG; held posture (+ CPG) → motor-neuron drive → motor neurons.
fn run_spinal_cords(
    model: Res<BodyModel>,
    params: Res<Params>,
    mut cords: Query<(&Avatar, &mut SpinalCord)>,
    mut motor: Query<&mut MotorNeurons>,
    mut layers: Layers,
    mut scratch: Local<SpinalScratch>,
) {
    let sk = &model.skeleton;
    let p = params.muscles();
    let s = &mut *scratch;
    for (avatar, mut cord) in &mut cords {
        layers.activities(cord.posture, &mut s.posture);
        layers.inputs(cord.commands, &mut s.commands);
        if s.posture.len() != 2 * sk.dof_count() {
            continue;
        }
        let mut changed = false;
        for (k, &x) in s.commands.iter().enumerate() {
            if x <= 0.0 {
                continue;
            }
            match PRIMITIVES[k] {
                "walk" => {
                    if !cord.walking {
                        cord.walking = true;
                        cord.cpg = HalfCentre::started();
                    }
                }
                name => {
                    if name == "stand" {
                        cord.walking = false;
                    }
                    for (dof, deg) in synergy(name) {
                        if let Some(d) = sk.dof_index(&dof) {
                            hold_angle(sk, &mut s.posture, d, deg.to_radians());
                            changed = true;
                        }
                    }
                }
            }
        }
        if changed {
            layers.set_activities(cord.posture, &s.posture);
        }
        let command_activity: Vec<f64> = (0..PRIMITIVES.len())
            .map(|k| match PRIMITIVES[k] {
                "walk" => f64::from(cord.walking),
                _ => s.commands.get(k).copied().unwrap_or(0.0).min(1.0),
            })
            .collect();
        layers.set_activities(cord.commands, &command_activity);
        layers.set_inputs(cord.commands, &vec![0.0; PRIMITIVES.len()]);

        // Held posture, plus the CPG's swing while walking.
        s.targets.clear();
        s.targets.extend(sk.dofs.iter().enumerate().map(|(d, dof)| {
            crate::brain::temporal_cortex::angle_of_cells(
                dof,
                s.posture[2 * d],
                s.posture[2 * d + 1],
            )
        }));
        if cord.walking {
            cord.cpg.step(TICK_SECONDS);
            for (dof, deg) in walking_offsets(cord.cpg.phase()) {
                if let Some(d) = sk.dof_index(dof) {
                    s.targets[d] += deg.to_radians();
                }
            }
        }
        for (i, seg) in sk.segments.iter().enumerate() {
            if seg.dofs.is_empty() {
                continue;
            }
            let Ok(mut mn) = motor.get_mut(avatar.segments[i]) else {
                continue;
            };
            for (slot, &d) in seg.dofs.iter().enumerate() {
                let target = s.targets[d].clamp(sk.dofs[d].min, sk.dofs[d].max);
                let (f, e) = muscles::activations_for(&model.scales[d], &p, target, params.tone);
                mn.flexor[slot] = motor_neuron(mn.flexor[slot], f, params.motor_time_constant);
                mn.extensor[slot] = motor_neuron(mn.extensor[slot], e, params.motor_time_constant);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cpg_oscillates_with_a_walking_period() {
        let mut cpg = HalfCentre::started();
        let mut phases = Vec::new();
        for _ in 0..600 {
            cpg.step(TICK_SECONDS);
            phases.push(cpg.phase());
        }
        // zero crossings upward after the transient
        let ups: Vec<usize> = (201..600)
            .filter(|&t| phases[t - 1] < 0.0 && phases[t] >= 0.0)
            .collect();
        assert!(ups.len() >= 3, "oscillates: {ups:?}");
        let period = (ups[ups.len() - 1] - ups[0]) as f64 / (ups.len() - 1) as f64 * TICK_SECONDS;
        assert!((0.6..1.6).contains(&period), "period {period} s");
        let peak = phases[200..].iter().cloned().fold(0.0, f64::max);
        assert!((0.7..1.5).contains(&peak), "normalised amplitude {peak}");
    }

    #[test]
    fn synergies_name_real_dofs() {
        let s = Skeleton::humanoid();
        for p in PRIMITIVES {
            for (dof, deg) in synergy(p) {
                let d = s.dof_index(&dof).unwrap_or_else(|| panic!("{p}: {dof}"));
                let r = deg.to_radians();
                assert!(r >= s.dofs[d].min && r <= s.dofs[d].max, "{dof} {deg}");
            }
        }
        assert_eq!(synergy("grasp_right").len(), 14);
        assert!(synergy("walk").is_empty());
    }

    #[test]
    fn held_angles_round_trip_through_the_cells() {
        let s = Skeleton::humanoid();
        let mut posture = vec![0.0; 130];
        for (name, deg) in [
            ("left_elbow.flexion", 75.0),
            ("right_hip.flexion", -20.0),
            ("waist.rotation", 10.0),
        ] {
            let d = s.dof_index(name).unwrap();
            hold_angle(&s, &mut posture, d, f64::to_radians(deg));
            let back = crate::brain::temporal_cortex::angle_of_cells(
                &s.dofs[d],
                posture[2 * d],
                posture[2 * d + 1],
            );
            assert!((back.to_degrees() - deg).abs() < 1e-9);
        }
    }

    #[test]
    fn motor_neurons_integrate_toward_their_drive() {
        let mut a = 0.0;
        for _ in 0..2 {
            a = motor_neuron(a, 1.0, 0.02);
        }
        // after one time constant (two 10 ms ticks at 20 ms): 1 − e^−1
        assert!((a - (1.0 - (-1.0f64).exp())).abs() < 1e-12);
    }
}
