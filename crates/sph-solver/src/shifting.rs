//! Particle shifting: a small displacement of the fluid particles after each step, down the
//! gradient of the particle concentration, that keeps the distribution regular (no clumps,
//! no voids) where the flow stretches it, and split daughters from clumping.
//!
//! [`DeltaPlus2017`] is the shifting of delta-plus SPH (Sun, Colagrossi, Marrone & Zhang 2017,
//! JCP 326:150, after Lind et al. 2012):
//!
//!   dr_i = -A h_i U dt sum_j [1 + R (W_ij / W(dx_i))^n] grad_i W_ij V_j,
//!
//! with A = 4 (their CFL Ma (2h)^2 written with dt = CFL h / c0 and Ma = U / c0), R = 0.2,
//! n = 4, U a reference speed of the flow and dx_i the particle's spacing, (m/rho)^(1/D). Wall
//! particles count in the sum, so fluid is not shifted into a wall. Near the free surface the
//! concentration gradient points out of the water, and shifting along it would spread the
//! surface: there (where the position divergence -sum_j V_j r_ij . grad W_ij falls below
//! `surface` times D; inside it is D) only the component along the surface is kept. Each
//! shift is capped at a tenth of dx_i (a safeguard; the caps are counted). Velocities and
//! densities are not corrected by a Taylor expansion (the shift is small, as in Sun et al.).

use sph_core::{ParticleKind, ParticleSet, Periodicity, Real, Vector};
use sph_kernels::Kernel;
use sph_neighbours::VerletList;

/// What a shifting model reads.
pub struct ShiftContext<'a, const D: usize, K> {
    /// Positions, m.
    pub pos: &'a [Vector<D>],
    /// Masses, kg.
    pub mass: &'a [Real],
    /// Densities, kg/m^3.
    pub rho: &'a [Real],
    /// Smoothing lengths, m.
    pub hs: &'a [Real],
    /// Kinds.
    pub kind: &'a [ParticleKind],
    /// The neighbour list of the step's last evaluation.
    pub list: &'a VerletList<D>,
    /// The kernel.
    pub kernel: K,
    /// Periodic axes.
    pub periodicity: Periodicity<D>,
}

/// A shifting model.
pub trait Shifting<const D: usize, K: Kernel<D>>: Send + Sync + std::fmt::Debug {
    /// Name for logs.
    fn name(&self) -> &'static str;
    /// The shift of every particle for a step of `dt` (zero for non-fluid); returns how many
    /// shifts were capped.
    fn displacements(&self, ctx: &ShiftContext<'_, D, K>, dt: Real, out: &mut [Vector<D>]) -> usize;
}

/// The shifting of delta-plus SPH (Sun et al. 2017); see the module documentation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeltaPlus2017 {
    /// Reference speed U of the flow, m/s.
    pub speed: Real,
    /// Coefficient A (4 in Sun et al.).
    pub a: Real,
    /// Anti-clumping coefficient R (0.2) and exponent n (4).
    pub r: Real,
    /// Exponent n.
    pub n: i32,
    /// Position divergence, as a fraction of D, below which a particle counts as at the free
    /// surface (0.75).
    pub surface: Real,
}

impl DeltaPlus2017 {
    /// The published coefficients for reference speed `speed` (m/s).
    pub fn new(speed: Real) -> Self {
        Self { speed, a: 4.0, r: 0.2, n: 4, surface: 0.75 }
    }
}

impl<const D: usize, K: Kernel<D>> Shifting<D, K> for DeltaPlus2017 {
    fn name(&self) -> &'static str {
        "delta-plus (Sun et al. 2017)"
    }

    fn displacements(&self, ctx: &ShiftContext<'_, D, K>, dt: Real, out: &mut [Vector<D>]) -> usize {
        use rayon::prelude::*;
        let periodic = ctx.periodicity.is_periodic();
        let kappa2 = K::SUPPORT * K::SUPPORT;
        out.par_iter_mut()
            .with_min_len(512)
            .enumerate()
            .map(|(i, d)| {
                *d = Vector::<D>::zeros();
                if ctx.kind[i] != ParticleKind::Fluid {
                    return 0;
                }
                let (xi, hi) = (ctx.pos[i], ctx.hs[i]);
                let dx = (ctx.mass[i] / ctx.rho[i]).powf(1.0 / D as Real);
                let mut grad = Vector::<D>::zeros();
                let mut grad_c = Vector::<D>::zeros();
                let mut div_r = 0.0;
                for &j in ctx.list.neighbours(i) {
                    let j = j as usize;
                    let r_ij = if periodic {
                        ctx.periodicity.minimum_image(xi - ctx.pos[j])
                    } else {
                        xi - ctx.pos[j]
                    };
                    let r2 = r_ij.norm_squared();
                    let h = 0.5 * (hi + ctx.hs[j]);
                    if r2 >= kappa2 * h * h {
                        continue;
                    }
                    let r = r2.sqrt();
                    let (w, fw) = ctx.kernel.value_and_gradient_factor(r, h);
                    let vj = ctx.mass[j] / ctx.rho[j];
                    let gw = r_ij * (fw * vj);
                    let w_dx = ctx.kernel.value(dx, h);
                    let clump = if w_dx > 0.0 { self.r * (w / w_dx).powi(self.n) } else { 0.0 };
                    grad += gw * (1.0 + clump);
                    grad_c += gw;
                    div_r -= r_ij.dot(&gw);
                }
                let mut s = grad * (-self.a * hi * self.speed * dt);
                if div_r < self.surface * D as Real {
                    // Keep the part along the surface: remove the component along the outward
                    // normal -grad C / |grad C|.
                    let nn = grad_c.norm();
                    if nn > 0.0 {
                        let n = grad_c / nn;
                        s -= n * s.dot(&n);
                    }
                }
                let cap = 0.1 * dx;
                let norm = s.norm();
                if norm > cap {
                    *d = s * (cap / norm);
                    1
                } else {
                    *d = s;
                    0
                }
            })
            .sum()
    }
}

/// Applies the shifts in `out` to the fluid particles.
pub(crate) fn apply<const D: usize>(particles: &mut ParticleSet<D>, out: &[Vector<D>]) {
    for (x, d) in particles.positions_mut().iter_mut().zip(out) {
        *x += d;
    }
}
