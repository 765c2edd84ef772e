//! How many particles a case lays out, and whether the machine can hold them: checked before
//! anything is allocated, so that a dp too small for the machine is a clear error with the
//! count it would need, not an abort or a wrapped index.

use crate::case::{to_vector, BodyConfig, Case};
use crate::CaseError;
use sph_core::{Real, Vector};
use sph_geometry::{body_particle_estimate, box_points, solid_particle_bound, tank_wall_count};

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
}

impl ParticleCount {
    /// All of them.
    pub fn total(&self) -> u64 {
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
            // The lattice points of the bounds: an upper bound (a hull's layers fill most of it).
            let solid = body
                .solid()
                .map_err(|e| CaseError::invalid("geometry.bodies", body.kind_name(), e.to_string()))?;
            walls = walls.saturating_add(solid_particle_bound(&*solid, s).ok_or_else(|| too_many("a body"))?);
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
    Ok(ParticleCount { fluid, walls, buffers })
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
    let describe =
        || format!("{total} particles ({} fluid, {} walls, {} buffers)", n.fluid, n.walls, n.buffers);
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
