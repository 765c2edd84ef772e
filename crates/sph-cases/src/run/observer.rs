//! What the run loop calls: an observer owns one output or measure of a run.
//!
//! The loop calls [`Observer::after_step`] after every step (for time-weighted sums),
//! [`Observer::observe`] at t = 0 (if the observer wants the initial state) and then each time
//! the run passes the observer's next multiple of [`Observer::interval`], once more at the end
//! unless it has just observed (if it wants the final state), and [`Observer::finish`] once,
//! whether the run finished or went unstable.

use crate::CaseError;
use sph_analysis::front::FrontError;
use sph_analysis::hydrostatic::PressureBin;
use sph_analysis::wave_train::WaveReport;
use sph_boundary::open::Exchange;
use sph_core::{ParticleSet, Real, State};
use sph_io::CsvWriter;
use sph_refine::Ledger;
use sph_solver::{BodyLoad, Solver};
use std::path::Path;

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    /// It reached its end time or step limit.
    Finished,
    /// The solver stopped it as unstable: observers write their last rows, but no
    /// validation metric of a broken run.
    Unstable,
}

/// What the observers found, for the run's report.
#[derive(Debug, Clone, Default)]
pub struct Findings {
    /// Dam-break front error.
    pub front: Option<FrontError>,
    /// Hydrostatic pressure profile at the end.
    pub hydrostatic: Option<Vec<PressureBin>>,
    /// The wave train and lift.
    pub waves: Option<WaveReport>,
}

/// Where the observers of a run start: a fresh run, or a run resumed from a checkpoint, in
/// which each observer finds its own state under its name.
#[derive(Debug, Clone, Copy)]
pub enum Start<'s> {
    /// A new run: files are created.
    Fresh,
    /// A resumed run: files are cut back to their length at the checkpoint and continued,
    /// sums in progress read back.
    Resume(&'s State),
}

impl Start<'_> {
    /// The CSV file `path` with `header`: created, or reopened at the length the checkpoint
    /// recorded under `key`.
    pub fn csv(&self, path: &Path, header: &[&str], key: &str) -> Result<CsvWriter, CaseError> {
        Ok(match self {
            Start::Fresh => CsvWriter::create(path, header)?,
            Start::Resume(s) => CsvWriter::resume(path, header, s.count(key).map_err(state_error)?)?,
        })
    }
}

/// A saved state that does not fit the run (a record missing, of the wrong type or size).
pub fn state_error(e: sph_core::CoreError) -> CaseError {
    CaseError::Solver(e.into())
}

/// What an observer reads of a run: the solver's own state in a run in one process; on rank 0
/// of a distributed run, every rank's owned particles gathered and the loads and books summed
/// over the ranks (`crate::distributed`).
pub trait RunState<const D: usize> {
    /// The particles (all of them: no halo copies).
    fn particles(&self) -> &ParticleSet<D>;
    /// Simulated time, s.
    fn time(&self) -> Real;
    /// Steps taken.
    fn steps(&self) -> u64;
    /// The last step size, s.
    fn last_dt(&self) -> Real;
    /// The loads on the bodies in the last step, body by body (`None`: the case has none).
    fn body_loads(&self) -> Option<&[BodyLoad<D>]>;
    /// What crossed the open boundaries since the start.
    fn exchanged(&self) -> Exchange;
    /// What refinement split and merged since the start.
    fn refined(&self) -> Ledger;
}

/// What the observers of a run in one process read: the solver, with a symmetry plane's
/// images left out of the particles (copied without them the first time they are asked for,
/// so an observer that reads only the loads costs nothing). Made afresh after every step.
pub struct OwnState<'a, const D: usize> {
    solver: &'a Solver<D>,
    own: std::cell::OnceCell<ParticleSet<D>>,
}

impl<'a, const D: usize> OwnState<'a, D> {
    /// The state of `solver` as its observers read it.
    pub fn new(solver: &'a Solver<D>) -> Self {
        Self { solver, own: std::cell::OnceCell::new() }
    }
}

impl<const D: usize> RunState<D> for OwnState<'_, D> {
    fn particles(&self) -> &ParticleSet<D> {
        if self.solver.symmetry().is_none_or(|m| m.image_count() == 0) {
            return self.solver.particles();
        }
        self.own.get_or_init(|| self.solver.own_particles().into_owned())
    }

    fn time(&self) -> Real {
        self.solver.time()
    }

    fn steps(&self) -> u64 {
        self.solver.steps()
    }

    fn last_dt(&self) -> Real {
        self.solver.last_dt()
    }

    fn body_loads(&self) -> Option<&[BodyLoad<D>]> {
        self.solver.model().body_loads()
    }

    fn exchanged(&self) -> Exchange {
        self.solver.exchanged()
    }

    fn refined(&self) -> Ledger {
        self.solver.refined()
    }
}

/// One output or measure of a run.
pub trait Observer<const D: usize> {
    /// A short name, unique among the observers of a run: the key of its saved state.
    fn name(&self) -> &'static str;

    /// Writes what the observer needs to continue after a restart (the length of its files,
    /// sums in progress) under `key`, after flushing its files. An observer made again with
    /// [`Start::Resume`] reads it back.
    fn save_state(&mut self, key: &str, s: &mut State) -> Result<(), CaseError>;

    /// Simulated time between observations, s (default infinite: never during the run, for an
    /// observer that only writes at the end).
    fn interval(&self) -> Real {
        Real::INFINITY
    }

    /// Whether the observer takes the initial state (default: when it observes during the
    /// run, i.e. its interval is finite).
    fn observes_start(&self) -> bool {
        self.interval().is_finite()
    }

    /// Whether the observer takes the final state when it has not just observed (default:
    /// when its interval is finite).
    fn observes_end(&self) -> bool {
        self.interval().is_finite()
    }

    /// Called after every step (nothing by default).
    fn after_step(&mut self, _s: &dyn RunState<D>) -> Result<(), CaseError> {
        Ok(())
    }

    /// Takes one observation of the state (nothing by default).
    fn observe(&mut self, _s: &dyn RunState<D>) -> Result<(), CaseError> {
        Ok(())
    }

    /// Called once at the end: flush, write what is measured over the whole run, and put
    /// it into `findings` (nothing by default).
    fn finish(
        &mut self,
        _s: &dyn RunState<D>,
        _ending: Ending,
        _findings: &mut Findings,
    ) -> Result<(), CaseError> {
        Ok(())
    }
}

/// The key under which the observer `name` keeps its saved state.
pub fn state_key(name: &str) -> String {
    format!("observer.{name}")
}

/// Moves `next` (a time at which something is due, s) on by whole `interval`s until it is
/// after `time`. Repeated addition, as the runs have always done it; an interval so small
/// against `time` that a thousand additions do not get there (or do not change `next` at all)
/// jumps to the first multiple after `time`, or to infinity when even that is not after it,
/// so the loop always ends.
pub fn advance(next: &mut Real, time: Real, interval: Real) {
    for _ in 0..1000 {
        if *next > time {
            return;
        }
        *next += interval;
    }
    if *next > time {
        return;
    }
    let jump = ((time / interval).floor() + 1.0) * interval;
    *next = if jump > time {
        jump
    } else if time + interval > time {
        time + interval
    } else {
        Real::INFINITY
    };
}

/// Whether `next` can be a due time that [`advance`] left after `time`: within one `interval`
/// after it (to round-off), or infinity for an infinite interval. A restored due time that
/// is not is refused, so the advancing loop ends at once.
pub fn due_after(next: Real, time: Real, interval: Real) -> bool {
    if interval.is_finite() {
        next > time - interval && next <= time + interval * (1.0 + 1e-9) + 1e-12 * time.abs()
    } else {
        next == Real::INFINITY
    }
}
