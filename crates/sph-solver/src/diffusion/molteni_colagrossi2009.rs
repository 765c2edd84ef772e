//! Density diffusion of Molteni & Colagrossi (2009, Comput. Phys. Commun. 180:861,
//! doi:10.1016/j.cpc.2008.12.004):
//! d rho_i/dt += delta h c0 sum_j 2 (rho_j - rho_i) (r_ji . grad_i W_ij) / (r^2 + eta^2) V_j.

use super::DensityDiffusion;
use crate::Pair;
use sph_core::Real;

/// Molteni & Colagrossi density diffusion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MolteniColagrossi2009 {
    /// Coefficient delta, dimensionless (0.1 is usual).
    pub delta: Real,
    /// Reference sound speed c0, m/s.
    pub c0: Real,
}

impl<const D: usize> DensityDiffusion<D> for MolteniColagrossi2009 {
    const NAME: &'static str = "molteni";

    #[inline(always)]
    fn rate(&self, p: &Pair<D>) -> Real {
        // r_ji . grad_i W = -fw r^2 >= 0.
        let rg = -p.fw * p.r2;
        self.delta * p.h * self.c0 * 2.0 * (p.rho_j - p.rho_i) * rg * p.inv_r2_eta2 * p.vol_j
    }
}
