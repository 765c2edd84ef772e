//! The inlet buffer: prescribed velocity and hydrostatic density; buffer particles that cross
//! the plane become fluid and new ones are created behind them.

use super::{
    at_mirror_image, buffer_particle, fill_slab, fluid_view, ramp, set_hydrostatic, BufferVelocity, Exchange,
    Hydrostatic, InletDensity, OpenBoundary, Slab,
};
use crate::{BoundaryContext, BoundaryError};
use rayon::prelude::*;
use sph_core::{EquationOfState, ParticleKind, ParticleSet, Real, State, Vector};
use sph_kernels::Kernel;

/// An inlet zone (see the [module docs](super)).
#[derive(Debug, Clone)]
pub struct BufferInlet<const D: usize> {
    slab: Slab<D>,
    velocity: BufferVelocity<D>,
    hydrostatic: Hydrostatic,
    ramp_time: Real,
    density: InletDensity,
    /// Extrapolated densities (None: keep), reused.
    scratch: Vec<Option<Real>>,
    /// Per opening point: how far its column has moved since its last new particle, m.
    travelled: Vec<Real>,
    /// Reused work space: positions of the particles to create, and removal flags.
    spawn: Vec<Vector<D>>,
    flags: Vec<bool>,
}

impl<const D: usize> BufferInlet<D> {
    /// An inlet with the given slab, velocity (m/s; ramped up smoothly over `ramp_time` s, 0
    /// for none) and hydrostatic state. The velocity must point into the domain at every
    /// opening point.
    pub fn new(
        slab: Slab<D>,
        velocity: BufferVelocity<D>,
        hydrostatic: Hydrostatic,
        ramp_time: Real,
    ) -> Result<Self, BoundaryError> {
        slab.validate("inlet")?;
        velocity.validate("inlet")?;
        if !(ramp_time.is_finite() && ramp_time >= 0.0) {
            return Err(BoundaryError::Setup {
                model: "inlet",
                message: format!("ramp time {ramp_time} s must be finite and >= 0"),
            });
        }
        if let Some(x) = slab.opening.iter().find(|x| velocity.at(x, &slab.normal).dot(&slab.normal) <= 0.0) {
            return Err(BoundaryError::Setup {
                model: "inlet",
                message: format!(
                    "the velocity at opening point {:?} does not point into the domain (along the normal {:?})",
                    x.as_slice(),
                    slab.normal.as_slice()
                ),
            });
        }
        let travelled = vec![0.0; slab.opening.len()];
        Ok(Self {
            slab,
            velocity,
            hydrostatic,
            ramp_time,
            travelled,
            spawn: Vec::new(),
            flags: Vec::new(),
            density: InletDensity::Hydrostatic,
            scratch: Vec::new(),
        })
    }

    /// Sets how the buffer density is found (default hydrostatic).
    pub fn with_density(mut self, density: InletDensity) -> Self {
        self.density = density;
        self
    }

    /// The slab of the zone.
    pub fn slab(&self) -> &Slab<D> {
        &self.slab
    }

    fn velocity_at(&self, x: &Vector<D>, time: Real) -> Vector<D> {
        self.velocity.at(x, &self.slab.normal) * ramp(time, self.ramp_time)
    }
}

impl<const D: usize, K: Kernel<D>> OpenBoundary<D, K> for BufferInlet<D> {
    fn name(&self) -> &'static str {
        "inlet"
    }

    fn initialise(
        &mut self,
        particles: &mut ParticleSet<D>,
        eos: &dyn EquationOfState,
    ) -> Result<(), BoundaryError> {
        let s = &*self;
        fill_slab(particles, &s.slab, &s.hydrostatic, eos, |x| s.velocity_at(x, 0.0));
        Ok(())
    }

    fn prepare(&mut self, particles: &mut ParticleSet<D>, ctx: &BoundaryContext<'_, D, K>) {
        match self.density {
            InletDensity::Hydrostatic => set_hydrostatic(particles, &self.slab, &self.hydrostatic, ctx.eos),
            InletDensity::Extrapolated => {
                let slab = &self.slab;
                let view = fluid_view(particles);
                (0..view.kind.len())
                    .into_par_iter()
                    .with_min_len(1024)
                    .map(|i| {
                        if view.kind[i] != ParticleKind::Buffer || slab.depth(&view.position[i]) >= 0.0 {
                            return None;
                        }
                        at_mirror_image(slab, ctx, &view, &view.position[i], |j| [view.density[j]])
                            .map(|r| r[0])
                    })
                    .collect_into_vec(&mut self.scratch);
                let f = particles.fields_mut();
                for (i, rho) in self.scratch.iter().enumerate() {
                    if let Some(rho) = rho {
                        f.density[i] = *rho;
                        f.pressure[i] = ctx.eos.pressure(*rho);
                    }
                }
            }
        }
        let s = &*self;
        let f = particles.fields_mut();
        (&*f.position, f.velocity, &*f.kind).into_par_iter().with_min_len(2048).for_each(|(x, v, kind)| {
            if *kind == ParticleKind::Buffer && s.slab.depth(x) < 0.0 {
                *v = s.velocity_at(x, ctx.time);
            }
        });
    }

    fn exchange(
        &mut self,
        particles: &mut ParticleSet<D>,
        eos: &dyn EquationOfState,
        time: Real,
        dt: Real,
    ) -> Exchange {
        let mut out = Exchange::default();
        let slab = &self.slab;
        // Halo copies (a distributed run) are their owner's to move, turn and remove.
        let halo = particles.halo_rows();
        let own = |i: usize| halo.as_ref().is_none_or(|h| !h[i]);
        {
            let f = particles.fields_mut();
            for i in 0..f.kind.len() {
                let behind = own(i) && slab.depth(&f.position[i]) < 0.0;
                if f.kind[i] == ParticleKind::Buffer && behind {
                    f.position[i] += f.velocity[i] * dt;
                    if slab.depth(&f.position[i]) >= 0.0 {
                        // It enters filling its lattice cell at its density (which the inlet
                        // may have taken from the fluid since the particle was created).
                        f.kind[i] = ParticleKind::Fluid;
                        f.mass[i] = f.density[i] * slab.dp.powi(D as i32);
                        out.mass_in += f.mass[i];
                    }
                }
            }
        }
        // Fluid that flowed back across the plane, and anything behind the outer face, goes.
        let thickness = slab.thickness();
        let (pos, kind, mass) = (particles.positions(), particles.kinds(), particles.masses());
        self.flags.clear();
        for i in 0..pos.len() {
            if !own(i) {
                self.flags.push(false);
                continue;
            }
            let d = slab.depth(&pos[i]);
            let back_flow = kind[i] == ParticleKind::Fluid && d < 0.0;
            if back_flow {
                out.mass_out += mass[i];
            }
            self.flags.push(back_flow || (kind[i] == ParticleKind::Buffer && d < -thickness));
        }
        if self.flags.iter().any(|&f| f) {
            let flags = &self.flags;
            out.removed += particles.remove_where(|i| flags[i]) as u64;
        }
        // Each column of the opening gets a new particle one spacing behind its last one. (In
        // a distributed run every rank keeps these books and creates the same particles with
        // the same ids; each keeps those in its own slab.)
        let t_mid = time - 0.5 * dt;
        self.spawn.clear();
        let back = thickness - 0.5 * slab.dp;
        for (k, x0) in slab.opening.iter().enumerate() {
            let un = self.velocity.at(x0, &slab.normal).dot(&slab.normal) * ramp(t_mid, self.ramp_time);
            self.travelled[k] += un * dt;
            while self.travelled[k] >= slab.dp {
                self.travelled[k] -= slab.dp;
                self.spawn.push(x0 - slab.normal * (back - self.travelled[k]));
            }
        }
        for &x in &self.spawn {
            let v = self.velocity_at(&x, time);
            particles.push(buffer_particle(&self.slab, &self.hydrostatic, eos, x, v));
            out.created += 1;
        }
        out
    }

    fn save_state(&self, prefix: &str, s: &mut State) {
        s.put_reals(format!("{prefix}.travelled"), &self.travelled);
    }

    fn restore_state(&mut self, prefix: &str, s: &State) -> sph_core::Result<()> {
        let key = format!("{prefix}.travelled");
        let travelled = s.reals_n(&key, self.travelled.len())?;
        // After every exchange each column has moved less than one spacing since its last new
        // particle; anything else would create particles without bound.
        if let Some(t) = travelled.iter().find(|t| !(**t >= 0.0 && **t < self.slab.dp)) {
            return Err(sph_core::CoreError::State {
                key,
                problem: format!("holds {t} m, expected a distance in [0, {}) m", self.slab.dp),
            });
        }
        self.travelled.copy_from_slice(travelled);
        Ok(())
    }
}
