//! A symmetry plane: a face of the domain across which the flow is its own mirror image (the
//! centre plane of a hull, so a case simulates half the tank). The particles near the plane
//! are copied across it as mirror images ([`ParticleSet::append_reflected`],
//! [`ParticleSet::copy_reflected`]); the pair sums then see the exact image of the flow, with
//! no wall and no boundary layer at the plane.

use crate::{CoreError, Real, Result, Vector};

/// The plane `x[axis] = at`, with the domain on one side of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SymmetryPlane {
    /// The axis the plane is normal to.
    pub axis: usize,
    /// Where the plane cuts that axis, m.
    pub at: Real,
    /// Whether the domain lies above the plane (`x[axis] >= at`); below it otherwise.
    pub domain_above: bool,
}

impl SymmetryPlane {
    /// Checks the axis against the dimension and the position for finiteness; the message
    /// names the field and the value.
    pub fn validate<const D: usize>(&self) -> Result<()> {
        if self.axis >= D {
            return Err(CoreError::invalid(
                "symmetry plane axis",
                self.axis,
                if D == 2 { "0 or 1 in 2D" } else { "0, 1 or 2 in 3D" },
            ));
        }
        if !self.at.is_finite() {
            return Err(CoreError::invalid("symmetry plane position", self.at, "a finite coordinate, m"));
        }
        Ok(())
    }

    /// The distance of `x` from the plane on the domain's side, m (negative beyond it).
    #[inline]
    pub fn depth<const D: usize>(&self, x: &Vector<D>) -> Real {
        if self.domain_above {
            x[self.axis] - self.at
        } else {
            self.at - x[self.axis]
        }
    }

    /// The mirror image of the point `x`.
    #[inline]
    pub fn reflect_point<const D: usize>(&self, mut x: Vector<D>) -> Vector<D> {
        x[self.axis] = 2.0 * self.at - x[self.axis];
        x
    }

    /// The mirror image of the vector `v` (a velocity, a normal, a mirror vector).
    #[inline]
    pub fn reflect_vector<const D: usize>(&self, mut v: Vector<D>) -> Vector<D> {
        v[self.axis] = -v[self.axis];
        v
    }

    /// The mirror image of a value of the extra vector field `name`: as a point where the
    /// field holds points ([`is_point_field`]), as a vector otherwise.
    #[inline]
    pub fn reflect_field<const D: usize>(&self, name: &str, v: Vector<D>) -> Vector<D> {
        if is_point_field(name) {
            self.reflect_point(v)
        } else {
            self.reflect_vector(v)
        }
    }
}

/// Whether the extra vector field `name` holds points (reflected as points), not vectors: by
/// convention, a field whose name contains `position` (e.g. the symplectic integrator's
/// `symplectic_position_n`). Every other vector field is a vector (velocities, normals).
pub fn is_point_field(name: &str) -> bool {
    name.contains("position")
}
