//! One full time step of the DualSPHysics-style 2D dam break (cases/bench_dam_break_2d.ron,
//! about 24,000 particles at dp = 0.01 m) and of the 3D one (cases/bench_dam_break_3d.ron,
//! about 34,000 particles at dp = 0.02 m), each after 50 warm-up steps so the flow has started.
//!
//! `cargo bench -p sph-cases --bench dam_break_step`

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use sph_cases::{build, case::Case};
use std::path::Path;

/// One step of `file` (a case of dimension D), after 50 warm-up steps, as `group/name`.
fn step<const D: usize>(c: &mut Criterion, file: &str, group: &str, name: &str, samples: usize) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases").join(file);
    let case = Case::from_file(&path).expect("bench case");
    let (mut solver, info) = build::solver::<D>(&case).expect("build");
    for _ in 0..50 {
        solver.step().expect("warm-up step");
    }
    let mut group = c.benchmark_group(group);
    group.sample_size(samples);
    group.throughput(Throughput::Elements((info.fluid + info.boundary) as u64));
    group.bench_function(name, |b| b.iter(|| solver.step().expect("step")));
    group.finish();
}

fn bench(c: &mut Criterion) {
    step::<2>(c, "bench_dam_break_2d.ron", "dam_break_2d", "verlet_step_dp_0.01", 30);
    step::<3>(c, "bench_dam_break_3d.ron", "dam_break_3d", "verlet_step_dp_0.02", 20);
}

criterion_group!(benches, bench);
criterion_main!(benches);
