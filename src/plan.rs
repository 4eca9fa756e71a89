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
//! * IF the plan is done THEN idle.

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
}

impl Phase {
    pub fn name(self) -> &'static str {
        match self {
            Phase::Idle => "idle",
            Phase::Observe => "observe",
            Phase::Rest => "rest",
            Phase::Reproduce => "reproduce",
        }
    }
}

/// One step of a scene's plan.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum PhaseStep {
    /// Watch the demonstration this many times.
    Observe { repetitions: u32 },
    /// Both avatars return to rest for this long.
    Rest { seconds: f64 },
    /// Reproduce the learned sequence this many times (the run lasts the cycles plus 20 %).
    Reproduce { cycles: u32 },
}

/// A command to the drive.
#[derive(Clone, Copy, Debug, PartialEq)]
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
    /// Run the scene's plan from its first step.
    RunPlan,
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
}

impl Drive {
    /// A drive for a demonstration whose repetition lasts `repetition_seconds`, with a plan.
    pub fn new(repetition_seconds: f64, plan: Vec<PhaseStep>) -> Self {
        Self {
            repetition_ticks: ((repetition_seconds / TICK_SECONDS).round() as u64).max(1),
            plan,
            ..Default::default()
        }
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
    pub fn step_ticks(&self, step: PhaseStep) -> u64 {
        match step {
            PhaseStep::Observe { repetitions } => self.repetition_ticks * repetitions as u64,
            PhaseStep::Rest { seconds } => rest_ticks(seconds),
            PhaseStep::Reproduce { cycles } => self.reproduce_ticks(cycles),
        }
    }

    /// Ticks the whole plan lasts, counting the tick that applies the request to run it.
    pub fn plan_ticks(&self) -> u64 {
        1 + self.plan.iter().map(|&s| self.step_ticks(s)).sum::<u64>()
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
        self.new_trial = matches!(phase, Phase::Observe | Phase::Reproduce);
        self.replay_pulse = phase == Phase::Reproduce;
    }

    fn start_step(&mut self, step: PhaseStep, tick: u64) {
        match step {
            PhaseStep::Observe { repetitions } => {
                self.enter(Phase::Observe, repetitions.max(1), tick)
            }
            PhaseStep::Rest { seconds } => {
                self.rest_ticks = rest_ticks(seconds);
                self.enter(Phase::Rest, 1, tick);
            }
            PhaseStep::Reproduce { cycles } => self.enter(Phase::Reproduce, cycles.max(1), tick),
        }
    }

    fn advance_plan(&mut self, tick: u64) {
        if self.following_plan && self.next_step < self.plan.len() {
            let step = self.plan[self.next_step];
            self.next_step += 1;
            self.start_step(step, tick);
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
        self.new_trial = false;
        self.replay_pulse = false;
        if let Some(request) = self.request.take() {
            self.finished = false;
            match request {
                DriveRequest::Observe { repetitions } => {
                    self.following_plan = false;
                    self.start_step(PhaseStep::Observe { repetitions }, tick);
                }
                DriveRequest::Reproduce { cycles } => {
                    self.following_plan = false;
                    self.start_step(PhaseStep::Reproduce { cycles }, tick);
                }
                DriveRequest::Rest { seconds } => {
                    self.following_plan = false;
                    self.start_step(PhaseStep::Rest { seconds }, tick);
                }
                DriveRequest::Stop => {
                    self.following_plan = false;
                    self.enter(Phase::Idle, 0, tick);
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
            Phase::Idle => {}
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
        }
    }

    /// The imitator's M1 drives its spinal cord (only while reproducing).
    pub fn motor_output(&self) -> bool {
        self.phase == Phase::Reproduce
    }

    /// The imitator watches (attention's events reach PM and the cerebellum).
    pub fn observing(&self) -> bool {
        self.phase == Phase::Observe
    }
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
                PhaseStep::Observe { repetitions: 2 },
                PhaseStep::Rest { seconds: 0.5 },
                PhaseStep::Reproduce { cycles: 1 },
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
