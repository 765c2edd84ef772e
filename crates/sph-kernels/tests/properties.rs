//! Pointwise properties of every kernel in 2D and 3D: normalisation, sign, compact support,
//! continuity, monotonicity, scaling with h, gradient symmetry and consistency of the
//! derivative with the value.
//!
//! The checks are generic over the kernel and the dimension; the macro at the end instantiates
//! them for all six combinations.

mod common;

use common::normalisation_error;
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;
use sph_core::{Real, Vector};
use sph_kernels::{CubicSpline, Kernel, QuinticSpline, WendlandC2};

type Check = Result<(), TestCaseError>;

/// Smoothing lengths from 1e-3 to 10, log-uniform.
fn smoothing_length() -> impl Strategy<Value = Real> {
    (-3.0..1.0_f64).prop_map(|e| 10.0_f64.powf(e))
}

/// W(0, h) of the kernel, the natural scale of W; W(0) / h is the scale of dW/dr.
fn peak<K: Kernel<D> + Default, const D: usize>(h: Real) -> Real {
    K::default().value(0.0, h)
}

/// The knots checked for continuity: every integer q in (0, kappa] (for Wendland C2, q = 1 is
/// not a knot, and checking it costs nothing).
fn knots<K: Kernel<D>, const D: usize>() -> impl Iterator<Item = Real> {
    (1..=K::SUPPORT as usize).map(|k| k as Real)
}

fn check_normalisation<K: Kernel<D> + Default, const D: usize>(h: Real) -> Check {
    let error = normalisation_error::<K, D>(&K::default(), h);
    prop_assert!(error < 1e-6, "{} {D}D h = {h}: |integral - 1| = {error:e}", K::NAME);
    Ok(())
}

fn check_peak<K: Kernel<D> + Default, const D: usize>(h: Real, sigma: Real, f0: Real) -> Check {
    let expected = sigma * f0 / h.powi(D as i32);
    let w0 = K::default().value(0.0, h);
    prop_assert!((w0 - expected).abs() <= 1e-13 * expected, "W(0) = {w0:e}, expected {expected:e}");
    Ok(())
}

fn check_non_negative<K: Kernel<D> + Default, const D: usize>(h: Real, s: Real) -> Check {
    let r = s * K::SUPPORT * h;
    let w = K::default().value(r, h);
    prop_assert!(w >= 0.0, "W({r:e}, {h:e}) = {w:e} < 0");
    Ok(())
}

fn check_compact_support<K: Kernel<D> + Default, const D: usize>(h: Real, beyond: Real) -> Check {
    let kernel = K::default();
    let edge = K::SUPPORT * h;
    // Exactly at the edge q may round to just below kappa, leaving a value of order
    // (1e-16)^3 of the peak: allow that, but nothing more.
    let (w, dw) = (kernel.value(edge, h), kernel.derivative(edge, h));
    prop_assert!(w.abs() <= 1e-12 * peak::<K, D>(h), "W at the support edge = {w:e}");
    prop_assert!(dw.abs() <= 1e-12 * peak::<K, D>(h) / h, "dW/dr at the support edge = {dw:e}");
    let r = edge * (1.0 + 1e-12 + beyond);
    prop_assert_eq!(kernel.value(r, h), 0.0);
    prop_assert_eq!(kernel.derivative(r, h), 0.0);
    prop_assert_eq!(kernel.gradient_factor(r, h), 0.0);
    prop_assert_eq!(kernel.value_and_gradient_factor(r, h), (0.0, 0.0));
    Ok(())
}

fn check_continuity<K: Kernel<D> + Default, const D: usize>(h: Real) -> Check {
    let kernel = K::default();
    let (w_scale, dw_scale) = (peak::<K, D>(h), peak::<K, D>(h) / h);
    for q in knots::<K, D>() {
        let (left, right) = (q * h * (1.0 - 1e-10), q * h * (1.0 + 1e-10));
        let jump = (kernel.value(left, h) - kernel.value(right, h)).abs();
        prop_assert!(jump <= 1e-8 * w_scale, "{} {D}D: W jumps by {jump:e} at q = {q}", K::NAME);
        let jump = (kernel.derivative(left, h) - kernel.derivative(right, h)).abs();
        prop_assert!(jump <= 1e-8 * dw_scale, "{} {D}D: dW/dr jumps by {jump:e} at q = {q}", K::NAME);
    }
    Ok(())
}

fn check_monotone<K: Kernel<D> + Default, const D: usize>(h: Real, s1: Real, s2: Real) -> Check {
    let kernel = K::default();
    let (near, far) = (s1.min(s2) * K::SUPPORT * h, s1.max(s2) * K::SUPPORT * h);
    prop_assert!(kernel.derivative(near, h) <= 0.0, "dW/dr({near:e}) > 0");
    prop_assert!(kernel.gradient_factor(near, h) <= 0.0, "(1/r) dW/dr({near:e}) > 0");
    prop_assert!(kernel.value(near, h) >= kernel.value(far, h), "W({near:e}) < W({far:e})");
    Ok(())
}

fn check_origin<K: Kernel<D> + Default, const D: usize>(h: Real) -> Check {
    let kernel = K::default();
    prop_assert_eq!(kernel.gradient(&Vector::<D>::zeros(), h), Vector::<D>::zeros());
    prop_assert_eq!(kernel.derivative(0.0, h), 0.0);
    // (1/r) dW/dr is finite at 0 and is the limit of its values at small r.
    let at_zero = kernel.gradient_factor(0.0, h);
    let near_zero = kernel.gradient_factor(1e-9 * h, h);
    prop_assert!(at_zero.is_finite());
    prop_assert!((at_zero - near_zero).abs() <= 1e-7 * peak::<K, D>(h) / (h * h));
    Ok(())
}

fn check_scaling<K: Kernel<D> + Default, const D: usize>(h: Real, s: Real) -> Check {
    let kernel = K::default();
    let q = s * K::SUPPORT;
    let r = q * h;
    let w = kernel.value(r, h);
    let scaled = kernel.value(q, 1.0) / h.powi(D as i32);
    prop_assert!((w - scaled).abs() <= 1e-12 * peak::<K, D>(h), "W(r, h) = {w:e}, h^-d W(q, 1) = {scaled:e}");
    let dw = kernel.derivative(r, h);
    let scaled = kernel.derivative(q, 1.0) / h.powi(D as i32 + 1);
    prop_assert!((dw - scaled).abs() <= 1e-12 * peak::<K, D>(h) / h, "dW/dr = {dw:e}, scaled {scaled:e}");
    Ok(())
}

fn check_gradient<K: Kernel<D> + Default, const D: usize>(h: Real, unit: Vector<D>) -> Check {
    let kernel = K::default();
    let r_ij = unit * (K::SUPPORT * h);
    let r = r_ij.norm();
    let grad_i = kernel.gradient(&r_ij, h);
    let grad_j = kernel.gradient(&-r_ij, h);
    let scale = peak::<K, D>(h) / h;
    // Antisymmetry: grad_i W(x_i - x_j) = -grad_j W(x_j - x_i).
    prop_assert!((grad_i + grad_j).norm() <= 1e-14 * scale, "{grad_i:?} vs {grad_j:?}");
    // Parallel to r_ij, of length |dW/dr|, pointing from i towards j (W decreases outwards).
    if r > 0.0 {
        let along = grad_i.dot(&r_ij) / r;
        let across = (grad_i - r_ij * (along / r)).norm();
        prop_assert!(across <= 1e-12 * scale, "component across r_ij: {across:e}");
        prop_assert!(along <= 0.0);
        let dw = kernel.derivative(r, h);
        prop_assert!((along - dw).abs() <= 1e-12 * scale, "|grad W| = {along:e}, dW/dr = {dw:e}");
    }
    Ok(())
}

fn check_finite_difference<K: Kernel<D> + Default, const D: usize>(h: Real, s: Real) -> Check {
    let kernel = K::default();
    let r = s * K::SUPPORT * h;
    let step = (1e-6 * h).min(r);
    let fd = (kernel.value(r + step, h) - kernel.value(r - step, h)) / (2.0 * step);
    let dw = kernel.derivative(r, h);
    prop_assert!(
        (fd - dw).abs() <= 1e-7 * peak::<K, D>(h) / h,
        "{} {D}D r/h = {}: dW/dr = {dw:e}, central difference {fd:e}",
        K::NAME,
        r / h
    );
    Ok(())
}

fn check_fused<K: Kernel<D> + Default, const D: usize>(h: Real, s: Real) -> Check {
    let kernel = K::default();
    let r = s * K::SUPPORT * h;
    let factor = kernel.gradient_factor(r, h);
    let scale = peak::<K, D>(h) / (h * h);
    if r > 0.0 {
        let reference = kernel.derivative(r, h) / r;
        prop_assert!((factor - reference).abs() <= 1e-12 * scale, "{factor:e} vs dW/dr / r = {reference:e}");
    }
    let (w, g) = kernel.value_and_gradient_factor(r, h);
    prop_assert!((w - kernel.value(r, h)).abs() <= 1e-14 * peak::<K, D>(h));
    prop_assert!((g - factor).abs() <= 1e-14 * scale);
    Ok(())
}

macro_rules! kernel_properties {
    ($($name:ident: $kernel:ty, $d:literal, sigma = $sigma:expr, f0 = $f0:expr;)*) => {$(
        mod $name {
            use super::*;

            type K = $kernel;
            const D: usize = $d;

            /// A unit vector of dimension D scaled by a length in [0, 1.2]: the distance then
            /// covers the support and a little beyond.
            fn offset() -> impl Strategy<Value = Vector<D>> {
                (prop::array::uniform::<_, D>(-1.0..1.0_f64), 0.0..1.2_f64).prop_filter_map(
                    "direction too short",
                    |(v, length)| {
                        let v = Vector::<D>::from(v);
                        (v.norm() > 1e-3).then(|| v * (length / v.norm()))
                    },
                )
            }

            #[test]
            fn name_and_support() {
                assert!(!<K as Kernel<D>>::NAME.is_empty());
                assert_eq!(Kernel::<D>::support_radius(&K::default(), 0.5), 0.5 * <K as Kernel<D>>::SUPPORT);
            }

            proptest! {
                #[test]
                fn normalised(h in smoothing_length()) {
                    check_normalisation::<K, D>(h)?;
                }

                #[test]
                fn peak_value(h in smoothing_length()) {
                    check_peak::<K, D>(h, $sigma, $f0)?;
                }

                #[test]
                fn non_negative(h in smoothing_length(), s in 0.0..1.5_f64) {
                    check_non_negative::<K, D>(h, s)?;
                }

                #[test]
                fn compact_support(h in smoothing_length(), beyond in 0.0..2.0_f64) {
                    check_compact_support::<K, D>(h, beyond)?;
                }

                #[test]
                fn continuous_at_knots(h in smoothing_length()) {
                    check_continuity::<K, D>(h)?;
                }

                #[test]
                fn monotone(h in smoothing_length(), s1 in 1e-9..1.0_f64, s2 in 1e-9..1.0_f64) {
                    check_monotone::<K, D>(h, s1, s2)?;
                }

                #[test]
                fn zero_gradient_at_origin(h in smoothing_length()) {
                    check_origin::<K, D>(h)?;
                }

                #[test]
                fn scales_with_h(h in smoothing_length(), s in 0.0..1.2_f64) {
                    check_scaling::<K, D>(h, s)?;
                }

                #[test]
                fn gradient_antisymmetric_and_radial(h in smoothing_length(), unit in offset()) {
                    check_gradient::<K, D>(h, unit)?;
                }

                #[test]
                fn derivative_matches_finite_difference(h in smoothing_length(), s in 1e-6..1.1_f64) {
                    check_finite_difference::<K, D>(h, s)?;
                }

                #[test]
                fn fused_and_closed_forms_agree(h in smoothing_length(), s in 0.0..1.2_f64) {
                    check_fused::<K, D>(h, s)?;
                }
            }
        }
    )*};
}

use std::f64::consts::PI;

kernel_properties! {
    cubic_spline_2d: CubicSpline, 2, sigma = 10.0 / (7.0 * PI), f0 = 1.0;
    cubic_spline_3d: CubicSpline, 3, sigma = 1.0 / PI, f0 = 1.0;
    wendland_c2_2d: WendlandC2, 2, sigma = 7.0 / (4.0 * PI), f0 = 1.0;
    wendland_c2_3d: WendlandC2, 3, sigma = 21.0 / (16.0 * PI), f0 = 1.0;
    quintic_spline_2d: QuinticSpline, 2, sigma = 7.0 / (478.0 * PI), f0 = 66.0;
    quintic_spline_3d: QuinticSpline, 3, sigma = 1.0 / (120.0 * PI), f0 = 66.0;
}
