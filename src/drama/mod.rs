//! DRAMA (Dynamical Recurrent Associative Memory Architecture, Billard & Matarić 2000 §2, eqs. 1–4) in the
//! ECS: each network is a [`Layer`] entity carrying a [`DramaNetwork`] (its parameters, its sparse learned
//! connections and this tick's learning gate); each unit is a neuron entity of that layer with its
//! [`Activity`] and [`Input`] (and optionally a [`DecayOverride`]). [`step_networks`] steps every network
//! once per tick with the pure [`kernel`], on the layer's [`LayerState`] (the tick's copy of the unit
//! entities' values, see [`crate::neural`]).

pub mod cli;
pub mod kernel;

use bevy::prelude::*;

use crate::neural::{Activity, Input, Layer, LayerNeurons, LayerState, NeuronName, NeuronOf};
use crate::schedule::TickSystems;
pub use kernel::{Connections, DramaParams, Link, Projection};

/// A DRAMA network on a layer entity.
#[derive(Component, Debug, Clone)]
pub struct DramaNetwork {
    pub params: DramaParams,
    pub connections: Connections,
    /// Learning happens this tick (set by the module that owns the network before the step).
    pub learning_gate: bool,
}

impl DramaNetwork {
    pub fn new(params: DramaParams) -> Self {
        Self {
            params,
            connections: Connections::new(0),
            learning_gate: false,
        }
    }
}

/// A unit's own self-decay τ_ii, overriding its network's.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct DecayOverride(pub f64);

/// Steps every DRAMA network: synchronous retrieval (eqs. 1–2), then learning (eqs. 3–4) if its gate is
/// open.
pub struct DramaPlugin;

impl Plugin for DramaPlugin {
    fn build(&self, app: &mut App) {
        if !app.is_plugin_added::<crate::neural::NeuralPlugin>() {
            app.add_plugins(crate::neural::NeuralPlugin);
        }
        app.add_systems(FixedUpdate, step_networks.in_set(TickSystems::Drama));
    }
}

/// Spawn a DRAMA network with `units` units named by `name(i)`.
pub fn spawn_network(
    commands: &mut Commands,
    name: &str,
    params: DramaParams,
    units: usize,
    unit_name: impl Fn(usize) -> String,
) -> Entity {
    let mut network = DramaNetwork::new(params);
    network.connections = Connections::new(units);
    let layer = commands
        .spawn((
            Layer {
                name: name.to_string(),
            },
            network,
        ))
        .id();
    for index in 0..units {
        commands.spawn((
            NeuronOf { layer, index },
            Activity(0.0),
            Input(0.0),
            NeuronName(unit_name(index)),
        ));
    }
    layer
}

/// Add one unit to a network already in the world; returns the unit entity.
pub fn add_unit(
    commands: &mut Commands,
    network_entity: Entity,
    network: &mut DramaNetwork,
    name: String,
) -> Entity {
    let index = network.connections.add_unit();
    commands
        .spawn((
            NeuronOf {
                layer: network_entity,
                index,
            },
            Activity(0.0),
            Input(0.0),
            NeuronName(name),
        ))
        .id()
}

#[derive(Default)]
pub struct Scratch {
    previous: Vec<f64>,
    input: Vec<f64>,
    decay: Vec<f64>,
    next: Vec<f64>,
}

/// One DRAMA step of every network, on its layer's [`LayerState`] (units spawned this tick read from
/// their entities).
pub fn step_networks(
    mut networks: Query<(Entity, &mut DramaNetwork, &LayerNeurons, &mut LayerState)>,
    units: Query<(&Activity, &Input)>,
    overrides: Query<(&NeuronOf, &DecayOverride)>,
    mut scratch: Local<Scratch>,
) {
    let s = &mut *scratch;
    for (layer, mut network, members, mut state) in &mut networks {
        let n = network.connections.units();
        let members = members.entities();
        // the units the layer has, up to the network's size
        let m = n.min(members.len());
        let covered = m.min(state.activity.len());
        s.previous.clear();
        s.previous.extend_from_slice(&state.activity[..covered]);
        s.input.clear();
        s.input.extend_from_slice(&state.input[..covered]);
        for &e in &members[covered..m] {
            let (y, x) = units.get(e).map(|(y, x)| (y.0, x.0)).unwrap_or((0.0, 0.0));
            s.previous.push(y);
            s.input.push(x);
        }
        s.previous.resize(n, 0.0);
        s.input.resize(n, 0.0);
        s.decay.clear();
        s.decay.resize(n, network.params.decay);
        for (of, d) in &overrides {
            if of.layer == layer && of.index < n {
                s.decay[of.index] = d.0;
            }
        }
        s.next.clear();
        s.next.resize(n, 0.0);
        let params = network.params;
        kernel::retrieve(
            &network.connections,
            &s.previous,
            &s.input,
            |i| s.decay[i],
            &params,
            &mut s.next,
        );
        if network.learning_gate {
            kernel::learn(
                &mut network.connections,
                &s.input,
                &s.next,
                params.increment,
            );
        }
        // the state covers the layer's units from now on
        let state = &mut *state;
        if state.activity.len() < m {
            state.activity.resize(m, 0.0);
        }
        if state.input.len() < m {
            let k = state.input.len();
            state.input.extend_from_slice(&s.input[k..m]);
        }
        state.activity[..m].copy_from_slice(&s.next[..m]);
    }
}
