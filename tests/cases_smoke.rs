//! Every case file in cases/ parses, builds and runs a few steps, so no example rots.

mod common;

use sph_cases::run::run_file;

#[test]
fn every_case_runs_a_few_steps() {
    let mut ran = 0;
    for entry in std::fs::read_dir(common::root().join("cases")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("ron") {
            continue;
        }
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        let mut opts = common::options(&format!("smoke-{name}"));
        opts.max_steps = Some(5);
        opts.write_vtk = true;
        let report = run_file(&path, &opts).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(report.steps, 5, "{name}");
        assert!(report.time > 0.0, "{name}");
        let diag = std::fs::read_to_string(opts.out_dir.join("diagnostics.csv")).unwrap();
        assert!(diag.starts_with("t,dt,step,particles,mass,kinetic_energy,rho_min,rho_max"), "{name}");
        let pvd = std::fs::read_to_string(opts.out_dir.join("particles.pvd")).unwrap();
        assert!(pvd.contains("vtk/particles_00000.vtu"), "{name}");
        // The run records its case, and the record reads back to the same case.
        let written = std::fs::read_to_string(opts.out_dir.join("case.ron")).unwrap();
        let case = sph_cases::case::Case::from_file(&path).unwrap();
        assert_eq!(sph_cases::case::Case::from_ron(&written).unwrap(), case, "{name}");
        ran += 1;
    }
    assert!(ran >= 4, "expected at least 4 case files, ran {ran}");
}

/// A towing-tank case writes the open-boundary books in diagnostics.csv and the loads on its
/// body in forces.csv.
#[test]
fn towing_tank_outputs_have_their_columns() {
    use sph_cases::run::run_file_with;
    let path = common::root().join("cases/cylinder_re20_2d.ron");
    let mut opts = common::options("smoke-towing-columns");
    opts.max_steps = Some(40);
    let sets = vec![
        ("dp".to_string(), "0.02".to_string()),
        ("diagnostics_interval".to_string(), "0.001".to_string()),
    ];
    run_file_with(&path, &sets, &opts).unwrap();
    let diag = sph_io::CsvTable::read(&opts.out_dir.join("diagnostics.csv")).unwrap();
    assert!(
        diag.header.ends_with(
            &["created", "removed", "mass_in", "mass_out", "flux_in", "flux_out"].map(String::from)
        ),
        "{:?}",
        diag.header
    );
    let forces = sph_io::CsvTable::read(&opts.out_dir.join("forces.csv")).unwrap();
    assert_eq!(
        forces.header,
        [
            "t",
            "body",
            "fx",
            "fy",
            "moment",
            "fx_pressure",
            "fy_pressure",
            "fx_viscous",
            "fy_viscous",
            "cd",
            "cl"
        ]
    );
    let rows = forces.rows;
    assert!(rows.len() >= 3, "{} rows", rows.len());
    // The stream pushes the cylinder downstream; C_d is F_x / (rho0 U^2 D / 2).
    let last = rows.last().unwrap();
    assert!(last[2] > 0.0, "drag {}", last[2]);
    assert!((last[9] - last[2] / (0.5 * 1000.0 * 1.0 * 0.1)).abs() < 1e-9 * last[2].abs());
    // The parts add up to the force: (total, pressure, viscous) columns of x and of y.
    for r in &rows {
        for (axis, (total, pressure, viscous)) in [("fx", (2, 5, 7)), ("fy", (3, 6, 8))] {
            assert!(
                (r[pressure] + r[viscous] - r[total]).abs() <= 1e-9 * r[total].abs().max(1.0),
                "{axis} {} = {} + {}",
                r[total],
                r[pressure],
                r[viscous]
            );
        }
    }
    // Monaghan-Kos gives no loads: no forces.csv rather than a wrong one.
    let mut opts = common::options("smoke-towing-monaghan");
    opts.max_steps = Some(5);
    let mut sets = sets.clone();
    sets.push(("boundary".to_string(), "Monaghan".to_string()));
    sets.push(("wall_slip".to_string(), "None".to_string()));
    run_file_with(&path, &sets, &opts).unwrap();
    assert!(!opts.out_dir.join("forces.csv").exists());
}

/// In 3D the coefficients are over an area: a hull's over its wetted surface below the
/// design waterline (C_T = R / (rho0 U^2 S / 2)), S = 0.14879 L^2 for the Wigley proportions
/// (checked against the hull's triangulation in sph-geometry), and the case's hull is a half
/// hull on the symmetry plane, so its loads and its S are halves.
#[test]
fn a_hulls_coefficients_are_over_its_wetted_surface() {
    use sph_cases::run::run_file_with;
    let path = common::root().join("cases/wigley_fn025_3d.ron");
    let mut opts = common::options("smoke-wigley-coefficients");
    opts.max_steps = Some(3);
    let sets = vec![
        ("force_coefficients".to_string(), "Some(ForceCoefficients(speed: 1.238))".to_string()),
        ("diagnostics_interval".to_string(), "1e-5".to_string()),
    ];
    run_file_with(&path, &sets, &opts).unwrap();
    let forces = sph_io::CsvTable::read(&opts.out_dir.join("forces.csv")).unwrap();
    assert_eq!(forces.header[14..], ["cd", "cl"].map(String::from));
    let half_s = 0.5 * 0.14879 * 2.5 * 2.5;
    let scale = 2.0 / (1000.0 * 1.238 * 1.238 * half_s);
    assert!(!forces.rows.is_empty());
    for r in &forces.rows {
        assert!((r[14] - scale * r[2]).abs() <= 1e-4 * (scale * r[2]).abs(), "cd {} for fx {}", r[14], r[2]);
        assert!((r[15] - scale * r[4]).abs() <= 1e-4 * (scale * r[4]).abs(), "cl {} for fz {}", r[15], r[4]);
    }
}
