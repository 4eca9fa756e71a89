//! The 65-DOF humanoid of Billard & Matarić (2000) §3.1, as plain data.
//!
//! The paper: "Each has 65 degrees of freedom (DOF): hip-, shoulder-, head-, wrist-, and ankle joints have
//! 3 DOF; elbow-, finger- and knee joints have 1 DOF. Fingers have three joints, except the thumbs which
//! have only two." Those joints add up to 59 DOF (hips 6, shoulders 6, head 3, wrists 6, ankles 6, elbows
//! 2, knees 2, fingers 2 × (4 × 3 + 2) = 28). We reach 65 where a real body has the freedom: a 3-DOF
//! **waist** (lumbar spine: flexion, axial rotation, lateral bending) and a 3-DOF **neck** (lower cervical
//! spine) below the 3-DOF head (upper cervical) joint.
//!
//! # Frames and conventions
//! World: y up, the avatar faces +z, its left is +x. At rest every segment frame is parallel to the world
//! (arms hanging with palms facing the thighs, legs straight, feet forward), so a joint's axes are given
//! in its parent's frame at rest. A 3-DOF joint rotates its segment by `R_1(q_1)·R_2(q_2)·R_3(q_3)` about
//! its three axes in order; the middle axis is always the one whose range stays inside ±90°, so the
//! decomposition a viewer needs (see `brain::temporal_cortex`) is unique. Each DOF's positive direction is
//! named by the DOF (`flexion`, `abduction`, internal `rotation`, `pronation`, `dorsiflexion`,
//! `inversion`; for the midline joints `rotation` and `lateral` are to the avatar's left).
//!
//! # Anthropometry
//! A 1.75 m, 70 kg adult from Winter, *Biomechanics and Motor Control of Human Movement* (4th ed., 2009),
//! Table 4.1 (segment mass fractions, centre-of-mass positions and radii of gyration as fractions of
//! segment length) and Fig. 4.1 (segment lengths as fractions of height H): upper arm 0.186 H, forearm
//! 0.146 H, hand 0.108 H, thigh 0.245 H, leg 0.246 H, foot 0.152 H; masses hand 0.006, forearm 0.016,
//! upper arm 0.028, thigh 0.100, leg 0.0465, foot 0.0145, head and neck 0.081 (split 0.069 head, 0.012
//! neck), trunk 0.497 (pelvis 0.142, fixed, and thorax + abdomen 0.355 above the waist). The hand's 0.006
//! is split between the palm (60 %) and the fingers (by phalanx length). Joint ranges are typical active
//! ranges of motion (AAOS).
//!
//! # Markers
//! Besides every joint centre, an observer sees the paper's marker sites — head top, nose, each
//! fingertip, toe and heel — and three more we add so that no rotation is ambiguous: the lateral
//! epicondyle of each humerus and femur (`*_elbow_lateral`, `*_knee_lateral`, which reveal humeral and
//! femoral rotation when the elbow or knee is straight) and the front of the neck (`neck_front`, which
//! separates neck rotation from head rotation). With them every one of the 65 DOF is observable at every
//! pose inside the joint ranges (tested numerically); without them humeral and femoral rotation would be
//! unobservable with a straight elbow or knee, and neck rotation would be inseparable from head rotation.
//!
//! Observable is not the same as well seen through noise. An epicondyle sits 3.5–5 cm off its bone, so
//! through 10 mm of noise a humerus's rotation is some 24° uncertain a tick, and an ankle seen by a toe
//! and a heel alone (both on the foot's midline) tells its inversion poorly. So, as clinical marker sets
//! do (a wand on the upper arm and thigh, a marker on the fifth metatarsal), each side also carries an
//! **arm wand** 8 cm out from the humerus halfway down (`*_arm_wand`), a **thigh wand** 10 cm
//! out from the femur halfway down (`*_thigh_wand`) and a marker on the **foot's lateral edge**
//! (`*_foot_lateral`). They come after every other site, so the earlier sites keep their indices. Measured
//! over 216 generated scenes each (`tests/integration/generated.rs`, `MIMESIS_GENERATED=216`): with
//! 10 mm of noise 171 → 206 met every criterion; with 3 mm, where the noise of the limbs was not what
//! failed, 179 → 178 with the other sites' noise drawn as before (5 seeds lost, 4 gained).

use nalgebra::Vector3;

/// Height of the modelled adult (m).
pub const HEIGHT: f64 = 1.75;
/// Body mass of the modelled adult (kg).
pub const MASS: f64 = 70.0;
/// Height of the pelvis origin (midpoint of the hip joint centres) above the ground (m).
pub const PELVIS_HEIGHT: f64 = 0.93;

/// One degree of freedom of a joint.
#[derive(Clone, Debug, PartialEq)]
pub struct Dof {
    /// `joint.motion`, e.g. `left_shoulder.flexion`.
    pub name: String,
    /// The segment this DOF moves.
    pub segment: usize,
    /// Position of this DOF within its joint (0, 1, 2 in rotation order).
    pub slot: usize,
    /// Unit rotation axis in the parent's frame at rest (sign included).
    pub axis: Vector3<f64>,
    /// Lower and upper limit (rad).
    pub min: f64,
    pub max: f64,
}

impl Dof {
    /// The joint's name (`left_shoulder`).
    pub fn joint(&self) -> &str {
        self.name.split('.').next().unwrap_or(&self.name)
    }
}

/// A rigid segment and the joint that moves it.
#[derive(Clone, Debug, PartialEq)]
pub struct Segment {
    /// The segment is named after its joint (`left_index_2`); the root is `pelvis`.
    pub name: String,
    pub parent: Option<usize>,
    /// Joint centre in the parent's frame (m).
    pub offset: Vector3<f64>,
    /// Indices of this joint's DOF in rotation order.
    pub dofs: Vec<usize>,
    /// Segment length (m) and the local vector from the joint to the segment's far end (for drawing).
    pub length: f64,
    pub end: Vector3<f64>,
    pub mass: f64,
    /// Centre of mass in the segment frame (m).
    pub com: Vector3<f64>,
    /// Radius of gyration about the centre of mass, transverse to the long axis (m).
    pub gyration: f64,
    /// Visual / axial radius (m): axial moment m·r²/2.
    pub radius: f64,
}

/// A marker site fixed on a segment.
#[derive(Clone, Debug, PartialEq)]
pub struct Marker {
    pub name: String,
    pub segment: usize,
    pub local: Vector3<f64>,
}

/// The whole body description.
#[derive(Clone, Debug, PartialEq)]
pub struct Skeleton {
    pub segments: Vec<Segment>,
    pub dofs: Vec<Dof>,
    pub markers: Vec<Marker>,
}

/// Identity of this skeleton in save files: bump when the DOF list changes.
pub const SKELETON_ID: &str = "mimesis-humanoid-65dof-v1";

fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
    Vector3::new(x, y, z)
}

struct Builder {
    s: Skeleton,
}

/// A DOF to add: motion name, axis, limits in degrees.
type DofSpec = (&'static str, Vector3<f64>, f64, f64);

impl Builder {
    #[allow(clippy::too_many_arguments)]
    fn segment(
        &mut self,
        name: &str,
        parent: Option<&str>,
        offset: Vector3<f64>,
        dofs: &[DofSpec],
        end: Vector3<f64>,
        mass: f64,
        com_fraction: f64,
        gyration_fraction: f64,
        radius: f64,
    ) -> usize {
        let parent = parent.map(|p| self.index(p));
        let index = self.s.segments.len();
        let mut dof_indices = Vec::new();
        for (slot, (motion, axis, min, max)) in dofs.iter().enumerate() {
            dof_indices.push(self.s.dofs.len());
            self.s.dofs.push(Dof {
                name: format!("{name}.{motion}"),
                segment: index,
                slot,
                axis: axis.normalize(),
                min: min.to_radians(),
                max: max.to_radians(),
            });
        }
        let length = end.norm();
        self.s.segments.push(Segment {
            name: name.to_string(),
            parent,
            offset,
            dofs: dof_indices,
            length,
            end,
            mass,
            com: end * com_fraction,
            gyration: gyration_fraction * length,
            radius,
        });
        index
    }

    fn index(&self, name: &str) -> usize {
        self.s
            .segments
            .iter()
            .position(|s| s.name == name)
            .unwrap_or_else(|| panic!("segment {name} defined before use"))
    }

    fn marker(&mut self, name: &str, segment: &str, local: Vector3<f64>) {
        let segment = self.index(segment);
        self.s.markers.push(Marker {
            name: name.to_string(),
            segment,
            local,
        });
    }
}

/// Phalanx lengths (m) of index, middle, ring, little (three each) and thumb (two).
const FINGERS: [(&str, [f64; 3], f64); 4] = [
    ("index", [0.045, 0.025, 0.020], 0.030),
    ("middle", [0.050, 0.030, 0.022], 0.010),
    ("ring", [0.046, 0.028, 0.020], -0.010),
    ("little", [0.036, 0.020, 0.018], -0.030),
];
const THUMB: [f64; 2] = [0.035, 0.030];
/// Wrist to the metacarpophalangeal joints (palm length, m), per finger.
const PALM: [f64; 4] = [0.092, 0.095, 0.090, 0.083];

impl Skeleton {
    /// The standard avatar.
    pub fn humanoid() -> Self {
        let h = HEIGHT;
        let m = MASS;
        let mut b = Builder {
            s: Skeleton {
                segments: Vec::new(),
                dofs: Vec::new(),
                markers: Vec::new(),
            },
        };
        let x = v(1.0, 0.0, 0.0);
        let y = v(0.0, 1.0, 0.0);
        let z = v(0.0, 0.0, 1.0);
        // Pelvis: supported, fixed in the world. Its "end" points up to the waist.
        b.segment(
            "pelvis",
            None,
            v(0.0, 0.0, 0.0),
            &[],
            v(0.0, 0.10, 0.0),
            0.142 * m,
            0.5,
            0.3,
            0.13,
        );
        b.segment(
            "waist",
            Some("pelvis"),
            v(0.0, 0.10, 0.0),
            &[
                ("flexion", x, -30.0, 70.0),
                ("rotation", y, -40.0, 40.0),
                ("lateral", -z, -35.0, 35.0),
            ],
            v(0.0, 0.43, 0.0),
            0.355 * m,
            0.5,
            0.30,
            0.15,
        );
        b.segment(
            "neck",
            Some("waist"),
            v(0.0, 0.43, 0.0),
            &[
                ("flexion", x, -40.0, 50.0),
                ("rotation", y, -60.0, 60.0),
                ("lateral", -z, -35.0, 35.0),
            ],
            v(0.0, 0.115, 0.0),
            0.012 * m,
            0.5,
            0.3,
            0.05,
        );
        b.segment(
            "head",
            Some("neck"),
            v(0.0, 0.115, 0.0),
            &[
                ("flexion", x, -30.0, 30.0),
                ("rotation", y, -25.0, 25.0),
                ("lateral", -z, -15.0, 15.0),
            ],
            v(0.0, 0.175, 0.0),
            0.069 * m,
            0.40,
            0.30,
            0.09,
        );
        b.marker("head_top", "head", v(0.0, 0.175, 0.0));
        b.marker("nose", "head", v(0.0, 0.05, 0.10));
        b.marker("neck_front", "neck", v(0.0, 0.06, 0.05));

        for (side, sx) in [("left", 1.0), ("right", -1.0)] {
            let n = |part: &str| format!("{side}_{part}");
            // Arm. Signs: flexion (forward) is about −x on both sides; abduction about +z on the left,
            // −z on the right; internal rotation about −y on the left, +y on the right.
            b.segment(
                &n("shoulder"),
                Some("waist"),
                v(0.19 * sx, 0.40, 0.0),
                &[
                    ("flexion", -x, -50.0, 180.0),
                    ("rotation", -y * sx, -70.0, 80.0),
                    ("abduction", z * sx, -30.0, 170.0),
                ],
                v(0.0, -0.186 * h, 0.0),
                0.028 * m,
                0.436,
                0.322,
                0.045,
            );
            b.segment(
                &n("elbow"),
                Some(&n("shoulder")),
                v(0.0, -0.186 * h, 0.0),
                &[("flexion", -x, 0.0, 150.0)],
                v(0.0, -0.146 * h, 0.0),
                0.016 * m,
                0.430,
                0.303,
                0.035,
            );
            // Wrist: pronation first (it belongs to the forearm), then flexion toward the palm (which faces
            // the body: −x on the left), then radial deviation (toward the thumb, forward).
            b.segment(
                &n("wrist"),
                Some(&n("elbow")),
                v(0.0, -0.146 * h, 0.0),
                &[
                    ("pronation", -y * sx, -80.0, 80.0),
                    ("flexion", -z * sx, -70.0, 80.0),
                    ("deviation", -x, -30.0, 20.0),
                ],
                v(0.0, -0.095, 0.0),
                0.006 * m * 0.6,
                0.5,
                0.297,
                0.035,
            );
            let finger_mass_total = 0.006 * m * 0.4;
            let total_length: f64 = FINGERS.iter().map(|f| f.1.iter().sum::<f64>()).sum::<f64>()
                + THUMB.iter().sum::<f64>();
            for (k, (finger, phalanges, fz)) in FINGERS.iter().enumerate() {
                let mut parent = n("wrist");
                for (j, len) in phalanges.iter().enumerate() {
                    let name = n(&format!("{finger}_{}", j + 1));
                    let offset = if j == 0 {
                        v(0.0, -PALM[k], *fz)
                    } else {
                        v(0.0, -phalanges[j - 1], 0.0)
                    };
                    let (lo, hi) = [(-20.0, 90.0), (0.0, 100.0), (0.0, 80.0)][j];
                    b.segment(
                        &name,
                        Some(&parent),
                        offset,
                        &[("flexion", -z * sx, lo, hi)],
                        v(0.0, -len, 0.0),
                        finger_mass_total * len / total_length,
                        0.5,
                        0.289,
                        0.009,
                    );
                    parent = name;
                }
                b.marker(
                    &n(&format!("{finger}_tip")),
                    &parent,
                    v(0.0, -phalanges[2], 0.0),
                );
            }
            // Thumb: on the palm's front edge, pointing down and forward; flexes across the palm.
            let thumb_dir = v(0.0, -0.8, 0.6).normalize();
            let mut parent = n("wrist");
            for (j, len) in THUMB.iter().enumerate() {
                let name = n(&format!("thumb_{}", j + 1));
                let offset = if j == 0 {
                    v(-0.012 * sx, -0.030, 0.035)
                } else {
                    thumb_dir * THUMB[j - 1]
                };
                let (lo, hi) = [(-10.0, 60.0), (-10.0, 80.0)][j];
                b.segment(
                    &name,
                    Some(&parent),
                    offset,
                    &[("flexion", -z * sx, lo, hi)],
                    thumb_dir * *len,
                    finger_mass_total * len / total_length,
                    0.5,
                    0.289,
                    0.010,
                );
                parent = name;
            }
            b.marker(&n("thumb_tip"), &parent, thumb_dir * THUMB[1]);
            b.marker(
                &n("elbow_lateral"),
                &n("shoulder"),
                v(0.035 * sx, -0.186 * h, 0.0),
            );
        }
        for (side, sx) in [("left", 1.0), ("right", -1.0)] {
            let n = |part: &str| format!("{side}_{part}");
            b.segment(
                &n("hip"),
                Some("pelvis"),
                v(0.09 * sx, 0.0, 0.0),
                &[
                    ("flexion", -x, -30.0, 120.0),
                    ("rotation", -y * sx, -45.0, 45.0),
                    ("abduction", z * sx, -30.0, 45.0),
                ],
                v(0.0, -0.245 * h, 0.0),
                0.100 * m,
                0.433,
                0.323,
                0.07,
            );
            b.segment(
                &n("knee"),
                Some(&n("hip")),
                v(0.0, -0.245 * h, 0.0),
                &[("flexion", x, 0.0, 150.0)],
                v(0.0, -0.246 * h, 0.0),
                0.0465 * m,
                0.433,
                0.302,
                0.05,
            );
            b.segment(
                &n("ankle"),
                Some(&n("knee")),
                v(0.0, -0.246 * h, 0.0),
                &[
                    ("dorsiflexion", -x, -50.0, 20.0),
                    ("rotation", y * sx, -30.0, 30.0),
                    ("inversion", -z * sx, -20.0, 30.0),
                ],
                v(0.0, -0.04, 0.152 * h - 0.05),
                0.0145 * m,
                0.5,
                0.475,
                0.04,
            );
            b.marker(&n("toe"), &n("ankle"), v(0.0, -0.065, 0.152 * h - 0.05));
            b.marker(&n("heel"), &n("ankle"), v(0.0, -0.065, -0.05));
            b.marker(&n("knee_lateral"), &n("hip"), v(0.05 * sx, -0.245 * h, 0.0));
        }
        // Wands, after every other site so that the earlier ones keep their indices.
        for (side, sx) in [("left", 1.0), ("right", -1.0)] {
            let n = |part: &str| format!("{side}_{part}");
            b.marker(&n("arm_wand"), &n("shoulder"), v(0.08 * sx, -0.1 * h, 0.0));
            b.marker(&n("thigh_wand"), &n("hip"), v(0.1 * sx, -0.13 * h, 0.0));
            b.marker(&n("foot_lateral"), &n("ankle"), v(0.045 * sx, -0.055, 0.07));
        }
        b.s
    }

    /// Number of DOF.
    pub fn dof_count(&self) -> usize {
        self.dofs.len()
    }

    /// Index of a DOF by name.
    pub fn dof_index(&self, name: &str) -> Option<usize> {
        self.dofs.iter().position(|d| d.name == name)
    }

    /// Index of a segment by name.
    pub fn segment_index(&self, name: &str) -> Option<usize> {
        self.segments.iter().position(|s| s.name == name)
    }

    /// Segment indices of the subtree rooted at `segment` (itself included).
    pub fn subtree(&self, segment: usize) -> Vec<usize> {
        let mut out = vec![segment];
        let mut k = 0;
        while k < out.len() {
            let s = out[k];
            out.extend(
                self.segments
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| c.parent == Some(s))
                    .map(|(i, _)| i),
            );
            k += 1;
        }
        out
    }

    /// Muscle names: for each DOF its flexor (pulls toward the upper limit) then its extensor.
    pub fn muscle_names(&self) -> Vec<String> {
        self.dofs
            .iter()
            .flat_map(|d| [format!("{}.flexor", d.name), format!("{}.extensor", d.name)])
            .collect()
    }

    /// The points an observer sees: every segment origin (joint centre), then every marker.
    pub fn observed_point_names(&self) -> Vec<String> {
        self.segments
            .iter()
            .map(|s| s.name.clone())
            .chain(self.markers.iter().map(|m| m.name.clone()))
            .collect()
    }

    /// Number of observed points.
    pub fn observed_point_count(&self) -> usize {
        self.segments.len() + self.markers.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sixty_five_dof_and_130_muscles() {
        let s = Skeleton::humanoid();
        assert_eq!(s.dof_count(), 65);
        assert_eq!(s.muscle_names().len(), 130);
        assert_eq!(s.segments.len(), 44);
        let count = |pred: &dyn Fn(&Segment) -> bool| s.segments.iter().filter(|g| pred(g)).count();
        assert_eq!(
            count(&|g| g.dofs.len() == 3),
            11,
            "waist, neck, head, 2 shoulders, 2 wrists, 2 hips, 2 ankles"
        );
        let fingers = ["thumb", "index", "middle", "ring", "little"];
        let finger_joints = count(&|g| fingers.iter().any(|f| g.name.contains(f)));
        assert_eq!(finger_joints, 28);
        assert!(
            s.segments
                .iter()
                .filter(|g| g.name.contains("thumb"))
                .all(|g| g.dofs.len() == 1)
        );
    }

    #[test]
    fn mass_and_heights_match_the_anthropometry() {
        let s = Skeleton::humanoid();
        let total: f64 = s.segments.iter().map(|g| g.mass).sum();
        assert!((total - MASS).abs() < 1e-9, "total mass {total}");
        // names are unique
        let mut names: Vec<&str> = s.segments.iter().map(|g| g.name.as_str()).collect();
        names.extend(s.markers.iter().map(|m| m.name.as_str()));
        let before = names.len();
        names.sort();
        names.dedup();
        assert_eq!(before, names.len());
        // every limit brackets the rest pose and the middle axis of a 3-DOF joint stays inside ±90°
        for g in &s.segments {
            for (slot, &d) in g.dofs.iter().enumerate() {
                let dof = &s.dofs[d];
                assert!(dof.min <= 0.0 && dof.max >= 0.0, "{}", dof.name);
                if g.dofs.len() == 3 && slot == 1 {
                    assert!(
                        dof.min > -89f64.to_radians() && dof.max < 89f64.to_radians(),
                        "{}",
                        dof.name
                    );
                }
            }
        }
    }
}
