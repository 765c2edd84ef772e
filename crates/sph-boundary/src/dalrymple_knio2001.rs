//! Dynamic boundary particles (Dalrymple & Knio 2001, "SPH modelling of water waves", Proc.
//! Coastal Dynamics '01, doi:10.1061/40566(260)80; Crespo, Gómez-Gesteira & Dalrymple 2007,
//! CMC 5(3):173).
//!
//! Wall particles sit in fixed layers (prescribed motion of walls is not implemented yet:
//! `prepare` holds every wall particle at rest). Their density evolves by the
//! continuity equation with their neighbours, their pressure follows from the equation of
//! state, and they enter the fluid's momentum equation like fluid particles. A fluid particle
//! that approaches a wall compresses the wall particles, whose pressure then pushes it back.
//! As in DualSPHysics, the wall density is kept at or above rho0 so that walls never attract
//! fluid.

use crate::{BoundaryContext, BoundaryError, BoundaryModel};
use sph_core::{EquationOfState, ParticleKind, ParticleSet, Vector};
use sph_kernels::Kernel;

/// The dynamic boundary condition (DBC).
#[derive(Debug, Clone, Copy, Default)]
pub struct DalrympleKnio2001;

impl<const D: usize, K: Kernel<D>> BoundaryModel<D, K> for DalrympleKnio2001 {
    fn name(&self) -> &'static str {
        "dynamic"
    }

    fn initialise(
        &mut self,
        particles: &mut ParticleSet<D>,
        eos: &dyn EquationOfState,
    ) -> Result<(), BoundaryError> {
        let rho0 = eos.reference_density();
        let f = particles.fields_mut();
        for i in 0..f.kind.len() {
            if f.kind[i] == ParticleKind::Boundary {
                if !(f.density[i].is_finite() && f.density[i] > 0.0) {
                    return Err(BoundaryError::Setup {
                        model: "dynamic",
                        message: format!(
                            "boundary particle id {} has density {} (must be finite and > 0)",
                            f.id[i].0, f.density[i]
                        ),
                    });
                }
                f.density[i] = f.density[i].max(rho0);
                f.pressure[i] = eos.pressure(f.density[i]);
            }
        }
        Ok(())
    }

    fn prepare(&mut self, particles: &mut ParticleSet<D>, _ctx: &BoundaryContext<'_, D, K>) {
        // Pressure already follows from the wall's own density; fixed walls are at rest.
        let f = particles.fields_mut();
        for (v, k) in f.velocity.iter_mut().zip(f.kind.iter()) {
            if *k == ParticleKind::Boundary {
                *v = Vector::<D>::zeros();
            }
        }
    }

    fn evolves_wall_density(&self) -> bool {
        true
    }

    fn after_update(&mut self, particles: &mut ParticleSet<D>, eos: &dyn EquationOfState) {
        let rho0 = eos.reference_density();
        let f = particles.fields_mut();
        for (rho, k) in f.density.iter_mut().zip(f.kind.iter()) {
            if *k == ParticleKind::Boundary && *rho < rho0 {
                *rho = rho0;
            }
        }
    }
}
