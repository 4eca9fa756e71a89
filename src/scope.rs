//! What a scene spawns, and one way to take it all away again: every top-level entity a scene's
//! installation spawns (the avatars, every neural layer, the brain's modules) carries [`SceneScoped`];
//! [`despawn_scene`] removes them (their children and neurons go with them). This is the idea of Bevy's
//! `DespawnOnExit` without states — headless runs have no `StatesPlugin` — so that opening another scene
//! clears the previous one without a hand-kept list of what it spawned.

use bevy::prelude::*;

/// An entity that belongs to the installed scene.
#[derive(Component, Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SceneScoped;

/// Despawn every entity of the installed scene (with its descendants and related neurons).
pub fn despawn_scene(world: &mut World) {
    let doomed: Vec<Entity> = world
        .query_filtered::<Entity, With<SceneScoped>>()
        .iter(world)
        .collect();
    for e in doomed {
        if let Ok(entity) = world.get_entity_mut(e) {
            entity.despawn();
        }
    }
}
