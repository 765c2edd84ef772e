//! How many particles a case lays out, and whether the machine can hold them: checked before
//! anything is allocated, so that a dp too small for the machine is a clear error with the
//! count it would need, not an abort or a wrapped index.

use crate::case::{to_vector, BodyConfig, BoundaryName, Case, RegionConfig};
use crate::CaseError;
use sph_core::{Real, Vector};
use sph_geometry::{
    body_particle_estimate, box_points, solid_particle_bound, solid_particle_count, tank_wall_count,
};
use sph_refine::region::target_level;

/// A lower bound of the memory a particle needs during a run, bytes: its columns and the
/// integrator's history (2D about 130 B, 3D 160 B), the derivatives and pair factors (70 B,
/// 100 B), and its rows of the neighbour list at u32 per entry (some 30 neighbours in 2D, 100
/// in 3D). The run needs more (the cell lists, the output buffers), so a case refused by this
/// bound cannot run.
pub const MIN_BYTES_PER_PARTICLE: [usize; 2] = [300, 650];

/// The particles of a case: fluid (before the lattice points inside bodies are left out),
/// tank walls, body walls and open-boundary buffers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ParticleCount {
    /// Fluid lattice points of the blocks.
    pub fluid: u64,
    /// Tank and body wall particles (bodies estimated from their perimeter).
    pub walls: u64,
    /// Buffer particles of the open boundaries.
    pub buffers: u64,
    /// At most the mirror images of a symmetry plane: the lattice points of the slab the
    /// images fill (0 without a plane).
    pub images: u64,
}

impl ParticleCount {
    /// All of them, images included.
    pub fn total(&self) -> u64 {
        self.own().saturating_add(self.images)
    }

    /// The case's own particles: fluid, walls and buffers.
    pub fn own(&self) -> u64 {
        self.fluid.saturating_add(self.walls).saturating_add(self.buffers)
    }
}

/// Counts the particles of a validated case without laying them out.
///
/// # Errors
/// A count that does not fit in a `u64` (dp too small for the extent of the case).
pub fn count<const D: usize>(case: &Case) -> Result<ParticleCount, CaseError> {
    let dp = case.dp;
    let too_many = |what: &str| {
        CaseError::invalid(
            "dp",
            dp,
            format!("a spacing that gives a countable number of particles ({what} overflows a 64-bit count)"),
        )
    };
    let points = |lo: &Vector<D>, hi: &Vector<D>, what: &str| {
        box_points(lo, hi, dp).map(|n| n as u64).ok_or_else(|| too_many(what))
    };
    let g = &case.geometry;
    let mut fluid: u64 = 0;
    for (b, block) in g.fluid.iter().enumerate() {
        let n = points(
            &to_vector::<D>(&block.min),
            &to_vector::<D>(&block.max),
            &format!("geometry.fluid[{b}]"),
        )?;
        fluid = fluid.checked_add(n).ok_or_else(|| too_many("the fluid"))?;
    }
    let (min, max) = (to_vector::<D>(&g.tank_min), to_vector::<D>(&g.tank_max));
    let layers = case.wall_layers();
    let mut walls = tank_wall_count(&min, &max, dp, layers, g.closed_top, case.open_ends::<D>())
        .ok_or_else(|| too_many("the tank walls"))? as u64;
    // Bodies in refined regions have walls at the region's spacing, as thick as at dp.
    let spacings = super::refine::body_wall_spacings(case);
    if D == 2 {
        for (shape, &s) in case.body_shapes()?.iter().zip(&spacings) {
            let n = body_particle_estimate(&**shape, s, super::refine::body_wall_layers(case, s))
                .ok_or_else(|| too_many("a body"))?;
            walls = walls.saturating_add(n);
        }
    }
    for (body, &s) in g.bodies.iter().zip(&spacings) {
        if let BodyConfig::Box { min, max } = body {
            let n = box_points(&to_vector::<D>(min), &to_vector::<D>(max), s)
                .ok_or_else(|| too_many("a body"))?;
            walls = walls.saturating_add(n as u64);
        } else if D == 3 && body.is_solid() {
            let solid = body
                .solid()
                .map_err(|e| CaseError::invalid("geometry.bodies", body.kind_name(), e.to_string()))?;
            walls =
                walls.saturating_add(solid_wall_count(case, &*solid, s).ok_or_else(|| too_many("a body"))?);
        }
    }
    let mut buffers: u64 = 0;
    for zone in &g.open_boundaries {
        let a = Case::open_axis(zone);
        let (mut lo, mut hi) = (min, max);
        hi[D - 1] = hi[D - 1].min(zone.level);
        lo[a] = 0.0;
        hi[a] = dp;
        let opening = points(&lo, &hi, "an open boundary")?;
        buffers = buffers.saturating_add(opening.saturating_mul(case.open_layers(zone) as u64));
    }
    let fluid = fluid.checked_add(refined_extra::<D>(case)?).ok_or_else(|| too_many("the refined fluid"))?;
    let images = image_bound::<D>(case).ok_or_else(|| too_many("the symmetry plane's images"))?;
    Ok(ParticleCount { fluid, walls, buffers, images })
}

/// The most lattice points of a curved 3D body's bounds that [`solid_wall_count`] visits one
/// by one (a signed distance each, a few seconds); beyond it the bounds' lattice is the count.
const COUNTED_SOLID_POINTS: u64 = 1 << 22;

/// The wall particles of a curved 3D body at spacing s: the lattice layers counted as the
/// build lays them (inside the tank, so a hull on its centre plane is half a hull), where the
/// bounds hold at most [`COUNTED_SOLID_POINTS`]; otherwise, and for conforming layers, the
/// lattice points of the bounds cut to the tank, an upper bound (a slender hull fills a
/// quarter of its bounds). `None` where the bound overflows.
fn solid_wall_count(case: &Case, solid: &dyn sph_geometry::Shape3, s: Real) -> Option<u64> {
    let tank = tank_box::<3>(case);
    let conforming = case.geometry.solid_walls == Some(crate::case::SolidWalls::Conforming);
    if conforming || solid_particle_bound(solid, s, None)? > COUNTED_SOLID_POINTS {
        return solid_particle_bound(solid, s, Some(tank));
    }
    let layers = super::refine::body_wall_layers(case, s);
    Some(solid_particle_count(solid, &tank.0, s, layers, &inside_tank(case)))
}

/// The tank's corners, its top at infinity where it is open (the top is then no wall, and a
/// body's walls above it are kept).
pub(crate) fn tank_box<const D: usize>(case: &Case) -> (Vector<D>, Vector<D>) {
    let g = &case.geometry;
    let (lo, mut hi) = (to_vector::<D>(&g.tank_min), to_vector::<D>(&g.tank_max));
    if !g.closed_top {
        hi[D - 1] = Real::INFINITY;
    }
    (lo, hi)
}

/// Whether a 3D body's wall particle at x is kept: strictly inside [`tank_box`].
pub(crate) fn inside_tank(case: &Case) -> impl Fn(&Vector<3>) -> bool {
    let (lo, hi) = tank_box::<3>(case);
    move |x: &Vector<3>| (0..3).all(|k| x[k] > lo[k] && x[k] < hi[k])
}

/// The lattice points of the slab a symmetry plane's images fill: as deep as their reach (the
/// pair sums' reach, `Case::pair_reach_without_mirrors`, with mDBC's mirror vectors at their
/// longest across the wall layers, 2 layers - 1 spacings) and the skin, across the tank and
/// its walls. An upper bound: the slab's points in air hold no particle, and the mDBC term
/// bounds the ghost-node term of `build::mirror` (which takes the wall's actual mirror
/// vectors toward the plane) by the longest one the layers allow.
fn image_bound<const D: usize>(case: &Case) -> Option<u64> {
    let Some(plane) = case.symmetry_plane() else { return Some(0) };
    let g = &case.geometry;
    let support = case.kernel.support() * case.h();
    let layers = case.wall_layers() as Real;
    let mirror = if case.boundary == BoundaryName::Mdbc { (2.0 * layers - 1.0) * case.dp } else { 0.0 };
    let depth = case.pair_reach_without_mirrors() + mirror + 0.25 * support;
    let reach = layers * case.dp;
    let (mut lo, mut hi) = (to_vector::<D>(&g.tank_min), to_vector::<D>(&g.tank_max));
    for k in (0..D).filter(|&k| k != plane.axis) {
        lo[k] -= reach;
        hi[k] += reach;
    }
    let a = plane.axis;
    (lo[a], hi[a]) =
        if plane.domain_above { (plane.at, plane.at + depth) } else { (plane.at - depth, plane.at) };
    box_points(&lo, &hi, case.dp).map(|n| n as u64 + 1)
}

/// The particles a case's refinement adds at the start, over the parents they replace: each
/// lattice point of the fluid blocks in a region of level L, outside the bodies, becomes N^L
/// particles (N the pattern's daughters). Only the points within the regions' bounds are
/// visited. Splits refused beside walls make the build lay out a little fewer.
fn refined_extra<const D: usize>(case: &Case) -> Result<u64, CaseError> {
    let Some(r) = &case.refinement else {
        return Ok(0);
    };
    let regions = super::refine::regions::<D>(case, r)?;
    let daughters = super::refine::pattern(r.pattern).daughters() as u64;
    let g = &case.geometry;
    let (mut lo, mut hi) = (Vector::<D>::repeat(Real::INFINITY), Vector::<D>::repeat(Real::NEG_INFINITY));
    let solids: Vec<Box<dyn sph_geometry::Shape3>> =
        if D == 3 { g.bodies.iter().filter_map(|b| b.solid().ok()).collect() } else { Vec::new() };
    let shapes = if D == 2 { case.body_shapes()? } else { Vec::new() };
    for region in &r.regions {
        let (a, b) = match region {
            RegionConfig::Box { min, max, .. } => (to_vector::<D>(min), to_vector::<D>(max)),
            RegionConfig::Band { body, width, .. } => {
                let (a, b) =
                    super::refine::body_bounds(&g.bodies[*body]).unwrap_or((vec![0.0; D], vec![0.0; D]));
                let grow =
                    |v: &[Real], w: Real| Vector::<D>::from_fn(|k, _| v.get(k).copied().unwrap_or(0.0) + w);
                (grow(&a, -width), grow(&b, *width))
            }
        };
        lo = lo.inf(&a);
        hi = hi.sup(&b);
    }
    let inside_body = |x: &Vector<D>| {
        let p = |k: usize| x[k.min(D - 1)];
        shapes.iter().any(|s| s.signed_distance(&Vector::<2>::new(p(0), p(1))) < 0.0)
            || solids.iter().any(|s| s.signed_distance(&Vector::<3>::new(p(0), p(1), p(2))) < 0.0)
    };
    let mut extra: u64 = 0;
    for block in &g.fluid {
        let (bmin, bmax) = (to_vector::<D>(&block.min), to_vector::<D>(&block.max));
        let n: [usize; D] =
            std::array::from_fn(|k| ((bmax[k] - bmin[k]) / case.dp + 1e-6).floor().max(0.0) as usize);
        let first: [usize; D] = std::array::from_fn(|k| {
            ((lo[k] - bmin[k]) / case.dp - 1.0).floor().clamp(0.0, n[k] as Real) as usize
        });
        let last: [usize; D] = std::array::from_fn(|k| {
            ((hi[k] - bmin[k]) / case.dp + 1.0).ceil().clamp(0.0, n[k] as Real) as usize
        });
        if (0..D).any(|k| first[k] >= last[k]) {
            continue;
        }
        let mut idx = first;
        loop {
            let x = Vector::<D>::from_fn(|k, _| bmin[k] + (idx[k] as Real + 0.5) * case.dp);
            let level = target_level(&regions, &x);
            if level > 0 && !inside_body(&x) {
                let more = daughters.checked_pow(level as u32).map(|m| m - 1);
                extra = more.and_then(|m| extra.checked_add(m)).ok_or_else(|| {
                    CaseError::invalid(
                        "refinement.regions",
                        level,
                        "a level whose particle count fits in 64 bits",
                    )
                })?;
            }
            let mut k = 0;
            while k < D {
                idx[k] += 1;
                if idx[k] < last[k] {
                    break;
                }
                idx[k] = first[k];
                k += 1;
            }
            if k == D {
                break;
            }
        }
    }
    Ok(extra)
}

/// Memory the system can give a new process, bytes (`MemAvailable` of /proc/meminfo); `None`
/// where it cannot be read.
fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kb.checked_mul(1024)
}

/// Refuses a case whose particles cannot be indexed (u32 indices) or held in `memory` bytes
/// (default: what the system has available), with the count it would need.
pub fn check<const D: usize>(case: &Case, memory: Option<u64>) -> Result<ParticleCount, CaseError> {
    let n = count::<D>(case)?;
    let total = n.total();
    let describe = || {
        format!(
            "{total} particles ({} fluid, {} walls, {} buffers, {} symmetry images)",
            n.fluid, n.walls, n.buffers, n.images
        )
    };
    if total > u32::MAX as u64 {
        return Err(CaseError::invalid(
            "dp",
            format!("{} m, which needs {}", case.dp, describe()),
            format!("at most {} particles in one process (indices are u32)", u32::MAX),
        ));
    }
    let bytes_per = MIN_BYTES_PER_PARTICLE[D.saturating_sub(2).min(1)] as u64;
    if let Some(memory) = memory.or_else(available_memory) {
        let need = total.saturating_mul(bytes_per);
        if need > memory {
            let gib = |b: u64| b as Real / (1u64 << 30) as Real;
            return Err(CaseError::invalid(
                "dp",
                format!("{} m, which needs {} and at least {:.1} GiB", case.dp, describe(), gib(need)),
                format!(
                    "a spacing whose particles fit in the {:.1} GiB this machine has available \
                     ({bytes_per} B per particle at least)",
                    gib(memory)
                ),
            ));
        }
    }
    Ok(n)
}
