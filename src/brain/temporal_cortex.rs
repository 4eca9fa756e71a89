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
//! Two cells per DOF — one per direction (`+` toward the upper limit, `−` toward the lower) — with
//! activity `clamp(±q/π, 0, 1)` ([`CELL_SCALE`]): the larger the angle, the stronger the cell, on one
//! scale for every joint. A direction with no range (the elbow cannot hyperextend) has a cell that never
//! fires, so a 1-DOF joint shows one or two cells and a 3-DOF joint up to six, as the paper's footnote
//! says.

use bevy::prelude::*;
use nalgebra::{Matrix3, Vector3};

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

/// Principal axis index (0, 1, 2) and sign of a signed principal axis.
fn principal(axis: &Vector3<f64>) -> (usize, f64) {
    let k = (0..3)
        .max_by(|&a, &b| axis[a].abs().total_cmp(&axis[b].abs()))
        .unwrap();
    (k, axis[k].signum())
}

/// Angles (q1, q2, q3) with `R = Rot(a1, q1)·Rot(a2, q2)·Rot(a3, q3)` for three distinct signed principal
/// axes (Tait–Bryan decomposition, middle angle in [−90°, 90°]).
pub fn decompose(r: &Matrix3<f64>, axes: [&Vector3<f64>; 3]) -> [f64; 3] {
    let (i, si) = principal(axes[0]);
    let (j, sj) = principal(axes[1]);
    let (k, sk) = principal(axes[2]);
    // parity of the permutation (i, j, k): +1 for cyclic orders
    let e = if (i + 1) % 3 == j { 1.0 } else { -1.0 };
    let b = (e * r[(i, k)]).clamp(-1.0, 1.0).asin();
    let a = (-e * r[(j, k)]).atan2(r[(k, k)]);
    let c = (-e * r[(i, j)]).atan2(r[(i, i)]);
    [a * si, b * sj, c * sk]
}

/// Scratch for [`recover_angles`].
#[derive(Default, Clone, Debug)]
pub struct RecoveryScratch {
    rotation: Vec<Matrix3<f64>>,
    pairs: Vec<(Vector3<f64>, Vector3<f64>)>,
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

/// Number of TC cells: two per DOF (`+`, `−`).
pub fn cell_count(skeleton: &Skeleton) -> usize {
    2 * skeleton.dof_count()
}

/// Cell names: `left_elbow.flexion+`, `left_elbow.flexion-`.
pub fn cell_names(skeleton: &Skeleton) -> Vec<String> {
    skeleton
        .dofs
        .iter()
        .flat_map(|d| [format!("{}+", d.name), format!("{}-", d.name)])
        .collect()
}

/// The angle (rad) that excites a cell fully: every cell uses the same scale, so a cell's activity
/// says how large the angle is, whichever joint it belongs to (and a joint with a small range — a
/// thumb's hyperextension — does not turn a degree of visual noise into a large excitation).
pub const CELL_SCALE: f64 = std::f64::consts::PI;

/// The cells' activities for joint angles: `[q/π, −q/π]` per DOF, each clamped to [0, 1]; a direction
/// the joint cannot move in never fires.
pub fn cells(skeleton: &Skeleton, angles: &[f64], out: &mut Vec<f64>) {
    out.clear();
    for (dof, &q) in skeleton.dofs.iter().zip(angles) {
        let plus = if dof.max > 0.0 {
            (q / CELL_SCALE).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let minus = if dof.min < 0.0 {
            (-q / CELL_SCALE).clamp(0.0, 1.0)
        } else {
            0.0
        };
        out.push(plus);
        out.push(minus);
    }
}

/// The signed angle encoded by a DOF's two cells (the inverse of [`cells`]).
pub fn angle_of_cells(dof: &crate::body::skeleton::Dof, plus: f64, minus: f64) -> f64 {
    ((plus - minus) * CELL_SCALE).clamp(dof.min, dof.max)
}

/// The TC layer (one neuron per cell) and the frame-point table.
#[derive(Component, Debug, Clone)]
pub struct TemporalCortex {
    pub frames: Vec<FramePoints>,
    /// The joint angles recovered this tick (rad), for display.
    pub perceived: Vec<f64>,
}

/// Recognises the imitatee's joint angles from what the eyes see and excites the TC cells.
pub struct TemporalCortexPlugin;

impl Plugin for TemporalCortexPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(
            FixedUpdate,
            recognize_angles
                .in_set(TickSystems::Recognize)
                .in_set(RecognizeSystems::TemporalCortex),
        );
    }
}

/// Order inside [`TickSystems::Recognize`].
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RecognizeSystems {
    TemporalCortex,
    MotorCortex,
}

fn recognize_angles(
    model: Res<BodyModel>,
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
    recover_angles(
        &model.skeleton,
        &tc.frames,
        &vision.smoothed,
        &mut tc.perceived,
        recovery,
    );
    cells(&model.skeleton, &tc.perceived, values);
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
    fn decompose_inverts_every_axis_order() {
        let x = Vector3::x();
        let y = Vector3::y();
        let z = Vector3::z();
        let orders = [
            [x, y, z],
            [y, z, x],
            [z, x, y],
            [x, z, y],
            [z, y, x],
            [y, x, z],
            [-x, y, -z],
            [-y, -z, x],
        ];
        for axes in orders {
            for q in [
                [0.3, -0.4, 1.2],
                [-2.0, 1.2, 0.1],
                [0.0, 0.0, 0.0],
                [3.0, -1.5, -3.0],
            ] {
                let r = kinematics::axis_rotation(&axes[0], q[0])
                    * kinematics::axis_rotation(&axes[1], q[1])
                    * kinematics::axis_rotation(&axes[2], q[2]);
                let got = decompose(&r, [&axes[0], &axes[1], &axes[2]]);
                for k in 0..3 {
                    assert!((got[k] - q[k]).abs() < 1e-9, "{axes:?} {q:?} → {got:?}");
                }
            }
        }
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

    #[test]
    fn cells_code_direction_and_size() {
        let s = Skeleton::humanoid();
        let mut q = vec![0.0; 65];
        let elbow = s.dof_index("left_elbow.flexion").unwrap();
        let abd = s.dof_index("right_shoulder.abduction").unwrap();
        q[elbow] = s.dofs[elbow].max / 2.0;
        q[abd] = s.dofs[abd].min; // full adduction
        let mut c = Vec::new();
        cells(&s, &q, &mut c);
        assert_eq!(c.len(), 130);
        assert_eq!(
            (c[2 * elbow], c[2 * elbow + 1]),
            (q[elbow] / CELL_SCALE, 0.0)
        );
        assert_eq!(
            (c[2 * abd], c[2 * abd + 1]),
            (0.0, -s.dofs[abd].min / CELL_SCALE)
        );
        assert_eq!(c.iter().filter(|&&v| v > 0.0).count(), 2);
        assert!((angle_of_cells(&s.dofs[elbow], c[2 * elbow], 0.0) - q[elbow]).abs() < 1e-12);
        // a larger angle excites its cell more, on the same scale for every joint
        q[elbow] = s.dofs[elbow].max;
        cells(&s, &q, &mut c);
        assert!(c[2 * elbow] > 0.5);
        // the elbow's extension cell can never fire
        q[elbow] = -0.3;
        cells(&s, &q, &mut c);
        assert_eq!(c[2 * elbow + 1], 0.0);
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
