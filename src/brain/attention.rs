//! Attention, Billard & Matarić (2000) §2: "The attentional mechanism generates inhibition, preventing
//! information to flow from the primary motor cortex to the premotor cortex and further to the
//! cerebellum. The inhibition stops, thus allowing learning of new movements, whenever a significant
//! change of position (relative to the position at the previous time step) in one of the limbs is
//! observed."
//!
//! # What is a significant change
//! A limb's position changes when one of its joints turns: attention judges the joints the temporal
//! cortex sees, each on its own scale ([`super::constancy`]) — a joint moves when, for some split of
//! its angles since its last posture into before and after, the two means differ by more than its noise
//! can explain ([`SIGMAS`] standard deviations of that difference) and at more than
//! `attention_threshold` (rad/s). So a few millimetres of noise on a fingertip, which are several
//! degrees, never pass for a movement, while a thumb's 3 cm are a large one; clean input is judged by
//! the floor alone, at once. A joint seen too noisily to judge at all is not attended.
//!
//! # Segments that follow the movement
//! When [`CONFIRM_TICKS`] consecutive ticks show a movement, the inhibition lifts: the gate opens — the
//! **onset**, dated to when the movement actually started (the change point of the moving joint; a small
//! move in heavy noise is seen late, but known to have started earlier), which pulses the cerebellum as
//! if at that moment. The movement is then followed as a chain of straight **segments** in time: a
//! segment ends where the movement **bends** — where some joint's smoothed angle strays from the
//! straight line (in time) between the segment's start and now by more than its tolerance
//! ([`super::constancy::Constancy::bend`]: [`LEAST_TOLERANCE`], or six standard deviations of its noise)
//! — or after `attention_window`, whichever comes first. Its end is a **posture** event: the posture at
//! the bend, which PM learns while the flow is open, bound to the segment's start. A movement that speeds
//! up, slows, stops or turns bends there; so a discrete step is learned as a few postures along its
//! approach and a continuous movement as postures wherever it curves, [`MIN_SEGMENT_TICKS`] apart or
//! more, and never further than the tolerance from the straight path between them.
//!
//! After a posture the gate follows: if some joint departs from that posture by more than its tolerance
//! the next segment starts from it (an onset dated to the posture); if none does within
//! `attention_window`, the movement has ended and the gate closes. When the posture was **held** — no
//! movement seen for [`MIN_SEGMENT_TICKS`] ticks or more after it, before the movement that now departs —
//! the next segment starts where that movement did (its change point), not at the posture: a pause,
//! then a new move. Why: in noise the gate can still be following a slow settle when the next step
//! starts; dated to the posture, that step became a slow drift from the posture plus a late onset, the
//! k-th onset of one repetition was another step than in the next, and the replay crept through the
//! pause where the demonstration held still (sequence 1 with 3 mm of noise lost "arms up"). A movement
//! that goes on through the posture is seen moving, so it is continued from the posture as before. A
//! posture is held, too, by a joint that starts to move while only *other* joints were seen moving
//! since it ([`posture_held`]): a small move seen late or a settle's creep keeps the gate following
//! for tenths of a second, and a step begun meanwhile (seed 6440: a hip's, 0.3 s into a little
//! finger's late sighting) was dated to the posture and replayed as a ramp from it. Over the four
//! blocks of generated scenes (6000–6863, 7000–7863) 831 → 832 at 3 mm (6440 gained) and 841 → 841 at
//! 10 mm, none lost; with 10 mm of noise sequence 2's step timing 0.39 → 0.17 s.
//!
//! A movement is dated no earlier than the last posture — except one of a joint that posture did not
//! take, whose change point lies before it: that joint moved during the last segment unseen (a finger's
//! few degrees in 3 mm of noise need more ticks to tell than the step took), and its segment starts at
//! that change point, though after the last segment's start (so the cerebellum's units keep their
//! order). Dated to the posture, such a move was an onset 0.4–0.6 s after the step, where the body was
//! already still: over 72 generated scenes, 21 of the 35 misses at 3 mm (false starts 21 → 7; 37 → 51
//! of 72 met the bar, 34 → 46 at 10 mm).
//!
//! Such a joint, seen while the gate is closed, is dated to the **last segment's start** instead of
//! its own likeliest split where that explains its angles nearly as well ([`co_started`]: within
//! [`CO_START_CHI2`] squared standard deviations of the change-point test). Why: a step moves its joints
//! together, and a joint's few degrees in heavy noise (an ankle's 9° inversion beside a neck's 31°, at
//! 12° of noise a tick under 10 mm) are seen 50–100 ticks late, when the likelihood of where they
//! started is wide and flat; its likeliest split fell 45 ticks after the step, where the body was
//! already still — a movement dated where nothing moved. 9, not a 95 % interval's 3.84, because the
//! step's start is where such a joint most likely started (that ankle's co-start lay 4.1 from its
//! likeliest split). A joint that was still for a second after the segment started is not dated
//! there (unit test). Only while the gate is closed: in continuous motion the joints do not start
//! together, and recordings seen through noise are unchanged. Over 864 generated scenes a level
//! (6000–6863, 7000–7863) 830 → 835 met the bar at 3 mm and 843 → 848 at 10 mm, none lost; every
//! shipped scene and corpus clip, and four recordings at 3 and 10 mm over four seeds, byte-identical.
//!
//! No segment outlasts `attention_window`, not even one **seen late**: a small move in noise (a
//! phalanx's 15° at 3 mm) is seen tens of ticks after it started and dated back to its start, so the
//! gate can open on a segment already older than the window; it is cut at once, a window after its
//! start, not where the angles are read centred (near now). Cut near now, the segment ran from the
//! move's start to when it was seen — up to 70 ticks for a move that took 30 — and the replay ramped
//! the finger over all of it, into the next step (seed 6119: no quiet before its wrist step, so that
//! step was not reproduced). Over generated scenes 6000–6215 and 7000–7215: 3 mm 182 → 189 (none
//! lost), 10 mm 209 → 208 (seed 7119 lost: a waist move dated 26 ticks early in one repetition now
//! ends mid-move, at a posture of its own, and is replayed); on 216 held-out seeds of each 196 → 196
//! and 199 → 201; every shipped scene and corpus clip unchanged.
//!
//! A segment cut at the window is **timed to its arrival**: where the window's last ticks began to
//! show no movement, by the test a movement must pass ([`super::constancy::Constancy::quiet_for`]) —
//! no earlier than [`MIN_SEGMENT_TICKS`] into it. The posture is still read at the cut (its last
//! angles, centred), and the gate follows from there; only the cerebellum's timing of the segment, the
//! delay at which the replay arrives, is the arrival ([`Attention::arrival_ago`]). Why: the body
//! approaches a commanded posture as a lag, so its last degrees creep on for tenths of a second; in
//! noise no bend tells that creep from the approach (a bend's tolerance is six standard deviations),
//! so the segment ran to the window, and timed there the replay ramped the joint over those tenths —
//! its motor neurons never fell quiet before the next step (a motor onset needs ten quiet ticks),
//! and a step 0.5 s after the last was no step of its own (seed 6037: an arm's 76° and a bow 0.57 s
//! later). Timed to the arrival, the replay reaches the posture and holds it, quiet, as the
//! demonstrator did. A movement that goes on to the cut arrives there, and without noise a creep above
//! the movement floor is movement, so clean scenes hardly change. Over generated scenes 6000–6215 and
//! 7000–7215: 3 mm 204 → 208 (5 gained, 1 lost), 10 mm 212 → 213 (2 gained, 1 lost); on the held-out
//! 6216–6431 and 7216–7431 207 → 208 and 206 → 208, and on 6432–6647 and 7432–7647 200 → 204 and
//! 207 → 209, none lost. In noise the test cannot see a steady movement's last few ticks either (7–8
//! ticks at 1° of noise a tick), so an arrival is taken only where it leaves a hold of
//! [`ARRIVAL_HOLD_TICKS`] or more before the cut; without that, a walk's arm swing under 3 mm of noise
//! arrived early at many of its cuts (its step timing 0.11 → 0.18 s, 0.12 with it).
//!
//! Why straight segments in time: the imitator replays each segment as a straight move from one posture
//! to the next, arriving when the cerebellum's learned delay says ([`super::cerebellum`]), so what it
//! reproduces is the demonstration within the tolerance, at its speed — not only the postures where
//! it paused.

use bevy::prelude::*;

use super::temporal_cortex::TemporalCortex;

use crate::params::Params;
use crate::schedule::TICK_SECONDS;

/// Consecutive ticks of movement that open the gate (60 ms). The onset is dated to the movement's change
/// point whatever the wait, so with clean input it only delays the gate; in noise a move must persist,
/// and the change point has more ticks after the change to be placed by. A distal phalanx (about 20°
/// of noise a tick at 3 mm) was often seen 2–7 ticks after it started, on a lucky fluctuation, when
/// the split had too few ticks after the change and put it 20–50 ticks early, a different tick in each
/// repetition. Two ticks, as before: 54 of 72 generated scenes met the bar at 3 mm and 50 at 10 mm;
/// four 56 and 51; six 57 and 51; ten 56 and 49; on 72 other seeds of each, six gives 62 and 45 where
/// two gave 62 and 41.
pub const CONFIRM_TICKS: u32 = 6;
/// The shortest segment (ticks): a bend is looked for no nearer to the segment's ends.
pub const MIN_SEGMENT_TICKS: u32 = 4;
/// A joint's change must exceed this many standard deviations of its noise to count as movement: the
/// change is tested at every split of up to [`HISTORY`](super::constancy::HISTORY) ticks, for every
/// joint, every tick, so the bound lies far in the noise's tail (about one false movement in a hundred
/// three-repetition demonstrations).
pub const SIGMAS: f64 = 6.0;
/// The least hold (ticks, 0.1 s) a segment cut at the window must show before its cut to be timed to
/// its arrival ([`arrival`]): in noise the movement test is blind to a steady movement's last few ticks
/// (7–8 at 1° of noise a tick, a fifth of the window), and a hold that short is no pause.
pub const ARRIVAL_HOLD_TICKS: u32 = 10;
/// The least tolerance of a segment (rad, 1.5°): a movement bends where a joint strays further than this
/// (or than its noise explains) from a straight line.
pub const LEAST_TOLERANCE: f64 = 1.5 * std::f64::consts::PI / 180.0;

/// What attention reports this tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AttentionEvent {
    /// A movement (or its next segment) started, [`Attention::started_ago`] ticks ago.
    Onset,
    /// A segment ended [`Attention::posture_ago`] ticks ago: the posture there.
    Posture,
}

/// The gate's state machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Gate {
    /// Inhibition.
    #[default]
    Closed,
    /// This many consecutive ticks of movement so far.
    Confirming(u32),
    /// A segment under way, started `age` ticks ago.
    Open { age: u32 },
    /// A segment ended `since` ticks ago; the next one starts there if the movement goes on.
    Following { since: u32 },
}

/// What TC shows attention this tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Sight {
    /// Some joint moves (judged since the last posture).
    pub moving: bool,
    /// When moving: how many ticks ago the movement started.
    pub started_ago: u32,
    /// The open segment, taken to this tick, bends this many ticks ago.
    pub bend: Option<u32>,
    /// Some joint departed from the last posture by more than its tolerance.
    pub departed: bool,
    /// No movement was seen since the last posture before the present run of moving ticks: the posture
    /// was held, so a departure now is a new movement, starting where it did.
    pub held: bool,
    /// Where a segment cut at the window ends (ticks ago): as far back as the angles are read centred.
    pub cut_ago: u32,
    /// At the window: how many of the last ticks show no movement (its arrival, ticks ago).
    pub quiet_ago: u32,
}

/// One tick of the gate given what is seen and the window (ticks): whether the gate is open, and the
/// event with how many ticks ago it happened.
pub fn step_gate(
    gate: &mut Gate,
    sight: Sight,
    window: u32,
) -> (bool, Option<(AttentionEvent, u32)>) {
    let window = shortest_window(window);
    match *gate {
        Gate::Closed | Gate::Confirming(_) => {
            let run = match *gate {
                Gate::Confirming(r) if sight.moving => r + 1,
                Gate::Closed if sight.moving => 1,
                _ => 0,
            };
            if run >= CONFIRM_TICKS {
                let ago = sight.started_ago.max(run - 1);
                *gate = Gate::Open { age: ago };
                (true, Some((AttentionEvent::Onset, ago)))
            } else {
                *gate = if run > 0 {
                    Gate::Confirming(run)
                } else {
                    Gate::Closed
                };
                (false, None)
            }
        }
        Gate::Open { age } => {
            let age = age + 1;
            if let Some(b) = segment_bend(&sight, age) {
                *gate = Gate::Following { since: b };
                (true, Some((AttentionEvent::Posture, b)))
            } else if age >= window {
                // no segment outlasts the window, not even one seen late (a small move in noise,
                // dated back past the window when the gate opened): cut at the window, not at the
                // sight — replayed, a finger's quick 15° is not a ramp over the seconds it took to see
                let ago = sight
                    .cut_ago
                    .min(age.saturating_sub(MIN_SEGMENT_TICKS))
                    .max(age - window);
                *gate = Gate::Following { since: ago };
                (true, Some((AttentionEvent::Posture, ago)))
            } else {
                *gate = Gate::Open { age };
                (true, None)
            }
        }
        Gate::Following { since } => {
            let since = since + 1;
            if sight.departed {
                // held at the posture, then moved: the segment starts where the movement did; so does
                // a movement that started before the posture (of a joint the posture did not take)
                let ago = if sight.started_ago > since
                    || (sight.held && sight.started_ago + MIN_SEGMENT_TICKS <= since)
                {
                    sight.started_ago.max(1)
                } else {
                    since
                };
                *gate = Gate::Open { age: ago };
                (true, Some((AttentionEvent::Onset, ago)))
            } else if since >= window {
                *gate = Gate::Closed;
                (false, None)
            } else {
                *gate = Gate::Following { since };
                (true, None)
            }
        }
    }
}

/// The window a segment may last (ticks): at least two of the shortest segments.
fn shortest_window(window: u32) -> u32 {
    window.max(2 * MIN_SEGMENT_TICKS)
}

/// Where a segment `age` ticks old bends (ticks ago), if it does strictly inside it, at least
/// [`MIN_SEGMENT_TICKS`] from its start.
fn segment_bend(sight: &Sight, age: u32) -> Option<u32> {
    sight
        .bend
        .filter(|&b| b >= 1 && b + MIN_SEGMENT_TICKS <= age)
}

/// When this tick's [`step_gate`] from `gate` cuts a segment at the window: how many ticks ago it
/// arrived — where the last ticks began to show no movement ([`Sight::quiet_ago`]), no later than the
/// posture read and no earlier than [`MIN_SEGMENT_TICKS`] into the segment. The posture is read where
/// the cut is; the cerebellum times the segment to its arrival.
pub fn arrival(gate: Gate, sight: &Sight, window: u32, posture_ago: u32) -> Option<u32> {
    let Gate::Open { age } = gate else {
        return None;
    };
    let age = age + 1;
    (segment_bend(sight, age).is_none() && age >= shortest_window(window)).then(|| {
        let quiet = sight.quiet_ago.min(age.saturating_sub(MIN_SEGMENT_TICKS));
        // a hold shorter than the test's blindness to a steady movement's last ticks is no arrival
        if quiet >= posture_ago + ARRIVAL_HOLD_TICKS {
            quiet
        } else {
            posture_ago
        }
    })
}

/// The attention module's state.
#[derive(Component, Debug, Clone, Default)]
pub struct Attention {
    pub gate: Gate,
    /// The gate is open this tick (inhibition lifted).
    pub open: bool,
    pub event: Option<AttentionEvent>,
    /// How much the fastest joint moves, in units of the significance bound (above 1: it moves).
    pub motion: f64,
    /// At an onset: how many ticks ago the segment started.
    pub started_ago: u32,
    /// At a posture event: how many ticks ago the segment ended (the posture is the one there).
    pub posture_ago: u32,
    /// At a posture event: how many ticks ago the segment arrived at that posture — where it ended, or
    /// for a segment cut at the window, where its movement had died away into its noise
    /// ([`arrival`]). The cerebellum times the segment by it.
    pub arrival_ago: u32,
    /// The smoothed angles at the last posture (departures are judged from them).
    pub via: Vec<f64>,
    /// At a posture event: the joints seen to have moved (the posture takes them).
    pub moved: Vec<bool>,
    /// Ticks since the last posture (where the last segment ended), or since the trial started.
    pub since_posture: u32,
    /// Ticks since the last onset's start (where the last segment started), or since the trial started.
    pub since_onset: u32,
    /// Onsets since the trial started.
    pub onsets: u32,
    /// Some joint was seen to move on the last tick.
    pub was_moving: bool,
    /// Some joint was seen to move since the last posture, before the present run of moving ticks.
    pub stirred: bool,
    /// The joint seen moving most on the last tick, if one moved.
    pub leader: Option<usize>,
    /// The joints that led a run of moving ticks since the last posture, other than the present leader's
    /// run (a settle's creep, a small move seen late).
    pub led: Vec<usize>,
    /// Ticks seen still since the last posture event.
    pub still: u32,
}

impl Attention {
    /// A new trial: nothing under way.
    pub fn reset(&mut self) {
        *self = Self::default();
    }
}

/// Whether the last posture was held, for a movement of joint `dof` seen now: nothing moved for
/// [`MIN_SEGMENT_TICKS`] after it, or what moved since was other joints only (`led`: the joints that
/// led the earlier runs of moving ticks since the posture) — a small move seen late or a settle's creep
/// keeps the gate following, and a joint that starts to move while it does is a new movement all the
/// same (seed 6440 at 3 mm: a little finger's −4° seen from 0.4 s after its step until the hip's step
/// 0.3 s later, which was dated to the posture before it and replayed as a ramp 0.3 s early).
pub fn posture_held(dof: usize, stirred: bool, still: u32, led: &[usize]) -> bool {
    (!stirred && still >= MIN_SEGMENT_TICKS) || (!led.is_empty() && !led.contains(&dof))
}

/// How much less likely (in squared standard deviations of the change-point test) a joint's change may
/// be when dated to the last segment's start instead of its own likeliest split, and still be dated
/// there: a three-standard-deviation interval of the change point, wider than a 95 % one (a profile
/// likelihood's 3.84) because a step's joints start together, so its start is where such a joint
/// most likely started.
pub const CO_START_CHI2: f64 = 9.0;

/// A joint seen late, that took no part in the last posture, started with the last segment: its
/// change dated to that segment's start (`at_start`) explains its angles within [`CO_START_CHI2`] of
/// its likeliest split (`strength`), both in the test's units of [`SIGMAS`].
pub fn co_started(strength: f64, at_start: f64) -> bool {
    SIGMAS * SIGMAS * (strength * strength - at_start * at_start) <= CO_START_CHI2
}

/// The longest window (ticks).
pub fn window_ticks(params: &Params) -> u32 {
    (params.attention_window / TICK_SECONDS).round().max(1.0) as u32
}

/// Opens and closes the gate every tick (after the temporal cortex has seen the tick).
pub struct AttentionPlugin;

impl Plugin for AttentionPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(
            FixedUpdate,
            attend.in_set(super::temporal_cortex::RecognizeSystems::Attention),
        );
    }
}

fn attend(
    params: Res<Params>,
    tc: Query<&TemporalCortex>,
    mut attention: Query<&mut Attention>,
    mut sums: Local<super::constancy::Sums>,
) {
    let (Ok(tc), Ok(mut attention)) = (tc.single(), attention.single_mut()) else {
        return;
    };
    let a = &mut *attention;
    let c = &tc.constancy;
    let f = &tc.filtered;
    // the movement floor (rad per tick)
    let floor = params.attention_threshold * TICK_SECONDS;
    let (motion, dof, after) = if c.settled() {
        c.motion(f, SIGMAS, floor)
    } else {
        (0.0, 0, 0)
    };
    a.motion = motion;
    let departed =
        matches!(a.gate, Gate::Following { .. }) && c.departed(&a.via, f, LEAST_TOLERANCE);
    let leader = (motion > 1.0).then_some(dof);
    if a.leader != leader
        && let Some(last) = a.leader
        && !a.led.contains(&last)
    {
        a.led.push(last);
    }
    a.leader = leader;
    if motion > 1.0 {
        a.was_moving = true;
    } else {
        a.stirred |= a.was_moving;
        a.was_moving = false;
        a.still = a.still.saturating_add(1);
    }
    let sight = Sight {
        moving: motion > 1.0,
        // a movement starts after the last one's posture — unless the joint that moves took no part in
        // that posture: then it moved in the last segment unseen (a small move in noise, seen late)
        // and is dated to its own start, though after the last segment's start
        started_ago: if motion > 1.0 {
            let taken = a.moved.get(dof).copied().unwrap_or(true);
            if taken {
                (after as u32).min(a.since_posture)
            } else {
                let last_start = a.since_onset.saturating_sub(1);
                let dated = (after as u32).min(a.since_posture.max(last_start));
                // (only for a movement seen while the gate is closed: in continuous motion the
                // joints do not start together)
                if a.onsets > 0
                    && matches!(a.gate, Gate::Closed | Gate::Confirming(_))
                    && dated < last_start
                    && co_started(
                        motion,
                        c.strength_at(dof, last_start as usize, f, SIGMAS, floor, &mut sums),
                    )
                {
                    last_start
                } else {
                    dated
                }
            }
        } else {
            0
        },
        cut_ago: match a.gate {
            Gate::Open { age } if age + 1 >= window_ticks(&params) => {
                (c.moving_span(age as usize + 1, f) / 2) as u32
            }
            _ => 0,
        },
        quiet_ago: match a.gate {
            Gate::Open { age } if age + 1 >= window_ticks(&params) => {
                c.quiet_for(f, SIGMAS, floor, age as usize + 1) as u32
            }
            _ => 0,
        },
        bend: match a.gate {
            Gate::Open { age } => c
                .bend(age as usize + 1, f, LEAST_TOLERANCE)
                .map(|b| b as u32),
            _ => None,
        },
        departed,
        held: motion > 1.0 && posture_held(dof, a.stirred, a.still, &a.led),
    };
    let before = a.gate;
    let (open, event) = step_gate(&mut a.gate, sight, window_ticks(&params));
    a.since_posture = a.since_posture.saturating_add(1);
    a.since_onset = a.since_onset.saturating_add(1);
    a.open = open;
    a.event = event.map(|(e, _)| e);
    match event {
        Some((AttentionEvent::Onset, ago)) => {
            a.onsets += 1;
            a.started_ago = ago;
            a.since_onset = ago;
        }
        Some((AttentionEvent::Posture, ago)) => {
            a.posture_ago = ago;
            a.arrival_ago = arrival(before, &sight, window_ticks(&params), ago).unwrap_or(ago);
            a.since_posture = ago;
            a.was_moving = false;
            a.stirred = false;
            a.led.clear();
            a.leader = None;
            a.still = 0;
            a.via = c.smoothed_posture(ago as usize);
            a.moved.clear();
            a.moved
                .extend((0..c.span.len()).map(|d| c.moved(d, f, SIGMAS, floor, &mut sums)));
        }
        None => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A joint seen through white noise of `sigma` (rad) a tick, still at 0 and from tick 300 on at
    /// `step`, until its change passes the test: its strength then, and its strength were the change
    /// dated to tick `start` instead.
    fn seen_late(sigma: f64, step: f64, start: usize) -> (f64, f64) {
        use super::super::constancy::{Constancy, Filtered};
        let f = Filtered::new(1.0);
        let mut c = Constancy::default();
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut uniform = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        for t in 0..600 {
            let (a, b) = (uniform(), uniform());
            let noise = (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos();
            let truth = if t >= 300 { step } else { 0.0 };
            c.update(&[truth + sigma * noise], &f);
            let (m, _, _) = c.motion(&f, SIGMAS, 1e-4);
            if t > 300 && m > 1.0 {
                let mut sums = Default::default();
                return (
                    m,
                    c.strength_at(0, t + 1 - start, &f, SIGMAS, 1e-4, &mut sums),
                );
            }
        }
        panic!("σ {sigma}: never seen ({})", c.motion(&f, SIGMAS, 1e-4).0);
    }

    #[test]
    fn a_joint_seen_late_is_dated_to_the_segment_it_started_with() {
        // a small move in heavy noise, seen late: dated to a segment that started with it, not to one
        // that started a second before it, while the joint was still
        for (sigma, step) in [(0.05, 0.1), (0.1, 0.15), (0.2, 0.3)] {
            let (m, at) = seen_late(sigma, step, 300);
            assert!(co_started(m, at), "σ {sigma}: {m} against {at}");
            let (m, at) = seen_late(sigma, step, 200);
            assert!(
                !co_started(m, at),
                "σ {sigma}: {m} against {at} a second early"
            );
        }
    }

    fn run(pattern: &[Sight], window: u32) -> Vec<(bool, Option<(AttentionEvent, u32)>)> {
        let mut g = Gate::Closed;
        pattern
            .iter()
            .map(|&s| step_gate(&mut g, s, window))
            .collect()
    }

    fn events(out: &[(bool, Option<(AttentionEvent, u32)>)]) -> Vec<(usize, AttentionEvent, u32)> {
        out.iter()
            .enumerate()
            .filter_map(|(t, (_, e))| e.map(|(e, ago)| (t, e, ago)))
            .collect()
    }

    fn moving(started_ago: u32) -> Sight {
        Sight {
            moving: true,
            started_ago,
            ..Default::default()
        }
    }

    #[test]
    fn a_segment_ends_where_the_movement_bends_or_after_the_window() {
        use AttentionEvent::*;
        // moving from tick 5, seen at once (dated a tick back); the gate opens once the movement has
        // lasted CONFIRM_TICKS, dated to its start; the segment bends 3 ticks back at tick 20
        let c = CONFIRM_TICKS;
        let mut p: Vec<Sight> = (0..80)
            .map(|t| {
                if (5..25).contains(&t) {
                    moving(1)
                } else {
                    Sight::default()
                }
            })
            .collect();
        p[20].bend = Some(3);
        let out = run(&p, 30);
        let e = events(&out);
        assert_eq!(e[0], (4 + c as usize, Onset, (c - 1).max(1)));
        assert_eq!(e[1], (20, Posture, 3));
        // nothing departs from that posture: the gate follows for a window, then closes
        assert_eq!(e.len(), 2);
        assert!(
            out[20 + 26].0 && !out[20 + 27].0,
            "closed a window after the bend"
        );
        // a bend too near the segment's start is not one (a tick after the gate opens, the segment is
        // CONFIRM_TICKS old)
        let mut q: Vec<Sight> = (0..20).map(|_| moving(0)).collect();
        q[c as usize].bend = Some(c.saturating_sub(3).max(1));
        assert_eq!(events(&run(&q, 30)).len(), 1);
    }

    #[test]
    fn a_departure_from_the_last_posture_starts_the_next_segment_there() {
        use AttentionEvent::*;
        let mut p: Vec<Sight> = (0..100).map(|_| moving(0)).collect();
        for s in p.iter_mut().skip(40) {
            s.departed = true;
        }
        // a straight movement is cut at the window, then continued from the cut
        let e = events(&run(&p, 30));
        let c = CONFIRM_TICKS;
        assert_eq!(e[0], (c as usize - 1, Onset, c - 1));
        assert_eq!(e[1], (30, Posture, 0));
        assert_eq!(e[2], (40, Onset, 10));
        assert_eq!(e[3], (40 + 30 - 10, Posture, 0));
    }

    #[test]
    fn a_movement_seen_late_is_cut_a_window_after_its_start() {
        use AttentionEvent::*;
        // a small move in noise, seen from tick 60 on and dated to tick 10: the gate opens with a
        // segment 50 ticks old, longer than the 30-tick window, and cuts it at once — at the window,
        // 30 ticks after the start (20 ticks back), though the angles could be read centred nearer now
        let c = CONFIRM_TICKS as usize;
        let p: Vec<Sight> = (0..100)
            .map(|t| {
                if t >= 60 {
                    Sight {
                        cut_ago: 3,
                        ..moving((t - 10) as u32)
                    }
                } else {
                    Sight::default()
                }
            })
            .collect();
        let e = events(&run(&p, 30));
        let opened = 60 + c - 1;
        assert_eq!(e[0], (opened, Onset, (opened - 10) as u32));
        assert_eq!(e[1], (opened + 1, Posture, (opened + 1 - 10 - 30) as u32));
        // one that grew to the window in the open gate is cut where the angles are read centred
        let q: Vec<Sight> = (0..60)
            .map(|_| Sight {
                cut_ago: 3,
                ..moving(0)
            })
            .collect();
        assert_eq!(events(&run(&q, 30))[1], (30, Posture, 3));
    }

    #[test]
    fn a_single_moving_tick_does_not_open_the_gate() {
        let p: Vec<Sight> = [true, false, true, false, true, false]
            .iter()
            .map(|&m| Sight {
                moving: m,
                ..Default::default()
            })
            .collect();
        assert!(run(&p, 30).iter().all(|&(open, ev)| !open && ev.is_none()));
    }

    #[test]
    fn a_movement_seen_late_is_dated_to_its_start() {
        let p: Vec<Sight> = (0..20)
            .map(|t| if t >= 5 { moving(22) } else { Sight::default() })
            .collect();
        let e = events(&run(&p, 30));
        assert_eq!(
            e[0],
            (4 + CONFIRM_TICKS as usize, AttentionEvent::Onset, 22)
        );
    }

    #[test]
    fn a_posture_is_held_by_a_joint_that_did_not_move_since() {
        let (hip, finger) = (20, 50);
        // nothing moved since the posture, for long enough: held, whatever moves now
        assert!(posture_held(hip, false, MIN_SEGMENT_TICKS, &[]));
        assert!(!posture_held(hip, false, MIN_SEGMENT_TICKS - 1, &[]));
        // a finger seen moving since (a small move seen late): held for the hip, not for the finger
        assert!(posture_held(hip, false, 0, &[finger]));
        assert!(!posture_held(finger, false, 0, &[finger]));
        assert!(!posture_held(hip, true, 10, &[finger, hip]));
        // a movement going on through the posture, led by the joint that moves now: not held
        assert!(!posture_held(hip, false, 0, &[]));
    }

    #[test]
    fn a_posture_held_then_left_starts_the_next_segment_where_the_movement_did() {
        use AttentionEvent::*;
        // a segment bends at tick 20 (3 back); the posture is held, and at tick 40 a movement seen to
        // have started 2 ticks back departs from it
        let mut p: Vec<Sight> = (0..60).map(|_| Sight::default()).collect();
        for s in p.iter_mut().take(21).skip(5) {
            *s = moving(1);
        }
        p[20].bend = Some(3);
        let departing = Sight {
            departed: true,
            ..moving(2)
        };
        p[40] = Sight {
            held: true,
            ..departing
        };
        let e = events(&run(&p, 30));
        assert_eq!(e[1], (20, Posture, 3));
        assert_eq!(
            e[2],
            (40, Onset, 2),
            "dated where it started, not at the posture"
        );
        // not held (the joints stirred since the posture): the segment goes on from the posture
        p[40] = departing;
        let e = events(&run(&p, 30));
        assert_eq!(e[2], (40, Onset, 23));
    }

    #[test]
    fn a_movement_under_way_before_the_posture_starts_its_segment_where_it_started() {
        use AttentionEvent::*;
        // a segment bends at tick 20 (3 back: the posture is at tick 17); at tick 30, while the gate
        // follows, a joint the posture did not take is seen moving since tick 12 — before the
        // posture, though not held after it
        let mut p: Vec<Sight> = (0..60).map(|_| Sight::default()).collect();
        for s in p.iter_mut().take(21).skip(5) {
            *s = moving(1);
        }
        p[20].bend = Some(3);
        p[30] = Sight {
            departed: true,
            ..moving(18)
        };
        let e = events(&run(&p, 30));
        assert_eq!(e[1], (20, Posture, 3));
        assert_eq!(e[2], (30, Onset, 18), "dated where it started");
        // dated after the posture and not held: continued from the posture, as before
        p[30] = Sight {
            departed: true,
            ..moving(5)
        };
        let e = events(&run(&p, 30));
        assert_eq!(e[2], (30, Onset, 13));
    }

    #[test]
    fn a_segment_cut_at_the_window_is_timed_to_its_arrival() {
        // the gate open on a segment 29 ticks old, window 30: this tick cuts it
        let gate = Gate::Open { age: 29 };
        let settled = Sight {
            cut_ago: 1,
            quiet_ago: 18,
            ..moving(0)
        };
        let mut g = gate;
        let (_, event) = step_gate(&mut g, settled, 30);
        // the posture is read where the cut is; the segment arrived where its last ticks went quiet
        assert_eq!(event, Some((AttentionEvent::Posture, 1)));
        assert_eq!(arrival(gate, &settled, 30, 1), Some(18));
        // no earlier than MIN_SEGMENT_TICKS into the segment
        let all_quiet = Sight {
            quiet_ago: 30,
            ..settled
        };
        assert_eq!(
            arrival(gate, &all_quiet, 30, 1),
            Some(30 - MIN_SEGMENT_TICKS)
        );
        // a movement going on to the cut arrives there, and so does one whose last ticks are quiet
        // for less than ARRIVAL_HOLD_TICKS (a steady movement's last ticks, the test blind to them)
        let going = Sight {
            quiet_ago: 0,
            ..settled
        };
        assert_eq!(arrival(gate, &going, 30, 1), Some(1));
        let blind = Sight {
            quiet_ago: ARRIVAL_HOLD_TICKS,
            ..settled
        };
        assert_eq!(arrival(gate, &blind, 30, 1), Some(1));
        // a bend, or a segment younger than the window, is no cut: it arrives where it ends
        let bending = Sight {
            bend: Some(5),
            ..settled
        };
        assert_eq!(arrival(gate, &bending, 30, 5), None);
        assert_eq!(arrival(Gate::Open { age: 20 }, &settled, 30, 1), None);
        assert_eq!(
            arrival(Gate::Following { since: 29 }, &settled, 30, 1),
            None
        );
    }
}
