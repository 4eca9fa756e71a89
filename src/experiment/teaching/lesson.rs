//! A lesson being built (pure): the teacher's keyframes, and their translation into a scene's motor
//! program, so that what is taught in the lab is exactly what a scene file would script.
//!
//! A keyframe holds the whole pose the teacher set (one angle per DOF) and the spinal primitives
//! toggled with it. As a program step it sets targets only for the DOF that differ from the previous
//! keyframe (the first from rest), so that targets accumulate within a repetition exactly as scripted
//! steps do (`scene.rs`), and it triggers its primitives.
//!
//! Intervals follow the model: a step must come after attention has closed on the previous one (its
//! window, plus [`SETTLE_SECONDS`] for the limb to get going), and within the cerebellum's longest
//! learnable delay (`ln(floor/(1−ε)) / ln(decay)` ticks, 4.8 s at the defaults), or the link between
//! the two steps' units cannot be learned ([`intervals`]).

use std::collections::BTreeMap;

use crate::body::primitives::PRIMITIVES;
use crate::body::skeleton::Skeleton;
use crate::params::Params;
use crate::scene::{ProgramSpec, StepSpec};
use crate::schedule::TICK_SECONDS;

/// Angles closer than this (degrees) are the same target.
pub const SAME_DEGREES: f64 = 0.05;
/// Time for a limb to start moving after a step's onset, added to the attention window for the
/// shortest interval between keyframes (s).
pub const SETTLE_SECONDS: f64 = 0.15;
/// The most keyframes a lesson holds.
pub const MAX_KEYFRAMES: usize = 64;
/// The longest repetition a lesson may have (s).
pub const MAX_REPETITION_SECONDS: f64 = 60.0;

/// One keyframe: a pose at a time of the repetition.
#[derive(Clone, Debug, PartialEq)]
pub struct Keyframe {
    /// Seconds from the start of the repetition (on the tick).
    pub at: f64,
    pub label: String,
    /// The whole pose (rad per DOF).
    pub pose: Vec<f64>,
    /// Spinal primitives triggered at the keyframe (names of [`PRIMITIVES`]).
    pub primitives: Vec<String>,
}

/// The keyframes of a lesson, in time order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Lesson {
    pub keyframes: Vec<Keyframe>,
    /// Length of one repetition (s); `None`: the last keyframe + 1 s, as in a scene.
    pub repetition_seconds: Option<f64>,
}

/// The allowed interval between consecutive keyframes at these parameters (s): (shortest, longest).
pub fn intervals(params: &Params) -> (f64, f64) {
    let shortest = params.attention_window + SETTLE_SECONDS;
    let longest_ticks =
        (params.cerebellum_floor / (1.0 - params.epsilon)).ln() / params.cerebellum_decay.ln();
    let longest = (longest_ticks * TICK_SECONDS).max(shortest);
    (shortest, longest)
}

/// A time on the tick.
pub fn on_tick(seconds: f64) -> f64 {
    (seconds / TICK_SECONDS).round() * TICK_SECONDS
}

impl Lesson {
    /// The repetition's length (s).
    pub fn repetition(&self) -> f64 {
        self.repetition_seconds
            .unwrap_or_else(|| self.keyframes.last().map(|k| k.at + 1.0).unwrap_or(1.0))
    }

    /// Where a new keyframe goes by default: one second after the last (the first at 0.5 s).
    pub fn next_time(&self) -> f64 {
        self.keyframes.last().map(|k| k.at + 1.0).unwrap_or(0.5)
    }

    /// Insert a keyframe in time order; its index. Refused: a time taken or out of range, too many.
    pub fn insert(&mut self, mut k: Keyframe) -> Result<usize, String> {
        if self.keyframes.len() >= MAX_KEYFRAMES {
            return Err(format!("at most {MAX_KEYFRAMES} keyframes"));
        }
        k.at = on_tick(k.at);
        self.check_time(k.at, None)?;
        let i = self.keyframes.partition_point(|x| x.at < k.at);
        self.keyframes.insert(i, k);
        Ok(i)
    }

    fn check_time(&self, at: f64, except: Option<usize>) -> Result<(), String> {
        if !at.is_finite() || !(0.0..MAX_REPETITION_SECONDS).contains(&at) {
            return Err(format!(
                "a keyframe at {at} s: keyframes go in [0, {MAX_REPETITION_SECONDS}) s"
            ));
        }
        if let Some(r) = self.repetition_seconds
            && at >= r
        {
            return Err(format!(
                "a keyframe at {at:.2} s is not inside the repetition ({r:.2} s)"
            ));
        }
        if self
            .keyframes
            .iter()
            .enumerate()
            .any(|(i, x)| Some(i) != except && (x.at - at).abs() < TICK_SECONDS / 2.0)
        {
            return Err(format!("there is already a keyframe at {at:.2} s"));
        }
        Ok(())
    }

    /// Move keyframe `i` to `at` (on the tick), keeping the order: it may not pass a neighbour. Returns
    /// the time taken.
    pub fn retime(&mut self, i: usize, at: f64) -> Result<f64, String> {
        let n = self.keyframes.len();
        if i >= n {
            return Err(format!("no keyframe {i}"));
        }
        let lo = if i > 0 {
            self.keyframes[i - 1].at + TICK_SECONDS
        } else {
            0.0
        };
        let hi = if i + 1 < n {
            self.keyframes[i + 1].at - TICK_SECONDS
        } else {
            self.repetition_seconds
                .map(|r| r - TICK_SECONDS)
                .unwrap_or(MAX_REPETITION_SECONDS - 1.0)
        };
        if !at.is_finite() {
            return Err("a keyframe's time must be a number".into());
        }
        let at = on_tick(at.clamp(lo, hi.max(lo)));
        self.keyframes[i].at = at;
        Ok(at)
    }

    /// Set the repetition's length (s), or `None` for the default; it must outlast the last keyframe.
    pub fn set_repetition(&mut self, seconds: Option<f64>) -> Result<(), String> {
        if let Some(s) = seconds {
            let last = self.keyframes.last().map(|k| k.at).unwrap_or(0.0);
            if !s.is_finite() || s <= last || s > MAX_REPETITION_SECONDS {
                return Err(format!(
                    "a repetition of {s} s: it must be longer than the last keyframe ({last:.2} s) and at most {MAX_REPETITION_SECONDS} s"
                ));
            }
        }
        self.repetition_seconds = seconds.map(on_tick);
        Ok(())
    }

    /// Intervals between consecutive keyframes (and from the start to the first) that the model
    /// cannot learn: (keyframe index, interval, why).
    pub fn interval_problems(&self, params: &Params) -> Vec<(usize, f64, String)> {
        let (lo, hi) = intervals(params);
        let mut out = Vec::new();
        for i in 1..self.keyframes.len() {
            let dt = self.keyframes[i].at - self.keyframes[i - 1].at;
            if dt < lo - 1e-9 {
                out.push((i, dt, format!("{dt:.2} s after the previous keyframe: attention is still on it (at least {lo:.2} s)")));
            } else if dt > hi + 1e-9 {
                out.push((i, dt, format!("{dt:.2} s after the previous keyframe: longer than the cerebellum can link ({hi:.2} s)")));
            }
        }
        out
    }

    /// The lesson as a scene's motor program: each keyframe a step with the targets that changed from
    /// the previous keyframe (the first from rest), in degrees rounded to 0.01°.
    pub fn program(&self, skeleton: &Skeleton) -> Result<ProgramSpec, String> {
        if self.keyframes.is_empty() {
            return Err("no keyframe yet: pose the imitatee and add a keyframe".into());
        }
        let mut previous: Vec<f64> = vec![0.0; skeleton.dof_count()];
        let mut steps = Vec::new();
        for k in &self.keyframes {
            let mut targets = BTreeMap::new();
            for (d, dof) in skeleton.dofs.iter().enumerate() {
                let deg = (k.pose[d].to_degrees() * 100.0).round() / 100.0;
                if (deg - previous[d].to_degrees()).abs() > SAME_DEGREES {
                    targets.insert(dof.name.clone(), deg);
                }
            }
            for p in &k.primitives {
                if !PRIMITIVES.contains(&p.as_str()) {
                    return Err(format!("unknown primitive `{p}`"));
                }
            }
            previous.clone_from(&k.pose);
            steps.push(StepSpec {
                at: k.at,
                label: k.label.clone(),
                targets,
                primitives: k.primitives.clone(),
            });
        }
        Ok(ProgramSpec {
            repetition_seconds: self.repetition_seconds,
            steps,
        })
    }

    /// Keyframes from a scene's program: each step's accumulated posture (the inverse of
    /// [`Lesson::program`]).
    pub fn from_program(spec: &ProgramSpec, skeleton: &Skeleton) -> Result<Lesson, String> {
        let mut pose = vec![0.0; skeleton.dof_count()];
        let mut keyframes = Vec::new();
        for s in &spec.steps {
            for (name, deg) in &s.targets {
                let d = skeleton
                    .dof_index(name)
                    .ok_or_else(|| format!("unknown DOF `{name}`"))?;
                pose[d] = deg.to_radians();
            }
            keyframes.push(Keyframe {
                at: s.at,
                label: s.label.clone(),
                pose: pose.clone(),
                primitives: s.primitives.clone(),
            });
        }
        Ok(Lesson {
            keyframes,
            repetition_seconds: spec.repetition_seconds,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose_with(sk: &Skeleton, set: &[(&str, f64)]) -> Vec<f64> {
        let mut p = vec![0.0; sk.dof_count()];
        for (n, deg) in set {
            p[sk.dof_index(n).unwrap()] = deg.to_radians();
        }
        p
    }

    #[test]
    fn keyframes_become_steps_with_the_targets_that_changed() {
        let sk = Skeleton::humanoid();
        let mut l = Lesson::default();
        let a = pose_with(&sk, &[("left_shoulder.abduction", 80.0)]);
        let b = pose_with(
            &sk,
            &[
                ("left_shoulder.abduction", 80.0),
                ("left_elbow.flexion", 90.0),
            ],
        );
        l.insert(Keyframe {
            at: 1.5,
            label: "bend".into(),
            pose: b,
            primitives: vec![],
        })
        .unwrap();
        l.insert(Keyframe {
            at: 0.5,
            label: "out".into(),
            pose: a,
            primitives: vec!["grasp_left".into()],
        })
        .unwrap();
        let p = l.program(&sk).unwrap();
        assert_eq!(p.steps.len(), 2);
        assert_eq!(p.steps[0].label, "out", "in time order");
        assert_eq!(
            p.steps[0].targets.keys().collect::<Vec<_>>(),
            ["left_shoulder.abduction"]
        );
        assert_eq!(
            p.steps[1].targets.keys().collect::<Vec<_>>(),
            ["left_elbow.flexion"],
            "the abduction is held, not repeated"
        );
        assert_eq!(p.steps[0].primitives, ["grasp_left"]);
        // and back: the same poses
        let back = Lesson::from_program(&p, &sk).unwrap();
        for (x, y) in back.keyframes.iter().zip(&l.keyframes) {
            for (u, v) in x.pose.iter().zip(&y.pose) {
                assert!((u - v).abs() < 1e-3);
            }
        }
        assert_eq!(l.repetition(), 2.5);
    }

    #[test]
    fn times_are_on_the_tick_and_order_is_kept() {
        let sk = Skeleton::humanoid();
        let mut l = Lesson::default();
        let z = vec![0.0; sk.dof_count()];
        for at in [0.5, 1.5, 2.5] {
            l.insert(Keyframe {
                at,
                label: String::new(),
                pose: z.clone(),
                primitives: vec![],
            })
            .unwrap();
        }
        let dup = l.insert(Keyframe {
            at: 1.501,
            label: String::new(),
            pose: z.clone(),
            primitives: vec![],
        });
        assert!(dup.is_err(), "a time already taken");
        assert_eq!(
            l.retime(1, 9.0).unwrap(),
            2.49,
            "may not pass its neighbour"
        );
        assert_eq!(l.retime(1, 1.2345).unwrap(), 1.23);
        assert!(l.set_repetition(Some(2.0)).is_err());
        assert!(l.set_repetition(Some(4.0)).is_ok());
        assert!(
            l.insert(Keyframe {
                at: 4.5,
                label: String::new(),
                pose: z,
                primitives: vec![]
            })
            .is_err()
        );
    }

    #[test]
    fn intervals_follow_the_attention_window_and_the_cerebellum() {
        let p = Params::default();
        let (lo, hi) = intervals(&p);
        assert!((lo - 0.5).abs() < 1e-9, "0.35 s window + 0.15 s: {lo}");
        assert!(
            (4.7..4.9).contains(&hi),
            "ln(1e-13/0.9)/ln(0.94) ticks: {hi}"
        );
        let sk = Skeleton::humanoid();
        let mut l = Lesson::default();
        for at in [0.5, 0.8, 6.0] {
            l.insert(Keyframe {
                at,
                label: String::new(),
                pose: vec![0.0; sk.dof_count()],
                primitives: vec![],
            })
            .unwrap();
        }
        let problems = l.interval_problems(&p);
        assert_eq!(problems.iter().map(|p| p.0).collect::<Vec<_>>(), vec![1, 2]);
    }
}
