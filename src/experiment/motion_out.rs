//! Motion out of a run (`mimesis run --out`, and the lab's *Export motion*): the imitatee's measured
//! repetition as `demonstration.bvh`, the imitator's reproduction as `reproduction.bvh` (the avatar's
//! own hierarchy, [`crate::demonstration::avatar_bvh`]), and both side by side as `imitation.gif`
//! ([`super::animation`]). The takes are those the measures compare ([`super::report::measured_series`]).

use std::path::Path;

use bevy::prelude::*;

use super::animation::{self, Take};
use super::metrics::Measures;
use crate::body::BodyModel;
use crate::body::kinematics::Placement;
use crate::demonstration::avatar_bvh;
use crate::schedule::TICK_SECONDS;

/// The files [`write_motion`] writes.
pub const DEMONSTRATION_BVH: &str = "demonstration.bvh";
pub const REPRODUCTION_BVH: &str = "reproduction.bvh";
pub const IMITATION_GIF: &str = "imitation.gif";

/// A BVH frame rate, checked against [`avatar_bvh::FPS_RANGE`].
pub fn check_bvh_fps(fps: f64) -> Result<f64, String> {
    let (lo, hi) = avatar_bvh::FPS_RANGE;
    if fps.is_finite() && (lo..=hi).contains(&fps) {
        Ok(fps)
    } else {
        Err(format!(
            "--bvh-fps {fps}: a BVH is written at {lo} to {hi} frames per second"
        ))
    }
}

/// The takes of the measures written into `dir`: the two BVH files (at `bvh_fps`) and the GIF.
/// Returns what was written, one line per file; a take that is empty (nothing reproduced yet) is
/// skipped and said so.
pub fn write_motion(
    world: &World,
    m: &Measures,
    title: &str,
    dir: &Path,
    bvh_fps: f64,
) -> Result<Vec<String>, String> {
    let bvh_fps = check_bvh_fps(bvh_fps)?;
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: cannot create: {e}", dir.display()))?;
    let skeleton = &world.resource::<BodyModel>().skeleton;
    let (demo, repro) = super::report::measured_series(world);
    let pelvis = Placement::at_x(0.0).origin;
    let mut written = Vec::new();
    for (name, angles) in [
        (DEMONSTRATION_BVH, &demo.angles),
        (REPRODUCTION_BVH, &repro.angles),
    ] {
        let path = dir.join(name);
        if angles.is_empty() {
            written.push(format!("{}: nothing recorded, not written", path.display()));
            continue;
        }
        let frames = avatar_bvh::resample(angles, TICK_SECONDS, 1.0 / bvh_fps);
        let text = avatar_bvh::write(skeleton, pelvis, &frames, 1.0 / bvh_fps);
        crate::fsutil::write_atomic(&path, text.as_bytes())
            .map_err(|e| format!("{}: {e}", path.display()))?;
        written.push(format!(
            "{}: {} frames at {bvh_fps} fps",
            path.display(),
            frames.len()
        ));
    }
    // each take from 0.2 s before its first onset, as Fig. 7 aligns them
    let start = |onsets: &[usize]| onsets.first().map_or(0, |&t| t.saturating_sub(20));
    let takes = [
        Take {
            label: "imitatee (demonstration)",
            angles: &demo.angles,
            start: start(&m.demonstrated_onsets),
        },
        Take {
            label: "imitator (reproduction)",
            angles: &repro.angles,
            start: start(&m.reproduced_onsets),
        },
    ];
    let path = dir.join(IMITATION_GIF);
    let frames = animation::imitation_gif(&path, skeleton, title, takes, TICK_SECONDS)?;
    if frames > 0 {
        written.push(format!(
            "{}: {frames} frames at {} fps",
            path.display(),
            animation::GIF_FPS
        ));
    }
    Ok(written)
}
