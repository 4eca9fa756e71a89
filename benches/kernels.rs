//! Criterion benchmarks of the pure kernels: one DRAMA retrieval step (N units, ~10 learned connections
//! per unit), one 10 ms body tick (65 DOF, gravity and ten 1 ms substeps), and loading each shipped
//! clip as its scene plays it (read, map, retarget, resample to 10 ms ticks, moves from and to rest);
//! and whole ticks of two shipped scenes (`tick/whole_plan`, per tick).

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;

use mimesis::body::kinematics::Placement;
use mimesis::body::muscles::{self, BodyScratch, DofScale, MuscleParams};
use mimesis::body::skeleton::Skeleton;
use mimesis::drama::kernel::{Connections, DramaParams, retrieve};

/// A network of `n` units where every unit has `per_unit` incoming links from pseudo-random sources,
/// and an activity vector where about half the links fall inside their temporal window.
fn network(n: usize, per_unit: usize) -> (Connections, Vec<f64>) {
    let mut c = Connections::new(n);
    let mut state = 0x9E3779B97F4A7C15u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    for to in 0..n {
        for _ in 0..per_unit {
            let from = (next() % n as u64) as usize;
            if from != to {
                c.set(from, to, 0.5, 1.0 + (next() % 4) as f64);
            }
        }
    }
    let y: Vec<f64> = (0..n)
        .map(|_| if next() % 2 == 0 { 0.5 } else { 0.2 })
        .collect();
    (c, y)
}

fn drama_retrieval(cr: &mut Criterion) {
    let mut group = cr.benchmark_group("drama_retrieval_step");
    for n in [100usize, 1_000, 10_000] {
        let (conn, previous) = network(n, 10);
        let input = vec![0.0; n];
        let mut next = vec![0.0; n];
        let params = DramaParams::default();
        group.throughput(Throughput::Elements(conn.count() as u64));
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                retrieve(
                    &conn,
                    black_box(&previous),
                    &input,
                    |_| params.decay,
                    &params,
                    &mut next,
                );
                black_box(&next);
            })
        });
    }
    group.finish();
    // At a fixed N, the cost per connection stays constant as connections grow.
    let mut group = cr.benchmark_group("drama_retrieval_step_10000_units");
    for per_unit in [5usize, 10, 20] {
        let (conn, previous) = network(10_000, per_unit);
        let input = vec![0.0; 10_000];
        let mut next = vec![0.0; 10_000];
        let params = DramaParams::default();
        group.throughput(Throughput::Elements(conn.count() as u64));
        group.bench_with_input(
            BenchmarkId::new("links_per_unit", per_unit),
            &per_unit,
            |b, _| {
                b.iter(|| {
                    retrieve(
                        &conn,
                        black_box(&previous),
                        &input,
                        |_| params.decay,
                        &params,
                        &mut next,
                    );
                    black_box(&next);
                })
            },
        );
    }
    group.finish();
}

fn body_substep(cr: &mut Criterion) {
    let skeleton = Skeleton::humanoid();
    let scales = DofScale::for_skeleton(&skeleton);
    let p = MuscleParams::default();
    let drives: Vec<_> = (0..65)
        .map(|d| muscles::drive(&scales[d], &p, 0.4, 0.2))
        .collect();
    let mut q = vec![0.1; 65];
    let mut w = vec![0.0; 65];
    let mut scratch = BodyScratch::default();
    let placement = Placement::default();
    cr.bench_function("body_tick_65dof_10_substeps", |b| {
        b.iter(|| {
            muscles::step_body(
                &skeleton,
                &scales,
                &p,
                &placement,
                &drives,
                &mut q,
                &mut w,
                0.001,
                10,
                &mut scratch,
                None,
            );
            black_box(&q);
        })
    });
}

/// Every shipped scene that plays a recording: read the file and compile the demonstration, as
/// `mimesis check` and `run` do (uncached).
fn load_clips(cr: &mut Criterion) {
    use mimesis::demonstration::{Demonstration, recording};
    use mimesis::scene::{DemonstrationSpec, Scene, resolve_relative};
    let skeleton = Skeleton::humanoid();
    let mut group = cr.benchmark_group("load_clip");
    group.sample_size(10);
    let mut scenes: Vec<_> = ["scenes", "scenes/corpus"]
        .iter()
        .flat_map(|dir| std::fs::read_dir(dir).into_iter().flatten().flatten())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .collect();
    scenes.sort();
    for path in scenes {
        let scene = Scene::load(&path).expect("a shipped scene loads");
        let Some(DemonstrationSpec::Recording(spec)) = &scene.demonstration else {
            continue;
        };
        let file = path.display().to_string();
        let clip = resolve_relative(&spec.path, &file);
        let frames = recording::load(&clip, spec.fps)
            .expect("a shipped clip loads")
            .frames
            .len();
        group.throughput(Throughput::Elements(frames as u64));
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        group.bench_function(BenchmarkId::new("read_and_compile", name), |b| {
            b.iter(|| {
                let r = recording::load(&clip, spec.fps).unwrap();
                black_box(Demonstration::recording(&r, spec, &skeleton).unwrap());
            })
        });
    }
    group.finish();
}

/// Whole ticks: a shipped scene's plan run headless as `mimesis run` runs it (both avatars, both
/// brains, the recorder; outputs not written, the app built outside the timing), reported per tick.
fn whole_ticks(cr: &mut Criterion) {
    use criterion::BatchSize;
    use mimesis::experiment::run::{build_app, ensure_ready, plan_ticks, run_plan};
    use mimesis::scene::Scene;
    let mut group = cr.benchmark_group("tick");
    group.sample_size(10);
    for name in ["sequence1", "jumps"] {
        let file = format!("scenes/{name}.ron");
        let scene = Scene::load(std::path::Path::new(&file)).expect("a shipped scene loads");
        let build = || {
            let mut app = build_app(&scene, &file, &[]).expect("a shipped scene builds");
            ensure_ready(&mut app);
            app
        };
        group.throughput(Throughput::Elements(plan_ticks(&build())));
        group.bench_function(BenchmarkId::new("whole_plan", name), |b| {
            b.iter_batched(
                build,
                |mut app| {
                    run_plan(&mut app, u64::MAX, |_| {});
                    app
                },
                BatchSize::PerIteration,
            )
        });
    }
    group.finish();
}

criterion_group!(
    benches,
    drama_retrieval,
    body_substep,
    load_clips,
    whole_ticks
);
criterion_main!(benches);
