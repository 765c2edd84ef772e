//! Time integrators. Each advances the particle state by one step, calling the force model
//! as often as its scheme needs, and keeps the earlier states it needs as extra fields of the
//! particle set (so they move with the particles when these are reordered or removed).

mod symplectic;
mod verlet;

pub use symplectic::Symplectic;
pub use verlet::Verlet;

use crate::{RightHandSide, SolverError};
use sph_core::{ParticleSet, Real, State};

/// A time integration scheme.
pub trait Integrator<const D: usize>: Send + Sync + std::fmt::Debug {
    /// Name as used in case files.
    fn name(&self) -> &'static str;
    /// Called once before the run (registers extra fields).
    fn initialise(&mut self, particles: &mut ParticleSet<D>) -> Result<(), SolverError>;
    /// Advances the state from `time` by one step and returns the step size used, s.
    /// `reorder` asks for particles to be sorted by cell during the step's first evaluation.
    fn step(
        &mut self,
        particles: &mut ParticleSet<D>,
        model: &mut dyn RightHandSide<D>,
        time: Real,
        reorder: bool,
    ) -> Result<Real, SolverError>;
    /// Writes what the next step depends on beyond the particles' fields (the corrector
    /// phase) under `prefix`, for a checkpoint.
    fn save_state(&self, prefix: &str, s: &mut State);
    /// Reads back what [`Integrator::save_state`] wrote, after `initialise`.
    fn restore_state(&mut self, prefix: &str, s: &State) -> sph_core::Result<()>;
}
