//! The run loop: steps the solver to the end time and hands the state to observers, each of
//! which owns one output or measure (snapshots, diagnostics, gauges, loads, the wave train, the
//! validation metric) and is called at its own interval ([`observer`]). A new output is a new
//! observer, not an edit of the loop.
//!
//! A run that goes unstable stops with the solver's message after every observer has written
//! its last row and a last snapshot; everything written so far stays readable.

mod diagnostics;
mod forces;
mod observer;
mod outputs;
mod validation;
mod wave_train;

pub use observer::{Ending, Findings, Observer};
pub use outputs::gauge_level;
pub use wave_train::{wave_field, wave_report};

use crate::build::{self, BuildInfo};
use crate::case::Case;
use crate::CaseError;
use indicatif::{ProgressBar, ProgressStyle};
use sph_analysis::front::FrontError;
use sph_analysis::hydrostatic::PressureBin;
use sph_analysis::wave_train::WaveReport;
use sph_core::Real;
use sph_solver::Solver;
use std::path::{Path, PathBuf};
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
        2 => run_dim::<2>(case, case_dir, opts),
        3 => run_dim::<3>(case, case_dir, opts),
        d => Err(CaseError::invalid("dimension", d, "2 or 3")),
    }
}

/// The observers of a case: every output and measure it asks for.
fn observers<'a, const D: usize>(
    case: &'a Case,
    case_dir: &Path,
    opts: &RunOptions,
    solver: &Solver<D>,
) -> Result<Vec<Box<dyn Observer<D> + 'a>>, CaseError> {
    let dir = &opts.out_dir;
    let mut list: Vec<Box<dyn Observer<D> + 'a>> = Vec::new();
    if opts.write_vtk {
        list.push(Box::new(outputs::Snapshots::create(case, dir)?));
    }
    list.push(Box::new(diagnostics::Diagnostics::create(case, dir)?));
    if let Some(g) = outputs::Gauges::create(case, dir)? {
        list.push(Box::new(g));
    }
    if let Some(f) = forces::ForceLog::<D>::create(case, dir, solver.model().body_loads().is_some())? {
        list.push(Box::new(f));
    }
    if let Some(w) = wave_train::WaveTrainObserver::create(case, dir, solver)? {
        list.push(Box::new(w));
    }
    list.extend(validation::observers::<D>(case, case_dir, dir)?);
    list.push(Box::new(outputs::FinalPicture { dir: dir.clone() }));
    Ok(list)
}

fn run_dim<const D: usize>(case: &Case, case_dir: &Path, opts: &RunOptions) -> Result<RunReport, CaseError> {
    let (mut solver, info) = build::solver::<D>(case)?;
    let dir = &opts.out_dir;
    std::fs::create_dir_all(dir.join("vtk")).map_err(|e| CaseError::output(dir, e))?;
    // The case as run, overrides applied: what `sweep --reuse` checks a folder against, and
    // what reruns the run.
    let case_path = dir.join("case.ron");
    std::fs::write(&case_path, case.to_ron()?).map_err(|e| CaseError::output(&case_path, e))?;
    let mut schedule = Schedule::new(observers::<D>(case, case_dir, opts, &solver)?);
    schedule.start(&solver)?;
    let end_time = opts.end_time.unwrap_or(case.end_time);
    let mut progress = Progress::new(opts.progress, end_time);
    let start = Instant::now();
    let mut particle_steps: Real = 0.0;
    let result = loop {
        if solver.time() >= end_time || opts.max_steps.is_some_and(|m| solver.steps() >= m) {
            break Ok(());
        }
        let n = solver.particles().len() as Real;
        if let Err(e) = solver.step() {
            break Err(e);
        }
        particle_steps += n;
        schedule.after_step(&solver)?;
        progress.show(&solver, particle_steps / start.elapsed().as_secs_f64());
    };
    let wall_seconds = start.elapsed().as_secs_f64();
    progress.finish();
    let ending = if result.is_ok() { Ending::Finished } else { Ending::Unstable };
    let findings = schedule.finish(&solver, ending)?;
    result?;
    Ok(RunReport {
        info,
        steps: solver.steps(),
        time: solver.time(),
        wall_seconds,
        throughput: if wall_seconds > 0.0 { particle_steps / wall_seconds } else { 0.0 },
        front: findings.front,
        hydrostatic: findings.hydrostatic,
        waves: findings.waves,
        description: solver.describe(),
    })
}

/// The observers and when each is due next.
struct Schedule<'a, const D: usize> {
    observers: Vec<Box<dyn Observer<D> + 'a>>,
    /// Per observer: the next time it is due, and the time it last observed, s.
    due: Vec<(Real, Real)>,
}

impl<'a, const D: usize> Schedule<'a, D> {
    fn new(observers: Vec<Box<dyn Observer<D> + 'a>>) -> Self {
        let due = observers.iter().map(|o| (o.interval(), Real::NEG_INFINITY)).collect();
        Self { observers, due }
    }

    /// The first observation, of the initial state.
    fn start(&mut self, s: &Solver<D>) -> Result<(), CaseError> {
        for (o, due) in self.observers.iter_mut().zip(&mut self.due) {
            if o.observes_start() {
                o.observe(s)?;
                due.1 = s.time();
            }
        }
        Ok(())
    }

    /// After each step: every observer's per-step hook, then those that are due.
    fn after_step(&mut self, s: &Solver<D>) -> Result<(), CaseError> {
        for (o, (next, last)) in self.observers.iter_mut().zip(&mut self.due) {
            o.after_step(s)?;
            if s.time() >= *next {
                o.observe(s)?;
                *last = s.time();
                let interval = o.interval();
                while *next <= s.time() {
                    *next += interval;
                }
            }
        }
        Ok(())
    }

    /// The last observation of those that take one at the end (unless they just did), then
    /// every observer's closing work; returns what they found.
    fn finish(mut self, s: &Solver<D>, ending: Ending) -> Result<Findings, CaseError> {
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
