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
}
