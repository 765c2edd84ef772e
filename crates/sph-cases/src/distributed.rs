//! A case run across ranks (crate `sph-parallel`): threads of this process through
//! [`sph_parallel::ThreadRank`], or processes of an MPI job (`mpirun -n N sph-cases run`, with
//! the `mpi` feature). Every rank builds the case and keeps its slab.
//!
//! - Rank 0 writes `diagnostics.csv` from sums over the ranks.
//! - Each rank writes its own piece of every snapshot (`vtk/particles_NNNNN_R.vtu`) and rank 0
//!   the `vtk/particles_NNNNN.pvtu` that ParaView opens as one data set, listed in
//!   `particles.pvd`.
//! - The body loads and the open boundaries' books are summed over the ranks after every
//!   step; the measures of the case (gauges, `forces.csv`, the wave train, the front and the
//!   other validation measures, the final picture) are the observers of a run in one process,
//!   on rank 0, which is sent every rank's particles when one of them is due. (A gather to one
//!   rank: right for the cases of this repository, not for a run of 1e8 particles, whose
//!   measures would have to be summed over the ranks instead.)
//!
//! What a distributed run cannot do is refused with a message, never run silently wrong:
//! refinement (it creates particles from any fluid particle, whose ids a rank cannot yet draw
//! without clashing with another's) and checkpoints ([`outputs_left_out`]).

use crate::build;
use crate::case::{BoundaryName, Case};
use crate::run::{observers, Ending, Findings, ObserverSet, RunOptions, RunState, Schedule, Start};
use crate::CaseError;
use sph_boundary::open::Exchange;
use sph_core::{ParticleKind, ParticleSet, Real};
use sph_io::{write_pvtu, write_vtu, CsvWriter, PvdSeries};
use sph_parallel::{Communicator, Decomposition, Distributed};
use sph_refine::Ledger;
use sph_solver::BodyLoad;
use std::path::Path;
use std::time::Instant;

/// What a distributed run reports (the same on every rank, but for `findings`).
#[derive(Debug, Clone)]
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
    /// What the measures of the case found (rank 0; empty on the others).
    pub findings: Findings,
}

/// How far a rank must see past its slab for this case, m:
/// - the kernel's support radius;
/// - twice that where a step reads a neighbour's own neighbourhood (mDBC and Adami set a wall
///   particle from the fluid around it, shifting moves a particle by its neighbours' updated
///   positions), and for mDBC the longest mirror vector on top (its ghost nodes lie that far
///   inside the fluid);
/// - with open boundaries, one support and twice the thickest zone more: a buffer particle
///   in the halo takes its values from the fluid around its mirror image across the zone's
///   plane (up to twice the zone's thickness away), and a wall particle in the halo may read
///   that buffer particle.
pub fn halo_width<const D: usize>(case: &Case, particles: &ParticleSet<D>) -> Real {
    let support = case.kernel.support() * case.h();
    let second = matches!(case.boundary, BoundaryName::Mdbc | BoundaryName::Adami) || case.shifting.is_some();
    let mirror = match (case.boundary, particles.vector_field("wall_normal")) {
        (BoundaryName::Mdbc, Some(h)) => particles.vector(h).iter().map(|m| m.norm()).fold(0.0, Real::max),
        _ => 0.0,
    };
    let zone = case
        .geometry
        .open_boundaries
        .iter()
        .map(|z| case.open_layers(z) as Real * case.dp)
        .fold(0.0, Real::max);
    let open = if zone > 0.0 { support + 2.0 * zone } else { 0.0 };
    support * if second { 2.0 } else { 1.0 } + mirror + open
}

/// Refuses what a distributed run cannot run right yet, naming the field: refinement
/// creates particles anywhere in the fluid, whose ids a rank cannot yet draw without
/// clashing with another rank's.
pub fn check_supported(case: &Case) -> Result<(), CaseError> {
    if case.refinement.is_some() {
        return Err(CaseError::invalid(
            "refinement",
            "Some(..)",
            "left out in a distributed run (not supported across ranks yet)",
        ));
    }
    Ok(())
}

/// The outputs of the case that a distributed run does not write yet (said at the start).
pub fn outputs_left_out(_case: &Case) -> Vec<&'static str> {
    vec!["checkpoints"]
}

/// What the observers on rank 0 read: every rank's particles as of the last gather, the
/// loads and the books summed over the ranks after every step.
struct Gathered<const D: usize> {
    particles: ParticleSet<D>,
    time: Real,
    steps: u64,
    last_dt: Real,
    loads: Option<Vec<BodyLoad<D>>>,
    exchanged: Exchange,
    refined: Ledger,
}

impl<const D: usize> RunState<D> for Gathered<D> {
    fn particles(&self) -> &ParticleSet<D> {
        &self.particles
    }

    fn time(&self) -> Real {
        self.time
    }

    fn steps(&self) -> u64 {
        self.steps
    }

    fn last_dt(&self) -> Real {
        self.last_dt
    }

    fn body_loads(&self) -> Option<&[BodyLoad<D>]> {
        self.loads.as_deref()
    }

    fn exchanged(&self) -> Exchange {
        self.exchanged
    }

    fn refined(&self) -> Ledger {
        self.refined
    }
}

/// The words one body load takes in a sum over the ranks.
const fn load_words(d: usize) -> usize {
    3 * d + 3
}

/// The measures of a run: on rank 0 the observers and what they read; every rank calls
/// [`Measures::after_step`] so that the sums and gathers meet.
struct Measures<'a, const D: usize> {
    schedule: Option<Schedule<'a, D>>,
    state: Gathered<D>,
}

impl<'a, const D: usize> Measures<'a, D> {
    fn create<C: Communicator + 'static>(
        case: &'a Case,
        case_dir: &Path,
        opts: &RunOptions,
        d: &mut Distributed<D, C>,
    ) -> Result<Self, CaseError> {
        let loads = d.solver().model().body_loads().map(|l| vec![BodyLoad::default(); l.len()]);
        let mut state = Gathered {
            particles: ParticleSet::new(),
            time: d.solver().time(),
            steps: 0,
            last_dt: 0.0,
            loads,
            exchanged: Exchange::default(),
            refined: Ledger::default(),
        };
        let all = d.gather()?;
        let schedule = match all {
            Some(p) => {
                state.particles = p;
                let list = observers::<D>(case, case_dir, opts, &state, Start::Fresh, ObserverSet::Measures)?;
                let mut schedule = Schedule::new(list);
                schedule.start(&state)?;
                Some(schedule)
            }
            None => None,
        };
        Ok(Self { schedule, state })
    }

    /// After every step, on every rank: the sums, a gather when an observer is due, and on
    /// rank 0 the observers.
    fn after_step<C: Communicator + 'static>(&mut self, d: &mut Distributed<D, C>) -> Result<(), CaseError> {
        let s = d.solver();
        let due = self.schedule.as_ref().is_some_and(|sc| sc.any_due(s.time()));
        let books = s.exchanged();
        let mut x = vec![
            if due { 1.0 } else { 0.0 },
            books.created as Real - d.created_elsewhere() as Real,
            books.removed as Real,
            books.mass_in,
            books.mass_out,
        ];
        for l in s.model().body_loads().unwrap_or(&[]) {
            x.extend(l.force.iter().chain(l.pressure.iter()).chain(l.viscous.iter()));
            x.extend(l.moment);
        }
        let (time, steps, last_dt) = (s.time(), s.steps(), s.last_dt());
        let sums = d.sum(&x);
        if sums[0] > 0.0 {
            if let Some(p) = d.gather()? {
                self.state.particles = p;
            }
        }
        let st = &mut self.state;
        (st.time, st.steps, st.last_dt) = (time, steps, last_dt);
        st.exchanged = Exchange {
            created: sums[1] as u64,
            removed: sums[2] as u64,
            mass_in: sums[3],
            mass_out: sums[4],
        };
        if let Some(loads) = &mut st.loads {
            for (l, w) in loads.iter_mut().zip(sums[5..].chunks_exact(load_words(D))) {
                l.force = sph_core::Vector::<D>::from_column_slice(&w[..D]);
                l.pressure = sph_core::Vector::<D>::from_column_slice(&w[D..2 * D]);
                l.viscous = sph_core::Vector::<D>::from_column_slice(&w[2 * D..3 * D]);
                l.moment.copy_from_slice(&w[3 * D..]);
            }
        }
        match &mut self.schedule {
            Some(sc) => sc.after_step(&self.state),
            None => Ok(()),
        }
    }

    /// The last observations and the observers' closing work (every rank calls it).
    fn finish<C: Communicator + 'static>(
        self,
        d: &mut Distributed<D, C>,
        ending: Ending,
    ) -> Result<Findings, CaseError> {
        let mut state = self.state;
        if let Some(p) = d.gather()? {
            state.particles = p;
        }
        match self.schedule {
            Some(sc) => sc.finish(&state, ending),
            None => Ok(Findings::default()),
        }
    }
}

/// Runs a case on the rank `comm` is, to the end time (or `opts.max_steps`); `case_dir`
/// resolves relative paths in the case.
pub fn run<const D: usize, C: Communicator + 'static>(
    case: &Case,
    case_dir: &Path,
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
    // Every rank waits until rank 0 has made the folders.
    d.sum(&[0.0]);
    let mut books = Books::create(opts, rank)?;
    books.write(&mut d, case, opts)?;
    let mut measures = Measures::create(case, case_dir, opts, &mut d)?;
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
        measures.after_step(&mut d)?;
    };
    let wall_seconds = start.elapsed().as_secs_f64();
    // The last state, stable or not, stays on disk.
    books.snapshot(&mut d, opts)?;
    let ending = if result.is_ok() { Ending::Finished } else { Ending::Unstable };
    let findings = measures.finish(&mut d, ending)?;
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
        findings,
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
