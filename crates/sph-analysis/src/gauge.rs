//! Water-level gauges, measured as the common SPH codes do: the height at which the
//! kernel-interpolated fluid fraction along the vertical through the gauge falls below one
//! half, scanning from the floor up.
//!
//! The fluid fraction at a point x is phi(x) = sum_j V_j W(|x - x_j|, h_j), V_j = m_j / rho_j,
//! over the fluid particles (buffer particles of open boundaries count as fluid). Inside the
//! water phi is the lattice sum of the kernel, 1 to a fraction of a percent; at a flat free
//! surface exactly half the support holds water, so phi = 1/2 there; in air it is 0. The scan
//! starts dp/2 above the floor (where the floor cuts less than half of the support away, so a
//! column of water reads above 1/2) and climbs in steps of `step`; the level is where phi
//! first falls below 1/2, interpolated linearly between the two points around the crossing.
//! Water above that, a jet or spray that has left the column, does not count: a gauge sees
//! the column under it, as a wave probe in a tank does. With no water at the first point the
//! level is 0.
//!
//! Beside a symmetry plane (`Gauge::mirror`) the particles' mirror images count too, as the
//! solver's pair sums count them: the water across the plane is the image of the water here.

use sph_core::{ParticleKind, ParticleSet, Real, SymmetryPlane};
use sph_kernels::Kernel;

/// Where and how finely a gauge looks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gauge<'a> {
    /// Horizontal position (D - 1 components: x in 2D, x and y in 3D), m.
    pub at: &'a [Real],
    /// Height of the floor under the gauge, m.
    pub floor: Real,
    /// Particle spacing dp, m (the scan starts dp/2 above the floor).
    pub dp: Real,
    /// Distance between the points of the scan, m (> 0).
    pub step: Real,
    /// The case's symmetry plane (normal to a horizontal axis), whose images of the
    /// particles count as particles.
    pub mirror: Option<SymmetryPlane>,
}

/// The fluid particles (or, with `walls`, the wall particles) within reach of the vertical
/// through `at`, as (height, horizontal distance squared, volume, smoothing length), sorted by
/// height.
fn column<const D: usize, K: Kernel<D>>(
    p: &ParticleSet<D>,
    gauge: &Gauge<'_>,
    walls: bool,
) -> Vec<(Real, Real, Real, Real)> {
    column_among::<D, K>(p, gauge, walls, 0..p.len())
}

/// [`column`] over the particles `among` only (each index once: a map of many gauges hands in
/// the particles of the bins around each, [`crate::surface`]).
pub(crate) fn column_among<const D: usize, K: Kernel<D>>(
    p: &ParticleSet<D>,
    gauge: &Gauge<'_>,
    walls: bool,
    among: impl Iterator<Item = usize>,
) -> Vec<(Real, Real, Real, Real)> {
    let (pos, kind, m, rho, hs) =
        (p.positions(), p.kinds(), p.masses(), p.densities(), p.smoothing_lengths());
    let at = gauge.at;
    let near = |i: usize, x: &sph_core::Vector<D>| {
        let r2: Real = (0..D - 1).map(|c| (x[c] - at[c]).powi(2)).sum();
        let reach = K::SUPPORT * hs[i];
        (r2 < reach * reach).then(|| (x[D - 1], r2, m[i] / rho[i], hs[i]))
    };
    let mut out: Vec<(Real, Real, Real, Real)> = among
        .filter(|&i| (kind[i] == ParticleKind::Boundary) == walls)
        .flat_map(|i| {
            let image = gauge.mirror.and_then(|plane| near(i, &plane.reflect_point(pos[i])));
            near(i, &pos[i]).into_iter().chain(image)
        })
        .collect();
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

/// The fluid fraction at height `z` on the gauge's vertical, from its column (sorted by
/// height; `h_max` the largest smoothing length in it).
pub(crate) fn fraction<const D: usize, K: Kernel<D>>(
    kernel: &K,
    column: &[(Real, Real, Real, Real)],
    h_max: Real,
    z: Real,
) -> Real {
    let reach = K::SUPPORT * h_max;
    let first = column.partition_point(|c| c.0 < z - reach);
    column[first..]
        .iter()
        .take_while(|c| c.0 <= z + reach)
        .map(|&(zj, r2, v, h)| v * kernel.value((r2 + (z - zj) * (z - zj)).sqrt(), h))
        .sum()
}

/// Water level above the floor at a gauge, m: where the fluid fraction along its vertical
/// first falls below 1/2, scanning up from dp/2 above the floor (see the module docs); 0
/// where there is no water at the gauge.
pub fn water_level<const D: usize, K: Kernel<D>>(p: &ParticleSet<D>, kernel: &K, gauge: &Gauge<'_>) -> Real {
    let column = column::<D, K>(p, gauge, false);
    let Some(top) = column.last().map(|c| c.0) else { return 0.0 };
    let h_max = column.iter().map(|c| c.3).fold(0.0, Real::max);
    scan(gauge, top + K::SUPPORT * h_max, |z| fraction(kernel, &column, h_max, z))
}

/// Water level above the floor at a gauge beside a wall (within the kernel's support of it:
/// a hull's side), m. A wall cuts the support of the points near it, so the plain fluid
/// fraction of [`water_level`] reads less than 1 in the water there and crosses 1/2 below the
/// surface. Here the fraction is taken of the part of the support the wall leaves free:
/// phi_f / (1 - phi_w), with phi_w the same kernel sum over the wall particles. On the shared
/// lattice phi_f + phi_w is the lattice sum, 1, in the water beside the wall, so the corrected
/// fraction is 1 there, 1/2 at a flat surface along the wall and 0 in air; the wall's part is
/// capped at 0.9 (points that deep in a wall are not the gauge's).
pub fn water_level_beside_walls<const D: usize, K: Kernel<D>>(
    p: &ParticleSet<D>,
    kernel: &K,
    gauge: &Gauge<'_>,
) -> Real {
    let fluid = column::<D, K>(p, gauge, false);
    let walls = column::<D, K>(p, gauge, true);
    level_beside_walls_of(kernel, gauge, &fluid, &walls)
}

/// [`water_level_beside_walls`] from the gauge's fluid and wall columns.
pub(crate) fn level_beside_walls_of<const D: usize, K: Kernel<D>>(
    kernel: &K,
    gauge: &Gauge<'_>,
    fluid: &[(Real, Real, Real, Real)],
    walls: &[(Real, Real, Real, Real)],
) -> Real {
    let Some(top) = fluid.last().map(|c| c.0) else { return 0.0 };
    let h_max = fluid.iter().chain(walls).map(|c| c.3).fold(0.0, Real::max);
    scan(gauge, top + K::SUPPORT * h_max, |z| {
        let free = 1.0 - fraction(kernel, walls, h_max, z).min(0.9);
        fraction(kernel, fluid, h_max, z) / free
    })
}

/// The scan of a gauge up its vertical from dp/2 above the floor: the height above the floor
/// where `phi` first falls below 1/2, interpolated between the two points around the crossing
/// (0 where it starts below 1/2). `reach` is the highest fluid particle plus the support:
/// above it the fraction is zero, so the scan ends there.
fn scan(gauge: &Gauge<'_>, reach: Real, phi_at: impl Fn(Real) -> Real) -> Real {
    let step = gauge.step.max(1e-6 * gauge.dp);
    let start = gauge.floor + 0.5 * gauge.dp;
    let (mut z, mut phi) = (start, phi_at(start));
    if phi < 0.5 {
        return 0.0;
    }
    let end = reach + step;
    while z < end {
        let (z1, phi1) = (z + step, phi_at(z + step));
        if phi1 < 0.5 {
            let level = z + step * (phi - 0.5) / (phi - phi1);
            return level - gauge.floor;
        }
        (z, phi) = (z1, phi1);
    }
    end - gauge.floor
}

#[cfg(test)]
mod tests {
    use super::*;
    use sph_core::{NewParticle, Vector};
    use sph_kernels::{CubicSpline, WendlandC2};

    fn push<const D: usize>(p: &mut ParticleSet<D>, x: Vector<D>, dp: Real, kind: ParticleKind) {
        let volume = dp.powi(D as i32);
        p.push(NewParticle {
            position: x,
            velocity: Vector::<D>::zeros(),
            mass: 1000.0 * volume,
            density: 1000.0,
            pressure: 0.0,
            smoothing_length: 1.3 * dp,
            kind,
        });
    }

    /// A lattice of water of depth `depth` over a floor of three wall layers, 2D, 40 dp wide.
    fn still(depth: Real, dp: Real) -> ParticleSet<2> {
        let mut p = ParticleSet::<2>::new();
        let rows = (depth / dp).round() as usize;
        for i in 0..40 {
            let x = (i as Real + 0.5) * dp;
            for j in 0..rows {
                push(&mut p, Vector::<2>::new(x, (j as Real + 0.5) * dp), dp, ParticleKind::Fluid);
            }
            for j in 0..3 {
                push(&mut p, Vector::<2>::new(x, -(j as Real + 0.5) * dp), dp, ParticleKind::Boundary);
            }
        }
        p
    }

    /// Still water reads its depth within dp/10, in 2D and 3D and with either kernel (the
    /// fraction is exactly half the lattice sum at the surface, and the lattice sum is 1 to
    /// 0.1-1%, which moves the crossing by a few hundredths of dp).
    #[test]
    fn still_water_reads_its_depth() {
        let dp = 0.01;
        for depth in [0.2, 0.05, 0.02] {
            let p = still(depth, dp);
            let g = Gauge { at: &[0.2], floor: 0.0, dp, step: dp / 10.0, mirror: None };
            for level in [water_level(&p, &WendlandC2, &g), water_level(&p, &CubicSpline, &g)] {
                eprintln!("depth {depth} m: level {level:.6} m, {:+.4} dp", (level - depth) / dp);
                assert!((level - depth).abs() < 0.1 * dp, "depth {depth}: level {level}");
            }
        }
        let mut p3 = ParticleSet::<3>::new();
        for i in 0..12 {
            for k in 0..12 {
                for j in 0..15 {
                    let x = Vector::<3>::new(
                        (i as Real + 0.5) * dp,
                        (k as Real + 0.5) * dp,
                        (j as Real + 0.5) * dp,
                    );
                    push(&mut p3, x, dp, ParticleKind::Fluid);
                }
            }
        }
        let g = Gauge { at: &[0.06, 0.06], floor: 0.0, dp, step: dp / 10.0, mirror: None };
        let level = water_level(&p3, &WendlandC2, &g);
        eprintln!("3D depth 0.15 m: level {level:.6} m, {:+.4} dp", (level - 0.15) / dp);
        assert!((level - 0.15).abs() < 0.1 * dp, "3D level {level}");
    }

    /// Still water 0.1 m deep whose left edge x = 0 is a symmetry plane, 2D: at 0.5 and 1.5 dp
    /// from the plane a gauge that counts the images reads the depth within dp/10, as in open
    /// water; one that does not reads low at 0.5 dp (half its support is empty). A plane put
    /// at the wrong place (x = -dp) reads low again.
    #[test]
    fn a_gauge_beside_a_symmetry_plane_counts_the_images() {
        let dp = 0.01;
        let p = still(0.1, dp);
        let plane = SymmetryPlane { axis: 0, at: 0.0, domain_above: true };
        for x in [0.5 * dp, 1.5 * dp] {
            let at = [x];
            let g = Gauge { at: &at, floor: 0.0, dp, step: dp / 10.0, mirror: Some(plane) };
            let level = water_level(&p, &WendlandC2, &g);
            assert!((level - 0.1).abs() < 0.1 * dp, "x = {x}: level {level} with the images");
        }
        let at = [0.5 * dp];
        let bare =
            water_level(&p, &WendlandC2, &Gauge { at: &at, floor: 0.0, dp, step: dp / 10.0, mirror: None });
        assert!(bare < 0.1 - 0.1 * dp, "without the images: {bare}");
        let off = SymmetryPlane { at: -dp, ..plane };
        let g = Gauge { at: &at, floor: 0.0, dp, step: dp / 10.0, mirror: Some(off) };
        let level = water_level(&p, &WendlandC2, &g);
        assert!(level < 0.1 - 0.1 * dp, "a plane a spacing off: {level}");
    }

    /// Still water 0.1 m deep against a vertical wall (three layers at x < 0, rising to 0.2 m),
    /// 2D: a gauge 1.5 dp or 0.5 dp from the wall reads the depth within dp/10 with the wall's
    /// part of the support taken out, where the plain fluid fraction reads it 0.2 dp low at
    /// 0.5 dp (the wall cuts the support, so the plain fraction crosses 1/2 below the surface).
    #[test]
    fn a_gauge_beside_a_wall_reads_the_depth_when_the_wall_is_taken_out() {
        let dp = 0.01;
        let (depth, wall_top) = (0.1, 0.2);
        let mut p = ParticleSet::<2>::new();
        for i in -3..30 {
            let x = (i as Real + 0.5) * dp;
            for j in -3..20 {
                let z = (j as Real + 0.5) * dp;
                if i < 0 || j < 0 {
                    if z < wall_top {
                        push(&mut p, Vector::<2>::new(x, z), dp, ParticleKind::Boundary);
                    }
                } else if z < depth {
                    push(&mut p, Vector::<2>::new(x, z), dp, ParticleKind::Fluid);
                }
            }
        }
        for off in [0.5, 1.5] {
            let at = [off * dp];
            let g = Gauge { at: &at, floor: 0.0, dp, step: dp / 10.0, mirror: None };
            let (plain, corrected) =
                (water_level(&p, &WendlandC2, &g), water_level_beside_walls(&p, &WendlandC2, &g));
            eprintln!(
                "{off} dp from the wall: plain {:+.3} dp, corrected {:+.3} dp",
                (plain - depth) / dp,
                (corrected - depth) / dp
            );
            assert!(
                (corrected - depth).abs() < 0.1 * dp,
                "{off} dp off the wall: corrected level {corrected}"
            );
            // At 0.5 dp the wall takes a third of the support and the plain level reads 0.2 dp
            // low; at 1.5 dp (h = 1.3 dp here) it takes a few per cent and both read the depth.
            if off < 1.0 {
                assert!(
                    depth - plain > 0.1 * dp,
                    "{off} dp off the wall: the plain level {plain} is not cut"
                );
            }
        }
        // Away from every wall the two agree.
        let g = Gauge { at: &[0.25], floor: 0.0, dp, step: dp / 10.0, mirror: None };
        let (a, b) = (water_level(&p, &WendlandC2, &g), water_level_beside_walls(&p, &WendlandC2, &g));
        assert!((a - b).abs() < 1e-3 * dp && (a - depth).abs() < 0.1 * dp, "{a} vs {b}");
    }

    /// A jet detached from the column, above the gauge, is not water height; no water reads 0.
    #[test]
    fn a_detached_jet_does_not_count() {
        let dp = 0.01;
        let mut p = still(0.1, dp);
        // A blob 5 dp thick whose bottom is 10 dp above the surface.
        for i in 15..25 {
            for j in 0..5 {
                let x = Vector::<2>::new((i as Real + 0.5) * dp, 0.2 + (j as Real + 0.5) * dp);
                push(&mut p, x, dp, ParticleKind::Fluid);
            }
        }
        let g = Gauge { at: &[0.2], floor: 0.0, dp, step: dp / 10.0, mirror: None };
        let level = water_level(&p, &WendlandC2, &g);
        assert!((level - 0.1).abs() < 0.1 * dp, "the column is 0.1 m deep, read {level}");
        // The highest fluid particle within dp, the old measure, would read 0.25 m.
        let dry = Gauge { at: &[0.9], floor: 0.0, dp, step: dp / 10.0, mirror: None };
        assert_eq!(water_level(&p, &WendlandC2, &dry), 0.0);
        assert_eq!(water_level(&ParticleSet::<2>::new(), &WendlandC2, &g), 0.0);
    }
}
