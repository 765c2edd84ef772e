//! Laminar viscosity of Lo & Shao (2002, Appl. Ocean Res. 24:275,
//! doi:10.1016/S0141-1187(03)00002-6), as coded in DualSPHysics:
//! a_i += m_j 4 nu (r_ij . grad_i W_ij) / ((rho_i + rho_j) r^2) v_ij (no eta^2, see below).

use super::Viscosity;
use crate::Pair;
use sph_core::{Real, Vector};

/// Laminar viscosity with kinematic viscosity `nu`, m^2/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoShao2002 {
    /// Kinematic viscosity, m^2/s.
    pub nu: Real,
}

impl<const D: usize> Viscosity<D> for LoShao2002 {
    const NAME: &'static str = "lo_shao";

    #[inline(always)]
    fn acceleration(&self, p: &Pair<D>) -> Vector<D> {
        // (r_ij . grad_i W) / r^2 = fw exactly, finite as r -> 0: no eta^2 regulariser needed
        // (it would weaken the viscosity by 1.5% on a lattice at h = 1.5 dp).
        p.v_ij * (p.m_j * 4.0 * self.nu * p.fw * p.inv_rho_sum)
    }

    /// dt <= 0.125 h^2 / nu (Morris, Fox & Zhu 1997).
    fn time_step_limit(&self, h: Real) -> Real {
        0.125 * h * h / self.nu
    }

    fn equivalent_kinematic_viscosity(&self, _h: Real, _c0: Real) -> Real {
        self.nu
    }
}
