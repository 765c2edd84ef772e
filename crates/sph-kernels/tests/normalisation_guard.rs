//! The normalisation check must catch a wrong constant: a cubic spline whose sigma_d is 1 %
//! too large has to fail it clearly, while the real one passes.

mod common;

use common::normalisation_error;
use sph_core::Real;
use sph_kernels::{CubicSpline, Kernel};

/// A cubic spline with its normalisation constant deliberately scaled by 1.01.
#[derive(Debug, Clone, Copy)]
struct MisnormalisedCubic;

impl<const D: usize> Kernel<D> for MisnormalisedCubic {
    const SUPPORT: Real = <CubicSpline as Kernel<D>>::SUPPORT;
    const NAME: &'static str = "misnormalised_cubic";

    fn value(&self, r: Real, h: Real) -> Real {
        1.01 * Kernel::<D>::value(&CubicSpline, r, h)
    }

    fn derivative(&self, r: Real, h: Real) -> Real {
        1.01 * Kernel::<D>::derivative(&CubicSpline, r, h)
    }
}

fn check_guard<const D: usize>()
where
    MisnormalisedCubic: Kernel<D>,
    CubicSpline: Kernel<D>,
{
    for h in [1e-3, 0.05, 1.0, 7.5] {
        let wrong = normalisation_error::<_, D>(&MisnormalisedCubic, h);
        let right = normalisation_error::<_, D>(&CubicSpline, h);
        eprintln!("{D}D h = {h}: misnormalised error {wrong:.3e}, real cubic error {right:.3e}");
        assert!(wrong > 1e-3, "{D}D h = {h}: the quadrature missed a 1 % error ({wrong:e})");
        assert!((wrong - 0.01).abs() < 1e-9, "{D}D h = {h}: expected an error of 0.01, got {wrong:e}");
        assert!(right < 1e-6, "{D}D h = {h}: the real cubic fails the check ({right:e})");
    }
}

#[test]
fn misnormalised_kernel_fails_the_check_2d() {
    check_guard::<2>();
}

#[test]
fn misnormalised_kernel_fails_the_check_3d() {
    check_guard::<3>();
}

#[test]
fn gauss_legendre_rule_is_exact_to_degree_15() {
    let rule = common::gauss_legendre(8);
    for degree in 0..=15 {
        let quadrature: Real = rule.iter().map(|&(x, w)| w * x.powi(degree)).sum();
        let exact = if degree % 2 == 0 { 2.0 / (degree as Real + 1.0) } else { 0.0 };
        assert!((quadrature - exact).abs() < 1e-14, "x^{degree}: {quadrature} vs {exact}");
    }
}
