//! A symmetry plane as a boundary of its own: the particles within reach of the plane are
//! copied across it as mirror images, so every pair sum near the plane sees the exact image of
//! the flow (a half hull sees its other half and the water beside it). There is no wall at the
//! plane, so no boundary layer and no particle-free gap: the images are the condition.
//!
//! The images are halo rows ([`sph_core::HALO_FIELD`]), the same rows a distributed run keeps
//! for its neighbours' particles near a cut, and the solver treats them alike: they take part
//! in the pair sums, and are left out of the time step, the loads, the stability check and
//! everything a run writes. Before each step [`Mirror::update`]
//! 1. brings back every particle of the domain that crossed the plane as its own image (its
//!    image entered the domain as it left);
//! 2. refreshes the images in place from their particles, or, when a particle has moved half
//!    the skin since the images were laid or the set changed (particles created, or the rows
//!    reordered), lays them afresh: every particle within `width + skin` of the plane gets an
//!    image. Particles removed at the end of a step (an outlet's) take their images with them
//!    ([`Mirror::follow_removals`]) and need no laying.
//!
//! `width` is how far past the plane a particle near it must see: the kernel's support, or
//! twice it where a step reads a neighbour's own neighbourhood (Adami and mDBC walls,
//! shifting), as for a distributed run's halo. The images are integrated with everyone else
//! within the step, and those within one support of the plane have whole neighbourhoods, so
//! they stay the images of their particles to round-off until the next refresh.

use sph_core::{
    kept_rows, FieldHandle, ParticleKind, ParticleSet, Real, State, SymmetryPlane, Vector, HALO_FIELD,
    HALO_IMAGE, REMOVED,
};

use crate::BoundaryError;

/// The mirror images across one symmetry plane.
#[derive(Debug, Clone)]
pub struct Mirror<const D: usize> {
    plane: SymmetryPlane,
    width: Real,
    skin: Real,
    halo: Option<FieldHandle>,
    /// The rows imaged at the last laying, and the rows of their images, in the same order.
    sources: Vec<usize>,
    images: Vec<usize>,
    /// Every row's position when the images were laid, and the set's generation then.
    reference: Vec<Vector<D>>,
    generation: u64,
    layings: u64,
    returned: u64,
    followed: u64,
}

impl<const D: usize> Mirror<D> {
    /// Images across `plane` reaching `width` past it (m), laid afresh when a particle has
    /// moved `skin / 2` (m). Both must be finite, `width > 0` and `skin >= 0`.
    pub fn new(plane: SymmetryPlane, width: Real, skin: Real) -> Result<Self, BoundaryError> {
        plane
            .validate::<D>()
            .map_err(|e| BoundaryError::Setup { model: "symmetry plane", message: e.to_string() })?;
        if !(width.is_finite() && width > 0.0) {
            return Err(setup(format!("the images' reach is {width} m; it must be finite and > 0")));
        }
        if !(skin.is_finite() && skin >= 0.0) {
            return Err(setup(format!("the skin is {skin} m; it must be finite and >= 0")));
        }
        Ok(Self {
            plane,
            width,
            skin,
            halo: None,
            sources: Vec::new(),
            images: Vec::new(),
            reference: Vec::new(),
            generation: u64::MAX,
            layings: 0,
            returned: 0,
            followed: 0,
        })
    }

    /// The plane.
    pub fn plane(&self) -> SymmetryPlane {
        self.plane
    }

    /// Registers the halo field that marks the images (or takes the one a distributed run
    /// registered: its copies of other processes' particles are imaged too, each process
    /// laying the images of what it holds) and lays the first images. Call it once the parts
    /// have registered their fields, so the images carry them.
    pub fn initialise(&mut self, particles: &mut ParticleSet<D>) -> Result<(), BoundaryError> {
        let halo = match particles.scalar_field(HALO_FIELD) {
            Some(h) => h,
            None => particles.add_scalar_field(HALO_FIELD).map_err(|e| setup(e.to_string()))?,
        };
        self.halo = Some(halo);
        self.return_crossed(particles);
        self.lay(particles);
        Ok(())
    }

    /// Before a step: brings back the particles that crossed the plane, then refreshes the
    /// images in place or lays them afresh (module notes).
    pub fn update(&mut self, particles: &mut ParticleSet<D>) -> Result<(), BoundaryError> {
        let halo = self.halo.ok_or_else(|| setup("update before initialise".into()))?;
        self.return_crossed(particles);
        if particles.generation() != self.generation || self.moved(particles) > 0.5 * self.skin {
            self.lay(particles);
            return Ok(());
        }
        particles
            .copy_reflected(&self.sources, &self.images, &self.plane)
            .map_err(|e| setup(e.to_string()))?;
        let flag = particles.scalar_mut(halo);
        self.images.iter().for_each(|&k| flag[k] = HALO_IMAGE);
        Ok(())
    }

    /// After the structural changes of a step: where particles were only removed since the
    /// images were laid (an outlet's), keeps the images instead of laying them afresh at the
    /// next update. The images of the removed particles go too, and the rows are renumbered.
    /// The images kept are those of the rows a laying imaged, less the removed ones, so every
    /// particle within `width` of the plane still has its image until a particle has moved
    /// half the skin, as after a laying. Where an image itself was removed, or the set changed
    /// otherwise (or the removals are more than the set's record can follow back), the images
    /// are not followed and the next update lays them afresh (it finds the old images by
    /// their halo flag, not by their rows). Called at the end of a step, so that a checkpoint
    /// holds the rows the next step uses. The count of follows ([`Mirror::followed`]) is this
    /// process's: it is not in the checkpoint.
    pub fn follow_removals(&mut self, particles: &mut ParticleSet<D>) {
        if particles.generation() == self.generation {
            return;
        }
        let Some(map) = particles.removals_since(self.generation) else { return };
        if self.images.iter().any(|&k| map[k] == REMOVED) {
            return;
        }
        let mut orphans = vec![false; particles.len()];
        for (&i, &k) in self.sources.iter().zip(&self.images) {
            orphans[map[k] as usize] = map[i] == REMOVED;
        }
        let map = if orphans.iter().any(|&o| o) {
            particles.remove_where(|i| orphans[i]);
            match particles.removals_since(self.generation) {
                Some(m) => m,
                None => return,
            }
        } else {
            map
        };
        let (sources, images): (Vec<usize>, Vec<usize>) = self
            .sources
            .iter()
            .zip(&self.images)
            .filter(|&(&i, _)| map[i] != REMOVED)
            .map(|(&i, &k)| (map[i] as usize, map[k] as usize))
            .unzip();
        (self.sources, self.images) = (sources, images);
        self.reference = kept_rows(&self.reference, &map);
        self.generation = particles.generation();
        self.followed += 1;
    }

    /// How many times the images were kept through a removal ([`Mirror::follow_removals`]).
    pub fn followed(&self) -> u64 {
        self.followed
    }

    /// How many times the images were laid afresh (the first time included).
    pub fn layings(&self) -> u64 {
        self.layings
    }

    /// How many particles crossed the plane and were brought back as their images.
    pub fn returned(&self) -> u64 {
        self.returned
    }

    /// How far past the plane the images are laid, m: the reach and the skin.
    pub fn reach(&self) -> Real {
        self.width + self.skin
    }

    /// The images now held.
    pub fn image_count(&self) -> usize {
        self.images.len()
    }

    /// Writes the images' rows and books under `prefix` (the particles themselves, images
    /// included, are the solver's to save).
    pub fn save_state(&self, prefix: &str, s: &mut State) {
        let rows = |r: &[usize]| r.iter().map(|&i| i as u64).collect::<Vec<_>>();
        s.put_counts(format!("{prefix}.sources"), &rows(&self.sources));
        s.put_counts(format!("{prefix}.images"), &rows(&self.images));
        s.put_vectors(format!("{prefix}.reference"), &self.reference);
        s.put_counts(format!("{prefix}.books"), &[self.generation, self.layings, self.returned]);
    }

    /// Reads what [`Mirror::save_state`] wrote, for particles restored from the same
    /// checkpoint (whose halo field is already there).
    pub fn restore_state(
        &mut self,
        prefix: &str,
        particles: &ParticleSet<D>,
        s: &State,
    ) -> Result<(), BoundaryError> {
        let problem = |key: &str, what: String| setup(format!("checkpoint record `{prefix}.{key}` {what}"));
        let halo = particles
            .scalar_field(HALO_FIELD)
            .ok_or_else(|| problem("images", "has no halo field".into()))?;
        let books = s.counts_n(&format!("{prefix}.books"), 3).map_err(|e| problem("books", e.to_string()))?;
        (self.generation, self.layings, self.returned) = (books[0], books[1], books[2]);
        self.halo = Some(halo);
        if self.generation != particles.generation() {
            // The set changed after the images were last laid or followed (a distributed
            // run's settlement, which drops them, or a reorder in the checkpoint's step): the
            // next update lays them afresh from the set, so their old rows need not fit it.
            (self.sources, self.images, self.reference) = (Vec::new(), Vec::new(), Vec::new());
            return Ok(());
        }
        let n = particles.len();
        let rows = |key: &str| -> Result<Vec<usize>, BoundaryError> {
            let r = s.counts(&format!("{prefix}.{key}")).map_err(|e| problem(key, e.to_string()))?;
            if let Some(&bad) = r.iter().find(|&&i| i >= n as u64) {
                return Err(problem(key, format!("names row {bad} of a set of {n}")));
            }
            Ok(r.iter().map(|&i| i as usize).collect())
        };
        let (sources, images) = (rows("sources")?, rows("images")?);
        if sources.len() != images.len() {
            return Err(problem(
                "images",
                format!("holds {} images of {} sources", images.len(), sources.len()),
            ));
        }
        self.reference = s
            .vectors::<D>(&format!("{prefix}.reference"), Some(n))
            .map_err(|e| problem("reference", e.to_string()))?;
        (self.sources, self.images) = (sources, images);
        Ok(())
    }

    /// The largest distance a row has moved since the images were laid, m.
    fn moved(&self, particles: &ParticleSet<D>) -> Real {
        particles
            .positions()
            .iter()
            .zip(&self.reference)
            .map(|(x, r)| (x - r).norm_squared())
            .fold(0.0, Real::max)
            .sqrt()
    }

    /// Every particle of the domain (not a wall, not an image) beyond the plane becomes its
    /// own image.
    fn return_crossed(&mut self, particles: &mut ParticleSet<D>) {
        let crossed: Vec<usize> = {
            let own = particles.owns();
            (0..particles.len())
                .filter(|&i| {
                    own(i)
                        && particles.kinds()[i] != ParticleKind::Boundary
                        && self.plane.depth(&particles.positions()[i]) < 0.0
                })
                .collect()
        };
        for &i in &crossed {
            particles.reflect_row(i, &self.plane);
        }
        self.returned += crossed.len() as u64;
    }

    /// Drops the images and lays new ones of every particle within `width + skin` of the
    /// plane: its own and, in a distributed run, the copies of its neighbours' particles (so
    /// the images near a cut are whole without sending any).
    fn lay(&mut self, particles: &mut ParticleSet<D>) {
        let Some(halo) = self.halo else { return };
        let flags: Vec<bool> = particles.scalar(halo).iter().map(|&f| f == HALO_IMAGE).collect();
        particles.remove_where(|i| flags[i]);
        let reach = self.width + self.skin;
        self.sources =
            (0..particles.len()).filter(|&i| self.plane.depth(&particles.positions()[i]) < reach).collect();
        self.images = particles.append_reflected(&self.sources, &self.plane).collect();
        let flag = particles.scalar_mut(halo);
        self.images.iter().for_each(|&k| flag[k] = HALO_IMAGE);
        self.reference = particles.positions().to_vec();
        self.generation = particles.generation();
        self.layings += 1;
    }
}

fn setup(message: String) -> BoundaryError {
    BoundaryError::Setup { model: "symmetry plane", message }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sph_core::{NewParticle, HALO_COPY};

    /// A 2D lattice of fluid, spacing 0.1 m, x in (0, 1), y in (0, 0.5), with a row of walls
    /// below it; the plane is x = 0.
    fn block() -> ParticleSet<2> {
        let mut p = ParticleSet::<2>::new();
        for j in 0..6 {
            for i in 0..10 {
                let kind = if j == 0 { ParticleKind::Boundary } else { ParticleKind::Fluid };
                p.push(NewParticle {
                    position: Vector::<2>::new(0.05 + 0.1 * i as Real, -0.05 + 0.1 * j as Real),
                    velocity: Vector::<2>::new(-0.3 + 0.01 * i as Real, 0.1 * j as Real),
                    mass: 10.0,
                    density: 1000.0 + j as Real,
                    pressure: 100.0 * i as Real,
                    smoothing_length: 0.13,
                    kind,
                });
            }
        }
        p.add_vector_field("verlet_velocity_prev").unwrap();
        p
    }

    fn plane() -> SymmetryPlane {
        SymmetryPlane { axis: 0, at: 0.0, domain_above: true }
    }

    /// Every image is the reflection of a particle of the set, every particle within the
    /// reach has one, and the images are halo rows.
    fn assert_images(p: &ParticleSet<2>, reach: Real) {
        let own = p.owns();
        let (x, v) = (p.positions(), p.velocities());
        let own_near: Vec<usize> = (0..p.len()).filter(|&i| own(i) && x[i][0] < reach).collect();
        let images: Vec<usize> = (0..p.len()).filter(|&i| !own(i)).collect();
        assert_eq!(own_near.len(), images.len());
        for &k in &images {
            let mirrored = Vector::<2>::new(-x[k][0], x[k][1]);
            let i = *own_near.iter().find(|&&i| x[i] == mirrored).expect("an image has its particle");
            assert_eq!(x[k], Vector::<2>::new(-x[i][0], x[i][1]));
            assert_eq!(v[k], Vector::<2>::new(-v[i][0], v[i][1]));
            assert_eq!(
                (p.densities()[k], p.pressures()[k], p.kinds()[k]),
                (p.densities()[i], p.pressures()[i], p.kinds()[i])
            );
        }
    }

    #[test]
    fn images_are_laid_refreshed_and_laid_again_when_the_particles_move() {
        let mut p = block();
        let mut m = Mirror::<2>::new(plane(), 0.22, 0.1).unwrap();
        m.initialise(&mut p).unwrap();
        // x < 0.32: three columns of six rows (walls included).
        assert_eq!(m.image_count(), 18);
        assert_images(&p, 0.32);
        // A small move: refreshed in place, same rows.
        let generation = p.generation();
        let v = p.velocities().to_vec();
        for (x, v) in p.positions_mut().iter_mut().zip(v) {
            *x += 0.01 * v;
        }
        p.densities_mut()[12] = 1234.0;
        m.update(&mut p).unwrap();
        assert_eq!((p.generation(), m.layings()), (generation, 1));
        assert_images(&p, 0.32 + 0.01);
        // A move past half the skin lays them afresh.
        p.positions_mut()[13][0] += 0.06;
        m.update(&mut p).unwrap();
        assert_eq!(m.layings(), 2);
        assert_images(&p, 0.32);
    }

    #[test]
    fn a_particle_across_the_plane_comes_back_as_its_image() {
        let mut p = block();
        let mut m = Mirror::<2>::new(plane(), 0.22, 0.1).unwrap();
        m.initialise(&mut p).unwrap();
        let i = 11; // the fluid particle at (0.15, 0.05) of the second row
        p.positions_mut()[i][0] = -0.02;
        p.velocities_mut()[i] = Vector::<2>::new(-0.4, 0.2);
        let prev = p.vector_field("verlet_velocity_prev").unwrap();
        p.vector_mut(prev)[i] = Vector::<2>::new(-0.32, 0.1);
        m.update(&mut p).unwrap();
        assert_eq!(m.returned(), 1);
        assert_eq!(p.positions()[i], Vector::<2>::new(0.02, 0.05));
        assert_eq!(p.velocities()[i], Vector::<2>::new(0.4, 0.2));
        assert_eq!(p.vector(prev)[i], Vector::<2>::new(0.32, 0.1));
        assert_images(&p, 0.32);
    }

    #[test]
    fn a_changed_set_gets_new_images_and_a_resumed_mirror_goes_on_alike() {
        let mut p = block();
        let mut m = Mirror::<2>::new(plane(), 0.22, 0.1).unwrap();
        m.initialise(&mut p).unwrap();
        let mut s = State::new();
        m.save_state("mirror", &mut s);
        let at_save = p.clone();
        let mut q = p.clone();
        let mut n = Mirror::<2>::new(plane(), 0.22, 0.1).unwrap();
        n.restore_state("mirror", &q, &s).unwrap();
        p.remove_where(|i| i == 1);
        q.remove_where(|i| i == 1);
        m.update(&mut p).unwrap();
        n.update(&mut q).unwrap();
        assert_eq!(m.image_count(), 17);
        assert_images(&p, 0.32);
        assert_eq!(p.positions(), q.positions());
        assert_eq!(p.ids(), q.ids());
        assert_eq!(p.next_id(), q.next_id());
        // A record that names a row past the set it was saved with is refused.
        let mut bad = s.clone();
        bad.put_counts("mirror.sources", &[1000]);
        let e = Mirror::<2>::new(plane(), 0.22, 0.1).unwrap().restore_state("mirror", &at_save, &bad);
        assert!(e.is_err(), "{e:?}");
    }

    /// A checkpoint taken after the set changed since the images were laid (a distributed
    /// run's settlement drops the images; a reorder moves the rows) restores without their
    /// stale rows, and the next update lays them afresh as the mirror that went on does.
    #[test]
    fn a_mirror_saved_after_the_set_changed_resumes_by_laying_afresh() {
        let mut p = block();
        let mut m = Mirror::<2>::new(plane(), 0.22, 0.1).unwrap();
        m.initialise(&mut p).unwrap();
        let halo = p.scalar_field(HALO_FIELD).unwrap();
        let images: Vec<bool> = p.scalar(halo).iter().map(|&f| f == HALO_IMAGE).collect();
        p.remove_where(|i| images[i] || i == 1);
        let mut s = State::new();
        m.save_state("mirror", &mut s);
        let q0 = p.clone();
        let mut n = Mirror::<2>::new(plane(), 0.22, 0.1).unwrap();
        n.restore_state("mirror", &q0, &s).expect("a record older than the set restores");
        assert_eq!(n.image_count(), 0);
        let mut q = q0;
        m.update(&mut p).unwrap();
        n.update(&mut q).unwrap();
        assert_eq!((m.image_count(), n.image_count()), (17, 17));
        assert_eq!(p.positions(), q.positions());
        assert_eq!(p.ids(), q.ids());
        assert_images(&q, 0.32);
    }

    #[test]
    fn bad_settings_are_refused_with_the_value() {
        let e = Mirror::<2>::new(plane(), 0.0, 0.1).unwrap_err().to_string();
        assert!(e.contains("0 m") && e.contains("> 0"), "{e}");
        let e = Mirror::<2>::new(plane(), 0.2, -1.0).unwrap_err().to_string();
        assert!(e.contains("-1"), "{e}");
        let bad = SymmetryPlane { axis: 2, at: 0.0, domain_above: true };
        assert!(Mirror::<2>::new(bad, 0.2, 0.1).is_err());
    }

    /// In a distributed run the set holds copies of another process's particles (flag
    /// HALO_COPY) besides its own: the copies near the plane are imaged too, a laying keeps
    /// them (it drops only images), and the images take their particles' ids marked, drawing
    /// nothing from the id counter.
    #[test]
    fn copies_of_another_process_are_imaged_and_kept() {
        let mut p = block();
        let halo = p.add_scalar_field(HALO_FIELD).unwrap();
        // The top row (y = 0.45) stands for a neighbour's copies.
        let copies: Vec<usize> = (0..p.len()).filter(|&i| p.positions()[i][1] > 0.4).collect();
        copies.iter().for_each(|&i| p.scalar_mut(halo)[i] = HALO_COPY);
        let (n, next) = (p.len(), p.next_id());
        let mut m = Mirror::<2>::new(plane(), 0.2, 0.02).unwrap();
        m.initialise(&mut p).unwrap();
        let near = (0..n).filter(|&i| p.positions()[i][0] < 0.22).count();
        assert_eq!(m.image_count(), near);
        let copy_near = copies.iter().filter(|&&i| p.positions()[i][0] < 0.22).count();
        assert!(copy_near > 0);
        let flags = p.scalar(halo);
        assert_eq!(flags.iter().filter(|&&f| f == HALO_COPY).count(), copies.len());
        assert_eq!(flags.iter().filter(|&&f| f == HALO_IMAGE).count(), near);
        assert_eq!(p.next_id(), next, "images draw no ids");
        for k in n..p.len() {
            let id = p.ids()[k];
            assert!(id.is_image());
            let source = (0..n).find(|&i| p.ids()[i].image() == id).expect("the image's particle");
            assert_eq!(
                p.positions()[k],
                Vector::<2>::new(-p.positions()[source][0], p.positions()[source][1])
            );
        }
        // A laying afresh (the set changed) drops the images alone.
        p.push(NewParticle { position: Vector::<2>::new(0.5, 0.3), ..fluid_like(&p, 0) });
        m.update(&mut p).unwrap();
        let flags = p.scalar(halo);
        assert_eq!(flags.iter().filter(|&&f| f == HALO_COPY).count(), copies.len());
        assert_eq!(flags.iter().filter(|&&f| f == HALO_IMAGE).count(), near);
        assert_eq!(m.layings(), 2);
    }

    fn fluid_like(p: &ParticleSet<2>, i: usize) -> NewParticle<2> {
        NewParticle {
            position: p.positions()[i],
            velocity: p.velocities()[i],
            mass: p.masses()[i],
            density: p.densities()[i],
            pressure: p.pressures()[i],
            smoothing_length: p.smoothing_lengths()[i],
            kind: ParticleKind::Fluid,
        }
    }
}
