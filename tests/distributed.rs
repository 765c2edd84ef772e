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
    undivided_run(&case())
}

fn undivided_run(case: &sph_cases::case::Case) -> ParticleSet<2> {
    let (mut solver, _) = build::solver::<2>(case).unwrap();
    for _ in 0..STEPS {
        solver.step().unwrap();
    }
    solver.own_particles().into_owned()
}

struct Divided {
    particles: ParticleSet<2>,
    rebalances: u64,
    settlements: u64,
    halo: Vec<usize>,
    /// Each rank's symmetry-plane images at the end, and how many times it laid them.
    images: Vec<(usize, u64)>,
    /// The splits each rank's refinement made during the steps (the initial refinement,
    /// made alike on every rank before the division, left out).
    splits: Vec<u64>,
    time: Real,
}

fn divided(ranks: usize, options: Decomposition) -> Divided {
    divided_run(&case(), ranks, |_| options)
}

fn divided_run(
    case: &sph_cases::case::Case,
    ranks: usize,
    options: impl Fn(&sph_solver::Solver<2>) -> Decomposition + Sync,
) -> Divided {
    divided_at(case, ranks, options, None)
}

/// The case divided among `ranks` threads, each with the options `options` gives for its
/// solver, at the balanced cuts or at `cuts`, stepped STEPS times and gathered.
fn divided_at(
    case: &sph_cases::case::Case,
    ranks: usize,
    options: impl Fn(&sph_solver::Solver<2>) -> Decomposition + Sync,
    cuts: Option<Vec<Real>>,
) -> Divided {
    let results = threads(ranks, |comm| {
        let (solver, _) = build::solver::<2>(case).unwrap();
        let initial = solver.refined().splits;
        let o = options(&solver);
        let mut d = match &cuts {
            None => Distributed::new(comm, solver, o).unwrap(),
            Some(c) => Distributed::with_cuts(comm, solver, o, c.clone()).unwrap(),
        };
        for _ in 0..STEPS {
            d.step().unwrap();
        }
        let halo = d.counts().halo;
        let images = d.solver().symmetry().map_or((0, 0), |m| (m.image_count(), m.layings()));
        let splits = d.solver().refined().splits - initial;
        (d.gather().unwrap(), d.rebalances(), (halo, images, splits), d.solver().time(), d.settlements())
    });
    let halo = results.iter().map(|r| r.2 .0).collect();
    let images = results.iter().map(|r| r.2 .1).collect();
    let splits = results.iter().map(|r| r.2 .2).collect();
    let (p, rebalances, _, time, settlements) = results.into_iter().next().unwrap();
    Divided { particles: p.unwrap(), rebalances, settlements, halo, images, splits, time }
}

/// The largest differences of position (relative to the tank length), velocity (relative to
/// the largest speed) and density (relative to rho0), matched by id.
fn differences(a: &ParticleSet<2>, b: &ParticleSet<2>) -> [Real; 3] {
    differences_over(a, b, 0.4572)
}

fn differences_over(a: &ParticleSet<2>, b: &ParticleSet<2>, length: Real) -> [Real; 3] {
    assert_eq!(a.len(), b.len(), "particle counts");
    assert_eq!(common::sorted_ids(a), common::sorted_ids(b), "the same particles (ids and kinds)");
    let index: std::collections::HashMap<u64, usize> =
        b.ids().iter().enumerate().map(|(k, id)| (id.0, k)).collect();
    let v_max = a.velocities().iter().map(|v| v.norm()).fold(0.0, Real::max);
    assert!(v_max > 0.1, "the flow is moving: {v_max} m/s");
    let mut d = [0.0 as Real; 3];
    for i in 0..a.len() {
        let k = index[&a.ids()[i].0];
        d[0] = d[0].max((a.positions()[i] - b.positions()[k]).norm() / length);
        d[1] = d[1].max((a.velocities()[i] - b.velocities()[k]).norm() / v_max);
        d[2] = d[2].max((a.densities()[i] - b.densities()[k]).abs() / 1000.0);
    }
    d
}

/// The options a distributed run of `case` takes (sph_cases::distributed::run), with the
/// balance looked at every `every` steps.
fn case_options(
    case: &sph_cases::case::Case,
    every: u64,
) -> impl Fn(&sph_solver::Solver<2>) -> Decomposition + Sync + '_ {
    move |solver| {
        let support = case.kernel.support() * case.h();
        Decomposition {
            axis: Some(0),
            halo_width: sph_cases::distributed::halo_width(case, solver.particles()),
            skin: 0.1 * support,
            wall_weight: 0.0,
            rebalance_above: 1.0,
            rebalance_every: every,
        }
    }
}

/// Towing tanks: an inlet that creates particles, an outlet that removes them, a body whose
/// walls are set from the fluid (Adami). On 2 ranks the body lies in one slab; on 4 ranks
/// the hydrofoil (x from 0.90 to 1.10 m) spans the first cut (near 0.93 m). Every rank keeps
/// the inlet's books and creates the same particles with the same ids; the owner keeps each.
#[test]
fn towing_tanks_step_across_slabs_as_the_undivided_run() {
    let foil = common::case_with("duncan_hydrofoil_2d.ron", &[("dp", "0.019818181818181818")]);
    let cylinder = common::case_with("cylinder_re20_2d.ron", &[("dp", "0.016666666666666666")]);
    for (name, case, length, ranks) in [("hydrofoil", &foil, 3.9, 4), ("cylinder", &cylinder, 2.7, 2)] {
        let whole = undivided_run(case);
        let d = divided_run(case, ranks, case_options(case, 50));
        let diff = differences_over(&whole, &d.particles, length);
        let cut = {
            let (solver, _) = build::solver::<2>(case).unwrap();
            solver.particles().len()
        };
        println!(
            "{name}, {ranks} ranks: {} particles (from {cut}), halo {:?}, rebalances {}, settlements {}, differences {diff:?}",
            whole.len(),
            d.halo,
            d.rebalances,
            d.settlements
        );
        assert_ne!(whole.len(), cut, "{name}: particles came and went through the zones");
        assert!(d.halo.iter().all(|&h| h > 0), "{name}: every rank holds a halo: {:?}", d.halo);
        for (what, e) in ["position", "velocity", "density"].iter().zip(diff) {
            assert!(e <= 1e-12, "{name}, {ranks} ranks: {what} differs by {e:e} (relative)");
        }
    }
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

/// The right half of a dam break whose column stands in the middle of the tank (16a wide, the
/// column 2a wide and 2a high, a = 57.15 mm, dp = a/16), with the centre line x = 0 a symmetry
/// plane (tests/symmetry.rs shows it is the half of the whole run), and walls `boundary`.
fn half_dam_break(boundary: &str) -> sph_cases::case::Case {
    half_dam_break_with(boundary, &[])
}

/// [`half_dam_break`] with more of the case's fields set.
fn half_dam_break_with(boundary: &str, more: &[(&str, &str)]) -> sph_cases::case::Case {
    let a: Real = 0.05715;
    let geometry = format!(
        "Geometry(tank_min: [0.0, 0.0], tank_max: [{}, {}], fluid: [FluidBlock(min: [0.0, 0.0], \
         max: [{a}, {}])], symmetry_plane: Some(TankFace(axis: 0, side: Low)))",
        8.0 * a,
        4.0 * a,
        2.0 * a
    );
    let dp = format!("{}", a / 16.0);
    let mut sets = vec![
        ("dp", dp.as_str()),
        ("boundary", boundary),
        ("front", "None"),
        ("validation", "None"),
        ("gauges", "[]"),
        ("geometry", geometry.as_str()),
    ];
    sets.extend_from_slice(more);
    common::case_with("dam_break_2d.ron", &sets)
}

/// A symmetry plane across ranks. Each rank lays the images of what it holds, its neighbours'
/// copies included, so the images near a cut are whole without being sent; the images draw
/// no ids, so every rank's id counter stays in step. The half dam break:
/// - cut along y (axis 1) on two ranks, so the plane spans both slabs (as a hull's centre
///   plane spans a towing tank's), with Dynamic and with Adami walls (whose rows are set from
///   the fluid, images included);
/// - cut along x on three ranks, the plane in the first slab only.
///
/// Each must be the undivided run to round-off after 200 steps, with images on every rank
/// whose slab meets the plane, and the halo refreshed in place between settlements (the
/// images' layings are followed by id, not settled).
#[test]
fn a_symmetry_plane_steps_across_slabs_as_the_undivided_run() {
    for (boundary, axis, ranks) in [("Dynamic", 1, 2), ("Adami", 1, 2), ("Dynamic", 0, 3)] {
        let case = half_dam_break(boundary);
        let whole = undivided_run(&case);
        let options = |solver: &sph_solver::Solver<2>| Decomposition {
            axis: Some(axis),
            ..case_options(&case, 0)(solver)
        };
        let d = divided_run(&case, ranks, options);
        let diff = differences_over(&whole, &d.particles, 8.0 * 0.05715);
        println!(
            "{boundary}, cut along axis {axis} on {ranks} ranks: {} particles, halo {:?}, images (count, \
             layings) {:?}, settlements {}, differences {diff:?}",
            whole.len(),
            d.halo,
            d.images,
            d.settlements
        );
        assert!(d.halo.iter().all(|&h| h > 0), "every rank holds a halo: {:?}", d.halo);
        let imaging = if axis == 1 { ranks } else { 1 };
        assert!(
            d.images[..imaging].iter().all(|&(n, _)| n > 0),
            "images on the plane's ranks: {:?}",
            d.images
        );
        assert!(d.settlements < STEPS as u64 / 2, "{} settlements in {STEPS} steps", d.settlements);
        for (what, e) in ["position", "velocity", "density"].iter().zip(diff) {
            assert!(e <= 1e-12, "{boundary}, {ranks} ranks: {what} differs by {e:e} (relative)");
        }
    }
}

/// Pairs the particles of `a` with those of `b`: by id where the same id is the same particle
/// (within `tol` m), else by position (the nearest, within `tol`, each used once). A run across
/// ranks numbers what its refinement creates in a step in blocks by rank, one process in the
/// order it splits, so the same block of ids can name the same daughters in another order.
/// Returns the pairs and how many were paired by position.
fn paired(a: &ParticleSet<2>, b: &ParticleSet<2>, tol: Real) -> (Vec<(usize, usize)>, usize) {
    assert_eq!(common::sorted_ids(a), common::sorted_ids(b), "the same ids and kinds");
    let index: std::collections::HashMap<u64, usize> =
        b.ids().iter().enumerate().map(|(k, id)| (id.0, k)).collect();
    let near = |i: usize, k: usize| (a.positions()[i] - b.positions()[k]).norm() < tol;
    let (mut pairs, mut left) = (Vec::new(), Vec::new());
    let mut used = vec![false; b.len()];
    for i in 0..a.len() {
        let k = index[&a.ids()[i].0];
        if near(i, k) {
            pairs.push((i, k));
            used[k] = true;
        } else {
            left.push(i);
        }
    }
    let free: Vec<usize> = (0..b.len()).filter(|&k| !used[k]).collect();
    for &i in &left {
        let k = *free
            .iter()
            .filter(|&&k| !used[k] && a.kinds()[i] == b.kinds()[k])
            .min_by(|&&k, &&l| {
                let d = |m: usize| (a.positions()[i] - b.positions()[m]).norm();
                d(k).total_cmp(&d(l))
            })
            .expect("a particle left to pair");
        assert!(
            near(i, k),
            "id {} ({:?} at {:?}): no particle of the other run within {tol} m (the nearest at {:?}, id {}; \
             the same id at {:?}; {} of {} left to pair by position)",
            a.ids()[i].0,
            a.kinds()[i],
            a.positions()[i],
            b.positions()[k],
            b.ids()[k].0,
            b.positions()[index[&a.ids()[i].0]],
            left.len(),
            a.len()
        );
        used[k] = true;
        pairs.push((i, k));
    }
    (pairs, left.len())
}

/// The differences of a refined run across ranks from the undivided one, as [`differences`]
/// gives them (positions relative to `length`), with the particles [`paired`]; every h must
/// agree to 1e-12. Also returns how many were paired by position.
fn refined_differences(whole: &ParticleSet<2>, divided: &ParticleSet<2>, length: Real) -> ([Real; 3], usize) {
    let (pairs, by_position) = paired(whole, divided, 1e-6);
    let v_max = whole.velocities().iter().map(|v| v.norm()).fold(0.0, Real::max);
    let mut diff = [0.0 as Real; 3];
    for &(i, k) in &pairs {
        diff[0] = diff[0].max((whole.positions()[i] - divided.positions()[k]).norm() / length);
        diff[1] = diff[1].max((whole.velocities()[i] - divided.velocities()[k]).norm() / v_max);
        diff[2] = diff[2].max((whole.densities()[i] - divided.densities()[k]).abs() / 1000.0);
        let (hi, hk) = (whole.smoothing_lengths()[i], divided.smoothing_lengths()[k]);
        assert!((hi - hk).abs() <= 1e-12 * hi, "h {hi} against {hk}");
    }
    (diff, by_position)
}

/// Refinement beside a symmetry plane across ranks: the half dam break with the water within
/// 3 cm of the plane split (the square pattern, a pass every 10 steps, no merges), cut along y
/// at 0.1 m on two ranks so the plane and the refined strip span both slabs. The strip's top is
/// 0.1 mm below the column's top row (at 0.11251 m), which falls about 0.2 mm in the 200 steps
/// (g t^2 / 2 at 6.6 ms), so that row splits during the steps, on the upper rank, beside the
/// plane and within the lower rank's halo. Each rank lays the images of what it holds, the
/// copies of the other's new particles included, after the settlement and before the fit of
/// h; without that the settlement has dropped the images with the halo and the fit near the
/// plane sees none. The bound is the other tests' 1e-12.
#[test]
fn refinement_beside_a_symmetry_plane_steps_across_slabs_as_the_undivided_run() {
    let strip = "Some((pattern: Square, merge: false, every: 10, \
                 regions: [Box(min: [0.0, 0.0], max: [0.03, 0.11241], level: 1)]))";
    let case = half_dam_break_with("Dynamic", &[("refinement", strip)]);
    let whole = undivided_run(&case);
    let options =
        |solver: &sph_solver::Solver<2>| Decomposition { axis: Some(1), ..case_options(&case, 0)(solver) };
    let d = divided_at(&case, 2, options, Some(vec![0.1]));
    let (diff, by_position) = refined_differences(&whole, &d.particles, 8.0 * 0.05715);
    println!(
        "refined half dam break, cut along y, to {:.4} s: {} particles, splits per rank {:?}, images {:?}, halo {:?}, \
         {by_position} paired by position, differences {diff:?}",
        d.time,
        whole.len(),
        d.splits,
        d.images,
        d.halo
    );
    assert!(d.splits[1] > 0, "splits on the upper rank during the steps: {:?}", d.splits);
    assert!(d.images.iter().all(|&(n, _)| n > 0), "images on every rank: {:?}", d.images);
    for (what, e) in ["position", "velocity", "density"].iter().zip(diff) {
        assert!(e <= 1e-12, "{what} differs by {e:e} (relative)");
    }
}

/// Refinement across ranks: the towing-tank cylinder at dp = D/6 with a ring of level 1 (the
/// square pattern: four daughters) 0.1 m around it, a pass every 10 steps, cut through the
/// cylinder's centre (x = 1.5 m) so the ring spans both slabs. Each rank splits its own
/// particles, every rank fits h when any rank split (one process fits it whenever it split
/// anywhere), the ranks number their daughters in consecutive blocks, and the halo reaches
/// the smoothing's width (three supports). Without merges (which choose their groups by id,
/// and among one rank's particles) the divided run must be the undivided one to round-off
/// after 200 steps, with splits on both ranks during the steps.
#[test]
fn refinement_steps_across_slabs_as_the_undivided_run() {
    let ring =
        "Some((pattern: Square, merge: false, every: 10, regions: [Band(body: 0, width: 0.1, level: 1)]))";
    let case =
        common::case_with("cylinder_re20_2d.ron", &[("dp", "0.016666666666666666"), ("refinement", ring)]);
    let whole = undivided_run(&case);
    let d = divided_at(&case, 2, case_options(&case, 0), Some(vec![1.5]));
    let (diff, by_position) = refined_differences(&whole, &d.particles, 2.7);
    println!(
        "refined cylinder, cut at 1.5 m: {} particles, splits per rank {:?}, halo {:?}, settlements {}, \
         {by_position} paired by position, differences {diff:?}",
        whole.len(),
        d.splits,
        d.halo,
        d.settlements
    );
    assert!(d.splits.iter().all(|&n| n > 0), "splits on every rank during the steps: {:?}", d.splits);
    for (what, e) in ["position", "velocity", "density"].iter().zip(diff) {
        assert!(e <= 1e-12, "{what} differs by {e:e} (relative)");
    }
}

/// Cuts through the open boundaries' zones: the cylinder's inlet (x from -0.067 to 0 m,
/// its density taken from the fluid at each buffer particle's mirror image) and outlet (2.5 to
/// 2.567 m, its velocity taken from the fluid) each cut in two, on three ranks that keep their
/// cuts. A buffer particle in the halo is set from fluid up to one support and twice the zone's
/// thickness away, which the halo holds (`sph_cases::distributed::halo_width`).
#[test]
fn cuts_through_the_inlet_and_the_outlet_step_as_the_undivided_run() {
    let cylinder = common::case_with("cylinder_re20_2d.ron", &[("dp", "0.016666666666666666")]);
    let whole = undivided_run(&cylinder);
    let d = divided_at(&cylinder, 3, case_options(&cylinder, 0), Some(vec![-0.03, 2.53]));
    let diff = differences_over(&whole, &d.particles, 2.7);
    println!("cylinder, cuts at -0.03 and 2.53 m: halo {:?}, differences {diff:?}", d.halo);
    assert!(d.halo.iter().all(|&h| h > 0), "every rank holds a halo: {:?}", d.halo);
    for (what, e) in ["position", "velocity", "density"].iter().zip(diff) {
        assert!(e <= 1e-12, "{what} differs by {e:e} (relative)");
    }
}

/// A run in one process and the same run on four ranks (`sph_cases::distributed::run`, ranks
/// as threads) write the same measures: `forces.csv` row by row, and the wave train's lift,
/// drag and mean surface (the coarse hydrofoil, measured from 0.01 s over 0.06 s). The foil
/// spans the first cut, so its load is a sum over two ranks. The loads are summed in another
/// order, and the measures are taken from the particles gathered on rank 0: they agree to
/// round-off, 1e-9 of the largest value.
#[test]
fn a_distributed_run_measures_what_one_process_measures() {
    let case = common::case_with(
        "duncan_hydrofoil_2d.ron",
        &[
            ("dp", "0.019818181818181818"),
            ("end_time", "0.06"),
            ("diagnostics_interval", "0.005"),
            ("validation.steady_from", "0.01"),
        ],
    );
    let cases = common::root().join("cases");
    let one_opts = common::options("measures-one");
    let one = sph_cases::run::run_case(&case, &cases, &one_opts).unwrap();
    let opts = common::options("measures-two");
    let reports = threads(4, |comm| sph_cases::distributed::run::<2, _>(&case, &cases, &opts, comm).unwrap());
    let two = &reports[0];
    assert_eq!(two.steps, one.steps, "steps");
    common::assert_same_forces(&one_opts.out_dir, &opts.out_dir);
    let (w1, w2) = (one.waves.as_ref().unwrap(), two.findings.waves.as_ref().unwrap());
    println!("lift {} / {} N/m, drag {} / {} N/m", w1.lift, w2.lift, w1.drag, w2.drag);
    assert!(w1.lift.abs() > 1.0, "the foil carries a load: {} N/m", w1.lift);
    for (what, x, y) in [("lift", w1.lift, w2.lift), ("drag", w1.drag, w2.drag)] {
        assert!((x - y).abs() <= 1e-9 * w1.lift.abs().max(w1.drag.abs()), "{what}: {x} against {y}");
    }
    assert_eq!(w1.elevation.len(), w2.elevation.len(), "surface samples");
    for (p, q) in w1.elevation.iter().zip(&w2.elevation) {
        assert!(p.0 == q.0 && (p.1 - q.1).abs() <= 1e-9, "surface at x = {}: {} against {}", p.0, p.1, q.1);
    }
}

/// Runs the distributed `run` on `ranks` thread ranks; every rank's result.
fn threads<T: Send>(ranks: usize, run: impl Fn(ThreadRank) -> T + Sync) -> Vec<T> {
    let run = &run;
    std::thread::scope(|s| {
        let handles: Vec<_> =
            ThreadRank::group(ranks).into_iter().map(|comm| s.spawn(move || run(comm))).collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    })
}

/// A distributed run stopped at step 100 (a checkpoint per rank, as SIGTERM gives) and
/// resumed on as many ranks takes the steps the run without the stop takes: the same last
/// snapshot, bit for bit, and the same forces.csv and diagnostics.csv. The coarse hydrofoil:
/// an inlet whose books (each column's travel) the checkpoint holds on every rank, a body
/// whose loads are summed. Resumed on another number of ranks, it is refused.
#[test]
fn a_distributed_run_resumes_from_its_checkpoints_as_if_never_stopped() {
    let foil = common::case_with(
        "duncan_hydrofoil_2d.ron",
        &[("dp", "0.019818181818181818"), ("diagnostics_interval", "0.005")],
    );
    resumes_as_if_never_stopped(&foil, "foil", Some("forces.csv"));
}

/// The same with a symmetry plane (the half dam break, whose images the settlement at the
/// stop drops and the resumed run lays afresh) and with refinement (the refined cylinder,
/// whose daughters' ids the ranks numbered in blocks): step 100 is a settlement (the balance
/// is looked at every 100 steps), after which the plane's record no longer matches the set.
#[test]
fn a_distributed_run_with_a_plane_or_refinement_resumes_as_if_never_stopped() {
    let ring =
        "Some((pattern: Square, merge: false, every: 10, regions: [Band(body: 0, width: 0.1, level: 1)]))";
    let refined =
        common::case_with("cylinder_re20_2d.ron", &[("dp", "0.016666666666666666"), ("refinement", ring)]);
    resumes_as_if_never_stopped(&half_dam_break("Dynamic"), "plane", None);
    resumes_as_if_never_stopped(&refined, "refined", Some("forces.csv"));
}

/// `case` on two thread ranks, stopped at step 100 (a checkpoint per rank, as SIGTERM gives)
/// and resumed, against the run without the stop: the same last snapshot bit for bit, the
/// same `diagnostics.csv` and `series` (if given); resumed on three ranks, it is refused.
fn resumes_as_if_never_stopped(case: &sph_cases::case::Case, name: &str, series: Option<&str>) {
    let cases = common::root().join("cases");
    let run = |tag: &str, stop: Option<u64>| {
        let opts = sph_cases::run::RunOptions {
            max_steps: Some(STEPS as u64),
            interrupt_at_step: stop,
            write_vtk: true,
            ..common::options(&format!("resume-{name}-{tag}"))
        };
        let results = threads(2, |comm| sph_cases::distributed::run::<2, _>(case, &cases, &opts, comm));
        (opts.out_dir, results)
    };
    let (whole, results) = run("whole", None);
    assert!(results.iter().all(|r| r.is_ok()), "{name}: the run without a stop: {results:?}");
    let (cut, results) = run("cut", Some(100));
    for r in &results {
        assert!(matches!(r, Err(sph_cases::CaseError::Interrupted { step: 100, .. })), "{name}: {r:?}");
    }
    let resume = |ranks: usize| {
        let ropts = sph_cases::run::ResumeOptions::default();
        threads(ranks, |comm| sph_cases::distributed::resume(&cut, &ropts, comm))
    };
    for r in resume(3) {
        let e = r.expect_err("three ranks resume a run of two");
        assert!(e.to_string().contains("checkpoint"), "{e}");
    }
    let resumed = resume(2);
    for r in &resumed {
        assert_eq!(r.as_ref().expect("the resumed run").steps, STEPS as u64, "{name}");
    }
    let (a, b) = (common::last_snapshot(&whole, 2), common::last_snapshot(&cut, 2));
    assert_eq!(a.len(), b.len(), "{name}: particles");
    for (id, row) in &a {
        let other = b.get(id).unwrap_or_else(|| panic!("{name}: id {id} in the resumed run"));
        assert!(row == other, "{name}: id {id}: {row:?} against {other:?}");
    }
    for file in series.into_iter().chain(["diagnostics.csv"]) {
        let (x, y) = (std::fs::read_to_string(whole.join(file)), std::fs::read_to_string(cut.join(file)));
        assert_eq!(x.unwrap(), y.unwrap(), "{name}: {file}");
    }
}

/// An output that cannot be written on one rank stops every rank with an error, at the same
/// point, instead of leaving the others waiting for it (an MPI job would hang there, each
/// rank in a different collective). Rank 1's piece of the third snapshot is made unwritable
/// (a folder of that name), then rank 0's `.pvtu` that lists it, then rank 0's
/// `diagnostics.csv` at the start. The failing rank names the file, the other names the
/// failing rank, and what was written before stays.
#[test]
fn an_output_that_fails_on_one_rank_stops_every_rank() {
    let case = common::case_with("dam_break_2d.ron", &[("output_interval", "0.002")]);
    let cases = common::root().join("cases");
    for (name, blocked, failing) in [
        ("fail-piece", "vtk/particles_00002_1.vtu", 1),
        ("fail-list", "vtk/particles_00002.pvtu", 0),
        ("fail-start", "diagnostics.csv", 0),
    ] {
        let opts =
            sph_cases::run::RunOptions { max_steps: Some(2000), write_vtk: true, ..common::options(name) };
        std::fs::create_dir_all(opts.out_dir.join(blocked)).unwrap();
        let results = threads(2, |comm| sph_cases::distributed::run::<2, _>(&case, &cases, &opts, comm));
        let file = blocked.rsplit('/').next().unwrap();
        for (rank, r) in results.iter().enumerate() {
            let e = r.as_ref().expect_err("every rank stops with an error");
            if rank == failing {
                assert!(e.to_string().contains(file), "{name}, rank {rank}: {e}");
            } else {
                assert!(
                    matches!(e, sph_cases::CaseError::RankFailed { rank, .. } if *rank == failing),
                    "{name}, rank {rank}: {e}"
                );
            }
        }
        if name == "fail-start" {
            continue;
        }
        // The two snapshots before stay on disk and listed, and the diagnostics rows up to the
        // third snapshot's time (0.004 s; a row every 0.0005 s).
        let vtk = opts.out_dir.join("vtk");
        for piece in [
            "particles_00000_0.vtu",
            "particles_00000_1.vtu",
            "particles_00001_0.vtu",
            "particles_00001_1.vtu",
        ] {
            assert!(vtk.join(piece).is_file(), "{name}: {piece}");
        }
        let pvd = std::fs::read_to_string(opts.out_dir.join("particles.pvd")).unwrap();
        assert_eq!(pvd.matches("<DataSet").count(), 2, "{name}: {pvd}");
        let csv = std::fs::read_to_string(opts.out_dir.join("diagnostics.csv")).unwrap();
        let last: f64 = csv.lines().last().unwrap().split(',').next().unwrap().parse().unwrap();
        assert!(last >= 0.0035, "{name}: the last diagnostics row is at t = {last} s");
    }
}
