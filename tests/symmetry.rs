//! A symmetry plane (`geometry.symmetry_plane`, `sph_boundary::Mirror`) against the whole
//! domain it stands for. A dam break whose column stands in the middle of the tank is symmetric
//! about the tank's centre line; run as its right half with the centre line a symmetry plane, it
//! must be the right half of the whole run, particle for particle, to the growth of round-off
//! (the images are exact reflections, so nothing else differs). The same half with a wall at
//! the centre line instead (the old way to halve a domain) is a different flow: its walls hold
//! the water back by their boundary layer, and the test must see that.

mod common;

use sph_cases::build;
use sph_cases::case::Case;
use sph_core::{ParticleKind, ParticleSet, Real};
use std::collections::HashMap;

/// Column half-width a of Martin & Moyce's dam break, m.
const A: Real = 0.05715;

/// The dam break of cases/dam_break_2d.ron with its column (2a wide, 2a high) in the middle
/// of a tank 16a wide, at dp = a/16, with wall model `boundary`: whole, or its right half
/// with the centre line x = 0 a symmetry plane (`Plane`) or a wall (`Wall`).
fn case(half: Option<&str>, boundary: &str, integrator: &str) -> Case {
    let dp = A / 16.0;
    let (tank_min, block_min) = match half {
        None => (-8.0 * A, -A),
        Some(_) => (0.0, 0.0),
    };
    let plane = if half == Some("Plane") { "Some(TankFace(axis: 0, side: Low))" } else { "None" };
    let sets = [
        ("dp", format!("{dp}")),
        ("boundary", boundary.to_string()),
        ("integrator", integrator.to_string()),
        ("front", "None".into()),
        ("validation", "None".into()),
        ("gauges", "[]".into()),
        (
            "geometry",
            format!(
                "Geometry(tank_min: [{tank_min}, 0.0], tank_max: [{}, {}], \
                 fluid: [FluidBlock(min: [{block_min}, 0.0], max: [{A}, {}])], symmetry_plane: {plane})",
                8.0 * A,
                4.0 * A,
                2.0 * A
            ),
        ),
    ];
    let sets: Vec<(&str, &str)> = sets.iter().map(|(k, v)| (*k, v.as_str())).collect();
    common::case_with("dam_break_2d.ron", &sets)
}

type Snapshot = HashMap<Vec<i64>, Vec<Real>>;

/// The fluid particles' positions by the lattice point they started from (its indices in dp,
/// counted from the plane), after running `case` to `t_end`; and the solver's images at the
/// end.
fn run<const D: usize>(case: &Case, t_end: Real) -> (Snapshot, usize) {
    let (mut solver, _) = build::solver::<D>(case).unwrap();
    let dp = case.dp;
    let start: HashMap<u64, Vec<i64>> = fluid(&solver.own_particles())
        .map(|(id, x)| (id, x.iter().map(|c| (c / dp - 0.5).round() as i64).collect()))
        .collect();
    while solver.time() < t_end {
        solver.step().unwrap();
    }
    let images = solver.symmetry().map_or(0, |m| m.image_count());
    let at_end = fluid(&solver.own_particles()).map(|(id, x)| (start[&id].clone(), x)).collect();
    (at_end, images)
}

fn fluid<const D: usize>(p: &ParticleSet<D>) -> impl Iterator<Item = (u64, Vec<Real>)> + '_ {
    (0..p.len())
        .filter(|&i| p.kinds()[i] == ParticleKind::Fluid)
        .map(|i| (p.ids()[i].0, p.positions()[i].iter().copied().collect()))
}

/// RMS and largest distance between the particles of `half` and the same particles (by
/// start point) of `whole`, m; and the fronts (largest x) of both.
fn compare(half: &Snapshot, whole: &Snapshot) -> (Real, Real, Real, Real) {
    let (mut sum, mut worst) = (0.0, 0.0 as Real);
    for (k, x) in half {
        let d = x.iter().zip(&whole[k]).map(|(a, b)| (a - b).powi(2)).sum::<Real>().sqrt();
        sum += d * d;
        worst = worst.max(d);
    }
    let front = |m: &Snapshot| m.values().map(|x| x[0]).fold(Real::MIN, Real::max);
    ((sum / half.len() as Real).sqrt(), worst, front(half), front(whole))
}

/// The whole run's particles on the domain side of the plane normal to `axis` (start index
/// >= 0), and its other half mirrored onto them.
fn halves(whole: &Snapshot, axis: usize) -> (Snapshot, Snapshot) {
    let right = whole.iter().filter(|(k, _)| k[axis] >= 0).map(|(k, x)| (k.clone(), x.clone())).collect();
    let left = whole
        .iter()
        .filter(|(k, _)| k[axis] < 0)
        .map(|(k, x)| {
            let (mut k, mut x) = (k.clone(), x.clone());
            k[axis] = -1 - k[axis];
            x[axis] = -x[axis];
            (k, x)
        })
        .collect();
    (right, left)
}

/// Asserts the half run is the whole run's half to ten times the whole run's own asymmetry
/// (and 1e-12 dp); returns the RMS distance, m.
fn assert_half_of_whole(name: &str, half: &Snapshot, whole: &Snapshot, axis: usize, dp: Real) -> Real {
    let (right, left) = halves(whole, axis);
    assert_eq!(half.len(), right.len(), "{name}: the half holds half the particles");
    let (rms, worst, front_half, front_whole) = compare(half, &right);
    let (rms_lr, worst_lr, ..) = compare(&left, &right);
    eprintln!(
        "{name}: half against whole: RMS {:.2e} dp, largest {:.2e} dp, fronts {front_half:.5} / \
         {front_whole:.5} m; the whole's mirrored half against its other half: RMS {:.2e} dp, largest {:.2e} dp",
        rms / dp,
        worst / dp,
        rms_lr / dp,
        worst_lr / dp
    );
    let (bound, bound_worst) = ((10.0 * rms_lr).max(1e-12 * dp), (10.0 * worst_lr).max(1e-12 * dp));
    assert!(rms <= bound, "{name}: RMS distance {:.3e} dp, bound {:.3e} dp", rms / dp, bound / dp);
    assert!(worst <= bound_worst, "{name}: largest distance {:.3e} dp", worst / dp);
    assert!((front_half - front_whole).abs() <= bound_worst, "{name}: fronts {front_half} and {front_whole}");
    rms
}

/// The half dam break with a symmetry plane at its centre line is the whole run's right half:
/// after 0.15 s (the front has run 3.5 a from the column) every particle is where the same
/// particle of the whole run is, for a dynamic wall (DBC) and for Adami's wall (whose walls
/// read their neighbours' neighbourhoods, so the images reach twice the support), with the
/// Verlet integrator, and for DBC with the symplectic one (whose half step moves the images
/// by their own rates, so they reach twice the support too).
///
/// The bound: the images are exact reflections, so the half and the whole differ by
/// round-off alone, amplified by the flow. The whole run's own asymmetry (its left half
/// mirrored onto its right, which differ only in the order of their sums) measures that
/// growth; the half may differ from the whole by at most ten times as much (and 1e-12 dp,
/// where the whole happens to stay symmetric to the bit). Measured: 1.3e-11 dp RMS against
/// the whole's own 1.3e-11 dp (DBC), 1.1e-11 against 1.1e-11 (Adami), 9.2e-12 against
/// 1.1e-11 (DBC, symplectic); in 3D 1.9e-14 against 1.8e-14. Images reaching two supports
/// instead of three with mDBC and the symplectic integrator gave 1.0e-11 dp in 3D, which
/// this bound refuses. An image one step
/// stale, a velocity not reflected, an image missing near a corner or a wall at the plane
/// all move particles by a fraction of dp: a wall at the centre line, checked last, puts them
/// 0.79 dp RMS from the whole run.
#[test]
fn a_half_dam_break_with_a_symmetry_plane_is_the_half_of_the_whole() {
    let t_end = 0.15;
    let dp = A / 16.0;
    let verlet = "Verlet(corrector_every: 40)";
    for (boundary, integrator) in [("Dynamic", verlet), ("Adami", verlet), ("Dynamic", "Symplectic")] {
        let (whole, none) = run::<2>(&case(None, boundary, integrator), t_end);
        let (half, images) = run::<2>(&case(Some("Plane"), boundary, integrator), t_end);
        assert_eq!(none, 0);
        let name = format!("{boundary}, {integrator}");
        assert!(images > 0, "{name}: no images");
        assert_half_of_whole(&name, &half, &whole, 0, dp);
    }
    // A wall at the centre line is not a symmetry plane: the same measure sees its boundary layer.
    let (whole, _) = run::<2>(&case(None, "Dynamic", verlet), t_end);
    let (walled, _) = run::<2>(&case(Some("Wall"), "Dynamic", verlet), t_end);
    let (right, _) = halves(&whole, 0);
    let (rms, ..) = compare(&walled, &right);
    eprintln!("a wall at the centre line: RMS {:.3} dp from the whole run", rms / dp);
    assert!(rms > 0.1 * dp, "a wall at the plane passes for a symmetry plane: RMS {:.3} dp", rms / dp);
}

/// The 3D dam break of the tests below, whole or (`half`) halved at y = 0 by a symmetry plane:
/// a column 6 x 20 x 10 cm (dp = 1 cm) against the x = 0 wall of a tank 30 x 20 cm, mDBC walls,
/// to 0.1 s, with the fields `more` set too.
fn dam_break_3d(half: bool, more: &[(&str, &str)]) -> Case {
    let (y0, plane) = if half { (0.0, "Some(TankFace(axis: 1, side: Low))") } else { (-0.1, "None") };
    let geometry = format!(
        "Geometry(tank_min: [0.0, {y0}, 0.0], tank_max: [0.3, 0.1, 0.15], \
         fluid: [FluidBlock(min: [0.0, {y0}, 0.0], max: [0.06, 0.1, 0.1])], symmetry_plane: {plane})"
    );
    let mut sets = vec![
        ("geometry", geometry.as_str()),
        ("boundary", "Mdbc"),
        ("validation", "None"),
        ("end_time", "0.1"),
    ];
    sets.extend_from_slice(more);
    common::case_with("still_water_3d.ron", &sets)
}

/// The same in 3D, with the plane normal to y (as a hull's centre plane), mDBC walls (whose
/// mirror vectors the images reflect) and the symplectic integrator (whose saved positions
/// are points, reflected as points): a column 6 x 20 x 10 cm (dp = 1 cm) against the x = 0
/// wall of a tank 30 x 20 cm, halved at y = 0, run 0.1 s.
#[test]
fn a_half_3d_dam_break_with_mdbc_walls_is_the_half_of_the_whole() {
    let dp = 0.01;
    let (whole, _) = run::<3>(&dam_break_3d(false, &[]), 0.1);
    let (half, images) = run::<3>(&dam_break_3d(true, &[]), 0.1);
    assert!(images > 0);
    // Start indices: y counted from the plane in both (the whole's tank starts at -0.1 m).
    assert_half_of_whole("3D mDBC", &half, &whole, 1, dp);
}

/// A fluid particle's state for the refined comparison: position, velocity, h, mass.
type State = (Vec<Real>, Vec<Real>, Real, Real);

/// The fluid of `p` on the domain side of the plane normal to `axis` at 0 (`right`), or the
/// rest mirrored onto it.
fn side<const D: usize>(p: &ParticleSet<D>, axis: usize, right: bool) -> Vec<State> {
    (0..p.len())
        .filter(|&i| p.kinds()[i] == ParticleKind::Fluid && (p.positions()[i][axis] >= 0.0) == right)
        .map(|i| {
            let (mut x, mut v): (Vec<Real>, Vec<Real>) =
                (p.positions()[i].iter().copied().collect(), p.velocities()[i].iter().copied().collect());
            if !right {
                x[axis] = -x[axis];
                v[axis] = -v[axis];
            }
            (x, v, p.smoothing_lengths()[i], p.masses()[i])
        })
        .collect()
}

/// Pairs every particle of `a` with the nearest of `b` (each used once, the count equal) and
/// returns the RMS and largest distances, m, and the largest differences of velocity (m/s),
/// h and mass (relative). Refinement's daughters have no start point to pair them by.
fn paired_differences(a: &[State], b: &[State]) -> (Real, Real, Real, Real, Real) {
    assert_eq!(a.len(), b.len(), "the same count of fluid particles");
    let d2 = |x: &[Real], y: &[Real]| x.iter().zip(y).map(|(p, q)| (p - q).powi(2)).sum::<Real>();
    let mut used = vec![false; b.len()];
    let (mut sum, mut worst, mut dv, mut dh, mut dm) =
        (0.0, 0.0 as Real, 0.0 as Real, 0.0 as Real, 0.0 as Real);
    for (x, v, h, m) in a {
        let k = (0..b.len())
            .filter(|&k| !used[k])
            .min_by(|&k, &l| d2(x, &b[k].0).total_cmp(&d2(x, &b[l].0)))
            .expect("a particle left");
        used[k] = true;
        let d = d2(x, &b[k].0).sqrt();
        sum += d * d;
        worst = worst.max(d);
        dv = dv.max(d2(v, &b[k].1).sqrt());
        dh = dh.max((h - b[k].2).abs() / h);
        dm = dm.max((m - b[k].3).abs() / m);
    }
    ((sum / a.len() as Real).sqrt(), worst, dv, dh, dm)
}

/// Refinement beside a symmetry plane: the 3D half dam break above with the water within 3 cm
/// of the plane split to level 1 (the icosahedron, 13 daughters at dp / 13^(1/3)), a pass every
/// 10 steps and no merges (a stencil wider than the level one, below), is the whole run's half
/// after 0.1 s: every particle where the
/// whole's is, with its velocity, its h and its mass.
///
/// What it checks: a split beside the plane lays the daughters its stencil puts beyond the
/// plane at their images (the daughters of the parent's own image in the whole domain), and
/// the fit of h after a pass reads the images of the new particles (the images are laid afresh
/// first; with the parents' stale images the h near the plane is off by the level ratio's
/// share). The bound is the test above's: ten times the whole run's own asymmetry (its halves
/// differ only in the order of their sums). Merges are left out: they choose their groups
/// among the particles on one side, and the whole run's groups may straddle the plane.
#[test]
fn a_refined_half_3d_dam_break_is_the_half_of_the_whole() {
    let dp = 0.01;
    // A wider stencil than the level one, which lays none of the first row's daughters
    // (dp/2 from the plane) beyond it (tried: no daughter mirrored), so only a parent that
    // came closer to the plane would cross it: eps h = 0.78 dp, and the first row's
    // daughters along -y cross.
    let refinement =
        "Some((pattern: Icosahedron, stencil: Given(eps: 0.6, alpha: 0.9, lambda_centre: Some(0.1)), \
                      merge: false, every: 10, \
                      regions: [Box(min: [0.0, -0.03, 0.0], max: [0.3, 0.03, 0.15], level: 1)]))";
    let case = |half: bool| dam_break_3d(half, &[("refinement", refinement)]);
    let run = |case: &Case| {
        let (mut solver, _) = build::solver::<3>(case).unwrap();
        let initial = solver.refined();
        while solver.time() < 0.1 {
            solver.step().unwrap();
        }
        (solver.own_particles().into_owned(), initial, solver.refined())
    };
    let (whole, whole_initial, whole_ledger) = run(&case(false));
    let (half, initial, ledger) = run(&case(true));
    eprintln!("whole: initial {whole_initial:?}, at the end {whole_ledger:?}");
    eprintln!("half: initial {initial:?}, at the end {ledger:?}");
    assert!(initial.mirrored > 0, "the initial splits laid no daughter at its image: {initial:?}");
    assert!(ledger.splits > initial.splits, "no split during the steps: {ledger:?}");
    assert_eq!(2 * ledger.splits, whole_ledger.splits, "the half splits half the whole's parents");
    let (right, left) = (side(&whole, 1, true), side(&whole, 1, false));
    let mine = side(&half, 1, true);
    assert!(side(&half, 1, false).is_empty(), "no fluid of the half beyond the plane");
    let (rms, worst, dv, dh, dm) = paired_differences(&mine, &right);
    let (rms_lr, worst_lr, dv_lr, dh_lr, _) = paired_differences(&left, &right);
    eprintln!(
        "refined 3D: {} particles in the half; half against whole: RMS {:.2e} dp, largest {:.2e} dp, \
         velocity {dv:.2e} m/s, h {dh:.2e}, mass {dm:.2e}; the whole's own asymmetry: RMS {:.2e} dp, \
         largest {:.2e} dp, velocity {dv_lr:.2e} m/s, h {dh_lr:.2e}",
        mine.len(),
        rms / dp,
        worst / dp,
        rms_lr / dp,
        worst_lr / dp
    );
    let floor = 1e-12 * dp;
    assert!(rms <= (10.0 * rms_lr).max(floor), "RMS distance {:.3e} dp", rms / dp);
    assert!(worst <= (10.0 * worst_lr).max(floor), "largest distance {:.3e} dp", worst / dp);
    assert!(dv <= (10.0 * dv_lr).max(1e-12), "velocity differs by {dv:e} m/s");
    assert!(dh <= (10.0 * dh_lr).max(1e-12), "h differs by {dh:e} (relative)");
    assert!(dm <= 1e-12, "mass differs by {dm:e} (relative)");
}
