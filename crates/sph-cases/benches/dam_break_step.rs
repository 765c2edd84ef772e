//! One full time step of the DualSPHysics-style 2D dam break (cases/bench_dam_break_2d.ron,
//! about 24,000 particles at dp = 0.01 m) and of the 3D one (cases/bench_dam_break_3d.ron,
//! about 34,000 particles at dp = 0.02 m), each after 50 warm-up steps so the flow has started.
//!
//! `cargo bench -p sph-cases --bench dam_break_step`

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use sph_cases::{build, case::Case};
use std::path::Path;

fn bench(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/bench_dam_break_2d.ron");
    let case = Case::from_file(&path).expect("bench case");
    let (mut solver, info) = build::solver::<2>(&case).expect("build");
    for _ in 0..50 {
        solver.step().expect("warm-up step");
    }
    let mut group = c.benchmark_group("dam_break_2d");
    group.sample_size(30);
    group.throughput(Throughput::Elements((info.fluid + info.boundary) as u64));
    group.bench_function("verlet_step_dp_0.01", |b| b.iter(|| solver.step().expect("step")));
    group.finish();

    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/bench_dam_break_3d.ron");
    let case = Case::from_file(&path).expect("bench case");
    let (mut solver, info) = build::solver::<3>(&case).expect("build");
    for _ in 0..50 {
        solver.step().expect("warm-up step");
    }
    let mut group = c.benchmark_group("dam_break_3d");
    group.sample_size(20);
    group.throughput(Throughput::Elements((info.fluid + info.boundary) as u64));
    group.bench_function("verlet_step_dp_0.02", |b| b.iter(|| solver.step().expect("step")));
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
