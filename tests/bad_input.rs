//! Bad case files are refused before the run with one error naming the field, the value and
//! what is allowed; a run that goes unstable stops with time, step and particle id, and keeps
//! its output.

mod common;

use sph_cases::case::Case;
use sph_cases::run::run_case;

fn base() -> String {
    std::fs::read_to_string(common::root().join("cases/still_water_2d.ron")).unwrap()
}

fn refused(text: &str) -> String {
    match Case::from_ron(text) {
        Ok(_) => panic!("case accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

fn assert_names(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "error `{msg}` does not mention `{p}`");
    }
}

#[test]
fn the_base_case_is_valid() {
    Case::from_ron(&base()).unwrap();
}

#[test]
fn unknown_field() {
    let t = base().replace("cfl: 0.2,", "cfl: 0.2,\n    clf: 0.3,");
    assert_names(&refused(&t), &["clf", "cfl"]);
}

#[test]
fn wrong_type() {
    let t = base().replace("dp: 0.005,", "dp: \"fine\",");
    assert_names(&refused(&t), &["`dp`", "fine", "float"]);
}

#[test]
fn non_positive_dp() {
    for v in ["0.0", "-0.01"] {
        let t = base().replace("dp: 0.005,", &format!("dp: {v},"));
        assert_names(&refused(&t), &["`dp`", v.trim_end_matches(".0"), "> 0"]);
    }
}

#[test]
fn cfl_out_of_range() {
    for v in ["0.0", "1.5", "-0.2"] {
        let t = base().replace("cfl: 0.2,", &format!("cfl: {v},"));
        assert_names(&refused(&t), &["`cfl`", "(0, 1]"]);
    }
}

#[test]
fn xsph_epsilon_out_of_range() {
    for v in ["-0.1", "1.01"] {
        let t = base().replace("xsph_epsilon: 0.0,", &format!("xsph_epsilon: {v},"));
        assert_names(&refused(&t), &["`xsph_epsilon`", v, "[0, 1]"]);
    }
}

#[test]
fn fluid_outside_the_tank() {
    let t = base().replace("max: [0.4, 0.2]", "max: [0.5, 0.2]");
    assert_names(&refused(&t), &["geometry.fluid[0].max[0]", "0.5", "inside the tank"]);
    let t = base().replace("min: [0.0, 0.0], max: [0.4, 0.2]", "min: [-0.1, 0.0], max: [0.4, 0.2]");
    assert_names(&refused(&t), &["geometry.fluid[0].min[0]", "-0.1"]);
}

#[test]
fn wrong_vector_length() {
    let t = base().replace("gravity: [0.0, -9.81],", "gravity: [0.0, 0.0, -9.81],");
    assert_names(&refused(&t), &["`gravity`", "2 components"]);
}

#[test]
fn an_initial_state_outside_the_density_band_is_refused() {
    // So low a sound speed that the hydrostatic density at the bottom is 32% above rho0.
    let t = base().replace("TimesGravitySpeed(10.0, 0.2)", "Fixed(1.5)");
    let case = Case::from_ron(&t).unwrap();
    let err =
        run_case(&case, &common::root().join("cases"), &common::options("band")).unwrap_err().to_string();
    assert_names(&err, &["unstable at t = 0.000000 s, step 0", "particle id", "density", "[800, 1250]"]);
}

#[test]
fn an_unstable_run_stops_with_where_and_when_and_keeps_its_output() {
    // Gravity pointing up: the water falls out of the open tank and leaves the domain.
    let t = base().replace("gravity: [0.0, -9.81],", "gravity: [0.0, 400.0],");
    let case = Case::from_ron(&t).unwrap();
    let mut opts = common::options("unstable");
    opts.write_vtk = true;
    let err = run_case(&case, &common::root().join("cases"), &opts).unwrap_err().to_string();
    assert_names(&err, &["unstable at t =", "step", "particle id", "left the domain"]);
    let diag = std::fs::read_to_string(opts.out_dir.join("diagnostics.csv")).unwrap();
    assert!(diag.lines().count() >= 3, "diagnostics kept:\n{diag}");
    let pvd = std::fs::read_to_string(opts.out_dir.join("particles.pvd")).unwrap();
    assert!(pvd.matches("<DataSet").count() >= 2, "snapshots kept, including the failed state:\n{pvd}");
}

#[test]
fn command_line_overrides_go_through_the_same_checks() {
    let path = common::root().join("cases/still_water_2d.ron");
    let set = |k: &str, v: &str| vec![(k.to_string(), v.to_string())];
    let c = Case::from_file_with(&path, &set("dp", "0.01")).unwrap();
    assert_eq!(c.dp, 0.01);
    let c = Case::from_file_with(&path, &set("geometry.closed_top", "true")).unwrap();
    assert!(c.geometry.closed_top);
    let e = Case::from_file_with(&path, &set("cfl", "2.0")).unwrap_err().to_string();
    assert_names(&e, &["`cfl`", "2", "(0, 1]"]);
    let e = Case::from_file_with(&path, &set("boundary", "Mirror")).unwrap_err().to_string();
    assert_names(&e, &["boundary", "Mirror"]);
}

#[test]
fn wall_model_fields_are_checked() {
    // Every model name is accepted from the command line.
    let path = common::root().join("cases/still_water_2d.ron");
    let set = |k: &str, v: &str| vec![(k.to_string(), v.to_string())];
    for m in ["Dynamic", "Monaghan", "Mdbc", "Adami"] {
        Case::from_file_with(&path, &set("boundary", m)).unwrap();
    }
    // A slip condition for a model that has none.
    let t = base().replace("boundary: Dynamic,", "boundary: Dynamic,\n    wall_slip: Some(FreeSlip),");
    assert_names(&refused(&t), &["`wall_slip`", "FreeSlip", "Mdbc and Adami"]);
    let t = base().replace("boundary: Dynamic,", "boundary: Adami,\n    wall_slip: Some(FreeSlip),");
    Case::from_ron(&t).unwrap();
}

#[test]
fn periodic_axes_are_checked() {
    let with = |p: &str| {
        base()
            .replace("tank_max: [0.4, 0.3],", &format!("tank_max: [0.4, 0.3],\n        periodic: Some({p}),"))
    };
    assert_names(&refused(&with("[false, true]")), &["`geometry.periodic[1]`", "vertical"]);
    assert_names(&refused(&with("[true]")), &["`geometry.periodic`", "one flag per axis"]);
    // A period shorter than three search radii.
    let t = with("[true, false]").replace("tank_max: [0.4, 0.3]", "tank_max: [0.02, 0.3]").replace(
        "FluidBlock(min: [0.0, 0.0], max: [0.4, 0.2])",
        "FluidBlock(min: [0.0, 0.0], max: [0.02, 0.2])",
    );
    assert_names(&refused(&t), &["`geometry.periodic[0]`", "0.02", "3 search radii"]);
    Case::from_ron(&with("[true, false]")).unwrap();
}

#[test]
fn bodies_are_checked() {
    let with = |b: &str| {
        base().replace("tank_max: [0.4, 0.3],", &format!("tank_max: [0.4, 0.3],\n        bodies: [{b}],"))
    };
    let t = with(
        "Naca(code: \"12\", chord: 0.1, angle_of_attack: 5.0, pivot: [0.2, 0.1], pivot_chord_fraction: 0.5)",
    );
    assert_names(&refused(&t), &["`geometry.bodies[0]`", "12"]);
    let t = with("Cylinder(centre: [0.2, 0.1], radius: 0.001)");
    assert_names(&refused(&t), &["`geometry.bodies[0].radius`", "0.001", "2 dp"]);
    let t = with("Cylinder(centre: [0.5, 0.1], radius: 0.02)");
    assert_names(&refused(&t), &["`geometry.bodies[0].centre[0]`", "0.5", "inside the tank"]);
    Case::from_ron(&with("Cylinder(centre: [0.2, 0.1], radius: 0.02)")).unwrap();
    // A box is a 3D body; a cylinder or a foil a 2D one.
    let t = with("Box(min: [0.1, 0.0], max: [0.2, 0.1])");
    assert_names(&refused(&t), &["`geometry.bodies[0]`", "Box", "3D only"]);
    let three = std::fs::read_to_string(common::root().join("cases/still_water_3d.ron")).unwrap();
    let with3 = |b: &str| {
        three.replace(
            "tank_max: [0.1, 0.1, 0.1],",
            &format!("tank_max: [0.1, 0.1, 0.1],\n        bodies: [{b}],"),
        )
    };
    let t = with3("Cylinder(centre: [0.05, 0.05], radius: 0.02)");
    assert_names(&refused(&t), &["`geometry.bodies[0]`", "2D only"]);
    let t = with3("Box(min: [0.04, 0.04, 0.0], max: [0.06, 0.06])");
    assert_names(&refused(&t), &["`geometry.bodies[0].max`", "3 components"]);
    let t = with3("Box(min: [0.04, -0.01, 0.0], max: [0.06, 0.06, 0.08])");
    assert_names(&refused(&t), &["`geometry.bodies[0].min[1]`", "-0.01", "inside the tank"]);
    let t = with3("Box(min: [0.04, 0.04, 0.0], max: [0.12, 0.06, 0.08])");
    assert_names(&refused(&t), &["`geometry.bodies[0].max[0]`", "0.12", "inside the tank"]);
    let t = with3("Box(min: [0.04, 0.04, 0.0], max: [0.045, 0.06, 0.08])");
    assert_names(&refused(&t), &["`geometry.bodies[0].max[0]`", "0.045", "at least dp"]);
    let t = with3("Box(min: [0.04, 0.04, 0.0], max: [0.06, NaN, 0.08])");
    assert_names(&refused(&t), &["`geometry.bodies[0].max`", "NaN", "finite"]);
    Case::from_ron(&with3("Box(min: [0.04, 0.04, 0.0], max: [0.06, 0.06, 0.15])")).unwrap();
    // Spheres and Wigley hulls are 3D bodies.
    let t = with("Sphere(centre: [0.2, 0.1], radius: 0.02)");
    assert_names(&refused(&t), &["`geometry.bodies[0]`", "Sphere", "3D only"]);
    let t = with3("Sphere(centre: [0.05, 0.05, 0.03], radius: 0.015)");
    assert_names(&refused(&t), &["`geometry.bodies[0].radius`", "0.015", "2 dp"]);
    let t = with3("Sphere(centre: [0.05, 0.08, 0.03], radius: 0.025)");
    assert_names(&refused(&t), &["`geometry.bodies[0].centre[1]`", "0.08", "inside the tank"]);
    let t = with3("Sphere(centre: [0.05, 0.05], radius: 0.025)");
    assert_names(&refused(&t), &["`geometry.bodies[0].centre`", "3 components"]);
    Case::from_ron(&with3("Sphere(centre: [0.05, 0.05, 0.03], radius: 0.025)")).unwrap();
    let hull = |length: &str, beam: &str, midship: &str| {
        with3(&format!(
            "Wigley(length: {length}, beam: {beam}, draft: 0.02, freeboard: 0.01, midship: {midship})"
        ))
    };
    Case::from_ron(&hull("0.08", "0.02", "[0.05, 0.05, 0.05]")).unwrap();
    // The half hull: its centre plane on the low side wall.
    Case::from_ron(&hull("0.08", "0.02", "[0.05, 0.0, 0.05]")).unwrap();
    assert_names(
        &refused(&hull("0.08", "0.01", "[0.05, 0.05, 0.05]")),
        &["`geometry.bodies[0].beam`", "0.01", "2 dp"],
    );
    assert_names(
        &refused(&hull("0.12", "0.02", "[0.05, 0.05, 0.05]")),
        &["`geometry.bodies[0].midship[0]`", "0.05", "bow and stern inside the tank"],
    );
    assert_names(
        &refused(&hull("0.08", "0.02", "[0.05, 0.005, 0.05]")),
        &["`geometry.bodies[0].midship[1]`", "0.005", "half hull"],
    );
    assert_names(
        &refused(&hull("0.08", "0.02", "[0.05, 0.05, 0.025]")),
        &["`geometry.bodies[0].midship[2]`", "0.025", "keel above the floor"],
    );
    assert_names(
        &refused(&hull("0.08", "-0.02", "[0.05, 0.05, 0.05]")),
        &["`geometry.bodies[0].beam`", "-0.02"],
    );
    // An STL body: its file must be there and hold a closed mesh; 3D only.
    let t = with3("Stl(file: \"no/such/hull.stl\")");
    assert_names(&refused(&t), &["`geometry.bodies[0].file`", "no/such/hull.stl"]);
    let t = with("Stl(file: \"hull.stl\")");
    assert_names(&refused(&t), &["`geometry.bodies[0]`", "Stl", "3D only"]);
    let dir = std::env::temp_dir().join(format!("naval-sph-bad-stl-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let open = dir.join("open.stl");
    let mesh = sph_io::TriangleMesh {
        vertices: vec![[0.04, 0.04, 0.02], [0.06, 0.04, 0.02], [0.05, 0.06, 0.02], [0.05, 0.05, 0.04]],
        triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2]],
    };
    sph_io::write_stl(&open, &mesh).unwrap();
    let t = with3(&format!("Stl(file: {:?})", open.display().to_string()));
    assert_names(&refused(&t), &["`geometry.bodies[0].file`", "open.stl", "invalid mesh"]);
    std::fs::remove_dir_all(&dir).ok();
}

fn current() -> String {
    std::fs::read_to_string(common::root().join("cases/current_2d.ron")).unwrap()
}

#[test]
fn open_boundaries_are_checked() {
    Case::from_ron(&current()).unwrap();
    let inlet_normal = "normal: [1.0, 0.0],\n                level";
    let cases: [(&str, &str, &[&str]); 9] = [
        // A slanted or vertical normal.
        (
            inlet_normal,
            "normal: [0.6, 0.8],\n                level",
            &["open_boundaries[0].normal", "[0.6, 0.8]", "horizontal axis"],
        ),
        (
            inlet_normal,
            "normal: [0.0, 1.0],\n                level",
            &["open_boundaries[0].normal", "horizontal axis"],
        ),
        // Too thin for the kernel.
        (
            inlet_normal,
            "normal: [1.0, 0.0],\n                layers: Some(2),\n                level",
            &["open_boundaries[0].layers", "2", "kernel support"],
        ),
        // The zone sticks out of the tank.
        ("point: [0.0, 0.25],", "point: [-0.2, 0.25],", &["open_boundaries[0].point", "inside the tank"]),
        // Below the floor.
        (
            "level: 0.5,\n                velocity: Uniform",
            "level: -0.1,\n                velocity: Uniform",
            &["open_boundaries[0].level", "-0.1", "above the tank floor"],
        ),
        // An inlet blowing out of the domain, or extrapolating.
        (
            "Uniform([0.8, 0.0])",
            "Uniform([-0.8, 0.0])",
            &["open_boundaries[0].velocity", "-0.8", "into the domain at an inlet"],
        ),
        (
            "velocity: Uniform([0.8, 0.0]),\n            ),",
            "velocity: Extrapolated,\n            ),",
            &["open_boundaries[0].velocity", "Extrapolated", "only an outlet"],
        ),
        // A ramp at the outlet.
        (
            "velocity: Extrapolated,",
            "velocity: Extrapolated,\n                ramp_time: 1.0,",
            &["open_boundaries[1].ramp_time", "at an inlet"],
        ),
        // Fluid inside a zone.
        (
            "min: [0.0, 0.0], max: [4.0, 0.5]",
            "min: [-0.1, 0.0], max: [4.0, 0.5]",
            &["geometry.fluid[0]", "domain side"],
        ),
    ];
    for (from, to, parts) in cases {
        let t = current().replacen(from, to, 1);
        assert_ne!(t, current(), "the replacement of {from:?} must apply");
        assert_names(&refused(&t), parts);
    }
    // An inlet velocity with a sideways part, an outlet pushing into the domain or at rest.
    let t = current().replace("Uniform([0.8, 0.0])", "Uniform([0.8, 0.1])");
    assert_names(&refused(&t), &["open_boundaries[0].velocity", "along the normal only"]);
    let t = current().replace("velocity: Extrapolated,", "velocity: Uniform([-0.8, 0.0]),");
    assert_names(&refused(&t), &["open_boundaries[1].velocity", "out of it at an outlet"]);
    let t = current().replace("velocity: Extrapolated,", "velocity: Uniform([0.0, 0.0]),");
    assert_names(&refused(&t), &["open_boundaries[1].velocity", "out of it at an outlet"]);
    let t = current().replace("velocity: Extrapolated,", "velocity: Profile([(0.0, 0.0), (0.5, 0.8)]),");
    assert_names(&refused(&t), &["open_boundaries[1].velocity", "speeds > 0"]);
    // Two zones on the same end, and a negative zone pressure.
    let t = current()
        .replace("normal: [-1.0, 0.0],", "normal: [1.0, 0.0],")
        .replace("point: [4.0, 0.25],", "point: [1.0, 0.25],");
    assert_names(&refused(&t), &["open_boundaries[1].normal", "one zone per tank end"]);
    let t = current().replacen("level: 0.5,", "level: 0.5,\n                pressure: -5.0,", 1);
    assert_names(&refused(&t), &["open_boundaries[0].pressure", "-5", ">= 0"]);
    // A malformed fluid block next to a zone is an error, not a panic.
    let t = current().replace("min: [0.0, 0.0], max: [4.0, 0.5]", "min: [], max: [4.0, 0.5]");
    assert_names(&refused(&t), &["geometry.fluid[0].min", "2 components"]);
    let t =
        current().replace("velocity: Uniform([0.8, 0.0]),", "velocity: Profile([(0.3, 0.8), (0.1, 0.8)]),");
    assert_names(&refused(&t), &["open_boundaries[0].velocity", "increasing z"]);
    // A periodic axis cannot have an open boundary, and the vertical axis is periodic only
    // without gravity.
    let t = current()
        .replace("tank_max: [4.25, 1.0],", "tank_max: [4.25, 1.0],\n        periodic: Some([true, false]),");
    assert_names(&refused(&t), &["open_boundaries[0].normal", "not periodic"]);
    let t = current()
        .replace("tank_max: [4.25, 1.0],", "tank_max: [4.25, 1.0],\n        periodic: Some([false, true]),");
    assert_names(&refused(&t), &["geometry.periodic[1]", "gravity"]);
    let t = current().replace(
        "velocity: Extrapolated,",
        "velocity: Extrapolated,\n                density: Extrapolated,",
    );
    assert_names(&refused(&t), &["open_boundaries[1].density", "Hydrostatic at an outlet"]);
    let cylinder = std::fs::read_to_string(common::root().join("cases/cylinder_re20_2d.ron")).unwrap();
    let t = cylinder.replace("dp: 0.01,", "dp: 0.0103,");
    assert_names(&refused(&t), &["geometry.periodic[1]", "whole number of dp"]);
    let t = current().replace("velocity: Some([0.8, 0.0])", "velocity: Some([0.8])");
    assert_names(&refused(&t), &["geometry.fluid[0].velocity", "2 components"]);
}

#[test]
fn force_coefficients_are_checked() {
    let t = base().replace(
        "validation: Some(Hydrostatic),",
        "validation: Some(Hydrostatic),\n    force_coefficients: Some(ForceCoefficients(speed: 0.0)),",
    );
    assert_names(&refused(&t), &["force_coefficients.speed", "> 0"]);
}

#[test]
fn wave_train_fields_are_checked() {
    let text = std::fs::read_to_string(common::root().join("cases/duncan_hydrofoil_2d.ron")).unwrap();
    Case::from_ron(&text).unwrap();
    let t = text.replace("steady_from: 8.0,", "steady_from: 20.0,");
    assert_names(&refused(&t), &["validation.steady_from", "20", "below end_time"]);
    let t = text.replace("waves_from: 1.15", "waves_from: 5.0");
    assert_names(&refused(&t), &["validation.waves_from", "inside validation.x_range"]);
    let t = text.replace("x_range: (0.2, 3.5)", "x_range: (0.2, 0.2)");
    assert_names(&refused(&t), &["validation.x_range", "2 dp beyond start"]);
}

#[test]
fn the_particle_count_is_known_before_anything_is_allocated() {
    use sph_cases::build::{self, size};
    // Every case file: the count is close to what the build lays out (bodies are estimated
    // from their perimeter; the fluid count includes the lattice points inside bodies).
    for entry in std::fs::read_dir(common::root().join("cases")).unwrap() {
        let path = entry.unwrap().path();
        let case = Case::from_file(&path).unwrap();
        // (own particles, a symmetry plane's images)
        fn built<const D: usize>(case: &Case) -> (usize, usize) {
            let s = build::solver::<D>(case).unwrap().0;
            (s.own_particles().len(), s.symmetry().map_or(0, |m| m.image_count()))
        }
        let (n, (built, images)) = match case.dimension {
            2 => (size::count::<2>(&case).unwrap(), built::<2>(&case)),
            _ => (size::count::<3>(&case).unwrap(), built::<3>(&case)),
        };
        let error = n.own() as f64 / built as f64 - 1.0;
        assert!((0.0..0.05).contains(&error), "{}: counted {n:?}, built {built}", path.display());
        // The images are bounded by the lattice points of their slab, air included.
        assert!(
            n.images as usize >= images,
            "{}: {} images counted, {images} laid",
            path.display(),
            n.images
        );
        assert!(
            n.images as usize <= 3 * images.max(1),
            "{}: {} images counted, {images} laid",
            path.display(),
            n.images
        );
    }
    // A spacing far too fine for the machine is refused with the count it would need.
    let path = common::root().join("cases/still_water_2d.ron");
    let set = |v: &str| vec![("dp".to_string(), v.to_string())];
    let case = Case::from_file_with(&path, &set("5e-5")).unwrap();
    let e = size::check::<2>(&case, Some(1 << 30)).unwrap_err().to_string();
    assert_names(&e, &["dp", "0.00005", "32000000 fluid", "GiB", "1.0 GiB this machine has available"]);
    assert!(size::check::<2>(&case, Some(1 << 40)).is_ok());
    let e = build::solver::<2>(&Case::from_file_with(&path, &set("1e-8")).unwrap()).unwrap_err().to_string();
    assert_names(&e, &["dp", "particles", "at most 4294967295"]);
    let e = size::check::<2>(&Case::from_file_with(&path, &set("1e-300")).unwrap(), None)
        .unwrap_err()
        .to_string();
    assert_names(&e, &["dp", "countable", "overflows"]);
    // The build refuses a case of the other dimension.
    let case = Case::from_file(&path).unwrap();
    let e = build::solver::<3>(&case).unwrap_err().to_string();
    assert_names(&e, &["dimension", "2", "3D build"]);
}

#[test]
fn overlapping_fluid_blocks_are_refused() {
    let t = base().replace(
        "fluid: [FluidBlock(min: [0.0, 0.0], max: [0.4, 0.2])]",
        "fluid: [FluidBlock(min: [0.0, 0.0], max: [0.4, 0.2]), FluidBlock(min: [0.3, 0.1], max: [0.4, 0.25])]",
    );
    assert_ne!(t, base());
    assert_names(&refused(&t), &["geometry.fluid[1]", "overlap", "geometry.fluid[0]", "coincident"]);
    // Blocks that only touch are fine.
    let t = base().replace(
        "fluid: [FluidBlock(min: [0.0, 0.0], max: [0.4, 0.2])]",
        "fluid: [FluidBlock(min: [0.0, 0.0], max: [0.2, 0.2]), FluidBlock(min: [0.2, 0.0], max: [0.4, 0.2])]",
    );
    assert_ne!(t, base());
    Case::from_ron(&t).unwrap();
}

#[test]
fn refinement_and_shifting_fields_are_checked() {
    let with = |r: &str| {
        base().replace("validation: Some(Hydrostatic),", &format!("validation: Some(Hydrostatic),\n    {r}"))
    };
    let region = "regions: [Box(min: [0.0, 0.05], max: [0.4, 0.1], level: 1)]";
    Case::from_ron(&with(&format!("refinement: Some((pattern: Square, {region})),"))).unwrap();
    let cases: [(String, &[&str]); 7] = [
        (format!("refinement: Some((pattern: Icosahedron, {region})),"), &["refinement.pattern", "Icosahedron", "Hexagon or Square"]),
        ("refinement: Some((pattern: Square, regions: [])),".into(), &["refinement.regions", "at least one"]),
        (
            "refinement: Some((pattern: Square, regions: [Box(min: [0.0, 0.05], max: [0.4, 0.1], level: 0)])),".into(),
            &["refinement.regions[0].level", "0", "1 to 4"],
        ),
        (
            "refinement: Some((pattern: Square, regions: [Band(body: 2, width: 0.01, level: 1)])),".into(),
            &["refinement.regions[0].body", "2", "there are 0"],
        ),
        (
            "refinement: Some((pattern: Square, regions: [Box(min: [0.0, 0.05], max: [0.4, 0.01], level: 1)])),".into(),
            &["refinement.regions[0].max", "above min"],
        ),
        (
            format!("refinement: Some((pattern: Square, stencil: Given(eps: 0.3, alpha: 0.5, lambda_centre: Some(0.2)), {region})),"),
            &["refinement.stencil.lambda_centre", "0.2", "not Square"],
        ),
        ("shifting: Some(DeltaPlus(speed: -1.0)),".into(), &["shifting.speed", "-1", "> 0"]),
    ];
    for (text, parts) in cases.iter() {
        assert_names(&refused(&with(text)), parts);
    }
}

#[test]
fn symmetry_plane_fields_are_checked() {
    let text = std::fs::read_to_string(common::root().join("cases/wigley_fn025_3d.ron")).unwrap();
    Case::from_ron(&text).unwrap();
    let plane = "symmetry_plane: Some(TankFace(axis: 1, side: Low)),";
    assert!(text.contains(plane));
    // A horizontal face: gravity would not lie in the plane.
    let t = text.replace(plane, "symmetry_plane: Some(TankFace(axis: 2, side: Low)),");
    assert_names(&refused(&t), &["geometry.symmetry_plane.axis", "2", "vertical face"]);
    // The face behind the inlet has no wall to replace.
    let t = text.replace(plane, "symmetry_plane: Some(TankFace(axis: 0, side: Low)),");
    assert_names(&refused(&t), &["geometry.symmetry_plane", "open_boundaries[0]"]);
    let t = text.replace(plane, "symmetry_plane: Some(TankFace(axis: 1, side: Middle)),");
    assert_names(&refused(&t), &["Middle"]);
    // Refinement with a plane is taken (tests/symmetry.rs checks it against the whole domain),
    // and its fields are still checked.
    let region = "regions: [Box(min: [1.0, 0.0, 0.2], max: [4.0, 0.3, 0.6], level: 1)]";
    let with = |pattern: &str| {
        text.replace(
            "force_coefficients:",
            &format!("refinement: Some((pattern: {pattern}, {region})),\n    force_coefficients:"),
        )
    };
    Case::from_ron(&with("Icosahedron")).unwrap();
    assert_names(&refused(&with("Square")), &["refinement.pattern", "Square", "Icosahedron"]);
    // Gravity with a component across the plane.
    let t = text.replace("gravity: [0.0, 0.0, -9.81]", "gravity: [0.0, -1.0, -9.81]");
    assert_names(&refused(&t), &["gravity", "vertical"]);
}

#[test]
fn the_stability_check_finds_each_fault_and_the_lowest_particle_at_fault() {
    use sph_core::{ParticleKind, Real};
    let case = Case::from_ron(&base()).unwrap();
    let (mut solver, _) = sph_cases::build::solver::<2>(&case).unwrap();
    solver.check().unwrap();
    let kinds = solver.particles().kinds().to_vec();
    let fluid: Vec<usize> = (0..kinds.len()).filter(|&i| kinds[i] == ParticleKind::Fluid).collect();
    let wall = (0..kinds.len()).find(|&i| kinds[i] == ParticleKind::Boundary).unwrap();
    let (a, b) = (fluid[fluid.len() / 3], fluid[2 * fluid.len() / 3]);
    // A wall particle's density is not the fluid's band's business.
    solver.particles_mut().densities_mut()[wall] = 1e6;
    solver.check().unwrap();
    type Fault = fn(&mut sph_core::ParticleSet<2>, usize);
    let faults: [(&str, Fault); 4] = [
        ("non-finite state", |p, i| p.velocities_mut()[i].x = Real::NAN),
        ("non-finite state", |p, i| p.densities_mut()[i] = Real::INFINITY),
        ("left the domain", |p, i| p.positions_mut()[i].y = -5.0),
        ("outside the admissible band", |p, i| p.densities_mut()[i] = 500.0),
    ];
    for (what, fault) in faults {
        let (mut s, _) = sph_cases::build::solver::<2>(&case).unwrap();
        let ids = s.particles().ids().to_vec();
        fault(s.particles_mut(), b);
        fault(s.particles_mut(), a);
        let err = s.check().unwrap_err().to_string();
        // The lower index of the two is reported.
        let id = ids[a.min(b)].0;
        assert_names(&err, &[what, &format!("particle id {id}")]);
    }
}

/// `geometry.solid_walls` is for the curved 3D bodies: refused in 2D (an outline's layers
/// always conform), and a layout it does not know is named.
#[test]
fn solid_walls_is_checked() {
    let t = base().replacen("tank_min:", "solid_walls: Some(Conforming),\n        tank_min:", 1);
    assert_names(&refused(&t), &["geometry.solid_walls", "Some(Conforming)", "2D"]);
    let text = std::fs::read_to_string(common::root().join("cases/sphere_re20_3d.ron")).unwrap();
    assert!(text.contains("solid_walls: Some(Conforming),"));
    Case::from_ron(&text).unwrap();
    let t = text.replace("solid_walls: Some(Conforming),", "solid_walls: Some(Conformal),");
    assert_names(&refused(&t), &["Conformal", "Conforming"]);
}
