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
        ran += 1;
    }
    assert!(ran >= 4, "expected at least 4 case files, ran {ran}");
}
