//! Discrete moments of the kernels at an interior particle of a square (2D) or cubic (3D)
//! lattice of spacing dp, for h/dp in {1.0, 1.2, 1.3, 1.5}, with V_j = dp^D:
//!
//! - zeroth moment: sum_j V_j W_ij should be close to 1 (it is not exactly 1: a lattice sum is
//!   not the integral; the error depends on the kernel and on h/dp);
//! - sum_j V_j grad_i W_ij vanishes by the lattice's symmetry, so it must be zero to round-off;
//! - first moment of the gradient: sum_j V_j r_ji (x) grad_i W_ij, r_ji = x_j - x_i, should be
//!   close to the identity (the continuous integral is exactly the identity).
//!
//! Each test prints the measured errors (`cargo test -p sph-kernels -- --nocapture`) and
//! asserts them against a per-kernel tolerance set a bit above the worst value observed.

use sph_core::{Real, Vector};
use sph_kernels::{CubicSpline, Kernel, QuinticSpline, WendlandC2};

/// The ratios h/dp checked.
const H_OVER_DP: [Real; 4] = [1.0, 1.2, 1.3, 1.5];
/// Lattice spacing (m); the dimensionless errors do not depend on it.
const DP: Real = 0.013;
/// Bound on |sum_j V_j grad_i W_ij| relative to the largest single term.
const GRADIENT_SUM_TOL: Real = 1e-10;

/// Errors of the three lattice sums.
#[derive(Debug, Clone, Copy)]
struct LatticeErrors {
    /// |sum_j V_j W_ij - 1|.
    unity: Real,
    /// |sum_j V_j grad_i W_ij| / max_j |V_j grad_i W_ij|.
    gradient_sum: Real,
    /// max |(sum_j V_j r_ji (x) grad_i W_ij - I)_ab| over all entries.
    identity: Real,
}

/// Offsets n dp (n in Z^D) of every lattice node within `radius` of the origin, the origin
/// included.
fn lattice_offsets<const D: usize>(dp: Real, radius: Real) -> Vec<Vector<D>> {
    let m = (radius / dp).ceil() as i64;
    let side = (2 * m + 1) as usize;
    (0..side.pow(D as u32))
        .map(|mut index| {
            Vector::<D>::from_fn(|_, _| {
                let n = (index % side) as i64 - m;
                index /= side;
                n as Real * dp
            })
        })
        .filter(|x| x.norm() <= radius)
        .collect()
}

fn lattice_errors<K: Kernel<D> + Default, const D: usize>(h_over_dp: Real) -> LatticeErrors {
    let kernel = K::default();
    let h = h_over_dp * DP;
    let volume = DP.powi(D as i32);
    let mut unity = 0.0;
    let mut gradient_sum = Vector::<D>::zeros();
    let mut largest_term: Real = 0.0;
    let mut moment = [[0.0; D]; D];
    // x_i at the origin, x_j = x_i + r_ji.
    for r_ji in lattice_offsets::<D>(DP, kernel.support_radius(h)) {
        let r_ij = -r_ji;
        unity += volume * kernel.value(r_ij.norm(), h);
        let grad = kernel.gradient(&r_ij, h) * volume;
        largest_term = largest_term.max(grad.norm());
        gradient_sum += grad;
        for (a, row) in moment.iter_mut().enumerate() {
            for (b, entry) in row.iter_mut().enumerate() {
                *entry += r_ji[a] * grad[b];
            }
        }
    }
    let identity = moment
        .iter()
        .enumerate()
        .flat_map(|(a, row)| {
            row.iter().enumerate().map(move |(b, &m)| (m - if a == b { 1.0 } else { 0.0 }).abs())
        })
        .fold(0.0, Real::max);
    LatticeErrors { unity: (unity - 1.0).abs(), gradient_sum: gradient_sum.norm() / largest_term, identity }
}

/// Measures, prints and checks the lattice sums of one kernel in one dimension.
fn check<K: Kernel<D> + Default, const D: usize>(unity_tol: Real, identity_tol: Real) {
    for ratio in H_OVER_DP {
        let e = lattice_errors::<K, D>(ratio);
        eprintln!(
            "{:>14} {D}D h/dp = {ratio:.1}: |sum V W - 1| = {:.3e}, |sum V grad W| / max term = {:.1e}, \
             max |sum V r_ji (x) grad W - I| = {:.3e}",
            K::NAME,
            e.unity,
            e.gradient_sum,
            e.identity
        );
        assert!(e.unity <= unity_tol, "{} {D}D h/dp = {ratio}: |sum V W - 1| = {:e}", K::NAME, e.unity);
        assert!(
            e.gradient_sum <= GRADIENT_SUM_TOL,
            "{} {D}D h/dp = {ratio}: |sum V grad W| = {:e} of the largest term",
            K::NAME,
            e.gradient_sum
        );
        assert!(e.identity <= identity_tol, "{} {D}D h/dp = {ratio}: moment error {:e}", K::NAME, e.identity);
    }
}

// Tolerances, a bit above the worst error measured over h/dp in {1.0, 1.2, 1.3, 1.5} (the
// measured values are in the comments, as "h/dp: zeroth moment, gradient moment").
//
// The zeroth moment is not worst for the cubic spline at h/dp = 1.0: the Wendland C2 kernel is
// the least accurate at every ratio (3.8e-2 in 2D at h/dp = 1.0; it needs h/dp of 2 or more to
// reach 1e-3), and the cubic spline's worst zeroth moment is at h/dp = 1.5 in 2D and 1.3 in 3D.
// The quintic spline, with its wider support (3h), is the most accurate by an order of magnitude.

#[test]
fn cubic_spline_2d() {
    // 1.0: 8.6e-4, 1.3e-2; 1.2: 2.4e-4, 9.2e-3; 1.3: 5.3e-5, 1.05e-2; 1.5: 3.4e-3, 6.7e-3.
    check::<CubicSpline, 2>(4e-3, 1.5e-2);
}

#[test]
fn cubic_spline_3d() {
    // 1.0: 2.8e-5, 2.0e-2; 1.2: 8.1e-4, 1.8e-2; 1.3: 2.7e-3, 6.5e-3; 1.5: 1.8e-3, 1.0e-2.
    check::<CubicSpline, 3>(3e-3, 2.2e-2);
}

#[test]
fn wendland_c2_2d() {
    // 1.0: 3.8e-2, 2.4e-2; 1.2: 1.8e-2, 3.6e-2; 1.3: 1.05e-2, 2.6e-2; 1.5: 5.1e-3, 2.6e-3.
    check::<WendlandC2, 2>(4e-2, 4e-2);
}

#[test]
fn wendland_c2_3d() {
    // 1.0: 3.4e-2, 1.8e-2; 1.2: 1.7e-2, 1.5e-2; 1.3: 9.5e-3, 2.1e-2; 1.5: 3.1e-3, 6.2e-4.
    check::<WendlandC2, 3>(3.6e-2, 2.3e-2);
}

#[test]
fn quintic_spline_2d() {
    // 1.0: 6.3e-5, 8.0e-4; 1.2: 5.6e-5, 6.2e-4; 1.3: 4.5e-5, 6.1e-4; 1.5: 1.6e-4, 1.6e-4.
    check::<QuinticSpline, 2>(2e-4, 9e-4);
}

#[test]
fn quintic_spline_3d() {
    // 1.0: 2.0e-5, 1.0e-3; 1.2: 6.3e-6, 9.3e-4; 1.3: 1.2e-4, 1.7e-4; 1.5: 7.7e-5, 4.1e-4.
    check::<QuinticSpline, 3>(1.5e-4, 1.2e-3);
}
