//! Smoothing kernels W(r, h) for SPH in 2D and 3D.
//!
//! Convention: q = r/h and the support radius is `SUPPORT * h` (2h for the cubic spline and
//! Wendland C2, 3h for the quintic spline), as in PySPH and DualSPHysics. Kernels take `h` on
//! every call, because particle refinement makes `h` vary per particle; for a pair use
//! h_ij = (h_i + h_j)/2.
//!
//! W(r, h) = sigma_d h^-d f(q), dW/dr = sigma_d h^-(d+1) f'(q).
#![deny(missing_docs)]

use sph_core::{Real, Vector};

/// A radially symmetric smoothing kernel in `D` dimensions.
///
/// Implementations are stateless and cheap to copy; hot loops are generic over `K: Kernel<D>`
/// so that the choice costs nothing at run time.
pub trait Kernel<const D: usize>: Copy + Send + Sync + std::fmt::Debug + 'static {
    /// Support radius in units of h (kappa): W = 0 for r >= kappa h.
    const SUPPORT: Real;
    /// Human-readable name, as used in case files.
    const NAME: &'static str;

    /// W(r, h), in 1/m^D, for distance `r` >= 0 (m) and smoothing length `h` > 0 (m).
    fn value(&self, r: Real, h: Real) -> Real;

    /// dW/dr at distance `r` (1/m^(D+1)); zero at r = 0 and for r >= kappa h.
    fn derivative(&self, r: Real, h: Real) -> Real;

    /// (1/r) dW/dr, finite at r = 0 (where it is the limit, or 0 for kernels with a cusp);
    /// the gradient is `r_ij * gradient_factor(r, h)`. This is what hot loops call.
    #[inline]
    fn gradient_factor(&self, r: Real, h: Real) -> Real {
        if r > 0.0 {
            self.derivative(r, h) / r
        } else {
            0.0
        }
    }

    /// grad_i W(r_ij, h) with r_ij = x_i - x_j; zero at r = 0.
    #[inline]
    fn gradient(&self, r_ij: &Vector<D>, h: Real) -> Vector<D> {
        let r = r_ij.norm();
        if r > 0.0 {
            r_ij * (self.derivative(r, h) / r)
        } else {
            Vector::<D>::zeros()
        }
    }

    /// Support radius kappa h, m.
    #[inline]
    fn support_radius(&self, h: Real) -> Real {
        Self::SUPPORT * h
    }
}
