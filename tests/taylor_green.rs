//! The 2D Taylor-Green vortex at Re = 100 (tests/data/analytical_taylor_green_2d_Re100.csv,
//! the set-up of PySPH's example): a periodic unit square, u = -U e^{bt} cos(2 pi x)
//! sin(2 pi y), v = U e^{bt} sin(2 pi x) cos(2 pi y), b = -8 pi^2 / Re. The peak speed decays
//! as e^{bt}. Run with and without particle shifting (delta-plus, Sun et al. 2017): the
//! shifting is validated alone here, on a flow that has no walls and no free surface.

use sph_boundary::DalrympleKnio2001;
use sph_core::{LinearEos, NewParticle, ParticleKind, ParticleSet, Periodicity, Real, Vector};
use sph_kernels::WendlandC2;
use sph_solver::diffusion::MolteniColagrossi2009;
use sph_solver::integrator::Symplectic;
use sph_solver::shifting::DeltaPlus2017;
use sph_solver::viscosity::Morris1997;
use sph_solver::{Limits, PhysicsParams, Solver, SolverParts, Wcsph};
use std::f64::consts::PI;

const RE: Real = 100.0;
const C0: Real = 10.0;

/// The decay of the peak speed, sampled at the reference table's times up to `t_end`:
/// (t, simulated u_max / U, exact).
fn run(n: usize, shifting: bool, t_end: Real) -> Vec<(Real, Real, Real)> {
    let dp = 1.0 / n as Real;
    let h = 1.5 * dp;
    let mut p = ParticleSet::<2>::new();
    for k in 0..n * n {
        let (x, y) = (((k % n) as Real + 0.5) * dp, ((k / n) as Real + 0.5) * dp);
        let (tx, ty) = (2.0 * PI * x, 2.0 * PI * y);
        let pressure = -0.25 * ((2.0 * tx).cos() + (2.0 * ty).cos());
        let rho = 1.0 + pressure / (C0 * C0);
        p.push(NewParticle {
            position: Vector::<2>::new(x, y),
            velocity: Vector::<2>::new(-tx.cos() * ty.sin(), tx.sin() * ty.cos()),
            mass: rho * dp * dp,
            density: rho,
            pressure,
            smoothing_length: h,
            kind: ParticleKind::Fluid,
        });
    }
    let params = PhysicsParams {
        gravity: Vector::<2>::zeros(),
        xsph_epsilon: 0.0,
        cfl: 0.25,
        periodicity: Periodicity::<2>::none().with_axis(0, 0.0, 1.0).with_axis(1, 0.0, 1.0),
    };
    let eos = Box::new(LinearEos::new(1.0, C0).unwrap());
    let mut model = Wcsph::new(
        WendlandC2,
        Morris1997 { nu: 1.0 / RE },
        MolteniColagrossi2009 { delta: 0.1, c0: C0 },
        eos,
        Box::new(DalrympleKnio2001),
        params,
    )
    .unwrap();
    if shifting {
        model = model.with_shifting(Box::new(DeltaPlus2017::new(1.0)));
    }
    let limits = Limits {
        domain_min: Vector::<2>::new(-1.0, -1.0),
        domain_max: Vector::<2>::new(2.0, 2.0),
        density_min: 0.8,
        density_max: 1.25,
    };
    let parts = SolverParts::closed(p, Box::new(model), Box::new(Symplectic::new()), limits, 20);
    let mut solver = Solver::new(parts).unwrap();
    let b = -8.0 * PI * PI / RE;
    let mut out = vec![(0.0, 1.0, 1.0)];
    let mut next = 0.25;
    while next <= t_end + 1e-9 {
        while solver.time() < next {
            solver.step().unwrap();
        }
        let s = solver.particles();
        let umax = s.velocities().iter().map(|v| v.norm()).fold(0.0, Real::max);
        out.push((solver.time(), umax, (b * solver.time()).exp()));
        next += 0.25;
    }
    out
}

/// The bounds. With shifting the peak speed must follow e^{bt} within 2% up to t = 1: a
/// viscosity 5% off moves u_max(1) by 3.9%, a missing or doubled viscous term by +120% or
/// -55%, so the bound catches those (the measured worst is -0.9%, at t = 0.75). The
/// reference table's own values are checked against e^{bt} (to its 8 digits), so the table
/// and the formula cannot drift apart. Without shifting and without a background pressure the
/// negative pressures of the vortex make particles clump (the tensile instability) and the
/// vortex breaks down: by t = 1 the peak speed is less than half the exact one. That is
/// asserted too, so the test says what shifting is for.
#[test]
fn taylor_green_decays_at_the_viscous_rate_with_shifting_and_breaks_down_without() {
    let table = sph_io::CsvTable::read(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../tests/data/analytical_taylor_green_2d_Re100.csv"),
    )
    .expect("reference table");
    let b = -8.0 * PI * PI / RE;
    for (t, u) in table.values("t").unwrap().into_iter().zip(table.values("umax_over_U").unwrap()) {
        assert!((u - (b * t).exp()).abs() < 1e-8, "table at t = {t}: {u} against e^(bt) = {}", (b * t).exp());
    }
    let shifted = run(50, true, 1.0);
    let plain = run(50, false, 1.0);
    for ((t, u, exact), (_, u0, _)) in shifted.iter().zip(&plain) {
        eprintln!(
            "t = {t:.3}: u_max {u:.5} with shifting ({:+.2}%), {u0:.5} without ({:+.2}%), exact {exact:.5}",
            100.0 * (u / exact - 1.0),
            100.0 * (u0 / exact - 1.0)
        );
    }
    // The decay rate from the first and last samples.
    let (first, last) = (shifted[1], shifted[shifted.len() - 1]);
    let rate = (last.1 / first.1).ln() / (last.0 - first.0);
    eprintln!("decay rate {rate:.4} 1/s with shifting, exact {b:.4} ({:+.2}%)", 100.0 * (rate / b - 1.0));
    for (t, u, exact) in &shifted {
        let e = u / exact - 1.0;
        assert!(
            e.abs() < 0.02,
            "with shifting at t = {t:.3}: u_max {u:.5} against {exact:.5} ({:+.2}%)",
            100.0 * e
        );
    }
    let (t, u0, exact) = plain[plain.len() - 1];
    assert!(
        u0 < 0.5 * exact,
        "without shifting at t = {t:.3}: u_max {u0:.5}, exact {exact:.5}: no breakdown?"
    );
}
