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
//! (its child joints and markers) relative to its own joint centre: a least-squares rotation (Kabsch's
//! problem, solved by Horn's quaternion method: [`kabsch`]) for segments with a 3-DOF joint or points in
//! more than one direction, and for 1-DOF joints the least-squares angle about the (known) joint axis.
//! The rotation relative to the parent segment — the intrinsic frame — is decomposed into the joint's
//! own angles (Tait–Bryan angles about its three axes in order; the middle axis's range stays inside
//! ±90°, so the decomposition is unique). Twist (e.g. wrist pronation) comes out of the same fit: the
//! hand's orientation is fixed by the positions of its five finger bases, the forearm's by the upper arm
//! and the elbow angle.
//!
//! With the body's marker set every DOF is observable at every pose inside the joint ranges (checked
//! numerically by the tests); [`UNOBSERVABLE_DOF`] is therefore empty.
//!
//! # Repetitions
//! While observing, what constancy reads of each angle is its running mean, tick by tick, over the
//! repetitions of the observation so far ([`super::expectation`]): every repetition shows the same
//! movement from rest, so the k-th sees it through 1/√k of one repetition's noise. `perceived` stays
//! this tick's own recovery.
//!
//! # The cells
//! Two cells per DOF, `clamp(±q/π, 0, 1)`: the ± angle code of [`crate::body::pose`], which M1, PM and
//! both spinal cords share (one implementation, below both avatars' sides).

use bevy::prelude::*;
use nalgebra::{Matrix3, Vector3};

use super::angle_noise::NoiseGeometry;
use super::constancy::{Constancy, Filtered};
use super::expectation::Expectation;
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

/// The rotation R minimising Σ |R·local_i − observed_i|² (Kabsch), by Horn's quaternion method: R
/// maximises Σ observed_i·(R local_i) = tr(R·S) with S = Σ local_i·observed_iᵀ, and its quaternion is
/// the unit eigenvector of the largest eigenvalue of Horn's symmetric, trace-free 4×4 matrix N(S)
/// (Horn 1987). That eigenvalue is the largest root of N's characteristic polynomial
/// `λ⁴ − (tr N²/2)·λ² − (tr N³/3)·λ + det N`, found by Newton's method from the bound
/// `(Σ|local_i|² + Σ|observed_i|²)/2`, above every root, where the polynomial is convex and increasing
/// (Theobald 2005, "QCP"); the eigenvector is the largest column of the adjugate of `N − λI`, which has
/// rank 3 (Liu, Agrafiotis & Theobald 2010). The same rotation as [`kabsch_svd`] (an SVD with the
/// reflection corrected), at about a third of its cost; where the largest eigenvalue is (nearly) double — the
/// points leave a turn unseen, and no rotation is the single best — the SVD answers.
pub fn kabsch(pairs: &[(Vector3<f64>, Vector3<f64>)]) -> Matrix3<f64> {
    let mut s = Matrix3::zeros();
    let mut bound = 0.0;
    for (local, observed) in pairs {
        s += local * observed.transpose();
        bound += local.norm_squared() + observed.norm_squared();
    }
    bound *= 0.5;
    let (sxx, sxy, sxz) = (s[(0, 0)], s[(0, 1)], s[(0, 2)]);
    let (syx, syy, syz) = (s[(1, 0)], s[(1, 1)], s[(1, 2)]);
    let (szx, szy, szz) = (s[(2, 0)], s[(2, 1)], s[(2, 2)]);
    let n = nalgebra::Matrix4::new(
        sxx + syy + szz,
        syz - szy,
        szx - sxz,
        sxy - syx,
        syz - szy,
        sxx - syy - szz,
        sxy + syx,
        szx + sxz,
        szx - sxz,
        sxy + syx,
        -sxx + syy - szz,
        syz + szy,
        sxy - syx,
        szx + sxz,
        syz + szy,
        -sxx - syy + szz,
    );
    let n2 = n * n;
    let (a, b) = (-0.5 * n2.trace(), -n2.component_mul(&n).sum() / 3.0);
    let c = adjugate4(&n).1;
    let mut lambda = bound;
    for _ in 0..50 {
        let l2 = lambda * lambda;
        let p = l2 * l2 + a * l2 + b * lambda + c;
        let dp = 4.0 * l2 * lambda + 2.0 * a * lambda + b;
        // (NaN stops it too)
        if dp.is_nan() || dp <= 0.0 {
            break;
        }
        let next = lambda - p / dp;
        if next.is_nan() || next >= lambda {
            break;
        }
        lambda = next;
    }
    let adj = adjugate4(&(n - nalgebra::Matrix4::identity() * lambda)).0;
    // (symmetric, as N is) its largest column
    let (mut best, mut best_norm) = (nalgebra::Vector4::zeros(), 0.0);
    for col in adj.column_iter() {
        let norm = col.norm_squared();
        if norm > best_norm {
            (best, best_norm) = (col.into_owned(), norm);
        }
    }
    // the adjugate is the product of the other eigenvalues' gaps below λ times the eigenvector's
    // outer product: a product under 1e-6 of the scale cubed means a second eigenvalue within about
    // 1e-7 of the scale of the largest, and an eigenvector that rounding could turn
    let scale = bound.max(f64::MIN_POSITIVE);
    if !best_norm.is_finite() || best_norm.sqrt() <= 1e-6 * scale * scale * scale {
        return kabsch_svd(pairs);
    }
    let q = nalgebra::Quaternion::new(best[0], best[1], best[2], best[3]);
    nalgebra::UnitQuaternion::from_quaternion(q)
        .to_rotation_matrix()
        .into_inner()
}

/// The adjugate of a 4×4 matrix (`adj(A)·A = det(A)·I`) and its determinant, from the twelve 2×2
/// minors of its top and bottom row pairs (Laplace expansion along them).
pub fn adjugate4(m: &nalgebra::Matrix4<f64>) -> (nalgebra::Matrix4<f64>, f64) {
    let a = |i: usize, j: usize| m[(i, j)];
    let s0 = a(0, 0) * a(1, 1) - a(1, 0) * a(0, 1);
    let s1 = a(0, 0) * a(1, 2) - a(1, 0) * a(0, 2);
    let s2 = a(0, 0) * a(1, 3) - a(1, 0) * a(0, 3);
    let s3 = a(0, 1) * a(1, 2) - a(1, 1) * a(0, 2);
    let s4 = a(0, 1) * a(1, 3) - a(1, 1) * a(0, 3);
    let s5 = a(0, 2) * a(1, 3) - a(1, 2) * a(0, 3);
    let c5 = a(2, 2) * a(3, 3) - a(3, 2) * a(2, 3);
    let c4 = a(2, 1) * a(3, 3) - a(3, 1) * a(2, 3);
    let c3 = a(2, 1) * a(3, 2) - a(3, 1) * a(2, 2);
    let c2 = a(2, 0) * a(3, 3) - a(3, 0) * a(2, 3);
    let c1 = a(2, 0) * a(3, 2) - a(3, 0) * a(2, 2);
    let c0 = a(2, 0) * a(3, 1) - a(3, 0) * a(2, 1);
    let det = s0 * c5 - s1 * c4 + s2 * c3 + s3 * c2 - s4 * c1 + s5 * c0;
    #[rustfmt::skip]
    let adj = nalgebra::Matrix4::new(
        a(1, 1) * c5 - a(1, 2) * c4 + a(1, 3) * c3,
        -a(0, 1) * c5 + a(0, 2) * c4 - a(0, 3) * c3,
        a(3, 1) * s5 - a(3, 2) * s4 + a(3, 3) * s3,
        -a(2, 1) * s5 + a(2, 2) * s4 - a(2, 3) * s3,
        -a(1, 0) * c5 + a(1, 2) * c2 - a(1, 3) * c1,
        a(0, 0) * c5 - a(0, 2) * c2 + a(0, 3) * c1,
        -a(3, 0) * s5 + a(3, 2) * s2 - a(3, 3) * s1,
        a(2, 0) * s5 - a(2, 2) * s2 + a(2, 3) * s1,
        a(1, 0) * c4 - a(1, 1) * c2 + a(1, 3) * c0,
        -a(0, 0) * c4 + a(0, 1) * c2 - a(0, 3) * c0,
        a(3, 0) * s4 - a(3, 1) * s2 + a(3, 3) * s0,
        -a(2, 0) * s4 + a(2, 1) * s2 - a(2, 3) * s0,
        -a(1, 0) * c3 + a(1, 1) * c1 - a(1, 2) * c0,
        a(0, 0) * c3 - a(0, 1) * c1 + a(0, 2) * c0,
        -a(3, 0) * s3 + a(3, 1) * s1 - a(3, 2) * s0,
        a(2, 0) * s3 - a(2, 1) * s1 + a(2, 2) * s0,
    );
    (adj, det)
}

/// [`kabsch`] by the singular-value decomposition of `Σ local_i·observed_iᵀ = U Σ Vᵀ`:
/// `R = V·diag(1, 1, sign det(V Uᵀ))·Uᵀ`.
pub fn kabsch_svd(pairs: &[(Vector3<f64>, Vector3<f64>)]) -> Matrix3<f64> {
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
    /// What the previous repetitions of the demonstration showed at each of its ticks.
    pub expectation: Expectation,
    /// `perceived` pooled with them: what constancy reads.
    pooled: Vec<f64>,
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
            expectation: Expectation::default(),
            pooled: Vec::new(),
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
    (drive, clock): (Res<super::drive::Drive>, Res<crate::schedule::SimClock>),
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
    let same =
        |a: &Vector3<f64>, b: &Vector3<f64>| kinematics::same_bits(a.as_slice(), b.as_slice());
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
    let observed = if drive.phase == super::drive::Phase::Observe {
        tc.constancy.pooled = tc.expectation.pool(
            drive.phase_start,
            drive.repetition,
            drive.repetition_tick(&clock) as usize,
            &tc.perceived,
            &mut tc.pooled,
        );
        &tc.pooled
    } else {
        tc.constancy.pooled = 1;
        &tc.perceived
    };
    tc.constancy
        .update_with_gains(observed, gains, &tc.filtered);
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

    proptest! {
        #[test]
        fn the_quaternion_fit_is_the_svd_fit(
            axis in (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64),
            angle in -3.1..3.1f64,
            points in proptest::collection::vec(
                ((-0.4..0.4f64, -0.4..0.4f64, -0.4..0.4f64), (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64)),
                2..7,
            ),
            noise in prop_oneof![Just(0.0), 0.0..0.01f64],
        ) {
            let axis = Vector3::new(axis.0, axis.1, axis.2);
            prop_assume!(axis.norm() > 0.1);
            let r = kinematics::axis_rotation(&axis.normalize(), angle);
            let pairs: Vec<_> = points
                .iter()
                .map(|(l, e)| {
                    let l = Vector3::new(l.0, l.1, l.2);
                    (l, r * l + Vector3::new(e.0, e.1, e.2) * noise)
                })
                .collect();
            // the fit is well posed when the points span more than a line through the joint
            let spread = pairs.iter().map(|(l, _)| l * l.transpose()).sum::<Matrix3<f64>>();
            let eig = spread.symmetric_eigen().eigenvalues;
            let mut e: Vec<f64> = eig.iter().copied().collect();
            e.sort_by(f64::total_cmp);
            prop_assume!(e[1] > 1e-3);
            let (fast, svd) = (kabsch(&pairs), kabsch_svd(&pairs));
            prop_assert!((fast - svd).norm() < 1e-9, "{fast} vs {svd}");
            prop_assert!((fast.transpose() * fast - Matrix3::identity()).norm() < 1e-12);
            prop_assert!((fast.determinant() - 1.0).abs() < 1e-12);
            if noise == 0.0 {
                prop_assert!((fast - r).norm() < 1e-9);
            }
        }
    }

    #[test]
    fn the_adjugate_times_the_matrix_is_the_determinant() {
        let m = nalgebra::Matrix4::from_fn(|i, j| {
            ((i * 7 + j * 3) % 5) as f64 - 1.7 + 0.3 * (i * j) as f64
        });
        let (adj, det) = adjugate4(&m);
        assert!((det - m.determinant()).abs() < 1e-9 * m.norm().powi(4));
        assert!((adj * m - nalgebra::Matrix4::identity() * det).norm() < 1e-9 * m.norm().powi(4));
        assert!(
            det.abs() > 1e-3,
            "a test matrix that is not singular: {det}"
        );
    }

    #[test]
    fn a_fit_that_leaves_a_turn_unseen_is_still_a_rotation() {
        // points on one line through the joint: the turn about it is not seen; both fits give a
        // rotation that puts the line where it is seen
        let r = kinematics::axis_rotation(&Vector3::new(0.3, 1.0, -0.2).normalize(), 1.1);
        let pairs: Vec<_> = [0.1, 0.25, -0.2]
            .iter()
            .map(|&t| {
                let l = Vector3::new(0.0, t, 0.0);
                (l, r * l)
            })
            .collect();
        let fit = kabsch(&pairs);
        assert!((fit.determinant() - 1.0).abs() < 1e-12);
        for (l, o) in &pairs {
            assert!((fit * l - o).norm() < 1e-9);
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
