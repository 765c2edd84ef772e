//! 3D validation of the parts (issue 19): still water is hydrostatic in 3D as in 2D, and a
//! sphere at rest under water feels Archimedes' buoyancy through the body-load sums.

mod common;

use sph_core::ParticleKind;

/// The 3D still tank of cases/still_water_3d.ron made deeper (0.1 m x 0.1 m, water 0.14 m at
/// dp = 0.01 m, h = 1.5 dp) so that the bins below the surface layer are several: after 1 s the
/// pressure averaged over the last 0.2 s is within 3% of rho0 g (top - z) in every bin below
/// the surface layer, as in 2D, the peak speed over that time is below 1% of sqrt(gH), no
/// fluid particle is in a wall and every particle of the start is still there.
#[test]
fn still_water_in_3d_is_hydrostatic_and_at_rest() {
    let case = common::case_edited(
        "still_water_3d.ron",
        &[
            ("tank_max: [0.1, 0.1, 0.1]", "tank_max: [0.1, 0.1, 0.16]"),
            ("max: [0.1, 0.1, 0.06]", "max: [0.1, 0.1, 0.14]"),
            ("TimesGravitySpeed(10.0, 0.06)", "TimesGravitySpeed(10.0, 0.14)"),
            ("end_time: 0.2,", "end_time: 1.0,"),
            // h = 1.3 dp leaves the 3D tank ringing at a few per cent of sqrt(gH) at the surface
            // (peak speeds 0.015-0.025 m/s over 1 s); h = 1.5 dp, as the 2D still tank has, settles.
            ("h_over_dp: 1.3,", "h_over_dp: 1.5,"),
        ],
    );
    let (mut solver, info) = sph_cases::build::solver::<3>(&case).unwrap();
    let ids0 = common::sorted_ids(solver.particles());
    let (rho0, g, dp, h) = (case.rho0, case.gravity_magnitude(), case.dp, case.h());
    let depth = 0.14;
    let (bins, speed_max) =
        common::settle_and_average(&mut solver, depth, dp, case.end_time, case.end_time - 0.2);
    let p = solver.particles();
    assert_eq!(common::sorted_ids(p), ids0, "the particles at the end are not those of the start");
    for (x, &k) in p.positions().iter().zip(p.kinds()) {
        if k == ParticleKind::Fluid {
            assert!(
                x.x > 0.0 && x.x < 0.1 && x.y > 0.0 && x.y < 0.1 && x.z > 0.0,
                "fluid particle at {x:?} is in a wall"
            );
        }
    }
    let top = common::fluid_top(p, dp);
    eprintln!("{} fluid + {} wall particles, settled surface {top:.5} m", info.fluid, info.boundary);
    let worst = bins.worst_error(top, h, rho0, g);
    eprintln!("worst bin error {:.2}%, peak speed {speed_max:.4e} m/s", 100.0 * worst);
    assert!(worst < 0.03, "hydrostatic pressure error {:.2}% exceeds 3%", 100.0 * worst);
    let limit = 0.01 * (g * depth).sqrt();
    assert!(speed_max < limit, "peak speed {speed_max} m/s exceeds 1% of sqrt(gH) = {limit}");
}

/// A sphere R = 0.04 m (R/dp = 4) at rest with its centre 0.07 m deep in a still tank
/// 0.16 m x 0.16 m, water 0.14 m deep. With the lattice walls the fluid keeps every lattice
/// point outside the sphere, and the body the fluid sees is the volume of the lattice cells it
/// gave up, V_l = (points removed) dp^3; with conforming layers (`solid_walls: Conforming`) it
/// is the sphere itself, 4/3 pi R^3. Archimedes: the load is rho0 g V upwards. The bound, 2%,
/// is the weak compressibility (the density at the sphere is up to 1% above rho0 at
/// c0 = 10 sqrt(gH)) and the boundary's offset, a small fraction of dp over the surface (0.1 dp
/// would be 7% at R/dp = 4). V_l itself is within 6% of 4/3 pi R^3: the lattice count of a
/// ball of radius 4 dp ranges over -5.3% .. +5.9% with the centre's offset. The loads are
/// averaged over 0.3-0.5 s; the horizontal load and the viscous part must vanish (within 1% of
/// the load).
///
/// Returns the gap ratio G around the sphere at the end (0.5 s), `sph_analysis::gaps3d`.
fn sphere_buoyancy(boundary: &str, centre: [f64; 3], conforming: bool) -> f64 {
    let walls = if conforming { "Some(Conforming)" } else { "None" };
    let case = common::case_edited(
        "still_water_3d.ron",
        &[
            (
                "tank_max: [0.1, 0.1, 0.1],",
                &format!(
                    "tank_max: [0.16, 0.16, 0.16],\n        solid_walls: {walls},\n        \
                 bodies: [Sphere(centre: {centre:?}, radius: 0.04)],"
                ),
            ),
            ("max: [0.1, 0.1, 0.06]", "max: [0.16, 0.16, 0.14]"),
            ("TimesGravitySpeed(10.0, 0.06)", "TimesGravitySpeed(10.0, 0.14)"),
            ("end_time: 0.2,", "end_time: 0.5,"),
            ("h_over_dp: 1.3,", "h_over_dp: 1.5,"),
            ("boundary: Dynamic,", &format!("boundary: {boundary},")),
        ],
    );
    let (mut solver, info) = sph_cases::build::solver::<3>(&case).unwrap();
    let dp = case.dp;
    let removed = 16 * 16 * 14 - info.fluid;
    let (lattice, sphere) = (removed as f64 * dp.powi(3), 4.0 / 3.0 * std::f64::consts::PI * 0.04f64.powi(3));
    if !conforming {
        assert!(
            (lattice / sphere - 1.0).abs() < 0.06,
            "lattice volume {lattice} m^3 against the sphere's {sphere}"
        );
    }
    let volume = if conforming { sphere } else { lattice };
    let start =
        sph_cases::artefact::measure_bodies_3d(&case, &solver.own_particles()).unwrap().surfaces[0].gap_ratio;
    let (mut impulse, mut parts, mut span) = ([0.0; 3], [0.0; 2], 0.0);
    while solver.time() < case.end_time {
        solver.step().unwrap();
        if solver.time() > 0.3 {
            let load = solver.model().body_loads().unwrap()[0];
            let dt = solver.last_dt();
            for (i, f) in impulse.iter_mut().zip(load.force.iter()) {
                *i += f * dt;
            }
            parts[0] += load.pressure[2] * dt;
            parts[1] += load.viscous[2] * dt;
            span += dt;
        }
    }
    let f = impulse.map(|i| i / span);
    let (pressure, viscous) = (parts[0] / span, parts[1] / span);
    let archimedes = case.rho0 * case.gravity_magnitude() * volume;
    eprintln!(
        "{boundary} ({walls}, centre {centre:?}, {} wall particles): F = ({:.4}, {:.4}, {:.4}) N; rho0 g V = {archimedes:.4} N (error {:+.2}%), \
         rho0 g 4/3 pi R^3 = {:.4} N; pressure part {pressure:.4} N, viscous part {viscous:.2e} N",
        info.boundary,
        f[0],
        f[1],
        f[2],
        100.0 * (f[2] / archimedes - 1.0),
        case.rho0 * case.gravity_magnitude() * sphere,
    );
    assert!((f[2] / archimedes - 1.0).abs() < 0.02, "{boundary}: load {} N against {archimedes} N", f[2]);
    assert!((pressure / archimedes - 1.0).abs() < 0.02, "{boundary}: pressure part {pressure} N");
    assert!(viscous.abs() < 0.01 * archimedes, "{boundary}: viscous part {viscous} N");
    assert!(f[0].hypot(f[1]) < 0.01 * archimedes, "{boundary}: horizontal load {:?}", &f[..2]);
    let gaps = sph_cases::artefact::measure_bodies_3d(&case, &solver.own_particles()).unwrap();
    let sphere = &gaps.surfaces[0];
    eprintln!(
        "{boundary}: gap ratio G = {:.3} (at the start {start:.3}), t_eff/t = {:.3}; by facing {:?}",
        sphere.gap_ratio,
        sphere.thickness_ratio.unwrap(),
        gaps.bins
            .iter()
            .map(|b| (b.bin.as_str(), (b.gap_ratio * 1000.0).round() / 1000.0, b.samples))
            .collect::<Vec<_>>()
    );
    sphere.gap_ratio
}

/// With mDBC the gap around the sphere stays below 0.3 h, the bound the 2D artefact tests put
/// on mDBC and Adami around bodies (tests/boundaries.rs). At rest all three models keep the
/// lattice's own G = -0.077 to 0.5 s (docs/boundaries.md): no flow opens a gap here.
#[test]
fn a_submerged_sphere_feels_archimedes_buoyancy_with_mdbc() {
    let g = sphere_buoyancy("Mdbc", [0.08, 0.08, 0.07], false);
    assert!(g.abs() < 0.3, "mDBC gap ratio {g}");
}

/// The other two wall models (2.3 minutes together on two cores): `cargo test --release -p
/// sph-cases --test solids_3d -- --ignored`.
#[test]
#[ignore]
fn a_submerged_sphere_feels_archimedes_buoyancy_with_dynamic_and_adami_walls() {
    for boundary in ["Dynamic", "Adami"] {
        let g = sphere_buoyancy(boundary, [0.08, 0.08, 0.07], false);
        assert!(g.abs() < 0.3, "{boundary} gap ratio {g}");
    }
}

/// With conforming layers the sphere is the body the fluid sees wherever it sits against the
/// fluid's lattice: its centre on a cell corner and on a lattice node (where the lattice walls'
/// volume differs by -5.3% .. +5.9%), mDBC, the load is Archimedes' for 4/3 pi R^3 within the
/// 2% above, and the gap stays below 0.3 h.
#[test]
fn a_sphere_with_conforming_walls_feels_the_true_spheres_buoyancy_wherever_it_sits() {
    for centre in [[0.08, 0.08, 0.07], [0.085, 0.085, 0.075]] {
        let g = sphere_buoyancy("Mdbc", centre, true);
        assert!(g.abs() < 0.3, "mDBC gap ratio {g} with conforming walls, centre {centre:?}");
    }
}

/// The lattice walls with the centre on a node, for the record beside the conforming ones
/// (docs/validation.md): the load follows the lattice's volume V_l there too.
#[test]
#[ignore]
fn a_sphere_on_a_lattice_node_feels_the_lattice_volumes_buoyancy() {
    let g = sphere_buoyancy("Mdbc", [0.085, 0.085, 0.075], false);
    assert!(g.abs() < 0.3, "mDBC gap ratio {g}");
}

/// A half Wigley hull (L = 0.3 m, its centre plane on the tank's side wall y = 0) laid out at
/// dp = 0.01 m: its wall particles are the lattice points inside the half hull in the water
/// (none behind the side wall), no fluid particle is inside the hull, no fluid particle is
/// closer than dp to a wall particle (the two share the lattice), and the points the fluid
/// gave up hold the half hull's submerged volume within the lattice's error: a hull this thin
/// (3 dp half-beam) has about 250 surface cells against 380 cells of volume, and the count of a
/// shape on a lattice errs by a fraction of its surface cells; 10% is a tenth of them.
#[test]
fn a_half_wigley_hull_is_laid_on_the_fluid_lattice() {
    let case = common::case_edited(
        "still_water_3d.ron",
        &[
            (
                "tank_max: [0.1, 0.1, 0.1],",
                "tank_max: [0.5, 0.2, 0.2],\n        bodies: [Wigley(length: 0.3, beam: 0.06, draft: 0.05, \
             freeboard: 0.03, midship: [0.25, 0.0, 0.1])],",
            ),
            ("max: [0.1, 0.1, 0.06]", "max: [0.5, 0.2, 0.14]"),
        ],
    );
    let dp = case.dp;
    let p = sph_cases::build::particles::<3>(&case, &*sph_cases::build::eos(&case).unwrap()).unwrap();
    let hull = case.geometry.bodies[0].solid().unwrap();
    let body = p.scalar_field(sph_boundary::BODY).unwrap();
    let is_hull: Vec<bool> = p.scalar(body).iter().map(|&b| b == 1.0).collect();
    let mut hull_walls = Vec::new();
    let mut fluid = Vec::new();
    for (i, x) in p.positions().iter().enumerate() {
        if is_hull[i] {
            assert!(x.y > 0.0 && hull.signed_distance(x) < 0.0, "hull wall particle at {x:?}");
            hull_walls.push(*x);
        } else if p.kinds()[i] == ParticleKind::Fluid {
            assert!(hull.signed_distance(x) >= 0.0, "fluid particle at {x:?} inside the hull");
            fluid.push(*x);
        }
    }
    let closest = fluid
        .iter()
        .flat_map(|f| hull_walls.iter().map(move |w| (f - w).norm()))
        .fold(f64::INFINITY, f64::min);
    assert!(closest > dp * (1.0 - 1e-9), "a fluid particle is {closest} m from a hull wall particle");
    // Below the water (0.14 m) the fluid gave up the half hull's submerged volume: the hull
    // up to 0.04 m above its design waterline (0.1 m) is under water.
    let submerged = 0.5 * 0.3 * 0.06 * (4.0 / 9.0 * 0.05 + 2.0 / 3.0 * 0.03);
    let removed = (50 * 20 * 14 - fluid.len()) as f64 * dp.powi(3);
    assert!(
        (removed / submerged - 1.0).abs() < 0.1,
        "the fluid gave up {removed} m^3 against the half hull's {submerged} m^3"
    );
    eprintln!("{} hull wall particles; fluid gave up {removed:.4e} m^3 of {submerged:.4e}", hull_walls.len());
}

/// An STL of the Wigley hull written by the project (a 400 x 40 triangulation, single
/// precision as STL has it) and read back gives the wall particles of the analytic hull: at
/// the case's dp = 0.05 m and three layers, the same lattice points but those within the
/// triangulation's error of the surface (a point that close may fall on either side), and
/// every shared point's mirror vector within dp/10 of the analytic one (issue 19).
#[test]
fn an_stl_of_the_wigley_hull_gives_the_analytic_walls() {
    use sph_core::Vector;
    use sph_geometry::{solid_particles, MeshSolid, Shape3, Wigley};
    let hull = Wigley::new(2.5, 0.25, 0.15625, 0.1, Vector::<3>::new(2.5, 0.0, 0.6)).unwrap();
    let (vertices, triangles) = hull.triangulate(400, 40);
    let dir = std::env::temp_dir().join(format!("naval-sph-stl-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("wigley.stl");
    sph_io::write_stl(&path, &sph_io::TriangleMesh { vertices, triangles }).unwrap();
    let read = sph_io::read_stl(&path).unwrap();
    let mesh = MeshSolid::new(&read.vertices, &read.triangles, "wigley.stl").unwrap();
    std::fs::remove_dir_all(&dir).ok();
    let (dp, origin) = (0.05, Vector::<3>::new(-0.25, 0.0, 0.0));
    let exact = solid_particles(&hull, &origin, dp, 3);
    let meshed = solid_particles(&mesh, &origin, dp, 3);
    // The triangulation's error: the cut corner cells of the keel, one cell long (L/400).
    let tolerance = 2.5 / 400.0;
    let key = |x: &Vector<3>| [x.x, x.y, x.z].map(|c| ((c - 0.025) / dp).round() as i64);
    let meshed_at: std::collections::HashMap<[i64; 3], Vector<3>> =
        meshed.iter().map(|(x, m)| (key(x), *m)).collect();
    let exact_keys: std::collections::HashSet<[i64; 3]> = exact.iter().map(|(x, _)| key(x)).collect();
    let mut shared = 0;
    for (x, m) in &exact {
        match meshed_at.get(&key(x)) {
            Some(mm) => {
                shared += 1;
                assert!((m - mm).norm() < 0.1 * dp, "{x:?}: mirror {m:?} analytic, {mm:?} from the STL");
            }
            None => assert!(
                hull.signed_distance(x).abs() < tolerance,
                "{x:?} is a wall particle of the analytic hull only"
            ),
        }
    }
    for (x, _) in &meshed {
        if !exact_keys.contains(&key(x)) {
            assert!(hull.signed_distance(x).abs() < tolerance, "{x:?} is a wall particle of the STL only");
        }
    }
    eprintln!("{} analytic and {} STL wall particles, {shared} shared", exact.len(), meshed.len());
    assert!(shared as f64 >= 0.99 * exact.len() as f64);
}

/// The coarse Wigley case in CI (issue 19): cases/wigley_fn025_3d.ron (dp = 0.05 m, Fn =
/// 0.25, the half hull on the symmetry plane) in a shorter and narrower tank, 1.25 m behind
/// the stern and 1 m from the centre plane instead of 3.75 m and 1.5 m, to 1.3 s (about 3
/// minutes on 2 cores; the whole case is `docs/wigley.md`'s record). Over 0.8-1.3 s:
/// - the crest of the mean wave profile along the hull is the bow's, within one gauge
///   spacing (0.1 in 2x/L, 2.5 dp) of the measured 2x/L = -0.9 and at least 0.1 U^2/g high,
///   three times the gauges' lattice error of dp/10 (0.03 U^2/g). At this dp the crest is
///   one dp high and lies at -0.8 (0.20 U^2/g, against 0.38 at -0.95 measured): the bound's
///   edge, as docs/wigley.md says;
/// - the resistance is positive;
/// - the mass books balance: start + in - out = now, to round-off.
#[test]
fn the_coarse_wigley_hull_makes_its_bow_wave_and_feels_a_resistance() {
    let cut = [
        ("tank_max: [7.75, 1.5, 1.0]", "tank_max: [5.0, 1.0, 1.0]"),
        ("max: [7.5, 1.5, 0.6]", "max: [4.75, 1.0, 0.6]"),
        ("point: [0.0, 0.75, 0.3]", "point: [0.0, 0.5, 0.3]"),
        ("point: [7.5, 0.75, 0.3]", "point: [4.75, 0.5, 0.3]"),
        ("end_time: 6.0", "end_time: 1.3"),
    ];
    let case = common::case_edited("wigley_fn025_3d.ron", &cut);
    let opts = common::options("wigley-coarse");
    sph_cases::run::run_case(&case, &common::root().join("cases"), &opts).unwrap();
    let (u, g, level) = (1.238, 9.81, 0.6);
    let window =
        |rows: Vec<Vec<f64>>| -> Vec<Vec<f64>> { rows.into_iter().filter(|r| r[0] >= 0.8).collect() };
    let gauges = window(common::csv(&opts.out_dir.join("gauges.csv")));
    assert!(gauges.len() >= 8, "{} gauge rows in the window", gauges.len());
    // The 21 hull gauges at 2x/L = -1.0, -0.9, ..., 1.0.
    let profile: Vec<f64> = (1..=21)
        .map(|k| gauges.iter().map(|r| r[k] - level).sum::<f64>() / gauges.len() as f64 * g / (u * u))
        .collect();
    let crest = (0..21).max_by(|&a, &b| profile[a].total_cmp(&profile[b])).unwrap();
    let x_crest = -1.0 + 0.1 * crest as f64;
    println!("profile {profile:.3?}; crest {:.3} at 2x/L = {x_crest:.1}", profile[crest]);
    assert!((x_crest + 0.9).abs() <= 0.1 + 1e-9, "crest at 2x/L = {x_crest}");
    assert!(profile[crest] >= 0.1, "crest {} U^2/g", profile[crest]);
    let forces = window(common::csv(&opts.out_dir.join("forces.csv")));
    let fx = forces.iter().map(|r| r[2]).sum::<f64>() / forces.len() as f64;
    println!("resistance of the half hull {fx:.3} N over {} rows", forces.len());
    assert!(fx > 0.0, "resistance {fx} N");
    // diagnostics: t, dt, step, particles, mass, ..., mass_in (11), mass_out (12).
    let diag = common::csv(&opts.out_dir.join("diagnostics.csv"));
    let (first, last) = (&diag[0], diag.last().unwrap());
    assert!(last[11] > 0.1 * first[4] && last[12] > 0.1 * first[4], "water flowed through");
    let books = first[4] + last[11] - last[12];
    assert!((books - last[4]).abs() <= 1e-9 * last[4], "books {books} kg, mass {} kg", last[4]);
}
