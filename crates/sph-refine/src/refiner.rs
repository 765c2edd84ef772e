//! The refinement pass: split the particles below the level of their region, merge those
//! above it where partners allow.

use crate::region::{target_level, Region};
use crate::{Ledger, RefineError, Stencil, LEVEL};
use rayon::prelude::*;
use sph_core::{FieldHandle, NewParticle, ParticleKind, ParticleSet, Real, SymmetryPlane, Vector};
use sph_kernels::Kernel;
use sph_neighbours::{CellList, NeighbourSearch};

/// The width of the kernel that smooths the h field, in nominal smoothing lengths of the
/// level below the particle's own (level 0's for level 0): the smoothing reads particles up
/// to this times the kernel's support radius at level 0's h away (a distributed run's halo
/// must reach that far).
pub const SMOOTHING_WIDTH: Real = 3.0;

/// What the solver asks of a refinement scheme after each step.
///
/// A pass has two parts, so that a distributed run can tell every rank whether any rank
/// changed its particles before the second ([`Refiner::settle`] then runs alike on every
/// rank, as in one process): [`Refiner::pass`] splits and merges the particles this process
/// owns (never a halo row), and [`Refiner::settle`] fits the fields around what any pass
/// changed (the smoothing lengths). [`Refiner::apply`] is both, for a run in one process.
pub trait Refiner<const D: usize>: Send {
    /// A short name for logs.
    fn name(&self) -> &'static str;
    /// Prepares the particles (registers fields) and refines the initial state; returns what
    /// that did.
    fn initialise(&mut self, particles: &mut ParticleSet<D>) -> Result<Ledger, RefineError>;
    /// Whether a pass is due after step `step`.
    fn due(&self, step: u64) -> bool;
    /// Splits and merges the own particles (not the halo rows). Returns what it did.
    fn pass(&mut self, particles: &mut ParticleSet<D>) -> Result<Ledger, RefineError>;
    /// After a pass: fits the fields to the new particles if `changed` (a pass changed the
    /// particles here, or, in a distributed run, on any rank).
    fn settle(&mut self, particles: &mut ParticleSet<D>, changed: bool) -> Result<(), RefineError>;
    /// The domain ends at a symmetry plane: a daughter that a split would lay beyond it is
    /// laid at its mirror image instead, with its velocity and vector fields reflected (the
    /// daughter of the parent's own image that the whole domain would have on this side), and
    /// the wall check reads the daughter where it is laid. Called before
    /// [`Refiner::initialise`]. The default (a scheme that creates nothing) ignores it.
    fn mirror_across(&mut self, _plane: SymmetryPlane) {}
    /// One pass after step `step` in one process, if due: splits, merges, and the fields
    /// fitted. Returns what it did.
    fn apply(&mut self, particles: &mut ParticleSet<D>, step: u64) -> Result<Ledger, RefineError> {
        if !self.due(step) {
            return Ok(Ledger::default());
        }
        let ledger = self.pass(particles)?;
        self.settle(particles, ledger.splits + ledger.merges > 0)?;
        Ok(ledger)
    }
}

/// Uniform resolution: nothing is ever split or merged.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoRefinement;

impl<const D: usize> Refiner<D> for NoRefinement {
    fn name(&self) -> &'static str {
        "none"
    }
    fn initialise(&mut self, _: &mut ParticleSet<D>) -> Result<Ledger, RefineError> {
        Ok(Ledger::default())
    }
    fn due(&self, _: u64) -> bool {
        false
    }
    fn pass(&mut self, _: &mut ParticleSet<D>) -> Result<Ledger, RefineError> {
        Ok(Ledger::default())
    }
    fn settle(&mut self, _: &mut ParticleSet<D>, _: bool) -> Result<(), RefineError> {
        Ok(())
    }
}

/// The parameters of [`Refinement`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefinementParams {
    /// The split stencil.
    pub stencil: Stencil,
    /// Level-0 particle spacing, m.
    pub dp: Real,
    /// Level-0 smoothing length, m.
    pub h: Real,
    /// Run the pass every this many steps (>= 1).
    pub every: u64,
    /// Whether particles above the level of their region are merged.
    pub merge: bool,
}

/// Splitting and merging by regions.
pub struct Refinement<const D: usize, K: Kernel<D>> {
    kernel: K,
    params: RefinementParams,
    regions: Vec<Box<dyn Region<D>>>,
    max_level: u8,
    level: Option<FieldHandle>,
    /// Wall particle positions (walls are fixed) and their cells, for the wall check of
    /// daughters.
    walls: Vec<Vector<D>>,
    wall_cells: CellList<D>,
    /// A symmetry plane the domain ends at ([`Refiner::mirror_across`]).
    plane: Option<SymmetryPlane>,
}

impl<const D: usize, K: Kernel<D>> std::fmt::Debug for Refinement<D, K> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Refinement({:?}, {:?})", self.params, self.regions)
    }
}

impl<const D: usize, K: Kernel<D>> Refinement<D, K> {
    /// A refinement scheme. Errors name the field: a stencil out of range or of another
    /// dimension, a non-positive dp or h, `every` = 0, no region, or a region of level 0 or
    /// above 8.
    pub fn new(
        kernel: K,
        params: RefinementParams,
        regions: Vec<Box<dyn Region<D>>>,
    ) -> Result<Self, RefineError> {
        if let Err((field, value, allowed)) = params.stencil.check() {
            return Err(RefineError::config(format!("refinement.{field}"), value, allowed));
        }
        if params.stencil.pattern.dimension() != D {
            return Err(RefineError::config(
                "refinement.pattern",
                params.stencil.pattern.name(),
                format!(
                    "a {D}D pattern ({})",
                    if D == 2 { "Hexagon or Square" } else { "Icosahedron or KitsionasWhitworth" }
                ),
            ));
        }
        if !(params.dp > 0.0 && params.dp.is_finite() && params.h > 0.0 && params.h.is_finite()) {
            return Err(RefineError::config(
                "dp, h",
                format!("{}, {}", params.dp, params.h),
                "positive and finite",
            ));
        }
        if params.every == 0 {
            return Err(RefineError::config("refinement.every", 0, "at least 1 step"));
        }
        if regions.is_empty() {
            return Err(RefineError::config("refinement.regions", "[]", "at least one region"));
        }
        if let Some(r) = regions.iter().find(|r| r.level() == 0 || r.level() > 8) {
            return Err(RefineError::config("refinement.regions.level", r.level(), "1 to 8"));
        }
        let max_level = regions.iter().map(|r| r.level()).max().unwrap_or(0);
        Ok(Self {
            kernel,
            params,
            regions,
            max_level,
            level: None,
            walls: Vec::new(),
            wall_cells: CellList::new(),
            plane: None,
        })
    }

    /// Spacing of level `l`, m.
    pub fn spacing(&self, l: u8) -> Real {
        self.params.dp / self.params.stencil.pattern.level_ratio().powi(l as i32)
    }

    /// Nominal smoothing length of level `l`, m.
    pub fn nominal_h(&self, l: u8) -> Real {
        self.params.h / self.params.stencil.pattern.level_ratio().powi(l as i32)
    }

    fn level_handle(&self) -> Result<FieldHandle, RefineError> {
        self.level.ok_or_else(|| RefineError::Particles("refinement used before initialise".into()))
    }

    /// Whether a daughter at `x` of level `l` would come closer than its spacing to a wall
    /// particle.
    fn near_wall(&self, x: &Vector<D>, l: u8) -> bool {
        if self.walls.is_empty() {
            return false;
        }
        let s2 = self.spacing(l).powi(2);
        let mut near = false;
        self.wall_cells.for_each_within(&self.walls, x, |_, _, r2| near |= r2 < s2);
        near
    }

    /// Splits every fluid particle below the level of its region by one level.
    fn split_pass(&mut self, particles: &mut ParticleSet<D>) -> Result<Ledger, RefineError> {
        let lv = self.level_handle()?;
        let mut ledger = Ledger::default();
        let parents: Vec<usize> = {
            let (x, kind, level) = (particles.positions(), particles.kinds(), particles.scalar(lv));
            // A halo row (a copy of another process's particle) is split by its owner.
            let own = particles.owns();
            (0..particles.len())
                .filter(|&i| {
                    own(i)
                        && kind[i] == ParticleKind::Fluid
                        && (level[i] as u8) < self.max_level
                        && (level[i] as u8) < target_level(&self.regions, &x[i])
                })
                .collect()
        };
        if parents.is_empty() {
            return Ok(ledger);
        }
        let mut split = vec![false; particles.len()];
        for &i in &parents {
            let (x, v, m, rho, p) = (
                particles.positions()[i],
                particles.velocities()[i],
                particles.masses()[i],
                particles.densities()[i],
                particles.pressures()[i],
            );
            let l = particles.scalar(lv)[i] as u8 + 1;
            // The stencil is laid at the parent level's nominal h, not at the parent's own h:
            // beside a finer region smooth_h has drawn that down (to 0.74 of nominal at the
            // hydrofoil's bands), and daughters laid at it crowd into part of the parent's
            // cell, closer to each other than their spacing. smooth_h sets their h after the
            // pass.
            let h = self.nominal_h(l - 1);
            let daughters = self.params.stencil.daughters::<D>(&x, h);
            // Beyond a symmetry plane a daughter is laid at its image (below).
            let beyond = |xd: &Vector<D>| self.plane.filter(|p| p.depth(xd) < 0.0);
            let laid = |xd: &Vector<D>| beyond(xd).map_or(*xd, |p| p.reflect_point(*xd));
            if daughters.iter().any(|(xd, _)| self.near_wall(&laid(xd), l)) {
                ledger.blocked += 1;
                continue;
            }
            for (xd, lambda) in daughters {
                let across = beyond(&xd);
                let d = NewParticle {
                    position: xd,
                    velocity: v,
                    mass: lambda * m,
                    density: rho,
                    pressure: p,
                    smoothing_length: self.params.stencil.alpha * h,
                    kind: ParticleKind::Fluid,
                };
                particles
                    .push_from(i, d)
                    .ok_or_else(|| RefineError::Particles(format!("no particle {i}")))?;
                let last = particles.len() - 1;
                if let Some(plane) = across {
                    particles.reflect_row(last, &plane);
                    ledger.mirrored += 1;
                }
                particles.scalar_mut(lv)[last] = l as Real;
                ledger.created += 1;
                ledger.mass_created += lambda * m;
            }
            split[i] = true;
            ledger.splits += 1;
            ledger.removed += 1;
            ledger.mass_removed += m;
        }
        particles.remove_where(|i| i < split.len() && split[i]);
        Ok(ledger)
    }

    /// Whether particle of level `l` at `x` is above the level required anywhere within two
    /// level-0 smoothing lengths (a margin, so a particle on a region's edge is not split and
    /// merged in turn).
    fn coarsens(&self, x: &Vector<D>, l: u8) -> bool {
        let m = 2.0 * self.params.h;
        let mut t = target_level(&self.regions, x);
        for k in 0..D {
            for s in [-m, m] {
                let mut y = *x;
                y[k] += s;
                t = t.max(target_level(&self.regions, &y));
            }
        }
        l > t
    }

    /// Merges groups of N (the pattern's daughter count) neighbours of one level above their
    /// region's into one particle of the level below.
    fn merge_pass(&mut self, particles: &mut ParticleSet<D>) -> Result<Ledger, RefineError> {
        let lv = self.level_handle()?;
        let mut ledger = Ledger::default();
        let n_group = self.params.stencil.pattern.daughters();
        let mut candidates: Vec<usize> = {
            let (x, kind, level) = (particles.positions(), particles.kinds(), particles.scalar(lv));
            // Own rows only: a group is merged by the process that owns all its members (in a
            // distributed run, a group across a cut waits until migration brings it together).
            let own = particles.owns();
            (0..particles.len())
                .filter(|&i| {
                    own(i)
                        && kind[i] == ParticleKind::Fluid
                        && level[i] >= 1.0
                        && self.coarsens(&x[i], level[i] as u8)
                })
                .collect()
        };
        if candidates.len() < n_group {
            return Ok(ledger);
        }
        // Deterministic: by id.
        let ids = particles.ids();
        candidates.sort_unstable_by_key(|&i| ids[i]);
        let cx: Vec<Vector<D>> = candidates.iter().map(|&i| particles.positions()[i]).collect();
        let hs = particles.smoothing_lengths();
        let radius = K::SUPPORT * candidates.iter().map(|&i| hs[i]).fold(0.0, Real::max);
        let mut cells = CellList::new();
        cells.update(&cx, radius).map_err(|e| RefineError::Particles(e.to_string()))?;
        let level = particles.scalar(lv).to_vec();
        let mut taken = vec![false; candidates.len()];
        let mut groups: Vec<Vec<usize>> = Vec::new();
        for a in 0..candidates.len() {
            if taken[a] {
                continue;
            }
            let ia = candidates[a];
            let reach2 = (K::SUPPORT * hs[ia]).powi(2);
            let mut near: Vec<(Real, u64, usize)> = Vec::new();
            cells.for_each_neighbour(&cx, a, |b, _, r2| {
                let ib = candidates[b];
                if !taken[b] && level[ib] == level[ia] && r2 < reach2 {
                    near.push((r2, ids[ib].0, b));
                }
            });
            if near.len() + 1 < n_group {
                continue;
            }
            near.sort_unstable_by(|p, q| p.0.total_cmp(&q.0).then(p.1.cmp(&q.1)));
            let mut g = vec![a];
            g.extend(near[..n_group - 1].iter().map(|t| t.2));
            for &b in &g {
                taken[b] = true;
            }
            groups.push(g.into_iter().map(|b| candidates[b]).collect());
        }
        let groups = self.clear_groups(particles, groups, &mut ledger)?;
        let mut gone = vec![false; particles.len()];
        for g in &groups {
            let merged = self.merged(particles, g, lv);
            particles
                .push_from(g[0], merged.0)
                .ok_or_else(|| RefineError::Particles("merge template".into()))?;
            let last = particles.len() - 1;
            particles.scalar_mut(lv)[last] = merged.1 as Real;
            ledger.merges += 1;
            ledger.created += 1;
            ledger.mass_created += merged.0.mass;
            for &i in g {
                gone[i] = true;
                ledger.removed += 1;
                ledger.mass_removed += particles.masses()[i];
            }
        }
        particles.remove_where(|i| i < gone.len() && gone[i]);
        Ok(ledger)
    }

    /// The groups whose merged particle would be clear: its members within the merged level's
    /// spacing of their centre of mass (a group strung out along a shear layer would put
    /// one heavy particle where the fluid was thin), and no other particle, nor an earlier
    /// merge of this pass, closer to that centre than half its spacing (the clump the
    /// still-tank test forbids). The others are counted in `merge_blocked`; their members
    /// stay as they are and are tried again at the next pass.
    fn clear_groups(
        &self,
        particles: &ParticleSet<D>,
        groups: Vec<Vec<usize>>,
        ledger: &mut Ledger,
    ) -> Result<Vec<Vec<usize>>, RefineError> {
        if groups.is_empty() {
            return Ok(groups);
        }
        let lv = self.level_handle()?;
        let (x, m, kind) = (particles.positions(), particles.masses(), particles.kinds());
        let others: Vec<usize> = (0..particles.len()).filter(|&i| kind[i] != ParticleKind::Buffer).collect();
        let ox: Vec<Vector<D>> = others.iter().map(|&i| x[i]).collect();
        // Cells of level 0's spacing, twice the largest reach of the check (half a merged
        // spacing), which filters by its own reach: cells of that reach over a whole tank
        // can pass the cell list's limit (the refined Wigley tank's: 1.2e6 cells of 2.5 cm).
        let mut cells = CellList::new();
        cells.update(&ox, self.spacing(0)).map_err(|e| RefineError::Particles(e.to_string()))?;
        let mut in_group = vec![false; particles.len()];
        let mut accepted: Vec<(Vector<D>, Real)> = Vec::new();
        let mut out = Vec::with_capacity(groups.len());
        for g in groups {
            let mass: Real = g.iter().map(|&i| m[i]).sum();
            let xm = g.iter().map(|&i| x[i] * m[i]).sum::<Vector<D>>() / mass;
            let s = self.spacing(particles.scalar(lv)[g[0]] as u8 - 1);
            let compact = g.iter().all(|&i| (x[i] - xm).norm() <= s);
            for &i in &g {
                in_group[i] = true;
            }
            let mut clear = compact;
            if clear {
                let c2 = (0.5 * s).powi(2);
                cells.for_each_within(&ox, &xm, |k, _, r2| clear &= in_group[others[k]] || r2 >= c2);
                clear &= accepted.iter().all(|(y, t)| (y - xm).norm() >= 0.5 * s.max(*t));
            }
            for &i in &g {
                in_group[i] = false;
            }
            if clear {
                accepted.push((xm, s));
                out.push(g);
            } else {
                ledger.merge_blocked += 1;
            }
        }
        Ok(out)
    }

    /// The particle that replaces group `g`: summed mass, mass-weighted position, velocity and
    /// pressure, the group's volume, and the smoothing length that matches the kernel's peak
    /// (Vacondio et al. 2013), kept within half and twice the level's nominal h.
    fn merged(&self, particles: &ParticleSet<D>, g: &[usize], lv: FieldHandle) -> (NewParticle<D>, u8) {
        let (x, v, m, rho, p, h) = (
            particles.positions(),
            particles.velocities(),
            particles.masses(),
            particles.densities(),
            particles.pressures(),
            particles.smoothing_lengths(),
        );
        let mass: Real = g.iter().map(|&i| m[i]).sum();
        let xm = g.iter().map(|&i| x[i] * m[i]).sum::<Vector<D>>() / mass;
        let vm = g.iter().map(|&i| v[i] * m[i]).sum::<Vector<D>>() / mass;
        let pm = g.iter().map(|&i| p[i] * m[i]).sum::<Real>() / mass;
        let volume: Real = g.iter().map(|&i| m[i] / rho[i]).sum();
        let l = particles.scalar(lv)[g[0]] as u8 - 1;
        let peak: Real = g.iter().map(|&i| m[i] * self.kernel.value((xm - x[i]).norm(), h[i])).sum();
        let nominal = self.nominal_h(l);
        let hm = (mass * self.kernel.value(0.0, 1.0) / peak).powf(1.0 / D as Real);
        let hm = if hm.is_finite() { hm.clamp(0.5 * nominal, 2.0 * nominal) } else { nominal };
        let np = NewParticle {
            position: xm,
            velocity: vm,
            mass,
            density: mass / volume,
            pressure: pm,
            smoothing_length: hm,
            kind: ParticleKind::Fluid,
        };
        (np, l)
    }
}

impl<const D: usize, K: Kernel<D>> Refinement<D, K> {
    /// Sets the smoothing length of every fluid particle to the kernel average, over the
    /// fluid and walls within a support of SMOOTHING_WIDTH times the h of the level below its
    /// own, of their nominal h (that of their level; a wall's own): h then ramps over about
    /// two smoothing lengths of the coarse side of a level interface instead of jumping by
    /// the level ratio. At a jump the symmetric pressure term
    /// is not consistent (the sums of grad W over neighbours of two smoothing lengths differ,
    /// and times the pressure push the levels apart); for a smooth h that error is of second
    /// order. Does nothing while all fluid is of one level (then every h is the nominal).
    fn smooth_h(&mut self, particles: &mut ParticleSet<D>) -> Result<(), RefineError> {
        let lv = self.level_handle()?;
        let fluid: Vec<usize> =
            (0..particles.len()).filter(|&i| particles.kinds()[i] == ParticleKind::Fluid).collect();
        let levels = particles.scalar(lv).to_vec();
        let (lo, hi) =
            fluid.iter().fold((u8::MAX, 0u8), |(a, b), &i| (a.min(levels[i] as u8), b.max(levels[i] as u8)));
        if fluid.is_empty() || lo == hi {
            for &i in &fluid {
                particles.fields_mut().smoothing_length[i] = self.nominal_h(levels[i] as u8);
            }
            return Ok(());
        }
        // Sources: the fluid with its levels' nominal h, and the walls with their own h (so
        // fluid beside a wall of coarser particles ramps towards the wall's h too).
        let sources: Vec<usize> =
            (0..particles.len()).filter(|&i| particles.kinds()[i] != ParticleKind::Buffer).collect();
        let x: Vec<Vector<D>> = sources.iter().map(|&i| particles.positions()[i]).collect();
        let target: Vec<Real> = sources
            .iter()
            .map(|&i| match particles.kinds()[i] {
                ParticleKind::Fluid => self.nominal_h(levels[i] as u8),
                _ => particles.smoothing_lengths()[i],
            })
            .collect();
        let vol: Vec<Real> =
            sources.iter().map(|&i| particles.masses()[i] / particles.densities()[i]).collect();
        let is_fluid: Vec<bool> =
            sources.iter().map(|&i| particles.kinds()[i] == ParticleKind::Fluid).collect();
        // The width of the average is set by the next coarser level than the particle's own
        // (level 0's for level 0): on the fine side of an interface h ramps over about two
        // smoothing lengths of the coarse side; on its coarse side over those of the level
        // below that (at a 1|2 interface level 1's h ramps over level 0's width, and a level-1
        // band narrower than that stays below its nominal h). One width for all (level 0's) spreads a narrow band of level 2
        // so far that its h stayed 1.6-1.9 times nominal (the hydrofoil's 2.5 cm band). Each
        // width has its own cell list, so a fine particle scans only its own reach; the
        // particles are averaged in parallel, each sum in the cell list's fixed order (the
        // same for any thread count).
        let width_level = |a: usize| (levels[sources[a]] as u8).saturating_sub(1);
        let mut smoothed = vec![0.0; sources.len()];
        for wl in lo.saturating_sub(1)..hi {
            let members: Vec<usize> =
                (0..sources.len()).filter(|&a| is_fluid[a] && width_level(a) == wl).collect();
            if members.is_empty() {
                continue;
            }
            let width = self.nominal_h(wl) * SMOOTHING_WIDTH;
            let radius = K::SUPPORT * width;
            // Level 0's width takes every source into its list (as before the widths were
            // split); a finer width only the sources within its reach of its members' bounds,
            // so its cell list stays as small as its region however fine the level.
            let local: Vec<usize> = if wl == 0 {
                (0..sources.len()).collect()
            } else {
                let (mut lo, mut hi) = (x[members[0]], x[members[0]]);
                for &a in &members {
                    lo = lo.inf(&x[a]);
                    hi = hi.sup(&x[a]);
                }
                (0..sources.len())
                    .filter(|&b| (0..D).all(|k| x[b][k] > lo[k] - radius && x[b][k] < hi[k] + radius))
                    .collect()
            };
            let mut slot = vec![usize::MAX; sources.len()];
            for (k, &b) in local.iter().enumerate() {
                slot[b] = k;
            }
            let xl: Vec<Vector<D>> = local.iter().map(|&b| x[b]).collect();
            let mut cells = CellList::new();
            cells.update(&xl, radius).map_err(|e| RefineError::Particles(e.to_string()))?;
            let w0 = self.kernel.value(0.0, width);
            let kernel = self.kernel;
            let values: Vec<Real> = members
                .par_iter()
                .map(|&a| {
                    let (mut num, mut den) = (vol[a] * w0 * target[a], vol[a] * w0);
                    cells.for_each_neighbour(&xl, slot[a], |lb, _, r2| {
                        let b = local[lb];
                        let w = vol[b] * kernel.value(r2.sqrt(), width);
                        num += w * target[b];
                        den += w;
                    });
                    num / den
                })
                .collect();
            for (&a, v) in members.iter().zip(values) {
                smoothed[a] = v;
            }
        }
        let hs = particles.fields_mut().smoothing_length;
        for a in (0..sources.len()).filter(|&a| is_fluid[a]) {
            hs[sources[a]] = smoothed[a];
        }
        Ok(())
    }
}

impl<const D: usize, K: Kernel<D>> Refiner<D> for Refinement<D, K> {
    fn name(&self) -> &'static str {
        "split/merge"
    }

    fn initialise(&mut self, particles: &mut ParticleSet<D>) -> Result<Ledger, RefineError> {
        let lv = match particles.scalar_field(LEVEL) {
            Some(h) => h,
            None => particles.add_scalar_field(LEVEL).map_err(|e| RefineError::Particles(e.to_string()))?,
        };
        self.level = Some(lv);
        self.walls = (0..particles.len())
            .filter(|&i| particles.kinds()[i] == ParticleKind::Boundary)
            .map(|i| particles.positions()[i])
            .collect();
        if !self.walls.is_empty() {
            // Cells of level 0's spacing: the check's reach (a daughter's spacing) is at most
            // that of level 1, and a tank's walls in cells of that size can pass the cell
            // list's limit (the Wigley tank's: 1.6e6 cells of 2.1 cm).
            self.wall_cells
                .update(&self.walls, self.spacing(0))
                .map_err(|e| RefineError::Particles(e.to_string()))?;
        }
        let mut ledger = Ledger::default();
        for _ in 0..self.max_level {
            ledger += self.split_pass(particles)?;
        }
        if ledger.splits > 0 {
            self.smooth_h(particles)?;
        }
        Ok(ledger)
    }

    fn due(&self, step: u64) -> bool {
        step.is_multiple_of(self.params.every)
    }

    fn pass(&mut self, particles: &mut ParticleSet<D>) -> Result<Ledger, RefineError> {
        let mut ledger = self.split_pass(particles)?;
        if self.params.merge {
            ledger += self.merge_pass(particles)?;
        }
        Ok(ledger)
    }

    fn settle(&mut self, particles: &mut ParticleSet<D>, changed: bool) -> Result<(), RefineError> {
        if changed {
            self.smooth_h(particles)?;
        }
        Ok(())
    }

    fn mirror_across(&mut self, plane: SymmetryPlane) {
        self.plane = Some(plane);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{BoxRegion, Pattern};
    use proptest::prelude::*;
    use sph_kernels::CubicSpline;

    fn fluid(x: Vector<2>, v: Vector<2>, m: Real, h: Real) -> NewParticle<2> {
        NewParticle {
            position: x,
            velocity: v,
            mass: m,
            density: 1000.0 + m,
            pressure: 0.0,
            smoothing_length: h,
            kind: ParticleKind::Fluid,
        }
    }

    fn totals(p: &ParticleSet<2>) -> (Real, Vector<2>, Vector<2>) {
        let (m, x, v) = (p.masses(), p.positions(), p.velocities());
        let mass: Real = m.iter().sum();
        let mom = (0..p.len()).map(|i| v[i] * m[i]).sum::<Vector<2>>();
        let centre = (0..p.len()).map(|i| x[i] * m[i]).sum::<Vector<2>>() / mass;
        (mass, mom, centre)
    }

    fn scheme(pattern: Pattern, region: BoxRegion<2>, merge: bool) -> Refinement<2, CubicSpline> {
        let (stencil, _) = crate::optimise::level_stencil::<2, _>(CubicSpline, pattern, 1.5);
        let params = RefinementParams { stencil, dp: 0.01, h: 0.015, every: 1, merge };
        Refinement::new(CubicSpline, params, vec![Box::new(region)]).unwrap()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]

        /// Every split and merge keeps the mass exactly (to round-off) and the momentum and
        /// centre of mass to round-off, on random particles; the ledger's books agree.
        #[test]
        fn splits_and_merges_conserve_mass_and_momentum(
            seed in proptest::collection::vec((0.0..1.0f64, 0.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64, 0.5..2.0f64), 10..60),
            hexagon in any::<bool>(),
        ) {
            let pattern = if hexagon { Pattern::Hexagon } else { Pattern::Square };
            let mut p = ParticleSet::<2>::new();
            for &(a, b, u, w, m) in &seed {
                p.push(fluid(Vector::<2>::new(a * 0.1, b * 0.1), Vector::<2>::new(u, w), m * 0.1, 0.015));
            }
            let before = totals(&p);
            let all = BoxRegion { min: Vector::<2>::new(-1.0, -1.0), max: Vector::<2>::new(1.0, 1.0), level: 1 };
            let mut r = scheme(pattern, all, true);
            let ledger = r.initialise(&mut p).unwrap();
            prop_assert_eq!(ledger.splits as usize, seed.len());
            prop_assert_eq!(p.len(), seed.len() * pattern.daughters());
            let after = totals(&p);
            prop_assert!((after.0 - before.0).abs() <= 1e-14 * before.0);
            prop_assert!((ledger.mass_created - ledger.mass_removed).abs() <= 1e-14 * before.0);
            prop_assert!((after.1 - before.1).norm() <= 1e-13 * (1.0 + before.1.norm()));
            prop_assert!((after.2 - before.2).norm() <= 1e-14);
            // Now the region is elsewhere: the daughters merge back where partners allow.
            let far = BoxRegion { min: Vector::<2>::new(5.0, 5.0), max: Vector::<2>::new(6.0, 6.0), level: 1 };
            let mut back = scheme(pattern, far, true);
            back.initialise(&mut p).unwrap();
            let ledger = back.apply(&mut p, 1).unwrap();
            prop_assert!(ledger.merges > 0);
            prop_assert_eq!(ledger.removed, ledger.merges * pattern.daughters() as u64);
            prop_assert_eq!(p.len() as i64, (seed.len() * pattern.daughters()) as i64 + ledger.net());
            let merged = totals(&p);
            prop_assert!((merged.0 - before.0).abs() <= 1e-14 * before.0);
            prop_assert!((merged.1 - before.1).norm() <= 1e-13 * (1.0 + before.1.norm()));
            prop_assert!((merged.2 - before.2).norm() <= 1e-14);
            let lv = p.scalar_field(LEVEL).unwrap();
            let levels = p.scalar(lv);
            prop_assert!(levels.iter().all(|&l| l == 0.0 || l == 1.0));
            prop_assert_eq!(levels.iter().filter(|&&l| l == 0.0).count() as u64, ledger.merges);
        }
    }

    #[test]
    fn ids_are_new_for_daughters_and_extras_follow_the_parent() {
        let mut p = ParticleSet::<2>::new();
        let tag = p.add_scalar_field("tag").unwrap();
        p.push(fluid(Vector::<2>::new(0.5, 0.5), Vector::<2>::new(1.0, 0.0), 0.1, 0.015));
        p.push(fluid(Vector::<2>::new(0.9, 0.5), Vector::<2>::new(1.0, 0.0), 0.1, 0.015));
        p.scalar_mut(tag)[0] = 7.0;
        let region = BoxRegion { min: Vector::<2>::new(0.4, 0.4), max: Vector::<2>::new(0.6, 0.6), level: 1 };
        let mut r = scheme(Pattern::Square, region, false);
        r.initialise(&mut p).unwrap();
        assert_eq!(p.len(), 5);
        // The unsplit particle keeps its id; the daughters have ids never used before.
        assert_eq!(p.ids()[0].0, 1);
        assert!(p.ids()[1..].iter().all(|id| id.0 >= 2));
        assert!(p.scalar(tag)[1..].iter().all(|&t| t == 7.0));
        assert!(p.smoothing_lengths()[1..].iter().all(|&h| (h - 0.0075).abs() < 1e-15));
    }

    /// A pass splits only the particles of this process: a halo copy (another process's
    /// particle, `HALO_COPY`) inside the region is left for its owner.
    #[test]
    fn a_pass_leaves_the_halo_copies_to_their_owner() {
        let mut p = ParticleSet::<2>::new();
        p.push(fluid(Vector::<2>::new(0.45, 0.5), Vector::<2>::zeros(), 0.1, 0.015));
        p.push(fluid(Vector::<2>::new(0.55, 0.5), Vector::<2>::zeros(), 0.1, 0.015));
        let halo = p.add_scalar_field(sph_core::HALO_FIELD).unwrap();
        p.scalar_mut(halo)[1] = sph_core::HALO_COPY;
        let copy = p.ids()[1];
        let region = BoxRegion { min: Vector::<2>::new(0.4, 0.4), max: Vector::<2>::new(0.6, 0.6), level: 1 };
        let mut r = scheme(Pattern::Square, region, false);
        let ledger = r.initialise(&mut p).unwrap();
        assert_eq!((ledger.splits, ledger.created, p.len()), (1, 4, 5));
        let k = p.ids().iter().position(|&id| id == copy).expect("the copy is still there");
        assert_eq!((p.positions()[k], p.scalar(halo)[k]), (Vector::<2>::new(0.55, 0.5), sph_core::HALO_COPY));
        // Nor does a later pass split it.
        assert_eq!(r.pass(&mut p).unwrap().splits, 0);
    }

    /// Four particles of level 1 merge where nothing else is near; with another particle
    /// where the merged one would go, or with the group spread wider than the merged spacing
    /// about its centre, they do not, and the refusal is counted.
    #[test]
    fn a_merge_onto_another_particle_or_of_a_spread_group_is_blocked() {
        let far = BoxRegion { min: Vector::<2>::new(5.0, 5.0), max: Vector::<2>::new(6.0, 6.0), level: 1 };
        let merge = |fine: &[[Real; 2]], extra: Option<[Real; 2]>| {
            let mut p = ParticleSet::<2>::new();
            let lv = p.add_scalar_field(LEVEL).unwrap();
            for x in fine {
                p.push(fluid(Vector::<2>::new(x[0], x[1]), Vector::<2>::zeros(), 0.025, 0.0075));
                let last = p.len() - 1;
                p.scalar_mut(lv)[last] = 1.0;
            }
            if let Some(x) = extra {
                p.push(fluid(Vector::<2>::new(x[0], x[1]), Vector::<2>::zeros(), 0.1, 0.015));
            }
            let mut back = scheme(Pattern::Square, far.clone(), true);
            back.initialise(&mut p).unwrap();
            let ledger = back.apply(&mut p, 1).unwrap();
            (ledger.merges, ledger.merge_blocked)
        };
        // Daughters of a parent at (0.5, 0.5), dp = 0.01 m.
        let block = [[0.4975, 0.4975], [0.5025, 0.4975], [0.4975, 0.5025], [0.5025, 0.5025]];
        assert_eq!(merge(&block, None), (1, 0));
        // A particle 0.4 dp from where the merged one would be; then one 0.6 dp away.
        assert_eq!(merge(&block, Some([0.504, 0.5])), (0, 1));
        assert_eq!(merge(&block, Some([0.506, 0.5])), (1, 0));
        // Lopsided: the first member 1.05 dp from the group's centre (all within its support).
        let lopsided = [[0.5, 0.5], [0.514, 0.5], [0.514, 0.502], [0.514, 0.498]];
        assert_eq!(merge(&lopsided, None), (0, 1));
    }

    /// The daughters tile the parent's cell (square: offsets of a quarter of its spacing on
    /// each axis) whatever the parent's own h: smooth_h draws a coarse particle's h down
    /// beside a finer region, and a stencil laid at that h crowded the daughters together
    /// (at the hydrofoil's bands to 0.77 of their spacing, and fluid went through the foil).
    #[test]
    fn daughters_tile_the_parents_cell_whatever_its_smoothed_h() {
        let region = BoxRegion { min: Vector::<2>::new(0.0, 0.0), max: Vector::<2>::new(1.0, 1.0), level: 2 };
        for (level, dp) in [(0.0, 0.01), (1.0, 0.005)] {
            let mut p = ParticleSet::<2>::new();
            let lv = p.add_scalar_field(LEVEL).unwrap();
            let parent = Vector::<2>::new(0.5, 0.5);
            // h at 0.7 of the level's nominal, as beside a finer region.
            p.push(fluid(parent, Vector::<2>::zeros(), 1000.0 * dp * dp, 0.7 * 1.5 * dp));
            p.scalar_mut(lv)[0] = level;
            let mut r = scheme(Pattern::Square, region.clone(), false);
            r.level = Some(lv);
            let ledger = r.split_pass(&mut p).unwrap();
            assert_eq!((ledger.splits, p.len()), (1, 4));
            for x in p.positions() {
                let d = x - parent;
                // The level stencil's eps is the optimiser's, the tiling to about 1e-4.
                let off = |c: Real| (c.abs() - dp / 4.0).abs() < 1e-3 * dp / 4.0;
                assert!(off(d[0]) && off(d[1]), "{d:?}");
            }
            assert!(p.smoothing_lengths().iter().all(|&h| (h - 1.5 * dp / 2.0).abs() < 1e-12));
        }
    }

    /// Three levels in strips along x (0 | 1 | 2, each at its own lattice): the ramp of h at
    /// the 1|2 interface is as wide as level 1's h sets it, not level 0's. A level-2 particle
    /// further from the interface than the average's reach at level 1 (2 x 3 h_1 = 0.045 m)
    /// has exactly level 2's nominal h; one beside the interface lies between the two levels'.
    #[test]
    fn the_ramp_of_h_at_an_interface_is_set_by_its_coarse_side() {
        let mut p = ParticleSet::<2>::new();
        let lv = p.add_scalar_field(LEVEL).unwrap();
        let strips = [(0.0, 0.0, 0.1, 0.01), (1.0, 0.1, 0.2, 0.005), (2.0, 0.2, 0.3, 0.0025)];
        for (level, x0, x1, s) in strips {
            let (nx, ny) = (((x1 - x0) / s + 0.5) as usize, (0.12 / s + 0.5) as usize);
            for a in 0..nx {
                for b in 0..ny {
                    let x = Vector::<2>::new(x0 + (a as Real + 0.5) * s, (b as Real + 0.5) * s);
                    p.push(fluid(x, Vector::<2>::zeros(), 1000.0 * s * s, 1.5 * s));
                    let last = p.len() - 1;
                    p.scalar_mut(lv)[last] = level;
                }
            }
        }
        let nowhere =
            BoxRegion { min: Vector::<2>::new(5.0, 5.0), max: Vector::<2>::new(6.0, 6.0), level: 2 };
        let mut r = scheme(Pattern::Square, nowhere, false);
        r.level = Some(lv);
        r.smooth_h(&mut p).unwrap();
        let (x, h) = (p.positions(), p.smoothing_lengths());
        let at = |px: Real| {
            (0..p.len())
                .min_by(|&a, &b| {
                    let d = |i: usize| (x[i] - Vector::<2>::new(px, 0.06)).norm();
                    d(a).total_cmp(&d(b))
                })
                .unwrap()
        };
        let (h1, h2) = (0.0075, 0.00375);
        let deep = at(0.25);
        assert!((h[deep] - h2).abs() < 1e-12 * h2, "h = {} deep in level 2", h[deep]);
        let edge = at(0.201);
        assert!(h[edge] > 1.05 * h2 && h[edge] < h1, "h = {} at the interface", h[edge]);
    }

    #[test]
    fn a_daughter_that_would_touch_a_wall_blocks_the_split() {
        let mut p = ParticleSet::<2>::new();
        p.push(fluid(Vector::<2>::new(0.5, 0.005), Vector::<2>::zeros(), 0.1, 0.015));
        let mut wall = fluid(Vector::<2>::new(0.5, -0.001), Vector::<2>::zeros(), 0.1, 0.015);
        wall.kind = ParticleKind::Boundary;
        p.push(wall);
        let region = BoxRegion { min: Vector::<2>::new(0.0, 0.0), max: Vector::<2>::new(1.0, 1.0), level: 1 };
        let mut r = scheme(Pattern::Square, region, false);
        let ledger = r.initialise(&mut p).unwrap();
        assert_eq!((ledger.splits, ledger.blocked, p.len()), (0, 1, 2));
    }

    /// A parent 1 mm from a symmetry plane (y = 0, the domain above) splits into the hexagon's
    /// seven daughters, 3.8 mm from it: those the stencil puts below the plane are laid at
    /// their images, with the velocity reflected, so the daughters are the whole domain's on
    /// this side of the plane (the parent's own, and those of its image that cross up).
    #[test]
    fn daughters_beyond_a_symmetry_plane_are_laid_at_their_images() {
        let plane = SymmetryPlane { axis: 1, at: 0.0, domain_above: true };
        let parent = Vector::<2>::new(0.5, 0.001);
        let region =
            BoxRegion { min: Vector::<2>::new(0.0, -1.0), max: Vector::<2>::new(1.0, 1.0), level: 1 };
        let split = |mirror: bool| {
            let mut p = ParticleSet::<2>::new();
            p.push(fluid(parent, Vector::<2>::new(1.0, 0.5), 0.1, 0.015));
            let mut r = scheme(Pattern::Hexagon, region.clone(), false);
            if mirror {
                r.mirror_across(plane);
            }
            let ledger = r.initialise(&mut p).unwrap();
            (p, ledger)
        };
        let (free, _) = split(false);
        let (mirrored, ledger) = split(true);
        let below = (0..free.len()).filter(|&i| free.positions()[i].y < 0.0).count();
        assert!(below > 0, "the stencil puts no daughter below the plane");
        assert_eq!(ledger.mirrored as usize, below);
        assert_eq!(mirrored.len(), 7);
        for i in 0..free.len() {
            let (x, v) = (free.positions()[i], free.velocities()[i]);
            let (x, v) = if x.y < 0.0 { (plane.reflect_point(x), plane.reflect_vector(v)) } else { (x, v) };
            assert!(x.y >= 0.0);
            let k =
                (0..mirrored.len()).find(|&k| (mirrored.positions()[k] - x).norm() < 1e-15).expect("laid");
            assert_eq!(mirrored.velocities()[k], v);
            assert_eq!(mirrored.masses()[k], free.masses()[i]);
        }
    }

    #[test]
    fn bad_parameters_name_the_field() {
        let region = || -> Vec<Box<dyn Region<2>>> {
            vec![Box::new(BoxRegion { min: Vector::<2>::zeros(), max: Vector::<2>::zeros(), level: 1 })]
        };
        let stencil = Stencil::equal_masses(Pattern::Square, 0.2, 0.5);
        let params = RefinementParams { stencil, dp: 0.01, h: 0.015, every: 1, merge: true };
        let e = Refinement::new(CubicSpline, RefinementParams { every: 0, ..params }, region()).unwrap_err();
        assert!(e.to_string().contains("refinement.every"), "{e}");
        let s3 = Stencil::equal_masses(Pattern::Icosahedron, 0.2, 0.5);
        let e =
            Refinement::new(CubicSpline, RefinementParams { stencil: s3, ..params }, region()).unwrap_err();
        assert!(e.to_string().contains("refinement.pattern"), "{e}");
        let e = Refinement::<2, _>::new(CubicSpline, params, vec![]).unwrap_err();
        assert!(e.to_string().contains("refinement.regions"), "{e}");
    }
}
