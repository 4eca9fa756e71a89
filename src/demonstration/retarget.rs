//! Retargeting a recording onto the avatar.
//!
//! 1. **Mapping by name.** Each recording joint name is read as a side (left, right or none — `Left…`,
//!    `…Left`, `L…` before a capital, `l_…`, `…_l`, `….L`; prefixes such as `mixamorig:` are ignored)
//!    and a part, and parts are matched to the avatar's landmarks through a table of aliases covering
//!    the common conventions — CMU / cgspeed BVH (`Hips`, `LeftUpLeg`, `LeftArm`, `LeftForeArm`,
//!    `LeftHand`, `LeftFingerBase`, `Head_end`, …), DeepMimic (`root`, `chest`, `left_shoulder`,
//!    `left_elbow`, `left_wrist`, …), OpenPose BODY_25 (`MidHip`, `LShoulder`, `LElbow`, `LWrist`, …),
//!    Mixamo, Poser and Kinect names. When a side has several candidates for a landmark the table's
//!    priority decides (so CMU's `LeftShoulder`, a clavicle, loses to `LeftArm`). A scene's `retarget`
//!    table overrides the mapping (`"recording joint": "landmark"`).
//! 2. **Frame.** Positions are expressed in the recording's own pelvis frame — built from its hips (or
//!    shoulders) and spine, whatever its axis conventions — which is the avatar's supported pelvis: the
//!    recording's travel and turns do not matter, only its posture. A 2D track is placed in the plane
//!    it was seen in (frontal: x to the subject's left; sagittal: the subject facing image-right unless
//!    told otherwise).
//! 3. **Angles from bone directions.** Going down the avatar's hierarchy, each mapped segment is turned
//!    so that its bone points where the recording's does (its rest direction onto the observed one),
//!    twisted so that a second direction matches when the recording shows one (the forearm for the upper
//!    arm, the shank for the thigh, the shoulders for the trunk, the nose for the head); otherwise it
//!    swings without twisting. A forearm or shank shows the twist only as far as the elbow or knee is
//!    bent: under 8° nothing of it, over 22° all of it, and in between the swing turns smoothly into the
//!    twist (`TWIST_SHOWN`). A threshold (it was 15°) made the twist jump where a limb crossed it: an
//!    arm held sideways, its flexion then a twist about the bone, swung by up to 90° in a tick, in most
//!    clips (dance, cartwheel, jumps, walk), and the demonstration jerked. Only directions are used, so
//!    the recording is scaled to the avatar's size by construction. Joints the recording lacks stay at
//!    rest, and with the twists the recording cannot show they are excluded from the measures.
//! 4. **Within the joints' ranges.** A rotation a 3-DOF joint can take is decomposed exactly. One it
//!    cannot (an arm crossing the chest past the shoulder's −30° of adduction, a foot turned past the
//!    ankle's range) is fitted: the angles within the ranges that point the bone nearest its direction,
//!    then keep its twist ([`crate::body::pose::fit_within_limits`]), each such frame from the one
//!    before, so that the fit moves smoothly where two far-apart ones are about as near. Clamping each
//!    angle alone, as before, threw the bone off where it points: near the shoulder's gimbal lock the
//!    dance's (DeepMimic `dance_a`) left arm swung through 200° of flexion in two ticks while the
//!    recorded arm crossed the chest, its trajectory was 10° off and its order 0.75; fitted, 2.5° and
//!    1.0 (2.1° with the twist faded in, item 3).

use std::collections::BTreeMap;

use nalgebra::{Matrix3, Rotation3, Unit, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::recording::Recording;
use crate::body::kinematics::axis_rotation;
use crate::body::pose::{LimitedFit, fit_within_limits};
use crate::body::skeleton::Skeleton;

/// The plane a 2D track was seen in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Plane {
    /// Facing the camera: x is the subject's side, y up.
    #[default]
    Frontal,
    /// Seen from the side: x is the direction the subject faces, y up.
    Sagittal,
    /// Seen from the side, the subject facing image-left.
    SagittalFacingLeft,
}

/// The avatar points a recording can provide.
pub const LANDMARKS: [&str; 24] = [
    "pelvis",
    "waist",
    "neck",
    "head",
    "head_top",
    "nose",
    "left_shoulder",
    "left_elbow",
    "left_wrist",
    "left_hand",
    "left_hip",
    "left_knee",
    "left_ankle",
    "left_toe",
    "left_heel",
    "right_shoulder",
    "right_elbow",
    "right_wrist",
    "right_hand",
    "right_hip",
    "right_knee",
    "right_ankle",
    "right_toe",
    "right_heel",
];

/// Part aliases per landmark, in priority order (names normalised: lower case, letters and digits).
const PARTS: [(&str, &[&str]); 15] = [
    (
        "pelvis",
        &[
            "hips",
            "pelvis",
            "root",
            "midhip",
            "hip",
            "hipcenter",
            "spinebase",
        ],
    ),
    (
        "waist",
        &[
            "waist",
            "spine",
            "abdomen",
            "lowerback",
            "chest",
            "spine1",
            "torso",
            "spinemid",
            "spine01",
            "abdomenlower",
        ],
    ),
    (
        "neck",
        &[
            "neck",
            "neckbase",
            "neck1",
            "neck01",
            "necklower",
            "spineshoulder",
            "spineend",
            "chestend",
        ],
    ),
    ("head", &["head"]),
    (
        "head_top",
        &["headend", "headtop", "headsite", "headtopend"],
    ),
    ("nose", &["nose"]),
    (
        "shoulder",
        &[
            "arm",
            "upperarm",
            "shldr",
            "shldrbend",
            "humerus",
            "shoulder",
        ],
    ),
    (
        "elbow",
        &["forearm", "lowerarm", "forearmbend", "elbow", "radius"],
    ),
    // a recording that names both a wrist and a hand (keypoint sets) has its wrist at "wrist"; one
    // that names only a hand (BVH: the hand bone starts at the wrist) has it at "hand"
    ("wrist", &["wrist", "hand", "forearmend", "lowerarmend"]),
    (
        "hand",
        &[
            "fingerbase",
            "handend",
            "middle1",
            "handtip",
            "fingers",
            "hand",
        ],
    ),
    (
        "hip",
        &[
            "upleg",
            "upperleg",
            "thigh",
            "thighbend",
            "femur",
            "hip",
            "hipjoint",
        ],
    ),
    (
        "knee",
        &["leg", "lowerleg", "shin", "knee", "calf", "tibia"],
    ),
    // likewise: "ankle" when named, else the foot bone (which starts at the ankle)
    // (and, with no foot, the end site of the shin)
    (
        "ankle",
        &[
            "ankle",
            "foot",
            "calfend",
            "shinend",
            "lowerlegend",
            "legend",
        ],
    ),
    (
        "toe",
        &[
            "toebase",
            "toe",
            "toes",
            "bigtoe",
            "foottoe",
            "toebaseend",
            "footend",
            "ball",
            "footindex",
            "foot",
        ],
    ),
    ("heel", &["heel"]),
];

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Side {
    Left,
    Right,
    Middle,
}

/// Read a joint name as (side, normalised part).
fn side_and_part(name: &str) -> (Side, String) {
    let mut n = name.trim().to_string();
    for prefix in [
        "mixamorig:",
        "mixamorig_",
        "mixamorig",
        "bip01 ",
        "bip001 ",
        "bip01_",
        "def-",
        "def_",
    ] {
        if n.to_ascii_lowercase().starts_with(prefix) {
            n = n[prefix.len()..].to_string();
        }
    }
    let lower = n.to_ascii_lowercase();
    let chars: Vec<char> = n.chars().collect();
    let norm = |s: &str| {
        s.chars()
            .filter(|c| c.is_ascii_alphanumeric())
            .collect::<String>()
            .to_ascii_lowercase()
    };
    if let Some(rest) = lower.strip_prefix("left") {
        return (Side::Left, norm(rest));
    }
    if let Some(rest) = lower.strip_prefix("right") {
        return (Side::Right, norm(rest));
    }
    if let Some(rest) = lower.strip_suffix("left") {
        return (Side::Left, norm(rest));
    }
    if let Some(rest) = lower.strip_suffix("right") {
        return (Side::Right, norm(rest));
    }
    for (suffix, side) in [
        ("_l", Side::Left),
        (".l", Side::Left),
        ("_r", Side::Right),
        (".r", Side::Right),
    ] {
        if let Some(rest) = lower.strip_suffix(suffix) {
            return (side, norm(rest));
        }
    }
    if chars.len() > 1 {
        let second = chars[1];
        let marks = second.is_ascii_uppercase() || second == '_' || second == '.' || second == ' ';
        if marks && (chars[0] == 'L' || chars[0] == 'l') {
            return (Side::Left, norm(&n[1..]));
        }
        if marks && (chars[0] == 'R' || chars[0] == 'r') {
            return (Side::Right, norm(&n[1..]));
        }
    }
    (Side::Middle, norm(&n))
}

/// The mapping of a recording onto the avatar.
#[derive(Clone, Debug, PartialEq)]
pub struct Mapping {
    /// Landmark → recording joint index.
    pub landmarks: BTreeMap<String, usize>,
    /// Recording joints used by no landmark.
    pub unmapped: Vec<String>,
}

/// A problem with a mapping.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MappingError {
    #[error("the retarget table maps `{0}`, which is not a joint of the recording")]
    MissingJoint(String),
    #[error(
        "the retarget table maps `{joint}` to `{landmark}`, which is not an avatar landmark; valid: {valid}"
    )]
    UnknownLandmark {
        joint: String,
        landmark: String,
        valid: String,
    },
    #[error("no joint of the recording maps to the avatar (joints: {0})")]
    Nothing(String),
}

/// Map a recording's joints, with the scene's overrides (recording joint → landmark).
pub fn map(
    recording: &Recording,
    overrides: &BTreeMap<String, String>,
) -> Result<Mapping, MappingError> {
    let mut landmarks: BTreeMap<String, usize> = BTreeMap::new();
    for (landmark, aliases) in PARTS {
        let sided = !matches!(
            landmark,
            "pelvis" | "waist" | "neck" | "head" | "head_top" | "nose"
        );
        for side in if sided {
            vec![Side::Left, Side::Right]
        } else {
            vec![Side::Middle]
        } {
            let key = match side {
                Side::Left => format!("left_{landmark}"),
                Side::Right => format!("right_{landmark}"),
                Side::Middle => landmark.to_string(),
            };
            let best = recording
                .joints
                .iter()
                .enumerate()
                // one joint gives one landmark: the first in this table that can use it
                .filter(|(j, _)| !landmarks.values().any(|v| v == j))
                .filter_map(|(j, name)| {
                    let (s, part) = side_and_part(name);
                    (s == side)
                        .then(|| {
                            aliases
                                .iter()
                                .position(|a| *a == part)
                                .map(|rank| (rank, j))
                        })
                        .flatten()
                })
                .min();
            if let Some((_, j)) = best {
                landmarks.insert(key, j);
            }
        }
    }
    for (joint, landmark) in overrides {
        let j = recording
            .joint(joint)
            .ok_or_else(|| MappingError::MissingJoint(joint.clone()))?;
        if !LANDMARKS.contains(&landmark.as_str()) {
            return Err(MappingError::UnknownLandmark {
                joint: joint.clone(),
                landmark: landmark.clone(),
                valid: LANDMARKS.join(", "),
            });
        }
        landmarks.retain(|_, v| *v != j);
        landmarks.insert(landmark.clone(), j);
    }
    if landmarks.is_empty() {
        return Err(MappingError::Nothing(recording.joints.join(", ")));
    }
    let used: Vec<usize> = landmarks.values().copied().collect();
    let unmapped = recording
        .joints
        .iter()
        .enumerate()
        .filter(|(j, _)| !used.contains(j))
        .map(|(_, n)| n.clone())
        .collect();
    Ok(Mapping {
        landmarks,
        unmapped,
    })
}

/// How one avatar segment is solved.
struct Rule {
    segment: &'static str,
    /// Bone: from this landmark (or the segment's parent landmark) to this one.
    from: &'static [&'static str],
    to: &'static str,
    /// The bone's direction at rest, in the segment frame.
    rest: [f64; 3],
    /// A second direction fixing the twist: (from, to, its rest direction in the segment frame).
    twist: Option<(&'static str, &'static str, [f64; 3])>,
}

const RULES: [Rule; 15] = [
    Rule {
        segment: "waist",
        from: &["waist", "pelvis"],
        to: "neck",
        rest: [0.0, 1.0, 0.0],
        twist: Some(("right_shoulder", "left_shoulder", [1.0, 0.0, 0.0])),
    },
    Rule {
        segment: "neck",
        from: &["neck"],
        to: "head",
        rest: [0.0, 1.0, 0.0],
        twist: None,
    },
    Rule {
        segment: "head",
        from: &["head"],
        to: "head_top",
        rest: [0.0, 1.0, 0.0],
        twist: Some(("head", "nose", [0.0, 0.0, 1.0])),
    },
    Rule {
        segment: "left_shoulder",
        from: &["left_shoulder"],
        to: "left_elbow",
        rest: [0.0, -1.0, 0.0],
        twist: Some(("left_elbow", "left_wrist", [0.0, 0.0, 1.0])),
    },
    Rule {
        segment: "left_elbow",
        from: &["left_elbow"],
        to: "left_wrist",
        rest: [0.0, -1.0, 0.0],
        twist: None,
    },
    Rule {
        segment: "left_wrist",
        from: &["left_wrist"],
        to: "left_hand",
        rest: [0.0, -0.095, 0.01],
        twist: None,
    },
    Rule {
        segment: "right_shoulder",
        from: &["right_shoulder"],
        to: "right_elbow",
        rest: [0.0, -1.0, 0.0],
        twist: Some(("right_elbow", "right_wrist", [0.0, 0.0, 1.0])),
    },
    Rule {
        segment: "right_elbow",
        from: &["right_elbow"],
        to: "right_wrist",
        rest: [0.0, -1.0, 0.0],
        twist: None,
    },
    Rule {
        segment: "right_wrist",
        from: &["right_wrist"],
        to: "right_hand",
        rest: [0.0, -0.095, 0.01],
        twist: None,
    },
    Rule {
        segment: "left_hip",
        from: &["left_hip"],
        to: "left_knee",
        rest: [0.0, -1.0, 0.0],
        twist: Some(("left_knee", "left_ankle", [0.0, 0.0, -1.0])),
    },
    Rule {
        segment: "left_knee",
        from: &["left_knee"],
        to: "left_ankle",
        rest: [0.0, -1.0, 0.0],
        twist: None,
    },
    Rule {
        segment: "left_ankle",
        from: &["left_ankle"],
        to: "left_toe",
        rest: [0.0, -0.29, 0.96],
        twist: None,
    },
    Rule {
        segment: "right_hip",
        from: &["right_hip"],
        to: "right_knee",
        rest: [0.0, -1.0, 0.0],
        twist: Some(("right_knee", "right_ankle", [0.0, 0.0, -1.0])),
    },
    Rule {
        segment: "right_knee",
        from: &["right_knee"],
        to: "right_ankle",
        rest: [0.0, -1.0, 0.0],
        twist: None,
    },
    Rule {
        segment: "right_ankle",
        from: &["right_ankle"],
        to: "right_toe",
        rest: [0.0, -0.29, 0.96],
        twist: None,
    },
];

/// A recording retargeted onto the avatar: joint angles per recording frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Retargeted {
    pub angles: Vec<Vec<f64>>,
    /// DOF the recording determines (the measures use only these).
    pub mapped: Vec<bool>,
    pub frame_time: f64,
}

/// The pelvis frame (origin, and columns: the avatar's x, y, z axes in recording coordinates) of frame
/// `f`: for a hierarchical recording its root's rotation times the frame found in its zero pose; for a
/// 2D track the image plane; else from the positions of the hips and the spine.
pub fn pelvis_frame(
    r: &Recording,
    m: &Mapping,
    f: usize,
    plane: Plane,
) -> Option<(Vector3<f64>, Matrix3<f64>)> {
    frame_basis(r, m, f, plane)
}

fn frame_basis(
    r: &Recording,
    m: &Mapping,
    f: usize,
    plane: Plane,
) -> Option<(Vector3<f64>, Matrix3<f64>)> {
    if let (Some(roots), Some(rest)) = (&r.root_rotation, &r.rest)
        && !r.planar
    {
        // the frame found in the zero pose, turned by the root: only this frame and the rest pose are read
        // (copying the recording per frame made loading quadratic)
        let zero: Vec<Option<Vector3<f64>>> = rest.iter().map(|p| Some(*p)).collect();
        let (_, basis0) = pose_basis(&zero, m, false, plane)?;
        let at = |name: &str| m.landmarks.get(name).and_then(|&j| r.frames[f][j]);
        let mid = |a: &str, b: &str| Some((at(a)? + at(b)?) / 2.0);
        let origin = at("pelvis").or_else(|| mid("left_hip", "right_hip"))?;
        return Some((origin, roots[f] * basis0));
    }
    pose_basis(&r.frames[f], m, r.planar, plane)
}

/// The pelvis frame of one pose's joint positions.
fn pose_basis(
    pose: &[Option<Vector3<f64>>],
    m: &Mapping,
    planar: bool,
    plane: Plane,
) -> Option<(Vector3<f64>, Matrix3<f64>)> {
    let at = |name: &str| {
        m.landmarks
            .get(name)
            .and_then(|&j| pose.get(j).copied().flatten())
    };
    let mid = |a: &str, b: &str| Some((at(a)? + at(b)?) / 2.0);
    // across the body: the hips, or (missing, or on one point, as where both legs hang from the
    // pelvis's origin) the shoulders, then the knees
    let across = |a: &str, b: &str| {
        at(a)
            .zip(at(b))
            .map(|(l, rr)| l - rr)
            .filter(|v| v.norm() > 1e-9)
    };
    let lateral = across("left_hip", "right_hip")
        .or_else(|| across("left_shoulder", "right_shoulder"))
        .or_else(|| across("left_knee", "right_knee"));
    let origin = at("pelvis")
        .or_else(|| mid("left_hip", "right_hip"))
        .or_else(|| mid("left_shoulder", "right_shoulder"))?;
    let upper = at("neck")
        .or_else(|| mid("left_shoulder", "right_shoulder"))
        .or_else(|| at("head"))
        .or_else(|| at("waist"));
    if planar {
        // 2D: the image plane; up from the body when it shows it, else image-up
        let mut up = upper
            .map(|u| u - origin)
            .filter(|u| u.norm() > 1e-9)
            .unwrap_or(Vector3::y());
        if up.norm() < 1e-9
            || matches!(plane, Plane::Sagittal | Plane::SagittalFacingLeft) && upper.is_none()
        {
            up = Vector3::y();
        }
        let up = up.normalize();
        let across = Vector3::new(up.y, -up.x, 0.0); // image-right of up
        return Some((
            origin,
            match plane {
                Plane::Frontal => {
                    let l = lateral
                        .filter(|l| l.norm() > 1e-9)
                        .map(|l| {
                            if l.dot(&across) >= 0.0 {
                                across
                            } else {
                                -across
                            }
                        })
                        .unwrap_or(across);
                    // columns: the avatar's x (left), y (up), z (forward, toward the camera)
                    Matrix3::from_columns(&[l, up, Vector3::z()])
                }
                Plane::Sagittal => Matrix3::from_columns(&[-Vector3::z(), up, across]),
                Plane::SagittalFacingLeft => Matrix3::from_columns(&[Vector3::z(), up, -across]),
            },
        ));
    }
    // a degenerate pose (hips on the spine's line, joints on one point) has no frame: None, never NaN
    let up = (upper? - origin).try_normalize(1e-9)?;
    let lateral = lateral?;
    let x = (lateral - up * lateral.dot(&up)).try_normalize(1e-9)?;
    let z = x.cross(&up);
    Some((origin, Matrix3::from_columns(&[x, up, z])))
}

/// The rotation taking unit vector `a` to unit vector `b` by the shortest arc.
fn arc(a: &Vector3<f64>, b: &Vector3<f64>) -> Matrix3<f64> {
    Rotation3::rotation_between(a, b)
        .map(|r| r.into_inner())
        // parallel up to rounding, their dot a rounding past 1: its arccos is NaN (a wrist at rest
        // on its forearm's line gave NaN angles); no turn
        .map(|r| {
            if r.iter().all(|x| x.is_finite()) {
                r
            } else {
                Matrix3::identity()
            }
        })
        .unwrap_or_else(|| {
            // opposite: half a turn about any perpendicular axis
            let perp = if a.x.abs() < 0.9 {
                Vector3::x()
            } else {
                Vector3::y()
            };
            let axis = Unit::new_normalize(a.cross(&perp));
            Rotation3::from_axis_angle(&axis, std::f64::consts::PI).into_inner()
        })
}

/// How far across the bone a second direction must be (the sine of their angle) to show nothing of
/// the twist, and to show all of it: an elbow bent by 8° and by 22°.
const TWIST_SHOWN: (f64, f64) = (0.139, 0.375);

/// The rotation a fraction `w` of the way from `a` to `b` (spherical interpolation).
fn turn_towards(a: &Matrix3<f64>, b: &Matrix3<f64>, w: f64) -> Matrix3<f64> {
    if w <= 0.0 {
        return *a;
    }
    if w >= 1.0 {
        return *b;
    }
    // closed form (Shepperd's method), not nalgebra's iterative `from_matrix`: both are rotations
    // already, and a recording's bad frame must not make an iteration run forever
    let q = |m: &Matrix3<f64>| {
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*m))
    };
    let r = q(a).slerp(&q(b), w).to_rotation_matrix().into_inner();
    if r.iter().all(|x| x.is_finite()) {
        r
    } else {
        *a
    }
}

/// An orthonormal frame from a primary direction and a secondary one (its component across the first).
fn frame(u: &Vector3<f64>, v: &Vector3<f64>) -> Option<Matrix3<f64>> {
    let u = u.normalize();
    let w = v - u * v.dot(&u);
    if w.norm() < 1e-6 {
        return None;
    }
    let w = w.normalize();
    Some(Matrix3::from_columns(&[u, w, u.cross(&w)]))
}

/// Retarget every frame.
pub fn retarget(r: &Recording, m: &Mapping, skeleton: &Skeleton, plane: Plane) -> Retargeted {
    let n = skeleton.dof_count();
    let mut mapped = vec![false; n];
    let has = |name: &str| m.landmarks.contains_key(name);
    for rule in &RULES {
        let Some(s) = skeleton.segment_index(rule.segment) else {
            continue;
        };
        let seg = &skeleton.segments[s];
        if has(rule.to) && rule.from.iter().any(|f| has(f)) {
            for (slot, &d) in seg.dofs.iter().enumerate() {
                // a 3-DOF joint's middle DOF is its twist: known only with a second direction
                let twist = seg.dofs.len() == 3 && slot == 1;
                let twist_known = rule.twist.is_some_and(|(a, b, _)| has(a) && has(b));
                mapped[d] = !twist || twist_known;
            }
        }
    }
    // a frame's angles, and whether some joint could not take its rotation within its ranges: then
    // its angles are fitted (from the previous frame's, when given), or only clamped when not `fitted`
    let solve = |f: usize, fitted: bool, previous: Option<&[f64]>| -> (Vec<f64>, bool) {
        let mut q = vec![0.0; n];
        let mut limited = false;
        let Some((origin, basis)) = frame_basis(r, m, f, plane) else {
            return (q, limited);
        };
        let side_view = r.planar && matches!(plane, Plane::Sagittal | Plane::SagittalFacingLeft);
        let at = |name: &str| -> Option<Vector3<f64>> {
            let p = m.landmarks.get(name).and_then(|&j| r.frames[f][j])?;
            let mut local = basis.transpose() * (p - origin);
            if side_view {
                // a side view cannot tell left from right by position: each side is put on its own side
                local.x = if name.starts_with("left_") {
                    0.15
                } else if name.starts_with("right_") {
                    -0.15
                } else {
                    0.0
                };
            }
            Some(local)
        };
        let mut world: Vec<Matrix3<f64>> = vec![Matrix3::identity(); skeleton.segments.len()];
        for (s, seg) in skeleton.segments.iter().enumerate() {
            let parent = seg
                .parent
                .map(|p| world[p])
                .unwrap_or_else(Matrix3::identity);
            world[s] = parent;
            let Some(rule) = RULES.iter().find(|rule| rule.segment == seg.name) else {
                continue;
            };
            let (Some(from), Some(to)) = (rule.from.iter().find_map(|f| at(f)), at(rule.to)) else {
                continue;
            };
            let bone = to - from;
            if bone.norm() < 1e-9 {
                continue;
            }
            let bone = bone.normalize();
            let rest = Vector3::from(rule.rest).normalize();
            if seg.dofs.len() == 1 {
                let d = seg.dofs[0];
                let axis = skeleton.dofs[d].axis;
                let seen = parent.transpose() * bone;
                let u = rest - axis * axis.dot(&rest);
                let v = seen - axis * axis.dot(&seen);
                let angle = axis
                    .dot(&u.cross(&v))
                    .atan2(u.dot(&v))
                    .clamp(skeleton.dofs[d].min, skeleton.dofs[d].max);
                q[d] = angle;
                world[s] = parent * axis_rotation(&axis, angle);
                continue;
            }
            let twist = rule
                .twist
                .and_then(|(a, b, rest2)| Some((at(b)? - at(a)?, Vector3::from(rest2))));
            let swing = arc(&(parent * rest), &bone) * parent;
            let target = match twist
                .and_then(|(v, rest2)| Some((v, frame(&bone, &v)?, frame(&rest, &rest2)?)))
            {
                // the twist the second direction shows, as far as it is across the bone: an elbow
                // bent under 8° shows none, over 22° all of it, and between the swing turns into it
                // (a threshold made the twist, and an arm held sideways its flexion, jump by 90° in a
                // tick where the elbow crossed it)
                Some((v, a, a0)) => {
                    let across = v.normalize().cross(&bone).norm();
                    let w = ((across - TWIST_SHOWN.0) / (TWIST_SHOWN.1 - TWIST_SHOWN.0))
                        .clamp(0.0, 1.0);
                    turn_towards(&swing, &(a * a0.transpose()), w * w * (3.0 - 2.0 * w))
                }
                None => swing,
            };
            let rel = parent.transpose() * target;
            let axes = [
                &skeleton.dofs[seg.dofs[0]].axis,
                &skeleton.dofs[seg.dofs[1]].axis,
                &skeleton.dofs[seg.dofs[2]].axis,
            ];
            let dof = |k: usize| &skeleton.dofs[seg.dofs[k]];
            let fit = LimitedFit {
                axes,
                limits: [0, 1, 2].map(|k| (dof(k).min, dof(k).max)),
                bone: rest,
            };
            let before = previous.map(|p| [0, 1, 2].map(|k| p[seg.dofs[k]]));
            let (e, left) = if fitted {
                fit_within_limits(&rel, &fit, before)
            } else {
                fit.clamped(&rel)
            };
            limited |= left;
            let mut r_rel = Matrix3::identity();
            for (k, &d) in seg.dofs.iter().enumerate().take(3) {
                q[d] = e[k];
                r_rel *= axis_rotation(&skeleton.dofs[d].axis, e[k]);
            }
            world[s] = parent * r_rel;
        }
        (q, limited)
    };
    // each frame alone, the frames split over the cores, each joint's angles decomposed or, past its
    // ranges, only clamped; then, in order, the frames where some joint was past them again, fitted
    // within the ranges from the frame before (near a limit and a gimbal lock several angles give almost
    // the same bone: the one nearest the last frame's keeps the motion smooth)
    let solved = crate::par::map(r.frames.len(), 256, |f| solve(f, false, None));
    let mut angles: Vec<Vec<f64>> = Vec::with_capacity(solved.len());
    for (f, (q, limited)) in solved.into_iter().enumerate() {
        let mut q = if limited {
            solve(f, true, angles.last().map(Vec::as_slice)).0
        } else {
            q
        };
        // an angle no geometry could be read from holds the frame before's (or rest): the body never
        // receives a NaN
        for (d, a) in q.iter_mut().enumerate() {
            if !a.is_finite() {
                *a = angles.last().map_or(0.0, |p| p[d]);
            }
        }
        angles.push(q);
    }
    Retargeted {
        angles,
        mapped,
        frame_time: r.frame_time,
    }
}

/// Angles per 10 ms tick for one repetition: the clip from `start` to `end` (s) played at `speed`,
/// `repeat` times in a row — or, for a loop (`wrap`), `repeat` whole loops from `start`, wrapping
/// around the clip's end; linear interpolation between frames.
pub fn resample(
    t: &Retargeted,
    start: f64,
    end: Option<f64>,
    speed: f64,
    repeat: u32,
    wrap: bool,
    tick: f64,
) -> Vec<Vec<f64>> {
    let frames = t.angles.len();
    let clip_end = (frames.saturating_sub(1)) as f64 * t.frame_time;
    if wrap && clip_end > 0.0 {
        let per = ((clip_end / speed) * repeat.max(1) as f64 / tick)
            .round()
            .max(1.0) as usize;
        return (0..per)
            .map(|k| {
                let x = ((start + k as f64 * tick * speed) % clip_end) / t.frame_time;
                let i = (x.floor() as usize).min(frames - 1);
                let j = (i + 1).min(frames - 1);
                let w = x - i as f64;
                t.angles[i]
                    .iter()
                    .zip(&t.angles[j])
                    .map(|(a, b)| a + (b - a) * w)
                    .collect()
            })
            .collect();
    }
    let end = end.unwrap_or(clip_end).min(clip_end);
    let start = start.clamp(0.0, end);
    let length = (end - start) / speed;
    let per = (length / tick).round().max(1.0) as usize;
    let mut out = Vec::with_capacity(per * repeat as usize);
    for _ in 0..repeat.max(1) {
        for k in 0..per {
            let time = start + k as f64 * tick * speed;
            let x = time / t.frame_time;
            let i = (x.floor() as usize).min(frames - 1);
            let j = (i + 1).min(frames - 1);
            let w = x - i as f64;
            out.push(
                t.angles[i]
                    .iter()
                    .zip(&t.angles[j])
                    .map(|(a, b)| a + (b - a) * w)
                    .collect(),
            );
        }
    }
    out
}

/// Frames a played recording with moves from and back to `rest`: a minimum-jerk move of
/// `transition` seconds into the first tick's posture, a quarter of that still, the recording, a quarter
/// still, and the move back followed by a quarter still. `transition = 0` returns the ticks unchanged.
pub fn from_and_to_rest(
    ticks: &[Vec<f64>],
    rest: &[f64],
    transition: f64,
    tick: f64,
) -> Vec<Vec<f64>> {
    let (Some(first), Some(last)) = (ticks.first(), ticks.last()) else {
        return Vec::new();
    };
    let moving = (transition / tick).round() as usize;
    if moving == 0 {
        return ticks.to_vec();
    }
    let still = moving / 4;
    // s(u) = 10u³ − 15u⁴ + 6u⁵: zero velocity and acceleration at both ends
    let min_jerk = |u: f64| u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
    let blend = |a: &[f64], b: &[f64], u: f64| -> Vec<f64> {
        let s = min_jerk(u);
        a.iter().zip(b).map(|(x, y)| x + (y - x) * s).collect()
    };
    let mut out = Vec::with_capacity(ticks.len() + 2 * (moving + 2 * still));
    out.extend((1..=moving).map(|k| blend(rest, first, k as f64 / moving as f64)));
    out.extend(std::iter::repeat_n(first.clone(), still));
    out.extend_from_slice(ticks);
    out.extend(std::iter::repeat_n(last.clone(), still));
    out.extend((1..=moving).map(|k| blend(last, rest, k as f64 / moving as f64)));
    out.extend(std::iter::repeat_n(rest.to_vec(), still));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::kinematics::{Placement, forward};

    #[test]
    fn recordings_start_and_end_at_rest() {
        let ticks: Vec<Vec<f64>> = (0..50).map(|k| vec![1.0 + 0.01 * k as f64, -0.5]).collect();
        let rest = [0.0, 0.0];
        let framed = from_and_to_rest(&ticks, &rest, 0.2, 0.01);
        assert_eq!(framed.len(), 50 + 2 * 20 + 3 * 5);
        assert!(
            framed[0][0].abs() < 2e-3,
            "starts next to rest: {:?}",
            framed[0]
        );
        assert_eq!(framed[19], ticks[0]);
        assert_eq!(framed[25], ticks[0]);
        assert_eq!(framed[25 + 49], ticks[49]);
        assert_eq!(framed.last().unwrap(), &rest.to_vec());
        // the moves are smooth: no tick moves more than 1.875 × the mean step of a move
        for w in framed.windows(2) {
            assert!((w[1][0] - w[0][0]).abs() < 1.875 * 1.5 / 20.0 + 1e-9);
        }
        assert_eq!(from_and_to_rest(&ticks, &rest, 0.0, 0.01), ticks);
    }

    #[test]
    fn names_are_read_as_side_and_part() {
        assert_eq!(side_and_part("LeftForeArm"), (Side::Left, "forearm".into()));
        assert_eq!(
            side_and_part("mixamorig:RightUpLeg"),
            (Side::Right, "upleg".into())
        );
        assert_eq!(side_and_part("LShoulder"), (Side::Left, "shoulder".into()));
        assert_eq!(side_and_part("left_elbow"), (Side::Left, "elbow".into()));
        assert_eq!(
            side_and_part("ShoulderRight"),
            (Side::Right, "shoulder".into())
        );
        assert_eq!(side_and_part("thigh_l"), (Side::Left, "thigh".into()));
        assert_eq!(side_and_part("lShldr"), (Side::Left, "shldr".into()));
        assert_eq!(side_and_part("Head_end"), (Side::Middle, "headend".into()));
        assert_eq!(
            side_and_part("LowerBack"),
            (Side::Middle, "lowerback".into()),
            "not `L` + owerBack"
        );
        assert_eq!(side_and_part("MidHip"), (Side::Middle, "midhip".into()));
    }

    /// A fake recording made from the avatar's own forward kinematics, with avatar joint names.
    fn from_avatar(q: &[f64]) -> Recording {
        let s = Skeleton::humanoid();
        let pose = forward(&s, &Placement::at_x(3.0), q);
        let pts = pose.observed_points(&s);
        let rest = forward(&s, &Placement::at_x(3.0), &vec![0.0; 65]).observed_points(&s);
        let names: Vec<String> = s.observed_point_names();
        let pick = [
            "pelvis",
            "left_hip",
            "right_hip",
            "waist",
            "neck",
            "head",
            "head_top",
            "nose",
            "left_shoulder",
            "left_elbow",
            "left_wrist",
            "left_middle_1",
            "right_shoulder",
            "right_elbow",
            "right_wrist",
            "right_middle_1",
            "left_knee",
            "left_ankle",
            "left_toe",
            "right_knee",
            "right_ankle",
            "right_toe",
        ];
        let idx: Vec<usize> = pick
            .iter()
            .map(|p| names.iter().position(|n| n == p).unwrap())
            .collect();
        Recording {
            format: super::super::recording::Format::Bvh,
            source: "avatar".into(),
            joints: pick
                .iter()
                .map(|p| {
                    if *p == "left_middle_1" {
                        "LeftFingerBase".into()
                    } else if *p == "right_middle_1" {
                        "RightFingerBase".into()
                    } else {
                        p.to_string()
                    }
                })
                .collect(),
            parents: vec![None; pick.len()],
            frame_time: 0.01,
            frames: vec![idx.iter().map(|&i| Some(pts[i])).collect()],
            planar: false,
            root_rotation: Some(vec![Matrix3::identity()]),
            rest: Some(idx.iter().map(|&i| rest[i] - rest[0]).collect()),
            warnings: vec![],
            angles: None,
        }
    }

    #[test]
    fn the_avatar_retargets_onto_itself() {
        let s = Skeleton::humanoid();
        let mut q = vec![0.0; 65];
        for (name, deg) in [
            ("left_shoulder.flexion", 60.0),
            ("left_shoulder.abduction", 20.0),
            ("left_shoulder.rotation", 30.0),
            ("left_elbow.flexion", 70.0),
            ("right_hip.flexion", 40.0),
            ("right_knee.flexion", 50.0),
            ("waist.rotation", 15.0),
            ("waist.flexion", 10.0),
            ("head.flexion", 15.0),
            ("right_elbow.flexion", 20.0),
        ] {
            q[s.dof_index(name).unwrap()] = f64::to_radians(deg);
        }
        let r = from_avatar(&q);
        let m = map(&r, &BTreeMap::new()).unwrap();
        assert_eq!(m.landmarks["left_hand"], r.joint("LeftFingerBase").unwrap());
        let t = retarget(&r, &m, &s, Plane::Frontal);
        // the wrists lie on their forearms' lines (at rest): their arc is no turn, not NaN
        assert!(
            t.angles[0].iter().all(|a| a.is_finite()),
            "{:?}",
            t.angles[0]
        );
        for name in [
            "left_shoulder.flexion",
            "left_shoulder.abduction",
            "left_shoulder.rotation",
            "left_elbow.flexion",
            "right_hip.flexion",
            "right_knee.flexion",
            "waist.rotation",
            "waist.flexion",
            "head.flexion",
        ] {
            let d = s.dof_index(name).unwrap();
            assert!(t.mapped[d], "{name} mapped");
            assert!(
                (t.angles[0][d] - q[d]).abs() < 0.02,
                "{name}: {} vs {}",
                t.angles[0][d].to_degrees(),
                q[d].to_degrees()
            );
        }
        // the fingers are not in the recording: at rest, unmapped
        let f = s.dof_index("left_index_2.flexion").unwrap();
        assert!(!t.mapped[f] && t.angles[0][f] == 0.0);
    }

    #[test]
    fn an_arm_past_its_range_is_retargeted_where_it_points_nearest() {
        // the left arm across the chest, adducted 60° where the avatar's shoulder stops at −30°: clamping
        // each angle alone lifted the arm away; the angles are fitted within the ranges instead
        let s = Skeleton::humanoid();
        let mut q = vec![0.0; 65];
        for (name, deg) in [
            ("left_shoulder.flexion", 70.0),
            ("left_shoulder.abduction", -60.0),
            ("left_shoulder.rotation", 40.0),
            ("left_elbow.flexion", 60.0),
        ] {
            q[s.dof_index(name).unwrap()] = f64::to_radians(deg);
        }
        let r = from_avatar(&q);
        let m = map(&r, &BTreeMap::new()).unwrap();
        let t = retarget(&r, &m, &s, Plane::Frontal);
        let names = s.observed_point_names();
        let point = |n: &str| names.iter().position(|x| x == n).unwrap();
        let arm = |angles: &[f64]| {
            let p = forward(&s, &Placement::at_x(3.0), angles).observed_points(&s);
            (p[point("left_elbow")] - p[point("left_shoulder")]).normalize()
        };
        let recorded = arm(&q);
        let mut clamped = q.clone();
        for (d, a) in clamped.iter_mut().enumerate() {
            *a = a.clamp(s.dofs[d].min, s.dofs[d].max);
        }
        let miss = |angles: &[f64]| arm(angles).angle(&recorded).to_degrees();
        for (d, a) in t.angles[0].iter().enumerate() {
            assert!(
                *a >= s.dofs[d].min && *a <= s.dofs[d].max,
                "{}",
                s.dofs[d].name
            );
        }
        // (no angles within the ranges point it nearer than 11.6°; the fit gives up a little of that to
        // keep the arm's twist)
        assert!(
            miss(&t.angles[0]) < miss(&clamped) - 5.0,
            "the retargeted arm is {:.1}° off, the clamped one {:.1}°",
            miss(&t.angles[0]),
            miss(&clamped)
        );
    }

    #[test]
    fn an_arm_straightening_loses_its_twist_smoothly() {
        // the arm held out sideways and forward, its elbow straightening from 40° to 0° in 2° steps: a
        // straight elbow shows no twist, so the shoulder's angles must become the shortest swing's —
        // over the frames where the bend fades (22° to 8°), not in one (a threshold at 15° swung the
        // flexion by 74° in a frame)
        let s = Skeleton::humanoid();
        let mut r: Option<Recording> = None;
        for i in 0..=20 {
            let mut q = vec![0.0; 65];
            for (name, deg) in [
                ("left_shoulder.abduction", 90.0),
                ("left_shoulder.rotation", 60.0),
                ("left_elbow.flexion", 40.0 - 2.0 * i as f64),
            ] {
                q[s.dof_index(name).unwrap()] = f64::to_radians(deg);
            }
            let frame = from_avatar(&q);
            match &mut r {
                None => r = Some(frame),
                Some(r) => {
                    r.frames.extend(frame.frames);
                    r.root_rotation.as_mut().unwrap().push(Matrix3::identity());
                }
            }
        }
        let r = r.unwrap();
        let m = map(&r, &BTreeMap::new()).unwrap();
        let t = retarget(&r, &m, &s, Plane::Frontal);
        let shoulder: Vec<usize> = ["flexion", "rotation", "abduction"]
            .iter()
            .map(|d| s.dof_index(&format!("left_shoulder.{d}")).unwrap())
            .collect();
        let rotation = |f: usize| t.angles[f][shoulder[1]].to_degrees();
        assert!((rotation(0) - 60.0).abs() < 1.0, "bent: the twist is seen");
        // straight, the arm takes the shortest swing's angles: another twist, tens of degrees away
        let moved = |d: usize| (t.angles[20][d] - t.angles[0][d]).abs().to_degrees();
        assert!(shoulder.iter().any(|&d| moved(d) > 40.0));
        let largest = (1..t.angles.len())
            .flat_map(|f| shoulder.iter().map(move |&d| (f, d)))
            .map(|(f, d)| (t.angles[f][d] - t.angles[f - 1][d]).abs().to_degrees())
            .fold(0.0, f64::max);
        assert!(
            largest < 20.0,
            "a shoulder angle moved {largest:.1}° in a frame"
        );
    }

    #[test]
    fn a_twist_blended_with_a_broken_rotation_keeps_the_swing() {
        // a bad frame (a NaN position) makes a broken target: the blend returns the swing, at once
        let swing = axis_rotation(&Vector3::z(), 0.4);
        let broken = Matrix3::from_element(f64::NAN);
        assert_eq!(turn_towards(&swing, &broken, 0.5), swing);
        let half = turn_towards(&Matrix3::identity(), &swing, 0.5);
        assert!((half - axis_rotation(&Vector3::z(), 0.2)).norm() < 1e-12);
    }

    /// A recording with these joint names (positions do not matter to the mapping).
    fn named(names: &[&str]) -> Recording {
        Recording {
            format: super::super::recording::Format::KeypointsCsv,
            source: "names".into(),
            joints: names.iter().map(|n| n.to_string()).collect(),
            parents: vec![None; names.len()],
            frame_time: 0.04,
            frames: vec![vec![Some(Vector3::zeros()); names.len()]],
            planar: false,
            root_rotation: None,
            rest: None,
            warnings: Vec::new(),
            angles: None,
        }
    }

    #[test]
    fn common_naming_conventions_map_onto_the_avatar() {
        // (convention, joint names, expected landmark ← joint)
        type Case<'a> = (&'a str, &'a [&'a str], &'a [(&'a str, &'a str)]);
        let cases: [Case; 9] = [
            (
                "CMU / cgspeed BVH",
                &[
                    "Hips",
                    "LHipJoint",
                    "LeftUpLeg",
                    "LeftLeg",
                    "LeftFoot",
                    "LeftToeBase",
                    "LowerBack",
                    "Spine",
                    "Spine1",
                    "Neck",
                    "Neck1",
                    "Head",
                    "LeftShoulder",
                    "LeftArm",
                    "LeftForeArm",
                    "LeftHand",
                    "LeftFingerBase",
                ],
                &[
                    ("pelvis", "Hips"),
                    ("left_hip", "LeftUpLeg"),
                    ("left_knee", "LeftLeg"),
                    ("left_ankle", "LeftFoot"),
                    ("left_toe", "LeftToeBase"),
                    ("waist", "Spine"),
                    ("neck", "Neck"),
                    ("left_shoulder", "LeftArm"),
                    ("left_elbow", "LeftForeArm"),
                    ("left_wrist", "LeftHand"),
                    ("left_hand", "LeftFingerBase"),
                ],
            ),
            (
                "Mixamo",
                &[
                    "mixamorig:Hips",
                    "mixamorig:Spine",
                    "mixamorig:Spine1",
                    "mixamorig:Neck",
                    "mixamorig:Head",
                    "mixamorig:HeadTop_End",
                    "mixamorig:RightShoulder",
                    "mixamorig:RightArm",
                    "mixamorig:RightForeArm",
                    "mixamorig:RightHand",
                    "mixamorig:RightUpLeg",
                    "mixamorig:RightLeg",
                    "mixamorig:RightFoot",
                    "mixamorig:RightToeBase",
                ],
                &[
                    ("pelvis", "mixamorig:Hips"),
                    ("head_top", "mixamorig:HeadTop_End"),
                    ("right_shoulder", "mixamorig:RightArm"),
                    ("right_elbow", "mixamorig:RightForeArm"),
                    ("right_wrist", "mixamorig:RightHand"),
                    ("right_knee", "mixamorig:RightLeg"),
                    ("right_ankle", "mixamorig:RightFoot"),
                    ("right_toe", "mixamorig:RightToeBase"),
                ],
            ),
            (
                "DeepMimic",
                &[
                    "root",
                    "chest",
                    "neck",
                    "right_hip",
                    "right_knee",
                    "right_ankle",
                    "right_shoulder",
                    "right_elbow",
                    "right_wrist",
                ],
                &[
                    ("pelvis", "root"),
                    ("waist", "chest"),
                    ("right_hip", "right_hip"),
                    ("right_ankle", "right_ankle"),
                    ("right_shoulder", "right_shoulder"),
                    ("right_wrist", "right_wrist"),
                ],
            ),
            (
                "OpenPose BODY_25",
                &[
                    "Nose",
                    "Neck",
                    "RShoulder",
                    "RElbow",
                    "RWrist",
                    "LShoulder",
                    "LElbow",
                    "LWrist",
                    "MidHip",
                    "RHip",
                    "RKnee",
                    "RAnkle",
                    "LHip",
                    "LKnee",
                    "LAnkle",
                    "LBigToe",
                    "LHeel",
                ],
                &[
                    ("nose", "Nose"),
                    ("pelvis", "MidHip"),
                    ("left_shoulder", "LShoulder"),
                    ("left_elbow", "LElbow"),
                    ("left_wrist", "LWrist"),
                    ("right_knee", "RKnee"),
                    ("left_toe", "LBigToe"),
                    ("left_heel", "LHeel"),
                ],
            ),
            (
                "Kinect v2",
                &[
                    "SpineBase",
                    "SpineMid",
                    "Neck",
                    "Head",
                    "ShoulderLeft",
                    "ElbowLeft",
                    "WristLeft",
                    "HandLeft",
                    "HipLeft",
                    "KneeLeft",
                    "AnkleLeft",
                    "FootLeft",
                    "SpineShoulder",
                ],
                &[
                    ("pelvis", "SpineBase"),
                    ("waist", "SpineMid"),
                    ("left_shoulder", "ShoulderLeft"),
                    ("left_wrist", "WristLeft"),
                    ("left_hand", "HandLeft"),
                    ("left_ankle", "AnkleLeft"),
                    ("left_toe", "FootLeft"),
                ],
            ),
            (
                "SMPL",
                &[
                    "pelvis",
                    "left_hip",
                    "left_knee",
                    "spine1",
                    "left_ankle",
                    "left_foot",
                    "neck",
                    "left_collar",
                    "head",
                    "left_shoulder",
                    "left_elbow",
                    "left_wrist",
                    "left_hand",
                ],
                &[
                    ("pelvis", "pelvis"),
                    ("left_ankle", "left_ankle"),
                    ("left_toe", "left_foot"),
                    ("left_shoulder", "left_shoulder"),
                    ("left_wrist", "left_wrist"),
                    ("left_hand", "left_hand"),
                ],
            ),
            (
                "3ds Max Biped",
                &[
                    "Bip01 Pelvis",
                    "Bip01 Spine",
                    "Bip01 Neck",
                    "Bip01 Head",
                    "Bip01 L UpperArm",
                    "Bip01 L Forearm",
                    "Bip01 L Hand",
                    "Bip01 L Thigh",
                    "Bip01 L Calf",
                    "Bip01 L Foot",
                    "Bip01 L Toe0",
                ],
                &[
                    ("pelvis", "Bip01 Pelvis"),
                    ("left_shoulder", "Bip01 L UpperArm"),
                    ("left_elbow", "Bip01 L Forearm"),
                    ("left_wrist", "Bip01 L Hand"),
                    ("left_hip", "Bip01 L Thigh"),
                    ("left_knee", "Bip01 L Calf"),
                    ("left_ankle", "Bip01 L Foot"),
                ],
            ),
            (
                "Unreal mannequin",
                &[
                    "pelvis",
                    "spine_01",
                    "spine_02",
                    "neck_01",
                    "head",
                    "clavicle_l",
                    "upperarm_l",
                    "lowerarm_l",
                    "hand_l",
                    "thigh_l",
                    "calf_l",
                    "foot_l",
                    "ball_l",
                ],
                &[
                    ("pelvis", "pelvis"),
                    ("waist", "spine_01"),
                    ("neck", "neck_01"),
                    ("left_shoulder", "upperarm_l"),
                    ("left_elbow", "lowerarm_l"),
                    ("left_wrist", "hand_l"),
                    ("left_knee", "calf_l"),
                    ("left_toe", "ball_l"),
                ],
            ),
            (
                "Blender Rigify / Poser",
                &[
                    "DEF-spine",
                    "DEF-upper_arm.L",
                    "DEF-forearm.L",
                    "DEF-hand.L",
                    "DEF-thigh.L",
                    "DEF-shin.L",
                    "DEF-foot.L",
                    "DEF-toe.L",
                    "rShldr",
                    "rForeArm",
                    "rHand",
                ],
                &[
                    ("waist", "DEF-spine"),
                    ("left_shoulder", "DEF-upper_arm.L"),
                    ("left_elbow", "DEF-forearm.L"),
                    ("left_knee", "DEF-shin.L"),
                    ("left_toe", "DEF-toe.L"),
                    ("right_shoulder", "rShldr"),
                    ("right_elbow", "rForeArm"),
                    ("right_wrist", "rHand"),
                ],
            ),
        ];
        for (convention, names, expected) in cases {
            let r = named(names);
            let m = map(&r, &BTreeMap::new()).unwrap();
            for (landmark, joint) in expected {
                let got = m.landmarks.get(*landmark).map(|&j| r.joints[j].as_str());
                assert_eq!(got, Some(*joint), "{convention}: {landmark}");
            }
            // no joint gives two landmarks
            let mut used: Vec<usize> = m.landmarks.values().copied().collect();
            used.sort_unstable();
            used.dedup();
            assert_eq!(
                used.len(),
                m.landmarks.len(),
                "{convention}: {:?}",
                m.landmarks
            );
        }
    }

    #[test]
    fn overrides_are_checked() {
        let r = from_avatar(&vec![0.0; 65]);
        let mut o = BTreeMap::new();
        o.insert("nope".to_string(), "left_elbow".to_string());
        assert_eq!(
            map(&r, &o).unwrap_err(),
            MappingError::MissingJoint("nope".into())
        );
        let mut o = BTreeMap::new();
        o.insert("neck".to_string(), "collarbone".to_string());
        assert!(matches!(
            map(&r, &o),
            Err(MappingError::UnknownLandmark { .. })
        ));
    }

    /// A small humanoid whose bones lie along their joints' x axes (the hips turned upright by their
    /// rotation, as in Bandai Namco's files), written with three rotation channels a joint, or with
    /// six on every joint (positions equal to the offsets) under a still reference joint.
    fn x_axis_humanoid(reference_root: bool) -> String {
        // (name, parent, offset)
        let bones: [(&str, Option<&str>, [f64; 3]); 17] = [
            ("Hips", None, [0.0, 94.0, 0.0]),
            ("Spine", Some("Hips"), [15.7, 0.0, 0.0]),
            ("Chest", Some("Spine"), [9.0, -0.4, 0.0]),
            ("Neck", Some("Chest"), [16.4, 0.0, 0.0]),
            ("Head", Some("Neck"), [6.5, 0.0, 0.0]),
            ("UpperArm_L", Some("Chest"), [13.0, -0.2, 10.0]),
            ("LowerArm_L", Some("UpperArm_L"), [24.3, 0.0, 0.0]),
            ("Hand_L", Some("LowerArm_L"), [22.3, 0.0, 0.0]),
            ("UpperArm_R", Some("Chest"), [13.0, -0.2, -10.0]),
            ("LowerArm_R", Some("UpperArm_R"), [-24.3, 0.0, 0.0]),
            ("Hand_R", Some("LowerArm_R"), [-22.3, 0.0, 0.0]),
            ("UpperLeg_L", Some("Hips"), [-2.2, -6.5, 0.0]),
            ("LowerLeg_L", Some("UpperLeg_L"), [39.1, 0.0, 0.0]),
            ("Foot_L", Some("LowerLeg_L"), [41.0, 0.0, 0.0]),
            ("UpperLeg_R", Some("Hips"), [-2.2, 6.5, 0.0]),
            ("LowerLeg_R", Some("UpperLeg_R"), [-39.1, 0.0, 0.0]),
            ("Foot_R", Some("LowerLeg_R"), [-41.0, 0.0, 0.0]),
        ];
        let six = "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation";
        let three = "CHANNELS 3 Zrotation Xrotation Yrotation";
        fn write(
            out: &mut String,
            bones: &[(&str, Option<&str>, [f64; 3])],
            at: usize,
            channels: &dyn Fn(usize) -> &'static str,
        ) {
            let (name, _, o) = bones[at];
            out.push_str(&format!(
                "JOINT {name}\n{{\nOFFSET {} {} {}\n{}\n",
                o[0],
                o[1],
                o[2],
                channels(at)
            ));
            let children: Vec<usize> = (0..bones.len())
                .filter(|&c| bones[c].1 == Some(name))
                .collect();
            if children.is_empty() {
                out.push_str("End Site\n{\nOFFSET 5 0 0\n}\n");
            }
            for c in children {
                write(out, bones, c, channels);
            }
            out.push_str("}\n");
        }
        let channels = move |at: usize| {
            if reference_root || at == 0 {
                six
            } else {
                three
            }
        };
        let mut body = String::new();
        write(&mut body, &bones, 0, &channels);
        let mut text = String::from("HIERARCHY\n");
        if reference_root {
            text.push_str(&format!(
                "ROOT joint_Root\n{{\nOFFSET 0 0 0\n{six}\n{body}}}\n"
            ));
        } else {
            text.push_str(&body.replacen("JOINT Hips", "ROOT Hips", 1));
        }
        let frames = 12;
        text.push_str(&format!(
            "MOTION\nFrames: {frames}\nFrame Time: 0.0333333\n"
        ));
        for f in 0..frames {
            let t = f as f64 / frames as f64;
            let mut row: Vec<f64> = Vec::new();
            if reference_root {
                row.extend([0.0; 6]);
            }
            for (k, (_, _, o)) in bones.iter().enumerate() {
                if reference_root || k == 0 {
                    row.extend(o);
                }
                // the hips stand the body up (z 90°) and turn it about; every joint bends a little
                let wave = (t * 6.0 + k as f64).sin();
                if k == 0 {
                    row.extend([90.0 + 10.0 * wave, 20.0 * t, 30.0 * t]);
                } else {
                    row.extend([25.0 * wave, 10.0 * (t * 4.0 + k as f64).cos(), 5.0 * wave]);
                }
            }
            let line: Vec<String> = row.iter().map(|v| format!("{v}")).collect();
            text.push_str(&line.join(" "));
            text.push('\n');
        }
        text
    }

    #[test]
    fn a_still_reference_joint_above_the_hips_and_position_channels_change_nothing() {
        // the reference joint and the positions on every joint (equal to the offsets) describe the
        // same motion: the same angles, finite, and the hips' turns seen (they move the pelvis frame)
        let sk = Skeleton::humanoid();
        let angles = |reference_root: bool| {
            let text = x_axis_humanoid(reference_root);
            let r = super::super::bvh::parse("x.bvh", &text).unwrap();
            let m = map(&r, &BTreeMap::new()).unwrap();
            retarget(&r, &m, &sk, Plane::Frontal)
        };
        let (plain, referenced) = (angles(false), angles(true));
        assert_eq!(plain.mapped, referenced.mapped);
        let mut moved = 0.0_f64;
        for (a, b) in plain.angles.iter().zip(&referenced.angles) {
            for (x, y) in a.iter().zip(b) {
                assert!(x.is_finite() && y.is_finite());
                assert!((x - y).abs() < 1e-9, "{x} against {y}");
            }
        }
        for (a, b) in plain.angles.iter().zip(plain.angles.iter().skip(1)) {
            for (x, y) in a.iter().zip(b) {
                moved = moved.max((x - y).abs());
            }
        }
        assert!(moved.to_degrees() > 1.0, "the joints' bends are seen");
        // the knees bend by the recording's own amount, not by a pelvis frame gone wrong
        let knee = sk
            .dofs
            .iter()
            .position(|d| d.name == "left_knee.flexion")
            .unwrap();
        assert!(plain.mapped[knee]);
    }

    #[test]
    fn hips_on_one_point_take_the_frame_across_the_shoulders() {
        // both legs hanging from the pelvis's origin: no line across the hips, so the shoulders give it
        let mut r = named(&[
            "Hips",
            "LeftUpLeg",
            "RightUpLeg",
            "Neck",
            "LeftArm",
            "RightArm",
        ]);
        r.frames[0] = [
            [0.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 1.5, 0.0],
            [0.0, 1.45, -0.2],
            [0.0, 1.45, 0.2],
        ]
        .iter()
        .map(|p| Some(Vector3::from(*p)))
        .collect();
        let m = map(&r, &BTreeMap::new()).unwrap();
        let (origin, basis) = pose_basis(&r.frames[0], &m, false, Plane::Frontal).unwrap();
        assert_eq!(origin, Vector3::new(0.0, 1.0, 0.0));
        // the avatar's x (its left) is the recording's −z here, its up the recording's y
        assert!(
            (basis.column(0) - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12,
            "{basis}"
        );
        assert!((basis.column(1) - Vector3::y()).norm() < 1e-12, "{basis}");
        // and every joint on one point has no frame at all (None, never NaN)
        r.frames[0] = vec![Some(Vector3::zeros()); 6];
        assert!(pose_basis(&r.frames[0], &m, false, Plane::Frontal).is_none());
    }
}
