//! The chunked, vectorised gather against a plain sum over every pair, and its paths against
//! each other.

use super::*;
use crate::diffusion::{Fourtakas2019, HydrostaticReference};
use crate::viscosity::Monaghan1992;
use sph_core::{EquationOfState, Tait};
use sph_kernels::CubicSpline;

const KAPPA: Real = <CubicSpline as Kernel<3>>::SUPPORT;

/// A jittered 3D lattice of fluid with random velocities and densities above two layers of
/// wall particles, with h varied or not: every row is several chunks long.
struct Cloud {
    pos: Vec<Vector<3>>,
    vel: Vec<Vector<3>>,
    rho: Vec<Real>,
    mass: Vec<Real>,
    hs: Vec<Real>,
    kind: Vec<ParticleKind>,
}

fn cloud(vary_h: bool) -> Cloud {
    let (dp, n) = (0.01, 9usize);
    // A fixed pseudo-random sequence in [-1, 1).
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut rnd = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as Real / (1u64 << 52) as Real - 1.0
    };
    let mut c = Cloud { pos: vec![], vel: vec![], rho: vec![], mass: vec![], hs: vec![], kind: vec![] };
    for layer in -2..n as i32 {
        for a in 0..n {
            for b in 0..n {
                let wall = layer < 0;
                let jitter = if wall { 0.0 } else { 0.3 * dp };
                let x = Vector::<3>::new(
                    a as Real * dp + jitter * rnd(),
                    b as Real * dp + jitter * rnd(),
                    (layer as Real + 0.5) * dp + jitter * rnd(),
                );
                c.pos.push(x);
                c.vel.push(if wall { Vector::<3>::zeros() } else { Vector::<3>::new(rnd(), rnd(), rnd()) });
                c.rho.push(1000.0 * (1.0 + 0.01 * rnd()));
                c.mass.push(1000.0 * dp * dp * dp);
                let h = 1.7320508 * dp * if vary_h { 1.0 + 0.2 * rnd().abs() } else { 1.0 };
                c.hs.push(h);
                c.kind.push(if wall { ParticleKind::Boundary } else { ParticleKind::Fluid });
            }
        }
    }
    c
}

type Ctx<'a> = GatherContext<'a, 3, CubicSpline, Monaghan1992, Fourtakas2019<3>>;

/// Runs `f` on the context of the cloud with a list, its factors and the models.
fn with_context<R>(
    c: &Cloud,
    reference: HydrostaticReference,
    eps: Real,
    f: impl FnOnce(&Ctx<'_>) -> R,
) -> R {
    let tait = Tait::new(1000.0, 20.0, 7.0).unwrap();
    let g = Vector::<3>::new(0.0, 0.0, -9.81);
    let aux: Vec<Aux> = (0..c.pos.len())
        .map(|i| {
            let (rho, p) = (c.rho[i], tait.pressure(c.rho[i]));
            let sound = tait.sound_speed(rho);
            Aux { p_rho2: p / (rho * rho), vol: c.mass[i] / rho, c: sound, inv_c: 1.0 / sound }
        })
        .collect();
    let passive: Vec<bool> = c.kind.iter().map(|&k| k == ParticleKind::Boundary).collect();
    let mut list = VerletList::<3>::new(0.1).unwrap();
    list.update_variable_h_with_passive(&c.pos, &c.hs, KAPPA, 0, &passive).unwrap();
    let h0 = c.hs[0];
    let ctx = GatherContext {
        pos: &c.pos,
        vel: &c.vel,
        rho: &c.rho,
        mass: &c.mass,
        hs: &c.hs,
        kind: &c.kind,
        aux: &aux,
        list: &list,
        kernel: CubicSpline,
        visc: Monaghan1992 { alpha: 0.1, beta: 0.5 },
        diff: Fourtakas2019::new(0.1, &tait, g, reference),
        eps,
        gravity: g,
        walls_in_sums: true,
        walls_feel_tension: false,
        periodicity: Default::default(),
        periodic: false,
        uniform_h: c.hs.iter().all(|&h| h == h0),
    };
    f(&ctx)
}

/// The rates of particle i from every particle of the set, pair by pair in index order.
fn plain_sum(ctx: &Ctx<'_>, i: usize) -> (Real, Vector<3>, Vector<3>, Real) {
    let zero = Vector::<3>::zeros();
    let (mut drho, mut acc, mut xs, mut mu_max) = (0.0, zero, zero, 0.0 as Real);
    for j in (0..ctx.pos.len()).filter(|&j| j != i) {
        let r_ij = ctx.pos[i] - ctx.pos[j];
        let (r2, h) = (r_ij.norm_squared(), 0.5 * (ctx.hs[i] + ctx.hs[j]));
        let wall = ctx.kind[j] == ParticleKind::Boundary;
        if r2 >= KAPPA * KAPPA * h * h || (wall && ctx.kind[i] == ParticleKind::Boundary) {
            continue;
        }
        let (pair, acc_p) = ctx.pair_terms(i, j, r_ij, r2, h, 1.0 / h);
        if ctx.kind[i] == ParticleKind::Boundary {
            drho += pair.m_j * pair.fw * pair.vr;
            continue;
        }
        let t = ctx.fluid_pair::<false>(&ctx.vel[i], &pair, acc_p, wall);
        drho += t.cont + t.diff;
        acc += t.acc_p + t.visc;
        xs -= t.xs;
        mu_max = mu_max.max(t.mu);
    }
    if ctx.kind[i] == ParticleKind::Boundary {
        return (drho, zero, zero, 0.0);
    }
    (drho, acc + ctx.gravity, xs * ctx.eps, mu_max)
}

fn bits(r: (Real, Vector<3>, Vector<3>, Real)) -> Vec<u64> {
    let (d, a, x, m) = r;
    [d, a.x, a.y, a.z, x.x, x.y, x.z, m].iter().map(|v| v.to_bits()).collect()
}

#[test]
fn the_chunked_gather_is_the_plain_sum_over_every_pair() {
    for (vary_h, reference) in [(false, HydrostaticReference::Local), (true, HydrostaticReference::Surface)] {
        let c = cloud(vary_h);
        with_context(&c, reference, 0.5, |ctx| {
            let mut s = Box::<Scratch<3>>::default();
            let longest = (0..c.pos.len()).map(|i| ctx.list.neighbours(i).len()).max().unwrap();
            assert!(longest > 2 * CHUNK, "rows of {longest} candidates do not span several chunks");
            for i in 0..c.pos.len() {
                let (got, want) = (ctx.rates(i, true, &mut s), plain_sum(ctx, i));
                // Only the order of the sums differs: the terms agree to round-off of the
                // largest term (the pressure terms cancel to a fraction of themselves).
                let (scale_a, scale_d) = (1e4, 1e3);
                assert!((got.0 - want.0).abs() < 1e-12 * scale_d, "{i}: drho {} vs {}", got.0, want.0);
                assert!((got.1 - want.1).norm() < 1e-12 * scale_a, "{i}: acc {} vs {}", got.1, want.1);
                assert!((got.2 - want.2).norm() < 1e-12, "{i}: xsph {} vs {}", got.2, want.2);
                assert_eq!(got.3, want.3, "{i}: mu_max");
                if c.kind[i] == ParticleKind::Fluid {
                    assert!(got.1.norm() > 1.0 && got.0 != 0.0 && got.2.norm() > 0.0, "{i}: terms missing");
                }
            }
        });
    }
}

#[test]
fn every_instruction_set_gives_the_same_bits() {
    for (vary_h, reference) in [(false, HydrostaticReference::Local), (true, HydrostaticReference::Surface)] {
        let c = cloud(vary_h);
        with_context(&c, reference, 0.5, |ctx| {
            let mut s = Box::<Scratch<3>>::default();
            for i in 0..c.pos.len() {
                let base = bits(ctx.rates(i, true, &mut s));
                assert_eq!(bits(ctx.rates_fast(i, true, &mut s)), base, "particle {i}");
                #[cfg(target_arch = "x86_64")]
                {
                    if std::arch::is_x86_feature_detected!("avx2")
                        && std::arch::is_x86_feature_detected!("fma")
                    {
                        // SAFETY: the processor has the features.
                        assert_eq!(bits(unsafe { ctx.rates_avx2(i, true, &mut s) }), base, "particle {i}");
                    }
                    if std::arch::is_x86_feature_detected!("avx512f") {
                        // SAFETY: the processor has the features.
                        assert_eq!(bits(unsafe { ctx.rates_avx512(i, true, &mut s) }), base, "particle {i}");
                    }
                }
            }
        });
    }
}
