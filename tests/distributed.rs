//! A run divided into slabs (ranks as threads of this process, the same code an MPI run
//! drives) against the undivided run: the same particles, to round-off, after 200 steps.
//!
//! The sums of a particle visit its neighbours cell by cell, and within a cell in storage
//! order. A rank stores its halo after its own particles, so the order within a cell, and
//! with it the last bits of a sum, can differ from the undivided run: the states agree to
//! round-off (1e-12 relative), not bit for bit.

mod common;

use sph_cases::build;
use sph_core::{ParticleSet, Real};
use sph_parallel::{Decomposition, Distributed, ThreadRank};

const STEPS: usize = 200;
/// The Wendland kernel's support radius in the case, 2 h = 2 x 1.4 dp, m.
const SUPPORT: Real = 2.0 * 1.4 * 0.0028575;

fn case() -> sph_cases::case::Case {
    common::case("dam_break_2d.ron")
}

fn undivided() -> ParticleSet<2> {
    let (mut solver, _) = build::solver::<2>(&case()).unwrap();
    for _ in 0..STEPS {
        solver.step().unwrap();
    }
    solver.particles().clone()
}

struct Divided {
    particles: ParticleSet<2>,
    rebalances: u64,
    settlements: u64,
    halo: Vec<usize>,
    time: Real,
}

fn divided(ranks: usize, options: Decomposition) -> Divided {
    let results: Vec<_> = std::thread::scope(|s| {
        let handles: Vec<_> = ThreadRank::group(ranks)
            .into_iter()
            .map(|comm| {
                s.spawn(move || {
                    let (solver, _) = build::solver::<2>(&case()).unwrap();
                    let mut d = Distributed::new(comm, solver, options).unwrap();
                    for _ in 0..STEPS {
                        d.step().unwrap();
                    }
                    let halo = d.counts().halo;
                    (d.gather().unwrap(), d.rebalances(), halo, d.solver().time(), d.settlements())
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let halo = results.iter().map(|r| r.2).collect();
    let (p, rebalances, _, time, settlements) = results.into_iter().next().unwrap();
    Divided { particles: p.unwrap(), rebalances, settlements, halo, time }
}

/// The largest differences of position (relative to the tank length), velocity (relative to
/// the largest speed) and density (relative to rho0), matched by id.
fn differences(a: &ParticleSet<2>, b: &ParticleSet<2>) -> [Real; 3] {
    assert_eq!(a.len(), b.len(), "particle counts");
    let index: std::collections::HashMap<u64, usize> =
        b.ids().iter().enumerate().map(|(k, id)| (id.0, k)).collect();
    let v_max = a.velocities().iter().map(|v| v.norm()).fold(0.0, Real::max);
    assert!(v_max > 0.1, "the column has started to fall: {v_max} m/s");
    let mut d = [0.0 as Real; 3];
    for i in 0..a.len() {
        let k = index[&a.ids()[i].0];
        d[0] = d[0].max((a.positions()[i] - b.positions()[k]).norm() / 0.4572);
        d[1] = d[1].max((a.velocities()[i] - b.velocities()[k]).norm() / v_max);
        d[2] = d[2].max((a.densities()[i] - b.densities()[k]).abs() / 1000.0);
    }
    d
}

#[test]
fn two_and_three_slabs_step_as_the_undivided_run() {
    let whole = undivided();
    // Dynamic walls: the halo is the Wendland support, 2 h = 2 x 1.4 dp.
    let options = |every| Decomposition {
        axis: Some(0),
        halo_width: SUPPORT,
        skin: 0.1 * SUPPORT,
        wall_weight: 0.0,
        rebalance_above: 1.0,
        rebalance_every: every,
    };
    for (ranks, every) in [(2, 0), (3, 50)] {
        let d = divided(ranks, options(every));
        let diff = differences(&whole, &d.particles);
        println!(
            "{ranks} ranks: halo {:?}, rebalances {}, settlements {}, differences {diff:?}",
            d.halo, d.rebalances, d.settlements
        );
        // The halo is refreshed in place between settlements (the skin is 10% of the support),
        // and a reordering (every 20 steps) is followed by id, not settled: fewer settlements
        // than reorderings.
        assert!(d.settlements > 1 && d.settlements < STEPS as u64 / 20, "settlements {}", d.settlements);
        assert!(d.halo.iter().all(|&h| h > 0), "every rank holds a halo: {:?}", d.halo);
        assert_eq!(d.rebalances, (STEPS as u64).checked_div(every).unwrap_or(0));
        assert!(d.time > 0.0);
        for (what, e) in ["position", "velocity", "density"].iter().zip(diff) {
            assert!(e <= 1e-12, "{ranks} ranks: {what} differs by {e:e} (relative)");
        }
    }
}

/// The test can see a halo that misses part of the support: with the halo half the kernel's
/// radius, the particles near the cuts lose neighbours and the states part.
#[test]
fn a_halo_short_of_the_support_is_seen() {
    let whole = undivided();
    let short = Decomposition {
        axis: Some(0),
        halo_width: 0.5 * SUPPORT,
        skin: 0.0,
        wall_weight: 0.0,
        rebalance_above: 1.0,
        rebalance_every: 0,
    };
    let diff = differences(&whole, &divided(2, short).particles);
    println!("halo of half the support: differences {diff:?}");
    assert!(diff[2] > 1e-6, "a cut halo went unseen: {diff:?}");
}
