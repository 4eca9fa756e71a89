//! The avatars' bodies in a headless app: gravity, muscle equilibria, stiffness, limits, determinism.

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use mimesis::body::muscles::activations_for;
use mimesis::body::{Avatar, Avatars, BodyModel, BodyPlugin, JointState, MotorNeurons, Role};
use mimesis::params::Params;
use mimesis::schedule::{TICK, TickSchedulePlugin};

pub fn body_app() -> App {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .add_plugins((TickSchedulePlugin, BodyPlugin))
        .insert_resource(TimeUpdateStrategy::ManualDuration(TICK));
    mimesis::body::spawn_avatars(app.world_mut());
    app.update();
    app
}

fn segment_of(app: &App, role: Role, dof: &str) -> (Entity, usize) {
    let model = app.world().resource::<BodyModel>();
    let d = model.skeleton.dof_index(dof).unwrap();
    let dof = &model.skeleton.dofs[d];
    let avatar = app.world().resource::<Avatars>().get(role);
    let seg = app.world().get::<Avatar>(avatar).unwrap().segments[dof.segment];
    (seg, dof.slot)
}

fn angle(app: &App, role: Role, dof: &str) -> f64 {
    let (e, slot) = segment_of(app, role, dof);
    app.world().get::<JointState>(e).unwrap().angle[slot]
}

fn set_angle(app: &mut App, role: Role, dof: &str, value: f64) {
    let (e, slot) = segment_of(app, role, dof);
    app.world_mut().get_mut::<JointState>(e).unwrap().angle[slot] = value;
}

fn command(app: &mut App, role: Role, dof: &str, flexor: f64, extensor: f64) {
    let (e, slot) = segment_of(app, role, dof);
    let mut mn = app.world_mut().get_mut::<MotorNeurons>(e).unwrap();
    mn.flexor[slot] = flexor;
    mn.extensor[slot] = extensor;
}

/// (F, E) with total `tone` whose equilibrium is `target_deg`.
fn command_for(app: &App, dof: &str, target_deg: f64, tone: f64) -> (f64, f64) {
    let model = app.world().resource::<BodyModel>();
    let d = model.skeleton.dof_index(dof).unwrap();
    let p = app.world().resource::<Params>().muscles();
    activations_for(&model.scales[d], &p, target_deg.to_radians(), tone)
}

/// Command every DOF of an avatar to hold the rest posture (balanced tone 0.6).
fn hold_rest(app: &mut App, role: Role) {
    let model = app.world().resource::<BodyModel>().clone();
    for dof in &model.skeleton.dofs {
        command(app, role, &dof.name, 0.3, 0.3);
    }
}

fn run(app: &mut App, seconds: f64) {
    for _ in 0..(seconds / 0.01).round() as usize {
        app.update();
    }
}

const SHOULDER: &str = "left_shoulder.flexion";

#[test]
fn two_avatars_of_65_dof_side_by_side() {
    let mut app = body_app();
    let avatars = *app.world().resource::<Avatars>();
    let mut q = app.world_mut().query::<&Avatar>();
    let list: Vec<&Avatar> = q.iter(app.world()).collect();
    assert_eq!(list.len(), 2);
    for a in list {
        assert_eq!(a.segments.len(), 44);
    }
    let x = |e: Entity| app.world().get::<Avatar>(e).unwrap().placement.origin.x;
    assert!(x(avatars.imitatee) < 0.0 && x(avatars.imitator) > 0.0);
    // the hierarchy: a finger's parent chain reaches the avatar root
    let (finger, _) = segment_of(&app, Role::Imitator, "left_index_3.flexion");
    let mut e = finger;
    let mut depth = 0;
    while let Some(parent) = app.world().get::<ChildOf>(e) {
        e = parent.parent();
        depth += 1;
    }
    assert_eq!(e, avatars.imitator);
    assert_eq!(
        depth, 8,
        "index_3 → index_2 → index_1 → wrist → elbow → shoulder → waist → pelvis → root"
    );
}

#[test]
fn a_raised_arm_with_no_command_falls_and_settles() {
    let mut app = body_app();
    // the rest of the body holds its posture; the left shoulder gets no command at all
    hold_rest(&mut app, Role::Imitatee);
    for dof in [
        "left_shoulder.flexion",
        "left_shoulder.rotation",
        "left_shoulder.abduction",
    ] {
        command(&mut app, Role::Imitatee, dof, 0.0, 0.0);
    }
    set_angle(&mut app, Role::Imitatee, SHOULDER, 90f64.to_radians());
    run(&mut app, 0.3);
    let early = angle(&app, Role::Imitatee, SHOULDER).to_degrees();
    assert!(early < 60.0, "falling: {early}°");
    run(&mut app, 6.0);
    let a = angle(&app, Role::Imitatee, SHOULDER).to_degrees();
    run(&mut app, 0.5);
    let b = angle(&app, Role::Imitatee, SHOULDER).to_degrees();
    assert!(a.abs() < 3.0, "hangs near vertical: {a}°");
    assert!((a - b).abs() < 0.2, "settled: {a}° → {b}°");
}

#[test]
fn a_held_command_reaches_a_monotone_repeatable_equilibrium_within_a_second() {
    let mut finals = Vec::new();
    for target in [-30.0, 0.0, 45.0, 90.0, 135.0] {
        let mut app = body_app();
        hold_rest(&mut app, Role::Imitatee);
        let (f, e) = command_for(&app, SHOULDER, target, 0.6);
        command(&mut app, Role::Imitatee, SHOULDER, f, e);
        run(&mut app, 1.0);
        let at_one_second = angle(&app, Role::Imitatee, SHOULDER).to_degrees();
        run(&mut app, 1.0);
        let settled = angle(&app, Role::Imitatee, SHOULDER).to_degrees();
        assert!(
            (at_one_second - settled).abs() < 1.0,
            "target {target}: {at_one_second} at 1 s vs {settled}"
        );
        // gravity sags the arm a little below its equilibrium, never more than a few degrees
        assert!(
            (settled - target).abs() < 3.0,
            "target {target}° reached {settled}°"
        );
        finals.push(settled);
        // repeatable: same command, same posture, bit for bit
        let mut again = body_app();
        hold_rest(&mut again, Role::Imitatee);
        command(&mut again, Role::Imitatee, SHOULDER, f, e);
        run(&mut again, 2.0);
        assert_eq!(
            angle(&again, Role::Imitatee, SHOULDER).to_bits(),
            angle(&app, Role::Imitatee, SHOULDER).to_bits()
        );
    }
    assert!(
        finals.windows(2).all(|w| w[0] < w[1]),
        "monotone in the balance: {finals:?}"
    );
}

#[test]
fn co_contraction_stiffens_without_moving_the_equilibrium() {
    let sag = |tone: f64, gravity: f64| {
        let mut app = body_app();
        hold_rest(&mut app, Role::Imitatee);
        app.world_mut().resource_mut::<Params>().gravity = gravity;
        let (f, e) = command_for(&app, SHOULDER, 90.0, tone);
        command(&mut app, Role::Imitatee, SHOULDER, f, e);
        run(&mut app, 2.0);
        90.0 - angle(&app, Role::Imitatee, SHOULDER).to_degrees()
    };
    // without gravity the equilibrium does not depend on the co-contraction
    assert!(sag(0.3, 0.0).abs() < 1e-6 && sag(1.0, 0.0).abs() < 1e-6);
    // with gravity the stiffer joint sags less
    let soft = sag(0.3, 9.81);
    let stiff = sag(0.9, 9.81);
    assert!(soft > 0.0 && stiff > 0.0);
    assert!(
        stiff < soft / 2.5,
        "sag {soft}° at tone 0.3, {stiff}° at 0.9"
    );
}

#[test]
fn joint_limits_hold() {
    let mut app = body_app();
    hold_rest(&mut app, Role::Imitator);
    // the equilibria of these commands lie beyond the stops: the elbow at 0° (full extension), the hip at
    // −30° (its extension limit)
    let elbow = "right_elbow.flexion";
    let hip = "left_hip.flexion";
    command(&mut app, Role::Imitator, elbow, 0.0, 1.0);
    command(&mut app, Role::Imitator, hip, 0.0, 1.0);
    let model = app.world().resource::<BodyModel>().clone();
    let hip_min = model.skeleton.dofs[model.skeleton.dof_index(hip).unwrap()].min;
    for _ in 0..200 {
        app.update();
        assert!(angle(&app, Role::Imitator, elbow) >= 0.0);
        assert!(angle(&app, Role::Imitator, hip) >= hip_min);
    }
    assert_eq!(angle(&app, Role::Imitator, elbow), 0.0);
    assert_eq!(angle(&app, Role::Imitator, hip), hip_min);
}

#[test]
fn the_same_commands_give_a_bit_identical_trajectory() {
    let trajectory = || {
        let mut app = body_app();
        let mut out = Vec::new();
        for k in 0..150 {
            let (f, e) = if k < 50 { (0.5, 0.1) } else { (0.2, 0.4) };
            for dof in [
                SHOULDER,
                "left_wrist.pronation",
                "left_index_2.flexion",
                "waist.rotation",
            ] {
                command(&mut app, Role::Imitator, dof, f, e);
            }
            app.update();
            out.push(angle(&app, Role::Imitator, SHOULDER).to_bits());
            out.push(angle(&app, Role::Imitator, "left_index_2.flexion").to_bits());
        }
        out
    };
    assert_eq!(trajectory(), trajectory());
}

/// An avatar's angles and velocities in DOF order, and its muscles' drives.
fn body_state(app: &App, role: Role) -> (Vec<f64>, Vec<f64>, Vec<mimesis::body::muscles::Drive>) {
    let model = app.world().resource::<BodyModel>();
    let avatar = app
        .world()
        .get::<Avatar>(app.world().resource::<Avatars>().get(role))
        .unwrap();
    let n = model.skeleton.dof_count();
    let (mut q, mut w, mut drives) = (vec![0.0; n], vec![0.0; n], vec![Default::default(); n]);
    for (s, seg) in model.skeleton.segments.iter().enumerate() {
        let e = avatar.segments[s];
        let j = app.world().get::<JointState>(e).unwrap();
        let m = app.world().get::<mimesis::body::MuscleDrives>(e).unwrap();
        for (slot, &d) in seg.dofs.iter().enumerate() {
            (q[d], w[d], drives[d]) = (j.angle[slot], j.velocity[slot], m.0[slot]);
        }
    }
    (q, w, drives)
}

fn at_rest(app: &App, role: Role) -> bool {
    let e = app.world().resource::<Avatars>().get(role);
    app.world()
        .get::<mimesis::body::Stillness>(e)
        .unwrap()
        .at_rest()
}

#[test]
fn a_body_at_rest_is_left_alone_until_something_moves_it() {
    let mut app = body_app();
    hold_rest(&mut app, Role::Imitator);
    run(&mut app, 0.5);
    assert!(
        !at_rest(&app, Role::Imitator),
        "still settling after half a second"
    );
    run(&mut app, 30.0);
    assert!(at_rest(&app, Role::Imitator), "settled after half a minute");
    let (q, w, drives) = body_state(&app, Role::Imitator);
    run(&mut app, 1.0);
    assert_eq!(body_state(&app, Role::Imitator).0, q, "left where it was");

    // the dynamics, had they gone on, would have kept it there: ten seconds of the kernel from the
    // frozen state move no DOF by more than 1e-9 rad
    let model = app.world().resource::<BodyModel>().clone();
    let p = app.world().resource::<Params>().muscles();
    let placement = mimesis::body::kinematics::Placement::at_x(mimesis::body::AVATAR_SPACING);
    let (mut q2, mut w2) = (q.clone(), w.clone());
    let mut scratch = mimesis::body::muscles::BodyScratch::default();
    for _ in 0..1000 {
        mimesis::body::muscles::step_body(
            &model.skeleton,
            &model.scales,
            &p,
            &placement,
            &drives,
            &mut q2,
            &mut w2,
            0.001,
            10,
            &mut scratch,
            None,
        );
    }
    let drift = q
        .iter()
        .zip(&q2)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        drift < 1e-9,
        "the kernel drifts {drift} rad from the resting state"
    );

    // a joint turned from outside wakes it: it moves back
    set_angle(&mut app, Role::Imitator, SHOULDER, 0.5);
    run(&mut app, 0.01);
    assert!(!at_rest(&app, Role::Imitator));
    assert!(
        angle(&app, Role::Imitator, SHOULDER) < 0.5,
        "falls back at once"
    );
    run(&mut app, 30.0);
    assert!(at_rest(&app, Role::Imitator));
    let d = model.skeleton.dof_index(SHOULDER).unwrap();
    assert!(
        (angle(&app, Role::Imitator, SHOULDER) - q[d]).abs() < 1e-6,
        "back at rest"
    );

    // so does a new command: it goes where it is sent
    let (f, e) = command_for(&app, SHOULDER, 45.0, 0.6);
    command(&mut app, Role::Imitator, SHOULDER, f, e);
    run(&mut app, 2.0);
    assert!(
        (angle(&app, Role::Imitator, SHOULDER).to_degrees() - 45.0).abs() < 3.0,
        "commanded: {}°",
        angle(&app, Role::Imitator, SHOULDER).to_degrees()
    );
}

/// The imitator's flexor and extensor motor neurons of `dof`.
fn neurons(app: &App, role: Role, dof: &str) -> (f64, f64) {
    let (e, slot) = segment_of(app, role, dof);
    let mn = app.world().get::<MotorNeurons>(e).unwrap();
    (mn.flexor[slot], mn.extensor[slot])
}

/// A spinal cord whose motor neurons have settled on their drive is not run again while its targets
/// stay the same; a neuron written from outside in between (a reset, the lab) still wakes it, and the
/// cord drives that neuron back from where it was put, one tick's share of the way.
#[test]
fn a_settled_spinal_cord_still_drives_a_motor_neuron_written_from_outside() {
    let scene =
        mimesis::scene::Scene::load(&crate::common::repo().join("scenes/sequence1.ron")).unwrap();
    let mut app = mimesis::experiment::run::build_app(&scene, "settled", &[]).unwrap();
    mimesis::experiment::run::ensure_ready(&mut app);
    app.insert_resource(TimeUpdateStrategy::FixedTimesteps(1));
    // the imitator watches the first demonstration holding still: its cord settles
    for _ in 0..200 {
        app.update();
    }
    let before = neurons(&app, Role::Imitator, SHOULDER);
    app.update();
    assert_eq!(
        neurons(&app, Role::Imitator, SHOULDER),
        before,
        "settled: a tick leaves the neuron as it was"
    );
    let (e, slot) = segment_of(&app, Role::Imitator, SHOULDER);
    app.world_mut().get_mut::<MotorNeurons>(e).unwrap().flexor[slot] = before.0 + 0.3;
    app.update();
    let share = mimesis::body::spinal_cord::tick_share(
        app.world().resource::<Params>().motor_time_constant,
    );
    let after = neurons(&app, Role::Imitator, SHOULDER);
    let expected = before.0 + 0.3 * (1.0 - share);
    assert!(
        (after.0 - expected).abs() < 1e-9,
        "the written flexor {} went to {}, not {expected}",
        before.0 + 0.3,
        after.0
    );
    assert_eq!(after.1, before.1, "the extensor left as it was");
}

/// A primitive triggered while a learned posture is commanded (a replay reaching a recognised reach
/// again, when the arm is already there) does not move the held angles: the goal holds the whole body.
/// Before, the reach's synergy set the shoulder to its own 90° for the tick and the approach back to the
/// goal read as a fast movement, whose velocity lead dipped the motor drive (the replayed arm sagged
/// 5–11° and came back within 0.3 s, which a measure could count as an extra step).
#[test]
fn a_primitive_triggered_on_a_commanded_posture_does_not_kick_the_arm() {
    use bevy::ecs::system::RunSystemOnce;
    use mimesis::body::spinal_cord::{SpinalCord, SpinalCordPlugin, spawn_spinal_cords};
    let mut app = body_app();
    app.add_plugins(SpinalCordPlugin)
        .init_resource::<mimesis::plan::Drive>();
    spawn_spinal_cords(app.world_mut());
    let model = app.world().resource::<BodyModel>().clone();
    let sk = &model.skeleton;
    let mut angles = vec![0.0; sk.dof_count()];
    angles[sk.dof_index("right_shoulder.flexion").unwrap()] = 85f64.to_radians();
    angles[sk.dof_index("right_shoulder.abduction").unwrap()] = 28f64.to_radians();
    let mut goal = Vec::new();
    mimesis::body::pose::cells(sk, &angles, &mut goal);
    let imitator = app.world().resource::<Avatars>().get(Role::Imitator);
    let trigger = mimesis::body::primitives::primitive_index("reach_outward_right").unwrap();
    let step = |app: &mut App, reach: bool| {
        let mut cord = app.world_mut().get_mut::<SpinalCord>(imitator).unwrap();
        cord.move_to(&goal, 0.0);
        let commands = cord.commands;
        if reach {
            app.world_mut()
                .run_system_once(move |mut layers: mimesis::neural::Layers| {
                    let mut x = vec![0.0; mimesis::body::primitives::PRIMITIVES.len()];
                    x[trigger] = 1.0;
                    layers.set_inputs(commands, &x);
                })
                .unwrap();
        }
        app.update();
        neurons(app, Role::Imitator, "right_shoulder.flexion")
    };
    // held at the goal until the motor neurons have settled on it
    let mut held = (0.0, 0.0);
    for _ in 0..300 {
        held = step(&mut app, false);
    }
    assert_eq!(step(&mut app, false), held, "settled on the goal");
    let kicked = step(&mut app, true);
    assert!(
        (kicked.0 - held.0).abs() < 1e-9 && (kicked.1 - held.1).abs() < 1e-9,
        "the reach's trigger moved the shoulder's drive from {held:?} to {kicked:?}"
    );
}
