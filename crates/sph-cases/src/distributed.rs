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
//! - Checkpoints are per rank (`checkpoints/checkpoint_<step>.rank<R>.ckpt`: the rank's
//!   particles and halo, the cuts, the rows of the last settlement, and on rank 0 the
//!   observers' states); [`resume`] continues on as many ranks as wrote them, and the run
//!   takes the steps it would have taken.
//!
//! - A symmetry plane: each rank lays the images of what it holds, its neighbours' copies
//!   included (the images draw no ids). Refinement: each rank splits and merges its own
//!   particles, every rank fits h when any rank's pass changed something, the ranks number
//!   what they created in consecutive blocks (`Distributed::step`), and the halo reaches the
//!   smoothing's width ([`halo_width`]). With both, each rank lays its images afresh before
//!   the fit of h, so the fit reads the images of every rank's new particles. The refinement
//!   ledger is not in a distributed run's `diagnostics.csv`.

use crate::build;
use crate::case::{BoundaryName, Case};
use crate::run::{
    checkpoint_dir, checkpoints_of, observers, particle_series, rank_suffix, resumed_case, resumed_options,
    save_particle_series, save_run, state_error, Checkpointer, Ending, Findings, ObserverSet, ResumeOptions,
    RunClock, RunOptions, RunState, Schedule, Start,
};
use crate::CaseError;
use sph_boundary::open::Exchange;
use sph_core::{ParticleKind, ParticleSet, Real, State};
use sph_io::{write_pvtu, write_vtu, CsvWriter, PvdSeries};
use sph_parallel::{Communicator, Decomposition, Distributed};
use sph_refine::Ledger;
use sph_solver::BodyLoad;
use std::path::Path;
use std::sync::atomic::Ordering;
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
///   that buffer particle;
/// - with refinement, at least the reach of its smoothing of h (`sph_refine::SMOOTHING_WIDTH`
///   times the support at level 0's h), which averages over the particles that far from each
///   fluid particle.
pub fn halo_width<const D: usize>(case: &Case, particles: &ParticleSet<D>) -> Real {
    let zone = case
        .geometry
        .open_boundaries
        .iter()
        .map(|z| case.open_layers(z) as Real * case.dp)
        .fold(0.0, Real::max);
    let open = if zone > 0.0 { case.kernel.support() * case.h() + 2.0 * zone } else { 0.0 };
    let smoothing = match case.refinement {
        Some(_) => sph_refine::SMOOTHING_WIDTH * case.kernel.support() * case.h(),
        None => 0.0,
    };
    (pair_reach(case, particles) + open).max(smoothing)
}

/// How far past a plane a particle must see for the pair sums of this case, m: the kernel's
/// support, one support more where a step reads a neighbour's own neighbourhood (mDBC and
/// Adami walls take their state from the fluid around them, shifting moves a particle by its
/// neighbours' updated positions), one more where the step moves the particles by their own
/// rates before it sums again (the symplectic integrator's half step: a copy within reach must
/// have whole neighbourhoods of its own), and for mDBC the longest mirror vector on top. A
/// distributed run's halo ([`halo_width`]) reaches further still near open boundaries.
pub fn pair_reach<const D: usize>(case: &Case, particles: &ParticleSet<D>) -> Real {
    let mirror = match (case.boundary, particles.vector_field("wall_normal")) {
        (BoundaryName::Mdbc, Some(h)) => particles.vector(h).iter().map(|m| m.norm()).fold(0.0, Real::max),
        _ => 0.0,
    };
    case.pair_reach_without_mirrors() + mirror
}

/// The outputs of the case that a distributed run does not write yet (said at the start):
/// none now that checkpoints are written per rank.
pub fn outputs_left_out(_case: &Case) -> Vec<&'static str> {
    Vec::new()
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
    /// A failure of this rank's observers (or of its gather) not yet told to the others, and
    /// the step it came at: the next step's sums carry it.
    failed: Option<(CaseError, u64)>,
}

impl<'a, const D: usize> Measures<'a, D> {
    fn create<C: Communicator + 'static>(
        case: &'a Case,
        case_dir: &Path,
        opts: &RunOptions,
        d: &mut Distributed<D, C>,
        start: Start,
    ) -> Result<Self, CaseError> {
        let loads = d.solver().model().body_loads().map(|l| vec![BodyLoad::default(); l.len()]);
        let mut state = Gathered {
            particles: ParticleSet::new(),
            time: d.solver().time(),
            steps: d.solver().steps(),
            last_dt: d.solver().last_dt(),
            loads,
            exchanged: Exchange::default(),
            refined: Ledger::default(),
        };
        let all = d.gather()?;
        let schedule = match all {
            Some(p) => {
                state.particles = p;
                let list = observers::<D>(case, case_dir, opts, &state, start, ObserverSet::Measures)?;
                let mut schedule = Schedule::new(list);
                match start {
                    Start::Fresh => schedule.start(&state)?,
                    Start::Resume(s) => schedule.restore(s, state.time)?,
                }
                Some(schedule)
            }
            None => None,
        };
        Ok(Self { schedule, state, failed: None })
    }

    /// After every step, on every rank: the sums, a gather when an observer is due, and on
    /// rank 0 the observers.
    /// `flags` are this rank's (interrupted, checkpoint due); returns whether any rank's is
    /// set, in the same order. `written` is this rank's output of the step: when it or an
    /// earlier observation failed on any rank, every rank stops here with an error (the
    /// failing rank with its own), so none waits for the others forever. An observer that
    /// fails now is told to the others at the next step, or by [`Measures::finish`].
    fn after_step<C: Communicator + 'static>(
        &mut self,
        d: &mut Distributed<D, C>,
        flags: [bool; 2],
        written: Result<(), CaseError>,
    ) -> Result<[bool; 2], CaseError> {
        let s = d.solver();
        let due = self.schedule.as_ref().is_some_and(|sc| sc.any_due(s.time()));
        let books = s.exchanged();
        let flag = |b: bool| if b { 1.0 } else { 0.0 };
        let mut x = vec![
            flag(flags[0]),
            flag(flags[1]),
            flag(due),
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
        // Each rank's entry: 0, or 1 + the step at which its output or an observer failed.
        let (rank, ranks) = d.rank();
        let failed_at = match (&written, &self.failed) {
            (Err(_), _) => Some(steps),
            (Ok(()), Some((_, at))) => Some(*at),
            (Ok(()), None) => None,
        };
        x.extend(
            (0..ranks).map(|r| if r == rank { failed_at.map_or(0.0, |at| at as Real + 1.0) } else { 0.0 }),
        );
        let sums = d.sum(&x);
        let (sums, failed) = sums.split_at(sums.len() - ranks);
        if let Some(r) = failed.iter().position(|&f| f > 0.0) {
            let at = failed[r] as u64 - 1;
            let doing = || CaseError::RankFailed {
                rank: r,
                doing: format!("writing its output or measures at step {at}"),
            };
            return Err(written.err().or_else(|| self.failed.take().map(|(e, _)| e)).unwrap_or_else(doing));
        }
        let any = [sums[0] > 0.0, sums[1] > 0.0];
        let sums = &sums[2..];
        if sums[0] > 0.0 {
            match d.gather() {
                Ok(Some(p)) => self.state.particles = p,
                Ok(None) => {}
                Err(e) => self.failed = Some((e.into(), steps)),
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
        if let (Some(sc), None) = (&mut self.schedule, &self.failed) {
            if let Err(e) = sc.after_step(&self.state) {
                self.failed = Some((e, steps));
            }
        }
        Ok(any)
    }

    /// The observers' schedule and states (rank 0; nothing on the others).
    fn save_state(&mut self, s: &mut State) -> Result<(), CaseError> {
        match &mut self.schedule {
            Some(sc) => sc.save_state(s),
            None => Ok(()),
        }
    }

    /// The last observations and the observers' closing work (every rank calls it; every
    /// rank learns whether it failed on any).
    fn finish<C: Communicator + 'static>(
        self,
        d: &mut Distributed<D, C>,
        ending: Ending,
    ) -> Result<Findings, CaseError> {
        let mut state = self.state;
        let local = match (d.gather(), self.failed) {
            (Err(e), _) => Err(e.into()),
            (Ok(_), Some((e, _))) => Err(e),
            (Ok(p), None) => {
                if let Some(p) = p {
                    state.particles = p;
                }
                match self.schedule {
                    Some(sc) => sc.finish(&state, ending),
                    None => Ok(Findings::default()),
                }
            }
        };
        agree(d, local, "finishing its measures")
    }
}

/// Every rank learns whether `local` failed on any rank (one sum over the ranks), so none
/// waits for the others forever: a rank that failed keeps its own error, the others stop
/// with [`CaseError::RankFailed`], which names the lowest rank that failed and `doing`.
fn agree<T, const D: usize, C: Communicator + 'static>(
    d: &mut Distributed<D, C>,
    local: Result<T, CaseError>,
    doing: &str,
) -> Result<T, CaseError> {
    let (rank, ranks) = d.rank();
    let failed: Vec<Real> = (0..ranks).map(|r| if r == rank && local.is_err() { 1.0 } else { 0.0 }).collect();
    let failed = d.sum(&failed);
    match (local, failed.iter().position(|&f| f > 0.0)) {
        (Err(e), _) => Err(e),
        (Ok(_), Some(r)) => Err(CaseError::RankFailed { rank: r, doing: doing.to_string() }),
        (Ok(v), None) => Ok(v),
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
    drive::<D, C>(case, case_dir, opts, comm, None)
}

/// Continues the distributed run in `run_dir` on the rank `comm` is, from the newest step
/// that every rank has a checkpoint of (`checkpoints/checkpoint_<step>.rank<R>.ckpt`), on as
/// many ranks as wrote them. Every rank must call it.
pub fn resume<C: Communicator + 'static>(
    run_dir: &Path,
    ropts: &ResumeOptions,
    mut comm: C,
) -> Result<DistributedReport, CaseError> {
    let rank = comm.rank();
    let refuse = |message: String| CaseError::Resume { run_dir: run_dir.display().to_string(), message };
    let mine = checkpoints_of(run_dir, &rank_suffix(rank));
    // The newest step every rank holds (a rank killed while writing may lack the newest; a
    // rank that cannot list the folder holds none).
    let newest = mine.as_ref().ok().and_then(|m| m.last()).map_or(-1.0, |(k, _)| *k as Real);
    let step = comm.min(newest);
    let path =
        mine.as_ref().ok().and_then(|m| m.iter().find(|(k, _)| *k as Real == step)).map(|(_, p)| p.clone());
    let state = path.as_ref().map(|p| sph_io::read_checkpoint(p));
    let setup = match (&state, &path) {
        (Some(Ok(s)), Some(p)) => Some(
            resumed_case(s, p, run_dir)
                .and_then(|(case, dir)| Ok((case, dir, resumed_options(s, run_dir, ropts)?))),
        ),
        _ => None,
    };
    // Every rank learns whether every rank can go on, so none waits for the others forever.
    let ok = matches!(setup, Some(Ok(_)));
    if comm.min(if ok { 1.0 } else { 0.0 }) < 1.0 {
        return Err(match (mine, state, setup) {
            (Err(e), _, _) | (_, _, Some(Err(e))) => e,
            _ if step < 0.0 => refuse(format!(
                "a rank has no checkpoint in {} (names checkpoint_<step>.rank<R>.ckpt; run the case again, \
                 or resume with as many ranks as wrote them)",
                checkpoint_dir(run_dir).display()
            )),
            (_, None, _) => {
                refuse(format!("this rank ({rank}) has no checkpoint of step {step}, which every rank holds"))
            }
            (_, Some(Err(e)), _) => refuse(e.to_string()),
            (_, Some(Ok(_)), _) => {
                refuse(format!("another rank than {rank} cannot read or use its checkpoint of step {step}"))
            }
        });
    }
    let (Some(Ok(state)), Some(Ok((case, case_dir, opts)))) = (state, setup) else {
        unreachable!("checked on every rank")
    };
    // The number of ranks is checked against the file's by Distributed::resume.
    match case.dimension {
        2 => drive::<2, C>(&case, &case_dir, &opts, comm, Some(&state)),
        3 => drive::<3, C>(&case, &case_dir, &opts, comm, Some(&state)),
        d => Err(CaseError::invalid("dimension", d, "2 or 3")),
    }
}

/// The decomposition a distributed run of `case` takes.
fn decomposition<const D: usize>(case: &Case, particles: &ParticleSet<D>) -> Decomposition {
    Decomposition {
        axis: None,
        halo_width: halo_width(case, particles),
        // The skin of the solver's own neighbour list: a settlement about as often as it
        // rebuilds.
        skin: 0.1 * case.kernel.support() * case.h(),
        // The cuts balance the fluid alone: on the 3D benchmark on two ranks, weighting a wall
        // particle 0.3 or 1 took 34 s and 40 s against 30 s (docs/performance.md).
        wall_weight: 0.0,
        rebalance_above: 1.1,
        rebalance_every: 100,
    }
}

/// A distributed run, fresh or from a checkpoint, to its end. Whatever fails on one rank (its
/// step, its output, its measures, its checkpoint) stops every rank at the same point
/// ([`agree`]), so no rank waits forever for one that has gone.
fn drive<const D: usize, C: Communicator + 'static>(
    case: &Case,
    case_dir: &Path,
    opts: &RunOptions,
    comm: C,
    resume: Option<&State>,
) -> Result<DistributedReport, CaseError> {
    let ranks = comm.size();
    let (solver, _) = build::solver::<D>(case)?;
    let options = decomposition(case, solver.particles());
    let (mut d, start) = match resume {
        None => (Distributed::new(comm, solver, options)?, Start::Fresh),
        Some(s) => (Distributed::resume(comm, solver, options, s)?, Start::Resume(s)),
    };
    let (mut books, mut measures, mut checkpoints, clock) = start_up(case, case_dir, opts, &mut d, start)?;
    let end_time = opts.end_time.unwrap_or(case.end_time);
    let started = Instant::now();
    let result = loop {
        let t = d.solver().time();
        if t >= end_time || opts.max_steps.is_some_and(|m| d.solver().steps() >= m) {
            break Ok(());
        }
        if let Err(e) = d.step() {
            break Err(e.into());
        }
        let written = books.write(&mut d, case, opts);
        let (time, steps) = (d.solver().time(), d.solver().steps());
        let interrupted = opts.interrupt.as_ref().is_some_and(|f| f.load(Ordering::Relaxed))
            || opts.interrupt_at_step.is_some_and(|k| steps >= k);
        let [interrupted, due] =
            measures.after_step(&mut d, [interrupted, checkpoints.due(time)], written)?;
        if interrupted || due {
            let wall_seconds = clock.wall_seconds + started.elapsed().as_secs_f64();
            let clock = RunClock { wall_seconds, ..clock };
            // An observer that failed at this step fails the checkpoint (its state is half
            // written) and, with it, the run on every rank.
            let path = match measures.failed.take() {
                Some((e, _)) => Err(e),
                None => checkpoint(
                    case,
                    case_dir,
                    opts,
                    &clock,
                    &mut d,
                    &mut (&mut books, &mut measures, &mut checkpoints),
                ),
            };
            let path = agree(&mut d, path, "writing its checkpoint")?;
            if interrupted {
                break Err(CaseError::Interrupted {
                    time,
                    step: steps,
                    checkpoint: path.display().to_string(),
                    run_dir: opts.out_dir.display().to_string(),
                });
            }
        }
    };
    let wall_seconds = clock.wall_seconds + started.elapsed().as_secs_f64();
    if let Err(e @ CaseError::Interrupted { .. }) = result {
        // Files are flushed by the checkpoint; nothing is measured of a run cut short.
        return Err(e);
    }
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

/// The outputs, the measures and the checkpoints of a run (fresh: rank 0 makes the run
/// folder, and the first row and snapshot are written), each agreed by every rank.
fn start_up<'a, const D: usize, C: Communicator + 'static>(
    case: &'a Case,
    case_dir: &Path,
    opts: &RunOptions,
    d: &mut Distributed<D, C>,
    start: Start<'_>,
) -> Result<(Books, Measures<'a, D>, Checkpointer, RunClock), CaseError> {
    let (rank, dir) = (d.rank().0, &opts.out_dir);
    let resume = match start {
        Start::Resume(s) => Some(s),
        Start::Fresh => None,
    };
    if resume.is_none() {
        let made = if rank == 0 { make_run_folder(case, dir) } else { Ok(()) };
        // Every rank waits until rank 0 has made the folders.
        agree(d, made, "making the run folder")?;
    }
    let books = Books::create(opts, rank, start);
    let mut books = agree(d, books, "opening diagnostics.csv")?;
    if resume.is_none() {
        let written = books.write(d, case, opts);
        agree(d, written, "writing the first diagnostics row")?;
    }
    let measures = Measures::create(case, case_dir, opts, d, start);
    let measures = agree(d, measures, "starting its measures")?;
    let checkpoints =
        Checkpointer::new(opts.checkpoint, dir, resume, d.solver().time()).map(|c| c.for_rank(rank));
    let checkpoints = agree(d, checkpoints, "preparing its checkpoints")?;
    let clock = resume.map_or(Ok(RunClock::default()), RunClock::restore);
    let clock = agree(d, clock, "reading its run clock")?;
    Ok((books, measures, checkpoints, clock))
}

/// The run folder with its `vtk/` and the case as it runs (`case.ron`), on rank 0.
fn make_run_folder(case: &Case, dir: &Path) -> Result<(), CaseError> {
    std::fs::create_dir_all(dir.join("vtk")).map_err(|e| CaseError::output(dir, e))?;
    let case_path = dir.join("case.ron");
    std::fs::write(&case_path, case.to_ron()?).map_err(|e| CaseError::output(&case_path, e))
}

/// This rank's checkpoint: the run's options and clock, the rank's particles and books, the
/// observers' states (rank 0). Returns the file written.
fn checkpoint<const D: usize, C: Communicator + 'static>(
    case: &Case,
    case_dir: &Path,
    opts: &RunOptions,
    clock: &RunClock,
    d: &mut Distributed<D, C>,
    (books, measures, checkpoints): &mut (&mut Books, &mut Measures<'_, D>, &mut Checkpointer),
) -> Result<std::path::PathBuf, CaseError> {
    let mut s = State::new();
    save_run(&mut s, case, case_dir, opts, clock)?;
    d.save_state(&mut s);
    books.save_state(&mut s)?;
    measures.save_state(&mut s)?;
    checkpoints.write(&mut s, d.solver().time(), d.solver().steps())
}

/// The outputs of a distributed run and when each is next due.
struct Books {
    diagnostics: Option<CsvWriter>,
    series: Option<PvdSeries>,
    next_row: Real,
    next_snapshot: Real,
    snapshots: usize,
}

/// The keys of the distributed run's own books in a checkpoint.
const BOOKS_DUE: &str = "distributed.books.due";
const BOOKS_CSV: &str = "distributed.books.csv";
const BOOKS_PVD: &str = "distributed.books.pvd";

const HEADER: [&str; 9] =
    ["time", "step", "dt", "fluid", "halo", "max_owned", "mass", "kinetic_energy", "rebalances"];

impl Books {
    fn create(opts: &RunOptions, rank: usize, start: Start) -> Result<Self, CaseError> {
        let dir = &opts.out_dir;
        let (diagnostics, series) = if rank == 0 {
            let csv = start.csv(&dir.join("diagnostics.csv"), &HEADER, BOOKS_CSV)?;
            let pvd = opts.write_vtk.then(|| particle_series(dir, start, BOOKS_PVD)).transpose()?;
            (Some(csv), pvd)
        } else {
            (None, None)
        };
        let (next_row, next_snapshot, snapshots) = match start {
            Start::Fresh => (0.0, 0.0, 0),
            Start::Resume(s) => {
                let v = s.reals_n(BOOKS_DUE, 3).map_err(state_error)?;
                (v[0], v[1], v[2] as usize)
            }
        };
        Ok(Self { diagnostics, series, next_row, next_snapshot, snapshots })
    }

    /// When the next row and snapshot are due and how many snapshots were written (every
    /// rank), and the length of `diagnostics.csv` and the snapshot series (rank 0).
    fn save_state(&mut self, s: &mut State) -> Result<(), CaseError> {
        s.put_reals(BOOKS_DUE, &[self.next_row, self.next_snapshot, self.snapshots as Real]);
        if let Some(csv) = &mut self.diagnostics {
            s.put_count(BOOKS_CSV, csv.flushed_len()?);
        }
        if let Some(series) = &self.series {
            save_particle_series(series, BOOKS_PVD, s);
        }
        Ok(())
    }

    /// A diagnostics row and a snapshot when due (every rank calls this after every step). A
    /// snapshot that fails on any rank fails on every rank; rank 0's failed row is its own.
    fn write<const D: usize, C: Communicator + 'static>(
        &mut self,
        d: &mut Distributed<D, C>,
        case: &Case,
        opts: &RunOptions,
    ) -> Result<(), CaseError> {
        let t = d.solver().time();
        let mut row_written = Ok(());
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
                // Rank 0's alone: the caller tells the others (Measures::after_step).
                row_written = w.row(&row).map_err(CaseError::from);
            }
        }
        if opts.write_vtk && t >= self.next_snapshot {
            self.next_snapshot = t + case.output_interval;
            self.snapshot(d, opts)?;
        }
        row_written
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
        let written = write_vtu(&vtk.join(piece(rank)), &own, d.solver().time()).map_err(CaseError::from);
        // Every piece is on disk before the .pvtu names it.
        agree(d, written, &format!("writing its piece of snapshot {k}"))?;
        let listed = match &mut self.series {
            Some(series) => {
                let name = format!("particles_{k:05}.pvtu");
                write_pvtu(&vtk.join(&name), &own, &(0..ranks).map(piece).collect::<Vec<_>>())
                    .and_then(|()| series.add(d.solver().time(), &format!("vtk/{name}")))
                    .map_err(CaseError::from)
            }
            None => Ok(()),
        };
        agree(d, listed, &format!("listing snapshot {k}"))
    }
}
