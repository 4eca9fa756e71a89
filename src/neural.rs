//! Neural populations as entities: a *layer* entity (a module's population, e.g. M1 layer 1 or the
//! cerebellum) owns its neurons through the [`NeuronOf`] relationship; each neuron entity carries its
//! [`Activity`] and [`Input`]. This is the one place activities live; systems gather a layer into a
//! slice, call a pure kernel and scatter the result back.

use bevy::ecs::system::SystemParam;
use bevy::prelude::*;

/// A neural population.
#[derive(Component, Debug, Clone)]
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

/// Read and write whole layers as slices.
#[derive(SystemParam)]
pub struct Layers<'w, 's> {
    layers: Query<'w, 's, &'static LayerNeurons>,
    neurons: Query<'w, 's, (&'static mut Activity, &'static mut Input)>,
}

impl Layers<'_, '_> {
    /// Number of neurons in `layer`.
    pub fn len(&self, layer: Entity) -> usize {
        self.layers.get(layer).map(|l| l.0.len()).unwrap_or(0)
    }

    /// The activities of `layer` into `out` (resized).
    pub fn activities(&self, layer: Entity, out: &mut Vec<f64>) {
        out.clear();
        if let Ok(list) = self.layers.get(layer) {
            out.extend(
                list.0
                    .iter()
                    .map(|&e| self.neurons.get(e).map(|(a, _)| a.0).unwrap_or(0.0)),
            );
        }
    }

    /// The activities of `layer` as a new vector.
    pub fn activity_vec(&self, layer: Entity) -> Vec<f64> {
        let mut v = Vec::new();
        self.activities(layer, &mut v);
        v
    }

    /// Write `values` as the activities of `layer`.
    pub fn set_activities(&mut self, layer: Entity, values: &[f64]) {
        if let Ok(list) = self.layers.get(layer) {
            for (&e, &v) in list.0.iter().zip(values) {
                if let Ok((mut a, _)) = self.neurons.get_mut(e) {
                    a.0 = v;
                }
            }
        }
    }

    /// Write `values` as the inputs of `layer`.
    pub fn set_inputs(&mut self, layer: Entity, values: &[f64]) {
        if let Ok(list) = self.layers.get(layer) {
            for (&e, &v) in list.0.iter().zip(values) {
                if let Ok((_, mut x)) = self.neurons.get_mut(e) {
                    x.0 = v;
                }
            }
        }
    }

    /// The inputs of `layer` into `out`.
    pub fn inputs(&self, layer: Entity, out: &mut Vec<f64>) {
        out.clear();
        if let Ok(list) = self.layers.get(layer) {
            out.extend(
                list.0
                    .iter()
                    .map(|&e| self.neurons.get(e).map(|(_, x)| x.0).unwrap_or(0.0)),
            );
        }
    }
}

/// Read-only access to layers (for displays).
#[derive(SystemParam)]
pub struct LayersRead<'w, 's> {
    layers: Query<'w, 's, &'static LayerNeurons>,
    activity: Query<'w, 's, &'static Activity>,
    names: Query<'w, 's, &'static NeuronName>,
}

impl LayersRead<'_, '_> {
    /// The activities of `layer`.
    pub fn activities(&self, layer: Entity) -> Vec<f64> {
        self.layers
            .get(layer)
            .map(|l| {
                l.0.iter()
                    .map(|&e| self.activity.get(e).map(|a| a.0).unwrap_or(0.0))
                    .collect()
            })
            .unwrap_or_default()
    }

    /// The names of `layer`'s neurons.
    pub fn names(&self, layer: Entity) -> Vec<String> {
        self.layers
            .get(layer)
            .map(|l| {
                l.0.iter()
                    .map(|&e| self.names.get(e).map(|n| n.0.clone()).unwrap_or_default())
                    .collect()
            })
            .unwrap_or_default()
    }
}

/// Four reusable buffers a system keeps between ticks (in a `Local`), to avoid allocating every tick.
pub type ScratchBuffers = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);
