//! Laminar viscosity of Morris, Fox & Zhu (1997, J. Comput. Phys. 136:214,
//! doi:10.1006/jcph.1997.5776):
//! a_i += m_j (mu_i + mu_j) (r_ij . grad_i W_ij) / (rho_i rho_j r^2) v_ij (no eta^2, see below),
//! with dynamic viscosity mu = rho nu.

use super::Viscosity;
use crate::Pair;
use sph_core::{Real, Vector};

/// Laminar viscosity with kinematic viscosity `nu`, m^2/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Morris1997 {
    /// Kinematic viscosity, m^2/s.
    pub nu: Real,
}

impl<const D: usize> Viscosity<D> for Morris1997 {
    const NAME: &'static str = "morris";

    #[inline(always)]
    fn acceleration(&self, p: &Pair<D>) -> Vector<D> {
        // (r . grad W) / r^2 = fw exactly: W'(r)/r stays finite as r -> 0 for the kernels
        // here, so the usual eta^2 = 0.01 h^2 regulariser is not needed. It would weaken the
        // viscosity by 1.5% on a lattice at h = 1.5 dp (a bias the Poiseuille test sees).
        let mu_sum = self.nu * (p.rho_i + p.rho_j);
        p.v_ij * (p.vol_j * mu_sum * p.fw / p.rho_i)
    }

    /// dt <= 0.125 h^2 / nu (Morris, Fox & Zhu 1997).
    fn time_step_limit(&self, h: Real) -> Real {
        0.125 * h * h / self.nu
    }

    fn equivalent_kinematic_viscosity(&self, _h: Real, _c0: Real) -> Real {
        self.nu
    }
}
