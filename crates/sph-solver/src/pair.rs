//! The data of one interacting pair, shared by the pairwise physics models.

use sph_core::{Real, Vector};

/// One particle pair (i, j) seen from particle i, with r_ij = x_i - x_j and v_ij = v_i - v_j.
/// The hot loop computes the shared sub-expressions once and hands them to every model.
#[derive(Debug, Clone, Copy)]
pub struct Pair<const D: usize> {
    /// x_i - x_j, m.
    pub r_ij: Vector<D>,
    /// |r_ij|^2, m^2.
    pub r2: Real,
    /// v_i - v_j, m/s.
    pub v_ij: Vector<D>,
    /// v_ij . r_ij, m^2/s.
    pub vr: Real,
    /// (1/r) dW/dr, so that grad_i W_ij = r_ij * fw, 1/m^(D+2).
    pub fw: Real,
    /// grad_i W_ij, 1/m^(D+1).
    pub grad_w: Vector<D>,
    /// Pair smoothing length h_ij = (h_i + h_j)/2, m.
    pub h: Real,
    /// 1 / (r^2 + eta^2) with eta^2 = 0.01 h^2, 1/m^2.
    pub inv_r2_eta2: Real,
    /// 1 / (rho_i + rho_j), m^3/kg.
    pub inv_rho_sum: Real,
    /// mu_ij = h v_ij . r_ij / (r^2 + eta^2) (signed; negative when approaching), m/s.
    pub mu: Real,
    /// Density of i, kg/m^3.
    pub rho_i: Real,
    /// Density of j, kg/m^3.
    pub rho_j: Real,
    /// Mass of j, kg.
    pub m_j: Real,
    /// Volume of j, m_j / rho_j, m^3 (2D: m^2).
    pub vol_j: Real,
    /// Sound speed at i, m/s.
    pub c_i: Real,
    /// Sound speed at j, m/s.
    pub c_j: Real,
    /// 1 / c_i, s/m.
    pub inv_c_i: Real,
    /// 1 / c_j, s/m.
    pub inv_c_j: Real,
}
