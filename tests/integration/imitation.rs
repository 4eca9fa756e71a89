//! Learning by imitation end to end, headless: the paper's sequences, an untuned scene, random scenes.

use std::collections::BTreeMap;

use bevy::prelude::*;
use mimesis::body::skeleton::Skeleton;
use mimesis::brain::drive::PhaseStep;
use mimesis::experiment::run::{Metrics, build_app, measure, plan_ticks, run_plan};
use mimesis::neural::{Layer, LayerNeurons};
use mimesis::scene::{DemonstrationSpec, ProgramSpec, Scene, StepSpec};

use crate::common::repo;

fn run_scene(scene: &Scene, overrides: &[String]) -> (Metrics, App) {
    let mut app = build_app(scene, "test scene", overrides).expect("scene builds");
    let total = plan_ticks(&app);
    run_plan(&mut app, total + 10, |_| {});
    let (m, _) = measure(&mut app, &scene.name, scene.seed);
    (m, app)
}

fn load(name: &str) -> Scene {
    Scene::load(&repo().join("scenes").join(name)).expect("scene loads")
}

/// The bar of the imitation issue.
fn assert_imitated(m: &Metrics, what: &str) {
    assert_eq!(m.order_correct, 1.0, "{what}: order {m:?}");
    assert_eq!(
        m.steps_reproduced, m.steps_demonstrated,
        "{what}: steps {m:?}"
    );
    assert!(m.steps_demonstrated >= 3, "{what}: {m:?}");
    let timing = m.onset_timing_error.expect("timing measured");
    assert!(timing <= 0.10, "{what}: onset timing error {timing}");
    let posture = m.posture_rmse_deg.expect("posture measured");
    assert!(posture <= 10.0, "{what}: posture RMSE {posture}°");
    assert!(
        m.motor_correlation.unwrap_or(0.0) > 0.9,
        "{what}: motor correlation {:?}",
        m.motor_correlation
    );
}

#[test]
fn sequence_1_is_learned_from_observation_and_reproduced() {
    let (m, _) = run_scene(&load("sequence1.ron"), &[]);
    assert_eq!(m.steps_demonstrated, 5);
    assert_imitated(&m, "sequence 1");
    assert!(m.learned_pm_m1_connections > 0 && m.learned_cerebellum_connections >= 4);
    assert_eq!(m.parameters.epsilon, 0.1);
    assert_eq!(m.parameters.theta, 2.0);
}

#[test]
fn sequence_3_reach_grasp_rotate_release_retract() {
    let (m, _) = run_scene(&load("sequence3.ron"), &[]);
    assert_eq!(m.steps_demonstrated, 5);
    assert_imitated(&m, "sequence 3");
}

#[test]
fn an_untuned_five_step_scene_of_other_joints() {
    let (m, _) = run_scene(&load("five_steps_other_joints.ron"), &[]);
    assert_eq!(m.steps_demonstrated, 5);
    assert_imitated(&m, "five steps of other joints");
}

#[test]
fn recurring_postures_get_their_own_occurrence() {
    // "up, down, up, down, up, rest": three postures, six occurrences
    let (m, _) = run_scene(&load("sequence2_scripted.ron"), &[]);
    assert_eq!(m.steps_demonstrated, 6);
    assert_imitated(&m, "scripted sequence 2");
    // every occurrence has its own units (a movement is learned as segments, so a few per step);
    // a recurring posture reuses its PM node, so there are far fewer learned nodes than units
    assert!(m.cerebellum_units >= 6, "{} units", m.cerebellum_units);
    let learned_nodes = m.pm_nodes - 12;
    assert!(
        learned_nodes >= 3 && (learned_nodes as f64) <= 0.6 * m.cerebellum_units as f64,
        "{learned_nodes} learned PM nodes for {} cerebellar units",
        m.cerebellum_units
    );
}

/// A random program: 3 to 8 steps, 1 to 4 joints each, 0.5 to 3 s apart.
fn random_scene(skeleton: &Skeleton, seed: u64) -> Scene {
    let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15).wrapping_add(777);
    let mut rnd = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let steps_n = 3 + (rnd() * 6.0) as usize;
    let mut at = 0.5;
    let mut posture = vec![0.0f64; skeleton.dof_count()];
    let mut steps = Vec::new();
    for k in 0..steps_n {
        let mut targets = BTreeMap::new();
        while targets.is_empty() {
            for _ in 0..1 + (rnd() * 4.0) as usize {
                let d = (rnd() * skeleton.dof_count() as f64) as usize;
                let dof = &skeleton.dofs[d];
                let v = if rnd() < 0.2 {
                    0.0
                } else {
                    0.8 * (dof.min + (dof.max - dof.min) * rnd())
                };
                targets.insert(dof.name.clone(), v.to_degrees().round());
            }
            let moves = targets.iter().any(|(n, v)| {
                (v.to_radians() - posture[skeleton.dof_index(n).unwrap()]).abs()
                    >= 10f64.to_radians()
            });
            if !moves {
                targets.clear();
            }
        }
        for (n, v) in &targets {
            posture[skeleton.dof_index(n).unwrap()] = v.to_radians();
        }
        steps.push(StepSpec {
            at: (at * 100.0f64).round() / 100.0,
            label: format!("step {k}"),
            targets,
            primitives: vec![],
        });
        at += 0.5 + 2.5 * rnd();
    }
    let last = steps.last().unwrap().at;
    Scene {
        format_version: 1,
        name: format!("random {seed}"),
        description: String::new(),
        seed,
        parameters: BTreeMap::new(),
        demonstration: Some(DemonstrationSpec::Program(ProgramSpec {
            repetition_seconds: Some(last + 1.5),
            steps,
        })),
        demonstrations: Default::default(),
        phases: vec![
            PhaseStep::observe(3),
            PhaseStep::Rest { seconds: 1.0 },
            PhaseStep::reproduce(1),
        ],
    }
}

#[test]
fn random_scenes_of_any_joints_are_imitated() {
    let skeleton = Skeleton::humanoid();
    for seed in [1001, 1002, 1003, 1004] {
        let scene = random_scene(&skeleton, seed);
        let (m, _) = run_scene(&scene, &[]);
        assert_imitated(
            &m,
            &format!("random scene {seed}: {}", ron::to_string(&scene).unwrap()),
        );
    }
}

#[test]
fn every_module_has_its_neurons_as_entities() {
    let (m, mut app) = run_scene(&load("sequence1.ron"), &[]);
    let mut q = app.world_mut().query::<(&Layer, &LayerNeurons)>();
    let sizes: BTreeMap<String, Vec<usize>> =
        q.iter(app.world())
            .fold(BTreeMap::new(), |mut acc, (l, n)| {
                acc.entry(l.name.clone())
                    .or_default()
                    .push(n.entities().len());
                acc
            });
    assert_eq!(sizes["temporal_cortex"], vec![130]);
    assert_eq!(sizes["m1_layer1"], vec![195]);
    assert_eq!(sizes["m1_layer2"], vec![195]);
    assert_eq!(sizes["m1_triggers"], vec![12]);
    assert_eq!(
        sizes["spinal_posture"],
        vec![130, 130],
        "both avatars have a spinal cord"
    );
    assert_eq!(
        sizes["premotor"],
        vec![m.pm_nodes],
        "12 innate nodes and the learned postures"
    );
    assert!(m.pm_nodes >= 12 + 5, "{} PM nodes", m.pm_nodes);
    assert_eq!(sizes["cerebellum"], vec![m.cerebellum_units]);
    assert!(m.cerebellum_units >= 5, "at least one unit per step");
}

#[test]
fn adaptive_windows_keep_the_sequence_a_narrow_epsilon_loses() {
    // The paper's trade-off in the whole model: at the cerebellum's decay (6 % per tick) a fixed
    // window of ε = 0.02 is narrower than a tick, so a delay learned from onsets dated a tick or two
    // apart in different repetitions can fall between ticks and the replay stops; a wide ε = 0.2 keeps
    // the sequence but fires each step early. Adaptive windows, with the same narrow ε, keep it on time.
    // The repetitions' onsets differ by a tick or two under 1 mm of observation noise (without noise
    // they are dated alike since a movement must last 6 ticks to open the gate).
    let scene = load("sequence1.ron");
    let noise = || "observation_noise=0.001".to_string();
    let (narrow, _) = run_scene(&scene, &["epsilon=0.02".into(), noise()]);
    let (wide, _) = run_scene(&scene, &["epsilon=0.2".into(), noise()]);
    let (adaptive, _) = run_scene(
        &scene,
        &["epsilon=0.02".into(), "epsilon_mode=1".into(), noise()],
    );
    assert!(
        narrow.steps_reproduced < 5,
        "narrow fixed window: {narrow:?}"
    );
    assert_imitated(&adaptive, "adaptive windows");
    assert!(
        adaptive.onset_timing_error.unwrap() < wide.onset_timing_error.unwrap(),
        "{adaptive:?} vs {wide:?}"
    );
}

/// The median over DOF of constancy's noise per tick at the last tick of each observed repetition.
fn noise_at_each_repetitions_end(scene: &Scene) -> Vec<f64> {
    use bevy::time::TimeUpdateStrategy;
    use mimesis::brain::temporal_cortex::TemporalCortex;
    use mimesis::plan::Drive;
    use mimesis::schedule::SimClock;
    let mut app = build_app(scene, "test scene", &["observation_noise=0.003".into()]).unwrap();
    mimesis::experiment::run::ensure_ready(&mut app);
    app.insert_resource(TimeUpdateStrategy::FixedTimesteps(1));
    let mut ends = Vec::new();
    for _ in 0..plan_ticks(&app) {
        app.update();
        let world = app.world_mut();
        let drive = world.resource::<Drive>();
        let last =
            drive.repetition_tick(world.resource::<SimClock>()) + 1 == drive.repetition_ticks;
        if !(drive.observing() && last) {
            continue;
        }
        let mut q = world.query::<&TemporalCortex>();
        let tc = q.single(world).unwrap();
        let mut jitter: Vec<f64> = tc.constancy.jitter.clone();
        jitter.sort_by(f64::total_cmp);
        ends.push(jitter[jitter.len() / 2]);
    }
    ends
}

#[test]
fn later_repetitions_are_seen_through_less_noise() {
    // Expectation (`brain::expectation`): within one observation each repetition's recovered angles
    // are pooled with the previous repetitions' at the same tick, so the noise constancy measures at
    // the end of the third is about 1/√3 of the first's. The control: the same three repetitions
    // shown as three observations pool nothing, and each ends with the first's noise.
    let mut scene = load("sequence1.ron");
    scene.phases = vec![PhaseStep::observe(3)];
    let pooled = noise_at_each_repetitions_end(&scene);
    scene.phases = vec![PhaseStep::observe(1); 3];
    let apart = noise_at_each_repetitions_end(&scene);
    assert_eq!((pooled.len(), apart.len()), (3, 3), "{pooled:?} {apart:?}");
    let ratio = |v: &[f64], k: usize| v[k] / v[0];
    for k in 1..3 {
        let expected = 1.0 / ((k + 1) as f64).sqrt();
        assert!(
            (ratio(&pooled, k) - expected).abs() < 0.15,
            "repetition {k} of one observation: {pooled:?}"
        );
        assert!(
            (ratio(&apart, k) - 1.0).abs() < 0.15,
            "observation {k} alone: {apart:?}"
        );
    }
}

/// The text of a scene whose program (`steps`, RON step entries) is observed three times, then
/// reproduced once after a second's rest, with noise drawn from `seed`.
fn observed_thrice(name: &str, seed: u64, repetition_seconds: f64, steps: &str) -> String {
    format!(
        r#"(
    format_version: 1,
    name: "{name}",
    description: "",
    seed: {seed},
    parameters: {{}},
    demonstration: Program((
        repetition_seconds: {repetition_seconds},
        steps: [
            {steps}
        ],
    )),
    phases: [Observe(repetitions: 3), Rest(seconds: 1.0), Reproduce(cycles: 1)],
)"#
    )
}

#[test]
fn a_step_that_starts_while_the_last_one_settles_is_reproduced() {
    // The arm's last degrees creep on for tenths of a second after its step (the body's lag); 0.57 s
    // after the arm the waist bows. In 3 mm of noise the creep is cut at the attention window, and timed
    // there the replay ramped the arm through those tenths, so its motor neurons never fell quiet
    // before the bow: the bow was no step of its own. Timed to where the creep sank into the noise
    // (`attention::arrival`), the arm arrives and holds. Before it, 3 of these 8 noise seeds lost the bow.
    let text = |seed: u64| {
        observed_thrice(
            "a step while the last settles",
            seed,
            4.0,
            r#"(at: 0.5, label: "arm up", targets: {"left_shoulder.flexion": 76.0}),
            (at: 1.07, label: "bow", targets: {"waist.flexion": 27.0}),
            (at: 2.6, label: "elbow", targets: {"right_elbow.flexion": 60.0}),"#,
        )
    };
    for seed in 1..=8 {
        let scene = Scene::parse("settle.ron", &text(seed)).expect("the scene parses");
        let (m, _) = run_scene(&scene, &["observation_noise=0.003".into()]);
        assert_imitated(&m, &format!("noise seed {seed}"));
    }
}

#[test]
fn a_step_begun_while_a_small_move_is_seen_late_is_dated_to_its_own_start() {
    // A little finger's −4° beside a wrist's step is seen late, in 3 mm of noise, and keeps the gate
    // following for tenths of a second; the hip starts to turn meanwhile. Dated to the posture before
    // it, the hip's step was replayed as a ramp from there, 0.3 s early. The posture was held by the
    // hip (`attention::posture_held`): its step is dated where it started (generated scene 6440).
    let text = |seed: u64| {
        observed_thrice(
            "a step while a small move is seen late",
            seed,
            4.58,
            r#"(at: 0.5, label: "finger", targets: {"right_middle_3.flexion": 25.0}),
            (at: 2.37, label: "wrist", targets: {"right_little_1.flexion": -4.0, "right_wrist.deviation": -17.0}),
            (at: 3.08, label: "hip", targets: {"left_hip.rotation": 27.0}),"#,
        )
    };
    // a miss in a few noise draws: of 60, the build before missed a criterion in 5, this one in none
    let failed: Vec<u64> = (1..=60)
        .filter(|&seed| {
            let scene = Scene::parse("late.ron", &text(seed)).expect("the scene parses");
            let (m, _) = run_scene(&scene, &["observation_noise=0.003".into()]);
            !m.criteria.iter().all(|c| c.met)
        })
        .collect();
    assert!(failed.len() <= 2, "noise seeds {failed:?} missed the bar");
}
