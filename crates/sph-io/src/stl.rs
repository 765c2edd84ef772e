//! STL surface meshes (binary or ASCII), read and written with `stl_io`: a closed hull from a
//! CAD tool becomes a body (`sph_geometry::MeshSolid`), and a shape the project knows
//! analytically can be written out for other tools.

use crate::{at, write_atomically, IoError};
use std::fs::File;
use std::io::BufReader;
use std::path::Path;

/// A triangle mesh: vertex coordinates (m) and, per triangle, three vertex indices
/// (counter-clockwise seen from outside, so the normal points out).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TriangleMesh {
    /// Vertex coordinates, m.
    pub vertices: Vec<[f64; 3]>,
    /// Vertex indices of each triangle.
    pub triangles: Vec<[u32; 3]>,
}

/// Reads an STL file (binary or ASCII). Shared corners are merged into one vertex, as
/// `stl_io` indexes them; the error names the file and what is wrong (not an STL, an index
/// out of range, no triangle, a coordinate that is not finite).
pub fn read_stl(path: &Path) -> Result<TriangleMesh, IoError> {
    let file = File::open(path).map_err(at(path))?;
    let mesh = stl_io::read_stl(&mut BufReader::new(file))
        .map_err(|e| IoError::format(path, format!("not a readable STL file: {e}")))?;
    mesh.validate().map_err(|e| IoError::format(path, format!("an invalid mesh: {e}")))?;
    if mesh.faces.is_empty() {
        return Err(IoError::format(path, "no triangle"));
    }
    if mesh.vertices.len() > u32::MAX as usize {
        return Err(IoError::format(
            path,
            format!("{} vertices, at most {} allowed", mesh.vertices.len(), u32::MAX),
        ));
    }
    let mut vertices = Vec::with_capacity(mesh.vertices.len());
    for (k, v) in mesh.vertices.iter().enumerate() {
        if !v.0.iter().all(|c| c.is_finite()) {
            return Err(IoError::format(
                path,
                format!("vertex {k} has the coordinates {:?}, finite ones expected", v.0),
            ));
        }
        vertices.push([v.0[0] as f64, v.0[1] as f64, v.0[2] as f64]);
    }
    let mut triangles = Vec::with_capacity(mesh.faces.len());
    for (k, f) in mesh.faces.iter().enumerate() {
        if f.vertices.iter().any(|&i| i >= vertices.len()) {
            return Err(IoError::format(
                path,
                format!("triangle {k} names a vertex beyond the {} there are", vertices.len()),
            ));
        }
        triangles.push(f.vertices.map(|i| i as u32));
    }
    Ok(TriangleMesh { vertices, triangles })
}

/// Writes a binary STL file (coordinates in single precision, as the format has them), each
/// triangle with its outward normal from its vertex order; written to a temporary file and
/// renamed.
pub fn write_stl(path: &Path, mesh: &TriangleMesh) -> Result<(), IoError> {
    let mut triangles = Vec::with_capacity(mesh.triangles.len());
    for (k, t) in mesh.triangles.iter().enumerate() {
        let p = t.map(|i| mesh.vertices.get(i as usize).copied());
        let [Some(a), Some(b), Some(c)] = p else {
            return Err(IoError::format(
                path,
                format!("triangle {k} names a vertex beyond the {} there are", mesh.vertices.len()),
            ));
        };
        let (u, v) = ([b[0] - a[0], b[1] - a[1], b[2] - a[2]], [c[0] - a[0], c[1] - a[1], c[2] - a[2]]);
        let n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt().max(f64::MIN_POSITIVE);
        let f = |x: [f64; 3]| stl_io::Vertex::new(x.map(|c| c as f32));
        triangles.push(stl_io::Triangle { normal: f(n.map(|c| c / len)), vertices: [f(a), f(b), f(c)] });
    }
    write_atomically(path, |w| stl_io::write_stl(w, triangles.iter())).map_err(at(path))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tetrahedron written and read back: the same vertices (to single precision) and
    /// triangles; a file that is not an STL names itself.
    #[test]
    fn a_mesh_round_trips_and_garbage_is_refused() {
        let dir = std::env::temp_dir().join(format!("sph-io-stl-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mesh = TriangleMesh {
            vertices: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        };
        let path = dir.join("tet.stl");
        write_stl(&path, &mesh).unwrap();
        let back = read_stl(&path).unwrap();
        assert_eq!(back.triangles.len(), 4);
        assert_eq!(back.vertices.len(), 4, "shared corners are merged");
        for t in 0..4 {
            for c in 0..3 {
                let (a, b) = (
                    mesh.vertices[mesh.triangles[t][c] as usize],
                    back.vertices[back.triangles[t][c] as usize],
                );
                assert_eq!(a, b);
            }
        }
        let bad = dir.join("bad.stl");
        std::fs::write(&bad, b"solid nothing here\nfacet broken").unwrap();
        let e = read_stl(&bad).unwrap_err().to_string();
        assert!(e.contains("bad.stl"), "{e}");
        let e = read_stl(&dir.join("missing.stl")).unwrap_err().to_string();
        assert!(e.contains("missing.stl"), "{e}");
        let broken = TriangleMesh { vertices: vec![[0.0; 3]], triangles: vec![[0, 1, 2]] };
        assert!(write_stl(&dir.join("broken.stl"), &broken).unwrap_err().to_string().contains("triangle 0"));
        std::fs::remove_dir_all(&dir).ok();
    }
}
