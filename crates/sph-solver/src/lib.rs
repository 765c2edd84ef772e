//! Weakly compressible SPH solver (after Monaghan 1994 and Rogers, Dalrymple, Gómez-Gesteira
//! & Knio, "SPH for naval hydrodynamics").
//!
//! The crate composes the physics from plug-ins, each behind a trait and in its own file:
//! kernel ([`sph_kernels::Kernel`]), equation of state ([`sph_core::EquationOfState`]),
//! viscosity ([`viscosity::Viscosity`]), density diffusion ([`diffusion::DensityDiffusion`]),
//! boundary model ([`sph_boundary::BoundaryModel`]) and time integrator
//! ([`integrator::Integrator`]). [`Wcsph`] is the force model, generic over the pairwise
//! models so that a choice costs nothing in the hot loop (the gather in `gather`, the loads on
//! bodies in `loads`); integrators see the [`RightHandSide`] of the equations; [`Solver`]
//! drives the steps, owns the open boundaries of the step (inlet and outlet zones, which set
//! their buffer particles between the two stages of every evaluation and exchange particles
//! after each step) and stops a run that goes unstable with a message saying where and when.
#![deny(missing_docs)]

pub mod diffusion;
mod gather;
pub mod integrator;
mod loads;
mod pair;
mod physics;
mod rhs;
pub mod shifting;
mod solver;
pub mod viscosity;

pub use loads::BodyLoad;
pub use pair::Pair;
pub use physics::{PhysicsParams, Wcsph};
pub use rhs::{Derivatives, ForceModel, ModelNames, RightHandSide};
pub use solver::{Limits, OwnTimeStep, Solver, SolverParts, TimeStepReduction};

use sph_core::{Real, Vector};
use thiserror::Error;

/// Errors of the solver.
#[derive(Debug, Error)]
pub enum SolverError {
    /// A parameter is out of range.
    #[error("invalid value for `{field}`: {value} ({allowed})")]
    Config {
        /// Parameter name.
        field: &'static str,
        /// The value given.
        value: String,
        /// What is allowed.
        allowed: &'static str,
    },
    /// Splitting or merging failed.
    #[error("refinement: {0}")]
    Refine(#[from] sph_refine::RefineError),
    /// The run went unstable.
    #[error("run unstable at t = {time:.6} s, step {step}: particle id {id} {reason} (position {position})")]
    Unstable {
        /// Simulated time, s.
        time: Real,
        /// Step number.
        step: u64,
        /// Stable id of the offending particle.
        id: u64,
        /// What went wrong.
        reason: String,
        /// Its position, m (formatted).
        position: String,
    },
    /// An integrator was used before `initialise`.
    #[error("integrator `{0}` used before initialise")]
    NotInitialised(&'static str),
    /// Neighbour search failure.
    #[error(transparent)]
    Neighbour(#[from] sph_neighbours::NeighbourError),
    /// Boundary model failure.
    #[error(transparent)]
    Boundary(#[from] sph_boundary::BoundaryError),
    /// Core failure.
    #[error(transparent)]
    Core(#[from] sph_core::CoreError),
}

impl SolverError {
    /// Builds a [`SolverError::Config`].
    pub fn config(field: &'static str, value: impl std::fmt::Display, allowed: &'static str) -> Self {
        SolverError::Config { field, value: value.to_string(), allowed }
    }
}

pub(crate) fn format_vector<const D: usize>(v: &Vector<D>) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x:.5}")).collect();
    format!("({})", parts.join(", "))
}
