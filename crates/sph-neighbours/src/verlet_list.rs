//! A Verlet neighbour list with a skin (Verlet 1967, Phys. Rev. 159:98): every pair closer than
//! radius + skin at the last build, stored per particle (compressed rows), and reused until some
//! particle has moved more than skin/2 from the particles' common motion (zero, or the middle of
//! the range of their displacements: a stream past walls at rest, see
//! `VerletList::common_motion`), the radius has grown, or the particle set has changed
//! structure. Between builds a query costs only the list entries (about 1.2 times the true
//! neighbours for a skin of 10% of the radius, against about 3 times for the 3^D cell stencil),
//! and the rejection test in the hot loop is then mostly taken, so it predicts well.
//!
//! With periodic axes ([`VerletList::set_periodicity`]) the pairs are those whose nearest image
//! is within radius + skin, and the displacement since the last build is measured to the
//! nearest image too: a particle folded back across the period (moved by about one period in
//! raw coordinates, not physically) does not force a rebuild.

use crate::{CellList, NeighbourError, NeighbourSearch};
use rayon::prelude::*;
use sph_core::{kept_rows, Periodicity, Real, Vector, REMOVED};
use std::sync::atomic::{AtomicU32, Ordering};

/// Particles per task when the list is built in parallel.
const BLOCK: usize = 512;

/// Verlet list built on a [`CellList`].
#[derive(Debug, Clone)]
pub struct VerletList<const D: usize> {
    cells: CellList<D>,
    /// Periodicity of the last build (`None` before the first one).
    built_periodicity: Option<Periodicity<D>>,
    /// Skin as a fraction of the radius.
    skin_fraction: Real,
    /// Radius the list guarantees (without skin), m.
    radius: Real,
    /// Skin of the last build, m.
    skin: Real,
    /// `offsets[i]..offsets[i + 1]` are the entries of particle i in `entries`.
    offsets: Vec<u32>,
    /// Neighbour indices, row by row, in the cell list's (deterministic) visiting order.
    entries: Vec<u32>,
    /// Positions at the last build, m.
    reference: Vec<Vector<D>>,
    /// Particle-set generation of the last build.
    generation: Option<u64>,
    /// Builds so far.
    builds: u64,
    /// Removals followed without a build ([`VerletList::follow_removals`]).
    followed: u64,
    /// The largest number of entries (u32::MAX: the offsets are u32; lowered in tests).
    entry_limit: usize,
    /// Smoothing lengths and kernel support of the last variable-h build (empty after a
    /// uniform-radius build).
    reference_h: Vec<Real>,
    kappa: Real,
    /// Which particles were passive at the last build (empty: none). A passive particle's row
    /// holds only its active neighbours.
    passive: Vec<bool>,
}

impl<const D: usize> Default for VerletList<D> {
    fn default() -> Self {
        Self {
            cells: CellList::default(),
            built_periodicity: None,
            skin_fraction: 0.0,
            radius: 0.0,
            skin: 0.0,
            offsets: Vec::new(),
            entries: Vec::new(),
            reference: Vec::new(),
            generation: None,
            builds: 0,
            followed: 0,
            entry_limit: u32::MAX as usize,
            reference_h: Vec::new(),
            kappa: 0.0,
            passive: Vec::new(),
        }
    }
}

impl<const D: usize> VerletList<D> {
    /// A list whose skin is `skin_fraction` times the radius (0.1 is a good choice; 0 rebuilds
    /// at every update). Errors if the fraction is negative or not finite.
    pub fn new(skin_fraction: Real) -> Result<Self, NeighbourError> {
        if !(skin_fraction.is_finite() && skin_fraction >= 0.0) {
            return Err(NeighbourError::InvalidSkin { skin_fraction });
        }
        Ok(Self { skin_fraction, ..Self::default() })
    }

    /// Makes the list hold every pair closer than `radius` (m) for `positions`. `generation`
    /// identifies the particle structure (see `ParticleSet::generation`): a different value
    /// forces a rebuild, as does a change of [`VerletList::set_periodicity`]. Returns whether
    /// the list was rebuilt.
    ///
    /// With periodic axes the cell list is sized for radius + skin, so each period must hold
    /// at least 3 (radius + skin) ([`NeighbourError::PeriodTooShort`] names that radius).
    pub fn update(
        &mut self,
        positions: &[Vector<D>],
        radius: Real,
        generation: u64,
    ) -> Result<bool, NeighbourError> {
        self.update_with_passive(positions, radius, generation, &[])
    }

    /// [`VerletList::update`] with passive particles: the row of a particle with `passive[i]`
    /// (a fixed wall particle, whose sums need only the fluid) holds only its active
    /// neighbours, so no pair of two passive particles is stored; active rows hold every
    /// neighbour. An empty `passive` makes every particle active. A change of the passive set
    /// forces a rebuild.
    pub fn update_with_passive(
        &mut self,
        positions: &[Vector<D>],
        radius: Real,
        generation: u64,
        passive: &[bool],
    ) -> Result<bool, NeighbourError> {
        check_passive(positions, passive);
        let stale = self.is_stale(positions, radius, generation) || self.passive_changed(passive);
        if stale {
            self.set_passive(passive);
            self.rebuild(positions, radius, generation)?;
        }
        Ok(stale)
    }

    /// Whether `passive` differs from the passive set of the last build.
    fn passive_changed(&self, passive: &[bool]) -> bool {
        self.passive.as_slice() != passive
    }

    fn set_passive(&mut self, passive: &[bool]) {
        self.passive.clear();
        self.passive.extend_from_slice(passive);
    }

    /// Whether the last build no longer serves `positions` for `radius`: the structure or the
    /// periodicity changed, the radius grew, or the particles' displacements since the build
    /// ([`VerletList::common_motion`]) spread more than the skin. Where it serves, the cells'
    /// queries are told the common motion.
    fn is_stale(&mut self, positions: &[Vector<D>], radius: Real, generation: u64) -> bool {
        let changed = self.generation != Some(generation)
            || self.built_periodicity != Some(self.cells.periodicity())
            || positions.len() != self.reference.len()
            || radius > self.radius;
        if changed {
            return true;
        }
        match self.common_motion(positions) {
            Some(drift) => {
                self.cells.set_drift(drift);
                false
            }
            None => true,
        }
    }

    /// A motion c that every particle's displacement since the last build lies within half
    /// the skin of, or `None` (a build is due). A pair that was further apart than radius +
    /// skin at the build has then come closer by at most |d_i - c| + |d_j - c| <= skin, so it
    /// is still beyond the radius, and a particle now near a point lies in the cells around
    /// that point less c. c is zero where every particle is within half the skin of where it
    /// was built (the classical test); otherwise, on the axes that are not periodic, the
    /// middle of the range of the displacements: a stream past walls at rest moves from 0 to
    /// U t, so c = U t / 2 and the list lasts twice as long.
    fn common_motion(&self, positions: &[Vector<D>]) -> Option<Vector<D>> {
        let limit = 0.25 * self.skin * self.skin;
        let (most, lo, hi) = self.displacement_range(positions);
        if most <= limit {
            return Some(Vector::<D>::zeros());
        }
        let periodicity = self.cells.active_periodicity();
        let c = Vector::<D>::from_fn(|d, _| {
            if periodicity.is_axis_periodic(d) || lo[d] > hi[d] {
                0.0
            } else {
                0.5 * (lo[d] + hi[d])
            }
        });
        (self.max_displacement2(positions, c) <= limit).then_some(c)
    }

    /// The largest squared displacement since the last build (m^2), and the smallest and the
    /// largest displacement along each axis (m), to the nearest image on periodic axes.
    fn displacement_range(&self, positions: &[Vector<D>]) -> (Real, Vector<D>, Vector<D>) {
        let p = self.cells.active_periodicity();
        let far = Vector::<D>::repeat(Real::INFINITY);
        positions
            .par_iter()
            .with_min_len(4096)
            .zip(self.reference.par_iter())
            .map(|(x, x0)| {
                let d = if p.is_periodic() { p.minimum_image(x - x0) } else { x - x0 };
                (d.norm_squared(), d, d)
            })
            .reduce(|| (0.0, far, -far), |a, b| (a.0.max(b.0), a.1.inf(&b.1), a.2.sup(&b.2)))
    }

    /// The list for particles of different smoothing lengths `hs` (m) and a kernel of support
    /// `kappa` h: row i holds every j closer than kappa (h_i + h_j)/2 + skin, where the skin is
    /// the skin fraction times kappa min h. Rows are then as tight for the fine particles of a
    /// refined run as for the coarse ones (a single radius of kappa max h would give a fine
    /// particle (h_max/h_min)^D times the candidates in every pair loop). The cells are those of
    /// the largest pair radius. Rebuilds as [`VerletList::update`] does, and also when some h
    /// has grown since the last build. With every h equal the rows are those of
    /// [`VerletList::update`] with radius kappa h, except for the skin's size.
    pub fn update_variable_h(
        &mut self,
        positions: &[Vector<D>],
        hs: &[Real],
        kappa: Real,
        generation: u64,
    ) -> Result<bool, NeighbourError> {
        self.update_variable_h_with_passive(positions, hs, kappa, generation, &[])
    }

    /// [`VerletList::update_variable_h`] with passive particles, as
    /// [`VerletList::update_with_passive`] has them.
    pub fn update_variable_h_with_passive(
        &mut self,
        positions: &[Vector<D>],
        hs: &[Real],
        kappa: Real,
        generation: u64,
        passive: &[bool],
    ) -> Result<bool, NeighbourError> {
        assert_eq!(positions.len(), hs.len(), "one smoothing length per position");
        check_passive(positions, passive);
        let (h_min, h_max) = hs
            .par_iter()
            .with_min_len(4096)
            .fold(|| (Real::INFINITY, 0.0 as Real), |(a, b), &h| (a.min(h), b.max(h)))
            .reduce(|| (Real::INFINITY, 0.0 as Real), |(a, b), (c, d)| (a.min(c), b.max(d)));
        let radius = kappa * h_max;
        let grown = self.reference_h.len() != hs.len()
            || kappa != self.kappa
            || hs.par_iter().zip(self.reference_h.par_iter()).with_min_len(4096).any(|(h, h0)| h > h0);
        let stale = grown || self.is_stale(positions, radius, generation) || self.passive_changed(passive);
        if stale {
            self.set_passive(passive);
            self.rebuild_variable_h(
                positions,
                hs,
                kappa,
                radius,
                if hs.is_empty() { 0.0 } else { h_min },
                generation,
            )?;
        }
        Ok(stale)
    }

    /// The particle structure (`ParticleSet::generation`) the list was last built for or
    /// followed to; `None` before the first build.
    pub fn generation(&self) -> Option<u64> {
        self.generation
    }

    /// Follows a removal of particles since the list was made, to the particle structure
    /// `generation`, instead of a new build. `map` is `ParticleSet::removals_since` of the
    /// list's generation: each row of then, its row now or [`REMOVED`]. The rows of the
    /// removed particles and every entry naming one are dropped and the rest renumbered, so the
    /// list, its cells and its rebuild criterion are those a build from the kept positions of
    /// the last build would make, entry for entry (and so what [`VerletList::rebuild_from`]
    /// makes from a checkpoint). Returns false, changing nothing, where that build would
    /// differ: a removed particle bounded the cells' box or held the smallest h of a
    /// variable-h build; the next update then rebuilds.
    pub fn follow_removals(&mut self, map: &[u32], generation: u64) -> bool {
        if self.generation.is_none()
            || map.len() != self.reference.len()
            || self.offsets.len() != map.len() + 1
        {
            return false;
        }
        let kept = kept_rows(&self.reference, map);
        let kept_h = kept_rows(&self.reference_h, map);
        let h_min = |h: &[Real]| h.iter().copied().fold(Real::INFINITY, Real::min);
        if !kept_h.is_empty() && h_min(&kept_h) != h_min(&self.reference_h) {
            return false;
        }
        if !self.cells.follow_removals(map, &kept) {
            return false;
        }
        // Rows filtered in place: a kept row moves down to its new place, and its entries too.
        let (mut w, mut row, mut begin) = (0usize, 0usize, 0usize);
        for (i, &m) in map.iter().enumerate() {
            let end = self.offsets[i + 1] as usize;
            if m != REMOVED {
                for e in begin..end {
                    let j = map[self.entries[e] as usize];
                    if j != REMOVED {
                        self.entries[w] = j;
                        w += 1;
                    }
                }
                row += 1;
                self.offsets[row] = w as u32;
            }
            begin = end;
        }
        self.offsets.truncate(row + 1);
        self.entries.truncate(w);
        self.passive = kept_rows(&self.passive, map);
        self.reference = kept;
        self.reference_h = kept_h;
        self.generation = Some(generation);
        self.followed += 1;
        true
    }

    /// What the last build was made from, to save with a checkpoint: the positions, the
    /// smoothing lengths of a variable-h build (empty for a uniform one), the radius and the
    /// kernel support factor, for the particle structure `generation`. `None` before the first
    /// build, and when the structure has changed since (the next update rebuilds anyway).
    pub fn last_build(&self, generation: u64) -> Option<(&[Vector<D>], &[Real], Real, Real)> {
        (self.generation == Some(generation)).then_some((
            self.reference.as_slice(),
            self.reference_h.as_slice(),
            self.radius,
            self.kappa,
        ))
    }

    /// Rebuilds the list from what [`VerletList::last_build`] returned (read back from a
    /// checkpoint), for the particle structure `generation` and `passive` set: the rows, the
    /// cells and the rebuild criterion come out as those of that build, so a restored run
    /// makes the same pair sums in the same order as the run that saved it.
    pub fn rebuild_from(
        &mut self,
        reference: &[Vector<D>],
        hs: &[Real],
        radius: Real,
        kappa: Real,
        generation: u64,
        passive: &[bool],
    ) -> Result<(), NeighbourError> {
        check_passive(reference, passive);
        self.set_passive(passive);
        if hs.is_empty() {
            return self.rebuild(reference, radius, generation);
        }
        assert_eq!(reference.len(), hs.len(), "one smoothing length per position");
        let h_min = hs.iter().copied().fold(Real::INFINITY, Real::min);
        self.rebuild_variable_h(reference, hs, kappa, radius, h_min, generation)
    }

    /// A variable-h build for `radius` = kappa max h, with the skin of the smallest h, and
    /// the smoothing lengths and support it was made for.
    fn rebuild_variable_h(
        &mut self,
        positions: &[Vector<D>],
        hs: &[Real],
        kappa: Real,
        radius: Real,
        h_min: Real,
        generation: u64,
    ) -> Result<(), NeighbourError> {
        let skin = self.skin_fraction * kappa * h_min;
        self.build_rows(positions, radius, skin, generation, Some((hs, kappa)))?;
        self.reference_h.clear();
        self.reference_h.extend_from_slice(hs);
        self.kappa = kappa;
        Ok(())
    }

    /// Sets the periodic axes, passed to the cell list; the next [`VerletList::update`]
    /// rebuilds (and checks them, see [`crate::CellList::set_periodicity`]).
    pub fn set_periodicity(&mut self, p: Periodicity<D>) {
        self.cells.set_periodicity(p);
    }

    /// The periodicity set by [`VerletList::set_periodicity`] (default: none).
    pub fn periodicity(&self) -> Periodicity<D> {
        self.cells.periodicity()
    }

    /// The largest squared distance of a displacement since the last build from `c`, m^2: to
    /// the nearest image on the periodic axes of that build.
    fn max_displacement2(&self, positions: &[Vector<D>], c: Vector<D>) -> Real {
        let p = self.cells.active_periodicity();
        let moved = positions.par_iter().with_min_len(4096).zip(self.reference.par_iter());
        if p.is_periodic() {
            moved.map(|(x, x0)| (p.minimum_image(x - x0) - c).norm_squared()).reduce(|| 0.0, Real::max)
        } else {
            moved.map(|(x, x0)| (x - x0 - c).norm_squared()).reduce(|| 0.0, Real::max)
        }
    }

    fn rebuild(
        &mut self,
        positions: &[Vector<D>],
        radius: Real,
        generation: u64,
    ) -> Result<(), NeighbourError> {
        let skin = self.skin_fraction * radius;
        self.reference_h.clear();
        self.build_rows(positions, radius, skin, generation, None)
    }

    /// Builds the rows: all pairs within `radius + skin`, or with `variable = Some((hs,
    /// kappa))` the pairs within kappa (h_i + h_j)/2 + skin.
    fn build_rows(
        &mut self,
        positions: &[Vector<D>],
        radius: Real,
        skin: Real,
        generation: u64,
        variable: Option<(&[Real], Real)>,
    ) -> Result<(), NeighbourError> {
        self.cells.update(positions, radius + skin)?;
        let n = positions.len();
        self.offsets.resize(n + 1, 0);
        let cells = &self.cells;
        let filter = RowFilter {
            radius: variable.map(|(hs, kappa)| PairRadius { hs, kappa, skin }),
            passive: &self.passive,
        };
        // Active rows by the cells; a passive row is the transpose of the active rows (the
        // pair criterion is symmetric), so the cells are never searched around a passive
        // particle: in a 3D tank that is most of the search. `incoming[j]` counts the active
        // rows that hold passive j.
        let passive = &self.passive[..];
        let incoming: Vec<AtomicU32> =
            if passive.is_empty() { Vec::new() } else { (0..n).map(|_| AtomicU32::new(0)).collect() };
        self.offsets[1..].par_iter_mut().with_min_len(BLOCK).enumerate().for_each(|(i, c)| {
            let count = if filter.is_trivial() {
                cells.neighbour_count(positions, i)
            } else if !passive.is_empty() && passive[i] {
                0
            } else {
                let mut k = 0;
                cells.for_each_neighbour(positions, i, |j, _, r2| {
                    if filter.keeps(i, j, r2) {
                        k += 1;
                        if !passive.is_empty() && passive[j] {
                            incoming[j].fetch_add(1, Ordering::Relaxed);
                        }
                    }
                });
                k
            };
            *c = count.min(u32::MAX as usize) as u32
        });
        for (c, inc) in self.offsets[1..].iter_mut().zip(&incoming) {
            *c = c.saturating_add(inc.load(Ordering::Relaxed));
        }
        // The running sum in u64, so that a list too long for u32 offsets is an error, not a
        // wrap-around.
        let mut total: u64 = 0;
        for i in 0..n {
            total += self.offsets[i + 1] as u64;
            if total > self.entry_limit as u64 {
                // An empty list (no neighbours) that rebuilds at the next update.
                self.offsets.iter_mut().for_each(|o| *o = 0);
                self.entries.clear();
                self.generation = None;
                return Err(NeighbourError::TooManyEntries { particles: n, limit: self.entry_limit });
            }
            self.offsets[i + 1] = total as u32;
        }
        let total = total as usize;
        self.entries.resize(total, 0);
        fill(cells, positions, &self.offsets, &filter, 0, n, &mut self.entries);
        if !passive.is_empty() {
            transpose_into_passive_rows(passive, &self.offsets, &mut self.entries);
        }
        self.reference.clear();
        self.reference.extend_from_slice(positions);
        self.radius = radius;
        self.skin = skin;
        self.built_periodicity = Some(*self.cells.active_periodicity());
        self.generation = Some(generation);
        self.builds += 1;
        Ok(())
    }

    /// The neighbour candidates of particle i: every j != i that was within radius + skin at
    /// the last build, a superset of the particles now within the radius. Callers filter by
    /// their own pair criterion; with periodic axes they must take the pair vector to the
    /// nearest image, `periodicity().minimum_image(x_i - x_j)` (the periodicity of the last
    /// successful update).
    #[inline]
    pub fn neighbours(&self, i: usize) -> &[u32] {
        &self.entries[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }

    /// The cell list of the last build (radius + skin, positions of that build).
    pub fn cells(&self) -> &CellList<D> {
        &self.cells
    }

    /// Number of builds so far.
    pub fn builds(&self) -> u64 {
        self.builds
    }

    /// Number of removals followed without a build ([`VerletList::follow_removals`]).
    pub fn followed_removals(&self) -> u64 {
        self.followed
    }

    /// Number of rows (particles) of the last build.
    pub fn rows(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Total list entries, for diagnostics.
    pub fn entries(&self) -> usize {
        self.entries.len()
    }
}

/// The pair criterion of a variable-h build: r < kappa (h_i + h_j)/2 + skin.
struct PairRadius<'a> {
    hs: &'a [Real],
    kappa: Real,
    skin: Real,
}

impl PairRadius<'_> {
    #[inline]
    fn keeps(&self, i: usize, j: usize, r2: Real) -> bool {
        let r = 0.5 * self.kappa * (self.hs[i] + self.hs[j]) + self.skin;
        r2 < r * r
    }
}

/// Which candidates a row keeps: those within the pair's own radius (variable h), and none
/// passive in a passive particle's row.
struct RowFilter<'a> {
    radius: Option<PairRadius<'a>>,
    passive: &'a [bool],
}

impl RowFilter<'_> {
    /// Whether every candidate within the cell list's radius is kept.
    fn is_trivial(&self) -> bool {
        self.radius.is_none() && self.passive.is_empty()
    }

    #[inline]
    fn keeps(&self, i: usize, j: usize, r2: Real) -> bool {
        let active = self.passive.is_empty() || !(self.passive[i] && self.passive[j]);
        active && self.radius.as_ref().is_none_or(|f| f.keeps(i, j, r2))
    }
}

/// Panics unless `passive` is empty or has one flag per position (a caller's bug).
fn check_passive<const D: usize>(positions: &[Vector<D>], passive: &[bool]) {
    assert!(passive.is_empty() || passive.len() == positions.len(), "one passive flag per position, or none");
}

/// Fills every passive row with the active particles whose rows hold it, in ascending order
/// (so the row does not depend on the thread count), from the active rows already filled.
fn transpose_into_passive_rows(passive: &[bool], offsets: &[u32], entries: &mut [u32]) {
    let mut cursor: Vec<u32> = offsets[..offsets.len() - 1].to_vec();
    for i in 0..passive.len() {
        if passive[i] {
            continue;
        }
        for e in offsets[i] as usize..offsets[i + 1] as usize {
            let j = entries[e] as usize;
            if passive[j] {
                entries[cursor[j] as usize] = i as u32;
                cursor[j] += 1;
            }
        }
    }
}

/// Fills the active rows of particles `lo..hi` into `out` (which starts at entry
/// `offsets[lo]`), splitting the work recursively so that each task owns a disjoint slice;
/// passive rows are left to [`transpose_into_passive_rows`].
fn fill<const D: usize>(
    cells: &CellList<D>,
    positions: &[Vector<D>],
    offsets: &[u32],
    filter: &RowFilter<'_>,
    lo: usize,
    hi: usize,
    out: &mut [u32],
) {
    if hi - lo <= BLOCK {
        let base = offsets[lo] as usize;
        for (i, &start) in offsets.iter().enumerate().take(hi).skip(lo) {
            if !filter.passive.is_empty() && filter.passive[i] {
                continue;
            }
            let mut k = start as usize - base;
            cells.for_each_neighbour(positions, i, |j, _, r2| {
                if filter.keeps(i, j, r2) {
                    out[k] = j as u32;
                    k += 1;
                }
            });
        }
        return;
    }
    let mid = lo + (hi - lo) / 2;
    let (a, b) = out.split_at_mut((offsets[mid] - offsets[lo]) as usize);
    rayon::join(
        || fill(cells, positions, offsets, filter, lo, mid, a),
        || fill(cells, positions, offsets, filter, mid, hi, b),
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::BruteForce;

    fn pairs(positions: &[Vector<2>], list: &VerletList<2>, radius: Real) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        for i in 0..positions.len() {
            for &j in list.neighbours(i) {
                let j = j as usize;
                if (positions[i] - positions[j]).norm_squared() < radius * radius {
                    out.push((i, j));
                }
            }
        }
        out.sort_unstable();
        out
    }

    fn brute(positions: &[Vector<2>], radius: Real) -> Vec<(usize, usize)> {
        let mut b = BruteForce::new();
        b.update(positions, radius).unwrap();
        let mut out = Vec::new();
        for i in 0..positions.len() {
            b.for_each_neighbour(positions, i, |j, _, _| out.push((i, j)));
        }
        out.sort_unstable();
        out
    }

    #[test]
    fn a_list_longer_than_its_offsets_address_is_an_error_not_a_wrap() {
        let x: Vec<Vector<2>> =
            (0..100).map(|k| Vector::<2>::new((k % 10) as Real * 0.01, (k / 10) as Real * 0.01)).collect();
        let mut list = VerletList::new(0.1).unwrap();
        list.update(&x, 0.026, 1).unwrap();
        let total: usize = (0..x.len()).map(|i| list.neighbours(i).len()).sum();
        // The same set against a limit one entry short of what it needs.
        list.entry_limit = total - 1;
        let e = list.update(&x, 0.026, 2).unwrap_err();
        assert_eq!(e, NeighbourError::TooManyEntries { particles: 100, limit: total - 1 });
        assert!(e.to_string().contains("u32"), "{e}");
        assert!((0..x.len()).all(|i| list.neighbours(i).is_empty()), "an empty list, not a wrong one");
        list.entry_limit = total;
        assert!(list.update(&x, 0.026, 2).unwrap());
        assert_eq!((0..x.len()).map(|i| list.neighbours(i).len()).sum::<usize>(), total);
    }

    #[test]
    fn reused_list_stays_complete_while_particles_move_less_than_half_the_skin() {
        let mut x: Vec<Vector<2>> =
            (0..400).map(|k| Vector::<2>::new((k % 20) as Real * 0.01, (k / 20) as Real * 0.01)).collect();
        let radius = 0.026;
        let mut list = VerletList::new(0.1).unwrap();
        assert!(list.update(&x, radius, 7).unwrap());
        // Move every particle along a different direction by less than skin/2 = 0.0013 m.
        for step in 0..12 {
            for (k, p) in x.iter_mut().enumerate() {
                let a = k as Real * 0.7 + step as Real;
                *p += Vector::<2>::new(a.cos(), a.sin()) * 1.0e-4;
            }
            list.update(&x, radius, 7).unwrap();
            assert_eq!(pairs(&x, &list, radius), brute(&x, radius), "step {step}");
        }
        assert!(list.builds() < 12, "the list was reused ({} builds)", list.builds());
        // A structural change forces a rebuild.
        assert!(list.update(&x, radius, 8).unwrap());
        assert!(VerletList::<2>::new(-0.1).is_err());
    }

    #[test]
    fn passive_rows_hold_only_active_neighbours_and_active_rows_hold_all() {
        // A 20 x 20 lattice whose lower 8 rows are passive (a wall), the rest active (fluid).
        let x: Vec<Vector<2>> =
            (0..400).map(|k| Vector::<2>::new((k % 20) as Real * 0.01, (k / 20) as Real * 0.01)).collect();
        let passive: Vec<bool> = (0..400).map(|k| k / 20 < 8).collect();
        let radius = 0.026;
        let mut plain = VerletList::new(0.1).unwrap();
        plain.update(&x, radius, 1).unwrap();
        let mut list = VerletList::new(0.1).unwrap();
        assert!(list.update_with_passive(&x, radius, 1, &passive).unwrap());
        for i in 0..x.len() {
            let want: Vec<u32> = plain
                .neighbours(i)
                .iter()
                .copied()
                .filter(|&j| !(passive[i] && passive[j as usize]))
                .collect();
            if passive[i] {
                // A passive row is the transpose of the active rows: the same set, ascending.
                let mut sorted = want.clone();
                sorted.sort_unstable();
                assert_eq!(list.neighbours(i), &sorted[..], "row {i}");
            } else {
                assert_eq!(list.neighbours(i), &want[..], "row {i}");
            }
        }
        // Every pair of an active and a passive particle is in both rows (the fluid sees the
        // wall, the wall sees the fluid); a wall particle 3 rows deep sees no one.
        let (wall, fluid) = (7 * 20 + 5, 8 * 20 + 5);
        assert!(list.neighbours(wall).contains(&(fluid as u32)));
        assert!(list.neighbours(fluid).contains(&(wall as u32)));
        assert!(list.neighbours(4 * 20 + 5).is_empty());
        // Unchanged: reused. Another passive set (or none): rebuilt, and all rows full again.
        assert!(!list.update_with_passive(&x, radius, 1, &passive).unwrap());
        assert!(list.update(&x, radius, 1).unwrap());
        assert_eq!(list.entries(), plain.entries());
        // The variable-h build keeps the same rule.
        let hs = vec![0.013; 400];
        assert!(list.update_variable_h_with_passive(&x, &hs, 2.0, 1, &passive).unwrap());
        assert!(list.neighbours(4 * 20 + 5).is_empty());
        assert!(list.neighbours(wall).contains(&(fluid as u32)));
    }

    #[test]
    fn variable_h_rows_hold_every_pair_within_its_own_support_and_far_fewer_candidates() {
        // A coarse lattice (h = 0.013) on the left, a fine one (h = 0.0065) on the right.
        let mut x = Vec::new();
        let mut hs = Vec::new();
        for k in 0..400 {
            x.push(Vector::<2>::new((k % 20) as Real * 0.01, (k / 20) as Real * 0.01));
            hs.push(0.013);
        }
        for k in 0..1600 {
            x.push(Vector::<2>::new(0.2 + (k % 40) as Real * 0.005, (k / 40) as Real * 0.005));
            hs.push(0.0065);
        }
        let kappa = 2.0;
        let mut list = VerletList::new(0.1).unwrap();
        assert!(list.update_variable_h(&x, &hs, kappa, 1).unwrap());
        let within = |i: usize, j: usize| {
            let r = 0.5 * kappa * (hs[i] + hs[j]);
            (x[i] - x[j]).norm_squared() < r * r
        };
        let mut got: Vec<(usize, usize)> = Vec::new();
        for i in 0..x.len() {
            got.extend(list.neighbours(i).iter().map(|&j| (i, j as usize)).filter(|&(i, j)| within(i, j)));
        }
        got.sort_unstable();
        let mut want: Vec<(usize, usize)> = Vec::new();
        for i in 0..x.len() {
            want.extend((0..x.len()).filter(|&j| j != i && within(i, j)).map(|j| (i, j)));
        }
        assert_eq!(got, want);
        // A fine particle's row holds the lattice points within 2.2 h_fine (about pi 2.86^2 - 1
        // = 25), not those within the coarse radius 2.2 h_coarse (about 100).
        let fine = 400 + 20 * 40 + 20;
        assert!(list.neighbours(fine).len() <= 28, "{} candidates", list.neighbours(fine).len());
        // Unchanged state: reused; a grown h: rebuilt.
        assert!(!list.update_variable_h(&x, &hs, kappa, 1).unwrap());
        hs[fine] = 0.007;
        assert!(list.update_variable_h(&x, &hs, kappa, 1).unwrap());
    }
}
