//! Taking what the imitator learned out of the world as a save file, and installing a save file into it
//! (beside the format, so that the two stay one pair).

use bevy::prelude::*;

use super::{
    FORMAT_VERSION, M1_CELLS, SaveFile, SavedCerebellum, SavedLink, SavedNode, SavedPremotor,
    SceneOrigin,
};
use crate::body::primitives::PRIMITIVES;
use crate::body::skeleton::SKELETON_ID;
use crate::brain::premotor::{NodeKind, Premotor};
use crate::brain::{Learned, cerebellum};
use crate::drama::kernel::{Connections, Projection};
use crate::params::Params;

fn links_of(c: &Connections) -> Vec<SavedLink> {
    c.sorted()
        .into_iter()
        .map(|(from, to, l)| SavedLink {
            from,
            to,
            tau: l.tau,
            weight: l.weight,
            spread: l.spread,
        })
        .collect()
}

/// Everything the imitator has learned now, as a save file (None without a brain).
pub fn take(world: &mut World, scene: Option<SceneOrigin>) -> Option<SaveFile> {
    let tick = world.resource::<crate::schedule::SimClock>().tick;
    let params = world.resource::<Params>().clone();
    let (learned, [pm_params, cb_params]) = crate::brain::learned(world)?;
    let pm = &learned.premotor;
    let cb = &learned.cerebellum;
    Some(SaveFile {
        format_version: FORMAT_VERSION,
        skeleton: SKELETON_ID.to_string(),
        scene,
        saved_at_tick: tick,
        parameters: params,
        premotor: SavedPremotor {
            decay: pm_params.decay,
            floor: pm_params.floor,
            units: pm.kinds.len(),
            nodes: pm
                .kinds
                .iter()
                .map(|k| match k {
                    NodeKind::Innate(i) => SavedNode::Innate(PRIMITIVES[*i].to_string()),
                    NodeKind::Learned => SavedNode::Learned,
                })
                .collect(),
            links: links_of(&learned.premotor_connections),
            m1_up: links_of(&pm.m1.up),
            m1_down: links_of(&pm.m1.down),
            triggers: links_of(&pm.triggers),
        },
        cerebellum: SavedCerebellum {
            decay: cb_params.decay,
            floor: cb_params.floor,
            units: learned.cerebellum_connections.units(),
            links: links_of(&learned.cerebellum_connections),
            pm_up: links_of(&cb.pm.up),
            pm_down: links_of(&cb.pm.down),
            moments: {
                let mut m = cb.moment.clone();
                m.resize(learned.cerebellum_connections.units(), 0.0);
                m
            },
            seen: {
                let mut n = cb.seen.clone();
                n.resize(learned.cerebellum_connections.units(), 1);
                n
            },
            skills: saved_skills(cb, learned.cerebellum_connections.units()),
        },
    })
}

/// The cerebellum's skills as saved: each with its units and the PM nodes they lead to (a unit no
/// skill claims, which only a network restored from an older format could have, is the first skill's).
fn saved_skills(cb: &cerebellum::Cerebellum, units: usize) -> Vec<super::SavedSkill> {
    let mut skills: Vec<super::SavedSkill> = cb
        .skills
        .iter()
        .map(|k| super::SavedSkill {
            name: k.name.clone(),
            learned_from: k.learned_from.clone(),
            units: Vec::new(),
            pm_nodes: Vec::new(),
        })
        .collect();
    if skills.is_empty() && units > 0 {
        skills.push(super::SavedSkill {
            name: crate::plan::MAIN_SKILL.into(),
            learned_from: String::new(),
            units: Vec::new(),
            pm_nodes: Vec::new(),
        });
    }
    for u in 0..units {
        let k = cb
            .skill_of
            .get(u)
            .copied()
            .unwrap_or(0)
            .min(skills.len() - 1);
        skills[k].units.push(u);
    }
    for k in &mut skills {
        k.pm_nodes = cb.nodes_of(&k.units);
    }
    skills
}

/// Install a checked save file: its parameters become the live ones and its networks replace the
/// imitator's.
pub fn install(world: &mut World, file: &SaveFile) {
    world.insert_resource(file.parameters.clone());
    crate::brain::install_learned(world, restore(file));
}

fn connections(units: usize, links: &[SavedLink]) -> Connections {
    let mut c = Connections::new(units);
    let pairs: Vec<(usize, usize, f64)> = links.iter().map(|l| (l.from, l.to, l.tau)).collect();
    // Build in one merge, then set the exact weights.
    c.reinforce(&pairs, 1.0);
    for l in links {
        c.set(l.from, l.to, l.tau, l.weight);
        c.set_spread(l.from, l.to, l.spread);
    }
    c
}

/// Build the networks from a checked file.
pub fn restore(s: &SaveFile) -> Learned {
    let p = &s.premotor;
    let c = &s.cerebellum;
    let kinds = p
        .nodes
        .iter()
        .map(|n| match n {
            SavedNode::Innate(name) => {
                NodeKind::Innate(crate::body::primitives::primitive_index(name).unwrap_or(0))
            }
            SavedNode::Learned => NodeKind::Learned,
        })
        .collect();
    let premotor = Premotor {
        m1: Projection {
            up: connections(p.units, &p.m1_up),
            down: connections(M1_CELLS, &p.m1_down),
        },
        triggers: connections(PRIMITIVES.len(), &p.triggers),
        kinds,
        posture_event: None,
        refused: 0,
    };
    let cerebellum = cerebellum::Cerebellum {
        pm: Projection {
            up: connections(p.units, &c.pm_up),
            down: connections(c.units, &c.pm_down),
        },
        previous: vec![0.0; c.units],
        moment: c.moments.clone(),
        seen: c.seen.clone(),
        pulsed: vec![false; c.units],
        skills: c
            .skills
            .iter()
            .map(|k| cerebellum::Skill {
                name: k.name.clone(),
                learned_from: k.learned_from.clone(),
            })
            .collect(),
        skill_of: {
            let mut of = vec![0; c.units];
            for (k, skill) in c.skills.iter().enumerate() {
                for &u in &skill.units {
                    if let Some(slot) = of.get_mut(u) {
                        *slot = k;
                    }
                }
            }
            of
        },
        ..Default::default()
    };
    Learned {
        premotor,
        premotor_connections: connections(p.units, &p.links),
        cerebellum,
        cerebellum_connections: connections(c.units, &c.links),
    }
}

/// Units of each network in [`largest_network`].
pub const LARGE: usize = 256;

/// The largest network the bounds allow: every PM node and cerebellar unit linked to every other and to
/// every M1 cell. For tests and benchmarks of saving and loading.
pub fn largest_network() -> SaveFile {
    let pm_units = LARGE;
    let cb_units = LARGE;
    let all = |from_n: usize, to_n: usize, same: bool| -> Vec<SavedLink> {
        let mut v = Vec::with_capacity(from_n * to_n);
        for from in 0..from_n {
            for to in 0..to_n {
                if !(same && from == to) {
                    v.push(SavedLink {
                        from,
                        to,
                        tau: 0.5 + (from * 7 + to) as f64 * 1e-6,
                        weight: 1.0 + (to % 5) as f64,
                        spread: 0.0,
                    });
                }
            }
        }
        v
    };
    SaveFile {
        format_version: FORMAT_VERSION,
        skeleton: SKELETON_ID.to_string(),
        scene: None,
        saved_at_tick: 0,
        parameters: Params::default(),
        premotor: SavedPremotor {
            decay: 0.0,
            floor: 0.01,
            units: pm_units,
            nodes: (0..pm_units)
                .map(|k| {
                    PRIMITIVES
                        .get(k)
                        .map(|p| SavedNode::Innate(p.to_string()))
                        .unwrap_or(SavedNode::Learned)
                })
                .collect(),
            links: all(pm_units, pm_units, true),
            m1_up: all(M1_CELLS, pm_units, false),
            m1_down: all(pm_units, M1_CELLS, false),
            triggers: all(pm_units, PRIMITIVES.len(), false),
        },
        cerebellum: SavedCerebellum {
            decay: Params::default().cerebellum_decay,
            floor: Params::default().cerebellum_floor,
            units: cb_units,
            links: all(cb_units, cb_units, true),
            pm_up: all(cb_units, pm_units, false),
            pm_down: all(pm_units, cb_units, false),
            moments: (0..cb_units).map(|k| k as f64 * 10.0).collect(),
            seen: vec![3; cb_units],
            // sixteen skills of sixteen units each
            skills: (0..cb_units.div_ceil(16))
                .map(|k| super::SavedSkill {
                    name: format!("skill_{k}"),
                    learned_from: "largest".into(),
                    units: (16 * k..(16 * k + 16).min(cb_units)).collect(),
                    pm_nodes: (0..pm_units).collect(),
                })
                .collect(),
        },
    }
}
