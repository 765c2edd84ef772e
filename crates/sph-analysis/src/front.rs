//! The front of a dam break against Martin & Moyce (1952).

use crate::fit::{interpolate, slope};
use sph_core::{ParticleKind, ParticleSet, Real};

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
    let fluid = || (0..p.len()).filter(|&i| p.kinds()[i] == ParticleKind::Fluid);
    let (x, hs) = (p.positions(), p.smoothing_lengths());
    let Some(lead) = fluid().max_by(|&a, &b| x[a][0].total_cmp(&x[b][0])) else {
        return Real::NEG_INFINITY;
    };
    // The leading particle's half spacing: dp/2 at uniform resolution; with refinement its
    // spacing is dp times its h over the coarsest fluid h.
    let h_max = fluid().map(|i| hs[i]).fold(0.0, Real::max);
    x[lead][0] + 0.5 * dp * (hs[lead] / h_max) - wall_x
}

#[cfg(test)]
mod tests {
    use super::*;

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
