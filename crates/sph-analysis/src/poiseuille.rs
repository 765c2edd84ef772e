//! Start-up plane Poiseuille flow (Morris, Fox & Zhu 1997) and the velocity error of a
//! periodic channel against it.

use sph_core::{ParticleKind, ParticleSet, Real};

/// Start-up plane Poiseuille flow between plates at y = 0 and y = L driven by the body force
/// F from rest (Morris, Fox & Zhu 1997, eq. 21): u(y, t) = F/(2 nu) y (L - y) - sum_n
/// 4 F L^2 / (nu pi^3 (2n+1)^3) sin((2n+1) pi y / L) exp(-(2n+1)^2 pi^2 nu t / L^2), m/s.
pub fn poiseuille_velocity(y: Real, t: Real, width: Real, nu: Real, force: Real) -> Real {
    let pi = std::f64::consts::PI;
    let mut u = force / (2.0 * nu) * y * (width - y);
    for n in 0..400 {
        let k = (2 * n + 1) as Real;
        let term = 4.0 * force * width * width / (nu * pi.powi(3) * k.powi(3))
            * (k * pi * y / width).sin()
            * (-(k * k) * pi * pi * nu * t / (width * width)).exp();
        u -= term;
        if term.abs() < 1e-16 * u.abs().max(1e-300) && n > 3 {
            break;
        }
    }
    u
}

/// Relative L2 error of the velocity profile of a periodic channel (walls at the tank's floor
/// and lid, normal to the last axis: y in 2D, z in 3D; flow along x) against
/// [`poiseuille_velocity`] at the solver's time: fluid particles are binned in layers of
/// height dp, and the mean u_x of each layer is compared with the exact value at the layer's
/// mean height.
///
/// The channel: walls at `y0` and `y1` along the last axis (m), body force `force` along x
/// (m/s^2), particle spacing `dp` (m), kinematic viscosity `nu` (m^2/s), time `time` (s).
pub fn poiseuille_error<const D: usize>(
    particles: &ParticleSet<D>,
    (y0, y1): (Real, Real),
    force: Real,
    dp: Real,
    nu: Real,
    time: Real,
) -> Real {
    let width = y1 - y0;
    let rows = (width / dp).round().max(1.0) as usize;
    let mut sums = vec![(0.0, 0.0, 0usize); rows];
    for i in 0..particles.len() {
        if particles.kinds()[i] != ParticleKind::Fluid {
            continue;
        }
        let y = particles.positions()[i][D - 1] - y0;
        let r = ((y / width * rows as Real).floor().max(0.0) as usize).min(rows - 1);
        sums[r].0 += y;
        sums[r].1 += particles.velocities()[i][0];
        sums[r].2 += 1;
    }
    let (mut num, mut den) = (0.0, 0.0);
    for (y, u, n) in sums {
        if n == 0 {
            continue;
        }
        let (y, u) = (y / n as Real, u / n as Real);
        let exact = poiseuille_velocity(y, time, width, nu, force);
        num += (u - exact) * (u - exact);
        den += exact * exact;
    }
    (num / den).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_tends_to_the_parabola_and_starts_at_rest() {
        let (l, nu, f) = (1e-3, 1e-6, 1e-4);
        let steady = poiseuille_velocity(0.5 * l, 100.0, l, nu, f);
        assert!((steady - 1.25e-5).abs() < 1e-15);
        // At t = 0 the series converges as 1/n^2: 400 terms leave about 1e-6 of u_max.
        assert!(poiseuille_velocity(0.3 * l, 0.0, l, nu, f).abs() < 1e-5 * 1.25e-5);
    }
}
