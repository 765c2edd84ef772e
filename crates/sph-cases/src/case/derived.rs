//! Quantities that follow from a case's fields: the smoothing length, the speed of sound, the
//! periodic axes, the layers of open boundaries and the bodies' outlines.

use super::schema::{Case, EosConfig, OpenBoundaryConfig, SoundSpeed};
use crate::CaseError;
use sph_core::Real;
use sph_geometry::Shape2;

/// A vector of the case file (one component per dimension, checked by the validation) as a
/// D-vector.
pub fn to_vector<const D: usize>(v: &[Real]) -> sph_core::Vector<D> {
    sph_core::Vector::<D>::from_fn(|k, _| v[k])
}

impl Case {
    /// Smoothing length h, m.
    pub fn h(&self) -> Real {
        self.h_over_dp * self.dp
    }

    /// |g|, m/s^2.
    pub fn gravity_magnitude(&self) -> Real {
        self.gravity.iter().map(|g| g * g).sum::<Real>().sqrt()
    }

    /// The speed of sound c0, m/s.
    pub fn sound_speed(&self) -> Real {
        let s = match self.eos {
            EosConfig::Tait { sound_speed, .. } | EosConfig::Linear { sound_speed } => sound_speed,
        };
        match s {
            SoundSpeed::Fixed(c) => c,
            SoundSpeed::TimesFlowSpeed(f, u) => f * u,
            SoundSpeed::TimesGravitySpeed(f, h) => f * (self.gravity_magnitude() * h).sqrt(),
        }
    }

    /// The periodic axes of the domain.
    pub fn periodicity<const D: usize>(&self) -> sph_core::Periodicity<D> {
        let g = &self.geometry;
        let mut p = sph_core::Periodicity::<D>::none();
        for (k, &periodic) in g.periodic.iter().flatten().enumerate().take(D) {
            if periodic {
                p = p.with_axis(k, g.tank_min[k], g.tank_max[k] - g.tank_min[k]);
            }
        }
        p
    }

    /// Whether axis `k` is periodic.
    pub fn is_periodic(&self, k: usize) -> bool {
        self.geometry.periodic.as_ref().is_some_and(|p| p.get(k).copied().unwrap_or(false))
    }

    /// Layers of wall particles: as given, or as many as the kernel's support needs. The
    /// fluid particle nearest a wall sits dp/2 from its surface and reaches kappa h behind it
    /// less dp/2; layer k (k = 1, 2, ...) fills the slab from (k - 1) dp to k dp behind the
    /// surface, so ceil(kappa h / dp - 1/2) layers cover that reach (3 for Wendland C2 with
    /// h = 1.41 dp, support 2.82 dp, and for the cubic spline with h = sqrt(3) dp, 3.46 dp,
    /// where covering the support from the surface itself took a fourth layer that no fluid
    /// particle at dp/2 or farther reaches).
    pub fn wall_layers(&self) -> usize {
        self.geometry
            .wall_layers
            .unwrap_or_else(|| (self.kernel.support() * self.h_over_dp - 0.5 - 1e-9).ceil().max(1.0) as usize)
    }

    /// Layers of open boundary `zone`: as given, or the kernel support plus one.
    pub fn open_layers(&self, zone: &OpenBoundaryConfig) -> usize {
        zone.layers.unwrap_or_else(|| (self.kernel.support() * self.h_over_dp - 1e-9).ceil() as usize + 1)
    }

    /// The axis of an open boundary's normal (valid cases only).
    pub fn open_axis(zone: &OpenBoundaryConfig) -> usize {
        zone.normal.iter().position(|&c| c != 0.0).unwrap_or(0)
    }

    /// `crate::distributed::pair_reach` less mDBC's mirror vectors, m: one support, one more
    /// where a step reads a neighbour's own neighbourhood (mDBC and Adami walls, shifting),
    /// one more with the symplectic integrator (its half step moves copies by their own rates).
    pub fn pair_reach_without_mirrors(&self) -> Real {
        let support = self.kernel.support() * self.h();
        let neighbourhoods = matches!(self.boundary, super::BoundaryName::Mdbc | super::BoundaryName::Adami)
            || self.shifting.is_some();
        let stages = matches!(self.integrator, super::IntegratorConfig::Symplectic);
        support * (1 + neighbourhoods as usize + stages as usize) as Real
    }

    /// The still level, m: the first open boundary's level, else the top of the highest fluid
    /// block (the level the surface map and the hull profile measure elevations from).
    pub fn still_level(&self) -> Real {
        self.geometry.open_boundaries.first().map_or_else(|| self.fluid_top(), |b| b.level)
    }

    /// The case's symmetry plane (`geometry.symmetry_plane`), with the tank on its domain side.
    pub fn symmetry_plane(&self) -> Option<sph_core::SymmetryPlane> {
        let face = self.geometry.symmetry_plane?;
        let (at, domain_above) = match face.side {
            super::FaceSide::Low => (*self.geometry.tank_min.get(face.axis)?, true),
            super::FaceSide::High => (*self.geometry.tank_max.get(face.axis)?, false),
        };
        Some(sph_core::SymmetryPlane { axis: face.axis, at, domain_above })
    }

    /// Which tank ends have no wall, per axis (low end, high end): both ends of a periodic
    /// axis, the end behind each open boundary and a symmetry plane.
    pub fn open_ends<const D: usize>(&self) -> [[bool; 2]; D] {
        let mut ends = [[false; 2]; D];
        for (k, e) in ends.iter_mut().enumerate() {
            if self.is_periodic(k) {
                *e = [true, true];
            }
        }
        for zone in &self.geometry.open_boundaries {
            let a = Self::open_axis(zone);
            if a < D {
                ends[a][if zone.normal[a] > 0.0 { 0 } else { 1 }] = true;
            }
        }
        if let Some(face) = self.geometry.symmetry_plane.filter(|f| f.axis < D) {
            ends[face.axis][match face.side {
                super::FaceSide::Low => 0,
                super::FaceSide::High => 1,
            }] = true;
        }
        ends
    }

    /// The outlines of every body of the case; errors name the body.
    pub fn body_shapes(&self) -> Result<Vec<Box<dyn Shape2>>, CaseError> {
        self.geometry
            .bodies
            .iter()
            .enumerate()
            .map(|(b, body)| {
                body.shape()
                    .map_err(|e| CaseError::invalid(format!("geometry.bodies[{b}]"), "-", e.to_string()))
            })
            .collect()
    }

    /// The solid of body `b` (3D), the error naming the body.
    pub fn body_solid(&self, b: usize) -> Result<Box<dyn sph_geometry::Shape3>, CaseError> {
        let field = format!("geometry.bodies[{b}]");
        let body = self.geometry.bodies.get(b).ok_or_else(|| CaseError::invalid(&field, "none", "a body"))?;
        body.solid().map_err(|e| CaseError::invalid(field, "the body", e.to_string()))
    }

    /// The solids of every body (3D), as [`Self::body_shapes`] gives the 2D outlines.
    pub fn body_solids(&self) -> Result<Vec<Box<dyn sph_geometry::Shape3>>, CaseError> {
        (0..self.geometry.bodies.len()).map(|b| self.body_solid(b)).collect()
    }

    /// The height of the highest fluid block's top, m: the still level of a tank.
    pub fn fluid_top(&self) -> Real {
        let up = self.dimension.saturating_sub(1);
        self.geometry.fluid.iter().filter_map(|b| b.max.get(up)).fold(Real::NEG_INFINITY, |a, &b| a.max(b))
    }
}
