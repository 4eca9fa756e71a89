//! A motion recording, whatever its format: named joints (with their parents, when the format has a
//! hierarchy) and their positions frame by frame. BVH and DeepMimic clips are turned into positions by
//! their own forward kinematics; 2D keypoint tracks are positions already (in a plane).

use std::path::Path;

use nalgebra::Vector3;

/// Where a recording came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Format {
    Bvh,
    DeepMimic,
    /// `frame,time,joint,x,y[,confidence]` rows.
    KeypointsCsv,
    /// A folder of OpenPose BODY_25 `*_keypoints.json` frames.
    OpenPose,
    /// Mimesis's joint-angle table (`time` and a column per DOF in degrees, as `joints.csv`).
    JointAngles,
}

impl Format {
    pub fn name(self) -> &'static str {
        match self {
            Format::Bvh => "BVH",
            Format::DeepMimic => "DeepMimic clip",
            Format::KeypointsCsv => "2D keypoint track (CSV)",
            Format::OpenPose => "OpenPose BODY_25 frames (JSON)",
            Format::JointAngles => "joint-angle table (CSV)",
        }
    }
}

/// A recording.
#[derive(Clone, Debug, PartialEq)]
pub struct Recording {
    pub format: Format,
    pub source: String,
    pub joints: Vec<String>,
    /// Parent of each joint (None for roots, and for formats without a hierarchy).
    pub parents: Vec<Option<usize>>,
    /// Seconds per frame.
    pub frame_time: f64,
    /// Position of each joint in each frame (None: not tracked in that frame).
    pub frames: Vec<Vec<Option<Vector3<f64>>>>,
    /// 2D data: positions lie in the x–y plane (x to the subject's left, y up).
    pub planar: bool,
    /// For hierarchical recordings: the root joint's world rotation in each frame …
    pub root_rotation: Option<Vec<nalgebra::Matrix3<f64>>>,
    /// … and every joint's position in the zero pose (all rotations zero, root at the origin), from which
    /// the pelvis frame is found whatever the recording's axis conventions.
    pub rest: Option<Vec<Vector3<f64>>>,
    pub warnings: Vec<String>,
    /// A joint-angle table's angles (then there are no joint positions: `joints` is empty and each
    /// frame holds none).
    pub angles: Option<super::angles::AngleTrack>,
}

impl Recording {
    /// Duration in seconds.
    pub fn duration(&self) -> f64 {
        self.frames.len() as f64 * self.frame_time
    }

    /// Index of a joint by name.
    pub fn joint(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j == name)
    }
}

/// A located problem with a recording.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{file}{}: {message}", location(self))]
pub struct RecordingError {
    pub file: String,
    pub line: Option<usize>,
    pub column: Option<usize>,
    pub frame: Option<usize>,
    pub message: String,
}

fn location(e: &RecordingError) -> String {
    let mut s = String::new();
    if let Some(l) = e.line {
        s.push_str(&format!(":{l}"));
        if let Some(c) = e.column {
            s.push_str(&format!(":{c}"));
        }
    }
    if let Some(f) = e.frame {
        s.push_str(&format!(" (frame {f})"));
    }
    s
}

impl RecordingError {
    pub fn at_line(file: &str, line: usize, message: impl Into<String>) -> Self {
        Self {
            file: file.to_string(),
            line: Some(line),
            column: None,
            frame: None,
            message: message.into(),
        }
    }

    pub fn at(file: &str, line: usize, column: usize, message: impl Into<String>) -> Self {
        Self {
            file: file.to_string(),
            line: Some(line),
            column: Some(column),
            frame: None,
            message: message.into(),
        }
    }

    pub fn at_frame(file: &str, frame: usize, message: impl Into<String>) -> Self {
        Self {
            file: file.to_string(),
            line: None,
            column: None,
            frame: Some(frame),
            message: message.into(),
        }
    }

    pub fn whole(file: &str, message: impl Into<String>) -> Self {
        Self {
            file: file.to_string(),
            line: None,
            column: None,
            frame: None,
            message: message.into(),
        }
    }
}

/// Largest recording file read (bytes).
pub const MAX_FILE_BYTES: u64 = 256 * 1024 * 1024;
/// The longest recording read (seconds: an hour of motion).
pub const MAX_RECORDING_SECONDS: f64 = 3600.0;
/// A frame lasts between these (seconds: 10 kHz to one frame per 10 s).
pub const FRAME_SECONDS: (f64, f64) = (1e-4, 10.0);

/// A recording's time span is within the documented maxima, before anything is resampled from it.
pub(crate) fn check_span(file: &str, r: Recording) -> Result<Recording, RecordingError> {
    let ft = r.frame_time;
    if !(ft.is_finite() && ft >= FRAME_SECONDS.0 && ft <= FRAME_SECONDS.1) {
        return Err(RecordingError::at_frame(
            file,
            1,
            format!(
                "a frame lasts {ft:?} s; frames last {} to {} s",
                FRAME_SECONDS.0, FRAME_SECONDS.1
            ),
        ));
    }
    if r.duration() > MAX_RECORDING_SECONDS {
        let beyond = (MAX_RECORDING_SECONDS / ft).floor() as usize;
        return Err(RecordingError::at_frame(
            file,
            beyond,
            format!(
                "the recording spans {:.0} s; recordings are at most {MAX_RECORDING_SECONDS} s",
                r.duration()
            ),
        ));
    }
    Ok(r)
}

/// Which format a path holds: by extension, or (for `.txt`/`.json`) by content.
pub fn detect(path: &Path, head: &str) -> Option<Format> {
    if path.is_dir() {
        return Some(Format::OpenPose);
    }
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "bvh" => Some(Format::Bvh),
        "csv" if super::angles::is_table(head) => Some(Format::JointAngles),
        "csv" => Some(Format::KeypointsCsv),
        _ => {
            let t = head.trim_start();
            if t.starts_with("HIERARCHY") {
                Some(Format::Bvh)
            } else if t.starts_with('{') && head.contains("\"Frames\"") {
                Some(Format::DeepMimic)
            } else if t.starts_with('{') && head.contains("pose_keypoints") {
                Some(Format::OpenPose)
            } else if t.starts_with("frame,") {
                Some(Format::KeypointsCsv)
            } else if super::angles::is_table(head) {
                Some(Format::JointAngles)
            } else {
                None
            }
        }
    }
}

/// Read a recording of any supported format. `fps` is the frame rate of an OpenPose folder (its JSON
/// frames carry no time).
pub fn load(path: &Path, fps: Option<f64>) -> Result<Recording, RecordingError> {
    let file = path.display().to_string();
    if path.is_dir() {
        return super::keypoints::load_openpose_folder(path, fps.unwrap_or(30.0))
            .and_then(|r| check_span(&file, r));
    }
    let meta = std::fs::metadata(path)
        .map_err(|e| RecordingError::whole(&file, format!("cannot read: {e}")))?;
    if meta.len() > MAX_FILE_BYTES {
        return Err(RecordingError::whole(
            &file,
            format!(
                "{} bytes: larger than any recording read ({MAX_FILE_BYTES})",
                meta.len()
            ),
        ));
    }
    let bytes = std::fs::read(path)
        .map_err(|e| RecordingError::whole(&file, format!("cannot read: {e}")))?;
    let text = String::from_utf8(bytes).map_err(|e| {
        RecordingError::whole(
            &file,
            format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
        )
    })?;
    parse(path, &file, text, fps)
}

/// Parse a recording's text as the format its path and content say (see [`detect`]), within the
/// documented maxima: what [`load`] does once the file is read. `file` names it in errors.
pub fn parse(
    path: &Path,
    file: &str,
    text: String,
    fps: Option<f64>,
) -> Result<Recording, RecordingError> {
    let head: String = text.chars().take(4096).collect();
    let parsed = match detect(path, &head) {
        Some(Format::Bvh) => super::bvh::parse(file, &text),
        Some(Format::DeepMimic) => super::deepmimic::parse(file, &text),
        Some(Format::KeypointsCsv) => super::keypoints::parse_csv(file, &text),
        Some(Format::JointAngles) => super::angles::parse(file, &text),
        Some(Format::OpenPose) => super::keypoints::parse_openpose_frames(
            file,
            &[(file.to_string(), text)],
            fps.unwrap_or(30.0),
        ),
        None => Err(RecordingError::whole(
            file,
            "not a recording this build reads (BVH, DeepMimic clip, keypoint CSV, OpenPose JSON or a joint-angle table)",
        )),
    };
    parsed.and_then(|r| check_span(file, r))
}

/// Fill missing positions by linear interpolation between the nearest tracked frames (the ends hold the
/// nearest value); returns how many were filled. A joint never tracked stays missing.
pub fn interpolate_missing(r: &mut Recording) -> usize {
    let mut filled = 0;
    for j in 0..r.joints.len() {
        // one pass: each gap is filled from the tracked frames on either side of it
        let mut before: Option<usize> = None;
        let mut f = 0;
        while f < r.frames.len() {
            if r.frames[f][j].is_some() {
                before = Some(f);
                f += 1;
                continue;
            }
            let after = (f + 1..r.frames.len()).find(|&k| r.frames[k][j].is_some());
            if before.is_none() && after.is_none() {
                break; // never tracked: stays missing
            }
            let end = after.unwrap_or(r.frames.len());
            for g in f..end {
                let v = match (before, after) {
                    (Some(a), Some(b)) => {
                        let (pa, pb) = (r.frames[a][j].unwrap(), r.frames[b][j].unwrap());
                        pa + (pb - pa) * ((g - a) as f64 / (b - a) as f64)
                    }
                    (Some(a), None) => r.frames[a][j].unwrap(),
                    (None, Some(b)) => r.frames[b][j].unwrap(),
                    (None, None) => continue,
                };
                r.frames[g][j] = Some(v);
                filled += 1;
            }
            f = end;
        }
    }
    filled
}

#[cfg(test)]
pub(crate) mod fuzz {
    //! No input makes a loader, the mapping or the retargeting panic; every refusal names the file.
    use super::*;
    use proptest::prelude::*;
    use std::collections::BTreeMap;

    const BVH: &str = "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n JOINT LeftUpLeg\n {\n  OFFSET 9 -5 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n  JOINT LeftLeg\n  {\n   OFFSET 0 -42 0\n   CHANNELS 3 Zrotation Xrotation Yrotation\n   End Site\n   {\n    OFFSET 0 -41 0\n   }\n  }\n }\n JOINT Spine\n {\n  OFFSET 0 10 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n  JOINT LeftArm\n  {\n   OFFSET 14 15 0\n   CHANNELS 3 Zrotation Xrotation Yrotation\n   JOINT LeftForeArm\n   {\n    OFFSET 27 0 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n    End Site\n    {\n     OFFSET 25 0 0\n    }\n   }\n  }\n }\n}\nMOTION\nFrames: 2\nFrame Time: 0.04\n0 90 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n0 90 0 0 0 0 10 0 0 20 0 0 0 0 0 0 0 0 30 0 0\n";
    const CSV: &str = "frame,time,joint,x,y,confidence\n0,0,LShoulder,0.2,1.4,0.9\n0,0,LElbow,0.2,1.1,0.9\n0,0,LWrist,0.2,0.85,0.9\n0,0,RShoulder,-0.2,1.4,0.9\n1,0.04,LShoulder,0.2,1.4,0.9\n1,0.04,LElbow,0.25,1.1,0.9\n1,0.04,LWrist,0.4,1.0,0.9\n1,0.04,RShoulder,-0.2,1.4,0.9\n";

    const ANGLES: &str = "# a run's joints.csv\ntime,imitatee.left_elbow.flexion_deg,imitatee.left_shoulder.flexion_deg,imitator.left_elbow.flexion_deg\n0,0,0,0\n0.01,5,2,4\n0.02,10,4,9\n0.03,15,6,14\n0.04,20,8,19\n";

    fn deepmimic() -> String {
        let q = "1,0,0,0";
        let frame = format!("[0.0333,0,0.85,0,{q},{q},{q},{q},0.3,{q},{q},0.5,{q},0,{q},{q},0]");
        format!("{{\"Loop\": \"none\", \"Frames\": [{frame},\n{frame}]}}")
    }

    /// Parse `text` as `format`; a success must map and retarget to finite angles.
    fn exercise(format: Format, name: &str, text: &str) -> Result<(), TestCaseError> {
        let parsed = match format {
            Format::Bvh => crate::demonstration::bvh::parse(name, text),
            Format::DeepMimic => crate::demonstration::deepmimic::parse(name, text),
            Format::KeypointsCsv => crate::demonstration::keypoints::parse_csv(name, text),
            Format::JointAngles => crate::demonstration::angles::parse(name, text),
            Format::OpenPose => crate::demonstration::keypoints::parse_openpose_frames(
                name,
                &[
                    (name.to_string(), text.to_string()),
                    (name.to_string(), text.to_string()),
                ],
                25.0,
            ),
        };
        match parsed {
            Ok(mut r) => {
                interpolate_missing(&mut r);
                if let Ok(m) = crate::demonstration::retarget::map(&r, &BTreeMap::new()) {
                    let sk = crate::body::skeleton::Skeleton::humanoid();
                    let plane = crate::demonstration::retarget::Plane::Frontal;
                    let t = crate::demonstration::retarget::retarget(&r, &m, &sk, plane);
                    prop_assert!(t.angles.iter().flatten().all(|a| a.is_finite()));
                }
            }
            Err(e) => prop_assert!(e.to_string().starts_with(name), "{}", e),
        }
        Ok(())
    }

    /// A valid source of each format, named with the extension [`super::detect`] reads it by.
    pub(crate) fn sources() -> [(&'static str, String); 5] {
        // BODY_25: the first 15 keypoints tracked, eyes, ears and feet not
        let openpose = format!(
            "{{\"version\":1.3,\"people\":[{{\"pose_keypoints_2d\":[320,100,0.9,320,140,0.9,280,140,0.9,270,200,0.9,265,250,0.9,360,140,0.9,370,200,0.9,375,250,0.9,320,260,0.9,300,260,0.9,300,340,0.9,300,420,0.9,340,260,0.9,340,340,0.9,340,420,0.9{}]}}]}}",
            ",0,0,0".repeat(10)
        );
        [
            ("f.bvh", BVH.to_string()),
            ("f.txt", deepmimic()),
            ("f.csv", CSV.to_string()),
            ("f.json", openpose),
            ("j.csv", ANGLES.to_string()),
        ]
    }

    /// `bytes` with `edits` applied: (position, byte, kind) — replace, delete, or put a digit, a sign
    /// or a point in a number (the values change, not only the syntax).
    pub(crate) fn mutate(mut bytes: Vec<u8>, edits: &[(usize, u8, u8)]) -> Vec<u8> {
        for &(pos, byte, kind) in edits {
            if bytes.is_empty() {
                break;
            }
            let pos = pos % bytes.len();
            match kind {
                0 => bytes[pos] = byte,
                1 => {
                    bytes.remove(pos);
                }
                _ => bytes[pos] = b"0123456789-.e"[byte as usize % 13],
            }
        }
        bytes
    }

    fn formats() -> [(Format, String); 3] {
        [
            (Format::Bvh, BVH.to_string()),
            (Format::DeepMimic, deepmimic()),
            (Format::KeypointsCsv, CSV.to_string()),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

        #[test]
        fn garbage_never_panics(bytes in prop::collection::vec(any::<u8>(), 0..300), which in 0usize..4) {
            let text = String::from_utf8_lossy(&bytes);
            let format = [Format::Bvh, Format::DeepMimic, Format::KeypointsCsv, Format::OpenPose][which];
            exercise(format, "g.rec", &text)?;
        }

        #[test]
        fn mutations_never_panic(which in 0usize..3, edits in prop::collection::vec((any::<usize>(), any::<u8>(), 0u8..3), 1..6)) {
            let (format, text) = formats()[which].clone();
            let mut bytes = text.into_bytes();
            for (pos, byte, kind) in edits {
                if bytes.is_empty() { break; }
                let pos = pos % bytes.len();
                match kind {
                    0 => bytes[pos] = byte,
                    1 => { bytes.remove(pos); }
                    // a digit, a sign or a point in a number: the values change, not only the syntax
                    _ => bytes[pos] = b"0123456789-.e"[byte as usize % 13],
                }
            }
            exercise(format, "m.rec", &String::from_utf8_lossy(&bytes))?;
        }

        #[test]
        fn truncations_never_panic(which in 0usize..3, cut in 0usize..3000) {
            let (format, text) = formats()[which].clone();
            let cut = cut % text.len();
            exercise(format, "t.rec", &text[..cut])?;
        }
    }

    #[test]
    fn the_fuzzed_sources_are_valid() {
        for (format, text) in formats() {
            exercise(format, "v.rec", &text).unwrap();
            let ok = match format {
                Format::Bvh => crate::demonstration::bvh::parse("v", &text).is_ok(),
                Format::DeepMimic => crate::demonstration::deepmimic::parse("v", &text).is_ok(),
                _ => crate::demonstration::keypoints::parse_csv("v", &text).is_ok(),
            };
            assert!(ok, "{format:?}");
        }
    }
}
