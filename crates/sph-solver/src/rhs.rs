//! What the integrators see of the physics: the right-hand side of the equations, and the
//! force model that computes it in stages (so that the open boundaries of the step can set
//! their buffer particles in between).

use crate::loads::BodyLoad;
use crate::SolverError;
use sph_core::{EquationOfState, ParticleSet, Periodicity, Real, State, Vector};
use sph_neighbours::CellList;

/// Time derivatives of the particle state from one evaluation, indexed like the particles.
#[derive(Debug, Clone, Default)]
pub struct Derivatives<const D: usize> {
    /// d rho/dt, kg/m^3/s.
    pub drho_dt: Vec<Real>,
    /// dv/dt, m/s^2 (gravity included).
    pub accel: Vec<Vector<D>>,
    /// XSPH velocity correction (dx/dt - v), m/s.
    pub xsph: Vec<Vector<D>>,
    /// Largest |h_ij v_ij . r_ij / (r^2 + eta^2)| over neighbours, m/s (for the time step).
    pub mu_max: Vec<Real>,
}

impl<const D: usize> Derivatives<D> {
    pub(crate) fn resize(&mut self, n: usize) {
        self.drho_dt.resize(n, 0.0);
        self.accel.resize(n, Vector::<D>::zeros());
        self.xsph.resize(n, Vector::<D>::zeros());
        self.mu_max.resize(n, 0.0);
    }
}

/// The right-hand side of the equations at the current state: what an integrator calls.
pub trait RightHandSide<const D: usize> {
    /// Computes the derivatives of the current state. With `reorder`, the particles are first
    /// sorted by neighbour cell for memory locality (every field moves together).
    fn evaluate(
        &mut self,
        particles: &mut ParticleSet<D>,
        time: Real,
        reorder: bool,
    ) -> Result<(), SolverError>;
    /// The derivatives of the last evaluation.
    fn derivatives(&self) -> &Derivatives<D>;
    /// The stable time step from the last evaluation, CFL number included, s; in a
    /// distributed run the minimum over the processes (every process calls this the same
    /// number of times per step).
    fn stable_time_step(&mut self) -> Real;
    /// Whether wall density is integrated with the fluid's.
    fn evolves_wall_density(&self) -> bool;
    /// Called by integrators after each update of the state.
    fn after_update(&mut self, particles: &mut ParticleSet<D>);
}

/// The names of the models a force model is made of, for the log.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ModelNames {
    /// Dimension.
    pub dimension: usize,
    /// Kernel.
    pub kernel: &'static str,
    /// Viscosity.
    pub viscosity: &'static str,
    /// Density diffusion.
    pub diffusion: &'static str,
    /// Wall model.
    pub boundary: &'static str,
    /// Particle shifting ("none" when off).
    pub shifting: &'static str,
}

impl std::fmt::Display for ModelNames {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}D WCSPH: kernel {}, viscosity {}, density diffusion {}, boundary {}",
            self.dimension, self.kernel, self.viscosity, self.diffusion, self.boundary
        )?;
        if self.shifting != "none" {
            write!(f, ", shifting {}", self.shifting)?;
        }
        Ok(())
    }
}

/// The physics of a run: the right-hand side in two stages around the open boundaries'
/// preparation, the loads on bodies, and what the driver needs to know of the fluid.
pub trait ForceModel<const D: usize>: Send + Sync {
    /// Called once before the run.
    fn initialise(&mut self, particles: &mut ParticleSet<D>) -> Result<(), SolverError>;
    /// First stage of an evaluation: brings the neighbour list up to date (sorting the
    /// particles by cell first with `reorder`) and sets every pressure from its density.
    fn update_state(&mut self, particles: &mut ParticleSet<D>, reorder: bool) -> Result<(), SolverError>;
    /// The cell list of the last neighbour-list build, for the open boundaries' interpolation.
    fn neighbour_cells(&self) -> &CellList<D>;
    /// Second stage: the wall model sets the walls, then the pair sums, the loads on bodies
    /// and the stable time step.
    fn compute_rates(&mut self, particles: &mut ParticleSet<D>, time: Real) -> Result<(), SolverError>;
    /// Both stages, for a run without open boundaries.
    fn evaluate(
        &mut self,
        particles: &mut ParticleSet<D>,
        time: Real,
        reorder: bool,
    ) -> Result<(), SolverError> {
        self.update_state(particles, reorder)?;
        self.compute_rates(particles, time)
    }
    /// The derivatives of the last evaluation.
    fn derivatives(&self) -> &Derivatives<D>;
    /// The stable time step from the last evaluation, CFL number included, s.
    fn stable_time_step(&self) -> Real;
    /// Whether wall density is integrated with the fluid's.
    fn evolves_wall_density(&self) -> bool;
    /// Called by integrators after each update of the state.
    fn after_update(&mut self, particles: &mut ParticleSet<D>);
    /// The equation of state.
    fn eos(&self) -> &dyn EquationOfState;
    /// Gravitational acceleration, m/s^2.
    fn gravity(&self) -> Vector<D>;
    /// Periodic axes of the domain.
    fn periodicity(&self) -> Periodicity<D>;
    /// The loads on the bodies from the last evaluation, in body order; `None` when the wall
    /// model does not act through wall particles (a repulsive force), so loads are not known.
    fn body_loads(&self) -> Option<&[BodyLoad<D>]>;
    /// The models it is made of.
    fn names(&self) -> ModelNames;
    /// Shifts the fluid particles after a step of `dt` (particle shifting, when the model has
    /// it); returns how many shifts were capped. The default does nothing.
    fn shift(&mut self, _particles: &mut ParticleSet<D>, _dt: Real) -> usize {
        0
    }
    /// Called after the structural changes of a step (the open boundaries' removals): keeps
    /// what the model holds per particle (the neighbour list) valid for particles that were
    /// only removed since, where it can do so exactly, so the next evaluation need not rebuild
    /// it. The default does nothing (the next evaluation rebuilds).
    fn follow_removals(&mut self, _particles: &ParticleSet<D>) {}
    /// Neighbour-list builds so far, and removals followed without one
    /// ([`ForceModel::follow_removals`]). The default: none known.
    fn neighbour_builds(&self) -> (u64, u64) {
        (0, 0)
    }
    /// Writes what the next evaluation depends on beyond the particles (the neighbour list's
    /// last build) under `prefix`, for a checkpoint.
    fn save_state(&self, prefix: &str, particles: &ParticleSet<D>, s: &mut State);
    /// Reads back what [`ForceModel::save_state`] wrote, after the particles were restored.
    fn restore_state(
        &mut self,
        prefix: &str,
        particles: &ParticleSet<D>,
        s: &State,
    ) -> Result<(), SolverError>;
}
