//! Linear (isothermal) equation of state, p = c0^2 (rho - rho0) (Morris, Fox & Zhu 1997,
//! J. Comput. Phys. 136:214, doi:10.1006/jcph.1997.5776).

use super::{tait::positive, EquationOfState};
use crate::{Real, Result};

/// Linear equation of state with constant sound speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearEos {
    rho0: Real,
    c0: Real,
}

impl LinearEos {
    /// A linear EOS with rest density `rho0` (kg/m^3) and sound speed `c0` (m/s).
    pub fn new(rho0: Real, c0: Real) -> Result<Self> {
        positive("rho0", rho0)?;
        positive("c0", c0)?;
        Ok(Self { rho0, c0 })
    }
}

impl EquationOfState for LinearEos {
    #[inline]
    fn pressure(&self, rho: Real) -> Real {
        self.c0 * self.c0 * (rho - self.rho0)
    }

    #[inline]
    fn density(&self, p: Real) -> Real {
        self.rho0 + p / (self.c0 * self.c0)
    }

    #[inline]
    fn sound_speed(&self, _rho: Real) -> Real {
        self.c0
    }

    fn reference_density(&self) -> Real {
        self.rho0
    }

    fn reference_sound_speed(&self) -> Real {
        self.c0
    }
}
