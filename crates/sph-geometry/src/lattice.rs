//! Lattices: boxes filled with particles at spacing dp, and the wall layers of a rectangular
//! tank.
//!
//! Lattice convention: a box [min, max] holds the points min + (k + 1/2) dp, so each particle
//! owns a cell of volume dp^D and the particle nearest a wall sits dp/2 from its surface.
//! Wall particles continue the same lattice outwards, at dp/2, 3dp/2, ... behind the surface.
//!
//! Every wall particle comes with its mirror vector: from the particle to its mirror image
//! across the nearest wall surface. For tank walls the nearest surface point is the particle
//! clamped into the tank box, so particles in a corner region mirror through the corner.

use sph_core::{Real, Vector};

/// Number of lattice points along an axis of length `len` (m) at spacing `dp` (m); `None` when
/// the count is not finite or does not fit a `usize`.
fn count(len: Real, dp: Real) -> Option<usize> {
    let n = ((len / dp) + 1e-6).floor().max(0.0);
    (n.is_finite() && n < usize::MAX as Real).then_some(n as usize)
}

/// Number of lattice points that [`fill_box`] puts in the box [min, max] (m) at spacing dp
/// (m), without making them; `None` when the count overflows a `usize` (or a length is not
/// finite), so that a caller can refuse a box before allocating it.
pub fn box_points<const D: usize>(min: &Vector<D>, max: &Vector<D>, dp: Real) -> Option<usize> {
    (0..D).try_fold(1usize, |total, k| total.checked_mul(count(max[k] - min[k], dp)?))
}

/// Lattice points of the box [min, max] (m), at spacing dp (m), in x-fastest order. The box
/// must have a count that [`box_points`] can give (check it first for a box from user input).
pub fn fill_box<const D: usize>(min: &Vector<D>, max: &Vector<D>, dp: Real) -> Vec<Vector<D>> {
    let n: [usize; D] = std::array::from_fn(|k| count(max[k] - min[k], dp).unwrap_or(0));
    let total: usize = box_points(min, max, dp).unwrap_or(0);
    let mut out = Vec::with_capacity(total);
    let mut idx = [0usize; D];
    for _ in 0..total {
        out.push(Vector::<D>::from_fn(|k, _| min[k] + (idx[k] as Real + 0.5) * dp));
        for k in 0..D {
            idx[k] += 1;
            if idx[k] < n[k] {
                break;
            }
            idx[k] = 0;
        }
    }
    out
}

/// Wall particles of a rectangular tank with inner corners `min`, `max` (m): `layers` layers
/// behind the floor, the side walls and, if `closed_top`, the lid. The last axis is vertical.
/// Side walls reach up to `max`. Corners are filled. `open[k]` says which ends of axis k
/// (low, high) have no wall: both ends of a periodic axis, the end behind an open boundary;
/// the walls along the axis then end flush with the tank there.
/// Returns each particle with its mirror vector (m).
pub fn tank_walls<const D: usize>(
    min: &Vector<D>,
    max: &Vector<D>,
    dp: Real,
    layers: usize,
    closed_top: bool,
    open: [[bool; 2]; D],
) -> Vec<(Vector<D>, Vector<D>)> {
    let (lo, hi) = wall_box(min, max, dp, layers, closed_top, open);
    let tol = 1e-9 * dp;
    // A point of the box lo..hi is a wall particle when it lies outside the tank across a
    // closed end of some axis. Along axis k those outside are the indices below first[k] and
    // from last[k] on; the lattice points of the tank inside are never made, so a tall open
    // tank (or one open at both ends) costs its walls only, not its volume.
    let n: [usize; D] = std::array::from_fn(|k| count(hi[k] - lo[k], dp).unwrap_or(0));
    let coordinate = |k: usize, i: usize| lo[k] + (i as Real + 0.5) * dp;
    let below = |k: usize, i: usize| !open[k][0] && coordinate(k, i) < min[k] - tol;
    let above = |k: usize, i: usize| !open[k][1] && coordinate(k, i) > max[k] + tol;
    let inside: [(usize, usize); D] = std::array::from_fn(|k| {
        let first = first_not(0, n[k], |i| below(k, i));
        (first, first_not(first, n[k], |i| !above(k, i)))
    });
    let mut out = Vec::new();
    let mut idx = [0usize; D];
    lay_walls(D - 1, false, &n, &inside, &mut idx, &mut |idx: &[usize; D]| {
        let x = Vector::<D>::from_fn(|k, _| coordinate(k, idx[k]));
        let surface = Vector::<D>::from_fn(|k, _| x[k].clamp(min[k], max[k]));
        out.push((x, (surface - x) * 2.0));
    });
    out
}

/// The first index of `a..b` where `holds` fails, for a `holds` that is true on a prefix of
/// the range (`b` if it never fails): by bisection, so an axis of 10^12 points costs some 40
/// tests.
fn first_not(mut a: usize, mut b: usize, holds: impl Fn(usize) -> bool) -> usize {
    while a < b {
        let m = a + (b - a) / 2;
        if holds(m) {
            a = m + 1;
        } else {
            b = m;
        }
    }
    a
}

/// Visits, in x-fastest order, the lattice points of the box (`n` points per axis) that lie
/// outside the tank along some axis (index outside `inside[k]`), for the axes up to `axis`
/// with the slower ones at `idx`; `outside` says whether those already put the point outside.
/// The points inside along every axis are skipped a range at a time, never visited.
fn lay_walls<const D: usize>(
    axis: usize,
    outside: bool,
    n: &[usize; D],
    inside: &[(usize, usize); D],
    idx: &mut [usize; D],
    visit: &mut impl FnMut(&[usize; D]),
) {
    // Whether a faster axis has points outside the tank: if none has, a point inside along
    // this axis (and the slower ones) is inside the tank whatever the faster indices.
    let faster_walls = (0..axis).any(|k| inside[k].0 > 0 || inside[k].1 < n[k]);
    let mut i = 0;
    while i < n[axis] {
        let here = i < inside[axis].0 || i >= inside[axis].1;
        if !outside && !here && !faster_walls {
            i = inside[axis].1.max(i + 1);
            continue;
        }
        idx[axis] = i;
        if axis == 0 {
            if outside || here {
                visit(idx);
            }
        } else {
            lay_walls(axis - 1, outside || here, n, inside, idx, visit);
        }
        i += 1;
    }
}

/// The box that the tank and its walls fill: `layers` layers of `dp` beyond each closed end,
/// flush with the tank at an open end and, without a lid, at the top.
fn wall_box<const D: usize>(
    min: &Vector<D>,
    max: &Vector<D>,
    dp: Real,
    layers: usize,
    closed_top: bool,
    open: [[bool; 2]; D],
) -> (Vector<D>, Vector<D>) {
    let t = layers as Real * dp;
    let (mut lo, mut hi) = (*min, *max);
    for k in 0..D {
        if !open[k][0] {
            lo[k] -= t;
        }
        if !open[k][1] {
            hi[k] += t;
        }
    }
    if !closed_top {
        hi[D - 1] = max[D - 1];
    }
    (lo, hi)
}

/// The number of particles [`tank_walls`] lays for the same arguments, without laying them:
/// the box of the walls less the tank inside it (the same lattice); `None` when a count
/// overflows.
pub fn tank_wall_count<const D: usize>(
    min: &Vector<D>,
    max: &Vector<D>,
    dp: Real,
    layers: usize,
    closed_top: bool,
    open: [[bool; 2]; D],
) -> Option<usize> {
    let (lo, hi) = wall_box(min, max, dp, layers, closed_top, open);
    box_points(&lo, &hi, dp)?.checked_sub(box_points(min, max, dp)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The walls as they were laid before issue 20: the whole box filled, the tank's inside
    /// filtered out (the reference of the order and positions).
    fn walls_by_filter<const D: usize>(
        min: &Vector<D>,
        max: &Vector<D>,
        dp: Real,
        layers: usize,
        closed_top: bool,
        open: [[bool; 2]; D],
    ) -> Vec<(Vector<D>, Vector<D>)> {
        let (lo, hi) = wall_box(min, max, dp, layers, closed_top, open);
        let tol = 1e-9 * dp;
        fill_box(&lo, &hi, dp)
            .into_iter()
            .filter(|x| {
                (0..D).any(|k| (!open[k][0] && x[k] < min[k] - tol) || (!open[k][1] && x[k] > max[k] + tol))
            })
            .map(|x| {
                let surface = Vector::<D>::from_fn(|k, _| x[k].clamp(min[k], max[k]));
                (x, (surface - x) * 2.0)
            })
            .collect()
    }

    #[test]
    fn walls_are_those_of_the_filled_box_in_the_same_order() {
        let opens = [[false, false], [true, true], [true, false], [false, true]];
        for layers in [1, 3] {
            for lid in [false, true] {
                for (ox, oy) in opens.iter().flat_map(|&a| opens.iter().map(move |&b| (a, b))) {
                    let (min, max) = (Vector::<2>::new(-0.1, 0.0), Vector::<2>::new(0.43, 0.3));
                    let open = [ox, [false, oy[1]]];
                    assert_eq!(
                        tank_walls(&min, &max, 0.01, layers, lid, open),
                        walls_by_filter(&min, &max, 0.01, layers, lid, open)
                    );
                    let (min, max) = (Vector::<3>::new(0.0, -0.05, 0.0), Vector::<3>::new(0.2, 0.1, 0.13));
                    let open = [ox, oy, [false, false]];
                    assert_eq!(
                        tank_walls(&min, &max, 0.02, layers, lid, open),
                        walls_by_filter(&min, &max, 0.02, layers, lid, open)
                    );
                }
            }
        }
    }

    #[test]
    fn a_tall_open_tank_costs_its_walls_not_its_volume() {
        // Issue 20's fuzzer: the hydrofoil case (open at both ends in x) with tank_max[1] = 1e9
        // filled a box of 4e13 lattice points to keep the 1200 of the floor.
        let (min, max) = (Vector::<2>::new(-0.1, 0.0), Vector::<2>::new(3.8, 1e9));
        let open = [[true, true], [false, false]];
        let dp = 0.00990909090909091;
        let walls = tank_walls(&min, &max, dp, 3, false, open);
        assert_eq!(Some(walls.len()), tank_wall_count(&min, &max, dp, 3, false, open));
        assert!(walls.len() < 1300 && walls.iter().all(|(x, _)| x[1] < 0.0), "{}", walls.len());
    }

    #[test]
    fn box_fill_counts_and_offsets() {
        let p = fill_box(&Vector::<2>::new(0.0, 0.0), &Vector::<2>::new(1.0, 0.5), 0.1);
        assert_eq!(p.len(), 50);
        assert!((p[0] - Vector::<2>::new(0.05, 0.05)).norm() < 1e-12);
        assert!(p.iter().all(|x| x.x > 0.0 && x.x < 1.0 && x.y > 0.0 && x.y < 0.5));
    }

    #[test]
    fn walls_surround_the_tank_without_overlap() {
        let (min, max, dp) = (Vector::<2>::new(0.0, 0.0), Vector::<2>::new(1.0, 0.6), 0.1);
        let w: Vec<_> =
            tank_walls(&min, &max, dp, 3, false, [[false; 2]; 2]).into_iter().map(|w| w.0).collect();
        // 3 layers below (16 wide incl. corners) + 2 side walls of 3 x 6.
        assert_eq!(w.len(), 16 * 3 + 2 * 3 * 6);
        let fluid = fill_box(&min, &max, dp);
        for x in &w {
            assert!(fluid.iter().all(|f| (f - x).norm() > 0.5 * dp));
        }
        let closed = tank_walls(&min, &max, dp, 2, true, [[false; 2]; 2]);
        assert_eq!(closed.len(), 14 * 10 - 10 * 6);
        let w3 = tank_walls(
            &Vector::<3>::zeros(),
            &Vector::<3>::new(0.4, 0.3, 0.2),
            0.1,
            1,
            false,
            [[false; 2]; 3],
        );
        assert_eq!(w3.len(), 6 * 5 * 3 - 4 * 3 * 2);
        // A periodic channel: floor and lid only, 10 columns of 2 + 2 layers.
        let channel = tank_walls(&min, &max, dp, 2, true, [[true; 2], [false; 2]]);
        assert_eq!(channel.len(), 10 * 4);
        // A towing tank open at both x ends, no lid: the floor only, flush with the ends.
        let tank = tank_walls(&min, &max, dp, 2, false, [[true; 2], [false; 2]]);
        assert_eq!(tank.len(), 10 * 2);
        // Open at the low end only: the high-x wall and its corner remain.
        let one = tank_walls(&min, &max, dp, 2, false, [[true, false], [false; 2]]);
        assert_eq!(one.len(), 12 * 2 + 2 * 6);
        // The count without the particles, for every layout above.
        for (lo, hi, layers, lid, open) in [
            (min, max, 3, false, [[false; 2]; 2]),
            (min, max, 2, true, [[false; 2]; 2]),
            (min, max, 2, true, [[true; 2], [false; 2]]),
            (min, max, 2, false, [[true, false], [false; 2]]),
        ] {
            let n = tank_walls(&lo, &hi, dp, layers, lid, open).len();
            assert_eq!(tank_wall_count(&lo, &hi, dp, layers, lid, open), Some(n));
        }
        let (lo3, hi3) = (Vector::<3>::zeros(), Vector::<3>::new(0.4, 0.3, 0.2));
        assert_eq!(tank_wall_count(&lo3, &hi3, 0.1, 1, false, [[false; 2]; 3]), Some(w3.len()));
        assert_eq!(tank_wall_count(&min, &max, 1e-300, 1, false, [[false; 2]; 2]), None);
    }

    #[test]
    fn mirror_vectors_reach_across_the_surface() {
        let (min, max, dp) = (Vector::<2>::new(0.0, 0.0), Vector::<2>::new(1.0, 0.6), 0.1);
        for (x, m) in tank_walls(&min, &max, dp, 3, false, [[false; 2]; 2]) {
            let image = x + m;
            // The image is inside the tank, as far from the surface as the particle outside.
            assert!(image.x >= -1e-12 && image.x <= 1.0 + 1e-12 && image.y >= -1e-12, "{x:?} -> {image:?}");
            let mid = x + m * 0.5;
            let on_surface = mid.x.abs() < 1e-12 || (mid.x - 1.0).abs() < 1e-12 || mid.y.abs() < 1e-12;
            assert!(on_surface, "{x:?}: midpoint {mid:?} not on the surface");
        }
        // First-layer floor particle: mirror vector (0, dp).
        let floor = tank_walls(&min, &max, dp, 1, false, [[false; 2]; 2]);
        let (_, m) =
            floor.iter().find(|(x, _)| (x.x - 0.45).abs() < 1e-9 && (x.y + 0.05).abs() < 1e-9).unwrap();
        assert!((m - Vector::<2>::new(0.0, 0.1)).norm() < 1e-12);
    }
}

/// Wall particles of a solid box body [min, max] (m) standing in a tank with inner corners
/// `tank_min`, `tank_max`: the lattice points of the box (the tank's lattice when the box's
/// corners lie on it) within `layers` dp of a wetted face, each with its mirror vector (m)
/// through the nearest wetted face. A face that lies on or beyond a tank wall (the foot of a
/// column on the floor) is not wetted: particles near it are kept only for the other faces.
/// For a tank with an open top pass infinity as the top of `tank_max`. Returns nothing when
/// no face is wetted.
pub fn box_body<const D: usize>(
    min: &Vector<D>,
    max: &Vector<D>,
    tank_min: &Vector<D>,
    tank_max: &Vector<D>,
    dp: Real,
    layers: usize,
) -> Vec<(Vector<D>, Vector<D>)> {
    let tol = 1e-6 * dp;
    // Wetted faces: (axis, side 0 low / 1 high).
    let wet: Vec<(usize, usize)> = (0..D)
        .flat_map(|k| [(k, 0), (k, 1)])
        .filter(|&(k, s)| if s == 0 { min[k] > tank_min[k] + tol } else { max[k] < tank_max[k] - tol })
        .collect();
    let reach = layers as Real * dp;
    fill_box(min, max, dp)
        .into_iter()
        .filter_map(|x| {
            let (k, s, d) = wet
                .iter()
                .map(|&(k, s)| (k, s, if s == 0 { x[k] - min[k] } else { max[k] - x[k] }))
                .min_by(|a, b| a.2.total_cmp(&b.2))?;
            (d < reach).then(|| {
                let mut m = Vector::<D>::zeros();
                m[k] = if s == 0 { -2.0 * d } else { 2.0 * d };
                (x, m)
            })
        })
        .collect()
}

#[cfg(test)]
mod box_body_tests {
    use super::*;

    #[test]
    fn a_column_on_the_floor_has_layers_behind_its_wetted_faces_only() {
        // A 0.12 x 0.12 x 0.44 column on the floor of a 1.6 x 0.67 x 0.4 tank, dp = 0.02, 2 layers.
        let (lo, hi) = (Vector::<3>::new(0.9, 0.24, 0.0), Vector::<3>::new(1.02, 0.36, 0.44));
        // Open top: the column's top face stays wetted though it rises above 0.4 m.
        let (tlo, thi) = (Vector::<3>::new(0.0, 0.0, 0.0), Vector::<3>::new(1.6, 0.67, Real::INFINITY));
        let p = box_body(&lo, &hi, &tlo, &thi, 0.02, 2);
        // 6 x 6 points per level, the 2 x 2 core is more than 2 dp from the four sides; the top
        // face (wetted: the column rises above the tank's open top) keeps the core of the top
        // two levels. 22 levels of 0.02 m; none mirrors through the floor.
        let levels = 22;
        assert_eq!(p.len(), levels * (36 - 4) + 2 * 4);
        for (x, m) in &p {
            // Every mirror is normal to a face and points out of the box by twice the depth.
            let image = x + m;
            let outside = (0..3).any(|k| image[k] < lo[k] - 1e-12 || image[k] > hi[k] + 1e-12);
            assert!(outside, "{x:?} mirrors to {image:?}, inside the box");
            assert_eq!(m.iter().filter(|c| **c != 0.0).count(), 1);
            assert!(m[2] <= 0.0 || x[2] > 0.4, "no mirror through the floor: {x:?} {m:?}");
            assert!(m.norm() < 2.0 * 2.0 * 0.02);
        }
        // A box filling the tank's width has no wetted face across y.
        let wide = box_body(
            &Vector::<3>::new(0.9, 0.0, 0.0),
            &Vector::<3>::new(1.02, 0.67, 0.1),
            &tlo,
            &thi,
            0.02,
            3,
        );
        assert!(wide.iter().all(|(_, m)| m[1] == 0.0));
        // The box's lattice count bounds what it lays (the build's size estimate).
        assert!(box_points(&lo, &hi, 0.02).unwrap() >= p.len());
    }
}
