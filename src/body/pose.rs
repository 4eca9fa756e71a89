//! Joint angles as the brain codes them, and rotations as joint angles: the shared vocabulary of both
//! avatars' sides (the imitatee's demonstration and retargeting, the imitator's temporal cortex, M1,
//! PM and both spinal cords), so that neither side reaches into the other.
//!
//! # The ± angle cells
//! Two cells per DOF — one per direction (`+` toward the upper limit, `−` toward the lower) — with
//! activity `clamp(±q/π, 0, 1)` ([`CELL_SCALE`]): the larger the angle, the stronger the cell, on one
//! scale for every joint (Billard & Matarić 2000 §2: "The larger the angle, the greater the output
//! excitation of the cell"). A direction with no range (the elbow cannot hyperextend) has a cell that
//! never fires, so a 1-DOF joint shows one or two cells and a 3-DOF joint up to six, as the paper's
//! footnote says. TC cells, M1's principal neurons and the spinal postural interneurons all use this
//! code.
//!
//! # Decomposition
//! [`decompose`] turns a joint's relative rotation into its three angles about its (signed, principal)
//! axes: the Tait–Bryan decomposition for `R = Rot(a1, q1)·Rot(a2, q2)·Rot(a3, q3)`.

use nalgebra::{Matrix3, Vector3};

use super::skeleton::{Dof, Skeleton};

/// The angle (rad) that excites a cell fully: every cell uses the same scale, so a cell's activity
/// says how large the angle is, whichever joint it belongs to (and a joint with a small range — a
/// thumb's hyperextension — does not turn a degree of visual noise into a large excitation).
pub const CELL_SCALE: f64 = std::f64::consts::PI;

/// Number of cells: two per DOF (`+`, `−`).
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

/// The two cells `[+, −]` of one DOF at angle `q` (rad), each clamped to [0, 1]; a direction the joint
/// cannot move in never fires.
pub fn dof_cells(dof: &Dof, q: f64) -> [f64; 2] {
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
    [plus, minus]
}

/// The cells' activities for joint angles: `[q/π, −q/π]` per DOF ([`dof_cells`]).
pub fn cells(skeleton: &Skeleton, angles: &[f64], out: &mut Vec<f64>) {
    out.clear();
    for (dof, &q) in skeleton.dofs.iter().zip(angles) {
        out.extend_from_slice(&dof_cells(dof, q));
    }
}

/// The signed angle encoded by a DOF's two cells (the inverse of [`dof_cells`]), inside the DOF's range.
pub fn angle_of_cells(dof: &Dof, plus: f64, minus: f64) -> f64 {
    ((plus - minus) * CELL_SCALE).clamp(dof.min, dof.max)
}

/// Write DOF `dof`'s cells for `angle` (rad, first clamped to the DOF's range) into a posture vector of
/// two cells per DOF: how a commanded posture is held.
pub fn hold_angle(skeleton: &Skeleton, posture: &mut [f64], dof: usize, angle: f64) {
    let d = &skeleton.dofs[dof];
    let [plus, minus] = dof_cells(d, angle.clamp(d.min, d.max));
    posture[2 * dof] = plus;
    posture[2 * dof + 1] = minus;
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

/// How a joint's angles are fitted to a rotation it cannot take exactly ([`fit_within_limits`]).
#[derive(Clone, Copy, Debug)]
pub struct LimitedFit<'a> {
    /// The joint's three signed principal axes, in order.
    pub axes: [&'a Vector3<f64>; 3],
    /// Each angle's range (rad).
    pub limits: [(f64, f64); 3],
    /// The bone's direction in the joint's own frame at rest.
    pub bone: Vector3<f64>,
}

impl LimitedFit<'_> {
    /// Every angle inside its range.
    fn inside(&self, q: &[f64; 3]) -> bool {
        (0..3).all(|k| q[k] >= self.limits[k].0 && q[k] <= self.limits[k].1)
    }

    /// The angles clamped to their ranges one by one.
    fn clamp(&self, q: [f64; 3]) -> [f64; 3] {
        [0, 1, 2].map(|k| q[k].clamp(self.limits[k].0, self.limits[k].1))
    }

    /// The decomposition of `target` clamped to the ranges, and whether it had to be (a cheap look at
    /// whether [`fit_within_limits`] would fit).
    pub fn clamped(&self, target: &Matrix3<f64>) -> ([f64; 3], bool) {
        let e = decompose(target, self.axes);
        (self.clamp(e), !self.inside(&e))
    }
}

/// Weight of the whole rotation against the bone's direction (‖R − T‖²_F ≈ 2θ² for a small turn θ):
/// the bone's direction first, then its twist — whether the twist was seen (a second direction) or is
/// the shortest swing's. Lower, the twist is spent on the bone's last degrees: at 0.05 the feet of the
/// CMU clips rolled 17° in a tick (their twist is the shortest swing's) and cmu_turn lost its order;
/// at 0.02 they rolled through the whole inversion range.
const ROTATION_WEIGHT: f64 = 0.25;
/// Weight of staying near the previous frame's angles (per rad²): breaks the ties near a gimbal lock
/// and along the bounds, where different angles give almost the same bone.
const CONTINUITY_WEIGHT: f64 = 1e-2;
/// How much better (in the fit's cost) a fit found afresh must be than the one followed from the
/// previous frame to be taken instead: a bone about 2.5° nearer its direction.
const SWITCH_MARGIN: f64 = 2e-3;

/// The angles inside their ranges whose rotation comes closest to `target`, and whether the exact
/// decomposition had to be left (some angle fell outside its range).
///
/// When [`decompose`] gives angles inside every range they are returned as they are. Otherwise
/// clamping each angle alone can throw the bone far from where it points (near a gimbal lock a
/// clamped twist swings the whole arm), so the angles are fitted instead, minimising
/// `|R(q)·b − T·b|² + λ‖R(q) − T‖²_F + μ|q − q_prev|²` over the box of the ranges (`b` the bone at rest,
/// `T` the target; λ = [`ROTATION_WEIGHT`]; μ = [`CONTINUITY_WEIGHT`] when the previous frame's angles
/// are given) by a damped, projected Gauss–Newton descent from the clamped decomposition, its other
/// branch and the best of a coarse grid over the ranges — and from the previous angles, whose fit is
/// kept unless one of the others is better by [`SWITCH_MARGIN`].
pub fn fit_within_limits(
    target: &Matrix3<f64>,
    fit: &LimitedFit,
    previous: Option<[f64; 3]>,
) -> ([f64; 3], bool) {
    let e = decompose(target, fit.axes);
    if fit.inside(&e) {
        return (e, false);
    }
    let clamp = |q: [f64; 3]| fit.clamp(q);
    let wrap = |a: f64| {
        (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
    };
    // the same rotation with the middle angle past ±90°
    let other = [
        wrap(e[0] + std::f64::consts::PI),
        wrap(std::f64::consts::PI - e[1]),
        wrap(e[2] + std::f64::consts::PI),
    ];
    let lambda = ROTATION_WEIGHT;
    let want = target * fit.bone;
    let rot = |k: usize, a: f64| super::kinematics::axis_rotation(fit.axes[k], a);
    // the residuals `[R·b − T·b, √λ (R − T), √μ (q − q_prev)]` and their Jacobian, with
    // ∂R/∂q_k = R_1 ⋯ [a_k]× R_k ⋯ R_3
    let s = lambda.sqrt();
    let c = CONTINUITY_WEIGHT.sqrt();
    // (the residuals of the angles `q` whose rotation is `r`)
    let residuals_of = |r: &Matrix3<f64>, q: &[f64; 3]| -> [f64; 15] {
        let mut out = [0.0; 15];
        out[..3].copy_from_slice((r * fit.bone - want).as_slice());
        for (o, (a, b)) in out[3..12].iter_mut().zip(r.iter().zip(target.iter())) {
            *o = s * (a - b);
        }
        if let Some(p) = previous {
            for k in 0..3 {
                out[12 + k] = c * (q[k] - p[k]);
            }
        }
        out
    };
    let residuals = |q: &[f64; 3], jac: Option<&mut [[f64; 3]; 15]>| -> [f64; 15] {
        let (r1, r2, r3) = (rot(0, q[0]), rot(1, q[1]), rot(2, q[2]));
        let r = r1 * r2 * r3;
        let out = residuals_of(&r, q);
        if let Some(jac) = jac {
            let dr = [
                fit.axes[0].cross_matrix() * r,
                r1 * fit.axes[1].cross_matrix() * r2 * r3,
                r1 * r2 * fit.axes[2].cross_matrix() * r3,
            ];
            for (k, d) in dr.iter().enumerate() {
                let db = d * fit.bone;
                for i in 0..3 {
                    jac[i][k] = db[i];
                }
                for (i, x) in d.iter().enumerate() {
                    jac[3 + i][k] = s * x;
                }
                for i in 0..3 {
                    jac[12 + i][k] = if previous.is_some() && i == k { c } else { 0.0 };
                }
            }
        }
        out
    };
    let cost = |r: &[f64; 15]| r.iter().map(|x| x * x).sum::<f64>();
    // projected Gauss–Newton, damped: an angle held at a bound the gradient pushes it past is left out
    // of the step
    let descend = |start: [f64; 3]| -> ([f64; 3], f64) {
        let mut q = clamp(start);
        let mut jac = [[0.0; 3]; 15];
        let mut res = residuals(&q, Some(&mut jac));
        let mut c = cost(&res);
        let mut damping = 1e-6;
        for _ in 0..40 {
            let mut jtj = Matrix3::zeros();
            let mut jtr = Vector3::zeros();
            for (row, r) in jac.iter().zip(&res) {
                for a in 0..3 {
                    jtr[a] += row[a] * r;
                    for b in 0..3 {
                        jtj[(a, b)] += row[a] * row[b];
                    }
                }
            }
            for k in 0..3 {
                let (lo, hi) = fit.limits[k];
                if (q[k] <= lo && jtr[k] > 0.0) || (q[k] >= hi && jtr[k] < 0.0) {
                    for m in 0..3 {
                        jtj[(k, m)] = 0.0;
                        jtj[(m, k)] = 0.0;
                    }
                    jtj[(k, k)] = 1.0;
                    jtr[k] = 0.0;
                }
            }
            let mut moved = false;
            while damping < 1e6 {
                let step = (jtj + Matrix3::identity() * damping)
                    .lu()
                    .solve(&(-jtr))
                    .unwrap_or_else(Vector3::zeros);
                let next = clamp([q[0] + step[0], q[1] + step[1], q[2] + step[2]]);
                let rn = residuals(&next, None);
                let cn = cost(&rn);
                if cn < c {
                    moved = c - cn > 1e-14 && step.amax() > 1e-9;
                    q = next;
                    c = cn;
                    damping = (damping * 0.1).max(1e-9);
                    break;
                }
                damping *= 10.0;
            }
            if !moved {
                break;
            }
            res = residuals(&q, Some(&mut jac));
        }
        (q, c)
    };
    // the fit followed from the previous frame's angles, unless one from the decomposition is clearly
    // better (a hysteresis: near-equal fits elsewhere would make the joint flick between them)
    let fresh = [e, other, coarse_best(fit, |r, q| cost(&residuals_of(r, q)))]
        .map(descend)
        .into_iter()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((clamp(e), f64::INFINITY));
    let best = match previous.map(descend) {
        Some(followed) if followed.1 <= fresh.1 + SWITCH_MARGIN => followed.0,
        _ => fresh.0,
    };
    (best, true)
}

/// Steps of the coarse grid a limited fit also starts from (per range): the cost has other minima at
/// the bounds, which a descent from the decomposition alone can miss.
const COARSE_STEPS: usize = 6;

/// The best of a coarse grid over the ranges (the bounds included). `cost` takes the angles' rotation
/// `R₁R₂R₃` beside them: each axis's rotations at its grid's angles, and each pair of the first two,
/// are computed once (the same products, in the same order, as for any other angles).
fn coarse_best(fit: &LimitedFit, cost: impl Fn(&Matrix3<f64>, &[f64; 3]) -> f64) -> [f64; 3] {
    let at = |k: usize, i: usize| {
        let (lo, hi) = fit.limits[k];
        lo + (hi - lo) * i as f64 / COARSE_STEPS as f64
    };
    let turns = |k: usize| -> [Matrix3<f64>; COARSE_STEPS + 1] {
        std::array::from_fn(|i| super::kinematics::axis_rotation(fit.axes[k], at(k, i)))
    };
    let (first, second, third) = (turns(0), turns(1), turns(2));
    let mut best = ([0.0; 3], f64::INFINITY);
    for (i, r1) in first.iter().enumerate() {
        for (j, r2) in second.iter().enumerate() {
            let r12 = r1 * r2;
            for (k, r3) in third.iter().enumerate() {
                let q = [at(0, i), at(1, j), at(2, k)];
                let c = cost(&(r12 * r3), &q);
                if c < best.1 {
                    best = (q, c);
                }
            }
        }
    }
    best.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::kinematics;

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
            let back = angle_of_cells(&s.dofs[d], posture[2 * d], posture[2 * d + 1]);
            assert!((back.to_degrees() - deg).abs() < 1e-9);
        }
        // outside its range an angle is held at the limit, by the same code as the cells
        let elbow = s.dof_index("left_elbow.flexion").unwrap();
        hold_angle(&s, &mut posture, elbow, -0.5);
        assert_eq!((posture[2 * elbow], posture[2 * elbow + 1]), (0.0, 0.0));
        let mut c = Vec::new();
        let mut q = vec![0.0; 65];
        q[elbow] = s.dofs[elbow].max;
        cells(&s, &q, &mut c);
        hold_angle(&s, &mut posture, elbow, 4.0);
        assert_eq!(posture[2 * elbow], c[2 * elbow]);
    }

    #[test]
    fn every_range_lies_within_half_a_turn() {
        // so a held angle's cells never saturate: hold_angle and cells agree on every DOF
        for d in &Skeleton::humanoid().dofs {
            assert!(d.min >= -CELL_SCALE && d.max <= CELL_SCALE, "{}", d.name);
        }
    }

    /// The left shoulder's axes, ranges and bone (flexion, rotation, abduction).
    fn shoulder(s: &Skeleton) -> ([Vector3<f64>; 3], [(f64, f64); 3]) {
        let seg = &s.segments[s.segment_index("left_shoulder").unwrap()];
        let dof = |k: usize| &s.dofs[seg.dofs[k]];
        (
            [0, 1, 2].map(|k| dof(k).axis),
            [0, 1, 2].map(|k| (dof(k).min, dof(k).max)),
        )
    }

    fn rotation(axes: &[Vector3<f64>; 3], q: [f64; 3]) -> Matrix3<f64> {
        kinematics::axis_rotation(&axes[0], q[0])
            * kinematics::axis_rotation(&axes[1], q[1])
            * kinematics::axis_rotation(&axes[2], q[2])
    }

    /// The fit's own cost (without continuity) of angles `q` for target `t`.
    fn fit_cost(axes: &[Vector3<f64>; 3], q: [f64; 3], t: &Matrix3<f64>) -> f64 {
        let r = rotation(axes, q);
        let bone = -Vector3::y();
        (r * bone - t * bone).norm_squared() + ROTATION_WEIGHT * (r - t).norm_squared()
    }

    #[test]
    fn a_rotation_within_the_ranges_is_decomposed_as_it_is() {
        let s = Skeleton::humanoid();
        let (axes, limits) = shoulder(&s);
        let fit = LimitedFit {
            axes: [&axes[0], &axes[1], &axes[2]],
            limits,
            bone: -Vector3::y(),
        };
        for q in [[0.3, -0.4, 1.2], [2.5, 1.0, 0.1], [-0.8, 0.0, -0.5]] {
            let (got, limited) = fit_within_limits(&rotation(&axes, q), &fit, Some([0.0; 3]));
            assert!(!limited);
            assert!(
                (0..3).all(|k| (got[k] - q[k]).abs() < 1e-9),
                "{got:?} vs {q:?}"
            );
        }
    }

    #[test]
    fn an_arm_past_its_range_points_nearer_than_its_clamped_angles() {
        // the arm across the chest, past abduction's −30°: each angle clamped alone throws the bone off
        // its direction; the fit finds the best the ranges allow, as a fine grid over them does
        let s = Skeleton::humanoid();
        let (axes, limits) = shoulder(&s);
        let bone = -Vector3::y();
        // a fixed spread of cases (no generator needed)
        let mut draw = 0.0f64;
        let mut range = |lo: f64, hi: f64| {
            draw += 1.0;
            lo + (hi - lo) * ((draw * 12.9898).sin() * 43758.5453).rem_euclid(1.0)
        };
        for case in 0..24 {
            let fit = LimitedFit {
                axes: [&axes[0], &axes[1], &axes[2]],
                limits,
                bone,
            };
            let q = [range(-1.0, 2.5), range(-1.4, 1.4), range(-1.6, -0.6)];
            let t = rotation(&axes, q);
            let (got, limited) = fit_within_limits(&t, &fit, None);
            assert!(limited, "abduction {:.0}° is past −30°", q[2].to_degrees());
            for k in 0..3 {
                assert!(got[k] >= limits[k].0 && got[k] <= limits[k].1, "{got:?}");
            }
            let e = decompose(&t, fit.axes);
            let clamped = [0, 1, 2].map(|k| e[k].clamp(limits[k].0, limits[k].1));
            let cost = fit_cost(&axes, got, &t);
            assert!(
                cost <= fit_cost(&axes, clamped, &t) + 1e-12,
                "case {case}: no better than clamping"
            );
            // a 5° grid over the ranges, refined around its best by 1°
            let grid = |centre: Option<[f64; 3]>, step: f64| {
                let axis = |k: usize| -> Vec<f64> {
                    let (lo, hi) = match centre {
                        Some(c) => (
                            (c[k] - 5.0 * step).max(limits[k].0),
                            (c[k] + 5.0 * step).min(limits[k].1),
                        ),
                        None => limits[k],
                    };
                    let n = ((hi - lo) / step).ceil() as usize;
                    (0..=n).map(|i| (lo + i as f64 * step).min(hi)).collect()
                };
                let (a, b, c) = (axis(0), axis(1), axis(2));
                let mut best = ([0.0; 3], f64::INFINITY);
                for &x in &a {
                    for &y in &b {
                        for &z in &c {
                            let v = fit_cost(&axes, [x, y, z], &t);
                            if v < best.1 {
                                best = ([x, y, z], v);
                            }
                        }
                    }
                }
                best
            };
            let coarse = grid(None, 5f64.to_radians());
            let fine = grid(Some(coarse.0), 1f64.to_radians());
            assert!(
                cost <= fine.1 + 1e-4,
                "case {case}: the fit's cost {cost:.5} is above a grid's {:.5} ({got:?} vs {:?})",
                fine.1,
                fine.0
            );
        }
    }

    #[test]
    fn a_fit_followed_from_frame_to_frame_moves_smoothly() {
        // the arm swept past its ranges, in 201 steps of a few degrees: the angles clamped alone, and the
        // best fit of each frame taken afresh, swing through most of a range in one step (the nearest
        // reachable rotation has two far-apart candidates); the fit followed from the last frame does not
        let s = Skeleton::humanoid();
        let (axes, limits) = shoulder(&s);
        let largest_step = |a: [f64; 3], b: [f64; 3], follow: bool, clamp: bool| {
            let fit = LimitedFit {
                axes: [&axes[0], &axes[1], &axes[2]],
                limits,
                bone: -Vector3::y(),
            };
            let mut previous: Option<[f64; 3]> = None;
            let mut largest = 0.0f64;
            for i in 0..=200 {
                let u = i as f64 / 200.0;
                let t = rotation(
                    &axes,
                    [0, 1, 2].map(|k| (a[k] + (b[k] - a[k]) * u).to_radians()),
                );
                let got = if clamp {
                    let e = decompose(&t, fit.axes);
                    [0, 1, 2].map(|k| e[k].clamp(limits[k].0, limits[k].1))
                } else {
                    fit_within_limits(&t, &fit, previous.filter(|_| follow)).0
                };
                if let Some(p) = previous {
                    largest =
                        largest.max((0..3).map(|k| (got[k] - p[k]).abs()).fold(0.0, f64::max));
                }
                previous = Some(got);
            }
            largest.to_degrees()
        };
        for (a, b) in [
            ([156.4, -1.8, 120.2], [69.6, 105.0, 42.1]),
            ([-2.1, 31.5, -62.8], [70.9, 114.0, 157.8]),
        ] {
            let followed = largest_step(a, b, true, false);
            let afresh = largest_step(a, b, false, false);
            let clamped = largest_step(a, b, false, true);
            assert!(followed < 8.0, "followed: a step of {followed:.1}°");
            assert!(
                afresh > 90.0 && clamped > 90.0,
                "{afresh:.1}° and {clamped:.1}°"
            );
        }
    }
}
