//! Case files, the build of a run, the run loop and the commands of naval-sph.
//!
//! A [`case::Case`] is read from a RON file and validated before anything runs; [`build`]
//! turns it into particles (laid out with `sph-geometry`) and a [`sph_solver::Solver`],
//! choosing the concrete kernel, viscosity, density diffusion and boundary model once; [`run`]
//! drives the time loop, whose outputs and measures are observers, writing files with
//! `sph-io` and measuring with `sph-analysis`. [`artefact`], [`towing`] and [`sweep`] run the
//! studies of the docs (wall models, towing tank, hydrofoil depth sweep).
#![deny(missing_docs)]

pub mod artefact;
pub mod build;
pub mod case;
pub mod distributed;
pub mod hull_profile;
pub mod overrides;
pub mod run;
pub mod stencils;
pub mod surface;
pub mod sweep;
pub mod towing;

use sph_core::Real;
use thiserror::Error;

/// Errors of the case layer.
#[derive(Debug, Error)]
pub enum CaseError {
    /// The case file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The case file is not valid RON for the schema (unknown field, wrong type, ...).
    #[error("case file does not match the schema: {0}")]
    Parse(String),
    /// A field is outside its allowed range.
    #[error("invalid value for `{field}`: {value} (allowed: {allowed})")]
    Invalid {
        /// The field, as a path into the case file.
        field: String,
        /// The value found.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// Writing output failed.
    #[error("output {path}: {message}")]
    Output {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// The solver refused the set-up or the run went unstable.
    #[error(transparent)]
    Solver(#[from] sph_solver::SolverError),
    /// Reading or writing a file failed (the error names the file).
    #[error(transparent)]
    File(#[from] sph_io::IoError),
    /// A measure refused its input.
    #[error(transparent)]
    Analysis(#[from] sph_analysis::AnalysisError),
    /// The run was stopped by a signal (Ctrl-C, SIGTERM) after writing a checkpoint.
    #[error(
        "interrupted at t = {time:.6} s, step {step}: checkpoint {checkpoint} written; \
         continue with `sph-cases resume {run_dir}`"
    )]
    Interrupted {
        /// Simulated time reached, s.
        time: Real,
        /// Steps taken.
        step: u64,
        /// The checkpoint written.
        checkpoint: String,
        /// The run folder to resume.
        run_dir: String,
    },
    /// A distributed run failed (decomposition, or another rank's failure).
    #[error(transparent)]
    Parallel(#[from] sph_parallel::ParallelError),
    /// Another rank of a distributed run failed outside a step (writing its output, its
    /// measures or its checkpoint): this rank stopped with it rather than wait for it forever.
    #[error("rank {rank} failed while {doing} (see rank {rank}'s own error); this rank stopped with it")]
    RankFailed {
        /// The lowest rank that failed.
        rank: usize,
        /// What it was doing.
        doing: String,
    },
    /// A run folder cannot be resumed (no checkpoint, or one that does not fit).
    #[error("cannot resume {run_dir}: {message}")]
    Resume {
        /// The run folder.
        run_dir: String,
        /// What is wrong.
        message: String,
    },
}

impl CaseError {
    /// Builds a [`CaseError::Invalid`].
    pub fn invalid(
        field: impl Into<String>,
        value: impl std::fmt::Display,
        allowed: impl Into<String>,
    ) -> Self {
        CaseError::Invalid { field: field.into(), value: value.to_string(), allowed: allowed.into() }
    }

    /// Builds a [`CaseError::Output`] from an I/O or plotting error.
    pub fn output(path: &std::path::Path, e: impl std::fmt::Display) -> Self {
        CaseError::Output { path: path.display().to_string(), message: e.to_string() }
    }
}
