//! Tait equation of state (Batchelor 1967; Monaghan 1994, J. Comput. Phys. 110:399,
//! doi:10.1006/jcph.1994.1034).
//!
//! p = B [(rho/rho0)^gamma - 1],  B = c0^2 rho0 / gamma,  c = c0 (rho/rho0)^((gamma-1)/2).

use super::EquationOfState;
use crate::{CoreError, Real, Result};

/// Tait equation of state; gamma = 7 for water.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tait {
    rho0: Real,
    c0: Real,
    gamma: Real,
    b: Real,
    /// Exponent stored as an integer when gamma is one (faster `powi`).
    gamma_int: Option<i32>,
    /// (gamma - 1)/2 as an integer when it is one (gamma = 7 gives 3).
    sound_exp_int: Option<i32>,
}

impl Tait {
    /// A Tait EOS with rest density `rho0` (kg/m^3), sound speed `c0` (m/s) and exponent
    /// `gamma` (dimensionless, > 0).
    pub fn new(rho0: Real, c0: Real, gamma: Real) -> Result<Self> {
        positive("rho0", rho0)?;
        positive("c0", c0)?;
        positive("gamma", gamma)?;
        let gamma_int = (gamma.fract() == 0.0 && gamma <= 16.0).then_some(gamma as i32);
        let e = 0.5 * (gamma - 1.0);
        let sound_exp_int = (e.fract() == 0.0 && e.abs() <= 16.0).then_some(e as i32);
        Ok(Self { rho0, c0, gamma, b: c0 * c0 * rho0 / gamma, gamma_int, sound_exp_int })
    }

    /// The pressure scale B = c0^2 rho0 / gamma, Pa.
    pub fn b(&self) -> Real {
        self.b
    }

    /// The exponent gamma.
    pub fn gamma(&self) -> Real {
        self.gamma
    }

    #[inline]
    fn ratio_pow_gamma(&self, ratio: Real) -> Real {
        match self.gamma_int {
            Some(g) => ratio.powi(g),
            None => ratio.powf(self.gamma),
        }
    }
}

pub(super) fn positive(field: &'static str, v: Real) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(CoreError::invalid(field, v, "a finite number > 0"))
    }
}

impl EquationOfState for Tait {
    #[inline]
    fn pressure(&self, rho: Real) -> Real {
        self.b * (self.ratio_pow_gamma(rho / self.rho0) - 1.0)
    }

    /// Defined for p > -B (NaN below, where the fluid would need negative density).
    #[inline]
    fn density(&self, p: Real) -> Real {
        self.rho0 * (1.0 + p / self.b).powf(1.0 / self.gamma)
    }

    #[inline]
    fn sound_speed(&self, rho: Real) -> Real {
        let ratio = rho / self.rho0;
        match self.sound_exp_int {
            Some(e) => self.c0 * ratio.powi(e),
            None => self.c0 * ratio.powf(0.5 * (self.gamma - 1.0)),
        }
    }

    fn reference_density(&self) -> Real {
        self.rho0
    }

    fn reference_sound_speed(&self) -> Real {
        self.c0
    }
}
