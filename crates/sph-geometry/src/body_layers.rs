//! Wall particles of a body: layers that conform to its surface, with mirror vectors.

use crate::shape::Shape2;
use sph_core::{Real, Vector};
use std::collections::HashMap;

/// Resamples a chain of points (a polyline; `closed` adds the edge from the last point back to the
/// first) at uniform arc-length spacing close to `dp`. An open chain keeps both ends; one shorter
/// than dp/2 gives its midpoint.
fn resample_chain(chain: &[Vector<2>], closed: bool, dp: Real) -> Vec<Vector<2>> {
    let n = chain.len();
    let edges = if closed { n } else { n - 1 };
    let lengths: Vec<Real> = (0..edges).map(|i| (chain[(i + 1) % n] - chain[i]).norm()).collect();
    let total: Real = lengths.iter().sum();
    let targets: Vec<Real> = if closed {
        let count = ((total / dp).round() as usize).max(1);
        (0..count).map(|j| total * j as Real / count as Real).collect()
    } else {
        let intervals = (total / dp).round() as usize;
        if intervals == 0 {
            vec![0.5 * total]
        } else {
            (0..=intervals).map(|j| total * j as Real / intervals as Real).collect()
        }
    };
    let mut out = Vec::with_capacity(targets.len());
    let (mut edge, mut start) = (0usize, 0.0);
    for s in targets {
        while edge + 1 < edges && s > start + lengths[edge] {
            start += lengths[edge];
            edge += 1;
        }
        if edges == 0 {
            out.push(chain[0]);
            continue;
        }
        let u = if lengths[edge] > 0.0 { ((s - start) / lengths[edge]).clamp(0.0, 1.0) } else { 0.0 };
        out.push(chain[edge] + (chain[(edge + 1) % n] - chain[edge]) * u);
    }
    out
}

/// Whether a particle already kept lies closer than `crowd` to `x` (whose grid cell of edge
/// `crowd` is `cell`).
fn crowded(
    grid: &HashMap<(i64, i64), Vec<usize>>,
    kept: &[(Vector<2>, Vector<2>)],
    x: &Vector<2>,
    crowd: Real,
    cell: (i64, i64),
) -> bool {
    let (i, j) = cell;
    (i - 1..=i + 1).any(|a| {
        (j - 1..=j + 1).any(|b| {
            grid.get(&(a, b)).is_some_and(|ids| ids.iter().any(|&id| (kept[id].0 - x).norm() < crowd))
        })
    })
}

/// Wall particles of a body: `layers` layers conforming to the surface, spacing about dp (m) along
/// each layer and dp between layers.
///
/// Layer k (k = 0..layers) lies at depth d_k = (k + 1/2) dp inside the surface. For each layer the
/// surface is sampled finely (spacing dp/8) and each sample is moved inward along its normal by
/// d_k; an offset point is kept only if it is inside and its true signed distance is within dp/4 of
/// -d_k (this drops folded offsets near a thin trailing edge or tight curvature). The runs of kept
/// points form the offset curve, which is resampled at uniform arc-length spacing close to dp, so
/// that the spacing along a deep layer is still dp (moving the dp-spaced surface samples themselves
/// inward would crowd them by the factor (R - d) / R on a circle). Each resampled point is set to
/// depth d_k exactly along the line from its nearest surface point; a point is then dropped if it
/// is not inside, if its signed distance is more than dp/4 from -d_k, or if it lies closer than
/// 0.6 dp to a particle already kept (layers are built outermost first). Only the layers are
/// built; the body core deeper than the last layer stays empty. Last, the points of
/// [`Shape2::thin_core`] (the medial line of parts too thin for a layer) are added where no
/// particle lies within 0.6 dp.
///
/// Returns, for each particle, its position (m) and its mirror vector m = 2 (closest_point(x) - x)
/// (m; points out of the body, |m| = 2 x depth).
///
/// # Panics
/// If `dp` is not finite and positive.
pub fn body_particles(shape: &dyn Shape2, dp: Real, layers: usize) -> Vec<(Vector<2>, Vector<2>)> {
    assert!(dp.is_finite() && dp > 0.0, "particle spacing dp must be finite and > 0, got {dp}");
    let crowd = 0.6 * dp;
    let key = |x: &Vector<2>| ((x.x / crowd).floor() as i64, (x.y / crowd).floor() as i64);
    let mut grid: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    let mut out: Vec<(Vector<2>, Vector<2>)> = Vec::new();
    if layers == 0 {
        return out;
    }
    let samples = shape.surface_samples(dp / 8.0);
    let at_depth = |x: &Vector<2>, depth: Real| {
        let sd = shape.signed_distance(x);
        sd < 0.0 && (sd + depth).abs() <= 0.25 * dp
    };
    for k in 0..layers {
        let depth = (k as Real + 0.5) * dp;
        let offset: Vec<Vector<2>> = samples.iter().map(|s| s.point - s.normal * depth).collect();
        let valid: Vec<bool> = offset.iter().map(|x| at_depth(x, depth)).collect();
        let n = offset.len();
        let mut chains: Vec<(Vec<Vector<2>>, bool)> = Vec::new();
        if valid.iter().all(|&v| v) {
            chains.push((offset.clone(), true));
        } else if let Some(gap) = valid.iter().position(|&v| !v) {
            let mut run: Vec<Vector<2>> = Vec::new();
            for i in 1..=n {
                let idx = (gap + i) % n;
                if valid[idx] {
                    run.push(offset[idx]);
                } else if !run.is_empty() {
                    chains.push((std::mem::take(&mut run), false));
                }
            }
        }
        for (chain, closed) in &chains {
            for y in resample_chain(chain, *closed, dp) {
                let cp = shape.closest_point(&y);
                let inward = y - cp;
                let dist = inward.norm();
                if dist <= 1e-12 * dp {
                    continue;
                }
                let x = cp + inward * (depth / dist);
                if !at_depth(&x, depth) {
                    continue;
                }
                let (i, j) = key(&x);
                if crowded(&grid, &out, &x, crowd, (i, j)) {
                    continue;
                }
                let mirror = (shape.closest_point(&x) - x) * 2.0;
                grid.entry((i, j)).or_default().push(out.len());
                out.push((x, mirror));
            }
        }
    }
    for x in shape.thin_core(dp) {
        let (i, j) = key(&x);
        if crowded(&grid, &out, &x, crowd, (i, j)) || shape.signed_distance(&x) >= 0.0 {
            continue;
        }
        grid.entry((i, j)).or_default().push(out.len());
        out.push((x, (shape.closest_point(&x) - x) * 2.0));
    }
    out
}

/// About how many particles [`body_particles`] lays for `shape` (the surface's length over dp
/// per layer; deeper layers of a convex body hold fewer), without laying them; `None` when the
/// count is not finite or too large to count.
pub fn body_particle_estimate(shape: &dyn Shape2, dp: Real, layers: usize) -> Option<u64> {
    let (a, b) = shape.bounds();
    let bound = (2.0 * ((b - a)[0] + (b - a)[1]) / dp).ceil();
    if !(bound.is_finite() && bound < 1e18) {
        return None;
    }
    // The surface samples at spacing dp count a layer, once the bounding box shows there are
    // not too many to make.
    if bound >= 1e7 {
        return (layers as u64).checked_mul(bound as u64);
    }
    let samples = shape.surface_samples(dp);
    let per_layer = samples.len() as u64;
    // Layers cannot hold more than the lattice points inside the outline (its area over dp^2,
    // by the samples' polygon) and one layer more: a thin body (a foil's twelve layers of a
    // refined band) is full long before its layers are laid.
    let n = samples.len();
    let area = 0.5
        * (0..n)
            .map(|k| {
                let (p, q) = (samples[k].point, samples[(k + 1) % n].point);
                p.x * q.y - q.x * p.y
            })
            .sum::<Real>()
            .abs();
    let full = (area / (dp * dp)).ceil() as u64 + per_layer;
    (layers as u64).checked_mul(per_layer).map(|n| n.min(full))
}
