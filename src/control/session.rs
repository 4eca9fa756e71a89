//! Sessions are files: the lab logs every [`SimCommand`] it applies with the simulation tick it took
//! effect on, and *Save session* writes that log with everything a replay needs — the scene's text
//! and every file a command read (a scene opened, a network loaded), embedded with a content hash
//! that the replay checks. `mimesis run --session FILE` replays it headless and writes the usual
//! outputs (the metrics are the lesson's grade); `mimesis lab --session FILE` replays it in the window.
//!
//! Commands are applied between ticks: the lab applies them before a frame's ticks, at the boundary
//! after tick `T` (the clock reads `T`), and a replay applies each at the start of the fixed step that
//! follows tick `T` ([`replay_due`], first in the tick) — the same boundary, so the replay sees the
//! world the lab saw and gives the same metrics and traces. Pacing (pause, single steps, speed) only
//! decides when ticks run, not what they do: it is not logged. Commands that write files (save a
//! network, export a plot, save a lesson) are logged but not repeated by a replay.
//!
//! ```ron
//! (
//!     format_version: 1,
//!     mimesis: "0.1.0",
//!     scene: (path: "scenes/sequence1.ron", hash: "9f0c…", text: "(format_version: 1, …)"),
//!     files: [(path: "saves/wave.ron", hash: "…", text: "…")],
//!     commands: [
//!         (tick: 0, command: Teach(SetAngle(dof: "left_elbow.flexion", degrees: 90.0))),
//!         (tick: 120, command: Teach(AddKeyframe(at: Some(0.5), label: "bend"))),
//!     ],
//!     end_tick: 2400,
//! )
//! ```

use std::path::{Path, PathBuf};

use bevy::prelude::*;
use serde::{Deserialize, Serialize};

use super::SimCommand;

/// The session format this build writes and reads.
pub const SESSION_FORMAT_VERSION: u32 = 1;
/// The most commands a session holds (a long afternoon of slider drags is far below).
pub const MAX_COMMANDS: usize = 1_000_000;
/// The longest session replayed (ticks: 24 h simulated).
pub const MAX_TICKS: u64 = 8_640_000;

/// A file a session read, embedded.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EmbeddedFile {
    /// The path the session named it by.
    pub path: String,
    /// [`content_hash`] of `text`.
    pub hash: String,
    pub text: String,
}

impl EmbeddedFile {
    pub fn new(path: &Path, text: String) -> Self {
        Self {
            path: path.display().to_string(),
            hash: content_hash(&text),
            text,
        }
    }
}

/// A command and the tick after which it took effect.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Logged {
    pub tick: u64,
    pub command: SimCommand,
}

/// A session file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SessionFile {
    pub format_version: u32,
    #[serde(default)]
    pub mimesis: String,
    /// The scene the session started with.
    pub scene: EmbeddedFile,
    /// Every other file a command read, in the order read.
    #[serde(default)]
    pub files: Vec<EmbeddedFile>,
    pub commands: Vec<Logged>,
    /// The tick the session was saved at: a replay runs to it.
    pub end_tick: u64,
}

/// FNV-1a (64 bit) of a text, in hex: enough to tell that an embedded file is the one logged (an
/// integrity check, not a security one).
pub fn content_hash(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// A session problem, located.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{file}{location}: {message}")]
pub struct SessionError {
    pub file: String,
    pub location: String,
    pub message: String,
}

impl SessionFile {
    /// Parse and check a session's text; `file` names it in errors.
    pub fn parse(file: &str, text: &str) -> Result<SessionFile, SessionError> {
        let err = |location: String, message: String| SessionError {
            file: file.to_string(),
            location,
            message,
        };
        let options = ron::Options::default()
            .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
        let s: SessionFile = options.from_str(text).map_err(|e| {
            err(
                format!(":{}:{}", e.span.start.line, e.span.start.col),
                e.code.to_string(),
            )
        })?;
        if s.format_version == 0 || s.format_version > SESSION_FORMAT_VERSION {
            return Err(err(
                String::new(),
                format!(
                    "format_version {} is not one this build reads (1 to {SESSION_FORMAT_VERSION})",
                    s.format_version
                ),
            ));
        }
        for (k, f) in std::iter::once(&s.scene).chain(&s.files).enumerate() {
            if content_hash(&f.text) != f.hash {
                return Err(err(
                    if k == 0 {
                        " (scene)".into()
                    } else {
                        format!(" (files[{}])", k - 1)
                    },
                    format!(
                        "the embedded `{}` does not match its hash (edited after the session?)",
                        f.path
                    ),
                ));
            }
        }
        if s.commands.len() > MAX_COMMANDS {
            return Err(err(
                " (commands)".into(),
                format!("more than {MAX_COMMANDS} commands"),
            ));
        }
        if s.end_tick > MAX_TICKS {
            return Err(err(
                " (end_tick)".into(),
                format!(
                    "{} ticks: a session replays at most {MAX_TICKS}",
                    s.end_tick
                ),
            ));
        }
        let mut last = 0;
        let skeleton = crate::body::skeleton::Skeleton::humanoid();
        for (k, c) in s.commands.iter().enumerate() {
            if let Some(problem) = command_problem(&c.command, &skeleton) {
                return Err(err(command_place(text, k), problem));
            }
            if c.tick < last || c.tick > s.end_tick {
                return Err(err(
                    command_place(text, k),
                    format!(
                        "tick {} is out of order (after {last}, at most end_tick {})",
                        c.tick, s.end_tick
                    ),
                ));
            }
            last = c.tick;
            let named = |p: &PathBuf| s.files.iter().any(|f| Path::new(&f.path) == p);
            match &c.command {
                SimCommand::OpenScene(p) | SimCommand::LoadNetwork(p) if !named(p) => {
                    return Err(err(
                        command_place(text, k),
                        format!("`{}` is read but not embedded in `files`", p.display()),
                    ));
                }
                _ => {}
            }
        }
        Ok(s)
    }

    /// Read a session file.
    pub fn load(path: &Path) -> Result<SessionFile, SessionError> {
        let file = path.display().to_string();
        let text = crate::fsutil::read_text_bounded(path, 512 * 1024 * 1024).map_err(|e| {
            SessionError {
                file: file.clone(),
                location: String::new(),
                message: e,
            }
        })?;
        Self::parse(&file, &text)
    }

    /// The session as RON text.
    pub fn to_text(&self) -> Result<String, String> {
        ron::ser::to_string_pretty(
            self,
            ron::ser::PrettyConfig::default()
                .struct_names(false)
                .extensions(ron::extensions::Extensions::IMPLICIT_SOME),
        )
        .map_err(|e| e.to_string())
    }

    /// The embedded text of a file a command names.
    pub fn file(&self, path: &Path) -> Option<&EmbeddedFile> {
        self.files.iter().rev().find(|f| Path::new(&f.path) == path)
    }
}

/// Where command `k` is written: `:line:column (commands[k])`.
fn command_place(text: &str, k: usize) -> String {
    let from = text.find("commands:").unwrap_or(0);
    let at = text[from..]
        .match_indices("tick:")
        .nth(k)
        .map(|(i, _)| from + i);
    match at {
        Some(i) => {
            let line = text[..i].matches('\n').count() + 1;
            let col = i - text[..i].rfind('\n').map(|n| n + 1).unwrap_or(0) + 1;
            format!(":{line}:{col} (commands[{k}])")
        }
        None => format!(" (commands[{k}])"),
    }
}

/// What is wrong with a logged command before it is replayed: names the model does not have, values
/// out of their ranges.
fn command_problem(c: &SimCommand, sk: &crate::body::skeleton::Skeleton) -> Option<String> {
    use crate::experiment::teaching::TeachCommand as T;
    let dof = |n: &str| {
        sk.dof_index(n)
            .is_none()
            .then(|| format!("unknown DOF `{n}` (see `mimesis skeleton` for the names)"))
    };
    let segment = |n: &str| {
        sk.segment_index(n)
            .is_none()
            .then(|| format!("unknown segment `{n}`"))
    };
    let finite = |what: &str, v: f64| (!v.is_finite()).then(|| format!("{what} is not a number"));
    match c {
        SimCommand::SetParameter { name, value } => crate::params::Params::default()
            .set(name, *value)
            .err()
            .map(|e| e.to_string()),
        SimCommand::Teach(t) => match t {
            T::SetAngle { dof: d, degrees } => dof(d).or_else(|| finite("degrees", *degrees)),
            T::Drag { segment: s, target } => segment(s).or_else(|| {
                target
                    .iter()
                    .find(|v| !v.is_finite())
                    .map(|_| "a drag target is not a number".to_string())
            }),
            T::Twist {
                segment: s,
                degrees,
            } => segment(s).or_else(|| finite("degrees", *degrees)),
            T::TogglePrimitive(p) => (!crate::body::primitives::PRIMITIVES.contains(&p.as_str()))
                .then(|| {
                    format!(
                        "unknown primitive `{p}`; valid: {}",
                        crate::body::primitives::PRIMITIVES.join(", ")
                    )
                }),
            T::AddKeyframe { at: Some(at), .. } | T::MoveKeyframe { at, .. } => (!at.is_finite()
                || *at < 0.0
                || *at >= crate::experiment::teaching::lesson::MAX_REPETITION_SECONDS)
                .then(|| format!("a keyframe at {at} s is out of range")),
            _ => None,
        },
        _ => None,
    }
}

/// The commands being logged (the lab logs from its start). Ticks count the ticks run since the
/// session started (a scene opened restarts the scene's clock, not the session's).
#[derive(Resource, Clone, Debug)]
pub struct SessionLog {
    pub scene: EmbeddedFile,
    pub files: Vec<EmbeddedFile>,
    pub commands: Vec<Logged>,
    pub elapsed: u64,
}

impl SessionLog {
    /// A log that starts with the installed scene (its file's text as it is now).
    pub fn starting(path: &Path, text: String) -> Self {
        Self {
            scene: EmbeddedFile::new(path, text),
            files: vec![],
            commands: vec![],
            elapsed: 0,
        }
    }

    /// The session up to `tick`.
    pub fn session(&self, tick: u64) -> SessionFile {
        SessionFile {
            format_version: SESSION_FORMAT_VERSION,
            mimesis: env!("CARGO_PKG_VERSION").into(),
            scene: self.scene.clone(),
            files: self.files.clone(),
            commands: self.commands.clone(),
            end_tick: tick,
        }
    }
}

/// Whether a command changes what the ticks do (logged) or only when they run (not logged).
pub fn changes_the_simulation(c: &SimCommand) -> bool {
    !matches!(
        c,
        SimCommand::SetPaused(_)
            | SimCommand::TogglePause
            | SimCommand::StepTicks(_)
            | SimCommand::StepDemonstrationSteps(_)
            | SimCommand::StepPhases(_)
            | SimCommand::SetSpeed(_)
            | SimCommand::SaveSession(_)
    )
}

/// Whether a replay repeats the command (file writes are not repeated).
pub fn replayed(c: &SimCommand) -> bool {
    !matches!(
        c,
        SimCommand::SaveNetwork(_)
            | SimCommand::ExportHistory { .. }
            | SimCommand::ExportMotion(_)
            | SimCommand::SaveSession(_)
            | SimCommand::Teach(crate::experiment::teaching::TeachCommand::SaveScene(_))
    )
}

/// Log a command about to be applied (reading the files it names, to embed them).
pub fn log(world: &mut World, command: &SimCommand) {
    if !changes_the_simulation(command) {
        return;
    }
    let Some(mut log) = world.get_resource_mut::<SessionLog>() else {
        return;
    };
    let tick = log.elapsed;
    if let SimCommand::OpenScene(p) | SimCommand::LoadNetwork(p) = command
        && let Ok(text) = std::fs::read_to_string(p)
    {
        let f = EmbeddedFile::new(p, text);
        if !log.files.contains(&f) {
            log.files.push(f);
        }
    }
    if log.commands.len() < MAX_COMMANDS {
        log.commands.push(Logged {
            tick,
            command: command.clone(),
        });
    }
}

/// Write the session logged so far.
pub fn save(world: &mut World, path: &Path) -> Result<String, String> {
    let log = world
        .get_resource::<SessionLog>()
        .ok_or("no session is being logged")?;
    let tick = log.elapsed;
    let session = log.session(tick);
    let text = session.to_text()?;
    SessionFile::parse(&path.display().to_string(), &text).map_err(|e| e.to_string())?;
    crate::fsutil::write_atomic(path, text.as_bytes())
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(format!(
        "saved the session ({} commands, {:.1} s) to {}",
        session.commands.len(),
        tick as f64 * crate::schedule::TICK_SECONDS,
        path.display()
    ))
}

/// A session being replayed: the commands still to apply, and where the files they read went.
#[derive(Resource, Clone, Debug)]
pub struct Replay {
    pub commands: std::collections::VecDeque<Logged>,
    /// Embedded files written out for the commands that read them: logged path → file.
    pub files: Vec<(PathBuf, PathBuf)>,
    pub end_tick: u64,
    /// Ticks run since the replay started.
    pub elapsed: u64,
}

impl Replay {
    /// Prepare a replay: a command reads the text logged, not what its path holds today — the file
    /// itself while it still holds that text (so a scene's relative recordings are found as in the
    /// session), else the embedded text written under `dir` with the file's own name.
    pub fn new(session: &SessionFile, dir: &Path) -> Result<Self, String> {
        let mut files = Vec::new();
        for (k, f) in session.files.iter().enumerate() {
            let logged = PathBuf::from(&f.path);
            let unchanged =
                std::fs::read_to_string(&logged).is_ok_and(|text| content_hash(&text) == f.hash);
            if unchanged {
                files.push((logged.clone(), logged));
                continue;
            }
            let name = logged
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| "file".into());
            let folder = dir.join(k.to_string());
            std::fs::create_dir_all(&folder).map_err(|e| format!("{}: {e}", folder.display()))?;
            let out = folder.join(name);
            std::fs::write(&out, &f.text).map_err(|e| format!("{}: {e}", out.display()))?;
            files.push((logged, out));
        }
        Ok(Self {
            commands: session.commands.iter().cloned().collect(),
            files,
            end_tick: session.end_tick,
            elapsed: 0,
        })
    }

    fn local(&self, p: &Path) -> PathBuf {
        self.files
            .iter()
            .rev()
            .find(|(logged, _)| logged == p)
            .map(|(_, here)| here.clone())
            .unwrap_or_else(|| p.to_path_buf())
    }
}

/// Last in every tick: the session's tick count.
pub fn count_tick(log: Option<ResMut<SessionLog>>, replay: Option<ResMut<Replay>>) {
    if let Some(mut l) = log {
        l.elapsed += 1;
    }
    if let Some(mut r) = replay {
        r.elapsed += 1;
    }
}

/// First in every tick: apply the logged commands that took effect after the tick just run.
pub fn replay_due(world: &mut World) {
    let Some(tick) = world.get_resource::<Replay>().map(|r| r.elapsed) else {
        return;
    };
    loop {
        let Some(mut replay) = world.get_resource_mut::<Replay>() else {
            return;
        };
        if replay.commands.front().is_none_or(|c| c.tick > tick) {
            return;
        }
        let Logged { command, .. } = replay.commands.pop_front().expect("a command is due");
        let command = match command {
            SimCommand::OpenScene(p) => SimCommand::OpenScene(replay.local(&p)),
            SimCommand::LoadNetwork(p) => SimCommand::LoadNetwork(replay.local(&p)),
            c => c,
        };
        if replayed(&command) {
            super::apply(world, command);
        }
    }
}

/// The scene a session starts with, parsed from its embedded text (its recordings are looked up from
/// the path it was logged at).
pub fn scene_of(session: &SessionFile) -> Result<crate::scene::Scene, String> {
    crate::scene::Scene::parse(&session.scene.path, &session.scene.text).map_err(|e| e.to_string())
}

/// Where a replay writes the files a session embeds.
pub fn replay_dir() -> PathBuf {
    std::env::temp_dir().join(format!("mimesis-replay-{}", std::process::id()))
}

/// `mimesis run --session FILE`: replay a session headless to its end and write the usual outputs.
pub fn run_session(
    path: &Path,
    out: Option<&Path>,
    timing: bool,
    bvh_fps: Option<f64>,
) -> Result<String, String> {
    use crate::experiment::run;
    use bevy::time::TimeUpdateStrategy;
    let session = SessionFile::load(path).map_err(|e| e.to_string())?;
    let scene = scene_of(&session)?;
    let mut app = run::build_app(&scene, &session.scene.path, &[]).map_err(|e| e.to_string())?;
    app.add_plugins(super::ControlPlugin);
    let dir = replay_dir();
    app.insert_resource(Replay::new(&session, &dir)?);
    run::single_threaded(&mut app);
    run::ensure_ready(&mut app);
    if let Some(out) = out {
        let about = format!(
            "mimesis {} replay of the session {} (scene \"{}\"), seed {}",
            env!("CARGO_PKG_VERSION"),
            path.display(),
            scene.name,
            scene.seed
        );
        run::attach_streams(&mut app, out, &about)?;
    }
    let start = std::time::Instant::now();
    loop {
        let done = app.world().resource::<Replay>().elapsed;
        if done >= session.end_tick {
            break;
        }
        let step = (session.end_tick - done).min(100) as u32;
        app.insert_resource(TimeUpdateStrategy::FixedTimesteps(step));
        app.update();
    }
    let wall = start.elapsed().as_secs_f64();
    let _ = std::fs::remove_dir_all(&dir);
    let (name, current) = {
        let c = app
            .world()
            .resource::<crate::experiment::stage::CurrentScene>();
        (c.stem(), c.scene.clone())
    };
    let mut text = run::write_outputs(&mut app, &name, &current, out, bvh_fps)?;
    if timing {
        let simulated = session.end_tick as f64 * crate::schedule::TICK_SECONDS;
        text.push_str(&format!(
            "\ntiming: {simulated:.2} s simulated in {wall:.2} s wall: {:.1}× real time",
            simulated / wall.max(1e-9)
        ));
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn session() -> SessionFile {
        SessionFile {
            format_version: 1,
            mimesis: "0.1.0".into(),
            scene: EmbeddedFile::new(Path::new("scenes/a.ron"), "(x)".into()),
            files: vec![EmbeddedFile::new(Path::new("saves/n.ron"), "(net)".into())],
            commands: vec![
                Logged {
                    tick: 0,
                    command: SimCommand::RunPlan,
                },
                Logged {
                    tick: 5,
                    command: SimCommand::LoadNetwork("saves/n.ron".into()),
                },
                Logged {
                    tick: 9,
                    command: SimCommand::Teach(
                        crate::experiment::teaching::TeachCommand::SetAngle {
                            dof: "left_elbow.flexion".into(),
                            degrees: 30.0,
                        },
                    ),
                },
            ],
            end_tick: 10,
        }
    }

    #[test]
    fn a_session_reads_back_as_written() {
        let s = session();
        let text = s.to_text().unwrap();
        assert_eq!(SessionFile::parse("s.ron", &text).unwrap(), s);
        assert_eq!(content_hash("abc"), content_hash("abc"));
        assert_ne!(content_hash("abc"), content_hash("abd"));
    }

    #[test]
    fn bad_sessions_are_refused_with_the_place() {
        let s = session();
        let mut edited = s.clone();
        edited.files[0].text.push(' ');
        let e = SessionFile::parse("s.ron", &edited.to_text().unwrap()).unwrap_err();
        assert!(
            e.to_string().contains("files[0]") && e.to_string().contains("hash"),
            "{e}"
        );
        let mut late = s.clone();
        late.commands[1].tick = 50;
        let e = SessionFile::parse("s.ron", &late.to_text().unwrap()).unwrap_err();
        assert!(e.to_string().contains("commands[1]"), "{e}");
        let mut unembedded = s.clone();
        unembedded.files.clear();
        let e = SessionFile::parse("s.ron", &unembedded.to_text().unwrap()).unwrap_err();
        assert!(e.to_string().contains("not embedded"), "{e}");
        let e = SessionFile::parse("s.ron", "(format_version: 1, oops)").unwrap_err();
        assert!(e.to_string().starts_with("s.ron:1:"), "{e}");
        let mut future = s;
        future.format_version = 9;
        assert!(
            SessionFile::parse("s.ron", &future.to_text().unwrap())
                .unwrap_err()
                .to_string()
                .contains("format_version 9")
        );
    }

    #[test]
    fn pacing_is_not_logged_and_file_writes_are_not_replayed() {
        assert!(!changes_the_simulation(&SimCommand::SetPaused(true)));
        assert!(changes_the_simulation(&SimCommand::Forget));
        assert!(!replayed(&SimCommand::SaveNetwork("x".into())));
        assert!(replayed(&SimCommand::LoadNetwork("x".into())));
    }
}
