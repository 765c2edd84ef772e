//! Helpers shared by the integration tests: Gauss-Legendre quadrature of the kernel over its
//! support.

use std::f64::consts::PI;

use sph_core::Real;
use sph_kernels::Kernel;

/// Legendre polynomial P_n(x) and its derivative, by the three-term recurrence.
fn legendre(n: usize, x: Real) -> (Real, Real) {
    let (mut p_prev, mut p) = (1.0, x);
    for k in 2..=n {
        let k = k as Real;
        (p_prev, p) = (p, ((2.0 * k - 1.0) * x * p - (k - 1.0) * p_prev) / k);
    }
    let dp = n as Real * (x * p - p_prev) / (x * x - 1.0);
    (p, dp)
}

/// Nodes and weights of the n-point Gauss-Legendre rule on [-1, 1] (exact for degree 2n - 1).
pub fn gauss_legendre(n: usize) -> Vec<(Real, Real)> {
    (0..n)
        .map(|i| {
            // Tricomi's initial guess, then Newton.
            let mut x = (PI * (i as Real + 0.75) / (n as Real + 0.5)).cos();
            for _ in 0..100 {
                let (p, dp) = legendre(n, x);
                let dx = p / dp;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            let (_, dp) = legendre(n, x);
            (x, 2.0 / ((1.0 - x * x) * dp * dp))
        })
        .collect()
}

/// Integral of W over its support in `D` dimensions, as the radial integral of
/// W(r) * 2 pi r (2D) or W(r) * 4 pi r^2 (3D) over [0, kappa h].
///
/// The interval is split at every integer q (which contains every knot of the three kernels),
/// each unit of q into 4 panels, each panel integrated with 8-point Gauss-Legendre. Every panel
/// then holds a polynomial of degree <= 7, for which the rule is exact, so the result is exact
/// to round-off for the piecewise-polynomial kernels of the crate.
pub fn radial_integral<K: Kernel<D>, const D: usize>(kernel: &K, h: Real) -> Real {
    const PANELS_PER_UNIT: usize = 4;
    let rule = gauss_legendre(8);
    let sphere = match D {
        2 => 2.0 * PI,
        3 => 4.0 * PI,
        _ => unreachable!("D = 2 or 3"),
    };
    let panels = K::SUPPORT.ceil() as usize * PANELS_PER_UNIT;
    let width = h / PANELS_PER_UNIT as Real;
    let mut total = 0.0;
    for panel in 0..panels {
        let a = panel as Real * width;
        let b = (a + width).min(K::SUPPORT * h);
        let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
        total += rule
            .iter()
            .map(|&(x, w)| {
                let r = mid + half * x;
                w * half * kernel.value(r, h) * sphere * r.powi(D as i32 - 1)
            })
            .sum::<Real>();
    }
    total
}

/// |integral of W over its support - 1|.
pub fn normalisation_error<K: Kernel<D>, const D: usize>(kernel: &K, h: Real) -> Real {
    (radial_integral::<K, D>(kernel, h) - 1.0).abs()
}
