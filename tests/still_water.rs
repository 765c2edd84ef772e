//! Still water in a 2D tank (cases/still_water_2d.ron): after settling, the pressure is
//! hydrostatic, the water is at rest, no particle has crossed a wall, and every particle of
//! the start is still there, once.

mod common;

use sph_cases::build;
use sph_core::ParticleKind;

#[test]
fn still_water_stays_hydrostatic_and_at_rest() {
    let case = common::case("still_water_2d.ron");
    let (mut solver, info) = build::solver::<2>(&case).unwrap();
    let ids0 = common::sorted_ids(solver.particles());
    let (rho0, g, dp, h) = (case.rho0, case.gravity_magnitude(), case.dp, case.h());
    let depth = case.geometry.fluid[0].max[1];
    let width = case.geometry.tank_max[0];
    // Settle, then average the pressure over the last 0.2 s to remove acoustic ripples.
    let (t_end, t_avg) = (case.end_time, case.end_time - 0.2);
    let (bins, speed_max) = common::settle_and_average(&mut solver, depth, dp, t_end, t_avg);
    let p = solver.particles();
    // No particle lost, duplicated or mixed up by the reordering: the ids are those of the start.
    assert_eq!(common::sorted_ids(p), ids0, "the particles at the end are not those of the start");
    // No fluid particle inside or beyond a wall.
    for (x, &k) in p.positions().iter().zip(p.kinds()) {
        if k == ParticleKind::Fluid {
            assert!(x.x > 0.0 && x.x < width && x.y > 0.0, "fluid particle at {x:?} is in a wall");
        }
    }
    // The free surface (top of the fluid) after settling, from the largest fluid height.
    let top = common::fluid_top(p, dp);
    eprintln!("{} fluid particles, settled surface {top:.5} m (filled to {depth} m)", info.fluid);
    let worst = bins.worst_error(top, h, rho0, g);
    eprintln!("worst bin error {:.2}%, peak speed {speed_max:.4e} m/s", 100.0 * worst);
    assert!(worst < 0.03, "hydrostatic pressure error {:.2}% exceeds 3%", 100.0 * worst);
    let limit = 0.01 * (g * depth).sqrt();
    assert!(
        speed_max < limit,
        "peak speed {speed_max} m/s over the last 0.2 s exceeds 1% of sqrt(gH) = {limit}"
    );
}
