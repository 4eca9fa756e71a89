//! A movement recorded live in the lab (pure): the imitatee's joint angles sampled every 10 ms tick
//! while the teacher moves it with the sliders or the mouse, kept as Mimesis's own joint-angle table
//! (`time` plus one column per DOF in degrees, the layout of `joints.csv`,
//! [`crate::demonstration::angles`]) and played like any imported recording; and its conversion into
//! keyframes at the pauses and reversals the measures find in motion
//! ([`crate::experiment::metrics::segment_motion`]).

use super::lesson::{Keyframe, Lesson, on_tick};
use crate::body::skeleton::Skeleton;
use crate::experiment::metrics::segment_motion;
use crate::schedule::TICK_SECONDS;

/// The longest live recording (s).
pub const MAX_RECORD_SECONDS: f64 = 60.0;
/// A DOF that moves less than this over a recording (degrees) is left at rest by [`to_keyframes`]:
/// the body's sag under gravity is not a target.
pub const MOVED_DEGREES: f64 = 1.0;

/// A live recording: one row of joint angles (rad per DOF) per tick.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LiveTake {
    pub frames: Vec<Vec<f64>>,
}

impl LiveTake {
    /// Ticks a recording may hold.
    pub const CAPACITY: usize = (MAX_RECORD_SECONDS / TICK_SECONDS) as usize;

    /// Add a tick; false when the recording is full.
    pub fn push(&mut self, angles: &[f64]) -> bool {
        if self.frames.len() >= Self::CAPACITY {
            return false;
        }
        self.frames.push(angles.to_vec());
        true
    }

    pub fn seconds(&self) -> f64 {
        self.frames.len() as f64 * TICK_SECONDS
    }

    /// The recording as a joint-angle table.
    pub fn table(&self, skeleton: &Skeleton) -> String {
        let mut out = String::from("# mimesis lab: a live recording of the imitatee\ntime");
        for d in &skeleton.dofs {
            out.push(',');
            out.push_str(&d.name);
            out.push_str("_deg");
        }
        out.push('\n');
        for (k, row) in self.frames.iter().enumerate() {
            out.push_str(&format!("{:.2}", k as f64 * TICK_SECONDS));
            for v in row {
                out.push_str(&format!(",{:.4}", v.to_degrees()));
            }
            out.push('\n');
        }
        out
    }

    /// Which DOF move by at least [`MOVED_DEGREES`] over the recording.
    pub fn moved(&self, dofs: usize) -> Vec<bool> {
        (0..dofs)
            .map(|d| {
                let (lo, hi) = self
                    .frames
                    .iter()
                    .fold((f64::MAX, f64::MIN), |(lo, hi), r| {
                        (lo.min(r[d]), hi.max(r[d]))
                    });
                (hi - lo).to_degrees() >= MOVED_DEGREES
            })
            .collect()
    }

    /// Keyframes at the recording's steps: one at each onset the motion segmentation finds (over the
    /// DOF that moved), posed as the body was just before the next step began (the end for the last),
    /// with the DOF that did not move at rest.
    pub fn to_keyframes(&self, skeleton: &Skeleton) -> Result<Lesson, String> {
        let moved = self.moved(skeleton.dof_count());
        if !moved.iter().any(|&m| m) {
            return Err("nothing moved in the recording".into());
        }
        let onsets = segment_motion(&self.frames, &moved);
        if onsets.is_empty() {
            return Err("no step found in the recording's motion".into());
        }
        let mut keyframes = Vec::new();
        for (k, &on) in onsets.iter().enumerate() {
            let until = onsets
                .get(k + 1)
                .copied()
                .unwrap_or(self.frames.len())
                .saturating_sub(1);
            let pose = self.frames[until]
                .iter()
                .zip(&moved)
                .zip(&skeleton.dofs)
                .map(|((&q, &m), dof)| if m { q.clamp(dof.min, dof.max) } else { 0.0 })
                .collect();
            keyframes.push(Keyframe {
                at: on_tick(on as f64 * TICK_SECONDS),
                label: format!("step {}", k + 1),
                pose,
                primitives: vec![],
            });
        }
        Ok(Lesson {
            keyframes,
            repetition_seconds: Some(on_tick(
                self.seconds().max(
                    onsets
                        .last()
                        .map(|&o| o as f64 * TICK_SECONDS + 0.5)
                        .unwrap_or(1.0),
                ),
            )),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A take of two moves of the left elbow: up to 90° over 0.5 s from 0.5 s, held, down at 2.5 s.
    fn take(sk: &Skeleton) -> LiveTake {
        let e = sk.dof_index("left_elbow.flexion").unwrap();
        let mut t = LiveTake::default();
        for k in 0..400 {
            let s = k as f64 * TICK_SECONDS;
            let ramp = |from: f64| ((s - from) / 0.5).clamp(0.0, 1.0);
            let q = 90f64.to_radians() * (ramp(0.5) - ramp(2.5));
            let mut row = vec![0.0; sk.dof_count()];
            row[e] = q;
            row[0] = 0.001 * (k as f64 * 0.1).sin(); // sag well under a degree
            assert!(t.push(&row));
        }
        t
    }

    #[test]
    fn a_recording_becomes_keyframes_at_its_steps() {
        let sk = Skeleton::humanoid();
        let t = take(&sk);
        let l = t.to_keyframes(&sk).unwrap();
        assert_eq!(
            l.keyframes.len(),
            2,
            "{:?}",
            l.keyframes.iter().map(|k| k.at).collect::<Vec<_>>()
        );
        let e = sk.dof_index("left_elbow.flexion").unwrap();
        assert!((l.keyframes[0].at - 0.5).abs() < 0.15);
        assert!((l.keyframes[1].at - 2.5).abs() < 0.15);
        assert!((l.keyframes[0].pose[e].to_degrees() - 90.0).abs() < 1.0);
        assert!(l.keyframes[1].pose[e].abs() < 1e-9);
        assert_eq!(
            l.keyframes[0].pose[0], 0.0,
            "a DOF that did not move stays at rest"
        );
    }

    #[test]
    fn the_table_reads_back_as_a_recording_of_every_dof() {
        let sk = Skeleton::humanoid();
        let t = take(&sk);
        let text = t.table(&sk);
        let r = crate::demonstration::angles::parse("live.csv", &text).unwrap();
        let track = r.angles.as_ref().unwrap();
        let (angles, mapped) = crate::demonstration::angles::to_skeleton(
            "live.csv",
            track,
            crate::demonstration::angles::Avatar::Imitatee,
            &sk,
        )
        .unwrap();
        assert!(mapped.iter().all(|&m| m));
        assert_eq!(angles.len(), 400);
        let e = sk.dof_index("left_elbow.flexion").unwrap();
        assert!((angles[150][e] - t.frames[150][e]).abs() < 1e-5);
    }

    #[test]
    fn a_recording_is_bounded() {
        let mut t = LiveTake::default();
        let row = vec![0.0; 3];
        let pushed = (0..LiveTake::CAPACITY + 10)
            .filter(|_| t.push(&row))
            .count();
        assert_eq!(pushed, 6000);
    }
}
