//! Cell-list build and parallel traversal at SPH density, for about 1e4, 1e5 and 1e6 particles
//! in 2D and 3D.
//!
//! Particles sit on a lattice of spacing dp = 0.01 m jittered by up to ±0.05 dp per axis, with
//! h = 1.3 dp and search radius 2h, and are already sorted by cell (as the solver keeps them):
//! the positions are permuted with `CellList::cell_order` before measuring.
//!
//! * `build`: `CellList::update` on the sorted positions.
//! * `traverse`: for every particle in parallel (rayon), a sum over its neighbours written to a
//!   per-particle output, like a density summation.
//! * `both`: the two together, one solver step's worth of neighbour search.
//!
//! `neighbours_2d_periodic_x` repeats `build` and `traverse` for about 1e5 particles in 2D with x
//! periodic over the lattice's extent (side * dp), the wrapped-stencil branch of the cell list.
//!
//! The throughput is reported in particles; ns/particle = 1e9 / throughput.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode, Throughput};
use rayon::prelude::*;
use sph_core::{Periodicity, Real, Vector};
use sph_neighbours::{CellList, NeighbourSearch};

/// Lattice spacing, m.
const DP: Real = 0.01;

/// SplitMix64: a small deterministic generator for the jitter.
fn splitmix(state: &mut u64) -> Real {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as Real / (1u64 << 53) as Real
}

/// About `target` particles on a jittered lattice of spacing [`DP`] in a cube, sorted by cell
/// for `radius`.
fn sorted_lattice<const D: usize>(target: usize, radius: Real) -> Vec<Vector<D>> {
    sorted_lattice_with(target, radius, Periodicity::none())
}

/// [`sorted_lattice`], sorted by a cell list with `periodicity`.
fn sorted_lattice_with<const D: usize>(
    target: usize,
    radius: Real,
    periodicity: Periodicity<D>,
) -> Vec<Vector<D>> {
    let side = (target as Real).powf(1.0 / D as Real).round() as usize;
    let n = side.pow(D as u32);
    let mut state = 42u64;
    let positions: Vec<Vector<D>> = (0..n)
        .map(|k| {
            let mut rest = k;
            Vector::<D>::from_fn(|_, _| {
                let c = rest % side;
                rest /= side;
                (c as Real + 0.1 * (splitmix(&mut state) - 0.5)) * DP
            })
        })
        .collect();
    let mut cl = CellList::<D>::new();
    cl.set_periodicity(periodicity);
    cl.update(&positions, radius).unwrap();
    let sorted: Vec<Vector<D>> = cl.cell_order().iter().map(|&k| positions[k as usize]).collect();
    cl.update(&sorted, radius).unwrap();
    assert!(cl.is_sorted_by_cell());
    sorted
}

/// The traversal: a density-like sum over the neighbours of every particle, in parallel.
fn traverse<const D: usize>(cl: &CellList<D>, positions: &[Vector<D>], out: &mut [Real]) {
    let r2max = cl.radius() * cl.radius();
    out.par_iter_mut().with_min_len(256).enumerate().for_each(|(i, o)| {
        let mut sum = 0.0;
        cl.for_each_neighbour(positions, i, |_, _, r2| {
            let q = r2max - r2;
            sum += q * q * q;
        });
        *o = sum;
    });
}

fn bench_dimension<const D: usize>(c: &mut Criterion) {
    let h = 1.3 * DP;
    let radius = 2.0 * h;
    for target in [10_000usize, 100_000, 1_000_000] {
        let positions = sorted_lattice::<D>(target, radius);
        let n = positions.len();
        let mut cl = CellList::<D>::new();
        cl.update(&positions, radius).unwrap();
        let mut out = vec![0.0; n];

        let mut group = c.benchmark_group(format!("neighbours_{D}d"));
        group.throughput(Throughput::Elements(n as u64));
        if n >= 500_000 {
            group.sample_size(10).sampling_mode(SamplingMode::Flat);
            group.warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(6));
        } else {
            group.sample_size(20);
            group.warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2));
        }
        group.bench_function(BenchmarkId::new("build", n), |b| {
            b.iter(|| cl.update(black_box(&positions), radius).unwrap())
        });
        group.bench_function(BenchmarkId::new("traverse", n), |b| {
            b.iter(|| traverse(&cl, black_box(&positions), &mut out));
        });
        group.bench_function(BenchmarkId::new("both", n), |b| {
            b.iter(|| {
                cl.update(black_box(&positions), radius).unwrap();
                traverse(&cl, &positions, &mut out);
            })
        });
        group.finish();
        black_box(out.iter().sum::<Real>());
    }
}

/// 2D, x periodic over the lattice's extent.
fn bench_periodic_2d(c: &mut Criterion) {
    let radius = 2.0 * 1.3 * DP;
    let target = 100_000;
    let side = (target as Real).sqrt().round() as usize;
    let periodicity = Periodicity::<2>::none().with_axis(0, -0.5 * DP, side as Real * DP);
    let positions = sorted_lattice_with::<2>(target, radius, periodicity);
    let n = positions.len();
    let mut cl = CellList::<2>::new();
    cl.set_periodicity(periodicity);
    cl.update(&positions, radius).unwrap();
    assert!(cl.is_sorted_by_cell());
    let mut out = vec![0.0; n];
    let mut group = c.benchmark_group("neighbours_2d_periodic_x");
    group.throughput(Throughput::Elements(n as u64));
    group.sample_size(20);
    group.warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2));
    group.bench_function(BenchmarkId::new("build", n), |b| {
        b.iter(|| cl.update(black_box(&positions), radius).unwrap())
    });
    group.bench_function(BenchmarkId::new("traverse", n), |b| {
        b.iter(|| traverse(&cl, black_box(&positions), &mut out));
    });
    group.finish();
    black_box(out.iter().sum::<Real>());
}

fn benches(c: &mut Criterion) {
    bench_dimension::<2>(c);
    bench_dimension::<3>(c);
    bench_periodic_2d(c);
}

criterion_group!(neighbour_benches, benches);
criterion_main!(neighbour_benches);
