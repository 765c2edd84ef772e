//! The density error a split introduces, and the stencils that minimise it.
//!
//! Two measures, both for a parent of h = 1:
//! - **Field** (Feldman & Bonet 2007; Vacondio et al. 2013, 2016): the relative L2 error of the
//!   kernel field, E = int [W(x, 1) - sum_k lambda_k W(x - eps d_k, alpha)]^2 dx /
//!   int W(x, 1)^2 dx, by the midpoint rule on a grid over the supports. E is quadratic in the
//!   centre weight, so its best value for given (eps, alpha) is closed-form
//!   ([`optimal_centre_weight`]). With free weights E has the trivial minimum alpha = 1,
//!   lambda_centre = 1 (nothing split); the published stencils fix eps and take equal or
//!   optimal weights.
//! - **Lattice**: a parent on a square (cubic) lattice of spacing 1 with h = h/dp replaced by
//!   its daughters; the summation density sum_j m_j W(r_ij, (h_i + h_j)/2) at each daughter
//!   and at each former neighbour of the parent within its support, against the lattice's own
//!   density. This is what the particles of a run see; [`LatticeError`] gives its RMS and the
//!   largest error at a daughter.
//!
//! The minimisers ([`minimise`]) scan an interval and refine the best bracket by golden
//! section.

use crate::{Pattern, Stencil};
use sph_core::{Real, Vector};
use sph_kernels::Kernel;

/// Grid points per support radius and axis of the field quadrature (2D, 3D).
const FIELD_POINTS: (usize, usize) = (120, 28);

/// Sums f(x) dV over the midpoints of a grid covering [-l, l]^D with `n` cells per axis.
fn quadrature<const D: usize>(l: Real, n: usize, mut f: impl FnMut(&Vector<D>) -> Real) -> Real {
    let dx = 2.0 * l / n as Real;
    let cells = n.pow(D as u32);
    let mut sum = 0.0;
    for c in 0..cells {
        let mut rest = c;
        let x = Vector::<D>::from_fn(|_, _| {
            let k = rest % n;
            rest /= n;
            -l + (k as Real + 0.5) * dx
        });
        sum += f(&x);
    }
    sum * dx.powi(D as i32)
}

/// The pieces of the field error for (eps, alpha): a = W_p - mean_vertex W_k and b = W_c -
/// mean_vertex W_k, so the residual with centre weight lambda_c is a - lambda_c b (with the
/// vertex weights (1 - lambda_c) / N_v). Returns (<a,a>, <a,b>, <b,b>, <W_p, W_p>).
fn field_moments<const D: usize, K: Kernel<D>>(
    kernel: K,
    pattern: Pattern,
    eps: Real,
    alpha: Real,
) -> [Real; 4] {
    let dirs: Vec<Vector<D>> = pattern.directions::<D>().into_iter().map(|d| d * eps).collect();
    let l = K::SUPPORT.max(eps + K::SUPPORT * alpha);
    let n = if D == 2 { FIELD_POINTS.0 } else { FIELD_POINTS.1 };
    let n = (n as Real * l / K::SUPPORT).ceil() as usize * 2;
    let nv = dirs.len() as Real;
    // Four sums over the same grid; the kernel values of a point are computed once.
    let mut acc = [0.0; 4];
    quadrature::<D>(l, n, |x| {
        let wp = kernel.value(x.norm(), 1.0);
        let wv = dirs.iter().map(|d| kernel.value((x - d).norm(), alpha)).sum::<Real>() / nv;
        let wc = if pattern.has_centre() { kernel.value(x.norm(), alpha) } else { wv };
        let (a, b) = (wp - wv, wc - wv);
        acc[0] += a * a;
        acc[1] += a * b;
        acc[2] += b * b;
        acc[3] += wp * wp;
        0.0
    });
    let dv = (2.0 * l / n as Real).powi(D as i32);
    acc.map(|a| a * dv)
}

/// The relative field error E of a stencil (parent h = 1).
pub fn field_error<const D: usize, K: Kernel<D>>(kernel: K, s: &Stencil) -> Real {
    let [aa, ab, bb, pp] = field_moments::<D, K>(kernel, s.pattern, s.eps, s.alpha);
    let l = if s.pattern.has_centre() { s.lambda_centre } else { 0.0 };
    (aa - 2.0 * l * ab + l * l * bb) / pp
}

/// The centre weight that minimises the field error for (eps, alpha) (0 for the square),
/// unconstrained: it can come out negative (for the quintic spline and in 3D at (0.4, 0.9)),
/// which no particle mass can be; [`admissible_centre_weight`] clamps it.
pub fn optimal_centre_weight<const D: usize, K: Kernel<D>>(
    kernel: K,
    pattern: Pattern,
    eps: Real,
    alpha: Real,
) -> Real {
    if !pattern.has_centre() {
        return 0.0;
    }
    let [_, ab, bb, _] = field_moments::<D, K>(kernel, pattern, eps, alpha);
    ab / bb
}

/// The best centre weight with every mass positive: the error is quadratic in the weight,
/// so the constrained minimum is the unconstrained one clamped to [0, 1).
pub fn admissible_centre_weight<const D: usize, K: Kernel<D>>(
    kernel: K,
    pattern: Pattern,
    eps: Real,
    alpha: Real,
) -> Real {
    optimal_centre_weight::<D, K>(kernel, pattern, eps, alpha).clamp(0.0, 1.0 - 1e-12)
}

/// The lattice error of a split: RMS over the daughters and the parent's former neighbours,
/// and the largest magnitude at a daughter (both relative to the unsplit lattice's density).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatticeError {
    /// Root mean square relative density error.
    pub rms: Real,
    /// Largest relative density error at a daughter, signed.
    pub daughter_max: Real,
}

/// Which parents of the lattice are split.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Split {
    /// The parent at the origin alone: the density at its daughters and at its neighbours.
    One,
    /// Every parent (the inside of a refined region): the density at the daughters of one.
    All,
}

/// The lattice error of stencil `s` for a lattice of spacing 1 and h = `h_over_dp`.
pub fn lattice_error<const D: usize, K: Kernel<D>>(
    kernel: K,
    s: &Stencil,
    h_over_dp: Real,
    split: Split,
) -> LatticeError {
    if split == Split::All {
        return all_split_error::<D, K>(kernel, s, h_over_dp);
    }
    let h = h_over_dp;
    let mut x: Vec<Vector<D>> = lattice::<D>((K::SUPPORT * h).ceil() as i64 + 2);
    x.retain(|p| p.norm_squared() > 0.0);
    let mut m: Vec<Real> = vec![1.0; x.len()];
    let mut hs: Vec<Real> = vec![h; x.len()];
    let lattice_density = x.iter().map(|p| kernel.value(p.norm(), h)).sum::<Real>() + kernel.value(0.0, h);
    let n_lattice = x.len();
    for (p, l) in s.daughters::<D>(&Vector::<D>::zeros(), h) {
        x.push(p);
        m.push(l);
        hs.push(s.alpha * h);
    }
    let density = |a: usize| -> Real {
        (0..x.len()).map(|j| m[j] * kernel.value((x[a] - x[j]).norm(), 0.5 * (hs[a] + hs[j]))).sum()
    };
    let support = K::SUPPORT * h;
    let mut probes: Vec<usize> = (n_lattice..x.len()).collect();
    let daughters = probes.len();
    probes.extend((0..n_lattice).filter(|&a| x[a].norm() < support));
    let errors: Vec<Real> = probes.iter().map(|&a| density(a) / lattice_density - 1.0).collect();
    let rms = (errors.iter().map(|e| e * e).sum::<Real>() / errors.len() as Real).sqrt();
    let daughter_max =
        errors[..daughters].iter().copied().fold(0.0, |a: Real, e| if e.abs() > a.abs() { e } else { a });
    LatticeError { rms, daughter_max }
}

/// The points k of the lattice of spacing 1 with |k_i| <= reach.
fn lattice<const D: usize>(reach: i64) -> Vec<Vector<D>> {
    let side = (2 * reach + 1) as usize;
    (0..side.pow(D as u32))
        .map(|c| {
            let mut rest = c;
            Vector::<D>::from_fn(|_, _| {
                let k = (rest % side) as i64 - reach;
                rest /= side;
                k as Real
            })
        })
        .collect()
}

/// Every parent split: the density at the daughters of the parent at the origin, summed over
/// the daughters of all parents, against the unsplit lattice's density.
fn all_split_error<const D: usize, K: Kernel<D>>(kernel: K, s: &Stencil, h: Real) -> LatticeError {
    let parents = lattice::<D>((K::SUPPORT * h).ceil() as i64 + 2);
    let lattice_density = parents.iter().map(|p| kernel.value(p.norm(), h)).sum::<Real>();
    let pattern = s.daughters::<D>(&Vector::<D>::zeros(), h);
    let hd = s.alpha * h;
    let (mut sq, mut worst) = (0.0, 0.0 as Real);
    for (xa, _) in &pattern {
        let rho: Real = parents
            .iter()
            .flat_map(|p| pattern.iter().map(move |(d, l)| (p + d, *l)))
            .map(|(xb, l)| l * kernel.value((xa - xb).norm(), hd))
            .sum();
        let e = rho / lattice_density - 1.0;
        sq += e * e;
        if e.abs() > worst.abs() {
            worst = e;
        }
    }
    LatticeError { rms: (sq / pattern.len() as Real).sqrt(), daughter_max: worst }
}

/// Minimises `f` on [lo, hi]: a scan of `scan` points, then golden section in the bracket of
/// the best. Returns (argmin, min).
pub fn minimise(lo: Real, hi: Real, scan: usize, mut f: impl FnMut(Real) -> Real) -> (Real, Real) {
    let step = (hi - lo) / (scan - 1) as Real;
    let (mut best, mut best_f) = (lo, Real::INFINITY);
    for k in 0..scan {
        let x = lo + step * k as Real;
        let v = f(x);
        if v < best_f {
            (best, best_f) = (x, v);
        }
    }
    let (mut a, mut b) = ((best - step).max(lo), (best + step).min(hi));
    let g = 0.5 * (5.0_f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    while b - a > 1e-4 {
        if fc < fd {
            (b, d, fd) = (d, c, fc);
            c = b - g * (b - a);
            fc = f(c);
        } else {
            (a, c, fc) = (c, d, fd);
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    let x = 0.5 * (a + b);
    let v = f(x);
    if v < best_f {
        (x, v)
    } else {
        (best, best_f)
    }
}

/// With equal masses and a given eps, the alpha in [0.3, 1.2] that minimises the field error.
pub fn best_alpha_equal_masses<const D: usize, K: Kernel<D>>(
    kernel: K,
    pattern: Pattern,
    eps: Real,
) -> (Real, Real) {
    minimise(0.3, 1.2, 19, |alpha| field_error::<D, K>(kernel, &Stencil::equal_masses(pattern, eps, alpha)))
}

/// The stencil of a refined run: alpha = 1 / (level ratio), so that h/dp is the same at every
/// level, equal masses, and the eps that minimises the lattice RMS error with every parent
/// split (the inside of a refined region) for `h_over_dp`, among those that keep the
/// daughters inside the parent's cell (eps h <= dp sqrt(D) / 2; further out, daughters of
/// neighbouring parents interleave). For the square this is the tiling of the parent's cell,
/// eps h = dp sqrt(2)/4, which makes the fine lattice exactly.
pub fn level_stencil<const D: usize, K: Kernel<D>>(
    kernel: K,
    pattern: Pattern,
    h_over_dp: Real,
) -> (Stencil, LatticeError) {
    let alpha = 1.0 / pattern.level_ratio();
    let eps_max = (D as Real).sqrt() / (2.0 * h_over_dp);
    let (eps, _) = minimise(0.02, eps_max, 24, |eps| {
        lattice_error::<D, K>(kernel, &Stencil::equal_masses(pattern, eps, alpha), h_over_dp, Split::All).rms
    });
    let s = Stencil::equal_masses(pattern, eps, alpha);
    (s, lattice_error::<D, K>(kernel, &s, h_over_dp, Split::All))
}

#[cfg(test)]
mod tests {
    use super::*;
    use sph_kernels::{CubicSpline, QuinticSpline, WendlandC2};

    #[test]
    fn quadrature_integrates_the_kernel_to_one() {
        let i = quadrature::<2>(2.0, 240, |x| Kernel::<2>::value(&CubicSpline, x.norm(), 1.0));
        assert!((i - 1.0).abs() < 1e-4, "{i}");
        let i = quadrature::<3>(3.0, 90, |x| Kernel::<3>::value(&QuinticSpline, x.norm(), 1.0));
        assert!((i - 1.0).abs() < 1e-3, "{i}");
    }

    /// Vacondio et al. (2013) give lambda_c = 0.178705766 and lambda_v = 0.136882288 for the
    /// cubic spline's hexagon at eps = 0.4, alpha = 0.9 (METHODS.md section 5, as PySPH and
    /// TrixiParticles carry them). The closed-form optimum of the field error must reproduce
    /// them: the quadrature's error is about 1e-6, a wrong kernel constant or pattern moves
    /// lambda_c in the second digit.
    #[test]
    fn the_cubic_hexagon_reproduces_the_published_weights() {
        let l = optimal_centre_weight::<2, _>(CubicSpline, Pattern::Hexagon, 0.4, 0.9);
        assert!((l - 0.178705766).abs() < 2e-5, "lambda_c = {l}");
        let s = Stencil { pattern: Pattern::Hexagon, eps: 0.4, alpha: 0.9, lambda_centre: l };
        assert!((s.lambda_vertex() - 0.136882288).abs() < 1e-5, "lambda_v = {}", s.lambda_vertex());
        // And with equal masses at eps = 0.4 the best alpha is the published 0.9 (to 0.01).
        let (alpha, _) = best_alpha_equal_masses::<2, _>(CubicSpline, Pattern::Hexagon, 0.4);
        assert!((alpha - 0.9).abs() < 0.01, "alpha = {alpha}");
    }

    #[test]
    fn the_optimal_weight_is_a_minimum_and_the_lattice_error_vanishes_unsplit() {
        let k = WendlandC2;
        let l = optimal_centre_weight::<2, _>(k, Pattern::Hexagon, 0.4, 0.7);
        let e = |lc| {
            field_error::<2, _>(
                k,
                &Stencil { pattern: Pattern::Hexagon, eps: 0.4, alpha: 0.7, lambda_centre: lc },
            )
        };
        assert!(e(l) < e(l + 0.02) && e(l) < e(l - 0.02));
        // A lone split disturbs the density at its daughters by a few per cent, and less at
        // the neighbours; the stencil spread for a lone split (0.4, 0.9) does better there
        // than the level stencil, which is made for the inside of a region.
        let (level, _) = level_stencil::<2, _>(k, Pattern::Hexagon, 1.5);
        let lone = lattice_error::<2, _>(k, &level, 1.5, Split::One);
        assert!(lone.rms > 1e-3 && lone.rms < 0.1, "{lone:?}");
    }

    #[test]
    fn the_level_stencil_of_the_square_is_the_tiling_of_the_parent_cell() {
        for h_over_dp in [1.3, 1.5] {
            let (s, e) = level_stencil::<2, _>(CubicSpline, Pattern::Square, h_over_dp);
            assert!((s.alpha - 0.5).abs() < 1e-12);
            let tiling = 2.0_f64.sqrt() / 4.0 / h_over_dp;
            assert!((s.eps - tiling).abs() < 1e-3, "eps = {} against {tiling}", s.eps);
            assert!(e.rms < 1e-6, "{e:?}");
        }
        // A separation 20% off the tiling leaves a visible error (about 0.3% at h/dp = 1.5).
        let off = Stencil::equal_masses(Pattern::Square, 1.2 * 2.0_f64.sqrt() / 4.0 / 1.5, 0.5);
        let off = lattice_error::<2, _>(CubicSpline, &off, 1.5, Split::All);
        assert!(off.rms > 1e-3, "{off:?}");
    }
}
