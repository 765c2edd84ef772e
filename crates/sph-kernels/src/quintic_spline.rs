//! The quintic B-spline kernel (M6).

use std::f64::consts::PI;

use sph_core::Real;

use crate::{sigma_for, Kernel};

/// sigma_2 = 7 / (478 pi).
const SIGMA_2: Real = 7.0 / (478.0 * PI);
/// sigma_3 = 1 / (120 pi).
const SIGMA_3: Real = 1.0 / (120.0 * PI);

/// The quintic B-spline kernel M6 as used by Morris (1996) and Morris, Fox & Zhu (1997),
/// support 3h.
///
/// ```text
/// f(q) = (3 - q)^5_+ - 6 (2 - q)^5_+ + 15 (1 - q)^5_+,    (x)_+ = max(x, 0)
/// ```
///
/// W = sigma_d h^-d f(q) with sigma_2 = 7/(478 pi) and sigma_3 = 1/(120 pi). The knots are at
/// q = 1, 2 and 3 and the kernel is C4. Note that f(0) = 66, so W(0) = 66 sigma_d / h^d. On the
/// inner piece f(q) = 66 - 60 q^2 + 30 q^4 - 10 q^5, so (1/r) dW/dr there needs no division by r
/// and tends to -120 sigma_d h^-(d+2) at r = 0.
///
/// The 3D constant 3/(359 pi), found in parts of the literature, is wrong for this form of the
/// kernel (it is about 0.3 % too large); 1/(120 pi) integrates to one exactly.
///
/// References: J. P. Morris, "Analysis of smoothed particle hydrodynamics with applications",
/// PhD thesis, Monash University (1996); J. P. Morris, P. J. Fox and Y. Zhu, "Modeling low
/// Reynolds number incompressible flows using SPH", J. Comput. Phys. 136 (1997) 214-226,
/// doi:10.1006/jcph.1997.5776.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct QuinticSpline;

impl QuinticSpline {
    /// The normalisation sigma_d in dimension `d` (2 or 3; anything else panics, which is a
    /// compile error where it is evaluated in a `const` context, as the kernel does).
    pub const fn sigma(d: usize) -> Real {
        sigma_for(d, SIGMA_2, SIGMA_3)
    }
}

/// x^4 and x^5.
#[inline(always)]
fn pow4_5(x: Real) -> (Real, Real) {
    let x2 = x * x;
    let x4 = x2 * x2;
    (x4, x4 * x)
}

/// (f(q), f'(q)) for q < 3; f'(q) is only needed divided by q on the inner piece, where
/// `df_over_q_inner` gives it without the division.
#[inline(always)]
fn shape(q: Real) -> (Real, Real) {
    if q < 1.0 {
        let q2 = q * q;
        (66.0 + q2 * (q2 * (30.0 - 10.0 * q) - 60.0), q * df_over_q_inner(q))
    } else if q < 2.0 {
        let (a4, a5) = pow4_5(3.0 - q);
        let (b4, b5) = pow4_5(2.0 - q);
        (a5 - 6.0 * b5, 30.0 * b4 - 5.0 * a4)
    } else {
        let (a4, a5) = pow4_5(3.0 - q);
        (a5, -5.0 * a4)
    }
}

/// f'(q) / q for q < 1: -120 + 120 q^2 - 50 q^3.
#[inline(always)]
fn df_over_q_inner(q: Real) -> Real {
    q * q * (120.0 - 50.0 * q) - 120.0
}

impl<const D: usize> Kernel<D> for QuinticSpline {
    const SUPPORT: Real = 3.0;
    const NAME: &'static str = "quintic_spline";

    #[inline]
    fn value(&self, r: Real, h: Real) -> Real {
        let sigma = const { Self::sigma(D) };
        let inv_h = h.recip();
        let q = r * inv_h;
        if q >= 3.0 {
            return 0.0;
        }
        sigma * inv_h.powi(D as i32) * shape(q).0
    }

    #[inline]
    fn derivative(&self, r: Real, h: Real) -> Real {
        let sigma = const { Self::sigma(D) };
        let inv_h = h.recip();
        let q = r * inv_h;
        if q >= 3.0 {
            return 0.0;
        }
        sigma * inv_h.powi(D as i32 + 1) * shape(q).1
    }

    #[inline]
    fn gradient_factor(&self, r: Real, h: Real) -> Real {
        <Self as Kernel<D>>::gradient_factor_inv(self, r, h.recip())
    }

    #[inline]
    fn gradient_factor_inv(&self, r: Real, inv_h: Real) -> Real {
        let sigma = const { Self::sigma(D) };
        let q = r * inv_h;
        let df_over_q = if q < 1.0 {
            df_over_q_inner(q)
        } else if q < 3.0 {
            shape(q).1 / q
        } else {
            return 0.0;
        };
        sigma * inv_h.powi(D as i32 + 2) * df_over_q
    }

    #[inline]
    fn value_and_gradient_factor(&self, r: Real, h: Real) -> (Real, Real) {
        let sigma = const { Self::sigma(D) };
        let inv_h = h.recip();
        let q = r * inv_h;
        if q >= 3.0 {
            return (0.0, 0.0);
        }
        let (f, df) = shape(q);
        let df_over_q = if q < 1.0 { df_over_q_inner(q) } else { df / q };
        let w0 = sigma * inv_h.powi(D as i32);
        (w0 * f, w0 * inv_h * inv_h * df_over_q)
    }
}
