//! Verlet time stepping with a corrective step (Monaghan 1989, J. Comput. Phys. 82:1; as in
//! DualSPHysics, Domínguez et al. 2022, Comput. Part. Mech. 9:867, doi:10.1007/s40571-021-00404-2).
//!
//! Normal step: v^{n+1} = v^{n-1} + 2 dt F^n, rho^{n+1} = rho^{n-1} + 2 dt D^n,
//! x^{n+1} = x^n + dt (v^n + xsph^n) + dt^2 F^n / 2.
//! Every `corrector_every`-th step (and the first) the leapfrog is replaced by the forward
//! step v^{n+1} = v^n + dt F^n, rho^{n+1} = rho^n + dt D^n, which decouples the two
//! interleaved solutions of the leapfrog.

use super::Integrator;
use crate::{RightHandSide, SolverError};
use rayon::prelude::*;
use sph_core::{FieldHandle, ParticleKind, ParticleSet, Real, State};

/// Verlet integrator.
#[derive(Debug, Clone)]
pub struct Verlet {
    corrector_every: u32,
    steps: u64,
    fields: Option<(FieldHandle, FieldHandle)>,
}

impl Verlet {
    /// Verlet with a corrective step every `corrector_every` steps (DualSPHysics uses 40).
    pub fn new(corrector_every: u32) -> Result<Self, SolverError> {
        if corrector_every == 0 {
            return Err(SolverError::config("verlet_corrector_every", 0, "an integer >= 1"));
        }
        Ok(Self { corrector_every, steps: 0, fields: None })
    }
}

impl<const D: usize> Integrator<D> for Verlet {
    fn name(&self) -> &'static str {
        "verlet"
    }

    fn initialise(&mut self, particles: &mut ParticleSet<D>) -> Result<(), SolverError> {
        let rho = particles.add_scalar_field("verlet_density_prev")?;
        let vel = particles.add_vector_field("verlet_velocity_prev")?;
        self.fields = Some((rho, vel));
        Ok(())
    }

    fn step(
        &mut self,
        particles: &mut ParticleSet<D>,
        model: &mut dyn RightHandSide<D>,
        time: Real,
        reorder: bool,
    ) -> Result<Real, SolverError> {
        let (h_rho, h_vel) = self.fields.ok_or(SolverError::NotInitialised("verlet"))?;
        model.evaluate(particles, time, reorder)?;
        let dt = model.stable_time_step();
        let forward = self.steps.is_multiple_of(self.corrector_every as u64);
        self.steps += 1;
        let walls = model.evolves_wall_density();
        let d = model.derivatives();
        let (f, [rho_prev], [vel_prev]) = particles.fields_with_extras_mut([h_rho], [h_vel])?;
        (f.position, f.velocity, f.density, &*f.kind, rho_prev, vel_prev)
            .into_par_iter()
            .with_min_len(1024)
            .enumerate()
            .for_each(|(i, (x, v, rho, kind, rho_m1, v_m1))| {
                let drho = d.drho_dt[i];
                match kind {
                    ParticleKind::Fluid => {
                        let a = d.accel[i];
                        let v_n = *v;
                        *x += (v_n + d.xsph[i]) * dt + a * (0.5 * dt * dt);
                        *v = if forward { v_n + a * dt } else { *v_m1 + a * (2.0 * dt) };
                        *v_m1 = v_n;
                    }
                    ParticleKind::Boundary if walls => {}
                    ParticleKind::Buffer => {
                        // The open boundary sets a buffer particle's state; keep the previous
                        // state equal to it, so a particle that turns fluid starts its leapfrog
                        // from its own velocity and density.
                        *v_m1 = *v;
                        *rho_m1 = *rho;
                        return;
                    }
                    _ => return,
                }
                let rho_n = *rho;
                *rho = if forward { rho_n + drho * dt } else { *rho_m1 + drho * (2.0 * dt) };
                *rho_m1 = rho_n;
            });
        model.after_update(particles);
        Ok(dt)
    }

    fn save_state(&self, prefix: &str, s: &mut State) {
        s.put_count(format!("{prefix}.steps"), self.steps);
    }

    fn restore_state(&mut self, prefix: &str, s: &State) -> sph_core::Result<()> {
        let key = format!("{prefix}.steps");
        self.steps = s.count(&key)?;
        if self.steps == u64::MAX {
            return Err(sph_core::CoreError::State {
                key,
                problem: "holds the largest count; no step could follow".into(),
            });
        }
        Ok(())
    }
}
