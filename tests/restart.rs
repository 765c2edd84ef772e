//! Checkpoint and restart (issue 20): a run stopped at a chosen step and resumed from its
//! checkpoint writes the same files, byte for byte, as the run that was never stopped; a run
//! killed with SIGKILL at random moments and resumed each time ends with the same files too,
//! and no file is ever left unreadable; a bad checkpoint or an unwritable folder is an error
//! that names the file.
//!
//! The cases are coarse versions of the dam break (dynamic walls, density diffusion), the
//! Re = 20 cylinder in the towing tank (inlet and outlet buffers, Adami walls, loads), the
//! hydrofoil (inlet and outlet, the wave-train observer with its averages and paths in
//! progress) and the dam break with a refined band and shifting, all with Verlet and a
//! corrective step every 40 steps: the forward steps are steps 1, 41, 81, ... So a stop after
//! step 40 checkpoints just before a corrective step, after step 41 at one, and after step 97
//! between two. And a 3D tank with symplectic steps and mDBC walls.

mod common;

use sph_cases::case::Case;
use sph_cases::run::{checkpoints, resume, run_case, CheckpointEvery, ResumeOptions, RunOptions};
use sph_cases::CaseError;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use common::case_with;

fn dam_break() -> Case {
    case_with("dam_break_2d.ron", &[("dp", "0.005"), ("end_time", "0.1")])
}

fn cylinder() -> Case {
    case_with(
        "cylinder_re20_2d.ron",
        &[
            ("dp", "0.016666666666666666"),
            ("end_time", "0.05"),
            ("output_interval", "0.02"),
            ("diagnostics_interval", "0.005"),
        ],
    )
}

fn hydrofoil() -> Case {
    case_with(
        "duncan_hydrofoil_2d.ron",
        &[
            ("dp", "0.019818181818181818"),
            ("end_time", "0.25"),
            ("output_interval", "0.05"),
            (
                "validation",
                "Some(WaveTrain(level: 0.436, steady_from: 0.1, x_range: (0.2, 3.0), waves_from: 1.15, \
                 paths: [[0.6, 0.15], [0.6, 0.3]]))",
            ),
        ],
    )
}

/// Every file of a run folder except its checkpoints, by path relative to the folder.
fn outputs(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                if p.file_name().is_some_and(|n| n != "checkpoints") {
                    walk(root, &p, out);
                }
            } else {
                out.insert(p.strip_prefix(root).unwrap().to_path_buf(), std::fs::read(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

fn assert_same_outputs(a: &Path, b: &Path) {
    let (fa, fb) = (outputs(a), outputs(b));
    assert_eq!(fa.keys().collect::<Vec<_>>(), fb.keys().collect::<Vec<_>>(), "the same files");
    for (name, bytes) in &fa {
        assert!(bytes == &fb[name], "{} differs between {} and {}", name.display(), a.display(), b.display());
    }
    for must in ["diagnostics.csv", "particles.pvd"] {
        assert!(fa.contains_key(Path::new(must)), "{must} written");
    }
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(f)
}

/// Runs `case` straight through, and again stopped after each step of `stops` and resumed;
/// the folders must hold the same files. The straight run uses `threads.0` threads, the
/// stopped one `threads.1`.
fn stopped_and_resumed_equals_straight(test: &str, case: &Case, stops: &[u64], threads: (usize, usize)) {
    let dir = common::root().join("cases");
    let straight =
        RunOptions { checkpoint: CheckpointEvery::Never, ..RunOptions::new(common::out_dir(test)) };
    let r = in_pool(threads.0, || run_case(case, &dir, &straight)).expect("straight run");
    assert!(r.steps > *stops.last().unwrap(), "{test}: the run takes {} steps, more than the stops", r.steps);
    let stopped = RunOptions {
        interrupt_at_step: Some(stops[0]),
        ..RunOptions::new(common::out_dir(&format!("{test}-stopped")))
    };
    let run_dir = stopped.out_dir.clone();
    match in_pool(threads.1, || run_case(case, &dir, &stopped)) {
        Err(CaseError::Interrupted { step, .. }) => assert_eq!(step, stops[0]),
        other => panic!("{test}: expected an interruption at step {}, got {other:?}", stops[0]),
    }
    for k in stops.iter().skip(1).copied().map(Some).chain([None]) {
        let ropts = ResumeOptions { interrupt_at_step: k, ..ResumeOptions::default() };
        match (k, in_pool(threads.1, || resume(&run_dir, &ropts))) {
            (Some(k), Err(CaseError::Interrupted { step, .. })) => assert_eq!(step, k),
            (None, Ok(done)) => assert_eq!((done.steps, done.time), (r.steps, r.time)),
            (k, other) => panic!("{test}: resume to {k:?} gave {other:?}"),
        }
    }
    assert_same_outputs(&straight.out_dir, &run_dir);
    let kept = checkpoints(&run_dir).unwrap();
    assert_eq!(kept.len(), 2, "the newest two checkpoints are kept: {kept:?}");
}

#[test]
fn a_dam_break_stopped_before_and_at_a_corrective_step_resumes_bit_for_bit_on_one_or_two_threads() {
    // Straight on two threads, stopped and resumed on one: the sums do not depend on the
    // thread count either (each particle sums its own row in a fixed order).
    stopped_and_resumed_equals_straight("restart-dam", &dam_break(), &[40, 41, 97], (2, 1));
    stopped_and_resumed_equals_straight("restart-dam-2", &dam_break(), &[40, 97], (2, 2));
}

#[test]
fn the_towing_tank_cylinder_with_inlet_outlet_and_loads_resumes_bit_for_bit() {
    stopped_and_resumed_equals_straight("restart-cylinder", &cylinder(), &[41, 97], (2, 2));
}

#[test]
fn the_coarse_hydrofoil_with_its_wave_train_in_progress_resumes_bit_for_bit() {
    // The stops fall in the steady part (from 0.1 s), so the averages and paths are in
    // progress at the checkpoint.
    let case = hydrofoil();
    stopped_and_resumed_equals_straight("restart-foil", &case, &[400, 441, 517], (2, 2));
}

#[test]
fn a_3d_tank_with_symplectic_steps_and_mdbc_walls_resumes_bit_for_bit() {
    let case = case_with(
        "still_water_3d.ron",
        &[("dp", "0.02"), ("end_time", "0.05"), ("boundary", "Mdbc"), ("output_interval", "0.01")],
    );
    assert_eq!(case.dimension, 3);
    stopped_and_resumed_equals_straight("restart-3d", &case, &[20, 41], (2, 1));
}

/// A half dam break on its symmetry plane (the column's centre line): the images, the rows
/// they were laid from and the displacement since they were laid are in the checkpoint, so
/// a stop between two layings resumes bit for bit.
#[test]
fn a_half_dam_break_on_a_symmetry_plane_resumes_bit_for_bit() {
    let case = case_with(
        "dam_break_2d.ron",
        &[
            ("dp", "0.005"),
            ("end_time", "0.06"),
            ("geometry.symmetry_plane", "Some(TankFace(axis: 0, side: Low))"),
            ("front", "None"),
            ("validation", "None"),
        ],
    );
    stopped_and_resumed_equals_straight("restart-symmetry", &case, &[41, 97], (2, 1));
}

/// The steps of `case` after which the neighbour list followed a removal without a build
/// (and, on a symmetry plane, the images were kept through one): stops there test that a
/// checkpoint holds the list and the images that the next step uses, which then differ from
/// what a build or a laying would make. There must be two at least.
fn steps_that_followed_a_removal<const D: usize>(case: &Case) -> Vec<u64> {
    let (mut solver, _) = sph_cases::build::solver::<D>(case).unwrap();
    let followed =
        |s: &sph_solver::Solver<D>| (s.neighbour_builds().1, s.symmetry().map_or(0, |m| m.followed()));
    let mut last = followed(&solver);
    let mut out = Vec::new();
    while solver.time() < case.end_time {
        solver.step().unwrap();
        let now = followed(&solver);
        if now.0 > last.0 && (solver.symmetry().is_none() || now.1 > last.1) {
            out.push(solver.steps());
        }
        last = now;
    }
    eprintln!("{}: a removal was followed after steps {out:?}", case.name);
    assert!(out.len() >= 2, "{}: the outlet's removals were followed after steps {out:?}", case.name);
    out
}

#[test]
fn the_towing_tank_cylinder_stopped_where_its_list_followed_the_outlet_resumes_bit_for_bit() {
    let case = cylinder();
    let stops = steps_that_followed_a_removal::<2>(&case);
    stopped_and_resumed_equals_straight(
        "restart-followed",
        &case,
        &[stops[0], stops[stops.len() / 2]],
        (2, 1),
    );
}

/// A 3D current with the symmetry plane y = 0 for a side (as the Wigley case has it): the
/// outlet's removals take their images with them, and the list follows both.
#[test]
fn a_3d_current_on_a_symmetry_plane_stopped_where_its_images_followed_the_outlet_resumes_bit_for_bit() {
    let case = case_with(
        "current_3d.ron",
        &[
            ("geometry.periodic", "None"),
            ("geometry.symmetry_plane", "Some(TankFace(axis: 1, side: Low))"),
            ("end_time", "0.2"),
            ("output_interval", "0.05"),
        ],
    );
    let stops = steps_that_followed_a_removal::<3>(&case);
    stopped_and_resumed_equals_straight(
        "restart-followed-plane",
        &case,
        &[stops[0], stops[stops.len() - 1]],
        (2, 2),
    );
}

#[test]
fn a_refined_dam_break_with_shifting_resumes_bit_for_bit() {
    // A band of level 1 across the column (splits at the start, merges as the fluid leaves
    // it, variable h in the neighbour list) and delta-plus shifting.
    let case = case_with(
        "dam_break_2d.ron",
        &[
            ("dp", "0.005"),
            ("end_time", "0.06"),
            ("shifting", "Some(DeltaPlus(speed: 1.5))"),
            (
                "refinement",
                "Some((pattern: Square, regions: [Box(min: [0.0, 0.02], max: [0.2, 0.06], level: 1)]))",
            ),
        ],
    );
    stopped_and_resumed_equals_straight("restart-refined", &case, &[41, 97], (2, 2));
}

/// A folder stopped once, with its checkpoints, for the error tests.
fn stopped_folder(test: &str) -> PathBuf {
    let opts = RunOptions { interrupt_at_step: Some(30), ..RunOptions::new(common::out_dir(test)) };
    let dir = opts.out_dir.clone();
    let e = run_case(&dam_break(), &common::root().join("cases"), &opts).unwrap_err();
    assert!(matches!(e, CaseError::Interrupted { step: 30, .. }), "{e}");
    dir
}

fn newest(dir: &Path) -> PathBuf {
    checkpoints(dir).unwrap().pop().expect("a checkpoint").1
}

#[test]
fn truncated_corrupted_and_foreign_checkpoints_are_refused_naming_the_file() {
    let dir = stopped_folder("restart-bad");
    let ck = newest(&dir);
    let good = std::fs::read(&ck).unwrap();
    let refuse = |bytes: &[u8], want: &[&str]| {
        std::fs::write(&ck, bytes).unwrap();
        let e = resume(&dir, &ResumeOptions::default()).unwrap_err().to_string();
        for w in want.iter().chain(&[ck.file_name().unwrap().to_str().unwrap()]) {
            assert!(e.contains(w), "error `{e}` does not mention `{w}`");
        }
    };
    refuse(&good[..good.len() / 2], &["truncated"]);
    let mut flipped = good.clone();
    let k = flipped.len() - 100;
    flipped[k] ^= 1;
    refuse(&flipped, &["corrupted", "checksum"]);
    refuse(&std::fs::read(dir.join("particles.pvd")).unwrap(), &["not a naval-sph checkpoint"]);
    refuse(b"", &["truncated"]);
    // A checkpoint of another case copied into the folder.
    let other = stopped_folder("restart-other");
    let mut changed = Case::from_ron(&std::fs::read_to_string(other.join("case.ron")).unwrap()).unwrap();
    changed.name = "another_case".into();
    std::fs::write(other.join("case.ron"), changed.to_ron().unwrap()).unwrap();
    let e = resume(&other, &ResumeOptions::default()).unwrap_err().to_string();
    assert!(e.contains("not the case in") && e.contains("case.ron"), "{e}");
    // No checkpoint at all.
    let empty = common::out_dir("restart-none");
    std::fs::create_dir_all(&empty).unwrap();
    let e = resume(&empty, &ResumeOptions::default()).unwrap_err().to_string();
    assert!(e.contains("no checkpoint"), "{e}");
    // The good checkpoint still resumes.
    std::fs::write(&ck, &good).unwrap();
    resume(&dir, &ResumeOptions::default()).expect("the intact checkpoint resumes");
}

#[test]
fn a_full_disk_or_an_unusable_folder_stops_the_run_naming_the_path() {
    let case = dam_break();
    let cases = common::root().join("cases");
    // The output folder is a file.
    let file = common::out_dir("restart-file");
    std::fs::write(&file, b"x").unwrap();
    let e = run_case(&case, &cases, &RunOptions::new(file.join("run"))).unwrap_err().to_string();
    assert!(e.contains(&file.display().to_string()), "{e}");
    // A full disk: diagnostics.csv is /dev/full, where every write fails with ENOSPC.
    let dir = common::out_dir("restart-full");
    std::fs::create_dir_all(&dir).unwrap();
    std::os::unix::fs::symlink("/dev/full", dir.join("diagnostics.csv")).unwrap();
    let e = run_case(&case, &cases, &RunOptions::new(&dir)).unwrap_err().to_string();
    assert!(e.contains("diagnostics.csv") && e.to_lowercase().contains("space"), "{e}");
    // The checkpoint folder cannot be made (a file of that name).
    let dir = common::out_dir("restart-ckdir");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("checkpoints"), b"x").unwrap();
    let opts = RunOptions { interrupt_at_step: Some(5), ..RunOptions::new(&dir) };
    let e = run_case(&case, &cases, &opts).unwrap_err().to_string();
    assert!(e.contains("checkpoints"), "{e}");
}

/// The kill test: the CLI runs the dam break with a checkpoint every 5 ms of simulated time
/// (dozens per second of wall-clock, so kills land inside checkpoint and snapshot writes
/// too) and is killed with SIGKILL after a random delay, `kills` times, resumed after each
/// (or started again if it died before its first checkpoint); after every kill each
/// checkpoint must read back and each CSV parse. The final files must equal those of a run
/// never killed.
fn killed_and_resumed_equals_straight(test: &str, kills: usize, seed: u64) {
    use std::process::Command;
    let exe = env!("CARGO_BIN_EXE_sph-cases");
    let case = common::root().join("cases/dam_break_2d.ron");
    let args = |out: &Path| -> Vec<String> {
        [
            "run",
            case.to_str().unwrap(),
            "--quiet",
            "--threads",
            "2",
            "--set",
            "dp=0.004",
            "--end-time",
            "0.25",
            "--checkpoint-every",
            "0.005",
            "--out",
            out.to_str().unwrap(),
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let straight = common::out_dir(test);
    let ok = Command::new(exe).args(args(&straight)).output().unwrap();
    assert!(ok.status.success(), "{}", String::from_utf8_lossy(&ok.stderr));
    let dir = common::out_dir(&format!("{test}-killed"));
    // A fixed sequence of delays for a given seed.
    let mut rng = common::Rng(seed);
    let (mut killed, mut restarts) = (0, 0);
    loop {
        let fresh = checkpoints(&dir).map(|c| c.is_empty()).unwrap_or(true);
        let mut cmd = Command::new(exe);
        if fresh {
            cmd.args(args(&dir));
            restarts += 1;
        } else {
            cmd.args(["resume", dir.to_str().unwrap(), "--quiet", "--threads", "2"]);
        }
        let mut child =
            cmd.stdout(std::process::Stdio::null()).stderr(std::process::Stdio::piped()).spawn().unwrap();
        if killed == kills {
            let out = child.wait_with_output().unwrap();
            assert!(out.status.success(), "last resume: {}", String::from_utf8_lossy(&out.stderr));
            break;
        }
        std::thread::sleep(std::time::Duration::from_secs_f64(0.05 + 0.6 * rng.unit()));
        let _ = child.kill();
        let status = child.wait().unwrap();
        killed += 1;
        if status.success() {
            // It finished before the kill: start the count again from a fresh run.
            std::fs::remove_dir_all(&dir).unwrap();
            continue;
        }
        for (_, ck) in checkpoints(&dir).unwrap() {
            sph_io::read_checkpoint(&ck).unwrap_or_else(|e| panic!("after kill {killed}: {e}"));
        }
        for csv in ["diagnostics.csv", "gauges.csv"] {
            let p = dir.join(csv);
            if p.exists() {
                sph_io::CsvTable::read(&p).unwrap_or_else(|e| panic!("after kill {killed}: {e}"));
            }
        }
    }
    eprintln!("{test}: {killed} kills, {restarts} fresh starts");
    assert_same_outputs(&straight, &dir);
}

#[test]
fn a_run_killed_twenty_times_at_random_ends_with_the_files_of_a_run_never_killed() {
    killed_and_resumed_equals_straight("restart-kill", 20, 0x9e37_79b9_7f4a_7c15);
}

#[test]
#[ignore = "200 kills, about 90 s: cargo test --release -p sph-cases --test restart -- --ignored"]
fn a_run_killed_two_hundred_times_at_random_ends_with_the_files_of_a_run_never_killed() {
    killed_and_resumed_equals_straight("restart-kill-long", 200, 0x2545_f491_4f6c_dd1d);
}

/// A checkpoint written before the ledger counted refused merges holds five refinement
/// counts: it restores with none refused; six restore as they are; any other length is
/// refused naming the record.
#[test]
fn refinement_counts_of_the_older_layout_restore_with_no_merges_refused() {
    let case = case_with("dam_break_2d.ron", &[("dp", "0.02")]);
    let (mut solver, _) = sph_cases::build::solver::<2>(&case).unwrap();
    for _ in 0..3 {
        solver.step().unwrap();
    }
    let mut state = sph_core::State::new();
    solver.save_state(&mut state);
    let restored = |counts: &[u64]| {
        let mut s = state.clone();
        s.put_counts("solver.refined.counts", counts);
        let (mut fresh, _) = sph_cases::build::solver::<2>(&case).unwrap();
        fresh.restore_state(&s).map(|_| fresh.refined())
    };
    let old = restored(&[7, 5, 3, 40, 30]).unwrap();
    assert_eq!(
        (old.splits, old.merges, old.blocked, old.merge_blocked, old.created, old.removed),
        (7, 5, 3, 0, 40, 30)
    );
    let new = restored(&[7, 5, 3, 2, 40, 30]).unwrap();
    assert_eq!((new.merge_blocked, new.created, new.removed), (2, 40, 30));
    let e = restored(&[1, 2, 3]).unwrap_err().to_string();
    assert!(e.contains("solver.refined.counts"), "{e}");
}
