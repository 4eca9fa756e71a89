//! Scripted scenes nobody tuned for: 3 to 8 steps over any DOF — single small moves of fingers, thumbs,
//! wrists, ankles and the waist included — 0.5 to 3 s apart, ending anywhere (not only at rest), each
//! observed three times with 0, 3 or 10 mm of observation noise (10 mm only for scenes that move segments
//! of 10 cm or more: on a 2 cm phalanx 10 mm is tens of degrees of noise per tick). Every scene must be
//! learned and reproduced to every criterion, and attention must see no movement start where the script
//! moves nothing (no false onsets).
//!
//! `MIMESIS_GENERATED=N` runs N seeds per noise level instead of the default (and prints each failure);
//! `MIMESIS_GENERATED_ONSETS=1` also prints every movement start attention saw while observing, and
//! each seed's step ticks;
//! `MIMESIS_GENERATED_WATCH=<dof>` prints that DOF's movement test at every observed tick;
//! `MIMESIS_GENERATED_UNITS=1` prints the cerebellar units learned (moment, sightings, replayed or not,
//! the posture each leads to and when it is due, the links that fire it) and which unit fires when
//! during the replay;
//! `MIMESIS_GENERATED_SEEDS=a,b` runs only those seeds of a sweep (with `MIMESIS_GENERATED` large
//! enough to reach them), asserting nothing;
//! `MIMESIS_GENERATED_OBSERVE=N` observes each scene N times instead of three;
//! `MIMESIS_GENERATED_MEASURES=1` prints each seed's spurious motion, posture, trajectory and timing error.

use std::collections::BTreeMap;

use mimesis::body::skeleton::Skeleton;
use mimesis::experiment::run::{Metrics, build_app, measure, plan_ticks};
use mimesis::plan::PhaseStep;
use mimesis::scene::{DemonstrationSpec, ProgramSpec, Scene, StepSpec};

/// A small deterministic generator (xorshift).
struct Rng(u64);

impl Rng {
    fn new(seed: u64) -> Rng {
        Rng(seed
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .wrapping_add(0x1234_5678))
    }
    fn unit(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn pick<'a, T>(&mut self, v: &'a [T]) -> &'a T {
        &v[((self.unit() * v.len() as f64) as usize).min(v.len() - 1)]
    }
}

/// The segment a DOF moves is shorter than 10 cm (fingers, thumbs, the hand).
fn short(sk: &Skeleton, dof: usize) -> bool {
    sk.segments[sk.dofs[dof].segment].length < 0.1
}

/// DOF of the extremities and the trunk that a "small move" picks.
fn distal_or_axial(sk: &Skeleton, allow_short: bool) -> Vec<usize> {
    (0..sk.dof_count())
        .filter(|&d| {
            let n = &sk.dofs[d].name;
            let part = [
                "_index_", "_middle_", "_ring_", "_little_", "_thumb_", "_wrist.", "_ankle.",
                "waist.",
            ]
            .iter()
            .any(|p| n.contains(p));
            part && (allow_short || !short(sk, d))
        })
        .collect()
}

/// A scene of `seed`: see the module doc. With `allow_short` false, no segment shorter than 10 cm moves.
pub fn generated_scene(sk: &Skeleton, seed: u64, allow_short: bool) -> Scene {
    program_scene(seed, generated_steps(sk, seed, allow_short))
}

/// [`generated_scene`]'s steps, each 0.5–0.6 s after the one before it half the time (else 0.5–3 s):
/// the uniform gaps of [`generated_scene`] put one step in 25 within 0.6 s of the last, which left a
/// weakness unseen (README: What the misses are) — a step half a second after a large one, while the
/// demonstrator's body still settles into it.
pub fn short_gaps_scene(sk: &Skeleton, seed: u64, allow_short: bool) -> Scene {
    let mut steps = generated_steps(sk, seed, allow_short);
    let mut rng = Rng::new(seed ^ 0x0606);
    let mut at = 0.5;
    for step in &mut steps {
        step.at = (at * 100.0f64).round() / 100.0;
        at += if rng.unit() < 0.5 {
            0.5 + 0.1 * rng.unit()
        } else {
            0.5 + 2.5 * rng.unit()
        };
    }
    program_scene(seed, steps)
}

/// The steps of [`generated_scene`].
fn generated_steps(sk: &Skeleton, seed: u64, allow_short: bool) -> Vec<StepSpec> {
    let mut rng = Rng::new(seed);
    let candidates: Vec<usize> = (0..sk.dof_count())
        .filter(|&d| allow_short || !short(sk, d))
        .collect();
    let small = distal_or_axial(sk, allow_short);
    let n_steps = 3 + (rng.unit() * 6.0) as usize;
    let mut posture = vec![0.0f64; sk.dof_count()];
    let mut at = 0.5;
    let mut steps = Vec::new();
    for _ in 0..n_steps {
        let mut targets = BTreeMap::new();
        if rng.unit() < 0.35 {
            // one small move of a distal or axial DOF: 15° to 25°, within its range
            let d = *rng.pick(&small);
            let dof = &sk.dofs[d];
            let size = (15.0 + 10.0 * rng.unit()).to_radians();
            let up = posture[d] + size <= dof.max * 0.95;
            let down = posture[d] - size >= dof.min * 0.95;
            let sign = match (up, down) {
                (true, true) if rng.unit() < 0.5 => 1.0,
                (true, true) => -1.0,
                (true, false) => 1.0,
                _ => -1.0,
            };
            let v = (posture[d] + sign * size).clamp(dof.min, dof.max);
            targets.insert(dof.name.clone(), v.to_degrees().round());
        }
        while !targets.values().zip(targets.keys()).any(|(v, n)| {
            (v.to_radians() - posture[sk.dof_index(n).unwrap()]).abs() >= 10f64.to_radians()
        }) {
            targets.clear();
            for _ in 0..1 + (rng.unit() * 4.0) as usize {
                let d = *rng.pick(&candidates);
                let dof = &sk.dofs[d];
                let v = if rng.unit() < 0.2 {
                    0.0
                } else {
                    0.8 * (dof.min + (dof.max - dof.min) * rng.unit())
                };
                targets.insert(dof.name.clone(), v.to_degrees().round());
            }
        }
        for (n, v) in &targets {
            posture[sk.dof_index(n).unwrap()] = v.to_radians();
        }
        next_step(&mut steps, &mut at, targets, &mut rng);
    }
    steps
}

/// Step `steps.len()` at `at` (rounded to the 10 ms tick), and the next one 0.5 to 3 s later.
fn next_step(
    steps: &mut Vec<StepSpec>,
    at: &mut f64,
    targets: BTreeMap<String, f64>,
    rng: &mut Rng,
) {
    steps.push(StepSpec {
        at: (*at * 100.0f64).round() / 100.0,
        label: format!("step {}", steps.len()),
        targets,
        primitives: vec![],
    });
    *at += 0.5 + 2.5 * rng.unit();
}

/// Repetitions a generated scene is observed: three, or `MIMESIS_GENERATED_OBSERVE`.
fn observed_repetitions() -> u32 {
    std::env::var("MIMESIS_GENERATED_OBSERVE")
        .ok()
        .and_then(|v| v.parse().ok())
        .filter(|&n| n >= 1)
        .unwrap_or(3)
}

/// The scene of `seed` observing `steps` three times (or [`observed_repetitions`]), then
/// reproducing them.
fn program_scene(seed: u64, steps: Vec<StepSpec>) -> Scene {
    let last = steps.last().unwrap().at;
    Scene {
        format_version: 1,
        name: format!("generated {seed}"),
        description: String::new(),
        seed,
        parameters: BTreeMap::new(),
        demonstration: Some(DemonstrationSpec::Program(ProgramSpec {
            repetition_seconds: Some(((last + 1.5) * 100.0f64).round() / 100.0),
            steps,
        })),
        demonstrations: Default::default(),
        phases: vec![
            PhaseStep::observe(observed_repetitions()),
            PhaseStep::Rest { seconds: 1.0 },
            PhaseStep::reproduce(1),
        ],
    }
}

/// Small steps of the large joints: 3 to 8 steps, each turning one or two DOF of segments of 10 cm or
/// more by 3° to 8° (within their ranges; two different DOF), 0.5 to 3 s apart. A 5° step of an elbow changes its motor
/// neurons by 0.01, where the measures once drew the line between a step and none.
pub fn small_steps_scene(sk: &Skeleton, seed: u64) -> Scene {
    let mut rng = Rng::new(seed ^ 0x5A11);
    let candidates: Vec<usize> = (0..sk.dof_count()).filter(|&d| !short(sk, d)).collect();
    let mut posture = vec![0.0f64; sk.dof_count()];
    let (mut at, mut steps) = (0.5, Vec::new());
    for _ in 0..3 + (rng.unit() * 6.0) as usize {
        let mut targets = BTreeMap::new();
        for _ in 0..1 + (rng.unit() * 2.0) as usize {
            let d = *rng.pick(&candidates);
            let dof = &sk.dofs[d];
            if targets.contains_key(&dof.name) {
                continue;
            }
            let size = (3.0 + 5.0 * rng.unit()).round().to_radians();
            let sign = if posture[d] + size <= dof.max
                && (rng.unit() < 0.5 || posture[d] - size < dof.min)
            {
                1.0
            } else {
                -1.0
            };
            let v = (posture[d] + sign * size).to_degrees().round();
            targets.insert(dof.name.clone(), v);
            posture[d] = v.to_radians();
        }
        next_step(&mut steps, &mut at, targets, &mut rng);
    }
    program_scene(seed, steps)
}

/// A run's measures, and the moments (ticks into the repetition) attention dated the start of each
/// movement it saw while watching (onsets from a closed gate, not continuations of a movement).
/// What a run shows: its measures, the movement starts attention dated while observing (repetition,
/// tick of the repetition), and per (repetition, tick) how fast the imitatee's fastest joint turned
/// (rad per tick, from its true angles).
struct Watched {
    metrics: Metrics,
    starts: Vec<(u32, u64)>,
    speed: BTreeMap<(u32, u64), (f64, usize)>,
}

/// The imitatee's true joint angles, in DOF order.
fn imitatee_angles(world: &mut bevy::prelude::World, sk: &Skeleton) -> Vec<f64> {
    use mimesis::body::{Avatar, Avatars, JointState};
    let avatar = world.resource::<Avatars>().imitatee;
    let segments = world.get::<Avatar>(avatar).unwrap().segments.clone();
    let mut q = vec![0.0; sk.dof_count()];
    for (s, seg) in sk.segments.iter().enumerate() {
        let j = world.get::<JointState>(segments[s]).unwrap();
        for (slot, &d) in seg.dofs.iter().enumerate() {
            q[d] = j.angle[slot];
        }
    }
    q
}

fn run(scene: &Scene, noise: f64) -> Watched {
    use bevy::prelude::*;
    use bevy::time::TimeUpdateStrategy;
    use mimesis::brain::attention::{Attention, AttentionEvent, Gate};
    use mimesis::plan::Drive;
    use mimesis::schedule::SimClock;
    let mut app = build_app(scene, "generated", &[format!("observation_noise={noise}")]).unwrap();
    let total = plan_ticks(&app);
    mimesis::experiment::run::ensure_ready(&mut app);
    app.insert_resource(TimeUpdateStrategy::FixedTimesteps(1));
    let sk = Skeleton::humanoid();
    let mut starts = Vec::new();
    let mut speed = BTreeMap::new();
    let mut last: Option<Vec<f64>> = None;
    let mut was_closed = true;
    let print_replay = std::env::var("MIMESIS_GENERATED_UNITS").is_ok();
    let mut fired = None;
    for _ in 0..total + 10 {
        app.update();
        let world = app.world_mut();
        if world.resource::<Drive>().finished {
            break;
        }
        let mut q = world.query::<&Attention>();
        let Ok(a) = q.single(world) else { continue };
        let (event, started_ago, closed) = (
            a.event,
            a.started_ago,
            matches!(a.gate, Gate::Closed | Gate::Confirming(_)),
        );
        let drive = world.resource::<Drive>();
        let clock = world.resource::<SimClock>();
        let (observing, tick, repetition) = (
            drive.observing(),
            drive.repetition_tick(clock),
            drive.repetition,
        );
        if observing && event == Some(AttentionEvent::Onset) && was_closed {
            let start = tick.saturating_sub(started_ago as u64);
            starts.push((repetition, start));
            if std::env::var("MIMESIS_GENERATED_ONSETS").is_ok() {
                print_onset(world, repetition, start);
            }
        }
        was_closed = closed;
        if print_replay && !observing {
            let mut qc = world.query::<&mimesis::brain::cerebellum::Cerebellum>();
            if let Ok(cb) = qc.single(world) {
                let now = cb.current;
                if now != fired {
                    println!("  replay, tick {tick}: unit {now:?} fires");
                    fired = now;
                }
            }
        }
        if let Ok(name) = std::env::var("MIMESIS_GENERATED_WATCH")
            && observing
        {
            watch(world, &name, repetition, tick, closed);
        }
        let q = imitatee_angles(world, &sk);
        if observing && let Some(before) = &last {
            let fastest = (0..q.len())
                .map(|d| ((q[d] - before[d]).abs(), d))
                .fold((0.0, 0), |a, b| if b.0 > a.0 { b } else { a });
            speed.insert((repetition, tick), fastest);
        }
        last = Some(q);
    }
    if print_replay {
        print_units(app.world_mut());
    }
    Watched {
        metrics: measure(&mut app, &scene.name, scene.seed).0,
        starts,
        speed,
    }
}

/// For `MIMESIS_GENERATED_ONSETS`: a movement start attention saw, with the DOF that moved most, its
/// noise and what is seen of it.
fn print_onset(world: &mut bevy::prelude::World, repetition: u32, start: u64) {
    use mimesis::brain::attention::SIGMAS;
    use mimesis::brain::temporal_cortex::TemporalCortex;
    use mimesis::params::Params;
    use mimesis::schedule::TICK_SECONDS;
    let floor = world.resource::<Params>().attention_threshold * TICK_SECONDS;
    let mut q = world.query::<&TemporalCortex>();
    let Ok(tc) = q.single(world) else { return };
    let c = &tc.constancy;
    let (strength, d, after) = c.motion(&tc.filtered, SIGMAS, floor);
    println!(
        "  repetition {repetition}, tick {start}: {} moves ({strength:.2} of the bound, started \
         {after} of {} ticks ago; noise {:.2}°, seen at {:.1}°)",
        Skeleton::humanoid().dofs[d].name,
        c.judged_len(d),
        c.jitter[d].to_degrees(),
        c.seen[d].to_degrees()
    );
}

/// For `MIMESIS_GENERATED_UNITS`: every cerebellar unit learned — its moment, in how many repetitions
/// it was seen, whether it is replayed — and the posture its strongest link leads to (the DOF away
/// from neutral, in degrees, with that link's weight and how many units lead to the same node).
fn print_units(world: &mut bevy::prelude::World) {
    use mimesis::brain::cerebellum::Cerebellum;
    use mimesis::brain::premotor::Premotor;
    use mimesis::params::Params;
    let (theta, decay) = {
        let p = world.resource::<Params>();
        (p.theta, p.cerebellum_decay)
    };
    let sk = Skeleton::humanoid();
    let mut qc = world.query::<&Cerebellum>();
    let Ok(cb) = qc.single(world) else { return };
    let cb = cb.clone();
    let links: Vec<(usize, usize, mimesis::drama::kernel::Link)> = {
        let mut qn = world
            .query_filtered::<&mimesis::drama::DramaNetwork, bevy::prelude::With<Cerebellum>>();
        qn.single(world).map_or(Vec::new(), |n| {
            (0..n.connections.units())
                .flat_map(|v| {
                    n.connections
                        .incoming(v)
                        .iter()
                        .map(move |l| (l.from, v, *l))
                })
                .collect()
        })
    };
    let mut qp = world.query::<&Premotor>();
    let Ok(pm) = qp.single(world) else { return };
    let mut units: Vec<usize> = (0..cb.moment.len()).collect();
    units.sort_by(|&a, &b| cb.moment[a].total_cmp(&cb.moment[b]));
    for u in units {
        let best = cb
            .leads_to(u)
            .and_then(|n| cb.pm.up.get(u, n).map(|l| (n, l.weight, l.tau)));
        let posture = best.map_or(String::new(), |(n, w, tau)| {
            let dofs: Vec<String> = (0..sk.dof_count())
                .filter_map(|d| {
                    let f = pm.m1.up.get(2 * d, n).map_or(0.0, |l| l.tau);
                    let e = pm.m1.up.get(2 * d + 1, n).map_or(0.0, |l| l.tau);
                    let deg = (f - e) * 180.0;
                    (deg.abs() >= 3.0).then(|| format!("{} {deg:.0}", sk.dofs[d].name))
                })
                .collect();
            format!(
                "node {n} (link {w:.2}, due in {:.0} ticks, {} units lead there): {}",
                tau.ln() / decay.ln(),
                cb.pm.up.incoming(n).len(),
                dofs.join(", ")
            )
        });
        let links: Vec<String> = links
            .iter()
            .filter(|(_, to, _)| *to == u)
            .map(
                |(from, _, l): &(usize, usize, mimesis::drama::kernel::Link)| {
                    format!(
                        "{from} (w {:.2}, {:.1} ticks)",
                        l.weight,
                        l.tau.ln() / decay.ln()
                    )
                },
            )
            .collect();
        println!(
            "  unit {u}: at {:.2} s, seen {}, replayed {}; from [{}]; {posture}",
            cb.moment[u] / 100.0,
            cb.seen[u],
            cb.consolidated(u, theta),
            links.join(", ")
        );
    }
}

/// For `MIMESIS_GENERATED_WATCH=<dof>`: every observed tick, that DOF's movement test (its strength
/// against the bound and dated start), what is seen of it, its noise per tick and whether it is
/// attended at all, beside the strongest DOF's.
fn watch(world: &mut bevy::prelude::World, name: &str, repetition: u32, tick: u64, closed: bool) {
    use mimesis::brain::attention::SIGMAS;
    use mimesis::brain::temporal_cortex::TemporalCortex;
    use mimesis::params::Params;
    use mimesis::schedule::TICK_SECONDS;
    let floor = world.resource::<Params>().attention_threshold * TICK_SECONDS;
    let sk = Skeleton::humanoid();
    let Some(d) = sk.dof_index(name) else {
        panic!("MIMESIS_GENERATED_WATCH: no DOF {name}")
    };
    let truth = imitatee_angles(world, &sk)[d];
    let mut q = world.query::<&TemporalCortex>();
    let Ok(tc) = q.single(world) else { return };
    let (c, f) = (&tc.constancy, &tc.filtered);
    let (strength, after) = c.dof_motion(d, f, SIGMAS, floor, &mut Default::default());
    let (best, best_dof, _) = c.motion(f, SIGMAS, floor);
    let (seen, perceived) = (c.seen[d], tc.perceived[d]);
    println!(
        "  repetition {repetition}, tick {tick}: {name} {strength:.3} of the bound, started {after} \
         ticks ago, seen at {:.1}° (recovered {:.1}°, truth {:.2}°), noise {:.2}° a tick, attended \
         {}; gate closed {closed}; strongest {} at {best:.3}",
        seen.to_degrees(),
        perceived.to_degrees(),
        truth.to_degrees(),
        (f.mean[1] * c.jitter[d]).to_degrees(),
        c.resolved(d, f),
        sk.dofs[best_dof].name,
    );
}

/// For each scripted step, in how many observed repetitions attention saw a movement start at it
/// (as [`miss`] matches starts to steps: at most 0.1 s early or 0.4 s late).
fn seen_per_step(w: &Watched, at: &[u64]) -> Vec<usize> {
    at.iter()
        .map(|&a| {
            let mut reps: Vec<u32> = w
                .starts
                .iter()
                .filter(|&&(_, t)| t + 10 >= a && t <= a + 40)
                .map(|&(r, _)| r)
                .collect();
            reps.dedup();
            reps.len()
        })
        .collect()
}

/// Why a run misses the bar (None: it meets it). `at`: the script's step times (ticks).
fn miss(w: &Watched, floor: f64, at: &[u64]) -> Option<String> {
    let (m, sk) = (&w.metrics, Skeleton::humanoid());
    let failed: Vec<String> = m
        .criteria
        .iter()
        .filter(|c| !c.met)
        .map(|c| format!("{} {:?} ({})", c.name, c.value, c.bound))
        .collect();
    if !failed.is_empty() {
        return Some(failed.join(", "));
    }
    if m.steps_demonstrated != at.len() {
        return Some(format!(
            "{} of {} steps seen in the motor pattern",
            m.steps_demonstrated,
            at.len()
        ));
    }
    // a movement starts where the script moves something: at a step, dated at most 0.1 s early
    // (noise) or 0.4 s late (a small move seen late)
    let false_starts: Vec<String> = w
        .starts
        .iter()
        .copied()
        .filter(|&(_, t)| !at.iter().any(|&a| t + 10 >= a && t <= a + 40))
        .map(|(r, t)| {
            let (v, d) = (t.saturating_sub(10)..=t + 10)
                .filter_map(|k| w.speed.get(&(r, k)).copied())
                .fold((0.0, 0), |a, b| if b.0 > a.0 { b } else { a });
            format!(
                "{t} (repetition {r}: fastest within 0.1 s {} at {:.2}°/s, {})",
                sk.dofs[d].name,
                (v / 0.01).to_degrees(),
                if v > floor { "moving" } else { "still" }
            )
        })
        .collect();
    if !false_starts.is_empty() {
        return Some(format!(
            "movements seen where nothing moves, at ticks {false_starts:?}"
        ));
    }
    None
}

/// The most a sweep's scenes may move, on average, the joints they do not move (`spurious_motion_deg`,
/// whose criterion for one scene is 3°): over twelve blocks of 72 seeds 0.22–0.30° at 3 mm and
/// 0.28–0.35° at 10 mm, 0.17° and 0.05° without noise; 0.38–0.48° and 0.54–0.70° before a trial's
/// first posture put a still joint at neutral within its noise (README: The first posture), where
/// the first short mean's error was learned into every posture and replayed (with that undone, the
/// first 72 seeds give 0.45° and 0.59°, and both noisy sweeps fail here).
const MEAN_SPURIOUS_DEG: f64 = 0.4;

/// Run `default_count` seeds (or `MIMESIS_GENERATED`); at least `least` of every `default_count` must
/// meet the bar, and their joints not moved by the scene must stay within [`MEAN_SPURIOUS_DEG`].
fn sweep(noise: f64, allow_short: bool, first_seed: u64, default_count: u64, least: usize) {
    sweep_of(
        |sk, seed| generated_scene(sk, seed, allow_short),
        noise,
        first_seed,
        default_count,
        least,
    )
}

/// [`sweep`] over the scenes `scene` makes.
fn sweep_of(
    scene: impl Fn(&Skeleton, u64) -> Scene,
    noise: f64,
    first_seed: u64,
    default_count: u64,
    least: usize,
) {
    let count = std::env::var("MIMESIS_GENERATED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default_count);
    let sk = Skeleton::humanoid();
    let mut failures = Vec::new();
    let mut spurious = Vec::new();
    // `MIMESIS_GENERATED_SEEDS=6039,6044`: only these seeds of this sweep (to look at one closely)
    let only: Option<Vec<u64>> = std::env::var("MIMESIS_GENERATED_SEEDS")
        .ok()
        .map(|v| v.split(',').filter_map(|s| s.trim().parse().ok()).collect());
    for seed in first_seed..first_seed + count {
        if only.as_ref().is_some_and(|o| !o.contains(&seed)) {
            continue;
        }
        let scene = scene(&sk, seed);
        let Some(DemonstrationSpec::Program(p)) = &scene.demonstration else {
            unreachable!()
        };
        if let Ok(dir) = std::env::var("MIMESIS_GENERATED_DIR") {
            let text = ron::ser::to_string_pretty(&scene, Default::default()).unwrap();
            std::fs::write(format!("{dir}/gen_{seed}.ron"), text).unwrap();
        }
        let watched = run(&scene, noise);
        let at: Vec<u64> = p
            .steps
            .iter()
            .map(|s| (s.at * 100.0).round() as u64)
            .collect();
        // the movement floor attention judges by (rad per tick)
        let floor = mimesis::params::Params::default().attention_threshold * 0.01;
        if std::env::var("MIMESIS_GENERATED_ONSETS").is_ok() {
            println!("  seed {seed}: steps at ticks {at:?}");
        }
        if std::env::var("MIMESIS_GENERATED_MEASURES").is_ok() {
            let m = &watched.metrics;
            println!(
                "  measures {seed}: spurious {:.2}°, posture {:.2}°, trajectory {:.2}°, timing {:.3}",
                m.spurious_motion_deg,
                m.posture_rmse_deg.unwrap_or(f64::NAN),
                m.trajectory_rmse_deg.unwrap_or(f64::NAN),
                m.onset_timing_error.unwrap_or(f64::NAN),
            );
        }
        spurious.push(watched.metrics.spurious_motion_deg);
        if let Some(why) = miss(&watched, floor, &at) {
            println!(
                "noise {noise}: seed {seed}: {why}\n  repetitions in which attention saw each step start: {:?}\n  {}",
                seen_per_step(&watched, &at),
                ron::to_string(&scene.demonstration).unwrap()
            );
            failures.push(seed);
        }
    }
    if only.is_some() {
        println!("noise {noise}: seeds {only:?}, failed {failures:?}");
        return;
    }
    let met = count as usize - failures.len();
    let mean_spurious = spurious.iter().sum::<f64>() / spurious.len().max(1) as f64;
    println!(
        "noise {noise}: {met} of {count} met the bar; spurious motion {mean_spurious:.2}° on average"
    );
    assert!(
        mean_spurious <= MEAN_SPURIOUS_DEG,
        "noise {noise}: joints the scenes do not move moved {mean_spurious:.2}° on average (at most {MEAN_SPURIOUS_DEG}°)"
    );
    assert!(
        met * default_count as usize >= least * count as usize,
        "noise {noise}: {met} of {count} met the bar (at least {least} of {default_count} must); failed seeds {failures:?}"
    );
}

#[test]
fn generated_scenes_are_imitated_without_noise() {
    sweep(0.0, true, 5000, 24, 24);
}

// Steps half a second apart (README: What the misses are): [`short_gaps_scene`] draws half the gaps
// from 0.5–0.6 s. Measured on 2026-12-25: without noise 48 of 48; with 3 mm of noise 64 of 72 and with
// 10 mm (segments of 10 cm or more) 65 of 72, where the uniform gaps of [`generated_scene`] give 71
// and 72 of 72. The misses are mostly a step lost in the replay (order below 1): the step half a
// second after a large one, whose settle the imitator replays as ramps up to it, so that its motor
// neurons never fall quiet before it. The noisy floors leave 2 seeds of slack; a mend should raise them.
#[test]
fn steps_half_a_second_apart_are_imitated_without_noise() {
    sweep_of(
        |sk, seed| short_gaps_scene(sk, seed, true),
        0.0,
        9000,
        48,
        48,
    );
}

#[test]
fn steps_half_a_second_apart_are_imitated_with_3_mm_of_noise() {
    sweep_of(
        |sk, seed| short_gaps_scene(sk, seed, true),
        0.003,
        9100,
        72,
        62,
    );
}

#[test]
fn steps_half_a_second_apart_of_long_segments_are_imitated_with_10_mm_of_noise() {
    sweep_of(
        |sk, seed| short_gaps_scene(sk, seed, false),
        0.01,
        9200,
        72,
        63,
    );
}

// Measured on 96 seeds (8000–8095): 92 meet the bar. The four misses are a step of 3° or 4° (an ankle)
// that PM takes for the posture before it, so the step is replayed as none. Three go from −1.3° (the
// foot's sag) to 1.7°, inside M1's firing threshold (about 1.8°) on both sides of 0 (README: Small steps
// of the large joints).
// Not mended: taking a posture 2° away from the one a movement started from as a new one (or PM's
// tolerance down to 1.5°) also split a large step's settle from it, and its replay as a slow creep ran
// into the next step (70 instead of 72 of the first 72 generated scenes without noise).
#[test]
fn small_steps_of_the_large_joints_are_imitated_without_noise() {
    sweep_of(small_steps_scene, 0.0, 8000, 48, 46);
}

// With noise the bar is not met on every scene yet (README: Imitation of generated scenes): these
// hold the measured rate as a floor, so a change that loses ground fails. They run 72 seeds, not
// 24: which seeds of a block fail depends on the noise drawn, so a block of 24 at one rate ranges
// widely (at 3 mm, the nine blocks of 216 seeds gave 16 to 21), and a floor on 24 seeds either lets
// a real loss through or fails on a reshuffle of the same rate. Measured on the first 72 seeds: 71
// at 3 mm, 72 at 10 mm (over 216 seeds 211 and 215, and over 864 835 and 848, since a joint seen late
// is dated to the step it started with; 210 and 215, and 830 and 843, since a trial's first posture is
// at neutral within its noise; 209 and 214 before; 208 and 214, and 208 and 208 of 216 others, since a segment
// cut at the window is timed to its arrival; 69 and 70, 204 and 212, 207 and 206, since a bend in a
// pooled repetition is judged against one repetition's noise; 69 and 71, 207 and 212, 201 and 202,
// since each repetition is seen pooled with the previous ones; 63 and 71, 189 and 208, since a movement seen late is cut a window after
// its start and a step dated apart in two repetitions is replayed once; 61 and 71, 181 and 209, since
// a step seen in one repetition only is replayed when apart and to a posture of its own; 58 and 70,
// 172 and 206, since the wand markers; 179 and 171 before, with 60 and 61 of the first 72; 60 and 60
// before a replayed chain only moved forward; 57 and 51 before a joint was attended up to 17° of
// noise a tick; 54 and 50 before a movement had to last 6 ticks to open the gate; 51 and 46 before
// each joint's noise estimate was floored at the median of every joint's; 37 and 34 before a joint a
// posture did not take was dated to its own start). The floors leave 2 seeds of slack. The misses are mostly a small step of a
// distal phalanx at the limit of its noise (lost, or its start dated early), then replays out of
// order.

#[test]
fn generated_scenes_are_imitated_with_3_mm_of_noise() {
    sweep(0.003, true, 6000, 72, 69);
}

#[test]
fn generated_scenes_of_long_segments_are_imitated_with_10_mm_of_noise() {
    sweep(0.01, false, 7000, 72, 70);
}

/// [`generated_scene`] observed twice instead of three times.
fn observed_twice(sk: &Skeleton, seed: u64, allow_short: bool) -> Scene {
    let mut scene = generated_scene(sk, seed, allow_short);
    scene.phases[0] = PhaseStep::observe(2);
    scene
}

// Fewer demonstrations (README: How many demonstrations): observed twice, the first 72 seeds give 67
// at 3 mm and 71 at 10 mm (66 and 71 before a trial's first posture was at neutral within its noise; 67
// and 69 before a unit seen once of two repetitions needed what a step
// seen once needs; over 144 seeds 134 → 136 and 139 → 142); the misses are mostly a phalanx's small
// step seen in neither repetition. Two seeds of slack.
#[test]
fn generated_scenes_observed_twice_are_imitated_with_3_mm_of_noise() {
    sweep_of(
        |sk, seed| observed_twice(sk, seed, true),
        0.003,
        6000,
        72,
        64,
    );
}

#[test]
fn generated_scenes_of_long_segments_observed_twice_are_imitated_with_10_mm_of_noise() {
    sweep_of(
        |sk, seed| observed_twice(sk, seed, false),
        0.01,
        7000,
        72,
        69,
    );
}
