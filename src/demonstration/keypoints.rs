//! 2D keypoint tracks of a person seen in one plane, as a video tracker gives them (the paper's sequence 2
//! came from such a tracker, "limited … to tracking movements of the upper body in the plane").
//!
//! * CSV: rows `frame,time,joint,x,y[,confidence]` (a header line is optional); x and y in any unit,
//!   y pointing up; frames are grouped by `frame` and timed by `time` (s). A row with confidence < 0.1,
//!   or a joint absent from a frame, is a missing sample.
//! * OpenPose BODY_25: a folder of per-frame JSON files (`*_keypoints.json`, sorted by name), each with
//!   `people[0].pose_keypoints_2d` = 25 × (x, y, confidence) in image pixels (y pointing down); the frame
//!   rate is given by the scene (or `--fps`). OpenPose's older COCO model (18 keypoints, and the older
//!   key `pose_keypoints`) reads too.

use std::path::Path;

use nalgebra::Vector3;

use super::recording::{Format, Recording, RecordingError};

/// BODY_25 keypoint names, in order.
pub const BODY_25: [&str; 25] = [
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
    "REye",
    "LEye",
    "REar",
    "LEar",
    "LBigToe",
    "LSmallToe",
    "LHeel",
    "RBigToe",
    "RSmallToe",
    "RHeel",
];
/// OpenPose's older COCO model (18 keypoints), in order.
pub const COCO_18: [&str; 18] = [
    "Nose",
    "Neck",
    "RShoulder",
    "RElbow",
    "RWrist",
    "LShoulder",
    "LElbow",
    "LWrist",
    "RHip",
    "RKnee",
    "RAnkle",
    "LHip",
    "LKnee",
    "LAnkle",
    "REye",
    "LEye",
    "REar",
    "LEar",
];

/// Largest number of frames or joints read.
pub const MAX_FRAMES: usize = 1_000_000;
pub const MAX_JOINTS: usize = 256;
/// Samples below this confidence are missing.
pub const MIN_CONFIDENCE: f64 = 0.1;

/// Parse a keypoint CSV.
pub fn parse_csv(file: &str, text: &str) -> Result<Recording, RecordingError> {
    let mut joints: Vec<String> = Vec::new();
    let mut frame_ids: Vec<i64> = Vec::new();
    let mut times: Vec<f64> = Vec::new();
    let mut samples: Vec<Vec<Option<Vector3<f64>>>> = Vec::new();
    let mut header_seen = false;
    for (n, raw) in text.lines().enumerate() {
        let line = n + 1;
        let row = raw.trim();
        if row.is_empty() || row.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = row.split(',').map(str::trim).collect();
        if !header_seen && fields.first().is_some_and(|f| f.parse::<f64>().is_err()) {
            header_seen = true;
            let expect = ["frame", "time", "joint", "x", "y"];
            for (k, (got, want)) in fields.iter().zip(expect).enumerate() {
                if !got.eq_ignore_ascii_case(want) {
                    return Err(RecordingError::at(
                        file,
                        line,
                        k + 1,
                        format!(
                            "header column `{got}`: expected `{want}` (frame,time,joint,x,y[,confidence])"
                        ),
                    ));
                }
            }
            continue;
        }
        header_seen = true;
        if fields.len() < 5 || fields.len() > 6 {
            return Err(RecordingError::at(
                file,
                line,
                fields.len().min(6) + 1,
                format!(
                    "{} fields; expected frame,time,joint,x,y[,confidence]",
                    fields.len()
                ),
            ));
        }
        let num = |k: usize, what: &str| -> Result<f64, RecordingError> {
            let v: f64 = fields[k].parse().map_err(|_| {
                RecordingError::at(
                    file,
                    line,
                    k + 1,
                    format!("{what} `{}` is not a number", fields[k]),
                )
            })?;
            Ok(v)
        };
        let frame = num(0, "frame")?;
        if frame.fract() != 0.0 || !frame.is_finite() {
            return Err(RecordingError::at(
                file,
                line,
                1,
                format!("frame `{}` is not a whole number", fields[0]),
            ));
        }
        let time = num(1, "time")?;
        if !time.is_finite() {
            return Err(RecordingError::at(file, line, 2, "time is not finite"));
        }
        let name = fields[2];
        if name.is_empty() {
            return Err(RecordingError::at(file, line, 3, "empty joint name"));
        }
        let (x, y) = (num(3, "x")?, num(4, "y")?);
        let confidence = if fields.len() == 6 {
            num(5, "confidence")?
        } else {
            1.0
        };
        let frame = frame as i64;
        let f = match frame_ids.last() {
            Some(&last) if last == frame => frame_ids.len() - 1,
            Some(&last) if frame < last => {
                return Err(RecordingError::at(
                    file,
                    line,
                    1,
                    format!("frame {frame} comes after frame {last}: rows must be in frame order"),
                ));
            }
            _ => {
                if frame_ids.len() >= MAX_FRAMES {
                    return Err(RecordingError::at(
                        file,
                        line,
                        1,
                        format!("more than {MAX_FRAMES} frames"),
                    ));
                }
                if let Some(&t0) = times.last()
                    && time <= t0
                {
                    return Err(RecordingError::at(
                        file,
                        line,
                        2,
                        format!("time {time} is not after the previous frame's ({t0})"),
                    ));
                }
                frame_ids.push(frame);
                times.push(time);
                samples.push(vec![None; joints.len()]);
                frame_ids.len() - 1
            }
        };
        let j = match joints.iter().position(|j| j == name) {
            Some(j) => j,
            None => {
                if joints.len() >= MAX_JOINTS {
                    return Err(RecordingError::at(
                        file,
                        line,
                        3,
                        format!("more than {MAX_JOINTS} joints"),
                    ));
                }
                joints.push(name.to_string());
                for s in samples.iter_mut() {
                    s.push(None);
                }
                joints.len() - 1
            }
        };
        // NaN coordinates are a missing sample, as a tracker that lost the joint writes them
        if x.is_finite() && y.is_finite() && confidence >= MIN_CONFIDENCE {
            samples[f][j] = Some(Vector3::new(x, y, 0.0));
        }
    }
    if samples.len() < 2 {
        return Err(RecordingError::whole(
            file,
            format!("{} frame(s): a track needs at least two", samples.len()),
        ));
    }
    // frames the tracker dropped: a gap of k frame times holds k − 1 missing frames, filled below
    let mut steps: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    steps.sort_by(f64::total_cmp);
    let typical = steps[steps.len() / 2];
    let mut warnings = Vec::new();
    let mut dropped = Vec::new();
    let mut filled_times = vec![times[0]];
    let mut filled_samples = vec![samples[0].clone()];
    for k in 1..times.len() {
        let gap = ((times[k] - times[k - 1]) / typical).round() as usize;
        if gap >= 2 {
            if gap > 1000 {
                return Err(RecordingError::whole(
                    file,
                    format!(
                        "frame {} comes {} frame times after the previous one",
                        frame_ids[k], gap
                    ),
                ));
            }
            dropped.push(format!("{} after frame {}", gap - 1, frame_ids[k - 1]));
            for g in 1..gap {
                filled_times.push(times[k - 1] + g as f64 * typical);
                filled_samples.push(vec![None; joints.len()]);
            }
        }
        filled_times.push(times[k]);
        filled_samples.push(samples[k].clone());
    }
    if !dropped.is_empty() {
        warnings.push(format!(
            "missing frames ({}): interpolated",
            dropped.join(", ")
        ));
    }
    let (times, samples) = (filled_times, filled_samples);
    let frame_time = (times[times.len() - 1] - times[0]) / (times.len() - 1) as f64;
    if times
        .windows(2)
        .any(|w| ((w[1] - w[0]) - frame_time).abs() > 0.05 * frame_time)
    {
        warnings.push(format!(
            "frame times are irregular; played at a constant {frame_time:.4} s per frame"
        ));
    }
    finish(
        file,
        Format::KeypointsCsv,
        joints,
        frame_time,
        samples,
        warnings,
    )
}

fn finish(
    file: &str,
    format: Format,
    joints: Vec<String>,
    frame_time: f64,
    mut frames: Vec<Vec<Option<Vector3<f64>>>>,
    mut warnings: Vec<String>,
) -> Result<Recording, RecordingError> {
    let missing: usize = frames
        .iter()
        .map(|f| f.iter().filter(|p| p.is_none()).count())
        .sum();
    for f in frames.iter_mut() {
        f.resize(joints.len(), None);
    }
    let mut r = Recording {
        format,
        source: file.to_string(),
        parents: vec![None; joints.len()],
        joints,
        frame_time,
        frames,
        planar: true,
        root_rotation: None,
        rest: None,
        warnings: Vec::new(),
        angles: None,
    };
    let filled = super::recording::interpolate_missing(&mut r);
    if missing > 0 {
        warnings.push(format!(
            "{missing} missing samples; {filled} interpolated between tracked frames"
        ));
    }
    r.warnings = warnings;
    Ok(r)
}

/// Parse OpenPose BODY_25 frames given as `(name, text)` pairs in order.
pub fn parse_openpose_frames(
    source: &str,
    files: &[(String, String)],
    fps: f64,
) -> Result<Recording, RecordingError> {
    if !(fps > 0.0 && fps <= 1000.0) {
        return Err(RecordingError::whole(
            source,
            format!("frame rate {fps} must be in (0, 1000]"),
        ));
    }
    let mut frames: Vec<Vec<Option<Vector3<f64>>>> = Vec::with_capacity(files.len());
    let mut empty = 0;
    // BODY_25 or COCO (18 keypoints), fixed by the first frame with a person in it
    let mut model: Option<&'static [&'static str]> = None;
    for (k, (name, text)) in files.iter().enumerate() {
        let v: serde_json::Value = serde_json::from_str(text).map_err(|e| {
            RecordingError::at(
                name,
                e.line(),
                e.column(),
                format!("not OpenPose JSON: {e}"),
            )
        })?;
        let people = v
            .get("people")
            .and_then(|p| p.as_array())
            .ok_or_else(|| RecordingError::at_frame(name, k, "no `people` array"))?;
        let mut frame = Vec::new();
        if let Some(person) = people.first() {
            let kp = person
                .get("pose_keypoints_2d")
                .or_else(|| person.get("pose_keypoints"))
                .and_then(|p| p.as_array())
                .ok_or_else(|| {
                    RecordingError::at_frame(name, k, "no `pose_keypoints_2d` for the first person")
                })?;
            let names: &'static [&'static str] = match (model, kp.len()) {
                (Some(m), n) if n == 3 * m.len() => m,
                (None, 75) => &BODY_25,
                (None, 54) => &COCO_18,
                (m, n) => {
                    let expected = match m {
                        Some(m) => format!(
                            "the earlier frames' {} ({} keypoints)",
                            3 * m.len(),
                            m.len()
                        ),
                        None => "75 (BODY_25) or 54 (COCO)".to_string(),
                    };
                    return Err(RecordingError::at_frame(
                        name,
                        k,
                        format!("{n} keypoint numbers; expected {expected}"),
                    ));
                }
            };
            model = Some(names);
            frame = vec![None; names.len()];
            for (j, slot) in frame.iter_mut().enumerate() {
                let get = |i: usize| kp[3 * j + i].as_f64();
                let (Some(x), Some(y), Some(c)) = (get(0), get(1), get(2)) else {
                    return Err(RecordingError::at_frame(
                        name,
                        k,
                        format!("keypoint {} ({}) is not three numbers", j, names[j]),
                    ));
                };
                // OpenPose writes 0, 0, 0 for a joint it did not find; image y points down
                if c >= MIN_CONFIDENCE && x.is_finite() && y.is_finite() {
                    *slot = Some(Vector3::new(x, -y, 0.0));
                }
            }
        } else {
            empty += 1;
        }
        frames.push(frame);
    }
    if frames.len() < 2 {
        return Err(RecordingError::whole(
            source,
            format!("{} frame(s): a track needs at least two", frames.len()),
        ));
    }
    let Some(names) = model else {
        return Err(RecordingError::whole(source, "nobody in any frame"));
    };
    let mut warnings = Vec::new();
    if empty > 0 {
        warnings.push(format!("{empty} frames with nobody in them"));
    }
    finish(
        source,
        Format::OpenPose,
        names.iter().map(|s| s.to_string()).collect(),
        1.0 / fps,
        frames,
        warnings,
    )
}

/// Read a folder of OpenPose frames.
pub fn load_openpose_folder(dir: &Path, fps: f64) -> Result<Recording, RecordingError> {
    let source = dir.display().to_string();
    let mut paths: Vec<_> = std::fs::read_dir(dir)
        .map_err(|e| RecordingError::whole(&source, format!("cannot read the folder: {e}")))?
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    paths.sort();
    if paths.len() > MAX_FRAMES {
        return Err(RecordingError::whole(
            &source,
            format!("{} frames: more than {MAX_FRAMES}", paths.len()),
        ));
    }
    let mut files = Vec::with_capacity(paths.len());
    for p in &paths {
        let name = p.display().to_string();
        let text = std::fs::read_to_string(p)
            .map_err(|e| RecordingError::whole(&name, format!("cannot read: {e}")))?;
        files.push((name, text));
    }
    parse_openpose_frames(&source, &files, fps)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_rows_group_into_frames_and_gaps_are_interpolated() {
        let text = "frame,time,joint,x,y,confidence\n0,0.0,LShoulder,0.2,1.4,0.9\n0,0.0,LElbow,0.2,1.1,0.9\n1,0.04,LShoulder,0.2,1.4,0.9\n1,0.04,LElbow,0.3,1.1,0.05\n2,0.08,LShoulder,0.2,1.4,0.9\n2,0.08,LElbow,0.4,1.1,0.9\n";
        let r = parse_csv("k.csv", text).unwrap();
        assert_eq!(r.joints, vec!["LShoulder", "LElbow"]);
        assert_eq!(r.frames.len(), 3);
        assert!((r.frame_time - 0.04).abs() < 1e-12);
        // the low-confidence elbow of frame 1 is interpolated
        assert!((r.frames[1][1].unwrap().x - 0.3).abs() < 1e-12);
        assert_eq!(r.warnings.len(), 1);
    }

    #[test]
    fn dropped_frames_are_restored_by_interpolation() {
        // frame 2 is missing (and so is its time): restored half-way, with a warning naming the gap
        let text = "frame,time,joint,x,y\n0,0.00,LWrist,0.0,1.0\n1,0.04,LWrist,0.1,1.0\n3,0.12,LWrist,0.3,1.0\n4,0.16,LWrist,0.4,1.0\n";
        let r = parse_csv("k.csv", text).unwrap();
        assert_eq!(r.frames.len(), 5);
        assert!((r.frame_time - 0.04).abs() < 1e-12);
        assert!((r.frames[2][0].unwrap().x - 0.2).abs() < 1e-12);
        assert!(
            r.warnings.iter().any(|w| w.contains("1 after frame 1")),
            "{:?}",
            r.warnings
        );
        // NaN coordinates are missing samples, interpolated with a warning
        let text = "frame,time,joint,x,y\n0,0.00,LWrist,0.0,1.0\n1,0.04,LWrist,NaN,NaN\n2,0.08,LWrist,0.2,1.0\n";
        let r = parse_csv("k.csv", text).unwrap();
        assert!((r.frames[1][0].unwrap().x - 0.1).abs() < 1e-12);
        assert!(
            r.warnings.iter().any(|w| w.contains("1 missing samples")),
            "{:?}",
            r.warnings
        );
    }

    #[test]
    fn csv_errors_are_located() {
        let e = parse_csv("k.csv", "frame,time,joint,x,y\n0,0,a,1,2\n1,0.1,a,1\n").unwrap_err();
        assert_eq!((e.line, e.column), (Some(3), Some(5)), "{e}");
        let e = parse_csv("k.csv", "frame,time,joint,x,y\n0,0,a,1,two\n1,0.1,a,1,2\n").unwrap_err();
        assert_eq!((e.line, e.column), (Some(2), Some(5)));
        let e = parse_csv("k.csv", "frame,tme,joint,x,y\n").unwrap_err();
        assert_eq!((e.line, e.column), (Some(1), Some(2)));
        let e = parse_csv("k.csv", "0,0,a,1,2\n0,0,b,1,2\n1,0,a,1,2\n").unwrap_err();
        assert!(e.message.contains("not after"), "{e}");
        assert!(parse_csv("k.csv", "0,0,a,1,2\n").is_err());
    }

    #[test]
    fn openpose_frames() {
        let frame = |x: f64| {
            let mut kp = vec![0.0; 75];
            kp[3 * 5] = x;
            kp[3 * 5 + 1] = 100.0;
            kp[3 * 5 + 2] = 0.8;
            format!("{{\"version\":1.3,\"people\":[{{\"pose_keypoints_2d\":{kp:?}}}]}}")
        };
        let files = vec![
            ("f0.json".to_string(), frame(10.0)),
            ("f1.json".to_string(), frame(12.0)),
        ];
        let r = parse_openpose_frames("dir", &files, 25.0).unwrap();
        assert_eq!(r.frames.len(), 2);
        assert_eq!(r.frames[1][5], Some(Vector3::new(12.0, -100.0, 0.0)));
        assert_eq!(r.frames[0][0], None, "an untracked joint stays missing");
        let bad = vec![
            (
                "f0.json".to_string(),
                "{\"people\": [{\"pose_keypoints_2d\": [1, 2]}]}".to_string(),
            ),
            files[0].clone(),
        ];
        let e = parse_openpose_frames("dir", &bad, 25.0).unwrap_err();
        assert!(e.to_string().contains("f0.json (frame 0)"), "{e}");
        // the older COCO model (18 keypoints, older key name) reads too; mixing models does not
        let coco = |x: f64| {
            let mut kp = vec![0.0; 54];
            kp[3 * 5] = x;
            kp[3 * 5 + 1] = 100.0;
            kp[3 * 5 + 2] = 0.8;
            format!("{{\"people\":[{{\"pose_keypoints\":{kp:?}}}]}}")
        };
        let files = vec![
            ("c0.json".to_string(), coco(10.0)),
            ("c1.json".to_string(), coco(11.0)),
        ];
        let r = parse_openpose_frames("dir", &files, 25.0).unwrap();
        assert_eq!(r.joints.len(), 18);
        assert_eq!(r.joints[5], "LShoulder");
        assert_eq!(r.frames[1][5], Some(Vector3::new(11.0, -100.0, 0.0)));
        let mixed = vec![
            ("c0.json".to_string(), coco(10.0)),
            ("f1.json".to_string(), frame(12.0)),
        ];
        let e = parse_openpose_frames("dir", &mixed, 25.0).unwrap_err();
        assert!(e.to_string().contains("f1.json (frame 1)"), "{e}");
        let nobody = vec![("e0.json".to_string(), "{\"people\":[]}".to_string()); 2];
        assert!(
            parse_openpose_frames("dir", &nobody, 25.0)
                .unwrap_err()
                .to_string()
                .contains("nobody")
        );
    }
}
