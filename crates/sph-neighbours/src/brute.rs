//! The O(n^2) reference search.

use crate::{bounding_box, check_radius, NeighbourError, NeighbourSearch};
use sph_core::{Periodicity, Real, Vector};

/// Tests every particle against every other: O(n) per query, O(n^2) for all particles. The
/// reference the other searches are tested against, and a fine choice below a few hundred
/// particles. Neighbours are visited in increasing index order.
///
/// With periodic axes ([`BruteForce::set_periodicity`]) the pair vector is the nearest image
/// `Periodicity::minimum_image(x_i - x_j)`. Any valid period is accepted (no minimum length:
/// unlike the cell list, brute force has no stencil that could visit a cell twice).
#[derive(Debug, Clone)]
pub struct BruteForce<const D: usize> {
    radius: Real,
    len: usize,
    /// Periodicity set by [`BruteForce::set_periodicity`], applied by the next update.
    periodicity: Periodicity<D>,
    /// Periodicity of the last successful update, the one the queries apply.
    active: Periodicity<D>,
}

impl<const D: usize> Default for BruteForce<D> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const D: usize> BruteForce<D> {
    /// An empty search (radius 0 m until the first update), no periodic axis.
    pub fn new() -> Self {
        Self { radius: 0.0, len: 0, periodicity: Periodicity::none(), active: Periodicity::none() }
    }

    /// Sets the periodic axes. It takes effect at the next [`NeighbourSearch::update`], which
    /// errors with [`NeighbourError::InvalidPeriodicity`] if `p` fails `Periodicity::validate`.
    pub fn set_periodicity(&mut self, p: Periodicity<D>) {
        self.periodicity = p;
    }

    /// The periodicity set by [`BruteForce::set_periodicity`] (default: none).
    pub fn periodicity(&self) -> Periodicity<D> {
        self.periodicity
    }

    /// The pair vector `x - y`, to the nearest image on periodic axes.
    #[inline(always)]
    fn pair(&self, x: &Vector<D>, y: &Vector<D>) -> Vector<D> {
        self.active.minimum_image(x - y)
    }
}

impl<const D: usize> NeighbourSearch<D> for BruteForce<D> {
    fn update(&mut self, positions: &[Vector<D>], radius: Real) -> Result<(), NeighbourError> {
        check_radius(radius)?;
        self.periodicity.validate().map_err(|message| NeighbourError::InvalidPeriodicity { message })?;
        bounding_box(positions)?;
        self.radius = radius;
        self.len = positions.len();
        self.active = self.periodicity;
        Ok(())
    }

    fn radius(&self) -> Real {
        self.radius
    }

    fn for_each_neighbour<F: FnMut(usize, Vector<D>, Real)>(
        &self,
        positions: &[Vector<D>],
        i: usize,
        mut f: F,
    ) {
        assert_eq!(positions.len(), self.len, "positions must be the slice passed to update");
        let xi = positions[i];
        let r2max = self.radius * self.radius;
        for (j, xj) in positions.iter().enumerate() {
            if j != i {
                let d = self.pair(&xi, xj);
                let r2 = d.norm_squared();
                if r2 < r2max {
                    f(j, d, r2);
                }
            }
        }
    }

    fn for_each_within<F: FnMut(usize, Vector<D>, Real)>(
        &self,
        positions: &[Vector<D>],
        x: &Vector<D>,
        mut f: F,
    ) {
        assert_eq!(positions.len(), self.len, "positions must be the slice passed to update");
        let r2max = self.radius * self.radius;
        for (j, xj) in positions.iter().enumerate() {
            let d = self.pair(x, xj);
            let r2 = d.norm_squared();
            if r2 < r2max {
                f(j, d, r2);
            }
        }
    }
}
