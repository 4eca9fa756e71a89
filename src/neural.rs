//! Neural populations as entities: a *layer* entity (a module's population, e.g. M1 layer 1 or the
//! cerebellum) owns its neurons through the [`NeuronOf`] relationship; each neuron entity carries its
//! [`Activity`] and [`Input`], which is what everything outside the tick reads and writes (the lab, the
//! tests, a test's input, a newly recruited unit's first input).
//!
//! Within the ticks the systems work on each layer's [`LayerState`], the same values as one slice per
//! layer: a tick reads and writes whole layers many times (the spinal cord's posture, PM, the cerebellum,
//! the recorder), and a component lookup per neuron per access cost a tenth of the tick. The two agree
//! whenever anything outside the ticks can look, around the fixed-step loop of every app update (one or
//! two ticks a frame in the lab, one per update in a test that steps tick by tick, fifty in a batch
//! run): [`gather_neurons`] takes what was written to the entities before the loop,
//! [`publish_neurons`] copies the layers back after it, and a neuron spawned during a tick is read from
//! its entity when first accessed. Nothing inside a tick reads the neuron entities.

use bevy::ecs::system::SystemParam;
use bevy::prelude::*;

/// Keeps the neuron entities and their layers' [`LayerState`] in step around the ticks.
pub struct NeuralPlugin;

impl Plugin for NeuralPlugin {
    fn build(&self, app: &mut App) {
        use bevy::app::{RunFixedMainLoop, RunFixedMainLoopSystems};
        app.add_systems(
            RunFixedMainLoop,
            (
                gather_neurons.in_set(RunFixedMainLoopSystems::BeforeFixedMainLoop),
                publish_neurons.in_set(RunFixedMainLoopSystems::AfterFixedMainLoop),
            ),
        );
    }
}

/// A neural population.
#[derive(Component, Debug, Clone)]
#[require(LayerState)]
pub struct Layer {
    /// A readable name ("premotor", "m1_layer1", …).
    pub name: String,
}

/// A neuron of a layer, at position `index` in it.
#[derive(Component, Debug, Clone, Copy)]
#[relationship(relationship_target = LayerNeurons)]
pub struct NeuronOf {
    #[relationship]
    pub layer: Entity,
    pub index: usize,
}

/// The neurons of a layer, in spawn order (which is index order).
#[derive(Component, Debug, Default)]
#[relationship_target(relationship = NeuronOf, linked_spawn)]
pub struct LayerNeurons(Vec<Entity>);

impl LayerNeurons {
    pub fn entities(&self) -> &[Entity] {
        &self.0
    }
}

/// A neuron's activity y(t) ∈ [0, 1].
#[derive(Component, Debug, Default, Clone, Copy, PartialEq)]
pub struct Activity(pub f64);

/// A neuron's external input x(t) ≥ 0 for the current tick.
#[derive(Component, Debug, Default, Clone, Copy, PartialEq)]
pub struct Input(pub f64);

/// A neuron's name in the model's language (`left_elbow.flexion`, `pm_7`, …).
#[derive(Component, Debug, Clone)]
pub struct NeuronName(pub String);

/// Spawn a layer with `names.len()` neurons; returns the layer entity.
pub fn spawn_layer(
    commands: &mut Commands,
    name: &str,
    names: impl IntoIterator<Item = String>,
) -> Entity {
    let layer = commands
        .spawn(Layer {
            name: name.to_string(),
        })
        .id();
    for (index, neuron) in names.into_iter().enumerate() {
        commands.spawn((
            NeuronOf { layer, index },
            Activity(0.0),
            Input(0.0),
            NeuronName(neuron),
        ));
    }
    layer
}

/// A layer's activities and inputs in neuron index order, the copy the ticks' systems work on (see the
/// module's doc). It may be shorter than the layer (neurons spawned during the ticks, read from their
/// entities when first accessed) or longer (neurons despawned; the surplus is never read).
#[derive(Component, Debug, Default, Clone, PartialEq)]
pub struct LayerState {
    pub activity: Vec<f64>,
    pub input: Vec<f64>,
}

impl LayerState {
    /// Make the state cover the `neurons` of its layer, the ones it lacks read from their entities.
    fn cover(&mut self, neurons: &[Entity], read: impl Fn(Entity) -> (f64, f64)) {
        for &e in neurons.get(self.activity.len()..).unwrap_or_default() {
            let (y, x) = read(e);
            self.activity.push(y);
            self.input.push(x);
        }
        self.input.resize(self.activity.len(), 0.0);
    }
}

/// Neurons whose entity was written since the system last ran.
type WrittenFromOutside = Or<(Changed<Activity>, Changed<Input>)>;

/// Before the ticks of an update: each layer's state takes what was written to its neurons' entities
/// since (the entities [`publish_neurons`] wrote hold the state already, and it writes them unseen by
/// change detection).
pub fn gather_neurons(
    neurons: Query<(&NeuronOf, &Activity, &Input), WrittenFromOutside>,
    mut layers: Query<&mut LayerState>,
) {
    let mut current: Option<(Entity, Mut<LayerState>)> = None;
    for (of, y, x) in &neurons {
        if current.as_ref().map(|c| c.0) != Some(of.layer) {
            current = layers.get_mut(of.layer).ok().map(|s| (of.layer, s));
        }
        let Some((_, state)) = current.as_mut() else {
            continue;
        };
        let state = state.bypass_change_detection();
        if state.activity.len() <= of.index {
            state.activity.resize(of.index + 1, 0.0);
            state.input.resize(of.index + 1, 0.0);
        }
        state.activity[of.index] = y.0;
        state.input[of.index] = x.0;
    }
}

/// After the ticks of an update: the neuron entities take their layers' states (unseen by change
/// detection, which tells [`gather_neurons`] what was written from outside).
pub fn publish_neurons(
    mut neurons: Query<(&NeuronOf, &mut Activity, &mut Input)>,
    layers: Query<&LayerState>,
) {
    let mut current: Option<(Entity, &LayerState)> = None;
    for (of, mut y, mut x) in &mut neurons {
        if current.map(|c| c.0) != Some(of.layer) {
            current = layers.get(of.layer).ok().map(|s| (of.layer, s));
        }
        let Some((_, state)) = current else {
            continue;
        };
        if let Some(&v) = state.activity.get(of.index) {
            y.bypass_change_detection().0 = v;
        }
        if let Some(&v) = state.input.get(of.index) {
            x.bypass_change_detection().0 = v;
        }
    }
}

/// Read and write whole layers as slices (their [`LayerState`]).
#[derive(SystemParam)]
pub struct Layers<'w, 's> {
    layers: Query<'w, 's, (&'static LayerNeurons, &'static mut LayerState)>,
    neurons: Query<'w, 's, (&'static Activity, &'static Input)>,
}

impl Layers<'_, '_> {
    /// Number of neurons in `layer`.
    pub fn len(&self, layer: Entity) -> usize {
        self.layers.get(layer).map(|l| l.0.0.len()).unwrap_or(0)
    }

    /// The state of `layer` covering its neurons, and how many it has.
    fn state_mut(&mut self, layer: Entity) -> Option<(Mut<'_, LayerState>, usize)> {
        let (list, mut state) = self.layers.get_mut(layer).ok()?;
        let neurons = &self.neurons;
        let n = list.0.len();
        if state.activity.len() < n {
            state.cover(&list.0, |e| {
                neurons
                    .get(e)
                    .map(|(y, x)| (y.0, x.0))
                    .unwrap_or((0.0, 0.0))
            });
        }
        Some((state, n))
    }

    /// `layer`'s activities (`input`: false) or inputs into `out`; neurons the state does not cover yet
    /// are read from their entities.
    fn read(&self, layer: Entity, input: bool, out: &mut Vec<f64>) {
        out.clear();
        let Ok((list, state)) = self.layers.get(layer) else {
            return;
        };
        let values = if input { &state.input } else { &state.activity };
        let n = list.0.len();
        let k = n.min(values.len());
        out.extend_from_slice(&values[..k]);
        out.extend(list.0[k..].iter().map(|&e| {
            self.neurons
                .get(e)
                .map(|(y, x)| if input { x.0 } else { y.0 })
                .unwrap_or(0.0)
        }));
    }

    /// The activities of `layer` into `out` (resized).
    pub fn activities(&self, layer: Entity, out: &mut Vec<f64>) {
        self.read(layer, false, out);
    }

    /// The activities of `layer` as a new vector.
    pub fn activity_vec(&self, layer: Entity) -> Vec<f64> {
        let mut v = Vec::new();
        self.activities(layer, &mut v);
        v
    }

    /// Write `values` as the activities of `layer` (as many as it has neurons).
    pub fn set_activities(&mut self, layer: Entity, values: &[f64]) {
        if let Some((mut state, n)) = self.state_mut(layer) {
            let k = n.min(values.len());
            state.activity[..k].copy_from_slice(&values[..k]);
        }
    }

    /// Write `values` as the inputs of `layer` (as many as it has neurons).
    pub fn set_inputs(&mut self, layer: Entity, values: &[f64]) {
        if let Some((mut state, n)) = self.state_mut(layer) {
            let k = n.min(values.len());
            state.input[..k].copy_from_slice(&values[..k]);
        }
    }

    /// The inputs of `layer` into `out`.
    pub fn inputs(&self, layer: Entity, out: &mut Vec<f64>) {
        self.read(layer, true, out);
    }
}

/// Read-only access to layers (for displays, and readouts within the tick).
#[derive(SystemParam)]
pub struct LayersRead<'w, 's> {
    layers: Query<'w, 's, (&'static LayerNeurons, &'static LayerState)>,
    activity: Query<'w, 's, &'static Activity>,
    names: Query<'w, 's, &'static NeuronName>,
}

impl LayersRead<'_, '_> {
    /// The activities of `layer`.
    pub fn activities(&self, layer: Entity) -> Vec<f64> {
        self.layers
            .get(layer)
            .map(|(l, state)| {
                l.0.iter()
                    .enumerate()
                    .map(|(i, &e)| match state.activity.get(i) {
                        Some(&y) => y,
                        None => self.activity.get(e).map(|a| a.0).unwrap_or(0.0),
                    })
                    .collect()
            })
            .unwrap_or_default()
    }

    /// The names of `layer`'s neurons.
    pub fn names(&self, layer: Entity) -> Vec<String> {
        self.layers
            .get(layer)
            .map(|(l, _)| {
                l.0.iter()
                    .map(|&e| self.names.get(e).map(|n| n.0.clone()).unwrap_or_default())
                    .collect()
            })
            .unwrap_or_default()
    }
}

/// Four reusable buffers a system keeps between ticks (in a `Local`), to avoid allocating every tick.
pub type ScratchBuffers = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);
