//! The O(n^2) reference search.

use crate::{bounding_box, check_radius, NeighbourError, NeighbourSearch};
use sph_core::{Real, Vector};

/// Tests every particle against every other: O(n) per query, O(n^2) for all particles. The
/// reference the other searches are tested against, and a fine choice below a few hundred
/// particles. Neighbours are visited in increasing index order.
#[derive(Debug, Clone, Default)]
pub struct BruteForce {
    radius: Real,
    len: usize,
}

impl BruteForce {
    /// An empty search (radius 0 m until the first update).
    pub fn new() -> Self {
        Self::default()
    }
}

impl<const D: usize> NeighbourSearch<D> for BruteForce {
    fn update(&mut self, positions: &[Vector<D>], radius: Real) -> Result<(), NeighbourError> {
        check_radius(radius)?;
        bounding_box(positions)?;
        self.radius = radius;
        self.len = positions.len();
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
                let d = xi - xj;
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
            let d = x - xj;
            let r2 = d.norm_squared();
            if r2 < r2max {
                f(j, d, r2);
            }
        }
    }
}
