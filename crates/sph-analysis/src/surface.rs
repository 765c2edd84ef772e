//! The free surface seen from above (3D): its elevation over a horizontal grid, and the cusp
//! line of a ship's wave pattern against Kelvin's angle.
//!
//! **The elevation map.** Every node of a [`Grid`] is a water-level gauge
//! ([`crate::gauge`]) with the walls taken out of its support (`water_level_beside_walls`),
//! so nodes beside a hull or a tank wall read the level as in open water; the elevation is the
//! level less the still level. A node inside a wall (where the walls fill half the support at
//! the still level, or more: the hull's footprint) has no elevation, NaN. The particles are
//! binned once per snapshot in columns of the support's width, so a map costs about as much as
//! one pass over the particles per node's neighbourhood instead of one pass over all of them.
//!
//! **The cusp line.** Kelvin's ship waves are highest along the two cusp lines, which leave
//! the bow at arcsin(1/3) = 19.47 degrees to the track in deep water, whatever the speed. At
//! each station X = x - x_apex behind the apex, [`cusp_line`] takes the lateral offset
//! Y = y - y_apex (on the side y > y_apex, beyond a clearance) at which the time-mean elevation
//! is largest (to a fraction of a node by a parabola through the three nodes around it), and
//! fits Y = tan(theta) X through the apex, and Y = a + tan(theta') X freely.

use crate::fit::fit_line;
use crate::gauge::{column_among, level_beside_walls_of, Gauge};
use sph_core::{ParticleSet, Real, SymmetryPlane};
use sph_kernels::Kernel;
use std::collections::HashMap;

/// Kelvin's cusp angle in deep water, arcsin(1/3), degrees.
pub fn kelvin_angle_deg() -> Real {
    (1.0 as Real / 3.0).asin().to_degrees()
}

/// A horizontal grid of nodes x = x0 + i spacing, y = y0 + j spacing (i < nx, j < ny); node
/// (i, j) is entry j nx + i of a map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// The first node, m.
    pub origin: [Real; 2],
    /// Distance between nodes, m (> 0).
    pub spacing: Real,
    /// Nodes along x.
    pub nx: usize,
    /// Nodes along y.
    pub ny: usize,
}

impl Grid {
    /// The nodes from `lo` to `hi` (m) at `spacing`, the first and last half a spacing inside.
    pub fn covering(lo: [Real; 2], hi: [Real; 2], spacing: Real) -> Self {
        let n = |c: usize| (((hi[c] - lo[c]) / spacing).floor().max(0.0)) as usize;
        Self { origin: [lo[0] + 0.5 * spacing, lo[1] + 0.5 * spacing], spacing, nx: n(0), ny: n(1) }
    }

    /// The position of node (i, j), m.
    pub fn node(&self, i: usize, j: usize) -> [Real; 2] {
        [self.origin[0] + i as Real * self.spacing, self.origin[1] + j as Real * self.spacing]
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nx * self.ny
    }

    /// Whether the grid has no node.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// How the nodes of a map measure the level.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Levels {
    /// Height of the floor, m.
    pub floor: Real,
    /// The still level the elevation is measured from, m (above z = 0, not above the floor).
    pub still: Real,
    /// Particle spacing dp, m.
    pub dp: Real,
    /// Step of each node's scan up its vertical, m.
    pub step: Real,
    /// The case's symmetry plane, whose images count as particles.
    pub mirror: Option<SymmetryPlane>,
}

/// The particles binned by horizontal position in square columns of width `width`; with a
/// mirror, each particle is listed under its image's column too.
struct Columns {
    width: Real,
    bins: HashMap<(i64, i64), Vec<usize>>,
}

impl Columns {
    fn new(p: &ParticleSet<3>, width: Real, mirror: Option<SymmetryPlane>) -> Self {
        let mut bins: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
        let key = |x: Real, y: Real| ((x / width).floor() as i64, (y / width).floor() as i64);
        for (i, x) in p.positions().iter().enumerate() {
            let own = key(x[0], x[1]);
            bins.entry(own).or_default().push(i);
            if let Some(plane) = mirror {
                let image = plane.reflect_point(*x);
                let k = key(image[0], image[1]);
                if k != own {
                    bins.entry(k).or_default().push(i);
                }
            }
        }
        Self { width, bins }
    }

    /// The particles (each once) of the columns within one width of `at`: every particle
    /// (or image) within the support of the vertical through `at`.
    fn around(&self, at: [Real; 2], out: &mut Vec<usize>) {
        out.clear();
        let (ci, cj) = ((at[0] / self.width).floor() as i64, (at[1] / self.width).floor() as i64);
        for di in -1..=1 {
            for dj in -1..=1 {
                if let Some(b) = self.bins.get(&(ci + di, cj + dj)) {
                    out.extend_from_slice(b);
                }
            }
        }
        out.sort_unstable();
        out.dedup();
    }
}

/// The elevation of the free surface above `levels.still` at every node of `grid`, m (entry
/// j nx + i for node (i, j)); NaN at a node inside a wall. See the module docs.
pub fn elevation_map<K: Kernel<3>>(
    p: &ParticleSet<3>,
    kernel: &K,
    grid: &Grid,
    levels: &Levels,
) -> Vec<Real> {
    let h_max = p.max_smoothing_length();
    let columns = Columns::new(p, K::SUPPORT * h_max, levels.mirror);
    let mut near = Vec::new();
    let mut map = Vec::with_capacity(grid.len());
    for j in 0..grid.ny {
        for i in 0..grid.nx {
            let at = grid.node(i, j);
            columns.around(at, &mut near);
            let gauge = Gauge {
                at: &at,
                floor: levels.floor,
                dp: levels.dp,
                step: levels.step,
                mirror: levels.mirror,
            };
            let fluid = column_among::<3, K>(p, &gauge, false, near.iter().copied());
            let walls = column_among::<3, K>(p, &gauge, true, near.iter().copied());
            let inside = crate::gauge::fraction(kernel, &walls, h_max, levels.still) >= 0.5;
            map.push(if inside {
                Real::NAN
            } else {
                levels.floor + level_beside_walls_of(kernel, &gauge, &fluid, &walls) - levels.still
            });
        }
    }
    map
}

/// The running mean of maps over snapshots, node by node (NaN entries skipped).
#[derive(Debug, Clone, Default)]
pub struct MeanMap {
    sum: Vec<Real>,
    count: Vec<u32>,
}

impl MeanMap {
    /// Adds one map (all maps of the mean have the same grid).
    pub fn add(&mut self, map: &[Real]) {
        if self.sum.is_empty() {
            self.sum = vec![0.0; map.len()];
            self.count = vec![0; map.len()];
        }
        for ((s, c), &v) in self.sum.iter_mut().zip(&mut self.count).zip(map) {
            if v.is_finite() {
                *s += v;
                *c += 1;
            }
        }
    }

    /// The mean at every node (NaN where no map had a value) and the number of values at each.
    pub fn mean(&self) -> (Vec<Real>, &[u32]) {
        let mean =
            self.sum.iter().zip(&self.count).map(|(&s, &c)| if c > 0 { s / c as Real } else { Real::NAN });
        (mean.collect(), &self.count)
    }
}

/// Where [`cusp_line`] looks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CuspSearch {
    /// The apex of the pattern (the bow on the track), m.
    pub apex: [Real; 2],
    /// The stations taken: X = x - x_apex in [from, to], m.
    pub from: Real,
    /// See `from`, m.
    pub to: Real,
    /// Only offsets Y = y - y_apex at or beyond this, m (off the hull and its own waves).
    pub clearance: Real,
}

/// The cusp line fitted by [`cusp_line`].
#[derive(Debug, Clone, PartialEq)]
pub struct CuspFit {
    /// The angle of the line through the apex, degrees.
    pub angle_deg: Real,
    /// The angle of the free line fit, degrees.
    pub free_angle_deg: Real,
    /// The free fit's offset at the apex, Y at X = 0, m.
    pub free_offset: Real,
    /// RMS of Y about the line through the apex, m.
    pub rms: Real,
    /// The stations: (X, Y of the highest elevation, that elevation), m.
    pub stations: Vec<(Real, Real, Real)>,
    /// The peak of each crest the stations follow (see [`crest_peaks`]).
    pub peaks: Vec<(Real, Real, Real)>,
    /// The angle of the line through the apex and the crests' peaks, degrees (NaN without a
    /// peak).
    pub peaks_angle_deg: Real,
}

/// The peaks of the crests that a run of stations follows. Where the divergent waves are
/// resolved, the highest point of each station's cut lies on one divergent crest for several
/// stations and then jumps to the next crest; each crest is highest where it meets the cusp
/// line, so the highest station of each run (not its first or last) is a point of the cusp
/// line. A run ends where Y moves by more than `jump` between neighbouring stations or a
/// station is missing (X steps of more than 1.5 `dx`).
pub fn crest_peaks(stations: &[(Real, Real, Real)], dx: Real, jump: Real) -> Vec<(Real, Real, Real)> {
    let mut peaks = Vec::new();
    let mut start = 0;
    for k in 1..=stations.len() {
        let ends = k == stations.len()
            || (stations[k].1 - stations[k - 1].1).abs() > jump
            || stations[k].0 - stations[k - 1].0 > 1.5 * dx;
        if !ends {
            continue;
        }
        let run = &stations[start..k];
        if let Some((m, top)) = run.iter().enumerate().max_by(|a, b| a.1 .2.total_cmp(&b.1 .2)) {
            if m > 0 && m + 1 < run.len() {
                peaks.push(*top);
            }
        }
        start = k;
    }
    peaks
}

/// The cusp line of the time-mean elevation `map` on `grid` (see the module docs). `None`
/// with fewer than three stations holding a value beyond the clearance.
pub fn cusp_line(grid: &Grid, map: &[Real], search: &CuspSearch) -> Option<CuspFit> {
    let mut stations = Vec::new();
    for i in 0..grid.nx {
        let x = grid.node(i, 0)[0] - search.apex[0];
        if x < search.from || x > search.to {
            continue;
        }
        let at = |j: usize| map[j * grid.nx + i];
        let off = |j: usize| grid.node(i, j)[1] - search.apex[1];
        let searched = |j: usize| off(j) >= search.clearance && at(j).is_finite();
        let best = (0..grid.ny).filter(|&j| searched(j)).max_by(|&a, &b| at(a).total_cmp(&at(b)));
        // A crest, not the edge of the search: both neighbours searched and lower.
        let Some(j) = best.filter(|&j| j > 0 && j + 1 < grid.ny && searched(j - 1) && searched(j + 1)) else {
            continue;
        };
        // The vertex of the parabola through the highest node and its two neighbours.
        let (a, b, c) = (at(j - 1), at(j), at(j + 1));
        let curv = a - 2.0 * b + c;
        let shift = if curv < 0.0 { (0.5 * (a - c) / curv).clamp(-0.5, 0.5) } else { 0.0 };
        stations.push((x, off(j) + shift * grid.spacing, b));
    }
    if stations.len() < 3 {
        return None;
    }
    let (sxy, sxx) = stations.iter().fold((0.0, 0.0), |(a, b), s| (a + s.0 * s.1, b + s.0 * s.0));
    let tan = sxy / sxx;
    let rms =
        (stations.iter().map(|s| (s.1 - tan * s.0).powi(2)).sum::<Real>() / stations.len() as Real).sqrt();
    let points: Vec<(Real, Real)> = stations.iter().map(|s| (s.0, s.1)).collect();
    let (offset, slope) = fit_line(&points);
    let peaks = crest_peaks(&stations, grid.spacing, 3.0 * grid.spacing);
    let (pxy, pxx) = peaks.iter().fold((0.0, 0.0), |(a, b), s| (a + s.0 * s.1, b + s.0 * s.0));
    Some(CuspFit {
        angle_deg: tan.atan().to_degrees(),
        free_angle_deg: slope.atan().to_degrees(),
        free_offset: offset,
        rms,
        stations,
        peaks,
        peaks_angle_deg: (pxy / pxx).atan().to_degrees(),
    })
}

#[cfg(test)]
#[path = "surface_tests.rs"]
mod tests;
