//! The figures of a finished run (`mimesis run --out`): the snapshots of each step's posture (the
//! paper's Figs. 3–5), the motor neurons of demonstration and reproduction (Fig. 7) or, for a recording,
//! its arms in the tracker's plane and the imitator's motor neurons (Fig. 6), and the M1–PM connectivity
//! before and after learning (Fig. 8).

use std::path::Path;

use bevy::prelude::*;

use super::metrics::{self, Measures};
use crate::body::BodyModel;
use crate::brain::premotor::Premotor;
use crate::schedule::TICK_SECONDS;

/// Shoulders, elbows and wrists (left then right) of the avatar at each row of `angles`, seen in
/// `plane`: (horizontal, up) in metres.
pub fn arm_points(
    sk: &crate::body::skeleton::Skeleton,
    angles: &[Vec<f64>],
    plane: crate::demonstration::retarget::Plane,
) -> Vec<[(f64, f64); 6]> {
    use crate::demonstration::retarget::Plane;
    let joints: Vec<Option<usize>> = [
        "left_shoulder",
        "left_elbow",
        "left_wrist",
        "right_shoulder",
        "right_elbow",
        "right_wrist",
    ]
    .iter()
    .map(|n| sk.segment_index(n))
    .collect();
    let placement = crate::body::kinematics::Placement::at_x(0.0);
    angles
        .iter()
        .map(|q| {
            let pose = crate::body::kinematics::forward(sk, &placement, q);
            let mut out = [(0.0, 0.0); 6];
            for (k, j) in joints.iter().enumerate() {
                if let Some(&s) = j.as_ref() {
                    let p = pose.origin[s];
                    out[k] = match plane {
                        Plane::Frontal => (p.x, p.y),
                        Plane::Sagittal => (p.z, p.y),
                        Plane::SagittalFacingLeft => (-p.z, p.y),
                    };
                }
            }
            out
        })
        .collect()
}

/// The `count` channels of `pattern` with the widest range, in index order.
pub fn most_active(pattern: &[Vec<f64>], count: usize) -> Vec<usize> {
    let Some(width) = pattern.first().map(Vec::len) else {
        return Vec::new();
    };
    let mut ranked: Vec<(usize, f64)> = (0..width)
        .map(|i| {
            let (lo, hi) = pattern
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
                    (lo.min(r[i]), hi.max(r[i]))
                });
            (i, hi - lo)
        })
        .filter(|&(_, r)| r > metrics::INVOLVED_ACTIVITY)
        .collect();
    ranked.sort_by(|a, b| b.1.total_cmp(&a.1));
    let mut chosen: Vec<usize> = ranked.iter().take(count).map(|&(i, _)| i).collect();
    chosen.sort_unstable();
    chosen
}

/// The figures of a finished run into `dir`.
pub fn write_figures(app: &mut App, m: &Measures, title: &str, dir: &Path) -> Result<(), String> {
    let model = app.world().resource::<BodyModel>().clone();
    let sk = &model.skeleton;
    let (demo, repro) = super::report::measured_series(app.world());
    let demo_postures = if m.demonstrated_onsets.is_empty() {
        Vec::new()
    } else {
        metrics::step_postures(&demo.angles, &m.demonstrated_onsets)
    };
    let repro_postures = if m.reproduced_onsets.is_empty() {
        Vec::new()
    } else {
        metrics::step_postures(&repro.angles, &m.reproduced_onsets)
    };
    super::figures::snapshots(
        &dir.join("snapshots.png"),
        sk,
        title,
        &demo_postures,
        &repro_postures,
    )?;
    let recorded = app
        .world()
        .get_resource::<crate::demonstration::Demonstration>()
        .and_then(|d| d.playback.as_ref().map(|p| p.plane.unwrap_or_default()));
    if let Some(plane) = recorded {
        // Fig. 6: a recording has no motor neurons of its own, so the figure shows where its arms were
        // and what the imitator's motor neurons did
        let points = arm_points(sk, &demo.angles, plane);
        let names = sk.muscle_names();
        let r0 = m
            .reproduced_onsets
            .first()
            .copied()
            .unwrap_or(0)
            .saturating_sub(20);
        let replication = repro.pattern.get(r0..).unwrap_or(&[]).to_vec();
        let muscles = most_active(&replication, 10);
        super::figures::recorded_demonstration(
            &dir.join("fig6_demonstration.png"),
            &points,
            &names,
            &muscles,
            &replication,
            TICK_SECONDS,
            title,
        )?;
    } else if !demo.pattern.is_empty() && !repro.pattern.is_empty() {
        let names = sk.muscle_names();
        let muscles = most_active(&demo.pattern, 12);
        let d0 = m.demonstrated_onsets.first().copied().unwrap_or(0);
        let r0 = m.reproduced_onsets.first().copied().unwrap_or(0);
        super::figures::motor_neurons(
            &dir.join("fig7_motor_neurons.png"),
            &names,
            &muscles,
            &demo.pattern,
            &repro.pattern,
            d0.saturating_sub(20),
            r0.saturating_sub(20),
            TICK_SECONDS,
            title,
        )?;
    }
    let before = crate::brain::premotor::innate_wiring(sk);
    let mut q = app.world_mut().query::<&Premotor>();
    if let Some(after) = q.iter(app.world()).next() {
        super::figures::connectivity(
            &dir.join("fig8_connectivity.png"),
            sk,
            &before,
            after,
            title,
        )?;
    }
    Ok(())
}
