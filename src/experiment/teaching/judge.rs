//! *Compare*: the measures of the last reproduction, computed once when it ends (the figures
//! `metrics.json` reports for that skill), for the Teach panel.

use bevy::prelude::*;

use crate::experiment::metrics::Measures;
use crate::experiment::recorder::Recorder;

/// The last reproduction judged.
#[derive(Resource, Clone, Debug, Default)]
pub struct Judgement {
    /// The skill reproduced, its measures, and the tick its reproduction started.
    pub last: Option<(String, Measures, u64)>,
}

/// Judge a reproduction once its window is complete.
pub fn judge(world: &mut World) {
    let Some(recorder) = world.get_resource::<Recorder>() else {
        return;
    };
    let Some(k) = recorder.last_reproduced else {
        return;
    };
    let Some(take) = recorder.skills.get(k) else {
        return;
    };
    let start = take.reproduction.start_tick;
    if take.reproduction.is_empty()
        || take.demonstration.is_empty()
        || world
            .resource::<Judgement>()
            .last
            .as_ref()
            .is_some_and(|(_, _, s)| *s == start)
    {
        return;
    }
    let name = world
        .resource::<crate::plan::Drive>()
        .skills
        .get(k)
        .map(|s| s.name.clone())
        .unwrap_or_default();
    let m = crate::experiment::report::skill_measures(world, k);
    world.resource_mut::<Judgement>().last = Some((name, m, start));
}
