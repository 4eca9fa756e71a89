//! Inverse kinematics for posing (pure, nalgebra): put a point of a limb where the teacher drags it.
//!
//! A *handle* is a point on a segment (the hand's palm, the elbow, the foot, the knee, the head) and the
//! chain of DOF that move it (the shoulder and elbow for the hand, the shoulder for the elbow, …). The
//! solver is damped least squares (Wampler 1986; Buss 2004, eq. 11):
//!
//! `Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e`,  `e = target − p(q)`,
//!
//! (the error `e` clamped to [`MAX_STEP`]), with the analytic Jacobian of a revolute DOF `J_d = a_d × (p − o_d)` (its world axis `a_d` through its
//! joint centre `o_d`, [`super::kinematics::Pose::dof_axis`]). After each step the angles are clamped to
//! the skeleton's limits, so a limit is never violated; an unreachable target ends as close as the chain
//! allows (λ keeps the steps bounded near singular, stretched poses, so nothing becomes NaN). Only the
//! chain's DOF change.

use nalgebra::{Matrix3, Vector3};

use super::kinematics::{Placement, forward};
use super::skeleton::Skeleton;

/// A draggable point and the DOF that move it.
#[derive(Clone, Debug, PartialEq)]
pub struct Handle {
    /// What the teacher sees it as (`left hand`).
    pub name: String,
    /// The segment the point is on, and the point in that segment's frame.
    pub segment: usize,
    pub point: Vector3<f64>,
    /// DOF the solver may change.
    pub chain: Vec<usize>,
}

/// Damping λ (m): large enough to keep steps bounded at full stretch, small enough to converge in a
/// few dozen iterations.
pub const DAMPING: f64 = 0.02;
/// Iterations of one solve.
pub const ITERATIONS: usize = 100;
/// The longest move of the handle one iteration aims for (m): the error is clamped to it (Buss & Kim
/// 2005's clamping), as a full Gauss–Newton step overshoots a far target.
pub const MAX_STEP: f64 = 0.08;

/// The DOF of the joints named, in order.
fn dofs_of(skeleton: &Skeleton, joints: &[&str]) -> Vec<usize> {
    joints
        .iter()
        .filter_map(|j| skeleton.segment_index(j))
        .flat_map(|s| skeleton.segments[s].dofs.clone())
        .collect()
}

/// The handle for a picked segment: the upper arm drags the elbow, the forearm, hand and fingers drag
/// the hand, the thigh the knee, the shank and foot the foot, the neck and head the head, the trunk the
/// chest. `None` for the pelvis (it is supported, not posed).
pub fn handle_for(skeleton: &Skeleton, segment: usize) -> Option<Handle> {
    let name = skeleton.segments.get(segment)?.name.as_str();
    let side = if name.starts_with("left_") {
        "left"
    } else if name.starts_with("right_") {
        "right"
    } else {
        ""
    };
    let joint = name.split_once('_').map(|(_, j)| j).unwrap_or(name);
    let seg = |j: &str| skeleton.segment_index(&format!("{side}_{j}"));
    let end_of = |s: usize| skeleton.segments[s].end;
    let (label, at, point, chain): (String, usize, Vector3<f64>, Vec<usize>) = match (side, joint) {
        ("", "pelvis") => return None,
        ("", "waist") => {
            let s = skeleton.segment_index("waist")?;
            ("chest".into(), s, end_of(s), dofs_of(skeleton, &["waist"]))
        }
        ("", "neck" | "head") => {
            let s = skeleton.segment_index("head")?;
            (
                "head".into(),
                s,
                end_of(s),
                dofs_of(skeleton, &["neck", "head"]),
            )
        }
        (_, "shoulder") => {
            let s = seg("shoulder")?;
            (
                format!("{side} elbow"),
                s,
                end_of(s),
                dofs_of(skeleton, &[&format!("{side}_shoulder")]),
            )
        }
        (_, "hip") => {
            let s = seg("hip")?;
            (
                format!("{side} knee"),
                s,
                end_of(s),
                dofs_of(skeleton, &[&format!("{side}_hip")]),
            )
        }
        (_, "knee" | "ankle") => {
            let s = seg("ankle")?;
            (
                format!("{side} foot"),
                s,
                end_of(s) * 0.5,
                dofs_of(skeleton, &[&format!("{side}_hip"), &format!("{side}_knee")]),
            )
        }
        (s, _) if !s.is_empty() => {
            // the forearm, the hand and its fingers: the palm
            let w = seg("wrist")?;
            (
                format!("{side} hand"),
                w,
                end_of(w) * 0.5,
                dofs_of(
                    skeleton,
                    &[&format!("{side}_shoulder"), &format!("{side}_elbow")],
                ),
            )
        }
        _ => return None,
    };
    Some(Handle {
        name: label,
        segment: at,
        point,
        chain,
    })
}

/// The twist DOF of a picked segment's joint (the one about the segment's long axis: a shoulder's,
/// hip's, waist's, neck's or head's rotation, a wrist's pronation, an ankle's rotation), if it has one.
pub fn twist_dof(skeleton: &Skeleton, segment: usize) -> Option<usize> {
    let seg = skeleton.segments.get(segment)?;
    seg.dofs.iter().copied().find(|&d| {
        let n = &skeleton.dofs[d].name;
        n.ends_with(".rotation") || n.ends_with(".pronation")
    })
}

/// Where a handle's point is in the world for these angles.
pub fn handle_position(
    skeleton: &Skeleton,
    placement: &Placement,
    angles: &[f64],
    handle: &Handle,
) -> Vector3<f64> {
    forward(skeleton, placement, angles).point(handle.segment, &handle.point)
}

/// A solve that ends this close (m) is taken; a farther one is retried from other starts.
pub const REACHED: f64 = 0.002;

/// Damped-least-squares IK: angles (a copy of `angles` with only the chain's DOF changed, each inside
/// its limits) that bring the handle's point as close to `target` as the chain allows. The solve
/// starts from the current pose (a drag stays near where it was); when joint limits trap it short of
/// the target it is retried from the chain's quarter, half and three-quarter ranges, and the closest
/// result is kept.
pub fn solve(
    skeleton: &Skeleton,
    placement: &Placement,
    angles: &[f64],
    handle: &Handle,
    target: &Vector3<f64>,
) -> Vec<f64> {
    let mut best = descend(skeleton, placement, angles.to_vec(), handle, target);
    for fraction in [0.5, 0.25, 0.75] {
        if best.0 < REACHED {
            break;
        }
        let mut start = angles.to_vec();
        for &d in &handle.chain {
            let dof = &skeleton.dofs[d];
            start[d] = dof.min + fraction * (dof.max - dof.min);
        }
        let tried = descend(skeleton, placement, start, handle, target);
        if tried.0 < best.0 {
            best = tried;
        }
    }
    best.1
}

/// One damped-least-squares descent from `q`: the distance reached and the angles.
fn descend(
    skeleton: &Skeleton,
    placement: &Placement,
    mut q: Vec<f64>,
    handle: &Handle,
    target: &Vector3<f64>,
) -> (f64, Vec<f64>) {
    if handle.chain.is_empty() || !target.iter().all(|v| v.is_finite()) {
        return (f64::INFINITY, q);
    }
    let mut best = (f64::INFINITY, q.clone());
    for _ in 0..ITERATIONS {
        let pose = forward(skeleton, placement, &q);
        let p = pose.point(handle.segment, &handle.point);
        let e = target - p;
        let err = e.norm();
        if err < best.0 {
            best = (err, q.clone());
        }
        if err < 1e-5 {
            break;
        }
        // J (3 × n), column d: a_d × (p − o_d)
        let cols: Vec<Vector3<f64>> = handle
            .chain
            .iter()
            .map(|&d| {
                let axis = pose.dof_axis(skeleton, d);
                let o = pose.origin[skeleton.dofs[d].segment];
                axis.cross(&(p - o))
            })
            .collect();
        let mut jjt = Matrix3::zeros();
        for c in &cols {
            jjt += c * c.transpose();
        }
        jjt += Matrix3::identity() * (DAMPING * DAMPING);
        let Some(inv) = jjt.try_inverse() else { break };
        // a far target is approached in steps the linearisation holds for
        let y = inv * (e * (MAX_STEP / err).min(1.0));
        for (k, &d) in handle.chain.iter().enumerate() {
            let dof = &skeleton.dofs[d];
            q[d] = (q[d] + cols[k].dot(&y)).clamp(dof.min, dof.max);
        }
    }
    let pose = forward(skeleton, placement, &q);
    let err = (target - pose.point(handle.segment, &handle.point)).norm();
    if err < best.0 { (err, q) } else { best }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn setup() -> (Skeleton, Placement) {
        (Skeleton::humanoid(), Placement::default())
    }

    #[test]
    fn handles_name_the_limb_and_move_only_its_chain() {
        let (sk, _) = setup();
        let hand = handle_for(&sk, sk.segment_index("left_index_2").unwrap()).unwrap();
        assert_eq!(hand.name, "left hand");
        assert_eq!(hand.chain.len(), 4, "shoulder (3) and elbow (1)");
        assert!(
            hand.chain
                .iter()
                .all(|&d| sk.dofs[d].name.starts_with("left_"))
        );
        let knee = handle_for(&sk, sk.segment_index("right_hip").unwrap()).unwrap();
        assert_eq!(knee.name, "right knee");
        assert!(handle_for(&sk, 0).is_none(), "the pelvis is supported");
        let twist = twist_dof(&sk, sk.segment_index("left_shoulder").unwrap()).unwrap();
        assert_eq!(sk.dofs[twist].name, "left_shoulder.rotation");
        assert!(twist_dof(&sk, sk.segment_index("left_elbow").unwrap()).is_none());
    }

    #[test]
    fn a_reachable_target_is_reached_within_a_centimetre() {
        let (sk, pl) = setup();
        let hand = handle_for(&sk, sk.segment_index("right_wrist").unwrap()).unwrap();
        // a pose the chain can take: its hand position is reachable by construction
        let mut goal = vec![0.0; sk.dof_count()];
        for (name, deg) in [
            ("right_shoulder.flexion", 60.0),
            ("right_shoulder.abduction", 30.0),
            ("right_elbow.flexion", 70.0),
        ] {
            goal[sk.dof_index(name).unwrap()] = f64::to_radians(deg);
        }
        let target = handle_position(&sk, &pl, &goal, &hand);
        let rest = vec![0.0; sk.dof_count()];
        let q = solve(&sk, &pl, &rest, &hand, &target);
        let reached = handle_position(&sk, &pl, &q, &hand);
        assert!(
            (reached - target).norm() < 0.01,
            "{} m off",
            (reached - target).norm()
        );
        for (d, (&a, &b)) in q.iter().zip(&rest).enumerate() {
            if !hand.chain.contains(&d) {
                assert_eq!(a, b, "{} is not in the chain", sk.dofs[d].name);
            }
        }
    }

    #[test]
    fn an_unreachable_target_is_approached_without_nan() {
        let (sk, pl) = setup();
        let hand = handle_for(&sk, sk.segment_index("left_wrist").unwrap()).unwrap();
        let rest = vec![0.0; sk.dof_count()];
        let start = handle_position(&sk, &pl, &rest, &hand);
        let far = start + Vector3::new(3.0, 2.0, 1.0);
        let q = solve(&sk, &pl, &rest, &hand, &far);
        assert!(q.iter().all(|v| v.is_finite()));
        let got = handle_position(&sk, &pl, &q, &hand);
        assert!((got - far).norm() < (start - far).norm() - 0.1, "closer");
    }

    proptest! {
        #[test]
        fn reachable_targets_are_reached(f in -30.0f64..150.0, a in -20.0f64..120.0,
                                         r in -40.0f64..60.0, e in 0.0f64..140.0,
                                         side in 0usize..2) {
            let (sk, pl) = setup();
            let s = ["left", "right"][side];
            let hand = handle_for(&sk, sk.segment_index(&format!("{s}_wrist")).unwrap()).unwrap();
            let mut goal = vec![0.0; sk.dof_count()];
            for (n, deg) in [("shoulder.flexion", f), ("shoulder.abduction", a),
                             ("shoulder.rotation", r), ("elbow.flexion", e)] {
                goal[sk.dof_index(&format!("{s}_{n}")).unwrap()] = deg.to_radians();
            }
            let target = handle_position(&sk, &pl, &goal, &hand);
            let q = solve(&sk, &pl, &vec![0.0; sk.dof_count()], &hand, &target);
            let off = (handle_position(&sk, &pl, &q, &hand) - target).norm();
            prop_assert!(off < 0.01, "{off} m off");
        }

        #[test]
        fn limits_are_never_violated(x in -2.0f64..2.0, y in -1.0f64..3.0, z in -2.0f64..2.0,
                                     pick in 0usize..44) {
            let (sk, pl) = setup();
            if let Some(h) = handle_for(&sk, pick) {
                let q = solve(&sk, &pl, &vec![0.0; sk.dof_count()], &h, &Vector3::new(x, y, z));
                for (d, dof) in sk.dofs.iter().enumerate() {
                    prop_assert!(q[d].is_finite());
                    prop_assert!(q[d] >= dof.min - 1e-12 && q[d] <= dof.max + 1e-12, "{}", dof.name);
                }
            }
        }
    }
}
