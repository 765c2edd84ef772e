//! Viscosity models: the pairwise viscous acceleration of the momentum equation.

mod lo_shao2002;
mod monaghan1992;
mod morris1997;

pub use lo_shao2002::LoShao2002;
pub use monaghan1992::Monaghan1992;
pub use morris1997::Morris1997;

use crate::Pair;
use sph_core::{Real, Vector};

/// A pairwise viscosity model.
pub trait Viscosity<const D: usize>: Copy + Send + Sync + std::fmt::Debug + 'static {
    /// Name as used in case files.
    const NAME: &'static str;
    /// Viscous acceleration of particle i due to j, m/s^2.
    fn acceleration(&self, pair: &Pair<D>) -> Vector<D>;
    /// Largest stable time step this model allows for smoothing length `h` (m), s.
    fn time_step_limit(&self, _h: Real) -> Real {
        Real::INFINITY
    }
    /// Kinematic viscosity the model is equivalent to, m^2/s, for reporting
    /// (h: smoothing length, m; c0: sound speed, m/s).
    fn equivalent_kinematic_viscosity(&self, h: Real, c0: Real) -> Real;
}
