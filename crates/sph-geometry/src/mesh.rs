//! A closed triangulated surface as a 3D body ([`MeshSolid`]): the hull of an STL file. The
//! point-to-mesh distance and the inside test come from `parry3d-f64` (a BVH over the
//! triangles, and the angle-weighted pseudo-normals of Baerentzen & Aanaes for the sign),
//! not from code of our own.

use crate::solid::Shape3;
use crate::GeometryError;
use parry3d_f64::math::Vector as PVector;
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::{TriMesh, TriMeshFlags};
use sph_core::{Real, Vector};

/// A closed, consistently oriented triangle mesh (normals out of the body).
#[derive(Clone)]
pub struct MeshSolid {
    mesh: TriMesh,
    bounds: (Vector<3>, Vector<3>),
    volume: Real,
    label: String,
}

impl std::fmt::Debug for MeshSolid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MeshSolid")
            .field("triangles", &self.mesh.num_triangles())
            .field("bounds", &self.bounds)
            .field("volume", &self.volume)
            .field("label", &self.label)
            .finish()
    }
}

impl MeshSolid {
    /// The body enclosed by `triangles` over `vertices` (m), each triangle counter-clockwise
    /// seen from outside, corners shared by index (an STL read by `sph_io::read_stl` has its
    /// equal corners merged). Refused, with what is wrong: no triangle, an index beyond the
    /// vertices, a coordinate that is not finite, a surface that is not closed and
    /// consistently oriented (every directed edge must occur once and its reverse once: the
    /// inside test of parry's pseudo-normals needs that), or one turned inside out (negative
    /// enclosed volume).
    pub fn new(vertices: &[[Real; 3]], triangles: &[[u32; 3]], label: &str) -> Result<Self, GeometryError> {
        let bad = |m: String| GeometryError::InvalidShape(format!("{label}: {m}"));
        if triangles.is_empty() {
            return Err(bad("no triangle".into()));
        }
        if let Some(v) = vertices.iter().find(|v| !v.iter().all(|c| c.is_finite())) {
            return Err(bad(format!("vertex {v:?}: finite coordinates expected")));
        }
        if let Some((k, t)) =
            triangles.iter().enumerate().find(|(_, t)| t.iter().any(|&i| i as usize >= vertices.len()))
        {
            return Err(bad(format!(
                "triangle {k} {t:?} names a vertex beyond the {} there are",
                vertices.len()
            )));
        }
        check_closed(triangles).map_err(bad)?;
        let v = |i: u32| Vector::<3>::from(vertices[i as usize]);
        // Divergence theorem: the volume is the sum of the signed tetrahedra on the origin.
        let volume: Real = triangles.iter().map(|t| v(t[0]).dot(&v(t[1]).cross(&v(t[2]))) / 6.0).sum();
        if volume.is_nan() || volume <= 0.0 {
            return Err(bad(format!(
                "enclosed volume {volume} m^3: a closed surface with outward (counter-clockwise) triangles expected"
            )));
        }
        let points: Vec<PVector> = vertices.iter().map(|p| PVector::new(p[0], p[1], p[2])).collect();
        let mesh = TriMesh::with_flags(
            points,
            triangles.to_vec(),
            TriMeshFlags::ORIENTED | TriMeshFlags::MERGE_DUPLICATE_VERTICES,
        )
        .map_err(|e| bad(format!("not a triangle mesh: {e}")))?;
        if mesh.pseudo_normals().is_none() {
            return Err(bad("not a closed, consistently oriented surface (no pseudo-normals)".into()));
        }
        let mut lo = Vector::<3>::repeat(Real::INFINITY);
        let mut hi = Vector::<3>::repeat(Real::NEG_INFINITY);
        for p in vertices {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        Ok(Self { mesh, bounds: (lo, hi), volume, label: label.to_string() })
    }

    /// The number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.mesh.num_triangles()
    }
}

impl Shape3 for MeshSolid {
    fn signed_distance(&self, x: &Vector<3>) -> Real {
        let p = PVector::new(x[0], x[1], x[2]);
        let proj = self.mesh.project_local_point(p, false);
        let d = (p - proj.point).length();
        if proj.is_inside {
            -d
        } else {
            d
        }
    }

    fn closest_point(&self, x: &Vector<3>) -> Vector<3> {
        let proj = self.mesh.project_local_point(PVector::new(x[0], x[1], x[2]), false);
        Vector::<3>::new(proj.point.x, proj.point.y, proj.point.z)
    }

    fn bounds(&self) -> (Vector<3>, Vector<3>) {
        self.bounds
    }

    fn volume(&self) -> Real {
        self.volume
    }

    fn label(&self) -> String {
        format!("{} ({} triangles)", self.label, self.mesh.num_triangles())
    }
}

/// Whether every directed edge of `triangles` occurs exactly once and its reverse exactly once
/// (a closed, consistently oriented 2-manifold, up to pinched vertices); the error names the
/// first edge that does not.
fn check_closed(triangles: &[[u32; 3]]) -> Result<(), String> {
    let mut edges: std::collections::HashMap<(u32, u32), u32> = std::collections::HashMap::new();
    for t in triangles {
        for e in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            if e.0 == e.1 {
                return Err(format!("triangle {t:?} repeats a corner"));
            }
            *edges.entry(e).or_insert(0) += 1;
        }
    }
    let mut sorted: Vec<_> = edges.iter().collect();
    sorted.sort_unstable();
    for (&(a, b), &n) in sorted {
        let back = edges.get(&(b, a)).copied().unwrap_or(0);
        if n != 1 || back != 1 {
            return Err(format!(
                "edge {a} -> {b} occurs {n} times and {b} -> {a} {back} times: a closed surface with \
                 consistently oriented triangles has each once"
            ));
        }
    }
    Ok(())
}
