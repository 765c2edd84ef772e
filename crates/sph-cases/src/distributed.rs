//! A case run across ranks (crate `sph-parallel`): threads of this process through
//! [`sph_parallel::ThreadRank`], or processes of an MPI job (`mpirun -n N sph-cases run`, with
//! the `mpi` feature). Every rank builds the case and keeps its slab; rank 0 writes
//! `diagnostics.csv` from sums over the ranks; each rank writes its own piece of every
//! snapshot (`vtk/particles_NNNNN_R.vtu`) and rank 0 the `vtk/particles_NNNNN.pvtu` that
//! ParaView opens as one data set, listed in `particles.pvd`.
//!
//! What this first distributed run cannot do is refused with a message, never run silently
//! wrong: open boundaries and refinement (they create particles, whose ids a rank cannot yet
//! draw without clashing with another's). The outputs it does not write yet (gauges, body
//! loads, the validation measures, checkpoints) are listed at the start
//! ([`outputs_left_out`]).

use crate::build;
use crate::case::{BoundaryName, Case};
use crate::run::RunOptions;
use crate::CaseError;
use sph_core::{ParticleKind, ParticleSet, Real};
use sph_io::{write_pvtu, write_vtu, CsvWriter, PvdSeries};
use sph_parallel::{Communicator, Decomposition, Distributed};
use std::time::Instant;

/// What a distributed run reports (the same on every rank).
#[derive(Debug, Clone, PartialEq)]
pub struct DistributedReport {
    /// Ranks.
    pub ranks: usize,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time reached, s.
    pub time: Real,
    /// Wall-clock time of the time loop on rank 0, s.
    pub wall_seconds: Real,
    /// Particles owned over all ranks at the end.
    pub particles: usize,
    /// Halo copies over all ranks at the end, against the owned particles.
    pub halo_fraction: Real,
    /// The cuts' moves during the run.
    pub rebalances: u64,
}

/// How far a rank must see past its slab for this case, m: the kernel's support radius,
/// twice that where a step reads a neighbour's own neighbourhood (mDBC and Adami set a wall
/// particle from the fluid around it, shifting moves a particle by its neighbours' updated
/// positions), and for mDBC the longest mirror vector (its ghost nodes lie that far inside
/// the fluid).
pub fn halo_width<const D: usize>(case: &Case, particles: &ParticleSet<D>) -> Real {
    let support = case.kernel.support() * case.h();
    let second = matches!(case.boundary, BoundaryName::Mdbc | BoundaryName::Adami) || case.shifting.is_some();
    let mirror = match (case.boundary, particles.vector_field("wall_normal")) {
        (BoundaryName::Mdbc, Some(h)) => particles.vector(h).iter().map(|m| m.norm()).fold(0.0, Real::max),
        _ => 0.0,
    };
    support * if second { 2.0 } else { 1.0 } + mirror
}

/// Refuses what a distributed run cannot run right yet, naming the field: open boundaries
/// and refinement create particles, whose ids a rank cannot yet draw without clashing with
/// another rank's.
pub fn check_supported(case: &Case) -> Result<(), CaseError> {
    let refuse = |field: &str, value: String| {
        Err(CaseError::invalid(
            field,
            value,
            "left out in a distributed run (not supported across ranks yet)",
        ))
    };
    if !case.geometry.open_boundaries.is_empty() {
        return refuse("geometry.open_boundaries", format!("{} zones", case.geometry.open_boundaries.len()));
    }
    if case.refinement.is_some() {
        return refuse("refinement", "Some(..)".into());
    }
    Ok(())
}

/// The outputs of the case that a distributed run does not write yet (said at the start).
pub fn outputs_left_out(case: &Case) -> Vec<&'static str> {
    let mut out = Vec::new();
    if !case.gauges.is_empty() {
        out.push("gauges.csv");
    }
    if !case.geometry.bodies.is_empty() {
        out.push("forces.csv (the bodies are walls as usual; their loads are not summed)");
    }
    if case.front.is_some() || case.validation.is_some() {
        out.push("the front and the validation measures");
    }
    out.push("checkpoints");
    out
}

/// Runs a case on the rank `comm` is, to the end time (or `opts.max_steps`).
pub fn run<const D: usize, C: Communicator + 'static>(
    case: &Case,
    opts: &RunOptions,
    comm: C,
) -> Result<DistributedReport, CaseError> {
    check_supported(case)?;
    let (rank, ranks) = (comm.rank(), comm.size());
    let (solver, _) = build::solver::<D>(case)?;
    let halo_width = halo_width(case, solver.particles());
    // The skin of the solver's own neighbour list: a settlement about as often as it rebuilds.
    let skin = 0.1 * case.kernel.support() * case.h();
    // The cuts balance the fluid alone: on the 3D benchmark on two ranks, weighting a wall
    // particle 0.3 or 1 took 34 s and 40 s against 30 s (docs/performance.md).
    let wall_weight = 0.0;
    let options = Decomposition {
        axis: None,
        halo_width,
        skin,
        wall_weight,
        rebalance_above: 1.1,
        rebalance_every: 100,
    };
    let mut d = Distributed::new(comm, solver, options)?;
    let dir = &opts.out_dir;
    if rank == 0 {
        std::fs::create_dir_all(dir.join("vtk")).map_err(|e| CaseError::output(dir, e))?;
        let case_path = dir.join("case.ron");
        std::fs::write(&case_path, case.to_ron()?).map_err(|e| CaseError::output(&case_path, e))?;
    }
    let mut books = Books::create(opts, rank)?;
    books.write(&mut d, case, opts)?;
    let end_time = opts.end_time.unwrap_or(case.end_time);
    let start = Instant::now();
    let result = loop {
        let t = d.solver().time();
        if t >= end_time || opts.max_steps.is_some_and(|m| d.solver().steps() >= m) {
            break Ok(());
        }
        if let Err(e) = d.step() {
            break Err(e);
        }
        books.write(&mut d, case, opts)?;
    };
    let wall_seconds = start.elapsed().as_secs_f64();
    // The last state, stable or not, stays on disk.
    books.snapshot(&mut d, opts)?;
    result?;
    let c = d.counts();
    let sums = d.sum(&[c.owned as Real, c.halo as Real]);
    Ok(DistributedReport {
        ranks,
        steps: d.solver().steps(),
        time: d.solver().time(),
        wall_seconds,
        particles: sums[0] as usize,
        halo_fraction: sums[1] / sums[0].max(1.0),
        rebalances: d.rebalances(),
    })
}

/// The outputs of a distributed run and when each is next due.
struct Books {
    diagnostics: Option<CsvWriter>,
    series: Option<PvdSeries>,
    next_row: Real,
    next_snapshot: Real,
    snapshots: usize,
}

const HEADER: [&str; 9] =
    ["time", "step", "dt", "fluid", "halo", "max_owned", "mass", "kinetic_energy", "rebalances"];

impl Books {
    fn create(opts: &RunOptions, rank: usize) -> Result<Self, CaseError> {
        let dir = &opts.out_dir;
        let (diagnostics, series) = if rank == 0 {
            let csv = CsvWriter::create(&dir.join("diagnostics.csv"), &HEADER)?;
            let pvd = opts.write_vtk.then(|| PvdSeries::new(dir, "particles")).transpose()?;
            (Some(csv), pvd)
        } else {
            (None, None)
        };
        Ok(Self { diagnostics, series, next_row: 0.0, next_snapshot: 0.0, snapshots: 0 })
    }

    /// A diagnostics row and a snapshot when due (every rank calls this after every step).
    fn write<const D: usize, C: Communicator + 'static>(
        &mut self,
        d: &mut Distributed<D, C>,
        case: &Case,
        opts: &RunOptions,
    ) -> Result<(), CaseError> {
        let t = d.solver().time();
        if t >= self.next_row {
            self.next_row = t + case.diagnostics_interval;
            let p = d.solver().particles();
            let fluid: Vec<usize> = {
                let own = p.owns();
                (0..p.len()).filter(|&i| own(i) && p.kinds()[i] == ParticleKind::Fluid).collect()
            };
            let mass: Real = fluid.iter().map(|&i| p.masses()[i]).sum();
            let ke: Real =
                fluid.iter().map(|&i| 0.5 * p.masses()[i] * p.velocities()[i].norm_squared()).sum();
            let c = d.counts();
            let s = d.sum(&[fluid.len() as Real, c.halo as Real, mass, ke]);
            let row = [
                t,
                d.solver().steps() as Real,
                d.solver().last_dt(),
                s[0],
                s[1],
                c.max_owned as Real,
                s[2],
                s[3],
                d.rebalances() as Real,
            ];
            if let Some(w) = &mut self.diagnostics {
                w.row(&row)?;
            }
        }
        if opts.write_vtk && t >= self.next_snapshot {
            self.next_snapshot = t + case.output_interval;
            self.snapshot(d, opts)?;
        }
        Ok(())
    }

    /// Each rank's piece of a snapshot of its own particles, and rank 0's `.pvtu`.
    fn snapshot<const D: usize, C: Communicator + 'static>(
        &mut self,
        d: &mut Distributed<D, C>,
        opts: &RunOptions,
    ) -> Result<(), CaseError> {
        if !opts.write_vtk {
            return Ok(());
        }
        let ((rank, ranks), k) = (d.rank(), self.snapshots);
        self.snapshots += 1;
        let p = d.solver().particles();
        let keep: Vec<bool> = (0..p.len()).map(p.owns()).collect();
        let mut own = p.clone();
        own.remove_where(|i| !keep[i]);
        let vtk = opts.out_dir.join("vtk");
        let piece = |r: usize| format!("particles_{k:05}_{r}.vtu");
        write_vtu(&vtk.join(piece(rank)), &own, d.solver().time())?;
        // Every piece is on disk before the .pvtu names it.
        d.sum(&[0.0]);
        if let Some(series) = &mut self.series {
            let name = format!("particles_{k:05}.pvtu");
            write_pvtu(&vtk.join(&name), &own, &(0..ranks).map(piece).collect::<Vec<_>>())?;
            series.add(d.solver().time(), &format!("vtk/{name}"))?;
        }
        Ok(())
    }
}
