//! What a finished run reports (`metrics.json`): the measures of its last reproduction against its last
//! observed repetition ([`super::metrics`]), the criteria judged, what was learned, the scene, seed and
//! parameters, and what made the report (schema, version, commit).

use bevy::prelude::*;
use serde::Serialize;

use super::metrics::criteria::{self, Criterion};
use super::metrics::{self, Kind, Measures, Series};
use super::recorder::{Recorder, Take};
use crate::body::BodyModel;
use crate::brain::cerebellum::Cerebellum;
use crate::brain::premotor::Premotor;
use crate::drama::DramaNetwork;
use crate::params::Params;
use crate::schedule::TICK_SECONDS;

/// The version of `metrics.json`'s content: bumped whenever a measure is added or its meaning changes.
/// 1 (implicit): the first wave's measures; 2: per-channel correlations, spurious motion, distinct and
/// extra steps, trajectory RMSE and lag, time warp, the DMP references, the criteria.
pub const METRICS_SCHEMA: u32 = 2;

/// A window as series for the measures.
pub fn series(window: &Take) -> Series {
    Series {
        pattern: window.motor.rows(),
        angles: window.angles.rows(),
        perceived: window.perceived.rows(),
    }
}

/// Everything `metrics.json` holds.
#[derive(Clone, Debug, Serialize)]
pub struct Metrics {
    pub metrics_schema: u32,
    pub mimesis_version: String,
    /// The git commit the build came from (`…-dirty` with local changes), when known.
    pub git_commit: Option<String>,
    pub scene: String,
    pub seed: u64,
    pub demonstration: Kind,
    pub steps_demonstrated: usize,
    pub steps_reproduced: usize,
    pub steps_extra: usize,
    pub order_correct: f64,
    pub onset_timing_error: Option<f64>,
    pub posture_rmse_deg: Option<f64>,
    /// Mean per-neuron Pearson r (scripted demonstrations).
    pub motor_correlation: Option<f64>,
    /// The pooled figure of the first wave (every neuron concatenated; not centred per neuron).
    pub motor_correlation_pooled: Option<f64>,
    /// Mean per-DOF Pearson r at the trajectory's best lag.
    pub joint_correlation: Option<f64>,
    pub spurious_motion_deg: f64,
    pub trajectory_rmse_deg: Option<f64>,
    pub trajectory_lag_s: Option<f64>,
    pub time_warp_rms_s: Option<f64>,
    pub reference_dmp_rmse_deg: Option<f64>,
    pub reference_dmp_perceived_rmse_deg: Option<f64>,
    pub criteria: Vec<Criterion>,
    pub all_criteria_met: bool,
    /// Each involved DOF's range, r and RMSE at the trajectory's best lag.
    pub per_dof: Vec<DofReport>,
    pub learned_pm_m1_connections: usize,
    pub learned_cerebellum_connections: usize,
    pub pm_nodes: usize,
    pub cerebellum_units: usize,
    pub demonstrated_onsets_s: Vec<f64>,
    pub reproduced_onsets_s: Vec<f64>,
    pub parameters: Params,
}

/// The measures of the windows the recorder holds, for the demonstration the world plays.
pub fn measures(world: &World) -> Measures {
    let recorder = world.resource::<Recorder>();
    let demo = series(&recorder.demonstration.done);
    let repro = series(&recorder.reproduction.done);
    let model = world.resource::<BodyModel>();
    let demonstration = world.get_resource::<crate::demonstration::Demonstration>();
    let kind = if demonstration.is_some_and(|d| d.playback.is_some()) {
        Kind::Recorded
    } else {
        Kind::Scripted
    };
    let mask = demonstration
        .map(|d| d.measured_dofs(model.skeleton.dof_count()))
        .unwrap_or_else(|| vec![true; model.skeleton.dof_count()]);
    metrics::measure(&demo, &repro, &mask, kind)
}

/// One involved DOF in `metrics.json`.
#[derive(Clone, Debug, Serialize)]
pub struct DofReport {
    pub dof: String,
    pub range_deg: f64,
    pub r: f64,
    pub rmse_deg: f64,
}

/// Measure a finished run.
pub fn measure(app: &mut App, scene_name: &str, seed: u64) -> (Metrics, Measures) {
    let m = measures(app.world());
    let (pm_links, pm_nodes) = learned_pm(app);
    let (cb_links, cb_units) = learned_cerebellum(app);
    let judged = criteria::criteria(&m);
    let seconds =
        |ticks: &[usize]| -> Vec<f64> { ticks.iter().map(|&t| t as f64 * TICK_SECONDS).collect() };
    let metrics = Metrics {
        metrics_schema: METRICS_SCHEMA,
        mimesis_version: env!("CARGO_PKG_VERSION").to_string(),
        git_commit: option_env!("MIMESIS_GIT_COMMIT").map(String::from),
        scene: scene_name.to_string(),
        seed,
        demonstration: m.kind,
        steps_demonstrated: m.steps_demonstrated,
        steps_reproduced: m.steps_reproduced,
        steps_extra: m.steps_extra,
        order_correct: m.order_correct,
        onset_timing_error: m.onset_timing_error,
        posture_rmse_deg: m.posture_rmse_deg,
        motor_correlation: m.motor_correlation,
        motor_correlation_pooled: m.motor_correlation_pooled,
        joint_correlation: m.joint_correlation,
        spurious_motion_deg: m.spurious_motion_deg,
        trajectory_rmse_deg: m.trajectory_rmse_deg,
        trajectory_lag_s: m.trajectory_lag_s,
        time_warp_rms_s: m.time_warp_rms_s,
        reference_dmp_rmse_deg: m.reference_dmp_rmse_deg,
        reference_dmp_perceived_rmse_deg: m.reference_dmp_perceived_rmse_deg,
        all_criteria_met: criteria::all_met(&judged),
        per_dof: m
            .per_dof
            .iter()
            .map(|d| DofReport {
                dof: app.world().resource::<BodyModel>().skeleton.dofs[d.dof]
                    .name
                    .clone(),
                range_deg: d.range_deg,
                r: d.r,
                rmse_deg: d.rmse_deg,
            })
            .collect(),
        criteria: judged,
        learned_pm_m1_connections: pm_links,
        learned_cerebellum_connections: cb_links,
        pm_nodes,
        cerebellum_units: cb_units,
        demonstrated_onsets_s: seconds(&m.demonstrated_onsets),
        reproduced_onsets_s: seconds(&m.reproduced_onsets),
        parameters: app.world().resource::<Params>().clone(),
    };
    (metrics, m)
}

/// Learned M1 ↔ PM links (beyond the innate ones) and the number of PM nodes.
pub fn learned_pm(app: &mut App) -> (usize, usize) {
    let mut q = app.world_mut().query::<&Premotor>();
    let innate =
        crate::brain::premotor::innate_wiring(&app.world().resource::<BodyModel>().skeleton)
            .m1
            .count();
    q.iter(app.world())
        .next()
        .map(|pm| (pm.m1.count().saturating_sub(innate), pm.kinds.len()))
        .unwrap_or((0, 0))
}

/// Learned cerebellar links (internal and with PM) and the number of units.
pub fn learned_cerebellum(app: &mut App) -> (usize, usize) {
    let mut q = app.world_mut().query::<(&DramaNetwork, &Cerebellum)>();
    q.iter(app.world())
        .next()
        .map(|(n, c)| (n.connections.count() + c.pm.count(), n.connections.units()))
        .unwrap_or((0, 0))
}
