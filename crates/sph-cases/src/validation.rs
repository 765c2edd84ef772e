//! Validation metrics: comparisons of a run with exact or published results.

use sph_core::{ParticleKind, ParticleSet, Real};

/// Linear interpolation of the series `(x, y)` (sorted by x) at `x`; `None` outside its range.
pub fn interpolate(series: &[(Real, Real)], x: Real) -> Option<Real> {
    let k = series.partition_point(|p| p.0 < x);
    if k == 0 {
        return (series.first()?.0 == x).then(|| series[0].1);
    }
    let (a, b) = (series[k - 1], *series.get(k)?);
    let w = (x - a.0) / (b.0 - a.0);
    Some(a.1 + w * (b.1 - a.1))
}

/// Error of a dam-break front against Martin & Moyce (1952).
#[derive(Debug, Clone, PartialEq)]
pub struct FrontError {
    /// Mean of |Z_sim - Z_ref| / Z_ref over the reference points in the T range.
    pub mean_relative: Real,
    /// Largest relative error there.
    pub max_relative: Real,
    /// Reference points compared.
    pub points: usize,
    /// Least-squares front speed dZ/dT of the simulation over the later half of the T range
    /// (the surge phase, after the column has started to collapse).
    pub speed_simulated: Real,
    /// The same fit to the reference points.
    pub speed_reference: Real,
    /// The simulated front in dimensionless form (T, Z).
    pub simulated: Vec<(Real, Real)>,
}

/// Least-squares slope of the points with x in [lo, hi]; NaN with fewer than two.
pub fn slope(points: &[(Real, Real)], lo: Real, hi: Real) -> Real {
    let sel: Vec<(Real, Real)> = points.iter().copied().filter(|p| p.0 >= lo && p.0 <= hi).collect();
    if sel.len() < 2 {
        return Real::NAN;
    }
    let n = sel.len() as Real;
    let (mx, my) = (sel.iter().map(|p| p.0).sum::<Real>() / n, sel.iter().map(|p| p.1).sum::<Real>() / n);
    let sxy: Real = sel.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: Real = sel.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

/// Compares the front `series` of (t in s, front distance from the wall in m) with the
/// reference (T, Z), T = t sqrt(2 g / a), Z = x / a, over `t_range` of T.
pub fn dam_break_front_error(
    series: &[(Real, Real)],
    a: Real,
    g: Real,
    reference: &[(Real, Real)],
    t_range: (Real, Real),
) -> FrontError {
    let scale = (2.0 * g / a).sqrt();
    let simulated: Vec<(Real, Real)> = series.iter().map(|&(t, x)| (t * scale, x / a)).collect();
    let mut sum = 0.0;
    let mut max: Real = 0.0;
    let mut points = 0;
    for &(t_ref, z_ref) in reference.iter().filter(|p| p.0 >= t_range.0 && p.0 <= t_range.1) {
        if let Some(z) = interpolate(&simulated, t_ref) {
            let e = (z - z_ref).abs() / z_ref;
            sum += e;
            max = max.max(e);
            points += 1;
        }
    }
    let mean_relative = if points > 0 { sum / points as Real } else { Real::NAN };
    let mid = 0.5 * (t_range.0 + t_range.1);
    FrontError {
        mean_relative,
        max_relative: max,
        points,
        speed_simulated: slope(&simulated, mid, t_range.1),
        speed_reference: slope(reference, mid, t_range.1),
        simulated,
    }
}

/// Distance of the leading edge of the fluid from the wall at `wall_x` along x, m: the
/// largest fluid x plus dp/2 (the half cell each particle represents).
pub fn front_position<const D: usize>(p: &ParticleSet<D>, wall_x: Real, dp: Real) -> Real {
    let x_max = p
        .positions()
        .iter()
        .zip(p.kinds())
        .filter(|(_, &k)| k == ParticleKind::Fluid)
        .map(|(x, _)| x[0])
        .fold(Real::NEG_INFINITY, Real::max);
    x_max + 0.5 * dp - wall_x
}

/// Water height above `floor` (m) at horizontal position `at` (D - 1 components): the top of
/// the highest fluid particle within dp horizontally, plus dp/2; 0 where there is no fluid.
pub fn water_height<const D: usize>(p: &ParticleSet<D>, at: &[Real], floor: Real, dp: Real) -> Real {
    let mut top = Real::NEG_INFINITY;
    for (x, &k) in p.positions().iter().zip(p.kinds()) {
        if k != ParticleKind::Fluid {
            continue;
        }
        let d2: Real = (0..D - 1).map(|c| (x[c] - at[c]).powi(2)).sum();
        if d2 <= dp * dp {
            top = top.max(x[D - 1]);
        }
    }
    if top.is_finite() {
        (top + 0.5 * dp - floor).max(0.0)
    } else {
        0.0
    }
}

/// Mean pressure in one horizontal layer of a tank at rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PressureBin {
    /// Height of the bin centre, m.
    pub z: Real,
    /// Mean particle pressure in the bin, Pa.
    pub p_mean: Real,
    /// rho0 g (H - z), Pa.
    pub p_exact: Real,
    /// Particles in the bin.
    pub count: usize,
}

/// Mean fluid pressure in horizontal bins of thickness `dz` from `floor` up to `surface`
/// (m), against the hydrostatic pressure rho0 g (surface - z).
pub fn hydrostatic_profile<const D: usize>(
    p: &ParticleSet<D>,
    rho0: Real,
    g: Real,
    floor: Real,
    surface: Real,
    dz: Real,
) -> Vec<PressureBin> {
    let n = ((surface - floor) / dz).ceil().max(0.0) as usize;
    let mut sum = vec![0.0; n];
    let mut count = vec![0usize; n];
    for ((x, &k), &pr) in p.positions().iter().zip(p.kinds()).zip(p.pressures()) {
        if k != ParticleKind::Fluid {
            continue;
        }
        let b = ((x[D - 1] - floor) / dz).floor();
        if b >= 0.0 && (b as usize) < n {
            sum[b as usize] += pr;
            count[b as usize] += 1;
        }
    }
    (0..n)
        .filter(|&b| count[b] > 0)
        .map(|b| {
            let z = floor + (b as Real + 0.5) * dz;
            PressureBin {
                z,
                p_mean: sum[b] / count[b] as Real,
                p_exact: rho0 * g * (surface - z),
                count: count[b],
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slope_of_a_line() {
        let pts: Vec<(Real, Real)> = (0..10).map(|k| (k as Real, 3.0 * k as Real - 1.0)).collect();
        assert!((slope(&pts, 2.0, 8.0) - 3.0).abs() < 1e-12);
        assert!(slope(&pts, 2.0, 2.5).is_nan());
    }

    #[test]
    fn interpolation() {
        let s = [(0.0, 0.0), (1.0, 2.0), (3.0, 4.0)];
        assert_eq!(interpolate(&s, 0.5), Some(1.0));
        assert_eq!(interpolate(&s, 2.0), Some(3.0));
        assert_eq!(interpolate(&s, 0.0), Some(0.0));
        assert_eq!(interpolate(&s, 3.0), Some(4.0));
        assert_eq!(interpolate(&s, -1.0), None);
        assert_eq!(interpolate(&s, 3.5), None);
    }

    #[test]
    fn front_error_of_the_reference_itself_is_zero() {
        let (a, g): (Real, Real) = (0.05715, 9.81);
        let reference = [(0.5, 1.2), (1.0, 1.4), (2.0, 2.4), (3.0, 3.8)];
        let scale = (2.0 * g / a).sqrt();
        let series: Vec<(Real, Real)> = reference.iter().map(|&(t, z)| (t / scale, z * a)).collect();
        let e = dam_break_front_error(&series, a, g, &reference, (0.5, 3.0));
        assert_eq!(e.points, 4);
        assert!(e.mean_relative < 1e-12);
        // A front 10% ahead everywhere gives 10%.
        let ahead: Vec<(Real, Real)> = series.iter().map(|&(t, x)| (t, 1.1 * x)).collect();
        let e = dam_break_front_error(&ahead, a, g, &reference, (0.5, 3.0));
        assert!((e.mean_relative - 0.1).abs() < 1e-12);
    }
}
