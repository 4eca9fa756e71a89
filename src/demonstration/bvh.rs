//! BVH (Biovision hierarchy) files: a `HIERARCHY` of joints with offsets and per-joint channel lists (any
//! rotation order, 3 or 6 channels, `End Site`s), then `MOTION` with a frame count, a frame time and one
//! line of channel values per frame. A frame count that is off by one is accepted with a warning; every
//! other inconsistency is an error naming the file, the line and what was expected.

use nalgebra::{Matrix3, Vector3};

use super::recording::{Format, Recording, RecordingError};

/// Largest number of joints and frames a BVH file may declare.
pub const MAX_JOINTS: usize = 1024;
pub const MAX_FRAMES: usize = 2_000_000;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Channel {
    Xposition,
    Yposition,
    Zposition,
    Xrotation,
    Yrotation,
    Zrotation,
}

impl Channel {
    fn is_position(self) -> bool {
        matches!(
            self,
            Channel::Xposition | Channel::Yposition | Channel::Zposition
        )
    }
}

#[derive(Clone, Debug)]
struct Joint {
    name: String,
    parent: Option<usize>,
    offset: Vector3<f64>,
    channels: Vec<Channel>,
    /// Index of the joint's first channel in a frame line.
    first_channel: usize,
    /// An `End Site` (a leaf's far end, no channels).
    end_site: bool,
}

struct Lexer<'a> {
    file: &'a str,
    /// The lines not yet split into tokens: the hierarchy is read token by token, and the frames
    /// (nearly all of a file) line by line without ever becoming tokens.
    lines: std::iter::Enumerate<std::str::Lines<'a>>,
    tokens: Vec<(usize, &'a str)>,
    at: usize,
}

impl<'a> Lexer<'a> {
    fn new(file: &'a str, text: &'a str) -> Self {
        Self {
            file,
            lines: text.lines().enumerate(),
            tokens: Vec::new(),
            at: 0,
        }
    }

    /// Token `k` (line, text), splitting further lines as needed.
    fn token(&mut self, k: usize) -> Option<(usize, &'a str)> {
        while self.tokens.len() <= k {
            let (n, line) = self.lines.next()?;
            self.tokens
                .extend(line.split_whitespace().map(move |t| (n + 1, t)));
        }
        self.tokens.get(k).copied()
    }

    fn line(&mut self) -> usize {
        self.token(self.at)
            .or(self.tokens.last().copied())
            .map(|t| t.0)
            .unwrap_or(1)
    }

    fn err(&mut self, message: impl Into<String>) -> RecordingError {
        RecordingError::at_line(self.file, self.line(), message)
    }

    fn next(&mut self, expected: &str) -> Result<&'a str, RecordingError> {
        let Some(t) = self.token(self.at) else {
            return Err(self.err(format!("the file ends where {expected} was expected")));
        };
        self.at += 1;
        Ok(t.1)
    }

    fn expect(&mut self, word: &str) -> Result<(), RecordingError> {
        let line = self.line();
        let t = self.next(&format!("`{word}`"))?;
        if t.eq_ignore_ascii_case(word) {
            Ok(())
        } else {
            Err(RecordingError::at_line(
                self.file,
                line,
                format!("expected `{word}`, found `{t}`"),
            ))
        }
    }

    fn number(&mut self, what: &str) -> Result<f64, RecordingError> {
        let line = self.line();
        let t = self.next(what)?;
        let v: f64 = t.parse().map_err(|_| {
            RecordingError::at_line(self.file, line, format!("{what}: `{t}` is not a number"))
        })?;
        if !v.is_finite() {
            return Err(RecordingError::at_line(
                self.file,
                line,
                format!("{what}: `{t}` is not finite"),
            ));
        }
        Ok(v)
    }

    fn peek(&mut self) -> Option<&'a str> {
        self.token(self.at).map(|t| t.1)
    }
}

/// Parse a BVH document into joint positions per frame.
pub fn parse(file: &str, text: &str) -> Result<Recording, RecordingError> {
    let mut lx = Lexer::new(file, text);
    lx.expect("HIERARCHY")?;
    let mut joints: Vec<Joint> = Vec::new();
    let mut channels_total = 0usize;
    // ROOT
    let line = lx.line();
    let root = lx.next("`ROOT`")?;
    if !root.eq_ignore_ascii_case("ROOT") {
        return Err(RecordingError::at_line(
            file,
            line,
            format!("expected `ROOT`, found `{root}`"),
        ));
    }
    parse_joint(&mut lx, &mut joints, None, &mut channels_total)?;
    if lx.peek().is_some_and(|t| t.eq_ignore_ascii_case("ROOT")) {
        return Err(lx.err("a second ROOT: only one skeleton per file is supported"));
    }
    lx.expect("MOTION")?;
    lx.expect("Frames:")?;
    let line = lx.line();
    let declared = lx.number("the frame count")?;
    if declared < 0.0 || declared.fract() != 0.0 || declared as usize > MAX_FRAMES {
        return Err(RecordingError::at_line(
            file,
            line,
            format!("frame count {declared} must be a whole number up to {MAX_FRAMES}"),
        ));
    }
    let declared = declared as usize;
    lx.expect("Frame")?;
    lx.expect("Time:")?;
    let line = lx.line();
    let frame_time = lx.number("the frame time")?;
    if frame_time <= 0.0 || frame_time > 10.0 {
        return Err(RecordingError::at_line(
            file,
            line,
            format!("frame time {frame_time} s must be in (0, 10]"),
        ));
    }
    // Frames: one line each.
    let first_frame_token = lx.at;
    let mut warnings = Vec::new();
    let lines: Vec<(usize, &str)> = {
        let start_line = lx
            .token(first_frame_token)
            .map(|t| t.0)
            .unwrap_or(usize::MAX);
        text.lines()
            .enumerate()
            .map(|(n, l)| (n + 1, l))
            .filter(|(n, l)| *n >= start_line && !l.trim().is_empty())
            .collect()
    };
    if lines.len() > declared + 1 {
        return Err(RecordingError::at_line(
            file,
            lines.get(declared).map(|l| l.0).unwrap_or(1),
            format!(
                "{} frame lines for a declared {declared} frames",
                lines.len()
            ),
        ));
    }
    // the frames are read apart from each other, split over the cores; the first bad line counts
    let read = crate::par::map(lines.len(), 256, |k| {
        let (n, line) = lines[k];
        let mut frame = Vec::with_capacity(channels_total);
        for (k, t) in line.split_whitespace().enumerate() {
            let v: f64 = t.parse().map_err(|_| {
                RecordingError::at_line(file, n, format!("value {}: `{t}` is not a number", k + 1))
            })?;
            if !v.is_finite() {
                return Err(RecordingError::at_line(
                    file,
                    n,
                    format!("value {}: `{t}` is not finite", k + 1),
                ));
            }
            frame.push(v);
        }
        if frame.len() != channels_total {
            return Err(RecordingError::at_line(
                file,
                n,
                format!(
                    "{} values; the hierarchy has {channels_total} channels",
                    frame.len()
                ),
            ));
        }
        Ok(frame)
    });
    let values = read.into_iter().collect::<Result<Vec<Vec<f64>>, _>>()?;
    if values.len() != declared {
        if values.len() + 1 == declared || values.len() == declared + 1 {
            warnings.push(format!(
                "the header declares {declared} frames; the file has {} (accepted)",
                values.len()
            ));
        } else {
            return Err(RecordingError::at_line(
                file,
                lines.last().map(|l| l.0).unwrap_or(1),
                format!("{} frames; the header declares {declared}", values.len()),
            ));
        }
    }
    if values.is_empty() {
        return Err(RecordingError::whole(file, "no frames"));
    }
    // Mimesis's own avatar is read channel by channel as well (its DOF angles, fingers and twists
    // included), beside the joint positions every BVH gives.
    let skeleton = crate::body::skeleton::Skeleton::humanoid();
    let own = own_avatar(&joints, &skeleton);
    // Forward kinematics per frame (and of the zero pose, for the rest frame), each frame alone.
    let names: Vec<String> = joints.iter().map(|j| j.name.clone()).collect();
    let zero = vec![0.0; channels_total];
    let body = body_root(&joints);
    // `rest`: the zero pose keeps every joint's OFFSET (a hierarchy with position channels on every
    // joint, as Bandai Namco's, would otherwise collapse onto one point there)
    let pose = |v: &[f64], rest: bool| {
        let mut rot: Vec<Matrix3<f64>> = Vec::with_capacity(joints.len());
        let mut pos: Vec<Vector3<f64>> = Vec::with_capacity(joints.len());
        let mut q = own.as_ref().map(|_| vec![0.0; skeleton.dof_count()]);
        for (index, j) in joints.iter().enumerate() {
            let mut translation = j.offset;
            let mut r = Matrix3::identity();
            for (k, c) in j.channels.iter().enumerate() {
                let x = v[j.first_channel + k];
                match c {
                    _ if rest && c.is_position() => {}
                    Channel::Xposition => translation.x = x,
                    Channel::Yposition => translation.y = x,
                    Channel::Zposition => translation.z = x,
                    Channel::Xrotation => r *= rotation(&Vector3::x(), x.to_radians()),
                    Channel::Yrotation => r *= rotation(&Vector3::y(), x.to_radians()),
                    Channel::Zrotation => r *= rotation(&Vector3::z(), x.to_radians()),
                }
            }
            let (pr, pp) = match j.parent {
                Some(p) => (rot[p], pos[p]),
                None => (Matrix3::identity(), Vector3::zeros()),
            };
            pos.push(pp + pr * translation);
            rot.push(pr * r);
            if let (Some(q), Some(Some(s))) = (q.as_mut(), own.as_ref().map(|o| o[index])) {
                super::avatar_bvh::joint_angles(&skeleton, s, &r, q);
            }
        }
        (rot[body], pos, q)
    };
    let rest = pose(&zero, true).1;
    let posed = crate::par::map(values.len(), 256, |k| pose(&values[k], false));
    let mut frames = Vec::with_capacity(values.len());
    let mut roots = Vec::with_capacity(values.len());
    let mut own_angles: Vec<Vec<f64>> = Vec::new();
    for (root, pos, q) in posed {
        own_angles.extend(q);
        roots.push(root);
        frames.push(pos.into_iter().map(Some).collect());
    }
    let parents = joints.iter().map(|j| j.parent).collect();
    Ok(Recording {
        format: Format::Bvh,
        source: file.to_string(),
        joints: names,
        parents,
        frame_time,
        frames,
        planar: false,
        root_rotation: Some(roots),
        rest: Some(rest),
        warnings,
        angles: own.map(|_| super::angles::AngleTrack {
            columns: skeleton.dofs.iter().map(|d| d.name.clone()).collect(),
            values: own_angles,
        }),
    })
}

/// The joint the body branches from — the pelvis, whose children are the hips and the spine: down
/// from the root while a joint has one child. A hierarchy may put a reference joint above the pelvis
/// (Bandai Namco's `joint_Root`, still while its `Hips` turn); the pelvis frame turns with the
/// pelvis, not with that joint.
fn body_root(joints: &[Joint]) -> usize {
    let mut at = 0;
    loop {
        let mut children = joints
            .iter()
            .enumerate()
            .filter(|(_, j)| j.parent == Some(at));
        match (children.next(), children.next()) {
            (Some((only, _)), None) => at = only,
            _ => return at,
        }
    }
}

/// For a hierarchy that is Mimesis's own avatar, the skeleton segment of each joint (`None` for the
/// `End Site`s).
fn own_avatar(
    joints: &[Joint],
    skeleton: &crate::body::skeleton::Skeleton,
) -> Option<Vec<Option<usize>>> {
    let real: Vec<usize> = (0..joints.len()).filter(|&j| !joints[j].end_site).collect();
    let mut renumbered = vec![None; joints.len()];
    for (k, &j) in real.iter().enumerate() {
        renumbered[j] = Some(k);
    }
    let names: Vec<&str> = real.iter().map(|&j| joints[j].name.as_str()).collect();
    let parents: Vec<Option<usize>> = real
        .iter()
        .map(|&j| joints[j].parent.and_then(|p| renumbered[p]))
        .collect();
    let segments = super::avatar_bvh::match_hierarchy(skeleton, &names, &parents)?;
    Some(renumbered.iter().map(|k| k.map(|k| segments[k])).collect())
}

fn rotation(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    crate::body::kinematics::axis_rotation(axis, angle)
}

fn parse_joint(
    lx: &mut Lexer,
    joints: &mut Vec<Joint>,
    parent: Option<usize>,
    channels_total: &mut usize,
) -> Result<usize, RecordingError> {
    if joints.len() >= MAX_JOINTS {
        return Err(lx.err(format!("more than {MAX_JOINTS} joints")));
    }
    // the name is the rest of the keyword's line: names may hold spaces (`Bip01 L Thigh`)
    let keyword_line = lx.at.checked_sub(1).and_then(|k| lx.token(k)).map(|t| t.0);
    let mut words = Vec::new();
    while let Some((line, t)) = lx.token(lx.at) {
        if Some(line) != keyword_line || t == "{" {
            break;
        }
        words.push(t);
        lx.at += 1;
    }
    if words.is_empty() {
        return Err(lx.err("a joint has no name"));
    }
    let name = words.join(" ");
    lx.expect("{")?;
    lx.expect("OFFSET")?;
    let offset = Vector3::new(
        lx.number("OFFSET x")?,
        lx.number("OFFSET y")?,
        lx.number("OFFSET z")?,
    );
    lx.expect("CHANNELS")?;
    let line = lx.line();
    let n = lx.number("the channel count")?;
    if !(n == 0.0 || n == 3.0 || n == 6.0) {
        return Err(RecordingError::at_line(
            lx.file,
            line,
            format!("{n} channels: a joint has 0, 3 or 6"),
        ));
    }
    let mut channels = Vec::new();
    for _ in 0..n as usize {
        let line = lx.line();
        let c = lx.next("a channel name")?;
        channels.push(match c.to_ascii_lowercase().as_str() {
            "xposition" => Channel::Xposition,
            "yposition" => Channel::Yposition,
            "zposition" => Channel::Zposition,
            "xrotation" => Channel::Xrotation,
            "yrotation" => Channel::Yrotation,
            "zrotation" => Channel::Zrotation,
            _ => {
                return Err(RecordingError::at_line(
                    lx.file,
                    line,
                    format!("unknown channel `{c}`"),
                ));
            }
        });
    }
    if channels
        .iter()
        .filter(|c| {
            matches!(
                c,
                Channel::Xrotation | Channel::Yrotation | Channel::Zrotation
            )
        })
        .count()
        != 3.min(channels.len())
    {
        return Err(RecordingError::at_line(
            lx.file,
            line,
            "a joint's channels must include its three rotations",
        ));
    }
    let index = joints.len();
    if joints.iter().any(|j| j.name == name) {
        return Err(lx.err(format!("a second joint named `{name}`")));
    }
    joints.push(Joint {
        name: name.clone(),
        parent,
        offset,
        channels,
        first_channel: *channels_total,
        end_site: false,
    });
    *channels_total += n as usize;
    loop {
        let line = lx.line();
        let t = lx.next("`JOINT`, `End Site` or `}`")?;
        match t {
            "}" => break,
            _ if t.eq_ignore_ascii_case("JOINT") => {
                parse_joint(lx, joints, Some(index), channels_total)?;
            }
            _ if t.eq_ignore_ascii_case("End") => {
                lx.expect("Site")?;
                lx.expect("{")?;
                lx.expect("OFFSET")?;
                let offset = Vector3::new(
                    lx.number("OFFSET x")?,
                    lx.number("OFFSET y")?,
                    lx.number("OFFSET z")?,
                );
                lx.expect("}")?;
                joints.push(Joint {
                    name: format!("{name}_end"),
                    parent: Some(index),
                    offset,
                    channels: vec![],
                    first_channel: *channels_total,
                    end_site: true,
                });
            }
            other => {
                return Err(RecordingError::at_line(
                    lx.file,
                    line,
                    format!("expected `JOINT`, `End Site` or `}}`, found `{other}`"),
                ));
            }
        }
    }
    Ok(index)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n JOINT Spine\n {\n  OFFSET 0 10 0\n  CHANNELS 3 Xrotation Yrotation Zrotation\n  End Site\n  {\n   OFFSET 0 5 0\n  }\n }\n}\nMOTION\nFrames: 2\nFrame Time: 0.04\n1 2 3 0 0 0 0 0 0\n0 0 0 0 90 0 0 0 0\n";

    #[test]
    fn parses_hierarchy_channels_and_end_sites() {
        let r = parse("s.bvh", SMALL).unwrap();
        assert_eq!(r.joints, vec!["Hips", "Spine", "Spine_end"]);
        assert_eq!(r.frames.len(), 2);
        assert_eq!(r.frame_time, 0.04);
        assert_eq!(r.frames[0][0], Some(Vector3::new(1.0, 2.0, 3.0)));
        assert_eq!(r.frames[0][2], Some(Vector3::new(1.0, 17.0, 3.0)));
        // frame 2: the root turned 90° about x: the spine points along +z
        let spine = r.frames[1][1].unwrap();
        assert!(
            (spine - Vector3::new(0.0, 0.0, 10.0)).norm() < 1e-9,
            "{spine:?}"
        );
        assert!(r.warnings.is_empty());
    }

    #[test]
    fn names_with_spaces_lower_case_channels_and_crlf() {
        let text = SMALL
            .replace("ROOT Hips", "ROOT Bip01 Pelvis")
            .replace("JOINT Spine", "JOINT Bip01 Spine {")
            .replace(" {\n  OFFSET 0 10 0", "\n  OFFSET 0 10 0")
            .replace(
                "Xrotation Yrotation Zrotation",
                "XROTATION yrotation Zrotation",
            )
            .replace("End Site", "End site")
            .replace('\n', "\r\n");
        let r = parse("b.bvh", &text).unwrap();
        assert_eq!(
            r.joints,
            vec!["Bip01 Pelvis", "Bip01 Spine", "Bip01 Spine_end"]
        );
        assert_eq!(r.frames.len(), 2);
    }

    #[test]
    fn the_avatar_s_own_hierarchy_comes_back_channel_by_channel() {
        use crate::body::skeleton::Skeleton;
        let sk = Skeleton::humanoid();
        // poses all over every DOF's range (a fixed sequence: the proptest of the kernel is in
        // avatar_bvh; this is the text's round trip)
        let poses: Vec<Vec<f64>> = (0..40)
            .map(|k| {
                sk.dofs
                    .iter()
                    .enumerate()
                    .map(|(d, dof)| {
                        let u = ((k * 37 + d * 11) % 41) as f64 / 40.0;
                        dof.min + u * (dof.max - dof.min)
                    })
                    .collect()
            })
            .collect();
        let text = super::super::avatar_bvh::write(&sk, Vector3::new(0.0, 0.93, 0.0), &poses, 0.01);
        let r = parse("own.bvh", &text).unwrap();
        let track = r.angles.as_ref().expect("read channel by channel");
        assert_eq!(track.values.len(), poses.len());
        for (q, back) in poses.iter().zip(&track.values) {
            for (dof, a) in sk.dofs.iter().zip(q) {
                let c = track.columns.iter().position(|c| *c == dof.name).unwrap();
                assert!(
                    (a - back[c]).abs().to_degrees() < 1e-3,
                    "{}: {} → {}",
                    dof.name,
                    a.to_degrees(),
                    back[c].to_degrees()
                );
            }
        }
        // its positions are the avatar's: the left hand where forward kinematics puts it
        let fk = crate::body::kinematics::forward(
            &sk,
            &crate::body::kinematics::Placement::at_x(0.0),
            &poses[5],
        );
        let wrist = sk.segment_index("left_wrist").unwrap();
        let j = r.joint("left_wrist").unwrap();
        assert!((r.frames[5][j].unwrap() - fk.origin[wrist]).norm() < 1e-5);
        // another hierarchy with the same joint names is not the avatar's: positions only
        let moved = text.replacen("JOINT left_thumb_1", "JOINT left_thumb_x", 1);
        assert!(parse("other.bvh", &moved).unwrap().angles.is_none());
        // a foreign BVH stays positional
        assert!(parse("s.bvh", SMALL).unwrap().angles.is_none());
    }

    #[test]
    fn an_off_by_one_frame_count_is_a_warning() {
        let r = parse("s.bvh", &SMALL.replace("Frames: 2", "Frames: 3")).unwrap();
        assert_eq!(r.frames.len(), 2);
        assert_eq!(r.warnings.len(), 1);
        assert!(parse("s.bvh", &SMALL.replace("Frames: 2", "Frames: 9")).is_err());
    }

    #[test]
    fn errors_name_the_line() {
        let e = parse(
            "s.bvh",
            &SMALL.replace("0 0 0 0 90 0 0 0 0", "0 0 0 0 90 0 0 0"),
        )
        .unwrap_err();
        assert_eq!(e.line, Some(20), "{e}");
        assert!(e.message.contains("8 values"), "{e}");
        let e = parse("s.bvh", &SMALL.replace("CHANNELS 3", "CHANNELS 4")).unwrap_err();
        assert_eq!(e.line, Some(9), "{e}");
        let e = parse(
            "s.bvh",
            &SMALL.replace(
                "Xrotation Yrotation Zrotation",
                "Xrotation Yrotation Wrotation",
            ),
        )
        .unwrap_err();
        assert!(e.message.contains("Wrotation"), "{e}");
        let e = parse("s.bvh", &SMALL.replace("1 2 3", "1 NaN 3")).unwrap_err();
        assert!(e.to_string().starts_with("s.bvh:19"), "{e}");
        assert!(parse("s.bvh", "").is_err());
        assert!(parse("s.bvh", &SMALL[..60]).is_err());
    }
}
