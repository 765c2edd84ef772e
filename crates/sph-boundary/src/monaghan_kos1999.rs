//! Repulsive boundary force (Monaghan & Kos, "Solitary waves on a Cretan beach", J. Waterway,
//! Port, Coastal, Ocean Eng. 125:145–154, 1999; the form of PySPH's `MonaghanBoundaryForce`).
//!
//! The wall is a line (surface) of boundary points that exert a force along their normal on
//! fluid particles; wall particles are left out of the fluid's sums
//! ([`crate::WallCoupling::ForceOnly`]), so the fluid near a wall sees a truncated kernel. The
//! boundary points are the first layer of wall particles projected onto the wall surface,
//! x_s = x_b + n_b / 2 (n_b from [`crate::WALL_NORMAL`]), spaced Δp (the wall particle spacing).
//! On fluid particle a, with y = (x_a - x_s) · n the distance from the surface and x the
//! tangential offset,
//!
//! f_a = n m_b / (m_a + m_b) χ(x) Γ(y),
//!
//! χ = 1 - |x|/Δp for |x| < Δp (in 3D this cone is scaled by 3/π so that it sums to one over a
//! square lattice of boundary points, as the hat sums to one over a line in 2D), and
//! Γ = β {2/3 for q ≤ 2/3; 2q(1 - 0.75 q) for 2/3 < q ≤ 1; 0.5 (2 - q)^2 for 1 < q < 2},
//! q = y/h_a, β = 0.02 c0^2 / y. The 1/y singularity is capped at y = 0.05 h so that a
//! particle that reaches the surface gets a large but finite push.
//!
//! The wall has no friction (the fluid's viscous sum does not see it): free slip.

use crate::{
    check_wall_densities, wall_normals, wall_spacing, BoundaryContext, BoundaryError, BoundaryModel,
    WallCoupling,
};
use rayon::prelude::*;
use sph_core::{EquationOfState, FieldHandle, ParticleKind, ParticleSet, Real, Vector};
use sph_kernels::Kernel;
use sph_neighbours::NeighbourSearch;

/// Smallest distance from the surface used in β = 0.02 c^2 / y, in units of h.
const Y_MIN_OVER_H: Real = 0.05;

/// The repulsive boundary force of Monaghan & Kos.
#[derive(Debug, Clone, Default)]
pub struct MonaghanKos1999 {
    normals: Option<FieldHandle>,
    /// The body number of each wall particle (0 for tank walls), when the set has bodies.
    bodies: Option<FieldHandle>,
    /// Wall particle spacing Δp, m.
    spacing: Real,
}

impl MonaghanKos1999 {
    /// The repulsive force model.
    pub fn new() -> Self {
        Self::default()
    }
}

/// Γ(y)/β of Monaghan & Kos, q = y/h.
fn gamma_shape(q: Real) -> Real {
    if q <= 2.0 / 3.0 {
        2.0 / 3.0
    } else if q <= 1.0 {
        2.0 * q * (1.0 - 0.75 * q)
    } else if q < 2.0 {
        0.5 * (2.0 - q) * (2.0 - q)
    } else {
        0.0
    }
}

impl<const D: usize, K: Kernel<D>> BoundaryModel<D, K> for MonaghanKos1999 {
    fn name(&self) -> &'static str {
        "monaghan"
    }

    fn initialise(
        &mut self,
        particles: &mut ParticleSet<D>,
        eos: &dyn EquationOfState,
    ) -> Result<(), BoundaryError> {
        check_wall_densities(particles, "monaghan")?;
        self.normals = Some(wall_normals(particles, "monaghan")?);
        self.bodies = particles.scalar_field(crate::BODY);
        self.spacing = wall_spacing(particles, eos.reference_density()).unwrap_or(0.0);
        let rho0 = eos.reference_density();
        let f = particles.fields_mut();
        for i in 0..f.kind.len() {
            if f.kind[i] == ParticleKind::Boundary {
                f.density[i] = rho0;
                f.pressure[i] = 0.0;
            }
        }
        Ok(())
    }

    fn prepare(&mut self, particles: &mut ParticleSet<D>, _ctx: &BoundaryContext<'_, D, K>) {
        let f = particles.fields_mut();
        for (v, k) in f.velocity.iter_mut().zip(f.kind.iter()) {
            if *k == ParticleKind::Boundary {
                *v = Vector::<D>::zeros();
            }
        }
    }

    fn evolves_wall_density(&self) -> bool {
        false
    }

    fn after_update(&mut self, _particles: &mut ParticleSet<D>, _eos: &dyn EquationOfState) {}

    fn coupling(&self) -> WallCoupling {
        WallCoupling::ForceOnly
    }

    fn add_forces(
        &self,
        particles: &ParticleSet<D>,
        ctx: &BoundaryContext<'_, D, K>,
        accel: &mut [Vector<D>],
    ) {
        let Some(normals) = self.normals else { return };
        let dp = self.spacing;
        if dp <= 0.0 {
            return;
        }
        let (pos, mass, hs, kind) =
            (particles.positions(), particles.masses(), particles.smoothing_lengths(), particles.kinds());
        let nb = particles.vector(normals);
        let body = self.bodies.map(|f| particles.scalar(f));
        let c0 = ctx.eos.reference_sound_speed();
        let cone = if D == 3 { 3.0 / std::f64::consts::PI } else { 1.0 };
        accel.par_iter_mut().with_min_len(512).enumerate().for_each(|(a, acc)| {
            if kind[a] != ParticleKind::Fluid {
                return;
            }
            let h = hs[a];
            let is_body = |b: usize| body.is_some_and(|bd| bd[b] > 0.0);
            // A wall particle of the first layer (surface distance below the spacing) is a
            // point of the wall line: its offset from a, r_s = x_a - x_s with the surface
            // point x_s = x_b + n_b/2 (r = x_a - x_b), and its unit normal.
            let surface_point = |b: usize, r: Vector<D>| {
                let n2 = nb[b].norm_squared();
                (kind[b] == ParticleKind::Boundary && n2 > 0.0 && n2 < 4.0 * dp * dp)
                    .then(|| (r - nb[b] * 0.5, nb[b] / n2.sqrt()))
            };
            // The side of the bodies a is on: the normal of the nearest body point that a is in
            // front of. Where a section is thinner than the support (a foil's trailing edge)
            // the points of its other side are in reach too, and a may be nearer to one of
            // them, which it is behind; they face away from a and must not push it, or they
            // push it through the body. When a is behind every point (it got into the body),
            // the nearest point of all pushes it back out.
            let (mut front, mut any) =
                ((Real::INFINITY, Vector::<D>::zeros()), (Real::INFINITY, Vector::<D>::zeros()));
            if body.is_some() {
                ctx.search.for_each_within(pos, &pos[a], |b, r, _| {
                    let Some((rs, n)) = surface_point(b, r).filter(|_| is_body(b)) else { return };
                    let d2 = rs.norm_squared();
                    if d2 < any.0 {
                        any = (d2, n);
                    }
                    if rs.dot(&n) >= 0.0 && d2 < front.0 {
                        front = (d2, n);
                    }
                });
            }
            let nearest = if front.0.is_finite() { front } else { any };
            let mut f = Vector::<D>::zeros();
            ctx.search.for_each_within(pos, &pos[a], |b, r, _| {
                let Some((rs, n)) = surface_point(b, r) else { return };
                if is_body(b) && n.dot(&nearest.1) <= 0.0 {
                    return;
                }
                let y = rs.dot(&n);
                if y >= 2.0 * h || y < -dp {
                    return;
                }
                let tangential = (rs - n * y).norm();
                if tangential >= dp {
                    return;
                }
                let chi = cone * (1.0 - tangential / dp);
                let y_eff = y.max(Y_MIN_OVER_H * h);
                let beta = 0.02 * c0 * c0 / y_eff;
                f += n * (mass[b] / (mass[a] + mass[b]) * chi * beta * gamma_shape(y_eff / h));
            });
            *acc += f;
        });
    }
}

#[cfg(test)]
mod tests {
    use super::gamma_shape;

    #[test]
    fn gamma_is_continuous_and_vanishes_at_two_h() {
        let eps = 1e-9;
        for q in [2.0 / 3.0, 1.0] {
            assert!((gamma_shape(q - eps) - gamma_shape(q + eps)).abs() < 1e-6, "jump at q = {q}");
        }
        assert!(gamma_shape(2.0 - eps) < 1e-12 && gamma_shape(2.5) == 0.0);
        assert!((gamma_shape(1.0) - 0.5).abs() < 1e-12);
    }
}
