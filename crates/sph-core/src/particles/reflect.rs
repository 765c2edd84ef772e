//! Mirror images of particles across a [`SymmetryPlane`](crate::SymmetryPlane): appended, or
//! refreshed in place over the rows that hold them.

use super::ParticleSet;
use crate::symmetry::SymmetryPlane;
use crate::{CoreError, Result};

impl<const D: usize> ParticleSet<D> {
    /// Appends the mirror images of the particles at `rows` across `plane`: every column
    /// copied, positions and point fields reflected as points, velocities and every other
    /// vector field as vectors. Each image gets its particle's id with the image bit set
    /// ([`ParticleId::image`](super::ParticleId::image)), and the id counter is left alone; ids
    /// stay unique within a set (a checkpoint of it reads back) as long as no row of `rows` is
    /// an image and none is imaged twice. Returns the rows of the images, in the order of `rows`.
    pub fn append_reflected(&mut self, rows: &[usize], plane: &SymmetryPlane) -> std::ops::Range<usize> {
        let start = self.len();
        self.reserve(rows.len());
        for &i in rows {
            self.position.push(plane.reflect_point(self.position[i]));
            self.velocity.push(plane.reflect_vector(self.velocity[i]));
            self.mass.push(self.mass[i]);
            self.density.push(self.density[i]);
            self.pressure.push(self.pressure[i]);
            self.smoothing_length.push(self.smoothing_length[i]);
            self.kind.push(self.kind[i]);
            debug_assert!(!self.id[i].is_image(), "an image is not imaged again");
            self.id.push(self.id[i].image());
            for (_, c) in &mut self.scalars {
                c.push(c[i]);
            }
            for (name, c) in &mut self.vectors {
                c.push(plane.reflect_field(name, c[i]));
            }
        }
        if !rows.is_empty() {
            self.new_structure();
        }
        debug_assert!(self.columns_consistent());
        start..self.len()
    }

    /// Writes over each row `to[k]` the mirror image of row `from[k]` across `plane` (as
    /// [`ParticleSet::append_reflected`] makes it): images refreshed in place, so the set's
    /// structure, its generation and a neighbour list built on it stay as they are. The two
    /// lists must have the same length and name rows of the set; `to` must not name a row of
    /// `from`.
    pub fn copy_reflected(&mut self, from: &[usize], to: &[usize], plane: &SymmetryPlane) -> Result<()> {
        let n = self.len();
        if from.len() != to.len() || from.iter().chain(to).any(|&i| i >= n) {
            return Err(CoreError::invalid(
                "reflected rows",
                format!("{} sources for {} images in a set of {n}", from.len(), to.len()),
                "one source per image, every row inside the set",
            ));
        }
        for (&i, &k) in from.iter().zip(to) {
            self.position[k] = plane.reflect_point(self.position[i]);
            self.velocity[k] = plane.reflect_vector(self.velocity[i]);
            self.mass[k] = self.mass[i];
            self.density[k] = self.density[i];
            self.pressure[k] = self.pressure[i];
            self.smoothing_length[k] = self.smoothing_length[i];
            self.kind[k] = self.kind[i];
            for (_, c) in &mut self.scalars {
                c[k] = c[i];
            }
            for (name, c) in &mut self.vectors {
                c[k] = plane.reflect_field(name, c[i]);
            }
        }
        Ok(())
    }

    /// Replaces the particle at row `i` by its own mirror image (a particle that crossed the
    /// plane comes back as its image, which entered the domain as it left): position, velocity
    /// and every vector field reflected.
    pub fn reflect_row(&mut self, i: usize, plane: &SymmetryPlane) {
        self.position[i] = plane.reflect_point(self.position[i]);
        self.velocity[i] = plane.reflect_vector(self.velocity[i]);
        for (name, c) in &mut self.vectors {
            c[i] = plane.reflect_field(name, c[i]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{NewParticle, ParticleKind, Real, Vector};

    fn set() -> ParticleSet<3> {
        let mut s = ParticleSet::<3>::new();
        let f = s.add_scalar_field("tag").unwrap();
        let n = s.add_vector_field("normal").unwrap();
        let x = s.add_vector_field("symplectic_position_n").unwrap();
        for k in 0..4 {
            let k = k as Real;
            s.push(NewParticle {
                position: Vector::<3>::new(k, 0.1 + k, 0.5),
                velocity: Vector::<3>::new(1.0, 2.0 + k, 3.0),
                mass: 1.0 + k,
                density: 1000.0 + k,
                pressure: 10.0 * k,
                smoothing_length: 0.01,
                kind: if k < 2.0 { ParticleKind::Fluid } else { ParticleKind::Boundary },
            });
            let last = s.len() - 1;
            s.scalar_mut(f)[last] = 7.0 * k;
            s.vector_mut(n)[last] = Vector::<3>::new(0.0, 1.0, k);
            s.vector_mut(x)[last] = Vector::<3>::new(k, 0.2 + k, 0.0);
        }
        s
    }

    #[test]
    fn an_image_is_its_particle_seen_across_the_plane() {
        let plane = SymmetryPlane { axis: 1, at: -0.5, domain_above: true };
        let mut s = set();
        let images = s.append_reflected(&[1, 3], &plane);
        assert_eq!(images, 4..6);
        let (x, v) = (s.positions(), s.velocities());
        // Points: y -> 2 (-0.5) - y; vectors: y -> -y; everything else copied.
        assert_eq!(x[4], Vector::<3>::new(1.0, -1.0 - 1.1, 0.5));
        assert_eq!(v[4], Vector::<3>::new(1.0, -3.0, 3.0));
        assert_eq!(x[5], Vector::<3>::new(3.0, -1.0 - 3.1, 0.5));
        assert_eq!((s.masses()[5], s.densities()[5], s.pressures()[5]), (4.0, 1003.0, 30.0));
        assert_eq!(s.kinds()[5], ParticleKind::Boundary);
        // Their particles' ids marked as images; the counter is left alone.
        assert_eq!((s.ids()[4], s.ids()[5]), (s.ids()[1].image(), s.ids()[3].image()));
        assert!(s.ids()[4].is_image() && !s.ids()[1].is_image());
        assert_eq!(s.next_id().0, 4);
        let tag = s.scalar(s.scalar_field("tag").unwrap());
        assert_eq!(tag[5], 21.0);
        let normal = s.vector(s.vector_field("normal").unwrap());
        assert_eq!(normal[5], Vector::<3>::new(0.0, -1.0, 3.0));
        let point = s.vector(s.vector_field("symplectic_position_n").unwrap());
        assert_eq!(point[4], Vector::<3>::new(1.0, -1.0 - 1.2, 0.0));
        // The image of the image is the particle.
        assert_eq!(plane.reflect_point(x[4]), x[1]);
        assert!((plane.depth(&x[4]) + plane.depth(&x[1])).abs() < 1e-15);
    }

    #[test]
    fn images_refreshed_in_place_follow_their_particles_and_keep_the_structure() {
        let plane = SymmetryPlane { axis: 0, at: 0.0, domain_above: true };
        let mut s = set();
        let images: Vec<usize> = s.append_reflected(&[0, 2], &plane).collect();
        let generation = s.generation();
        s.velocities_mut()[2] = Vector::<3>::new(-4.0, 5.0, 6.0);
        s.densities_mut()[0] = 999.0;
        s.copy_reflected(&[0, 2], &images, &plane).unwrap();
        assert_eq!(s.generation(), generation);
        assert_eq!(s.velocities()[images[1]], Vector::<3>::new(4.0, 5.0, 6.0));
        assert_eq!(s.densities()[images[0]], 999.0);
        assert!(s.copy_reflected(&[0], &images, &plane).is_err());
        assert!(s.copy_reflected(&[0, 9], &images, &plane).is_err());
    }

    #[test]
    fn a_particle_that_crossed_comes_back_as_its_image() {
        let plane = SymmetryPlane { axis: 2, at: 1.0, domain_above: false };
        let mut s = set();
        s.positions_mut()[0][2] = 1.25;
        assert!(plane.depth(&s.positions()[0]) < 0.0);
        s.reflect_row(0, &plane);
        assert_eq!(s.positions()[0], Vector::<3>::new(0.0, 0.1, 0.75));
        assert_eq!(s.velocities()[0], Vector::<3>::new(1.0, 2.0, -3.0));
        assert!(plane.depth(&s.positions()[0]) > 0.0);
    }

    #[test]
    fn a_plane_must_lie_in_the_dimension() {
        let p = SymmetryPlane { axis: 2, at: 0.0, domain_above: true };
        assert!(p.validate::<3>().is_ok());
        let e = p.validate::<2>().unwrap_err().to_string();
        assert!(e.contains("axis") && e.contains('2'), "{e}");
        let q = SymmetryPlane { axis: 0, at: Real::NAN, domain_above: true };
        assert!(q.validate::<2>().is_err());
    }
}
