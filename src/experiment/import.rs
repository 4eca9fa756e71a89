//! `mimesis import`: read a recording, report what it holds and how it maps onto the avatar, optionally
//! write a scene that demonstrates it (and, for 3D recordings, the 2D keypoint track a video tracker
//! would see of it).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use crate::body::skeleton::Skeleton;
use crate::demonstration::recording::{self, Recording};
use crate::demonstration::retarget::{self, Plane};
use crate::scene::{DemonstrationSpec, RecordingSpec, SCENE_FORMAT_VERSION, Scene};

/// The recording's path as the scene should hold it: relative to the scene's folder (so the two can
/// move together), or absolute when they share no folder.
pub fn path_from_scene(recording: &Path, scene: &Path) -> String {
    let absolute = |p: &Path| std::path::absolute(p).ok().map(|p| normalise(&p));
    let (Some(target), Some(scene_dir)) = (
        absolute(recording),
        scene
            .parent()
            .map(|d| {
                if d.as_os_str().is_empty() {
                    Path::new(".")
                } else {
                    d
                }
            })
            .and_then(absolute),
    ) else {
        return recording.display().to_string();
    };
    let t: Vec<_> = target.components().collect();
    let b: Vec<_> = scene_dir.components().collect();
    let common = t.iter().zip(&b).take_while(|(x, y)| x == y).count();
    if common <= 1 {
        return target.display().to_string();
    }
    let mut rel = std::path::PathBuf::new();
    for _ in common..b.len() {
        rel.push("..");
    }
    for c in &t[common..] {
        rel.push(c);
    }
    rel.display().to_string()
}

/// `a/./b/../c` → `a/c` (without touching the file system).
fn normalise(p: &Path) -> std::path::PathBuf {
    let mut out = std::path::PathBuf::new();
    for c in p.components() {
        match c {
            std::path::Component::CurDir => {}
            std::path::Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

/// Options of `mimesis import`.
#[derive(Clone, Debug, Default)]
pub struct ImportOptions {
    pub fps: Option<f64>,
    pub plane: Plane,
    pub scene_out: Option<std::path::PathBuf>,
    /// Write the upper body's joints projected onto `plane` as a keypoint CSV.
    pub keypoints_out: Option<std::path::PathBuf>,
    /// Draw the avatar in the recording's postures at evenly spaced times.
    pub snapshots: Option<std::path::PathBuf>,
}

/// The report of an import.
pub fn describe(r: &Recording, mapping: &retarget::Mapping, mapped_dofs: usize) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "{}: {}", r.source, r.format.name());
    let _ = writeln!(out, "{} joints: {}", r.joints.len(), r.joints.join(", "));
    let _ = writeln!(
        out,
        "{} frames at {:.2} frames per second ({:.4} s per frame): {:.2} s",
        r.frames.len(),
        1.0 / r.frame_time,
        r.frame_time,
        r.duration()
    );
    let _ = writeln!(out, "mapping onto the avatar (landmark ← recording joint):");
    for (landmark, &j) in &mapping.landmarks {
        let _ = writeln!(out, "  {landmark:<16} ← {}", r.joints[j]);
    }
    let missing: Vec<&str> = retarget::LANDMARKS
        .iter()
        .copied()
        .filter(|l| !mapping.landmarks.contains_key(*l))
        .collect();
    let _ = writeln!(
        out,
        "avatar landmarks the recording lacks (their joints stay at rest): {}",
        if missing.is_empty() {
            "none".into()
        } else {
            missing.join(", ")
        }
    );
    let _ = writeln!(
        out,
        "recording joints not mapped: {}",
        if mapping.unmapped.is_empty() {
            "none".into()
        } else {
            mapping.unmapped.join(", ")
        }
    );
    let _ = writeln!(out, "{mapped_dofs} of 65 DOF determined by the recording");
    for w in &r.warnings {
        let _ = writeln!(out, "warning: {w}");
    }
    out
}

/// Upper-body joints projected on a plane, as `frame,time,joint,x,y,confidence` rows (y up, in the
/// recording's units, x to the subject's left for the frontal plane, forward for the sagittal one).
pub fn keypoints_csv(r: &Recording, mapping: &retarget::Mapping, plane: Plane) -> String {
    let mut out = String::from("frame,time,joint,x,y,confidence\n");
    let names = [
        "left_shoulder",
        "left_elbow",
        "left_wrist",
        "right_shoulder",
        "right_elbow",
        "right_wrist",
        "neck",
        "pelvis",
    ];
    let labels = [
        "LShoulder",
        "LElbow",
        "LWrist",
        "RShoulder",
        "RElbow",
        "RWrist",
        "Neck",
        "MidHip",
    ];
    for f in 0..r.frames.len() {
        let Some((origin, basis)) = retarget::pelvis_frame(r, mapping, f, plane) else {
            continue;
        };
        for (name, label) in names.iter().zip(labels) {
            let Some(p) = mapping.landmarks.get(*name).and_then(|&j| r.frames[f][j]) else {
                continue;
            };
            let local = basis.transpose() * (p - origin);
            let (x, y) = match plane {
                Plane::Frontal => (local.x, local.y),
                Plane::Sagittal => (local.z, local.y),
                Plane::SagittalFacingLeft => (-local.z, local.y),
            };
            let _ = writeln!(
                out,
                "{f},{},{label},{},{},1",
                crate::fsutil::fmt_f64(f as f64 * r.frame_time),
                crate::fsutil::fmt_f64(x),
                crate::fsutil::fmt_f64(y)
            );
        }
    }
    out
}

/// `mimesis import FILE`.
pub fn import_command(path: &Path, options: &ImportOptions) -> Result<String, String> {
    use crate::demonstration::angles::{self, Avatar};
    let mut r = recording::load(path, options.fps).map_err(|e| e.to_string())?;
    let skeleton = Skeleton::humanoid();
    let mut avatar = Avatar::Imitatee;
    let (retargeted, mapping, mut out) = if let Some(track) = &r.angles {
        // the avatar's own angles: the imitatee's columns, else the imitator's
        let file = path.display().to_string();
        let (angles, mapped) =
            angles::to_skeleton(&file, track, avatar, &skeleton).or_else(|_| {
                avatar = Avatar::Imitator;
                angles::to_skeleton(&file, track, avatar, &skeleton)
            })?;
        let read = if r.format == recording::Format::Bvh {
            "the avatar's own hierarchy, read channel by channel".to_string()
        } else {
            format!("plays the {avatar:?}'s columns")
        };
        let out = format!(
            "{file}: {}, {} frames at {:.2} frames per second ({:.4} s per frame): {:.2} s\n{read}: {} of the avatar's {} DOF\n",
            r.format.name(),
            r.frames.len(),
            1.0 / r.frame_time,
            r.frame_time,
            r.duration(),
            mapped.iter().filter(|&&m| m).count(),
            skeleton.dof_count()
        );
        let frame_time = r.frame_time;
        (
            retarget::Retargeted {
                angles,
                mapped,
                frame_time,
            },
            None,
            out,
        )
    } else {
        recording::interpolate_missing(&mut r);
        let mapping =
            retarget::map(&r, &BTreeMap::new()).map_err(|e| format!("{}: {e}", path.display()))?;
        let retargeted = retarget::retarget(&r, &mapping, &skeleton, options.plane);
        let mapped = retargeted.mapped.iter().filter(|&&m| m).count();
        let out = describe(&r, &mapping, mapped);
        (retargeted, Some(mapping), out)
    };
    if let Some(png) = &options.snapshots {
        let n = retargeted.angles.len();
        let picks: Vec<Vec<f64>> = (0..6)
            .map(|k| retargeted.angles[(k * (n - 1)) / 5].clone())
            .collect();
        let title = format!(
            "{} retargeted onto the avatar (six evenly spaced frames)",
            path.display()
        );
        super::figures::snapshots(png, &skeleton, &title, &picks, &[])?;
        let _ = writeln!(
            out,
            "drew the avatar in six of the recording's postures: {}",
            png.display()
        );
    }
    if let Some(csv) = &options.keypoints_out {
        if r.planar {
            return Err(format!("{}: already a 2D track", path.display()));
        }
        // (a BVH of the avatar's own hierarchy has its joint positions too)
        let positional = mapping
            .clone()
            .or_else(|| retarget::map(&r, &BTreeMap::new()).ok());
        let Some(mapping) = &positional else {
            return Err(format!(
                "{}: a joint-angle table has no joint positions to project",
                path.display()
            ));
        };
        crate::fsutil::write_atomic(csv, keypoints_csv(&r, mapping, options.plane).as_bytes())
            .map_err(|e| format!("{}: {e}", csv.display()))?;
        let _ = writeln!(
            out,
            "wrote the 2D track seen in the {:?} plane to {}",
            options.plane,
            csv.display()
        );
    }
    if let Some(scene_path) = &options.scene_out {
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let scene = Scene {
            format_version: SCENE_FORMAT_VERSION,
            name: format!("Recording: {stem}"),
            description: format!("Imported from {} ({})", path.display(), r.format.name()),
            seed: 1,
            // the defaults: the imitator follows a person's continuous motion as it follows a script
            parameters: BTreeMap::new(),
            demonstrations: Default::default(),
            demonstration: Some(DemonstrationSpec::Recording(RecordingSpec {
                path: path_from_scene(path, scene_path),
                start: 0.0,
                end: None,
                speed: 1.0,
                repeat: 1,
                wrap: false,
                fps: options.fps,
                plane: options.plane,
                retarget: BTreeMap::new(),
                transition: 0.5,
                avatar,
            })),
            phases: vec![
                crate::plan::PhaseStep::observe(3),
                crate::plan::PhaseStep::Rest { seconds: 1.0 },
                crate::plan::PhaseStep::reproduce(1),
            ],
        };
        let text = crate::scene::to_text(&scene)?;
        let text = format!(
            "// Written by `mimesis import {}`: the recording played once, observed three times, with\n\
             // the default parameters. Paths are relative to this file.\n{text}\n",
            path.display()
        );
        crate::fsutil::write_atomic(scene_path, text.as_bytes())
            .map_err(|e| format!("{}: {e}", scene_path.display()))?;
        let _ = writeln!(out, "wrote the scene {}", scene_path.display());
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recordings_are_named_from_the_scene() {
        let base = std::env::current_dir().unwrap();
        assert_eq!(
            path_from_scene(&base.join("assets/mocap/a.bvh"), &base.join("scenes/a.ron")),
            "../assets/mocap/a.bvh"
        );
        assert_eq!(
            path_from_scene(&base.join("x/a.bvh"), &base.join("x/a.ron")),
            "a.bvh"
        );
        assert_eq!(
            path_from_scene(Path::new("a.bvh"), Path::new("a.ron")),
            "a.bvh"
        );
        assert_eq!(
            path_from_scene(Path::new("./m/../a.bvh"), Path::new("s/a.ron")),
            "../a.bvh"
        );
    }
}
