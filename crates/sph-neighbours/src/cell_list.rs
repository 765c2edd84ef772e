//! The cell-linked list, built by counting sort into a contiguous per-cell index array.

use crate::{bounding_box, check_radius, NeighbourError, NeighbourSearch, PARALLEL_MIN_LEN};
use rayon::prelude::*;
use sph_core::{Periodicity, Real, Vector, REMOVED};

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
/// # Periodic axes
///
/// [`CellList::set_periodicity`] makes axes periodic from the next update on (default: none).
/// A pair (i, j) is then a neighbour when the nearest image `r_ij =
/// Periodicity::minimum_image(x_i - x_j)` is shorter than the radius, and the callbacks receive
/// that `r_ij` and its squared norm. Every pair is visited exactly once per query.
///
/// On a periodic axis `d` of period `L` the grid spans exactly the period: `n_d = floor(L /
/// (radius * (1 + 2^-16)))` cells of edge `L / n_d >= radius * (1 + 2^-16)` starting at the
/// period's origin, with no padding; a particle's cell coordinate is `floor((x - origin) /
/// edge)` wrapped into `0..n_d` (`rem_euclid`), so positions need not be folded into the period
/// (the solver folds them once per step; in between they may drift a few cells outside). The
/// stencil coordinates `c - 1, c, c + 1` wrap too; they are three distinct cells because an
/// update refuses `n_d < 3` with [`NeighbourError::PeriodTooShort`] (and an invalid
/// periodicity with [`NeighbourError::InvalidPeriodicity`]). Along a periodic x axis a stencil
/// row that straddles the wrap is visited as two contiguous ranges (cells in increasing
/// order). Non-periodic axes keep the bounding box and the padding layer. Because positions
/// may sit outside the period, the image is not a property of the stencil row: the nearest
/// image is taken per pair. One shortcut: when every position of the update lies inside the
/// period and every period holds at least 4 cells, a stencil away from the wrap (cell
/// coordinates `1..=n_d - 2` on the periodic axes, and for a point query the point inside the
/// period) takes the raw pair vectors, which are then exactly the nearest images of every pair
/// within the radius; the results are bitwise the same. As for the bounding box, the rounding
/// argument of the margin holds for positions within about 10^10 cells of the period.
///
/// The periodic queries are a separate branch (taken once per query); without a periodic axis
/// the update and the queries run the code they ran before periodicity existed.
#[derive(Debug, Clone)]
pub struct CellList<const D: usize> {
    /// Search radius of the last update, m.
    radius: Real,
    /// `radius^2`, m^2.
    radius2: Real,
    /// Cell edge, m (on non-periodic axes).
    cell_size: Real,
    /// `1 / cell_size`, 1/m.
    inv_cell: Real,
    /// Lower corner of the bounding box (= lower corner of interior cell (1, 1, ..)) on
    /// non-periodic axes, the period's origin (= lower corner of cell 0) on periodic ones, m.
    min: Vector<D>,
    /// Cells per axis: the two padding cells included on non-periodic axes, `n_d` on periodic ones.
    dims: [usize; D],
    /// Linear-index stride of each axis (`strides[0] = 1`).
    strides: [usize; D],
    /// Linear offsets of the centre cells of the 3^(D-1) stencil rows, increasing (used
    /// without periodic axes only).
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
    /// Periodicity set by [`CellList::set_periodicity`], applied by the next update.
    periodicity: Periodicity<D>,
    /// Periodicity of the grid of the last successful update: the one the queries use.
    active: Periodicity<D>,
    /// Whether `active` has a periodic axis (selects the periodic query branch).
    periodic: bool,
    /// Whether every position of the last update lies inside the period on every periodic
    /// axis and every period holds at least 4 cells. Then a stencil away from the wrap
    /// (coordinates 1..=n_d - 2 on the periodic axes) can use the raw pair vectors: a raw
    /// component is then below 2 cell edges <= L/2, so the raw vector is its own nearest image
    /// whenever either is shorter than the radius.
    folded: bool,
    /// Inverse cell edge per axis, 1/m: `inv_cell` on non-periodic axes, `n_d / L_d` on
    /// periodic ones (periodic branch only).
    inv_axis: [Real; D],
    /// How far the particles have moved together since the update, m ([`CellList::set_drift`]):
    /// a query around x looks in the cells around x - drift. Zero after an update, and always
    /// zero on periodic axes.
    drift: Vector<D>,
}

/// The cell coordinates a stencil visits along one axis: up to two contiguous ranges
/// `a..b`, in increasing order.
#[derive(Debug, Clone, Copy)]
struct AxisCells {
    ranges: [(usize, usize); 2],
    len: usize,
}

impl AxisCells {
    const EMPTY: Self = Self { ranges: [(0, 0); 2], len: 0 };

    #[inline(always)]
    fn one(a: usize, b: usize) -> Self {
        Self { ranges: [(a, b), (0, 0)], len: 1 }
    }

    /// `c - 1, c, c + 1` wrapped into `0..n` (`n >= 3`, `c < n`).
    #[inline(always)]
    fn wrapped(c: usize, n: usize) -> Self {
        if n == 3 {
            Self::one(0, 3)
        } else if c == 0 {
            Self { ranges: [(0, 2), (n - 1, n)], len: 2 }
        } else if c == n - 1 {
            Self { ranges: [(0, 1), (n - 2, n)], len: 2 }
        } else {
            Self::one(c - 1, c + 2)
        }
    }

    #[inline(always)]
    fn ranges(&self) -> &[(usize, usize)] {
        &self.ranges[..self.len]
    }
}

/// The cell coordinate `floor(u)` wrapped into `0..n`. Truncation is the floor for `u >= 0`
/// (the common case: positions inside the period); `as` saturates, so any finite `u` gives a
/// cell.
#[inline(always)]
fn wrap_coordinate(u: Real, n: usize) -> usize {
    let mut k = if u >= 0.0 { u as i64 } else { u.floor() as i64 };
    let n = n as i64;
    if !(0..n).contains(&k) {
        k = k.rem_euclid(n);
    }
    k as usize
}

impl<const D: usize> Default for CellList<D> {
    fn default() -> Self {
        Self::new()
    }
}

/// Where an update puts the cells: the lower corner, the cells per axis and whether every
/// position lay inside the period (see `CellList::folded`).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Grid<const D: usize> {
    min: Vector<D>,
    dims: [usize; D],
    folded: bool,
}

impl<const D: usize> CellList<D> {
    /// The grid of the last update.
    fn grid(&self) -> Grid<D> {
        Grid { min: self.min, dims: self.dims, folded: self.folded }
    }

    /// Declares that the particles have moved by about `drift` together since the update
    /// (m; a Verlet list whose particles all moved within half its skin of `drift`): the
    /// queries around a point ([`NeighbourSearch::for_each_within`]) then look in the cells
    /// around the point less `drift`, where the particles now near it were binned. The
    /// components on periodic axes are ignored (taken as zero). Queries by particle
    /// ([`NeighbourSearch::for_each_neighbour`]) look around the particle's own cell, which
    /// moved with it, and do not use it.
    pub fn set_drift(&mut self, drift: Vector<D>) {
        self.drift =
            Vector::<D>::from_fn(|d, _| if self.active.is_axis_periodic(d) { 0.0 } else { drift[d] });
    }

    /// The drift the queries around a point allow for ([`CellList::set_drift`]), m.
    pub fn drift(&self) -> Vector<D> {
        self.drift
    }

    /// Follows a removal without a new update: drops the particles that `map` marks
    /// [`sph_core::REMOVED`] and renumbers the rest (`map[old] = new`, increasing over the
    /// kept ones), so the list is what an update with `kept` (the positions of the last update
    /// that were kept, in their new order) would make: the same cells, and in each the
    /// particles in index order. Returns false and changes nothing where that update
    /// would lay another grid (a removed particle bounded the box), or the periodicity has been
    /// set anew since (or it would fail: the update then says why), or `map` and `kept` do not
    /// fit the last update.
    pub fn follow_removals(&mut self, map: &[u32], kept: &[Vector<D>]) -> bool {
        if map.len() != self.len || map.iter().filter(|&&m| m != REMOVED).count() != kept.len() {
            return false;
        }
        let same = self.plan(kept, self.radius).is_ok_and(|g| g == self.grid());
        if self.periodicity != self.active || !same {
            return false;
        }
        let mut w = 0;
        for (i, &m) in map.iter().enumerate() {
            if m != REMOVED {
                debug_assert_eq!(m as usize, w, "the kept particles keep their order");
                self.cell_of[w] = self.cell_of[i];
                w += 1;
            }
        }
        self.cell_of.truncate(w);
        // The cells' ranges in `order` (`starts[c]..starts[c + 1]`), each filtered in place.
        let (mut w, mut identity, mut begin) = (0usize, true, 0usize);
        for c in 0..self.starts.len() - 1 {
            let end = self.starts[c + 1] as usize;
            for k in begin..end {
                let j = map[self.order[k] as usize];
                if j != REMOVED {
                    identity &= j as usize == w;
                    self.order[w] = j;
                    w += 1;
                }
            }
            self.starts[c + 1] = w as u32;
            begin = end;
        }
        self.order.truncate(w);
        self.identity = identity;
        self.len = w;
        true
    }

    /// The grid an update for `positions` and `radius` lays (with the periodicity set by
    /// [`CellList::set_periodicity`]), or why it cannot.
    fn plan(&self, positions: &[Vector<D>], radius: Real) -> Result<Grid<D>, NeighbourError> {
        check_radius(radius)?;
        let periodicity = self.periodicity;
        periodicity.validate().map_err(|message| NeighbourError::InvalidPeriodicity { message })?;
        let n = positions.len();
        if n > u32::MAX as usize {
            return Err(NeighbourError::TooManyParticles { count: n, max: u32::MAX as usize });
        }
        let cell_size = radius * (1.0 + CELL_MARGIN);
        let inv_cell = 1.0 / cell_size;
        // Cells of each periodic axis: exactly the period, edges >= cell_size.
        let mut periodic_cells = [0.0; D];
        for (d, cells) in periodic_cells.iter_mut().enumerate() {
            if let Some(length) = periodicity.length[d] {
                *cells = (length / cell_size).floor();
                if *cells < 3.0 {
                    return Err(NeighbourError::PeriodTooShort { axis: d, length, radius });
                }
            }
        }
        let periodic = periodicity.is_periodic();
        let bbox = bounding_box(positions)?;
        let (min, dims) = match bbox {
            None if !periodic => (Vector::<D>::zeros(), [3; D]),
            _ => {
                let (lo, hi) = bbox.unwrap_or((Vector::<D>::zeros(), Vector::<D>::zeros()));
                let mut min = lo;
                let mut dims_f = [0.0; D];
                for d in 0..D {
                    if periodicity.is_axis_periodic(d) {
                        min[d] = periodicity.origin[d];
                        dims_f[d] = periodic_cells[d];
                    } else {
                        // Interior cells: floor(extent / cell) + 1; the same formula as
                        // `coordinate` (monotone rounding), so the particle at `hi` lands in
                        // the last one.
                        dims_f[d] = ((hi[d] - lo[d]) * inv_cell).floor() + 3.0;
                    }
                }
                let cells: f64 = dims_f.iter().product();
                let limit = self.cell_limit(n);
                if cells.is_nan() || cells > limit as f64 {
                    return Err(NeighbourError::TooManyCells {
                        particles: n,
                        extent: (0..D).map(|d| periodicity.length[d].unwrap_or(hi[d] - lo[d])).collect(),
                        cell_size,
                        cells,
                        limit,
                    });
                }
                (min, dims_f.map(|v| v as usize))
            }
        };
        let folded = (0..D).all(|d| match periodicity.length[d] {
            None => true,
            Some(length) => {
                dims[d] >= 4
                    && bbox.is_none_or(|(lo, hi)| {
                        lo[d] >= periodicity.origin[d] && hi[d] < periodicity.origin[d] + length
                    })
            }
        });
        Ok(Grid { min, dims, folded })
    }

    /// An empty cell list (radius 0 m until the first update) with the default cell cap
    /// `max(8 n, 2^20)` and no periodic axis.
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
            periodicity: Periodicity::none(),
            active: Periodicity::none(),
            periodic: false,
            folded: false,
            inv_axis: [0.0; D],
            drift: Vector::<D>::zeros(),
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

    /// Sets the periodic axes (see the type's section "Periodic axes"). It takes effect at the
    /// next [`NeighbourSearch::update`], which checks it (errors
    /// [`NeighbourError::InvalidPeriodicity`] and [`NeighbourError::PeriodTooShort`]); until
    /// then the queries keep the periodicity of the last successful update.
    pub fn set_periodicity(&mut self, p: Periodicity<D>) {
        self.periodicity = p;
    }

    /// The periodicity set by [`CellList::set_periodicity`] (default: none).
    pub fn periodicity(&self) -> Periodicity<D> {
        self.periodicity
    }

    /// The periodicity of the last successful update, the one the queries apply.
    pub(crate) fn active_periodicity(&self) -> &Periodicity<D> {
        &self.active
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

    /// Cells per axis: on a non-periodic axis the two padding cells included, on a periodic
    /// axis `n_d = floor(L / cell_size)` (no padding).
    pub fn grid_dims(&self) -> [usize; D] {
        self.dims
    }

    /// Cell edge, m: the radius of the last update times `1 + 2^-16`. On a periodic axis the
    /// edge is `L / n_d`, at least this.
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

    /// Cell of every particle and the stable counting sort of the particles by cell, with
    /// `cell_index` mapping a position to its linear cell index (pure, so the parallel pass is
    /// deterministic).
    #[inline(always)]
    fn sort_by_cell<C: Fn(&Vector<D>) -> u32 + Sync + Send>(
        &mut self,
        positions: &[Vector<D>],
        cell_index: C,
    ) {
        let n = positions.len();
        let n_cells = self.cell_count();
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

    /// [`CellList::visit_range`] with the nearest image of every pair vector.
    #[inline(always)]
    fn visit_range_periodic<F: FnMut(usize, Vector<D>, Real)>(
        &self,
        positions: &[Vector<D>],
        x: &Vector<D>,
        lo: usize,
        hi: usize,
        skip: usize,
        f: &mut F,
    ) {
        let r2max = self.radius2;
        let p = &self.active;
        if self.identity {
            for (j, xj) in (lo..hi).zip(&positions[lo..hi]) {
                let d = p.minimum_image(x - xj);
                let r2 = d.norm_squared();
                if r2 < r2max && j != skip {
                    f(j, d, r2);
                }
            }
        } else {
            for &j in &self.order[lo..hi] {
                let j = j as usize;
                let d = p.minimum_image(x - positions[j]);
                let r2 = d.norm_squared();
                if r2 < r2max && j != skip {
                    f(j, d, r2);
                }
            }
        }
    }

    /// Visits the stencil given per axis by `axes` (the periodic branch): rows by increasing
    /// y, then z, coordinate in the order of `axes`, each row's x ranges in order. `raw`: the
    /// raw pair vectors are the nearest images (see `folded`).
    #[inline]
    fn visit_stencil<F: FnMut(usize, Vector<D>, Real)>(
        &self,
        positions: &[Vector<D>],
        x: &Vector<D>,
        axes: &[AxisCells; D],
        skip: usize,
        raw: bool,
        f: &mut F,
    ) {
        // Linear index of the x = 0 cell of every row, y fastest.
        let mut bases = [0usize; MAX_ROWS];
        let mut n_bases = 1;
        for (axis, &stride) in axes.iter().zip(&self.strides).skip(1) {
            let mut next = [0usize; MAX_ROWS];
            let mut m = 0;
            for &(a, b) in axis.ranges() {
                for c in a..b {
                    for &base in &bases[..n_bases] {
                        next[m] = base + c * stride;
                        m += 1;
                    }
                }
            }
            bases = next;
            n_bases = m;
        }
        for &base in &bases[..n_bases] {
            for &(a, b) in axes[0].ranges() {
                let lo = self.starts[base + a] as usize;
                let hi = self.starts[base + b] as usize;
                if raw {
                    self.visit_range(positions, x, lo, hi, skip, f);
                } else {
                    self.visit_range_periodic(positions, x, lo, hi, skip, f);
                }
            }
        }
    }

    /// [`NeighbourSearch::for_each_neighbour`] with at least one periodic axis.
    #[inline]
    fn neighbours_periodic<F: FnMut(usize, Vector<D>, Real)>(
        &self,
        positions: &[Vector<D>],
        i: usize,
        f: &mut F,
    ) {
        let c = self.cell_of[i];
        // Cell coordinates (u32 division: the cell count fits in u32).
        let mut k = [0usize; D];
        let mut rest = c;
        for (kd, &n) in k.iter_mut().zip(&self.dims).take(D - 1) {
            *kd = (rest % n as u32) as usize;
            rest /= n as u32;
        }
        k[D - 1] = rest as usize;
        let xi = positions[i];
        // Away from the wrap on every periodic axis, the stencil is the non-periodic one: the
        // precomputed rows, each one contiguous range.
        let interior =
            (0..D).all(|d| !self.active.is_axis_periodic(d) || (k[d] >= 1 && k[d] + 2 <= self.dims[d]));
        if interior {
            let c = c as usize;
            for &row in &self.rows[..self.n_rows] {
                let centre = c.wrapping_add_signed(row);
                let lo = self.starts[centre - 1] as usize;
                let hi = self.starts[centre + 2] as usize;
                if self.folded {
                    self.visit_range(positions, &xi, lo, hi, i, f);
                } else {
                    self.visit_range_periodic(positions, &xi, lo, hi, i, f);
                }
            }
            return;
        }
        let mut axes = [AxisCells::EMPTY; D];
        for (d, axis) in axes.iter_mut().enumerate() {
            *axis = if self.active.is_axis_periodic(d) {
                AxisCells::wrapped(k[d], self.dims[d])
            } else {
                // The padding layer keeps `k - 1` and `k + 1` inside the grid.
                AxisCells::one(k[d] - 1, k[d] + 2)
            };
        }
        self.visit_stencil(positions, &xi, &axes, i, false, f);
    }

    /// [`NeighbourSearch::for_each_within`] with at least one periodic axis (`x` finite).
    #[inline(never)]
    fn within_periodic<F: FnMut(usize, Vector<D>, Real)>(
        &self,
        positions: &[Vector<D>],
        x: &Vector<D>,
        f: &mut F,
    ) {
        let mut axes = [AxisCells::EMPTY; D];
        // Raw pair vectors if x, like every particle, lies inside the period and the stencil
        // is away from the wrap (see `folded`).
        let mut raw = self.folded;
        for (d, axis) in axes.iter_mut().enumerate() {
            // The drift is zero on the periodic axes (`set_drift`).
            let u = ((x[d] - self.drift[d] - self.min[d]) * self.inv_axis[d]).floor();
            *axis = if let Some(length) = self.active.length[d] {
                let n = self.dims[d];
                let k = wrap_coordinate(u, n);
                raw &= x[d] >= self.min[d] && x[d] < self.min[d] + length && k >= 1 && k + 2 <= n;
                AxisCells::wrapped(k, n)
            } else {
                // Clamped to the interior cells, as in the non-periodic branch.
                let c = u + 1.0;
                let l = (c - 1.0).max(1.0);
                let h = (c + 1.0).min((self.dims[d] - 2) as Real);
                if l > h {
                    return;
                }
                AxisCells::one(l as usize, h as usize + 1)
            };
        }
        self.visit_stencil(positions, x, &axes, usize::MAX, raw, f);
    }
}

impl<const D: usize> NeighbourSearch<D> for CellList<D> {
    fn update(&mut self, positions: &[Vector<D>], radius: Real) -> Result<(), NeighbourError> {
        let grid = self.plan(positions, radius)?;
        let periodicity = self.periodicity;
        let cell_size = radius * (1.0 + CELL_MARGIN);
        let inv_cell = 1.0 / cell_size;
        self.radius = radius;
        self.radius2 = radius * radius;
        self.cell_size = cell_size;
        self.inv_cell = inv_cell;
        self.len = positions.len();
        self.set_grid(grid.min, grid.dims);
        let dims = grid.dims;
        self.active = periodicity;
        self.periodic = periodicity.is_periodic();
        self.folded = grid.folded;
        self.drift = Vector::<D>::zeros();
        self.inv_axis = std::array::from_fn(|d| match periodicity.length[d] {
            Some(length) => dims[d] as Real / length,
            None => inv_cell,
        });
        let periodic = self.periodic;

        let (min, inv_cell, strides) = (self.min, self.inv_cell, self.strides);
        if !periodic {
            // Linear cell index of a particle. `(x - min) * inv_cell >= 0` inside the bounding
            // box, so truncation is the floor of `coordinate` (and much cheaper than a libm
            // `floor` call on x86-64 without SSE4.1).
            self.sort_by_cell(positions, move |x: &Vector<D>| -> u32 {
                let mut c = 0usize;
                for d in 0..D {
                    c += (((x[d] - min[d]) * inv_cell) as usize + 1) * strides[d];
                }
                c as u32
            });
        } else {
            // Periodic axes: the coordinate wrapped into the period's cells; the others as above.
            let (inv_axis, dims) = (self.inv_axis, self.dims);
            let wraps: [bool; D] = std::array::from_fn(|d| periodicity.is_axis_periodic(d));
            self.sort_by_cell(positions, move |x: &Vector<D>| -> u32 {
                let mut c = 0usize;
                for d in 0..D {
                    let u = (x[d] - min[d]) * inv_axis[d];
                    let k = if wraps[d] { wrap_coordinate(u, dims[d]) } else { u as usize + 1 };
                    c += k * strides[d];
                }
                c as u32
            });
        }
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
        if self.periodic {
            self.neighbours_periodic(positions, i, &mut f);
            return;
        }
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
        if self.periodic {
            self.within_periodic(positions, x, &mut f);
            return;
        }
        // Stencil clamped to the interior cells (x may lie anywhere, outside the box too).
        let mut lo = [0usize; D];
        let mut hi = [0usize; D];
        for d in 0..D {
            let c = self.coordinate(x[d] - self.drift[d], d);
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
    fn periodic_axis_spans_the_period_without_padding() {
        // x periodic over [-1, 1.5): floor(2.5 / (0.4 (1 + 2^-16))) = 6 cells of 2.5/6 m.
        let mut cl = CellList::<2>::new();
        cl.set_periodicity(Periodicity::none().with_axis(0, -1.0, 2.5));
        let p = vec![
            Vector::<2>::new(-1.0, 0.0),  // on the lower boundary: cell 0
            Vector::<2>::new(1.5, 0.0),   // on the upper boundary, the same point: cell 0
            Vector::<2>::new(1.6, 0.3),   // past the end: wraps to cell 0
            Vector::<2>::new(-1.05, 0.0), // before the start: wraps to cell 5
            Vector::<2>::new(0.3, 0.9),
        ];
        cl.update(&p, 0.4).unwrap();
        assert_eq!(cl.grid_dims(), [6, 5]);
        let coords = |i: usize| (cl.cell_of(i) % 6, cl.cell_of(i) / 6);
        assert_eq!(coords(0), (0, 1));
        assert_eq!(coords(1), (0, 1));
        assert_eq!(coords(2), (0, 1));
        assert_eq!(coords(3), (5, 1));
        assert_eq!(coords(4), (3, 3));
        assert!((cl.inv_axis[0] - 6.0 / 2.5).abs() < 1e-12 && cl.inv_axis[1] == cl.inv_cell);
        let mut found = Vec::new();
        cl.for_each_neighbour(&p, 3, |j, r, _| found.push((j, r)));
        assert_eq!(found.iter().map(|f| f.0).collect::<Vec<_>>(), [0, 1, 2]);
        assert!((found[1].1[0] - (-0.05)).abs() < 1e-12, "{found:?}");
        // Back to no periodicity: the bounding box and padding again.
        cl.set_periodicity(Periodicity::none());
        cl.update(&p, 0.4).unwrap();
        assert!(!cl.periodic);
        assert_eq!(cl.grid_dims(), [9, 5]);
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
