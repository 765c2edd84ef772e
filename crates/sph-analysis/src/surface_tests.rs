use super::*;
use sph_core::{NewParticle, ParticleKind, Vector};
use sph_kernels::WendlandC2;

const DP: Real = 0.02;
/// The support of the fixture's kernel, 2 h with h = 1.3 dp.
const REACH: Real = 2.6 * DP;
/// The body: x in [0.2, 0.3], y in [0, 0.06] (and its image below y = 0), z in [0.08, 0.24].
const BODY: ([Real; 3], [Real; 3]) = ([0.2, 0.0, 0.08], [0.3, 0.06, 0.24]);
/// The still level, and the deeper level beyond the step at x = STEP.
const STILL: Real = 0.16;
const DEEP: Real = 0.2;
const STEP: Real = 0.56;

fn inside_body(x: &Vector<3>) -> bool {
    (0..3).all(|c| x[c] > BODY.0[c] && x[c] < BODY.1[c])
}

/// A lattice tank 0.8 x 0.3 m whose edge y = 0 is a symmetry plane, on three floor layers:
/// water 0.16 m deep (8 dp) for x < 0.56 m and 0.2 m (10 dp) beyond, with a box body through
/// the surface against the plane. Its other edges are open (no node near them is asserted).
fn tank() -> ParticleSet<3> {
    let mut p = ParticleSet::<3>::new();
    let mut push = |x: Vector<3>, kind| {
        p.push(NewParticle {
            position: x,
            velocity: Vector::<3>::zeros(),
            mass: 1000.0 * DP.powi(3),
            density: 1000.0,
            pressure: 0.0,
            smoothing_length: 1.3 * DP,
            kind,
        })
    };
    for i in 0..40 {
        for j in 0..15 {
            for k in -3..13 {
                let x = Vector::<3>::new(i as Real + 0.5, j as Real + 0.5, k as Real + 0.5) * DP;
                let depth = if x[0] < STEP { STILL } else { DEEP };
                if k < 0 || inside_body(&x) {
                    push(x, ParticleKind::Boundary);
                } else if x[2] < depth {
                    push(x, ParticleKind::Fluid);
                }
            }
        }
    }
    p
}

fn levels(mirror: Option<SymmetryPlane>) -> Levels {
    Levels { floor: 0.0, still: STILL, dp: DP, step: DP / 10.0, mirror }
}

const PLANE: SymmetryPlane = SymmetryPlane { axis: 1, at: 0.0, domain_above: true };

/// Still water with a step in depth and a body through the surface reads its elevation, 0 and
/// +2 dp, within dp/10 at every node farther than the support from the open edges and the step
/// (the gauge's own accuracy, crate::gauge's tests), beside the body and the symmetry plane
/// too; the body's footprint, and only it, has no elevation. Without the plane's images the
/// nodes beside it read low.
#[test]
fn a_still_tank_with_a_step_and_a_body_reads_its_elevation() {
    let p = tank();
    let grid = Grid::covering([0.0, 0.0], [0.8, 0.3], DP);
    assert_eq!((grid.nx, grid.ny), (40, 15));
    let map = elevation_map(&p, &WendlandC2, &grid, &levels(Some(PLANE)));
    let (mut worst, mut checked) = (0.0 as Real, 0);
    for j in 0..grid.ny {
        for i in 0..grid.nx {
            let [x, y] = grid.node(i, j);
            let eta = map[j * grid.nx + i];
            let in_footprint = x > BODY.0[0] && x < BODY.1[0] && y < BODY.1[1];
            assert_eq!(eta.is_nan(), in_footprint, "node ({x:.2}, {y:.2}): {eta}");
            let open_edge = !(REACH..=0.8 - REACH).contains(&x) || y > 0.3 - REACH;
            if in_footprint || open_edge || (x - STEP).abs() < REACH {
                continue;
            }
            let expected = if x < STEP { 0.0 } else { DEEP - STILL };
            worst = worst.max((eta - expected).abs() / DP);
            checked += 1;
        }
    }
    eprintln!("{checked} nodes: worst |eta - exact| = {worst:.3} dp");
    assert!(checked > 250, "{checked} nodes checked");
    assert!(worst < 0.1, "worst {worst} dp");
    let bare = elevation_map(&p, &WendlandC2, &grid, &levels(None));
    let beside_plane = bare[3]; // node (0.07, 0.01)
    assert!(beside_plane < -0.1 * DP, "without the images: {beside_plane}");
}

/// A synthetic pattern: a ridge along Y = tan(theta) X (Gaussian across, 0.1 m wide, its
/// height falling as X^(-1/3) as Kelvin's cusp waves do, and modulated by the divergent waves'
/// crests), a higher bump along Y = 0.1 m that the clearance must skip, and a small
/// deterministic ripple on everything.
fn pattern(grid: &Grid, apex: [Real; 2], theta_deg: Real) -> Vec<Real> {
    let tan = theta_deg.to_radians().tan();
    let mut map = Vec::with_capacity(grid.len());
    for j in 0..grid.ny {
        for i in 0..grid.nx {
            let [x, y] = grid.node(i, j);
            let (xx, yy) = (x - apex[0], y - apex[1]);
            let ridge = if xx > 0.0 {
                0.02 * xx.powf(-1.0 / 3.0)
                    * (-((yy - tan * xx) / 0.1).powi(2)).exp()
                    * (1.0 + 0.2 * (6.4 * xx).cos())
            } else {
                0.0
            };
            let near_track = 0.05 * (-((yy - 0.1) / 0.1).powi(2)).exp();
            let ripple = 0.001 * ((37.0 * x).sin() * (23.0 * y).cos());
            map.push(ridge + near_track + ripple);
        }
    }
    map
}

/// The cusp line of the synthetic pattern comes back within a quarter of a degree at Kelvin's
/// angle and at 12 degrees, through the apex and freely, for the grid of the Wigley case
/// (0.05 m), from the stations where the ridge is clear of the clearance; a node masked on the
/// line does not stop it. Without the clearance the bump on the
/// track is taken instead.
#[test]
fn the_cusp_line_of_a_ridge_is_found() {
    let grid = Grid::covering([0.0, 0.0], [7.5, 1.5], 0.05);
    let apex = [1.25, 0.0];
    for theta in [kelvin_angle_deg(), 12.0] {
        let mut map = pattern(&grid, apex, theta);
        map[10 * grid.nx + 60] = Real::NAN;
        // From where the ridge is 1.5 widths beyond the clearance.
        let clearance = 0.25;
        let from = (clearance + 0.15) / theta.to_radians().tan();
        let search = CuspSearch { apex, from, to: 3.5, clearance };
        let fit = cusp_line(&grid, &map, &search).expect("stations");
        eprintln!(
            "theta {theta:.2}: through the apex {:.3}, free {:.3} (offset {:.4} m), rms {:.4} m, {} stations",
            fit.angle_deg,
            fit.free_angle_deg,
            fit.free_offset,
            fit.rms,
            fit.stations.len()
        );
        assert!((fit.angle_deg - theta).abs() < 0.25, "{fit:?}");
        assert!((fit.free_angle_deg - theta).abs() < 0.25, "{fit:?}");
        assert!(fit.stations.len() >= 30, "{} stations", fit.stations.len());
        let hugging = cusp_line(&grid, &map, &CuspSearch { clearance: 0.0, ..search }).expect("stations");
        assert!(hugging.angle_deg < 0.5 * theta, "{hugging:?}");
    }
    assert!((kelvin_angle_deg() - 19.471).abs() < 1e-3);
}

/// Fewer than three stations is no fit.
#[test]
fn too_few_stations_is_no_fit() {
    let grid = Grid::covering([0.0, 0.0], [1.0, 1.0], 0.1);
    let map = vec![Real::NAN; grid.len()];
    let search = CuspSearch { apex: [0.0, 0.0], from: 0.0, to: 1.0, clearance: 0.0 };
    assert!(cusp_line(&grid, &map, &search).is_none());
}

/// The mean of maps skips the nodes without a value.
#[test]
fn the_mean_map_skips_missing_values() {
    let mut m = MeanMap::default();
    m.add(&[1.0, Real::NAN, 2.0]);
    m.add(&[3.0, Real::NAN, Real::NAN]);
    let (mean, count) = m.mean();
    assert_eq!(mean[0], 2.0);
    assert!(mean[1].is_nan());
    assert_eq!(mean[2], 2.0);
    assert_eq!(count, &[2, 0, 1]);
}

/// Divergent crests (lines of constant X cos 55 + Y sin 55 deg, 1 m apart) under an envelope
/// along Y = tan(theta) X, 0.3 m wide: each station's highest point lies on one crest for a few
/// stations and then jumps to the next, and each crest's peak is where it crosses the envelope,
/// so the peaks give the envelope's angle within half a degree where the free line through the
/// stations does not.
#[test]
fn the_peaks_of_divergent_crests_lie_on_the_cusp_line() {
    let grid = Grid::covering([0.0, 0.0], [7.5, 1.5], 0.05);
    let apex = [1.25, 0.0];
    for theta in [kelvin_angle_deg(), 14.0] {
        let tan = theta.to_radians().tan();
        let (ca, sa) = (55.0 as Real).to_radians().sin_cos();
        let (ca, sa) = (sa, ca);
        let mut map = Vec::with_capacity(grid.len());
        for j in 0..grid.ny {
            for i in 0..grid.nx {
                let [x, y] = grid.node(i, j);
                let (xx, yy) = (x - apex[0], y - apex[1]);
                let envelope = (-((yy - tan * xx) / 0.3).powi(2)).exp();
                let crest = (2.0 * std::f64::consts::PI * (xx * ca + yy * sa)).cos().max(0.0).powi(4);
                map.push(0.02 * envelope * crest);
            }
        }
        let search = CuspSearch { apex, from: 1.0, to: 4.0, clearance: 0.2 };
        let fit = cusp_line(&grid, &map, &search).expect("stations");
        eprintln!(
            "theta {theta:.2}: peaks {:.2} deg from {} peaks {:?}; stations through the apex {:.2}, free {:.2}",
            fit.peaks_angle_deg,
            fit.peaks.len(),
            fit.peaks,
            fit.angle_deg,
            fit.free_angle_deg
        );
        assert!(fit.peaks.len() >= 2, "{:?}", fit.peaks);
        assert!((fit.peaks_angle_deg - theta).abs() < 0.5, "{fit:?}");
    }
}

/// A run's highest station at its first or last station is no peak; a jump or a missing
/// station ends a run.
#[test]
fn a_crest_peak_is_inside_its_run() {
    let s = [
        (1.0, 0.5, 1.0),
        (1.1, 0.55, 2.0),
        (1.2, 0.6, 1.5),
        (1.3, 0.2, 0.5),
        (1.4, 0.25, 0.9),
        (1.6, 0.3, 0.1),
    ];
    assert_eq!(crest_peaks(&s, 0.1, 0.15), vec![(1.1, 0.55, 2.0)]);
}
