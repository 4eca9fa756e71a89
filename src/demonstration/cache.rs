//! Recorded demonstrations compiled once per process.
//!
//! A scene is validated when it is loaded and compiled again when it is staged; the lab re-opens the
//! scene it shows. Reading, retargeting and resampling a clip is the costly part of both, so the
//! compiled demonstration is kept, keyed by the file (its path, length and modification time: an
//! edited file is read afresh), how it is played and the skeleton it is played on.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::SystemTime;

use super::Demonstration;
use super::playback::RecordingSpec;
use crate::body::skeleton::Skeleton;

/// Demonstrations kept (the most recently compiled).
const KEPT: usize = 4;
/// A demonstration larger than this many angles (20 MB; about 8.5 minutes of 65 DOF at 100 Hz) is not
/// kept: memory for a long clip matters more than compiling it twice.
const LARGEST: usize = 2_500_000;

#[derive(PartialEq)]
struct Key {
    path: PathBuf,
    len: u64,
    modified: Option<SystemTime>,
    spec: RecordingSpec,
    skeleton: Skeleton,
}

static COMPILED: Mutex<Vec<(Key, Demonstration)>> = Mutex::new(Vec::new());

/// The demonstration `compile` makes of the recording at `path`, compiled once while the file and
/// the spec are unchanged. Errors are not kept.
pub fn compiled<E>(
    path: &Path,
    spec: &RecordingSpec,
    skeleton: &Skeleton,
    compile: impl FnOnce() -> Result<Demonstration, E>,
) -> Result<Demonstration, E> {
    let meta = std::fs::metadata(path).ok();
    let key = Key {
        path: path.to_path_buf(),
        len: meta.as_ref().map_or(0, |m| m.len()),
        modified: meta.and_then(|m| m.modified().ok()),
        spec: spec.clone(),
        skeleton: skeleton.clone(),
    };
    let kept = COMPILED
        .lock()
        .ok()
        .and_then(|c| c.iter().find(|(k, _)| *k == key).map(|(_, d)| d.clone()));
    if let Some(d) = kept {
        return Ok(d);
    }
    let demonstration = compile()?;
    let size = demonstration
        .playback
        .as_ref()
        .map_or(0, |p| p.ticks.iter().map(Vec::len).sum::<usize>());
    if size > LARGEST {
        return Ok(demonstration);
    }
    if let Ok(mut c) = COMPILED.lock() {
        c.retain(|(k, _)| *k != key);
        if c.len() >= KEPT {
            c.remove(0);
        }
        c.push((key, demonstration.clone()));
    }
    Ok(demonstration)
}
