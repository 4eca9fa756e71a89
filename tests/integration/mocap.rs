//! Motion capture: every shipped clip imports; other skeletons, names, axes and units import the same;
//! bad files are refused with their place; sequence 2 from real data is learned.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use mimesis::body::skeleton::Skeleton;
use mimesis::demonstration::recording::{self, Format};
use mimesis::demonstration::retarget::{self, Plane};

use crate::common::{mimesis, mimesis_ok, repo, scratch_dir};

/// The real clips: the copies in `assets/mocap/`, and the shared originals when they are present.
fn shipped_clips() -> Vec<PathBuf> {
    let mut clips = Vec::new();
    for dir in [
        repo().join("assets/mocap"),
        repo().join("../shared/data/mocap"),
    ] {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        let mut here: Vec<PathBuf> = entries
            .map(|e| e.unwrap().path())
            .filter(|p| {
                let name = p.file_name().unwrap().to_string_lossy().to_string();
                name.ends_with(".bvh") || (name.starts_with("deepmimic_") && name.ends_with(".txt"))
            })
            .collect();
        here.sort();
        clips.extend(here);
    }
    clips
}

#[test]
fn every_shipped_bvh_and_deepmimic_clip_imports() {
    let clips = shipped_clips();
    let expected: BTreeMap<&str, (usize, f64)> = BTreeMap::from([
        ("cmu_01_01.bvh", (2752, 1.0 / 120.0)),
        ("deepmimic_humanoid3d_walk.txt", (39, 1.0 / 30.0)),
        ("deepmimic_humanoid3d_punch.txt", (65, 1.0 / 30.0)),
        ("deepmimic_humanoid3d_dance_a.txt", (98, 1.0 / 60.0)),
        // Bandai Namco's: a still reference joint above the hips, six channels on every joint
        ("dataset-1_kick_normal_001.bvh", (358, 1.0 / 30.0)),
        ("dataset-1_slash_normal_001.bvh", (402, 1.0 / 30.0)),
        ("dataset-1_walk_old_001.bvh", (285, 1.0 / 30.0)),
        ("dataset-1_run_happy_001.bvh", (140, 1.0 / 30.0)),
    ]);
    for name in expected.keys() {
        assert!(
            clips.iter().any(|c| c.file_name().unwrap() == *name),
            "{name} is shipped in assets/mocap"
        );
    }
    // the further whole-body clips of ../shared/data/mocap, when it is there
    let shared: BTreeMap<&str, (usize, f64)> = BTreeMap::from([
        ("deepmimic_humanoid3d_backflip.txt", (29, 1.0 / 16.0)),
        ("deepmimic_humanoid3d_cartwheel.txt", (164, 1.0 / 60.0)),
        ("deepmimic_humanoid3d_crawl.txt", (177, 1.0 / 60.0)),
        ("deepmimic_humanoid3d_getup_faceup.txt", (227, 1.0 / 60.0)),
        ("deepmimic_humanoid3d_jump.txt", (107, 1.0 / 60.0)),
        ("deepmimic_humanoid3d_kick.txt", (47, 1.0 / 30.0)),
        ("deepmimic_humanoid3d_spin.txt", (107, 1.0 / 24.0)),
    ]);
    let skeleton = Skeleton::humanoid();
    for clip in &clips {
        let r = recording::load(clip, None).unwrap_or_else(|e| panic!("{e}"));
        let name = clip.file_name().unwrap().to_string_lossy().to_string();
        let Some(&(frames, frame_time)) = expected.get(name.as_str()).or(shared.get(name.as_str()))
        else {
            panic!("{name}: a clip this test does not know yet (add its frames and rate)");
        };
        assert_eq!(r.frames.len(), frames, "{name}");
        assert!(
            (r.frame_time - frame_time).abs() < 1e-4,
            "{name}: {}",
            r.frame_time
        );
        assert!(matches!(r.format, Format::Bvh | Format::DeepMimic));
        let mapping = retarget::map(&r, &BTreeMap::new()).unwrap();
        for landmark in [
            "pelvis",
            "left_shoulder",
            "left_elbow",
            "left_wrist",
            "right_knee",
            "right_ankle",
        ] {
            assert!(
                mapping.landmarks.contains_key(landmark),
                "{name}: {landmark} mapped"
            );
        }
        let t = retarget::retarget(&r, &mapping, &skeleton, Plane::Frontal);
        let mapped = t.mapped.iter().filter(|&&m| m).count();
        assert!(mapped >= 19, "{name}: {mapped} DOF mapped");
        for q in &t.angles {
            for (d, a) in q.iter().enumerate() {
                let dof = &skeleton.dofs[d];
                assert!(
                    a.is_finite() && *a >= dof.min - 1e-9 && *a <= dof.max + 1e-9,
                    "{name}: {}",
                    dof.name
                );
            }
        }
        // the recording moves the avatar: the arms swing through more than 10°
        let shoulder = skeleton.dof_index("left_shoulder.flexion").unwrap();
        let (lo, hi) = t
            .angles
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), q| {
                (lo.min(q[shoulder]), hi.max(q[shoulder]))
            });
        assert!(
            (hi - lo).to_degrees() > 10.0,
            "{name}: shoulder range {}°",
            (hi - lo).to_degrees()
        );
        // and the command line reads it too
        let out = mimesis(&["import", &clip.display().to_string()], &repo());
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(stdout.contains(&format!("{frames} frames")), "{stdout}");
    }
}

/// One humanoid, written as BVH: Mixamo-like names and a clavicle, a T-pose at rest, centimetres,
/// Y up. `frames` holds, per frame, the rotations (degrees about the file's x, y, z) of the joints
/// named, applied in the order Z, X, Y.
struct Humanoid;

/// (name, parent, offset in cm, Y up, the figure facing +z with its left at +x)
const JOINTS: [(&str, Option<usize>, [f64; 3]); 21] = [
    ("Hips", None, [0.0, 95.0, 0.0]),
    ("Spine", Some(0), [0.0, 10.0, 0.0]),
    ("Spine1", Some(1), [0.0, 15.0, 0.0]),
    ("Neck", Some(2), [0.0, 22.0, 0.0]),
    ("Head", Some(3), [0.0, 10.0, 0.0]),
    ("LeftShoulder", Some(2), [4.0, 17.0, 0.0]),
    ("LeftArm", Some(5), [14.0, 0.0, 0.0]),
    ("LeftForeArm", Some(6), [27.0, 0.0, 0.0]),
    ("LeftHand", Some(7), [25.0, 0.0, 0.0]),
    ("RightShoulder", Some(2), [-4.0, 17.0, 0.0]),
    ("RightArm", Some(9), [-14.0, 0.0, 0.0]),
    ("RightForeArm", Some(10), [-27.0, 0.0, 0.0]),
    ("RightHand", Some(11), [-25.0, 0.0, 0.0]),
    ("LeftUpLeg", Some(0), [9.0, -5.0, 0.0]),
    ("LeftLeg", Some(13), [0.0, -42.0, 0.0]),
    ("LeftFoot", Some(14), [0.0, -41.0, 0.0]),
    ("LeftToeBase", Some(15), [0.0, -5.0, 12.0]),
    ("RightUpLeg", Some(0), [-9.0, -5.0, 0.0]),
    ("RightLeg", Some(17), [0.0, -42.0, 0.0]),
    ("RightFoot", Some(18), [0.0, -41.0, 0.0]),
    ("RightToeBase", Some(19), [0.0, -5.0, 12.0]),
];

/// How a file writes the same body: `to_file` maps a Y-up vector into the file's axes (a rotation),
/// `scale` the unit, `names` renames joints, `order` the rotation channels' order (after mapping).
struct Convention {
    to_file: [[f64; 3]; 3],
    scale: f64,
    prefix: &'static str,
    crlf: bool,
}

impl Humanoid {
    /// BVH text of `poses` (per frame: joint → (z, x, y) rotation in degrees about the Y-up axes).
    fn bvh(c: &Convention, poses: &[BTreeMap<&str, [f64; 3]>]) -> String {
        let m = nalgebra::Matrix3::from_row_slice(&c.to_file.concat());
        // a Y-up rotation about axis e is, in the file, a rotation about m·e: name the file's axis and sign
        let axis_name = |e: nalgebra::Vector3<f64>| -> (&'static str, f64) {
            let v = m * e;
            let k = (0..3)
                .max_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs()))
                .unwrap();
            (["Xrotation", "Yrotation", "Zrotation"][k], v[k].signum())
        };
        let axes = [
            nalgebra::Vector3::z(),
            nalgebra::Vector3::x(),
            nalgebra::Vector3::y(),
        ];
        let channels: Vec<(&str, f64)> = axes.iter().map(|e| axis_name(*e)).collect();
        let rot_names: Vec<&str> = channels.iter().map(|c| c.0).collect();
        let mut s = String::from("HIERARCHY\n");
        let children = |j: usize| -> Vec<usize> {
            (0..JOINTS.len())
                .filter(|&k| JOINTS[k].1 == Some(j))
                .collect()
        };
        fn write(
            s: &mut String,
            j: usize,
            depth: usize,
            c: &Convention,
            m: &nalgebra::Matrix3<f64>,
            rot_names: &[&str],
            children: &dyn Fn(usize) -> Vec<usize>,
        ) {
            let pad = "  ".repeat(depth);
            let (name, parent, offset) = JOINTS[j];
            let o = m * nalgebra::Vector3::from(offset) * c.scale;
            let kind = if parent.is_none() { "ROOT" } else { "JOINT" };
            s.push_str(&format!("{pad}{kind} {}{name}\n{pad}{{\n", c.prefix));
            s.push_str(&format!("{pad}  OFFSET {:.6} {:.6} {:.6}\n", o.x, o.y, o.z));
            if parent.is_none() {
                s.push_str(&format!(
                    "{pad}  CHANNELS 6 Xposition Yposition Zposition {}\n",
                    rot_names.join(" ")
                ));
            } else {
                s.push_str(&format!("{pad}  CHANNELS 3 {}\n", rot_names.join(" ")));
            }
            let kids = children(j);
            if kids.is_empty() {
                let end = m * nalgebra::Vector3::from(offset).normalize() * 8.0 * c.scale;
                s.push_str(&format!(
                    "{pad}  End Site\n{pad}  {{\n{pad}    OFFSET {:.6} {:.6} {:.6}\n{pad}  }}\n",
                    end.x, end.y, end.z
                ));
            }
            for k in kids {
                write(s, k, depth + 1, c, m, rot_names, children);
            }
            s.push_str(&format!("{pad}}}\n"));
        }
        write(&mut s, 0, 0, c, &m, &rot_names, &children);
        // the root's channels are written depth first, like the hierarchy
        let mut order = Vec::new();
        fn visit(j: usize, order: &mut Vec<usize>, children: &dyn Fn(usize) -> Vec<usize>) {
            order.push(j);
            for k in children(j) {
                visit(k, order, children);
            }
        }
        visit(0, &mut order, &children);
        s.push_str(&format!(
            "MOTION\nFrames: {}\nFrame Time: 0.0333333\n",
            poses.len()
        ));
        for pose in poses {
            let mut row = Vec::new();
            for &j in &order {
                if j == 0 {
                    let p = m * nalgebra::Vector3::from(JOINTS[0].2) * c.scale;
                    row.extend([p.x, p.y, p.z]);
                }
                let r = pose.get(JOINTS[j].0).copied().unwrap_or([0.0; 3]);
                row.extend((0..3).map(|k| r[k] * channels[k].1));
            }
            s.push_str(
                &row.iter()
                    .map(|v| format!("{v:.6}"))
                    .collect::<Vec<_>>()
                    .join(" "),
            );
            s.push('\n');
        }
        if c.crlf { s.replace('\n', "\r\n") } else { s }
    }
}

fn poses() -> Vec<BTreeMap<&'static str, [f64; 3]>> {
    vec![
        // T-pose
        BTreeMap::new(),
        // the left forearm turned forward by 90° about the vertical: the elbow bent 90°
        BTreeMap::from([("LeftForeArm", [0.0, 0.0, -90.0])]),
        // both arms lowered to the sides; the right knee bent 60° (the shin back), the trunk turned
        BTreeMap::from([
            ("LeftArm", [-90.0, 0.0, 0.0]),
            ("RightArm", [90.0, 0.0, 0.0]),
            ("RightLeg", [0.0, 60.0, 0.0]),
            ("Spine", [0.0, 0.0, 20.0]),
        ]),
    ]
}

fn import_text(dir: &Path, name: &str, text: &str) -> retarget::Retargeted {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    let r = recording::load(&path, None).unwrap_or_else(|e| panic!("{e}"));
    let mapping = retarget::map(&r, &BTreeMap::new()).unwrap();
    retarget::retarget(&r, &mapping, &Skeleton::humanoid(), Plane::Frontal)
}

#[test]
fn other_skeletons_axes_units_and_names_import_the_same() {
    let dir = scratch_dir("mocap-conventions");
    let y_up_cm = Convention {
        to_file: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        scale: 1.0,
        prefix: "",
        crlf: false,
    };
    // Blender-style: Z up, the figure facing −y, metres, Mixamo names, CRLF lines
    let z_up_m = Convention {
        to_file: [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]],
        scale: 0.01,
        prefix: "mixamorig:",
        crlf: true,
    };
    // facing +x (the figure's left at −z), inches
    let x_forward = Convention {
        to_file: [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]],
        scale: 1.0 / 2.54,
        prefix: "",
        crlf: false,
    };
    let reference = import_text(&dir, "y_up.bvh", &Humanoid::bvh(&y_up_cm, &poses()));
    let sk = Skeleton::humanoid();
    let deg = |t: &retarget::Retargeted, f: usize, name: &str| {
        t.angles[f][sk.dof_index(name).unwrap()].to_degrees()
    };
    // the poses come out as the avatar's
    assert!(deg(&reference, 0, "left_elbow.flexion").abs() < 2.0);
    assert!(
        (deg(&reference, 1, "left_elbow.flexion") - 90.0).abs() < 3.0,
        "{}",
        deg(&reference, 1, "left_elbow.flexion")
    );
    assert!(
        deg(&reference, 0, "left_shoulder.abduction").abs() > 80.0,
        "T-pose: arms out"
    );
    assert!(
        deg(&reference, 2, "left_shoulder.abduction").abs() < 5.0,
        "arms lowered"
    );
    assert!(
        (deg(&reference, 2, "right_knee.flexion").abs() - 60.0).abs() < 3.0,
        "{}",
        deg(&reference, 2, "right_knee.flexion")
    );
    assert!(
        (deg(&reference, 2, "waist.rotation").abs() - 20.0).abs() < 3.0,
        "{}",
        deg(&reference, 2, "waist.rotation")
    );
    for (name, c) in [("z_up.bvh", &z_up_m), ("x_forward.bvh", &x_forward)] {
        let t = import_text(&dir, name, &Humanoid::bvh(c, &poses()));
        assert_eq!(t.mapped, reference.mapped, "{name}: the same DOF mapped");
        for f in 0..3 {
            for d in 0..sk.dof_count() {
                let (a, b) = (
                    t.angles[f][d].to_degrees(),
                    reference.angles[f][d].to_degrees(),
                );
                assert!(
                    (a - b).abs() < 0.5,
                    "{name} frame {f} {}: {a} vs {b}",
                    sk.dofs[d].name
                );
            }
        }
    }
}

#[test]
fn keypoint_tracks_from_trackers_drive_the_arms() {
    let dir = scratch_dir("mocap-keypoints");
    // a MediaPipe-style CSV in pixels (y down is not allowed: y up as documented), the left forearm
    // raised from hanging to horizontal-forward over 20 frames; the right wrist lost for two frames
    let mut csv = String::from("frame,time,joint,x,y,confidence\n");
    for f in 0..20 {
        let t = f as f64 / 25.0;
        let a = std::f64::consts::FRAC_PI_2 * f as f64 / 19.0;
        let rows = [
            ("left_shoulder", 200.0, 500.0),
            ("left_elbow", 200.0, 350.0),
            (
                "left_wrist",
                200.0 + 130.0 * a.sin(),
                350.0 - 130.0 * a.cos(),
            ),
            ("right_shoulder", 40.0, 500.0),
            ("right_elbow", 40.0, 350.0),
            ("right_wrist", 40.0, 220.0),
            ("left_hip", 170.0, 200.0),
            ("right_hip", 70.0, 200.0),
        ];
        for (name, x, y) in rows {
            let confidence = if name == "right_wrist" && (8..10).contains(&f) {
                0.0
            } else {
                0.9
            };
            csv.push_str(&format!("{f},{t:.3},{name},{x:.2},{y:.2},{confidence}\n"));
        }
    }
    let path = dir.join("track.csv");
    std::fs::write(&path, &csv).unwrap();
    let r = recording::load(&path, None).unwrap();
    assert!(r.planar);
    assert!(
        r.warnings.iter().any(|w| w.contains("missing")),
        "{:?}",
        r.warnings
    );
    let mapping = retarget::map(&r, &BTreeMap::new()).unwrap();
    let sk = Skeleton::humanoid();
    let t = retarget::retarget(&r, &mapping, &sk, Plane::Frontal);
    let elbow = sk.dof_index("left_elbow.flexion").unwrap();
    assert!(t.mapped[elbow]);
    assert!(t.angles[0][elbow].to_degrees().abs() < 3.0);
    assert!(
        (t.angles[19][elbow].to_degrees().abs() - 90.0).abs() < 3.0,
        "{}",
        t.angles[19][elbow].to_degrees()
    );
    // the legs are not in the track: at rest and excluded
    let knee = sk.dof_index("left_knee.flexion").unwrap();
    assert!(!t.mapped[knee]);
    // OpenPose BODY_25 frames of the same arm, in pixels with y down, one frame without a person
    let op = dir.join("openpose");
    std::fs::create_dir_all(&op).unwrap();
    for f in 0..10 {
        let a = std::f64::consts::FRAC_PI_2 * f as f64 / 9.0;
        let mut kp = vec![0.0; 75];
        let mut put = |j: usize, x: f64, y: f64| {
            kp[3 * j] = x;
            kp[3 * j + 1] = 800.0 - y;
            kp[3 * j + 2] = 0.9;
        };
        put(5, 200.0, 500.0); // LShoulder
        put(6, 200.0, 350.0); // LElbow
        put(7, 200.0 + 130.0 * a.sin(), 350.0 - 130.0 * a.cos()); // LWrist
        put(2, 40.0, 500.0); // RShoulder
        put(3, 40.0, 350.0); // RElbow
        put(4, 40.0, 220.0); // RWrist
        put(8, 120.0, 200.0); // MidHip
        put(12, 170.0, 200.0); // LHip
        put(9, 70.0, 200.0); // RHip
        put(1, 120.0, 520.0); // Neck
        let people = if f == 4 {
            String::new()
        } else {
            format!("{{\"pose_keypoints_2d\":{kp:?}}}")
        };
        std::fs::write(
            op.join(format!("clip_{f:012}_keypoints.json")),
            format!("{{\"version\":1.3,\"people\":[{people}]}}"),
        )
        .unwrap();
    }
    let r = recording::load(&op, Some(25.0)).unwrap();
    assert_eq!(r.frames.len(), 10);
    assert!(
        r.warnings
            .iter()
            .any(|w| w.contains("missing") || w.contains("no person")),
        "{:?}",
        r.warnings
    );
    let mapping = retarget::map(&r, &BTreeMap::new()).unwrap();
    let t = retarget::retarget(&r, &mapping, &sk, Plane::Frontal);
    assert!(
        (t.angles[9][elbow].to_degrees().abs() - 90.0).abs() < 3.0,
        "{}",
        t.angles[9][elbow].to_degrees()
    );
    assert!(t.angles.iter().flatten().all(|a| a.is_finite()));
}

/// `mimesis import` on a bad file: non-zero exit, and the message names the file and the place.
fn refused(dir: &Path, name: &str, text: &str, place: &str, what: &str) {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    let out = mimesis(&["import", &path.display().to_string()], dir);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{name} accepted");
    assert!(
        stderr.contains(&format!("{name}{place}")),
        "{name}: expected `{name}{place}` in: {stderr}"
    );
    assert!(
        stderr.contains(what),
        "{name}: expected `{what}` in: {stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn bad_recordings_are_refused_with_their_place() {
    let dir = scratch_dir("mocap-bad");
    let good = Humanoid::bvh(
        &Convention {
            to_file: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            scale: 1.0,
            prefix: "",
            crlf: false,
        },
        &poses(),
    );
    let lines: Vec<&str> = good.lines().collect();
    let motion = lines.iter().position(|l| *l == "MOTION").unwrap();
    let first_frame = motion + 4; // 1-based line of the first frame row
    // BVH: a frame row one value short, a NaN, an unknown channel, a bad channel count, no motion,
    // a frame count far off, truncated in the hierarchy
    let short = {
        let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        let row = &mut l[first_frame - 1];
        let cut = row.rfind(' ').unwrap();
        row.truncate(cut);
        l.join("\n")
    };
    refused(
        &dir,
        "short.bvh",
        &short,
        &format!(":{first_frame}"),
        "values",
    );
    let nan = {
        let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        l[first_frame - 1] = l[first_frame - 1].replacen("0.000000", "nan", 1);
        l.join("\n")
    };
    refused(&dir, "nan.bvh", &nan, &format!(":{first_frame}"), "");
    refused(
        &dir,
        "channel.bvh",
        &good.replacen("Xrotation", "Wrotation", 1),
        ":",
        "Wrotation",
    );
    refused(
        &dir,
        "count.bvh",
        &good.replacen("CHANNELS 3", "CHANNELS 4", 1),
        ":",
        "",
    );
    refused(
        &dir,
        "nomotion.bvh",
        &lines[..motion].join("\n"),
        "",
        "MOTION",
    );
    refused(
        &dir,
        "frames.bvh",
        &good.replace("Frames: 3", "Frames: 30"),
        "",
        "frames",
    );
    refused(&dir, "cut.bvh", &good[..good.len() / 3], "", "");
    // an off-by-one frame count is only a warning
    let path = dir.join("offbyone.bvh");
    std::fs::write(&path, good.replace("Frames: 3", "Frames: 4")).unwrap();
    let out = mimesis_ok(&["import", &path.display().to_string()], &dir);
    assert!(
        String::from_utf8_lossy(&out.stdout)
            .to_lowercase()
            .contains("warning"),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    // DeepMimic: malformed JSON (line and column), a frame of the wrong length, a zero quaternion
    let clip =
        std::fs::read_to_string(repo().join("assets/mocap/deepmimic_humanoid3d_walk.txt")).unwrap();
    refused(
        &dir,
        "broken.txt",
        &clip[..clip.len() / 2],
        ":",
        "DeepMimic",
    );
    let v: serde_json::Value = serde_json::from_str(&clip).unwrap();
    let mut wrong = v.clone();
    wrong["Frames"][3].as_array_mut().unwrap().pop();
    refused(
        &dir,
        "wrong.txt",
        &wrong.to_string(),
        " (frame 3)",
        "43 numbers",
    );
    let mut zero = v.clone();
    for k in 4..8 {
        zero["Frames"][5][k] = serde_json::json!(0.0);
    }
    refused(
        &dir,
        "zero.txt",
        &zero.to_string(),
        " (frame 5)",
        "quaternion",
    );
    // keypoint CSV: a bad header, a word for a number, frames out of order, a single frame
    refused(&dir, "header.csv", "frame,time,name,x,y\n", ":1:3", "joint");
    refused(
        &dir,
        "word.csv",
        "frame,time,joint,x,y\n0,0,LWrist,1,2\n1,0.04,LWrist,one,2\n",
        ":3:4",
        "not a number",
    );
    refused(
        &dir,
        "order.csv",
        "frame,time,joint,x,y\n1,0,LWrist,1,2\n0,0.04,LWrist,1,2\n",
        ":3:1",
        "frame order",
    );
    refused(
        &dir,
        "single.csv",
        "frame,time,joint,x,y\n0,0,LWrist,1,2\n",
        "",
        "two",
    );
    // joints the avatar does not know at all
    refused(
        &dir,
        "strangers.csv",
        "frame,time,joint,x,y\n0,0,tail,1,2\n1,0.04,tail,1,2\n",
        "",
        "tail",
    );
    // not a recording
    refused(&dir, "notes.txt", "hello", "", "not a recording");
    // OpenPose: a frame of the wrong length is named by its file
    let op = dir.join("op");
    std::fs::create_dir_all(&op).unwrap();
    std::fs::write(
        op.join("a_000_keypoints.json"),
        "{\"people\":[{\"pose_keypoints_2d\":[1,2,3]}]}",
    )
    .unwrap();
    std::fs::write(op.join("a_001_keypoints.json"), "{\"people\":[]}").unwrap();
    let out = mimesis(&["import", &op.display().to_string()], &dir);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains("a_000_keypoints.json (frame 0)"),
        "{stderr}"
    );
}

#[test]
fn a_scene_naming_a_missing_joint_is_refused_by_name() {
    let dir = scratch_dir("mocap-missing-joint");
    let clip = repo().join("assets/mocap/deepmimic_humanoid3d_punch.txt");
    let scene = format!(
        "(format_version: 1, name: \"m\", seed: 1, demonstration: Recording((path: \"{}\", retarget: {{ \"LeftHandIndex1\": \"left_hand\" }})), phases: [Observe(repetitions: 1)])",
        clip.display()
    );
    std::fs::write(dir.join("m.ron"), scene).unwrap();
    let out = mimesis(&["check", "m.ron"], &dir);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("m.ron") && stderr.contains("LeftHandIndex1"),
        "{stderr}"
    );
}

#[test]
fn import_writes_a_scene_that_runs_from_anywhere() {
    let dir = scratch_dir("mocap-scene-out");
    let scene = dir.join("scenes/punch.ron");
    std::fs::create_dir_all(scene.parent().unwrap()).unwrap();
    mimesis_ok(
        &[
            "import",
            "assets/mocap/deepmimic_humanoid3d_punch.txt",
            "--scene-out",
            &scene.display().to_string(),
        ],
        &repo(),
    );
    let text = std::fs::read_to_string(&scene).unwrap();
    assert!(text.contains("deepmimic_humanoid3d_punch.txt"), "{text}");
    // run from an unrelated folder: the recording is found from the scene
    mimesis_ok(&["run", &scene.display().to_string(), "--out", "out"], &dir);
    let metrics: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("out/metrics.json")).unwrap()).unwrap();
    assert!(
        metrics["steps_demonstrated"].as_u64().unwrap() >= 3,
        "{metrics}"
    );
    assert!(
        metrics["joint_correlation"].as_f64().unwrap() > 0.5,
        "{metrics}"
    );
    assert!(metrics["motor_correlation"].is_null());
    assert!(dir.join("out/fig6_demonstration.png").exists());
}

#[test]
fn sequence_two_from_a_real_person_is_learned_and_reproduced() {
    let dir = scratch_dir("mocap-sequence2");
    mimesis_ok(
        &["run", "sequence2", "--out", &dir.display().to_string()],
        &repo(),
    );
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(m["all_criteria_met"], true, "{m}");
    assert_eq!(m["order_correct"].as_f64().unwrap(), 1.0, "{m}");
    assert!(m["joint_correlation"].as_f64().unwrap() >= 0.9, "{m}");
    // at least three cycles of oscillation: six reversals or more
    assert!(m["steps_demonstrated"].as_u64().unwrap() >= 6, "{m}");
    assert!(dir.join("fig6_demonstration.png").exists());
}

/// Every real recording Mimesis ships — the scenes' and the corpus's (`scenes/corpus/`: different
/// people, sources, skeletons and movements, none tuned for) — is imitated to every criterion for
/// recordings, with the default parameters. (`dance_a`, whose arms cross the chest past the shoulder's
/// range, failed until its angles were fitted within the ranges instead of clamped one by one; the
/// Bandai Namco clips, with a still reference joint above the hips and six channels a joint, had NaN
/// angles until the pelvis frame turned with the joint the body branches from.)
#[test]
fn every_shipped_recording_and_the_corpus_meet_the_criteria() {
    let mut scenes: Vec<PathBuf> = ["sequence2", "punch", "walk", "jumps"]
        .iter()
        .map(|s| repo().join(format!("scenes/{s}.ron")))
        .collect();
    let mut corpus: Vec<PathBuf> = std::fs::read_dir(repo().join("scenes/corpus"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    corpus.sort();
    assert!(corpus.len() >= 8, "the corpus holds {} clips", corpus.len());
    scenes.extend(corpus);
    let mut failures = Vec::new();
    let mut corpus_met = 0;
    for scene in &scenes {
        let name = scene.file_stem().unwrap().to_string_lossy().to_string();
        let dir = scratch_dir(&format!("corpus-{name}"));
        mimesis_ok(
            &[
                "run",
                &scene.display().to_string(),
                "--out",
                &dir.display().to_string(),
            ],
            &repo(),
        );
        let m: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("metrics.json")).unwrap()).unwrap();
        assert_eq!(m["demonstration"], "Recorded", "{name}: {m}");
        if m["all_criteria_met"] == true && scene.parent().is_some_and(|p| p.ends_with("corpus")) {
            corpus_met += 1;
        }
        if m["all_criteria_met"] != true {
            let missed: Vec<String> = m["criteria"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|c| c["met"] != true)
                .map(|c| format!("{} = {} ({})", c["name"], c["value"], c["bound"]))
                .collect();
            failures.push(format!("{name}: {}", missed.join(", ")));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(
        corpus_met >= 13,
        "{corpus_met} corpus clips meet every criterion"
    );
}

/// `metrics.json` of a run, as JSON.
fn metrics(out: &std::process::Output) -> serde_json::Value {
    serde_json::from_slice(&out.stdout).expect("run prints metrics.json")
}

#[test]
fn a_runs_joints_csv_is_a_recording_of_either_avatar() {
    let dir = scratch_dir("joint_table");
    let scene = repo().join("scenes/sequence1.ron");
    mimesis_ok(&["run", scene.to_str().unwrap(), "--out", "first"], &dir);
    let table = dir.join("first/joints.csv");
    let r = recording::load(&table, None).unwrap();
    assert_eq!(r.format, Format::JointAngles);
    // sequence 1: three repetitions of 6 s, a rest of 1 s, then the imitator's reproduction
    let play = |avatar: &str, start: f64, end: f64, name: &str| {
        let s = dir.join(name);
        std::fs::write(
            &s,
            format!(
                "(format_version: 1, demonstration: Recording((path: \"first/joints.csv\", avatar: {avatar}, start: {start}, end: Some({end}))), phases: [Observe(repetitions: 3), Rest(seconds: 1.0), Reproduce(cycles: 1)])"
            ),
        )
        .unwrap();
        metrics(&mimesis_ok(&["run", s.to_str().unwrap()], &dir))
    };
    // the imitatee's first repetition, and the imitator's reproduction: the imitator teaches the next
    for (avatar, start, end) in [("Imitatee", 0.0, 6.0), ("Imitator", 19.0, 25.5)] {
        let m = play(avatar, start, end, &format!("{avatar}.ron"));
        assert_eq!(m["demonstration"], "Recorded");
        assert_eq!(m["all_criteria_met"], true, "{avatar}: {m}");
        assert!(
            m["steps_demonstrated"].as_u64().unwrap() >= 4,
            "{avatar}: {m}"
        );
    }
    // negative control: the imitator's stretch while it only watched holds nothing to imitate
    let idle = play("Imitator", 0.0, 6.0, "idle.ron");
    assert_eq!(idle["all_criteria_met"], false, "{idle}");
    // a table naming a DOF the avatar lacks, or with a broken value, is refused with its place
    refused(
        &dir,
        "bad.csv",
        "time,left_elbow.flexion_deg,tail.wag_deg\n0,0,0\n0.01,1,1\n",
        ": column 3",
        "tail.wag_deg",
    );
    refused(
        &dir,
        "bad2.csv",
        "time,left_elbow.flexion_deg\n0,0\n0.01,1e999\n",
        ":3:2",
        "not a finite number",
    );
}
