//! Boundary models: how wall and body particles take part in the fluid's equations.
//!
//! The solver never knows which model it runs with. It computes the continuity rate of every
//! particle, integrates wall density only when [`BoundaryModel::evolves_wall_density`] says
//! so, and calls [`BoundaryModel::prepare`] before each force evaluation so the model can set
//! the state (density, pressure, velocity) that the fluid sees on its wall particles.
//!
//! One file per model, named after its paper.
#![deny(missing_docs)]

mod dalrymple_knio2001;

pub use dalrymple_knio2001::DalrympleKnio2001;

use sph_core::{EquationOfState, ParticleSet, Real, Vector};
use sph_kernels::Kernel;
use sph_neighbours::CellList;
use thiserror::Error;

/// Errors of boundary models.
#[derive(Debug, Error)]
pub enum BoundaryError {
    /// The particle set does not suit the model.
    #[error("boundary model `{model}`: {message}")]
    Setup {
        /// Model name.
        model: &'static str,
        /// What is wrong.
        message: String,
    },
    /// A core error (for example an extra field registered twice).
    #[error(transparent)]
    Core(#[from] sph_core::CoreError),
}

/// What a boundary model may read while it prepares the walls for a force evaluation.
#[derive(Debug)]
pub struct BoundaryContext<'a, const D: usize, K: Kernel<D>> {
    /// The kernel of the run.
    pub kernel: K,
    /// Cell list of the last neighbour-list build: its radius is kappa h_max plus a skin, and
    /// particles have moved less than half the skin since, so a query of radius kappa h_max
    /// around a particle with the current positions finds every neighbour.
    pub search: &'a CellList<D>,
    /// Equation of state of the fluid.
    pub eos: &'a dyn EquationOfState,
    /// Gravitational acceleration, m/s^2.
    pub gravity: Vector<D>,
    /// Simulated time, s.
    pub time: Real,
}

/// A wall model. Wall and body particles have kind [`sph_core::ParticleKind::Boundary`].
pub trait BoundaryModel<const D: usize, K: Kernel<D>>: Send + Sync + std::fmt::Debug {
    /// Name as used in case files and on the command line.
    fn name(&self) -> &'static str;

    /// Called once before the run: check the particles and register any extra fields.
    fn initialise(
        &mut self,
        particles: &mut ParticleSet<D>,
        eos: &dyn EquationOfState,
    ) -> Result<(), BoundaryError>;

    /// Called before each force evaluation, after the pressure of every particle has been set
    /// from its density by the equation of state: set density, pressure and velocity of the
    /// boundary particles as the fluid is to see them.
    fn prepare(&mut self, particles: &mut ParticleSet<D>, ctx: &BoundaryContext<'_, D, K>);

    /// Whether the density of boundary particles evolves by the continuity equation (then the
    /// integrator advances it like the fluid's).
    fn evolves_wall_density(&self) -> bool;

    /// Called after each integration stage, for corrections of the wall state.
    fn after_update(&mut self, particles: &mut ParticleSet<D>, eos: &dyn EquationOfState);
}
