//! Smoothing kernels W(r, h) for SPH in 2D and 3D.
//!
//! Convention: q = r/h and the support radius is `SUPPORT * h` (2h for the cubic spline and
//! Wendland C2, 3h for the quintic spline), as in PySPH and DualSPHysics. Kernels take `h` on
//! every call, because particle refinement makes `h` vary per particle; for a pair use
//! h_ij = (h_i + h_j)/2.
//!
//! W(r, h) = sigma_d h^-d f(q), dW/dr = sigma_d h^-(d+1) f'(q).
//!
//! Three kernels are provided, each a zero-sized type implementing [`Kernel<2>`] and
//! [`Kernel<3>`]: [`CubicSpline`], [`WendlandC2`] and [`QuinticSpline`]. Any other dimension is
//! rejected at compile time.
//!
//! ```
//! use sph_core::Vector;
//! use sph_kernels::{CubicSpline, Kernel, WendlandC2};
//!
//! let h = 0.012;
//! let r_ij = Vector::<2>::new(0.01, -0.005);
//! let w = Kernel::<2>::value(&WendlandC2, r_ij.norm(), h);
//! let grad_w = CubicSpline.gradient(&r_ij, h);
//! let (w3, factor3) = Kernel::<3>::value_and_gradient_factor(&WendlandC2, 0.01, h);
//! assert!(w > 0.0 && grad_w.dot(&r_ij) < 0.0 && w3 > 0.0 && factor3 < 0.0);
//! ```
//!
//! ```compile_fail
//! use sph_kernels::{CubicSpline, Kernel};
//!
//! // A four-dimensional cubic spline has no normalisation: this does not compile.
//! let w = Kernel::<4>::value(&CubicSpline, 0.5, 1.0);
//! ```
#![deny(missing_docs)]

mod cubic_spline;
mod quintic_spline;
mod wendland_c2;

pub use cubic_spline::CubicSpline;
pub use quintic_spline::QuinticSpline;
pub use wendland_c2::WendlandC2;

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

    /// (1/r) dW/dr from the inverse smoothing length `inv_h` = 1/h (1/m): the same value as
    /// [`Kernel::gradient_factor`], for hot loops that reuse 1/h over many pairs and so save a
    /// division per pair.
    #[inline]
    fn gradient_factor_inv(&self, r: Real, inv_h: Real) -> Real {
        self.gradient_factor(r, inv_h.recip())
    }

    /// `(W(r, h), (1/r) dW/dr)` in one call, for loops that need both (e.g. a density sum
    /// followed by a force); the kernels override it to share the common sub-expressions.
    #[inline]
    fn value_and_gradient_factor(&self, r: Real, h: Real) -> (Real, Real) {
        (self.value(r, h), self.gradient_factor(r, h))
    }

    /// grad_i W(r_ij, h) with r_ij = x_i - x_j; zero at r = 0.
    #[inline]
    fn gradient(&self, r_ij: &Vector<D>, h: Real) -> Vector<D> {
        // `gradient_factor` is finite at r = 0, so the product is the zero vector there.
        r_ij * self.gradient_factor(r_ij.norm(), h)
    }

    /// Support radius kappa h, m.
    #[inline]
    fn support_radius(&self, h: Real) -> Real {
        Self::SUPPORT * h
    }
}

/// The normalisation sigma_d of a kernel in dimension `d`, from its 2D and 3D values.
///
/// Panics for any other `d`; the kernels evaluate it in an inline `const` block, so using a
/// kernel with `D` other than 2 or 3 fails to compile.
const fn sigma_for(d: usize, sigma_2: Real, sigma_3: Real) -> Real {
    match d {
        2 => sigma_2,
        3 => sigma_3,
        _ => panic!("naval-sph kernels are defined for D = 2 and D = 3 only"),
    }
}
