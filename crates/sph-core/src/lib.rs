//! Shared foundation of naval-sph: the real type, the dimension-generic vector type,
//! the structure-of-arrays [`ParticleSet`], equations of state and error types.
//!
//! Every crate of the workspace depends on this one and on nothing above it. The crate has
//! no I/O and no global state: everything a computation needs is passed in, so a domain can
//! later be split across processes.
#![deny(missing_docs)]

pub mod eos;
pub mod error;
pub mod particles;
pub mod periodicity;
pub mod state;
#[cfg(feature = "strategies")]
pub mod strategies;
pub mod symmetry;

pub use eos::{EquationOfState, LinearEos, Tait};
pub use error::{CoreError, Result};
pub use particles::{kept_rows, FieldHandle, NewParticle, ParticleId, ParticleKind, ParticleSet, REMOVED};
pub use periodicity::Periodicity;
pub use state::{Record, State};
pub use symmetry::SymmetryPlane;

/// The floating-point type of every physical quantity.
pub type Real = f64;

/// A vector in `D` dimensions (2 or 3); positions in m, velocities in m/s.
pub type Vector<const D: usize> = nalgebra::SVector<Real, D>;

/// The extra scalar field that marks a halo row: [`HALO_COPY`] in a distributed run, a copy of
/// a particle another process owns, there for the sums of this process's own particles;
/// [`HALO_IMAGE`] for a symmetry plane's mirror image. The solver leaves halo rows out of the
/// time step, the loads and the output; 0 marks a particle of this process's own.
pub const HALO_FIELD: &str = "halo";

/// The [`HALO_FIELD`] value of a copy of another process's particle.
pub const HALO_COPY: Real = 1.0;

/// The [`HALO_FIELD`] value of a symmetry plane's mirror image (of an own particle or of a
/// copy: each process lays the images of what it holds).
pub const HALO_IMAGE: Real = 2.0;

/// Standard gravity, m/s^2.
pub const STANDARD_GRAVITY: Real = 9.81;

/// Checks at compile time that `D` is a supported dimension (2 or 3).
pub const fn assert_dimension<const D: usize>() {
    assert!(D == 2 || D == 3, "naval-sph supports D = 2 and D = 3 only");
}
