//! Trajectories of chosen fluid particles.

use sph_core::{ParticleKind, ParticleSet, Real, State};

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

    /// Writes the followed ids and their trajectories under `prefix` (a checkpoint).
    pub fn save_state(&self, prefix: &str, s: &mut State) {
        s.put_counts(format!("{prefix}.ids"), &self.ids.iter().map(|i| i.0).collect::<Vec<_>>());
        s.put_counts(
            format!("{prefix}.lengths"),
            &self.points.iter().map(|p| p.len() as u64).collect::<Vec<_>>(),
        );
        let flat: Vec<Real> = self.points.iter().flatten().flat_map(|&(t, x, z)| [t, x, z]).collect();
        s.put_reals(format!("{prefix}.points"), &flat);
    }

    /// Reads back what [`Paths::save_state`] wrote.
    pub fn restore_state(prefix: &str, s: &State) -> sph_core::Result<Self> {
        let ids: Vec<_> =
            s.counts(&format!("{prefix}.ids"))?.iter().map(|&i| sph_core::ParticleId(i)).collect();
        let key = format!("{prefix}.lengths");
        let lengths = s.counts(&key)?;
        let total = lengths.iter().try_fold(0u64, |a, &n| a.checked_add(n));
        let flat = s.reals(&format!("{prefix}.points"))?;
        if lengths.len() != ids.len() || total.and_then(|t| t.checked_mul(3)) != Some(flat.len() as u64) {
            return Err(sph_core::CoreError::State {
                key,
                problem: format!("does not match {} ids and {} numbers", ids.len(), flat.len()),
            });
        }
        let mut rest = flat;
        let points = lengths
            .iter()
            .map(|&n| {
                let (a, b) = rest.split_at(3 * n as usize);
                rest = b;
                a.chunks_exact(3).map(|c| (c[0], c[1], c[2])).collect()
            })
            .collect();
        Ok(Self { ids, points })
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
