//! The imitator's brain (Billard & Matarić 2000 §2, Figs. 1–2): seven modules, one plugin each —
//! temporal cortex ([`temporal_cortex`], with the eyes in [`vision`]), [`attention`], primary motor cortex
//! ([`motor_cortex`]), premotor cortex ([`premotor`]), [`cerebellum`], [`spinal_cord`] and [`drive`].
//! Every neuron is an entity of its module's layer (see [`crate::neural`]).
//!
//! Data flow within one tick: vision → attention → TC → M1 layer 1 → (PM and cerebellum inputs) → DRAMA →
//! (cerebellum and PM competition, projection learning, PM readout) → M1 layer 2 → spinal cord →
//! muscles. The imitatee has a spinal cord too; the demonstration drives it.

pub mod attention;
pub mod cerebellum;
pub mod drive;
pub mod motor_cortex;
pub mod premotor;
pub mod spinal_cord;
pub mod temporal_cortex;
pub mod vision;

use bevy::prelude::*;

use crate::body::{Avatar, Avatars, BodyModel};
use crate::drama::DramaNetwork;
use crate::neural::{Layers, spawn_layer};
use crate::params::Params;
use crate::schedule::TickSystems;

/// Order inside [`TickSystems::Associate`].
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AssociateSystems {
    /// A new trial resets activities; parameters reach the networks.
    Reset,
    Cerebellum,
    Premotor,
}

/// Order inside [`TickSystems::Command`].
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CommandSystems {
    Cerebellum,
    Premotor,
    Readout,
    MotorCortex,
}

/// The imitator's brain and both spinal cords.
pub struct BrainPlugin;

impl Plugin for BrainPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<crate::rng::SimRng>()
            .configure_sets(
                FixedUpdate,
                (
                    AssociateSystems::Reset,
                    AssociateSystems::Cerebellum,
                    AssociateSystems::Premotor,
                )
                    .chain()
                    .in_set(TickSystems::Associate),
            )
            .configure_sets(
                FixedUpdate,
                (
                    CommandSystems::Cerebellum,
                    CommandSystems::Premotor,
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
                spinal_cord::SpinalCordPlugin,
            ))
            .add_systems(Startup, spawn_brain)
            .add_systems(
                FixedUpdate,
                (new_trial, sync_parameters)
                    .chain()
                    .in_set(AssociateSystems::Reset),
            );
    }
}

/// Spawn every module's layers.
pub fn spawn_brain(
    mut commands: Commands,
    model: Res<BodyModel>,
    params: Res<Params>,
    avatars: Option<Res<Avatars>>,
) {
    let sk = &model.skeleton;
    commands.spawn((Name::new("vision"), vision::Vision::new()));
    commands.spawn((Name::new("attention"), attention::Attention::default()));
    let tc = spawn_layer(
        &mut commands,
        "temporal_cortex",
        temporal_cortex::cell_names(sk),
    );
    commands.entity(tc).insert(temporal_cortex::TemporalCortex {
        frames: temporal_cortex::frame_points(sk),
        perceived: vec![0.0; sk.dof_count()],
    });
    let layer1 = spawn_layer(&mut commands, "m1_layer1", motor_cortex::layer_names(sk));
    let layer2 = spawn_layer(&mut commands, "m1_layer2", motor_cortex::layer_names(sk));
    let triggers = spawn_layer(
        &mut commands,
        "m1_triggers",
        spinal_cord::PRIMITIVES
            .iter()
            .map(|p| format!("trigger_{p}")),
    );
    commands.spawn((
        Name::new("primary_motor_cortex"),
        motor_cortex::MotorCortex {
            layer1,
            layer2,
            triggers,
            commanding: false,
        },
    ));
    premotor::spawn_premotor(&mut commands, sk, params.premotor());
    let cb =
        crate::drama::spawn_network(&mut commands, "cerebellum", params.cerebellum(), 0, |k| {
            format!("cb_{k}")
        });
    let cerebellum = cerebellum::Cerebellum {
        pm: crate::drama::Projection::new(0, spinal_cord::PRIMITIVES.len()),
        ..Default::default()
    };
    commands.entity(cb).insert(cerebellum);
    if let Some(avatars) = avatars {
        for avatar in [avatars.imitatee, avatars.imitator] {
            let posture = spawn_layer(
                &mut commands,
                "spinal_posture",
                sk.dofs
                    .iter()
                    .flat_map(|d| [format!("{}+", d.name), format!("{}-", d.name)]),
            );
            let primitives = spawn_layer(
                &mut commands,
                "spinal_commands",
                spinal_cord::PRIMITIVES
                    .iter()
                    .map(|p| format!("command_{p}")),
            );
            commands.entity(avatar).insert(spinal_cord::SpinalCord {
                posture,
                commands: primitives,
                cpg: spinal_cord::HalfCentre::default(),
                walking: false,
            });
        }
    }
}

/// A new trial (a repetition of the demonstration, or a reproduction) starts from silence: PM and the
/// cerebellum are reset, attention forgets. A reproduction starts both avatars from the canonical rest
/// state — the settled rest posture with no velocity, spinal cords holding rest, motor neurons at their
/// rest drive — so
/// that what it does depends only on what was learned (a reproduction from a saved network is then
/// bit-identical to the one that followed the observation).
#[allow(clippy::type_complexity, clippy::too_many_arguments)]
fn new_trial(
    drive: Res<drive::Drive>,
    model: Res<BodyModel>,
    params: Res<Params>,
    avatars: Option<Res<Avatars>>,
    mut networks: Query<Entity, With<DramaNetwork>>,
    mut cb: Query<&mut cerebellum::Cerebellum>,
    mut attention: Query<&mut attention::Attention>,
    mut cords: Query<(&Avatar, &mut spinal_cord::SpinalCord)>,
    mut segments: Query<(
        &crate::body::Segment,
        &mut crate::body::JointState,
        &mut crate::body::MotorNeurons,
    )>,
    rest: Option<Res<spinal_cord::RestState>>,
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
        c.occurrence = 0;
    }
    for mut a in &mut attention {
        a.reset();
    }
    if drive.phase == drive::Phase::Reproduce && avatars.is_some() {
        for (_, mut cord) in &mut cords {
            let n = layers.len(cord.posture);
            layers.set_activities(cord.posture, &vec![0.0; n]);
            let m = layers.len(cord.commands);
            layers.set_activities(cord.commands, &vec![0.0; m]);
            layers.set_inputs(cord.commands, &vec![0.0; m]);
            cord.walking = false;
            cord.cpg = spinal_cord::HalfCentre::default();
        }
        for (segment, mut joint, mut mn) in &mut segments {
            if let Some(rest) = rest.as_ref() {
                rest.apply(&model, segment.index, &mut joint);
            }
            spinal_cord::rest_drive(&model, &params, segment.index, &mut mn);
        }
    }
}

/// The live parameters reach the DRAMA networks.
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

/// Replace the imitator's learned networks (PM and cerebellum, with their projections) by `restored`:
/// the unit entities are respawned to match. Used to load a save and to forget.
pub fn install_networks(world: &mut World, restored: crate::persist::Restored, params: &Params) {
    let mut pm_q = world.query_filtered::<Entity, With<premotor::Premotor>>();
    let mut cb_q = world.query_filtered::<Entity, With<cerebellum::Cerebellum>>();
    let (Some(pm_e), Some(cb_e)) = (pm_q.iter(world).next(), cb_q.iter(world).next()) else {
        return;
    };
    for (network, units, names) in [
        (
            pm_e,
            restored.premotor.kinds.len(),
            (0..restored.premotor.kinds.len())
                .map(|k| premotor::node_label(&restored.premotor, k))
                .collect::<Vec<_>>(),
        ),
        (
            cb_e,
            restored.cerebellum_connections.units(),
            (0..restored.cerebellum_connections.units())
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
        for (index, name) in names.into_iter().enumerate().take(units) {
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
    pm_net.connections = restored.premotor_connections;
    pm_net.params = params.premotor();
    pm_net.learning_gate = false;
    world.entity_mut(pm_e).insert(restored.premotor);
    let mut cb_net = world
        .get_mut::<DramaNetwork>(cb_e)
        .expect("cerebellum network");
    cb_net.connections = restored.cerebellum_connections;
    cb_net.params = params.cerebellum();
    cb_net.learning_gate = false;
    world.entity_mut(cb_e).insert(restored.cerebellum);
}

/// "Forget what was learned": PM back to its innate wiring, an empty cerebellum.
pub fn forget(world: &mut World) {
    let model = world.resource::<BodyModel>().clone();
    let params = world.resource::<Params>().clone();
    let pm = premotor::innate_wiring(&model.skeleton);
    let units = pm.kinds.len();
    let cb = cerebellum::Cerebellum {
        pm: crate::drama::Projection::new(0, units),
        ..Default::default()
    };
    install_networks(
        world,
        crate::persist::Restored {
            premotor: pm,
            premotor_connections: crate::drama::Connections::new(units),
            cerebellum: cb,
            cerebellum_connections: crate::drama::Connections::new(0),
        },
        &params,
    );
}

/// A snapshot of what the imitator learned, for a save file.
pub fn snapshot_networks(
    world: &mut World,
    scene: Option<crate::persist::SceneOrigin>,
) -> Option<crate::persist::SaveFile> {
    let tick = world.resource::<crate::schedule::SimClock>().tick;
    let params = world.resource::<Params>().clone();
    let mut pm_q = world.query::<(&DramaNetwork, &premotor::Premotor)>();
    let (pm_net, pm) = pm_q.iter(world).next()?;
    let (pm_net, pm) = (pm_net.clone(), pm.clone());
    let mut cb_q = world.query::<(&DramaNetwork, &cerebellum::Cerebellum)>();
    let (cb_net, cb) = cb_q.iter(world).next()?;
    Some(crate::persist::snapshot(
        &pm_net, &pm, cb_net, cb, &params, scene, tick,
    ))
}
