//! The time-averaged velocity field behind a body, and the current a wave train rides on.

use crate::waves::wave_number;
use sph_core::{ParticleKind, ParticleSet, Real, State};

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
    /// Writes the sums under `prefix` (a checkpoint); the grid itself follows from the case.
    pub fn save_state(&self, prefix: &str, s: &mut State) {
        s.put_reals(format!("{prefix}.sums"), &self.sums.iter().flat_map(|(uw, _)| *uw).collect::<Vec<_>>());
        s.put_counts(
            format!("{prefix}.counts"),
            &self.sums.iter().map(|(_, n)| *n as u64).collect::<Vec<_>>(),
        );
    }

    /// Reads back into this field (made with the same grid) what [`MeanField::save_state`]
    /// wrote.
    pub fn restore_state(&mut self, prefix: &str, s: &State) -> sph_core::Result<()> {
        let key = format!("{prefix}.counts");
        let counts = s.counts(&key)?;
        if counts.len() != self.sums.len() {
            return Err(sph_core::CoreError::State {
                key,
                problem: format!("holds {} cells, this field has {}", counts.len(), self.sums.len()),
            });
        }
        let uw = s.reals_n(&format!("{prefix}.sums"), 2 * counts.len())?;
        for ((cell, c), &n) in self.sums.iter_mut().zip(uw.chunks_exact(2)).zip(counts) {
            *cell = ([c[0], c[1]], n as usize);
        }
        Ok(())
    }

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
