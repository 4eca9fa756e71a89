//! `mimesis run`: build the app from a scene (the same plugins as the lab, no window), step it through
//! the scene's plan, and measure.

use std::path::{Path, PathBuf};
use std::time::Instant;

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;

use super::outputs::write_figures;
use super::recorder::{Recorder, RecorderPlugin, Streams, Take};

pub use super::report::{Metrics, learned_cerebellum, learned_pm, measure, series};
use crate::SimulationPlugins;
use crate::body::BodyModel;
use crate::plan::{Drive, Phase, PhaseStep};
use crate::scene::{Scene, SceneError};
use crate::schedule::SimClock;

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
    /// With `load`: keep the observe phases (the loaded network learns more).
    pub learn: bool,
    /// Frames per second of the BVH files in `out` (default: the tick's 100).
    pub bvh_fps: Option<f64>,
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
) -> Result<Take, SceneError> {
    Ok(demonstration_windows(scene, file, overrides)?
        .into_iter()
        .next()
        .unwrap_or_default())
}

/// Each skill's demonstration alone for one repetition, in the scene's skill order.
pub fn demonstration_windows(
    scene: &Scene,
    file: &str,
    overrides: &[String],
) -> Result<Vec<Take>, SceneError> {
    let mut only = scene.clone();
    only.phases = scene
        .skill_names()
        .into_iter()
        .map(|name| PhaseStep::Observe {
            repetitions: 1,
            skill: Some(name),
        })
        .collect();
    let mut app = build_app(&only, file, overrides)?;
    let total = plan_ticks(&app);
    run_plan(&mut app, total + 10, |_| {});
    Ok(
        std::mem::take(&mut app.world_mut().resource_mut::<Recorder>().skills)
            .into_iter()
            .map(|t| t.demonstration)
            .collect(),
    )
}

/// The app for reproducing from a saved network: the saved parameters (then `--set`), the scene's plan
/// without its observe phases, the clock at the tick the network was saved.
pub fn build_app_from_save(
    scene: &Scene,
    file: &str,
    save: &crate::persist::SaveFile,
    overrides: &[String],
    learn: bool,
) -> Result<App, SceneError> {
    let mut scene = scene.clone();
    if !learn {
        scene
            .phases
            .retain(|p| !matches!(p, PhaseStep::Observe { .. }));
    }
    if scene.phases.is_empty() {
        scene.phases.push(PhaseStep::reproduce(1));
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
        Some(save) => build_app_from_save(&scene, &file, save, &options.set, options.learn)
            .map_err(|e| e.to_string())?,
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
        let about = format!(
            "mimesis {} run of {file} (\"{}\"), seed {}",
            env!("CARGO_PKG_VERSION"),
            scene.name,
            scene.seed
        );
        attach_streams(&mut app, dir, &about)?;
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
    let faults = minor_page_faults();
    let start = Instant::now();
    run_plan(&mut app, total + 10, |t| {
        if let Some(b) = &bar {
            b.set_position(t.min(total));
        }
    });
    let wall = start.elapsed().as_secs_f64();
    let faults = minor_page_faults()
        .zip(faults)
        .map(|(after, before)| after - before);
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
        // the skills it did not observe here are measured against their demonstration alone
        let windows =
            demonstration_windows(&scene, &file, &options.set).map_err(|e| e.to_string())?;
        let mut recorder = app.world_mut().resource_mut::<Recorder>();
        if recorder.demonstration.done.is_empty()
            && let Some(first) = windows.first()
        {
            recorder.demonstration.done = first.clone();
        }
        if recorder.skills.len() < windows.len() {
            recorder.skills.resize(windows.len(), Default::default());
        }
        for (k, w) in windows.into_iter().enumerate() {
            if recorder.skills[k].demonstration.is_empty() {
                recorder.skills[k].demonstration = w;
            }
        }
    }
    let name = scene_path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut out = write_outputs(
        &mut app,
        &name,
        &scene,
        options.out.as_deref(),
        options.bvh_fps,
    )?;
    if options.timing {
        let simulated = app.world().resource::<SimClock>().seconds();
        out.push_str(&format!(
            "\ntiming: {simulated:.2} s simulated in {wall:.2} s wall: {:.1}× real time",
            simulated / wall.max(1e-9)
        ));
        if let Some(kib) = peak_memory_kib() {
            out.push_str(&format!("\nmemory: peak {:.1} MiB", kib as f64 / 1024.0));
        }
        if let Some(n) = faults {
            // first touches of memory: system time an instruction count (callgrind) does not see
            out.push_str(&format!("\npage faults: {n} during the run"));
        }
    }
    Ok(out)
}

/// Stream a run's traces (`motor_neurons.csv`, `joints.csv`) into `dir`.
pub fn attach_streams(app: &mut App, dir: &Path, about: &str) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: cannot create: {e}", dir.display()))?;
    let streams = Streams::create(dir, app.world().resource::<BodyModel>(), about)
        .map_err(|e| format!("{}: {e}", dir.display()))?;
    app.world_mut().resource_mut::<Recorder>().streams = Some(streams);
    Ok(())
}

/// After a run: its measures as `metrics.json` text, and with `out` the figures, the motion (BVH at
/// `bvh_fps`, default 100, and the GIF), the traces finished and `metrics.json` written there.
pub fn write_outputs(
    app: &mut App,
    name: &str,
    scene: &Scene,
    out: Option<&Path>,
    bvh_fps: Option<f64>,
) -> Result<String, String> {
    let (metrics, measures) = measure(app, name, scene.seed);
    let json = serde_json::to_string_pretty(&metrics).expect("metrics serialise");
    if let Some(dir) = out {
        let title = format!("{} (seed {})", scene.name, scene.seed);
        write_figures(app, &measures, &title, dir)?;
        super::motion_out::write_motion(
            app.world(),
            &measures,
            &title,
            dir,
            bvh_fps.unwrap_or(crate::demonstration::avatar_bvh::DEFAULT_FPS),
        )?;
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
    Ok(json)
}

/// The process's minor page faults so far (Linux; `None` elsewhere): field 10 of `/proc/self/stat`.
pub fn minor_page_faults() -> Option<u64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // the fields after the command name, which is in parentheses and may hold spaces
    let rest = stat.rsplit_once(')')?.1;
    rest.split_whitespace().nth(7)?.parse().ok()
}

/// The process's peak resident memory (KiB), where the system says (Linux: `VmHWM`).
pub fn peak_memory_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
}

#[cfg(test)]
mod tests {
    #[test]
    fn touching_fresh_memory_counts_page_faults() {
        let Some(before) = super::minor_page_faults() else {
            return; // not Linux
        };
        // 16 MiB written a page at a time: thousands of first touches
        let mut v = vec![0u8; 16 << 20];
        for k in (0..v.len()).step_by(4096) {
            v[k] = 1;
        }
        std::hint::black_box(&v);
        let after = super::minor_page_faults().unwrap();
        assert!(after >= before + 1000, "{before} → {after}");
    }
}
