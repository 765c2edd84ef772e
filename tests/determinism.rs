//! A run is bitwise identical with 1 and with 2 threads: every particle gathers from its
//! neighbours in an order fixed by the positions and writes only its own entries.

mod common;

use sph_cases::build;

fn run(threads: usize) -> Vec<(u64, [u64; 2], [u64; 2], u64)> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut case = common::case("dam_break_2d.ron");
        case.dp *= 2.0;
        let (mut solver, _) = build::solver::<2>(&case).unwrap();
        for _ in 0..300 {
            solver.step().unwrap();
        }
        let p = solver.particles();
        (0..p.len())
            .map(|i| {
                let (x, v) = (p.positions()[i], p.velocities()[i]);
                (
                    p.ids()[i].0,
                    [x.x.to_bits(), x.y.to_bits()],
                    [v.x.to_bits(), v.y.to_bits()],
                    p.densities()[i].to_bits(),
                )
            })
            .collect()
    })
}

#[test]
fn one_and_two_threads_give_bitwise_identical_results() {
    let one = run(1);
    let two = run(2);
    assert_eq!(one.len(), two.len());
    assert!(one == two, "results differ between 1 and 2 threads");
}
