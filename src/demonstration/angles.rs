//! Mimesis's own joint-angle table: `time` (s) then one column per DOF in degrees — the layout of a
//! run's `joints.csv` — so that a run's output, of either avatar, is a recording too (an imitator can
//! become the next one's teacher), and so is what a teacher records in the lab.
//!
//! Columns are named `DOF_deg` (or `DOF`), or `imitatee.DOF_deg` / `imitator.DOF_deg` as `joints.csv`
//! writes them; the scene's `avatar` chooses which of the two a recording plays. Lines starting with
//! `#` are comments (`joints.csv` opens with one). The times must increase evenly (within a fifth of
//! a frame): the table is played by its frame time, as the other recordings are.
//!
//! The angles are the avatar's own, so no retargeting is done: each named DOF is played as it is,
//! every other DOF is held at its neutral angle and not measured.

use super::recording::{Format, Recording, RecordingError};

/// The angles of a joint-angle table (radians), with the column names as written.
#[derive(Clone, Debug, PartialEq)]
pub struct AngleTrack {
    pub columns: Vec<String>,
    /// Per frame, one value per column.
    pub values: Vec<Vec<f64>>,
}

/// The header line of a table: the first line that is not a comment or blank.
pub fn is_table(text: &str) -> bool {
    text.lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'))
        .is_some_and(|l| l.split(',').next().map(str::trim) == Some("time"))
}

/// Parse a joint-angle table; `file` names it in errors.
pub fn parse(file: &str, text: &str) -> Result<Recording, RecordingError> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(k, l)| (k + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let Some((header_line, header)) = lines.next() else {
        return Err(RecordingError::whole(file, "empty: no header line"));
    };
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    if names.first() != Some(&"time") {
        return Err(RecordingError::at(
            file,
            header_line,
            1,
            "the first column must be `time`",
        ));
    }
    let columns: Vec<String> = names[1..].iter().map(|s| s.to_string()).collect();
    if columns.is_empty() {
        return Err(RecordingError::at_line(
            file,
            header_line,
            "no DOF columns after `time`",
        ));
    }
    if let Some(k) = columns.iter().position(|c| c.is_empty()) {
        return Err(RecordingError::at_line(
            file,
            header_line,
            format!("column {} has no name", k + 2),
        ));
    }
    let mut times = Vec::new();
    let mut values = Vec::new();
    for (n, line) in lines {
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        if cells.len() != names.len() {
            return Err(RecordingError::at_line(
                file,
                n,
                format!(
                    "{} values; the header has {} columns",
                    cells.len(),
                    names.len()
                ),
            ));
        }
        let mut row = Vec::with_capacity(columns.len());
        for (k, cell) in cells.iter().enumerate() {
            let v: f64 = cell
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite())
                .ok_or_else(|| {
                    RecordingError::at(
                        file,
                        n,
                        k + 1,
                        format!("`{cell}` in column `{}` is not a finite number", names[k]),
                    )
                })?;
            if k == 0 {
                times.push((n, v));
            } else {
                if v.abs() > 3600.0 {
                    return Err(RecordingError::at(
                        file,
                        n,
                        k + 1,
                        format!("{v}° in column `{}`: an angle is at most ±3600°", names[k]),
                    ));
                }
                row.push(v.to_radians());
            }
        }
        values.push(row);
    }
    if values.len() < 2 {
        return Err(RecordingError::whole(
            file,
            format!("{} frames: a table needs at least two", values.len()),
        ));
    }
    let (first, last) = (times[0].1, times[times.len() - 1].1);
    let frame_time = (last - first) / (times.len() - 1) as f64;
    if frame_time.is_nan() || frame_time <= 0.0 {
        return Err(RecordingError::at_line(
            file,
            times[times.len() - 1].0,
            "the times do not increase",
        ));
    }
    for w in times.windows(2) {
        let step = w[1].1 - w[0].1;
        if (step - frame_time).abs() > 0.2 * frame_time {
            return Err(RecordingError::at_line(
                file,
                w[1].0,
                format!(
                    "time {} follows {} by {step} s; the frames must be evenly spaced ({frame_time} s)",
                    w[1].1, w[0].1
                ),
            ));
        }
    }
    let frames = values.len();
    Ok(Recording {
        format: Format::JointAngles,
        source: file.to_string(),
        joints: Vec::new(),
        parents: Vec::new(),
        frame_time,
        frames: vec![Vec::new(); frames],
        planar: false,
        root_rotation: None,
        rest: None,
        warnings: Vec::new(),
        angles: Some(AngleTrack { columns, values }),
    })
}

/// Which avatar's columns a table plays.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Avatar {
    #[default]
    Imitatee,
    Imitator,
}

/// The DOF a column names for `avatar`, if it is one of its columns: `DOF_deg`, `DOF`, or
/// `imitatee.DOF_deg` / `imitator.DOF_deg`.
fn column_dof(column: &str, avatar: Avatar) -> Option<&str> {
    let (own, other) = match avatar {
        Avatar::Imitatee => ("imitatee.", "imitator."),
        Avatar::Imitator => ("imitator.", "imitatee."),
    };
    if column.starts_with(other) {
        return None;
    }
    let bare = column.strip_prefix(own).unwrap_or(column);
    Some(bare.strip_suffix("_deg").unwrap_or(bare))
}

/// The track's angles in the skeleton's DOF order, per frame, and which DOF it determines. A column
/// naming no DOF of the skeleton is an error naming it.
pub fn to_skeleton(
    file: &str,
    track: &AngleTrack,
    avatar: Avatar,
    skeleton: &crate::body::skeleton::Skeleton,
) -> Result<(Vec<Vec<f64>>, Vec<bool>), String> {
    let n = skeleton.dof_count();
    let mut slots = Vec::new();
    for (k, c) in track.columns.iter().enumerate() {
        if let Some(dof) = column_dof(c, avatar) {
            let d = skeleton.dof_index(dof).ok_or_else(|| {
                format!(
                    "{file}: column {} `{c}` names no DOF of the avatar (`mimesis skeleton` lists them)",
                    k + 2
                )
            })?;
            slots.push((k, d));
        }
    }
    if slots.is_empty() {
        return Err(format!("{file}: no column of the {avatar:?}"));
    }
    let mut mapped = vec![false; n];
    for &(_, d) in &slots {
        mapped[d] = true;
    }
    let angles = track
        .values
        .iter()
        .map(|row| {
            let mut q = vec![0.0; n];
            for &(k, d) in &slots {
                q[d] = row[k];
            }
            q
        })
        .collect();
    Ok((angles, mapped))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::skeleton::Skeleton;

    const TABLE: &str = "# mimesis run\ntime,imitatee.left_elbow.flexion_deg,imitator.left_elbow.flexion_deg\n0.00,0,1\n0.01,10,11\n0.02,20,21\n";

    #[test]
    fn a_joints_csv_plays_either_avatar() {
        assert!(is_table(TABLE));
        assert!(!is_table("frame,time,joint,x,y\n"));
        let r = parse("j.csv", TABLE).unwrap();
        assert_eq!(r.frames.len(), 3);
        assert!((r.frame_time - 0.01).abs() < 1e-12);
        let sk = Skeleton::humanoid();
        let d = sk.dof_index("left_elbow.flexion").unwrap();
        let track = r.angles.as_ref().unwrap();
        let (q, mapped) = to_skeleton("j.csv", track, Avatar::Imitatee, &sk).unwrap();
        assert!((q[2][d] - 20f64.to_radians()).abs() < 1e-12);
        assert_eq!(mapped.iter().filter(|&&m| m).count(), 1);
        let (q, _) = to_skeleton("j.csv", track, Avatar::Imitator, &sk).unwrap();
        assert!((q[2][d] - 21f64.to_radians()).abs() < 1e-12);
    }

    #[test]
    fn bad_tables_are_refused_with_their_place() {
        let e = parse("j.csv", "time,a_deg\n0,1\n0.01,x\n").unwrap_err();
        assert_eq!((e.line, e.column), (Some(3), Some(2)), "{e}");
        let e = parse("j.csv", "time,a_deg\n0,1\n0.01,1,2\n").unwrap_err();
        assert_eq!(e.line, Some(3), "{e}");
        let e = parse("j.csv", "time,a_deg\n0,1\n0.01,1\n0.5,1\n").unwrap_err();
        assert!(e.to_string().contains("evenly"), "{e}");
        let e = parse("j.csv", "time,a_deg\n0,1\n0,1\n").unwrap_err();
        assert!(e.to_string().contains("increase"), "{e}");
        let r = parse("j.csv", "time,no_such_deg\n0,1\n0.01,1\n").unwrap();
        let e = to_skeleton(
            "j.csv",
            r.angles.as_ref().unwrap(),
            Avatar::Imitatee,
            &Skeleton::humanoid(),
        )
        .unwrap_err();
        assert!(e.contains("no_such_deg") && e.contains("column 2"), "{e}");
    }
}
