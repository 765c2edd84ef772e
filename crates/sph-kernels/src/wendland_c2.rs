//! The Wendland C2 kernel.

use std::f64::consts::PI;

use sph_core::Real;

use crate::{sigma_for, Kernel};

/// sigma_2 = 7 / (4 pi).
const SIGMA_2: Real = 7.0 / (4.0 * PI);
/// sigma_3 = 21 / (16 pi).
const SIGMA_3: Real = 21.0 / (16.0 * PI);

/// The Wendland C2 kernel (Wendland 1995, the function psi_{3,1} with its support scaled to 2h).
///
/// ```text
/// f(q) = (1 - q/2)^4 (1 + 2q)    0 <= q < 2
/// f(q) = 0                       2 <= q
/// ```
///
/// W = sigma_d h^-d f(q) with sigma_2 = 7/(4 pi) and sigma_3 = 21/(16 pi), so
/// W(0) = sigma_d / h^d. f'(q) = -5 q (1 - q/2)^3, so (1/r) dW/dr = -5 sigma_d h^-(d+2) (1 - q/2)^3
/// needs no division by r and tends to -5 sigma_d h^-(d+2) at r = 0. Positive definite in up to
/// three dimensions, hence free of the pairing instability (Dehnen & Aly 2012).
///
/// References: H. Wendland, "Piecewise polynomial, positive definite and compactly supported
/// radial functions of minimal degree", Adv. Comput. Math. 4 (1995) 389-396,
/// doi:10.1007/BF02123482; W. Dehnen and H. Aly, "Improving convergence in smoothed particle
/// hydrodynamics simulations without pairing instability", Mon. Not. R. Astron. Soc. 425 (2012)
/// 1068-1082, doi:10.1111/j.1365-2966.2012.21439.x.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct WendlandC2;

impl WendlandC2 {
    /// The normalisation sigma_d in dimension `d` (2 or 3; anything else panics, which is a
    /// compile error where it is evaluated in a `const` context, as the kernel does).
    pub const fn sigma(d: usize) -> Real {
        sigma_for(d, SIGMA_2, SIGMA_3)
    }
}

impl<const D: usize> Kernel<D> for WendlandC2 {
    const SUPPORT: Real = 2.0;
    const NAME: &'static str = "wendland_c2";

    #[inline]
    fn value(&self, r: Real, h: Real) -> Real {
        let sigma = const { Self::sigma(D) };
        let inv_h = h.recip();
        let q = r * inv_h;
        if q >= 2.0 {
            return 0.0;
        }
        let t = 1.0 - 0.5 * q;
        let t2 = t * t;
        sigma * inv_h.powi(D as i32) * t2 * t2 * (1.0 + 2.0 * q)
    }

    #[inline]
    fn derivative(&self, r: Real, h: Real) -> Real {
        let sigma = const { Self::sigma(D) };
        let inv_h = h.recip();
        let q = r * inv_h;
        if q >= 2.0 {
            return 0.0;
        }
        let t = 1.0 - 0.5 * q;
        sigma * inv_h.powi(D as i32 + 1) * (-5.0 * q * t * t * t)
    }

    #[inline]
    fn gradient_factor(&self, r: Real, h: Real) -> Real {
        <Self as Kernel<D>>::gradient_factor_inv(self, r, h.recip())
    }

    #[inline]
    fn gradient_factor_inv(&self, r: Real, inv_h: Real) -> Real {
        let sigma = const { Self::sigma(D) };
        let q = r * inv_h;
        if q >= 2.0 {
            return 0.0;
        }
        let t = 1.0 - 0.5 * q;
        sigma * inv_h.powi(D as i32 + 2) * (-5.0 * t * t * t)
    }

    #[inline]
    fn value_and_gradient_factor(&self, r: Real, h: Real) -> (Real, Real) {
        let sigma = const { Self::sigma(D) };
        let inv_h = h.recip();
        let q = r * inv_h;
        if q >= 2.0 {
            return (0.0, 0.0);
        }
        let t = 1.0 - 0.5 * q;
        let t3 = t * t * t;
        let w0 = sigma * inv_h.powi(D as i32);
        (w0 * t3 * t * (1.0 + 2.0 * q), w0 * inv_h * inv_h * (-5.0 * t3))
    }
}
