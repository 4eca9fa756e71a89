//! Forward kinematics (pure, nalgebra): joint angles → world position of every joint, world orientation
//! of every segment, marker and centre-of-mass positions.
//!
//! Segment `s` with parent `p`: `R_s = R_p · Π_k Rot(axis_k, q_k)` and `o_s = o_p + R_p · offset_s`, with the
//! pelvis at the avatar's origin and orientation (it is supported, paper §3.1: "Balance is handled by
//! supporting the hips").

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

use super::skeleton::Skeleton;

/// The same numbers, bit for bit (NaN equal to itself, 0 and −0 apart): what a pure function of them
/// gives again, exactly — the test by which unchanged inputs are not computed again.
pub fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// Where the avatar stands: the pelvis origin in the world and its heading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    pub origin: Vector3<f64>,
    pub rotation: Matrix3<f64>,
}

impl Placement {
    /// Pelvis at `x` metres along the world x axis, at standing height, facing +z.
    pub fn at_x(x: f64) -> Self {
        Self {
            origin: Vector3::new(x, super::skeleton::PELVIS_HEIGHT, 0.0),
            rotation: Matrix3::identity(),
        }
    }
}

impl Default for Placement {
    fn default() -> Self {
        Self::at_x(0.0)
    }
}

/// World pose of every segment.
#[derive(Clone, Debug, PartialEq)]
pub struct Pose {
    /// Joint centre (segment origin) of each segment.
    pub origin: Vec<Vector3<f64>>,
    /// Orientation of each segment frame.
    pub rotation: Vec<Matrix3<f64>>,
    /// Orientation of each segment's parent frame after the rotations of the first `k` DOF of its joint,
    /// used for the world axis of DOF `k`: `axis_world(d) = partial[s][slot]·axis_d`.
    pub joint_frames: Vec<[Matrix3<f64>; 3]>,
}

/// Rotation about a unit axis by `angle` (rad). Joint axes are signed principal axes, for which the
/// matrix is written directly (the general Rodrigues form is the fallback).
pub fn axis_rotation(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let principal =
        |k: usize| axis[k].abs() == 1.0 && axis[(k + 1) % 3] == 0.0 && axis[(k + 2) % 3] == 0.0;
    let (s, c) = angle.sin_cos();
    if principal(0) {
        let s = s * axis.x;
        Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
    } else if principal(1) {
        let s = s * axis.y;
        Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
    } else if principal(2) {
        let s = s * axis.z;
        Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
    } else {
        Rotation3::from_axis_angle(&Unit::new_unchecked(*axis), angle).into_inner()
    }
}

/// `r ← r · axis_rotation(axis, angle)`. About a principal axis only two of `r`'s columns change,
/// each a combination of two (the full product adds zeros to the same sums, in the same order).
#[inline]
fn turn(r: &mut Matrix3<f64>, axis: &Vector3<f64>, angle: f64) {
    let principal =
        |k: usize| axis[k].abs() == 1.0 && axis[(k + 1) % 3] == 0.0 && axis[(k + 2) % 3] == 0.0;
    // (the column pair (i, j) rotated by the angle whose sine is s: i ← c·i + s·j, j ← c·j − s·i)
    let mut mix = |i: usize, j: usize, s: f64, c: f64| {
        let (a, b) = (r.column(i).into_owned(), r.column(j).into_owned());
        r.set_column(i, &(a * c + b * s));
        r.set_column(j, &(b * c - a * s));
    };
    if principal(0) {
        let (s, c) = angle.sin_cos();
        mix(1, 2, s * axis.x, c);
    } else if principal(1) {
        let (s, c) = angle.sin_cos();
        mix(2, 0, s * axis.y, c);
    } else if principal(2) {
        let (s, c) = angle.sin_cos();
        mix(0, 1, s * axis.z, c);
    } else {
        *r *= axis_rotation(axis, angle);
    }
}

/// The rotation of a joint relative to its parent: the product of its DOF rotations in order.
pub fn joint_rotation(skeleton: &Skeleton, segment: usize, angles: &[f64]) -> Matrix3<f64> {
    let mut r = Matrix3::identity();
    for &d in &skeleton.segments[segment].dofs {
        r *= axis_rotation(&skeleton.dofs[d].axis, angles[d]);
    }
    r
}

/// Forward kinematics of the whole body. `angles` holds one value per DOF (rad).
pub fn forward(skeleton: &Skeleton, placement: &Placement, angles: &[f64]) -> Pose {
    let n = skeleton.segments.len();
    let mut pose = Pose {
        origin: Vec::with_capacity(n),
        rotation: Vec::with_capacity(n),
        joint_frames: Vec::with_capacity(n),
    };
    forward_into(skeleton, placement, angles, &mut pose);
    pose
}

/// [`forward`] into an existing pose (no allocation after the first call).
pub fn forward_into(skeleton: &Skeleton, placement: &Placement, angles: &[f64], pose: &mut Pose) {
    let n = skeleton.segments.len();
    pose.origin.resize(n, Vector3::zeros());
    pose.rotation.resize(n, Matrix3::identity());
    pose.joint_frames.resize(n, [Matrix3::identity(); 3]);
    for (s, seg) in skeleton.segments.iter().enumerate() {
        let (parent_rot, parent_origin) = match seg.parent {
            Some(p) => (pose.rotation[p], pose.origin[p]),
            None => (placement.rotation, placement.origin),
        };
        let origin = parent_origin + parent_rot * seg.offset;
        let mut r = parent_rot;
        // (written in place: a whole `[Matrix3; 3]` assigned is a call to memcpy per segment)
        let frames = &mut pose.joint_frames[s];
        for (slot, &d) in seg.dofs.iter().enumerate() {
            frames[slot] = r;
            turn(&mut r, &skeleton.dofs[d].axis, angles[d]);
        }
        for frame in frames.iter_mut().skip(seg.dofs.len()) {
            *frame = parent_rot;
        }
        pose.origin[s] = origin;
        pose.rotation[s] = r;
    }
}

impl Pose {
    /// World position of a point given in a segment's frame.
    pub fn point(&self, segment: usize, local: &Vector3<f64>) -> Vector3<f64> {
        self.origin[segment] + self.rotation[segment] * local
    }

    /// World centre of mass of a segment.
    pub fn com(&self, skeleton: &Skeleton, segment: usize) -> Vector3<f64> {
        self.point(segment, &skeleton.segments[segment].com)
    }

    /// World axis of a DOF.
    pub fn dof_axis(&self, skeleton: &Skeleton, dof: usize) -> Vector3<f64> {
        let d = &skeleton.dofs[dof];
        self.joint_frames[d.segment][d.slot] * d.axis
    }

    /// What an observer sees, in [`Skeleton::observed_point_names`] order: every joint centre, then
    /// every marker.
    pub fn observed_points(&self, skeleton: &Skeleton) -> Vec<Vector3<f64>> {
        let mut out = Vec::with_capacity(skeleton.observed_point_count());
        self.observed_points_into(skeleton, &mut out);
        out
    }

    /// [`Pose::observed_points`] into a buffer.
    pub fn observed_points_into(&self, skeleton: &Skeleton, out: &mut Vec<Vector3<f64>>) {
        out.clear();
        out.extend(self.origin.iter().copied());
        out.extend(
            skeleton
                .markers
                .iter()
                .map(|m| self.point(m.segment, &m.local)),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::FRAC_PI_2;

    fn skel() -> Skeleton {
        Skeleton::humanoid()
    }

    fn at(s: &Skeleton, pose: &Pose, name: &str) -> Vector3<f64> {
        pose.origin[s.segment_index(name).unwrap()]
    }

    #[test]
    fn rest_pose_by_hand() {
        let s = skel();
        let pose = forward(&s, &Placement::at_x(0.0), &vec![0.0; 65]);
        // waist 0.10 above the pelvis, shoulder 0.40 above the waist and 0.19 to the left
        let shoulder = at(&s, &pose, "left_shoulder");
        assert_relative_eq!(
            shoulder,
            Vector3::new(0.19, 0.93 + 0.10 + 0.40, 0.0),
            epsilon = 1e-12
        );
        let elbow = at(&s, &pose, "left_elbow");
        assert_relative_eq!(
            elbow,
            shoulder + Vector3::new(0.0, -0.186 * 1.75, 0.0),
            epsilon = 1e-12
        );
        let knee = at(&s, &pose, "right_knee");
        assert_relative_eq!(
            knee,
            Vector3::new(-0.09, 0.93 - 0.245 * 1.75, 0.0),
            epsilon = 1e-12
        );
        // feet near the ground
        let toe = pose.observed_points(&s)
            [s.segments.len() + s.markers.iter().position(|m| m.name == "left_toe").unwrap()];
        assert!(toe.y.abs() < 0.01, "toe height {}", toe.y);
    }

    #[test]
    fn shoulder_flexion_of_90_degrees_points_the_arm_forward() {
        let s = skel();
        let mut q = vec![0.0; 65];
        q[s.dof_index("left_shoulder.flexion").unwrap()] = FRAC_PI_2;
        let pose = forward(&s, &Placement::default(), &q);
        let d = at(&s, &pose, "left_elbow") - at(&s, &pose, "left_shoulder");
        assert_relative_eq!(d, Vector3::new(0.0, 0.0, 0.186 * 1.75), epsilon = 1e-12);
    }

    #[test]
    fn abduction_raises_each_arm_to_its_own_side() {
        let s = skel();
        for (side, sign) in [("left", 1.0), ("right", -1.0)] {
            let mut q = vec![0.0; 65];
            q[s.dof_index(&format!("{side}_shoulder.abduction")).unwrap()] = FRAC_PI_2;
            let pose = forward(&s, &Placement::default(), &q);
            let d = at(&s, &pose, &format!("{side}_elbow"))
                - at(&s, &pose, &format!("{side}_shoulder"));
            assert_relative_eq!(
                d,
                Vector3::new(sign * 0.186 * 1.75, 0.0, 0.0),
                epsilon = 1e-12
            );
        }
    }

    #[test]
    fn elbow_flexion_brings_the_forearm_forward_and_knee_flexion_backward() {
        let s = skel();
        let mut q = vec![0.0; 65];
        q[s.dof_index("right_elbow.flexion").unwrap()] = FRAC_PI_2;
        q[s.dof_index("left_knee.flexion").unwrap()] = FRAC_PI_2;
        let pose = forward(&s, &Placement::default(), &q);
        let fore = at(&s, &pose, "right_wrist") - at(&s, &pose, "right_elbow");
        assert_relative_eq!(fore, Vector3::new(0.0, 0.0, 0.146 * 1.75), epsilon = 1e-12);
        let shank = at(&s, &pose, "left_ankle") - at(&s, &pose, "left_knee");
        assert_relative_eq!(
            shank,
            Vector3::new(0.0, 0.0, -0.246 * 1.75),
            epsilon = 1e-12
        );
    }

    #[test]
    fn rotations_compose_in_order_shoulder_flexion_then_rotation() {
        // Flex the shoulder 90° (arm forward), bend the elbow 90° (forearm up), then rotate the humerus
        // internally by 90°: the forearm turns from up to pointing at the midline (−x for the left arm).
        let s = skel();
        let mut q = vec![0.0; 65];
        q[s.dof_index("left_shoulder.flexion").unwrap()] = FRAC_PI_2;
        q[s.dof_index("left_elbow.flexion").unwrap()] = FRAC_PI_2;
        let pose = forward(&s, &Placement::default(), &q);
        let fore = at(&s, &pose, "left_wrist") - at(&s, &pose, "left_elbow");
        assert_relative_eq!(
            fore.normalize(),
            Vector3::new(0.0, 1.0, 0.0),
            epsilon = 1e-12
        );
        q[s.dof_index("left_shoulder.rotation").unwrap()] = FRAC_PI_2;
        let pose = forward(&s, &Placement::default(), &q);
        let fore = at(&s, &pose, "left_wrist") - at(&s, &pose, "left_elbow");
        assert_relative_eq!(
            fore.normalize(),
            Vector3::new(-1.0, 0.0, 0.0),
            epsilon = 1e-12
        );
    }

    #[test]
    fn finger_flexion_curls_toward_the_palm() {
        // Palms face the body: a flexed left finger moves toward −x, a right one toward +x.
        let s = skel();
        for (side, sign) in [("left", -1.0), ("right", 1.0)] {
            let mut q = vec![0.0; 65];
            q[s.dof_index(&format!("{side}_index_1.flexion")).unwrap()] = FRAC_PI_2;
            let pose = forward(&s, &Placement::default(), &q);
            let d = at(&s, &pose, &format!("{side}_index_2"))
                - at(&s, &pose, &format!("{side}_index_1"));
            assert_relative_eq!(d, Vector3::new(sign * 0.045, 0.0, 0.0), epsilon = 1e-12);
        }
    }

    #[test]
    fn principal_rotations_match_rodrigues() {
        for axis in [
            Vector3::x(),
            -Vector3::x(),
            Vector3::y(),
            -Vector3::y(),
            Vector3::z(),
            -Vector3::z(),
        ] {
            for angle in [0.3, -1.2, 2.9] {
                let fast = axis_rotation(&axis, angle);
                let general =
                    Rotation3::from_axis_angle(&Unit::new_unchecked(axis), angle).into_inner();
                assert_relative_eq!(fast, general, epsilon = 1e-15);
            }
        }
    }

    #[test]
    fn placement_translates_everything() {
        let s = skel();
        let q: Vec<f64> = (0..65).map(|i| 0.01 * i as f64).collect();
        let a = forward(&s, &Placement::at_x(0.0), &q);
        let b = forward(&s, &Placement::at_x(1.5), &q);
        for (pa, pb) in a.origin.iter().zip(&b.origin) {
            assert_relative_eq!(pb - pa, Vector3::new(1.5, 0.0, 0.0), epsilon = 1e-12);
        }
    }
}
