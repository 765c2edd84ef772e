//! `mpirun -n 2 sph-cases run` against the undivided run of the same case: the particles of
//! the last snapshot's pieces, matched by id, after 200 steps, on the dam break, the towing
//! tank's cylinder and the coarse hydrofoil (the last two with an inlet that creates particles
//! and an outlet that removes them); and for the hydrofoil the same `forces.csv` as the run in
//! one process. Built and run only with the `mpi` feature (`.ci/run` installs Open MPI and
//! runs it); the thread-rank tests (tests/distributed.rs) cover the same decomposition without
//! MPI.
//!
//! The states agree to round-off (1e-12 relative), not bit for bit: a rank stores its halo
//! after its own particles, so the order of a sum within a cell can differ (tests/distributed.rs).
#![cfg(feature = "mpi")]

mod common;

use sph_cases::build;
use sph_core::Real;
use sph_io::VtuFile;
use std::collections::HashMap;
use std::path::Path;
use std::process::Command;

const STEPS: u64 = 200;

/// One particle's position, velocity and density as a piece holds it.
type Row = ([Real; 2], [Real; 2], Real);

/// Runs `cases/{file}` with `sets` on two MPI processes into `out`.
fn mpirun(file: &str, sets: &[(&str, &str)], out: &Path) {
    let mut cmd = Command::new("mpirun");
    cmd.args(["--allow-run-as-root", "--oversubscribe", "-n", "2"])
        .arg(env!("CARGO_BIN_EXE_sph-cases"))
        .arg("run")
        .arg(common::root().join("cases").join(file))
        .args(["--quiet", "--threads", "1", "--max-steps", &STEPS.to_string(), "--out"])
        .arg(out);
    for (k, v) in sets {
        cmd.args(["--set", &format!("{k}={v}")]);
    }
    let status = cmd.status().expect("mpirun starts (Open MPI installed)");
    assert!(status.success(), "mpirun -n 2 sph-cases run {file}: {status}");
}

/// The particles of the last snapshot's pieces, by id (each id in exactly one piece).
fn last_snapshot(out: &Path) -> HashMap<u64, Row> {
    let vtk = out.join("vtk");
    let mut last: Vec<_> = std::fs::read_dir(&vtk)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".pvtu"))
        .collect();
    last.sort();
    let stem = last.last().expect("a .pvtu was written").trim_end_matches(".pvtu").to_string();
    let mut state = HashMap::new();
    for rank in 0..2 {
        let piece = VtuFile::read(&vtk.join(format!("{stem}_{rank}.vtu"))).unwrap();
        let (ids, x, v, rho) = (
            piece.u64s("id").unwrap(),
            piece.f64s("Points").unwrap(),
            piece.f64s("velocity").unwrap(),
            piece.f64s("density").unwrap(),
        );
        for (k, id) in ids.iter().enumerate() {
            let row = ([x[3 * k], x[3 * k + 1]], [v[3 * k], v[3 * k + 1]], rho[k]);
            assert!(state.insert(*id, row).is_none(), "id {id} twice");
        }
    }
    state
}

/// The numbers of a CSV file after its header, row by row.
fn csv(path: &Path) -> Vec<Vec<Real>> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines().skip(1).map(|l| l.split(',').map(|v| v.trim().parse().unwrap()).collect()).collect()
}

/// `mpirun -n 2` on `cases/{file}` with `sets` against the same case stepped in this
/// process; `length` scales the position differences (the tank's length, m).
fn check(file: &str, sets: &[(&str, &str)], length: Real) -> std::path::PathBuf {
    let case = common::case_with(file, sets);
    let (mut solver, _) = build::solver::<2>(&case).unwrap();
    for _ in 0..STEPS {
        solver.step().unwrap();
    }
    let whole = solver.particles();
    let out = common::out_dir(&format!("mpi_run-{}", case.name));
    mpirun(file, sets, &out);
    let state = last_snapshot(&out);
    assert_eq!(state.len(), whole.len(), "{file}: every particle is in exactly one piece");
    let v_max = whole.velocities().iter().map(|v| v.norm()).fold(0.0, Real::max);
    assert!(v_max > 0.1, "{file}: the flow is moving: {v_max} m/s");
    let mut worst = [0.0 as Real; 3];
    for i in 0..whole.len() {
        let (x, v, rho) = state[&whole.ids()[i].0];
        let (wx, wv) = (whole.positions()[i], whole.velocities()[i]);
        worst[0] = worst[0].max(((x[0] - wx.x).powi(2) + (x[1] - wx.y).powi(2)).sqrt() / length);
        worst[1] = worst[1].max(((v[0] - wv.x).powi(2) + (v[1] - wv.y).powi(2)).sqrt() / v_max);
        worst[2] = worst[2].max((rho - whole.densities()[i]).abs() / 1000.0);
    }
    println!("{file}: mpirun -n 2 against one process after {STEPS} steps: differences {worst:?}");
    for (what, e) in ["position", "velocity", "density"].iter().zip(worst) {
        assert!(e <= 1e-12, "{file}: {what} differs by {e:e} (relative)");
    }
    out
}

#[test]
fn two_mpi_processes_step_as_one() {
    check("dam_break_2d.ron", &[], 0.4572);
}

#[test]
fn the_towing_tank_cylinder_on_two_processes_steps_as_one() {
    check("cylinder_re20_2d.ron", &[("dp", "0.016666666666666666")], 2.7);
}

/// The coarse hydrofoil: the same particles, and the same `forces.csv` as the run in one
/// process (the loads summed over the ranks; 1e-9 of the largest value, round-off).
#[test]
fn the_coarse_hydrofoil_on_two_processes_steps_and_measures_as_one() {
    let sets = [("dp", "0.019818181818181818"), ("diagnostics_interval", "0.005")];
    let out = check("duncan_hydrofoil_2d.ron", &sets, 3.9);
    let case = common::case_with("duncan_hydrofoil_2d.ron", &sets);
    let opts = sph_cases::run::RunOptions { max_steps: Some(STEPS), ..common::options("mpi_run-foil-one") };
    sph_cases::run::run_case(&case, &common::root().join("cases"), &opts).unwrap();
    let (a, b) = (csv(&opts.out_dir.join("forces.csv")), csv(&out.join("forces.csv")));
    assert!(a.len() > 5, "forces.csv has {} rows", a.len());
    assert_eq!(a.len(), b.len(), "forces.csv rows");
    let scale = a.iter().flatten().fold(0.0 as Real, |m, v| m.max(v.abs()));
    let worst = a.iter().flatten().zip(b.iter().flatten()).map(|(x, y)| (x - y).abs()).fold(0.0, Real::max);
    println!("forces.csv: {} rows, largest value {scale:.4e}, largest difference {worst:.3e}", a.len());
    assert!(worst <= 1e-9 * scale, "forces.csv differs by {worst:e} (largest value {scale:e})");
}
