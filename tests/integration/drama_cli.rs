//! `mimesis drama` from the outside: files in, files out, errors located, nothing half-written.

use crate::common::{mimesis, scratch_dir};
use std::fs;

fn run(dir: &std::path::Path, input: &str, extra: &[&str]) -> std::process::Output {
    fs::write(dir.join("in.csv"), input).unwrap();
    let mut args = vec![
        "drama",
        "--input",
        "in.csv",
        "--trace",
        "trace.csv",
        "--connections",
        "conn.csv",
    ];
    args.extend_from_slice(extra);
    mimesis(&args, dir)
}

#[test]
fn learns_and_replays_a_delay() {
    let dir = scratch_dir("drama-ok");
    // unit 0 at t=0, unit 1 at t=3 (gate open), then unit 0 alone (gate closed)
    let mut input = String::from("gate,a,b\n1,1,0\n1,0,0\n1,0,0\n1,0,1\n");
    for _ in 0..10 {
        input.push_str("0,0,0\n");
    }
    input.push_str("0,1,0\n");
    for _ in 0..6 {
        input.push_str("0,0,0\n");
    }
    let out = run(&dir, &input, &["--decay", "0.9"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let conn = fs::read_to_string(dir.join("conn.csv")).unwrap();
    let lines: Vec<&str> = conn.lines().collect();
    assert_eq!(lines[0], "from,to,tau,weight");
    assert_eq!(lines.len(), 2, "{conn}");
    let fields: Vec<&str> = lines[1].split(',').collect();
    assert_eq!(&fields[..2], &["0", "1"]);
    let tau: f64 = fields[2].parse().unwrap();
    assert_eq!(
        tau.to_bits(),
        (0.9f64 * 0.9 * 0.9).to_bits(),
        "τ printed exactly"
    );
    let trace = fs::read_to_string(dir.join("trace.csv")).unwrap();
    let rows: Vec<Vec<f64>> = trace
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|f| f.parse().unwrap()).collect())
        .collect();
    assert_eq!(trace.lines().next().unwrap(), "t,y0,y1");
    assert_eq!(rows.len(), 21);
    // replay: unit 0 driven at step 14; at step 17 its activity is 0.9^3 = τ, which unit 1 reads one
    // step later (retrieval is synchronous: y_j(t−1))
    let fired: Vec<usize> = (15..21).filter(|&t| rows[t][2] == 1.0).collect();
    assert_eq!(fired.first(), Some(&18), "{fired:?}");
}

#[test]
fn malformed_input_is_located_and_writes_nothing() {
    let dir = scratch_dir("drama-bad");
    for (input, needle) in [
        ("gate,a,b\n1,1,0\n1,1\n", "in.csv:3:3"),
        ("gate,a,b\n1,1,zero\n", "in.csv:2:3"),
        ("gate,a\n1,-0.5\n", "in.csv:2:2"),
        ("gate,a\n1,NaN\n", "in.csv:2:2"),
        ("gate,a\nyes,1\n", "in.csv:2:1"),
    ] {
        let out = run(&dir, input, &[]);
        assert!(!out.status.success());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "expected {needle} in: {err}");
        assert!(!dir.join("trace.csv").exists() && !dir.join("conn.csv").exists());
        let leftovers: Vec<_> = fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .map(|e| e.file_name())
            .collect();
        assert_eq!(leftovers.len(), 1, "only in.csv remains: {leftovers:?}");
    }
    let out = run(&dir, "gate,a\n1,1\n", &["--theta", "0.5"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("theta"));
}

#[test]
fn previous_outputs_survive_a_failed_run() {
    let dir = scratch_dir("drama-keep");
    assert!(run(&dir, "gate,a\n1,1\n", &[]).status.success());
    let before = fs::read(dir.join("trace.csv")).unwrap();
    assert!(!run(&dir, "gate,a\n1,x\n", &[]).status.success());
    assert_eq!(fs::read(dir.join("trace.csv")).unwrap(), before);
}
