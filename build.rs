//! Records the git commit the build comes from (when built from a git checkout), for the outputs that
//! say what made them (`metrics.json`).

use std::process::Command;

fn main() {
    for path in [".git/HEAD", ".git/refs", ".git/index", "src"] {
        println!("cargo:rerun-if-changed={path}");
    }
    let described = Command::new("git")
        .args(["describe", "--always", "--dirty", "--abbrev=40"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty());
    if let Some(commit) = described {
        println!("cargo:rustc-env=MIMESIS_GIT_COMMIT={commit}");
    }
}
