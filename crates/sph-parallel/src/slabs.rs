//! Slabs along one axis: rank r owns the particles with cut[r-1] <= x < cut[r] (the first
//! and last slabs are open-ended). The cuts balance the particle count, from a histogram
//! along the axis that every rank computes the same way.

use crate::ParallelError;
use sph_core::Real;

/// Bins of the histogram the cuts are placed on, per rank.
const BINS_PER_RANK: usize = 256;

/// A decomposition into slabs along one axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Slabs {
    axis: usize,
    cuts: Vec<Real>,
}

impl Slabs {
    /// Slabs with the given cuts (ascending, one fewer than the ranks).
    pub fn new(axis: usize, cuts: Vec<Real>) -> Result<Self, ParallelError> {
        if let Some(w) = cuts.windows(2).find(|w| w[0].partial_cmp(&w[1]) != Some(std::cmp::Ordering::Less)) {
            return Err(ParallelError::Decomposition(format!(
                "cuts {} and {} along axis {axis} are not ascending",
                w[0], w[1]
            )));
        }
        if let Some(c) = cuts.iter().find(|c| !c.is_finite()) {
            return Err(ParallelError::Decomposition(format!("cut {c} along axis {axis} is not finite")));
        }
        Ok(Self { axis, cuts })
    }

    /// The axis the slabs are cut along.
    pub fn axis(&self) -> usize {
        self.axis
    }

    /// The cuts, ascending.
    pub fn cuts(&self) -> &[Real] {
        &self.cuts
    }

    /// The number of slabs.
    pub fn len(&self) -> usize {
        self.cuts.len() + 1
    }

    /// Never: there is at least one slab.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The rank that owns a particle at coordinate `x` along the axis.
    pub fn owner(&self, x: Real) -> usize {
        self.cuts.partition_point(|&c| c <= x)
    }

    /// The lower and upper bounds of slab `r` (infinite at the ends).
    pub fn bounds(&self, r: usize) -> (Real, Real) {
        let lo = if r == 0 { Real::NEG_INFINITY } else { self.cuts[r - 1] };
        let hi = self.cuts.get(r).copied().unwrap_or(Real::INFINITY);
        (lo, hi)
    }

    /// The distance along the axis from `x` to slab `r` (0 inside it).
    pub fn distance(&self, r: usize, x: Real) -> Real {
        let (lo, hi) = self.bounds(r);
        (lo - x).max(x - hi).max(0.0)
    }

    /// Cuts that give each of `ranks` slabs the same share of the counts, from a histogram
    /// of `counts` over equal bins spanning `lo .. hi`: cut r sits at the bin edge nearest to
    /// where the running count reaches r/ranks of the total.
    pub fn balanced(
        axis: usize,
        lo: Real,
        hi: Real,
        counts: &[Real],
        ranks: usize,
    ) -> Result<Self, ParallelError> {
        let total: Real = counts.iter().sum();
        let width = (hi - lo) / counts.len() as Real;
        let mut cuts = Vec::with_capacity(ranks.saturating_sub(1));
        let mut running = 0.0;
        let mut bin = 0;
        let mut edges = vec![0];
        for r in 1..ranks {
            let target = total * r as Real / ranks as Real;
            while bin < counts.len() && running + counts[bin] <= target {
                running += counts[bin];
                bin += 1;
            }
            // The edge nearer the target: before or after the bin that crosses it.
            if bin < counts.len() && (running + counts[bin] - target) < (target - running) {
                running += counts[bin];
                bin += 1;
            }
            edges.push(bin);
            cuts.push(lo + width * bin as Real);
        }
        edges.push(counts.len());
        let empty = edges.windows(2).position(|w| counts[w[0]..w[1]].iter().sum::<Real>() == 0.0);
        if let Some(r) = empty {
            return Err(ParallelError::Decomposition(format!(
                "{ranks} slabs along axis {axis} over {lo} .. {hi} m leave slab {r} without particles: use fewer ranks"
            )));
        }
        Self::new(axis, cuts)
    }

    /// The histogram bins for `ranks` ranks.
    pub fn bins(ranks: usize) -> usize {
        BINS_PER_RANK * ranks.max(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn owners_follow_the_cuts_with_each_cut_in_the_upper_slab() {
        let s = Slabs::new(0, vec![1.0, 2.5]).unwrap();
        assert_eq!(
            (s.owner(-9.0), s.owner(0.999), s.owner(1.0), s.owner(2.4), s.owner(2.5), s.owner(9.0)),
            (0, 0, 1, 1, 2, 2)
        );
        assert_eq!(s.distance(1, 0.5), 0.5);
        assert_eq!(s.distance(1, 3.0), 0.5);
        assert_eq!(s.distance(1, 2.0), 0.0);
        assert_eq!(s.distance(0, -5.0), 0.0);
        assert!(Slabs::new(0, vec![2.0, 1.0]).is_err());
    }

    #[test]
    fn balanced_cuts_split_the_count_evenly() {
        // 3/4 of the particles in the first half: two ranks cut at 1/3 of the span.
        let mut counts = vec![3.0; 300];
        counts.extend(vec![1.0; 300]);
        let s = Slabs::balanced(0, 0.0, 6.0, &counts, 2).unwrap();
        assert!((s.cuts()[0] - 2.0 / 3.0 * 3.0).abs() <= 0.01 + 1e-12, "{:?}", s.cuts());
        let even = Slabs::balanced(0, 0.0, 4.0, &[1.0; 400], 4).unwrap();
        for (c, want) in even.cuts().iter().zip([1.0, 2.0, 3.0]) {
            assert!((c - want).abs() < 1e-12, "{:?}", even.cuts());
        }
        // All in one bin: the second cut cannot be above the first.
        let mut one = vec![0.0; 400];
        one[7] = 10.0;
        let e = Slabs::balanced(0, 0.0, 4.0, &one, 3).unwrap_err().to_string();
        assert!(e.contains("leave slab 0 without particles"), "{e}");
    }
}
