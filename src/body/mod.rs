//! The avatars (Billard & Matarić 2000 §3.1): two identical 65-DOF humanoids, the imitatee and the imitator,
//! "both avatars have the same dynamics", supported at the hips, with "two muscles (flexor and extensor)
//! for each DOF" and gravity as the external force.
//!
//! Each segment is an entity in a parent/child hierarchy (`ChildOf`) carrying its joint's DOF state
//! ([`JointState`]), its motor neurons' activation ([`MotorNeurons`], written by the spinal cord), its
//! muscles' spring-damper drive ([`MuscleDrives`]) and its world pose ([`SegmentPose`]). The systems are
//! thin adapters over the pure kernels in [`skeleton`], [`kinematics`] and [`muscles`]:
//! muscles (once per tick) → dynamics ([`SUBSTEPS`] semi-implicit substeps of 1 ms) → kinematics. A body
//! at rest ([`Stillness`]) is not integrated, and a body whose angles did not change keeps its pose.

pub mod ik;
pub mod kinematics;
pub mod muscles;
pub mod pose;
pub mod primitives;
pub mod skeleton;
pub mod spinal_cord;

use std::sync::Arc;

use bevy::prelude::*;
use nalgebra::{Matrix3, Vector3};

use crate::params::Params;
use crate::schedule::{SUBSTEPS, TICK_SECONDS, TickSystems};
use crate::scope::SceneScoped;
use kinematics::{Placement, Pose};
use muscles::{BodyScratch, DofScale, Drive};
use skeleton::Skeleton;

/// The body description shared by both avatars, and the per-DOF muscle scales derived from it.
#[derive(Resource, Clone, Debug)]
pub struct BodyModel {
    pub skeleton: Arc<Skeleton>,
    pub scales: Arc<Vec<DofScale>>,
}

impl Default for BodyModel {
    fn default() -> Self {
        let skeleton = Skeleton::humanoid();
        let scales = DofScale::for_skeleton(&skeleton);
        Self {
            skeleton: Arc::new(skeleton),
            scales: Arc::new(scales),
        }
    }
}

/// Which avatar.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Role {
    /// The demonstrator.
    Imitatee,
    /// The learner.
    Imitator,
}

impl Role {
    pub fn name(self) -> &'static str {
        match self {
            Role::Imitatee => "imitatee",
            Role::Imitator => "imitator",
        }
    }
}

/// An avatar's root entity.
#[derive(Component, Debug, Clone)]
#[require(Stillness)]
pub struct Avatar {
    pub role: Role,
    pub placement: Placement,
    /// Segment entities in skeleton order.
    pub segments: Vec<Entity>,
}

/// An avatar whose joints are set directly (a recorded demonstration plays on it): the dynamics leave
/// it alone.
#[derive(Component, Debug, Clone, Copy, Default)]
pub struct Kinematic;

/// A segment of an avatar, at `index` in the skeleton.
#[derive(Component, Debug, Clone, Copy)]
pub struct Segment {
    pub avatar: Entity,
    pub index: usize,
}

impl Segment {
    /// The skeleton's DOF this segment's joint moves, in slot order, if it is one of `avatar`'s
    /// (none otherwise): what a pass over every avatar's segments reads for one avatar.
    pub fn dofs_of<'a>(&self, skeleton: &'a Skeleton, avatar: Entity) -> &'a [usize] {
        if self.avatar != avatar {
            return &[];
        }
        skeleton
            .segments
            .get(self.index)
            .map_or(&[], |seg| &seg.dofs)
    }
}

/// Angles (rad) and angular velocities (rad/s) of the segment's joint DOF, in rotation order (unused
/// slots stay 0).
#[derive(Component, Debug, Clone, Copy, Default, PartialEq)]
pub struct JointState {
    pub angle: [f64; 3],
    pub velocity: [f64; 3],
}

/// Activation ∈ [0, 1] of the flexor and extensor motor neurons of each of the joint's DOF.
#[derive(Component, Debug, Clone, Copy, Default, PartialEq)]
pub struct MotorNeurons {
    pub flexor: [f64; 3],
    pub extensor: [f64; 3],
}

/// The spring-damper drive of each DOF's muscle pair this tick.
#[derive(Component, Debug, Clone, Copy, Default, PartialEq)]
pub struct MuscleDrives(pub [Drive; 3]);

/// World pose of the segment (its joint centre and frame), updated every tick.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct SegmentPose {
    pub origin: Vector3<f64>,
    pub rotation: Matrix3<f64>,
}

/// Distance of each avatar's pelvis from the world origin along x (the imitatee at −x, the imitator at +x).
pub const AVATAR_SPACING: f64 = 0.9;

/// The two avatars' root entities.
#[derive(Resource, Debug, Clone, Copy)]
pub struct Avatars {
    pub imitatee: Entity,
    pub imitator: Entity,
}

impl Avatars {
    pub fn get(&self, role: Role) -> Entity {
        match role {
            Role::Imitatee => self.imitatee,
            Role::Imitator => self.imitator,
        }
    }
}

/// Runs both avatars' muscles, dynamics and kinematics every tick (the avatars are spawned by
/// [`spawn_avatars`], which a scene's installation calls).
pub struct BodyPlugin;

impl Plugin for BodyPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<BodyModel>()
            .init_resource::<Params>()
            .add_systems(
                FixedUpdate,
                update_muscle_drives.in_set(TickSystems::Muscles),
            )
            .add_systems(FixedUpdate, integrate_dynamics.in_set(TickSystems::Body))
            .add_systems(
                FixedUpdate,
                update_kinematics.in_set(TickSystems::Kinematics),
            );
    }
}

/// Spawn the imitatee and the imitator side by side.
pub fn spawn_avatars(world: &mut World) {
    let imitatee = spawn_avatar(world, Role::Imitatee, Placement::at_x(-AVATAR_SPACING));
    let imitator = spawn_avatar(world, Role::Imitator, Placement::at_x(AVATAR_SPACING));
    world.insert_resource(Avatars { imitatee, imitator });
}

/// Spawn an avatar at rest; returns its root entity.
pub fn spawn_avatar(world: &mut World, role: Role, placement: Placement) -> Entity {
    let model = world.get_resource_or_init::<BodyModel>().clone();
    let skeleton = &model.skeleton;
    let rest = kinematics::forward(skeleton, &placement, &vec![0.0; skeleton.dof_count()]);
    let root = world
        .spawn((
            Name::new(role.name()),
            SceneScoped,
            Transform::from_xyz(
                placement.origin.x as f32,
                placement.origin.y as f32,
                placement.origin.z as f32,
            ),
        ))
        .id();
    let mut segments: Vec<Entity> = Vec::with_capacity(skeleton.segments.len());
    for (index, seg) in skeleton.segments.iter().enumerate() {
        let parent = seg.parent.map(|p| segments[p]).unwrap_or(root);
        let e = world
            .spawn((
                Name::new(format!("{}.{}", role.name(), seg.name)),
                Segment {
                    avatar: root,
                    index,
                },
                JointState::default(),
                MotorNeurons::default(),
                MuscleDrives::default(),
                SegmentPose {
                    origin: rest.origin[index],
                    rotation: rest.rotation[index],
                },
                ChildOf(parent),
            ))
            .id();
        segments.push(e);
    }
    world.entity_mut(root).insert(PoseMemo::default());
    world.entity_mut(root).insert(Avatar {
        role,
        placement,
        segments,
    });
    root
}

/// Gather an avatar's joint angles in DOF order, in one pass over the segments (cheaper than looking
/// each of its segment entities up).
pub fn gather_angles(
    skeleton: &Skeleton,
    avatar: Entity,
    joints: &Query<(&Segment, &JointState)>,
    angles: &mut Vec<f64>,
) {
    angles.clear();
    angles.resize(skeleton.dof_count(), 0.0);
    for (segment, j) in joints {
        for (slot, &d) in segment.dofs_of(skeleton, avatar).iter().enumerate() {
            angles[d] = j.angle[slot];
        }
    }
}

/// Muscles: motor-neuron activation → spring-damper drive, once per tick — for the segments whose
/// motor neurons changed since the last tick (or all, when the body or its parameters did): the drive
/// is a function of them alone.
pub fn update_muscle_drives(
    model: Res<BodyModel>,
    params: Res<Params>,
    mut segments: Query<(&Segment, Ref<MotorNeurons>, &mut MuscleDrives)>,
) {
    let p = params.muscles();
    let all = model.is_changed() || params.is_changed();
    for (segment, mn, mut drives) in &mut segments {
        if !all && !mn.is_changed() {
            continue;
        }
        let seg = &model.skeleton.segments[segment.index];
        for (slot, &d) in seg.dofs.iter().enumerate() {
            drives.0[slot] =
                muscles::drive(&model.scales[d], &p, mn.flexor[slot], mn.extensor[slot]);
        }
    }
}

#[derive(Default)]
struct DynamicsScratch {
    angles: Vec<f64>,
    velocities: Vec<f64>,
    drives: Vec<Drive>,
    body: BodyScratch,
}

/// Dynamics: [`SUBSTEPS`] substeps of the joint integrator for every avatar, except one at rest
/// ([`Stillness`]).
fn integrate_dynamics(
    model: Res<BodyModel>,
    params: Res<Params>,
    mut avatars: Query<(Entity, &Avatar, Option<&PoseMemo>, &mut Stillness), Without<Kinematic>>,
    mut segments: Query<(&Segment, &mut JointState, &MuscleDrives)>,
    mut scratch: Local<DynamicsScratch>,
) {
    let sk = &model.skeleton;
    let p = params.muscles();
    let h = TICK_SECONDS / SUBSTEPS as f64;
    let s = &mut *scratch;
    for (entity, avatar, memo, mut stillness) in &mut avatars {
        let n = sk.dof_count();
        s.angles.resize(n, 0.0);
        s.velocities.resize(n, 0.0);
        s.drives.resize(n, Drive::default());
        // one pass over the segments, cheaper than looking each of the avatar's up
        for (segment, j, drives) in &segments {
            for (slot, &d) in segment.dofs_of(sk, entity).iter().enumerate() {
                s.angles[d] = j.angle[slot];
                s.velocities[d] = j.velocity[slot];
                s.drives[d] = drives.0[slot];
            }
        }
        if stillness.holds(&s.angles, &s.velocities, &s.drives, &p, &avatar.placement) {
            continue;
        }
        stillness.before(&s.angles, &s.velocities);
        // the pose the last kinematics step computed, while nothing has turned a joint since
        let known = memo.and_then(|m| m.pose_for(&s.angles, &avatar.placement));
        muscles::step_body(
            sk,
            &model.scales,
            &p,
            &avatar.placement,
            &s.drives,
            &mut s.angles,
            &mut s.velocities,
            h,
            SUBSTEPS,
            &mut s.body,
            known,
        );
        stillness.after(&s.angles, &s.velocities, &s.drives, &p, &avatar.placement);
        for (segment, mut j, _) in &mut segments {
            for (slot, &d) in segment.dofs_of(sk, entity).iter().enumerate() {
                j.angle[slot] = s.angles[d];
                j.velocity[slot] = s.velocities[d];
            }
        }
    }
}

/// Whether an avatar is at rest: its last tick of dynamics moved no DOF by more than [`STILL_ANGLE`]
/// nor changed its velocity by more than [`STILL_VELOCITY`], and its muscles' drives, the body's
/// parameters and its placement are what they were. The next tick from the same state would do the same
/// again, so it is not integrated: the body keeps its angles and velocities (and its pose, which
/// [`update_kinematics`] then need not compute) until anything changes — a drive, a parameter, or a
/// joint turned from outside (a reset, the lab's posing), which the stored state no longer matches.
///
/// Why it is sound: a DOF whose tick changes its angle by δ ≤ 10⁻¹² rad and its velocity by
/// ≤ 10⁻¹⁰ rad/s would, left integrating, creep by at most δ per tick plus what that acceleration adds
/// — under 2·10⁻⁵ rad in a minute of rest — while a held avatar (the imitator watching, the imitatee
/// after a demonstration) settles into a limit cycle of the last bits (10⁻¹⁶ rad) that costs a full
/// body step and forward kinematics every tick. Written only by `integrate_dynamics`.
#[derive(Component, Debug, Default, Clone)]
pub struct Stillness {
    angles: Vec<f64>,
    velocities: Vec<f64>,
    drives: Vec<Drive>,
    params: Option<muscles::MuscleParams>,
    placement: Option<Placement>,
    still: bool,
}

/// The largest change of a DOF's angle in one tick of a body at rest (rad).
pub const STILL_ANGLE: f64 = 1e-12;
/// The largest change of a DOF's velocity in one tick of a body at rest (rad/s).
pub const STILL_VELOCITY: f64 = 1e-10;

impl Stillness {
    /// The last tick of dynamics left the body where it was.
    pub fn at_rest(&self) -> bool {
        self.still
    }

    /// At rest, and nothing changed since the last tick left it so.
    fn holds(
        &self,
        angles: &[f64],
        velocities: &[f64],
        drives: &[Drive],
        params: &muscles::MuscleParams,
        placement: &Placement,
    ) -> bool {
        self.still
            && self.params.as_ref() == Some(params)
            && self.placement.as_ref() == Some(placement)
            && self.angles == angles
            && self.velocities == velocities
            && self.drives == drives
    }

    /// The state before a tick of dynamics.
    fn before(&mut self, angles: &[f64], velocities: &[f64]) {
        self.angles.clear();
        self.angles.extend_from_slice(angles);
        self.velocities.clear();
        self.velocities.extend_from_slice(velocities);
    }

    /// The state after it, and what it ran under: still when no DOF changed by more than the bounds.
    fn after(
        &mut self,
        angles: &[f64],
        velocities: &[f64],
        drives: &[Drive],
        params: &muscles::MuscleParams,
        placement: &Placement,
    ) {
        self.still = self.angles.len() == angles.len()
            && self
                .angles
                .iter()
                .zip(angles)
                .all(|(a, b)| (a - b).abs() <= STILL_ANGLE)
            && self
                .velocities
                .iter()
                .zip(velocities)
                .all(|(a, b)| (a - b).abs() <= STILL_VELOCITY);
        self.before(angles, velocities);
        self.drives.clear();
        self.drives.extend_from_slice(drives);
        self.params = Some(*params);
        self.placement = Some(*placement);
    }
}

/// An avatar's world pose as the last kinematics step computed it, with the angles it was computed from:
/// the next tick's dynamics start from that pose (gravity) when no joint was turned in between, instead
/// of computing it again. Written only by [`update_kinematics`].
#[derive(Component, Debug, Default, Clone)]
pub struct PoseMemo {
    angles: Vec<f64>,
    placement: Option<Placement>,
    pose: Option<Pose>,
}

impl PoseMemo {
    /// The pose, if it was computed from exactly `angles` (bit for bit) at `placement`.
    pub fn pose_for(&self, angles: &[f64], placement: &Placement) -> Option<&Pose> {
        let same = self.placement.as_ref() == Some(placement)
            && kinematics::same_bits(&self.angles, angles);
        self.pose.as_ref().filter(|_| same)
    }
}

/// Kinematics: world pose of every segment from the joint angles.
pub fn update_kinematics(
    model: Res<BodyModel>,
    mut avatars: Query<(Entity, &Avatar, &mut PoseMemo)>,
    joints: Query<(&Segment, &JointState)>,
    mut poses: Query<(&Segment, &mut SegmentPose)>,
    mut angles: Local<Vec<f64>>,
) {
    let angles = &mut *angles;
    let sk = &model.skeleton;
    for (entity, avatar, mut memo) in &mut avatars {
        let memo = &mut *memo;
        gather_angles(sk, entity, &joints, angles);
        // a body that did not move (a recording's imitatee between takes, an avatar at rest) keeps
        // its pose: the same angles, bit for bit, give the same pose, which its segments already hold
        // (whatever turns a joint from outside the tick writes the poses of the angles it sets)
        if memo.pose_for(angles, &avatar.placement).is_some() {
            continue;
        }
        std::mem::swap(&mut memo.angles, angles);
        let angles = &memo.angles;
        let pose = memo
            .pose
            .get_or_insert_with(|| kinematics::forward(sk, &avatar.placement, angles));
        kinematics::forward_into(sk, &avatar.placement, angles, pose);
        memo.placement = Some(avatar.placement);
        for (segment, mut p) in &mut poses {
            let i = segment.index;
            if segment.avatar != entity || i >= pose.origin.len() {
                continue;
            }
            let new = SegmentPose {
                origin: pose.origin[i],
                rotation: pose.rotation[i],
            };
            if *p != new {
                *p = new;
            }
        }
    }
}

/// Every avatar's segment poses from its joint angles, outside the tick (after the avatars are put at
/// rest): what [`update_kinematics`] does every tick.
pub fn pose_avatars(world: &mut World) {
    let model = world.resource::<BodyModel>().clone();
    let sk = &model.skeleton;
    let avatars: Vec<(Vec<Entity>, Placement)> = world
        .query::<&Avatar>()
        .iter(world)
        .map(|a| (a.segments.clone(), a.placement))
        .collect();
    let mut angles = vec![0.0; sk.dof_count()];
    for (segments, placement) in avatars {
        for (s, seg) in sk.segments.iter().enumerate() {
            if let Some(j) = world.get::<JointState>(segments[s]) {
                for (slot, &d) in seg.dofs.iter().enumerate() {
                    angles[d] = j.angle[slot];
                }
            }
        }
        let pose = kinematics::forward(sk, &placement, &angles);
        for (i, &e) in segments.iter().enumerate() {
            if let Some(mut p) = world.get_mut::<SegmentPose>(e) {
                *p = SegmentPose {
                    origin: pose.origin[i],
                    rotation: pose.rotation[i],
                };
            }
        }
    }
}

/// The world positions an observer sees on an avatar (joint centres, then markers), from its segment
/// poses, gathered in one pass over the segments into `found` (by skeleton index). A segment without a
/// pose is seen at the origin.
pub fn observed_points(
    skeleton: &Skeleton,
    avatar: Entity,
    poses: &Query<(&Segment, &SegmentPose)>,
    found: &mut Vec<Option<SegmentPose>>,
    out: &mut Vec<Vector3<f64>>,
) {
    found.clear();
    found.resize(skeleton.segments.len(), None);
    for (segment, p) in poses {
        if segment.avatar == avatar
            && let Some(slot) = found.get_mut(segment.index)
        {
            *slot = Some(*p);
        }
    }
    out.clear();
    out.extend(
        found
            .iter()
            .map(|p| p.map(|p| p.origin).unwrap_or_default()),
    );
    for m in &skeleton.markers {
        out.push(
            found[m.segment]
                .map(|p| p.origin + p.rotation * m.local)
                .unwrap_or_default(),
        );
    }
}

/// Rows for `mimesis skeleton`.
pub fn skeleton_table(skeleton: &Skeleton) -> String {
    let mut out = String::new();
    out.push_str(&format!(
        "{:<18} {:<16} {:>3}  {:<44} {:>8} {:>8}\n",
        "joint", "parent", "dof", "axes: motion [min, max] deg", "length_m", "mass_kg"
    ));
    for seg in skeleton.segments.iter().skip(1) {
        let parent = seg
            .parent
            .map(|p| skeleton.segments[p].name.as_str())
            .unwrap_or("-");
        let axes: Vec<String> = seg
            .dofs
            .iter()
            .map(|&d| {
                let dof = &skeleton.dofs[d];
                let motion = dof.name.split('.').nth(1).unwrap_or("");
                format!(
                    "{motion} [{:.0}, {:.0}]",
                    dof.min.to_degrees(),
                    dof.max.to_degrees()
                )
            })
            .collect();
        out.push_str(&format!(
            "{:<18} {:<16} {:>3}  {:<44} {:>8.3} {:>8.3}\n",
            seg.name,
            parent,
            seg.dofs.len(),
            axes.join(", "),
            seg.length,
            seg.mass
        ));
    }
    let segments = skeleton.segments.len();
    out.push_str(&format!(
        "totals: {} DOF, {} muscles, {} segments ({} joints + the supported pelvis), {:.1} kg, {} markers\n",
        skeleton.dof_count(),
        2 * skeleton.dof_count(),
        segments,
        segments - 1,
        skeleton.segments.iter().map(|s| s.mass).sum::<f64>(),
        skeleton.markers.len()
    ));
    out
}

/// JSON for `mimesis skeleton --json`.
pub fn skeleton_json(skeleton: &Skeleton) -> serde_json::Value {
    let joints: Vec<serde_json::Value> = skeleton
        .segments
        .iter()
        .skip(1)
        .map(|seg| {
            let axes: Vec<serde_json::Value> = seg
                .dofs
                .iter()
                .map(|&d| {
                    let dof = &skeleton.dofs[d];
                    serde_json::json!({
                        "name": dof.name,
                        "axis": [dof.axis.x, dof.axis.y, dof.axis.z],
                    })
                })
                .collect();
            let limits: Vec<[f64; 2]> = seg
                .dofs
                .iter()
                .map(|&d| {
                    [
                        skeleton.dofs[d].min.to_degrees(),
                        skeleton.dofs[d].max.to_degrees(),
                    ]
                })
                .collect();
            serde_json::json!({
                "name": seg.name,
                "parent": seg.parent.map(|p| skeleton.segments[p].name.clone()),
                "dof": seg.dofs.len(),
                "axes": axes,
                "limits_deg": limits,
                "length_m": seg.length,
                "mass_kg": seg.mass,
            })
        })
        .collect();
    serde_json::json!({
        "skeleton": skeleton::SKELETON_ID,
        "joints": joints,
        "markers": skeleton.markers.iter().map(|m| serde_json::json!({
            "name": m.name, "segment": skeleton.segments[m.segment].name,
            "local_m": [m.local.x, m.local.y, m.local.z],
        })).collect::<Vec<_>>(),
        "totals": {
            "dof": skeleton.dof_count(),
            "muscles": 2 * skeleton.dof_count(),
            "segments": skeleton.segments.len(),
            "joints": skeleton.segments.len() - 1,
            "markers": skeleton.markers.len(),
            "mass_kg": skeleton.segments.iter().map(|s| s.mass).sum::<f64>(),
        },
    })
}
