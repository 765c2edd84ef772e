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

use sph_core::{ParticleKind, ParticleSet, Real};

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
    let n = pts.len() as Real;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (mx, my) = (sx / n.max(1.0), sy / n.max(1.0));
    let (sxy, sxx) =
        pts.iter().fold((0.0, 0.0), |a, p| (a.0 + (p.0 - mx) * (p.1 - my), a.1 + (p.0 - mx).powi(2)));
    let slope = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    let mean_level = (my - slope * mx, slope);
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

/// Area of the closed polygon `outline`, m^2 (shoelace; either orientation).
pub fn polygon_area(outline: &[sph_core::Vector<2>]) -> Real {
    let n = outline.len();
    (0..n)
        .map(|i| {
            let (a, b) = (outline[i], outline[(i + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<Real>()
        .abs()
        * 0.5
}

/// A time-averaged velocity field in the x-(vertical) plane, on square cells.
#[derive(Debug, Clone)]
pub struct MeanField {
    origin: [Real; 2],
    cell: Real,
    n: [usize; 2],
    /// Per cell: summed (u, w) and the number of particle samples.
    sums: Vec<([Real; 2], usize)>,
}

impl MeanField {
    /// An empty field over the box [min, max] (x and the vertical coordinate, m), cells of
    /// side `cell` (m).
    pub fn new(min: [Real; 2], max: [Real; 2], cell: Real) -> Self {
        let n = [
            ((max[0] - min[0]) / cell).ceil().max(1.0) as usize,
            ((max[1] - min[1]) / cell).ceil().max(1.0) as usize,
        ];
        Self { origin: min, cell, n, sums: vec![([0.0; 2], 0); n[0] * n[1]] }
    }

    /// Adds the velocities of the fluid particles of one snapshot.
    pub fn add<const D: usize>(&mut self, p: &ParticleSet<D>) {
        for i in 0..p.len() {
            if p.kinds()[i] != ParticleKind::Fluid {
                continue;
            }
            let (x, v) = (p.positions()[i], p.velocities()[i]);
            let c = [(x[0] - self.origin[0]) / self.cell, (x[D - 1] - self.origin[1]) / self.cell];
            if c[0] < 0.0 || c[1] < 0.0 || c[0] >= self.n[0] as Real || c[1] >= self.n[1] as Real {
                continue;
            }
            let k = c[1] as usize * self.n[0] + c[0] as usize;
            self.sums[k].0[0] += v[0];
            self.sums[k].0[1] += v[D - 1];
            self.sums[k].1 += 1;
        }
    }

    /// The mean horizontal velocity in each row of cells over the columns whose centres lie
    /// in [`x0`, `x1`] (m): (vertical coordinate of the row's centre, u, particle samples),
    /// from the bed up, rows without a sample left out. Each particle sample weighs the same,
    /// so a row that the free surface cuts weighs what it holds.
    pub fn layers(&self, x0: Real, x1: Real) -> Vec<(Real, Real, Real)> {
        let columns: Vec<usize> = (0..self.n[0])
            .filter(|&i| (x0..=x1).contains(&(self.origin[0] + (i as Real + 0.5) * self.cell)))
            .collect();
        (0..self.n[1])
            .filter_map(|j| {
                let (u, count) = columns.iter().fold((0.0, 0usize), |(u, n), &i| {
                    let (v, c) = self.sums[j * self.n[0] + i];
                    (u + v[0], n + c)
                });
                (count > 0).then(|| {
                    (self.origin[1] + (j as Real + 0.5) * self.cell, u / count as Real, count as Real)
                })
            })
            .collect()
    }

    fn cell_mean(&self, i: isize, j: isize) -> Option<[Real; 2]> {
        if i < 0 || j < 0 || i as usize >= self.n[0] || j as usize >= self.n[1] {
            return None;
        }
        let (v, count) = self.sums[j as usize * self.n[0] + i as usize];
        (count > 0).then(|| [v[0] / count as Real, v[1] / count as Real])
    }

    /// The mean velocity at `x`, bilinear between cell centres; `None` where a cell around it
    /// saw no fluid.
    pub fn velocity(&self, x: [Real; 2]) -> Option<[Real; 2]> {
        let f = [(x[0] - self.origin[0]) / self.cell - 0.5, (x[1] - self.origin[1]) / self.cell - 0.5];
        let (i, j) = (f[0].floor() as isize, f[1].floor() as isize);
        let (a, b) = (f[0] - i as Real, f[1] - j as Real);
        let (v00, v10, v01, v11) = (
            self.cell_mean(i, j)?,
            self.cell_mean(i + 1, j)?,
            self.cell_mean(i, j + 1)?,
            self.cell_mean(i + 1, j + 1)?,
        );
        let mix = |k: usize| {
            (1.0 - a) * (1.0 - b) * v00[k] + a * (1.0 - b) * v10[k] + (1.0 - a) * b * v01[k] + a * b * v11[k]
        };
        Some([mix(0), mix(1)])
    }

    /// The streamline through `seed`: midpoint (RK2) steps of arc length `step` (m) along the
    /// mean field, until it leaves the fluid or after `max_steps`.
    pub fn streamline(&self, seed: [Real; 2], step: Real, max_steps: usize) -> Vec<(Real, Real)> {
        let unit = |v: [Real; 2]| {
            let s = (v[0] * v[0] + v[1] * v[1]).sqrt();
            (s > 1e-12).then(|| [v[0] / s, v[1] / s])
        };
        let mut x = seed;
        let mut line = vec![(x[0], x[1])];
        for _ in 0..max_steps {
            let Some(d1) = self.velocity(x).and_then(unit) else { break };
            let mid = [x[0] + 0.5 * step * d1[0], x[1] + 0.5 * step * d1[1]];
            let Some(d2) = self.velocity(mid).and_then(unit) else { break };
            x = [x[0] + step * d2[0], x[1] + step * d2[1]];
            line.push((x[0], x[1]));
        }
        line
    }
}

/// Trajectories of chosen fluid particles: (t, x, vertical coordinate) per sample, m and s.
#[derive(Debug, Clone, Default)]
pub struct Paths {
    ids: Vec<sph_core::ParticleId>,
    /// One trajectory per start position, in their order.
    pub points: Vec<Vec<(Real, Real, Real)>>,
}

impl Paths {
    /// Follows, for each start position (x, vertical), the fluid particle nearest to it.
    pub fn choose<const D: usize>(p: &ParticleSet<D>, starts: &[[Real; 2]]) -> Self {
        let mut ids = Vec::new();
        for s in starts {
            let nearest = (0..p.len()).filter(|&i| p.kinds()[i] == ParticleKind::Fluid).min_by(|&a, &b| {
                let d = |i: usize| {
                    (p.positions()[i][0] - s[0]).powi(2) + (p.positions()[i][D - 1] - s[1]).powi(2)
                };
                d(a).total_cmp(&d(b))
            });
            if let Some(i) = nearest {
                ids.push(p.ids()[i]);
            }
        }
        let points = vec![Vec::new(); ids.len()];
        Self { ids, points }
    }

    /// Records where the followed particles are at time `t` (while they are fluid).
    pub fn record<const D: usize>(&mut self, p: &ParticleSet<D>, t: Real) {
        for (id, path) in self.ids.iter().zip(&mut self.points) {
            if let Some(i) = p.index_of(*id).filter(|&i| p.kinds()[i] == ParticleKind::Fluid) {
                path.push((t, p.positions()[i][0], p.positions()[i][D - 1]));
            }
        }
    }
}

/// How many of `layers` (from the bed up, as [`MeanField::layers`] gives them) hold fluid
/// throughout: those up to the first above mid-depth whose samples fall under 98% of the
/// median layer's, which the free surface cuts. Above it the mean sees fluid only where the
/// surface is high, under the crests, where a steady wave's own motion slows the stream, so
/// those layers would bias the current the waves ride on low. The 2% margin takes the
/// sampling noise and the weak compressibility's stratification (the density, and so the
/// particle count per layer, changes by about 1% over the depth at c0 = 10 sqrt(g d)).
pub fn full_layers(layers: &[(Real, Real, Real)]) -> usize {
    let mut counts: Vec<Real> = layers.iter().map(|l| l.2).collect();
    counts.sort_by(Real::total_cmp);
    let Some(&median) = counts.get(counts.len() / 2) else { return 0 };
    (layers.len() / 2..layers.len()).find(|&j| layers[j].2 < 0.98 * median).unwrap_or(layers.len())
}

/// The current that a wave of wave number `k` (1/m) rides on in a stream whose speed varies
/// with depth: U_e(k) = 2k int u(z) exp(2k z) dz over the depth below the surface (Stewart &
/// Joy 1974, weak shear, deep water), from `layers` (vertical coordinate, u, weight) as
/// [`MeanField::layers`] gives them. The weights stand for the fluid each layer holds and the
/// sum is normalised by the summed weights, so the integral ends at the top layer given: pass
/// the layers under the troughs ([`full_layers`]), and the band between the top one and the
/// surface counts as if it moved with the layers below (a small error where, as here, the
/// current hardly changes over the top layers). NaN without layers.
pub fn effective_current(layers: &[(Real, Real, Real)], k: Real) -> Real {
    let top = layers.iter().map(|l| l.0).fold(Real::NEG_INFINITY, Real::max);
    let (sum_u, sum_w) = layers.iter().fold((0.0, 0.0), |(su, sw), &(z, u, w)| {
        let weight = w * (2.0 * k * (z - top)).exp();
        (su + weight * u, sw + weight)
    });
    sum_u / sum_w
}

/// The wave that stands still in the stream of `layers` (see [`effective_current`]):
/// its phase speed equals the current it feels, U_e(k)^2 = (g / k) (1 + (k a)^2), with Stokes'
/// (1847) deep-water phase speed to third order in the amplitude `amplitude` (m; 0 for
/// linear theory). Steeper waves run faster and so stand still at a shorter length. Returns
/// (k in 1/m, U_e(k) in m/s); NaN without layers or if the fixed-point iteration (which
/// contracts at a rate of about 2 (k a)^2) does not converge.
pub fn stationary_wave(layers: &[(Real, Real, Real)], g: Real, amplitude: Real) -> (Real, Real) {
    let top = layers.iter().max_by(|a, b| a.0.total_cmp(&b.0)).map_or(Real::NAN, |l| l.1);
    let mut k = wave_number(top, g);
    for _ in 0..200 {
        let u = effective_current(layers, k);
        let next = wave_number(u, g) * (1.0 + (k * amplitude).powi(2));
        if !next.is_finite() {
            break;
        }
        if (next - k).abs() <= 1e-13 * k {
            return (next, effective_current(layers, next));
        }
        k = next;
    }
    (Real::NAN, Real::NAN)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sine_train_has_its_wavelength_crests_and_heights() {
        let (lambda, a) = (0.41, 0.01);
        let eta: Vec<(Real, Real)> = (0..2000)
            .map(|i| {
                let x = i as Real * 0.002;
                (x, -a * (2.0 * std::f64::consts::PI * (x - 0.1) / lambda).sin())
            })
            .collect();
        let w = analyse_waves(&eta, 0.15, 0.01, 0.05);
        assert!((w.wavelength / lambda - 1.0).abs() < 1e-3, "{}", w.wavelength);
        assert!(w.crests.iter().all(|c| (c.1 - a).abs() < 5e-4), "{:?}", w.crests);
        assert!(w.troughs.iter().all(|t| (t.1 + a).abs() < 5e-4), "{:?}", w.troughs);
        assert!(w.heights.iter().all(|h| (h - 2.0 * a).abs() < 5e-4), "{:?}", w.heights);
        assert!(w.heights.len() >= 8);
        // A sinking mean level and particle-scale ripples change nothing.
        let noisy: Vec<(Real, Real)> = eta
            .iter()
            .enumerate()
            .map(|(i, &(x, e))| (x, e - 0.003 * x + if i % 2 == 0 { 0.001 } else { -0.001 }))
            .collect();
        let v = analyse_waves(&noisy, 0.15, 0.01, 0.05);
        assert!((v.wavelength / lambda - 1.0).abs() < 5e-3, "{}", v.wavelength);
        assert!((v.mean_level.1 + 0.003).abs() < 1e-4, "{:?}", v.mean_level);
        assert!(v.heights.iter().all(|h| (h - 2.0 * a).abs() < 1e-3), "{:?}", v.heights);
        let mut field = MeanField::new([0.0, 0.0], [1.0, 1.0], 0.1);
        let mut uniform = ParticleSet::<2>::new();
        for i in 0..20 {
            for j in 0..20 {
                uniform.push(sph_core::NewParticle {
                    position: sph_core::Vector::<2>::new((i as Real + 0.5) * 0.05, (j as Real + 0.5) * 0.05),
                    velocity: sph_core::Vector::<2>::new(1.0, 0.5),
                    mass: 1.0,
                    density: 1000.0,
                    pressure: 0.0,
                    smoothing_length: 0.05,
                    kind: ParticleKind::Fluid,
                });
            }
        }
        field.add(&uniform);
        // Ten rows of cells, each with 2 x 2 particles per cell; columns 0.2-0.6 hold four.
        let rows = field.layers(0.2, 0.6);
        assert_eq!(rows.len(), 10);
        assert!(rows.iter().enumerate().all(|(j, &(z, u, n))| {
            (z - (j as Real + 0.5) * 0.1).abs() < 1e-12 && (u - 1.0).abs() < 1e-12 && n == 16.0
        }));
        // A uniform stream: straight streamlines along (1, 0.5), ending where the fluid ends.
        let line = field.streamline([0.1, 0.1], 0.02, 1000);
        assert!(line.len() > 20 && line.len() < 1000);
        assert!(line.iter().all(|p| ((p.1 - 0.1) - 0.5 * (p.0 - 0.1)).abs() < 1e-9));
        let mut paths = Paths::choose(&uniform, &[[0.51, 0.49]]);
        paths.record(&uniform, 0.0);
        let (t, x, z) = paths.points[0][0];
        assert!(
            paths.points[0].len() == 1 && t == 0.0 && (x - 0.525).abs() < 1e-12 && (z - 0.475).abs() < 1e-12
        );
        let square = [
            sph_core::Vector::<2>::new(0.0, 0.0),
            sph_core::Vector::<2>::new(2.0, 0.0),
            sph_core::Vector::<2>::new(2.0, 1.0),
            sph_core::Vector::<2>::new(0.0, 1.0),
        ];
        assert!((polygon_area(&square) - 2.0).abs() < 1e-12);
    }

    /// u(z) = U0 + s exp(q (z - z_top)) over a depth D under z_top: U_e = U0 + s 2k / (2k + q)
    /// in deep water, and with the bed's cut-off (1 - exp(-(2k + q) D)) / (1 - exp(-2k D)).
    #[test]
    fn the_effective_current_weighs_the_stream_near_the_surface() {
        let (u0, s, q, dz, top) = (0.8, 0.05, 20.0, 1e-4, 0.436);
        let layers: Vec<(Real, Real, Real)> = (0..4360)
            .map(|j| {
                let z = (j as Real + 0.5) * dz;
                (z, u0 + s * (q * (z - top)).exp(), 1.0)
            })
            .collect();
        for k in [5.0, 15.3, 40.0] {
            let cut = (1.0 - (-(2.0 * k + q) * top).exp()) / (1.0 - (-2.0 * k * top).exp());
            let exact = u0 + s * 2.0 * k / (2.0 * k + q) * cut;
            let got = effective_current(&layers, k);
            assert!((got - exact).abs() < 2e-5, "k = {k}: {got} vs {exact}");
        }
        // A uniform stream: the linear wave, and Stokes' shorter steep wave, stand still.
        let uniform: Vec<_> = layers.iter().map(|&(z, _, w)| (z, 0.8, w)).collect();
        let (k, u) = stationary_wave(&uniform, 9.81, 0.0);
        assert!((k - wave_number(0.8, 9.81)).abs() < 1e-9 && (u - 0.8).abs() < 1e-12);
        let a = 0.011;
        let (ks, _) = stationary_wave(&uniform, 9.81, a);
        assert!((0.8 * 0.8 - 9.81 / ks * (1.0 + (ks * a).powi(2))).abs() < 1e-12, "{ks}");
        assert!(ks > k * 1.02 && ks < k * 1.04, "{ks} vs {k}");
        // The sheared stream stands its wave where its phase speed is the current it feels.
        let (k2, u2) = stationary_wave(&layers, 9.81, 0.0);
        assert!((u2 - (u0 + s * 2.0 * k2 / (2.0 * k2 + q))).abs() < 2e-5, "deep water at k = {k2}");
        assert!((k2 - 9.81 / (u2 * u2)).abs() < 1e-9 * k2);
        // A layer weighs what it holds: one that holds nothing changes nothing.
        let mut with_empty = uniform.clone();
        with_empty.push((0.5, 3.0, 0.0));
        assert!((effective_current(&with_empty, 15.0) - 0.8).abs() < 1e-12);
        assert!(effective_current(&[], 15.0).is_nan());
        assert!(stationary_wave(&[], 9.81, 0.0).0.is_nan());
        // k = k0 (1 + (k a)^2) has no root for k0 a > 1/2: no steady wave, NaN.
        assert!(stationary_wave(&uniform, 9.81, 1.0).0.is_nan());
        // The layers the surface cuts (fewer samples) are not full; those under them are.
        let mut cut = uniform.clone();
        cut.truncate(100);
        cut.extend([(0.01, 0.8, 0.5), (0.0101, 0.6, 0.1)]);
        assert_eq!(full_layers(&cut), 100);
        assert_eq!(full_layers(&uniform), uniform.len());
        assert_eq!(full_layers(&[]), 0);
    }

    #[test]
    fn the_foil_amplitude_tends_to_the_point_vortex_for_a_short_chord() {
        let (g, u, h, gamma) = (9.81, 0.8, 0.261, 0.05);
        let point = point_vortex_amplitude(gamma, u, g, h);
        let tiny = thin_airfoil_amplitude(gamma, u, g, 1e-4, 0.0873, h);
        assert!((tiny / point - 1.0).abs() < 1e-4, "{tiny} vs {point}");
        // Duncan's chord (k0 c = 3.1) spreads the load and lowers the amplitude.
        let duncan = thin_airfoil_amplitude(gamma, u, g, 0.203, 0.0873, h);
        assert!(duncan < point && duncan > 0.3 * point, "{duncan} vs {point}");
        assert!((wave_number(u, g) - 15.328).abs() < 1e-3);
    }
}
