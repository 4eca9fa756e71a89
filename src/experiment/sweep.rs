//! `mimesis sweep`: a scene's measures over a grid of ε × observation noise × seeds, as a Markdown table
//! of means (and how many runs met every criterion).

use std::path::Path;

use serde::Serialize;

use super::report::measure;
use super::run::{build_app, plan_ticks, run_plan};
use crate::scene::Scene;

/// One cell of a sweep: the means over seeds.
#[derive(Clone, Debug, Serialize)]
pub struct SweepCell {
    pub epsilon: f64,
    pub noise: f64,
    pub runs: usize,
    pub order_correct: f64,
    pub steps_reproduced_ratio: f64,
    pub onset_timing_error: f64,
    pub posture_rmse_deg: f64,
    pub motor_correlation: f64,
    pub pm_nodes: f64,
    pub trajectory_rmse_deg: f64,
    pub spurious_motion_deg: f64,
    /// Runs meeting every criterion ([`super::metrics::criteria`]).
    pub successes: usize,
}

/// `mimesis sweep`: the scene's metrics over ε × observation noise × seeds, as a Markdown table.
pub fn sweep_command(
    scene_path: &Path,
    epsilons: &[f64],
    noises: &[f64],
    seeds: &[u64],
    set: &[String],
) -> Result<String, String> {
    let file = scene_path.display().to_string();
    let base = Scene::load(scene_path).map_err(|e| e.to_string())?;
    let mut cells = Vec::new();
    for &epsilon in epsilons {
        for &noise in noises {
            let mut acc = SweepCell {
                epsilon,
                noise,
                runs: 0,
                order_correct: 0.0,
                steps_reproduced_ratio: 0.0,
                onset_timing_error: 0.0,
                posture_rmse_deg: 0.0,
                motor_correlation: 0.0,
                pm_nodes: 0.0,
                trajectory_rmse_deg: 0.0,
                spurious_motion_deg: 0.0,
                successes: 0,
            };
            for &seed in seeds {
                let mut scene = base.clone();
                scene.seed = seed;
                let mut overrides = set.to_vec();
                overrides.push(format!("epsilon={epsilon}"));
                overrides.push(format!("observation_noise={noise}"));
                let mut app = build_app(&scene, &file, &overrides).map_err(|e| e.to_string())?;
                let total = plan_ticks(&app);
                run_plan(&mut app, total + 10, |_| {});
                let (m, _) = measure(&mut app, "", seed);
                let timing = m.onset_timing_error.unwrap_or(1.0);
                let posture = m.posture_rmse_deg.unwrap_or(90.0);
                acc.runs += 1;
                acc.order_correct += m.order_correct;
                acc.steps_reproduced_ratio +=
                    m.steps_reproduced as f64 / m.steps_demonstrated.max(1) as f64;
                acc.onset_timing_error += timing;
                acc.posture_rmse_deg += posture;
                acc.motor_correlation += m.motor_correlation.or(m.joint_correlation).unwrap_or(0.0);
                acc.pm_nodes += m.pm_nodes as f64;
                acc.trajectory_rmse_deg += m.trajectory_rmse_deg.unwrap_or(90.0);
                acc.spurious_motion_deg += m.spurious_motion_deg;
                if m.all_criteria_met {
                    acc.successes += 1;
                }
            }
            let n = acc.runs.max(1) as f64;
            acc.order_correct /= n;
            acc.steps_reproduced_ratio /= n;
            acc.onset_timing_error /= n;
            acc.posture_rmse_deg /= n;
            acc.motor_correlation /= n;
            acc.pm_nodes /= n;
            acc.trajectory_rmse_deg /= n;
            acc.spurious_motion_deg /= n;
            cells.push(acc);
        }
    }
    let seed_list: Vec<String> = seeds.iter().map(|s| s.to_string()).collect();
    let mut out = format!(
        "mimesis {} sweep of {file} (\"{}\"), seeds {}{}\n\n",
        env!("CARGO_PKG_VERSION"),
        base.name,
        seed_list.join(", "),
        if set.is_empty() {
            String::new()
        } else {
            format!(", with {}", set.join(" "))
        }
    );
    out.push_str(
        "| ε | noise (mm) | runs | order_correct | reproduced / demonstrated | onset_timing_error | posture_rmse_deg | correlation | PM nodes | all criteria met | trajectory_rmse_deg | spurious_motion_deg |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for c in &cells {
        out.push_str(&format!(
            "| {} | {} | {} | {:.3} | {:.3} | {:.3} | {:.2} | {:.3} | {:.1} | {}/{} | {:.2} | {:.2} |\n",
            c.epsilon,
            c.noise * 1000.0,
            c.runs,
            c.order_correct,
            c.steps_reproduced_ratio,
            c.onset_timing_error,
            c.posture_rmse_deg,
            c.motor_correlation,
            c.pm_nodes,
            c.successes,
            c.runs,
            c.trajectory_rmse_deg,
            c.spurious_motion_deg
        ));
    }
    Ok(out)
}
