//! The numerical towing tank (issue 5): a free-surface current, a closed channel and the drag
//! of a cylinder at Re = 20, each through the inlet and outlet buffer zones.

mod common;

use sph_cases::case::Case;
use sph_cases::towing;

use common::case_with;

/// U = 0.8 m/s over 0.5 m in a 4 m tank, at dp = 0.05 m (10 particles over the depth), for
/// five flow-through times after 2 s of start-up, with Fourtakas density diffusion. The mean
/// mass of the last flow-through may stray 1% from the start here: the level falls 2-3 mm
/// (dp/20) along the tank with or without diffusion at this resolution, half as much at dp/2
/// (docs/towing_tank.md), and one column of particles is 1.25% of the mass. With the paper's
/// hydrostatic reference of the diffusion the mean mass fell 1.44%, which fails this.
#[test]
fn free_surface_current_keeps_its_depth_flux_mass_and_speed() {
    check_current(&case_with("current_2d.ron", &[("dp", "0.05")]), 0.01);
}

/// The same at the case's own resolution, dp = 0.025 m (about 6 min on 2 cores): the mean
/// mass of the last flow-through within 0.3% of the start (issue 16).
#[test]
#[ignore]
fn free_surface_current_at_the_case_resolution() {
    check_current(&case_with("current_2d.ron", &[]), 0.003);
}

/// The 3D towing tank (issue 19): cases/current_3d.ron, U = 0.8 m/s over 0.5 m, 1 m between
/// the planes, periodic across, at dp = 0.05 m (10 particles over the depth, as the 2D test),
/// for three flow-through times after 2 s of start-up (the case's five behind `--ignored`).
/// The depth and speed bounds are the 2D ones. Two differ, for reasons of the short tank: an
/// inlet column is dp / L = 5% of a flow-through's mass here (1.25% in the 2D tank), so the
/// fluxes over the last flow-through may differ by one column more than the 2D 1%; and the
/// mean mass is bounded by the depth bound, dp / 4 over the depth (2.5%): the level, not the
/// books, sets it.
#[test]
fn free_surface_current_in_3d_keeps_its_depth_flux_mass_and_speed() {
    let case = case_with("current_3d.ron", &[("end_time", "5.75")]);
    check_current_with(&case, 0.25 * case.dp / 0.5, 0.01 + case.dp / 1.0, 3);
}

/// The same for the case's five flow-through times (about 2 minutes on 2 cores).
#[test]
#[ignore]
fn free_surface_current_in_3d_for_five_flow_through_times() {
    let case = case_with("current_3d.ron", &[]);
    check_current_with(&case, 0.25 * case.dp / 0.5, 0.01 + case.dp / 1.0, 5);
}

fn check_current(case: &Case, mass_bound: f64) {
    check_current_with(case, mass_bound, 0.01, 5);
}

fn check_current_with(case: &Case, mass_bound: f64, flux_bound: f64, flow_throughs: u32) {
    let r = towing::run_current(case).expect("the current runs");
    eprintln!("{r:#?}");
    assert!(
        case.end_time >= 2.0 + flow_throughs as f64 * r.flow_through - 1e-9,
        "{flow_throughs} flow-through times after start-up"
    );
    assert!(
        matches!(case.density_diffusion, sph_cases::case::DiffusionConfig::Fourtakas { .. }),
        "the current runs with density diffusion"
    );
    // The level of every station within dp/4 of the inlet's (issue 16).
    let depth_bound = 0.25 * case.dp;
    assert!(
        r.depth_error <= depth_bound,
        "depth error {} m > {depth_bound} m: {:?}",
        r.depth_error,
        r.stations
    );
    let imbalance = (r.flux_in - r.flux_out).abs() / r.flux_in;
    assert!(
        imbalance <= flux_bound,
        "flux in {} vs out {} kg/s (2D: per metre): {:.2}%",
        r.flux_in,
        r.flux_out,
        100.0 * imbalance
    );
    // 2D: per metre of span; 3D: over the width of the tank.
    let width = if case.dimension == 3 { case.geometry.tank_max[1] - case.geometry.tank_min[1] } else { 1.0 };
    let expected = case.rho0 * r.speed * r.depth * width;
    assert!((r.flux_in / expected - 1.0).abs() < 0.02, "inflow {} vs rho0 U d = {expected}", r.flux_in);
    assert!(
        r.mass_mean_deviation.abs() <= mass_bound,
        "mean fluid mass strayed {:.2}% from its start",
        100.0 * r.mass_mean_deviation
    );
    let u_error = (r.mid_velocity / r.speed - 1.0).abs();
    assert!(
        u_error <= 0.02,
        "mid-depth velocity {} m/s vs U = {}: {:.2}%",
        r.mid_velocity,
        r.speed,
        100.0 * u_error
    );
    assert!(
        r.created > 1000 && r.removed > 1000,
        "particles flow through: {} created, {} removed",
        r.created,
        r.removed
    );
}

/// Uniform flow through a closed channel, no gravity: the mean pressure stays put.
#[test]
fn closed_channel_has_no_pressure_drift() {
    let case = case_with("closed_channel_2d.ron", &[("dp", "0.05")]);
    let r = towing::run_closed_channel(&case).expect("the channel runs");
    eprintln!(
        "closed channel: drift {:.3} Pa = {:.4}% of rho0 U^2, mass {} -> {}",
        r.drift,
        100.0 * r.drift_ratio,
        r.mass_start,
        r.mass_end
    );
    assert!(r.pressure.len() > 100);
    assert!(
        r.drift_ratio <= 0.01,
        "mean pressure drifted {} Pa, {:.3}% of rho0 U^2",
        r.drift,
        100.0 * r.drift_ratio
    );
    assert!((r.mass_end / r.mass_start - 1.0).abs() < 1e-3, "mass {} -> {}", r.mass_start, r.mass_end);
}

/// Flow past a cylinder at Re = 20, D / dp = 6, blockage 0.05 (a periodic row 20 D apart),
/// inflow 15 D upstream: C_d within 10% of Dennis & Chang's 2.045 (unbounded), averaged over
/// t = 2.5-4 s (25-40 D / U), and no lift.
#[test]
fn cylinder_at_re_20_has_the_drag_of_dennis_and_chang() {
    let case = case_with("cylinder_re20_2d.ron", &[("dp", "0.016666666666666666")]);
    let r = towing::run_drag(&case, 1.5).expect("the cylinder runs");
    eprintln!(
        "cylinder in a stream of {:.4} m/s 10 D upstream (Re = {:.2}), blockage {:.3}: C_d = {:.4}, C_l = {:.4}",
        r.upstream_speed, r.reynolds, r.blockage, r.cd, r.cl
    );
    // The body sits in the stream the case asks for: by continuity the mean speed across the
    // periodic channel is the inflow's U = 1 m/s, to the fluid's compression (Mach 0.1:
    // 0.5%) and the sampling of one strip of particles; 2% takes both, and a wrong inflow
    // (the ramp, a lost column of buffers) would not pass.
    assert!((r.reynolds / 20.0 - 1.0).abs() < 0.02, "Re of the measured stream {:.3}", r.reynolds);
    let error = (r.cd / 2.045 - 1.0).abs();
    assert!(error <= 0.10, "C_d = {:.4}, {:.1}% from 2.045", r.cd, 100.0 * error);
    assert!(r.cl.abs() < 0.02 * r.cd, "C_l = {:.4}", r.cl);
    // The coefficient has settled: the last two half-seconds agree within 3%.
    let half = |a: f64, b: f64| {
        let w: Vec<f64> = r.series.iter().filter(|(t, _)| *t > a && *t <= b).map(|s| s.1).collect();
        w.iter().sum::<f64>() / w.len() as f64
    };
    let (early, late) = (half(3.0, 3.5), half(3.5, 4.0));
    assert!((early / late - 1.0).abs() < 0.03, "C_d still moving: {early:.4} then {late:.4}");
}

/// The load on a body is the integral of the fluid's pair forces on its particles: for a
/// cylinder at rest in still water it is Archimedes' buoyancy rho0 g pi R^2 upwards (per metre
/// of span) and no horizontal force. A still tank 0.4 m x 0.2 m with a cylinder R = 0.03 m
/// whose centre is 0.12 m deep, R / dp = 6; loads averaged over 0.3-0.5 s. The wall models
/// that mirror the fluid come within 5%; dynamic boundary particles, whose gap makes the body
/// look larger, overestimate it more.
#[test]
fn a_submerged_cylinder_at_rest_feels_its_buoyancy() {
    let text = std::fs::read_to_string(common::root().join("cases/still_water_2d.ron")).unwrap();
    let mut errors = Vec::new();
    for (boundary, bound) in [("Adami", 0.05), ("Mdbc", 0.05), ("Dynamic", 0.10)] {
        let t = text
            .replace("boundary: Dynamic,", &format!("boundary: {boundary},"))
            .replace("end_time: 1.0,", "end_time: 0.5,")
            .replace(
                "tank_max: [0.4, 0.3],",
                "tank_max: [0.4, 0.3],\n        bodies: [Cylinder(centre: [0.2, 0.08], radius: 0.03)],",
            );
        let case = Case::from_ron(&t).unwrap();
        let (mut solver, _) = sph_cases::build::solver::<2>(&case).unwrap();
        let (mut impulse, mut parts, mut span) = ([0.0; 2], [0.0; 2], 0.0);
        while solver.time() < case.end_time {
            solver.step().unwrap();
            if solver.time() > 0.3 {
                let load = solver.model().body_loads().unwrap()[0];
                let dt = solver.last_dt();
                impulse[0] += load.force[0] * dt;
                impulse[1] += load.force[1] * dt;
                parts[0] += load.pressure[1] * dt;
                parts[1] += load.viscous[1] * dt;
                span += dt;
            }
        }
        let (fx, fy) = (impulse[0] / span, impulse[1] / span);
        let (pressure, viscous) = (parts[0] / span, parts[1] / span);
        let buoyancy = 1000.0 * 9.81 * std::f64::consts::PI * 0.03 * 0.03;
        eprintln!(
            "{boundary}: F = ({fx:.4}, {fy:.4}) N/m, buoyancy {buoyancy:.4} N/m, error {:.2}%",
            100.0 * (fy / buoyancy - 1.0)
        );
        eprintln!("{boundary}: vertical pressure part {pressure:.4} N/m, viscous part {viscous:.2e} N/m");
        assert!((fy / buoyancy - 1.0).abs() < bound, "{boundary}: lift {fy} vs buoyancy {buoyancy}");
        // At rest the time-mean viscous force vanishes: the load is the pressure's.
        assert!(viscous.abs() < 0.01 * buoyancy, "{boundary}: viscous part {viscous} N/m");
        assert!((pressure / buoyancy - 1.0).abs() < bound, "{boundary}: pressure part {pressure}");
        assert!(fx.abs() < 0.02 * buoyancy, "{boundary}: horizontal force {fx}");
        errors.push(fy / buoyancy - 1.0);
    }
    assert!(errors[2] > errors[0].max(errors[1]), "the dynamic boundary's gap shows: {errors:?}");
}
