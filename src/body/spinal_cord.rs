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
//!   A command is either a posture to hold at once or a posture to **move to** by a given tick
//!   ([`SpinalCord::move_to`]): then the held angle ramps straight there, arriving when due
//!   ([`approach`]), and the equilibrium the muscles are driven to leads it by the joint's own lag
//!   ([`lead`]), so the joint follows the ramp rather than trailing it — segments are replayed at their
//!   demonstrated speed.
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
//!   posture until `stand` stops it (the tables and the oscillator: [`super::primitives`]). While M1
//!   commands a learned posture with its arrival, a synergy moves no joint: that posture holds the whole
//!   body (a replay that reaches a recognised reach again, with the arm already there, would otherwise be
//!   yanked to the synergy's angles for a tick, and the approach back read as a fast movement).
//!
//! A cord whose motor neurons have settled on their drive (the last tick changed none, toward the same
//! targets under the same parameters) is not run again until its targets or parameters change or
//! something else writes one of its neurons: the tick would change nothing.
//!
//! The spinal cord lives with the body, not the brain: both avatars have one — the imitatee's motor
//! program drives its own, the imitator's M1 drives its — so the demonstration and the imitator's brain
//! command it from either side without reaching into each other.

use bevy::prelude::*;

use super::muscles::{self};
use super::pose::hold_angle;
use super::primitives::{HalfCentre, PRIMITIVES, synergy, walking_offsets};
use super::{Avatar, BodyModel, MotorNeurons};
use crate::neural::{Layers, spawn_layer};
use crate::params::Params;
use crate::plan::{Drive, Phase};
use crate::schedule::{TICK_SECONDS, TickSystems};
use crate::scope::SceneScoped;

/// A motor neuron's next activity: exact update of a leaky integrator toward `drive` over one tick.
pub fn motor_neuron(activity: f64, drive: f64, time_constant: f64) -> f64 {
    toward(activity, drive, tick_share(time_constant))
}

/// The share of the way to its drive a leaky integrator of `time_constant` (s) goes in one tick,
/// `1 − e^(−Δt/τ)`: the same for every motor neuron, so computed once per tick.
pub fn tick_share(time_constant: f64) -> f64 {
    1.0 - (-TICK_SECONDS / time_constant.max(1e-6)).exp()
}

/// [`motor_neuron`] with its [`tick_share`] `k`.
fn toward(activity: f64, drive: f64, k: f64) -> f64 {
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
    /// A posture to move to (cells, empty: none), and the ticks until it is due.
    pub goal: Vec<f64>,
    pub arrival: f64,
}

impl SpinalCord {
    /// Move the held posture to `cells` so as to arrive in `ticks` ticks.
    pub fn move_to(&mut self, cells: &[f64], ticks: f64) {
        self.goal.clear();
        self.goal.extend_from_slice(cells);
        self.arrival = ticks.max(0.0);
    }
}

/// One tick of a held angle moving to `goal` due in `arrival` ticks: the straight move that arrives
/// then (`(goal − held)/(arrival + 1)` this tick).
pub fn approach(held: f64, goal: f64, arrival: f64) -> f64 {
    held + (goal - held) / (arrival.max(0.0) + 1.0)
}

/// The equilibrium that makes a joint follow a held angle moving at `velocity` (rad/s): ahead of it by
/// the joint's own lag, `B/K·velocity` — the velocity term of the inverse of `I·θ̈ = K(θ_eq − θ) − B·θ̇`
/// (its acceleration and gravity terms are left out: measured on recorded human motion they add
/// nothing the measures see, and an acceleration term would kick at every change of segment).
pub fn lead(held: f64, velocity: f64, drive: &muscles::Drive) -> f64 {
    if drive.stiffness > 0.0 {
        held + drive.damping / drive.stiffness * velocity
    } else {
        held
    }
}

/// Applies the spinal circuits of both avatars every tick, and starts them from rest at every new
/// reproduction.
pub struct SpinalCordPlugin;

impl Plugin for SpinalCordPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(FixedUpdate, rest_for_new_trial.in_set(TickSystems::Trial))
            .add_systems(FixedUpdate, run_spinal_cords.in_set(TickSystems::Spinal));
    }
}

/// Give each avatar its spinal cord: the postural interneurons (two per DOF) and one command interneuron
/// per primitive.
pub fn spawn_spinal_cords(world: &mut World) {
    let model = world.resource::<BodyModel>().clone();
    let sk = &model.skeleton;
    let avatars: Vec<Entity> = world
        .query_filtered::<Entity, With<Avatar>>()
        .iter(world)
        .collect();
    let mut commands = world.commands();
    for avatar in avatars {
        let posture = spawn_layer(
            &mut commands,
            "spinal_posture",
            sk.dofs
                .iter()
                .flat_map(|d| [format!("{}+", d.name), format!("{}-", d.name)]),
        );
        let primitives = spawn_layer(
            &mut commands,
            "spinal_commands",
            PRIMITIVES.iter().map(|p| format!("command_{p}")),
        );
        commands.entity(posture).insert(SceneScoped);
        commands.entity(primitives).insert(SceneScoped);
        commands.entity(avatar).insert(SpinalCord {
            posture,
            commands: primitives,
            cpg: HalfCentre::default(),
            walking: false,
            goal: Vec::new(),
            arrival: 0.0,
        });
    }
    world.flush();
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
                None,
            );
        }
        Self { angles: q }
    }

    /// Put a segment's joint at rest.
    pub fn apply(&self, model: &BodyModel, segment: usize, joint: &mut super::JointState) {
        *joint = super::JointState::default();
        for (slot, &d) in model.skeleton.segments[segment].dofs.iter().enumerate() {
            joint.angle[slot] = self.angles[d];
        }
    }
}

/// At birth every motor neuron sits at its rest drive and every body in its settled rest posture (and
/// its segments' world poses follow), so that nothing moves before a command.
pub fn rest_avatars(world: &mut World) {
    let model = world.resource::<BodyModel>().clone();
    let params = world.resource::<Params>().clone();
    let rest = RestState::settle(&model, &params);
    let mut segments =
        world.query::<(&super::Segment, &mut MotorNeurons, &mut super::JointState)>();
    for (segment, mut mn, mut joint) in segments.iter_mut(world) {
        rest_drive(&model, &params, segment.index, &mut mn);
        rest.apply(&model, segment.index, &mut joint);
    }
    world.insert_resource(rest);
    super::pose_avatars(world);
}

/// Every trial starts from the canonical rest state — the settled rest posture with no velocity, spinal
/// cords holding rest, motor neurons at their rest drive: each observed repetition of the imitatee (so
/// that every repetition shows the same movement, from rest), and both avatars at a reproduction (so that
/// what the imitator does depends only on what it learned: a reproduction from a saved network is then
/// bit-identical to the one that followed the observation).
#[allow(clippy::type_complexity, clippy::too_many_arguments)]
fn rest_for_new_trial(
    drive: Res<Drive>,
    model: Res<BodyModel>,
    params: Res<Params>,
    avatars: Option<Res<super::Avatars>>,
    mut cords: Query<(&Avatar, &mut SpinalCord)>,
    avatar_q: Query<&Avatar>,
    mut segments: Query<(
        &super::Segment,
        &mut super::JointState,
        &mut MotorNeurons,
        &mut super::SegmentPose,
    )>,
    rest: Option<Res<RestState>>,
    mut layers: Layers,
) {
    let roles: &[super::Role] = match (drive.new_trial, drive.phase) {
        (true, Phase::Reproduce | Phase::Recognize) => {
            &[super::Role::Imitatee, super::Role::Imitator]
        }
        (true, Phase::Observe) => &[super::Role::Imitatee],
        _ => return,
    };
    let Some(avatars) = avatars else { return };
    for (avatar, mut cord) in &mut cords {
        if !roles.contains(&avatar.role) {
            continue;
        }
        let n = layers.len(cord.posture);
        layers.set_activities(cord.posture, &vec![0.0; n]);
        let m = layers.len(cord.commands);
        layers.set_activities(cord.commands, &vec![0.0; m]);
        layers.set_inputs(cord.commands, &vec![0.0; m]);
        cord.walking = false;
        cord.cpg = HalfCentre::default();
        cord.goal.clear();
    }
    for &role in roles {
        let Ok(avatar) = avatar_q.get(avatars.get(role)) else {
            continue;
        };
        // the segments' world poses follow at once: what is seen this tick is the rest posture
        let pose = rest
            .as_ref()
            .map(|r| super::kinematics::forward(&model.skeleton, &avatar.placement, &r.angles));
        for &e in &avatar.segments {
            if let Ok((segment, mut joint, mut mn, mut world)) = segments.get_mut(e) {
                if let (Some(rest), Some(pose)) = (rest.as_ref(), pose.as_ref()) {
                    rest.apply(&model, segment.index, &mut joint);
                    *world = super::SegmentPose {
                        origin: pose.origin[segment.index],
                        rotation: pose.rotation[segment.index],
                    };
                }
                rest_drive(&model, &params, segment.index, &mut mn);
            }
        }
    }
}

#[derive(Default)]
struct SpinalScratch {
    posture: Vec<f64>,
    commands: Vec<f64>,
    targets: Vec<f64>,
    settled: Vec<(Entity, Settled)>,
}

/// An avatar's motor neurons at rest: the last tick drove them to `targets` (bit for bit) under
/// `key` and changed none of them (each leaky integrator has reached the value that one more tick
/// toward its drive leaves the same, in floating point). The same targets under the same parameters
/// then change none again, so the tick is skipped — unless something else wrote a neuron since.
#[derive(Default)]
struct Settled {
    targets: Vec<u64>,
    key: Option<SettledKey>,
}

#[derive(Clone, Copy, PartialEq)]
struct SettledKey {
    muscles: muscles::MuscleParams,
    tone: u64,
    share: u64,
}

impl Settled {
    fn holds(&self, key: SettledKey, targets: &[f64]) -> bool {
        self.key == Some(key)
            && self.targets.len() == targets.len()
            && self
                .targets
                .iter()
                .zip(targets)
                .all(|(&a, b)| a == b.to_bits())
    }
}

/// Primitive triggers → synergies and CPG; held posture (+ CPG) → motor-neuron drive → motor neurons.
fn run_spinal_cords(
    model: Res<BodyModel>,
    params: Res<Params>,
    mut cords: Query<(Entity, &mut SpinalCord), With<Avatar>>,
    mut motor: Query<(&super::Segment, &mut MotorNeurons)>,
    mut layers: Layers,
    mut scratch: Local<SpinalScratch>,
) {
    let sk = &model.skeleton;
    let p = params.muscles();
    let share = tick_share(params.motor_time_constant);
    let s = &mut *scratch;
    let key = SettledKey {
        muscles: p,
        tone: params.tone.to_bits(),
        share: share.to_bits(),
    };
    if model.is_changed() {
        s.settled.clear();
    }
    // (the avatars of a scene no longer loaded)
    s.settled.retain(|(e, _)| cords.contains(*e));
    for (avatar, mut cord) in &mut cords {
        layers.activities(cord.posture, &mut s.posture);
        layers.inputs(cord.commands, &mut s.commands);
        if s.posture.len() != 2 * sk.dof_count() {
            continue;
        }
        let mut changed = false;
        // a learned posture is commanded, due in `cord.arrival` ticks
        let approaching = cord.goal.len() == s.posture.len();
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
                    // a learned posture commanded with its arrival holds the whole body itself: the
                    // synergy's angles would yank the held angles off the approach for a tick
                    if approaching {
                        continue;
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

        // Held posture (moving toward its goal, led by the joints' lag), plus the CPG's swing while
        // walking.
        s.targets.clear();
        s.targets.extend(sk.dofs.iter().enumerate().map(|(d, dof)| {
            super::pose::angle_of_cells(dof, s.posture[2 * d], s.posture[2 * d + 1])
        }));
        if approaching {
            for (d, dof) in sk.dofs.iter().enumerate() {
                let goal = super::pose::angle_of_cells(dof, cord.goal[2 * d], cord.goal[2 * d + 1]);
                let held = approach(s.targets[d], goal, cord.arrival);
                let velocity = (held - s.targets[d]) / TICK_SECONDS;
                hold_angle(sk, &mut s.posture, d, held);
                let (f, e) = muscles::activations_for(&model.scales[d], &p, held, params.tone);
                s.targets[d] = lead(held, velocity, &muscles::drive(&model.scales[d], &p, f, e));
            }
            cord.arrival = (cord.arrival - 1.0).max(0.0);
            layers.set_activities(cord.posture, &s.posture);
        }
        if cord.walking {
            cord.cpg.step(TICK_SECONDS);
            for (dof, deg) in walking_offsets(cord.cpg.phase()) {
                if let Some(d) = sk.dof_index(dof) {
                    s.targets[d] += deg.to_radians();
                }
            }
        }
        let k = match s.settled.iter().position(|(e, _)| *e == avatar) {
            Some(k) => k,
            None => {
                s.settled.push((avatar, Settled::default()));
                s.settled.len() - 1
            }
        };
        let settled = &mut s.settled[k].1;
        // (a neuron written by anything else since this system last ran reads as changed)
        if settled.holds(key, &s.targets)
            && !motor
                .iter_mut()
                .any(|(segment, mn)| segment.avatar == avatar && mn.is_changed())
        {
            continue;
        }
        let mut wrote = false;
        for (segment, mut mn) in &mut motor {
            for (slot, &d) in segment.dofs_of(sk, avatar).iter().enumerate() {
                let target = s.targets[d].clamp(sk.dofs[d].min, sk.dofs[d].max);
                let (f, e) = muscles::activations_for(&model.scales[d], &p, target, params.tone);
                let (f, e) = (
                    toward(mn.flexor[slot], f, share),
                    toward(mn.extensor[slot], e, share),
                );
                // written only when it changes (settled, a neuron stays the same bit for bit), so
                // that the muscles see which drives to recompute
                if f.to_bits() != mn.flexor[slot].to_bits()
                    || e.to_bits() != mn.extensor[slot].to_bits()
                {
                    mn.flexor[slot] = f;
                    mn.extensor[slot] = e;
                    wrote = true;
                }
            }
        }
        settled.key = (!wrote).then_some(key);
        settled.targets.clear();
        settled
            .targets
            .extend(s.targets.iter().map(|t| t.to_bits()));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
