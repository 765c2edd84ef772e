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
    /// Whether wall particles are neighbours of fluid particles ([`sph_boundary::WallCoupling::Particles`]).
    pub(crate) walls_in_sums: bool,
    /// Whether a negative fluid pressure acts against wall particles.
    pub(crate) walls_feel_tension: bool,
    /// Periodic axes, applied to pair vectors only when `periodic`.
    pub(crate) periodicity: Periodicity<D>,
    pub(crate) periodic: bool,
    /// Whether every particle has the same smoothing length (every unrefined run).
    pub(crate) uniform_h: bool,
}

impl<const D: usize, K: Kernel<D>, V: Viscosity<D>, Dd: DensityDiffusion<D>> GatherContext<'_, D, K, V, Dd> {
    /// The pairs of particle i inside their support kappa h_ij, from its Verlet-list row (a
    /// superset): `f(j, r_ij, r^2, h_ij, 1/h_ij)` for each, in row order.
    #[inline(always)]
    pub(crate) fn for_each_pair(&self, i: usize, mut f: impl FnMut(usize, Vector<D>, Real, Real, Real)) {
        self.for_each_chunk(i, |c| {
            for k in 0..c.n {
                let r_ij = Vector::<D>::from_fn(|d, _| c.r[d][k]);
                f(c.j[k] as usize, r_ij, c.r2[k], c.h[k], c.inv_h[k]);
            }
        });
    }

    /// The pairs of particle i inside their support, a chunk of its row at a time, in row
    /// order. 1/h_i is reused when h_j = h_i, which saves a division per pair at uniform
    /// resolution.
    ///
    /// Each chunk is compacted: every candidate's offset is written to the chunk and the
    /// write position advances by one only for a pair inside the support, so no branch
    /// depends on it. Whether a candidate is inside is unpredictable (a quarter of a 3D row is
    /// outside), and a branch on it in the pair loop threw away the work of the pairs behind
    /// each misprediction.
    #[inline(always)]
    fn for_each_chunk(&self, i: usize, mut f: impl FnMut(&Chunk<D>)) {
        let mut c = Chunk::<D>::default();
        c.start(self, i);
        for row in self.list.neighbours(i).chunks(CHUNK) {
            self.compact(&mut c, row);
            f(&c);
        }
    }

    /// Fills chunk `c` with the candidates of `row` (at most [`CHUNK`]) inside their support.
    #[inline(always)]
    fn compact(&self, c: &mut Chunk<D>, row: &[u32]) {
        if self.uniform_h {
            self.compact_as::<true>(c, row)
        } else {
            self.compact_as::<false>(c, row)
        }
    }

    /// [`Self::compact`], for a set where every particle has the same h (`UNIFORM`: no h to
    /// read and no division per candidate) or not.
    #[inline(always)]
    fn compact_as<const UNIFORM: bool>(&self, c: &mut Chunk<D>, row: &[u32]) {
        let (xi, hi, inv_hi, reach_i) = (c.xi, c.hi, c.inv_hi, c.reach_i);
        let kappa2 = K::SUPPORT * K::SUPPORT;
        let mut n = 0;
        for &j in row {
            let ju = j as usize;
            let xj = self.pos[ju];
            let r_ij = if self.periodic { self.periodicity.minimum_image(xi - xj) } else { xi - xj };
            let r2 = r_ij.norm_squared();
            let (h, inv_h, reach) = if UNIFORM {
                (hi, inv_hi, reach_i)
            } else {
                let hj = self.hs[ju];
                if hj == hi {
                    (hi, inv_hi, reach_i)
                } else {
                    let h = 0.5 * (hi + hj);
                    (h, 1.0 / h, kappa2 * h * h)
                }
            };
            // The first operand is the same for every candidate: a branch always predicted.
            let counted = self.walls_in_sums || self.kind[ju] != ParticleKind::Boundary;
            let keep = (r2 < reach) & counted;
            for d in 0..D {
                c.r[d][n] = r_ij[d];
            }
            (c.j[n], c.r2[n], c.h[n], c.inv_h[n]) = (j, r2, h, inv_h);
            n += usize::from(keep);
        }
        c.n = n;
    }

    /// What the pair terms read of particle i.
    #[inline(always)]
    fn side(&self, i: usize) -> Side<D> {
        let a = &self.aux[i];
        Side {
            v: self.vel[i],
            rho: self.rho[i],
            m: self.mass[i],
            p_rho2: a.p_rho2,
            vol: a.vol,
            c: a.c,
            inv_c: a.inv_c,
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
        let wall = self.kind[j] == ParticleKind::Boundary;
        self.pair_of(&self.side(i), &self.side(j), wall, r_ij, r2, h, inv_h)
    }

    /// The pair of particles with data `si` and `sj` (`wall`: j is a wall particle), and the
    /// pressure acceleration of i due to j: the one place the pair's factors are computed.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn pair_of(
        &self,
        si: &Side<D>,
        sj: &Side<D>,
        wall: bool,
        r_ij: Vector<D>,
        r2: Real,
        h: Real,
        inv_h: Real,
    ) -> (Pair<D>, Vector<D>) {
        let r = r2.sqrt();
        let fw = self.kernel.gradient_factor_inv(r, inv_h);
        let grad_w = r_ij * fw;
        let v_ij = si.v - sj.v;
        let vr = v_ij.dot(&r_ij);
        // Walls that mirror the fluid pressure (mDBC, Adami) feel no tension: against their
        // particles a negative fluid pressure counts as zero, so a film at p < 0 is not
        // pulled into the wall (they leaked through it otherwise).
        let p_rho2_i = if !self.walls_feel_tension && wall { si.p_rho2.max(0.0) } else { si.p_rho2 };
        let acc = -grad_w * (sj.m * (p_rho2_i + sj.p_rho2));
        // Both pair reciprocals from one division.
        let (r2_eta2, rho_sum) = (r2 + 0.01 * h * h, si.rho + sj.rho);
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
            rho_i: si.rho,
            rho_j: sj.rho,
            m_j: sj.m,
            vol_j: sj.vol,
            c_i: si.c,
            c_j: sj.c,
            inv_c_i: si.inv_c,
            inv_c_j: sj.inv_c,
        };
        (pair, acc)
    }

    /// The terms of the pair (i, j) in the rates of fluid particle i (velocity `vi`);
    /// `STRAIGHT`: the diffusion term's [`DensityDiffusion::straight_line`] is true.
    #[inline(always)]
    fn fluid_pair<const STRAIGHT: bool>(
        &self,
        vi: &Vector<D>,
        pair: &Pair<D>,
        acc_p: Vector<D>,
        wall: bool,
    ) -> FluidTerms<D> {
        // Walls are at rest. The velocity a boundary model gives its wall particles is what
        // the viscous term sees (the mirror image of the fluid's, for no-slip); the continuity
        // equation needs the wall's own velocity, zero. With the mirrored one a film leaving a
        // wall saw twice its separation speed and tore apart.
        let vr_c = if wall { vi.dot(&pair.r_ij) } else { pair.vr };
        let diff = match (Dd::ACTIVE && !wall, STRAIGHT) {
            (false, _) => 0.0,
            (true, true) => self.diff.rate_straight(pair),
            (true, false) => self.diff.rate(pair),
        };
        let xs = if self.eps > 0.0 && !wall {
            let w = self.kernel.value(pair.r2.sqrt(), pair.h);
            pair.v_ij * (2.0 * pair.m_j * w * pair.inv_rho_sum)
        } else {
            Vector::<D>::zeros()
        };
        FluidTerms {
            cont: pair.m_j * pair.fw * vr_c,
            diff,
            mu: pair.mu.abs(),
            acc_p,
            visc: self.visc.acceleration(pair),
            xs,
        }
    }

    /// Continuity, momentum and XSPH rates of fluid particle i, and its largest |mu_ij|.
    /// Buffer particles of open boundaries are fluid neighbours like any other.
    ///
    /// The row is taken a chunk at a time ([`Self::for_each_chunk`]): the neighbours' data
    /// are gathered into arrays by field, the pair terms computed over them in a loop with
    /// no branch, call or sum (which the compiler vectorises), and the terms then added in
    /// row order, the order of the pair-by-pair loop this replaced, so the rates are the same
    /// to the last bit on every path ([`Self::rates_fast`]).
    #[inline(always)]
    pub(crate) fn fluid_rates(&self, i: usize, s: &mut Scratch<D>) -> (Real, Vector<D>, Vector<D>, Real) {
        let si = self.side(i);
        let mut drho = 0.0;
        let mut acc = Vector::<D>::zeros();
        let mut xs = Vector::<D>::zeros();
        let mut mu_max: Real = 0.0;
        let straight = self.diff.straight_line();
        let Scratch { c, nb, out } = s;
        // A plain loop, not `for_each_chunk` and a closure: the closure was compiled out of
        // line, without the vector instructions of the function around it.
        c.start(self, i);
        for row in self.list.neighbours(i).chunks(CHUNK) {
            self.compact(c, row);
            let n = c.n;
            nb.gather(self, c);
            // Two copies of one loop: in the first the diffusion term has no call, and the
            // compiler vectorises it.
            if straight {
                self.chunk_terms::<true>(&si, c, nb, out);
            } else {
                self.chunk_terms::<false>(&si, c, nb, out);
            }
            for k in 0..n {
                drho += out.cont[k];
                for d in 0..D {
                    acc[d] += out.acc_p[d][k];
                }
                mu_max = mu_max.max(out.mu[k]);
                for d in 0..D {
                    acc[d] += out.visc[d][k];
                }
                drho += out.diff[k];
            }
            if self.eps > 0.0 {
                for k in 0..n {
                    for d in 0..D {
                        xs[d] -= out.xs[d][k];
                    }
                }
            }
        }
        (drho, acc + self.gravity, xs * self.eps, mu_max)
    }

    /// The terms of every pair of chunk `c` of fluid particle i (data `si`), whose neighbours'
    /// data are `nb`, into `out`.
    #[inline(always)]
    fn chunk_terms<const STRAIGHT: bool>(
        &self,
        si: &Side<D>,
        c: &Chunk<D>,
        nb: &Neighbours<D>,
        out: &mut Terms<D>,
    ) {
        // Whole blocks of the vector width, and at most CHUNK: the compiler then needs no
        // scalar loop for the remainder (in 2D, with about 25 pairs a row, that loop took
        // almost as long as the vector one) and no bounds check. The entries past n are
        // rejected candidates or left from earlier rows: their terms are computed and never
        // summed.
        for k in 0..padded(c.n).min(CHUNK) {
            let r_ij = Vector::<D>::from_fn(|d, _| c.r[d][k]);
            let sj = nb.side(k);
            let wall = nb.wall[k];
            let (pair, acc_p) = self.pair_of(si, &sj, wall, r_ij, c.r2[k], c.h[k], c.inv_h[k]);
            out.set(k, &self.fluid_pair::<STRAIGHT>(&si.v, &pair, acc_p, wall));
        }
    }

    /// The rates of particle i: [`Self::fluid_rates`] of a fluid particle, the continuity
    /// rate alone ([`Self::wall_rate`]) of a wall particle whose density evolves
    /// (`walls_evolve`), and zero otherwise.
    #[inline(always)]
    pub(crate) fn rates(
        &self,
        i: usize,
        walls_evolve: bool,
        s: &mut Scratch<D>,
    ) -> (Real, Vector<D>, Vector<D>, Real) {
        let zero = Vector::<D>::zeros();
        match self.kind[i] {
            ParticleKind::Fluid => self.fluid_rates(i, s),
            ParticleKind::Boundary if walls_evolve => (self.wall_rate(i, s), zero, zero, 0.0),
            _ => (0.0, zero, zero, 0.0),
        }
    }

    /// [`Self::rates`] compiled for the widest vector instructions this processor has
    /// (AVX-512, or AVX2 with FMA, on x86-64, chosen at run time; the default build targets
    /// the x86-64 baseline, two doubles per instruction). The arithmetic is the same IEEE
    /// operations in the same order (Rust never fuses a multiply and an add on its own), so
    /// every path gives the same bits.
    #[inline(always)]
    pub(crate) fn rates_fast(
        &self,
        i: usize,
        walls_evolve: bool,
        s: &mut Scratch<D>,
    ) -> (Real, Vector<D>, Vector<D>, Real) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the processor has the features the function is compiled for.
            return unsafe { self.rates_avx512(i, walls_evolve, s) };
        }
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
            // SAFETY: the processor has the features the function is compiled for.
            return unsafe { self.rates_avx2(i, walls_evolve, s) };
        }
        self.rates(i, walls_evolve, s)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx2,fma")]
    fn rates_avx512(
        &self,
        i: usize,
        walls_evolve: bool,
        s: &mut Scratch<D>,
    ) -> (Real, Vector<D>, Vector<D>, Real) {
        self.rates(i, walls_evolve, s)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn rates_avx2(
        &self,
        i: usize,
        walls_evolve: bool,
        s: &mut Scratch<D>,
    ) -> (Real, Vector<D>, Vector<D>, Real) {
        self.rates(i, walls_evolve, s)
    }

    /// Continuity rate of a wall particle whose density evolves (dynamic boundaries; their
    /// walls are always in the sums, so the compaction keeps every neighbour in the support).
    #[inline(always)]
    pub(crate) fn wall_rate(&self, i: usize, s: &mut Scratch<D>) -> Real {
        let vi = self.vel[i];
        let mut drho = 0.0;
        let Scratch { c, nb, out } = s;
        c.start(self, i);
        for row in self.list.neighbours(i).chunks(CHUNK) {
            self.compact(c, row);
            for k in 0..c.n {
                let j = c.j[k] as usize;
                nb.m[k] = self.mass[j];
                for d in 0..D {
                    nb.v[d][k] = self.vel[j][d];
                }
            }
            for k in 0..c.n {
                let r_ij = Vector::<D>::from_fn(|d, _| c.r[d][k]);
                let v_ij = vi - Vector::<D>::from_fn(|d, _| nb.v[d][k]);
                let fw = self.kernel.gradient_factor_inv(c.r2[k].sqrt(), c.inv_h[k]);
                out.cont[k] = nb.m[k] * fw * v_ij.dot(&r_ij);
            }
            for k in 0..c.n {
                drho += out.cont[k];
            }
        }
        drho
    }
}

/// Candidates of a row taken at a time: a chunk's buffers fit in the first-level cache.
const CHUNK: usize = 64;

/// The widest vector, in doubles (AVX-512), which divides [`CHUNK`].
const LANES: usize = 8;
const _: () = assert!(CHUNK.is_multiple_of(LANES));

/// `n` rounded up to a multiple of [`LANES`].
#[inline(always)]
fn padded(n: usize) -> usize {
    n.div_ceil(LANES) * LANES
}

/// What the pair terms read of one particle of a pair.
#[derive(Debug, Clone, Copy)]
struct Side<const D: usize> {
    v: Vector<D>,
    rho: Real,
    m: Real,
    p_rho2: Real,
    vol: Real,
    c: Real,
    inv_c: Real,
}

/// The pairs of a chunk of a row inside their support: the first `n` entries, with what
/// the compaction needs of the row's particle.
struct Chunk<const D: usize> {
    xi: Vector<D>,
    hi: Real,
    inv_hi: Real,
    /// (kappa h_i)^2.
    reach_i: Real,
    n: usize,
    j: [u32; CHUNK],
    /// r_ij by component.
    r: [[Real; CHUNK]; D],
    r2: [Real; CHUNK],
    h: [Real; CHUNK],
    inv_h: [Real; CHUNK],
}

impl<const D: usize> Default for Chunk<D> {
    fn default() -> Self {
        let z = [0.0; CHUNK];
        let xi = Vector::<D>::zeros();
        Self { xi, hi: 0.0, inv_hi: 0.0, reach_i: 0.0, n: 0, j: [0; CHUNK], r: [z; D], r2: z, h: z, inv_h: z }
    }
}

impl<const D: usize> Chunk<D> {
    /// Makes the chunk one of particle i's row.
    #[inline(always)]
    fn start<K: Kernel<D>, V, Dd>(&mut self, ctx: &GatherContext<'_, D, K, V, Dd>, i: usize) {
        let (xi, hi) = (ctx.pos[i], ctx.hs[i]);
        (self.xi, self.hi, self.inv_hi) = (xi, hi, 1.0 / hi);
        self.reach_i = K::SUPPORT * K::SUPPORT * hi * hi;
        self.n = 0;
    }
}

/// The work space of the gather: a chunk and what the pair loop reads and writes, reused
/// from particle to particle (zeroing it for each was 5% of the 3D dam break's time).
#[derive(Default)]
pub(crate) struct Scratch<const D: usize> {
    c: Chunk<D>,
    nb: Neighbours<D>,
    out: Terms<D>,
}

/// The neighbours of a chunk, gathered by field for the pair loop.
struct Neighbours<const D: usize> {
    v: [[Real; CHUNK]; D],
    rho: [Real; CHUNK],
    m: [Real; CHUNK],
    p_rho2: [Real; CHUNK],
    vol: [Real; CHUNK],
    c: [Real; CHUNK],
    inv_c: [Real; CHUNK],
    wall: [bool; CHUNK],
}

impl<const D: usize> Default for Neighbours<D> {
    fn default() -> Self {
        let z = [0.0; CHUNK];
        Self { v: [z; D], rho: z, m: z, p_rho2: z, vol: z, c: z, inv_c: z, wall: [false; CHUNK] }
    }
}

impl<const D: usize> Neighbours<D> {
    #[inline(always)]
    fn gather<K, V, Dd>(&mut self, ctx: &GatherContext<'_, D, K, V, Dd>, c: &Chunk<D>) {
        for k in 0..c.n {
            let j = c.j[k] as usize;
            let (a, v) = (&ctx.aux[j], &ctx.vel[j]);
            for d in 0..D {
                self.v[d][k] = v[d];
            }
            (self.rho[k], self.m[k], self.p_rho2[k]) = (ctx.rho[j], ctx.mass[j], a.p_rho2);
            (self.vol[k], self.c[k], self.inv_c[k]) = (a.vol, a.c, a.inv_c);
            self.wall[k] = ctx.kind[j] == ParticleKind::Boundary;
        }
    }

    #[inline(always)]
    fn side(&self, k: usize) -> Side<D> {
        Side {
            v: Vector::<D>::from_fn(|d, _| self.v[d][k]),
            rho: self.rho[k],
            m: self.m[k],
            p_rho2: self.p_rho2[k],
            vol: self.vol[k],
            c: self.c[k],
            inv_c: self.inv_c[k],
        }
    }
}

/// The terms of one pair in the rates of a fluid particle.
struct FluidTerms<const D: usize> {
    /// Continuity, m_j (1/r) dW/dr v_ij . r_ij (walls: with the wall at rest).
    cont: Real,
    /// Density diffusion (zero against a wall).
    diff: Real,
    /// |mu_ij|.
    mu: Real,
    /// Pressure acceleration.
    acc_p: Vector<D>,
    /// Viscous acceleration.
    visc: Vector<D>,
    /// XSPH correction, to be subtracted (zero against a wall).
    xs: Vector<D>,
}

/// The terms of the pairs of a chunk, by field.
struct Terms<const D: usize> {
    cont: [Real; CHUNK],
    diff: [Real; CHUNK],
    mu: [Real; CHUNK],
    acc_p: [[Real; CHUNK]; D],
    visc: [[Real; CHUNK]; D],
    xs: [[Real; CHUNK]; D],
}

impl<const D: usize> Default for Terms<D> {
    fn default() -> Self {
        let z = [0.0; CHUNK];
        Self { cont: z, diff: z, mu: z, acc_p: [z; D], visc: [z; D], xs: [z; D] }
    }
}

impl<const D: usize> Terms<D> {
    #[inline(always)]
    fn set(&mut self, k: usize, t: &FluidTerms<D>) {
        (self.cont[k], self.diff[k], self.mu[k]) = (t.cont, t.diff, t.mu);
        for d in 0..D {
            (self.acc_p[d][k], self.visc[d][k], self.xs[d][k]) = (t.acc_p[d], t.visc[d], t.xs[d]);
        }
    }
}

#[cfg(test)]
#[path = "gather_tests.rs"]
mod tests;
