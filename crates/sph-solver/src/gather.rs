//! The gather: for every particle, the sums over its neighbours of the continuity, momentum,
//! viscous, diffusion and XSPH terms, from the pair data of [`Pair`].
//!
//! Each particle reads its neighbours and writes only its own entries, in an order fixed by
//! the positions, so results do not depend on the number of threads.

use crate::diffusion::DensityDiffusion;
use crate::viscosity::Viscosity;
use crate::Pair;
use sph_core::{ParticleKind, Periodicity, Real, Vector};
use sph_kernels::Kernel;
use sph_neighbours::VerletList;

/// Per-particle factors shared by all pairs of a particle, packed for locality.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Aux {
    /// p / rho^2, m^5/(kg s^2).
    pub(crate) p_rho2: Real,
    /// m / rho, m^D.
    pub(crate) vol: Real,
    /// Sound speed, m/s.
    pub(crate) c: Real,
    /// 1 / c, s/m (the Fourtakas term's hydrostatic reference divides by c_i c_j per pair).
    pub(crate) inv_c: Real,
}

/// Everything the gather reads, borrowed once per evaluation.
pub(crate) struct GatherContext<'a, const D: usize, K, V, Dd> {
    pub(crate) pos: &'a [Vector<D>],
    pub(crate) vel: &'a [Vector<D>],
    pub(crate) rho: &'a [Real],
    pub(crate) mass: &'a [Real],
    pub(crate) hs: &'a [Real],
    pub(crate) kind: &'a [ParticleKind],
    pub(crate) aux: &'a [Aux],
    pub(crate) list: &'a VerletList<D>,
    pub(crate) kernel: K,
    pub(crate) visc: V,
    pub(crate) diff: Dd,
    pub(crate) eps: Real,
    pub(crate) gravity: Vector<D>,
    /// Whether wall particles are neighbours of fluid particles ([`WallCoupling::Particles`]).
    pub(crate) walls_in_sums: bool,
    /// Whether a negative fluid pressure acts against wall particles.
    pub(crate) walls_feel_tension: bool,
    /// Periodic axes, applied to pair vectors only when `periodic`.
    pub(crate) periodicity: Periodicity<D>,
    pub(crate) periodic: bool,
}

impl<const D: usize, K: Kernel<D>, V: Viscosity<D>, Dd: DensityDiffusion<D>> GatherContext<'_, D, K, V, Dd> {
    /// The pairs of particle i inside their support kappa h_ij, from its Verlet-list row (a
    /// superset): `f(j, r_ij, r^2, h_ij, 1/h_ij)` for each. 1/h_i is reused when h_j = h_i,
    /// which saves a division per pair at uniform resolution.
    ///
    /// The row is taken in chunks, each compacted first: every candidate's offset is written
    /// to a small buffer and the write position advances by one only for a pair inside the
    /// support, so no branch depends on it. Whether a candidate is inside is unpredictable (a
    /// quarter of a 3D row is outside), and a branch on it in the pair loop threw away the
    /// work of the pairs behind each misprediction. A plain loop calling `f`, not an iterator
    /// adaptor: the adaptor's closure was compiled out of line and returned each candidate
    /// through memory.
    #[inline(always)]
    pub(crate) fn for_each_pair(&self, i: usize, mut f: impl FnMut(usize, Vector<D>, Real, Real, Real)) {
        const CHUNK: usize = 64;
        let (xi, hi) = (self.pos[i], self.hs[i]);
        let inv_hi = 1.0 / hi;
        let kappa2 = K::SUPPORT * K::SUPPORT;
        let mut js = [0u32; CHUNK];
        let mut rs = [Vector::<D>::zeros(); CHUNK];
        let mut r2s = [0.0; CHUNK];
        let mut h_ijs = [0.0; CHUNK];
        let mut inv_hs = [0.0; CHUNK];
        for chunk in self.list.neighbours(i).chunks(CHUNK) {
            let mut n = 0;
            for &j in chunk {
                let ju = j as usize;
                let xj = self.pos[ju];
                let r_ij = if self.periodic { self.periodicity.minimum_image(xi - xj) } else { xi - xj };
                let r2 = r_ij.norm_squared();
                let hj = self.hs[ju];
                let (h, inv_h) = if hj == hi {
                    (hi, inv_hi)
                } else {
                    let h = 0.5 * (hi + hj);
                    (h, 1.0 / h)
                };
                let keep =
                    r2 < kappa2 * h * h && (self.walls_in_sums || self.kind[ju] != ParticleKind::Boundary);
                (js[n], rs[n], r2s[n], h_ijs[n], inv_hs[n]) = (j, r_ij, r2, h, inv_h);
                n += usize::from(keep);
            }
            for k in 0..n {
                f(js[k] as usize, rs[k], r2s[k], h_ijs[k], inv_hs[k]);
            }
        }
    }

    /// The pair (i, j) seen from particle i, and the pressure acceleration of i due to j.
    #[inline(always)]
    pub(crate) fn pair_terms(
        &self,
        i: usize,
        j: usize,
        r_ij: Vector<D>,
        r2: Real,
        h: Real,
        inv_h: Real,
    ) -> (Pair<D>, Vector<D>) {
        let (ai, aj) = (&self.aux[i], &self.aux[j]);
        let (rhoi, m_j) = (self.rho[i], self.mass[j]);
        let r = r2.sqrt();
        let fw = self.kernel.gradient_factor_inv(r, inv_h);
        let grad_w = r_ij * fw;
        let v_ij = self.vel[i] - self.vel[j];
        let vr = v_ij.dot(&r_ij);
        // Walls that mirror the fluid pressure (mDBC, Adami) feel no tension: against their
        // particles a negative fluid pressure counts as zero, so a film at p < 0 is not
        // pulled into the wall (they leaked through it otherwise).
        let p_rho2_i = if !self.walls_feel_tension && self.kind[j] == ParticleKind::Boundary {
            ai.p_rho2.max(0.0)
        } else {
            ai.p_rho2
        };
        let acc = -grad_w * (m_j * (p_rho2_i + aj.p_rho2));
        // Both pair reciprocals from one division.
        let (r2_eta2, rho_sum) = (r2 + 0.01 * h * h, rhoi + self.rho[j]);
        let inv_both = 1.0 / (r2_eta2 * rho_sum);
        let (inv_r2_eta2, inv_rho_sum) = (inv_both * rho_sum, inv_both * r2_eta2);
        let pair = Pair {
            r_ij,
            r2,
            v_ij,
            vr,
            fw,
            grad_w,
            h,
            inv_r2_eta2,
            inv_rho_sum,
            mu: h * vr * inv_r2_eta2,
            rho_i: rhoi,
            rho_j: self.rho[j],
            m_j,
            vol_j: aj.vol,
            c_i: ai.c,
            c_j: aj.c,
            inv_c_i: ai.inv_c,
            inv_c_j: aj.inv_c,
        };
        (pair, acc)
    }

    /// Continuity, momentum and XSPH rates of fluid particle i, and its largest |mu_ij|.
    /// Buffer particles of open boundaries are fluid neighbours like any other.
    #[inline(always)]
    pub(crate) fn fluid_rates(&self, i: usize) -> (Real, Vector<D>, Vector<D>, Real) {
        let vi = self.vel[i];
        let mut drho = 0.0;
        let mut acc = Vector::<D>::zeros();
        let mut xs = Vector::<D>::zeros();
        let mut mu_max: Real = 0.0;
        self.for_each_pair(i, |j, r_ij, r2, h, inv_h| {
            let (pair, acc_p) = self.pair_terms(i, j, r_ij, r2, h, inv_h);
            let wall = self.kind[j] == ParticleKind::Boundary;
            // Walls are at rest. The velocity a boundary model gives its wall particles is
            // what the viscous term sees (the mirror image of the fluid's, for no-slip); the
            // continuity equation needs the wall's own velocity, zero. With the mirrored one a
            // film leaving a wall saw twice its separation speed and tore apart.
            let vr_c = if wall { vi.dot(&r_ij) } else { pair.vr };
            drho += pair.m_j * pair.fw * vr_c;
            acc += acc_p;
            mu_max = mu_max.max(pair.mu.abs());
            acc += self.visc.acceleration(&pair);
            if !wall {
                if Dd::ACTIVE {
                    drho += self.diff.rate(&pair);
                }
                if self.eps > 0.0 {
                    let w = self.kernel.value(r2.sqrt(), h);
                    xs -= pair.v_ij * (2.0 * pair.m_j * w * pair.inv_rho_sum);
                }
            }
        });
        (drho, acc + self.gravity, xs * self.eps, mu_max)
    }

    /// Continuity rate of a wall particle whose density evolves (dynamic boundaries; their
    /// walls are always in the sums, so the filter of [`Self::pairs`] keeps every neighbour).
    #[inline(always)]
    pub(crate) fn wall_rate(&self, i: usize) -> Real {
        let vi = self.vel[i];
        let mut drho = 0.0;
        self.for_each_pair(i, |j, r_ij, r2, _, inv_h| {
            let fw = self.kernel.gradient_factor_inv(r2.sqrt(), inv_h);
            drho += self.mass[j] * fw * (vi - self.vel[j]).dot(&r_ij);
        });
        drho
    }
}
