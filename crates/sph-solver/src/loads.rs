//! The loads of the fluid on bodies: for each wall particle of a body, minus the pressure and
//! viscous forces its fluid neighbours feel from it (the same pair terms as the fluid's
//! momentum equation, so the load is the exact reaction of what the fluid feels), summed per
//! body with their moments about the body's reference point.

use crate::diffusion::DensityDiffusion;
use crate::gather::GatherContext;
use crate::viscosity::Viscosity;
use crate::SolverError;
use rayon::prelude::*;
use sph_boundary::BODY;
use sph_core::{FieldHandle, ParticleKind, ParticleSet, Periodicity, Real, Vector};
use sph_kernels::Kernel;

/// The force and moment that the fluid exerts on one body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyLoad<const D: usize> {
    /// Force, N (2D: N per metre of span).
    pub force: Vector<D>,
    /// The part of `force` from the pressure term of the momentum equation, N.
    pub pressure: Vector<D>,
    /// The part from the viscous term (laminar or artificial), N: on a free-slip body, purely
    /// numerical. `force` is their sum (to round-off).
    pub viscous: Vector<D>,
    /// Moment about the body's reference point, N m (2D: only the z component, N m/m).
    pub moment: [Real; 3],
}

impl<const D: usize> Default for BodyLoad<D> {
    fn default() -> Self {
        Self {
            force: Vector::<D>::zeros(),
            pressure: Vector::<D>::zeros(),
            viscous: Vector::<D>::zeros(),
            moment: [0.0; 3],
        }
    }
}

/// r x f, as a 3-vector (2D: (0, 0, r_x f_y - r_y f_x)).
fn moment<const D: usize>(r: &Vector<D>, f: &Vector<D>) -> [Real; 3] {
    let g = |v: &Vector<D>, k: usize| if k < D { v[k] } else { 0.0 };
    let (r, f) = ([g(r, 0), g(r, 1), g(r, 2)], [g(f, 0), g(f, 1), g(f, 2)]);
    [r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]]
}

impl<const D: usize, K: Kernel<D>, V: Viscosity<D>, Dd: DensityDiffusion<D>> GatherContext<'_, D, K, V, Dd> {
    /// The force that the fluid (and buffer) neighbours exert on wall particle b, N (2D: N/m):
    /// minus the sum of m_i times the pressure and viscous acceleration of each neighbour i
    /// due to b, the same pair terms as in the fluid's momentum equation. Returns the total,
    /// its pressure part and its viscous part.
    #[inline(always)]
    pub(crate) fn force_on_wall(&self, b: usize) -> [Vector<D>; 3] {
        let [mut f, mut fp, mut fv] = [Vector::<D>::zeros(); 3];
        self.for_each_pair(b, |i, r_bi, r2, h, inv_h| {
            if self.kind[i] == ParticleKind::Boundary {
                return;
            }
            let (pair, acc_p) = self.pair_terms(i, b, -r_bi, r2, h, inv_h);
            let acc_v = self.visc.acceleration(&pair);
            f -= (acc_p + acc_v) * self.mass[i];
            fp -= acc_p * self.mass[i];
            fv -= acc_v * self.mass[i];
        });
        [f, fp, fv]
    }
}

/// The bodies whose loads a run computes, and their loads at the last evaluation.
#[derive(Debug, Clone, Default)]
pub(crate) struct LoadSensor<const D: usize> {
    /// Reference point of each body's moment, m.
    references: Vec<Vector<D>>,
    field: Option<FieldHandle>,
    loads: Vec<BodyLoad<D>>,
    /// Reused work space: the force on each wall particle, and its pressure and viscous parts.
    wall_forces: Vec<[Vector<D>; 3]>,
}

impl<const D: usize> LoadSensor<D> {
    /// Bodies with moments about `references` (body b owns the wall particles with b + 1 in
    /// the field [`BODY`]).
    pub(crate) fn new(references: Vec<Vector<D>>) -> Self {
        Self { loads: vec![BodyLoad::default(); references.len()], references, ..Self::default() }
    }

    /// Finds the body field; a set without it, when bodies are declared, is an error.
    pub(crate) fn initialise(&mut self, particles: &ParticleSet<D>) -> Result<(), SolverError> {
        if self.references.is_empty() {
            return Ok(());
        }
        self.field = Some(particles.scalar_field(BODY).ok_or_else(|| {
            SolverError::config(
                "bodies",
                format!("{} bodies", self.references.len()),
                "wall particles numbered in the scalar field `body` (the geometry builder does it)",
            )
        })?);
        Ok(())
    }

    /// The loads of the last [`LoadSensor::measure`], in body order.
    pub(crate) fn loads(&self) -> &[BodyLoad<D>] {
        &self.loads
    }

    /// Force and moment of the fluid on every body, from the pair terms of `ctx`.
    pub(crate) fn measure<K: Kernel<D>, V: Viscosity<D>, Dd: DensityDiffusion<D>>(
        &mut self,
        ctx: &GatherContext<'_, D, K, V, Dd>,
        particles: &ParticleSet<D>,
        periodicity: &Periodicity<D>,
    ) {
        let Some(field) = self.field else { return };
        let body = particles.scalar(field);
        // A halo copy's load is counted by the process that owns the particle.
        let own = particles.owns();
        self.wall_forces.resize(ctx.pos.len(), [Vector::<D>::zeros(); 3]);
        self.wall_forces.par_iter_mut().with_min_len(512).enumerate().for_each(|(b, f)| {
            *f = if ctx.kind[b] == ParticleKind::Boundary && body[b] > 0.0 && own(b) {
                ctx.force_on_wall(b)
            } else {
                [Vector::<D>::zeros(); 3]
            };
        });
        for load in &mut self.loads {
            *load = BodyLoad::default();
        }
        for (b, [f, fp, fv]) in self.wall_forces.iter().enumerate() {
            let k = body[b] as usize;
            if k == 0 || k > self.references.len() {
                continue;
            }
            let arm = ctx.pos[b] - self.references[k - 1];
            let arm = if ctx.periodic { periodicity.minimum_image(arm) } else { arm };
            let load = &mut self.loads[k - 1];
            load.force += f;
            load.pressure += fp;
            load.viscous += fv;
            for (a, c) in load.moment.iter_mut().zip(moment(&arm, f)) {
                *a += c;
            }
        }
    }
}
