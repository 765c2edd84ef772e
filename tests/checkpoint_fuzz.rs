//! The checkpoint reader and the restore, fuzzed (issue 20): a real checkpoint of a stopped
//! dam break, mutated at random (bytes flipped, cut, inserted; records removed, retyped,
//! shortened, lengthened or given extreme values) and resumed. Every input must either
//! resume or be refused with an error; none may panic. The counts are printed with
//! `--nocapture` and recorded in docs/validation.md.

mod common;

use common::Rng;
use sph_cases::case::Case;
use sph_cases::run::{checkpoints, resume, run_case, ResumeOptions, RunOptions};
use sph_core::{Record, State};
use std::panic::{catch_unwind, AssertUnwindSafe};

const EXTREMES: [f64; 9] =
    [0.0, -0.0, -1.0, 1e308, -1e308, 1e-320, f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
const COUNTS: [u64; 6] = [0, 1, 2, 7, u32::MAX as u64 + 1, u64::MAX];

/// One mutation of a record-level state.
fn mutate(state: &State, rng: &mut Rng) -> State {
    let keys: Vec<String> = state.records().map(|(k, _)| k.to_string()).collect();
    let mut s = state.clone();
    let key = &keys[rng.below(keys.len())];
    let record = s.get(key).cloned().expect("key present");
    let new = match rng.below(6) {
        0 => None,
        1 => Some(match record {
            Record::Reals(v) => Record::Counts(v.iter().map(|x| x.to_bits()).collect()),
            Record::Counts(v) => Record::Text(format!("{v:?}")),
            Record::Bytes(v) => Record::Reals(v.iter().map(|&b| b as f64).collect()),
            Record::Text(t) => Record::Bytes(t.into_bytes()),
        }),
        2 => Some(match record {
            Record::Reals(mut v) => {
                v.truncate(rng.below(v.len() + 1));
                Record::Reals(v)
            }
            Record::Counts(mut v) => {
                v.truncate(rng.below(v.len() + 1));
                Record::Counts(v)
            }
            Record::Bytes(mut v) => {
                v.truncate(rng.below(v.len() + 1));
                Record::Bytes(v)
            }
            Record::Text(t) => Record::Text(t.chars().take(rng.below(t.len() + 1)).collect()),
        }),
        3 => Some(match record {
            Record::Reals(mut v) => {
                v.extend(std::iter::repeat_n(1.0, 1 + rng.below(5)));
                Record::Reals(v)
            }
            Record::Counts(mut v) => {
                v.extend(std::iter::repeat_n(3, 1 + rng.below(5)));
                Record::Counts(v)
            }
            Record::Bytes(mut v) => {
                v.push(9);
                Record::Bytes(v)
            }
            Record::Text(t) => Record::Text(format!("{t}, garbage: [")),
        }),
        _ => Some(match record {
            Record::Reals(mut v) if !v.is_empty() => {
                let n = 1 + rng.below(v.len().min(50));
                for _ in 0..n {
                    let k = rng.below(v.len());
                    v[k] = EXTREMES[rng.below(EXTREMES.len())];
                }
                Record::Reals(v)
            }
            Record::Counts(mut v) if !v.is_empty() => {
                let k = rng.below(v.len());
                v[k] = COUNTS[rng.below(COUNTS.len())];
                if v.len() > 1 && rng.below(2) == 0 {
                    v[1] = v[0];
                }
                Record::Counts(v)
            }
            Record::Bytes(mut v) if !v.is_empty() => {
                let k = rng.below(v.len());
                v[k] = rng.next() as u8;
                Record::Bytes(v)
            }
            Record::Text(t) => Record::Text(t.replace("0.", "-1e308").replace("Dynamic", "Dinamic")),
            other => other,
        }),
    };
    match new {
        None => {
            let mut t = State::new();
            for (k, r) in s.records().filter(|(k, _)| k != key) {
                t.put(k, r.clone());
            }
            t
        }
        Some(r) => {
            s.put(key.clone(), r);
            s
        }
    }
}

/// One mutation of the file's bytes.
fn mutate_bytes(bytes: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut b = bytes.to_vec();
    match rng.below(4) {
        0 => b.truncate(rng.below(b.len())),
        1 => {
            for _ in 0..1 + rng.below(4) {
                let k = rng.below(b.len());
                b[k] ^= 1 << rng.below(8);
            }
        }
        2 => {
            let k = rng.below(b.len());
            let junk: Vec<u8> = (0..1 + rng.below(16)).map(|_| rng.next() as u8).collect();
            b.splice(k..k, junk);
        }
        _ => {
            // A declared size or count made huge, the checksum left as it is.
            let k = 24 + rng.below(b.len().saturating_sub(32).max(1));
            let end = (k + 8).min(b.len());
            b[k..end].fill(0xff);
        }
    }
    b
}

#[test]
fn mutated_checkpoints_resume_or_are_refused_and_none_panics() {
    let case = common::case("dam_break_2d.ron");
    let mut case = Case { dp: 0.01, end_time: 0.1, ..case };
    case.name = "fuzz".into();
    let cases = common::root().join("cases");
    let opts = RunOptions {
        write_vtk: false,
        interrupt_at_step: Some(20),
        ..RunOptions::new(common::out_dir("ckpt-fuzz"))
    };
    let dir = opts.out_dir.clone();
    assert!(run_case(&case, &cases, &opts).is_err(), "stopped at step 20");
    let path = checkpoints(&dir).unwrap().pop().unwrap().1;
    let good_bytes = std::fs::read(&path).unwrap();
    let good = sph_io::read_checkpoint(&path).unwrap();
    // The run's files as the checkpoint left them, put back before each input so that the
    // inputs do not depend on each other.
    let files_at_checkpoint: Vec<(std::path::PathBuf, Vec<u8>)> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .map(|p| (p.clone(), std::fs::read(&p).unwrap()))
        .collect();
    let mut rng = Rng(0x853c_49e6_748f_ea9b);
    let (mut resumed, mut refused, mut panics) = (0usize, 0usize, Vec::new());
    let (records, files) = (1500, 1500);
    for k in 0..records + files {
        let bytes = if k < records {
            sph_io::encode_checkpoint(&mutate(&good, &mut rng))
        } else {
            mutate_bytes(&good_bytes, &mut rng)
        };
        for (p, b) in &files_at_checkpoint {
            std::fs::write(p, b).unwrap();
        }
        std::fs::write(&path, &bytes).unwrap();
        // One step past the checkpoint: enough to use everything restored.
        let ropts =
            ResumeOptions { interrupt_at_step: Some(21), from: Some(path.clone()), ..Default::default() };
        match catch_unwind(AssertUnwindSafe(|| resume(&dir, &ropts))) {
            Ok(Ok(_)) | Ok(Err(sph_cases::CaseError::Interrupted { .. })) => resumed += 1,
            Ok(Err(e)) => {
                let msg = e.to_string();
                assert!(!msg.is_empty());
                refused += 1;
            }
            Err(_) => panics.push(k),
        }
        // Each try writes a newer checkpoint; keep only the one being mutated.
        for (_, p) in checkpoints(&dir).unwrap() {
            if p != path {
                std::fs::remove_file(p).unwrap();
            }
        }
    }
    eprintln!(
        "checkpoint fuzz: {} inputs ({records} record mutations, {files} byte mutations): {resumed} resumed, \
         {refused} refused with an error, {} panics",
        records + files,
        panics.len()
    );
    assert!(panics.is_empty(), "inputs {panics:?} panicked");
    assert!(refused > records / 2, "most mutations are refused");
}
