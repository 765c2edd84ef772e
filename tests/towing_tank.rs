//! The numerical towing tank (issue 5): a free-surface current, a closed channel, the drag
//! of a cylinder at Re = 20 and (issue 19) of a sphere at Re = 20 in 3D, each through the
//! inlet and outlet buffer zones.

mod common;

use sph_cases::case::{BoundaryName, Case};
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

/// cases/sphere_re20_3d.ron in the tank CI runs: 5 D x 5 D across (frontal area 3.1% of the
/// cell), the inlet 4 D upstream of the centre and the outlet 5 D downstream, D / dp = 4
/// (14,368 fluid particles, 32 on the sphere), to `end` s, with the lattice walls (the case
/// file's conforming layers at R = 2 dp are 33 particles laid at random, and their asymmetry
/// gives a side force of 2.6% of the drag, over the 2% the check allows; docs/validation.md).
fn sphere_in_the_ci_tank(end: &str) -> Case {
    let end = format!("end_time: {end}");
    let cut = [
        ("dp: 0.016666666666666666", "dp: 0.025"),
        ("tank_min: [-0.1, 0.0, 0.0]", "tank_min: [0.0, 0.0, 0.0]"),
        ("tank_max: [1.4, 0.6, 0.6]", "tank_max: [1.1, 0.5, 0.5]"),
        ("centre: [0.5083333333333333, 0.3, 0.3]", "centre: [0.5, 0.25, 0.25]"),
        ("min: [0.0, 0.0, 0.0], max: [1.3, 0.6, 0.6]", "min: [0.1, 0.0, 0.0], max: [1.0, 0.5, 0.5]"),
        ("point: [0.0, 0.3, 0.3]", "point: [0.1, 0.25, 0.25]"),
        ("point: [1.3, 0.3, 0.3]", "point: [1.0, 0.25, 0.25]"),
        ("level: 0.6", "level: 0.5"),
        ("end_time: 1.0", end.as_str()),
        ("solid_walls: Some(Conforming)", "solid_walls: None"),
    ];
    common::case_edited("sphere_re20_3d.ron", &cut)
}

/// The drag report's checks for a sphere at Re = 20: the stream it is in, C_d within `bound`
/// of Schiller and Naumann's 24/Re (1 + 0.15 Re^0.687) = 2.609, no side force, and a settled
/// value (the two halves of the last `settle` seconds agree within 3%).
fn check_sphere(r: &sph_analysis::towing::DragReport, end: f64, settle: f64, bound: f64) {
    let re: f64 = 20.0;
    let reference = 24.0 / re * (1.0 + 0.15 * re.powf(0.687));
    assert!((reference - 2.609).abs() < 1e-3, "Schiller-Naumann at Re = 20: {reference}");
    eprintln!(
        "sphere in a stream of {:.4} m/s upstream (Re = {:.2}), blockage {:.4}: C_d = {:.4} ({:+.1}% from {reference:.3}), C_side = {:.4}",
        r.upstream_speed,
        r.reynolds,
        r.blockage,
        r.cd,
        100.0 * (r.cd / reference - 1.0),
        r.cl
    );
    // By continuity the mean speed across the periodic cell is the inflow's, to the fluid's
    // compression at Mach 0.1 and the sampling of one slab of particles (as for the cylinder).
    assert!((r.reynolds / re - 1.0).abs() < 0.02, "Re of the measured stream {:.3}", r.reynolds);
    let error = (r.cd / reference - 1.0).abs();
    assert!(error <= bound, "C_d = {:.4}, {:.1}% from {reference:.3}", r.cd, 100.0 * error);
    assert!(r.cl.abs() < 0.02 * r.cd, "side force coefficient {:.4}", r.cl);
    let mean = |a: f64, b: f64| {
        let w: Vec<f64> =
            r.series.iter().filter(|(t, _)| *t > a + 1e-9 && *t <= b + 1e-9).map(|s| s.1).collect();
        w.iter().sum::<f64>() / w.len() as f64
    };
    let (early, late) = (mean(end - settle, end - 0.5 * settle), mean(end - 0.5 * settle, end));
    assert!((early / late - 1.0).abs() < 0.03, "C_d still moving: {early:.4} then {late:.4}");
}

/// Flow past a sphere at Re = 20 in the 3D towing tank (issue 19), the CI version: D / dp = 4
/// in a periodic cell 5 D across, to 1.2 s (12 D / U), C_d averaged over 0.6-1.2 s within 10%
/// of the Schiller-Naumann correlation's 2.61 for an unbounded stream. The 10% is the issue's:
/// the correlation itself is within about 5% of the measurements at this Re (Clift, Grace &
/// Weber 1978), and the rest allows for the confinement of a periodic cell whose frontal area
/// ratio is 3.1% (docs/validation.md has the domain and resolution sweep). A sign error in the
/// viscous force or a lost pressure term moves C_d by far more than 10%; a 5% wrong viscosity
/// moves it by only 3%, and is the 3D Poiseuille test's to catch (tests/boundaries.rs).
///
/// It also measures the boundary-layer artefact in flow on the last state: the gap ratio
/// around the sphere within 0.3, the bound the 2D tests put on the mirroring wall models.
#[test]
fn sphere_at_re_20_has_the_drag_of_schiller_and_naumann() {
    check_sphere_model(BoundaryName::Adami, 0.3);
}

/// The CI sphere with the other wall models (`-- --ignored`; 3 minutes each): mDBC must meet
/// the drag and gap bounds of Adami; the dynamic boundary's figures are reported (in 2D its gap
/// comes from the flow and is not bounded, docs/boundaries.md).
#[test]
#[ignore]
fn sphere_at_re_20_with_mdbc_and_dynamic_walls() {
    check_sphere_model(BoundaryName::Mdbc, 0.3);
    check_sphere_model(BoundaryName::Dynamic, f64::INFINITY);
}

/// Runs the CI sphere with wall model `boundary` and checks its drag, and its gap ratio against
/// `gap_bound`.
fn check_sphere_model(model: BoundaryName, gap_bound: f64) {
    let mut case = sphere_in_the_ci_tank("1.2");
    let boundary = model.as_str();
    case.boundary = model;
    if model == BoundaryName::Dynamic {
        // Its wall particles take no slip condition.
        case.wall_slip = None;
    }
    let (r, gaps) = towing::run_drag_and_gaps(&case, 0.6).expect("the sphere runs");
    let sphere = &gaps.surfaces[0];
    eprintln!(
        "{boundary}: gap ratio G = {:.3}, t_eff/t = {:.3}; by facing {:?}",
        sphere.gap_ratio,
        sphere.thickness_ratio.unwrap_or(f64::NAN),
        gaps.bins
            .iter()
            .map(|b| (b.bin.as_str(), (b.gap_ratio * 1000.0).round() / 1000.0, b.samples))
            .collect::<Vec<_>>()
    );
    check_sphere(&r, 1.2, 0.4, 0.10);
    assert!(sphere.gap_ratio.abs() < gap_bound, "{boundary}: G = {}", sphere.gap_ratio);
}

/// The case file itself, D / dp = 6 in a cell 6 D across with the inlet 5 D upstream, its
/// conforming walls, to 1 s, C_d over 0.6-1 s (21 minutes on two cores). Measured 2.680,
/// +2.7% from the correlation (2026-12-25). With the lattice walls it was 2.885, +10.6%, and
/// failed: the lattice's staircase ball raised the pressure part by a fifth
/// (docs/validation.md).
#[test]
#[ignore]
fn sphere_at_re_20_at_the_case_resolution() {
    let case = case_with("sphere_re20_3d.ron", &[]);
    let r = towing::run_drag(&case, 0.4).expect("the sphere runs");
    check_sphere(&r, 1.0, 0.4, 0.10);
}

/// The load on a body is the integral of the fluid's pair forces on its particles: for a
/// cylinder at rest in still water it is Archimedes' buoyancy rho0 g pi R^2 upwards (per metre
/// of span) and no horizontal force. A still tank 0.4 m x 0.2 m with a cylinder R = 0.03 m
/// whose centre is 0.12 m deep, R / dp = 6; loads averaged over 0.3-0.5 s. The wall models
/// that mirror the fluid come within 5%; dynamic boundary particles, whose gap makes the body
/// look larger, overestimate it more.
#[test]
fn a_submerged_cylinder_at_rest_feels_its_buoyancy() {
    let mut errors = Vec::new();
    for (boundary, bound) in [("Adami", 0.05), ("Mdbc", 0.05), ("Dynamic", 0.10)] {
        let case = common::case_edited(
            "still_water_2d.ron",
            &[
                ("boundary: Dynamic,", &format!("boundary: {boundary},")),
                ("end_time: 1.0,", "end_time: 0.5,"),
                (
                    "tank_max: [0.4, 0.3],",
                    "tank_max: [0.4, 0.3],\n        bodies: [Cylinder(centre: [0.2, 0.08], radius: 0.03)],",
                ),
            ],
        );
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
