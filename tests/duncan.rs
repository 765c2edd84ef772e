//! Duncan's hydrofoil (issue 6), coarse: c/dp = 10, about 4,000 fluid particles, 9 s of flow.
//! Waves form behind the foil, their wavelength is within 10% of the linear 2 pi U^2 / g, and
//! the lift (vertical load less buoyancy) is positive. The gap between the foil and the fluid
//! (the boundary-layer artefact, measured in flow from the run's VTK snapshots) stays small.

mod common;

use sph_cases::case::Case;
use sph_cases::run::run_case;

#[test]
fn a_coarse_hydrofoil_makes_waves_of_the_linear_wavelength_and_lifts() {
    let sets: Vec<(String, String)> = [
        ("dp", "0.019818181818181818"),
        ("end_time", "9.0"),
        (
            "validation",
            "Some(WaveTrain(level: 0.436, steady_from: 5.5, x_range: (0.2, 3.0), waves_from: 1.15, \
             paths: [[0.6, 0.15], [0.6, 0.3]]))",
        ),
    ]
    .iter()
    .map(|(k, v)| (k.to_string(), v.to_string()))
    .collect();
    let path = common::root().join("cases/duncan_hydrofoil_2d.ron");
    let case = Case::from_file_with(&path, &sets).unwrap();
    let mut opts = common::options("duncan-coarse");
    opts.write_vtk = true;
    let report = run_case(&case, path.parent().unwrap(), &opts).expect("the hydrofoil runs");
    let w = report.waves.expect("a wave report");
    eprintln!(
        "wavelength {:.4} m (linear {:.4}), {} crests, heights {:?}, lift {:.2} N/m (C_l {:.3}), circulation {:.4} m^2/s, linear amplitude {:.4} / {:.4} m",
        w.train.wavelength,
        w.wavelength_linear,
        w.train.crests.len(),
        w.train.heights,
        w.lift,
        w.lift_coefficient,
        w.circulation,
        w.amplitude_point_vortex,
        w.amplitude_thin_airfoil
    );
    assert!(w.train.crests.len() >= 3 && w.train.troughs.len() >= 3, "waves behind the foil: {:?}", w.train);
    assert!(w.train.heights.iter().take(3).all(|h| *h > 0.0));
    let error = (w.train.wavelength / w.wavelength_linear - 1.0).abs();
    assert!(
        error <= 0.10,
        "wavelength {} vs {}: {:.1}%",
        w.train.wavelength,
        w.wavelength_linear,
        100.0 * error
    );
    assert!(w.lift > 0.0, "lift {}", w.lift);
    for file in
        ["free_surface.csv", "free_surface.png", "waves.csv", "forces.csv", "paths.png", "streamlines.png"]
    {
        assert!(opts.out_dir.join(file).exists(), "{file}");
    }
    // The artefact in flow, from the snapshots read back: Adami's gap around the foil stays
    // below the bound its still-water test asserts (0.3), and the foil looks neither 10%
    // thicker nor 15% thinner than it is (in flow the fluid comes closer than dp/2: G < 0).
    let (gaps, snapshots) = sph_cases::sweep::gaps_of_run(&case, &opts.out_dir, 5.5).expect("gaps");
    let foil = &gaps.surfaces[0];
    eprintln!(
        "foil in flow: G = {:.3}, t_eff/t = {:.3} over {snapshots} snapshots",
        foil.gap_ratio,
        foil.thickness_ratio.unwrap()
    );
    assert!(snapshots >= 10, "{snapshots} snapshots");
    assert_eq!(gaps.bins.len(), 10);
    assert!(foil.gap_ratio.abs() < 0.3 && (0.85..1.1).contains(&foil.thickness_ratio.unwrap()), "{foil:?}");
    // Both followed particles travel downstream past the foil at about U.
    let paths = std::fs::read_to_string(opts.out_dir.join("paths.csv")).unwrap();
    for k in [0.0, 1.0] {
        let rows: Vec<Vec<f64>> = paths
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect::<Vec<f64>>())
            .filter(|r| r[1] == k)
            .collect();
        assert!(rows.len() > 50, "path {k}: {} points", rows.len());
        let (first, last) = (&rows[0], &rows[rows.len() - 1]);
        let speed = (last[2] - first[2]) / (last[0] - first[0]);
        assert!(
            last[2] > 1.5 && (speed / 0.8 - 1.0).abs() < 0.15,
            "path {k}: to x = {}, at {speed} m/s",
            last[2]
        );
    }
}
