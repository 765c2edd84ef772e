//! The run loop: steps the solver to the end time and hands the state to observers, each of
//! which owns one output or measure (snapshots, diagnostics, gauges, loads, the wave train, the
//! validation metric) and is called at its own interval ([`observer`]). A new output is a new
//! observer, not an edit of the loop.
//!
//! A run that goes unstable stops with the solver's message after every observer has written
//! its last row and a last snapshot; everything written so far stays readable.

mod checkpoint;
mod diagnostics;
mod forces;
mod observer;
mod outputs;
mod validation;
mod wave_train;

pub(crate) use checkpoint::Checkpointer;
pub use checkpoint::{
    checkpoint_dir, checkpoints, checkpoints_of, rank_suffix, CheckpointEvery, DEFAULT_CHECKPOINT_WALL,
};
pub use observer::{state_error, Ending, Findings, Observer, OwnState, RunState, Start};
pub use outputs::gauge_level;
pub(crate) use outputs::{particle_series, save_particle_series};
pub use wave_train::{wave_field, wave_report};

use crate::build::{self, BuildInfo};
use crate::case::Case;
use crate::CaseError;
use indicatif::{ProgressBar, ProgressStyle};
use observer::state_key;
use sph_analysis::front::FrontError;
use sph_analysis::hydrostatic::PressureBin;
use sph_analysis::wave_train::WaveReport;
use sph_core::{Real, State};
use sph_solver::Solver;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How to run a case.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Output folder (created if missing).
    pub out_dir: PathBuf,
    /// Show a progress bar on the terminal.
    pub progress: bool,
    /// Stop after this many steps (for smoke tests), whatever the end time.
    pub max_steps: Option<u64>,
    /// Override of the case's end time, s.
    pub end_time: Option<Real>,
    /// Write VTK snapshots.
    pub write_vtk: bool,
    /// When to write checkpoints (default: every 10 minutes of wall-clock time).
    pub checkpoint: CheckpointEvery,
    /// Set (by a signal handler, or a test) to stop the run at the end of the current step
    /// with a checkpoint; the run then returns [`CaseError::Interrupted`].
    pub interrupt: Option<Arc<AtomicBool>>,
    /// Stop as if interrupted once this many steps are taken (a step budget: batch jobs,
    /// and the restart tests, which stop a run at a chosen step).
    pub interrupt_at_step: Option<u64>,
}

impl RunOptions {
    /// A run into `out_dir` without progress bar, step limit or end-time override, with VTK
    /// snapshots and the default checkpoints.
    pub fn new(out_dir: impl Into<PathBuf>) -> Self {
        Self {
            out_dir: out_dir.into(),
            progress: false,
            max_steps: None,
            end_time: None,
            write_vtk: true,
            checkpoint: CheckpointEvery::default(),
            interrupt: None,
            interrupt_at_step: None,
        }
    }
}

/// What a finished run reports.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// Build facts.
    pub info: BuildInfo,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time reached, s.
    pub time: Real,
    /// Wall-clock time of the time loop, s.
    pub wall_seconds: Real,
    /// Particle-steps per second of the time loop (particles summed over steps / wall time).
    pub throughput: Real,
    /// Neighbour-list builds of this process (since the start or the resume), and the
    /// removals it followed without a build.
    pub neighbour_builds: (u64, u64),
    /// Dam-break front error, for cases that define it.
    pub front: Option<FrontError>,
    /// Hydrostatic pressure profile at the end, for cases that ask for it.
    pub hydrostatic: Option<Vec<PressureBin>>,
    /// The wave train and lift, for cases that ask for it.
    pub waves: Option<WaveReport>,
    /// One line naming the models.
    pub description: String,
}

/// Reads, validates and runs a case file.
pub fn run_file(path: &Path, opts: &RunOptions) -> Result<RunReport, CaseError> {
    run_file_with(path, &[], opts)
}

/// Reads a case file, applies `FIELD=VALUE` overrides, validates and runs it.
pub fn run_file_with(
    path: &Path,
    sets: &[(String, String)],
    opts: &RunOptions,
) -> Result<RunReport, CaseError> {
    let case = Case::from_file_with(path, sets)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    run_case(&case, dir, opts)
}

/// Runs a validated case; `case_dir` resolves relative paths in the case.
pub fn run_case(case: &Case, case_dir: &Path, opts: &RunOptions) -> Result<RunReport, CaseError> {
    match case.dimension {
        2 => run_dim::<2>(case, case_dir, opts, None),
        3 => run_dim::<3>(case, case_dir, opts, None),
        d => Err(CaseError::invalid("dimension", d, "2 or 3")),
    }
}

/// How to resume a run folder.
#[derive(Debug, Clone, Default)]
pub struct ResumeOptions {
    /// Show a progress bar on the terminal.
    pub progress: bool,
    /// Resume from this checkpoint file instead of the folder's newest.
    pub from: Option<PathBuf>,
    /// As [`RunOptions::interrupt`].
    pub interrupt: Option<Arc<AtomicBool>>,
    /// As [`RunOptions::interrupt_at_step`] (steps counted from the start of the run).
    pub interrupt_at_step: Option<u64>,
}

/// Continues the run in `run_dir` from its newest checkpoint (or `ropts.from`), in the same
/// folder: the case, its options and every output continue where the checkpoint left them,
/// and the steps taken are those the run would have taken without the interruption.
pub fn resume(run_dir: &Path, ropts: &ResumeOptions) -> Result<RunReport, CaseError> {
    let refuse = |message: String| CaseError::Resume { run_dir: run_dir.display().to_string(), message };
    let path = match &ropts.from {
        Some(p) => p.clone(),
        None => match checkpoints(run_dir)?.pop() {
            Some((_, p)) => p,
            None => {
                return Err(refuse(format!(
                    "no checkpoint in {} (the run stopped before its first one: run the case again)",
                    checkpoint_dir(run_dir).display()
                )))
            }
        },
    };
    let state = sph_io::read_checkpoint(&path).map_err(|e| {
        let older =
            checkpoints(run_dir).ok().and_then(|c| c.into_iter().rev().map(|(_, p)| p).find(|p| *p != path));
        let hint = older.map_or(String::new(), |p| {
            format!("; the previous checkpoint can be used with `--from {}`", p.display())
        });
        refuse(format!("{e}{hint}"))
    })?;
    let (case, case_dir) = resumed_case(&state, &path, run_dir)?;
    let opts = resumed_options(&state, run_dir, ropts)?;
    match case.dimension {
        2 => run_dim::<2>(&case, &case_dir, &opts, Some(&state)),
        3 => run_dim::<3>(&case, &case_dir, &opts, Some(&state)),
        d => Err(CaseError::invalid("dimension", d, "2 or 3")),
    }
}

/// The case a checkpoint (read from `path`) holds and the folder its relative paths are read
/// from; refused unless it is the case of the run folder `run_dir` (a checkpoint of another
/// run, copied in by mistake, would continue that run here).
pub(crate) fn resumed_case(state: &State, path: &Path, run_dir: &Path) -> Result<(Case, PathBuf), CaseError> {
    let refuse = |message: String| CaseError::Resume { run_dir: run_dir.display().to_string(), message };
    let text = |key: &str| {
        state.text(key).map(str::to_string).map_err(|e| refuse(format!("{}: {e}", path.display())))
    };
    let case = Case::from_ron(&text("run.case")?)
        .map_err(|e| refuse(format!("the case in {}: {e}", path.display())))?;
    let case_dir = PathBuf::from(text("run.case_dir")?);
    let here = run_dir.join("case.ron");
    let folder_case =
        std::fs::read_to_string(&here).map_err(|e| refuse(format!("{}: {e}", here.display())))?;
    if folder_case != case.to_ron()? {
        return Err(refuse(format!(
            "{} holds a checkpoint of case `{}`, which is not the case in {}",
            path.display(),
            case.name,
            here.display()
        )));
    }
    Ok((case, case_dir))
}

/// The options a checkpoint recorded, for a run resumed in `run_dir` with `ropts`.
pub(crate) fn resumed_options(
    state: &State,
    run_dir: &Path,
    ropts: &ResumeOptions,
) -> Result<RunOptions, CaseError> {
    let end = state.real("run.end_time").map_err(state_error)?;
    let max_steps = state.count("run.max_steps").map_err(state_error)?;
    Ok(RunOptions {
        out_dir: run_dir.to_path_buf(),
        progress: ropts.progress,
        max_steps: (max_steps != u64::MAX).then_some(max_steps),
        end_time: end.is_finite().then_some(end),
        write_vtk: state.count("run.write_vtk").map_err(state_error)? == 1,
        checkpoint: CheckpointEvery::restore(state)?,
        interrupt: ropts.interrupt.clone(),
        interrupt_at_step: ropts.interrupt_at_step,
    })
}

/// Which observers a run makes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ObserverSet {
    /// Every output and measure the case asks for (a run in one process).
    All,
    /// All but the snapshots and `diagnostics.csv`, which a distributed run writes itself
    /// (a piece per rank, and sums with the ranks' counts): rank 0 of a distributed run.
    Measures,
}

/// The observers of a case: every output and measure it asks for (or those of `set`).
pub(crate) fn observers<'a, const D: usize>(
    case: &'a Case,
    case_dir: &Path,
    opts: &RunOptions,
    state: &dyn RunState<D>,
    start: Start,
    set: ObserverSet,
) -> Result<Vec<Box<dyn Observer<D> + 'a>>, CaseError> {
    let dir = &opts.out_dir;
    let mut list: Vec<Box<dyn Observer<D> + 'a>> = Vec::new();
    if set == ObserverSet::All {
        if opts.write_vtk {
            list.push(Box::new(outputs::Snapshots::create(case, dir, start)?));
        }
        list.push(Box::new(diagnostics::Diagnostics::create(case, dir, start)?));
    }
    if let Some(g) = outputs::Gauges::create(case, dir, start)? {
        list.push(Box::new(g));
    }
    let loads = state.body_loads().is_some();
    if let Some(f) = forces::ForceLog::<D>::create(case, dir, loads, start)? {
        list.push(Box::new(f));
    }
    if let Some(w) = wave_train::WaveTrainObserver::create(case, dir, state, start)? {
        list.push(Box::new(w));
    }
    list.extend(validation::observers::<D>(case, case_dir, dir, start)?);
    list.push(Box::new(outputs::FinalPicture { dir: dir.clone() }));
    Ok(list)
}

fn run_dim<const D: usize>(
    case: &Case,
    case_dir: &Path,
    opts: &RunOptions,
    resume: Option<&State>,
) -> Result<RunReport, CaseError> {
    let (mut solver, info) = build::solver::<D>(case)?;
    let dir = &opts.out_dir;
    std::fs::create_dir_all(dir.join("vtk")).map_err(|e| CaseError::output(dir, e))?;
    let start = match resume {
        None => {
            // The case as run, overrides applied: what `sweep --reuse` checks a folder
            // against, and what reruns the run.
            let case_path = dir.join("case.ron");
            std::fs::write(&case_path, case.to_ron()?).map_err(|e| CaseError::output(&case_path, e))?;
            Start::Fresh
        }
        Some(s) => {
            solver.restore_state(s)?;
            Start::Resume(s)
        }
    };
    let mut schedule = Schedule::new(observers::<D>(
        case,
        case_dir,
        opts,
        &OwnState::new(&solver),
        start,
        ObserverSet::All,
    )?);
    let mut run = RunClock::default();
    match resume {
        None => schedule.start(&OwnState::new(&solver))?,
        Some(s) => {
            schedule.restore(s, solver.time())?;
            run = RunClock::restore(s)?;
        }
    }
    let mut checkpoints = Checkpointer::new(opts.checkpoint, dir, resume, solver.time())?;
    let end_time = opts.end_time.unwrap_or(case.end_time);
    let mut progress = Progress::new(opts.progress, end_time);
    let start = Instant::now();
    let result = loop {
        if solver.time() >= end_time || opts.max_steps.is_some_and(|m| solver.steps() >= m) {
            break Ok(());
        }
        // A symmetry plane's images are not the case's particles.
        let n = (solver.particles().len() - solver.symmetry().map_or(0, |m| m.image_count())) as Real;
        if let Err(e) = solver.step() {
            break Err(e.into());
        }
        run.particle_steps += n;
        schedule.after_step(&OwnState::new(&solver))?;
        let interrupted = opts.interrupt.as_ref().is_some_and(|f| f.load(Ordering::Relaxed))
            || opts.interrupt_at_step.is_some_and(|k| solver.steps() >= k);
        if interrupted || checkpoints.due(solver.time()) {
            let mut s = State::new();
            let clock = RunClock { wall_seconds: run.wall_seconds + start.elapsed().as_secs_f64(), ..run };
            save_run(&mut s, case, case_dir, opts, &clock)?;
            solver.save_state(&mut s);
            schedule.save_state(&mut s)?;
            let path = checkpoints.write(&mut s, solver.time(), solver.steps())?;
            if interrupted {
                break Err(CaseError::Interrupted {
                    time: solver.time(),
                    step: solver.steps(),
                    checkpoint: path.display().to_string(),
                    run_dir: dir.display().to_string(),
                });
            }
        }
        progress.show(&solver, run.particle_steps / (run.wall_seconds + start.elapsed().as_secs_f64()));
    };
    let wall_seconds = run.wall_seconds + start.elapsed().as_secs_f64();
    progress.finish();
    if let Err(e @ CaseError::Interrupted { .. }) = result {
        // Files are flushed by the checkpoint; nothing is measured of a run cut short.
        return Err(e);
    }
    let ending = if result.is_ok() { Ending::Finished } else { Ending::Unstable };
    let findings = schedule.finish(&OwnState::new(&solver), ending)?;
    result?;
    Ok(RunReport {
        info,
        steps: solver.steps(),
        time: solver.time(),
        wall_seconds,
        throughput: if wall_seconds > 0.0 { run.particle_steps / wall_seconds } else { 0.0 },
        neighbour_builds: solver.neighbour_builds(),
        front: findings.front,
        hydrostatic: findings.hydrostatic,
        waves: findings.waves,
        description: solver.describe(),
    })
}

/// The run's own books across restarts: particle-steps taken and wall-clock time spent, s.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct RunClock {
    pub(crate) particle_steps: Real,
    pub(crate) wall_seconds: Real,
}

impl RunClock {
    pub(crate) fn restore(s: &State) -> Result<Self, CaseError> {
        let v = s.reals_n("run.clock", 2).map_err(state_error)?;
        Ok(Self { particle_steps: v[0], wall_seconds: v[1] })
    }
}

/// What a checkpoint needs besides the solver and the observers: the case as run, the folder
/// its relative paths are read from, the options and the run's books.
pub(crate) fn save_run(
    s: &mut State,
    case: &Case,
    case_dir: &Path,
    opts: &RunOptions,
    clock: &RunClock,
) -> Result<(), CaseError> {
    s.put_text("run.case", &case.to_ron()?);
    let case_dir = std::path::absolute(case_dir).unwrap_or_else(|_| case_dir.to_path_buf());
    s.put_text("run.case_dir", &case_dir.to_string_lossy());
    s.put_real("run.end_time", opts.end_time.unwrap_or(Real::INFINITY));
    s.put_count("run.max_steps", opts.max_steps.unwrap_or(u64::MAX));
    s.put_count("run.write_vtk", opts.write_vtk as u64);
    s.put_reals("run.clock", &[clock.particle_steps, clock.wall_seconds]);
    Ok(())
}

/// The observers and when each is due next.
pub(crate) struct Schedule<'a, const D: usize> {
    observers: Vec<Box<dyn Observer<D> + 'a>>,
    /// Per observer: the next time it is due, and the time it last observed, s.
    due: Vec<(Real, Real)>,
}

impl<'a, const D: usize> Schedule<'a, D> {
    pub(crate) fn new(observers: Vec<Box<dyn Observer<D> + 'a>>) -> Self {
        let due = observers.iter().map(|o| (o.interval(), Real::NEG_INFINITY)).collect();
        Self { observers, due }
    }

    /// Writes the observers' names, when each is due and each one's own state.
    pub(crate) fn save_state(&mut self, s: &mut State) -> Result<(), CaseError> {
        let names: Vec<&str> = self.observers.iter().map(|o| o.name()).collect();
        s.put_text("schedule.names", &names.join(","));
        s.put_reals("schedule.due", &self.due.iter().flat_map(|&(n, l)| [n, l]).collect::<Vec<_>>());
        for o in &mut self.observers {
            let key = state_key(o.name());
            o.save_state(&key, s)?;
        }
        Ok(())
    }

    /// Reads back when each observer is due (the observers read their own state when made).
    pub(crate) fn restore(&mut self, s: &State, time: Real) -> Result<(), CaseError> {
        let names: Vec<&str> = self.observers.iter().map(|o| o.name()).collect();
        let saved = s.text("schedule.names").map_err(state_error)?;
        if saved != names.join(",") {
            return Err(CaseError::invalid(
                "schedule.names",
                saved,
                format!("the observers of this run: {}", names.join(",")),
            ));
        }
        let due = s.reals_n("schedule.due", 2 * self.due.len()).map_err(state_error)?;
        for ((d, v), o) in self.due.iter_mut().zip(due.chunks_exact(2)).zip(&self.observers) {
            // Saved after a step at `time`: each observer is next due within one interval
            // after it (the loop that advances it then ends at once).
            let (next, interval) = (v[0], o.interval());
            if !observer::due_after(next, time, interval) || v[1].is_nan() || v[1] > time {
                return Err(CaseError::invalid(
                    "schedule.due",
                    format!("{} due at {next} s, last at {} s", o.name(), v[1]),
                    format!("a time within one interval ({interval} s) after the run's time {time} s"),
                ));
            }
            *d = (v[0], v[1]);
        }
        Ok(())
    }

    /// Whether an observer takes an observation after a step that ends at `time` (a
    /// distributed run gathers the particles for it).
    pub(crate) fn any_due(&self, time: Real) -> bool {
        self.due.iter().any(|&(next, _)| time >= next)
    }

    /// The first observation, of the initial state.
    pub(crate) fn start(&mut self, s: &dyn RunState<D>) -> Result<(), CaseError> {
        for (o, due) in self.observers.iter_mut().zip(&mut self.due) {
            if o.observes_start() {
                o.observe(s)?;
                due.1 = s.time();
            }
        }
        Ok(())
    }

    /// After each step: every observer's per-step hook, then those that are due.
    pub(crate) fn after_step(&mut self, s: &dyn RunState<D>) -> Result<(), CaseError> {
        for (o, (next, last)) in self.observers.iter_mut().zip(&mut self.due) {
            o.after_step(s)?;
            if s.time() >= *next {
                o.observe(s)?;
                *last = s.time();
                let interval = o.interval();
                observer::advance(next, s.time(), interval);
            }
        }
        Ok(())
    }

    /// The last observation of those that take one at the end (unless they just did), then
    /// every observer's closing work; returns what they found.
    pub(crate) fn finish(mut self, s: &dyn RunState<D>, ending: Ending) -> Result<Findings, CaseError> {
        let mut findings = Findings::default();
        for (o, (_, last)) in self.observers.iter_mut().zip(&self.due) {
            if o.observes_end() && *last < s.time() {
                o.observe(s)?;
            }
        }
        for o in &mut self.observers {
            o.finish(s, ending, &mut findings)?;
        }
        Ok(findings)
    }
}

/// The progress bar on the terminal, redrawn at most five times a second.
struct Progress {
    bar: ProgressBar,
    end_time: Real,
    last_draw: Instant,
}

impl Progress {
    fn new(show: bool, end_time: Real) -> Self {
        let bar = if show {
            let bar = ProgressBar::new(1000);
            bar.set_style(
                ProgressStyle::with_template("{bar:30.cyan/blue} {msg}  [{elapsed_precise}, {eta} left]")
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            bar
        } else {
            ProgressBar::hidden()
        };
        Self { bar, end_time, last_draw: Instant::now() }
    }

    fn show<const D: usize>(&mut self, s: &Solver<D>, rate: Real) {
        if self.last_draw.elapsed() <= Duration::from_millis(200) {
            return;
        }
        self.last_draw = Instant::now();
        self.bar.set_position(((s.time() / self.end_time).min(1.0) * 1000.0) as u64);
        self.bar.set_message(format!(
            "t = {:.4} s  step {}  dt {:.2e} s  {:.2e} particle-steps/s",
            s.time(),
            s.steps(),
            s.last_dt(),
            rate
        ));
    }

    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
