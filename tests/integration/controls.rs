//! Negative controls of the measures: broken imitators must fail the criteria — one that never
//! observed (its network forgotten before reproducing), one that is blinded (observation noise far above
//! the user range), one that replays its learned steps in reverse, and one that holds random postures at
//! the learned times — on sequences 1 and 3 and on a recording, where the intact imitator meets them.

use bevy::prelude::*;
use mimesis::brain::cerebellum::Cerebellum;
use mimesis::brain::premotor::{NodeKind, Premotor};
use mimesis::drama::Projection;
use mimesis::experiment::run::{Metrics, build_app, measure, plan_ticks, run_plan};
use mimesis::params::Params;
use mimesis::plan::{Drive, Phase};
use mimesis::scene::Scene;
use mimesis::schedule::TickSystems;

use crate::common::repo;

/// How an imitator is broken.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Broken {
    Intact,
    Forgotten,
    Blinded,
    Reversed,
    RandomPostures,
}

/// A one-shot change to the world when the reproduction starts.
#[derive(Resource)]
struct AtReproduction(Broken);

fn sabotage(world: &mut World) {
    let (phase, new_trial) = {
        let d = world.resource::<Drive>();
        (d.phase, d.new_trial)
    };
    if !(new_trial && phase == Phase::Reproduce) {
        return;
    }
    let Some(AtReproduction(how)) = world.remove_resource::<AtReproduction>() else {
        return;
    };
    match how {
        Broken::Forgotten => mimesis::brain::forget(world),
        Broken::Reversed => {
            let mut q = world.query::<&mut Cerebellum>();
            let mut cb = q.single_mut(world).unwrap();
            cb.pm = reversed(&cb.pm);
        }
        Broken::RandomPostures => {
            let mut q = world.query::<&mut Premotor>();
            let mut pm = q.single_mut(world).unwrap();
            randomise_postures(&mut pm);
        }
        Broken::Intact | Broken::Blinded => {}
    }
}

/// The cerebellum ↔ PM projection with each unit's postures given to the unit at the mirrored place.
fn reversed(p: &Projection) -> Projection {
    let units = p.down.units();
    let nodes = p.up.units();
    let mut out = Projection::new(units, nodes);
    for node in 0..nodes {
        for l in p.up.incoming(node) {
            out.up.set(units - 1 - l.from, node, l.tau, l.weight);
        }
    }
    for unit in 0..units {
        for l in p.down.incoming(unit) {
            out.down.set(l.from, units - 1 - unit, l.tau, l.weight);
        }
    }
    out
}

/// Every learned PM node commands a random posture instead of its own (same confidence, same times).
fn randomise_postures(pm: &mut Premotor) {
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut rnd = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let cells = pm.m1.down.units();
    for node in 0..pm.kinds.len() {
        if pm.kinds[node] != NodeKind::Learned {
            continue;
        }
        let weight = (0..cells)
            .filter_map(|m| pm.m1.down.get(node, m))
            .map(|l| l.weight)
            .fold(0.0, f64::max);
        for m in 0..cells {
            pm.m1.down.set(node, m, 1.0, 0.0);
            pm.m1.up.set(m, node, 1.0, 0.0);
        }
        // about one DOF in six moved, by up to half a turn of the cell scale, in either direction
        for dof in 0..cells / 2 {
            if rnd() < 1.0 / 6.0 {
                let amp = 0.05 + 0.3 * rnd();
                let cell = 2 * dof + usize::from(rnd() < 0.5);
                pm.m1.down.set(node, cell, 1.0 / amp, weight.max(1.0));
                pm.m1.up.set(cell, node, amp, weight.max(1.0));
            }
        }
    }
}

fn run(scene: &str, how: Broken) -> Metrics {
    let scene = Scene::load(&repo().join("scenes").join(scene)).unwrap();
    let mut app = build_app(&scene, "control", &[]).unwrap();
    if how == Broken::Blinded {
        // far above the user range (≤ 0.05 m): the eyes see nothing but noise
        app.world_mut().resource_mut::<Params>().observation_noise = 0.5;
    }
    app.insert_resource(AtReproduction(how))
        .add_systems(FixedUpdate, sabotage.in_set(TickSystems::Trial));
    mimesis::experiment::run::single_threaded(&mut app);
    let total = plan_ticks(&app);
    run_plan(&mut app, total + 10, |_| {});
    measure(&mut app, &scene.name, scene.seed).0
}

fn check(scene: &str) {
    let intact = run(scene, Broken::Intact);
    assert!(
        intact.all_criteria_met,
        "{scene}, intact: {:?}",
        intact.criteria
    );
    for how in [
        Broken::Forgotten,
        Broken::Blinded,
        Broken::Reversed,
        Broken::RandomPostures,
    ] {
        let m = run(scene, how);
        let failed: Vec<&str> = m
            .criteria
            .iter()
            .filter(|c| !c.met)
            .map(|c| c.name.as_str())
            .collect();
        assert!(
            !m.all_criteria_met,
            "{scene}, {how:?} met every criterion: {m:?}"
        );
        println!("{scene}, {how:?}: fails {failed:?}");
    }
}

#[test]
fn broken_imitators_fail_sequence_1() {
    check("sequence1.ron");
}

#[test]
fn broken_imitators_fail_sequence_3() {
    check("sequence3.ron");
}

#[test]
fn broken_imitators_fail_a_recording() {
    check("punch.ron");
}
