//! A panic in one process of an MPI job ends the job instead of leaving the others waiting
//! for it in their next collective (`MpiWorld::init` installs a hook that calls `MPI_Abort`).
//!
//! Its own harness: run plainly (`cargo test -p sph-parallel --features mpi --test
//! panic_hook`), it starts itself under `mpirun -n 2` as the job. There rank 1 panics at once,
//! while rank 0 enters a collective that only rank 1 could complete. Without the hook rank 0
//! waits forever (rank 1 unwinds and finalises MPI on its own), and the test fails at its
//! deadline; with it the job ends within seconds, with an error status and the hook's message.

use sph_parallel::{Communicator, MpiWorld};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Set in the job's environment: the processes started by `mpirun` play the ranks.
const AS_RANK: &str = "NAVAL_SPH_PANIC_HOOK_RANK";
/// How long the job may take before the test calls it hung, s.
const DEADLINE: u64 = 120;

fn main() {
    if std::env::var_os(AS_RANK).is_some() {
        rank();
    } else {
        job();
    }
}

/// One process of the job.
fn rank() {
    let mut world = MpiWorld::init().expect("MPI initialises");
    if world.rank() == 1 {
        panic!("rank 1 panics on purpose");
    }
    // Rank 1 never joins: without the hook this waits forever.
    let _ = world.min(1.0);
    eprintln!("rank 0 passed a collective that rank 1 never joined");
    std::process::exit(0);
}

/// The test: the job under mpirun ends, fails, and says why.
fn job() {
    let me = std::env::current_exe().expect("the test's own path");
    let log = std::env::temp_dir().join(format!("naval-sph-panic-hook-{}.stderr", std::process::id()));
    let mut child = Command::new("mpirun")
        .args(["--allow-run-as-root", "--oversubscribe", "-n", "2", "-x", AS_RANK])
        .arg(&me)
        .env(AS_RANK, "1")
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&log).expect("a log file"))
        .spawn()
        .expect("mpirun starts (Open MPI installed)");
    let started = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("the job's status") {
            break status;
        }
        if started.elapsed() > Duration::from_secs(DEADLINE) {
            let _ = Command::new("kill").args(["-TERM", &child.id().to_string()]).status();
            std::thread::sleep(Duration::from_secs(10));
            let _ = child.kill();
            panic!("mpirun -n 2 still running after {DEADLINE} s: rank 0 waits for the rank that panicked");
        }
        std::thread::sleep(Duration::from_millis(200));
    };
    let said = std::fs::read_to_string(&log).unwrap_or_default();
    let _ = std::fs::remove_file(&log);
    assert!(!status.success(), "the job reports the panic: {status}\n{said}");
    assert!(said.contains("rank 1 panics on purpose"), "the panic's own message first:\n{said}");
    assert!(said.contains("aborting the MPI job"), "the hook's message:\n{said}");
    assert!(!said.contains("passed a collective"), "rank 0 cannot pass the collective:\n{said}");
    println!("panic_hook: the job ended in {:.1} s with {status}", started.elapsed().as_secs_f64());
}
