//! Monaghan's artificial viscosity (Monaghan 1992, Annu. Rev. Astron. Astrophys. 30:543,
//! doi:10.1146/annurev.aa.30.090192.002551).
//!
//! Pi_ij = (-alpha c_ij mu_ij + beta mu_ij^2) / rho_ij when v_ij . r_ij < 0, else 0, with
//! mu_ij = h v_ij . r_ij / (r^2 + eta^2), eta^2 = 0.01 h^2, and bars for pair means.
//! The acceleration of i is -m_j Pi_ij grad_i W_ij.

use super::Viscosity;
use crate::Pair;
use sph_core::{Real, Vector};

/// Artificial viscosity with coefficients alpha (linear) and beta (quadratic), dimensionless.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Monaghan1992 {
    /// Linear coefficient alpha (DualSPHysics uses 0.01-0.1).
    pub alpha: Real,
    /// Quadratic coefficient beta (usually 0 for water).
    pub beta: Real,
}

impl<const D: usize> Viscosity<D> for Monaghan1992 {
    const NAME: &'static str = "artificial";

    #[inline(always)]
    fn acceleration(&self, p: &Pair<D>) -> Vector<D> {
        // Branch-free: mu is clamped to 0 for receding pairs, which zeroes Pi.
        let mu = p.mu.min(0.0);
        let c = 0.5 * (p.c_i + p.c_j);
        let pi = 2.0 * (-self.alpha * c * mu + self.beta * mu * mu) * p.inv_rho_sum;
        p.grad_w * (-p.m_j * pi)
    }

    /// nu = alpha h c0 / (2 (D + 2)) (Monaghan 2005, Rep. Prog. Phys. 68:1703).
    fn equivalent_kinematic_viscosity(&self, h: Real, c0: Real) -> Real {
        self.alpha * h * c0 / (2.0 * (D as Real + 2.0))
    }
}
