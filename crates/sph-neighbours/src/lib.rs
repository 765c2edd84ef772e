//! Neighbour search for SPH: a cell-linked list sorted for memory locality ([`CellList`]) and an
//! O(n^2) reference ([`BruteForce`]), both behind the [`NeighbourSearch`] trait.
//!
//! The solver's hot loop is a parallel gather: for every particle i (on a rayon thread) it visits
//! the neighbours j of i. The search radius is a single value for the whole set, `kappa * h_max`
//! (m), because the smoothing length varies per particle; the caller filters the pairs it is
//! given with its own per-pair criterion, e.g. `r < kappa * (h_i + h_j) / 2`.
//!
//! Every structure visits neighbours in an order that depends only on the positions (never on
//! the thread count), so that sums over neighbours are bitwise reproducible.
//!
//! Both 2D and 3D are served by one code through the const generic `D`.
//!
//! # Periodic axes
//!
//! [`CellList`], [`VerletList`] and [`BruteForce`] take a [`sph_core::Periodicity`] with
//! `set_periodicity` (default: no periodic axis, and then the code paths are those of a
//! non-periodic search). The next update applies it. With periodic axes a pair (i, j) is a
//! neighbour when the nearest image `r_ij = Periodicity::minimum_image(x_i - x_j)` is shorter
//! than the radius; the callbacks receive that `r_ij`, and each pair is visited exactly once
//! per query. Positions need not lie inside the period (the solver folds them back once per
//! step): the cell coordinates wrap. The cell list needs at least 3 cells per period, i.e. a
//! period of at least 3 search radii ([`NeighbourError::PeriodTooShort`]); an invalid
//! periodicity is refused with [`NeighbourError::InvalidPeriodicity`].
#![deny(missing_docs)]

mod brute;
mod cell_list;
mod error;
mod verlet_list;

pub use brute::BruteForce;
pub use cell_list::{CellList, DEFAULT_CELLS_PER_PARTICLE, DEFAULT_MIN_CELL_LIMIT};
pub use error::NeighbourError;
pub use verlet_list::VerletList;

use rayon::prelude::*;
use sph_core::{Real, Vector};

/// A neighbour search over a set of particle positions, rebuilt with [`NeighbourSearch::update`]
/// and queried concurrently (it is `Sync`) by the solver's parallel loops.
pub trait NeighbourSearch<const D: usize>: Send + Sync {
    /// Rebuilds the structure for `positions` (m) so that every pair closer than `radius` (m) is found.
    /// Errors on a non-finite position (naming the particle index and value) or non-positive/non-finite radius,
    /// or when the bounding box would need an unreasonable number of cells (name the numbers), or
    /// when the periodicity set on the structure is invalid or (cell list) a period is shorter
    /// than 3 search radii.
    fn update(&mut self, positions: &[Vector<D>], radius: Real) -> Result<(), NeighbourError>;
    /// The radius of the last update, m.
    fn radius(&self) -> Real;
    /// Calls `f(j, x_i - x_j, |x_i - x_j|^2)` for every j != i with |x_i - x_j|^2 < radius^2, in an order that
    /// depends only on the positions (deterministic, independent of thread count). `positions` must be the slice passed to `update`.
    /// With periodic axes `x_i - x_j` is its nearest image (`Periodicity::minimum_image`); each j is visited once.
    fn for_each_neighbour<F: FnMut(usize, Vector<D>, Real)>(&self, positions: &[Vector<D>], i: usize, f: F);
    /// Same for an arbitrary point x (all particles j with |x - x_j| < radius, including one at x itself;
    /// with periodic axes `x - x_j` is its nearest image, and x may lie anywhere).
    fn for_each_within<F: FnMut(usize, Vector<D>, Real)>(&self, positions: &[Vector<D>], x: &Vector<D>, f: F);

    /// The number of neighbours j != i of particle `i` closer than the radius (a convenience over
    /// [`NeighbourSearch::for_each_neighbour`]).
    fn neighbour_count(&self, positions: &[Vector<D>], i: usize) -> usize {
        let mut count = 0;
        self.for_each_neighbour(positions, i, |_, _, _| count += 1);
        count
    }
}

/// Below this many particles the passes of `update` run on the calling thread: handing a job
/// to the rayon pool costs more than the pass itself.
pub(crate) const PARALLEL_MIN_LEN: usize = 1 << 15;

/// Checks `radius` (m): positive and finite, with a normal (neither underflowing nor
/// overflowing) square, i.e. roughly 1e-154 m < radius < 1e154 m.
pub(crate) fn check_radius(radius: Real) -> Result<(), NeighbourError> {
    if radius > 0.0 && (radius * radius).is_normal() {
        Ok(())
    } else {
        Err(NeighbourError::InvalidRadius { radius })
    }
}

/// The component-wise minimum and maximum of `positions` (m), or `None` for an empty slice.
/// Errors with the lowest index of a non-finite position. Computed in parallel from
/// [`PARALLEL_MIN_LEN`] particles on; the result does not depend on the thread count (min and max
/// are exact).
pub(crate) fn bounding_box<const D: usize>(
    positions: &[Vector<D>],
) -> Result<Option<(Vector<D>, Vector<D>)>, NeighbourError> {
    if positions.is_empty() {
        return Ok(None);
    }
    let (lo, hi, finite) = if positions.len() < PARALLEL_MIN_LEN {
        bounding_box_serial(positions)
    } else {
        positions.par_chunks(PARALLEL_MIN_LEN / 2).map(bounding_box_serial).reduce(
            || ([Real::INFINITY; D], [Real::NEG_INFINITY; D], true),
            |a, b| {
                (
                    std::array::from_fn(|d| a.0[d].min(b.0[d])),
                    std::array::from_fn(|d| a.1[d].max(b.1[d])),
                    a.2 & b.2,
                )
            },
        )
    };
    if !finite {
        let index = positions
            .par_iter()
            .position_first(|x| !x.iter().all(|v| v.is_finite()))
            .expect("a non-finite position was seen");
        return Err(NeighbourError::NonFinitePosition {
            index,
            position: positions[index].iter().copied().collect(),
        });
    }
    Ok(Some((Vector::<D>::from(lo), Vector::<D>::from(hi))))
}

/// Minimum, maximum and all-finite flag of `positions`, one thread: plain loops over arrays,
/// which the compiler keeps in registers.
fn bounding_box_serial<const D: usize>(positions: &[Vector<D>]) -> ([Real; D], [Real; D], bool) {
    let mut lo = [Real::INFINITY; D];
    let mut hi = [Real::NEG_INFINITY; D];
    let mut finite = true;
    for x in positions {
        for d in 0..D {
            let v = x[d];
            lo[d] = lo[d].min(v);
            hi[d] = hi[d].max(v);
            finite &= v.is_finite();
        }
    }
    (lo, hi, finite)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounding_box_names_first_non_finite() {
        // Both the sequential and the parallel path.
        for n in [10_000, 4 * PARALLEL_MIN_LEN] {
            let mut p = vec![Vector::<2>::new(1.0, 2.0); n];
            let (a, b) = (n * 7 / 10, n * 9 / 10);
            p[a] = Vector::<2>::new(Real::INFINITY, 0.0);
            p[b] = Vector::<2>::new(0.0, Real::NAN);
            match bounding_box(&p) {
                Err(NeighbourError::NonFinitePosition { index, .. }) => assert_eq!(index, a),
                other => panic!("unexpected {other:?}"),
            }
            p[a] = Vector::<2>::new(-1.0, 5.0);
            p[b] = Vector::<2>::new(3.0, -2.0);
            let (lo, hi) = bounding_box(&p).unwrap().unwrap();
            assert_eq!(lo, Vector::<2>::new(-1.0, -2.0));
            assert_eq!(hi, Vector::<2>::new(3.0, 5.0));
        }
        assert!(bounding_box::<3>(&[]).unwrap().is_none());
    }

    #[test]
    fn radius_checks() {
        assert!(check_radius(1e-3).is_ok());
        for r in [0.0, -1.0, Real::NAN, Real::INFINITY, 1e-200, 1e-320, 1e200] {
            assert!(check_radius(r).is_err());
        }
    }
}
