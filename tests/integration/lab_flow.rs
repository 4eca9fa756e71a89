//! The lab's user story through its commands (what the panels send), headless: watch sequence 1 being
//! learned, change ε, reproduce, save the network, start afresh, load it, reproduce again; errors are
//! reported, not fatal.

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use mimesis::brain::drive::{Drive, Phase};
use mimesis::control::{ControlPlugin, ControlStatus, SimCommand};
use mimesis::experiment::recorder::{Recorder, RecorderPlugin};
use mimesis::experiment::run::{
    build_app, ensure_ready, learned_cerebellum, series, single_threaded,
};
use mimesis::params::Params;
use mimesis::scene::Scene;

use crate::common::{repo, scratch_dir};

fn lab_like(scene: &Scene) -> App {
    let mut app = build_app(scene, "sequence1.ron", &[]).unwrap();
    app.add_plugins(ControlPlugin);
    single_threaded(&mut app);
    ensure_ready(&mut app);
    let _ = RecorderPlugin;
    app.world_mut().resource_mut::<Drive>().request = None; // the user drives
    app.insert_resource(TimeUpdateStrategy::FixedTimesteps(1));
    app.update();
    app.insert_resource(TimeUpdateStrategy::FixedTimesteps(20));
    app
}

fn send(app: &mut App, c: SimCommand) {
    app.world_mut().write_message(c);
    app.update();
}

fn run_until_idle(app: &mut App) {
    for _ in 0..2000 {
        app.update();
        if app.world().resource::<Drive>().phase == Phase::Idle {
            return;
        }
    }
    panic!("never idle");
}

fn reproduced_steps(app: &App) -> usize {
    let r = app.world().resource::<Recorder>();
    let s = series(&r.reproduction.done);
    let change = mimesis::experiment::metrics::ONSET_CHANGE_DEG.to_radians();
    mimesis::experiment::metrics::onsets(&s.pattern, &s.angles, change).len()
}

#[test]
fn observe_tune_reproduce_save_reopen_load_reproduce() {
    let dir = scratch_dir("lab-flow");
    let scene = Scene::load(&repo().join("scenes/sequence1.ron")).unwrap();
    let mut app = lab_like(&scene);
    send(&mut app, SimCommand::Reproduce { cycles: 1 });
    assert!(
        app.world()
            .resource::<ControlStatus>()
            .log
            .back()
            .unwrap()
            .error,
        "nothing to reproduce yet"
    );
    send(&mut app, SimCommand::Observe { repetitions: 3 });
    assert_eq!(app.world().resource::<Drive>().phase, Phase::Observe);
    run_until_idle(&mut app);
    // at least a unit per step (a step's approach is learned as a few segments)
    let units = learned_cerebellum(&mut app).1;
    assert!(units >= 5, "{units} cerebellar units");
    send(
        &mut app,
        SimCommand::SetParameter {
            name: "epsilon".into(),
            value: 0.05,
        },
    );
    assert_eq!(app.world().resource::<Params>().epsilon, 0.05);
    send(
        &mut app,
        SimCommand::SetParameter {
            name: "epsilon".into(),
            value: -1.0,
        },
    );
    assert_eq!(
        app.world().resource::<Params>().epsilon,
        0.05,
        "an out-of-range value is refused"
    );
    send(&mut app, SimCommand::Reproduce { cycles: 1 });
    run_until_idle(&mut app);
    assert_eq!(reproduced_steps(&app), 5);
    let path = dir.join("net.ron");
    send(&mut app, SimCommand::SaveNetwork(path.clone()));
    assert!(
        path.exists(),
        "{:?}",
        app.world().resource::<ControlStatus>().log
    );

    // "quit, reopen": a new app
    let mut app = lab_like(&scene);
    send(&mut app, SimCommand::LoadNetwork(dir.join("missing.ron")));
    assert!(
        app.world()
            .resource::<ControlStatus>()
            .log
            .back()
            .unwrap()
            .error,
        "a missing file is an error in the UI"
    );
    send(&mut app, SimCommand::LoadNetwork(path));
    assert_eq!(
        learned_cerebellum(&mut app).1,
        units,
        "the saved units come back"
    );
    assert_eq!(
        app.world().resource::<Params>().epsilon,
        0.05,
        "the saved parameters come back"
    );
    send(&mut app, SimCommand::Reproduce { cycles: 1 });
    run_until_idle(&mut app);
    assert_eq!(
        reproduced_steps(&app),
        5,
        "reproduced from the loaded network without observing"
    );

    // forget: back to innate, nothing to reproduce
    send(&mut app, SimCommand::Forget);
    assert_eq!(learned_cerebellum(&mut app).1, 0);
    // open another scene
    send(
        &mut app,
        SimCommand::OpenScene(repo().join("scenes/sequence3.ron")),
    );
    assert_eq!(
        app.world()
            .resource::<mimesis::experiment::stage::CurrentScene>()
            .scene
            .seed,
        3
    );
    send(&mut app, SimCommand::OpenScene(dir.join("nope.ron")));
    assert!(
        app.world()
            .resource::<ControlStatus>()
            .log
            .back()
            .unwrap()
            .error
    );
    run_until_idle(&mut app);
    assert!(
        learned_cerebellum(&mut app).1 >= 5,
        "sequence 3 learned after opening it"
    );
}

#[test]
fn pause_and_single_steps_run_exact_ticks() {
    let scene = Scene::load(&repo().join("scenes/sequence1.ron")).unwrap();
    let mut app = lab_like(&scene);
    send(&mut app, SimCommand::SetPaused(true));
    let t0 = app.world().resource::<mimesis::schedule::SimClock>().tick;
    for _ in 0..5 {
        app.update();
    }
    assert_eq!(
        app.world().resource::<mimesis::schedule::SimClock>().tick,
        t0,
        "paused"
    );
    send(&mut app, SimCommand::StepTicks(7));
    for _ in 0..3 {
        app.update();
    }
    assert_eq!(
        app.world().resource::<mimesis::schedule::SimClock>().tick,
        t0 + 7
    );
    send(&mut app, SimCommand::Observe { repetitions: 1 });
    send(&mut app, SimCommand::StepDemonstrationSteps(1));
    for _ in 0..10 {
        app.update();
    }
    // the first demonstrated step starts 0.5 s into the repetition
    let drive = app.world().resource::<Drive>().clone();
    let clock = *app.world().resource::<mimesis::schedule::SimClock>();
    assert_eq!(
        drive.elapsed(&clock),
        50,
        "stopped on the step's onset tick"
    );
}
