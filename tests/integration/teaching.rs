//! Teaching a new movement through the commands the Teach panel sends, headless: pose the imitatee by
//! sliders and by IK drags, keep four keyframes, undo and redo, teach, reproduce, compare; save the
//! lesson as a scene and run it; record live and turn the recording into keyframes; bad commands
//! are refused on the status line.

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use mimesis::body::{Avatar, Avatars, BodyModel, JointState};
use mimesis::control::{ControlPlugin, ControlStatus, SimCommand};
use mimesis::experiment::run::{build_app, ensure_ready, single_threaded};
use mimesis::experiment::teaching::judge::Judgement;
use mimesis::experiment::teaching::{Source, TeachCommand, Teaching};
use mimesis::plan::{Drive, Phase};
use mimesis::scene::Scene;
use nalgebra::Vector3;

use crate::common::{mimesis_ok, repo, scratch_dir};

fn lab_like() -> App {
    let scene = Scene::load(&repo().join("scenes/sequence1.ron")).unwrap();
    let mut app = build_app(&scene, "scenes/sequence1.ron", &[]).unwrap();
    app.add_plugins(ControlPlugin);
    single_threaded(&mut app);
    ensure_ready(&mut app);
    app.world_mut().resource_mut::<Drive>().request = None; // the teacher drives
    app.insert_resource(TimeUpdateStrategy::FixedTimesteps(1));
    app.update();
    app.insert_resource(TimeUpdateStrategy::FixedTimesteps(10));
    app
}

fn teach(app: &mut App, c: TeachCommand) {
    app.world_mut().write_message(SimCommand::Teach(c));
    app.update();
}

/// Run `ticks` more ticks (in updates of 10).
fn wait(app: &mut App, ticks: u64) {
    for _ in 0..ticks / 10 {
        app.update();
    }
}

fn run_until_idle(app: &mut App) {
    for _ in 0..5000 {
        app.update();
        if app.world().resource::<Drive>().phase == Phase::Idle
            && app.world().resource::<Drive>().request.is_none()
        {
            return;
        }
    }
    panic!("never idle");
}

fn last_status(app: &App) -> (bool, String) {
    let s = app.world().resource::<ControlStatus>();
    s.log
        .back()
        .map(|l| (l.error, l.text.clone()))
        .unwrap_or_default()
}

/// The imitatee's joint angles now.
fn imitatee_angles(app: &mut App) -> Vec<f64> {
    let world = app.world_mut();
    let sk = world.resource::<BodyModel>().skeleton.clone();
    let a = world.resource::<Avatars>().imitatee;
    let segs = world.get::<Avatar>(a).unwrap().segments.clone();
    let mut q = vec![0.0; sk.dof_count()];
    for (s, seg) in sk.segments.iter().enumerate() {
        let j = world.get::<JointState>(segs[s]).unwrap();
        for (slot, &d) in seg.dofs.iter().enumerate() {
            q[d] = j.angle[slot];
        }
    }
    q
}

fn dof(app: &App, name: &str) -> usize {
    app.world()
        .resource::<BodyModel>()
        .skeleton
        .dof_index(name)
        .unwrap()
}

/// A right-hand position the chain can reach (the hand of a pose), and that pose's angles.
fn reachable_hand(app: &mut App) -> (Vector3<f64>, Vec<f64>) {
    let world = app.world_mut();
    let a = world.resource::<Avatars>().imitatee;
    let placement = world.get::<Avatar>(a).unwrap().placement;
    let sk = &world.resource::<BodyModel>().skeleton;
    let mut goal = vec![0.0; sk.dof_count()];
    goal[sk.dof_index("right_shoulder.flexion").unwrap()] = 70f64.to_radians();
    goal[sk.dof_index("right_elbow.flexion").unwrap()] = 60f64.to_radians();
    let hand = mimesis::body::ik::handle_for(sk, sk.segment_index("right_wrist").unwrap()).unwrap();
    (
        mimesis::body::ik::handle_position(sk, &placement, &goal, &hand),
        goal,
    )
}

fn hand_now(app: &mut App, pose: &[f64]) -> Vector3<f64> {
    let world = app.world_mut();
    let a = world.resource::<Avatars>().imitatee;
    let placement = world.get::<Avatar>(a).unwrap().placement;
    let sk = &world.resource::<BodyModel>().skeleton;
    let hand = mimesis::body::ik::handle_for(sk, sk.segment_index("right_wrist").unwrap()).unwrap();
    mimesis::body::ik::handle_position(sk, &placement, pose, &hand)
}

/// Four keyframes: left arm out, elbow bent, the right hand dragged forward, back to rest.
fn build_four_keyframes(app: &mut App) {
    teach(
        app,
        TeachCommand::SetAngle {
            dof: "left_shoulder.abduction".into(),
            degrees: 80.0,
        },
    );
    wait(app, 100);
    let q = imitatee_angles(app)[dof(app, "left_shoulder.abduction")].to_degrees();
    assert!(
        (q - 80.0).abs() < 5.0,
        "the imitatee holds the pose through its spinal cord: {q}°"
    );
    assert_eq!(app.world().resource::<Drive>().phase, Phase::Pose);
    teach(
        app,
        TeachCommand::AddKeyframe {
            at: Some(0.5),
            label: "arm out".into(),
        },
    );
    // a slider dragged through many values is one edit
    for deg in [20.0, 45.0, 70.0, 90.0] {
        teach(
            app,
            TeachCommand::SetAngle {
                dof: "left_elbow.flexion".into(),
                degrees: deg,
            },
        );
    }
    teach(
        app,
        TeachCommand::AddKeyframe {
            at: Some(1.5),
            label: "bend".into(),
        },
    );
    let (target, _) = reachable_hand(app);
    teach(
        app,
        TeachCommand::Drag {
            segment: "right_wrist".into(),
            target: [target.x, target.y, target.z],
        },
    );
    let pose = app.world().resource::<Teaching>().pose.clone();
    let solved = hand_now(app, &pose);
    assert!(
        (solved - target).norm() < 0.01,
        "IK: {:.3} m from a reachable target ({:?})",
        (solved - target).norm(),
        last_status(app)
    );
    wait(app, 100);
    let body = imitatee_angles(app);
    let settled = hand_now(app, &body);
    assert!(
        (settled - target).norm() < 0.02,
        "the body, settled after 1 s: {:.3} m",
        (settled - target).norm()
    );
    teach(
        app,
        TeachCommand::AddKeyframe {
            at: Some(2.5),
            label: "reach".into(),
        },
    );
    teach(app, TeachCommand::Rest(None));
    teach(
        app,
        TeachCommand::AddKeyframe {
            at: Some(3.5),
            label: "rest".into(),
        },
    );
    assert_eq!(app.world().resource::<Teaching>().lesson.keyframes.len(), 4);
}

/// Teach the lesson as `skill` (three repetitions), then reproduce it once.
fn teach_and_reproduce(app: &mut App, skill: &str) {
    teach(
        app,
        TeachCommand::Teach {
            skill: skill.into(),
            repetitions: 3,
        },
    );
    run_until_idle(app);
    app.world_mut().write_message(SimCommand::RecallSkill {
        skill: skill.into(),
        cycles: 1,
    });
    app.update();
    run_until_idle(app);
}

#[test]
fn a_four_keyframe_lesson_is_posed_taught_reproduced_compared_and_saved_as_a_scene() {
    let dir = scratch_dir("teaching");
    let mut app = lab_like();
    build_four_keyframes(&mut app);

    // undo and redo restore exactly
    let before = app.world().resource::<Teaching>().clone();
    for _ in 0..3 {
        teach(&mut app, TeachCommand::Undo);
    }
    {
        let t = app.world().resource::<Teaching>();
        assert_eq!(
            t.lesson.keyframes.len(),
            2,
            "rest, keyframe 3 and the drag undone"
        );
        assert!(
            t.pose[dof(&app, "left_elbow.flexion")] > 1.5,
            "the pose of before the drag"
        );
    }
    for _ in 0..3 {
        teach(&mut app, TeachCommand::Redo);
    }
    {
        let t = app.world().resource::<Teaching>();
        assert_eq!(t.lesson, before.lesson);
        assert_eq!(t.pose, before.pose);
    }
    let program = before
        .lesson
        .program(&app.world().resource::<BodyModel>().skeleton)
        .unwrap();
    assert_eq!(
        program.steps[1].targets.keys().collect::<Vec<_>>(),
        ["left_elbow.flexion"],
        "targets accumulate: only what changed"
    );

    teach_and_reproduce(&mut app, "wave");
    let (skill, m, _) = app
        .world()
        .resource::<Judgement>()
        .last
        .clone()
        .expect("the reproduction is judged");
    assert_eq!(skill, "wave");
    assert_eq!(m.steps_demonstrated, 4, "{m:?}");
    assert_eq!(m.steps_reproduced, 4);
    assert_eq!(m.order_correct, 1.0);
    assert!(m.onset_timing_error.unwrap() <= 0.10, "{m:?}");
    assert!(m.posture_rmse_deg.unwrap() <= 10.0, "{m:?}");

    // the lab exports the motion it measured
    let exported = dir.join("exported");
    app.world_mut()
        .write_message(SimCommand::ExportMotion(exported.clone()));
    app.update();
    let (error, text) = last_status(&app);
    assert!(!error && text.contains("reproduction.bvh"), "{text}");

    // the lesson as a scene: `mimesis run` gives what the lab showed
    let scene = dir.join("wave.ron");
    teach(&mut app, TeachCommand::SaveScene(scene.clone()));
    assert!(!last_status(&app).0, "{:?}", last_status(&app));
    assert!(!app.world().resource::<Teaching>().unsaved);
    let run_dir = dir.join("run");
    let out = mimesis_ok(
        &[
            "run",
            scene.to_str().unwrap(),
            "--out",
            run_dir.to_str().unwrap(),
        ],
        &repo(),
    );
    for file in ["demonstration.bvh", "reproduction.bvh"] {
        assert!(
            std::fs::read(exported.join(file)).unwrap()
                == std::fs::read(run_dir.join(file)).unwrap(),
            "{file}: the lab's export and the run's differ"
        );
    }
    assert!(exported.join("imitation.gif").is_file());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["steps_reproduced"], m.steps_reproduced);
    assert_eq!(v["order_correct"].as_f64(), Some(m.order_correct));
    for (key, ours) in [
        ("onset_timing_error", m.onset_timing_error),
        ("posture_rmse_deg", m.posture_rmse_deg),
        ("motor_correlation", m.motor_correlation),
        ("trajectory_rmse_deg", m.trajectory_rmse_deg),
    ] {
        let theirs = v[key].as_f64().unwrap();
        assert!(
            (theirs - ours.unwrap()).abs() < 1e-9,
            "{key}: run {theirs} vs lab {ours:?}"
        );
    }
}

#[test]
fn a_live_recording_is_taught_and_becomes_keyframes() {
    let mut app = lab_like();
    teach(&mut app, TeachCommand::Record(true));
    wait(&mut app, 50);
    teach(
        &mut app,
        TeachCommand::SetAngle {
            dof: "right_elbow.flexion".into(),
            degrees: 100.0,
        },
    );
    wait(&mut app, 150);
    teach(
        &mut app,
        TeachCommand::SetAngle {
            dof: "right_elbow.flexion".into(),
            degrees: 0.0,
        },
    );
    wait(&mut app, 150);
    teach(&mut app, TeachCommand::Record(false));
    let t = app.world().resource::<Teaching>().clone();
    assert_eq!(t.source, Source::Recording);
    assert!(
        (3.4..4.0).contains(&t.take.seconds()),
        "{}",
        t.take.seconds()
    );
    // taught as a recording of joint angles
    teach(
        &mut app,
        TeachCommand::Teach {
            skill: "elbow".into(),
            repetitions: 2,
        },
    );
    let (err, text) = last_status(&app);
    assert!(!err, "{text}");
    run_until_idle(&mut app);
    let demos = app
        .world()
        .resource::<mimesis::demonstration::Demonstrations>();
    let (_, d) = demos.skills.iter().find(|(n, _)| n == "elbow").unwrap();
    assert!(d.playback.is_some(), "played like an imported recording");
    // and as keyframes at its steps
    teach(&mut app, TeachCommand::RecordingToKeyframes);
    let t = app.world().resource::<Teaching>();
    let e = dof(&app, "right_elbow.flexion");
    assert_eq!(
        t.lesson.keyframes.len(),
        2,
        "{:?}",
        t.lesson.keyframes.iter().map(|k| k.at).collect::<Vec<_>>()
    );
    assert!(
        (t.lesson.keyframes[0].pose[e].to_degrees() - 100.0).abs() < 8.0,
        "{}",
        t.lesson.keyframes[0].pose[e].to_degrees()
    );
    assert!(t.lesson.keyframes[1].pose[e].to_degrees().abs() < 8.0);
    assert_eq!(t.source, Source::Keyframes);
}

#[test]
fn bad_teaching_commands_are_refused_and_keep_the_work() {
    let mut app = lab_like();
    teach(
        &mut app,
        TeachCommand::SetAngle {
            dof: "left_elbow.flexion".into(),
            degrees: 500.0,
        },
    );
    let q = app.world().resource::<Teaching>().pose[dof(&app, "left_elbow.flexion")];
    assert!(
        (q.to_degrees() - 150.0).abs() < 1e-9,
        "clamped to the range"
    );
    teach(
        &mut app,
        TeachCommand::AddKeyframe {
            at: Some(1.0),
            label: String::new(),
        },
    );
    let kept = app.world().resource::<Teaching>().lesson.clone();
    for (bad, says) in [
        (
            TeachCommand::SetAngle {
                dof: "left_tail.wag".into(),
                degrees: 1.0,
            },
            "unknown DOF",
        ),
        (
            TeachCommand::TogglePrimitive("fly".into()),
            "unknown primitive",
        ),
        (
            TeachCommand::AddKeyframe {
                at: Some(1.0),
                label: String::new(),
            },
            "already a keyframe",
        ),
        (
            TeachCommand::AddKeyframe {
                at: Some(f64::NAN),
                label: String::new(),
            },
            "keyframe",
        ),
        (TeachCommand::DeleteKeyframe(7), "no keyframe"),
        (
            TeachCommand::SetRepetition(Some(0.5)),
            "longer than the last keyframe",
        ),
        (
            TeachCommand::Drag {
                segment: "pelvis".into(),
                target: [0.0, 1.0, 0.0],
            },
            "supported",
        ),
        (
            TeachCommand::Teach {
                skill: "x".into(),
                repetitions: 0,
            },
            "repetitions",
        ),
        (TeachCommand::RecordingToKeyframes, "nothing moved"),
        (
            TeachCommand::SaveScene("/proc/no/such/place/x.ron".into()),
            "x.ron",
        ),
    ] {
        teach(&mut app, bad.clone());
        let (err, text) = last_status(&app);
        assert!(err && text.contains(says), "{bad:?}: {text}");
        assert_eq!(app.world().resource::<Teaching>().lesson, kept, "{bad:?}");
    }
    // an unreachable drag ends as close as the arm allows, finite
    teach(
        &mut app,
        TeachCommand::Drag {
            segment: "left_wrist".into(),
            target: [5.0, 5.0, 5.0],
        },
    );
    assert!(
        app.world()
            .resource::<Teaching>()
            .pose
            .iter()
            .all(|q| q.is_finite())
    );
}

/// The lab's app on the scene at `path`, logging its session as the lab does.
fn logged_lab(path: &std::path::Path) -> (Scene, App) {
    use mimesis::control::session::SessionLog;
    let scene = Scene::load(path).unwrap();
    let mut app = build_app(&scene, path.to_str().unwrap(), &[]).unwrap();
    app.add_plugins(ControlPlugin);
    app.insert_resource(SessionLog::starting(
        path,
        std::fs::read_to_string(path).unwrap(),
    ));
    single_threaded(&mut app);
    ensure_ready(&mut app);
    (scene, app)
}

/// The lab's log of a teaching session replays headless to the same metrics and traces.
#[test]
fn a_session_replays_to_the_same_metrics_and_traces() {
    use mimesis::experiment::run::{attach_streams, write_outputs};
    let dir = scratch_dir("teaching-session");
    let scene_path = repo().join("scenes/sequence1.ron");
    let (scene, mut app) = logged_lab(&scene_path);
    attach_streams(&mut app, &dir.join("lab"), "lab").unwrap();
    app.insert_resource(TimeUpdateStrategy::FixedTimesteps(10));
    // the plan starts; the teacher stops it a little later and teaches
    wait(&mut app, 200);
    app.world_mut().write_message(SimCommand::Stop);
    app.update();
    build_four_keyframes(&mut app);
    teach_and_reproduce(&mut app, "wave");
    let session = dir.join("session.ron");
    app.insert_resource(TimeUpdateStrategy::FixedTimesteps(0));
    app.world_mut()
        .write_message(SimCommand::SaveSession(session.clone()));
    app.update();
    assert!(!last_status(&app).0, "{:?}", last_status(&app));
    let lab = write_outputs(&mut app, "sequence1", &scene, Some(&dir.join("lab")), None).unwrap();
    mimesis_ok(
        &[
            "run",
            "--session",
            session.to_str().unwrap(),
            "--out",
            dir.join("replay").to_str().unwrap(),
        ],
        &repo(),
    );
    let strip = |text: &str| -> Vec<String> {
        text.lines()
            .filter(|l| {
                !l.starts_with('#') && !l.contains("\"version\"") && !l.contains("git_commit")
            })
            .map(str::to_string)
            .collect()
    };
    let replay = std::fs::read_to_string(dir.join("replay/metrics.json")).unwrap();
    assert_eq!(strip(&lab), strip(&replay), "metrics");
    let m: serde_json::Value = serde_json::from_str(&replay).unwrap();
    assert_eq!(m["skills"]["wave"]["steps_reproduced"], 4, "{m}");
    for trace in ["joints.csv", "motor_neurons.csv"] {
        let a = std::fs::read_to_string(dir.join("lab").join(trace)).unwrap();
        let b = std::fs::read_to_string(dir.join("replay").join(trace)).unwrap();
        let (a, b) = (strip(&a), strip(&b));
        assert!(a.len() > 1000, "{trace}: {} rows", a.len());
        assert_eq!(a.len(), b.len(), "{trace}: rows");
        assert!(a == b, "{trace} differs");
    }
    // an edited session is refused with its place
    let text = std::fs::read_to_string(&session).unwrap();
    let edited = dir.join("edited.ron");
    let at = text.rfind("left_elbow.flexion").unwrap();
    let bad = format!(
        "{}left_elbow.flexiom{}",
        &text[..at],
        &text[at + "left_elbow.flexion".len()..]
    );
    std::fs::write(&edited, bad).unwrap();
    let out = crate::common::mimesis(&["run", "--session", edited.to_str().unwrap()], &repo());
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("edited.ron:") && err.contains("(commands[") && err.contains("unknown DOF"),
        "{err}"
    );
}

/// A session that opens another scene mid-way (its clock restarts, the session's ticks do not)
/// replays to the same metrics, the opened scene's name included.
#[test]
fn a_session_that_opens_a_scene_replays_to_the_same_metrics() {
    use mimesis::experiment::run::write_outputs;
    let dir = scratch_dir("teaching-session-open");
    let first = repo().join("scenes/sequence1.ron");
    let second = repo().join("scenes/sequence3.ron");
    let (_, mut app) = logged_lab(&first);
    app.insert_resource(TimeUpdateStrategy::FixedTimesteps(10));
    wait(&mut app, 300);
    app.world_mut()
        .write_message(SimCommand::OpenScene(second.clone()));
    app.update();
    for _ in 0..5000 {
        app.update();
        if app.world().resource::<Drive>().finished {
            break;
        }
    }
    assert!(
        app.world().resource::<Drive>().finished,
        "sequence 3's plan ran"
    );
    let session = dir.join("session.ron");
    app.insert_resource(TimeUpdateStrategy::FixedTimesteps(0));
    app.world_mut()
        .write_message(SimCommand::SaveSession(session.clone()));
    app.update();
    assert!(!last_status(&app).0, "{:?}", last_status(&app));
    let current = app
        .world()
        .resource::<mimesis::experiment::stage::CurrentScene>()
        .scene
        .clone();
    let lab = write_outputs(&mut app, "sequence3", &current, None, None).unwrap();
    let out = mimesis_ok(&["run", "--session", session.to_str().unwrap()], &repo());
    let replay = String::from_utf8_lossy(&out.stdout).to_string();
    let strip = |t: &str| -> Vec<String> {
        t.lines()
            .filter(|l| !l.contains("\"version\"") && !l.contains("git_commit"))
            .map(str::to_string)
            .collect()
    };
    assert_eq!(strip(&lab), strip(&replay));
    let m: serde_json::Value = serde_json::from_str(&replay).unwrap();
    assert_eq!(m["scene"], "sequence3");
    assert_eq!(m["all_criteria_met"], true, "{m}");
}
