//! The wall models against exact results, and the boundary-layer artefact they leave
//! (issue 4; docs/boundaries.md). Every test runs each model through the same case, changing
//! only the `boundary` field, and prints what every model gave, so the numbers in the docs
//! can be checked with `cargo test --release -p sph-cases --test boundaries -- --nocapture`.

mod common;

use sph_cases::artefact::{self, POISEUILLE_TIMES};
use sph_cases::case::{BoundaryName, Case};
use sph_core::ParticleKind;

/// The series solution reproduces the reference table (copied from ../shared/validation with
/// its provenance header).
#[test]
fn poiseuille_series_matches_the_reference_table() {
    let path = common::root().join("tests/data/analytical_poiseuille_startup_morris1997.csv");
    let table = sph_io::CsvTable::read(&path).expect("reference table");
    let (header, rows) = (table.header, table.rows);
    let times: Vec<Option<f64>> = header
        .iter()
        .map(|h| h.strip_prefix("u_t").and_then(|t| t.strip_suffix('s')).and_then(|t| t.parse().ok()))
        .collect();
    let mut checked = 0;
    for row in &rows {
        let y = row[0];
        for (k, t) in times.iter().enumerate() {
            if let Some(t) = t {
                let u = sph_analysis::poiseuille::poiseuille_velocity(y, *t, 1e-3, 1e-6, 1e-4);
                assert!((u - row[k]).abs() < 1e-4 * 1.25e-5, "y = {y}, t = {t}: {u} vs {}", row[k]);
                checked += 1;
            }
        }
    }
    assert!(checked >= 100, "only {checked} values compared");
}

/// Start-up Poiseuille flow (Morris et al. 1997) at L/dp = 20: the relative L2 error of the
/// velocity profile is at most 2% at t = 0.1, 0.5 and 1 s for mDBC and Adami. The dynamic
/// boundary and the repulsive force are reported, not bounded: the first puts the no-slip
/// line at the first wall layer (a wider channel), the second is frictionless.
#[test]
fn poiseuille_velocity_error_of_each_wall_model() {
    let case = common::case("poiseuille_2d.ron");
    for model in BoundaryName::ALL {
        let errors = artefact::run_channel(&artefact::with_boundary(&case, model)).expect("channel runs");
        println!(
            "Poiseuille {:>8}: L2 error {}",
            model.as_str(),
            POISEUILLE_TIMES
                .iter()
                .zip(errors)
                .map(|(t, e)| format!("t = {t} s: {:.2}%", 100.0 * e))
                .collect::<Vec<_>>()
                .join(", ")
        );
        if matches!(model, BoundaryName::Mdbc | BoundaryName::Adami) {
            for (t, e) in POISEUILLE_TIMES.iter().zip(errors) {
                assert!(e <= 0.02, "{}: L2 error {:.2}% at t = {t} s > 2%", model.as_str(), 100.0 * e);
            }
        }
    }
}

/// The same start-up flow in 3D (issue 19): cases/poiseuille_2d.ron made a slab periodic in x
/// and y (16 dp each way, just over the 3 search radii a period needs) with the walls normal
/// to z, 5,120 fluid particles. The 3D viscous operator, its kernel gradient and the walls'
/// mirrored velocities must give the 2D case's accuracy: the L2 error within 2% at each time,
/// as in 2D. By t = 1 s (one diffusion time L^2 / nu) the profile is within 1e-4 of the steady
/// parabola, whose speed is F L^2 / (8 nu): a 5% wrong viscosity moves it by 5% and fails
/// this, as would the 2D value of a dimension-dependent factor. Adami walls in CI (about a
/// minute), mDBC with `-- --ignored`.
#[test]
fn poiseuille_in_3d_has_the_accuracy_of_2d() {
    check_poiseuille_3d(BoundaryName::Adami);
}

/// [`poiseuille_in_3d_has_the_accuracy_of_2d`] with mDBC walls.
#[test]
#[ignore]
fn poiseuille_in_3d_with_mdbc_walls() {
    check_poiseuille_3d(BoundaryName::Mdbc);
}

fn check_poiseuille_3d(model: BoundaryName) {
    let to_3d = [
        ("dimension: 2,", "dimension: 3,"),
        ("gravity: [1.0e-4, 0.0],", "gravity: [1.0e-4, 0.0, 0.0],"),
        ("tank_min: [0.0, 0.0],", "tank_min: [0.0, 0.0, 0.0],"),
        ("tank_max: [8.0e-4, 1.0e-3],", "tank_max: [8.0e-4, 8.0e-4, 1.0e-3],"),
        ("periodic: Some([true, false]),", "periodic: Some([true, true, false]),"),
        (
            "FluidBlock(min: [0.0, 0.0], max: [8.0e-4, 1.0e-3])",
            "FluidBlock(min: [0.0, 0.0, 0.0], max: [8.0e-4, 8.0e-4, 1.0e-3])",
        ),
    ];
    let case = common::case_edited("poiseuille_2d.ron", &to_3d);
    let errors = artefact::run_channel(&artefact::with_boundary(&case, model)).expect("3D channel runs");
    println!("3D Poiseuille {:>8}: L2 errors {:.4?}", model.as_str(), errors);
    for (t, e) in POISEUILLE_TIMES.iter().zip(errors) {
        assert!(e <= 0.02, "{}: L2 error {:.2}% at t = {t} s > 2%", model.as_str(), 100.0 * e);
    }
}

/// Still tank, H/dp = 40, settled for 1 s: the time-averaged fluid pressure interpolated to
/// the wall surface is hydrostatic within 2% (RMS over the probes, relative to rho0 g H) for
/// mDBC and Adami; the tank walls show no gap (|G| < 0.3) for every model but the repulsive
/// force, whose G is reported.
#[test]
fn still_tank_wall_pressure_of_each_wall_model() {
    let case = common::case("still_water_2d.ron");
    for model in BoundaryName::ALL {
        let m = artefact::run_tank(&artefact::with_boundary(&case, model)).expect("tank runs");
        let g = m.surfaces[0].gap_ratio;
        println!(
            "still tank {:>8}: e_p = {:.2}% over {} probes, wall gap ratio G = {g:.3}",
            model.as_str(),
            100.0 * m.pressure_error,
            m.probes
        );
        assert!(m.probes > 100, "too few probes: {}", m.probes);
        if matches!(model, BoundaryName::Mdbc | BoundaryName::Adami) {
            assert!(
                m.pressure_error <= 0.02,
                "{}: e_p = {:.2}% > 2%",
                model.as_str(),
                100.0 * m.pressure_error
            );
        }
        if model != BoundaryName::Monaghan {
            assert!(g.abs() < 0.3, "{}: tank-wall G = {g}", model.as_str());
        }
    }
}

/// Bodies at rest in still water (H/dp = 50, averaged over 0.45..0.6 s to keep CI short; the
/// docs' table runs 1 s): the gap ratio of mDBC and Adami around the cylinder and the
/// NACA 0012 is below that of the dynamic boundary, and below 0.3.
#[test]
fn body_gap_ratio_of_mdbc_and_adami_is_below_dynamic() {
    let mut case = common::case("artefact_bodies_2d.ron");
    case.end_time = 0.6;
    let mut gaps = Vec::new();
    for model in [BoundaryName::Dynamic, BoundaryName::Mdbc, BoundaryName::Adami] {
        let m = artefact::run_tank(&artefact::with_boundary(&case, model)).expect("tank runs");
        for s in m.surfaces.iter().skip(1) {
            println!(
                "bodies {:>8}: {}: G = {:.3}, t_eff/t = {:.3}",
                model.as_str(),
                s.surface,
                s.gap_ratio,
                s.thickness_ratio.unwrap_or(f64::NAN)
            );
        }
        gaps.push(m.surfaces.iter().skip(1).map(|s| s.gap_ratio).collect::<Vec<_>>());
    }
    assert_eq!(gaps[0].len(), 2, "a cylinder and a foil");
    for (k, name) in ["Mdbc", "Adami"].iter().enumerate() {
        for (b, (&g, &g_dbc)) in gaps[k + 1].iter().zip(&gaps[0]).enumerate() {
            assert!(g < g_dbc, "{name}: body {b} G = {g:.3} not below the dynamic boundary's {g_dbc:.3}");
            assert!(g < 0.3, "{name}: body {b} G = {g:.3} >= 0.3");
        }
    }
}

/// A dam break in a short tank (4a long, H/dp = 20) hits the far wall and runs up it; at no
/// step does any fluid particle centre get on or behind a wall surface, for every model.
#[test]
fn dam_break_impact_never_leaks_through_a_wall() {
    let base = common::case("dam_break_2d.ron");
    let a = 0.05715;
    let mut case: Case = base.clone();
    case.dp = a / 20.0;
    case.end_time = 0.4;
    case.geometry.tank_max = vec![4.0 * a, 4.0 * a];
    case.front = None;
    case.validation = None;
    case.gauges.clear();
    case.validate().expect("valid leak case");
    let (x0, y0, x1) = (case.geometry.tank_min[0], case.geometry.tank_min[1], case.geometry.tank_max[0]);
    let mut failures = Vec::new();
    for model in BoundaryName::ALL {
        let c = artefact::with_boundary(&case, model);
        let (mut solver, _) = sph_cases::build::solver::<2>(&c).expect("builds");
        let (mut steps, mut closest, mut when) = (0u64, f64::INFINITY, 0.0);
        let mut stopped = None;
        while solver.time() < c.end_time {
            if let Err(e) = solver.step() {
                stopped = Some(e.to_string());
                break;
            }
            steps += 1;
            let p = solver.particles();
            for (x, k) in p.positions().iter().zip(p.kinds()) {
                if *k == ParticleKind::Fluid {
                    let d = (x[0] - x0).min(x1 - x[0]).min(x[1] - y0);
                    if d < closest {
                        (closest, when) = (d, solver.time());
                    }
                }
            }
        }
        println!(
            "leak test {:>8}: {steps} steps to t = {:.3} s, closest approach of a fluid centre to a wall \
             surface {:.4} dp (at t = {when:.3} s){}",
            model.as_str(),
            solver.time(),
            closest / c.dp,
            stopped.as_ref().map_or(String::new(), |e| format!("; stopped: {e}"))
        );
        if closest <= 0.0 || stopped.is_some() {
            failures.push(format!(
                "{}: {:.4} dp at t = {when:.3} s {stopped:?}",
                model.as_str(),
                closest / c.dp
            ));
        }
    }
    assert!(failures.is_empty(), "fluid on or behind a wall surface: {failures:?}");
}

/// Steps `case` with `steps` at most, checking after each step that no fluid particle centre
/// is inside a body (its signed distance to the body's surface below zero). Returns the
/// closest approach to a body surface, in dp, and the time the run reached.
fn closest_approach_to_bodies(case: &Case) -> (f64, f64) {
    let shapes = case.body_shapes().expect("body shapes");
    let (mut solver, _) = sph_cases::build::solver::<2>(case).expect("builds");
    let mut closest = f64::INFINITY;
    while solver.time() < case.end_time {
        if let Err(e) = solver.step() {
            panic!("{}: stopped at t = {:.4} s: {e}", case.name, solver.time());
        }
        let p = solver.particles();
        for (x, k) in p.positions().iter().zip(p.kinds()) {
            if *k == ParticleKind::Fluid {
                for s in &shapes {
                    closest = closest.min(s.signed_distance(x));
                }
            }
        }
        assert!(closest > 0.0, "{}: a fluid particle inside a body at t = {:.4} s", case.name, solver.time());
    }
    (closest / case.dp, solver.time())
}

/// Monaghan & Kos's repulsive walls hold cylinders (issue 16): a body's points push the fluid
/// on their own side only, the side of the nearest point the fluid is in front of. The still
/// tank's cylinder (D/dp = 10) runs to 0.3 s and the Re = 20 cylinder of the towing tank
/// (D/dp = 6) to 1 s of flow, 10 D of travel past it, without a fluid centre getting inside
/// the body. A NACA section is refused by the case validator, with the reason: near its
/// trailing edge it is thinner than the kernel support, fluid got into it and the run went
/// unstable within 0.03 s.
#[test]
fn monaghan_walls_hold_cylinders_and_refuse_foils() {
    let bodies = artefact::with_boundary(&common::case("artefact_bodies_2d.ron"), BoundaryName::Monaghan);
    let err = bodies.validate().expect_err("Monaghan with a NACA section is refused").to_string();
    assert!(
        err.contains("boundary") && err.contains("geometry.bodies[1]") && err.contains("trailing edge"),
        "{err}"
    );
    let mut tank = bodies.clone();
    tank.geometry.bodies.truncate(1);
    tank.end_time = 0.3;
    tank.validate().expect("Monaghan runs a cylinder");
    let (closest, t) = closest_approach_to_bodies(&tank);
    println!(
        "monaghan cylinder at rest: to t = {t:.3} s, closest fluid centre {closest:.3} dp from its surface"
    );
    let sets = [("dp".to_string(), "0.016666666666666666".to_string())];
    let stream =
        Case::from_file_with(&common::root().join("cases/cylinder_re20_2d.ron"), &sets).expect("case");
    let mut stream = artefact::with_boundary(&stream, BoundaryName::Monaghan);
    stream.end_time = 1.0;
    stream.validate().expect("Monaghan runs a cylinder in a stream");
    let (closest, t) = closest_approach_to_bodies(&stream);
    println!("monaghan cylinder in a stream: to t = {t:.3} s, closest fluid centre {closest:.3} dp from its surface");
}
