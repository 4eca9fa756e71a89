//! Teaching in the lab: the teacher poses the imitatee, keeps poses as keyframes or records a movement
//! live, shows it, teaches it to the imitator as a named skill, has it reproduced and compares — and
//! keeps the lesson as a scene file.
//!
//! Everything a teacher does is a [`TeachCommand`] (sent by the lab's Teach panel and its 3D view,
//! by tests and by session replays alike, through [`crate::control::SimCommand::Teach`]); [`apply`] is
//! its one interpreter and [`Teaching`] the one owner of the teacher's work. The lesson itself is pure
//! data ([`lesson`], [`live`]); the model sees nothing new: a keyframed lesson is a motor program, as a
//! scene scripts one (the paper's sequences 1 and 3 were "generated in simulation using the imitatee's
//! avatar"), a live recording a joint-angle table played like an imported recording, and teaching is
//! the scene's Observe phase.
//!
//! * **Posing** ([`hold`]): while the drive is idle and the teacher poses, the imitatee's spinal
//!   postural interneurons hold the pose — the path a program step takes — and the imitator idles. A pose
//!   edit stops whatever the drive was doing; any phase that starts ends the posing.
//! * **Dragging** a limb solves damped-least-squares IK on its chain ([`crate::body::ik`]).
//! * **Undo/redo** covers every edit, the pose included; consecutive moves of one slider or one
//!   drag are one edit.

pub mod hold;
pub mod judge;
pub mod lesson;
pub mod limbs;
pub mod live;

use std::path::{Path, PathBuf};

use bevy::prelude::*;
use nalgebra::Vector3;

use crate::body::BodyModel;
use crate::body::primitives::PRIMITIVES;
use crate::demonstration::Demonstration;
use crate::plan::{Drive, DriveRequest, PhaseStep};
use crate::scene::{DemonstrationSpec, RecordingSpec, Scene};
use lesson::{Keyframe, Lesson};
use limbs::Limb;
use live::LiveTake;

/// The skill a lesson is taught as when the teacher names none.
pub const DEFAULT_SKILL: &str = "taught";
/// The rest after teaching, before a reproduction (as the shipped scenes rest).
pub const REST_AFTER_TEACHING: f64 = 1.0;

/// What a teacher can do.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum TeachCommand {
    /// Set one DOF of the pose (degrees, clamped to its range; mirrored when mirroring is on).
    SetAngle {
        dof: String,
        degrees: f64,
    },
    /// A limb (or, with `None`, the whole body) back to rest.
    Rest(Option<Limb>),
    SetMirror(bool),
    /// Drag the handle of a segment (`left_wrist`: the hand) to a world point (m): IK on its chain.
    Drag {
        segment: String,
        target: [f64; 3],
    },
    /// Turn a segment's twist DOF by this many degrees.
    Twist {
        segment: String,
        degrees: f64,
    },
    /// Hold the current pose on the imitatee (stops the drive).
    Pose,
    /// A primitive on or off for the next keyframe.
    TogglePrimitive(String),
    /// Keep the pose (and the primitives toggled) as a keyframe at this time (s; `None`: one second
    /// after the last).
    AddKeyframe {
        at: Option<f64>,
        label: String,
    },
    /// Select a keyframe to re-pose it (its pose becomes the pose; edits change it), or none.
    SelectKeyframe(Option<usize>),
    MoveKeyframe {
        index: usize,
        at: f64,
    },
    DeleteKeyframe(usize),
    LabelKeyframe {
        index: usize,
        label: String,
    },
    /// The repetition's length (s), or `None` for the last keyframe + 1 s.
    SetRepetition(Option<f64>),
    /// Start afresh (an undoable edit).
    ClearLesson,
    Undo,
    Redo,
    /// Start or stop recording live (the imitatee's angles every tick, at most 60 s).
    Record(bool),
    /// The live recording becomes keyframes at its steps.
    RecordingToKeyframes,
    /// The imitatee performs the lesson once; the imitator watches with learning off (and says what
    /// it recognises).
    Show {
        skill: String,
    },
    /// The imitator observes the lesson `repetitions` times and learns it as the skill `skill`.
    Teach {
        skill: String,
        repetitions: u32,
    },
    /// Write the lesson as a scene (a live recording goes to a table beside it).
    SaveScene(PathBuf),
}

/// What the lesson teaches: its keyframes, or the live recording.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Source {
    #[default]
    Keyframes,
    Recording,
}

/// What an undo restores.
#[derive(Clone, Debug, PartialEq)]
struct Snapshot {
    pose: Vec<f64>,
    lesson: Lesson,
    selected: Option<usize>,
    primitives: Vec<String>,
}

/// The teacher's work: the pose, the lesson, the recording, and their history.
#[derive(Resource, Clone, Debug, Default)]
pub struct Teaching {
    /// The pose the teacher sets (rad per DOF).
    pub pose: Vec<f64>,
    /// The teacher has the imitatee: it holds [`Teaching::pose`] (the drive's pose phase).
    pub posing: bool,
    pub mirror: bool,
    pub lesson: Lesson,
    pub selected: Option<usize>,
    /// Primitives toggled for the next keyframe.
    pub primitives: Vec<String>,
    pub source: Source,
    /// Recording live, and the last recording.
    pub recording: bool,
    pub take: LiveTake,
    /// Repetitions taught per skill in this lesson (what a saved scene observes).
    pub taught: Vec<(String, u32)>,
    /// Work not yet kept in a file.
    pub unsaved: bool,
    undo: Vec<Snapshot>,
    redo: Vec<Snapshot>,
    /// The last edit, when the next one of the same kind merges into it (a slider's drag).
    merging: Option<String>,
}

/// The most edits kept for undo.
pub const UNDO_DEPTH: usize = 500;

impl Teaching {
    pub fn new(dofs: usize) -> Self {
        Self {
            pose: vec![0.0; dofs],
            ..Default::default()
        }
    }

    fn snapshot(&self) -> Snapshot {
        Snapshot {
            pose: self.pose.clone(),
            lesson: self.lesson.clone(),
            selected: self.selected,
            primitives: self.primitives.clone(),
        }
    }

    fn restore(&mut self, s: Snapshot) {
        self.pose = s.pose;
        self.lesson = s.lesson;
        self.selected = s.selected;
        self.primitives = s.primitives;
    }

    /// Before an edit: remember the state for undo (unless it continues the last edit of `merge`).
    fn edit(&mut self, merge: Option<String>) {
        if merge.is_none() || merge != self.merging {
            self.undo.push(self.snapshot());
            if self.undo.len() > UNDO_DEPTH {
                self.undo.remove(0);
            }
        }
        self.redo.clear();
        self.merging = merge;
        self.unsaved = true;
    }

    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }

    fn undo(&mut self) -> bool {
        let Some(s) = self.undo.pop() else {
            return false;
        };
        self.redo.push(self.snapshot());
        self.restore(s);
        self.merging = None;
        true
    }

    fn redo(&mut self) -> bool {
        let Some(s) = self.redo.pop() else {
            return false;
        };
        self.undo.push(self.snapshot());
        self.restore(s);
        self.merging = None;
        true
    }

    /// Set DOF `d` (rad, clamped), and its mirror image when mirroring.
    fn set(&mut self, model: &BodyModel, d: usize, q: f64) {
        let sk = &model.skeleton;
        let dof = &sk.dofs[d];
        self.pose[d] = q.clamp(dof.min, dof.max);
        if self.mirror
            && let Some(o) = limbs::counterpart(sk, d)
        {
            self.pose[o] = self.pose[d];
        }
    }

    /// The selected keyframe follows the pose.
    fn follow_selection(&mut self) {
        if let Some(i) = self.selected
            && let Some(k) = self.lesson.keyframes.get_mut(i)
        {
            k.pose.clone_from(&self.pose);
        }
    }

    /// The lesson as the scene's demonstration of a skill: its program, or the live recording as a
    /// table (written to `table` when given, for a scene file).
    pub fn demonstration(
        &self,
        model: &BodyModel,
        table: Option<&Path>,
    ) -> Result<(DemonstrationSpec, Demonstration), String> {
        let sk = &model.skeleton;
        match self.source {
            Source::Keyframes => {
                let spec = DemonstrationSpec::Program(self.lesson.program(sk)?);
                let scene = Scene {
                    format_version: crate::scene::SCENE_FORMAT_VERSION,
                    name: String::new(),
                    description: String::new(),
                    seed: 0,
                    parameters: Default::default(),
                    demonstration: Some(spec.clone()),
                    demonstrations: Default::default(),
                    phases: vec![],
                };
                let d = scene
                    .demonstration("the lesson", sk)
                    .map_err(|e| e.to_string())?;
                Ok((spec, d))
            }
            Source::Recording => {
                if self.take.frames.len() < 10 {
                    return Err(
                        "nothing recorded yet: switch Record on and move the imitatee".into(),
                    );
                }
                let text = self.take.table(sk);
                let path = table
                    .map(Path::to_path_buf)
                    .unwrap_or_else(|| PathBuf::from("live-recording.csv"));
                let spec = RecordingSpec {
                    path: path
                        .file_name()
                        .map(|f| f.to_string_lossy().into_owned())
                        .unwrap_or_default(),
                    start: 0.0,
                    end: None,
                    speed: 1.0,
                    repeat: 1,
                    wrap: false,
                    fps: None,
                    plane: Default::default(),
                    retarget: Default::default(),
                    transition: 0.5,
                    avatar: Default::default(),
                };
                let file = path.display().to_string();
                let r = crate::demonstration::recording::parse(&path, &file, text, None)
                    .map_err(|e| e.to_string())?;
                let d = Demonstration::recording(&r, &spec, sk)?;
                Ok((DemonstrationSpec::Recording(spec), d))
            }
        }
    }
}

/// Teaching's resources and systems: the pose held, the live recording, the last reproduction judged.
pub struct TeachingPlugin;

impl Plugin for TeachingPlugin {
    fn build(&self, app: &mut App) {
        let dofs = app
            .world_mut()
            .get_resource_or_init::<BodyModel>()
            .skeleton
            .dof_count();
        app.insert_resource(Teaching::new(dofs))
            .init_resource::<judge::Judgement>()
            .add_systems(
                FixedUpdate,
                hold::hold_pose.in_set(crate::schedule::TickSystems::Demonstrate),
            )
            .add_systems(
                FixedUpdate,
                (hold::sample_live, judge::judge).in_set(crate::schedule::TickSystems::End),
            );
    }
}

/// What came of a command: a line for the status log, or an error.
pub type Outcome = Result<String, String>;

/// Apply a teacher's command.
pub fn apply(world: &mut World, command: TeachCommand) -> Outcome {
    let model = world.resource::<BodyModel>().clone();
    let sk = &model.skeleton;
    let dof = |name: &str| {
        sk.dof_index(name)
            .ok_or_else(|| format!("unknown DOF `{name}` (see `mimesis skeleton` for the names)"))
    };
    let segment = |name: &str| {
        sk.segment_index(name)
            .ok_or_else(|| format!("unknown segment `{name}`"))
    };
    match command {
        TeachCommand::SetAngle { dof: name, degrees } => {
            let d = dof(&name)?;
            if !degrees.is_finite() {
                return Err(format!("{name} = {degrees}: not a number of degrees"));
            }
            pose_edit(world, Some(format!("angle {name}")), |t| {
                t.set(&model, d, degrees.to_radians())
            });
            Ok(String::new())
        }
        TeachCommand::Rest(limb) => {
            let dofs: Vec<usize> = match limb {
                Some(l) => l.dofs(sk),
                None => (0..sk.dof_count()).collect(),
            };
            pose_edit(world, None, |t| {
                for d in dofs {
                    t.set(&model, d, 0.0);
                }
            });
            Ok(format!(
                "{} at rest",
                limb.map(Limb::name).unwrap_or("the whole body")
            ))
        }
        TeachCommand::SetMirror(on) => {
            world.resource_mut::<Teaching>().mirror = on;
            Ok(String::new())
        }
        TeachCommand::Drag {
            segment: name,
            target,
        } => {
            let s = segment(&name)?;
            let handle = crate::body::ik::handle_for(sk, s).ok_or_else(|| {
                format!("`{name}` is not posed by dragging (the pelvis is supported)")
            })?;
            let target = Vector3::new(target[0], target[1], target[2]);
            if !target.iter().all(|v| v.is_finite()) {
                return Err("a drag to a point that is not a number".into());
            }
            let placement = imitatee_placement(world);
            let pose = world.resource::<Teaching>().pose.clone();
            let solved = crate::body::ik::solve(sk, &placement, &pose, &handle, &target);
            pose_edit(world, Some(format!("drag {name}")), |t| {
                for &d in &handle.chain {
                    t.set(&model, d, solved[d]);
                }
            });
            Ok(String::new())
        }
        TeachCommand::Twist {
            segment: name,
            degrees,
        } => {
            let s = segment(&name)?;
            let d = crate::body::ik::twist_dof(sk, s)
                .ok_or_else(|| format!("`{name}` has no twist"))?;
            if !degrees.is_finite() {
                return Err("a twist that is not a number".into());
            }
            pose_edit(world, Some(format!("twist {name}")), |t| {
                let q = t.pose[d] + degrees.to_radians();
                t.set(&model, d, q)
            });
            Ok(String::new())
        }
        TeachCommand::Pose => {
            start_posing(world);
            Ok("posing: the imitatee holds the pose".into())
        }
        TeachCommand::TogglePrimitive(p) => {
            if !PRIMITIVES.contains(&p.as_str()) {
                return Err(format!(
                    "unknown primitive `{p}`; valid: {}",
                    PRIMITIVES.join(", ")
                ));
            }
            let mut t = world.resource_mut::<Teaching>();
            t.edit(None);
            match t.primitives.iter().position(|x| *x == p) {
                Some(i) => {
                    t.primitives.remove(i);
                }
                None => t.primitives.push(p),
            }
            Ok(String::new())
        }
        TeachCommand::AddKeyframe { at, label } => {
            let mut t = world.resource_mut::<Teaching>();
            let at = at.unwrap_or_else(|| t.lesson.next_time());
            let keyframe = Keyframe {
                at,
                label: label.clone(),
                pose: t.pose.clone(),
                primitives: t.primitives.clone(),
            };
            let mut lesson = t.lesson.clone();
            let i = lesson.insert(keyframe)?;
            t.edit(None);
            t.lesson = lesson;
            t.primitives.clear();
            t.selected = None;
            t.source = Source::Keyframes;
            Ok(format!(
                "keyframe {} at {:.2} s",
                i + 1,
                t.lesson.keyframes[i].at
            ))
        }
        TeachCommand::SelectKeyframe(i) => {
            let mut t = world.resource_mut::<Teaching>();
            match i {
                Some(i) if i >= t.lesson.keyframes.len() => Err(format!("no keyframe {}", i + 1)),
                Some(i) => {
                    t.edit(None);
                    t.selected = Some(i);
                    t.pose = t.lesson.keyframes[i].pose.clone();
                    start_posing(world);
                    Ok(String::new())
                }
                None => {
                    t.selected = None;
                    Ok(String::new())
                }
            }
        }
        TeachCommand::MoveKeyframe { index, at } => {
            let mut t = world.resource_mut::<Teaching>();
            let mut lesson = t.lesson.clone();
            lesson.retime(index, at)?;
            t.edit(Some(format!("move {index}")));
            t.lesson = lesson;
            Ok(String::new())
        }
        TeachCommand::DeleteKeyframe(i) => {
            let mut t = world.resource_mut::<Teaching>();
            if i >= t.lesson.keyframes.len() {
                return Err(format!("no keyframe {}", i + 1));
            }
            t.edit(None);
            t.lesson.keyframes.remove(i);
            t.selected = None;
            Ok(format!("deleted keyframe {}", i + 1))
        }
        TeachCommand::LabelKeyframe { index, label } => {
            let mut t = world.resource_mut::<Teaching>();
            if index >= t.lesson.keyframes.len() {
                return Err(format!("no keyframe {}", index + 1));
            }
            t.edit(Some(format!("label {index}")));
            t.lesson.keyframes[index].label = label;
            Ok(String::new())
        }
        TeachCommand::SetRepetition(s) => {
            let mut t = world.resource_mut::<Teaching>();
            let mut lesson = t.lesson.clone();
            lesson.set_repetition(s)?;
            t.edit(Some("repetition".into()));
            t.lesson = lesson;
            Ok(String::new())
        }
        TeachCommand::ClearLesson => {
            let mut t = world.resource_mut::<Teaching>();
            t.edit(None);
            t.lesson = Lesson::default();
            t.selected = None;
            Ok("a new lesson".into())
        }
        TeachCommand::Undo => {
            if world.resource_mut::<Teaching>().undo() {
                hold_if_posing(world);
                Ok("undone".into())
            } else {
                Err("nothing to undo".into())
            }
        }
        TeachCommand::Redo => {
            if world.resource_mut::<Teaching>().redo() {
                hold_if_posing(world);
                Ok("redone".into())
            } else {
                Err("nothing to redo".into())
            }
        }
        TeachCommand::Record(on) => {
            if on {
                start_posing(world);
                let mut t = world.resource_mut::<Teaching>();
                t.take = LiveTake::default();
                t.recording = true;
                Ok(format!(
                    "recording (at most {:.0} s): move the imitatee",
                    live::MAX_RECORD_SECONDS
                ))
            } else {
                let mut t = world.resource_mut::<Teaching>();
                let was = std::mem::replace(&mut t.recording, false);
                if was {
                    t.source = Source::Recording;
                    t.unsaved = true;
                }
                Ok(format!("recorded {:.2} s", t.take.seconds()))
            }
        }
        TeachCommand::RecordingToKeyframes => {
            let mut t = world.resource_mut::<Teaching>();
            let lesson = t.take.to_keyframes(sk)?;
            t.edit(None);
            let n = lesson.keyframes.len();
            t.lesson = lesson;
            t.selected = None;
            t.source = Source::Keyframes;
            Ok(format!("the recording is {n} keyframes"))
        }
        TeachCommand::Show { skill } => {
            let skill = skill_name(&skill)?;
            let index = install_lesson(world, &skill)?;
            let steps = world.resource::<Drive>().skills[index].onsets.len() as u32;
            world.resource_mut::<Drive>().request =
                Some(DriveRequest::Step(PhaseStep::Recognize {
                    skill: skill.clone(),
                    steps,
                    complete: false,
                }));
            Ok(format!("showing `{skill}` (learning off)"))
        }
        TeachCommand::Teach { skill, repetitions } => {
            let skill = skill_name(&skill)?;
            if !(1..=100).contains(&repetitions) {
                return Err(format!("{repetitions} repetitions: teach 1 to 100"));
            }
            install_lesson(world, &skill)?;
            let mut drive = world.resource_mut::<Drive>();
            drive.request = Some(DriveRequest::Steps(vec![
                PhaseStep::Observe {
                    repetitions,
                    skill: Some(skill.clone()),
                },
                PhaseStep::Rest {
                    seconds: REST_AFTER_TEACHING,
                },
            ]));
            let mut t = world.resource_mut::<Teaching>();
            match t.taught.iter_mut().find(|(n, _)| *n == skill) {
                Some(e) => e.1 += repetitions,
                None => t.taught.push((skill.clone(), repetitions)),
            }
            Ok(format!("teaching `{skill}`: {repetitions} repetitions"))
        }
        TeachCommand::SaveScene(path) => save_scene(world, &path),
    }
}

/// A skill name as typed: trimmed, not empty, not too long.
fn skill_name(name: &str) -> Result<String, String> {
    let n = name.trim();
    let n = if n.is_empty() { DEFAULT_SKILL } else { n };
    if n.chars().count() > crate::plan::MAX_SKILL_NAME {
        return Err(format!(
            "a skill name of at most {} characters",
            crate::plan::MAX_SKILL_NAME
        ));
    }
    Ok(n.to_string())
}

/// The lesson becomes (or replaces) the scene's skill `skill`.
fn install_lesson(world: &mut World, skill: &str) -> Result<usize, String> {
    let model = world.resource::<BodyModel>().clone();
    let (spec, demo) = world.resource::<Teaching>().demonstration(&model, None)?;
    {
        let mut t = world.resource_mut::<Teaching>();
        t.posing = false;
        t.recording = false;
    }
    Ok(super::stage::add_skill(world, skill, spec, demo))
}

/// An edit of the pose: undoable, followed by the selected keyframe, held by the imitatee.
fn pose_edit(world: &mut World, merge: Option<String>, f: impl FnOnce(&mut Teaching)) {
    {
        let mut t = world.resource_mut::<Teaching>();
        t.edit(merge);
        f(&mut t);
        t.follow_selection();
    }
    start_posing(world);
}

/// The imitatee takes the teacher's pose: the drive enters its pose phase (whatever it was doing
/// stops) and the simulation runs, so the body is seen to follow; the pose is held from the next tick.
fn start_posing(world: &mut World) {
    if world.resource::<Drive>().phase != crate::plan::Phase::Pose {
        world.resource_mut::<Drive>().request = Some(DriveRequest::Pose);
    }
    world.resource_mut::<crate::schedule::SimControl>().paused = false;
    world.resource_mut::<Teaching>().posing = true;
}

fn hold_if_posing(world: &mut World) {
    if world.resource::<Teaching>().posing {
        start_posing(world);
    }
}

/// Where the imitatee stands.
fn imitatee_placement(world: &mut World) -> crate::body::kinematics::Placement {
    let avatars = world.get_resource::<crate::body::Avatars>().cloned();
    avatars
        .and_then(|a| {
            world
                .get::<crate::body::Avatar>(a.imitatee)
                .map(|a| a.placement)
        })
        .unwrap_or_default()
}

/// Write the lesson as a scene: the installed scene's parameters and seed, its skills with the lesson
/// (as taught, or as `taught` when it was not), and a plan that teaches it from a fresh network as the
/// lab did (observe the repetitions taught, rest, reproduce once).
fn save_scene(world: &mut World, path: &Path) -> Outcome {
    let model = world.resource::<BodyModel>().clone();
    let (mut scene, current_path) = world
        .get_resource::<super::stage::CurrentScene>()
        .map(|c| (c.scene.clone(), c.path.clone()))
        .ok_or("no scene installed")?;
    let t = world.resource::<Teaching>().clone();
    let (skill, repetitions) = t
        .taught
        .last()
        .cloned()
        .unwrap_or_else(|| (DEFAULT_SKILL.to_string(), 3));
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "lesson".into());
    let table = path.with_file_name(format!("{stem}.csv"));
    let (spec, _) = t.demonstration(&model, Some(&table))?;
    if let Some(single) = scene.demonstration.take() {
        scene
            .demonstrations
            .0
            .push((crate::plan::MAIN_SKILL.to_string(), single));
    }
    match scene.demonstrations.0.iter_mut().find(|(n, _)| *n == skill) {
        Some(slot) => slot.1 = spec.clone(),
        None => scene.demonstrations.0.push((skill.clone(), spec.clone())),
    }
    // recordings of the scene are named from its folder; keep them found from the new one
    for (_, d) in scene.demonstrations.0.iter_mut() {
        if let DemonstrationSpec::Recording(r) = d
            && r.path != spec_path(&spec)
        {
            let p = crate::scene::resolve_relative(&r.path, &current_path.display().to_string());
            if let Ok(abs) = std::fs::canonicalize(&p) {
                r.path = abs.display().to_string();
            }
        }
    }
    scene.name = if scene.name.is_empty() {
        format!("Lesson `{skill}`")
    } else {
        format!("{}: lesson `{skill}`", scene.name)
    };
    scene.phases = vec![
        PhaseStep::Observe {
            repetitions,
            skill: Some(skill.clone()),
        },
        PhaseStep::Rest {
            seconds: REST_AFTER_TEACHING,
        },
        PhaseStep::Reproduce {
            cycles: 1,
            skill: Some(skill.clone()),
        },
    ];
    let text = crate::scene::to_text(&scene).map_err(|e| format!("{}: {e}", path.display()))?;
    // what is written must read back as the same scene
    Scene::parse(&path.display().to_string(), &text).map_err(|e| e.to_string())?;
    if let DemonstrationSpec::Recording(_) = spec {
        crate::fsutil::write_atomic(&table, t.take.table(&model.skeleton).as_bytes())
            .map_err(|e| format!("{}: {e}", table.display()))?;
    }
    crate::fsutil::write_atomic(path, text.as_bytes())
        .map_err(|e| format!("{}: {e}", path.display()))?;
    world.resource_mut::<Teaching>().unsaved = false;
    Ok(format!("saved the lesson as {}", path.display()))
}

fn spec_path(spec: &DemonstrationSpec) -> String {
    match spec {
        DemonstrationSpec::Recording(r) => r.path.clone(),
        DemonstrationSpec::Program(_) => String::new(),
    }
}
