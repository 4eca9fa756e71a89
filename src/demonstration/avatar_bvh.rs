//! Mimesis's own avatar as BVH, both ways (pure).
//!
//! **Writing.** The hierarchy is the skeleton's: `ROOT pelvis` (six channels, its position in metres
//! and a zero rotation: the pelvis is supported, paper §3.1), then every joint nested under its parent
//! with its `OFFSET` — the joint centre in the parent's frame at rest, in metres — and an `End Site` at
//! the far end of every leaf segment. At rest every segment frame is parallel to the world (y up, the
//! avatar facing +z), so the BVH's zero pose is the avatar's rest posture.
//!
//! Every joint has three rotation channels. **Their order is the joint's own rotation order**: the axes
//! of its DOF in the order they compose (`R = R₁(q₁)·R₂(q₂)·R₃(q₃)`, `body::skeleton`), followed, for a
//! joint with fewer than three DOF, by the remaining axes in x, y, z order, always zero. A channel's
//! value is the DOF's angle in degrees times the sign of its axis (the left shoulder's flexion is about
//! −x, so 30° of flexion is written `Xrotation −30`). BVH composes a joint's channels in the order
//! listed, as the avatar does, so any BVH reader (Blender's included) poses the same body.
//!
//! **Reading.** A BVH whose joints are the avatar's (the same names under the same parents) is read
//! channel by channel: each joint's rotation, whatever its channel order, is decomposed into the
//! joint's DOF angles ([`crate::body::pose::decompose`] for three DOF, the angle about the axis for
//! one), so the fingers and the twists come back, which the path through joint positions and landmarks
//! loses.

use std::fmt::Write as _;

use nalgebra::{Matrix3, Vector3};

use crate::body::skeleton::Skeleton;

/// Frames per second of a written BVH unless asked otherwise: the simulation's tick.
pub const DEFAULT_FPS: f64 = 100.0;
/// The frame rates a BVH may be written at.
pub const FPS_RANGE: (f64, f64) = (1.0, 1000.0);

/// Principal axis index (0 = x, 1 = y, 2 = z) and sign of a signed principal axis.
fn principal(axis: &Vector3<f64>) -> (usize, f64) {
    let k = (0..3)
        .max_by(|&a, &b| axis[a].abs().total_cmp(&axis[b].abs()))
        .unwrap_or(0);
    (k, axis[k].signum())
}

/// A joint's three rotation channels: (axis index, the DOF it carries with its sign, if any).
pub fn channels(skeleton: &Skeleton, segment: usize) -> [(usize, Option<(usize, f64)>); 3] {
    let seg = &skeleton.segments[segment];
    let mut out = [(0, None); 3];
    let mut used = [false; 3];
    for (slot, &d) in seg.dofs.iter().take(3).enumerate() {
        let (axis, sign) = principal(&skeleton.dofs[d].axis);
        out[slot] = (axis, Some((d, sign)));
        used[axis] = true;
    }
    let mut free = (0..3).filter(|&a| !used[a]);
    for slot in out.iter_mut().skip(seg.dofs.len().min(3)) {
        *slot = (free.next().unwrap_or(0), None);
    }
    out
}

/// The segments in the order a BVH lists them: depth first from the pelvis, children in skeleton order.
pub fn depth_first(skeleton: &Skeleton) -> Vec<usize> {
    fn visit(skeleton: &Skeleton, s: usize, out: &mut Vec<usize>) {
        out.push(s);
        for (c, seg) in skeleton.segments.iter().enumerate() {
            if seg.parent == Some(s) {
                visit(skeleton, c, out);
            }
        }
    }
    let mut out = Vec::with_capacity(skeleton.segments.len());
    for (r, seg) in skeleton.segments.iter().enumerate() {
        if seg.parent.is_none() {
            visit(skeleton, r, &mut out);
        }
    }
    out
}

const AXIS: [&str; 3] = ["Xrotation", "Yrotation", "Zrotation"];

/// `angles` (one row of DOF angles in radians per frame, `frame_time` seconds apart) as a BVH document
/// of the avatar standing with its pelvis at `pelvis` (m).
pub fn write(
    skeleton: &Skeleton,
    pelvis: Vector3<f64>,
    angles: &[Vec<f64>],
    frame_time: f64,
) -> String {
    let order = depth_first(skeleton);
    let mut out = String::from("HIERARCHY\n");
    // the hierarchy, with the nesting closed as the depth-first walk climbs back up
    let mut open: Vec<usize> = Vec::new();
    for &s in &order {
        let seg = &skeleton.segments[s];
        while let Some(&top) = open.last() {
            if Some(top) == seg.parent {
                break;
            }
            open.pop();
            let _ = writeln!(out, "{}}}", "  ".repeat(open.len()));
        }
        let pad = "  ".repeat(open.len());
        let o = seg.offset;
        if seg.parent.is_none() {
            let _ = writeln!(out, "ROOT {}\n{pad}{{", seg.name);
            let _ = writeln!(out, "{pad}  OFFSET 0.000000 0.000000 0.000000");
            let _ = writeln!(
                out,
                "{pad}  CHANNELS 6 Xposition Yposition Zposition Xrotation Yrotation Zrotation"
            );
        } else {
            let _ = writeln!(out, "{pad}JOINT {}\n{pad}{{", seg.name);
            let _ = writeln!(out, "{pad}  OFFSET {:.6} {:.6} {:.6}", o.x, o.y, o.z);
            let ch = channels(skeleton, s);
            let _ = writeln!(
                out,
                "{pad}  CHANNELS 3 {} {} {}",
                AXIS[ch[0].0], AXIS[ch[1].0], AXIS[ch[2].0]
            );
        }
        if !skeleton.segments.iter().any(|c| c.parent == Some(s)) {
            let e = seg.end;
            let _ = writeln!(
                out,
                "{pad}  End Site\n{pad}  {{\n{pad}    OFFSET {:.6} {:.6} {:.6}\n{pad}  }}",
                e.x, e.y, e.z
            );
        }
        open.push(s);
    }
    while open.pop().is_some() {
        let _ = writeln!(out, "{}}}", "  ".repeat(open.len()));
    }
    let _ = writeln!(
        out,
        "MOTION\nFrames: {}\nFrame Time: {:.6}",
        angles.len(),
        frame_time
    );
    for q in angles {
        let mut line = format!(
            "{:.6} {:.6} {:.6} 0.0000 0.0000 0.0000",
            pelvis.x, pelvis.y, pelvis.z
        );
        for &s in order
            .iter()
            .filter(|&&s| skeleton.segments[s].parent.is_some())
        {
            for (_, dof) in channels(skeleton, s) {
                let v = dof.map_or(0.0, |(d, sign)| sign * q.get(d).copied().unwrap_or(0.0));
                // (−0.0 would read the same; written as 0 it keeps the files diffable)
                let deg = v.to_degrees();
                let deg = if deg.abs() < 5e-5 { 0.0 } else { deg };
                let _ = write!(line, " {deg:.4}");
            }
        }
        out.push_str(&line);
        out.push('\n');
    }
    out
}

/// `angles` sampled every `from` seconds, resampled every `to` seconds by linear interpolation (the
/// last frame held), over the same span.
pub fn resample(angles: &[Vec<f64>], from: f64, to: f64) -> Vec<Vec<f64>> {
    if angles.is_empty() || (from - to).abs() < 1e-12 {
        return angles.to_vec();
    }
    let span = (angles.len() - 1) as f64 * from;
    let n = (span / to + 1e-9).floor() as usize + 1;
    (0..n)
        .map(|k| {
            let x = k as f64 * to / from;
            let i = (x.floor() as usize).min(angles.len() - 1);
            let j = (i + 1).min(angles.len() - 1);
            let f = x - i as f64;
            angles[i]
                .iter()
                .zip(&angles[j])
                .map(|(a, b)| a + (b - a) * f)
                .collect()
        })
        .collect()
}

/// For a BVH hierarchy (joint names and parents, `End Site`s excluded) that is the avatar's — every
/// segment present once under the same parent, nothing else — the segment of each joint.
pub fn match_hierarchy(
    skeleton: &Skeleton,
    names: &[&str],
    parents: &[Option<usize>],
) -> Option<Vec<usize>> {
    if names.len() != skeleton.segments.len() {
        return None;
    }
    let segments: Vec<usize> = names
        .iter()
        .map(|n| skeleton.segment_index(n))
        .collect::<Option<_>>()?;
    let mut seen = vec![false; skeleton.segments.len()];
    for (j, &s) in segments.iter().enumerate() {
        if std::mem::replace(&mut seen[s], true) {
            return None;
        }
        let parent = parents[j].map(|p| segments[p]);
        if parent != skeleton.segments[s].parent {
            return None;
        }
    }
    Some(segments)
}

/// The DOF angles (rad) of `segment`'s joint whose rotation relative to its parent is `r`, written into
/// `q`; each angle is brought into its DOF's range by whole turns where it can be.
pub fn joint_angles(skeleton: &Skeleton, segment: usize, r: &Matrix3<f64>, q: &mut [f64]) {
    let seg = &skeleton.segments[segment];
    let dofs = &seg.dofs;
    let raw: Vec<f64> = match dofs.len() {
        0 => Vec::new(),
        1 => {
            // Rot(axis, θ): sin θ at (k, j), cos θ at (j, j) for the cyclic (i, j, k)
            let (i, sign) = principal(&skeleton.dofs[dofs[0]].axis);
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            vec![sign * r[(k, j)].atan2(r[(j, j)])]
        }
        _ => {
            let a: Vec<&Vector3<f64>> = dofs.iter().map(|&d| &skeleton.dofs[d].axis).collect();
            if a.len() == 3 {
                crate::body::pose::decompose(r, [a[0], a[1], a[2]]).to_vec()
            } else {
                // (no joint of the avatar has two DOF: the missing third axis is taken as zero)
                let (i0, _) = principal(a[0]);
                let (i1, _) = principal(a[1]);
                let third = Vector3::ith(3 - i0 - i1, 1.0);
                crate::body::pose::decompose(r, [a[0], a[1], &third])[..2].to_vec()
            }
        }
    };
    for (&d, v) in dofs.iter().zip(raw) {
        let dof = &skeleton.dofs[d];
        let turn = std::f64::consts::TAU;
        q[d] = [v, v + turn, v - turn]
            .into_iter()
            .min_by(|a, b| {
                let off = |x: f64| (dof.min - x).max(x - dof.max).max(0.0);
                off(*a).total_cmp(&off(*b))
            })
            .unwrap_or(v);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::kinematics::joint_rotation;
    use proptest::prelude::*;

    #[test]
    fn every_joint_has_three_distinct_axes_in_its_rotation_order() {
        let sk = Skeleton::humanoid();
        for s in 1..sk.segments.len() {
            let ch = channels(&sk, s);
            let mut axes: Vec<usize> = ch.iter().map(|c| c.0).collect();
            for (slot, &d) in sk.segments[s].dofs.iter().enumerate() {
                assert_eq!(ch[slot].1.map(|c| c.0), Some(d));
            }
            axes.sort_unstable();
            assert_eq!(axes, vec![0, 1, 2], "{}", sk.segments[s].name);
        }
        // the left shoulder flexes about −x: a positive flexion is a negative Xrotation
        let ls = sk.segment_index("left_shoulder").unwrap();
        assert_eq!(
            channels(&sk, ls)[0],
            (
                0,
                Some((sk.dof_index("left_shoulder.flexion").unwrap(), -1.0))
            )
        );
    }

    #[test]
    fn the_hierarchy_is_the_avatar_s() {
        let sk = Skeleton::humanoid();
        assert_eq!(depth_first(&sk).len(), sk.segments.len());
        let text = write(&sk, Vector3::new(0.0, 0.93, 0.0), &[vec![0.0; 65]], 0.01);
        let joints = text.matches("JOINT ").count();
        assert_eq!(joints, sk.segments.len() - 1);
        let leaves = (0..sk.segments.len())
            .filter(|&s| !sk.segments.iter().any(|c| c.parent == Some(s)))
            .count();
        assert_eq!(text.matches("End Site").count(), leaves);
        assert_eq!(text.matches('{').count(), text.matches('}').count());
        assert!(text.contains("Frames: 1\nFrame Time: 0.010000\n"));
        // 6 root channels and 3 per joint on the frame line
        let line = text.lines().last().unwrap();
        assert_eq!(
            line.split_whitespace().count(),
            6 + 3 * (sk.segments.len() - 1)
        );
    }

    #[test]
    fn resampling_keeps_the_span_and_interpolates() {
        let a: Vec<Vec<f64>> = (0..11).map(|k| vec![k as f64]).collect();
        let r = resample(&a, 0.01, 0.04);
        assert_eq!(r.len(), 3);
        assert_eq!(r[1], vec![4.0]);
        let r = resample(&a, 0.01, 0.004);
        assert_eq!(r.len(), 26);
        assert!((r[1][0] - 0.4).abs() < 1e-12);
        assert_eq!(resample(&a, 0.01, 0.01), a);
    }

    fn random_pose() -> impl Strategy<Value = Vec<f64>> {
        let sk = Skeleton::humanoid();
        let ranges: Vec<_> = sk.dofs.iter().map(|d| d.min..=d.max).collect();
        ranges
    }

    proptest! {
        #[test]
        fn a_joint_s_rotation_gives_back_its_angles(q in random_pose()) {
            let sk = Skeleton::humanoid();
            let mut back = vec![0.0; q.len()];
            for s in 0..sk.segments.len() {
                let r = joint_rotation(&sk, s, &q);
                joint_angles(&sk, s, &r, &mut back);
            }
            for (d, (a, b)) in q.iter().zip(&back).enumerate() {
                prop_assert!((a - b).abs() < 1e-9, "{}: {a} → {b}", sk.dofs[d].name);
            }
        }
    }

    #[test]
    fn hierarchies_that_are_not_the_avatar_s_are_not_matched() {
        let sk = Skeleton::humanoid();
        let names: Vec<&str> = sk.segments.iter().map(|s| s.name.as_str()).collect();
        let parents: Vec<Option<usize>> = sk.segments.iter().map(|s| s.parent).collect();
        assert!(match_hierarchy(&sk, &names, &parents).is_some());
        let mut moved = parents.clone();
        let le = sk.segment_index("left_elbow").unwrap();
        moved[le] = Some(0);
        assert!(match_hierarchy(&sk, &names, &moved).is_none());
        assert!(match_hierarchy(&sk, &names[..10], &parents[..10]).is_none());
        let mut renamed = names.clone();
        renamed[3] = "Spine";
        assert!(match_hierarchy(&sk, &renamed, &parents).is_none());
    }
}
