//! Helpers shared by the integration tests.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A fresh, empty folder under the system temp dir, unique to this test.
pub fn scratch_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mimesis-it-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Run the `mimesis` binary.
pub fn mimesis(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mimesis"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("run mimesis")
}

/// The repository root (for scenes and assets).
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Run the `mimesis` binary and require it to succeed (its stderr is the failure message).
pub fn mimesis_ok(args: &[&str], cwd: &Path) -> Output {
    let out = mimesis(args, cwd);
    assert!(
        out.status.success(),
        "mimesis {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}
