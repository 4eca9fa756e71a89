//! The body as a teacher poses it (pure): DOF grouped by limb, and left ↔ right mirroring.
//!
//! The skeleton's left and right sides are built with the same sign conventions (80° of
//! `left_shoulder.abduction` raises the left arm as 80° of `right_shoulder.abduction` raises the right
//! one), so a mirrored DOF takes the same angle.

use crate::body::skeleton::Skeleton;

/// The groups of the Teach panel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Limb {
    HeadAndTrunk,
    LeftArm,
    LeftHand,
    RightArm,
    RightHand,
    LeftLeg,
    RightLeg,
}

pub const LIMBS: [Limb; 7] = [
    Limb::HeadAndTrunk,
    Limb::LeftArm,
    Limb::LeftHand,
    Limb::RightArm,
    Limb::RightHand,
    Limb::LeftLeg,
    Limb::RightLeg,
];

impl Limb {
    pub fn name(self) -> &'static str {
        match self {
            Limb::HeadAndTrunk => "head and trunk",
            Limb::LeftArm => "left arm",
            Limb::LeftHand => "left hand",
            Limb::RightArm => "right arm",
            Limb::RightHand => "right hand",
            Limb::LeftLeg => "left leg",
            Limb::RightLeg => "right leg",
        }
    }

    /// The limb a DOF (`joint.motion`) belongs to.
    pub fn of(dof: &str) -> Limb {
        let joint = dof.split('.').next().unwrap_or(dof);
        let (side, part) = match joint.split_once('_') {
            Some((s @ ("left" | "right"), p)) => (s, p),
            _ => return Limb::HeadAndTrunk,
        };
        let left = side == "left";
        match part {
            "shoulder" | "elbow" | "wrist" => {
                if left {
                    Limb::LeftArm
                } else {
                    Limb::RightArm
                }
            }
            "hip" | "knee" | "ankle" => {
                if left {
                    Limb::LeftLeg
                } else {
                    Limb::RightLeg
                }
            }
            _ => {
                if left {
                    Limb::LeftHand
                } else {
                    Limb::RightHand
                }
            }
        }
    }

    /// The DOF of this limb, in skeleton order.
    pub fn dofs(self, skeleton: &Skeleton) -> Vec<usize> {
        (0..skeleton.dof_count())
            .filter(|&d| Limb::of(&skeleton.dofs[d].name) == self)
            .collect()
    }
}

/// The DOF on the other side of the body (`left_elbow.flexion` ↔ `right_elbow.flexion`); `None` for the
/// head and trunk.
pub fn counterpart(skeleton: &Skeleton, dof: usize) -> Option<usize> {
    let name = &skeleton.dofs.get(dof)?.name;
    let other = if let Some(rest) = name.strip_prefix("left_") {
        format!("right_{rest}")
    } else if let Some(rest) = name.strip_prefix("right_") {
        format!("left_{rest}")
    } else {
        return None;
    };
    skeleton.dof_index(&other)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_dof_has_one_limb_and_sides_mirror() {
        let sk = Skeleton::humanoid();
        let total: usize = LIMBS.iter().map(|l| l.dofs(&sk).len()).sum();
        assert_eq!(total, sk.dof_count());
        assert_eq!(Limb::of("left_index_2.flexion"), Limb::LeftHand);
        assert_eq!(Limb::of("right_ankle.inversion"), Limb::RightLeg);
        assert_eq!(Limb::of("neck.rotation"), Limb::HeadAndTrunk);
        assert_eq!(Limb::LeftArm.dofs(&sk).len(), 7);
        for d in 0..sk.dof_count() {
            if let Some(o) = counterpart(&sk, d) {
                assert_eq!(counterpart(&sk, o), Some(d));
                assert_eq!(sk.dofs[d].min, sk.dofs[o].min, "{}", sk.dofs[d].name);
                assert_eq!(sk.dofs[d].max, sk.dofs[o].max);
            } else {
                assert_eq!(Limb::of(&sk.dofs[d].name), Limb::HeadAndTrunk);
            }
        }
    }
}
