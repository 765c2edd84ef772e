//! A Verlet list that follows a removal of particles (`VerletList::follow_removals`) must be,
//! entry for entry and in the same order, the list a build from the kept positions of its last
//! build makes (`VerletList::rebuild_from`, what a checkpoint restores): otherwise a run that
//! follows removals and the same run resumed from a checkpoint would sum their pairs in another
//! order and part in the last bits. Where it cannot be (the removal changes the cells' box), it
//! must refuse and change nothing.

use proptest::prelude::*;
use sph_core::{kept_rows, Periodicity, Real, Vector, REMOVED};
use sph_neighbours::{NeighbourSearch, VerletList};

/// A cloud in [0, 1)^D (as a periodic axis of length 1 would hold it), passive flags and
/// smoothing lengths, with one removal flag per particle.
fn cloud<const D: usize>(n: usize) -> impl Strategy<Value = Vec<([Real; D], bool, Real, bool)>> {
    prop::collection::vec(
        (
            prop::array::uniform::<_, D>(0.0..1.0 as Real),
            any::<bool>(),
            0.05..0.08 as Real,
            prop::bool::weighted(0.2),
        ),
        n..n + 40,
    )
}

/// The renumbering of `gone`: each old row's new row, or REMOVED.
fn renumbering(gone: &[bool]) -> Vec<u32> {
    let mut next = 0;
    gone.iter()
        .map(|&g| {
            if g {
                REMOVED
            } else {
                next += 1;
                next - 1
            }
        })
        .collect()
}

fn rows<const D: usize>(list: &VerletList<D>, n: usize) -> Vec<Vec<u32>> {
    (0..n).map(|i| list.neighbours(i).to_vec()).collect()
}

/// The cells' answer to a query around `x`, in visiting order.
fn around<const D: usize>(list: &VerletList<D>, p: &[Vector<D>], x: &Vector<D>) -> Vec<usize> {
    let mut out = Vec::new();
    list.cells().for_each_within(p, x, |j, _, _| out.push(j));
    out
}

/// Builds a list (variable h when `variable`), follows the removal flagged in `pts`, and
/// checks it against a list rebuilt from the kept reference positions. Returns whether the
/// removal was followed.
fn check<const D: usize>(pts: &[([Real; D], bool, Real, bool)], per: Periodicity<D>, variable: bool) -> bool {
    let x: Vec<Vector<D>> = pts.iter().map(|p| Vector::<D>::from(p.0)).collect();
    let passive: Vec<bool> = pts.iter().map(|p| p.1).collect();
    let hs: Vec<Real> = pts.iter().map(|p| if variable { p.2 } else { 0.06 }).collect();
    let gone: Vec<bool> = pts.iter().map(|p| p.3).collect();
    let mut list = VerletList::<D>::new(0.1).unwrap();
    list.set_periodicity(per);
    if variable {
        list.update_variable_h_with_passive(&x, &hs, 2.0, 7, &passive).unwrap();
    } else {
        list.update_with_passive(&x, 0.12, 7, &passive).unwrap();
    }
    let before = rows(&list, x.len());
    let map = renumbering(&gone);
    let (kx, kh, kp) = (kept_rows(&x, &map), kept_rows(&hs, &map), kept_rows(&passive, &map));
    if !list.follow_removals(&map, 8) {
        assert_eq!(list.generation(), Some(7), "a refused removal leaves the list as it was");
        assert_eq!(rows(&list, x.len()), before, "a refused removal leaves the rows as they were");
        return false;
    }
    assert_eq!(list.generation(), Some(8));
    assert_eq!(list.rows(), kx.len());
    let (reference, ref_h, radius, kappa) = list.last_build(8).expect("the list is for generation 8");
    assert_eq!(reference, &kx[..], "the kept reference positions");
    assert_eq!(ref_h, if variable { &kh[..] } else { &[][..] });
    let mut fresh = VerletList::<D>::new(0.1).unwrap();
    fresh.set_periodicity(per);
    fresh.rebuild_from(&kx, if variable { &kh } else { &[] }, radius, kappa, 8, &kp).unwrap();
    assert_eq!(rows(&list, kx.len()), rows(&fresh, kx.len()), "the rows, entry for entry");
    assert_eq!(list.cells().cell_order(), fresh.cells().cell_order(), "the cells' order");
    for q in kx.iter().step_by(7) {
        assert_eq!(around(&list, &kx, q), around(&fresh, &kx, q), "the cells around {q:?}");
    }
    // A kept particle that has not moved needs no new build: the list serves as it is.
    let rebuilt = if variable {
        list.update_variable_h_with_passive(&kx, &kh, 2.0, 8, &kp).unwrap()
    } else {
        list.update_with_passive(&kx, 0.12, 8, &kp).unwrap()
    };
    assert!(!rebuilt, "the followed list needed a build");
    true
}

/// Keeps the particles that bound the box on the non-periodic axes (and the smallest h),
/// which a removal that is to be followed must not take.
fn keep_bounds<const D: usize>(pts: &mut [([Real; D], bool, Real, bool)], per: Periodicity<D>) {
    for d in (0..D).filter(|&d| !per.is_axis_periodic(d)) {
        let by = |a: &&mut ([Real; D], bool, Real, bool), b: &&mut ([Real; D], bool, Real, bool)| {
            a.0[d].total_cmp(&b.0[d])
        };
        pts.iter_mut().min_by(by).unwrap().3 = false;
        pts.iter_mut().max_by(by).unwrap().3 = false;
    }
    pts.iter_mut().min_by(|a, b| a.2.total_cmp(&b.2)).unwrap().3 = false;
}

/// A removal that keeps the box's bounds, on the periodic axes `periodic` of [0, 1)^D: it
/// must be followed, and exactly.
fn a_removal_inside_the_box<const D: usize>(
    mut pts: Vec<([Real; D], bool, Real, bool)>,
    periodic: [bool; D],
    variable: bool,
) -> Result<(), TestCaseError> {
    let per = (0..D).filter(|&d| periodic[d]).fold(Periodicity::<D>::none(), |p, d| p.with_axis(d, 0.0, 1.0));
    keep_bounds(&mut pts, per);
    prop_assert!(check(&pts, per, variable), "a removal inside the box was not followed");
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn a_followed_removal_is_the_list_rebuilt_from_the_kept_positions_3d(
        pts in cloud::<3>(150), periodic in any::<[bool; 3]>(), variable in any::<bool>(),
    ) {
        a_removal_inside_the_box(pts, periodic, variable)?;
    }

    #[test]
    fn a_followed_removal_is_the_list_rebuilt_from_the_kept_positions_2d(
        pts in cloud::<2>(120), periodic in any::<[bool; 2]>(), variable in any::<bool>(),
    ) {
        a_removal_inside_the_box(pts, periodic, variable)?;
    }

    #[test]
    fn any_removal_is_followed_exactly_or_refused_unchanged(
        pts in cloud::<3>(60), periodic in any::<bool>(), variable in any::<bool>(),
    ) {
        let per = if periodic { Periodicity::<3>::none().with_axis(0, 0.0, 1.0) } else { Periodicity::none() };
        check(&pts, per, variable);
    }
}

#[test]
fn a_removal_of_the_particle_that_bounds_the_box_is_refused() {
    let x: Vec<Vector<2>> =
        (0..50).map(|k| Vector::<2>::new((k % 10) as Real * 0.05, (k / 10) as Real * 0.05)).collect();
    let mut list = VerletList::<2>::new(0.1).unwrap();
    list.update(&x, 0.12, 1).unwrap();
    // The column at x = 0: without it the box starts 0.05 m further on.
    let gone: Vec<bool> = (0..x.len()).map(|k| k % 10 == 0).collect();
    assert!(!list.follow_removals(&renumbering(&gone), 2));
    assert_eq!(list.generation(), Some(1));
    // Row 12 lies inside: followed.
    let mut gone = vec![false; x.len()];
    gone[12] = true;
    assert!(list.follow_removals(&renumbering(&gone), 2));
    assert_eq!((list.builds(), list.followed_removals()), (1, 1));
    assert!(list.neighbours(11).iter().all(|&j| j < 49), "renumbered to 49 rows");
}
