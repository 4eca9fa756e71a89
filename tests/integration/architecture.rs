//! The layering `src/lib.rs` states, enforced: a module may use only modules of lower layers (through a
//! `use` or any `crate::…` or `super::…` path that leaves it); only the lab knows egui, rfd or rendering;
//! the pure kernels do not know Bevy.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::common::repo;

/// The layers, lowest first; a module may use modules of strictly lower layers only (so the imitatee's
/// `demonstration` and the imitator's `brain`, on one layer, never reach each other).
const LAYERS: &[&[&str]] = &[
    &["schedule", "rng", "fsutil", "par", "params", "scope"],
    &["plan", "neural"],
    &["drama"],
    &["body"],
    &["demonstration", "brain"],
    &["scene", "persist"],
    &["experiment"],
    &["control"],
    &["lab"],
    &["cli"],
];

/// Files of pure kernels: plain functions on plain data, no Bevy.
const KERNELS: &[&str] = &[
    "drama/kernel.rs",
    "body/kinematics.rs",
    "body/muscles.rs",
    "body/pose.rs",
    "body/skeleton.rs",
    "experiment/metrics/mod.rs",
    "experiment/metrics/steps.rs",
    "experiment/metrics/correlation.rs",
    "experiment/metrics/trajectory.rs",
    "experiment/metrics/dmp.rs",
    "experiment/metrics/criteria.rs",
    "body/ik.rs",
    "experiment/teaching/lesson.rs",
    "experiment/teaching/limbs.rs",
    "experiment/teaching/live.rs",
    "demonstration/avatar_bvh.rs",
    "experiment/animation.rs",
];

fn layer_of(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&module))
}

/// The code of a Rust file without comments (doc links are not dependencies) or string literals.
fn code_only(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let chars: Vec<char> = text.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if c == '/' && chars.get(i + 1) == Some(&'/') {
            while i < chars.len() && chars[i] != '\n' {
                i += 1;
            }
        } else if c == '/' && chars.get(i + 1) == Some(&'*') {
            i += 2;
            while i + 1 < chars.len() && !(chars[i] == '*' && chars[i + 1] == '/') {
                i += 1;
            }
            i += 2;
        } else if c == '"' {
            i += 1;
            while i < chars.len() && chars[i] != '"' {
                if chars[i] == '\\' {
                    i += 1;
                }
                i += 1;
            }
            i += 1;
            out.push_str("\"\"");
        } else if c == '\'' && chars.get(i + 2) == Some(&'\'') {
            // a char literal such as '"'
            i += 3;
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

/// The first segment of a path (`brain::premotor` → `brain`), or of each path of a group
/// (`{brain::premotor, lab}` → `brain`, `lab`).
fn first_segments(path: &str) -> Vec<String> {
    let ident = |s: &str| -> String {
        s.trim_start()
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect()
    };
    let Some(group) = path.strip_prefix('{') else {
        return vec![ident(path)];
    };
    let mut names = vec![ident(group)];
    let mut depth = 0;
    for (i, c) in group.char_indices() {
        match c {
            '{' => depth += 1,
            '}' if depth == 0 => break,
            '}' => depth -= 1,
            ',' if depth == 0 => names.push(ident(&group[i + 1..])),
            _ => {}
        }
    }
    names
}

/// The crate's top-level modules a file at `relative` (to `src/`) reaches, by name.
fn reached(relative: &str, text: &str) -> Vec<String> {
    // the file's module path: src/a/b.rs → [a, b]; src/a/mod.rs → [a]; src/a.rs → [a]
    let mut path: Vec<String> = relative
        .trim_end_matches(".rs")
        .split('/')
        .map(String::from)
        .collect();
    if path.last().is_some_and(|l| l == "mod") {
        path.pop();
    }
    let code = code_only(text);
    let mut out = Vec::new();
    let bytes = code.as_bytes();
    let is_ident = |b: u8| b.is_ascii_alphanumeric() || b == b'_';
    let mut k = 0;
    while k < code.len() {
        let rest = &code[k..];
        let preceded = k > 0 && (is_ident(bytes[k - 1]) || bytes[k - 1] == b':');
        if !preceded && rest.starts_with("crate::") {
            out.extend(first_segments(&rest["crate::".len()..]));
            k += "crate::".len();
        } else if !preceded && rest.starts_with("super::") {
            let mut ups = 0;
            let mut r = rest;
            while let Some(next) = r.strip_prefix("super::") {
                ups += 1;
                r = next;
            }
            // from module path [a, b], `super` is [a] and `super::super` the crate root
            if ups >= path.len() {
                out.extend(first_segments(r));
            }
            k += "super::".len() * ups;
        } else {
            k += rest.chars().next().map(char::len_utf8).unwrap_or(1);
        }
    }
    out
}

/// Every violation in the sources `files` (path relative to `src/` → text).
fn violations(files: &BTreeMap<String, String>) -> Vec<String> {
    let mut problems = Vec::new();
    for (relative, text) in files {
        let top = relative
            .split('/')
            .next()
            .unwrap_or("")
            .trim_end_matches(".rs");
        if top == "lib" || top == "main" {
            continue;
        }
        let Some(own) = layer_of(top) else {
            problems.push(format!("{relative}: module `{top}` has no layer in LAYERS"));
            continue;
        };
        for target in reached(relative, text) {
            if target == top || target.is_empty() {
                continue;
            }
            match layer_of(&target) {
                Some(t) if t < own => {}
                Some(_) => problems.push(format!(
                    "{relative}: `{top}` (layer {own}) reaches `{target}`, which is not below it"
                )),
                None => {}
            }
        }
        let code = code_only(text);
        if top != "lab" {
            for ui in [
                "bevy_egui",
                "egui::",
                "egui_plot",
                "rfd::",
                "bevy::render",
                "Mesh3d",
            ] {
                if code.contains(ui) {
                    problems.push(format!("{relative}: only the lab may use `{ui}`"));
                }
            }
        }
        if KERNELS.contains(&relative.as_str()) && code.contains("bevy") {
            problems.push(format!("{relative}: a pure kernel uses Bevy"));
        }
    }
    problems
}

fn sources(dir: &Path, base: &Path, out: &mut BTreeMap<String, String>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path: PathBuf = entry.unwrap().path();
        if path.is_dir() {
            sources(&path, base, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            let relative = path
                .strip_prefix(base)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            out.insert(relative, std::fs::read_to_string(&path).unwrap());
        }
    }
}

#[test]
fn lower_layers_never_reach_higher_ones() {
    let src = repo().join("src");
    let mut files = BTreeMap::new();
    sources(&src, &src, &mut files);
    assert!(files.len() > 40, "{} sources", files.len());
    let problems = violations(&files);
    assert!(problems.is_empty(), "layering:\n{}", problems.join("\n"));
}

#[test]
fn the_check_catches_what_it_must() {
    // negative controls: each of these breaks the layering and must be reported
    let cases = [
        ("body/mod.rs", "use crate::brain::premotor::Premotor;"),
        (
            "demonstration/program.rs",
            "let x = crate::brain::drive::Drive::default();",
        ),
        (
            "brain/attention.rs",
            "use super::super::demonstration::Demonstration;",
        ),
        ("drama/kernel.rs", "use bevy::prelude::*;"),
        ("experiment/run.rs", "use crate::lab::LabPlugin;"),
        ("control.rs", "use bevy_egui::egui;"),
        ("neural.rs", "fn f() { crate::body::spawn_avatars(w) }"),
        ("scene.rs", "use crate::{plan::Phase, experiment::run};"),
    ];
    for (file, line) in cases {
        let files = BTreeMap::from([(file.to_string(), line.to_string())]);
        assert!(!violations(&files).is_empty(), "{file}: `{line}` passed");
    }
    // and these do not
    let fine = [
        (
            "brain/premotor.rs",
            "use crate::body::pose::cells; use super::attention::Attention;",
        ),
        (
            "body/mod.rs",
            "//! see [`crate::brain`]\nlet s = \"crate::lab\";",
        ),
        (
            "lab/mod.rs",
            "use bevy_egui::egui; use crate::control::SimCommand;",
        ),
    ];
    for (file, line) in fine {
        let files = BTreeMap::from([(file.to_string(), line.to_string())]);
        assert!(
            violations(&files).is_empty(),
            "{file}: {:?}",
            violations(&files)
        );
    }
}
