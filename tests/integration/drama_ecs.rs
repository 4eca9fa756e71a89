//! DRAMA in the ECS: units are entities, a FixedUpdate system steps the network.

use std::time::Duration;

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use mimesis::drama::{DramaNetwork, DramaParams, DramaPlugin, spawn_network};
use mimesis::neural::{Activity, Input, NeuronOf};
use mimesis::schedule::{TICK, TickSchedulePlugin};

fn app() -> App {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .add_plugins((TickSchedulePlugin, DramaPlugin))
        .insert_resource(TimeUpdateStrategy::ManualDuration(TICK));
    // the first update only starts the clocks
    app.update();
    app
}

fn set_input(app: &mut App, unit: usize, value: f64) {
    let mut q = app.world_mut().query::<(&NeuronOf, &mut Input)>();
    for (of, mut x) in q.iter_mut(app.world_mut()) {
        x.0 = if of.index == unit { value } else { 0.0 };
    }
}

fn clear_inputs(app: &mut App) {
    set_input(app, usize::MAX, 0.0);
}

fn activities(app: &mut App) -> Vec<f64> {
    let mut q = app.world_mut().query::<(&NeuronOf, &Activity)>();
    let mut v: Vec<(usize, f64)> = q.iter(app.world()).map(|(of, a)| (of.index, a.0)).collect();
    v.sort_by_key(|p| p.0);
    v.into_iter().map(|p| p.1).collect()
}

fn set_gate(app: &mut App, open: bool) {
    let mut q = app.world_mut().query::<&mut DramaNetwork>();
    for mut n in q.iter_mut(app.world_mut()) {
        n.learning_gate = open;
    }
}

/// One fixed tick (10 ms of virtual time).
fn tick(app: &mut App) {
    app.update();
}

#[test]
fn a_three_unit_sequence_is_learned_and_replayed_in_order_at_its_delays() {
    let mut app = app();
    let params = DramaParams {
        decay: 0.95,
        floor: 0.001,
        ..Default::default()
    };
    let names = ["A", "B", "C"];
    let net = {
        let mut commands = app.world_mut().commands();
        spawn_network(&mut commands, "sequence", params, 3, |i| {
            names[i].to_string()
        })
    };
    app.world_mut().flush();
    assert_eq!(
        app.world()
            .entity(net)
            .get::<mimesis::neural::LayerNeurons>()
            .unwrap()
            .entities()
            .len(),
        3
    );

    // Teach: A at t=0, B at t=12, C at t=30, each a one-tick pulse, gate open.
    let (ab, bc) = (12usize, 18usize);
    set_gate(&mut app, true);
    let schedule = [(0usize, 0usize), (ab, 1), (ab + bc, 2)];
    for t in 0..=ab + bc {
        match schedule.iter().find(|(at, _)| *at == t) {
            Some(&(_, unit)) => set_input(&mut app, unit, 1.0),
            None => clear_inputs(&mut app),
        }
        tick(&mut app);
    }
    // Let everything decay to the floor.
    clear_inputs(&mut app);
    set_gate(&mut app, false);
    for _ in 0..200 {
        tick(&mut app);
    }
    assert!(activities(&mut app).iter().all(|&y| y == 0.0));

    // Recall: drive A alone.
    set_input(&mut app, 0, 1.0);
    tick(&mut app);
    clear_inputs(&mut app);
    let mut first_full = [None, None];
    for t in 1..60 {
        tick(&mut app);
        let y = activities(&mut app);
        for (k, unit) in [1usize, 2].iter().enumerate() {
            if y[*unit] == 1.0 && first_full[k].is_none() {
                first_full[k] = Some(t);
            }
        }
    }
    let b = first_full[0].expect("B re-activated") as i64;
    let c = first_full[1].expect("C re-activated") as i64;
    assert!(b < c, "B ({b}) before C ({c})");
    assert!((b - ab as i64).abs() <= 1, "B at {b}, learned {ab}");
    assert!(
        (c - b - bc as i64).abs() <= 1 || (c - (ab + bc) as i64).abs() <= 1,
        "C at {c}, B at {b}, learned {bc} after B"
    );
}

#[test]
fn what_is_written_to_the_unit_entities_between_ticks_is_what_the_next_step_reads() {
    let mut app = app();
    {
        let mut commands = app.world_mut().commands();
        spawn_network(&mut commands, "n", DramaParams::default(), 2, |i| {
            format!("u{i}")
        });
    }
    app.world_mut().flush();
    set_input(&mut app, 1, 0.5);
    tick(&mut app);
    assert_eq!(activities(&mut app), vec![0.0, 0.5]);
    // writing a unit's activity is seen by the next step (decay applies to it)
    let mut q = app.world_mut().query::<(&NeuronOf, &mut Activity)>();
    for (of, mut a) in q.iter_mut(app.world_mut()) {
        if of.index == 0 {
            a.0 = 1.0;
        }
    }
    clear_inputs(&mut app);
    tick(&mut app);
    assert_eq!(activities(&mut app), vec![0.95, 0.475]);
    let _ = Duration::ZERO;
}

#[test]
fn units_respawned_between_ticks_are_read_with_their_own_values() {
    let mut app = app();
    let net = {
        let mut commands = app.world_mut().commands();
        spawn_network(&mut commands, "n", DramaParams::default(), 2, |i| {
            format!("u{i}")
        })
    };
    app.world_mut().flush();
    set_input(&mut app, 0, 0.8);
    tick(&mut app);
    clear_inputs(&mut app);
    tick(&mut app);
    assert!(activities(&mut app)[0] > 0.5, "{:?}", activities(&mut app));
    // the units replaced (as a loaded network replaces them), the first one silent, the second active
    let old: Vec<Entity> = app
        .world()
        .get::<mimesis::neural::LayerNeurons>(net)
        .unwrap()
        .entities()
        .to_vec();
    for e in old {
        app.world_mut().despawn(e);
    }
    for (index, y) in [0.0, 0.4].into_iter().enumerate() {
        app.world_mut().spawn((
            NeuronOf { layer: net, index },
            Activity(y),
            Input(0.0),
            mimesis::neural::NeuronName(format!("v{index}")),
        ));
    }
    tick(&mut app);
    // the old unit's activity is gone; the new one decays from its own value (τ = 0.95)
    let y = activities(&mut app);
    assert_eq!(y[0], 0.0, "{y:?}");
    assert!((y[1] - 0.38).abs() < 1e-12, "{y:?}");
}
