//! A Verlet list whose particles moved together (a stream past walls at rest, or everything
//! carried along) lasts while every displacement lies within half the skin of their common
//! motion, not of zero. Between builds it must still find every pair within the radius, and
//! its cells must still find every particle near a point (the walls' and the open boundaries'
//! queries), against the brute-force search on the moved positions.

use proptest::prelude::*;
use sph_core::{Periodicity, Real, Vector};
use sph_neighbours::{BruteForce, NeighbourSearch, VerletList};

const RADIUS: Real = 0.12;
/// The list's skin: 10% of the radius.
const SKIN: Real = 0.012;

type Point<const D: usize> = ([Real; D], bool, [Real; D]);

/// A cloud in [0, 1)^D: each point with whether it is a wall at rest, and a jitter in
/// [-1, 1)^D.
fn cloud<const D: usize>() -> impl Strategy<Value = Vec<Point<D>>> {
    prop::collection::vec(
        (
            prop::array::uniform::<_, D>(0.0..1.0 as Real),
            prop::bool::weighted(0.3),
            prop::array::uniform::<_, D>(-1.0..1.0 as Real),
        ),
        100..180,
    )
}

fn sorted(mut v: Vec<(usize, usize)>) -> Vec<(usize, usize)> {
    v.sort_unstable();
    v
}

/// Builds the list on the cloud, moves the particles that are not walls by `stream` (and
/// the walls too where `carried`) plus a jitter of up to `jitter`, updates the list, and
/// checks its pairs and its cells' queries against the brute force. Returns whether the
/// update rebuilt the list.
fn check<const D: usize>(
    pts: &[Point<D>],
    per: Periodicity<D>,
    stream: Vector<D>,
    carried: bool,
    jitter: Real,
) -> bool {
    let x0: Vec<Vector<D>> = pts.iter().map(|p| Vector::<D>::from(p.0)).collect();
    let mut list = VerletList::<D>::new(0.1).unwrap();
    list.set_periodicity(per);
    list.update(&x0, RADIUS, 1).unwrap();
    let x: Vec<Vector<D>> = pts
        .iter()
        .zip(&x0)
        .map(|(p, x)| {
            let moved = if p.1 && !carried { *x } else { x + stream };
            per.wrap(moved + Vector::<D>::from(p.2) * jitter)
        })
        .collect();
    let rebuilt = list.update(&x, RADIUS, 1).unwrap();
    let mut bf = BruteForce::<D>::new();
    bf.set_periodicity(per);
    bf.update(&x, RADIUS).unwrap();
    let mut want = Vec::new();
    let mut got = Vec::new();
    for i in 0..x.len() {
        bf.for_each_neighbour(&x, i, |j, _, _| want.push((i, j)));
        for &j in list.neighbours(i) {
            if per.minimum_image(x[i] - x[j as usize]).norm() < RADIUS {
                got.push((i, j as usize));
            }
        }
    }
    assert_eq!(sorted(got), sorted(want), "the pairs within the radius (rebuilt: {rebuilt})");
    // Queries around points: the particles, and points between and beyond them.
    let queries =
        x.iter().step_by(5).map(|q| q + Vector::<D>::repeat(0.031)).chain(x.iter().step_by(9).copied());
    for q in queries.chain([Vector::<D>::repeat(-0.05), Vector::<D>::repeat(1.04)]) {
        let (mut want, mut got) = (Vec::new(), Vec::new());
        bf.for_each_within(&x, &q, |j, _, _| want.push((0, j)));
        // The cells search radius + skin; the callers take their own radius from that.
        list.cells().for_each_within(&x, &q, |j, _, r2| {
            if r2 < RADIUS * RADIUS {
                got.push((0, j))
            }
        });
        assert_eq!(sorted(got), sorted(want), "the particles within the radius of {q:?}");
    }
    rebuilt
}

fn periodicity<const D: usize>(axes: [bool; D]) -> Periodicity<D> {
    (0..D).filter(|&d| axes[d]).fold(Periodicity::<D>::none(), |p, d| p.with_axis(d, 0.0, 1.0))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// A stream of up to 0.9 skins past walls at rest: every displacement is within half the
    /// skin of the middle of their range, so the list serves without a build (where the
    /// stream has no periodic component: a periodic axis keeps the classical test).
    #[test]
    fn a_stream_past_walls_at_rest_keeps_its_list_and_finds_every_pair_3d(
        pts in cloud::<3>(), axes in any::<[bool; 3]>(), dir in prop::array::uniform::<_, 3>(-1.0..1.0 as Real),
        speed in 0.55..0.9 as Real,
    ) {
        let per = periodicity(axes);
        let mut stream = Vector::<3>::from(dir);
        for d in 0..3 {
            if axes[d] {
                stream[d] = 0.0;
            }
        }
        prop_assume!(stream.norm() > 1e-3);
        let stream = stream.normalize() * speed * SKIN;
        let rebuilt = check(&pts, per, stream, false, 0.02 * SKIN);
        prop_assert!(!rebuilt, "a stream of {:.2} skins past walls at rest rebuilt the list", speed);
    }

    #[test]
    fn a_stream_past_walls_at_rest_keeps_its_list_and_finds_every_pair_2d(
        pts in cloud::<2>(), axes in any::<[bool; 2]>(), angle in 0.0..6.3 as Real, speed in 0.55..0.9 as Real,
    ) {
        let per = periodicity(axes);
        let mut stream = Vector::<2>::new(angle.cos(), angle.sin());
        for d in 0..2 {
            if axes[d] {
                stream[d] = 0.0;
            }
        }
        prop_assume!(stream.norm() > 1e-3);
        let stream = stream.normalize() * speed * SKIN;
        prop_assert!(!check(&pts, per, stream, false, 0.02 * SKIN));
    }

    /// Everything carried along by up to three cells, walls included: no pair has moved
    /// against another, so no build is due, and the cells' queries look where the particles
    /// were binned.
    #[test]
    fn a_set_carried_along_keeps_its_list_and_its_queries_find_every_particle(
        pts in cloud::<3>(), shift in prop::array::uniform::<_, 3>(-0.4..0.4 as Real),
    ) {
        prop_assert!(!check(&pts, Periodicity::none(), Vector::<3>::from(shift), true, 0.1 * SKIN));
    }

    /// Any motion: either the list serves and is right, or it is rebuilt.
    #[test]
    fn any_motion_is_served_right_or_rebuilt(
        pts in cloud::<3>(), axes in any::<[bool; 3]>(), shift in prop::array::uniform::<_, 3>(-0.05..0.05 as Real),
        jitter in 0.0..1.0 as Real, carried in any::<bool>(),
    ) {
        check(&pts, periodicity(axes), Vector::<3>::from(shift), carried, jitter * SKIN);
    }
}

/// The classical test alone would rebuild here: the stream has moved 0.8 skins, more than
/// half the skin. With the walls at rest the displacements span 0 to 0.8 skins, within half
/// a skin of 0.4 skins.
#[test]
fn a_stream_of_more_than_half_the_skin_past_walls_needs_no_build() {
    let x: Vec<Vector<2>> =
        (0..400).map(|k| Vector::<2>::new((k % 20) as Real * 0.05, (k / 20) as Real * 0.05)).collect();
    let mut list = VerletList::<2>::new(0.1).unwrap();
    list.update(&x, RADIUS, 1).unwrap();
    let moved: Vec<Vector<2>> = x
        .iter()
        .enumerate()
        .map(|(k, p)| if k < 40 { *p } else { p + Vector::<2>::new(0.8 * SKIN, 0.0) })
        .collect();
    assert!(!list.update(&moved, RADIUS, 1).unwrap());
    assert!((list.cells().drift() - Vector::<2>::new(0.4 * SKIN, 0.0)).norm() < 1e-15);
    // One skin and a tenth: the spread is more than the skin, a build is due.
    let further: Vec<Vector<2>> = x
        .iter()
        .enumerate()
        .map(|(k, p)| if k < 40 { *p } else { p + Vector::<2>::new(1.1 * SKIN, 0.0) })
        .collect();
    assert!(list.update(&further, RADIUS, 1).unwrap());
    assert_eq!(list.cells().drift(), Vector::<2>::zeros(), "a build starts without drift");
}
