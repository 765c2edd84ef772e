//! Loads on bodies as engineers quote them: coefficients, and the lift net of buoyancy.

use sph_core::{Real, State};

/// The factor 1 / (rho0 U^2 L / 2) that turns a force per unit span (N/m) into its
/// coefficient, for rest density `rho0` (kg/m^3), reference speed `speed` (m/s) and reference
/// length `length` (m).
pub fn coefficient_scale(rho0: Real, speed: Real, length: Real) -> Real {
    2.0 / (rho0 * speed * speed * length)
}

/// The buoyancy of a 2D body of cross-section `area` (m^2) in fluid of density `rho0`
/// (kg/m^3) under gravity `g` (m/s^2): rho0 g A, N/m, upwards.
pub fn buoyancy(rho0: Real, g: Real, area: Real) -> Real {
    rho0 * g * area
}

/// Time-weighted means of a load sampled step by step: add (value, dt) pairs, read the mean.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeMean<const N: usize> {
    sum: [Real; N],
    span: Real,
}

impl<const N: usize> Default for TimeMean<N> {
    fn default() -> Self {
        Self { sum: [0.0; N], span: 0.0 }
    }
}

impl<const N: usize> TimeMean<N> {
    /// Adds `value` held over `dt` (s).
    pub fn add(&mut self, value: [Real; N], dt: Real) {
        for (s, v) in self.sum.iter_mut().zip(value) {
            *s += v * dt;
        }
        self.span += dt;
    }

    /// The time covered, s.
    pub fn span(&self) -> Real {
        self.span
    }

    /// The mean over the time covered; `None` before any time.
    pub fn mean(&self) -> Option<[Real; N]> {
        (self.span > 0.0).then(|| self.sum.map(|s| s / self.span))
    }

    /// Writes the sums and the span under `key` (a checkpoint).
    pub fn save_state(&self, key: &str, s: &mut State) {
        let mut v = self.sum.to_vec();
        v.push(self.span);
        s.put_reals(key, &v);
    }

    /// Reads back what [`TimeMean::save_state`] wrote.
    pub fn restore_state(key: &str, s: &State) -> sph_core::Result<Self> {
        let v = s.reals_n(key, N + 1)?;
        let mut sum = [0.0; N];
        sum.copy_from_slice(&v[..N]);
        Ok(Self { sum, span: v[N] })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coefficients_and_means() {
        // A 1 N/m drag on a 0.1 m body in water at 1 m/s: C = 1 / (0.5 * 1000 * 1 * 0.1).
        assert!((coefficient_scale(1000.0, 1.0, 0.1) - 0.02).abs() < 1e-15);
        assert!((buoyancy(1000.0, 9.81, 0.01) - 98.1).abs() < 1e-12);
        let mut m = TimeMean::<2>::default();
        assert_eq!(m.mean(), None);
        m.add([1.0, 2.0], 0.1);
        m.add([3.0, 2.0], 0.3);
        let [a, b] = m.mean().unwrap();
        assert!((a - 2.5).abs() < 1e-12 && (b - 2.0).abs() < 1e-12 && (m.span() - 0.4).abs() < 1e-15);
    }
}
