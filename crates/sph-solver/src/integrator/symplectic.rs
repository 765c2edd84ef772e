//! Symplectic position-Verlet (kick-drift-kick) predictor-corrector (Leimkuhler, Reich &
//! Skeel 1996; as in DualSPHysics, Domínguez et al. 2022, doi:10.1007/s40571-021-00404-2).
//!
//! Predictor: x^{n+1/2} = x^n + dt/2 (v^n + xsph^n), v^{n+1/2} = v^n + dt/2 F^n,
//! rho^{n+1/2} = rho^n + dt/2 D^n. Corrector, with F, D evaluated at n+1/2:
//! v^{n+1} = v^n + dt F, x^{n+1} = x^n + dt/2 (v^n + v^{n+1}) + dt xsph^{n+1/2},
//! rho^{n+1} = rho^n (2 - e)/(2 + e) with e = -(D/rho^{n+1/2}) dt.

use super::Integrator;
use crate::{RightHandSide, SolverError};
use rayon::prelude::*;
use sph_core::{FieldHandle, ParticleKind, ParticleSet, Real, State};

/// Symplectic predictor-corrector integrator (two force evaluations per step).
#[derive(Debug, Clone, Default)]
pub struct Symplectic {
    fields: Option<(FieldHandle, FieldHandle, FieldHandle)>,
}

impl Symplectic {
    /// A new integrator.
    pub fn new() -> Self {
        Self::default()
    }
}

impl<const D: usize> Integrator<D> for Symplectic {
    fn name(&self) -> &'static str {
        "symplectic"
    }

    fn initialise(&mut self, particles: &mut ParticleSet<D>) -> Result<(), SolverError> {
        let rho = particles.add_scalar_field("symplectic_density_n")?;
        let x = particles.add_vector_field("symplectic_position_n")?;
        let v = particles.add_vector_field("symplectic_velocity_n")?;
        self.fields = Some((rho, x, v));
        Ok(())
    }

    fn step(
        &mut self,
        particles: &mut ParticleSet<D>,
        model: &mut dyn RightHandSide<D>,
        time: Real,
        reorder: bool,
    ) -> Result<Real, SolverError> {
        let (h_rho, h_x, h_v) = self.fields.ok_or(SolverError::NotInitialised("symplectic"))?;
        model.evaluate(particles, time, reorder)?;
        let dt = model.stable_time_step();
        let half = 0.5 * dt;
        let walls = model.evolves_wall_density();
        {
            let d = model.derivatives();
            let (f, [rho_n], [x_n, v_n]) = particles.fields_with_extras_mut([h_rho], [h_x, h_v])?;
            (f.position, f.velocity, f.density, &*f.kind, rho_n, x_n, v_n)
                .into_par_iter()
                .with_min_len(1024)
                .enumerate()
                .for_each(|(i, (x, v, rho, kind, rho0, x0, v0))| {
                    *rho0 = *rho;
                    *x0 = *x;
                    *v0 = *v;
                    match kind {
                        ParticleKind::Fluid => {
                            *x += (*v + d.xsph[i]) * half;
                            *v += d.accel[i] * half;
                        }
                        ParticleKind::Boundary if walls => {}
                        _ => return,
                    }
                    *rho += d.drho_dt[i] * half;
                });
        }
        model.after_update(particles);
        model.evaluate(particles, time + half, false)?;
        let d = model.derivatives();
        let (f, [rho_n], [x_n, v_n]) = particles.fields_with_extras_mut([h_rho], [h_x, h_v])?;
        (f.position, f.velocity, f.density, &*f.kind, &*rho_n, &*x_n, &*v_n)
            .into_par_iter()
            .with_min_len(1024)
            .enumerate()
            .for_each(|(i, (x, v, rho, kind, rho0, x0, v0))| {
                match kind {
                    ParticleKind::Fluid => {
                        let v_new = *v0 + d.accel[i] * dt;
                        *x = *x0 + (*v0 + v_new) * half + d.xsph[i] * dt;
                        *v = v_new;
                    }
                    ParticleKind::Boundary if walls => {}
                    _ => return,
                }
                let e = -(d.drho_dt[i] / *rho) * dt;
                *rho = *rho0 * (2.0 - e) / (2.0 + e);
            });
        model.after_update(particles);
        Ok(dt)
    }

    /// The predictor-corrector keeps nothing between steps beyond its particle fields.
    fn save_state(&self, _prefix: &str, _s: &mut State) {}

    fn restore_state(&mut self, _prefix: &str, _s: &State) -> sph_core::Result<()> {
        Ok(())
    }
}
