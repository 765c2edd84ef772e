//! The cell list against the brute-force reference, on random and degenerate clouds.

use proptest::prelude::*;
use sph_core::strategies::{cloud, lattice_cloud};
use sph_core::{NewParticle, ParticleKind, ParticleSet, Real, Vector};
use sph_neighbours::{BruteForce, CellList, NeighbourError, NeighbourSearch};

/// One visited pair: (i, j, bits of x_i - x_j, bits of r^2).
type Pair = (usize, usize, Vec<u64>, u64);

fn record<const D: usize>(i: usize, j: usize, d: Vector<D>, r2: Real) -> Pair {
    (i, j, d.iter().map(|v| v.to_bits()).collect(), r2.to_bits())
}

/// Every (i, j) pair in visiting order, i ascending.
fn visits<const D: usize, S: NeighbourSearch<D>>(s: &S, p: &[Vector<D>]) -> Vec<Pair> {
    let mut out = Vec::new();
    for i in 0..p.len() {
        s.for_each_neighbour(p, i, |j, d, r2| out.push(record(i, j, d, r2)));
    }
    out
}

fn sorted(mut v: Vec<Pair>) -> Vec<Pair> {
    v.sort();
    v
}

/// The pair set of a cell list and of brute force for `p` and `radius`, sorted.
fn both<const D: usize>(p: &[Vector<D>], radius: Real) -> (Vec<Pair>, Vec<Pair>) {
    let mut cl = CellList::<D>::new();
    cl.update(p, radius).unwrap();
    let mut bf = BruteForce::new();
    NeighbourSearch::<D>::update(&mut bf, p, radius).unwrap();
    (sorted(visits(&cl, p)), sorted(visits(&bf, p)))
}

fn shifted<const D: usize>(p: Vec<Vector<D>>, offset: Real) -> Vec<Vector<D>> {
    p.into_iter().map(|x| x.add_scalar(offset)).collect()
}

fn offsets() -> impl Strategy<Value = Real> {
    prop_oneof![Just(0.0), Just(-3.7), Just(1.0e3), Just(-1.0e5)]
}

/// `order` applied with the `ParticleSet::permute` convention: new[k] = old[order[k]].
fn permuted<T: Copy>(v: &[T], order: &[u32]) -> Vec<T> {
    order.iter().map(|&k| v[k as usize]).collect()
}

fn within_check<const D: usize>(
    p: &[Vector<D>],
    radius: Real,
    queries: &[Vector<D>],
) -> Result<(), TestCaseError> {
    let mut cl = CellList::<D>::new();
    cl.update(p, radius).unwrap();
    let mut bf = BruteForce::new();
    NeighbourSearch::<D>::update(&mut bf, p, radius).unwrap();
    // Query at the particles themselves too: they must be reported (distance 0).
    for (q, x) in queries.iter().chain(p.iter()).enumerate() {
        let mut a = Vec::new();
        cl.for_each_within(p, x, |j, d, r2| a.push(record(q, j, d, r2)));
        let mut b = Vec::new();
        bf.for_each_within(p, x, |j, d, r2| b.push(record(q, j, d, r2)));
        prop_assert_eq!(sorted(a), sorted(b), "query {:?}", x);
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn random_cloud_2d(p in cloud::<2>(0..300, 1.0), radius in 0.01..0.4, offset in offsets()) {
        let p = shifted(p, offset);
        let (a, b) = both(&p, radius);
        prop_assert_eq!(a, b);
    }

    #[test]
    fn random_cloud_3d(p in cloud::<3>(0..300, 1.0), radius in 0.02..0.5, offset in offsets()) {
        let p = shifted(p, offset);
        let (a, b) = both(&p, radius);
        prop_assert_eq!(a, b);
    }

    #[test]
    fn all_in_one_cell(p2 in cloud::<2>(0..60, 1.0), p3 in cloud::<3>(0..60, 1.0), radius in 1.0..3.0) {
        let (a, b) = both(&p2, radius);
        prop_assert_eq!(a, b);
        let (a, b) = both(&p3, radius);
        prop_assert_eq!(a, b);
    }

    /// Points on a lattice of step radius or radius/2: many exactly on cell faces and many
    /// pairs exactly at distance radius (excluded: the test is strict).
    #[test]
    fn lattice_on_cell_faces(
        p2 in lattice_cloud::<2>(0..200, 8, 1.0),
        p3 in lattice_cloud::<3>(0..200, 6, 1.0),
        radius in prop_oneof![Just(0.1), Just(0.25), Just(1.0), Just(0.3), 0.01..2.0],
        half in any::<bool>(),
        offset in offsets(),
    ) {
        let step = if half { radius / 2.0 } else { radius };
        let p2: Vec<_> = p2.into_iter().map(|x| (x * step).add_scalar(offset)).collect();
        let p3: Vec<_> = p3.into_iter().map(|x| (x * step).add_scalar(offset)).collect();
        let (a, b) = both(&p2, radius);
        prop_assert_eq!(a, b);
        let (a, b) = both(&p3, radius);
        prop_assert_eq!(a, b);
    }

    /// Lattice points built by the shared strategy with step = radius directly.
    #[test]
    fn lattice_strategy_step_radius(p in lattice_cloud::<3>(0..200, 5, 0.1)) {
        let (a, b) = both(&p, 0.1);
        prop_assert_eq!(a, b);
        let (a, b) = both(&p, 0.2);
        prop_assert_eq!(a, b);
    }

    #[test]
    fn coincident_particles(p2 in lattice_cloud::<2>(1..80, 2, 0.5), p3 in cloud::<3>(1..40, 1.0), radius in 0.1..1.0) {
        let (a, b) = both(&p2, radius);
        prop_assert_eq!(a, b);
        let mut p3 = p3;
        p3.extend(p3.clone());
        p3.push(p3[0]);
        let (a, b) = both(&p3, radius);
        prop_assert_eq!(a, b);
    }

    /// Varied smoothing length: search with kappa * h_max, filter by kappa (h_i + h_j) / 2.
    #[test]
    fn varied_smoothing_length(
        p in cloud::<3>(0..250, 1.0),
        h in proptest::collection::vec(0.01..0.08, 250),
        kappa in prop_oneof![Just(2.0), Just(3.0)],
    ) {
        let h = &h[..p.len()];
        let h_max = h.iter().copied().fold(0.0, Real::max);
        if p.is_empty() {
            return Ok(());
        }
        let radius = kappa * h_max;
        let filter = |pairs: Vec<Pair>| -> Vec<Pair> {
            pairs.into_iter().filter(|(i, j, _, r2)| {
                let hij = kappa * 0.5 * (h[*i] + h[*j]);
                Real::from_bits(*r2) < hij * hij
            }).collect()
        };
        let (a, b) = both(&p, radius);
        let (a, b) = (filter(a), filter(b));
        prop_assert_eq!(&a, &b);
        // Symmetric: (i, j) found from i iff (j, i) found from j, with opposite r_ij.
        let mut mirrored: Vec<Pair> = a.iter().map(|(i, j, d, r2)| {
            (*j, *i, d.iter().map(|&v| (-Real::from_bits(v)).to_bits()).collect(), *r2)
        }).collect();
        mirrored.sort();
        prop_assert_eq!(a, mirrored);
    }

    #[test]
    fn within_random_points_2d(
        p in cloud::<2>(0..200, 1.0),
        q in cloud::<2>(1..30, 2.0),
        radius in 0.02..0.6,
    ) {
        // Queries in [-0.5, 1.5]^2: inside, near and outside the bounding box.
        let q: Vec<_> = q.into_iter().map(|x| x.add_scalar(-0.5)).collect();
        within_check(&p, radius, &q)?;
    }

    #[test]
    fn within_random_points_3d(
        p in lattice_cloud::<3>(0..200, 6, 0.125),
        q in cloud::<3>(1..30, 2.0),
        radius in prop_oneof![Just(0.25), Just(0.125), 0.02..0.6],
    ) {
        let q: Vec<_> = q.into_iter().map(|x| x.add_scalar(-0.5)).collect();
        within_check(&p, radius, &q)?;
    }

    /// Two independent builds, under 1 and 2 threads, visit in exactly the same order.
    #[test]
    fn deterministic_order(p in cloud::<3>(0..300, 1.0), radius in 0.05..0.4) {
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut cl = CellList::<3>::new();
                cl.update(&p, radius).unwrap();
                let mut within = Vec::new();
                cl.for_each_within(&p, &Vector::<3>::repeat(0.5), |j, d, r2| within.push(record(0, j, d, r2)));
                (visits(&cl, &p), within, cl.cell_order().to_vec())
            })
        };
        prop_assert_eq!(run(1), run(2));
    }

    /// `cell_order` is a permutation; after applying it and updating, the order is the identity
    /// and the results still equal brute force.
    #[test]
    fn cell_order_sorts_particles(p in cloud::<2>(0..300, 1.0), p3 in cloud::<3>(0..300, 1.0), radius in 0.03..0.3) {
        let mut cl = CellList::<2>::new();
        cl.update(&p, radius).unwrap();
        let order = cl.cell_order().to_vec();
        let mut check = order.clone();
        check.sort();
        prop_assert_eq!(check, (0..p.len() as u32).collect::<Vec<_>>());
        // Cells are non-decreasing along the sorted order.
        prop_assert!(order.windows(2).all(|w| cl.cell_of(w[0] as usize) <= cl.cell_of(w[1] as usize)));
        let q = permuted(&p, &order);
        cl.update(&q, radius).unwrap();
        prop_assert!(cl.is_sorted_by_cell());
        prop_assert_eq!(cl.cell_order().to_vec(), (0..p.len() as u32).collect::<Vec<_>>());
        let (a, b) = both(&q, radius);
        prop_assert_eq!(&a, &b);
        prop_assert_eq!(sorted(visits(&cl, &q)), b);

        let mut cl3 = CellList::<3>::new();
        cl3.update(&p3, radius).unwrap();
        let q3 = permuted(&p3, cl3.cell_order());
        cl3.update(&q3, radius).unwrap();
        prop_assert!(cl3.is_sorted_by_cell());
        let (_, b) = both(&q3, radius);
        prop_assert_eq!(sorted(visits(&cl3, &q3)), b);
    }
}

#[test]
fn empty_and_single_particle() {
    for radius in [0.1, 10.0] {
        let (a, b) = both::<2>(&[], radius);
        assert!(a.is_empty() && b.is_empty());
        let (a, b) = both::<3>(&[Vector::<3>::new(1.0, -2.0, 3.0)], radius);
        assert!(a.is_empty() && b.is_empty());
    }
    let mut cl = CellList::<3>::new();
    cl.update(&[], 0.5).unwrap();
    assert!(cl.is_empty() && cl.cell_order().is_empty());
    let mut hits = 0;
    cl.for_each_within(&[], &Vector::<3>::zeros(), |_, _, _| hits += 1);
    assert_eq!(hits, 0);
    let p = [Vector::<3>::new(1.0, -2.0, 3.0)];
    cl.update(&p, 0.5).unwrap();
    assert_eq!(cl.grid_dims(), [3, 3, 3]);
    let mut found = Vec::new();
    cl.for_each_within(&p, &Vector::<3>::new(1.0, -2.0, 3.4), |j, _, r2| found.push((j, r2)));
    assert_eq!(found.len(), 1);
    assert_eq!(found[0].0, 0);
    cl.for_each_within(&p, &Vector::<3>::new(1.0, -2.0, 3.6), |j, _, r2| found.push((j, r2)));
    cl.for_each_within(&p, &Vector::<3>::new(Real::NAN, -2.0, 3.0), |j, _, r2| found.push((j, r2)));
    assert_eq!(found.len(), 1);
}

#[test]
fn a_fresh_structure_answers_nothing() {
    let cl = CellList::<2>::new();
    assert_eq!(NeighbourSearch::<2>::radius(&cl), 0.0);
    let mut hits = 0;
    cl.for_each_within(&[], &Vector::<2>::zeros(), |_, _, _| hits += 1);
    assert_eq!(hits, 0);
}

#[test]
fn pair_exactly_at_radius_is_excluded() {
    let p = [Vector::<2>::new(0.0, 0.0), Vector::<2>::new(0.5, 0.0), Vector::<2>::new(0.0, 0.49)];
    let mut cl = CellList::<2>::new();
    cl.update(&p, 0.5).unwrap();
    assert_eq!(cl.neighbour_count(&p, 0), 1);
    assert_eq!(cl.neighbour_count(&p, 1), 0);
}

fn assert_nan_error<const D: usize, S: NeighbourSearch<D>>(s: &mut S, good: &[Vector<D>]) {
    s.update(good, 0.3).unwrap();
    let before = visits(s, good);
    let mut bad = good.to_vec();
    bad[3][D - 1] = Real::NAN;
    bad[5][0] = Real::INFINITY;
    let err = s.update(&bad, 0.3).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, NeighbourError::NonFinitePosition { index: 3, .. }), "{msg}");
    assert!(msg.contains("particle 3") && msg.contains("NaN"), "{msg}");
    bad[3][D - 1] = 0.0;
    let msg = s.update(&bad, 0.3).unwrap_err().to_string();
    assert!(msg.contains("particle 5") && msg.contains("inf"), "{msg}");

    for radius in [0.0, -0.25, Real::NAN, Real::INFINITY, 1e-320] {
        let err = s.update(good, radius).unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, NeighbourError::InvalidRadius { .. }), "{msg}");
        assert!(msg.contains(&format!("{radius} m")), "{msg}");
    }
    // Failed updates leave the previous state usable.
    assert_eq!(s.radius(), 0.3);
    assert_eq!(visits(s, good), before);
}

#[test]
fn errors_name_index_and_value() {
    let good2: Vec<_> = (0..8).map(|k| Vector::<2>::new(0.1 * k as Real, 0.05 * k as Real)).collect();
    let good3: Vec<_> = (0..8).map(|k| Vector::<3>::new(0.1 * k as Real, 0.0, 0.05 * k as Real)).collect();
    assert_nan_error(&mut CellList::<2>::new(), &good2);
    assert_nan_error(&mut CellList::<3>::new(), &good3);
    assert_nan_error::<2, _>(&mut BruteForce::new(), &good2);
    assert_nan_error::<3, _>(&mut BruteForce::new(), &good3);
}

#[test]
fn too_many_cells_names_the_numbers() {
    let p = [Vector::<2>::zeros(), Vector::<2>::new(1.0e4, 1.0)];
    let mut cl = CellList::<2>::new();
    let err = cl.update(&p, 1e-3).unwrap_err();
    let msg = err.to_string();
    match err {
        NeighbourError::TooManyCells { particles, cells, limit, .. } => {
            assert_eq!(particles, 2);
            assert_eq!(limit, 1 << 20);
            assert!(cells > 1e10, "{cells}");
        }
        other => panic!("unexpected {other:?}"),
    }
    assert!(msg.contains("1048576") && msg.contains("10000") && msg.contains("e10"), "{msg}");
    // A raised cap accepts the same input.
    let mut cl = CellList::<2>::new().with_cell_limit(8, 1 << 26);
    cl.update(&p, 1e-1).unwrap();
}

/// The permutation convention matches `ParticleSet::permute`.
#[test]
fn cell_order_with_particle_set_permute() {
    let mut set = ParticleSet::<2>::new();
    let mut state = 12345u64;
    for _ in 0..500 {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let x = (state >> 11) as Real / (1u64 << 53) as Real;
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let y = (state >> 11) as Real / (1u64 << 53) as Real;
        set.push(NewParticle {
            position: Vector::<2>::new(x, y),
            velocity: Vector::<2>::zeros(),
            mass: 1.0,
            density: 1000.0,
            pressure: 0.0,
            smoothing_length: 0.02,
            kind: ParticleKind::Fluid,
        });
    }
    let mut cl = CellList::<2>::new();
    cl.update(set.positions(), 0.04).unwrap();
    assert!(!cl.is_sorted_by_cell());
    let expected = permuted(set.positions(), cl.cell_order());
    let order = cl.cell_order().to_vec();
    set.permute(&order).unwrap();
    assert_eq!(set.positions(), &expected[..]);
    cl.update(set.positions(), 0.04).unwrap();
    assert!(cl.is_sorted_by_cell());
    let (_, b) = both(set.positions(), 0.04);
    assert_eq!(sorted(visits(&cl, set.positions())), b);
}

fn lcg(state: &mut u64) -> Real {
    *state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    (*state >> 11) as Real / (1u64 << 53) as Real
}

/// Above the parallel threshold of `update` (2^15 particles): sampled particles against brute
/// force, and the same result under 1 and 2 threads.
fn large_cloud<const D: usize>(n: usize, radius: Real) {
    let mut state = 99u64;
    let p: Vec<Vector<D>> = (0..n).map(|_| Vector::<D>::from_fn(|_, _| lcg(&mut state))).collect();
    let build = |threads: usize, p: &[Vector<D>]| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut cl = CellList::<D>::new();
            cl.update(p, radius).unwrap();
            cl
        })
    };
    let cl = build(2, &p);
    let cl1 = build(1, &p);
    assert_eq!(cl.cell_order(), cl1.cell_order());
    let mut bf = BruteForce::new();
    NeighbourSearch::<D>::update(&mut bf, &p, radius).unwrap();
    let sample: Vec<usize> = (0..200).map(|k| k * (n / 200) + k % 7).collect();
    let of = |s: &dyn Fn(usize, &mut Vec<Pair>), i: usize| {
        let mut v = Vec::new();
        s(i, &mut v);
        v
    };
    for &i in &sample {
        let a = of(&|i, v| cl.for_each_neighbour(&p, i, |j, d, r2| v.push(record(i, j, d, r2))), i);
        let a1 = of(&|i, v| cl1.for_each_neighbour(&p, i, |j, d, r2| v.push(record(i, j, d, r2))), i);
        let b = of(&|i, v| bf.for_each_neighbour(&p, i, |j, d, r2| v.push(record(i, j, d, r2))), i);
        assert_eq!(a, a1);
        assert!(!b.is_empty());
        assert_eq!(sorted(a), b);
        let x = p[i].add_scalar(0.3 * radius);
        let a = of(&|i, v| cl.for_each_within(&p, &x, |j, d, r2| v.push(record(i, j, d, r2))), i);
        let b = of(&|i, v| bf.for_each_within(&p, &x, |j, d, r2| v.push(record(i, j, d, r2))), i);
        assert_eq!(sorted(a), b);
    }
    // Sorting by cell, then updating again: identity, and the same neighbour sets.
    let q = permuted(&p, cl.cell_order());
    let mut check = cl.cell_order().to_vec();
    check.sort();
    assert!(check.iter().enumerate().all(|(k, &v)| v as usize == k));
    let sorted_cl = build(2, &q);
    assert!(sorted_cl.is_sorted_by_cell());
    let mut bf = BruteForce::new();
    NeighbourSearch::<D>::update(&mut bf, &q, radius).unwrap();
    for &i in &sample {
        let a = of(&|i, v| sorted_cl.for_each_neighbour(&q, i, |j, d, r2| v.push(record(i, j, d, r2))), i);
        let b = of(&|i, v| bf.for_each_neighbour(&q, i, |j, d, r2| v.push(record(i, j, d, r2))), i);
        assert_eq!(sorted(a), b);
    }
}

#[test]
fn large_cloud_parallel_path_2d() {
    large_cloud::<2>(60_000, 0.01);
}

#[test]
fn large_cloud_parallel_path_3d() {
    large_cloud::<3>(50_000, 0.05);
}
