//! Temporal cortex (TC), Billard & Matarić (2000) §2: "performs recognition of the direction of movement of
//! each imitatee's limbs relative to an intrinsic frame of reference. It takes as input the Cartesian
//! coordinates of each joint of the imitatee's limbs in an extrinsic frame of reference. Its output
//! activates a series of cells coding for the six possible joint angle distributions. The larger the
//! angle, the greater the output excitation of the cell." Footnote 2: with fewer than three DOF, fewer
//! than six cells.
//!
//! # What TC sees and computes
//! Only world positions of the imitatee's joint centres and marker sites (see [`crate::body::skeleton`]),
//! after the eyes' noise and smoothing ([`crate::brain::vision`]) — never its angles or motor neurons.
//! For every segment it estimates the world orientation from the positions of the points fixed on it
//! (its child joints and markers) relative to its own joint centre: a least-squares rotation (Kabsch,
//! by SVD) for segments with a 3-DOF joint or points in more than one direction, and for 1-DOF joints the
//! least-squares angle about the (known) joint axis. The rotation relative to the parent segment — the
//! intrinsic frame — is decomposed into the joint's own angles (Tait–Bryan angles about its three axes in
//! order; the middle axis's range stays inside ±90°, so the decomposition is unique). Twist (e.g. wrist
//! pronation) comes out of the same fit: the hand's orientation is fixed by the positions of its five
//! finger bases, the forearm's by the upper arm and the elbow angle.
//!
//! With the body's marker set every DOF is observable at every pose inside the joint ranges (checked
//! numerically by the tests); [`UNOBSERVABLE_DOF`] is therefore empty.
//!
//! # The cells
//! Two cells per DOF, `clamp(±q/π, 0, 1)`: the ± angle code of [`crate::body::pose`], which M1, PM and
//! both spinal cords share (one implementation, below both avatars' sides).

use bevy::prelude::*;
use nalgebra::{Matrix3, Vector3};

use super::angle_noise::NoiseGeometry;
use super::constancy::{Constancy, Filtered};
use crate::body::pose::{cells, decompose};
use crate::body::skeleton::Skeleton;
use crate::body::{BodyModel, kinematics};
use crate::neural::Layers;
use crate::schedule::TickSystems;

/// DOF that the marker set cannot reveal (none: see the module doc and the observability test).
pub const UNOBSERVABLE_DOF: &[&str] = &[];

/// The observed points fixed on one segment, used to estimate its orientation.
#[derive(Clone, Debug, PartialEq)]
pub struct FramePoints {
    /// (index into the observed points, position in the segment's frame relative to its joint centre)
    pub points: Vec<(usize, Vector3<f64>)>,
}

/// For each segment, the observed points that move with it.
pub fn frame_points(skeleton: &Skeleton) -> Vec<FramePoints> {
    let n = skeleton.segments.len();
    (0..n)
        .map(|s| {
            let mut points: Vec<(usize, Vector3<f64>)> = skeleton
                .segments
                .iter()
                .enumerate()
                .filter(|(_, c)| c.parent == Some(s))
                .map(|(c, child)| (c, child.offset))
                .collect();
            points.extend(
                skeleton
                    .markers
                    .iter()
                    .enumerate()
                    .filter(|(_, m)| m.segment == s)
                    .map(|(k, m)| (n + k, m.local)),
            );
            FramePoints { points }
        })
        .collect()
}

/// The rotation R minimising Σ |R·local_i − observed_i|² (Kabsch).
pub fn kabsch(pairs: &[(Vector3<f64>, Vector3<f64>)]) -> Matrix3<f64> {
    let mut h = Matrix3::zeros();
    for (local, observed) in pairs {
        h += local * observed.transpose();
    }
    let svd = h.svd(true, true);
    let (u, v_t) = (svd.u.expect("u"), svd.v_t.expect("v_t"));
    let v = v_t.transpose();
    let d = (v * u.transpose()).determinant().signum();
    let correction =
        Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, if d == 0.0 { 1.0 } else { d }));
    v * correction * u.transpose()
}

/// Scratch for [`recover_angles`].
#[derive(Default, Clone, Debug)]
pub struct RecoveryScratch {
    rotation: Vec<Matrix3<f64>>,
    pairs: Vec<(Vector3<f64>, Vector3<f64>)>,
}

impl RecoveryScratch {
    /// Each segment's world rotation as the last recovery estimated it.
    pub fn rotations(&self) -> &[Matrix3<f64>] {
        &self.rotation
    }
}

/// Recover every joint angle from observed world positions (joint centres then markers, in
/// [`Skeleton::observed_point_names`] order).
pub fn recover_angles(
    skeleton: &Skeleton,
    frames: &[FramePoints],
    observed: &[Vector3<f64>],
    angles: &mut Vec<f64>,
    scratch: &mut RecoveryScratch,
) {
    let n = skeleton.segments.len();
    angles.clear();
    angles.resize(skeleton.dof_count(), 0.0);
    scratch.rotation.clear();
    scratch.rotation.resize(n, Matrix3::identity());
    for (s, seg) in skeleton.segments.iter().enumerate() {
        let origin = observed[s];
        let parent_rot = seg
            .parent
            .map(|p| scratch.rotation[p])
            .unwrap_or_else(Matrix3::identity);
        let frame = &frames[s];
        if seg.dofs.len() == 1 {
            // Least-squares angle about the joint axis (in the parent frame).
            let d = seg.dofs[0];
            let axis = skeleton.dofs[d].axis;
            let (mut sin, mut cos) = (0.0, 0.0);
            for (index, local) in &frame.points {
                let seen = parent_rot.transpose() * (observed[*index] - origin);
                let u = local - axis * axis.dot(local);
                let v = seen - axis * axis.dot(&seen);
                sin += axis.dot(&u.cross(&v));
                cos += u.dot(&v);
            }
            let q = sin.atan2(cos);
            angles[d] = q;
            scratch.rotation[s] = parent_rot * kinematics::axis_rotation(&axis, q);
        } else if frame.points.len() >= 2 {
            scratch.pairs.clear();
            scratch.pairs.extend(
                frame
                    .points
                    .iter()
                    .map(|(index, local)| (*local, observed[*index] - origin)),
            );
            let r = kabsch(&scratch.pairs);
            scratch.rotation[s] = r;
            if seg.dofs.len() == 3 {
                let rel = parent_rot.transpose() * r;
                let ax = |k: usize| &skeleton.dofs[seg.dofs[k]].axis;
                let q = decompose(&rel, [ax(0), ax(1), ax(2)]);
                for k in 0..3 {
                    angles[seg.dofs[k]] = q[k];
                }
            }
        } else {
            scratch.rotation[s] = parent_rot;
        }
    }
}

/// The TC layer (one neuron per cell) and the frame-point table.
#[derive(Component, Debug, Clone)]
pub struct TemporalCortex {
    pub frames: Vec<FramePoints>,
    /// The joint angles recovered this tick (rad).
    pub perceived: Vec<f64>,
    /// What is seen of each joint: the recovered angles made constant against noise
    /// ([`super::constancy`]); the cells code these.
    pub constancy: Constancy,
    /// How the eyes' filter shapes noise, for the current `visual_smoothing`.
    pub filtered: Filtered,
    filtered_for: f64,
    /// How noise on the seen points shows in each angle at the pose seen ([`super::angle_noise`]).
    pub noise: NoiseGeometry,
    /// The points `perceived` was recovered from: the same points, bit for bit (an avatar at rest
    /// seen without noise), give the same angles, which are then not recovered again.
    recovered_from: Vec<Vector3<f64>>,
}

impl TemporalCortex {
    /// The TC of a skeleton.
    pub fn new(skeleton: &Skeleton) -> Self {
        let frames = frame_points(skeleton);
        Self {
            noise: NoiseGeometry::new(skeleton, &frames),
            frames,
            perceived: vec![0.0; skeleton.dof_count()],
            constancy: Constancy::default(),
            filtered: Filtered::new(1.0),
            filtered_for: f64::NAN,
            recovered_from: Vec::new(),
        }
    }

    /// What is seen of each joint (rad).
    pub fn seen(&self) -> &[f64] {
        if self.constancy.seen.is_empty() {
            &self.perceived
        } else {
            &self.constancy.seen
        }
    }
}

/// Recognises the imitatee's joint angles from what the eyes see and excites the TC cells.
pub struct TemporalCortexPlugin;

impl Plugin for TemporalCortexPlugin {
    fn build(&self, app: &mut App) {
        use RecognizeSystems::*;
        app.configure_sets(
            FixedUpdate,
            (TemporalCortex, Attention, Posture, MotorCortex)
                .chain()
                .in_set(TickSystems::Recognize),
        )
        .add_systems(
            FixedUpdate,
            (
                recognize_angles.in_set(TemporalCortex),
                take_posture.in_set(Posture),
            ),
        );
    }
}

/// Order inside [`TickSystems::Recognize`]: TC sees, attention judges, TC takes the posture at a
/// posture event, M1 layer 1 follows TC.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RecognizeSystems {
    TemporalCortex,
    Attention,
    Posture,
    MotorCortex,
}

/// At attention's posture event, the cells show the posture where the segment ended: each DOF's smoothed
/// angle there where it moved, what was seen before where it did not ([`Constancy::posture_at`]).
fn take_posture(
    model: Res<BodyModel>,
    attention: Query<&super::attention::Attention>,
    mut tc: Query<(Entity, &mut TemporalCortex)>,
    mut layers: Layers,
    mut values: Local<Vec<f64>>,
) {
    let (Ok(attention), Ok((layer, mut tc))) = (attention.single(), tc.single_mut()) else {
        return;
    };
    if attention.event != Some(super::attention::AttentionEvent::Posture) {
        return;
    }
    let tc = &mut *tc;
    let posture = tc.constancy.posture_at(
        &tc.filtered,
        attention.posture_ago as usize,
        &attention.moved,
    );
    cells(&model.skeleton, posture, &mut values);
    layers.set_activities(layer, &values);
}

fn recognize_angles(
    model: Res<BodyModel>,
    params: Res<crate::params::Params>,
    vision: Query<&super::vision::Vision>,
    mut tc: Query<(Entity, &mut TemporalCortex)>,
    mut layers: Layers,
    mut scratch: Local<(RecoveryScratch, Vec<f64>)>,
) {
    let (Ok(vision), Ok((layer, mut tc))) = (vision.single(), tc.single_mut()) else {
        return;
    };
    let (recovery, values) = &mut *scratch;
    let tc = &mut *tc;
    if tc.filtered_for != params.visual_smoothing {
        tc.filtered = Filtered::new(super::vision::smoothing_factor(params.visual_smoothing));
        tc.filtered_for = params.visual_smoothing;
    }
    if vision.fresh_since_reset() {
        tc.constancy.reset();
    }
    let same = |a: &Vector3<f64>, b: &Vector3<f64>| {
        a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
    };
    let unchanged = tc.recovered_from.len() == vision.smoothed.len()
        && recovery.rotations().len() == model.skeleton.segments.len()
        && tc
            .recovered_from
            .iter()
            .zip(&vision.smoothed)
            .all(|(a, b)| same(a, b));
    if !unchanged {
        recover_angles(
            &model.skeleton,
            &tc.frames,
            &vision.smoothed,
            &mut tc.perceived,
            recovery,
        );
        tc.recovered_from.clear();
        tc.recovered_from.extend_from_slice(&vision.smoothed);
    }
    let gains = tc.noise.refresh(
        &model.skeleton,
        recovery.rotations(),
        &tc.perceived,
        vision.fresh_since_reset(),
    );
    tc.constancy
        .update_with_gains(&tc.perceived, gains, &tc.filtered);
    cells(&model.skeleton, tc.seen(), values);
    layers.set_activities(layer, values);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::kinematics::{Placement, forward};
    use proptest::prelude::*;

    fn random_pose(skeleton: &Skeleton, u: &[f64]) -> Vec<f64> {
        skeleton
            .dofs
            .iter()
            .zip(u)
            .map(|(d, &x)| d.min + (d.max - d.min) * x)
            .collect()
    }

    #[test]
    fn kabsch_recovers_a_rotation() {
        let r = kinematics::axis_rotation(&Vector3::new(1.0, 2.0, 3.0).normalize(), 0.7);
        let locals = [
            Vector3::new(0.0, -0.3, 0.0),
            Vector3::new(0.04, -0.3, 0.0),
            Vector3::new(0.0, 0.0, 0.1),
        ];
        let pairs: Vec<_> = locals.iter().map(|l| (*l, r * l)).collect();
        assert!((kabsch(&pairs) - r).norm() < 1e-12);
    }

    #[test]
    fn every_dof_is_observable_from_the_markers() {
        // The Jacobian of the observed points with respect to the 65 angles has full rank, at rest and
        // at random poses inside the joint ranges.
        let s = Skeleton::humanoid();
        let placement = Placement::default();
        let mut state = 12345u64;
        let mut rand = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64) / ((1u64 << 53) as f64)
        };
        for trial in 0..6 {
            let q: Vec<f64> = if trial == 0 {
                vec![0.0; 65]
            } else {
                let u: Vec<f64> = (0..65).map(|_| 0.1 + 0.8 * rand()).collect();
                random_pose(&s, &u)
            };
            let base = forward(&s, &placement, &q).observed_points(&s);
            let rows = base.len() * 3;
            let mut j = nalgebra::DMatrix::<f64>::zeros(rows, 65);
            for d in 0..65 {
                let mut qd = q.clone();
                qd[d] += 1e-6;
                let moved = forward(&s, &placement, &qd).observed_points(&s);
                for (p, (a, b)) in base.iter().zip(&moved).enumerate() {
                    for k in 0..3 {
                        j[(3 * p + k, d)] = (b[k] - a[k]) / 1e-6;
                    }
                }
            }
            // column scaling (finger DOF move points by millimetres)
            for d in 0..65 {
                let n = j.column(d).norm();
                assert!(n > 1e-4, "{} moves nothing", s.dofs[d].name);
                j.column_mut(d).unscale_mut(n);
            }
            let sv = j.singular_values();
            let min = sv.iter().cloned().fold(f64::INFINITY, f64::min);
            assert!(min > 1e-3, "trial {trial}: smallest singular value {min}");
        }
        assert!(UNOBSERVABLE_DOF.is_empty());
    }

    #[test]
    fn rest_pose_is_recovered_as_zero() {
        let s = Skeleton::humanoid();
        let frames = frame_points(&s);
        let obs = forward(&s, &Placement::at_x(-0.6), &vec![0.0; 65]).observed_points(&s);
        let mut q = Vec::new();
        recover_angles(&s, &frames, &obs, &mut q, &mut Default::default());
        assert!(q.iter().all(|a| a.abs() < 1e-9), "{q:?}");
    }

    proptest! {
        #[test]
        fn angles_are_recovered_from_positions_alone(u in prop::collection::vec(0.02f64..0.98, 65), x in -2.0f64..2.0) {
            let s = Skeleton::humanoid();
            let frames = frame_points(&s);
            let q = random_pose(&s, &u);
            let obs = forward(&s, &Placement::at_x(x), &q).observed_points(&s);
            let mut got = Vec::new();
            recover_angles(&s, &frames, &obs, &mut got, &mut Default::default());
            for d in 0..65 {
                prop_assert!((got[d] - q[d]).abs() < 1e-6, "{}: {} vs {}", s.dofs[d].name, got[d], q[d]);
            }
        }
    }
}
