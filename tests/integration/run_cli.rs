//! `mimesis run` and `mimesis check` from the outside.

use crate::common::{mimesis, mimesis_ok, repo, scratch_dir};
use std::fs;

#[test]
fn run_writes_metrics_traces_and_figures() {
    let dir = scratch_dir("run-out");
    let scene = repo().join("scenes/sequence1.ron");
    let out = mimesis_ok(
        &[
            "run",
            scene.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
            "--timing",
        ],
        &dir,
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let ratio: f64 = stdout
        .lines()
        .find(|l| l.starts_with("timing:"))
        .and_then(|l| l.split(" wall: ").nth(1))
        .and_then(|r| r.split('×').next())
        .and_then(|r| r.trim().parse().ok())
        .expect("timing line");
    assert!(ratio > 1.0, "{stdout}");
    let metrics: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap();
    for key in [
        "steps_demonstrated",
        "steps_reproduced",
        "order_correct",
        "onset_timing_error",
        "posture_rmse_deg",
        "motor_correlation",
        "learned_pm_m1_connections",
        "learned_cerebellum_connections",
        "seed",
        "parameters",
    ] {
        assert!(metrics.get(key).is_some(), "metrics.json has {key}");
    }
    assert_eq!(metrics["seed"], 1);
    let mn = fs::read_to_string(dir.join("motor_neurons.csv")).unwrap();
    // a comment line with the scene and the seed, then the header
    let about = mn.lines().next().unwrap();
    assert!(
        about.starts_with("# mimesis") && about.contains("seed 1"),
        "{about}"
    );
    let header = mn.lines().nth(1).unwrap();
    assert!(
        header.starts_with("time,imitatee.waist.flexion.flexor,"),
        "{}",
        &header[..80]
    );
    assert_eq!(header.split(',').count(), 1 + 260);
    assert!(header.contains("imitator.right_little_3.flexion.extensor"));
    let joints = fs::read_to_string(dir.join("joints.csv")).unwrap();
    assert!(joints.lines().next().unwrap().contains("seed 1"));
    assert_eq!(joints.lines().nth(1).unwrap().split(',').count(), 1 + 130);
    assert!(mn.lines().count() > 2000, "one row per tick");
    for png in [
        "snapshots.png",
        "fig7_motor_neurons.png",
        "fig8_connectivity.png",
    ] {
        let bytes = fs::read(dir.join(png)).unwrap();
        assert_eq!(&bytes[1..4], b"PNG", "{png}");
        let img = image::load_from_memory(&bytes).unwrap().to_rgb8();
        let distinct: std::collections::BTreeSet<[u8; 3]> =
            img.pixels().step_by(97).map(|p| p.0).collect();
        assert!(distinct.len() > 3, "{png} is not blank");
    }
}

#[test]
fn unknown_or_out_of_range_parameters_are_refused() {
    let dir = scratch_dir("run-set");
    let scene = repo().join("scenes/sequence1.ron");
    let out = mimesis(
        &["run", scene.to_str().unwrap(), "--set", "epsilom=0.1"],
        &dir,
    );
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("unknown parameter `epsilom`") && err.contains("epsilon, theta"),
        "{err}"
    );
    let out = mimesis(
        &["run", scene.to_str().unwrap(), "--set", "theta=0.5"],
        &dir,
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("valid range [1, 10]"));
}

#[test]
fn check_validates_scenes() {
    let dir = scratch_dir("check");
    for name in [
        "sequence1",
        "sequence2_scripted",
        "sequence3",
        "five_steps_other_joints",
    ] {
        let out = mimesis(
            &[
                "check",
                repo().join(format!("scenes/{name}.ron")).to_str().unwrap(),
            ],
            &dir,
        );
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let bad = dir.join("bad.ron");
    fs::write(&bad, "(format_version: 1, demonstration: Program((steps: [(at: 0.5, targets: {\"left_elbo.flexion\": 10.0})])), phases: [Observe(repetitions: 1)])").unwrap();
    let out = mimesis(&["check", bad.to_str().unwrap()], &dir);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.ron") && err.contains("left_elbo.flexion") && err.contains("step 0"),
        "{err}"
    );
    fs::write(&bad, "(format_version: 1,\n demonstration: Programme(()))").unwrap();
    let out = mimesis(&["check", bad.to_str().unwrap()], &dir);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("bad.ron:2:"), "{err}");
}

#[test]
fn sweep_prints_a_table_of_mean_metrics_with_its_seeds() {
    let dir = scratch_dir("sweep");
    let scene = repo().join("scenes/sequence1.ron");
    let out = mimesis_ok(
        &[
            "sweep",
            scene.to_str().unwrap(),
            "--epsilon",
            "0.05,0.1",
            "--noise",
            "0",
            "--seeds",
            "4,5",
        ],
        &dir,
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let first = stdout.lines().next().unwrap();
    assert!(
        first.starts_with("mimesis ") && first.ends_with("seeds 4, 5"),
        "{first}"
    );
    let rows: Vec<Vec<&str>> = stdout
        .lines()
        .filter(|l| l.starts_with("| 0."))
        .map(|l| l.split('|').map(str::trim).collect())
        .collect();
    assert_eq!(rows.len(), 2, "{stdout}");
    for (row, epsilon) in rows.iter().zip(["0.05", "0.1"]) {
        assert_eq!(row[1], epsilon);
        assert_eq!(row[3], "2", "two seeds per cell");
        // clean input at these ε: sequence 1 is reproduced in full on both seeds (no spread)
        assert_eq!(row[4], "1.000 ± 0.000", "{stdout}");
        assert_eq!(row[10], "2/2", "{stdout}");
    }
}

/// A small grid over two scenes and a further parameter: 2 scenes × 2 θ × 2 seeds.
fn grid_args(dir: &std::path::Path) -> Vec<String> {
    let short = dir.join("short.ron");
    fs::write(
        &short,
        "(format_version: 1, name: \"short\", demonstration: Program((repetition_seconds: 3.0, steps: [\
         (at: 0.5, targets: {\"left_elbow.flexion\": 80.0}), (at: 1.7, targets: {\"left_elbow.flexion\": 0.0})])), \
         phases: [Observe(repetitions: 2), Rest(seconds: 0.5), Reproduce(cycles: 1)])",
    )
    .unwrap();
    let seq1 = repo().join("scenes/sequence1.ron");
    [
        "sweep",
        short.to_str().unwrap(),
        "--scenes",
        seq1.to_str().unwrap(),
        "--epsilon",
        "0.1",
        "--noise",
        "0",
        "--grid",
        "theta=2,3",
        "--seeds",
        "1,2",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

fn run(args: &[String], extra: &[&str], dir: &std::path::Path) -> String {
    let mut all: Vec<&str> = args.iter().map(String::as_str).collect();
    all.extend_from_slice(extra);
    String::from_utf8_lossy(&mimesis_ok(&all, dir).stdout).to_string()
}

#[test]
fn sweeps_are_the_same_on_any_number_of_cores_and_shards() {
    let dir = scratch_dir("sweep_scale");
    let args = grid_args(&dir);
    let serial = run(&args, &["--jobs", "1"], &dir);
    let parallel = run(&args, &["--jobs", "2"], &dir);
    assert_eq!(serial, parallel);
    // both scenes, the θ axis, spreads
    let rows: Vec<&str> = serial.lines().filter(|l| l.contains(" ± ")).collect();
    assert_eq!(rows.len(), 4, "{serial}");
    assert!(
        serial.contains("| scene | ε | noise (mm) | theta | runs |"),
        "{serial}"
    );
    assert!(
        rows.iter()
            .any(|r| r.contains("short.ron") && r.contains("| 3 | 2 |")),
        "{serial}"
    );
    assert!(rows.iter().any(|r| r.contains("sequence1.ron")), "{serial}");
    // three shards (8 runs do not divide evenly), merged: the same table
    let mut parts = Vec::new();
    for i in 1..=3 {
        let part = dir.join(format!("part{i}.jsonl"));
        let shard = format!("{i}/3");
        run(
            &args,
            &["--shard", &shard, "--json", part.to_str().unwrap()],
            &dir,
        );
        parts.push(part);
    }
    let lines: usize = parts
        .iter()
        .map(|p| fs::read_to_string(p).unwrap().lines().count())
        .sum();
    assert_eq!(lines, 8, "every run in exactly one shard");
    let mut merge = vec!["sweep", "--merge"];
    merge.extend(parts.iter().map(|p| p.to_str().unwrap()));
    let merged = String::from_utf8_lossy(&mimesis_ok(&merge, &dir).stdout).to_string();
    assert_eq!(merged, serial);
    // a missing shard or one merged twice is refused
    let out = mimesis(&merge[..4], &dir);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing"));
    let mut twice = merge.clone();
    twice.push(parts[0].to_str().unwrap());
    let out = mimesis(&twice, &dir);
    assert!(String::from_utf8_lossy(&out.stderr).contains("twice"));
    // an unknown parameter on the grid is a clear error
    let mut bad: Vec<&str> = args.iter().map(String::as_str).collect();
    bad.extend(["--grid", "no_such=1"]);
    let out = mimesis(&bad, &dir);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no_such"));
}

#[test]
#[ignore = "needs GNU parallel (installed by .ci/run)"]
fn gnu_parallel_runs_the_shards_of_a_sweep() {
    let dir = scratch_dir("sweep_parallel");
    let args = grid_args(&dir);
    let serial = run(&args, &["--jobs", "1"], &dir);
    let bin = env!("CARGO_BIN_EXE_mimesis");
    let quoted: Vec<String> = args.iter().map(|a| format!("'{a}'")).collect();
    let status = std::process::Command::new("parallel")
        .current_dir(&dir)
        .arg("--halt")
        .arg("now,fail=1")
        .arg(format!(
            "{bin} {} --jobs 1 --shard {{}}/4 --json part{{}}.jsonl",
            quoted.join(" ")
        ))
        .args([":::", "1", "2", "3", "4"])
        .stdout(std::process::Stdio::null())
        .status()
        .expect("GNU parallel runs");
    assert!(status.success());
    let merged = run(
        &[
            "sweep".into(),
            "--merge".into(),
            "part1.jsonl".into(),
            "part2.jsonl".into(),
            "part3.jsonl".into(),
            "part4.jsonl".into(),
        ],
        &[],
        &dir,
    );
    assert_eq!(merged, serial);
}

#[test]
fn absurd_durations_are_refused_with_their_place_and_an_hour_is_allowed() {
    let dir = scratch_dir("absurd");
    // a keypoint track whose two frames are 1e300 s apart
    let csv = dir.join("far.csv");
    fs::write(
        &csv,
        "frame,time,joint,x,y,confidence\n0,0,LShoulder,0.2,1.4,0.9\n1,1e300,LShoulder,0.2,1.4,0.9\n",
    )
    .unwrap();
    let scene = dir.join("far.ron");
    fs::write(
        &scene,
        "(format_version: 1, demonstration: Recording((path: \"far.csv\")), phases: [Observe(repetitions: 1)])",
    )
    .unwrap();
    for command in ["check", "run"] {
        let out = mimesis(&[command, scene.to_str().unwrap()], &dir);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{command}: {err}");
        assert!(
            err.contains("far.csv") && err.contains("frame 1") && err.contains("1e300"),
            "{command}: {err}"
        );
    }
    // ten thousand hour-long cycles: about 10^4 hours
    let program = "demonstration: Program((repetition_seconds: 3600.0, steps: [(at: 0.5, targets: {\"left_elbow.flexion\": 10.0})]))";
    fs::write(
        &scene,
        format!("(format_version: 1, {program}, phases: [Observe(repetitions: 1), Reproduce(cycles: 10000)])"),
    )
    .unwrap();
    let out = mimesis(&["check", scene.to_str().unwrap()], &dir);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("far.ron") && err.contains("phases") && err.contains("86400"),
        "{err}"
    );
    // an honest one-hour run stays allowed
    fs::write(
        &scene,
        format!("(format_version: 1, {program}, phases: [Observe(repetitions: 1)])"),
    )
    .unwrap();
    mimesis_ok(&["check", scene.to_str().unwrap()], &dir);
}

/// The peak resident memory `run --timing` reports (MiB).
fn peak_mib(stdout: &str) -> f64 {
    stdout
        .lines()
        .find_map(|l| l.strip_prefix("memory: peak "))
        .and_then(|v| v.trim_end_matches(" MiB").parse().ok())
        .unwrap_or_else(|| panic!("no peak memory in {stdout}"))
}

#[test]
#[ignore = "simulates an hour (about a minute of wall time)"]
fn memory_stays_flat_over_an_hour_of_reproduction() {
    let dir = scratch_dir("flat_memory");
    let program = "demonstration: Program((repetition_seconds: 6.0, steps: [\
        (at: 0.5, targets: {\"left_elbow.flexion\": 70.0, \"right_knee.flexion\": 30.0}), \
        (at: 2.0, targets: {\"left_shoulder.flexion\": 60.0}), \
        (at: 3.5, targets: {\"left_elbow.flexion\": 10.0, \"right_knee.flexion\": 0.0, \"left_shoulder.flexion\": 0.0})]))";
    let mut peaks = Vec::new();
    // a minute and an hour: 2 observed repetitions, a rest, then reproduction cycles of 6 s
    for cycles in [8, 598] {
        let scene = dir.join(format!("long{cycles}.ron"));
        fs::write(
            &scene,
            format!("(format_version: 1, {program}, phases: [Observe(repetitions: 2), Rest(seconds: 1.0), Reproduce(cycles: {cycles})])"),
        )
        .unwrap();
        let out = mimesis_ok(&["run", scene.to_str().unwrap(), "--timing"], &dir);
        let stdout = String::from_utf8_lossy(&out.stdout).to_string();
        // however many cycles follow, the first is judged, and the next one's start is no extra step
        assert!(stdout.contains("\"all_criteria_met\": true"), "{stdout}");
        peaks.push(peak_mib(&stdout));
    }
    let (minute, hour) = (peaks[0], peaks[1]);
    assert!(
        hour <= 1.2 * minute,
        "peak memory {hour:.1} MiB over an hour against {minute:.1} MiB over a minute"
    );
}
