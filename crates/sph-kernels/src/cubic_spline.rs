//! The cubic B-spline kernel (M4).

use std::f64::consts::PI;

use sph_core::Real;

use crate::{sigma_for, Kernel};

/// sigma_2 = 10 / (7 pi).
const SIGMA_2: Real = 10.0 / (7.0 * PI);
/// sigma_3 = 1 / pi.
const SIGMA_3: Real = 1.0 / PI;

/// The cubic B-spline kernel M4 of Monaghan & Lattanzio (1985), support 2h.
///
/// ```text
///        | 1 - 3/2 q^2 + 3/4 q^3    0 <= q < 1
/// f(q) = | 1/4 (2 - q)^3            1 <= q < 2
///        | 0                        2 <= q
/// ```
///
/// W = sigma_d h^-d f(q) with sigma_2 = 10/(7 pi) and sigma_3 = 1/pi, so W(0) = sigma_d / h^d.
/// The kernel is C2, with knots at q = 1 and q = 2. (1/r) dW/dr tends to -3 sigma_d h^-(d+2) at
/// r = 0, which [`Kernel::gradient_factor`] returns there.
///
/// Reference: J. J. Monaghan and J. C. Lattanzio, "A refined particle method for astrophysical
/// problems", Astronomy and Astrophysics 149 (1985) 135-143 (bibcode 1985A&A...149..135M; the
/// article has no DOI). See also J. J. Monaghan, "Smoothed particle hydrodynamics", Annu. Rev.
/// Astron. Astrophys. 30 (1992) 543-574, doi:10.1146/annurev.aa.30.090192.002551.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct CubicSpline;

impl CubicSpline {
    /// The normalisation sigma_d in dimension `d` (2 or 3; anything else panics, which is a
    /// compile error where it is evaluated in a `const` context, as the kernel does).
    pub const fn sigma(d: usize) -> Real {
        sigma_for(d, SIGMA_2, SIGMA_3)
    }
}

impl<const D: usize> Kernel<D> for CubicSpline {
    const SUPPORT: Real = 2.0;
    const NAME: &'static str = "cubic_spline";

    #[inline]
    fn value(&self, r: Real, h: Real) -> Real {
        let sigma = const { Self::sigma(D) };
        let inv_h = h.recip();
        let q = r * inv_h;
        let f = if q < 1.0 {
            1.0 + q * q * (0.75 * q - 1.5)
        } else if q < 2.0 {
            let t = 2.0 - q;
            0.25 * t * t * t
        } else {
            return 0.0;
        };
        sigma * inv_h.powi(D as i32) * f
    }

    #[inline]
    fn derivative(&self, r: Real, h: Real) -> Real {
        let sigma = const { Self::sigma(D) };
        let inv_h = h.recip();
        let q = r * inv_h;
        let df = if q < 1.0 {
            q * (2.25 * q - 3.0)
        } else if q < 2.0 {
            let t = 2.0 - q;
            -0.75 * t * t
        } else {
            return 0.0;
        };
        sigma * inv_h.powi(D as i32 + 1) * df
    }

    #[inline]
    fn gradient_factor(&self, r: Real, h: Real) -> Real {
        <Self as Kernel<D>>::gradient_factor_inv(self, r, h.recip())
    }

    #[inline]
    fn gradient_factor_inv(&self, r: Real, inv_h: Real) -> Real {
        let sigma = const { Self::sigma(D) };
        let q = r * inv_h;
        // f'(q) / q; on the inner piece the division cancels exactly. Both pieces are
        // evaluated and blended by a 0/1 weight instead of branching on q < 1, which is
        // unpredictable in a pair loop (a select is turned back into a branch around the
        // division by the compiler). The outer piece is clamped to zero at q >= 2 (the
        // trait's zero outside the support, without a third branch) and divides by max(q, 1)
        // so it is finite where it is weighted by zero; the inner piece is never zero, so the
        // blend returns each piece exactly.
        let t = (2.0 - q).max(0.0);
        let outer = -0.75 * t * t / q.max(1.0);
        let inner = 2.25 * q - 3.0;
        let a = if q < 1.0 { 1.0 } else { 0.0 };
        let df_over_q = inner * a + outer * (1.0 - a);
        sigma * inv_h.powi(D as i32 + 2) * df_over_q
    }

    #[inline]
    fn value_and_gradient_factor(&self, r: Real, h: Real) -> (Real, Real) {
        let sigma = const { Self::sigma(D) };
        let inv_h = h.recip();
        let q = r * inv_h;
        let (f, df_over_q) = if q < 1.0 {
            (1.0 + q * q * (0.75 * q - 1.5), 2.25 * q - 3.0)
        } else if q < 2.0 {
            let t = 2.0 - q;
            let t2 = t * t;
            (0.25 * t2 * t, -0.75 * t2 / q)
        } else {
            return (0.0, 0.0);
        };
        let w0 = sigma * inv_h.powi(D as i32);
        (w0 * f, w0 * inv_h * inv_h * df_over_q)
    }
}
