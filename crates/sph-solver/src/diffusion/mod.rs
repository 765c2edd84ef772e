//! Density diffusion (delta-SPH) terms added to the continuity equation between fluid
//! particles, to damp the high-frequency pressure noise of weakly compressible SPH.

mod fourtakas2019;
mod molteni_colagrossi2009;

pub use fourtakas2019::{Fourtakas2019, HydrostaticReference};
pub use molteni_colagrossi2009::MolteniColagrossi2009;

use crate::Pair;
use sph_core::Real;

/// A density diffusion model.
pub trait DensityDiffusion<const D: usize>: Copy + Send + Sync + std::fmt::Debug + 'static {
    /// Name as used in case files.
    const NAME: &'static str;
    /// Whether the model adds anything (lets the hot loop skip the term entirely).
    const ACTIVE: bool = true;
    /// Contribution of fluid neighbour j to d rho_i / dt, kg/m^3/s.
    fn rate(&self, pair: &Pair<D>) -> Real;
    /// Whether [`Self::rate`] of this instance is straight-line arithmetic, with no call to a
    /// function the compiler cannot inline (such as `ln_1p`) on any path: then the gather's
    /// pair loop is vectorised, and otherwise it runs a scalar copy of the same loop.
    fn straight_line(&self) -> bool {
        true
    }
    /// [`Self::rate`] for an instance whose [`Self::straight_line`] is true (the gather calls
    /// it only then), written with no branch to a call, so the compiler can vectorise it.
    #[inline(always)]
    fn rate_straight(&self, pair: &Pair<D>) -> Real {
        self.rate(pair)
    }
}

/// No density diffusion.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoDiffusion;

impl<const D: usize> DensityDiffusion<D> for NoDiffusion {
    const NAME: &'static str = "none";
    const ACTIVE: bool = false;
    #[inline(always)]
    fn rate(&self, _pair: &Pair<D>) -> Real {
        0.0
    }
}
