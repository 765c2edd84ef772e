//! Measures of a steady wave train behind a submerged body (Duncan's hydrofoil): the
//! free-surface elevation eta(x), its zero crossings, crests and troughs, and the
//! linear-theory amplitude that the body's lift implies.
//!
//! Linear theory (deep water, steady waves of phase speed U): k0 = g / U^2 and
//! lambda = 2 pi / k0. A point vortex of circulation Gamma at depth h makes waves of amplitude
//! A = (2 Gamma / U) exp(-k0 h) behind it. A foil spreads its circulation over the chord; with
//! the thin-airfoil load gamma(x) = (Gamma / pi) (1 + cos theta) dtheta, x = c (1 - cos theta) / 2
//! from the leading edge, each element at its own depth and position adds a wave of its own
//! phase, and A = (2 / U) |int gamma(x) exp(-k0 h(x)) exp(i k0 x) dx|, which is below the
//! point-vortex value when k0 c is not small (about 3 for Duncan's foil).

use crate::fit::fit_line;
use sph_core::{ParticleKind, ParticleSet, Real, State};

/// Free-surface elevation above `level` in bins of width `bin` of x between `x0` and `x1` (m):
/// the highest fluid particle centre (last coordinate) in the bin plus dp/2, minus the level.
/// `None` for an empty bin.
pub fn surface_elevation<const D: usize>(
    p: &ParticleSet<D>,
    x0: Real,
    x1: Real,
    bin: Real,
    level: Real,
    dp: Real,
) -> Vec<(Real, Option<Real>)> {
    let n = ((x1 - x0) / bin).floor().max(0.0) as usize;
    let mut top = vec![Real::NEG_INFINITY; n];
    for (x, &k) in p.positions().iter().zip(p.kinds()) {
        if k != ParticleKind::Fluid || x[0] < x0 {
            continue;
        }
        let b = ((x[0] - x0) / bin) as usize;
        if b < n {
            top[b] = top[b].max(x[D - 1]);
        }
    }
    top.iter()
        .enumerate()
        .map(|(b, &t)| (x0 + (b as Real + 0.5) * bin, t.is_finite().then_some(t + 0.5 * dp - level)))
        .collect()
}

/// The averaged elevation of many snapshots, bin by bin (bins empty in any snapshot are left out).
#[derive(Debug, Clone, Default)]
pub struct ElevationMean {
    sums: Vec<(Real, Real, usize)>,
    snapshots: usize,
}

impl ElevationMean {
    /// Adds one snapshot (the same bins every time).
    pub fn add(&mut self, eta: &[(Real, Option<Real>)]) {
        if self.sums.is_empty() {
            self.sums = eta.iter().map(|(x, _)| (*x, 0.0, 0)).collect();
        }
        for (s, (_, e)) in self.sums.iter_mut().zip(eta) {
            if let Some(e) = e {
                s.1 += e;
                s.2 += 1;
            }
        }
        self.snapshots += 1;
    }

    /// The mean elevation (x, eta) over the bins filled in every snapshot.
    pub fn mean(&self) -> Vec<(Real, Real)> {
        self.sums
            .iter()
            .filter(|s| s.2 == self.snapshots && s.2 > 0)
            .map(|s| (s.0, s.1 / s.2 as Real))
            .collect()
    }

    /// Snapshots added.
    pub fn snapshots(&self) -> usize {
        self.snapshots
    }

    /// Writes the sums under `prefix` (a checkpoint).
    pub fn save_state(&self, prefix: &str, s: &mut State) {
        let flat: Vec<Real> = self.sums.iter().flat_map(|&(x, e, _)| [x, e]).collect();
        s.put_reals(format!("{prefix}.sums"), &flat);
        s.put_counts(format!("{prefix}.counts"), &self.sums.iter().map(|t| t.2 as u64).collect::<Vec<_>>());
        s.put_count(format!("{prefix}.snapshots"), self.snapshots as u64);
    }

    /// Reads back what [`ElevationMean::save_state`] wrote.
    pub fn restore_state(prefix: &str, s: &State) -> sph_core::Result<Self> {
        let counts = s.counts(&format!("{prefix}.counts"))?;
        let flat = s.reals_n(&format!("{prefix}.sums"), 2 * counts.len())?;
        let sums = flat.chunks_exact(2).zip(counts).map(|(xe, &n)| (xe[0], xe[1], n as usize)).collect();
        Ok(Self { sums, snapshots: s.index(&format!("{prefix}.snapshots"))? })
    }
}

/// The waves of a profile eta(x) downstream of a point.
#[derive(Debug, Clone, PartialEq)]
pub struct WaveTrain {
    /// The mean level the waves oscillate about (a straight line a + b x fitted to the
    /// profile behind the body, m): the free surface of a flowing SPH tank sinks a little along
    /// it (docs/validation.md), and the zero crossings are taken about this line.
    pub mean_level: (Real, Real),
    /// Positions where the smoothed, detrended profile changes sign, m.
    pub zero_crossings: Vec<Real>,
    /// Crests (x, eta - mean level) and troughs between successive zero crossings, m.
    pub crests: Vec<(Real, Real)>,
    /// See `crests`.
    pub troughs: Vec<(Real, Real)>,
    /// Wavelength from the zero crossings: twice their mean spacing, m (NaN with fewer than 3).
    pub wavelength: Real,
    /// Crest-to-trough heights of the waves in order: each trough with the crest after it, m.
    pub heights: Vec<Real>,
}

/// Finds the wave train of `eta` (x increasing, evenly spaced) downstream of `from_x`.
///
/// The profile is smoothed by a running mean over `smooth` (m) to remove particle-scale
/// noise. A straight mean level is fitted by least squares and subtracted. Zero crossings
/// closer together than `min_half_wave` (m) are merged, since ripples are not waves. Crests
/// and troughs are the extrema between successive crossings.
pub fn analyse_waves(eta: &[(Real, Real)], from_x: Real, smooth: Real, min_half_wave: Real) -> WaveTrain {
    let raw: Vec<(Real, Real)> = eta.iter().copied().filter(|p| p.0 >= from_x).collect();
    let pts: Vec<(Real, Real)> = raw
        .iter()
        .map(|&(x, _)| {
            let w: Vec<Real> = raw.iter().filter(|q| (q.0 - x).abs() <= 0.5 * smooth).map(|q| q.1).collect();
            (x, w.iter().sum::<Real>() / w.len().max(1) as Real)
        })
        .collect();
    let mean_level = match fit_line(&pts) {
        (a, b) if a.is_finite() && b.is_finite() => (a, b),
        // One point (or none): a flat level through their mean.
        _ => (pts.iter().map(|p| p.1).sum::<Real>() / pts.len().max(1) as Real, 0.0),
    };
    let pts: Vec<(Real, Real)> = pts.iter().map(|&(x, e)| (x, e - mean_level.0 - mean_level.1 * x)).collect();
    let mut zero_crossings: Vec<Real> = Vec::new();
    for w in pts.windows(2) {
        let ((xa, ea), (xb, eb)) = (w[0], w[1]);
        if (ea < 0.0) != (eb < 0.0) {
            let x = xa + (xb - xa) * ea / (ea - eb);
            match zero_crossings.last() {
                // A ripple: drop the pair of crossings it made.
                Some(&last) if x - last < min_half_wave => {
                    zero_crossings.pop();
                }
                _ => zero_crossings.push(x),
            }
        }
    }
    let (mut crests, mut troughs) = (Vec::new(), Vec::new());
    for w in zero_crossings.windows(2) {
        let seg = pts.iter().filter(|p| p.0 > w[0] && p.0 < w[1]);
        let Some(peak) = seg.max_by(|a, b| a.1.abs().total_cmp(&b.1.abs())) else { continue };
        if peak.1 > 0.0 {
            crests.push(*peak);
        } else {
            troughs.push(*peak);
        }
    }
    let wavelength = if zero_crossings.len() >= 3 {
        let n = zero_crossings.len() - 1;
        2.0 * (zero_crossings[n] - zero_crossings[0]) / n as Real
    } else {
        Real::NAN
    };
    let heights =
        troughs.iter().filter_map(|t| crests.iter().find(|c| c.0 > t.0).map(|c| c.1 - t.1)).collect();
    WaveTrain { mean_level, zero_crossings, crests, troughs, wavelength, heights }
}

/// Linear deep-water wave number of steady waves at speed `u` (m/s), 1/m.
pub fn wave_number(u: Real, g: Real) -> Real {
    g / (u * u)
}

/// Amplitude behind a point vortex of circulation `gamma` (m^2/s) at depth `depth` (m) in a
/// stream `u`: (2 Gamma / U) exp(-k0 h), m.
pub fn point_vortex_amplitude(gamma: Real, u: Real, g: Real, depth: Real) -> Real {
    2.0 * gamma / u * (-wave_number(u, g) * depth).exp()
}

/// Amplitude behind a foil of chord `chord` at angle `alpha` (rad, leading edge up and
/// upstream) whose mid-chord is `depth` below the surface, carrying `gamma` with the
/// thin-airfoil load (see the module docs), m.
pub fn thin_airfoil_amplitude(gamma: Real, u: Real, g: Real, chord: Real, alpha: Real, depth: Real) -> Real {
    let k0 = wave_number(u, g);
    let n = 2000;
    let (mut re, mut im) = (0.0, 0.0);
    for i in 0..n {
        let theta = (i as Real + 0.5) * std::f64::consts::PI / n as Real;
        let dtheta = std::f64::consts::PI / n as Real;
        // Chord position from the leading edge, then the world offset from mid-chord.
        let s = 0.5 * chord * (1.0 - theta.cos()) - 0.5 * chord;
        let (x, h) = (s * alpha.cos(), depth + s * alpha.sin());
        let w = gamma / std::f64::consts::PI * (1.0 + theta.cos()) * dtheta * (-k0 * h).exp();
        re += w * (k0 * x).cos();
        im += w * (k0 * x).sin();
    }
    2.0 / u * (re * re + im * im).sqrt()
}
