//! `mimesis sweep`: scenes' measures over a grid — ε × observation noise × any other parameters
//! (`--grid name=v1,v2,…`) × seeds — as a Markdown table of means with their standard deviations
//! (and how many runs met every criterion).
//!
//! The grid is enumerated in one fixed order (scene, ε, noise, each `--grid` parameter in the order
//! given, seed), so run `k` is the same run however the sweep is executed: on `--jobs` worker threads
//! (each builds its own headless app; results are gathered by index, so the table is identical to
//! `--jobs 1`), or as the `I`-th of `N` shards (`--shard I/N`: the runs with `k % N == I − 1`), whose
//! per-run rows (`--json FILE`, one JSON object per line) `sweep --merge FILE…` turns into exactly
//! the table the whole sweep prints: the rows are put back in run order and the means taken in the
//! same order.

use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use serde::{Deserialize, Serialize};

use super::report::measure;
use super::run::{build_app, plan_ticks, run_plan};
use crate::scene::Scene;

/// What a sweep runs.
#[derive(Clone, Debug, Default)]
pub struct SweepSpec {
    pub scenes: Vec<PathBuf>,
    pub epsilons: Vec<f64>,
    pub noises: Vec<f64>,
    /// Further axes: parameter name and its values.
    pub grid: Vec<(String, Vec<f64>)>,
    pub seeds: Vec<u64>,
    /// Overrides applied to every run (`--set`).
    pub set: Vec<String>,
    /// Worker threads (0: every core).
    pub jobs: usize,
    /// `(I, N)`: run only the I-th of N slices (1-based).
    pub shard: Option<(usize, usize)>,
    /// Write one JSON line per run here.
    pub json: Option<PathBuf>,
}

/// One run of the grid.
#[derive(Clone, Debug, PartialEq)]
struct RunSpec {
    index: usize,
    scene: usize,
    epsilon: f64,
    noise: f64,
    grid: Vec<(String, f64)>,
    seed: u64,
}

/// One run's measures, as `--json` writes them and `--merge` reads them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRow {
    /// The sweep's heading (identical in every row of one sweep).
    pub sweep: String,
    /// Runs in the whole grid.
    pub of: usize,
    pub index: usize,
    pub scene: String,
    pub epsilon: f64,
    pub noise: f64,
    pub grid: BTreeMap<String, f64>,
    /// The grid's extra parameter names, in column order.
    pub axes: Vec<String>,
    pub seed: u64,
    pub order_correct: f64,
    pub steps_reproduced_ratio: f64,
    pub onset_timing_error: f64,
    pub posture_rmse_deg: f64,
    pub correlation: f64,
    pub pm_nodes: f64,
    pub trajectory_rmse_deg: f64,
    pub spurious_motion_deg: f64,
    pub all_criteria_met: bool,
    /// The measures' definitions it was measured by ([`crate::experiment::report::METRICS_SCHEMA`]; absent
    /// in rows written before schema 4).
    #[serde(default)]
    pub metrics_schema: Option<u32>,
}

/// `N` values of a measure: mean and sample standard deviation, summed in run order.
fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len().max(1) as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (mean, var.sqrt())
}

fn runs(spec: &SweepSpec) -> Vec<RunSpec> {
    // the cartesian product of the extra axes, first axis slowest
    let mut combos: Vec<Vec<(String, f64)>> = vec![Vec::new()];
    for (name, values) in &spec.grid {
        combos = combos
            .into_iter()
            .flat_map(|c| {
                values.iter().map(move |&v| {
                    let mut c = c.clone();
                    c.push((name.clone(), v));
                    c
                })
            })
            .collect();
    }
    let mut out = Vec::new();
    for scene in 0..spec.scenes.len() {
        for &epsilon in &spec.epsilons {
            for &noise in &spec.noises {
                for combo in &combos {
                    for &seed in &spec.seeds {
                        out.push(RunSpec {
                            index: out.len(),
                            scene,
                            epsilon,
                            noise,
                            grid: combo.clone(),
                            seed,
                        });
                    }
                }
            }
        }
    }
    out
}

/// The heading line of a sweep.
fn heading(spec: &SweepSpec, names: &[String]) -> String {
    let files: Vec<String> = spec
        .scenes
        .iter()
        .zip(names)
        .map(|(p, n)| format!("{} (\"{n}\")", p.display()))
        .collect();
    let seeds: Vec<String> = spec.seeds.iter().map(|s| s.to_string()).collect();
    format!(
        "mimesis {} sweep of {}, seeds {}{}",
        env!("CARGO_PKG_VERSION"),
        files.join(", "),
        seeds.join(", "),
        if spec.set.is_empty() {
            String::new()
        } else {
            format!(", with {}", spec.set.join(" "))
        }
    )
}

/// Run one point of the grid.
fn run_one(r: &RunSpec, spec: &SweepSpec, scenes: &[Scene]) -> Result<RunRow, String> {
    let path = &spec.scenes[r.scene];
    let file = path.display().to_string();
    let mut scene = scenes[r.scene].clone();
    scene.seed = r.seed;
    let mut overrides = spec.set.clone();
    overrides.push(format!("epsilon={}", r.epsilon));
    overrides.push(format!("observation_noise={}", r.noise));
    overrides.extend(r.grid.iter().map(|(n, v)| format!("{n}={v}")));
    let mut app = build_app(&scene, &file, &overrides).map_err(|e| e.to_string())?;
    let total = plan_ticks(&app);
    run_plan(&mut app, total + 10, |_| {});
    let (m, _) = measure(&mut app, "", r.seed);
    Ok(RunRow {
        sweep: String::new(),
        of: 0,
        index: r.index,
        scene: file,
        epsilon: r.epsilon,
        noise: r.noise,
        grid: r.grid.iter().cloned().collect(),
        axes: r.grid.iter().map(|(n, _)| n.clone()).collect(),
        seed: r.seed,
        order_correct: m.order_correct,
        steps_reproduced_ratio: m.steps_reproduced as f64 / m.steps_demonstrated.max(1) as f64,
        onset_timing_error: m.onset_timing_error.unwrap_or(1.0),
        posture_rmse_deg: m.posture_rmse_deg.unwrap_or(90.0),
        correlation: m.motor_correlation.or(m.joint_correlation).unwrap_or(0.0),
        pm_nodes: m.pm_nodes as f64,
        trajectory_rmse_deg: m.trajectory_rmse_deg.unwrap_or(90.0),
        spurious_motion_deg: m.spurious_motion_deg,
        all_criteria_met: m.all_criteria_met,
        metrics_schema: Some(crate::experiment::report::METRICS_SCHEMA),
    })
}

/// `mimesis sweep`: runs the grid (or one shard of it) and prints the table.
pub fn sweep_command(spec: &SweepSpec) -> Result<String, String> {
    if spec.scenes.is_empty() {
        return Err("sweep: no scene".into());
    }
    check_axes(spec)?;
    for (name, values) in &spec.grid {
        if values.is_empty() {
            return Err(format!("--grid {name}: no values"));
        }
        let mut p = crate::params::Params::default();
        for &v in values {
            p.set(name, v)
                .map_err(|e| format!("--grid {name}={v}: {e}"))?;
        }
    }
    let scenes = spec
        .scenes
        .iter()
        .map(|p| Scene::load(p).map_err(|e| e.to_string()))
        .collect::<Result<Vec<_>, _>>()?;
    let names: Vec<String> = scenes.iter().map(|s| s.name.clone()).collect();
    let sweep = heading(spec, &names);
    let all = runs(spec);
    let of = all.len();
    let mine: Vec<RunSpec> = match spec.shard {
        Some((i, n)) => all.into_iter().filter(|r| r.index % n == i - 1).collect(),
        None => all,
    };
    let jobs = if spec.jobs == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        spec.jobs
    }
    .min(mine.len().max(1));
    // workers take the next run; results land in their run's slot
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<RunRow, String>>>> = Mutex::new(vec![None; mine.len()]);
    let show = std::io::stderr().is_terminal();
    let label = spec
        .shard
        .map_or(String::new(), |(i, n)| format!(" (shard {i}/{n})"));
    std::thread::scope(|s| {
        for _ in 0..jobs {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    if k >= mine.len() {
                        break;
                    }
                    let row = run_one(&mine[k], spec, &scenes);
                    if let Ok(mut r) = results.lock() {
                        r[k] = Some(row);
                    }
                    let d = done.fetch_add(1, Ordering::SeqCst) + 1;
                    if show {
                        eprint!("\rsweep{label}: {d}/{} runs", mine.len());
                    }
                }
            });
        }
    });
    if show {
        eprintln!();
    }
    let mut rows = Vec::with_capacity(mine.len());
    for r in results.into_inner().map_err(|_| "sweep: a run failed")? {
        let mut row = r.ok_or("sweep: a run did not finish")??;
        row.sweep = sweep.clone();
        row.of = of;
        rows.push(row);
    }
    if let Some(path) = &spec.json {
        let mut text = String::new();
        for row in &rows {
            text.push_str(&serde_json::to_string(row).map_err(|e| e.to_string())?);
            text.push('\n');
        }
        crate::fsutil::write_atomic(path, text.as_bytes())
            .map_err(|e| format!("{}: {e}", path.display()))?;
    }
    Ok(table(&sweep, &rows))
}

/// `mimesis sweep --merge FILE…`: the table of the whole sweep from its shards' rows.
pub fn merge_command(files: &[PathBuf]) -> Result<String, String> {
    let mut rows: Vec<RunRow> = Vec::new();
    for f in files {
        let text =
            std::fs::read_to_string(f).map_err(|e| format!("{}: cannot read: {e}", f.display()))?;
        for (k, line) in text.lines().enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            let row: RunRow = serde_json::from_str(line)
                .map_err(|e| format!("{}:{}: not a sweep row: {e}", f.display(), k + 1))?;
            rows.push(row);
        }
    }
    let Some(first) = rows.first().cloned() else {
        return Err("sweep --merge: no rows".into());
    };
    if let Some(r) = rows.iter().find(|r| r.sweep != first.sweep) {
        return Err(format!(
            "sweep --merge: rows of different sweeps (\"{}\" and \"{}\")",
            first.sweep, r.sweep
        ));
    }
    if let Some(r) = rows
        .iter()
        .find(|r| r.metrics_schema != first.metrics_schema)
    {
        let schema = |s: Option<u32>| s.map_or("3 or earlier".to_string(), |s| s.to_string());
        return Err(format!(
            "sweep --merge: rows measured by different definitions (metrics schema {} and {}): \
             run every shard with one build",
            schema(first.metrics_schema),
            schema(r.metrics_schema)
        ));
    }
    rows.sort_by_key(|r| r.index);
    if let Some(w) = rows.windows(2).find(|w| w[0].index == w[1].index) {
        return Err(format!(
            "sweep --merge: run {} appears twice (a shard merged twice?)",
            w[0].index
        ));
    }
    if rows.len() != first.of {
        let missing = (0..first.of)
            .find(|k| rows.binary_search_by_key(k, |r| r.index).is_err())
            .unwrap_or(0);
        return Err(format!(
            "sweep --merge: {} of {} runs (run {missing} is missing: is a shard absent?)",
            rows.len(),
            first.of
        ));
    }
    Ok(table(&first.sweep, &rows))
}

/// The Markdown table of rows in run order: one line per grid cell (seeds pooled), means ± sd.
fn table(sweep: &str, rows: &[RunRow]) -> String {
    let axes = rows.first().map(|r| r.axes.clone()).unwrap_or_default();
    let many_scenes = rows.iter().any(|r| r.scene != rows[0].scene);
    let mut out = format!("{sweep}\n\n|");
    if many_scenes {
        out.push_str(" scene |");
    }
    out.push_str(" ε | noise (mm) |");
    for a in &axes {
        out.push_str(&format!(" {a} |"));
    }
    out.push_str(
        " runs | order_correct | reproduced / demonstrated | onset_timing_error | posture_rmse_deg | correlation | PM nodes | all criteria met | trajectory_rmse_deg | spurious_motion_deg |\n|",
    );
    let columns = 12 + axes.len() + usize::from(many_scenes);
    out.push_str(&"---|".repeat(columns));
    out.push('\n');
    // cells: consecutive rows that differ only by seed
    let same_cell = |a: &RunRow, b: &RunRow| {
        a.scene == b.scene && a.epsilon == b.epsilon && a.noise == b.noise && a.grid == b.grid
    };
    let mut start = 0;
    while start < rows.len() {
        let mut end = start + 1;
        while end < rows.len() && same_cell(&rows[start], &rows[end]) {
            end += 1;
        }
        let cell = &rows[start..end];
        let c = &cell[0];
        let stat = |f: fn(&RunRow) -> f64, digits: usize| {
            let v: Vec<f64> = cell.iter().map(f).collect();
            let (m, sd) = mean_sd(&v);
            format!("{m:.digits$} ± {sd:.digits$}")
        };
        out.push('|');
        if many_scenes {
            out.push_str(&format!(" {} |", c.scene));
        }
        out.push_str(&format!(" {} | {} |", c.epsilon, c.noise * 1000.0));
        for a in &axes {
            out.push_str(&format!(
                " {} |",
                c.grid.get(a).copied().unwrap_or(f64::NAN)
            ));
        }
        out.push_str(&format!(
            " {} | {} | {} | {} | {} | {} | {} | {}/{} | {} | {} |\n",
            cell.len(),
            stat(|r| r.order_correct, 3),
            stat(|r| r.steps_reproduced_ratio, 3),
            stat(|r| r.onset_timing_error, 3),
            stat(|r| r.posture_rmse_deg, 2),
            stat(|r| r.correlation, 3),
            stat(|r| r.pm_nodes, 1),
            cell.iter().filter(|r| r.all_criteria_met).count(),
            cell.len(),
            stat(|r| r.trajectory_rmse_deg, 2),
            stat(|r| r.spurious_motion_deg, 2),
        ));
        start = end;
    }
    out
}

/// Parse `--shard I/N`.
pub fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let (i, n) = s
        .split_once('/')
        .ok_or_else(|| format!("--shard {s}: expected I/N, e.g. 2/4"))?;
    let (i, n): (usize, usize) = (
        i.trim()
            .parse()
            .map_err(|_| format!("--shard {s}: I is not a number"))?,
        n.trim()
            .parse()
            .map_err(|_| format!("--shard {s}: N is not a number"))?,
    );
    if n == 0 || i == 0 || i > n {
        return Err(format!("--shard {s}: expected 1 ≤ I ≤ N"));
    }
    Ok((i, n))
}

/// ε and the observation noise are the grid's own axes (`--epsilon`, `--noise`): given again by
/// `--grid` or `--set`, the run would silently take the axis's value instead; and an axis given twice
/// would be enumerated twice.
fn check_axes(spec: &SweepSpec) -> Result<(), String> {
    let own = [("epsilon", "--epsilon"), ("observation_noise", "--noise")];
    for (k, (name, _)) in spec.grid.iter().enumerate() {
        if let Some((_, flag)) = own.iter().find(|(n, _)| n == name) {
            return Err(format!(
                "--grid {name}: {name} is the sweep's own axis; give its values with {flag} v1,v2,…"
            ));
        }
        if spec.grid[..k].iter().any(|(n, _)| n == name) {
            return Err(format!(
                "--grid {name}: given twice; list all its values in one --grid {name}=v1,v2,…"
            ));
        }
    }
    for assignment in &spec.set {
        let name = assignment.split('=').next().unwrap_or("").trim();
        if let Some((_, flag)) = own.iter().find(|(n, _)| *n == name) {
            return Err(format!(
                "--set {assignment}: {name} is the sweep's own axis; give it with {flag} (one value or several)"
            ));
        }
        if spec.grid.iter().any(|(n, _)| n == name) {
            return Err(format!(
                "--set {assignment}: {name} is also a --grid axis, whose values would win"
            ));
        }
    }
    Ok(())
}

/// Parse `--grid name=v1,v2,…`.
pub fn parse_grid(s: &str) -> Result<(String, Vec<f64>), String> {
    let (name, values) = s
        .split_once('=')
        .ok_or_else(|| format!("--grid {s}: expected name=v1,v2,…"))?;
    let values = values
        .split(',')
        .map(|v| {
            v.trim()
                .parse::<f64>()
                .map_err(|_| format!("--grid {s}: `{v}` is not a number"))
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok((name.trim().to_string(), values))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(index: usize, seed: u64, epsilon: f64, order: f64) -> RunRow {
        RunRow {
            sweep: "s".into(),
            of: 4,
            index,
            scene: "a.ron".into(),
            epsilon,
            noise: 0.0,
            grid: BTreeMap::new(),
            axes: Vec::new(),
            seed,
            order_correct: order,
            steps_reproduced_ratio: 1.0,
            onset_timing_error: 0.01,
            posture_rmse_deg: 2.0,
            correlation: 0.9,
            pm_nodes: 5.0,
            trajectory_rmse_deg: 1.0,
            spurious_motion_deg: 0.5,
            all_criteria_met: order == 1.0,
            metrics_schema: Some(crate::experiment::report::METRICS_SCHEMA),
        }
    }

    #[test]
    fn shards_measured_by_different_definitions_are_not_merged() {
        let dir = std::env::temp_dir().join(format!("mimesis-merge-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let write = |name: &str, rows: &[RunRow]| {
            let path = dir.join(name);
            let text: Vec<String> = rows
                .iter()
                .map(|r| serde_json::to_string(r).unwrap())
                .collect();
            std::fs::write(&path, text.join("\n")).unwrap();
            path
        };
        let new = write("new.jsonl", &[row(0, 1, 0.1, 1.0), row(1, 2, 0.1, 1.0)]);
        // a row from before schema 4 has no `metrics_schema`: it still reads, as an older one
        let mut old_row = serde_json::to_value(row(2, 1, 0.2, 1.0)).unwrap();
        old_row.as_object_mut().unwrap().remove("metrics_schema");
        let old = dir.join("old.jsonl");
        std::fs::write(&old, old_row.to_string()).unwrap();
        let e = merge_command(&[new.clone(), old]).unwrap_err();
        assert!(e.contains("metrics schema 4 and 3 or earlier"), "{e}");
        let rest = write("rest.jsonl", &[row(2, 1, 0.2, 1.0), row(3, 2, 0.2, 0.0)]);
        assert!(merge_command(&[new, rest]).is_ok());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn the_grid_is_enumerated_in_one_order_and_shards_partition_it() {
        let spec = SweepSpec {
            scenes: vec!["a".into(), "b".into()],
            epsilons: vec![0.1, 0.2],
            noises: vec![0.0],
            grid: vec![("theta".into(), vec![1.0, 2.0, 3.0])],
            seeds: vec![1, 2],
            ..Default::default()
        };
        let all = runs(&spec);
        assert_eq!(all.len(), 2 * 2 * 3 * 2);
        assert!(all.iter().enumerate().all(|(k, r)| r.index == k));
        assert_eq!(all[1].seed, 2);
        assert_eq!(all[2].grid, vec![("theta".to_string(), 2.0)]);
        let mut seen: Vec<usize> = (1..=5)
            .flat_map(|i| {
                all.iter()
                    .filter(move |r| r.index % 5 == i - 1)
                    .map(|r| r.index)
            })
            .collect();
        seen.sort();
        assert_eq!(seen, (0..all.len()).collect::<Vec<_>>());
    }

    #[test]
    fn cells_pool_seeds_with_mean_and_spread() {
        let rows = vec![
            row(0, 1, 0.1, 1.0),
            row(1, 2, 0.1, 0.5),
            row(2, 1, 0.2, 1.0),
            row(3, 2, 0.2, 1.0),
        ];
        let t = table("s", &rows);
        let lines: Vec<&str> = t.lines().filter(|l| l.starts_with("| 0.")).collect();
        assert_eq!(lines.len(), 2, "{t}");
        assert!(lines[0].contains("| 0.750 ± 0.354 |"), "{t}");
        assert!(lines[0].contains("| 1/2 |"), "{t}");
        assert!(lines[1].contains("| 1.000 ± 0.000 |"), "{t}");
    }

    #[test]
    fn shard_and_grid_arguments_are_checked() {
        assert_eq!(parse_shard("2/4"), Ok((2, 4)));
        assert!(parse_shard("0/4").is_err() && parse_shard("5/4").is_err());
        assert!(parse_shard("x").is_err());
        assert_eq!(
            parse_grid("theta=1,2.5"),
            Ok(("theta".into(), vec![1.0, 2.5]))
        );
        assert!(parse_grid("theta=1,x").is_err());
        // an axis the sweep has of its own, or one given twice, is refused with the flag to use
        let spec = |grid: Vec<(&str, Vec<f64>)>, set: Vec<&str>| SweepSpec {
            scenes: vec!["scenes/sequence1.ron".into()],
            epsilons: vec![0.1],
            noises: vec![0.0],
            grid: grid.into_iter().map(|(n, v)| (n.to_string(), v)).collect(),
            set: set.into_iter().map(String::from).collect(),
            ..Default::default()
        };
        let e = check_axes(&spec(vec![("epsilon", vec![0.05])], vec![])).unwrap_err();
        assert!(e.contains("--epsilon"), "{e}");
        let e = check_axes(&spec(vec![("observation_noise", vec![0.0])], vec![])).unwrap_err();
        assert!(e.contains("--noise"), "{e}");
        let e = check_axes(&spec(
            vec![("theta", vec![1.0]), ("theta", vec![2.0])],
            vec![],
        ))
        .unwrap_err();
        assert!(e.contains("twice"), "{e}");
        assert!(check_axes(&spec(vec![], vec!["epsilon=0.3"])).is_err());
        assert!(check_axes(&spec(vec![("theta", vec![1.0])], vec!["theta=2"])).is_err());
        assert!(check_axes(&spec(vec![("theta", vec![1.0, 2.0])], vec!["tone=0.5"])).is_ok());
    }
}
