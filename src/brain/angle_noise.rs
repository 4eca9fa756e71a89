//! How noise on the seen points shows in each recovered angle, at the pose seen now.
//!
//! The temporal cortex recovers angles from point positions ([`super::temporal_cortex::recover_angles`]);
//! isotropic noise of σ per coordinate on those points becomes noise in each angle of σ times a **gain**
//! that depends on the pose: measured at 3 mm, a shoulder's flexion is 0.7° noisy with the arm down and
//! 2.4° with it abducted 60° (its axes near alignment; 0.8° and 6.2° before the arm's wand marker), an
//! ankle's rotation 2.3° with the knee straight and 1° with it bent 90° (5° and 1° before the foot's
//! lateral marker), a wrist's pronation 4.1° with the elbow straight and 3.2° bent. Constancy judges
//! each joint against its noise ([`super::constancy`]); with a noise estimate that averages over the
//! last two seconds, a joint whose noise just fell looks as if it moved (its noisier past differs from
//! its quieter present by more than the present noise explains). So the noise is estimated in units of
//! these gains and scaled to the pose at every tick.
//!
//! First-order propagation, per segment from the root down, of its world rotation error `ω` as a
//! linear function of the points' noise `eₖ` (the joint centre's `e₀` shared by all its vectors),
//! following the recovery's three cases:
//! * **a fitted segment** (Kabsch over its points `mᵢ = R lᵢ` relative to its joint centre):
//!   `ω = W Σ mᵢ × (eᵢ − e₀)`, `W = R I⁻¹ Rᵀ`, `I = Σ (|lᵢ|² 𝟙 − lᵢlᵢᵀ)`;
//! * **a hinge** (the least-squares angle about the world axis `a` of the points' components `uᵢ`
//!   across it, seen in the parent's frame): `δq = Σ cᵢ·(eᵢ − e₀) − a·ω_p`, `cᵢ = a × (R uᵢ) / Σ|uᵢ|²`,
//!   and `ω = ω_p + a δq`;
//! * **no points of its own**: the parent's.
//!
//! An angle's gain is the norm of its map: `Var q = σ² Σₖ |∂q/∂eₖ|²`.
//!
//! A three-angle joint's angles come from the relative rotation `R_pᵀ R` (error `R_pᵀ (ω − ω_p)`)
//! through the Tait–Bryan decomposition `R = R₁(q₁) R₂(q₂) R₃(q₃)`, whose error is `J δq` with
//! `J = [a₁, R₁a₂, R₁R₂a₃]`: `δq = J⁻¹ R_pᵀ (ω − ω_p)`, large where the axes come near alignment.
//!
//! The errors are kept as linear maps from each point's noise (3×3 blocks per point), not as
//! covariances, because a segment shares its joint centre with its parent: the two errors are
//! correlated, and taking them as independent misjudged how the noise changes with the pose by up to
//! a third (a shoulder's abduction, a knee). Checked against Monte Carlo at random poses in the tests.

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

use super::temporal_cortex::FramePoints;
use crate::body::kinematics::axis_rotation;
use crate::body::skeleton::Skeleton;

/// The gains are recomputed every this many ticks (a pose changes little in 40 ms, and the
/// propagation costs as much as a fifth of a tick).
pub const GAINS_EVERY: u32 = 4;

/// The largest gain reported (rad per metre of noise): at 3 mm, 30 rad, far past anything resolved.
pub const MAX_GAIN: f64 = 1e4;

/// What each segment's recovery is, fixed by where its points are.
#[derive(Clone, Debug, PartialEq)]
enum Recovery {
    /// A hinge about `axis` (its parent's frame) from its points' components across it, whose squared
    /// lengths sum to `across`.
    Hinge {
        axis: Vector3<f64>,
        points: Vec<(usize, Vector3<f64>)>,
        across: f64,
    },
    /// A fit of its points (its own frame), with the inverse of their inertia about the joint centre.
    Fit {
        points: Vec<(usize, Vector3<f64>)>,
        inverse_inertia: Matrix3<f64>,
    },
    /// Follows its parent.
    Parent,
}

/// A linear map from the points' noise to a 3-vector: one 3×3 block per observed point it depends on.
type Blocks = Vec<(usize, Matrix3<f64>)>;

/// The pose-independent part of the propagation, and its scratch.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct NoiseGeometry {
    segments: Vec<Recovery>,
    /// Per segment, this tick's map from the points' noise to its world rotation error.
    rotation_error: Vec<Blocks>,
    /// Scratch: a hinge angle's map (one row per point), a joint's relative rotation error.
    angle: Vec<(usize, Vector3<f64>)>,
    relative: Blocks,
    slots: Slots,
    /// The gains last computed, and ticks since.
    gains: Vec<f64>,
    age: u32,
    /// The rotations and angles they were computed from: the same ones, bit for bit (an avatar at
    /// rest seen without noise), give the same gains, which are then not computed again.
    computed_from: (Vec<Matrix3<f64>>, Vec<f64>),
}

impl NoiseGeometry {
    /// The geometry of `skeleton`'s recovery from `frames` (as [`super::temporal_cortex::frame_points`]).
    pub fn new(skeleton: &Skeleton, frames: &[FramePoints]) -> NoiseGeometry {
        let segments = skeleton
            .segments
            .iter()
            .zip(frames)
            .map(|(seg, frame)| {
                if seg.dofs.len() == 1 {
                    let axis = skeleton.dofs[seg.dofs[0]].axis;
                    let across = frame
                        .points
                        .iter()
                        .map(|(_, l)| (l - axis * axis.dot(l)).norm_squared())
                        .sum();
                    Recovery::Hinge {
                        axis,
                        points: frame.points.clone(),
                        across,
                    }
                } else if frame.points.len() >= 2 {
                    let mut inertia = Matrix3::zeros();
                    for (_, l) in &frame.points {
                        inertia += Matrix3::identity() * l.norm_squared() - l * l.transpose();
                    }
                    // points on one line through the joint leave the turn about it unseen: a floor on
                    // the inertia's eigenvalues makes that turn's noise huge rather than infinite
                    let e = SymmetricEigen::new(inertia);
                    let inverse_inertia = e.eigenvectors
                        * Matrix3::from_diagonal(&e.eigenvalues.map(|v| 1.0 / v.max(1e-8)))
                        * e.eigenvectors.transpose();
                    Recovery::Fit {
                        points: frame.points.clone(),
                        inverse_inertia,
                    }
                } else {
                    Recovery::Parent
                }
            })
            .collect();
        NoiseGeometry {
            segments,
            ..Default::default()
        }
    }

    /// The gains at the pose seen now ([`gains`](Self::gains)), recomputed every [`GAINS_EVERY`]
    /// calls and whenever `afresh` (a new trial: the pose jumped), unless the pose is bit for bit
    /// the one they were computed at.
    pub fn refresh(
        &mut self,
        skeleton: &Skeleton,
        rotations: &[Matrix3<f64>],
        angles: &[f64],
        afresh: bool,
    ) -> &[f64] {
        if afresh || self.age >= GAINS_EVERY || self.gains.len() != skeleton.dof_count() {
            let bits = crate::body::kinematics::same_bits;
            let (from_rotations, from_angles) = &self.computed_from;
            let same = self.gains.len() == skeleton.dof_count()
                && from_rotations.len() == rotations.len()
                && from_rotations
                    .iter()
                    .zip(rotations)
                    .all(|(a, b)| bits(a.as_slice(), b.as_slice()))
                && bits(from_angles, angles);
            if !same {
                let mut gains = std::mem::take(&mut self.gains);
                self.gains(skeleton, rotations, angles, &mut gains);
                self.gains = gains;
                let (from_rotations, from_angles) = &mut self.computed_from;
                from_rotations.clear();
                from_rotations.extend_from_slice(rotations);
                from_angles.clear();
                from_angles.extend_from_slice(angles);
            }
            self.age = 0;
        }
        self.age += 1;
        &self.gains
    }

    /// Each angle's gain (rad of noise per metre of per-coordinate noise on the points), at the pose
    /// given by the recovered `angles` and the segments' world `rotations` (the recovery's own).
    pub fn gains(
        &mut self,
        skeleton: &Skeleton,
        rotations: &[Matrix3<f64>],
        angles: &[f64],
        gains: &mut Vec<f64>,
    ) {
        gains.clear();
        gains.resize(skeleton.dof_count(), MAX_GAIN);
        let n = skeleton.segments.len();
        let NoiseGeometry {
            segments,
            rotation_error,
            angle,
            relative,
            slots,
            ..
        } = self;
        rotation_error.resize(n, Vec::new());
        let none = Blocks::new();
        for (s, seg) in skeleton.segments.iter().enumerate() {
            // the joint centre is observed point `s`
            let origin = s;
            let parent_rot = seg.parent.map_or(Matrix3::identity(), |p| rotations[p]);
            let mut error = std::mem::take(&mut rotation_error[s]);
            error.clear();
            let parent_error = seg.parent.map_or(&none, |p| &rotation_error[p]);
            match &segments[s] {
                Recovery::Hinge {
                    axis,
                    points,
                    across,
                } => {
                    let a = parent_rot * axis;
                    let r = rotations[s];
                    // δq = Σ cᵢ·(eᵢ − e₀) − a·ω_p, cᵢ = a × (R uᵢ) / S; its own points are
                    // neither its joint centre nor its parent's points, which may include the centre
                    angle.clear();
                    let mut total = Vector3::<f64>::zeros();
                    let across = across.max(1e-12);
                    for (k, l) in points {
                        let c = a.cross(&(r * (l - axis * axis.dot(l)))) / across;
                        slots.push(angle, *k, c);
                        total += c;
                    }
                    slots.push(angle, origin, -total);
                    for (k, b) in parent_error {
                        slots.add(angle, *k, -(b.transpose() * a));
                    }
                    slots.forget(angle);
                    let var: f64 = angle.iter().map(|(_, c)| c.norm_squared()).sum();
                    gains[seg.dofs[0]] = var.sqrt().min(MAX_GAIN);
                    // ω = ω_p + a δq
                    error.extend_from_slice(parent_error);
                    slots.note(&error);
                    for (k, c) in angle.iter() {
                        slots.add(&mut error, *k, a * c.transpose());
                    }
                    slots.forget(&error);
                }
                Recovery::Fit {
                    points,
                    inverse_inertia,
                } => {
                    let r = rotations[s];
                    let w = r * inverse_inertia * r.transpose();
                    let mut sum = Vector3::<f64>::zeros();
                    for (k, l) in points {
                        let m = r * l;
                        slots.add(&mut error, *k, w * m.cross_matrix());
                        sum += m;
                    }
                    slots.add(&mut error, origin, -(w * sum.cross_matrix()));
                    slots.forget(&error);
                    if seg.dofs.len() == 3 {
                        let axis = |k: usize| skeleton.dofs[seg.dofs[k]].axis;
                        let r1 = axis_rotation(&axis(0), angles[seg.dofs[0]]);
                        let r2 = axis_rotation(&axis(1), angles[seg.dofs[1]]);
                        let j = Matrix3::from_columns(&[axis(0), r1 * axis(1), r1 * r2 * axis(2)]);
                        if let Some(inv) = j.try_inverse() {
                            // δq = J⁻¹ R_pᵀ (ω − ω_p)
                            let to_angles = inv * parent_rot.transpose();
                            relative.clone_from(&error);
                            slots.note(relative);
                            for (k, b) in parent_error {
                                slots.add(relative, *k, -b);
                            }
                            slots.forget(relative);
                            let mut var = Vector3::<f64>::zeros();
                            for (_, b) in relative.iter() {
                                let q = to_angles * b;
                                for i in 0..3 {
                                    var[i] += q.row(i).norm_squared();
                                }
                            }
                            for i in 0..3 {
                                gains[seg.dofs[i]] = var[i].sqrt().min(MAX_GAIN);
                            }
                        }
                    }
                }
                Recovery::Parent => error.extend_from_slice(parent_error),
            }
            rotation_error[s] = error;
        }
    }
}

/// Where each point's entry is in the list being built: a sum into a list of per-point terms
/// finds its entry at once, where a search along the list made a deep segment's propagation
/// quadratic in its points. Entries are noted as they are pushed and forgotten when the list is done.
#[derive(Clone, Debug, PartialEq, Default)]
struct Slots {
    at: Vec<usize>,
}

impl Slots {
    const NONE: usize = usize::MAX;

    fn slot(&mut self, point: usize) -> &mut usize {
        if point >= self.at.len() {
            self.at.resize(point + 1, Self::NONE);
        }
        &mut self.at[point]
    }

    /// `list[point] += m`, or a new entry for it.
    fn add<M: std::ops::AddAssign + Copy>(
        &mut self,
        list: &mut Vec<(usize, M)>,
        point: usize,
        m: M,
    ) {
        let len = list.len();
        let slot = self.slot(point);
        if *slot == Self::NONE {
            *slot = len;
            list.push((point, m));
        } else {
            list[*slot].1 += m;
        }
    }

    /// A new entry for `point`, which has none.
    fn push<M>(&mut self, list: &mut Vec<(usize, M)>, point: usize, m: M) {
        *self.slot(point) = list.len();
        list.push((point, m));
    }

    /// Note the entries of a list built elsewhere.
    fn note<M>(&mut self, list: &[(usize, M)]) {
        for (i, (k, _)) in list.iter().enumerate() {
            *self.slot(*k) = i;
        }
    }

    /// Forget the list's entries.
    fn forget<M>(&mut self, list: &[(usize, M)]) {
        for (k, _) in list {
            self.at[*k] = Self::NONE;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::kinematics::{Placement, forward};
    use crate::brain::temporal_cortex::{RecoveryScratch, frame_points, recover_angles};

    /// Deterministic standard normal samples (Box–Muller over an LCG).
    struct Gauss(u64);
    impl Gauss {
        fn unit(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        }
        fn sample(&mut self) -> f64 {
            let (a, b) = (self.unit(), self.unit());
            (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
        }
    }

    /// Predicted and Monte Carlo standard deviations of every angle at pose `q` under `sigma` of noise.
    fn predicted_and_measured(q: &[f64], sigma: f64, samples: usize) -> Vec<(f64, f64)> {
        let s = Skeleton::humanoid();
        let frames = frame_points(&s);
        let clean = forward(&s, &Placement::default(), q).observed_points(&s);
        let mut scratch = RecoveryScratch::default();
        let mut angles = Vec::new();
        recover_angles(&s, &frames, &clean, &mut angles, &mut scratch);
        let mut geometry = NoiseGeometry::new(&s, &frames);
        let mut gains = Vec::new();
        geometry.gains(&s, scratch.rotations(), &angles, &mut gains);
        let mut g = Gauss(7);
        let (mut sum, mut sum2) = (vec![0.0; q.len()], vec![0.0; q.len()]);
        for _ in 0..samples {
            let noisy: Vec<Vector3<f64>> = clean
                .iter()
                .map(|p| p + Vector3::new(g.sample(), g.sample(), g.sample()) * sigma)
                .collect();
            recover_angles(&s, &frames, &noisy, &mut angles, &mut scratch);
            for d in 0..q.len() {
                // about the clean value: wrap-around cannot occur at these noise levels
                let e = angles[d] - q[d];
                sum[d] += e;
                sum2[d] += e * e;
            }
        }
        (0..q.len())
            .map(|d| {
                let m = sum[d] / samples as f64;
                (gains[d] * sigma, (sum2[d] / samples as f64 - m * m).sqrt())
            })
            .collect()
    }

    #[test]
    fn the_gains_predict_how_the_noise_of_every_angle_changes_with_the_pose() {
        let s = Skeleton::humanoid();
        let sigma = 0.0005;
        let rest = predicted_and_measured(&vec![0.0; s.dof_count()], sigma, 3000);
        let mut g = Gauss(3);
        // random poses well inside the joint ranges (the Tait–Bryan middle angles away from ±90°)
        for trial in 0..4 {
            let q: Vec<f64> = s
                .dofs
                .iter()
                .map(|d| 0.5 * (d.min + d.max) + 0.3 * (d.max - d.min) * (g.unit() - 0.5))
                .collect();
            let mut worst = (1.0f64, 1.0f64, String::new());
            for (d, (&(p0, m0), (p, m))) in rest
                .iter()
                .zip(predicted_and_measured(&q, sigma, 3000))
                .enumerate()
            {
                // first order holds where the noise is small: a few degrees at most
                if m.max(m0) > 3f64.to_radians() {
                    continue;
                }
                let off = |r: f64| r.max(1.0 / r);
                // the absolute gain, to first order (within 20 %; a constant factor per joint would be
                // absorbed by constancy's per-joint noise estimate anyway)
                let absolute = off(p / m);
                // what constancy uses: how the noise changes from rest to this pose
                let change = off((p / p0) / (m / m0));
                if absolute > worst.0 || change > worst.1 {
                    worst = (
                        worst.0.max(absolute),
                        worst.1.max(change),
                        format!(
                            "{}: {p:e} vs {m:e}, at rest {p0:e} vs {m0:e}",
                            s.dofs[d].name
                        ),
                    );
                }
            }
            assert!(
                worst.0 < 1.2,
                "trial {trial}: absolute off by {}: {}",
                worst.0,
                worst.2
            );
            assert!(
                worst.1 < 1.1,
                "trial {trial}: change off by {}: {}",
                worst.1,
                worst.2
            );
        }
    }

    #[test]
    fn a_shoulder_raised_sideways_sees_its_flexion_more_noisily() {
        let s = Skeleton::humanoid();
        let flexion = s.dof_index("left_shoulder.flexion").unwrap();
        let abduction = s.dof_index("left_shoulder.abduction").unwrap();
        let gain_at = |abducted: f64| {
            let mut q = vec![0.0; s.dof_count()];
            q[abduction] = abducted.to_radians();
            predicted_and_measured(&q, 0.0005, 1)[flexion].0
        };
        // the measured 0.7° → 2.4° at 3 mm (module doc): several times noisier
        assert!(gain_at(60.0) > 2.5 * gain_at(0.0));
    }
}
