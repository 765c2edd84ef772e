//! The cell-linked list, built by counting sort into a contiguous per-cell index array.

use crate::{bounding_box, check_radius, NeighbourError, NeighbourSearch, PARALLEL_MIN_LEN};
use rayon::prelude::*;
use sph_core::{Real, Vector};

/// Relative enlargement of the cell edge over the search radius. It covers the rounding of the
/// cell coordinates `floor((x - min) / cell)` for grids of up to about 10^10 cells per axis,
/// so no pair closer than the radius can land two cells apart.
const CELL_MARGIN: Real = 1.0 / 65536.0;

/// Largest number of stencil rows, 3^(D-1) for D <= 3.
const MAX_ROWS: usize = 9;

/// Default cap on grid cells per particle: the grid may hold up to
/// `max(DEFAULT_CELLS_PER_PARTICLE * n, DEFAULT_MIN_CELL_LIMIT)` cells (padding included).
pub const DEFAULT_CELLS_PER_PARTICLE: usize = 8;

/// Default lower bound of the cell cap, whatever the particle count (1 Mi cells, 4 MiB of
/// cell starts).
pub const DEFAULT_MIN_CELL_LIMIT: usize = 1 << 20;

/// Cell-linked list over the bounding box of the particles, with cells of edge ≈ the search
/// radius, stored as one index array sorted by cell.
///
/// [`NeighbourSearch::update`] costs O(n + cells) and allocates nothing once the buffers have
/// reached their size. Its passes: bounding box and cell index of every particle (in parallel
/// with rayon from 2^15 particles on; pure per particle), then a sequential counting sort
/// (histogram, prefix sum, stable scatter), so the result never depends on the thread count.
/// Queries are O(particles in the 3^D stencil) and read-only, so any number of threads can
/// query at once.
///
/// Neighbours are visited stencil row by stencil row (increasing y, then z, offset), and within
/// a row in sorted order (cells by increasing x, particles of a cell by increasing index): an
/// order that depends on the positions only.
///
/// # Layout
///
/// The bounding box of the positions (recomputed on every update) is split into cubic cells of
/// edge `radius * (1 + 2^-16)` (the tiny margin makes the 3^D stencil provably complete under
/// floating-point rounding of the cell coordinates). One layer of always-empty padding cells
/// surrounds the grid, so the stencil of any particle stays inside the grid without bounds
/// checks. Cells are numbered row-major with x fastest: `cell = sum_d c_d * stride_d`,
/// `stride_0 = 1`.
///
/// `order` lists the particle indices cell by cell (a stable counting sort: within a cell, by
/// increasing particle index); `starts[c]..starts[c + 1]` is the slice of cell `c`. Because x is
/// the fastest axis, the three cells `c - 1, c, c + 1` of one x-row are contiguous in `order`, so
/// the 3^D stencil is only 3^(D-1) contiguous ranges: 3 in 2D, 9 in 3D.
///
/// When the caller has permuted its particles with [`CellList::cell_order`] and updated again,
/// `order` is the identity; the structure detects it and then walks positions directly, with no
/// indirection, sequentially in memory.
///
/// # Periodicity (not implemented)
///
/// The design leaves room for periodic axes: the padding layer of a periodic axis would be
/// replaced by a wrap of the cell coordinate (`c = 0` reads cell `n_d`, `c = n_d + 1` reads
/// cell 1), and each stencil row would carry a shift vector (± the period) added to `x_i - x_j`.
/// The rows are already precomputed per update (`rows`), which is where the wrap and shift go.
/// Along a periodic x axis a row whose three cells straddle the wrap splits into two ranges.
#[derive(Debug, Clone)]
pub struct CellList<const D: usize> {
    /// Search radius of the last update, m.
    radius: Real,
    /// `radius^2`, m^2.
    radius2: Real,
    /// Cell edge, m.
    cell_size: Real,
    /// `1 / cell_size`, 1/m.
    inv_cell: Real,
    /// Lower corner of the bounding box (= lower corner of interior cell (1, 1, ..)), m.
    min: Vector<D>,
    /// Cells per axis, the two padding cells included.
    dims: [usize; D],
    /// Linear-index stride of each axis (`strides[0] = 1`).
    strides: [usize; D],
    /// Linear offsets of the centre cells of the 3^(D-1) stencil rows, increasing.
    rows: [isize; MAX_ROWS],
    /// Number of valid entries of `rows`.
    n_rows: usize,
    /// Cell of each particle, by particle index.
    cell_of: Vec<u32>,
    /// `starts[c]..starts[c + 1]` is the range of cell `c` in `order` (length `cells + 2`).
    starts: Vec<u32>,
    /// Particle indices sorted by cell.
    order: Vec<u32>,
    /// Whether `order` is the identity (particles already sorted by cell).
    identity: bool,
    /// Number of particles of the last update.
    len: usize,
    /// Cap on cells per particle.
    cells_per_particle: usize,
    /// Lower bound of the cell cap.
    min_cell_limit: usize,
}

impl<const D: usize> Default for CellList<D> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const D: usize> CellList<D> {
    /// An empty cell list (radius 0 m until the first update) with the default cell cap
    /// `max(8 n, 2^20)`.
    pub fn new() -> Self {
        const { assert!(D == 1 || D == 2 || D == 3, "CellList supports D = 1, 2 and 3") };
        let mut list = Self {
            radius: 0.0,
            radius2: 0.0,
            cell_size: 0.0,
            inv_cell: 0.0,
            min: Vector::<D>::zeros(),
            dims: [3; D],
            strides: [0; D],
            rows: [0; MAX_ROWS],
            n_rows: 0,
            cell_of: Vec::new(),
            starts: Vec::new(),
            order: Vec::new(),
            identity: true,
            len: 0,
            cells_per_particle: DEFAULT_CELLS_PER_PARTICLE,
            min_cell_limit: DEFAULT_MIN_CELL_LIMIT,
        };
        list.set_grid(Vector::<D>::zeros(), [3; D]);
        list.starts.resize(list.cell_count() + 2, 0);
        list
    }

    /// Sets the cap on the grid size: an update fails with [`NeighbourError::TooManyCells`] when
    /// the grid (padding included) would need more than `max(cells_per_particle * n, minimum)`
    /// cells for `n` particles. The cap is always at most `u32::MAX - 2`.
    pub fn with_cell_limit(mut self, cells_per_particle: usize, minimum: usize) -> Self {
        self.cells_per_particle = cells_per_particle;
        self.min_cell_limit = minimum;
        self
    }

    /// The largest number of cells allowed for `n` particles.
    pub fn cell_limit(&self, n: usize) -> usize {
        self.cells_per_particle.saturating_mul(n).max(self.min_cell_limit).min(u32::MAX as usize - 2)
    }

    /// The permutation that sorts the particles by cell: new index `k` holds old particle
    /// `order[k]`, the convention of `sph_core::ParticleSet::permute`. After permuting the
    /// particles with it and updating again, this is the identity and neighbour iteration walks
    /// memory sequentially.
    pub fn cell_order(&self) -> &[u32] {
        &self.order
    }

    /// Whether [`CellList::cell_order`] is the identity, i.e. the particles are already sorted
    /// by cell (the fast path of the queries).
    pub fn is_sorted_by_cell(&self) -> bool {
        self.identity
    }

    /// Number of cells of the grid, the padding layer included.
    pub fn cell_count(&self) -> usize {
        self.dims.iter().product()
    }

    /// Cells per axis, the two padding cells included.
    pub fn grid_dims(&self) -> [usize; D] {
        self.dims
    }

    /// Cell edge, m: the radius of the last update times `1 + 2^-16`.
    pub fn cell_size(&self) -> Real {
        self.cell_size
    }

    /// Number of particles of the last update.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the last update had no particles.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The linear index of the cell holding particle `i`.
    pub fn cell_of(&self, i: usize) -> usize {
        self.cell_of[i] as usize
    }

    /// The particles of cell `cell` (a linear index below [`CellList::cell_count`]), by
    /// increasing index.
    pub fn cell_particles(&self, cell: usize) -> &[u32] {
        &self.order[self.starts[cell] as usize..self.starts[cell + 1] as usize]
    }

    /// Sets origin, dimensions, strides and stencil rows.
    fn set_grid(&mut self, min: Vector<D>, dims: [usize; D]) {
        self.min = min;
        self.dims = dims;
        let mut stride = 1;
        for (s, &n) in self.strides.iter_mut().zip(&dims) {
            *s = stride;
            stride *= n;
        }
        self.n_rows = 3usize.pow(D as u32 - 1);
        for r in 0..self.n_rows {
            let mut t = r;
            let mut offset = 0isize;
            for d in 1..D {
                offset += ((t % 3) as isize - 1) * self.strides[d] as isize;
                t /= 3;
            }
            self.rows[r] = offset;
        }
    }

    /// The cell coordinate (padding-shifted, so interior cells are 1..=n_d) of `x` along axis
    /// `d`, as a float, unclamped.
    #[inline(always)]
    fn coordinate(&self, x: Real, d: usize) -> Real {
        ((x - self.min[d]) * self.inv_cell).floor() + 1.0
    }

    /// Visits the particles of the contiguous sorted range `lo..hi`, skipping `skip`.
    #[inline(always)]
    fn visit_range<F: FnMut(usize, Vector<D>, Real)>(
        &self,
        positions: &[Vector<D>],
        x: &Vector<D>,
        lo: usize,
        hi: usize,
        skip: usize,
        f: &mut F,
    ) {
        let r2max = self.radius2;
        if self.identity {
            for (j, xj) in (lo..hi).zip(&positions[lo..hi]) {
                let d = x - xj;
                let r2 = d.norm_squared();
                if r2 < r2max && j != skip {
                    f(j, d, r2);
                }
            }
        } else {
            for &j in &self.order[lo..hi] {
                let j = j as usize;
                let d = x - positions[j];
                let r2 = d.norm_squared();
                if r2 < r2max && j != skip {
                    f(j, d, r2);
                }
            }
        }
    }
}

impl<const D: usize> NeighbourSearch<D> for CellList<D> {
    fn update(&mut self, positions: &[Vector<D>], radius: Real) -> Result<(), NeighbourError> {
        check_radius(radius)?;
        let n = positions.len();
        if n > u32::MAX as usize {
            return Err(NeighbourError::TooManyParticles { count: n, max: u32::MAX as usize });
        }
        let bbox = bounding_box(positions)?;
        let cell_size = radius * (1.0 + CELL_MARGIN);
        let inv_cell = 1.0 / cell_size;
        let (min, dims) = match bbox {
            None => (Vector::<D>::zeros(), [3; D]),
            Some((lo, hi)) => {
                let mut dims_f = [0.0; D];
                for d in 0..D {
                    // Interior cells: floor(extent / cell) + 1; the same formula as `coordinate`
                    // (monotone rounding), so the particle at `hi` lands in the last one.
                    dims_f[d] = ((hi[d] - lo[d]) * inv_cell).floor() + 3.0;
                }
                let cells: f64 = dims_f.iter().product();
                let limit = self.cell_limit(n);
                if cells.is_nan() || cells > limit as f64 {
                    return Err(NeighbourError::TooManyCells {
                        particles: n,
                        extent: (hi - lo).iter().copied().collect(),
                        cell_size,
                        cells,
                        limit,
                    });
                }
                (lo, dims_f.map(|v| v as usize))
            }
        };

        self.radius = radius;
        self.radius2 = radius * radius;
        self.cell_size = cell_size;
        self.inv_cell = inv_cell;
        self.len = n;
        self.set_grid(min, dims);
        let n_cells = self.cell_count();

        // Linear cell index of a particle. `(x - min) * inv_cell >= 0` inside the bounding box,
        // so truncation is the floor of `coordinate` (and much cheaper than a libm `floor` call
        // on x86-64 without SSE4.1).
        let (min, inv_cell, strides) = (self.min, self.inv_cell, self.strides);
        let cell_index = move |x: &Vector<D>| -> u32 {
            let mut c = 0usize;
            for d in 0..D {
                c += (((x[d] - min[d]) * inv_cell) as usize + 1) * strides[d];
            }
            c as u32
        };

        // Counting sort: counts at `c + 2`, prefix sum, then a stable scatter that advances
        // `starts[c + 1]` from the start of `c` to the start of `c + 1`.
        let starts = &mut self.starts;
        starts.clear();
        starts.resize(n_cells + 2, 0);
        let cell_of = &mut self.cell_of;
        cell_of.clear();
        if n < PARALLEL_MIN_LEN {
            for x in positions {
                let c = cell_index(x);
                cell_of.push(c);
                starts[c as usize + 2] += 1;
            }
        } else {
            // Cell of every particle in parallel (pure per particle, so deterministic).
            cell_of.par_extend(positions.par_iter().with_min_len(PARALLEL_MIN_LEN / 2).map(cell_index));
            for &c in cell_of.iter() {
                starts[c as usize + 2] += 1;
            }
        }
        let mut sum = 0u32;
        for s in starts.iter_mut() {
            sum += *s;
            *s = sum;
        }
        let order = &mut self.order;
        order.clear();
        order.resize(n, 0);
        let mut identity = true;
        for (i, &c) in cell_of.iter().enumerate() {
            let slot = &mut starts[c as usize + 1];
            identity &= *slot as usize == i;
            order[*slot as usize] = i as u32;
            *slot += 1;
        }
        self.identity = identity;
        Ok(())
    }

    fn radius(&self) -> Real {
        self.radius
    }

    #[inline]
    fn for_each_neighbour<F: FnMut(usize, Vector<D>, Real)>(
        &self,
        positions: &[Vector<D>],
        i: usize,
        mut f: F,
    ) {
        assert_eq!(positions.len(), self.len, "positions must be the slice passed to update");
        let xi = positions[i];
        let c = self.cell_of[i] as usize;
        for &row in &self.rows[..self.n_rows] {
            // The padding layer keeps `centre - 1` and `centre + 2` inside `0..=cells`.
            let centre = c.wrapping_add_signed(row);
            let lo = self.starts[centre - 1] as usize;
            let hi = self.starts[centre + 2] as usize;
            self.visit_range(positions, &xi, lo, hi, i, &mut f);
        }
    }

    fn for_each_within<F: FnMut(usize, Vector<D>, Real)>(
        &self,
        positions: &[Vector<D>],
        x: &Vector<D>,
        mut f: F,
    ) {
        assert_eq!(positions.len(), self.len, "positions must be the slice passed to update");
        if self.len == 0 || !x.iter().all(|v| v.is_finite()) {
            return;
        }
        // Stencil clamped to the interior cells (x may lie anywhere, outside the box too).
        let mut lo = [0usize; D];
        let mut hi = [0usize; D];
        for d in 0..D {
            let c = self.coordinate(x[d], d);
            let l = (c - 1.0).max(1.0);
            let h = (c + 1.0).min((self.dims[d] - 2) as Real);
            if l > h {
                return;
            }
            lo[d] = l as usize;
            hi[d] = h as usize;
        }
        // Odometer over the rows (axes 1..D), each row one contiguous range along x.
        let mut idx = lo;
        loop {
            let base: usize = (1..D).map(|d| idx[d] * self.strides[d]).sum();
            let a = self.starts[base + lo[0]] as usize;
            let b = self.starts[base + hi[0] + 1] as usize;
            self.visit_range(positions, x, a, b, usize::MAX, &mut f);
            let mut d = 1;
            loop {
                if d == D {
                    return;
                }
                if idx[d] < hi[d] {
                    idx[d] += 1;
                    break;
                }
                idx[d] = lo[d];
                d += 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_has_padding_and_rows_are_increasing() {
        let mut cl = CellList::<3>::new();
        let p = vec![Vector::<3>::new(0.0, 0.0, 0.0), Vector::<3>::new(2.5, 0.5, 1.0)];
        cl.update(&p, 1.0).unwrap();
        // z extent 1.0 is a hair under one cell of edge 1 + 2^-16: one interior cell.
        assert_eq!(cl.grid_dims(), [5, 3, 3]);
        assert_eq!(cl.cell_count(), 45);
        assert_eq!(cl.n_rows, 9);
        assert!(cl.rows[..9].windows(2).all(|w| w[0] < w[1]));
        assert_eq!(cl.cell_of(0), 1 + 5 + 15);
        assert_eq!(cl.cell_of(1), 3 + 5 + 15);
        assert_eq!(cl.cell_particles(cl.cell_of(1)), &[1]);
    }

    #[test]
    fn no_reallocation_once_capacity_reached() {
        // Below and above the parallel threshold.
        for n in [1000, 2 * PARALLEL_MIN_LEN] {
            let mut cl = CellList::<2>::new();
            let p: Vec<_> =
                (0..n).map(|k| Vector::<2>::new((k % 200) as Real * 0.1, (k / 200) as Real * 0.1)).collect();
            cl.update(&p, 0.25).unwrap();
            let ptrs = (cl.cell_of.as_ptr(), cl.starts.as_ptr(), cl.order.as_ptr());
            for _ in 0..3 {
                cl.update(&p, 0.25).unwrap();
            }
            // A smaller set reuses the buffers too.
            cl.update(&p[..n / 2], 0.25).unwrap();
            assert_eq!(ptrs, (cl.cell_of.as_ptr(), cl.starts.as_ptr(), cl.order.as_ptr()));
        }
    }

    /// Cases found by search where `floor(x / cell)` of two points closer than the radius differs
    /// by 2 when the cell edge is exactly the radius (rounding at power-of-two cell coordinates);
    /// the cell margin makes them neighbours again.
    #[test]
    fn rounding_at_cell_boundaries_needs_the_margin() {
        for (r, xa, xb) in [
            (0.4323690001116996, 3.458952000893597, 3.8913210010052963),
            (0.48445631752242335, 7.751301080358773, 8.235757397881196),
            (0.9449078806283203, 1935.1713395267998, 1936.116247407428),
        ] {
            assert!((xb - xa) * (xb - xa) < r * r);
            let p = [Vector::<2>::zeros(), Vector::<2>::new(xa, 0.0), Vector::<2>::new(xb, 0.0)];
            let mut cl = CellList::<2>::new();
            cl.update(&p, r).unwrap();
            let mut found = Vec::new();
            cl.for_each_neighbour(&p, 1, |j, _, _| found.push(j));
            assert!(found.contains(&2), "r = {r}: {found:?}");
            found.clear();
            cl.for_each_within(&p, &p[2], |j, _, _| found.push(j));
            assert!(found.contains(&1), "r = {r}: {found:?}");
        }
    }

    #[test]
    fn far_particle_exceeds_cell_limit() {
        let mut cl = CellList::<3>::new();
        let p = vec![Vector::<3>::zeros(), Vector::<3>::new(1e3, 1e3, 1e3)];
        let err = cl.update(&p, 1e-2).unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, NeighbourError::TooManyCells { particles: 2, limit: 1048576, .. }), "{msg}");
        assert!(msg.contains("1048576") && msg.contains("1000"), "{msg}");
        // A tiny radius overflows the cell count to infinity: still a clean error.
        assert!(cl.update(&p, 1e-300).is_err());
    }
}
