//! Equations of state of weakly compressible SPH: pressure from density and back.
//!
//! Each model lives in its own file, named after its source.

mod linear;
mod tait;

pub use linear::LinearEos;
pub use tait::Tait;

use crate::Real;

/// A barotropic equation of state p = p(rho).
///
/// Implementations must be strictly increasing in density, satisfy `pressure(rho0) = 0`, and
/// invert exactly (to round-off) on the range of densities they accept.
pub trait EquationOfState: Send + Sync + std::fmt::Debug {
    /// Pressure, Pa, at density `rho`, kg/m^3.
    fn pressure(&self, rho: Real) -> Real;
    /// Density, kg/m^3, at pressure `p`, Pa (the inverse of [`EquationOfState::pressure`]).
    fn density(&self, p: Real) -> Real;
    /// Speed of sound, m/s, at density `rho`, kg/m^3.
    fn sound_speed(&self, rho: Real) -> Real;
    /// Reference (rest) density rho0, kg/m^3.
    fn reference_density(&self) -> Real;
    /// Speed of sound at rest c0, m/s.
    fn reference_sound_speed(&self) -> Real;
}

/// The rule used to pick c0: ten times the largest expected flow speed keeps the Mach number
/// below 0.1 and density fluctuations near 1% (Monaghan 1994). Returns `factor * max_speed`.
pub fn sound_speed_for_mach(max_speed: Real, factor: Real) -> Real {
    factor * max_speed
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn models() -> Vec<Box<dyn EquationOfState>> {
        vec![
            Box::new(Tait::new(1000.0, 20.0, 7.0).unwrap()),
            Box::new(Tait::new(1025.0, 35.0, 7.0).unwrap()),
            Box::new(Tait::new(998.2, 12.0, 1.4).unwrap()),
            Box::new(LinearEos::new(1000.0, 20.0).unwrap()),
        ]
    }

    #[test]
    fn zero_pressure_at_rest_density() {
        for m in models() {
            assert_eq!(m.pressure(m.reference_density()), 0.0, "{m:?}");
        }
    }

    #[test]
    fn sound_speed_matches_formula() {
        let t = Tait::new(1000.0, 20.0, 7.0).unwrap();
        for rho in [950.0, 1000.0, 1030.0] {
            let expect = 20.0 * (rho / 1000.0_f64).powf(3.0);
            assert!((t.sound_speed(rho) - expect).abs() <= 1e-12 * expect);
            // c^2 = dp/drho, checked by a central difference.
            let d = 1e-4;
            let dpdr = (t.pressure(rho + d) - t.pressure(rho - d)) / (2.0 * d);
            assert!((t.sound_speed(rho).powi(2) - dpdr).abs() < 1e-6 * dpdr);
        }
        let l = LinearEos::new(1000.0, 20.0).unwrap();
        assert_eq!(l.sound_speed(1100.0), 20.0);
        assert_eq!(t.reference_sound_speed(), 20.0);
        // B = c0^2 rho0 / gamma.
        assert!((t.b() - 400.0 * 1000.0 / 7.0).abs() < 1e-9);
    }

    #[test]
    fn bad_parameters_are_refused() {
        assert!(Tait::new(0.0, 20.0, 7.0).is_err());
        assert!(Tait::new(1000.0, -1.0, 7.0).is_err());
        assert!(Tait::new(1000.0, 20.0, 0.0).is_err());
        assert!(Tait::new(f64::NAN, 20.0, 7.0).is_err());
        assert!(LinearEos::new(1000.0, 0.0).is_err());
        let e = Tait::new(1000.0, 20.0, -2.0).unwrap_err().to_string();
        assert!(e.contains("gamma") && e.contains("-2"), "{e}");
    }

    proptest! {
        #[test]
        fn pressure_strictly_increasing(a in 0.5f64..1.5, b in 0.5f64..1.5) {
            prop_assume!(a != b);
            for m in models() {
                let r0 = m.reference_density();
                let (lo, hi) = if a < b { (a, b) } else { (b, a) };
                prop_assert!(m.pressure(lo * r0) < m.pressure(hi * r0), "{:?}", m);
            }
        }

        #[test]
        fn density_inverts_pressure(s in 0.8f64..1.2) {
            for m in models() {
                let rho = s * m.reference_density();
                let back = m.density(m.pressure(rho));
                prop_assert!((back - rho).abs() <= 1e-12 * rho, "{:?}: {} -> {}", m, rho, back);
            }
        }
    }
}
