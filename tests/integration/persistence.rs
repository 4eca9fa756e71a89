//! Saved networks and scenes that never lose work; bit-exact replays; a bounded soak.

use std::fs;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use bevy::prelude::*;
use mimesis::brain::drive::PhaseStep;
use mimesis::experiment::recorder::{History, Recorder};
use mimesis::experiment::run::{build_app, measure, run_plan};
use mimesis::neural::Activity;
use mimesis::scene::Scene;

use crate::common::{mimesis, mimesis_ok, repo, scratch_dir};

fn rows_from(csv: &str, from_time: f64) -> Vec<String> {
    csv.lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .filter(|l| l.split(',').next().unwrap().parse::<f64>().unwrap() >= from_time)
        .map(String::from)
        .collect()
}

#[test]
fn reproducing_from_a_saved_network_is_bit_identical() {
    let dir = scratch_dir("save-load");
    let scene = repo().join("scenes/sequence1.ron");
    let scene = scene.to_str().unwrap();
    let a = mimesis(&["run", scene, "--save", "net.ron", "--out", "a"], &dir);
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    let b = mimesis(&["run", scene, "--load", "net.ron", "--out", "b"], &dir);
    assert!(b.status.success(), "{}", String::from_utf8_lossy(&b.stderr));
    let metrics = |d: &str| -> serde_json::Value {
        serde_json::from_str(&fs::read_to_string(dir.join(d).join("metrics.json")).unwrap())
            .unwrap()
    };
    let (ma, mb) = (metrics("a"), metrics("b"));
    assert_eq!(ma, mb, "same metrics.json");
    assert_eq!(ma["steps_reproduced"], 5);
    // the reproduction starts after 3 × 6 s of observation and 1 s of rest (its first tick is 19.01 s)
    let start = 19.005;
    let ra = rows_from(
        &fs::read_to_string(dir.join("a/motor_neurons.csv")).unwrap(),
        start,
    );
    let rb = rows_from(
        &fs::read_to_string(dir.join("b/motor_neurons.csv")).unwrap(),
        start,
    );
    assert!(ra.len() > 700);
    assert_eq!(ra.len(), rb.len());
    let first_difference = ra.iter().zip(&rb).position(|(x, y)| x != y);
    assert_eq!(
        first_difference, None,
        "reproduction rows are bit-identical"
    );
    // the loaded run did not observe: it is shorter
    let all_b = fs::read_to_string(dir.join("b/motor_neurons.csv"))
        .unwrap()
        .lines()
        .count();
    assert!(all_b < 1000, "{all_b} rows");
    // the save holds what it says
    let text = fs::read_to_string(dir.join("net.ron")).unwrap();
    for key in [
        "format_version: 3",
        "moments:",
        "skills: [",
        "(name: \"main\", learned_from: \"sequence1\"",
        "skeleton: \"mimesis-humanoid-65dof-v1\"",
        "premotor:",
        "cerebellum:",
        "m1_up:",
        "pm_up:",
        "parameters:",
        "seed: 1",
    ] {
        assert!(text.contains(key), "save has {key}");
    }
}

#[test]
fn a_bad_save_is_refused_with_its_place_and_nothing_runs() {
    let dir = scratch_dir("bad-save");
    let scene = repo().join("scenes/sequence1.ron");
    fs::write(dir.join("net.ron"), "(format_version: 1, skeleton: \"mimesis-humanoid-65dof-v1\",\n  scene: None,\n  saved_at_tick: 3,\n  parameters: (epsilon: 0.1),\n  premotor: (decay: 0.0, floor: 0.01, units: 3000000000").unwrap();
    let out = mimesis(
        &[
            "run",
            scene.to_str().unwrap(),
            "--load",
            "net.ron",
            "--out",
            "o",
        ],
        &dir,
    );
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("net.ron:5:"), "{err}");
    assert!(!dir.join("o/metrics.json").exists());
    fs::write(dir.join("new.ron"), "(format_version: 7)").unwrap();
    let out = mimesis(&["run", scene.to_str().unwrap(), "--load", "new.ron"], &dir);
    assert!(String::from_utf8_lossy(&out.stderr).contains("newer mimesis"));
}

#[test]
fn killing_a_save_midway_leaves_the_previous_file_intact() {
    let dir = scratch_dir("kill-save");
    let path = dir.join("net.ron");
    // a valid previous save
    assert!(mimesis(&["save-largest", "net.ron"], &dir).status.success());
    let before = fs::read(&path).unwrap();
    assert!(
        before.len() > 10_000_000,
        "a large network ({} bytes)",
        before.len()
    );
    for attempt in 0..3 {
        let mut child = Command::new(env!("CARGO_BIN_EXE_mimesis"))
            .args(["save-largest", "net.ron"])
            .current_dir(&dir)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        // wait until the new file is being written, then kill the process
        let start = Instant::now();
        let partial = loop {
            let found = fs::read_dir(&dir)
                .unwrap()
                .filter_map(|e| e.ok())
                .map(|e| e.path())
                .find(|p| p.to_string_lossy().ends_with(".partial"));
            if let Some(p) =
                found.filter(|p| fs::metadata(p).map(|m| m.len() > 1000).unwrap_or(false))
            {
                break Some(p);
            }
            if start.elapsed() > Duration::from_secs(20) {
                break None;
            }
            std::thread::sleep(Duration::from_millis(2));
        };
        child.kill().unwrap();
        child.wait().unwrap();
        let partial = partial.expect("the save was caught in the middle");
        assert!(
            fs::metadata(&partial).unwrap().len() < before.len() as u64,
            "attempt {attempt}: killed before the end"
        );
        assert_eq!(
            fs::read(&path).unwrap(),
            before,
            "attempt {attempt}: the previous save is intact"
        );
        let _ = fs::remove_file(partial);
    }
    assert!(mimesis::persist::load(&path).is_ok());
}

#[test]
fn the_same_scene_and_seed_give_identical_runs() {
    let dir = scratch_dir("determinism");
    let scene = repo().join("scenes/sequence3.ron");
    let s = scene.to_str().unwrap();
    for run in ["a", "b"] {
        let out = mimesis(
            &["run", s, "--set", "observation_noise=0.002", "--out", run],
            &dir,
        );
        assert!(out.status.success());
    }
    for f in ["metrics.json", "motor_neurons.csv", "joints.csv"] {
        assert_eq!(
            fs::read(dir.join("a").join(f)).unwrap(),
            fs::read(dir.join("b").join(f)).unwrap(),
            "{f}"
        );
    }
    let m: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(dir.join("a/metrics.json")).unwrap()).unwrap();
    assert_eq!(m["seed"], 3);
    // another seed, other noise: different traces
    let out = mimesis(
        &["run", s, "--set", "observation_noise=0.002", "--out", "c"],
        &dir,
    );
    assert!(out.status.success());
    let mut scene_text = fs::read_to_string(&scene).unwrap();
    scene_text = scene_text.replace("seed: 3,", "seed: 4,");
    fs::write(dir.join("seed4.ron"), scene_text).unwrap();
    assert!(
        mimesis(
            &[
                "run",
                "seed4.ron",
                "--set",
                "observation_noise=0.002",
                "--out",
                "d"
            ],
            &dir
        )
        .status
        .success()
    );
    assert_ne!(
        fs::read(dir.join("c/joints.csv")).unwrap(),
        fs::read(dir.join("d/joints.csv")).unwrap()
    );
}

fn rss_kib() -> Option<u64> {
    let status = fs::read_to_string("/proc/self/status").ok()?;
    status
        .lines()
        .find(|l| l.starts_with("VmRSS:"))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()
}

#[test]
fn a_million_ticks_of_observing_and_reproducing_stay_finite_and_bounded() {
    let mut scene = Scene::load(&repo().join("scenes/sequence1.ron")).unwrap();
    // 6 s observe + 7.2 s reproduce = 1320 ticks per round
    let rounds = 1_000_000 / 1320 + 1;
    scene.phases = (0..rounds)
        .flat_map(|_| [PhaseStep::observe(1), PhaseStep::reproduce(1)])
        .collect();
    let mut app = build_app(&scene, "soak", &[]).unwrap();
    app.world_mut().resource_mut::<Recorder>().keep_history = true;
    let mut rss_start = None;
    let mut learned_first: Option<(usize, usize)> = None;
    let mut checked = 0;
    let mut ticks = 0u64;
    while ticks < 1_000_000 {
        run_plan(&mut app, 50_000, |_| {});
        ticks = app.world().resource::<mimesis::schedule::SimClock>().tick;
        // no value becomes NaN
        let mut q = app.world_mut().query::<&Activity>();
        assert!(
            q.iter(app.world())
                .all(|a| a.0.is_finite() && (0.0..=1.0).contains(&a.0)),
            "activities at tick {ticks}"
        );
        let mut j = app.world_mut().query::<&mimesis::body::JointState>();
        assert!(
            j.iter(app.world())
                .all(|s| s.angle.iter().chain(&s.velocity).all(|v| v.is_finite())),
            "joints at tick {ticks}"
        );
        let recorder = app.world().resource::<Recorder>();
        assert!(recorder.history.len() <= History::CAPACITY);
        assert!(
            recorder.demonstration.done.len() <= 600 && recorder.reproduction.done.len() <= 720,
            "windows stay bounded"
        );
        let (_, pm_nodes) = mimesis::experiment::run::learned_pm(&mut app);
        let (_, cb_units) = mimesis::experiment::run::learned_cerebellum(&mut app);
        // the same movement seen again and again is recognised, not learned anew: after the first
        // check (dozens of repetitions) the networks do not grow
        let first = *learned_first.get_or_insert((pm_nodes, cb_units));
        assert!(
            pm_nodes <= first.0 && cb_units <= first.1,
            "recruitment bounded: {pm_nodes} nodes, {cb_units} units, {first:?} at the first check"
        );
        if checked == 2 {
            rss_start = rss_kib();
        }
        checked += 1;
    }
    assert!(ticks >= 1_000_000);
    if let (Some(a), Some(b)) = (rss_start, rss_kib()) {
        assert!(
            b < a + 64 * 1024,
            "resident memory grew from {a} KiB to {b} KiB"
        );
    }
    let (m, _) = measure(&mut app, "soak", 1);
    assert_eq!(
        m.order_correct, 1.0,
        "still imitating after a million ticks: {m:?}"
    );
}

#[test]
fn the_shipped_save_reproduces_sequence_one() {
    let dir = scratch_dir("shipped-save");
    mimesis_ok(
        &[
            "run",
            "sequence1",
            "--load",
            "saves/example_sequence1.ron",
            "--out",
            &dir.display().to_string(),
        ],
        &repo(),
    );
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(m["order_correct"].as_f64(), Some(1.0), "{m}");
    assert_eq!(m["steps_reproduced"], m["steps_demonstrated"], "{m}");
}
