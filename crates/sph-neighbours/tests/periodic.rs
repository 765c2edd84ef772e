//! Periodic axes: the cell list and the Verlet list against the brute-force reference, which
//! takes the nearest image of every pair.

use proptest::prelude::*;
use sph_core::{Periodicity, Real, Vector};
use sph_neighbours::{BruteForce, CellList, NeighbourError, NeighbourSearch, VerletList};

/// The cell edge the cell list uses for `radius` (radius times 1 + 2^-16).
fn cell(radius: Real) -> Real {
    radius * (1.0 + 1.0 / 65536.0)
}

/// One visited pair: (i, j, bits of r_ij, bits of r^2).
type Pair = (usize, usize, Vec<u64>, u64);

fn record<const D: usize>(i: usize, j: usize, d: Vector<D>, r2: Real) -> Pair {
    (i, j, d.iter().map(|v| v.to_bits()).collect(), r2.to_bits())
}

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

fn brute<const D: usize>(p: &[Vector<D>], radius: Real, per: Periodicity<D>) -> BruteForce<D> {
    let mut bf = BruteForce::<D>::new();
    bf.set_periodicity(per);
    bf.update(p, radius).unwrap();
    bf
}

/// The pairs within `radius` of a Verlet list (its candidates filtered by the nearest image),
/// in list order.
fn verlet_pairs<const D: usize>(list: &VerletList<D>, p: &[Vector<D>], radius: Real) -> Vec<Pair> {
    let per = list.periodicity();
    let mut out = Vec::new();
    for (i, xi) in p.iter().enumerate() {
        let row = list.neighbours(i);
        let mut unique = row.to_vec();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), row.len(), "duplicate candidates of particle {i}: {row:?}");
        for &j in row {
            let j = j as usize;
            let d = per.minimum_image(xi - p[j]);
            let r2 = d.norm_squared();
            if r2 < radius * radius {
                out.push(record(i, j, d, r2));
            }
        }
    }
    out
}

/// A periodicity with the axes of `mask` periodic: axis d has origin `origin[d]` and a period of
/// `cells[d] + frac[d]` cell edges of `radius`.
fn periodicity<const D: usize>(
    mask: u8,
    radius: Real,
    origin: [Real; D],
    cells: [u32; D],
    frac: [Real; D],
) -> Periodicity<D> {
    let mut per = Periodicity::<D>::none();
    for d in 0..D {
        if mask & (1 << d) != 0 {
            per = per.with_axis(d, origin[d], cell(radius) * (cells[d] as Real + frac[d]));
        }
    }
    per
}

/// Positions from fractions: on a periodic axis `origin + f * L` (f in [-0.3, 1.3] reaches a
/// few cells outside the period; f = 0 and f = 1 lie on its boundary), elsewhere `f * extent`.
fn place<const D: usize>(f: &[[Real; D]], per: &Periodicity<D>, extent: Real) -> Vec<Vector<D>> {
    f.iter()
        .map(|a| {
            Vector::<D>::from_fn(|d, _| match per.length[d] {
                Some(l) => per.origin[d] + a[d] * l,
                None => a[d] * extent,
            })
        })
        .collect()
}

/// A fraction: mostly uniform in [-0.3, 1.3], some exactly on the period boundary (0 and 1),
/// just inside it, or on a lattice of twelfths.
/// `p` folded into the period if `fold` (the state right after the solver's fold, where the
/// cell list takes raw pair vectors away from the wrap).
fn folded<const D: usize>(p: Vec<Vector<D>>, per: &Periodicity<D>, fold: bool) -> Vec<Vector<D>> {
    if fold {
        p.into_iter().map(|x| per.wrap(x)).collect()
    } else {
        p
    }
}

fn fraction() -> impl Strategy<Value = Real> {
    prop_oneof![
        8 => -0.3..1.3,
        1 => Just(0.0),
        1 => Just(1.0),
        1 => Just(1.0 - 1e-12),
        1 => Just(-1e-12),
        1 => (0..=12u32).prop_map(|k| k as Real / 12.0),
    ]
}

fn fractions<const D: usize>(n: std::ops::Range<usize>) -> impl Strategy<Value = Vec<[Real; D]>> {
    proptest::collection::vec(proptest::array::uniform::<_, D>(fraction()), n)
}

/// Cells per period: 3 (the smallest allowed) more often than the rest.
fn cells<const D: usize>() -> impl Strategy<Value = [u32; D]> {
    proptest::array::uniform::<_, D>(prop_oneof![2 => Just(3u32), 1 => 4..9u32])
}

/// The fractional part of the period in cells: a hair over an integer (exactly that many
/// cells), a half, nearly one more cell, or random. Never 0: a period of exactly 3 cell
/// edges may round to fewer than 3 cells.
fn fracs<const D: usize>() -> impl Strategy<Value = [Real; D]> {
    proptest::array::uniform::<_, D>(prop_oneof![Just(1e-9), Just(0.5), Just(0.999), 1e-9..1.0])
}

fn origins<const D: usize>() -> impl Strategy<Value = [Real; D]> {
    proptest::array::uniform::<_, D>(prop_oneof![Just(0.0), Just(-3.7), Just(1.0e3), -1.0..1.0])
}

/// The cell list, the Verlet list and brute force agree on every pair (indices and the bits of
/// the nearest-image r_ij and r^2), for the neighbours of every particle and for points; every
/// r_ij is the nearest image; nothing is visited twice; sorting by cell keeps the results.
fn check<const D: usize>(
    p: &[Vector<D>],
    radius: Real,
    per: Periodicity<D>,
    queries: &[Vector<D>],
) -> Result<(), TestCaseError> {
    let mut cl = CellList::<D>::new();
    cl.set_periodicity(per);
    prop_assert_eq!(cl.periodicity(), per);
    cl.update(p, radius).unwrap();
    for d in 0..D {
        if let Some(l) = per.length[d] {
            prop_assert_eq!(cl.grid_dims()[d], (l / cell(radius)).floor() as usize);
        }
    }
    let bf = brute(p, radius, per);
    let expected = visits(&bf, p);
    for (i, j, d, _) in &expected {
        let r = Vector::<D>::from_fn(|k, _| Real::from_bits(d[k]));
        prop_assert_eq!(r, per.minimum_image(p[*i] - p[*j]));
        prop_assert!(r.norm() < radius);
        prop_assert!(r.iter().zip(&per.length).all(|(v, l)| l.is_none_or(|l| v.abs() <= 0.5 * l)));
    }
    let got = visits(&cl, p);
    let got_sorted = sorted(got.clone());
    prop_assert!(got_sorted.windows(2).all(|w| (w[0].0, w[0].1) != (w[1].0, w[1].1)), "a pair visited twice");
    prop_assert_eq!(&got_sorted, &expected);

    let mut vl = VerletList::<D>::new(0.1).unwrap();
    vl.set_periodicity(per);
    if vl.update(p, radius, 1).is_ok() {
        prop_assert_eq!(sorted(verlet_pairs(&vl, p, radius)), expected.clone());
    } else {
        // radius + skin may not fit 3 times in a period that fits 3 radii.
        let err = vl.update(p, radius, 1).unwrap_err();
        prop_assert!(matches!(err, NeighbourError::PeriodTooShort { .. }), "{}", err);
    }

    for (q, x) in queries.iter().chain(p).enumerate() {
        let mut a = Vec::new();
        cl.for_each_within(p, x, |j, d, r2| a.push(record(q, j, d, r2)));
        let mut b = Vec::new();
        bf.for_each_within(p, x, |j, d, r2| b.push(record(q, j, d, r2)));
        prop_assert_eq!(sorted(a), b, "query {:?}", x);
    }

    // Sorted by cell: identity order, same pairs.
    let order = cl.cell_order().to_vec();
    prop_assert!(order.windows(2).all(|w| cl.cell_of(w[0] as usize) <= cl.cell_of(w[1] as usize)));
    let q: Vec<_> = order.iter().map(|&k| p[k as usize]).collect();
    cl.update(&q, radius).unwrap();
    prop_assert!(cl.is_sorted_by_cell());
    prop_assert_eq!(sorted(visits(&cl, &q)), visits(&brute(&q, radius, per), &q));
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn periodic_2d(
        f in fractions::<2>(0..250),
        q in fractions::<2>(1..12),
        mask in prop_oneof![Just(0b01u8), Just(0b11), Just(0b10)],
        radius in prop_oneof![Just(0.1), Just(0.25), 0.02..0.5],
        n in cells::<2>(),
        frac in fracs::<2>(),
        origin in origins::<2>(),
        fold in any::<bool>(),
    ) {
        let per = periodicity(mask, radius, origin, n, frac);
        let extent = 6.0 * radius;
        check(&folded(place(&f, &per, extent), &per, fold), radius, per, &place(&q, &per, extent))?;
    }

    #[test]
    fn periodic_3d(
        f in fractions::<3>(0..250),
        q in fractions::<3>(1..12),
        mask in prop_oneof![Just(0b001u8), Just(0b011), Just(0b111), 1..8u8],
        radius in prop_oneof![Just(0.1), Just(0.25), 0.02..0.5],
        n in cells::<3>(),
        frac in fracs::<3>(),
        origin in origins::<3>(),
        fold in any::<bool>(),
    ) {
        let per = periodicity(mask, radius, origin, n, frac);
        let extent = 5.0 * radius;
        check(&folded(place(&f, &per, extent), &per, fold), radius, per, &place(&q, &per, extent))?;
    }

    /// Many particles per cell in a period of exactly 3 cells on every axis: every cell is in
    /// every stencil, the case where a careless wrap visits cells twice.
    #[test]
    fn periodic_three_cells_everywhere(
        f2 in fractions::<2>(0..150),
        f3 in fractions::<3>(0..150),
        radius in 0.05..1.0,
    ) {
        let per2 = periodicity(0b11, radius, [0.0; 2], [3; 2], [1e-9; 2]);
        check(&place(&f2, &per2, 1.0), radius, per2, &[])?;
        check(&folded(place(&f2, &per2, 1.0), &per2, true), radius, per2, &[])?;
        let per3 = periodicity(0b111, radius, [0.5; 3], [3; 3], [0.3; 3]);
        check(&place(&f3, &per3, 1.0), radius, per3, &[])?;
    }

    /// The same results under 1 and 2 threads, periodic.
    #[test]
    fn periodic_deterministic_order(f in fractions::<3>(0..250), radius in 0.05..0.3, frac in fracs::<3>()) {
        let per = periodicity(0b101, radius, [0.0; 3], [4, 3, 5], frac);
        let p = place(&f, &per, 1.0);
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut cl = CellList::<3>::new();
                cl.set_periodicity(per);
                cl.update(&p, radius).unwrap();
                let mut within = Vec::new();
                cl.for_each_within(&p, &Vector::<3>::repeat(0.0), |j, d, r2| within.push(record(0, j, d, r2)));
                (visits(&cl, &p), within, cl.cell_order().to_vec())
            })
        };
        prop_assert_eq!(run(1), run(2));
    }

    /// A Verlet list reused over steps in which particles move by less than skin/2 and are
    /// folded back into the period after every step, as the solver does: complete at every
    /// step, and folding alone never forces a rebuild.
    #[test]
    fn verlet_list_reused_across_folds(
        f in fractions::<2>(1..200),
        seed in any::<u64>(),
        radius in 0.05..0.2,
        frac in fracs::<2>(),
    ) {
        let per = periodicity(0b11, radius * 1.1, [-0.5, 2.0], [3, 4], frac);
        let mut p = place(&f, &per, 1.0);
        let mut vl = VerletList::<2>::new(0.1).unwrap();
        vl.set_periodicity(per);
        prop_assert!(vl.update(&p, radius, 0).unwrap());
        let mut state = seed;
        // Per axis and step at most skin/8, so at most skin/2 * 0.71 in two steps.
        let step = 0.1 * radius / 8.0;
        let mut since_build = 0;
        for s in 0..8 {
            for x in p.iter_mut() {
                for d in 0..2 {
                    state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                    x[d] += step * (2.0 * ((state >> 11) as Real / (1u64 << 53) as Real) - 1.0);
                }
                *x = per.wrap(*x);
            }
            let rebuilt = vl.update(&p, radius, 0).unwrap();
            since_build += 1;
            // Two steps move a particle by at most 2 sqrt(2) skin / 8 < skin / 2, folds aside.
            if since_build <= 2 {
                prop_assert!(!rebuilt, "rebuilt at step {} after {} steps", s, since_build);
            }
            if rebuilt {
                since_build = 0;
            }
            prop_assert_eq!(sorted(verlet_pairs(&vl, &p, radius)), visits(&brute(&p, radius, per), &p), "step {}", s);
        }
    }
}

#[test]
fn r_ij_is_the_minimum_image() {
    let per = Periodicity::<2>::none().with_axis(0, 0.0, 1.0);
    let p = [Vector::<2>::new(0.05, 0.5), Vector::<2>::new(0.95, 0.52), Vector::<2>::new(1.02, 0.5)];
    let mut cl = CellList::<2>::new();
    cl.set_periodicity(per);
    cl.update(&p, 0.2).unwrap();
    let mut found = Vec::new();
    cl.for_each_neighbour(&p, 0, |j, r, r2| found.push((j, r, r2)));
    found.sort_by_key(|f| f.0);
    assert_eq!(found.len(), 2, "{found:?}");
    // x_0 - x_1 = -0.9: the image is +0.1; x_0 - x_2 = -0.97 (x_2 outside the period): +0.03.
    let (j, r, r2) = found[0];
    assert_eq!(j, 1);
    assert!((r[0] - 0.1).abs() < 1e-12 && (r[1] + 0.02).abs() < 1e-12, "{r:?}");
    assert_eq!(r, per.minimum_image(p[0] - p[1]));
    assert_eq!(r2, r.norm_squared());
    let (j, r, _) = found[1];
    assert_eq!(j, 2);
    assert!((r[0] - 0.03).abs() < 1e-12, "{r:?}");
    // A query point outside the period.
    let mut within = Vec::new();
    cl.for_each_within(&p, &Vector::<2>::new(-0.96, 0.5), |j, r, _| within.push((j, r)));
    within.sort_by_key(|w| w.0);
    assert_eq!(within.iter().map(|w| w.0).collect::<Vec<_>>(), [0, 1, 2]);
    assert!((within[1].1[0] - 0.09).abs() < 1e-12, "{within:?}");
    // Without periodicity the pairs across the boundary are not neighbours.
    cl.set_periodicity(Periodicity::none());
    cl.update(&p, 0.2).unwrap();
    assert_eq!(cl.neighbour_count(&p, 0), 0);
    assert_eq!(cl.neighbour_count(&p, 1), 1);
}

#[test]
fn period_too_short_names_the_axis() {
    let radius = 0.1;
    let p = [Vector::<3>::zeros(), Vector::<3>::repeat(0.05)];
    // 3 radii exactly is a hair short of 3 cells (the cell edge carries the margin).
    for (axis, length) in [(1, 0.29), (2, 3.0 * radius)] {
        let per = Periodicity::<3>::none().with_axis(0, 0.0, 1.0).with_axis(axis, 0.0, length);
        let mut cl = CellList::<3>::new();
        cl.update(&p, radius).unwrap();
        let before = visits(&cl, &p);
        cl.set_periodicity(per);
        let err = cl.update(&p, radius).unwrap_err();
        let msg = err.to_string();
        assert_eq!(err, NeighbourError::PeriodTooShort { axis, length, radius }, "{msg}");
        assert!(msg.contains(&format!("axis {axis}")), "{msg}");
        assert!(msg.contains(&format!("{length} m")) && msg.contains("0.1 m"), "{msg}");
        assert!(msg.contains("at least 3 search radii"), "{msg}");
        // The failed update leaves the previous (non-periodic) state in use.
        assert_eq!(visits(&cl, &p), before);
        // A Verlet list sizes its cells for radius + skin.
        let mut vl = VerletList::<3>::new(0.1).unwrap();
        vl.set_periodicity(per);
        let err = vl.update(&p, radius, 0).unwrap_err();
        assert!(matches!(err, NeighbourError::PeriodTooShort { axis: a, .. } if a == axis), "{err}");
    }
    // Just over 3 cells is accepted, with exactly 3.
    let mut cl = CellList::<2>::new();
    cl.set_periodicity(Periodicity::none().with_axis(1, 0.0, 3.0 * cell(radius) * (1.0 + 1e-12)));
    cl.update(&[Vector::<2>::zeros()], radius).unwrap();
    assert_eq!(cl.grid_dims()[1], 3);
}

#[test]
fn invalid_periodicity_is_refused() {
    let p = [Vector::<2>::zeros(), Vector::<2>::repeat(0.05)];
    for per in [
        Periodicity::<2>::none().with_axis(0, 0.0, -1.0),
        Periodicity::<2>::none().with_axis(0, 0.0, Real::NAN),
        Periodicity::<2>::none().with_axis(0, Real::INFINITY, 1.0),
    ] {
        let expected = per.validate().unwrap_err();
        assert!(expected.contains("axis 0"));
        let mut cl = CellList::<2>::new();
        cl.set_periodicity(per);
        let err = cl.update(&p, 0.1).unwrap_err();
        assert_eq!(err, NeighbourError::InvalidPeriodicity { message: expected.clone() });
        assert!(err.to_string().contains("axis 0"), "{err}");
        let mut bf = BruteForce::<2>::new();
        bf.set_periodicity(per);
        assert!(matches!(bf.update(&p, 0.1), Err(NeighbourError::InvalidPeriodicity { .. })));
        let mut vl = VerletList::<2>::new(0.1).unwrap();
        vl.set_periodicity(per);
        assert!(matches!(vl.update(&p, 0.1, 0), Err(NeighbourError::InvalidPeriodicity { .. })));
    }
}

/// Particles on a lattice filling a periodic box in x; the one just past the upper end of the
/// period is folded back by one period. The Verlet list does not rebuild, and still finds the
/// pairs across the boundary; a change of periodicity does rebuild.
#[test]
fn verlet_list_does_not_rebuild_on_a_fold() {
    let (dp, l) = (0.1, 2.0);
    let per = Periodicity::<2>::none().with_axis(0, 0.0, l);
    let mut p: Vec<Vector<2>> =
        (0..100).map(|k| Vector::<2>::new((k % 20) as Real * dp + 0.05, (k / 20) as Real * dp)).collect();
    // Particle 19 is at x = 1.95; it drifts to 2.001, past the end of the period.
    p[19][0] = l + 0.001;
    let radius = 0.25;
    let mut vl = VerletList::<2>::new(0.1).unwrap();
    vl.set_periodicity(per);
    assert_eq!(vl.periodicity(), per);
    assert!(vl.update(&p, radius, 3).unwrap());
    let before = vl.builds();
    let expected = visits(&brute(&p, radius, per), &p);
    assert_eq!(sorted(verlet_pairs(&vl, &p, radius)), expected);
    // Particle 0 (x = 0.05) and 19 (x = 2.001 ~ 0.001) are neighbours across the boundary.
    assert!(expected.iter().any(|e| (e.0, e.1) == (0, 19)));

    // Folded back: moved by -L in raw coordinates, not at all physically.
    p[19] = per.wrap(p[19]);
    assert!((p[19][0] - 0.001).abs() < 1e-12);
    assert!(!vl.update(&p, radius, 3).unwrap(), "a fold must not force a rebuild");
    assert_eq!(vl.builds(), before);
    let expected = visits(&brute(&p, radius, per), &p);
    assert!(expected.iter().any(|e| (e.0, e.1) == (0, 19) || (e.0, e.1) == (19, 0)));
    assert_eq!(sorted(verlet_pairs(&vl, &p, radius)), expected);
    // The same jump without periodicity is a real displacement: rebuild.
    let mut plain = VerletList::<2>::new(0.1).unwrap();
    let mut q = p.clone();
    q[19][0] = l + 0.001;
    plain.update(&q, radius, 3).unwrap();
    assert!(plain.update(&p, radius, 3).unwrap());

    // A real move of more than the skin (0.025 m) still rebuilds, measured to the nearest
    // image. (One particle moving 0.02 m, more than half the skin, against the others at rest
    // does not: every displacement is within half the skin of 0.01 m, so no pair has closed
    // in by more than the skin.)
    p[5][1] += 0.03;
    assert!(vl.update(&p, radius, 3).unwrap());
    // A change of periodicity forces a rebuild.
    vl.set_periodicity(per.with_axis(1, 0.0, 1.0));
    assert!(vl.update(&p, radius, 3).unwrap());
    assert!(!vl.update(&p, radius, 3).unwrap());
    assert_eq!(sorted(verlet_pairs(&vl, &p, radius)), visits(&brute(&p, radius, vl.periodicity()), &p));
    vl.set_periodicity(Periodicity::none());
    assert!(vl.update(&p, radius, 3).unwrap());
}

/// Above the parallel threshold of `update` (2^15 particles), periodic on x and z: sampled
/// particles against brute force, the same under 1 and 2 threads.
#[test]
fn large_cloud_periodic_3d() {
    let mut state = 7u64;
    let mut lcg = || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as Real / (1u64 << 53) as Real
    };
    let radius = 0.05;
    let per = Periodicity::<3>::none().with_axis(0, 0.0, 1.0).with_axis(2, -0.5, 0.73);
    // Up to 2% of the period outside it on either side.
    let p: Vec<Vector<3>> = (0..50_000)
        .map(|_| Vector::<3>::new(1.04 * lcg() - 0.02, lcg(), -0.5 + 0.73 * (1.04 * lcg() - 0.02)))
        .collect();
    let build = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut cl = CellList::<3>::new();
            cl.set_periodicity(per);
            cl.update(&p, radius).unwrap();
            cl
        })
    };
    let (cl, cl1) = (build(2), build(1));
    assert_eq!(cl.cell_order(), cl1.cell_order());
    let bf = brute(&p, radius, per);
    let mut across = 0;
    for i in (0..p.len()).step_by(251) {
        let mut a = Vec::new();
        cl.for_each_neighbour(&p, i, |j, d, r2| a.push(record(i, j, d, r2)));
        let mut b = Vec::new();
        bf.for_each_neighbour(&p, i, |j, d, r2| b.push(record(i, j, d, r2)));
        across += b.iter().filter(|e| (p[e.0] - p[e.1]).norm() >= radius).count();
        assert!(!b.is_empty());
        assert_eq!(sorted(a), b);
    }
    assert!(across > 0, "the sample has pairs across a period boundary");
}
