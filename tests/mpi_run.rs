//! `mpirun -n 2 sph-cases run` against the undivided run of the same case: the particles of
//! the last snapshot's pieces, matched by id, after 200 steps. Built and run only with the
//! `mpi` feature (`.ci/run` installs Open MPI and runs it); the thread-rank test
//! (tests/distributed.rs) covers the same decomposition without MPI.
#![cfg(feature = "mpi")]

mod common;

use sph_cases::build;
use sph_core::Real;
use sph_io::VtuFile;
use std::process::Command;

const STEPS: u64 = 200;

#[test]
fn two_mpi_processes_step_as_one() {
    let case = common::case("dam_break_2d.ron");
    let (mut solver, _) = build::solver::<2>(&case).unwrap();
    for _ in 0..STEPS {
        solver.step().unwrap();
    }
    let whole = solver.particles();
    let out = common::out_dir("mpi_run");
    let status = Command::new("mpirun")
        .args(["--allow-run-as-root", "--oversubscribe", "-n", "2"])
        .arg(env!("CARGO_BIN_EXE_sph-cases"))
        .arg("run")
        .arg(common::root().join("cases/dam_break_2d.ron"))
        .args(["--quiet", "--threads", "1", "--max-steps", &STEPS.to_string(), "--out"])
        .arg(&out)
        .status()
        .expect("mpirun starts (Open MPI installed)");
    assert!(status.success(), "mpirun -n 2 sph-cases run: {status}");
    // The last snapshot: its pieces, one per rank.
    let vtk = out.join("vtk");
    let mut last: Vec<_> = std::fs::read_dir(&vtk)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".pvtu"))
        .collect();
    last.sort();
    let stem = last.last().expect("a .pvtu was written").trim_end_matches(".pvtu").to_string();
    let mut state = std::collections::HashMap::new();
    for rank in 0..2 {
        let piece = VtuFile::read(&vtk.join(format!("{stem}_{rank}.vtu"))).unwrap();
        let (ids, x, v, rho) = (
            piece.u64s("id").unwrap(),
            piece.f64s("Points").unwrap(),
            piece.f64s("velocity").unwrap(),
            piece.f64s("density").unwrap(),
        );
        for (k, id) in ids.iter().enumerate() {
            assert!(
                state.insert(*id, ([x[3 * k], x[3 * k + 1]], [v[3 * k], v[3 * k + 1]], rho[k])).is_none(),
                "id {id} twice"
            );
        }
    }
    assert_eq!(state.len(), whole.len(), "every particle is in exactly one piece");
    let v_max = whole.velocities().iter().map(|v| v.norm()).fold(0.0, Real::max);
    let mut worst = [0.0 as Real; 3];
    for i in 0..whole.len() {
        let (x, v, rho) = state[&whole.ids()[i].0];
        let (wx, wv) = (whole.positions()[i], whole.velocities()[i]);
        worst[0] = worst[0].max(((x[0] - wx.x).powi(2) + (x[1] - wx.y).powi(2)).sqrt() / 0.4572);
        worst[1] = worst[1].max(((v[0] - wv.x).powi(2) + (v[1] - wv.y).powi(2)).sqrt() / v_max);
        worst[2] = worst[2].max((rho - whole.densities()[i]).abs() / 1000.0);
    }
    println!("mpirun -n 2 against one process after {STEPS} steps: differences {worst:?}");
    for (what, e) in ["position", "velocity", "density"].iter().zip(worst) {
        assert!(e <= 1e-12, "{what} differs by {e:e} (relative)");
    }
}
