//! The outlet buffer: hydrostatic density under a prescribed level, velocity prescribed or
//! extrapolated from the fluid; fluid that crosses the plane becomes buffer, buffer particles
//! behind the outer face are removed.

use super::{
    at_mirror_image, fill_slab, fluid_view, set_hydrostatic, BufferVelocity, Exchange, Hydrostatic,
    OpenBoundary, Slab,
};
use crate::{BoundaryContext, BoundaryError};
use rayon::prelude::*;
use sph_core::{EquationOfState, ParticleKind, ParticleSet, Real, State, Vector};
use sph_kernels::Kernel;

/// How the outlet sets the velocity of its buffer particles.
#[derive(Debug, Clone, PartialEq)]
pub enum OutletVelocity<const D: usize> {
    /// A prescribed velocity.
    Prescribed(BufferVelocity<D>),
    /// The fluid velocity interpolated (first-order corrected, Shepard near the free surface)
    /// at the mirror image of the buffer particle across the plane (Federico et al. 2012;
    /// Tafuni et al. 2018 without the gradient term). A particle whose image has no fluid
    /// around it keeps its velocity.
    Extrapolated,
}

/// An outlet zone (see the [module docs](super)).
#[derive(Debug, Clone)]
pub struct BufferOutlet<const D: usize> {
    slab: Slab<D>,
    velocity: OutletVelocity<D>,
    hydrostatic: Hydrostatic,
    /// Reused work space: new velocities (None: keep), removal flags.
    scratch: Vec<Option<Vector<D>>>,
    flags: Vec<bool>,
}

impl<const D: usize> BufferOutlet<D> {
    /// An outlet with the given slab, velocity condition and hydrostatic state.
    pub fn new(
        slab: Slab<D>,
        velocity: OutletVelocity<D>,
        hydrostatic: Hydrostatic,
    ) -> Result<Self, BoundaryError> {
        slab.validate("outlet")?;
        if let OutletVelocity::Prescribed(v) = &velocity {
            v.validate("outlet")?;
        }
        Ok(Self { slab, velocity, hydrostatic, scratch: Vec::new(), flags: Vec::new() })
    }

    /// The slab of the zone.
    pub fn slab(&self) -> &Slab<D> {
        &self.slab
    }
}

impl<const D: usize, K: Kernel<D>> OpenBoundary<D, K> for BufferOutlet<D> {
    fn name(&self) -> &'static str {
        "outlet"
    }

    fn initialise(
        &mut self,
        particles: &mut ParticleSet<D>,
        eos: &dyn EquationOfState,
    ) -> Result<(), BoundaryError> {
        let normal = self.slab.normal;
        let start = |x: &Vector<D>| match &self.velocity {
            OutletVelocity::Prescribed(v) => v.at(x, &-normal),
            // Until the first extrapolation: at rest.
            OutletVelocity::Extrapolated => Vector::<D>::zeros(),
        };
        fill_slab(particles, &self.slab, &self.hydrostatic, eos, start);
        Ok(())
    }

    fn prepare(&mut self, particles: &mut ParticleSet<D>, ctx: &BoundaryContext<'_, D, K>) {
        set_hydrostatic(particles, &self.slab, &self.hydrostatic, ctx.eos);
        let slab = &self.slab;
        let (pos, vel, kind) = (particles.positions(), particles.velocities(), particles.kinds());
        let view = fluid_view(particles);
        let velocity = &self.velocity;
        (0..pos.len())
            .into_par_iter()
            .with_min_len(1024)
            .map(|i| {
                if kind[i] != ParticleKind::Buffer {
                    return None;
                }
                let d = slab.depth(&pos[i]);
                if d >= 0.0 {
                    return None;
                }
                match velocity {
                    // A profile's speed is that of the flow out of the domain.
                    OutletVelocity::Prescribed(v) => Some(v.at(&pos[i], &-slab.normal)),
                    OutletVelocity::Extrapolated => at_mirror_image(slab, ctx, &view, &pos[i], |j| {
                        let mut v = [0.0; D];
                        v.copy_from_slice(vel[j].as_slice());
                        v
                    })
                    .map(|v| Vector::<D>::from_fn(|k, _| v[k])),
                }
            })
            .collect_into_vec(&mut self.scratch);
        let v = particles.velocities_mut();
        for (i, new) in self.scratch.iter().enumerate() {
            if let Some(new) = new {
                v[i] = *new;
            }
        }
    }

    fn exchange(
        &mut self,
        particles: &mut ParticleSet<D>,
        _eos: &dyn EquationOfState,
        _time: Real,
        dt: Real,
    ) -> Exchange {
        let mut out = Exchange::default();
        let slab = &self.slab;
        let thickness = slab.thickness();
        self.flags.clear();
        // Halo copies (a distributed run) are their owner's to move, turn and remove.
        let halo = particles.halo_rows();
        let own = |i: usize| halo.as_ref().is_none_or(|h| !h[i]);
        let f = particles.fields_mut();
        for i in 0..f.kind.len() {
            let mut remove = false;
            if own(i) && slab.depth(&f.position[i]) < 0.0 {
                match f.kind[i] {
                    ParticleKind::Fluid => {
                        f.kind[i] = ParticleKind::Buffer;
                        out.mass_out += f.mass[i];
                    }
                    ParticleKind::Buffer => {
                        f.position[i] += f.velocity[i] * dt;
                        let d = slab.depth(&f.position[i]);
                        if d >= 0.0 {
                            f.kind[i] = ParticleKind::Fluid;
                            out.mass_in += f.mass[i];
                        }
                        remove = d < -thickness;
                    }
                    ParticleKind::Boundary => {}
                }
            }
            self.flags.push(remove);
        }
        if self.flags.iter().any(|&f| f) {
            let flags = &self.flags;
            out.removed += particles.remove_where(|i| flags[i]) as u64;
        }
        out
    }

    /// The outlet keeps nothing between steps beyond its particles.
    fn save_state(&self, _prefix: &str, _s: &mut State) {}

    fn restore_state(&mut self, _prefix: &str, _s: &State) -> sph_core::Result<()> {
        Ok(())
    }
}
