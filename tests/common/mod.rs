//! Helpers shared by the workspace tests.
#![allow(dead_code)]

use sph_cases::case::Case;
use sph_cases::run::RunOptions;
use std::path::{Path, PathBuf};

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A case file of `cases/`, parsed and validated.
pub fn case(name: &str) -> Case {
    Case::from_file(&root().join("cases").join(name)).expect("case file parses")
}

/// A case file of `cases/` with overrides (FIELD, VALUE), as `--set` gives them, validated.
pub fn case_with(name: &str, sets: &[(&str, &str)]) -> Case {
    let sets: Vec<(String, String)> = sets.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
    Case::from_file_with(&root().join("cases").join(name), &sets).expect("case parses")
}

/// A case file of `cases/` with its text edited (each FROM, which must be there, replaced by
/// TO), for changes that `--set` cannot make (a dimension, a body's place, a tank cut down);
/// parsed and validated.
pub fn case_edited(name: &str, edits: &[(&str, &str)]) -> Case {
    let text = std::fs::read_to_string(root().join("cases").join(name)).expect("case file reads");
    let text = edits.iter().fold(text, |t, (from, to)| {
        assert!(t.contains(from), "the case file {name} has `{from}`");
        t.replace(from, to)
    });
    Case::from_ron(&text).expect("edited case parses")
}

/// A fresh, empty output folder for one test.
pub fn out_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("naval-sph-test-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Options for a quiet run into `out_dir(test)`.
pub fn options(test: &str) -> RunOptions {
    RunOptions { write_vtk: false, ..RunOptions::new(out_dir(test)) }
}

/// The (id, kind) of every particle, sorted by id: equal for two sets that hold the same
/// particles, each once, whatever their order.
pub fn sorted_ids<const D: usize>(p: &sph_core::ParticleSet<D>) -> Vec<(u64, u8)> {
    let mut ids: Vec<(u64, u8)> = p.ids().iter().zip(p.kinds()).map(|(i, k)| (i.0, k.code())).collect();
    ids.sort_unstable();
    ids
}

/// Fluid pressure summed in horizontal bins of height 2 dp from the floor (z = 0), over the
/// steps of an averaging window, and compared with rho0 g (top - z) below the surface layer.
pub struct PressureBins {
    dp: f64,
    sum: Vec<f64>,
    count: Vec<usize>,
}

impl PressureBins {
    /// Bins of height 2 dp up to `depth`.
    pub fn new(depth: f64, dp: f64) -> Self {
        let n = (depth / (2.0 * dp)).round() as usize;
        Self { dp, sum: vec![0.0; n], count: vec![0; n] }
    }

    /// Adds the pressure of every fluid particle of `p` to its bin.
    pub fn add<const D: usize>(&mut self, p: &sph_core::ParticleSet<D>) {
        let n = self.sum.len();
        for ((x, &k), &pr) in p.positions().iter().zip(p.kinds()).zip(p.pressures()) {
            if k == sph_core::ParticleKind::Fluid {
                let b = ((x[D - 1] / (2.0 * self.dp)).floor() as usize).min(n - 1);
                self.sum[b] += pr;
                self.count[b] += 1;
            }
        }
    }

    /// The worst relative error of the bin means against rho0 g (top - z), over the bins
    /// below top - 2h - dp (the surface layer is left out); prints each bin.
    pub fn worst_error(&self, top: f64, h: f64, rho0: f64, g: f64) -> f64 {
        let mut worst: f64 = 0.0;
        for b in 0..self.sum.len() {
            let z = (b as f64 + 0.5) * 2.0 * self.dp;
            if z > top - 2.0 * h - self.dp || self.count[b] == 0 {
                continue;
            }
            let exact = rho0 * g * (top - z);
            let mean = self.sum[b] / self.count[b] as f64;
            let err = (mean - exact).abs() / exact;
            eprintln!("z = {z:.4} m: p = {mean:9.2} Pa, exact {exact:9.2} Pa, error {:.2}%", 100.0 * err);
            worst = worst.max(err);
        }
        worst
    }
}

/// The height of the fluid's top: the largest fluid height (last axis) plus dp/2.
pub fn fluid_top<const D: usize>(p: &sph_core::ParticleSet<D>, dp: f64) -> f64 {
    p.positions()
        .iter()
        .zip(p.kinds())
        .filter(|(_, &k)| k == sph_core::ParticleKind::Fluid)
        .map(|(x, _)| x[D - 1])
        .fold(f64::NEG_INFINITY, f64::max)
        + 0.5 * dp
}

/// Steps `solver` to `t_end` and, from `t_avg` on, adds every state to pressure bins over
/// `depth` (bins of `dp`) and keeps the largest fluid speed, m/s.
pub fn settle_and_average<const D: usize>(
    solver: &mut sph_solver::Solver<D>,
    depth: f64,
    dp: f64,
    t_end: f64,
    t_avg: f64,
) -> (PressureBins, f64) {
    let mut bins = PressureBins::new(depth, dp);
    let mut speed_max: f64 = 0.0;
    while solver.time() < t_end {
        solver.step().unwrap();
        if solver.time() < t_avg {
            continue;
        }
        let p = solver.particles();
        bins.add(p);
        speed_max = speed_max.max(sph_analysis::summary::summary(p).speed_max);
    }
    (bins, speed_max)
}

/// xorshift64*: a fixed sequence of random numbers for a given seed, so a randomised test
/// tries the same inputs on every run.
pub struct Rng(pub u64);

impl Rng {
    /// The next 64 random bits.
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    /// A number in 0..n (0 for n = 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }

    /// A number in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// One particle's position, velocity and density as a 2D snapshot piece holds it.
pub type Row = ([f64; 2], [f64; 2], f64);

/// The particles of the last snapshot of a distributed run in `out` (its `ranks` pieces), by
/// id; each id in exactly one piece.
pub fn last_snapshot(out: &Path, ranks: usize) -> std::collections::HashMap<u64, Row> {
    let vtk = out.join("vtk");
    let mut last: Vec<_> = std::fs::read_dir(&vtk)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".pvtu"))
        .collect();
    last.sort();
    let stem = last.last().expect("a .pvtu was written").trim_end_matches(".pvtu").to_string();
    let mut state = std::collections::HashMap::new();
    for rank in 0..ranks {
        let piece = sph_io::VtuFile::read(&vtk.join(format!("{stem}_{rank}.vtu"))).unwrap();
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
pub fn csv(path: &Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines().skip(1).map(|l| l.split(',').map(|v| v.trim().parse().unwrap()).collect()).collect()
}

/// Asserts that two runs wrote the same `forces.csv` to round-off: as many rows (more than
/// five), every value within 1e-9 of the largest. Loads summed over ranks in another order
/// differ in their last bits, a load left out by whole newtons.
pub fn assert_same_forces(one: &Path, other: &Path) {
    let (a, b) = (csv(&one.join("forces.csv")), csv(&other.join("forces.csv")));
    assert!(a.len() > 5, "forces.csv has {} rows", a.len());
    assert_eq!(a.len(), b.len(), "forces.csv rows");
    let scale = a.iter().flatten().fold(0.0_f64, |m, v| m.max(v.abs()));
    let worst = a.iter().flatten().zip(b.iter().flatten()).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    println!("forces.csv: {} rows, largest value {scale:.4e}, largest difference {worst:.3e}", a.len());
    assert!(worst <= 1e-9 * scale, "forces.csv differs by {worst:e} (largest value {scale:e})");
}
