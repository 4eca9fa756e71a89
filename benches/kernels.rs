//! Criterion benchmarks of the pure kernels: one DRAMA retrieval step (N units, ~10 learned connections
//! per unit) and one 10 ms body tick (65 DOF, gravity and ten 1 ms substeps).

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
            );
            black_box(&q);
        })
    });
}

criterion_group!(benches, drama_retrieval, body_substep);
criterion_main!(benches);
