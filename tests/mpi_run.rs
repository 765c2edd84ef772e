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
use std::path::Path;
use std::process::Command;

const STEPS: u64 = 200;

/// Runs `cases/{file}` with `sets` on two MPI processes into `out`.
fn mpirun(file: &str, sets: &[(&str, &str)], out: &Path) {
    mpirun_with(file, sets, out, &[]);
}

/// As [`mpirun`], with the further options `more` of `sph-cases run`.
fn mpirun_with(file: &str, sets: &[(&str, &str)], out: &Path, more: &[&str]) {
    let status = mpirun_command(file, sets, out, more).status().expect("mpirun starts (Open MPI installed)");
    assert!(status.success(), "mpirun -n 2 sph-cases run {file}: {status}");
}

/// The command `mpirun -n 2 sph-cases run cases/{file}` with `sets` and the options `more`.
fn mpirun_command(file: &str, sets: &[(&str, &str)], out: &Path, more: &[&str]) -> Command {
    let mut cmd = Command::new("mpirun");
    cmd.args(["--allow-run-as-root", "--oversubscribe", "-n", "2"])
        .arg(env!("CARGO_BIN_EXE_sph-cases"))
        .arg("run")
        .arg(common::root().join("cases").join(file))
        .args(["--quiet", "--threads", "1", "--max-steps", &STEPS.to_string(), "--out"])
        .arg(out)
        .args(more);
    for (k, v) in sets {
        cmd.args(["--set", &format!("{k}={v}")]);
    }
    cmd
}

/// `mpirun -n 2` on `cases/{file}` with `sets` against the same case stepped in this
/// process; `length` scales the position differences (the tank's length, m).
fn check(file: &str, sets: &[(&str, &str)], length: Real) -> std::path::PathBuf {
    let case = common::case_with(file, sets);
    let (mut solver, _) = build::solver::<2>(&case).unwrap();
    for _ in 0..STEPS {
        solver.step().unwrap();
    }
    // A symmetry plane's images are halo rows: the snapshot pieces hold the own particles.
    let whole = solver.own_particles();
    let out = common::out_dir(&format!("mpi_run-{}", case.name));
    mpirun(file, sets, &out);
    let state = common::last_snapshot(&out, 2);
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

/// Refinement across two processes: the towing-tank cylinder with a refined ring (level 1,
/// a pass every 10 steps, no merges; tests/distributed.rs cuts through the ring on thread
/// ranks). Each process splits its own particles and the two number their daughters in
/// consecutive blocks; the daughters are matched by id.
#[test]
fn refinement_on_two_processes_steps_as_one() {
    let ring =
        "Some((pattern: Square, merge: false, every: 10, regions: [Band(body: 0, width: 0.1, level: 1)]))";
    check(
        "cylinder_re20_2d.ron",
        &[("dp", "0.016666666666666666"), ("refinement", ring), ("name", "\"refined_cylinder\"")],
        2.7,
    );
}

/// A symmetry plane across two processes: the right half of a dam break whose column (2a wide
/// and high, a = 57.15 mm, dp = a/16) stands in the middle of a tank 4a wide and 8a tall, run
/// as its half with the centre line a symmetry plane. The tank is taller than wide, so the
/// processes' slabs are cut along y and the plane spans both: each lays the images of what it
/// holds, its neighbour's copies included (tests/distributed.rs checks more layouts on thread
/// ranks).
#[test]
fn a_symmetry_plane_on_two_processes_steps_as_one() {
    let a: Real = 0.05715;
    let geometry = format!(
        "Geometry(tank_min: [0.0, 0.0], tank_max: [{}, {}], fluid: [FluidBlock(min: [0.0, 0.0], \
         max: [{a}, {}])], symmetry_plane: Some(TankFace(axis: 0, side: Low)))",
        2.0 * a,
        8.0 * a,
        2.0 * a
    );
    let dp = format!("{}", a / 16.0);
    let sets = [
        ("dp", dp.as_str()),
        ("front", "None"),
        ("validation", "None"),
        ("gauges", "[]"),
        ("geometry", geometry.as_str()),
        ("name", "\"half_dam_break\""),
    ];
    let out = check("dam_break_2d.ron", &sets, 8.0 * a);
    // Both processes' pieces reach the plane: the cut runs along y, across it.
    for rank in 0..2 {
        let piece = sph_io::VtuFile::read(&last_piece(&out, rank)).unwrap();
        let x_min = piece.f64s("Points").unwrap().iter().step_by(3).fold(Real::INFINITY, |m, &x| m.min(x));
        assert!(x_min < a / 16.0, "rank {rank}'s piece reaches the plane x = 0: nearest x {x_min} m");
    }
}

/// Rank `rank`'s piece of the last snapshot under `out`.
fn last_piece(out: &Path, rank: usize) -> std::path::PathBuf {
    let vtk = out.join("vtk");
    let mut pvtu: Vec<String> = std::fs::read_dir(&vtk)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".pvtu"))
        .collect();
    pvtu.sort();
    let stem = pvtu.last().expect("a .pvtu was written").trim_end_matches(".pvtu").to_string();
    vtk.join(format!("{stem}_{rank}.vtu"))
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
    common::assert_same_forces(&opts.out_dir, &out);
}

/// `mpirun -n 2 sph-cases resume`: a run of 200 steps with a checkpoint every 0.02 s of
/// simulated time, resumed from its newest checkpoints (one per rank) in the same folder,
/// ends in the same last snapshot, bit for bit, and the same forces.csv.
#[test]
fn two_mpi_processes_resume_from_their_checkpoints() {
    let sets = [("dp", "0.019818181818181818"), ("diagnostics_interval", "0.005")];
    let out = common::out_dir("mpi_run-resume");
    mpirun_with("duncan_hydrofoil_2d.ron", &sets, &out, &["--checkpoint-every", "0.02"]);
    let first = common::last_snapshot(&out, 2);
    let forces = std::fs::read_to_string(out.join("forces.csv")).unwrap();
    let newest = sph_cases::run::checkpoints_of(&out, &sph_cases::run::rank_suffix(1)).unwrap();
    let (step, _) = newest.last().expect("rank 1 wrote checkpoints");
    assert!(*step > 0 && *step < STEPS, "the newest checkpoint is inside the run: step {step}");
    let status = Command::new("mpirun")
        .args(["--allow-run-as-root", "--oversubscribe", "-n", "2"])
        .arg(env!("CARGO_BIN_EXE_sph-cases"))
        .args(["resume", "--quiet", "--threads", "1"])
        .arg(&out)
        .status()
        .expect("mpirun starts");
    assert!(status.success(), "mpirun -n 2 sph-cases resume: {status}");
    let again = common::last_snapshot(&out, 2);
    assert_eq!(first.len(), again.len(), "particles");
    for (id, row) in &first {
        assert!(again.get(id) == Some(row), "id {id}: {row:?} against {:?}", again.get(id));
    }
    assert_eq!(forces, std::fs::read_to_string(out.join("forces.csv")).unwrap(), "forces.csv");
}

/// A snapshot piece that one process cannot write ends the job with an error from each
/// process, instead of leaving the other waiting for it (rank 1's piece of the third snapshot
/// is made a folder). tests/distributed.rs checks the same on thread ranks.
#[test]
fn an_output_that_fails_on_one_process_ends_the_job() {
    let out = common::out_dir("mpi_run-fail-piece");
    std::fs::create_dir_all(out.join("vtk").join("particles_00002_1.vtu")).unwrap();
    let log = out.with_extension("stderr");
    let mut cmd = mpirun_command("dam_break_2d.ron", &[("output_interval", "0.002")], &out, &[]);
    cmd.stdout(std::process::Stdio::null()).stderr(std::fs::File::create(&log).unwrap());
    let mut child = cmd.spawn().expect("mpirun starts (Open MPI installed)");
    // The run fails near step 75 of 200, a second or two in; a hang would never end.
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(300);
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if std::time::Instant::now() > deadline {
            // mpirun passes SIGTERM on to its ranks (a SIGKILL would leave them running).
            let _ = Command::new("kill").args(["-TERM", &child.id().to_string()]).status();
            std::thread::sleep(std::time::Duration::from_secs(10));
            let _ = child.kill();
            panic!("mpirun -n 2 still running after 300 s: a rank waits for the one that failed");
        }
        std::thread::sleep(std::time::Duration::from_millis(200));
    };
    let said = std::fs::read_to_string(&log).unwrap();
    assert!(!status.success(), "the job reports the failure: {status}\n{said}");
    assert!(said.contains("rank 1:") && said.contains("particles_00002_1.vtu"), "{said}");
    assert!(said.contains("rank 0:") && said.contains("rank 1 failed while"), "{said}");
    let _ = std::fs::remove_file(&log);
}
