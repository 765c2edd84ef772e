//! Particles as flat records, to send to another process: the rows of a set encoded with
//! every column (extra fields included), and appended to a set with the same fields with their
//! ids kept. A distributed run moves particles between slabs and copies halos with these.

use super::{ParticleId, ParticleKind, ParticleSet};
use crate::{CoreError, Real, Result, Vector, HALO_FIELD};

/// The header of an encoded block: the words per row and the number of rows.
const HEADER_WORDS: usize = 2;

impl<const D: usize> ParticleSet<D> {
    /// Whether particle `i` is this process's own, not a halo row (field [`HALO_FIELD`]: a
    /// copy of another process's particle, or a mirror image); every particle of a set
    /// without that field. The field is looked up once, here.
    pub fn owns(&self) -> impl Fn(usize) -> bool + Sync + '_ {
        let halo = self.scalar_field(HALO_FIELD).map(|h| self.scalar(h));
        move |i| halo.is_none_or(|h| h[i] == 0.0)
    }

    /// The rows that are halo rows (copies and images), as flags (`None` for a set without halo, i.e. every
    /// run in one process): for code that changes the columns while it skips the halo.
    pub fn halo_rows(&self) -> Option<Vec<bool>> {
        self.scalar_field(HALO_FIELD).map(|h| self.scalar(h).iter().map(|&f| f != 0.0).collect())
    }

    /// The 64-bit words one encoded row takes: position, velocity, mass, density, pressure,
    /// smoothing length, kind, id, then each extra scalar and vector field.
    pub fn row_words(&self) -> usize {
        2 * D + 6 + self.scalars.len() + D * self.vectors.len()
    }

    /// Appends to `out` the particles at `rows`, every column, as little-endian 64-bit words
    /// after a two-word header (words per row, rows). Reals travel as their bits, so a row
    /// decodes to exactly what was encoded.
    pub fn encode_rows(&self, rows: &[usize], out: &mut Vec<u8>) {
        let Self {
            position,
            velocity,
            mass,
            density,
            pressure,
            smoothing_length,
            kind,
            id,
            scalars,
            vectors,
            next_id: _,
            generation: _,
            scratch_flags: _,
            scratch_index: _,
            removals: _,
        } = self;
        out.reserve((HEADER_WORDS + rows.len() * self.row_words()) * 8);
        let mut word = |w: u64| out.extend_from_slice(&w.to_le_bytes());
        word(self.row_words() as u64);
        word(rows.len() as u64);
        for &i in rows {
            let mut real = |x: Real| word(x.to_bits());
            position[i].iter().chain(velocity[i].iter()).for_each(|&x| real(x));
            for x in [mass[i], density[i], pressure[i], smoothing_length[i]] {
                real(x);
            }
            word(kind[i].code() as u64);
            word(id[i].0);
            scalars.iter().for_each(|(_, c)| word(c[i].to_bits()));
            vectors.iter().for_each(|(_, c)| c[i].iter().for_each(|x| word(x.to_bits())));
        }
    }

    /// Appends the particles of one block that [`ParticleSet::encode_rows`] wrote from a set
    /// with the same extra fields, keeping their ids; the id counter moves past the largest.
    /// Returns the number appended. A block of another layout, a cut block or a bad kind code
    /// is refused with nothing appended.
    pub fn append_encoded(&mut self, bytes: &[u8]) -> Result<usize> {
        let bad =
            |problem: String| CoreError::invalid("encoded particles", problem, "a block encode_rows wrote");
        let words: Vec<u64> = bytes
            .chunks(8)
            .map(|c| <[u8; 8]>::try_from(c).map(u64::from_le_bytes))
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| bad(format!("{} bytes, not whole 64-bit words", bytes.len())))?;
        let (Some(&per_row), Some(&n)) = (words.first(), words.get(1)) else {
            return Err(bad(format!("{} words, shorter than the header", words.len())));
        };
        if per_row != self.row_words() as u64 {
            return Err(bad(format!("rows of {per_row} words; this set's rows have {}", self.row_words())));
        }
        let body = &words[HEADER_WORDS..];
        if (body.len() as u64) != n.saturating_mul(per_row) {
            return Err(bad(format!("{} words for {n} rows of {per_row}", body.len())));
        }
        let rows: Vec<&[u64]> = body.chunks(per_row as usize).collect();
        let kinds = rows
            .iter()
            .map(|r| match r[2 * D + 4] {
                0 => Ok(ParticleKind::Fluid),
                1 => Ok(ParticleKind::Boundary),
                2 => Ok(ParticleKind::Buffer),
                k => Err(bad(format!("kind code {k}, expected 0, 1 or 2"))),
            })
            .collect::<Result<Vec<_>>>()?;
        if let Some(r) = rows.iter().find(|r| r[2 * D + 5] == u64::MAX) {
            return Err(bad(format!("id {}, the last there is", r[2 * D + 5])));
        }
        self.reserve(rows.len());
        let vector = |w: &[u64]| Vector::<D>::from_fn(|k, _| Real::from_bits(w[k]));
        for (r, kind) in rows.iter().zip(kinds) {
            let real = |k: usize| Real::from_bits(r[k]);
            self.position.push(vector(&r[..D]));
            self.velocity.push(vector(&r[D..2 * D]));
            self.mass.push(real(2 * D));
            self.density.push(real(2 * D + 1));
            self.pressure.push(real(2 * D + 2));
            self.smoothing_length.push(real(2 * D + 3));
            self.kind.push(kind);
            let id = r[2 * D + 5];
            self.id.push(ParticleId(id));
            // An image's id (its particle's, marked) draws on no counter.
            self.next_id = self.next_id.max((id & !ParticleId::IMAGE_BIT) + 1);
            let mut w = 2 * D + 6;
            for (_, c) in &mut self.scalars {
                c.push(real(w));
                w += 1;
            }
            for (_, c) in &mut self.vectors {
                c.push(vector(&r[w..w + D]));
                w += D;
            }
        }
        if !rows.is_empty() {
            self.new_structure();
        }
        debug_assert!(self.columns_consistent());
        Ok(rows.len())
    }
}

impl<const D: usize> ParticleSet<D> {
    /// Writes the rows of one block that [`ParticleSet::encode_rows`] wrote over the rows at
    /// `rows`, which must hold the same particles (the same ids, in that order): a halo
    /// refreshed in place, so the set's structure, its generation and a neighbour list built
    /// on it stay as they are. Returns the number of rows written; nothing is written on error.
    pub fn overwrite_encoded(&mut self, rows: &[usize], bytes: &[u8]) -> Result<usize> {
        let mut new = self.clone_empty();
        let n = new.append_encoded(bytes)?;
        if n != rows.len() || rows.iter().any(|&i| i >= self.len()) {
            return Err(CoreError::invalid(
                "encoded particles",
                format!("{n} rows for {} places in a set of {}", rows.len(), self.len()),
                "one place inside the set per row",
            ));
        }
        if let Some((k, &i)) = rows.iter().enumerate().find(|&(k, &i)| new.id[k] != self.id[i]) {
            return Err(CoreError::invalid(
                "encoded particles",
                format!("id {} where row {i} holds id {}", new.id[k].0, self.id[i].0),
                "the particles the rows already hold",
            ));
        }
        let Self {
            position,
            velocity,
            mass,
            density,
            pressure,
            smoothing_length,
            kind,
            id: _,
            scalars,
            vectors,
            next_id: _,
            generation: _,
            scratch_flags: _,
            scratch_index: _,
            removals: _,
        } = self;
        for (k, &i) in rows.iter().enumerate() {
            position[i] = new.position[k];
            velocity[i] = new.velocity[k];
            mass[i] = new.mass[k];
            density[i] = new.density[k];
            pressure[i] = new.pressure[k];
            smoothing_length[i] = new.smoothing_length[k];
            kind[i] = new.kind[k];
            for ((_, c), (_, v)) in scalars.iter_mut().zip(&new.scalars) {
                c[i] = v[k];
            }
            for ((_, c), (_, v)) in vectors.iter_mut().zip(&new.vectors) {
                c[i] = v[k];
            }
        }
        Ok(n)
    }

    /// An empty set with the same extra fields.
    fn clone_empty(&self) -> Self {
        let mut s = Self::new();
        s.scalars = self.scalars.iter().map(|(n, _)| (n.clone(), Vec::new())).collect();
        s.vectors = self.vectors.iter().map(|(n, _)| (n.clone(), Vec::new())).collect();
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::NewParticle;

    fn set() -> ParticleSet<3> {
        let mut s = ParticleSet::new();
        let a = s.add_scalar_field("a").unwrap();
        let b = s.add_vector_field("b").unwrap();
        for i in 0..5 {
            let x = i as Real;
            s.push(NewParticle {
                position: Vector::<3>::new(x, -x, 0.5 * x),
                velocity: Vector::<3>::new(0.1 * x, 1.0 / 3.0, -x),
                mass: 1.0 + x,
                density: 1000.0 - x,
                pressure: -2.0 * x,
                smoothing_length: 0.01 * (x + 1.0),
                kind: if i == 2 { ParticleKind::Boundary } else { ParticleKind::Fluid },
            });
            s.scalar_mut(a)[i] = Real::from(i as u8).sqrt();
            s.vector_mut(b)[i] = Vector::<3>::new(x, x * x, -0.0);
        }
        s
    }

    #[test]
    fn encoded_rows_come_back_bit_for_bit_with_their_ids() {
        let from = set();
        let mut bytes = Vec::new();
        from.encode_rows(&[4, 1, 2], &mut bytes);
        let mut to = set();
        to.remove_where(|_| true);
        assert_eq!(to.append_encoded(&bytes).unwrap(), 3);
        for (k, &i) in [4usize, 1, 2].iter().enumerate() {
            assert_eq!(to.ids()[k], from.ids()[i]);
            assert_eq!(to.positions()[k], from.positions()[i]);
            assert_eq!(to.velocities()[k], from.velocities()[i]);
            assert_eq!(to.masses()[k].to_bits(), from.masses()[i].to_bits());
            assert_eq!(to.densities()[k], from.densities()[i]);
            assert_eq!(to.pressures()[k], from.pressures()[i]);
            assert_eq!(to.smoothing_lengths()[k], from.smoothing_lengths()[i]);
            assert_eq!(to.kinds()[k], from.kinds()[i]);
            let (a, b) = (to.scalar_field("a").unwrap(), to.vector_field("b").unwrap());
            assert_eq!(to.scalar(a)[k], from.scalar(a)[i]);
            assert_eq!(to.vector(b)[k].z.to_bits(), from.vector(b)[i].z.to_bits());
        }
        // The counter moves past the ids that arrived, so a new particle gets a fresh one.
        assert_eq!(to.next_id(), ParticleId(5));
    }

    #[test]
    fn rows_overwritten_in_place_keep_the_structure_and_refuse_other_ids() {
        let mut from = set();
        from.positions_mut()[3].x = 42.0;
        let mut bytes = Vec::new();
        from.encode_rows(&[3, 4], &mut bytes);
        let mut to = set();
        let generation = to.generation();
        assert_eq!(to.overwrite_encoded(&[3, 4], &bytes).unwrap(), 2);
        assert_eq!(to.positions()[3].x, 42.0);
        assert_eq!(to.generation(), generation, "no structural change");
        let e = to.overwrite_encoded(&[2, 4], &bytes).unwrap_err().to_string();
        assert!(e.contains("id 3 where row 2 holds id 2"), "{e}");
        let e = to.overwrite_encoded(&[4, 5], &bytes).unwrap_err().to_string();
        assert!(e.contains("2 rows for 2 places in a set of 5"), "{e}");
    }

    #[test]
    fn a_block_of_another_layout_or_a_cut_block_is_refused() {
        let from = set();
        let mut bytes = Vec::new();
        from.encode_rows(&[0, 3], &mut bytes);
        let mut other: ParticleSet<3> = ParticleSet::new();
        let e = other.append_encoded(&bytes).unwrap_err().to_string();
        assert!(e.contains("rows of 16 words") && e.contains("have 12"), "{e}");
        let mut same = set();
        let e = same.append_encoded(&bytes[..bytes.len() - 8]).unwrap_err().to_string();
        assert!(e.contains("for 2 rows"), "{e}");
        let e = same.append_encoded(&bytes[..13]).unwrap_err().to_string();
        assert!(e.contains("13 bytes"), "{e}");
        let mut bad = bytes.clone();
        bad[(2 + 10) * 8] = 7; // the first row's kind word
        let e = same.append_encoded(&bad).unwrap_err().to_string();
        assert!(e.contains("kind code 7"), "{e}");
        assert_eq!(same.len(), 5, "nothing appended on error");
    }
}
