//! The plan of a scene and the drive's state: the phases (idle, observe, rest, reproduce), the plan's
//! steps, the requests a front end makes, and the if-then rules that move from one phase to the next on
//! exact ticks. Both sides of the experiment read it — the imitatee's demonstration plays while the drive
//! observes; the imitator's brain learns or replays by phase — so it sits below both; the paper's drive
//! module ([`crate::brain::drive`]) is the plugin that applies the rules every tick.
//!
//! The rules, applied at the start of each tick:
//!
//! * IF a command (from the lab or a batch run) is pending THEN start that phase.
//! * IF observing AND the demonstration's repetition has ended THEN start the next repetition — a new
//!   trial: PM and cerebellum activities are reset — or, after the last one, go on with the plan.
//! * IF resting AND the rest has lasted its time THEN go on with the plan.
//! * IF reproducing THEN pulse the cerebellum's first unit at the start of every cycle, enable M1's
//!   motor output, and after the cycles plus 20 % go on with the plan.
//! * IF recognising THEN the imitatee shows the first K steps of a skill with learning off; with
//!   *complete*, at the K-th step's onset M1's motor output is enabled and the cerebellum is pulsed to
//!   perform the rest of the skill it recognised; after one repetition plus 20 % go on with the plan.
//! * IF the plan is done THEN idle.
//!
//! A scene may teach several **skills** (named demonstrations, [`SkillPlan`]); each phase names the
//! skill it observes, reproduces or recognises (the first when it names none), and the drive's
//! repetition is that skill's.

use bevy::prelude::Resource;
use serde::{Deserialize, Serialize};

use crate::schedule::{SimClock, TICK_SECONDS};

/// The drive's phases.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Phase {
    #[default]
    Idle,
    Observe,
    Rest,
    Reproduce,
    /// The imitatee shows the start of a skill; the imitator recognises it (and may complete it).
    Recognize,
    /// A teacher poses the imitatee by hand (its spinal cord holds the pose); the imitator idles.
    Pose,
}

impl Phase {
    pub fn name(self) -> &'static str {
        match self {
            Phase::Idle => "idle",
            Phase::Observe => "observe",
            Phase::Rest => "rest",
            Phase::Reproduce => "reproduce",
            Phase::Recognize => "recognize",
            Phase::Pose => "pose",
        }
    }
}

/// One step of a scene's plan. `skill` names one of the scene's demonstrations (the first when
/// absent: a single-demonstration scene's one skill, `"main"`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum PhaseStep {
    /// Watch the demonstration this many times.
    Observe {
        repetitions: u32,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        skill: Option<String>,
    },
    /// Both avatars return to rest for this long.
    Rest { seconds: f64 },
    /// Reproduce the learned sequence this many times (the run lasts the cycles plus 20 %).
    Reproduce {
        cycles: u32,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        skill: Option<String>,
    },
    /// The imitatee shows the first `steps` steps of the skill with learning off; the imitator reports
    /// which learned skill it sees and, with `complete`, performs the rest of it. Lasts one repetition
    /// of the skill plus 20 %.
    Recognize {
        skill: String,
        steps: u32,
        #[serde(default)]
        complete: bool,
    },
}

impl PhaseStep {
    /// Observe the first skill.
    pub fn observe(repetitions: u32) -> Self {
        PhaseStep::Observe {
            repetitions,
            skill: None,
        }
    }

    /// Reproduce the first skill.
    pub fn reproduce(cycles: u32) -> Self {
        PhaseStep::Reproduce {
            cycles,
            skill: None,
        }
    }

    /// The skill the step names, if any.
    pub fn skill(&self) -> Option<&str> {
        match self {
            PhaseStep::Observe { skill, .. } | PhaseStep::Reproduce { skill, .. } => {
                skill.as_deref()
            }
            PhaseStep::Recognize { skill, .. } => Some(skill),
            PhaseStep::Rest { .. } => None,
        }
    }
}

/// A skill as the drive plays it: its name, the length of one repetition of its demonstration, and
/// the onset of each of its steps (ticks into the repetition: a program's step times, a recording's
/// motion segmentation), which a [`PhaseStep::Recognize`] cue is cut at.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SkillPlan {
    pub name: String,
    pub repetition_ticks: u64,
    pub onsets: Vec<u64>,
}

/// The longest skill name (characters).
pub const MAX_SKILL_NAME: usize = 64;

/// The skill name of a scene with one demonstration.
pub const MAIN_SKILL: &str = "main";

/// A command to the drive.
#[derive(Clone, Debug, PartialEq)]
pub enum DriveRequest {
    Observe {
        repetitions: u32,
    },
    Reproduce {
        cycles: u32,
    },
    Rest {
        seconds: f64,
    },
    Stop,
    /// Hand the imitatee to a teacher who poses it (the plan stops).
    Pose,
    /// Run the scene's plan from its first step.
    RunPlan,
    /// Run one step (any skill) outside the plan.
    Step(PhaseStep),
    /// Run these steps in turn outside the plan, then idle (a lesson: observe, then rest).
    Steps(Vec<PhaseStep>),
}

/// The drive's state.
#[derive(Resource, Clone, Debug, Default)]
pub struct Drive {
    pub phase: Phase,
    /// Tick at which the current phase started.
    pub phase_start: u64,
    /// Repetition of the demonstration (observe) or cycle (reproduce) in progress, from 0.
    pub repetition: u32,
    /// How many repetitions or cycles this phase runs.
    pub count: u32,
    /// Length of one repetition of the demonstration, in ticks.
    pub repetition_ticks: u64,
    /// Length of the current rest, in ticks.
    pub rest_ticks: u64,
    /// The scene's plan and the next step in it.
    pub plan: Vec<PhaseStep>,
    pub next_step: usize,
    /// Whether the plan is being followed.
    pub following_plan: bool,
    /// A pending command (applied at the next tick).
    pub request: Option<DriveRequest>,
    /// Set for one tick: a new repetition starts (the brain resets its activities).
    pub new_trial: bool,
    /// Set for one tick: the cerebellum's first unit is pulsed.
    pub replay_pulse: bool,
    /// The plan has run to its end.
    pub finished: bool,
    /// The scene's skills (one for a single demonstration) and the one the current phase plays.
    pub skills: Vec<SkillPlan>,
    pub skill: usize,
    /// While recognising: ticks of the skill shown (the onset of the first step not shown), and whether
    /// the imitator completes it from there.
    pub cue_ticks: u64,
    pub complete: bool,
    /// Set for one tick: a completion starts (the cerebellum pulses the recognised skill's next unit).
    pub completion_pulse: bool,
    /// The tick the rules last ran on.
    pub now: u64,
    /// The scene the plan comes from (what a skill is learned from).
    pub scene: String,
    /// Steps requested outside the plan still to run ([`DriveRequest::Steps`]).
    pub queued: std::collections::VecDeque<PhaseStep>,
}

impl Drive {
    /// A drive for a demonstration whose repetition lasts `repetition_seconds`, with a plan.
    pub fn new(repetition_seconds: f64, plan: Vec<PhaseStep>) -> Self {
        let ticks = repetition_ticks(repetition_seconds);
        Self::with_skills(
            vec![SkillPlan {
                name: MAIN_SKILL.into(),
                repetition_ticks: ticks,
                onsets: vec![],
            }],
            plan,
        )
    }

    /// A drive for several skills (at least one), with a plan naming them.
    pub fn with_skills(skills: Vec<SkillPlan>, plan: Vec<PhaseStep>) -> Self {
        let mut skills = skills;
        if skills.is_empty() {
            skills.push(SkillPlan {
                name: MAIN_SKILL.into(),
                repetition_ticks: 1,
                onsets: vec![],
            });
        }
        for s in &mut skills {
            s.repetition_ticks = s.repetition_ticks.max(1);
        }
        Self {
            repetition_ticks: skills[0].repetition_ticks,
            skills,
            plan,
            ..Default::default()
        }
    }

    /// The index of the skill a step names (the first when it names none or an unknown one: scenes
    /// are validated against their skills before a drive is made).
    pub fn skill_index(&self, name: Option<&str>) -> usize {
        name.and_then(|n| self.skills.iter().position(|s| s.name == n))
            .unwrap_or(0)
    }

    /// The current skill's name.
    pub fn skill_name(&self) -> &str {
        self.skills
            .get(self.skill)
            .map(|s| s.name.as_str())
            .unwrap_or(MAIN_SKILL)
    }

    /// Ticks of a skill's repetition.
    fn ticks_of(&self, skill: usize) -> u64 {
        self.skills
            .get(skill)
            .map(|s| s.repetition_ticks)
            .unwrap_or(self.repetition_ticks)
            .max(1)
    }

    /// Ticks a cue of the first `steps` steps of `skill` lasts: up to the onset of the first step not
    /// shown (the whole repetition when every step is shown).
    pub fn cue_ticks_of(&self, skill: usize, steps: u32) -> u64 {
        let s = &self.skills[skill.min(self.skills.len() - 1)];
        s.onsets
            .get(steps as usize)
            .copied()
            .unwrap_or(s.repetition_ticks)
    }

    /// Ticks since the phase started.
    pub fn elapsed(&self, clock: &SimClock) -> u64 {
        clock.tick.saturating_sub(self.phase_start)
    }

    /// Ticks a reproduction of `cycles` lasts: the cycles plus 20 % of one repetition.
    pub fn reproduce_ticks(&self, cycles: u32) -> u64 {
        self.repetition_ticks * cycles as u64 + (self.repetition_ticks as f64 * 0.2).round() as u64
    }

    /// Ticks one step of the plan lasts.
    pub fn step_ticks(&self, step: &PhaseStep) -> u64 {
        let rep = self.ticks_of(self.skill_index(step.skill()));
        let reproduce = |cycles: u32| rep * cycles as u64 + (rep as f64 * 0.2).round() as u64;
        match *step {
            PhaseStep::Observe { repetitions, .. } => rep * repetitions as u64,
            PhaseStep::Rest { seconds } => rest_ticks(seconds),
            PhaseStep::Reproduce { cycles, .. } => reproduce(cycles),
            PhaseStep::Recognize { .. } => reproduce(1),
        }
    }

    /// Ticks the whole plan lasts, counting the tick that applies the request to run it.
    pub fn plan_ticks(&self) -> u64 {
        1 + self.plan.iter().map(|s| self.step_ticks(s)).sum::<u64>()
    }

    /// Ticks of the current repetition (observe) elapsed.
    pub fn repetition_tick(&self, clock: &SimClock) -> u64 {
        self.elapsed(clock) % self.repetition_ticks.max(1)
    }

    fn enter(&mut self, phase: Phase, count: u32, tick: u64) {
        self.phase = phase;
        self.phase_start = tick;
        self.repetition = 0;
        self.count = count;
        self.new_trial = matches!(phase, Phase::Observe | Phase::Reproduce | Phase::Recognize);
        self.replay_pulse = phase == Phase::Reproduce;
    }

    fn start_step(&mut self, step: &PhaseStep, tick: u64) {
        if !matches!(step, PhaseStep::Rest { .. }) {
            self.skill = self.skill_index(step.skill());
            self.repetition_ticks = self.ticks_of(self.skill);
        }
        match *step {
            PhaseStep::Observe { repetitions, .. } => {
                self.enter(Phase::Observe, repetitions.max(1), tick)
            }
            PhaseStep::Rest { seconds } => {
                self.rest_ticks = rest_ticks(seconds);
                self.enter(Phase::Rest, 1, tick);
            }
            PhaseStep::Reproduce { cycles, .. } => {
                self.enter(Phase::Reproduce, cycles.max(1), tick)
            }
            PhaseStep::Recognize {
                steps, complete, ..
            } => {
                self.cue_ticks = self.cue_ticks_of(self.skill, steps);
                self.complete = complete;
                self.enter(Phase::Recognize, 1, tick);
            }
        }
    }

    fn advance_plan(&mut self, tick: u64) {
        if self.following_plan && self.next_step < self.plan.len() {
            let step = self.plan[self.next_step].clone();
            self.next_step += 1;
            self.start_step(&step, tick);
        } else if let Some(step) = (!self.following_plan)
            .then(|| self.queued.pop_front())
            .flatten()
        {
            self.start_step(&step, tick);
        } else {
            if self.following_plan {
                self.finished = true;
            }
            self.following_plan = false;
            self.enter(Phase::Idle, 0, tick);
        }
    }

    /// The if-then rules for one tick.
    pub fn rules(&mut self, tick: u64) {
        self.now = tick;
        self.new_trial = false;
        self.replay_pulse = false;
        self.completion_pulse = false;
        if let Some(request) = self.request.take() {
            self.finished = false;
            self.queued.clear();
            match request {
                DriveRequest::Observe { repetitions } => {
                    self.following_plan = false;
                    let skill = Some(self.skill_name().to_string());
                    self.start_step(&PhaseStep::Observe { repetitions, skill }, tick);
                }
                DriveRequest::Reproduce { cycles } => {
                    self.following_plan = false;
                    let skill = Some(self.skill_name().to_string());
                    self.start_step(&PhaseStep::Reproduce { cycles, skill }, tick);
                }
                DriveRequest::Rest { seconds } => {
                    self.following_plan = false;
                    self.start_step(&PhaseStep::Rest { seconds }, tick);
                }
                DriveRequest::Step(step) => {
                    self.following_plan = false;
                    self.start_step(&step, tick);
                }
                DriveRequest::Steps(steps) => {
                    self.following_plan = false;
                    self.queued = steps.into();
                    self.advance_plan(tick);
                }
                DriveRequest::Stop => {
                    self.following_plan = false;
                    self.enter(Phase::Idle, 0, tick);
                }
                DriveRequest::Pose => {
                    self.following_plan = false;
                    self.enter(Phase::Pose, 0, tick);
                }
                DriveRequest::RunPlan => {
                    self.following_plan = true;
                    self.next_step = 0;
                    self.advance_plan(tick);
                }
            }
            return;
        }
        let elapsed = tick.saturating_sub(self.phase_start);
        match self.phase {
            Phase::Idle | Phase::Pose => {}
            Phase::Observe => {
                if elapsed > 0 && elapsed.is_multiple_of(self.repetition_ticks) {
                    self.repetition += 1;
                    if self.repetition >= self.count {
                        self.advance_plan(tick);
                    } else {
                        self.new_trial = true;
                    }
                }
            }
            Phase::Rest => {
                if elapsed >= self.rest_ticks {
                    self.advance_plan(tick);
                }
            }
            Phase::Reproduce => {
                if elapsed >= self.reproduce_ticks(self.count) {
                    self.advance_plan(tick);
                } else if elapsed > 0
                    && elapsed.is_multiple_of(self.repetition_ticks)
                    && self.repetition + 1 < self.count
                {
                    self.repetition += 1;
                    self.replay_pulse = true;
                }
            }
            Phase::Recognize => {
                if elapsed >= self.reproduce_ticks(1) {
                    self.advance_plan(tick);
                } else if self.complete && elapsed == self.cue_ticks {
                    self.completion_pulse = true;
                }
            }
        }
    }

    /// The imitator's M1 drives its spinal cord (only while reproducing).
    pub fn motor_output(&self) -> bool {
        self.phase == Phase::Reproduce || self.completing()
    }

    /// The imitator watches (attention's events reach PM and the cerebellum).
    pub fn observing(&self) -> bool {
        self.phase == Phase::Observe
    }

    /// Ticks since the phase started, at the tick the rules last ran.
    pub fn phase_ticks(&self) -> u64 {
        self.now.saturating_sub(self.phase_start)
    }

    /// The imitator watches a cue with learning off, to recognise the skill.
    pub fn recognizing(&self) -> bool {
        self.phase == Phase::Recognize && !self.completing()
    }

    /// The imitator performs the rest of the skill it recognised.
    pub fn completing(&self) -> bool {
        self.phase == Phase::Recognize && self.complete && self.phase_ticks() >= self.cue_ticks
    }

    /// The imitatee plays its demonstration: while observing, and while a cue is shown.
    pub fn showing(&self) -> bool {
        self.phase == Phase::Observe
            || (self.phase == Phase::Recognize && self.phase_ticks() < self.cue_ticks)
    }
}

/// Ticks of a repetition of `seconds`.
pub fn repetition_ticks(seconds: f64) -> u64 {
    ((seconds / TICK_SECONDS).round() as u64).max(1)
}

/// Ticks of a rest of `seconds`.
pub fn rest_ticks(seconds: f64) -> u64 {
    (seconds / TICK_SECONDS).round() as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_plan_runs_on_exact_ticks() {
        let mut d = Drive::new(
            1.0,
            vec![
                PhaseStep::observe(2),
                PhaseStep::Rest { seconds: 0.5 },
                PhaseStep::reproduce(1),
            ],
        );
        d.request = Some(DriveRequest::RunPlan);
        let mut log = Vec::new();
        for tick in 1..=400u64 {
            d.rules(tick);
            log.push((tick, d.phase, d.new_trial, d.replay_pulse));
        }
        let at = |t: u64| log[(t - 1) as usize];
        assert_eq!(at(1), (1, Phase::Observe, true, false));
        assert_eq!(
            at(101),
            (101, Phase::Observe, true, false),
            "second repetition, a new trial"
        );
        assert_eq!(at(201).1, Phase::Rest);
        assert_eq!(at(251), (251, Phase::Reproduce, true, true));
        assert_eq!(at(251 + 120).1, Phase::Idle, "one cycle + 20 %");
        assert_eq!(at(251 + 119).1, Phase::Reproduce);
        assert!(d.finished);
    }

    #[test]
    fn cycles_are_pulsed_once_each() {
        let mut d = Drive::new(0.5, vec![]);
        d.request = Some(DriveRequest::Reproduce { cycles: 3 });
        let pulses: Vec<u64> = (10..400u64)
            .filter(|&t| {
                d.rules(t);
                d.replay_pulse
            })
            .collect();
        assert_eq!(pulses, vec![10, 60, 110]);
    }
}
