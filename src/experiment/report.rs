//! What a finished run reports (`metrics.json`): the measures of its last reproduction against its last
//! observed repetition ([`super::metrics`]), the criteria judged, what was learned, the scene, seed and
//! parameters, and what made the report (schema, version, commit).

use std::collections::BTreeMap;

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
/// extra steps, trajectory RMSE and lag, time warp, the DMP references, the criteria; 3: a repertoire's
/// `skills` and `recognition` (scenes of named skills), `cerebellum_refused` and `pm_refused` (when not 0);
/// 4: a scripted step's size judged on the joint angles (≥ 2°), not on the motor neurons (≥ 0.01).
pub const METRICS_SCHEMA: u32 = 4;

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
    /// A scene of named skills: each skill's measures (its last reproduction against its last
    /// observed repetition). The top-level measures are then the last reproduced skill's.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub skills: BTreeMap<String, SkillReport>,
    /// Every cue shown: what was recognised, and how the completion compares with the skill's rest.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub recognition: Vec<RecognitionReport>,
    /// Onsets and postures refused because the cerebellum's or PM's pool was full (written when not 0).
    #[serde(skip_serializing_if = "is_zero")]
    pub cerebellum_refused: u32,
    #[serde(skip_serializing_if = "is_zero")]
    pub pm_refused: u32,
}

fn is_zero(n: &u32) -> bool {
    *n == 0
}

/// One skill's measures in `metrics.json`.
#[derive(Clone, Debug, Serialize)]
pub struct SkillReport {
    pub learned_from: String,
    pub cerebellar_units: usize,
    pub pm_nodes: usize,
    pub steps_demonstrated: usize,
    pub steps_reproduced: usize,
    pub steps_extra: usize,
    pub order_correct: f64,
    pub onset_timing_error: Option<f64>,
    pub posture_rmse_deg: Option<f64>,
    pub motor_correlation: Option<f64>,
    pub joint_correlation: Option<f64>,
    pub spurious_motion_deg: f64,
    pub trajectory_rmse_deg: Option<f64>,
    pub all_criteria_met: bool,
}

/// One cue in `metrics.json`.
#[derive(Clone, Debug, Serialize)]
pub struct RecognitionReport {
    pub shown: String,
    /// The skill recognised, or `"unknown"`.
    pub recognised: String,
    pub confidence: f64,
    /// Postures seen when the answer stood.
    pub steps_seen: usize,
    pub completion: Option<Completion>,
}

/// A completion against the rest of the skill's demonstration (after the cue).
#[derive(Clone, Debug, Serialize)]
pub struct Completion {
    pub steps_demonstrated: usize,
    pub steps_reproduced: usize,
    pub steps_extra: usize,
    pub order_correct: f64,
    pub onset_timing_error: Option<f64>,
    pub posture_rmse_deg: Option<f64>,
}

/// Ticks before a cue's end where the completion is judged from (so the demonstration's next step starts
/// after a quiet stretch, as the measures' onsets need).
pub const COMPLETION_LEAD_TICKS: usize = 20;

/// A take's rows from `from` on, as series.
fn tail(window: &Take, from: usize) -> Series {
    let s = series(window);
    let cut = |v: Vec<Vec<f64>>| v.into_iter().skip(from).collect::<Vec<_>>();
    Series {
        pattern: cut(s.pattern),
        angles: cut(s.angles),
        perceived: Vec::new(),
    }
}

/// The kind and measured DOF of a demonstration.
fn kind_and_mask(
    d: Option<&crate::demonstration::Demonstration>,
    dofs: usize,
) -> (Kind, Vec<bool>) {
    let kind = if d.is_some_and(|d| d.playback.is_some()) {
        Kind::Recorded
    } else {
        Kind::Scripted
    };
    let mask = d
        .map(|d| d.measured_dofs(dofs))
        .unwrap_or_else(|| vec![true; dofs]);
    (kind, mask)
}

/// Whether the world's scene names its skills (`demonstrations`), so `metrics.json` reports them.
fn named_skills(world: &World) -> bool {
    world.get_resource::<crate::plan::Drive>().is_some_and(|d| {
        d.skills.len() > 1
            || d.skills
                .first()
                .is_some_and(|s| s.name != crate::plan::MAIN_SKILL)
    })
}

/// The demonstration of the drive's skill `k`.
fn skill_demonstration(world: &World, k: usize) -> Option<&crate::demonstration::Demonstration> {
    world
        .get_resource::<crate::demonstration::Demonstrations>()
        .and_then(|d| d.skills.get(k))
        .map(|(_, d)| d)
        .or_else(|| world.get_resource::<crate::demonstration::Demonstration>())
}

/// The demonstration and reproduction the measures compare: the last reproduced skill's takes when
/// the scene names its skills, else the recorder's latest windows.
pub fn measured_series(world: &World) -> (Series, Series) {
    let recorder = world.resource::<Recorder>();
    if named_skills(world)
        && let Some(k) = recorder.last_reproduced
    {
        let takes = recorder.skills.get(k).cloned().unwrap_or_default();
        return (series(&takes.demonstration), series(&takes.reproduction));
    }
    (
        series(&recorder.demonstration.done),
        series(&recorder.reproduction.done),
    )
}

/// The measures of the windows the recorder holds, for the demonstration the world plays.
pub fn measures(world: &World) -> Measures {
    let recorder = world.resource::<Recorder>();
    let dofs = world.resource::<BodyModel>().skeleton.dof_count();
    if named_skills(world)
        && let Some(k) = recorder.last_reproduced
    {
        return skill_measures(world, k);
    }
    let demo = series(&recorder.demonstration.done);
    let repro = series(&recorder.reproduction.done);
    let (kind, mask) = kind_and_mask(
        world.get_resource::<crate::demonstration::Demonstration>(),
        dofs,
    );
    metrics::measure(&demo, &repro, &mask, kind)
}

/// The measures of skill `k`'s last reproduction against its last observed repetition.
pub fn skill_measures(world: &World, k: usize) -> Measures {
    let recorder = world.resource::<Recorder>();
    let dofs = world.resource::<BodyModel>().skeleton.dof_count();
    let takes = recorder.skills.get(k).cloned().unwrap_or_default();
    let (kind, mask) = kind_and_mask(skill_demonstration(world, k), dofs);
    metrics::measure(
        &series(&takes.demonstration),
        &series(&takes.reproduction),
        &mask,
        kind,
    )
}

/// Every skill's measures (those reproduced and observed), by name.
fn skill_reports(world: &mut World) -> BTreeMap<String, SkillReport> {
    if !named_skills(world) {
        return BTreeMap::new();
    }
    let names: Vec<String> = world
        .resource::<crate::plan::Drive>()
        .skills
        .iter()
        .map(|s| s.name.clone())
        .collect();
    let cb = {
        let mut q = world.query::<(&DramaNetwork, &Cerebellum)>();
        q.iter(world)
            .next()
            .map(|(n, c)| (c.clone(), n.params.theta))
    };
    let mut out = BTreeMap::new();
    for (k, name) in names.iter().enumerate() {
        let recorder = world.resource::<Recorder>();
        let Some(t) = recorder.skills.get(k) else {
            continue;
        };
        if t.reproduction.is_empty() || t.demonstration.is_empty() {
            continue;
        }
        let m = skill_measures(world, k);
        let (learned_from, units, nodes) = cb
            .as_ref()
            .and_then(|(c, theta)| {
                let s = c.skill_named(name)?;
                let chain = c.chain(s, *theta);
                let nodes = c.nodes_of(&chain).len();
                Some((c.skills[s].learned_from.clone(), chain.len(), nodes))
            })
            .unwrap_or_default();
        out.insert(
            name.clone(),
            SkillReport {
                learned_from,
                cerebellar_units: units,
                pm_nodes: nodes,
                steps_demonstrated: m.steps_demonstrated,
                steps_reproduced: m.steps_reproduced,
                steps_extra: m.steps_extra,
                order_correct: m.order_correct,
                onset_timing_error: m.onset_timing_error,
                posture_rmse_deg: m.posture_rmse_deg,
                motor_correlation: m.motor_correlation,
                joint_correlation: m.joint_correlation,
                spurious_motion_deg: m.spurious_motion_deg,
                trajectory_rmse_deg: m.trajectory_rmse_deg,
                all_criteria_met: criteria::all_met(&criteria::criteria(&m)),
            },
        );
    }
    out
}

/// Every cue's recognition and completion.
pub fn recognition_reports(world: &World) -> Vec<RecognitionReport> {
    let recorder = world.resource::<Recorder>();
    let drive = world.resource::<crate::plan::Drive>();
    let dofs = world.resource::<BodyModel>().skeleton.dof_count();
    recorder
        .recognitions
        .iter()
        .map(|cue| {
            let shown = drive
                .skills
                .get(cue.shown)
                .map(|s| s.name.clone())
                .unwrap_or_default();
            let completion = cue.complete.then(|| {
                let from = (cue.cue_ticks as usize).saturating_sub(COMPLETION_LEAD_TICKS);
                let demo = recorder
                    .skills
                    .get(cue.shown)
                    .map(|t| tail(&t.demonstration, from))
                    .unwrap_or_default();
                let repro = tail(&cue.imitator, from);
                let (kind, mask) = kind_and_mask(skill_demonstration(world, cue.shown), dofs);
                let m = metrics::measure(&demo, &repro, &mask, kind);
                Completion {
                    steps_demonstrated: m.steps_demonstrated,
                    steps_reproduced: m.steps_reproduced,
                    steps_extra: m.steps_extra,
                    order_correct: m.order_correct,
                    onset_timing_error: m.onset_timing_error,
                    posture_rmse_deg: m.posture_rmse_deg,
                }
            });
            RecognitionReport {
                shown,
                recognised: cue
                    .recognised
                    .as_ref()
                    .map(|r| r.0.clone())
                    .unwrap_or_else(|| "unknown".into()),
                confidence: cue.recognised.as_ref().map(|r| r.1).unwrap_or(0.0),
                steps_seen: cue.steps_seen,
                completion,
            }
        })
        .collect()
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
        skills: skill_reports(app.world_mut()),
        recognition: recognition_reports(app.world()),
        cerebellum_refused: {
            let mut q = app.world_mut().query::<&Cerebellum>();
            q.iter(app.world()).next().map(|c| c.refused).unwrap_or(0)
        },
        pm_refused: {
            let mut q = app.world_mut().query::<&Premotor>();
            q.iter(app.world()).next().map(|p| p.refused).unwrap_or(0)
        },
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
