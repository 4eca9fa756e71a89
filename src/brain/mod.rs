//! The imitator's brain (Billard & Matarić 2000 §2, Figs. 1–2): temporal cortex ([`temporal_cortex`],
//! with the eyes in [`vision`]), [`attention`], primary motor cortex ([`motor_cortex`]), premotor cortex
//! ([`premotor`]), [`cerebellum`] and [`drive`], one plugin each. The seventh module, the spinal cord,
//! lives with the body ([`crate::body::spinal_cord`]): both avatars have one. Every neuron is an entity
//! of its module's layer (see [`crate::neural`]).
//!
//! Data flow within one tick: vision → attention → TC → M1 layer 1 → (PM and cerebellum inputs) → DRAMA →
//! (cerebellum and PM competition, projection learning, PM readout) → M1 layer 2 → spinal cord →
//! muscles. Each module owns its state: PM its node table and M1 projection, the cerebellum its
//! projection with PM, M1 its two layers; a module reads another's output, never writes it.

pub mod angle_noise;
pub mod attention;
pub mod cerebellum;
pub mod constancy;
pub mod drive;
pub mod expectation;
pub mod mirror;
pub mod motor_cortex;
pub mod premotor;
pub mod temporal_cortex;
pub mod vision;

use bevy::prelude::*;

use crate::body::BodyModel;
use crate::body::primitives::PRIMITIVES;
use crate::drama::{Connections, DramaNetwork};
use crate::neural::{Layers, spawn_layer};
use crate::params::Params;
use crate::plan::Drive;
use crate::schedule::TickSystems;
use crate::scope::SceneScoped;

/// Order inside [`TickSystems::Associate`].
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AssociateSystems {
    Cerebellum,
    Premotor,
}

/// Order inside [`TickSystems::Command`].
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CommandSystems {
    /// The cerebellum's competition.
    Cerebellum,
    /// PM's competition and its M1 projection's learning.
    Premotor,
    /// The cerebellum's projection with PM learns PM's posture event.
    Projection,
    /// PM's posture readout.
    Readout,
    /// M1 layer 2 commands the spinal cord.
    MotorCortex,
}

/// The imitator's brain.
pub struct BrainPlugin;

impl Plugin for BrainPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<crate::rng::SimRng>()
            .configure_sets(
                FixedUpdate,
                (AssociateSystems::Cerebellum, AssociateSystems::Premotor)
                    .chain()
                    .in_set(TickSystems::Associate),
            )
            .configure_sets(
                FixedUpdate,
                (
                    CommandSystems::Cerebellum,
                    CommandSystems::Premotor,
                    CommandSystems::Projection,
                    CommandSystems::Readout,
                    CommandSystems::MotorCortex,
                )
                    .chain()
                    .in_set(TickSystems::Command),
            )
            .add_plugins((
                drive::DrivePlugin,
                vision::VisionPlugin,
                attention::AttentionPlugin,
                temporal_cortex::TemporalCortexPlugin,
                motor_cortex::MotorCortexPlugin,
                premotor::PremotorPlugin,
                cerebellum::CerebellumPlugin,
                mirror::MirrorPlugin,
            ))
            .add_systems(
                FixedUpdate,
                (new_trial, sync_parameters)
                    .chain()
                    .in_set(TickSystems::Trial),
            );
    }
}

/// Spawn every module's neurons and state (a scene's installation calls it, after the avatars).
pub fn spawn_brain(world: &mut World) {
    let model = world.resource::<BodyModel>().clone();
    let params = world.resource::<Params>().clone();
    let sk = &model.skeleton;
    let mut commands = world.commands();
    commands.spawn((Name::new("vision"), SceneScoped, vision::Vision::new()));
    commands.spawn((
        Name::new("attention"),
        SceneScoped,
        attention::Attention::default(),
    ));
    let tc = spawn_layer(
        &mut commands,
        "temporal_cortex",
        crate::body::pose::cell_names(sk),
    );
    commands
        .entity(tc)
        .insert((SceneScoped, temporal_cortex::TemporalCortex::new(sk)));
    let layer1 = spawn_layer(&mut commands, "m1_layer1", motor_cortex::layer_names(sk));
    let layer2 = spawn_layer(&mut commands, "m1_layer2", motor_cortex::layer_names(sk));
    let triggers = spawn_layer(
        &mut commands,
        "m1_triggers",
        PRIMITIVES.iter().map(|p| format!("trigger_{p}")),
    );
    for layer in [layer1, layer2, triggers] {
        commands.entity(layer).insert(SceneScoped);
    }
    commands.spawn((
        Name::new("primary_motor_cortex"),
        SceneScoped,
        motor_cortex::MotorCortex {
            layer1,
            layer2,
            triggers,
            commanding: false,
        },
    ));
    let pm = premotor::spawn_premotor(&mut commands, sk, params.premotor());
    commands.entity(pm).insert(SceneScoped);
    let cb =
        crate::drama::spawn_network(&mut commands, "cerebellum", params.cerebellum(), 0, |k| {
            format!("cb_{k}")
        });
    commands.entity(cb).insert((
        SceneScoped,
        cerebellum::Cerebellum {
            pm: crate::drama::Projection::new(0, PRIMITIVES.len()),
            ..Default::default()
        },
    ));
    world.flush();
}

/// A new trial (a repetition of the demonstration, or a reproduction) starts from silence: PM and the
/// cerebellum are reset, attention forgets, and the eyes start afresh — so that the imitatee's return
/// to rest between repetitions (the body's own reset, [`crate::body::spinal_cord`]) is never seen as a
/// movement.
fn new_trial(
    drive: Res<Drive>,
    mut networks: Query<Entity, With<DramaNetwork>>,
    mut cb: Query<&mut cerebellum::Cerebellum>,
    mut attention: Query<&mut attention::Attention>,
    mut vision: Query<&mut vision::Vision>,
    mut layers: Layers,
) {
    if !drive.new_trial {
        return;
    }
    for e in &mut networks {
        let n = layers.len(e);
        layers.set_activities(e, &vec![0.0; n]);
    }
    for mut c in &mut cb {
        c.new_trial();
    }
    for mut a in &mut attention {
        a.reset();
    }
    for mut v in &mut vision {
        v.reset();
    }
}

/// The live parameters reach the DRAMA networks: each network's copy is derived from [`Params`] here,
/// once per change, and every reader uses the network's copy.
fn sync_parameters(
    params: Res<Params>,
    mut pm: Query<&mut DramaNetwork, With<premotor::Premotor>>,
    mut cb: Query<&mut DramaNetwork, (With<cerebellum::Cerebellum>, Without<premotor::Premotor>)>,
) {
    if !params.is_changed() {
        return;
    }
    for mut n in &mut pm {
        n.params = params.premotor();
    }
    for mut n in &mut cb {
        n.params = params.cerebellum();
    }
}

/// What the imitator has learned: PM (its node table and M1 projection) and the cerebellum (with its PM
/// projection), each with its DRAMA connections.
#[derive(Clone, Debug)]
pub struct Learned {
    pub premotor: premotor::Premotor,
    pub premotor_connections: Connections,
    pub cerebellum: cerebellum::Cerebellum,
    pub cerebellum_connections: Connections,
}

impl Learned {
    /// The innate state: PM's pre-wired primitives, an empty cerebellum.
    pub fn innate(skeleton: &crate::body::skeleton::Skeleton) -> Self {
        let pm = premotor::innate_wiring(skeleton);
        let units = pm.kinds.len();
        Self {
            premotor: pm,
            premotor_connections: Connections::new(units),
            cerebellum: cerebellum::Cerebellum {
                pm: crate::drama::Projection::new(0, units),
                ..Default::default()
            },
            cerebellum_connections: Connections::new(0),
        }
    }
}

/// What the imitator has learned now (a copy), with PM's and the cerebellum's DRAMA parameters.
pub fn learned(world: &mut World) -> Option<(Learned, [crate::drama::DramaParams; 2])> {
    let mut pm_q = world.query::<(&DramaNetwork, &premotor::Premotor)>();
    let (pm_net, pm) = pm_q.iter(world).next()?;
    let (pm_net, pm) = (pm_net.clone(), pm.clone());
    let mut cb_q = world.query::<(&DramaNetwork, &cerebellum::Cerebellum)>();
    let (cb_net, cb) = cb_q.iter(world).next()?;
    Some((
        Learned {
            premotor: pm,
            premotor_connections: pm_net.connections,
            cerebellum: cb.clone(),
            cerebellum_connections: cb_net.connections.clone(),
        },
        [pm_net.params, cb_net.params],
    ))
}

/// What was learned without skill `skill`: its cerebellar units and every link to, from or within them
/// are removed and the other units renumbered in order; the PM postures it used stay (PM keeps its
/// posture memory; another skill may share them). Other skills keep their units, links and names.
pub fn without_skill(learned: &Learned, skill: usize) -> Learned {
    let cb = &learned.cerebellum;
    let units = learned.cerebellum_connections.units();
    let keep: Vec<bool> = (0..units)
        .map(|u| cb.skill_of.get(u).copied().unwrap_or(0) != skill)
        .collect();
    let mut index = vec![usize::MAX; units];
    let mut n = 0;
    for u in 0..units {
        if keep[u] {
            index[u] = n;
            n += 1;
        }
    }
    let mut connections = Connections::new(n);
    for (from, to, l) in learned.cerebellum_connections.sorted() {
        if keep[from] && keep[to] {
            connections.set(index[from], index[to], l.tau, l.weight);
            connections.set_spread(index[from], index[to], l.spread);
        }
    }
    let nodes = cb.pm.up.units();
    let mut pm = crate::drama::Projection::new(n, nodes);
    for (from, to, l) in cb.pm.up.sorted() {
        if keep.get(from).copied().unwrap_or(false) {
            pm.up.set(index[from], to, l.tau, l.weight);
            pm.up.set_spread(index[from], to, l.spread);
        }
    }
    for (from, to, l) in cb.pm.down.sorted() {
        if keep.get(to).copied().unwrap_or(false) {
            pm.down.set(from, index[to], l.tau, l.weight);
            pm.down.set_spread(from, index[to], l.spread);
        }
    }
    let pick = |v: &[f64]| -> Vec<f64> {
        (0..units)
            .filter(|&u| keep[u])
            .map(|u| v.get(u).copied().unwrap_or(0.0))
            .collect()
    };
    let mut skills = cb.skills.clone();
    if skill < skills.len() {
        skills.remove(skill);
    }
    let cerebellum = cerebellum::Cerebellum {
        pm,
        moment: pick(&cb.moment),
        seen: (0..units)
            .filter(|&u| keep[u])
            .map(|u| cb.seen.get(u).copied().unwrap_or(1))
            .collect(),
        pulsed: vec![false; n],
        previous: vec![0.0; n],
        skill_of: (0..units)
            .filter(|&u| keep[u])
            .map(|u| {
                let k = cb.skill_of.get(u).copied().unwrap_or(0);
                if k > skill { k - 1 } else { k }
            })
            .collect(),
        skills,
        refused: cb.refused,
        ..Default::default()
    };
    Learned {
        premotor: learned.premotor.clone(),
        premotor_connections: learned.premotor_connections.clone(),
        cerebellum,
        cerebellum_connections: connections,
    }
}

/// Forget one skill ([`without_skill`]); returns whether the network held it.
pub fn forget_skill(world: &mut World, name: &str) -> bool {
    let Some((learned, _)) = learned(world) else {
        return false;
    };
    let Some(k) = learned.cerebellum.skill_named(name) else {
        return false;
    };
    let next = without_skill(&learned, k);
    install_learned(world, next);
    true
}

/// Rename a skill; refused (with the reason) when the name is taken, empty or too long.
pub fn rename_skill(world: &mut World, from: &str, to: &str) -> Result<(), String> {
    let to = to.trim();
    if to.is_empty() || to.chars().count() > crate::plan::MAX_SKILL_NAME {
        return Err(format!(
            "a skill's name has 1 to {} characters",
            crate::plan::MAX_SKILL_NAME
        ));
    }
    let mut q = world.query::<&mut cerebellum::Cerebellum>();
    let Some(mut cb) = q.iter_mut(world).next() else {
        return Err("no network".into());
    };
    if cb.skill_named(to).is_some() {
        return Err(format!("a skill is already named `{to}`"));
    }
    let Some(k) = cb.skill_named(from) else {
        return Err(format!("no skill is named `{from}`"));
    };
    cb.skills[k].name = to.to_string();
    Ok(())
}

/// Replace the imitator's learned networks by `learned`: the unit entities are respawned to match, the
/// networks take their parameters from the live [`Params`]. Used to load a save and to forget.
pub fn install_learned(world: &mut World, learned: Learned) {
    let params = world.resource::<Params>().clone();
    let mut pm_q = world.query_filtered::<Entity, With<premotor::Premotor>>();
    let mut cb_q = world.query_filtered::<Entity, With<cerebellum::Cerebellum>>();
    let (Some(pm_e), Some(cb_e)) = (pm_q.iter(world).next(), cb_q.iter(world).next()) else {
        return;
    };
    for (network, names) in [
        (
            pm_e,
            (0..learned.premotor.kinds.len())
                .map(|k| premotor::node_label(&learned.premotor, k))
                .collect::<Vec<_>>(),
        ),
        (
            cb_e,
            (0..learned.cerebellum_connections.units())
                .map(|k| format!("cb_{k}"))
                .collect(),
        ),
    ] {
        let old: Vec<Entity> = world
            .get::<crate::neural::LayerNeurons>(network)
            .map(|n| n.entities().to_vec())
            .unwrap_or_default();
        for e in old {
            world.despawn(e);
        }
        // the layer's slice of the old units goes with them: the new units' own values count
        world
            .entity_mut(network)
            .insert(crate::neural::LayerState::default());
        for (index, name) in names.into_iter().enumerate() {
            world.spawn((
                crate::neural::NeuronOf {
                    layer: network,
                    index,
                },
                crate::neural::Activity(0.0),
                crate::neural::Input(0.0),
                crate::neural::NeuronName(name),
            ));
        }
    }
    let mut pm_net = world.get_mut::<DramaNetwork>(pm_e).expect("PM network");
    pm_net.connections = learned.premotor_connections;
    pm_net.params = params.premotor();
    pm_net.learning_gate = false;
    world.entity_mut(pm_e).insert(learned.premotor);
    let mut cb_net = world
        .get_mut::<DramaNetwork>(cb_e)
        .expect("cerebellum network");
    cb_net.connections = learned.cerebellum_connections;
    cb_net.params = params.cerebellum();
    cb_net.learning_gate = false;
    world.entity_mut(cb_e).insert(learned.cerebellum);
}

/// "Forget what was learned": PM back to its innate wiring, an empty cerebellum.
pub fn forget(world: &mut World) {
    let model = world.resource::<BodyModel>().clone();
    install_learned(world, Learned::innate(&model.skeleton));
}
