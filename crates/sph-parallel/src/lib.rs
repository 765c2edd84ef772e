//! Domain decomposition of naval-sph: a run divided into slabs along one axis, one per
//! process (a rank), each stepped by an ordinary [`sph_solver::Solver`] that holds its own
//! particles and a halo of copies of its neighbours'. Slabs are balanced by particle count
//! and rebalanced when the load drifts past a threshold; the step size is the minimum over the
//! ranks.
//!
//! The ranks talk through a [`Communicator`]: [`ThreadRank`] (ranks as threads of one
//! process, no MPI needed: the tests and any machine) or, with the `mpi` feature,
//! [`MpiWorld`] (rsmpi on Open MPI, one process per rank, on one machine or many).
#![deny(missing_docs)]

pub mod comm;
pub mod distributed;
#[cfg(feature = "mpi")]
pub mod mpi_world;
pub mod slabs;

pub use comm::{Communicator, SingleProcess, ThreadRank};
pub use distributed::{Decomposition, Distributed, RankCounts};
#[cfg(feature = "mpi")]
pub use mpi_world::MpiWorld;
pub use slabs::Slabs;

/// What can go wrong in a distributed run.
#[derive(Debug, thiserror::Error)]
pub enum ParallelError {
    /// A parameter outside its admissible range.
    #[error("parallel: `{field}` = {value} is not allowed (expected {allowed})")]
    Config {
        /// The parameter.
        field: &'static str,
        /// Its value.
        value: String,
        /// What is allowed.
        allowed: &'static str,
    },
    /// The domain cannot be divided as asked.
    #[error("decomposition: {0}")]
    Decomposition(String),
    /// Another rank's step failed (its own error is on its output).
    #[error("another rank failed in step {step}; this rank stopped with it")]
    PeerFailed {
        /// The step that failed.
        step: u64,
    },
    /// The solver of this rank failed.
    #[error(transparent)]
    Solver(#[from] sph_solver::SolverError),
    /// Particle data that does not fit.
    #[error(transparent)]
    Core(#[from] sph_core::CoreError),
}

impl ParallelError {
    fn config(field: &'static str, value: impl std::fmt::Display, allowed: &'static str) -> Self {
        Self::Config { field, value: value.to_string(), allowed }
    }
}
