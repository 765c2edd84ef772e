//! Checkpoints of a run: when they are taken, where they go, which are kept, and how a run
//! folder is resumed from the newest one.
//!
//! A checkpoint holds the case as run (its RON text and the folder its relative paths are
//! read from), the run options, the solver's state ([`sph_solver::Solver::save_state`]), the
//! schedule of the observers and each observer's state (file lengths, sums in progress). It
//! goes to `RUN_DIR/checkpoints/checkpoint_<step>.ckpt`, written atomically by
//! [`sph_io::write_checkpoint`]; the newest two are kept. Taking one changes nothing in the
//! run (files are flushed, not changed), so a run with checkpoints and one without take the
//! same steps, and a resumed run takes them too.

use super::observer::{advance, due_after, state_error};
use crate::CaseError;
use sph_core::{Real, State};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// When a run writes checkpoints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CheckpointEvery {
    /// Every this much wall-clock time (the default: [`DEFAULT_CHECKPOINT_WALL`]).
    Wall(Duration),
    /// Every this many seconds of simulated time (`--checkpoint-every T`).
    Simulated(Real),
    /// Never (studies that run many short cases).
    Never,
}

/// The default: a checkpoint every 10 minutes of wall-clock time, so a long run loses at
/// most that much when it is killed, and a short run (a test) writes none.
pub const DEFAULT_CHECKPOINT_WALL: Duration = Duration::from_secs(600);

impl Default for CheckpointEvery {
    fn default() -> Self {
        CheckpointEvery::Wall(DEFAULT_CHECKPOINT_WALL)
    }
}

impl CheckpointEvery {
    /// `--checkpoint-every T`: a simulated interval that must be finite and > 0.
    pub fn simulated(t: Real) -> Result<Self, CaseError> {
        if !(t.is_finite() && t > 0.0) {
            return Err(CaseError::invalid("--checkpoint-every", t, "a finite time > 0 s"));
        }
        Ok(CheckpointEvery::Simulated(t))
    }

    fn save(&self, s: &mut State) {
        let (kind, value) = match *self {
            CheckpointEvery::Wall(d) => (0, d.as_secs_f64()),
            CheckpointEvery::Simulated(t) => (1, t),
            CheckpointEvery::Never => (2, 0.0),
        };
        s.put_count("run.checkpoint_kind", kind);
        s.put_real("run.checkpoint_value", value);
    }

    pub(crate) fn restore(s: &State) -> Result<Self, CaseError> {
        let v = s.real("run.checkpoint_value").map_err(state_error)?;
        match s.count("run.checkpoint_kind").map_err(state_error)? {
            0 if v.is_finite() && v > 0.0 && Duration::try_from_secs_f64(v).is_ok() => {
                Ok(CheckpointEvery::Wall(Duration::from_secs_f64(v)))
            }
            1 if v.is_finite() && v > 0.0 => Ok(CheckpointEvery::Simulated(v)),
            2 => Ok(CheckpointEvery::Never),
            k => Err(CaseError::invalid(
                "run.checkpoint_kind",
                format!("{k} with {v}"),
                "0, 1 or 2 with a time > 0",
            )),
        }
    }
}

/// The folder of a run's checkpoints.
pub fn checkpoint_dir(run_dir: &Path) -> PathBuf {
    run_dir.join("checkpoints")
}

/// The checkpoints of a run folder, oldest first, with their step numbers.
pub fn checkpoints(run_dir: &Path) -> Result<Vec<(u64, PathBuf)>, CaseError> {
    checkpoints_of(run_dir, "")
}

/// The file name suffix of rank `rank`'s checkpoints in a distributed run
/// (`checkpoint_<step>.rank<R>.ckpt`).
pub fn rank_suffix(rank: usize) -> String {
    format!(".rank{rank}")
}

/// The checkpoints of a run folder whose names end in `suffix` before `.ckpt` (those of a
/// run in one process: ""; of a rank: [`rank_suffix`]), oldest first, with their steps.
pub fn checkpoints_of(run_dir: &Path, suffix: &str) -> Result<Vec<(u64, PathBuf)>, CaseError> {
    let dir = checkpoint_dir(run_dir);
    let entries = match std::fs::read_dir(&dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(CaseError::output(&dir, e)),
    };
    let mut out = Vec::new();
    for e in entries {
        let path = e.map_err(|e| CaseError::output(&dir, e))?.path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        let step = name
            .strip_prefix("checkpoint_")
            .and_then(|n| n.strip_suffix(".ckpt"))
            .and_then(|n| n.strip_suffix(suffix));
        if let Some(step) = step.and_then(|s| s.parse::<u64>().ok()) {
            out.push((step, path));
        }
    }
    out.sort();
    Ok(out)
}

/// Decides when the next checkpoint is due and writes it.
pub(crate) struct Checkpointer {
    every: CheckpointEvery,
    dir: PathBuf,
    /// What the file names end in before `.ckpt` (a rank's: [`rank_suffix`]).
    suffix: String,
    /// The simulated time of the next checkpoint (with [`CheckpointEvery::Simulated`]), s.
    next: Real,
    last_wall: Instant,
}

impl Checkpointer {
    pub(crate) fn new(
        every: CheckpointEvery,
        run_dir: &Path,
        resume: Option<&State>,
        time: Real,
    ) -> Result<Self, CaseError> {
        // The first checkpoint is due one interval after the start; a resumed run's next one
        // lies within one interval after its time.
        let interval = match every {
            CheckpointEvery::Simulated(t) => t,
            _ => Real::INFINITY,
        };
        let next = match resume {
            Some(s) => s.real("run.next_checkpoint").map_err(state_error)?,
            None => interval,
        };
        if !due_after(next, time, interval) {
            return Err(CaseError::invalid(
                "run.next_checkpoint",
                next,
                format!("a time within one checkpoint interval after the run's time {time} s"),
            ));
        }
        Ok(Self {
            every,
            dir: checkpoint_dir(run_dir),
            suffix: String::new(),
            next,
            last_wall: Instant::now(),
        })
    }

    /// The checkpoints of rank `rank` of a distributed run: named with [`rank_suffix`], the
    /// newest two of this rank kept.
    pub(crate) fn for_rank(mut self, rank: usize) -> Self {
        self.suffix = rank_suffix(rank);
        self
    }

    /// Whether a checkpoint is due after a step that ended at `time`.
    pub(crate) fn due(&self, time: Real) -> bool {
        match self.every {
            CheckpointEvery::Wall(d) => self.last_wall.elapsed() >= d,
            CheckpointEvery::Simulated(_) => time >= self.next,
            CheckpointEvery::Never => false,
        }
    }

    /// Records the schedule's own state in `s` (the time of the next checkpoint after this
    /// one), writes `s` as the checkpoint of `step` and keeps only the newest two.
    pub(crate) fn write(&mut self, s: &mut State, time: Real, step: u64) -> Result<PathBuf, CaseError> {
        if let CheckpointEvery::Simulated(t) = self.every {
            advance(&mut self.next, time, t);
        }
        self.every.save(s);
        s.put_real("run.next_checkpoint", self.next);
        std::fs::create_dir_all(&self.dir).map_err(|e| CaseError::output(&self.dir, e))?;
        let path = self.dir.join(format!("checkpoint_{step:012}{}.ckpt", self.suffix));
        sph_io::write_checkpoint(&path, s)?;
        let run_dir = self.dir.parent().unwrap_or(Path::new("."));
        let all = checkpoints_of(run_dir, &self.suffix)?;
        for (_, old) in all.iter().take(all.len().saturating_sub(2)) {
            std::fs::remove_file(old).map_err(|e| CaseError::output(old, e))?;
        }
        self.last_wall = Instant::now();
        Ok(path)
    }
}
