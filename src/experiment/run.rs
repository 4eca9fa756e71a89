//! `mimesis run`: build the app from a scene (the same plugins as the lab, no window), step it through
//! the scene's plan, and measure.

use std::path::{Path, PathBuf};
use std::time::Instant;

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use serde::Serialize;

use super::metrics::{self, Measures, Series};
use super::recorder::{Recorder, RecorderPlugin, Streams, Window};
use crate::SimulationPlugins;
use crate::body::BodyModel;
use crate::brain::cerebellum::Cerebellum;
use crate::brain::premotor::Premotor;
use crate::drama::DramaNetwork;
use crate::params::Params;
use crate::plan::{Drive, Phase, PhaseStep};
use crate::scene::{Scene, SceneError};
use crate::schedule::{SimClock, TICK_SECONDS};

/// Fixed ticks per `App::update` in batch runs.
pub const TICKS_PER_UPDATE: u32 = 50;

/// A headless app for a scene, installed ([`super::stage`]) with its plan requested.
pub fn build_app(scene: &Scene, file: &str, overrides: &[String]) -> Result<App, SceneError> {
    let staging = super::stage::prepare(scene.clone(), Path::new(file), overrides)?;
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .add_plugins((SimulationPlugins, RecorderPlugin))
        .insert_resource(TimeUpdateStrategy::FixedTimesteps(1));
    super::stage::install(app.world_mut(), staging);
    single_threaded(&mut app);
    Ok(app)
}

/// Finish the app's plugins (what `App::run` does before its first update); idempotent.
pub fn ensure_ready(app: &mut App) {
    use bevy::app::PluginsState;
    if app.plugins_state() == PluginsState::Ready {
        app.finish();
    }
    if app.plugins_state() == PluginsState::Finished {
        app.cleanup();
    }
}

/// A tick is a chain of small systems: single-threaded executors run it with less overhead than waking
/// worker threads for every schedule of every tick.
pub fn single_threaded(app: &mut App) {
    for (_, schedule) in app.world_mut().resource_mut::<Schedules>().iter_mut() {
        schedule.set_executor(bevy::ecs::schedule::SingleThreadedExecutor::new());
    }
}

/// Run until the plan is finished (or `max_ticks` ticks have run), calling `progress` with the ticks run.
pub fn run_plan(app: &mut App, max_ticks: u64, mut progress: impl FnMut(u64)) {
    // The first update runs the startup schedules (a loaded network may move the clock there).
    ensure_ready(app);
    app.insert_resource(TimeUpdateStrategy::FixedTimesteps(1));
    app.update();
    let start = app.world().resource::<SimClock>().tick;
    app.insert_resource(TimeUpdateStrategy::FixedTimesteps(TICKS_PER_UPDATE));
    loop {
        let ran = app.world().resource::<SimClock>().tick - start;
        let drive = app.world().resource::<Drive>();
        if drive.finished || ran >= max_ticks {
            break;
        }
        // Step exactly to the end: the last update may be shorter.
        let remaining = app
            .world()
            .resource::<Drive>()
            .plan_ticks()
            .saturating_sub(ran);
        if remaining > 0 && remaining < TICKS_PER_UPDATE as u64 {
            app.insert_resource(TimeUpdateStrategy::FixedTimesteps(remaining as u32));
        }
        app.update();
        progress(app.world().resource::<SimClock>().tick - start);
    }
}

/// Total ticks of the scene's plan (its first tick applies the plan's request).
pub fn plan_ticks(app: &App) -> u64 {
    app.world().resource::<Drive>().plan_ticks()
}

/// The demonstration (imitatee) and reproduction (imitator) windows as series for the measures.
pub fn series(window: &Window, avatar: usize) -> Series {
    Series {
        pattern: window
            .frames
            .iter()
            .map(|f| f.motor[avatar].clone())
            .collect(),
        angles: window
            .frames
            .iter()
            .map(|f| f.angles[avatar].clone())
            .collect(),
    }
}

/// Everything `metrics.json` holds.
#[derive(Clone, Debug, Serialize)]
pub struct Metrics {
    pub scene: String,
    pub seed: u64,
    pub steps_demonstrated: usize,
    pub steps_reproduced: usize,
    pub order_correct: f64,
    pub onset_timing_error: Option<f64>,
    pub posture_rmse_deg: Option<f64>,
    /// Pearson r of the involved motor neurons (scripted demonstrations).
    pub motor_correlation: Option<f64>,
    /// Pearson r of the mapped joint angles (recorded demonstrations, which have no motor neurons).
    pub joint_correlation: Option<f64>,
    pub learned_pm_m1_connections: usize,
    pub learned_cerebellum_connections: usize,
    pub pm_nodes: usize,
    pub cerebellum_units: usize,
    pub demonstrated_onsets_s: Vec<f64>,
    pub reproduced_onsets_s: Vec<f64>,
    pub parameters: Params,
}

/// Measure a finished run.
pub fn measure(app: &mut App, scene_name: &str, seed: u64) -> (Metrics, Measures) {
    let world = app.world();
    let recorder = world.resource::<Recorder>();
    let demo = series(&recorder.demonstration, 0);
    let repro = series(&recorder.reproduction, 1);
    let model = world.resource::<BodyModel>();
    let demonstration = world.get_resource::<crate::demonstration::Demonstration>();
    let recorded = demonstration.is_some_and(|d| d.playback.is_some());
    let mask = demonstration
        .map(|d| d.measured_dofs(model.skeleton.dof_count()))
        .unwrap_or_else(|| vec![true; model.skeleton.dof_count()]);
    let segmentation = if recorded {
        metrics::Segmentation::Motion
    } else {
        metrics::Segmentation::Motor(metrics::ONSET_RATE)
    };
    let m = metrics::measure(&demo, &repro, &mask, segmentation, recorded);
    let (pm_links, pm_nodes) = learned_pm(app);
    let (cb_links, cb_units) = learned_cerebellum(app);
    let params = app.world().resource::<Params>().clone();
    let metrics = Metrics {
        scene: scene_name.to_string(),
        seed,
        steps_demonstrated: m.steps_demonstrated,
        steps_reproduced: m.steps_reproduced,
        order_correct: m.order_correct,
        onset_timing_error: m.onset_timing_error,
        posture_rmse_deg: m.posture_rmse_deg,
        motor_correlation: (!recorded).then_some(m.correlation),
        joint_correlation: recorded.then_some(m.correlation),
        learned_pm_m1_connections: pm_links,
        learned_cerebellum_connections: cb_links,
        pm_nodes,
        cerebellum_units: cb_units,
        demonstrated_onsets_s: m
            .demonstrated_onsets
            .iter()
            .map(|&t| t as f64 * TICK_SECONDS)
            .collect(),
        reproduced_onsets_s: m
            .reproduced_onsets
            .iter()
            .map(|&t| t as f64 * TICK_SECONDS)
            .collect(),
        parameters: params,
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

/// Options of `mimesis run`.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    pub out: Option<PathBuf>,
    pub set: Vec<String>,
    pub timing: bool,
    pub progress: bool,
    /// Save the networks when observation ends.
    pub save: Option<PathBuf>,
    /// Skip observing: reproduce from a saved network.
    pub load: Option<PathBuf>,
}

/// Save the learned networks to `path` each time observation ends.
#[derive(Resource, Debug, Clone)]
pub struct SaveAfterObservation {
    pub path: PathBuf,
    pub origin: Option<crate::persist::SceneOrigin>,
    pub last_phase: Phase,
    pub saved: u32,
    pub error: Option<String>,
}

fn save_after_observation(world: &mut World) {
    let phase = world.resource::<Drive>().phase;
    let Some(mut request) = world.get_resource::<SaveAfterObservation>().cloned() else {
        return;
    };
    if request.last_phase == Phase::Observe && phase != Phase::Observe {
        match crate::persist::take(world, request.origin.clone()) {
            Some(file) => match crate::persist::save(&request.path, &file) {
                Ok(()) => request.saved += 1,
                Err(e) => request.error = Some(e.to_string()),
            },
            None => request.error = Some("no network to save".into()),
        }
    }
    request.last_phase = phase;
    world.insert_resource(request);
}

/// The scene's demonstration alone for one repetition: the window the measures compare against.
pub fn demonstration_window(
    scene: &Scene,
    file: &str,
    overrides: &[String],
) -> Result<Window, SceneError> {
    let mut only = scene.clone();
    only.phases = vec![PhaseStep::Observe { repetitions: 1 }];
    let mut app = build_app(&only, file, overrides)?;
    let total = plan_ticks(&app);
    run_plan(&mut app, total + 10, |_| {});
    Ok(std::mem::take(
        &mut app.world_mut().resource_mut::<Recorder>().demonstration,
    ))
}

/// The app for reproducing from a saved network: the saved parameters (then `--set`), the scene's plan
/// without its observe phases, the clock at the tick the network was saved.
pub fn build_app_from_save(
    scene: &Scene,
    file: &str,
    save: &crate::persist::SaveFile,
    overrides: &[String],
) -> Result<App, SceneError> {
    let mut scene = scene.clone();
    scene
        .phases
        .retain(|p| !matches!(p, PhaseStep::Observe { .. }));
    if scene.phases.is_empty() {
        scene.phases.push(PhaseStep::Reproduce { cycles: 1 });
    }
    scene.parameters.clear();
    let mut app = build_app(&scene, file, overrides)?;
    let mut params = save.parameters.clone();
    for o in overrides {
        params.apply_assignment(o).map_err(|e| SceneError {
            file: "--set".into(),
            location: String::new(),
            message: e.to_string(),
        })?;
    }
    let world = app.world_mut();
    world.insert_resource(params);
    crate::brain::install_learned(world, crate::persist::restore(save));
    // the first tick after the load is the one after the save
    world.resource_mut::<SimClock>().tick = save.saved_at_tick.saturating_sub(1);
    Ok(app)
}

/// `mimesis run SCENE`.
pub fn run_command(scene_path: &Path, options: &RunOptions) -> Result<String, String> {
    let file = scene_path.display().to_string();
    let scene = Scene::load(scene_path).map_err(|e| e.to_string())?;
    let loaded = match &options.load {
        Some(path) => Some(crate::persist::load(path).map_err(|e| e.to_string())?),
        None => None,
    };
    let mut app = match &loaded {
        Some(save) => {
            build_app_from_save(&scene, &file, save, &options.set).map_err(|e| e.to_string())?
        }
        None => build_app(&scene, &file, &options.set).map_err(|e| e.to_string())?,
    };
    if let Some(path) = &options.save {
        let origin = app
            .world()
            .resource::<super::stage::CurrentScene>()
            .origin();
        app.insert_resource(SaveAfterObservation {
            path: path.clone(),
            origin: Some(origin),
            last_phase: Default::default(),
            saved: 0,
            error: None,
        })
        .add_systems(
            FixedUpdate,
            save_after_observation.in_set(crate::schedule::TickSystems::End),
        );
        single_threaded(&mut app);
    }
    if let Some(dir) = &options.out {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("{}: cannot create: {e}", dir.display()))?;
        let about = format!(
            "mimesis {} run of {file} (\"{}\"), seed {}",
            env!("CARGO_PKG_VERSION"),
            scene.name,
            scene.seed
        );
        let streams = Streams::create(dir, app.world().resource::<BodyModel>(), &about)
            .map_err(|e| format!("{}: {e}", dir.display()))?;
        app.world_mut().resource_mut::<Recorder>().streams = Some(streams);
    }
    let total = plan_ticks(&app);
    let bar = options.progress.then(|| {
        let b = indicatif::ProgressBar::new(total);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} ticks ({elapsed} elapsed, {eta} left)",
            )
            .expect("template"),
        );
        b
    });
    let start = Instant::now();
    run_plan(&mut app, total + 10, |t| {
        if let Some(b) = &bar {
            b.set_position(t.min(total));
        }
    });
    let wall = start.elapsed().as_secs_f64();
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    if let Some(request) = app.world().get_resource::<SaveAfterObservation>() {
        if let Some(e) = &request.error {
            return Err(e.clone());
        }
        if request.saved == 0 {
            return Err(format!(
                "{}: the plan has no observe phase to save after",
                file
            ));
        }
    }
    if loaded.is_some() {
        let window =
            demonstration_window(&scene, &file, &options.set).map_err(|e| e.to_string())?;
        app.world_mut().resource_mut::<Recorder>().demonstration = window;
    }
    let name = scene_path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let (metrics, measures) = measure(&mut app, &name, scene.seed);
    let json = serde_json::to_string_pretty(&metrics).expect("metrics serialise");
    if let Some(dir) = &options.out {
        let title = format!("{} (seed {})", scene.name, scene.seed);
        write_figures(&mut app, &measures, &title, dir)?;
        let mut recorder = app.world_mut().resource_mut::<Recorder>();
        if let Some(s) = recorder.streams.as_mut() {
            s.finish().map_err(|e| format!("{}: {e}", dir.display()))?;
        }
        if let Some(e) = recorder.error.take() {
            return Err(format!("{}: writing outputs failed: {e}", dir.display()));
        }
        crate::fsutil::write_atomic(dir.join("metrics.json"), json.as_bytes())
            .map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    let mut out = json;
    if options.timing {
        let simulated = app.world().resource::<SimClock>().seconds();
        out.push_str(&format!(
            "\ntiming: {simulated:.2} s simulated in {wall:.2} s wall: {:.1}× real time",
            simulated / wall.max(1e-9)
        ));
    }
    Ok(out)
}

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
    let recorder = app.world().resource::<Recorder>();
    let demo = series(&recorder.demonstration, 0);
    let repro = series(&recorder.reproduction, 1);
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
    /// Runs meeting every criterion (order 1, all steps, timing ≤ 0.10, posture ≤ 10°).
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
                if m.order_correct == 1.0
                    && m.steps_reproduced == m.steps_demonstrated
                    && timing <= 0.10
                    && posture <= 10.0
                {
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
        "| ε | noise (mm) | runs | order_correct | reproduced / demonstrated | onset_timing_error | posture_rmse_deg | motor_correlation | PM nodes | all criteria met |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for c in &cells {
        out.push_str(&format!(
            "| {} | {} | {} | {:.3} | {:.3} | {:.3} | {:.2} | {:.3} | {:.1} | {}/{} |\n",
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
            c.runs
        ));
    }
    Ok(out)
}
