//! Wall layers of a 3D body that conform to its surface: each layer on the surface offset
//! inward by (k + 1/2) dp, with about one particle per dp^2 of that surface.

use crate::solid::Shape3;
use sph_core::{Real, Vector};
use std::collections::HashMap;

/// A face of the domain that a body may cut (a tank wall or a symmetry plane): the plane
/// `x[axis] = at`, with the domain on the side `side` (+1: x[axis] > at, -1: below).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DomainFace {
    /// The axis normal to the face.
    pub axis: usize,
    /// Where the face lies along that axis, m.
    pub at: Real,
    /// +1.0 where the domain lies above `at`, -1.0 below.
    pub side: Real,
}

/// How far x lies on the domain's side of the nearest of `faces`, m (negative behind one;
/// infinite with no face).
fn face_clearance(faces: &[DomainFace], x: &Vector<3>) -> Real {
    faces.iter().map(|f| f.side * (x[f.axis] - f.at)).fold(Real::INFINITY, Real::min)
}

/// A hash grid of the particles kept so far, of cell edge `cell`.
struct Grid {
    cell: Real,
    cells: HashMap<[i64; 3], Vec<usize>>,
}

impl Grid {
    fn new(cell: Real) -> Self {
        Self { cell, cells: HashMap::new() }
    }

    fn key(&self, x: &Vector<3>) -> [i64; 3] {
        [0, 1, 2].map(|k| (x[k] / self.cell).floor() as i64)
    }

    /// Whether a point of `points` indexed here lies closer than `within` (<= the cell edge)
    /// to x.
    fn crowded(&self, points: &[Vector<3>], x: &Vector<3>, within: Real) -> bool {
        let [i, j, k] = self.key(x);
        (i - 1..=i + 1).any(|a| {
            (j - 1..=j + 1).any(|b| {
                (k - 1..=k + 1).any(|c| {
                    self.cells
                        .get(&[a, b, c])
                        .is_some_and(|ids| ids.iter().any(|&id| (points[id] - x).norm() < within))
                })
            })
        })
    }

    fn insert(&mut self, x: &Vector<3>, id: usize) {
        let key = self.key(x);
        self.cells.entry(key).or_default().push(id);
    }
}

/// A reproducible order of `n` items that looks random (a multiplicative hash of the index),
/// so that thinning in that order is random sequential adsorption rather than rows.
fn shuffled(n: usize) -> Vec<usize> {
    let mut order: Vec<(u64, usize)> =
        (0..n).map(|i| ((i as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(29), i)).collect();
    order.sort_unstable();
    order.into_iter().map(|(_, i)| i).collect()
}

/// The candidates of one layer at depth `depth`: points of the fine lattice near that depth,
/// each moved to the depth exactly along the line from its nearest surface point, kept where the
/// moved point is at that depth within dp/4 (this drops folded offsets where the body is
/// thinner than twice the depth), on the domain's side of every face.
fn layer_candidates(
    shape: &dyn Shape3,
    near: &[(Vector<3>, Real)],
    depth: Real,
    dp: Real,
    faces: &[DomainFace],
) -> Vec<Vector<3>> {
    near.iter()
        .filter_map(|(x, _)| {
            let cp = shape.closest_point(x);
            let inward = x - cp;
            let dist = inward.norm();
            if dist <= 1e-12 * dp {
                return None;
            }
            let y = cp + inward * (depth / dist);
            let sd = shape.signed_distance(&y);
            (sd < 0.0 && (sd + depth).abs() <= 0.25 * dp && face_clearance(faces, &y) > 0.0).then_some(y)
        })
        .collect()
}

/// Random sequential adsorption of `candidates` (in `order`) at exclusion distance `r`: a
/// candidate is kept unless it lies closer than r to one kept before or to a particle of the
/// layers above (`above`, in `grid_above`, exclusion 0.6 dp), or closer than r/2 to a face.
fn thin(
    candidates: &[Vector<3>],
    order: &[usize],
    r: Real,
    above: &[Vector<3>],
    grid_above: &Grid,
    dp: Real,
    faces: &[DomainFace],
) -> Vec<Vector<3>> {
    let mut kept: Vec<Vector<3>> = Vec::new();
    let mut grid = Grid::new(r);
    for &i in order {
        let x = &candidates[i];
        if face_clearance(faces, x) < 0.5 * r
            || grid.crowded(&kept, x, r)
            || grid_above.crowded(above, x, 0.6 * dp)
        {
            continue;
        }
        grid.insert(x, kept.len());
        kept.push(*x);
    }
    kept
}

/// Wall particles of a 3D body in `layers` layers that conform to its surface, about one per
/// dp^2 of each layer's surface and dp between layers.
///
/// Layer k (k = 0..layers) lies on the surface offset inward by d_k = (k + 1/2) dp, as in 2D
/// ([`crate::body_particles`]). Its candidates are the points of a lattice of spacing dp/3
/// (from the body's lower bound) whose signed distance is within dp/3 of -d_k, each moved to
/// depth d_k exactly along the line from its nearest surface point; one that is then not at
/// depth d_k within dp/4 is dropped (a fold of the offset where the body is thinner than
/// 2 d_k). The candidates are thinned by random sequential adsorption in a fixed pseudo-random
/// order: a candidate is kept unless it lies closer than r to one kept, closer than 0.6 dp to a
/// particle of the layers above, or closer than r/2 to a face in `faces` (a tank wall or a
/// symmetry plane the body meets; a particle and its image across the plane are then at least
/// r apart). The exclusion distance r is found by bisection over [0.6, 1.2] dp so that the
/// layer holds A_k / dp^2 particles within 1% (or the nearest it can), with the layer's area
/// A_k estimated from the lattice: the points within dp/6 of the offset surface (on the
/// domain's side of the faces), each standing for (dp/3)^3, fill a shell of thickness dp/3. So each particle stands for a volume
/// of about dp^3, the mass the case gives it. The body's core below the last layer is empty.
///
/// Returns, for each particle, its position (m) and its mirror vector m = 2 (closest_point(x)
/// - x) (m; points out of the body, |m| = 2 x depth). The result does not depend on threads.
///
/// # Panics
/// If dp is not finite and positive.
pub fn conforming_solid_particles(
    shape: &dyn Shape3,
    dp: Real,
    layers: usize,
    faces: &[DomainFace],
) -> Vec<(Vector<3>, Vector<3>)> {
    assert!(dp.is_finite() && dp > 0.0, "conforming_solid_particles: dp must be finite and > 0, got {dp}");
    let fine = dp / 3.0;
    let (lo, hi) = shape.bounds();
    let count = |a: usize| ((hi[a] - lo[a]) / fine).ceil() as i64 + 1;
    // The fine lattice points inside the body within the layers' reach (and dp/3 more).
    let reach = layers as Real * dp + fine;
    let mut near: Vec<(Vector<3>, Real)> = Vec::new();
    for k in 0..count(2) {
        for j in 0..count(1) {
            for i in 0..count(0) {
                let x = lo + Vector::<3>::new(i as Real + 0.5, j as Real + 0.5, k as Real + 0.5) * fine;
                let sd = shape.signed_distance(&x);
                if sd < 0.0 && sd >= -reach {
                    near.push((x, sd));
                }
            }
        }
    }
    let mut out: Vec<Vector<3>> = Vec::new();
    let mut grid_above = Grid::new(dp);
    for k in 0..layers {
        let depth = (k as Real + 0.5) * dp;
        let band: Vec<(Vector<3>, Real)> =
            near.iter().filter(|(_, sd)| (sd + depth).abs() <= fine).copied().collect();
        let shell = band
            .iter()
            .filter(|(x, sd)| (sd + depth).abs() <= 0.5 * fine && face_clearance(faces, x) > 0.0)
            .count();
        let target = shell as Real * fine * fine / (dp * dp);
        let candidates = layer_candidates(shape, &band, depth, dp, faces);
        let order = shuffled(candidates.len());
        let (mut a, mut b) = (0.6 * dp, 1.2 * dp);
        let mut layer = thin(&candidates, &order, a, &out, &grid_above, dp, faces);
        if (layer.len() as Real) > target * 1.01 {
            for _ in 0..14 {
                let r = 0.5 * (a + b);
                let trial = thin(&candidates, &order, r, &out, &grid_above, dp, faces);
                let n = trial.len() as Real;
                let done = (n / target - 1.0).abs() <= 0.01;
                if n > target {
                    a = r;
                } else {
                    b = r;
                }
                layer = trial;
                if done {
                    break;
                }
            }
        }
        for x in layer {
            grid_above.insert(&x, out.len());
            out.push(x);
        }
    }
    out.into_iter().map(|x| (x, 2.0 * (shape.closest_point(&x) - x))).collect()
}
