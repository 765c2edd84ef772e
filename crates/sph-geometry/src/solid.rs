//! 3D bodies: the [`Shape3`] trait (signed distance and closest point of a closed surface),
//! the [`Sphere`] and the [`Cuboid`], and [`solid_particles`], the wall layers of any of them
//! laid on the fluid's lattice with the mirror vectors that mDBC and Adami read.

use crate::GeometryError;
use sph_core::{Real, Vector};

/// A closed 3D body.
pub trait Shape3: std::fmt::Debug + Send + Sync {
    /// Signed distance from x to the surface, m: negative inside the body, positive outside.
    fn signed_distance(&self, x: &Vector<3>) -> Real;
    /// The point of the surface nearest to x, m.
    fn closest_point(&self, x: &Vector<3>) -> Vector<3>;
    /// Axis-aligned bounding box (min, max), m.
    fn bounds(&self) -> (Vector<3>, Vector<3>);
    /// The body's volume, m^3.
    fn volume(&self) -> Real;
    /// A short label for logs and tables, e.g. "sphere D=0.060 m".
    fn label(&self) -> String;
}

/// A sphere of centre `centre` and radius `radius`, m.
#[derive(Debug, Clone, PartialEq)]
pub struct Sphere {
    centre: Vector<3>,
    radius: Real,
}

impl Sphere {
    /// A sphere; the radius must be finite and positive, the centre finite.
    pub fn new(centre: Vector<3>, radius: Real) -> Result<Self, GeometryError> {
        if !(radius.is_finite() && radius > 0.0) {
            return Err(GeometryError::InvalidShape(format!(
                "sphere radius {radius} m: a finite radius > 0 expected"
            )));
        }
        if !centre.iter().all(|c| c.is_finite()) {
            return Err(GeometryError::InvalidShape(format!(
                "sphere centre {centre:?}: finite coordinates expected"
            )));
        }
        Ok(Self { centre, radius })
    }
}

impl Shape3 for Sphere {
    fn signed_distance(&self, x: &Vector<3>) -> Real {
        (x - self.centre).norm() - self.radius
    }

    fn closest_point(&self, x: &Vector<3>) -> Vector<3> {
        let r = x - self.centre;
        let n = r.norm();
        // The centre is equidistant from every surface point: take the top.
        let dir = if n > 0.0 { r / n } else { Vector::<3>::z() };
        self.centre + dir * self.radius
    }

    fn bounds(&self) -> (Vector<3>, Vector<3>) {
        let r = Vector::<3>::repeat(self.radius);
        (self.centre - r, self.centre + r)
    }

    fn volume(&self) -> Real {
        4.0 / 3.0 * std::f64::consts::PI * self.radius.powi(3)
    }

    fn label(&self) -> String {
        format!("sphere D={:.3} m", 2.0 * self.radius)
    }
}

/// A solid rectangular box with corners `min` and `max`, m (its walls in a case come from
/// [`crate::box_body`], which leaves out the faces on a tank wall; this is its distance, for
/// refinement bands and the fluid's clearance).
#[derive(Debug, Clone, PartialEq)]
pub struct Cuboid {
    /// Lower corner, m.
    pub min: Vector<3>,
    /// Upper corner, m.
    pub max: Vector<3>,
}

/// The signed distance of `x` to the surface of the box with corners `lo` and `hi`, m
/// (negative inside), in any dimension: the length of the excess over the faces outside, the
/// distance to the nearest face inside.
pub fn box_signed_distance<const D: usize>(lo: &Vector<D>, hi: &Vector<D>, x: &Vector<D>) -> Real {
    let q = Vector::<D>::from_fn(|k, _| (x[k] - 0.5 * (lo[k] + hi[k])).abs() - 0.5 * (hi[k] - lo[k]));
    q.map(|v| v.max(0.0)).norm() + q.max().min(0.0)
}

impl Shape3 for Cuboid {
    fn signed_distance(&self, x: &Vector<3>) -> Real {
        box_signed_distance(&self.min, &self.max, x)
    }

    fn closest_point(&self, x: &Vector<3>) -> Vector<3> {
        let clamped = Vector::<3>::from_fn(|k, _| x[k].clamp(self.min[k], self.max[k]));
        if clamped != *x {
            return clamped;
        }
        // Inside: onto the nearest face.
        let (mut best, mut axis, mut to) = (Real::INFINITY, 0, 0.0);
        for k in 0..3 {
            for face in [self.min[k], self.max[k]] {
                if (x[k] - face).abs() < best {
                    (best, axis, to) = ((x[k] - face).abs(), k, face);
                }
            }
        }
        let mut p = *x;
        p[axis] = to;
        p
    }

    fn bounds(&self) -> (Vector<3>, Vector<3>) {
        (self.min, self.max)
    }

    fn volume(&self) -> Real {
        (self.max - self.min).iter().product()
    }

    fn label(&self) -> String {
        let s = self.max - self.min;
        format!("box {:.3} x {:.3} x {:.3} m", s.x, s.y, s.z)
    }
}

/// The lattice points origin + (k + 1/2) dp (k integer) that lie inside `shape` within
/// `layers` dp of its surface (-layers dp <= signed distance < 0), each with its mirror
/// vector m = 2 (closest_point(x) - x), which points out of the body with |m| = 2 x depth.
///
/// On the fluid's lattice (origin: the tank's lower corner) the wall particles sit where the
/// fluid would, and the fluid laid at a clearance of dp/2 outside meets them at the spacing of
/// the lattice. A part of the body thinner than the lattice holds no lattice point and gets no
/// particle: a sharp edge is rounded off by up to dp/2 (the bow and stern of a Wigley hull).
/// Points are visited in lattice order (x fastest), so the result does not depend on threads.
///
/// # Panics
/// If dp is not finite and positive.
pub fn solid_particles(
    shape: &dyn Shape3,
    origin: &Vector<3>,
    dp: Real,
    layers: usize,
) -> Vec<(Vector<3>, Vector<3>)> {
    assert!(dp.is_finite() && dp > 0.0, "solid_particles: dp must be finite and > 0, got {dp}");
    lattice_in_layers(shape, origin, dp, layers).map(|x| (x, 2.0 * (shape.closest_point(&x) - x))).collect()
}

/// How many of [`solid_particles`]' points `keep` keeps, counted without storing them (a
/// case keeps those inside its tank). Visits the same lattice points, so it costs a signed
/// distance for each lattice point of the shape's bounds.
///
/// # Panics
/// If dp is not finite and positive.
pub fn solid_particle_count(
    shape: &dyn Shape3,
    origin: &Vector<3>,
    dp: Real,
    layers: usize,
    keep: &dyn Fn(&Vector<3>) -> bool,
) -> u64 {
    assert!(dp.is_finite() && dp > 0.0, "solid_particle_count: dp must be finite and > 0, got {dp}");
    lattice_in_layers(shape, origin, dp, layers).filter(|x| keep(x)).count() as u64
}

/// The lattice points of [`solid_particles`], in lattice order (x fastest).
fn lattice_in_layers<'a>(
    shape: &'a dyn Shape3,
    origin: &Vector<3>,
    dp: Real,
    layers: usize,
) -> impl Iterator<Item = Vector<3>> + 'a {
    let reach = layers as Real * dp;
    let (lo, hi) = shape.bounds();
    let origin = *origin;
    // Lattice index ranges covering the bounds: x_k = origin + (k + 1/2) dp.
    let range = move |a: usize| {
        let first = ((lo[a] - origin[a]) / dp - 0.5).floor() as i64;
        let last = ((hi[a] - origin[a]) / dp - 0.5).ceil() as i64;
        first..=last
    };
    range(2)
        .flat_map(move |k| range(1).flat_map(move |j| range(0).map(move |i| (i, j, k))))
        .map(move |(i, j, k)| {
            origin + Vector::<3>::new(i as Real + 0.5, j as Real + 0.5, k as Real + 0.5) * dp
        })
        .filter(move |x| {
            let d = shape.signed_distance(x);
            d < 0.0 && d >= -reach
        })
}

/// An upper bound on the number of particles [`solid_particles`] gives: the lattice points
/// of the shape's bounds grown by dp on every side ([`crate::box_points`]), which hold every
/// lattice point of the bounds whatever the lattice's offset; `None` where it overflows.
/// `within` cuts the bounds to a box first, where the caller keeps only the particles inside
/// it (a case keeps a body's wall particles inside its tank, so a hull on the tank's side wall
/// or symmetry plane is half a hull); a shape outside the box gives 0.
pub fn solid_particle_bound(
    shape: &dyn Shape3,
    dp: Real,
    within: Option<(Vector<3>, Vector<3>)>,
) -> Option<u64> {
    let (mut lo, mut hi) = shape.bounds();
    if let Some((a, b)) = within {
        lo = lo.sup(&a);
        hi = hi.inf(&b);
        if (0..3).any(|k| lo[k] > hi[k]) {
            return Some(0);
        }
    }
    let pad = Vector::<3>::repeat(dp);
    crate::box_points(&(lo - pad), &(hi + pad), dp).map(|n| n as u64)
}
