//! The measures of imitation: pure functions on recorded series. Definitions (also in README):
//!
//! * **Onsets** (a step starts): on a motor pattern — the avatar's motor-neuron activities, one row per
//!   10 ms tick — a step is a change of some joint's angle by at least [`ONSET_CHANGE_DEG`] from where
//!   it was when the pattern was last quiet (at least [`QUIET_TICKS`] ticks with every neuron's rate under
//!   [`QUIET_RATE`]), its onset the first tick it left that quiet ([`steps::onsets`]). For a recording, which has no
//!   motor neurons, the motion's own segmentation ([`steps::segment_motion`]); the reproduction's
//!   boundaries are looked for near the demonstration's, at the trajectory's best lag
//!   ([`steps::segment_guided`]), and its own further boundaries are extra steps.
//! * **Step postures**: the joint angles on the tick before the next onset (the last step: the last tick
//!   of the window). **Involved DOF**: those whose angle ranges over more than [`INVOLVED_DEG`] during
//!   the demonstration (for a recording, among the mapped DOF). Two postures' distance is the RMS of
//!   their differences over the involved DOF.
//! * `steps_demonstrated`: onsets in one repetition of the demonstration. Each reproduced step is
//!   matched to the demonstrated step whose posture is nearest, within [`MATCH_TOLERANCE_DEG`] (a
//!   posture that recurs — several within [`TIE_DEG`] of the nearest — matches the first of them after
//!   the previous match). `steps_reproduced`: the distinct demonstrated steps matched (≤ n);
//!   `steps_extra`: reproduced steps beyond those (unmatched, or matching a step already matched).
//! * `order_correct`: longest common subsequence of the demonstrated order (0, 1, …, n−1) and the
//!   matched indices of the reproduced steps, over n.
//! * `onset_timing_error`: over consecutive demonstrated steps k, k+1 both aligned by that subsequence,
//!   the mean of |reproduced interval − demonstrated interval| / demonstrated interval.
//! * `posture_rmse_deg`: over the aligned steps, the RMSE (degrees) of imitator against imitatee
//!   posture, over the DOF the step moves (more than [`MOVED_DEG`] from the previous step's posture; in
//!   a step that moves none that far, more than [`ONSET_CHANGE_DEG`]).
//! * `motor_correlation` (scripted demonstrations): the mean over the involved motor neurons (range >
//!   [`INVOLVED_ACTIVITY`]) of each neuron's own Pearson r between demonstration and reproduction, each
//!   series from its first onset for the shorter remaining length ([`correlation`]);
//!   `motor_correlation_pooled`: the old pooled figure, every neuron concatenated.
//! * `joint_correlation` (every scene): the mean over the DOF moving at least [`CORRELATED_DEG`] (else
//!   over the involved DOF) of each DOF's own Pearson r, at the trajectory's best lag.
//! * `spurious_motion_deg`: over the DOF the demonstration does not move (range ≤ [`INVOLVED_DEG`],
//!   mapped or not), the RMS over the reproduction of the imitator's excursion from its posture at the
//!   reproduction's start (its rest).
//! * `trajectory_rmse_deg`, `trajectory_lag_s`, `time_warp_rms_s`: [`trajectory`].
//! * `reference_dmp_rmse_deg`, `reference_dmp_perceived_rmse_deg`: [`dmp`] fitted to the demonstrated
//!   angles, and to the angles the imitator's temporal cortex perceived, each compared with the
//!   demonstrated angles over the involved DOF.
//! * The criteria ([`criteria`]) are defined once here and reused by `run`, `sweep` and the lab.

pub mod correlation;
pub mod criteria;
pub mod dmp;
pub mod steps;
pub mod trajectory;

use serde::{Deserialize, Serialize};

pub use steps::{
    MOTION_MIN_STEP, MOTION_NEIGHBOURHOOD, MOTION_SMOOTHING, involved, lcs, onsets, segment_motion,
    step_postures,
};

/// Smallest change of a joint's angle (degrees) from where the motor pattern was quiet that makes a step
/// (before metrics schema 4: a change of some motor neuron by 0.01, 1° to 6° depending on the joint).
pub const ONSET_CHANGE_DEG: f64 = 2.0;
/// A motor neuron is quiet while it changes by less than this per tick.
pub const QUIET_RATE: f64 = 1e-4;
/// Ticks of quiet required before an onset.
pub const QUIET_TICKS: usize = 10;
/// Largest RMS distance (degrees, involved DOF) at which a reproduced posture matches a demonstrated one.
pub const MATCH_TOLERANCE_DEG: f64 = 15.0;
/// Demonstrated postures this close to the nearest one (degrees) count as the same posture recurring.
pub const TIE_DEG: f64 = 2.0;
/// A DOF is involved when it ranges over more than this during the demonstration (degrees).
pub const INVOLVED_DEG: f64 = 2.0;
/// A step moves a DOF when it changes it by more than this (degrees).
pub const MOVED_DEG: f64 = 5.0;
/// A motor neuron is involved when its activity ranges over more than this.
pub const INVOLVED_ACTIVITY: f64 = 0.02;

/// A DOF counts for `joint_correlation` when it ranges over at least this (degrees).
pub const CORRELATED_DEG: f64 = 10.0;
/// The lags searched for the trajectory's alignment (s): the reproduction up to 0.5 s early, 1 s late.
pub const LAG_RANGE_S: (f64, f64) = (-0.5, 1.0);
/// The Sakoe–Chiba band of the time warp (s).
pub const WARP_BAND_S: f64 = 0.5;
/// The 10 ms tick (s).
pub const TICK: f64 = 0.01;

/// A recorded window: one row per tick.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Series {
    /// Motor pattern used for onsets (motor neurons).
    pub pattern: Vec<Vec<f64>>,
    /// Joint angles (rad).
    pub angles: Vec<Vec<f64>>,
    /// The joint angles the imitator perceived (rad; a demonstration only, else empty).
    pub perceived: Vec<Vec<f64>>,
}

/// What the imitatee demonstrated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Kind {
    /// A motor program: steps found on the motor neurons.
    Scripted,
    /// A recording (no motor neurons): steps found in the motion.
    Recorded,
}

/// The measures of one reproduction against one demonstration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Measures {
    pub kind: Kind,
    pub steps_demonstrated: usize,
    pub steps_reproduced: usize,
    pub steps_extra: usize,
    pub order_correct: f64,
    pub onset_timing_error: Option<f64>,
    pub posture_rmse_deg: Option<f64>,
    pub motor_correlation: Option<f64>,
    pub motor_correlation_pooled: Option<f64>,
    pub joint_correlation: Option<f64>,
    pub spurious_motion_deg: f64,
    pub trajectory_rmse_deg: Option<f64>,
    pub trajectory_lag_s: Option<f64>,
    pub time_warp_rms_s: Option<f64>,
    pub reference_dmp_rmse_deg: Option<f64>,
    pub reference_dmp_perceived_rmse_deg: Option<f64>,
    /// The demonstration's length (s).
    pub demonstration_seconds: f64,
    /// Onset ticks in each window.
    pub demonstrated_onsets: Vec<usize>,
    pub reproduced_onsets: Vec<usize>,
    /// For each reproduced step, the demonstrated step it matches.
    pub reproduced_matches: Vec<Option<usize>>,
    /// Involved DOF (indices).
    pub involved_dofs: Vec<usize>,
    /// For each involved DOF: its range in the demonstration, its Pearson r and RMSE at the trajectory's
    /// best lag.
    pub per_dof: Vec<DofMeasure>,
}

/// One involved DOF's share of the trajectory measures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DofMeasure {
    pub dof: usize,
    pub range_deg: f64,
    pub r: f64,
    pub rmse_deg: f64,
}

/// The motor neurons whose activity ranges over more than [`INVOLVED_ACTIVITY`].
fn involved_neurons(pattern: &[Vec<f64>]) -> Vec<usize> {
    let width = pattern.first().map(Vec::len).unwrap_or(0);
    (0..width)
        .filter(|&i| {
            let (lo, hi) = pattern
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
                    (lo.min(r[i]), hi.max(r[i]))
                });
            hi - lo > INVOLVED_ACTIVITY
        })
        .collect()
}

/// The DOF ranging over at least `deg` in `angles`, among `candidates`.
fn ranging(angles: &[Vec<f64>], candidates: &[usize], deg: f64) -> Vec<usize> {
    candidates
        .iter()
        .copied()
        .filter(|&d| {
            let (lo, hi) = angles
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
                    (lo.min(r[d]), hi.max(r[d]))
                });
            (hi - lo).to_degrees() >= deg
        })
        .collect()
}

/// The step-level measures: matches, order, timing, posture.
struct StepMeasures {
    matches: Vec<Option<usize>>,
    order_correct: f64,
    steps_reproduced: usize,
    steps_extra: usize,
    onset_timing_error: Option<f64>,
    posture_rmse_deg: Option<f64>,
}

fn step_measures(
    demo: &Series,
    repro: &Series,
    mask: &[bool],
    (d_on, r_on): (&[usize], &[usize]),
    dofs: &[usize],
) -> StepMeasures {
    let d_post = if d_on.is_empty() {
        Vec::new()
    } else {
        step_postures(&demo.angles, d_on)
    };
    let r_post = if r_on.is_empty() {
        Vec::new()
    } else {
        step_postures(&repro.angles, r_on)
    };
    let matches = steps::match_steps(&d_post, &r_post, dofs);
    let matched_seq: Vec<(usize, usize)> = matches
        .iter()
        .enumerate()
        .filter_map(|(j, m)| m.map(|k| (j, k)))
        .collect();
    let demo_order: Vec<usize> = (0..d_on.len()).collect();
    let repro_order: Vec<usize> = matched_seq.iter().map(|&(_, k)| k).collect();
    let aligned: Vec<(usize, usize)> = lcs(&demo_order, &repro_order)
        .into_iter()
        .map(|(i, jj)| (demo_order[i], matched_seq[jj].0))
        .collect();
    let n = d_on.len();
    let mut distinct: Vec<usize> = repro_order.clone();
    distinct.sort_unstable();
    distinct.dedup();
    let mut timing = Vec::new();
    for w in aligned.windows(2) {
        let ((k1, j1), (k2, j2)) = (w[0], w[1]);
        if k2 == k1 + 1 {
            let demo_i = (d_on[k2] - d_on[k1]) as f64;
            let repro_i = r_on[j2] as f64 - r_on[j1] as f64;
            timing.push((repro_i - demo_i).abs() / demo_i);
        }
    }
    let mut sq = Vec::new();
    let rest = demo.angles.first().cloned().unwrap_or_default();
    for &(k, j) in &aligned {
        let before = if k == 0 { &rest } else { &d_post[k - 1] };
        let moved = |by: f64| -> Vec<usize> {
            (0..d_post[k].len())
                .filter(|&d| {
                    mask.get(d).copied().unwrap_or(true)
                        && (d_post[k][d] - before[d]).abs().to_degrees() > by
                })
                .collect()
        };
        // a step of small moves only is judged on them (every step moves something by the onset's size)
        let mut dofs = moved(MOVED_DEG);
        if dofs.is_empty() {
            dofs = moved(ONSET_CHANGE_DEG);
        }
        for d in dofs {
            sq.push((r_post[j][d] - d_post[k][d]).to_degrees().powi(2));
        }
    }
    StepMeasures {
        order_correct: if n == 0 {
            0.0
        } else {
            aligned.len() as f64 / n as f64
        },
        steps_reproduced: distinct.len(),
        steps_extra: r_on.len() - distinct.len(),
        onset_timing_error: (!timing.is_empty())
            .then(|| timing.iter().sum::<f64>() / timing.len() as f64),
        posture_rmse_deg: (!sq.is_empty())
            .then(|| (sq.iter().sum::<f64>() / sq.len() as f64).sqrt()),
        matches,
    }
}

/// The RMS (degrees) of the imitator's excursion from its first posture over `dofs`.
fn excursion_deg(angles: &[Vec<f64>], dofs: &[usize]) -> f64 {
    let Some(rest) = angles.first() else {
        return 0.0;
    };
    if dofs.is_empty() {
        return 0.0;
    }
    let sq: f64 = angles
        .iter()
        .flat_map(|r| dofs.iter().map(move |&d| (r[d] - rest[d]).powi(2)))
        .sum();
    (sq / (angles.len() * dofs.len()) as f64)
        .sqrt()
        .to_degrees()
}

/// Compare a reproduction with a demonstration. `mask` marks the DOF that count (mapped, for a
/// recording).
pub fn measure(demo: &Series, repro: &Series, mask: &[bool], kind: Kind) -> Measures {
    let dofs = involved(&demo.angles, mask);
    // the reference learners depend on the demonstration alone: fitted on another core meanwhile
    std::thread::scope(|scope| {
        let references = scope.spawn(|| {
            let perceived = (!demo.perceived.is_empty())
                .then(|| dmp::reference_rmse_deg(&demo.perceived, &demo.angles, &dofs, TICK))
                .flatten();
            (
                dmp::reference_rmse_deg(&demo.angles, &demo.angles, &dofs, TICK),
                perceived,
            )
        });
        let measures = measure_imitation(demo, repro, mask, kind, &dofs);
        let (reference, perceived) = match references.join() {
            Ok(r) => r,
            Err(panic) => std::panic::resume_unwind(panic),
        };
        Measures {
            reference_dmp_rmse_deg: reference,
            reference_dmp_perceived_rmse_deg: perceived,
            ..measures
        }
    })
}

/// [`measure`] less the reference learners (left `None`).
fn measure_imitation(
    demo: &Series,
    repro: &Series,
    mask: &[bool],
    kind: Kind,
    dofs: &[usize],
) -> Measures {
    let dofs = dofs.to_vec();
    let lags = (
        (LAG_RANGE_S.0 / TICK).round() as i64,
        (LAG_RANGE_S.1 / TICK).round() as i64,
    );
    let best = trajectory::best_lag(&demo.angles, &repro.angles, &dofs, lags.0, lags.1);
    let (d_on, r_on) = match kind {
        Kind::Scripted => (
            onsets(&demo.pattern, &demo.angles, ONSET_CHANGE_DEG.to_radians()),
            onsets(&repro.pattern, &repro.angles, ONSET_CHANGE_DEG.to_radians()),
        ),
        Kind::Recorded => {
            let d_on = segment_motion(&demo.angles, mask);
            let lag = best.map(|(l, _)| l).unwrap_or(0);
            let r_on = steps::segment_guided(&repro.angles, &demo.angles, mask, &d_on, lag);
            (d_on, r_on)
        }
    };
    let s = step_measures(demo, repro, mask, (&d_on, &r_on), &dofs);
    let first = d_on.first().copied().zip(r_on.first().copied());
    let (motor, motor_pooled) = match (kind, first) {
        (Kind::Scripted, Some(start)) => {
            let neurons = involved_neurons(&demo.pattern);
            let len = demo.pattern.len();
            (
                Some(correlation::per_channel(
                    &demo.pattern,
                    &repro.pattern,
                    &neurons,
                    start,
                    len,
                )),
                Some(correlation::pooled(
                    &demo.pattern,
                    &repro.pattern,
                    &neurons,
                    start,
                    len,
                )),
            )
        }
        (Kind::Scripted, None) => (Some(0.0), Some(0.0)),
        (Kind::Recorded, _) => (None, None),
    };
    let mut per_dof = Vec::new();
    let (joint, warp) = match best {
        Some((lag, _)) => {
            let (a, b) = trajectory::aligned(&demo.angles, &repro.angles, lag);
            for &d in &dofs {
                let (x, y): (Vec<f64>, Vec<f64>) =
                    a.iter().zip(&b).map(|(p, q)| (p[d], q[d])).unzip();
                let (lo, hi) = demo
                    .angles
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
                        (lo.min(r[d]), hi.max(r[d]))
                    });
                let sq: f64 = x.iter().zip(&y).map(|(p, q)| (p - q).powi(2)).sum();
                per_dof.push(DofMeasure {
                    dof: d,
                    range_deg: (hi - lo).to_degrees(),
                    r: correlation::pearson(&x, &y),
                    rmse_deg: (sq / x.len().max(1) as f64).sqrt().to_degrees(),
                });
            }
            let mut channels = ranging(&demo.angles, &dofs, CORRELATED_DEG);
            if channels.is_empty() {
                channels = dofs.clone();
            }
            let band = (WARP_BAND_S / TICK).round() as usize;
            (
                Some(correlation::per_channel(&a, &b, &channels, (0, 0), a.len())),
                Some(trajectory::warp_rms(&a, &b, &dofs, band) * TICK),
            )
        }
        None => (None, None),
    };
    let still: Vec<usize> = (0..demo.angles.first().map(Vec::len).unwrap_or(0))
        .filter(|d| !dofs.contains(d))
        .filter(|&d| {
            let (lo, hi) = demo
                .angles
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
                    (lo.min(r[d]), hi.max(r[d]))
                });
            (hi - lo).to_degrees() <= INVOLVED_DEG
        })
        .collect();
    Measures {
        kind,
        steps_demonstrated: d_on.len(),
        steps_reproduced: s.steps_reproduced,
        steps_extra: s.steps_extra,
        order_correct: s.order_correct,
        onset_timing_error: s.onset_timing_error,
        posture_rmse_deg: s.posture_rmse_deg,
        motor_correlation: motor,
        motor_correlation_pooled: motor_pooled,
        joint_correlation: joint,
        spurious_motion_deg: excursion_deg(&repro.angles, &still),
        trajectory_rmse_deg: best.map(|(_, rms)| rms.to_degrees()),
        trajectory_lag_s: best.map(|(lag, _)| lag as f64 * TICK),
        time_warp_rms_s: warp,
        reference_dmp_rmse_deg: None,
        reference_dmp_perceived_rmse_deg: None,
        demonstration_seconds: demo.angles.len() as f64 * TICK,
        demonstrated_onsets: d_on,
        reproduced_onsets: r_on,
        reproduced_matches: s.matches,
        involved_dofs: dofs,
        per_dof,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A synthetic pattern: steps at the given ticks, each switching channel values; angles follow, and
    /// a third DOF the demonstration never moves holds `still`.
    fn series_with(onsets_at: &[usize], len: usize, postures: &[[f64; 2]], still: f64) -> Series {
        let mut pattern = Vec::new();
        let mut angles = Vec::new();
        let mut cur = [0.0, 0.0];
        let mut a = 0.0;
        for t in 0..len {
            if let Some(k) = onsets_at.iter().position(|&o| o == t) {
                cur = postures[k];
            }
            a += (cur[0] - a) * 0.3;
            pattern.push(vec![a, 1.0 - a]);
            angles.push(vec![cur[0], cur[1], if t > 0 { still } else { 0.0 }]);
        }
        Series {
            pattern,
            angles,
            perceived: Vec::new(),
        }
    }

    fn series(onsets_at: &[usize], len: usize, postures: &[[f64; 2]]) -> Series {
        series_with(onsets_at, len, postures, 0.0)
    }

    const MASK: [bool; 3] = [true, true, true];

    #[test]
    fn onsets_need_quiet_before() {
        let s = series(&[20, 60, 110], 160, &[[1.0, 0.0], [0.2, 0.5], [0.8, 1.0]]);
        let change = ONSET_CHANGE_DEG.to_radians();
        assert_eq!(onsets(&s.pattern, &s.angles, change), vec![20, 60, 110]);
    }

    /// Steps of one joint whose motor neurons change by `per_deg` per degree (a wide joint changes
    /// them little): `sizes` degrees at `at`, the pattern easing there, the angle following it.
    fn one_joint(at: &[usize], sizes: &[f64], per_deg: f64, len: usize, off_deg: f64) -> Series {
        let (mut pattern, mut angles) = (Vec::new(), Vec::new());
        let (mut goal, mut a) = (0.0f64, 0.0f64);
        for t in 0..len {
            if let Some(k) = at.iter().position(|&o| o == t) {
                goal += sizes[k];
            }
            a += (goal - a) * 0.3;
            pattern.push(vec![0.3 + a * per_deg, 0.3 - a * per_deg]);
            angles.push(vec![(a + off_deg).to_radians()]);
        }
        Series {
            pattern,
            angles,
            perceived: Vec::new(),
        }
    }

    #[test]
    fn a_step_is_judged_by_the_angle_it_moves_not_by_its_motor_neurons() {
        let change = ONSET_CHANGE_DEG.to_radians();
        // 5° steps of an elbow (0.002 of activation a degree: 0.01 per step, where the line once was)
        let small = one_joint(&[20, 80, 140], &[5.0, -3.0, 4.0], 0.002, 200, 0.0);
        assert_eq!(
            onsets(&small.pattern, &small.angles, change),
            vec![20, 80, 140]
        );
        // the motor neurons of a joint held against its stop change much, its angle by 1°: no step
        let mut stopped = one_joint(&[20], &[20.0], 0.01, 100, 0.0);
        for row in &mut stopped.angles {
            row[0] = row[0].min(1f64.to_radians());
        }
        assert!(onsets(&stopped.pattern, &stopped.angles, change).is_empty());
        // steps of 3° only: the posture error is over the DOF they move, not missing
        let d = one_joint(&[20, 80, 140], &[3.0, 3.0, -4.0], 0.002, 200, 0.0);
        let r = one_joint(&[25, 85, 145], &[3.0, 3.0, -4.0], 0.002, 205, 1.5);
        let m = measure(&d, &r, &[true], Kind::Scripted);
        assert_eq!(
            (m.steps_demonstrated, m.steps_reproduced, m.steps_extra),
            (3, 3, 0)
        );
        let posture = m
            .posture_rmse_deg
            .expect("small steps have a posture error");
        assert!((posture - 1.5).abs() < 0.05, "{posture}");
    }

    #[test]
    fn a_perfect_copy_scores_perfectly() {
        let p = [[1.0, 0.0], [0.2, 0.5], [0.8, 1.0]];
        let d = series(&[20, 60, 110], 160, &p);
        let r = series(&[30, 70, 120], 170, &p);
        let m = measure(&d, &r, &MASK, Kind::Scripted);
        assert_eq!(
            (m.steps_demonstrated, m.steps_reproduced, m.steps_extra),
            (3, 3, 0)
        );
        assert_eq!(m.order_correct, 1.0);
        assert_eq!(m.onset_timing_error, Some(0.0));
        assert!(m.posture_rmse_deg.unwrap() < 1e-9);
        assert!(m.motor_correlation.unwrap() > 0.999);
        assert!(m.joint_correlation.unwrap() > 0.999);
        assert_eq!(m.trajectory_lag_s, Some(0.1), "ten ticks late");
        assert!(m.trajectory_rmse_deg.unwrap() < 1e-9);
        assert!(m.time_warp_rms_s.unwrap() < 1e-9);
        assert_eq!(m.spurious_motion_deg, 0.0);
        assert!(criteria::all_met(&criteria::criteria(&m)));
    }

    #[test]
    fn wrong_order_and_timing_are_measured() {
        let p = [[1.0, 0.0], [0.2, 0.5], [0.8, 1.0]];
        let d = series(&[20, 60, 110], 160, &p);
        // reproduced in the order 0, 2, 1 with intervals 40 and 60
        let r = series(&[20, 60, 120], 170, &[p[0], p[2], p[1]]);
        let m = measure(&d, &r, &MASK, Kind::Scripted);
        assert_eq!(m.steps_reproduced, 3);
        assert!((m.order_correct - 2.0 / 3.0).abs() < 1e-12);
        // the longest common subsequence aligns steps 0 and 2 only, which are not consecutive
        assert_eq!(m.onset_timing_error, None);
        assert!(!criteria::all_met(&criteria::criteria(&m)));
        let r2 = series(&[20, 80, 130], 170, &p);
        let m2 = measure(&d, &r2, &MASK, Kind::Scripted);
        // intervals 60 and 50 against 40 and 50
        assert!((m2.onset_timing_error.unwrap() - (20.0 / 40.0 + 0.0) / 2.0).abs() < 1e-12);
        assert!(
            !criteria::all_met(&criteria::criteria(&m2)),
            "timing 0.25 > 0.10"
        );
    }

    #[test]
    fn extra_steps_and_spurious_motion_are_counted() {
        let p = [[1.0, 0.0], [0.2, 0.5], [0.8, 1.0]];
        let d = series(&[20, 60, 110], 160, &p);
        // the second step reproduced again at the end: still three distinct steps, one extra
        let r = series(&[20, 60, 110, 160], 210, &[p[0], p[1], p[2], p[1]]);
        let m = measure(&d, &r, &MASK, Kind::Scripted);
        assert_eq!((m.steps_reproduced, m.steps_extra), (3, 1));
        assert!(m.steps_reproduced <= m.steps_demonstrated);
        assert!(!criteria::all_met(&criteria::criteria(&m)));
        // a perfect copy that also moves a DOF the demonstration never moves by 5°
        let r = series_with(&[20, 60, 110], 160, &p, 5f64.to_radians());
        let m = measure(&d, &r, &MASK, Kind::Scripted);
        assert!(
            (m.spurious_motion_deg - 5.0).abs() < 0.1,
            "{}",
            m.spurious_motion_deg
        );
        assert!(!criteria::all_met(&criteria::criteria(&m)));
    }

    #[test]
    fn continuous_motion_is_cut_at_its_reversals() {
        // two joints oscillating with a 1.2 s period for 3.6 s, starting after 0.5 s of rest
        let angles: Vec<Vec<f64>> = (0..410)
            .map(|t| {
                let s = if t < 50 { 0.0 } else { (t - 50) as f64 * 0.01 };
                let a = (2.0 * std::f64::consts::PI * s / 1.2).sin() * 0.5;
                vec![a, 0.3 * a]
            })
            .collect();
        let on = segment_motion(&angles, &[true, true]);
        // the start, then a reversal every 0.6 s: at 0.8, 1.4, 2.0, … s
        assert!((on[0] as i64 - 51).abs() <= 3, "{on:?}");
        let reversals: Vec<i64> = on[1..].iter().map(|&t| t as i64).collect();
        assert_eq!(reversals.len(), 6, "{on:?}");
        for (k, t) in reversals.iter().enumerate() {
            let expected = 50 + 30 + 60 * k as i64;
            assert!((t - expected).abs() <= 2, "{on:?}");
        }
    }

    #[test]
    fn lcs_aligns() {
        assert_eq!(lcs(&[0, 1, 2, 3], &[0, 2, 3]), vec![(0, 0), (2, 1), (3, 2)]);
        assert_eq!(lcs(&[0, 1], &[]).len(), 0);
    }
}
