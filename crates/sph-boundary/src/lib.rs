//! Boundary models: how wall and body particles take part in the fluid's equations.
//!
//! The solver never knows which model it runs with. It computes the continuity rate of every
//! particle, integrates wall density only when [`BoundaryModel::evolves_wall_density`] says
//! so, and calls [`BoundaryModel::prepare`] before each force evaluation so the model can set
//! the state (density, pressure, velocity) that the fluid sees on its wall particles.
//!
//! Models that do not act through wall particles in the fluid's sums (repulsive forces) say
//! so with [`BoundaryModel::coupling`] and add their force in [`BoundaryModel::add_forces`].
//!
//! Models that need wall normals read them from the vector field [`WALL_NORMAL`], which the
//! geometry builder fills: for each wall particle, the vector from the particle to its mirror
//! image across the wall surface (twice the distance to the surface along the unit normal,
//! pointing into the fluid), the convention of DualSPHysics' mDBC.
//!
//! One file per model, named after its paper:
//! - [`DalrympleKnio2001`]: dynamic boundary particles (DBC);
//! - [`MonaghanKos1999`]: repulsive boundary force;
//! - [`English2022`]: modified dynamic boundary (mDBC), ghost nodes and corrected interpolation;
//! - [`Adami2012`]: generalised wall, pressure from the fluid with the body-force term.
//!
//! Wall models treat open-boundary buffer particles as fluid. The open boundaries of a
//! towing tank (inlet and outlet buffer zones) sit behind their own trait,
//! [`open::OpenBoundary`].
#![deny(missing_docs)]

mod adami2012;
mod dalrymple_knio2001;
mod english2022;
pub mod interpolation;
mod monaghan_kos1999;
pub mod open;
pub mod symmetry;

pub use adami2012::Adami2012;
pub use dalrymple_knio2001::DalrympleKnio2001;
pub use english2022::English2022;
pub use monaghan_kos1999::MonaghanKos1999;
pub use symmetry::Mirror;

use sph_core::{EquationOfState, ParticleKind, ParticleSet, Real, Vector};
use sph_kernels::Kernel;
use sph_neighbours::CellList;
use thiserror::Error;

/// Name of the vector field that holds, per wall particle, the vector from the particle to its
/// mirror image across the wall surface, m (zero where the builder knows no surface).
pub const WALL_NORMAL: &str = "wall_normal";

/// Name of the scalar field that numbers the body a wall particle belongs to: 0 for tank
/// walls and particles that are not walls, b + 1 for body b (so particles created during a
/// run, whose extra fields start at zero, belong to no body).
pub const BODY: &str = "body";

/// How a model's wall particles take part in the fluid's equations.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WallCoupling {
    /// Wall particles are neighbours in the fluid's continuity, momentum and viscous sums,
    /// with the density, pressure and velocity that [`BoundaryModel::prepare`] gives them.
    Particles,
    /// Wall particles are left out of the fluid's sums; the model acts only through
    /// [`BoundaryModel::add_forces`].
    ForceOnly,
}

/// Velocity condition of a wall that mirrors the fluid velocity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WallSlip {
    /// Zero velocity at the wall surface: wall particles get the mirror image -v of the
    /// fluid velocity interpolated near them (no-slip).
    #[default]
    NoSlip,
    /// Zero normal velocity only: the normal component is mirrored, the tangential kept.
    FreeSlip,
}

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

    /// How wall particles enter the fluid's sums.
    fn coupling(&self) -> WallCoupling {
        WallCoupling::Particles
    }

    /// Whether a fluid particle at negative pressure is pulled towards wall particles (true by
    /// default). Models whose wall pressure mirrors the fluid's and is clamped at zero (mDBC,
    /// Adami) say false: against their wall particles a negative fluid pressure counts as
    /// zero, otherwise a film at p < 0 drifts into the wall.
    fn walls_feel_tension(&self) -> bool {
        true
    }

    /// Adds the model's own force per unit mass (m/s^2) on fluid particles to `accel`, after
    /// the fluid's sums. Nothing by default.
    fn add_forces(
        &self,
        _particles: &ParticleSet<D>,
        _ctx: &BoundaryContext<'_, D, K>,
        _accel: &mut [Vector<D>],
    ) {
    }
}

/// The normal field of `particles`, or a setup error naming `model`.
pub(crate) fn wall_normals<const D: usize>(
    particles: &ParticleSet<D>,
    model: &'static str,
) -> Result<sph_core::FieldHandle, BoundaryError> {
    particles.vector_field(WALL_NORMAL).ok_or_else(|| BoundaryError::Setup {
        model,
        message: format!(
            "this model needs wall normals (vector field `{WALL_NORMAL}`); build the walls with the \
             geometry builder, which computes them"
        ),
    })
}

/// Checks the wall particles' densities (finite, > 0) at start-up.
pub(crate) fn check_wall_densities<const D: usize>(
    particles: &ParticleSet<D>,
    model: &'static str,
) -> Result<(), BoundaryError> {
    let (rho, kind, id) = (particles.densities(), particles.kinds(), particles.ids());
    match (0..rho.len()).find(|&i| kind[i] == ParticleKind::Boundary && !(rho[i].is_finite() && rho[i] > 0.0))
    {
        None => Ok(()),
        Some(i) => Err(BoundaryError::Setup {
            model,
            message: format!(
                "boundary particle id {} has density {} (must be finite and > 0)",
                id[i].0, rho[i]
            ),
        }),
    }
}

/// Name of the scalar field that holds the fixed volume of each wall particle, m^D, for the
/// models that set wall density from the fluid: they give each wall particle the mass
/// rho_w V_w, so that its volume m/rho in the fluid's sums stays the volume it fills.
pub const WALL_VOLUME: &str = "wall_volume";

/// Registers [`WALL_VOLUME`] (if absent) and fills it with m / rho0 for wall particles.
pub(crate) fn register_wall_volumes<const D: usize>(
    particles: &mut ParticleSet<D>,
    rho0: Real,
) -> Result<sph_core::FieldHandle, BoundaryError> {
    let handle = match particles.scalar_field(WALL_VOLUME) {
        Some(h) => h,
        None => particles.add_scalar_field(WALL_VOLUME)?,
    };
    let volumes: Vec<Real> = particles.masses().iter().map(|m| m / rho0).collect();
    particles.scalar_mut(handle).copy_from_slice(&volumes);
    Ok(handle)
}

/// Start-up of the models that set wall density from the fluid: checks the wall densities,
/// registers the fixed wall volumes ([`WALL_VOLUME`]) and starts every wall particle at
/// rho0 and zero pressure (the first `prepare` sets them). Returns the volume field.
pub(crate) fn initialise_mirror_walls<const D: usize>(
    particles: &mut ParticleSet<D>,
    eos: &dyn EquationOfState,
    model: &'static str,
) -> Result<sph_core::FieldHandle, BoundaryError> {
    check_wall_densities(particles, model)?;
    let volumes = register_wall_volumes(particles, eos.reference_density())?;
    let f = particles.fields_mut();
    for i in 0..f.kind.len() {
        if f.kind[i] == ParticleKind::Boundary {
            f.density[i] = eos.reference_density();
            f.pressure[i] = 0.0;
        }
    }
    Ok(volumes)
}

/// Spacing of the wall particles, m, from the mass and density of the first one ((m/rho)^(1/D)).
pub(crate) fn wall_spacing<const D: usize>(particles: &ParticleSet<D>, rho0: Real) -> Option<Real> {
    let kind = particles.kinds();
    let i = (0..kind.len()).find(|&i| kind[i] == ParticleKind::Boundary)?;
    Some((particles.masses()[i] / rho0).powf(1.0 / D as Real))
}
