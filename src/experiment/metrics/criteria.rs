//! The criteria of imitation, defined once: what "all criteria met" means in `mimesis run`'s
//! `metrics.json`, in `mimesis sweep`'s table, in the lab and in the tests.
//!
//! * Scripted demonstrations: every step reproduced and in order (`order_correct` = 1,
//!   `steps_reproduced` = `steps_demonstrated`), no extra step, `onset_timing_error` ≤ 0.10,
//!   `posture_rmse_deg` ≤ 10°, `spurious_motion_deg` ≤ 3°.
//! * Recordings (continuous human motion, whose steps are the motion's own segmentation):
//!   `order_correct` ≥ 0.9, `joint_correlation` ≥ 0.9, `trajectory_rmse_deg` ≤ 8° and at most 3 times
//!   the DMP reference's (4 times for a demonstration shorter than 3 s), `spurious_motion_deg` ≤ 3°;
//!   extra steps are reported, not judged.

use serde::{Deserialize, Serialize};

use super::{Kind, Measures};

pub const TIMING_MAX: f64 = 0.10;
pub const POSTURE_MAX_DEG: f64 = 10.0;
pub const SPURIOUS_MAX_DEG: f64 = 3.0;
pub const RECORDED_ORDER_MIN: f64 = 0.9;
pub const RECORDED_CORRELATION_MIN: f64 = 0.9;
pub const TRAJECTORY_MAX_DEG: f64 = 8.0;
/// The trajectory RMSE may be this many times the DMP reference's…
pub const DMP_FACTOR: f64 = 3.0;
/// … or this many for a demonstration shorter than [`SHORT_S`].
pub const DMP_FACTOR_SHORT: f64 = 4.0;
pub const SHORT_S: f64 = 3.0;

/// One criterion: its name, the bound, the value measured and whether it is met.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Criterion {
    pub name: String,
    pub bound: String,
    pub value: Option<f64>,
    pub met: bool,
}

fn criterion(name: &str, bound: String, value: Option<f64>, met: bool) -> Criterion {
    Criterion {
        name: name.to_string(),
        bound,
        value,
        met,
    }
}

/// The criteria that apply to these measures, each judged.
pub fn criteria(m: &Measures) -> Vec<Criterion> {
    let mut out = vec![criterion(
        "spurious_motion_deg",
        format!("≤ {SPURIOUS_MAX_DEG}"),
        Some(m.spurious_motion_deg),
        m.spurious_motion_deg <= SPURIOUS_MAX_DEG,
    )];
    match m.kind {
        Kind::Scripted => {
            out.push(criterion(
                "order_correct",
                "= 1".into(),
                Some(m.order_correct),
                m.order_correct == 1.0,
            ));
            out.push(criterion(
                "steps_reproduced",
                format!("= {}", m.steps_demonstrated),
                Some(m.steps_reproduced as f64),
                m.steps_demonstrated > 0 && m.steps_reproduced == m.steps_demonstrated,
            ));
            out.push(criterion(
                "steps_extra",
                "= 0".into(),
                Some(m.steps_extra as f64),
                m.steps_extra == 0,
            ));
            out.push(criterion(
                "onset_timing_error",
                format!("≤ {TIMING_MAX}"),
                m.onset_timing_error,
                m.onset_timing_error.is_some_and(|t| t <= TIMING_MAX),
            ));
            out.push(criterion(
                "posture_rmse_deg",
                format!("≤ {POSTURE_MAX_DEG}"),
                m.posture_rmse_deg,
                m.posture_rmse_deg.is_some_and(|p| p <= POSTURE_MAX_DEG),
            ));
        }
        Kind::Recorded => {
            out.push(criterion(
                "order_correct",
                format!("≥ {RECORDED_ORDER_MIN}"),
                Some(m.order_correct),
                m.order_correct >= RECORDED_ORDER_MIN,
            ));
            out.push(criterion(
                "joint_correlation",
                format!("≥ {RECORDED_CORRELATION_MIN}"),
                m.joint_correlation,
                m.joint_correlation
                    .is_some_and(|r| r >= RECORDED_CORRELATION_MIN),
            ));
            out.push(criterion(
                "trajectory_rmse_deg",
                format!("≤ {TRAJECTORY_MAX_DEG}"),
                m.trajectory_rmse_deg,
                m.trajectory_rmse_deg
                    .is_some_and(|e| e <= TRAJECTORY_MAX_DEG),
            ));
            let factor = if m.demonstration_seconds < SHORT_S {
                DMP_FACTOR_SHORT
            } else {
                DMP_FACTOR
            };
            let ratio = m
                .trajectory_rmse_deg
                .zip(m.reference_dmp_rmse_deg)
                .map(|(e, r)| e / r.max(1e-9));
            out.push(criterion(
                "trajectory_vs_dmp",
                format!("≤ {factor}×"),
                ratio,
                ratio.is_some_and(|x| x <= factor),
            ));
        }
    }
    out
}

/// Every criterion is met.
pub fn all_met(criteria: &[Criterion]) -> bool {
    !criteria.is_empty() && criteria.iter().all(|c| c.met)
}
