//! Modified dynamic boundary condition, mDBC (English, Domínguez, Vacondio, Crespo, Stansby,
//! Lind, Chiapponi & Gómez-Gesteira, "Modified dynamic boundary conditions (mDBC) for
//! general-purpose smoothed particle hydrodynamics (SPH): application to tank sloshing, dam
//! break and fish pass problems", Comp. Part. Mech. 9:1–15, 2022, online 2021,
//! doi:10.1007/s40571-021-00403-3).
//!
//! Wall particles keep the layers of the dynamic boundary, but their state is no longer
//! integrated. Before each force evaluation, every wall particle b looks at its ghost node
//! x_g = x_b + n_b, its mirror image across the wall surface inside the fluid (n_b from the
//! field [`crate::WALL_NORMAL`]). The fluid density and its gradient at x_g come from the
//! first-order corrected interpolation of [`crate::interpolation`], and
//!
//! rho_b = rho_g + (x_b - x_g) · grad rho_g,
//!
//! which carries the hydrostatic gradient through the wall. Where the corrected system is
//! ill-conditioned (|det| < 1e-3) the Shepard value rho_g is used; with no fluid near the ghost
//! rho_b = rho0. As with the dynamic boundary, rho_b is kept at or above rho0 so that walls
//! never pull fluid. The pressure follows from the equation of state.
//!
//! Velocity (the mDBC "slip modes" of DualSPHysics 5.2): with no-slip the wall particle takes
//! the mirror image -v_g of the fluid velocity at its ghost node, so the velocity interpolated
//! across the wall vanishes at the surface; with free slip only the normal component is
//! mirrored.

use crate::interpolation::{interpolate, FluidView, Order, SourceCells};
use crate::{initialise_mirror_walls, wall_normals, BoundaryContext, BoundaryError, BoundaryModel, WallSlip};
use rayon::prelude::*;
use sph_core::{EquationOfState, FieldHandle, ParticleKind, ParticleSet, Real, Vector};
use sph_kernels::Kernel;

/// The mDBC wall model.
#[derive(Debug, Clone, Default)]
pub struct English2022 {
    slip: WallSlip,
    normals: Option<FieldHandle>,
    volumes: Option<FieldHandle>,
    /// New (density, velocity) per particle (unused entries for fluid), reused every step.
    scratch: Vec<(Real, Vector3)>,
}

/// Velocity in up to three components (the scratch buffer is dimension-free).
type Vector3 = [Real; 3];

impl English2022 {
    /// mDBC with the given velocity condition.
    pub fn new(slip: WallSlip) -> Self {
        Self { slip, normals: None, volumes: None, scratch: Vec::new() }
    }
}

impl<const D: usize, K: Kernel<D>> BoundaryModel<D, K> for English2022 {
    fn name(&self) -> &'static str {
        "mdbc"
    }

    fn initialise(
        &mut self,
        particles: &mut ParticleSet<D>,
        eos: &dyn EquationOfState,
    ) -> Result<(), BoundaryError> {
        self.normals = Some(wall_normals(particles, "mdbc")?);
        self.volumes = Some(initialise_mirror_walls(particles, eos, "mdbc")?);
        Ok(())
    }

    fn prepare(&mut self, particles: &mut ParticleSet<D>, ctx: &BoundaryContext<'_, D, K>) {
        let normals = self.normals.expect("initialise registers the normals");
        let rho0 = ctx.eos.reference_density();
        let slip = self.slip;
        {
            let view = FluidView {
                position: particles.positions(),
                mass: particles.masses(),
                density: particles.densities(),
                smoothing_length: particles.smoothing_lengths(),
                kind: particles.kinds(),
                include_buffers: true,
            };
            let vel = particles.velocities();
            let nb = particles.vector(normals);
            // The fluid alone, in cells of the largest support ([`SourceCells`]); the list of
            // all particles is the fallback should the sort fail (it cannot with the positions
            // the step's own search has just sorted).
            let radius = <K as Kernel<D>>::SUPPORT * particles.max_smoothing_length();
            let mut sources = SourceCells::<D>::new();
            let fluid_only = sources.update(&view, radius, ctx.search.periodicity()).is_ok();
            (0..view.kind.len())
                .into_par_iter()
                .with_min_len(512)
                .map(|b| {
                    if view.kind[b] != ParticleKind::Boundary || nb[b] == Vector::<D>::zeros() {
                        return (rho0, [0.0; 3]);
                    }
                    let ghost = view.position[b] + nb[b];
                    let fields = |j: usize| {
                        let mut f = [view.density[j], 0.0, 0.0, 0.0];
                        for k in 0..D {
                            f[k + 1] = vel[j][k];
                        }
                        f
                    };
                    let h = view.smoothing_length[b];
                    let s = if fluid_only {
                        interpolate(&ctx.kernel, &sources, &view, &ghost, h, fields)
                    } else {
                        interpolate(&ctx.kernel, ctx.search, &view, &ghost, h, fields)
                    };
                    let rho = match s.order {
                        Order::First => s.value[0] - nb[b].dot(&s.gradient[0]),
                        Order::Shepard => s.value[0],
                        Order::Empty => rho0,
                    };
                    let mut v = [0.0; 3];
                    if s.order != Order::Empty {
                        let vg = Vector::<D>::from_fn(|k, _| s.value[k + 1]);
                        let vb = match slip {
                            WallSlip::NoSlip => -vg,
                            WallSlip::FreeSlip => {
                                let n = nb[b].normalize();
                                vg - n * (2.0 * vg.dot(&n))
                            }
                        };
                        v[..D].copy_from_slice(vb.as_slice());
                    }
                    (rho.max(rho0), v)
                })
                .collect_into_vec(&mut self.scratch);
        }
        let eos = ctx.eos;
        let volumes = self.volumes.expect("initialise registers the volumes");
        let (f, [vol], []) = particles.fields_with_extras_mut([volumes], []).expect("distinct fields");
        for (i, &(rho, v)) in self.scratch.iter().enumerate() {
            if f.kind[i] == ParticleKind::Boundary {
                f.density[i] = rho;
                f.mass[i] = rho * vol[i];
                f.pressure[i] = eos.pressure(rho);
                f.velocity[i] = Vector::<D>::from_fn(|k, _| v[k]);
            }
        }
    }

    fn evolves_wall_density(&self) -> bool {
        false
    }

    fn after_update(&mut self, _particles: &mut ParticleSet<D>, _eos: &dyn EquationOfState) {}

    fn walls_feel_tension(&self) -> bool {
        false
    }
}
