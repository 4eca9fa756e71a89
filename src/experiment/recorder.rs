//! Every signal of a run. Per tick the recorder takes both avatars' motor neurons and joint angles:
//! * streamed to CSV (`motor_neurons.csv`, `joints.csv`) when a run writes outputs — never held;
//! * kept in memory only for the two windows the measures need ([`super::window`], each capped at
//!   [`MAX_WINDOW_TICKS`](super::window::MAX_WINDOW_TICKS)): the last observed repetition of the
//!   demonstration (with the angles the imitator perceived) and the last reproduction (its first cycle
//!   plus 20 %);
//! * kept in bounded ring buffers ([`History`]) for the lab's plots.
//!
//! So a run's memory stays flat however long its phases last.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use bevy::prelude::*;

pub use super::history::History;
pub use super::window::{Latest, Take};
use crate::body::{Avatar, Avatars, BodyModel, JointState, MotorNeurons, Role, Segment};
use crate::brain::attention::Attention;
use crate::brain::temporal_cortex::TemporalCortex;
use crate::fsutil::push_f64;
use crate::neural::Layers;
use crate::plan::{Drive, Phase};
use crate::schedule::{SimClock, TickSystems};

/// One tick of both avatars.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Frame {
    pub tick: u64,
    /// Motor neurons (muscle order: each DOF's flexor then extensor), imitatee then imitator.
    pub motor: [Vec<f64>; 2],
    /// Joint angles (rad, DOF order), imitatee then imitator.
    pub angles: [Vec<f64>; 2],
}

/// CSV outputs being written.
pub struct Streams {
    motor: BufWriter<File>,
    joints: BufWriter<File>,
    /// The row being written (kept for its allocation).
    row: String,
}

impl Streams {
    /// Create `motor_neurons.csv` and `joints.csv` in `dir` with their headers.
    /// Both streams, each opening with `# ` and `about` (the run's scene and seed), then its header.
    pub fn create(dir: &Path, model: &BodyModel, about: &str) -> std::io::Result<Self> {
        let mut motor = BufWriter::new(File::create(dir.join("motor_neurons.csv"))?);
        let mut joints = BufWriter::new(File::create(dir.join("joints.csv"))?);
        writeln!(motor, "# {about}")?;
        writeln!(joints, "# {about}")?;
        let muscles = model.skeleton.muscle_names();
        let mut h = String::from("time");
        for role in [Role::Imitatee, Role::Imitator] {
            for m in &muscles {
                h.push_str(&format!(",{}.{m}", role.name()));
            }
        }
        writeln!(motor, "{h}")?;
        let mut h = String::from("time");
        for role in [Role::Imitatee, Role::Imitator] {
            for d in &model.skeleton.dofs {
                h.push_str(&format!(",{}.{}_deg", role.name(), d.name));
            }
        }
        writeln!(joints, "{h}")?;
        Ok(Self {
            motor,
            joints,
            row: String::new(),
        })
    }

    fn write(&mut self, frame: &Frame, seconds: f64) -> std::io::Result<()> {
        let motor = frame.motor.iter().flatten().copied();
        line(&mut self.row, seconds, motor);
        self.motor.write_all(self.row.as_bytes())?;
        let angles = frame.angles.iter().flatten().map(|v| v.to_degrees());
        line(&mut self.row, seconds, angles);
        self.joints.write_all(self.row.as_bytes())
    }

    /// Flush both files.
    pub fn finish(&mut self) -> std::io::Result<()> {
        self.motor.flush()?;
        self.joints.flush()
    }
}

/// One CSV line into `row`: the time, then the values.
fn line(row: &mut String, seconds: f64, values: impl Iterator<Item = f64>) {
    row.clear();
    push_f64(row, seconds);
    for v in values {
        row.push(',');
        push_f64(row, v);
    }
    row.push('\n');
}

/// The recorder.
#[derive(Resource, Default)]
pub struct Recorder {
    pub streams: Option<Streams>,
    /// The imitatee's last complete observed repetition (what the measures compare against).
    pub demonstration: Latest,
    /// The imitator's last reproduction: its first cycle plus 20 % (what the measures judge), or the
    /// first cycle alone when more follow.
    pub reproduction: Latest,
    pub history: History,
    /// Per skill (the drive's skill index): its last observed repetition and its last reproduction.
    pub skills: Vec<SkillTakes>,
    /// Every cue shown, in order: what was recognised, and the imitator's take of the phase.
    pub recognitions: Vec<CueTake>,
    /// The imitator over the cue being shown (and its completion), and the skill shown.
    pub cue: Latest,
    pub cue_skill: usize,
    /// The skill reproduced last (the drive's index).
    pub last_reproduced: Option<usize>,
    /// Keep the lab's history (off in batch runs).
    pub keep_history: bool,
    /// First write error, if any.
    pub error: Option<String>,
}

/// One skill's measured windows.
#[derive(Clone, Debug, Default)]
pub struct SkillTakes {
    pub demonstration: Take,
    pub reproduction: Take,
}

/// A cue shown ([`crate::plan::Phase::Recognize`]) and what came of it.
#[derive(Clone, Debug)]
pub struct CueTake {
    /// The skill shown (the drive's index).
    pub shown: usize,
    /// The recognised skill's name, its confidence, and the postures seen when the answer stood.
    pub recognised: Option<(String, f64)>,
    pub steps_seen: usize,
    /// The cue's length (ticks into the repetition), and whether the imitator completed it.
    pub cue_ticks: u64,
    pub complete: bool,
    /// The imitator over the whole phase (from the repetition's start).
    pub imitator: Take,
}

/// Records every tick.
pub struct RecorderPlugin;

impl Plugin for RecorderPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<Recorder>()
            .add_systems(FixedUpdate, record.in_set(TickSystems::Record));
    }
}

/// Gather one avatar's motor neurons and angles.
pub fn gather(
    model: &BodyModel,
    avatar: &Avatar,
    segments: &Query<(&JointState, &MotorNeurons)>,
    motor: &mut Vec<f64>,
    angles: &mut Vec<f64>,
) {
    let sk = &model.skeleton;
    motor.clear();
    motor.resize(2 * sk.dof_count(), 0.0);
    angles.clear();
    angles.resize(sk.dof_count(), 0.0);
    for (i, seg) in sk.segments.iter().enumerate() {
        if let Ok((j, mn)) = segments.get(avatar.segments[i]) {
            for (slot, &d) in seg.dofs.iter().enumerate() {
                motor[2 * d] = mn.flexor[slot];
                motor[2 * d + 1] = mn.extensor[slot];
                angles[d] = j.angle[slot];
            }
        }
    }
}

/// [`gather`] for both avatars (`avatars[k]`, where `found[k]`; the frames of others are left as
/// they are) in one pass over the segments: what every tick records.
pub fn gather_both(
    model: &BodyModel,
    avatars: [Entity; 2],
    found: [bool; 2],
    segments: &Query<(&Segment, &JointState, &MotorNeurons)>,
    motor: &mut [Vec<f64>; 2],
    angles: &mut [Vec<f64>; 2],
) {
    let sk = &model.skeleton;
    for k in (0..2).filter(|&k| found[k]) {
        motor[k].clear();
        motor[k].resize(2 * sk.dof_count(), 0.0);
        angles[k].clear();
        angles[k].resize(sk.dof_count(), 0.0);
    }
    for (segment, j, mn) in segments {
        let Some(k) = (0..2).find(|&k| found[k] && avatars[k] == segment.avatar) else {
            continue;
        };
        let Some(seg) = sk.segments.get(segment.index) else {
            continue;
        };
        let (motor, angles) = (&mut motor[k], &mut angles[k]);
        for (slot, &d) in seg.dofs.iter().enumerate() {
            motor[2 * d] = mn.flexor[slot];
            motor[2 * d + 1] = mn.extensor[slot];
            angles[d] = j.angle[slot];
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn record(
    clock: Res<SimClock>,
    drive: Res<Drive>,
    model: Res<BodyModel>,
    avatars: Option<Res<Avatars>>,
    avatar_q: Query<&Avatar>,
    segments: Query<(&Segment, &JointState, &MotorNeurons)>,
    attention: Query<&Attention>,
    tc: Query<(Entity, &TemporalCortex)>,
    layers: Layers,
    recognition: Res<crate::brain::mirror::Recognition>,
    cb: Query<&crate::brain::cerebellum::Cerebellum>,
    mut recorder: ResMut<Recorder>,
    mut frame: Local<Frame>,
) {
    let Some(avatars) = avatars else { return };
    frame.tick = clock.tick;
    {
        let Frame { motor, angles, .. } = &mut *frame;
        let roles = [Role::Imitatee, Role::Imitator].map(|r| avatars.get(r));
        // the files and the lab's history take both avatars every tick; the measured windows only
        // the one their phase watches (the other's frame is then not read)
        let every = recorder.streams.is_some() || recorder.keep_history;
        let wanted = [
            every || drive.phase == Phase::Observe,
            every || matches!(drive.phase, Phase::Reproduce | Phase::Recognize),
        ];
        let found = [0, 1].map(|k| wanted[k] && avatar_q.contains(roles[k]));
        gather_both(&model, roles, found, &segments, motor, angles);
    }
    let r = &mut *recorder;
    windows(
        r,
        &drive,
        &frame,
        tc.single()
            .map(|(_, t)| t.perceived.as_slice())
            .unwrap_or(&[]),
    );
    cues(r, &drive, &frame, &recognition, &cb);
    if let Some(s) = r.streams.as_mut()
        && let Err(e) = s.write(&frame, clock.seconds())
        && r.error.is_none()
    {
        r.error = Some(e.to_string());
    }
    if r.keep_history {
        let cells = tc
            .single()
            .map(|(e, _)| layers.activity_vec(e).iter().map(|&v| v as f32).collect())
            .unwrap_or_default();
        let gate = attention.single().map(|a| a.open).unwrap_or(false);
        r.history.push(&frame, cells, gate, drive.phase);
    }
}

/// The measured windows follow the drive: each observed repetition fills a window of the imitatee (with
/// what the imitator perceived), which replaces the previous one once complete; each reproduction fills
/// one of the imitator over its first cycle plus 20 % (only the first cycle when more follow).
fn windows(r: &mut Recorder, drive: &Drive, frame: &Frame, perceived: &[f64]) {
    let tick = frame.tick;
    let (demo_was, repro_was) = (r.demonstration.filling(), r.reproduction.filling());
    if drive.new_trial && drive.phase == Phase::Observe {
        r.demonstration.start(tick, drive.repetition_ticks as usize);
    }
    if drive.phase != Phase::Observe {
        r.demonstration.abandon();
    }
    if drive.phase == Phase::Observe {
        r.demonstration
            .push(&frame.motor[0], &frame.angles[0], perceived);
    }
    if drive.new_trial && drive.phase == Phase::Reproduce && drive.repetition == 0 {
        // the 20 % after a cycle catches its late steps; when another cycle follows, that is the
        // next cycle's start, not extra steps of this one
        let ticks = if drive.count > 1 {
            drive.repetition_ticks
        } else {
            drive.reproduce_ticks(1)
        };
        r.reproduction.start(tick, ticks as usize);
    }
    if drive.phase != Phase::Reproduce {
        r.reproduction.finish();
    }
    if drive.phase == Phase::Reproduce {
        r.reproduction.push(&frame.motor[1], &frame.angles[1], &[]);
    }
    // a window just completed is its skill's
    let skill = drive.skill;
    if r.skills.len() <= skill {
        r.skills.resize(skill + 1, SkillTakes::default());
    }
    if demo_was && !r.demonstration.filling() && !r.demonstration.done.is_empty() {
        r.skills[skill].demonstration = r.demonstration.done.clone();
    }
    if repro_was && !r.reproduction.filling() && !r.reproduction.done.is_empty() {
        r.skills[skill].reproduction = r.reproduction.done.clone();
        r.last_reproduced = Some(skill);
    }
}

/// Each cue fills a window of the imitator over its phase; when the phase ends the window and what was
/// recognised are logged.
fn cues(
    r: &mut Recorder,
    drive: &Drive,
    frame: &Frame,
    recognition: &crate::brain::mirror::Recognition,
    cb: &Query<&crate::brain::cerebellum::Cerebellum>,
) {
    let was = r.cue.filling();
    if drive.new_trial && drive.phase == Phase::Recognize {
        r.cue.start(frame.tick, drive.reproduce_ticks(1) as usize);
        r.cue_skill = drive.skill;
    }
    if drive.phase == Phase::Recognize {
        r.cue.push(&frame.motor[1], &frame.angles[1], &[]);
    } else {
        r.cue.finish();
    }
    if was && !r.cue.filling() {
        let names = cb.single().map(|c| c.skills.clone()).unwrap_or_default();
        r.recognitions.push(CueTake {
            shown: r.cue_skill,
            recognised: recognition
                .answer
                .and_then(|(s, c)| names.get(s).map(|n| (n.name.clone(), c))),
            steps_seen: recognition.decided_after.unwrap_or(recognition.seen),
            cue_ticks: drive.cue_ticks,
            complete: drive.complete,
            imitator: std::mem::take(&mut r.cue.done),
        });
    }
}
