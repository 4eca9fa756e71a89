//! The simulation's one random generator, seeded from the scene, so that a scene and seed give
//! bit-identical runs.

use bevy::prelude::Resource;
use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;

/// The seeded generator (observation noise is its only consumer).
#[derive(Resource, Debug)]
pub struct SimRng(pub ChaCha8Rng);

impl SimRng {
    pub fn seeded(seed: u64) -> Self {
        Self(ChaCha8Rng::seed_from_u64(seed))
    }
}

impl Default for SimRng {
    fn default() -> Self {
        Self::seeded(0)
    }
}
