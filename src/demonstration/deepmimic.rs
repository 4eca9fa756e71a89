//! DeepMimic clips (JSON: `{"Loop": "wrap"|"none", "Frames": [[44 numbers], …]}`): per frame its duration,
//! the root's position and quaternion (w, x, y, z), then local rotations — chest, neck, right hip
//! (quaternion), right knee (angle about local z), right ankle, right shoulder (quaternions), right elbow
//! (angle), and the same for the left side — over the humanoid's fixed segment offsets (metres, parent
//! frame, right is +z; see `assets/mocap/README.md`).

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

use super::recording::{Format, Recording, RecordingError};

/// Numbers per frame.
pub const FRAME_LEN: usize = 44;
/// Largest number of frames read.
pub const MAX_FRAMES: usize = 1_000_000;

/// Joints whose positions the clip gives, with their parent and offset.
const JOINTS: [(&str, Option<usize>, [f64; 3]); 15] = [
    ("root", None, [0.0, 0.0, 0.0]),
    ("chest", Some(0), [0.0, 0.236151, 0.0]),
    ("neck", Some(1), [0.0, 0.223894, 0.0]),
    ("right_hip", Some(0), [0.0, 0.0, 0.084887]),
    ("right_knee", Some(3), [0.0, -0.421546, 0.0]),
    ("right_ankle", Some(4), [0.0, -0.40987, 0.0]),
    ("right_shoulder", Some(1), [-0.02405, 0.2435, 0.18311]),
    ("right_elbow", Some(6), [0.0, -0.274788, 0.0]),
    ("right_wrist", Some(7), [0.0, -0.258947, 0.0]),
    ("left_hip", Some(0), [0.0, 0.0, -0.084887]),
    ("left_knee", Some(9), [0.0, -0.421546, 0.0]),
    ("left_ankle", Some(10), [0.0, -0.40987, 0.0]),
    ("left_shoulder", Some(1), [-0.02405, 0.2435, -0.18311]),
    ("left_elbow", Some(12), [0.0, -0.274788, 0.0]),
    ("left_wrist", Some(13), [0.0, -0.258947, 0.0]),
];

#[derive(serde::Deserialize)]
#[serde(rename_all = "PascalCase")]
struct Clip {
    #[serde(default)]
    #[allow(dead_code)]
    r#loop: Option<String>,
    frames: Vec<Vec<f64>>,
}

fn quat(file: &str, frame: usize, v: &[f64]) -> Result<Matrix3<f64>, RecordingError> {
    let q = Quaternion::new(v[0], v[1], v[2], v[3]);
    if q.norm().is_nan() || q.norm() <= 1e-6 {
        return Err(RecordingError::at_frame(
            file,
            frame,
            "a zero (or NaN) quaternion",
        ));
    }
    Ok(UnitQuaternion::from_quaternion(q)
        .to_rotation_matrix()
        .into_inner())
}

/// Parse a DeepMimic clip into joint positions per frame.
pub fn parse(file: &str, text: &str) -> Result<Recording, RecordingError> {
    let clip: Clip = serde_json::from_str(text).map_err(|e| {
        RecordingError::at(
            file,
            e.line(),
            e.column(),
            format!("not a DeepMimic clip: {e}"),
        )
    })?;
    if clip.frames.is_empty() {
        return Err(RecordingError::whole(file, "no frames"));
    }
    if clip.frames.len() > MAX_FRAMES {
        return Err(RecordingError::whole(
            file,
            format!("{} frames: more than {MAX_FRAMES}", clip.frames.len()),
        ));
    }
    let mut frames = Vec::with_capacity(clip.frames.len());
    let mut roots = Vec::with_capacity(clip.frames.len());
    let mut durations = Vec::new();
    for (k, f) in clip.frames.iter().enumerate() {
        if f.len() != FRAME_LEN {
            return Err(RecordingError::at_frame(
                file,
                k,
                format!("{} numbers; a frame has {FRAME_LEN}", f.len()),
            ));
        }
        if let Some(i) = f.iter().position(|v| !v.is_finite()) {
            return Err(RecordingError::at_frame(
                file,
                k,
                format!("number {} is not finite", i + 1),
            ));
        }
        durations.push(f[0]);
        let z = |a: f64| crate::body::kinematics::axis_rotation(&Vector3::z(), a);
        let local: [Matrix3<f64>; 15] = [
            quat(file, k, &f[4..8])?,
            quat(file, k, &f[8..12])?,
            quat(file, k, &f[12..16])?,
            quat(file, k, &f[16..20])?,
            z(f[20]),
            quat(file, k, &f[21..25])?,
            quat(file, k, &f[25..29])?,
            z(f[29]),
            Matrix3::identity(),
            quat(file, k, &f[30..34])?,
            z(f[34]),
            quat(file, k, &f[35..39])?,
            quat(file, k, &f[39..43])?,
            z(f[43]),
            Matrix3::identity(),
        ];
        let mut rot: Vec<Matrix3<f64>> = Vec::with_capacity(15);
        let mut pos: Vec<Vector3<f64>> = Vec::with_capacity(15);
        for (j, (_, parent, offset)) in JOINTS.iter().enumerate() {
            let offset = Vector3::from(*offset);
            let (p, r) = match parent {
                None => (Vector3::new(f[1], f[2], f[3]), local[0]),
                Some(p) => (pos[*p] + rot[*p] * offset, rot[*p] * local[j]),
            };
            pos.push(p);
            rot.push(r);
        }
        roots.push(rot[0]);
        frames.push(pos.into_iter().map(Some).collect());
    }
    // the zero pose: every rotation identity, the root at the origin
    let mut rest: Vec<Vector3<f64>> = Vec::with_capacity(15);
    for (_, parent, offset) in JOINTS.iter() {
        let p = parent
            .map(|p| rest[p] + Vector3::from(*offset))
            .unwrap_or_else(Vector3::zeros);
        rest.push(p);
    }
    let frame_time = durations[0];
    let mut warnings = Vec::new();
    if !(frame_time > 0.0 && frame_time <= 10.0) {
        return Err(RecordingError::at_frame(
            file,
            0,
            format!("frame duration {frame_time} s must be in (0, 10]"),
        ));
    }
    // (a looping clip's last frame may carry no duration)
    if durations[..durations.len() - 1]
        .iter()
        .any(|d| (d - frame_time).abs() > 0.01 * frame_time)
    {
        warnings.push(format!(
            "frame durations vary; played at a constant {frame_time} s per frame"
        ));
    }
    Ok(Recording {
        format: Format::DeepMimic,
        source: file.to_string(),
        joints: JOINTS.iter().map(|j| j.0.to_string()).collect(),
        parents: JOINTS.iter().map(|j| j.1).collect(),
        frame_time,
        frames,
        planar: false,
        root_rotation: Some(roots),
        rest: Some(rest),
        warnings,
        angles: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A frame with every rotation at identity: duration, root position, then the 40 rotation numbers.
    fn identity_frame() -> String {
        let q = [1.0, 0.0, 0.0, 0.0];
        let mut v = vec![0.0333, 0.0, 0.85, 0.0];
        v.extend(q); // root
        v.extend(q); // chest
        v.extend(q); // neck
        for _ in 0..2 {
            v.extend(q); // hip
            v.push(0.0); // knee
            v.extend(q); // ankle
            v.extend(q); // shoulder
            v.push(0.0); // elbow
        }
        assert_eq!(v.len(), FRAME_LEN);
        format!(
            "[{}]",
            v.iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join(",")
        )
    }

    #[test]
    fn rest_frame_positions() {
        let text = format!("{{\"Loop\": \"wrap\", \"Frames\": [{}]}}", identity_frame());
        let r = parse("c.txt", &text).unwrap();
        assert_eq!(r.joints.len(), 15);
        let wrist = r.frames[0][r.joint("right_wrist").unwrap()].unwrap();
        assert!(
            (wrist
                - Vector3::new(
                    -0.02405,
                    0.85 + 0.236151 + 0.2435 - 0.274788 - 0.258947,
                    0.18311
                ))
            .norm()
                < 1e-9,
            "{wrist:?}"
        );
    }

    #[test]
    fn bad_frames_are_located() {
        let e = parse("c.txt", "{\"Frames\": [[1, 2, 3]]}").unwrap_err();
        assert_eq!(e.frame, Some(0));
        let e = parse("c.txt", "{\"Frames\": [\n[1, 2,\n").unwrap_err();
        assert!(e.line.is_some(), "{e}");
        let zero = identity_frame().replacen("1,0,0,0", "0,0,0,0", 1);
        let e = parse(
            "c.txt",
            &format!("{{\"Frames\": [{}, {}]}}", identity_frame(), zero),
        )
        .unwrap_err();
        assert_eq!(e.frame, Some(1), "{e}");
    }
}
