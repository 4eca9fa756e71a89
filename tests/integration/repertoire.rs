//! A repertoire: several named skills in one network, each recalled by name, recognised from its start
//! and completed; saves that hold skills, and the older single-sequence saves loaded as one skill.

use std::fs;

use serde_json::Value;

use crate::common::{mimesis, mimesis_ok, repo, scratch_dir};

fn run_json(args: &[&str]) -> Value {
    let out = mimesis_ok(args, &repo());
    serde_json::from_slice(&out.stdout).expect("metrics JSON")
}

/// The bar of a reproduced skill: order 1, every step, timing ≤ 0.10, posture ≤ 10°.
fn meets_bar(m: &Value) -> bool {
    m["order_correct"].as_f64() == Some(1.0)
        && m["steps_reproduced"] == m["steps_demonstrated"]
        && m["steps_extra"] == 0
        && m["onset_timing_error"].as_f64().is_some_and(|t| t <= 0.10)
        && m["posture_rmse_deg"].as_f64().is_some_and(|p| p <= 10.0)
}

#[test]
fn three_skills_are_learned_in_turn_kept_recalled_recognised_and_completed() {
    let m = run_json(&["run", "repertoire"]);
    let skills = m["skills"].as_object().expect("skills");
    assert_eq!(skills.len(), 3, "{m}");
    // each skill alone, right after learning it: the retention reference
    for (skill, scene) in [
        ("sequence1", "sequence1"),
        ("sequence3", "sequence3"),
        ("five_steps", "five_steps_other_joints"),
    ] {
        let s = &skills[skill];
        assert!(meets_bar(s), "{skill}: {s}");
        let alone = run_json(&["run", scene]);
        assert_eq!(s["steps_reproduced"], alone["steps_reproduced"], "{skill}");
        assert_eq!(s["order_correct"], alone["order_correct"], "{skill}");
        let t = |v: &Value| v["onset_timing_error"].as_f64().unwrap();
        let p = |v: &Value| v["posture_rmse_deg"].as_f64().unwrap();
        assert!(
            t(s) <= t(&alone) + 0.02,
            "{skill}: timing {} vs {}",
            t(s),
            t(&alone)
        );
        assert!(
            p(s) <= p(&alone) + 1.0,
            "{skill}: posture {} vs {}",
            p(s),
            p(&alone)
        );
        assert_eq!(s["learned_from"], "repertoire");
        assert!(s["cerebellar_units"].as_u64().unwrap() >= 5, "{s}");
    }
    let cues = m["recognition"].as_array().expect("recognition");
    assert_eq!(cues.len(), 3);
    for cue in cues {
        assert_eq!(cue["recognised"], cue["shown"], "{cue}");
        assert!(cue["confidence"].as_f64().unwrap() >= 0.5, "{cue}");
        let c = &cue["completion"];
        // the rest of the skill after its first two steps
        assert_eq!(c["steps_demonstrated"], 3, "{cue}");
        assert!(meets_bar(c), "{cue}");
    }
}

/// A scene with two skills of which only the first is taught, then a cue of each.
fn taught_one_shown_two(dir: &std::path::Path) -> std::path::PathBuf {
    let text = fs::read_to_string(repo().join("scenes/repertoire.ron")).unwrap();
    let phases_at = text.find("    phases: [").unwrap();
    let scene = format!(
        "{}    phases: [\n        Observe(repetitions: 3, skill: \"sequence3\"),\n        Rest(seconds: 1.0),\n        Recognize(skill: \"sequence3\", steps: 2, complete: true),\n        Rest(seconds: 1.0),\n        Recognize(skill: \"sequence1\", steps: 2, complete: true),\n        Rest(seconds: 1.0),\n        Recognize(skill: \"five_steps\", steps: 2),\n    ],\n)\n",
        &text[..phases_at]
    );
    let path = dir.join("one_taught.ron");
    fs::write(&path, scene).unwrap();
    path
}

#[test]
fn a_movement_never_learned_is_unknown_and_not_completed() {
    let dir = scratch_dir("repertoire-unknown");
    let path = taught_one_shown_two(&dir);
    let m = run_json(&["run", path.to_str().unwrap()]);
    let cues = m["recognition"].as_array().unwrap();
    assert_eq!(cues[0]["recognised"], "sequence3", "the taught one: {m}");
    assert!(meets_bar(&cues[0]["completion"]), "{}", cues[0]);
    for cue in &cues[1..] {
        assert_eq!(cue["recognised"], "unknown", "never taught: {cue}");
    }
    // nothing is performed for an unknown cue: its completion fails the bar
    assert!(!meets_bar(&cues[1]["completion"]), "{}", cues[1]);
    assert_eq!(cues[1]["completion"]["steps_reproduced"], 0, "{}", cues[1]);
    assert!(cues[2]["completion"].is_null(), "no completion asked");
}

/// The repertoire scene with another seed (the observation noise's draws) and extra `--set`s.
fn repertoire_with_seed(dir: &std::path::Path, seed: u64) -> std::path::PathBuf {
    let text = fs::read_to_string(repo().join("scenes/repertoire.ron")).unwrap();
    assert!(text.contains("    seed: 1,"));
    let path = dir.join(format!("repertoire_seed{seed}.ron"));
    fs::write(
        &path,
        text.replace("    seed: 1,", &format!("    seed: {seed},")),
    )
    .unwrap();
    path
}

/// Issue 14's bar under noise: with 3 mm of observation noise (in learning and in the cue), each skill
/// is recognised from its first two steps and its completion meets the bar, for two seeds of the
/// noise; and a skill never taught is still reported unknown.
#[test]
fn skills_are_recognised_and_completed_through_3_mm_of_noise() {
    let dir = scratch_dir("repertoire-noise");
    for seed in [1, 2] {
        let path = repertoire_with_seed(&dir, seed);
        let m = run_json(&[
            "run",
            path.to_str().unwrap(),
            "--set",
            "observation_noise=0.003",
        ]);
        let cues = m["recognition"].as_array().expect("recognition");
        assert_eq!(cues.len(), 3);
        for cue in cues {
            assert_eq!(cue["recognised"], cue["shown"], "seed {seed}: {cue}");
            assert!(cue["confidence"].as_f64().unwrap() >= 0.5, "{cue}");
            assert!(meets_bar(&cue["completion"]), "seed {seed}: {cue}");
        }
    }
    let path = taught_one_shown_two(&dir);
    let m = run_json(&[
        "run",
        path.to_str().unwrap(),
        "--set",
        "observation_noise=0.003",
    ]);
    let cues = m["recognition"].as_array().unwrap();
    assert_eq!(cues[0]["recognised"], "sequence3", "{m}");
    assert!(meets_bar(&cues[0]["completion"]), "{}", cues[0]);
    for cue in &cues[1..] {
        assert_eq!(cue["recognised"], "unknown", "never taught: {cue}");
    }
}

#[test]
fn bad_repertoires_are_located_errors() {
    let dir = scratch_dir("repertoire-bad");
    let text = fs::read_to_string(repo().join("scenes/repertoire.ron")).unwrap();
    for (from, to, why) in [
        (
            "Reproduce(cycles: 1, skill: \"sequence3\")",
            "Reproduce(cycles: 1, skill: \"sequence4\")",
            "no skill is named `sequence4`",
        ),
        (
            "\"five_steps\": Program",
            "\"sequence3\": Program",
            "two skills are named `sequence3`",
        ),
        (
            "Recognize(skill: \"sequence1\", steps: 2",
            "Recognize(skill: \"sequence1\", steps: 6",
            "a cue of 6 steps, but `sequence1` has 5 steps",
        ),
        (
            "    demonstrations: {",
            "    demonstration: Program((steps: [(at: 0.5)])),\n    demonstrations: {",
            "not both",
        ),
    ] {
        assert!(text.contains(from), "{from}");
        let path = dir.join("bad.ron");
        fs::write(&path, text.replace(from, to)).unwrap();
        for command in ["check", "run"] {
            let out = mimesis(&[command, path.to_str().unwrap()], &repo());
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(1), "{command} {to}: {err}");
            assert!(
                err.contains(why) && err.contains("bad.ron"),
                "{command} {to}: {err}"
            );
            if why.contains("cue") || why.contains("no skill") {
                assert!(err.contains("(phases["), "{command}: located: {err}");
            } else {
                assert!(
                    err.contains("bad.ron:") || err.contains("(demonstrations"),
                    "{err}"
                );
            }
        }
    }
}

#[test]
fn saves_hold_skills_round_trip_and_grow() {
    let dir = scratch_dir("repertoire-saves");
    let scene = repo().join("scenes/repertoire.ron");
    let scene = scene.to_str().unwrap();
    mimesis_ok(&["run", scene, "--save", "net.ron"], &dir);
    let text = fs::read_to_string(dir.join("net.ron")).unwrap();
    assert!(text.contains("format_version: 3"), "the new version");
    for skill in ["sequence1", "sequence3", "five_steps"] {
        assert!(text.contains(&format!("(name: \"{skill}\"")), "{skill}");
    }
    // reproducing from the save gives every skill back, and saving what was loaded changes nothing
    let a = run_json(&["run", scene]);
    let out = mimesis_ok(&["run", scene, "--load", "net.ron"], &dir);
    let b: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(a["skills"], b["skills"]);
    // recognition the same; its confidence allows for each cell's noise slack, estimated by the
    // observer from what it saw since its last reset — which differs when the observing was skipped
    let (ra, rb) = (
        a["recognition"].as_array().unwrap(),
        b["recognition"].as_array().unwrap(),
    );
    assert_eq!(ra.len(), rb.len());
    for (x, y) in ra.iter().zip(rb) {
        for key in ["shown", "recognised", "steps_seen", "completion"] {
            assert_eq!(x[key], y[key], "{key}: {x} vs {y}");
        }
        let c = |v: &Value| v["confidence"].as_f64().unwrap();
        assert!((c(x) - c(y)).abs() < 1e-6, "{x} vs {y}");
    }
    // a version-1 save (the shipped one) loads as one skill named after its scene and, with --learn,
    // grows a second skill from a scene naming it; the grown save is format 3 with both
    let v1 = repo().join("saves/example_sequence1.ron");
    assert!(
        fs::read_to_string(&v1)
            .unwrap()
            .contains("format_version: 1")
    );
    let grow = dir.join("grow.ron");
    let rep = fs::read_to_string(scene).unwrap();
    let phases_at = rep.find("    phases: [").unwrap();
    fs::write(
        &grow,
        format!(
            "{}    phases: [Observe(repetitions: 3, skill: \"sequence3\"), Rest(seconds: 1.0), Reproduce(cycles: 1, skill: \"sequence1\"), Rest(seconds: 1.0), Reproduce(cycles: 1, skill: \"sequence3\")],\n)\n",
            &rep[..phases_at]
        ),
    )
    .unwrap();
    let out = mimesis_ok(
        &[
            "run",
            grow.to_str().unwrap(),
            "--load",
            v1.to_str().unwrap(),
            "--learn",
            "--save",
            "grown.ron",
        ],
        &dir,
    );
    let m: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(meets_bar(&m["skills"]["sequence3"]), "newly learned: {m}");
    let grown = fs::read_to_string(dir.join("grown.ron")).unwrap();
    assert!(grown.contains("format_version: 3"));
    assert!(
        grown.contains("(name: \"sequence1\", learned_from: \"sequence1\"")
            && grown.contains("(name: \"sequence3\", learned_from: \"grow\""),
        "{}",
        &grown[grown.find("skills:").unwrap()..]
    );
    // without --learn a save cannot be written from a loaded network
    let out = mimesis(
        &["run", scene, "--load", "net.ron", "--save", "x.ron"],
        &dir,
    );
    assert_eq!(out.status.code(), Some(1));
}

/// The lab's Skills list, headless through the commands its buttons send: observe two skills, recall
/// each by name, rename one, forget the other — the one left still replays exactly as before.
#[test]
fn the_skills_list_recalls_renames_and_forgets_through_commands() {
    use bevy::prelude::*;
    use bevy::time::TimeUpdateStrategy;
    use mimesis::brain::cerebellum::Cerebellum;
    use mimesis::control::{ControlPlugin, ControlStatus, SimCommand};
    use mimesis::experiment::recorder::Recorder;
    use mimesis::experiment::run::{build_app, ensure_ready, single_threaded};
    use mimesis::plan::{Drive, Phase};

    let path = repo().join("scenes/repertoire.ron");
    let scene = mimesis::scene::Scene::load(&path).unwrap();
    let mut app = build_app(&scene, path.to_str().unwrap(), &[]).unwrap();
    app.add_plugins(ControlPlugin);
    single_threaded(&mut app);
    ensure_ready(&mut app);
    app.world_mut().resource_mut::<Drive>().request = None; // the user drives
    app.insert_resource(TimeUpdateStrategy::FixedTimesteps(1));
    app.update();
    app.insert_resource(TimeUpdateStrategy::FixedTimesteps(25));
    let send = |app: &mut App, c: SimCommand| {
        app.world_mut().write_message(c);
        app.update();
        for _ in 0..4000 {
            if app.world().resource::<Drive>().phase == Phase::Idle {
                return;
            }
            app.update();
        }
        panic!("never idle");
    };
    let reproduction = |app: &App, k: usize| {
        app.world().resource::<Recorder>().skills[k]
            .reproduction
            .clone()
    };
    let skills = |app: &mut App| -> Vec<String> {
        let mut q = app.world_mut().query::<&Cerebellum>();
        q.single(app.world())
            .unwrap()
            .skills
            .iter()
            .map(|s| s.name.clone())
            .collect()
    };
    for skill in ["sequence1", "sequence3"] {
        send(
            &mut app,
            SimCommand::ObserveSkill {
                skill: skill.into(),
                repetitions: 3,
            },
        );
    }
    assert_eq!(skills(&mut app), ["sequence1", "sequence3"]);
    send(
        &mut app,
        SimCommand::RecallSkill {
            skill: "sequence3".into(),
            cycles: 1,
        },
    );
    let before = reproduction(&app, 1);
    assert!(before.len() > 500);
    let m = mimesis::experiment::report::skill_measures(app.world(), 1);
    assert_eq!(
        (m.order_correct, m.steps_reproduced),
        (1.0, 5),
        "sequence 3 by name"
    );
    // a skill not learned, and one the scene lacks, are refused on the status line
    send(
        &mut app,
        SimCommand::RecallSkill {
            skill: "five_steps".into(),
            cycles: 1,
        },
    );
    send(
        &mut app,
        SimCommand::RecallSkill {
            skill: "wave".into(),
            cycles: 1,
        },
    );
    let log: Vec<String> = app
        .world()
        .resource::<ControlStatus>()
        .log
        .iter()
        .map(|l| l.text.clone())
        .collect();
    assert!(
        log.iter()
            .any(|l| l.contains("no skill `five_steps` learned yet")),
        "{log:?}"
    );
    assert!(
        log.iter()
            .any(|l| l.contains("no skill `wave` learned yet")),
        "{log:?}"
    );
    // rename (a taken name is refused), then forget sequence 1: sequence 3 replays bit for bit
    send(
        &mut app,
        SimCommand::RenameSkill {
            from: "sequence1".into(),
            to: "sequence3".into(),
        },
    );
    assert_eq!(
        skills(&mut app),
        ["sequence1", "sequence3"],
        "a taken name is refused"
    );
    send(&mut app, SimCommand::ForgetSkill("sequence1".into()));
    assert_eq!(skills(&mut app), ["sequence3"]);
    send(
        &mut app,
        SimCommand::RecallSkill {
            skill: "sequence3".into(),
            cycles: 1,
        },
    );
    let after = reproduction(&app, 1);
    assert_eq!(
        before.angles.rows(),
        after.angles.rows(),
        "the skill left is untouched"
    );
    send(
        &mut app,
        SimCommand::RecallSkill {
            skill: "sequence1".into(),
            cycles: 1,
        },
    );
    let log = &app.world().resource::<ControlStatus>().log;
    assert!(
        log.back()
            .unwrap()
            .text
            .contains("no skill `sequence1` learned yet")
    );
    send(
        &mut app,
        SimCommand::RenameSkill {
            from: "sequence3".into(),
            to: "reach and grasp".into(),
        },
    );
    assert_eq!(skills(&mut app), ["reach and grasp"]);
}

/// Capacity: how many random five-step skills (the generated scenes' first five steps) one network holds
/// — each observed three times in turn, then each reproduced by name and recognised from its first two
/// steps and completed — before retention or recognition falls below the bar. Prints the curve README
/// reports (`cargo test --release -- --ignored capacity --nocapture`); the bar: every skill of eight.
#[test]
#[ignore = "a measurement (about a minute): run by .ci/run"]
fn capacity_of_one_network_for_random_five_step_skills() {
    use mimesis::body::skeleton::Skeleton;
    use mimesis::experiment::run::{build_app, measure, plan_ticks, run_plan};
    use mimesis::plan::PhaseStep;
    use mimesis::scene::{DemonstrationSpec, Skills};

    let sk = Skeleton::humanoid();
    let five = |seed: u64| {
        let s = crate::generated::generated_scene(&sk, seed, false);
        let Some(DemonstrationSpec::Program(mut p)) = s.demonstration else {
            unreachable!()
        };
        (p.steps.len() >= 5).then(|| {
            p.steps.truncate(5);
            p.repetition_seconds = Some(((p.steps[4].at + 1.5) * 100.0f64).round() / 100.0);
            DemonstrationSpec::Program(p)
        })
    };
    let pool: Vec<DemonstrationSpec> = (1..400u64).filter_map(five).take(32).collect();
    let mut rows = Vec::new();
    for n in [1usize, 2, 4, 8, 16, 32] {
        let names: Vec<String> = (0..n).map(|k| format!("skill_{k}")).collect();
        let mut phases = Vec::new();
        for name in &names {
            phases.push(PhaseStep::Observe {
                repetitions: 3,
                skill: Some(name.clone()),
            });
            phases.push(PhaseStep::Rest { seconds: 1.0 });
        }
        for name in &names {
            phases.push(PhaseStep::Reproduce {
                cycles: 1,
                skill: Some(name.clone()),
            });
            phases.push(PhaseStep::Rest { seconds: 1.0 });
            phases.push(PhaseStep::Recognize {
                skill: name.clone(),
                steps: 2,
                complete: true,
            });
            phases.push(PhaseStep::Rest { seconds: 1.0 });
        }
        let scene = mimesis::scene::Scene {
            format_version: 1,
            name: format!("{n} random skills"),
            description: String::new(),
            seed: 1,
            parameters: Default::default(),
            demonstration: None,
            demonstrations: Skills(names.iter().cloned().zip(pool.iter().cloned()).collect()),
            phases,
        };
        let mut app = build_app(&scene, "capacity.ron", &[]).unwrap();
        let total = plan_ticks(&app);
        run_plan(&mut app, total + 10, |_| {});
        let (m, _) = measure(&mut app, "capacity", 1);
        let m = serde_json::to_value(&m).unwrap();
        let kept = names
            .iter()
            .filter(|k| meets_bar(&m["skills"][k.as_str()]))
            .count();
        let cues = m["recognition"].as_array().unwrap();
        let recognised = cues
            .iter()
            .filter(|c| c["recognised"] == c["shown"])
            .count();
        let completed = cues
            .iter()
            .filter(|c| c["recognised"] == c["shown"] && meets_bar(&c["completion"]))
            .count();
        let units = m["cerebellum_units"].as_u64().unwrap();
        let nodes = m["pm_nodes"].as_u64().unwrap();
        println!(
            "{n:>3} skills: {kept:>3} kept, {recognised:>3} recognised, {completed:>3} completed; {units} cerebellar units, {nodes} PM nodes"
        );
        rows.push((n, kept, recognised, completed));
    }
    for &(n, kept, recognised, _) in &rows {
        if n <= 8 {
            assert_eq!((kept, recognised), (n, n), "{rows:?}");
        }
    }
}
