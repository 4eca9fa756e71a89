//! Every signal of a run. Per tick the recorder takes both avatars' motor neurons and joint angles:
//! * streamed to CSV (`motor_neurons.csv`, `joints.csv`) when a run writes outputs — never held;
//! * kept in memory only for two bounded windows the measures need: the first observed repetition of
//!   the demonstration and the first reproduction;
//! * kept in bounded ring buffers ([`History`]) for the lab's plots.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use bevy::prelude::*;

pub use super::history::History;
use crate::body::{Avatar, Avatars, BodyModel, JointState, MotorNeurons, Role};
use crate::brain::attention::Attention;
use crate::brain::temporal_cortex::TemporalCortex;
use crate::fsutil::fmt_f64;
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

/// A recorded window.
#[derive(Clone, Debug, Default)]
pub struct Window {
    pub frames: Vec<Frame>,
    /// The window is complete.
    pub closed: bool,
}

impl Window {
    fn record(&mut self, frame: &Frame, open: bool) {
        if self.closed {
            return;
        }
        if open {
            self.frames.push(frame.clone());
        } else if !self.frames.is_empty() {
            self.closed = true;
        }
    }
}

/// CSV outputs being written.
pub struct Streams {
    motor: BufWriter<File>,
    joints: BufWriter<File>,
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
        Ok(Self { motor, joints })
    }

    fn write(&mut self, frame: &Frame, seconds: f64) -> std::io::Result<()> {
        let mut row = fmt_f64(seconds);
        for k in 0..2 {
            for v in &frame.motor[k] {
                row.push(',');
                row.push_str(&fmt_f64(*v));
            }
        }
        writeln!(self.motor, "{row}")?;
        let mut row = fmt_f64(seconds);
        for k in 0..2 {
            for v in &frame.angles[k] {
                row.push(',');
                row.push_str(&fmt_f64(v.to_degrees()));
            }
        }
        writeln!(self.joints, "{row}")
    }

    /// Flush both files.
    pub fn finish(&mut self) -> std::io::Result<()> {
        self.motor.flush()?;
        self.joints.flush()
    }
}

/// The recorder.
#[derive(Resource, Default)]
pub struct Recorder {
    pub streams: Option<Streams>,
    /// The first observed repetition.
    pub demonstration: Window,
    /// The first reproduction.
    pub reproduction: Window,
    pub history: History,
    /// Keep the lab's history (off in batch runs).
    pub keep_history: bool,
    /// First write error, if any.
    pub error: Option<String>,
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

#[allow(clippy::too_many_arguments)]
fn record(
    clock: Res<SimClock>,
    drive: Res<Drive>,
    model: Res<BodyModel>,
    avatars: Option<Res<Avatars>>,
    avatar_q: Query<&Avatar>,
    segments: Query<(&JointState, &MotorNeurons)>,
    attention: Query<&Attention>,
    tc: Query<Entity, With<TemporalCortex>>,
    layers: Layers,
    mut recorder: ResMut<Recorder>,
) {
    let Some(avatars) = avatars else { return };
    let mut frame = Frame {
        tick: clock.tick,
        ..Default::default()
    };
    for (k, role) in [Role::Imitatee, Role::Imitator].into_iter().enumerate() {
        if let Ok(a) = avatar_q.get(avatars.get(role)) {
            let (mut m, mut q) = (Vec::new(), Vec::new());
            gather(&model, a, &segments, &mut m, &mut q);
            frame.motor[k] = m;
            frame.angles[k] = q;
        }
    }
    let r = &mut *recorder;
    let in_first_observe =
        drive.phase == Phase::Observe && drive.repetition == 0 && !r.demonstration.closed;
    r.demonstration.record(&frame, in_first_observe);
    r.reproduction
        .record(&frame, drive.phase == Phase::Reproduce);
    if let Some(s) = r.streams.as_mut()
        && let Err(e) = s.write(&frame, clock.seconds())
        && r.error.is_none()
    {
        r.error = Some(e.to_string());
    }
    if r.keep_history {
        let cells = tc
            .single()
            .map(|e| layers.activity_vec(e).iter().map(|&v| v as f32).collect())
            .unwrap_or_default();
        let gate = attention.single().map(|a| a.open).unwrap_or(false);
        r.history.push(&frame, cells, gate, drive.phase);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_window_closes_when_its_phase_ends() {
        let mut w = Window::default();
        let f = Frame::default();
        w.record(&f, false);
        w.record(&f, true);
        w.record(&f, true);
        w.record(&f, false);
        w.record(&f, true);
        assert_eq!(w.frames.len(), 2);
        assert!(w.closed);
    }
}
