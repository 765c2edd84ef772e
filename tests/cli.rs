//! The command line as a user meets it: the `sph-cases` binary itself.

mod common;

use std::process::{Command, Stdio};

/// `sph-cases run ... | head` must not panic when `head` has gone: the run's files are
/// written before anything is printed, so the program ends quietly (exit status 0).
#[test]
fn output_into_a_closed_pipe_ends_quietly() {
    let out = common::out_dir("closed_pipe");
    let mut child = Command::new(env!("CARGO_BIN_EXE_sph-cases"))
        .current_dir(common::root())
        .args([
            "run",
            "cases/still_water_2d.ron",
            "--max-steps",
            "3",
            "--no-vtk",
            "--quiet",
            "--threads",
            "1",
        ])
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("sph-cases starts");
    // Close the reading end before the run can print: its first line then meets a closed pipe.
    drop(child.stdout.take());
    let done = child.wait_with_output().expect("sph-cases ends");
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert!(!stderr.contains("panicked"), "sph-cases panicked on a closed pipe:\n{stderr}");
    assert!(done.status.success(), "sph-cases failed on a closed pipe ({}):\n{stderr}", done.status);
    assert!(out.join("diagnostics.csv").exists(), "the run wrote no diagnostics.csv in {}", out.display());
}

/// A bad override is refused with an error naming the field, and a failure status.
#[test]
fn a_bad_override_is_an_error_naming_the_field() {
    let done = Command::new(env!("CARGO_BIN_EXE_sph-cases"))
        .current_dir(common::root())
        .args(["run", "cases/still_water_2d.ron", "--set", "cfl=-1", "--quiet"])
        .arg("--out")
        .arg(common::out_dir("bad_override"))
        .output()
        .expect("sph-cases runs");
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert!(!done.status.success(), "a negative cfl was accepted:\n{stderr}");
    assert!(stderr.contains("cfl") && stderr.contains("-1"), "the error does not name cfl = -1:\n{stderr}");
    assert!(!stderr.contains("panicked"), "sph-cases panicked:\n{stderr}");
}
