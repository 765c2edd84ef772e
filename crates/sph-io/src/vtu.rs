//! VTK XML snapshots of particle sets for ParaView: the writer of `.vtu` files and of the
//! `.pvd` collection of a run (the reader is in `vtu_read`).
//!
//! [`write_vtu`] writes one time step as an UnstructuredGrid file (`.vtu`): every particle is
//! a point with one `VTK_VERTEX` cell, and every particle field is a point-data array. The
//! arrays are stored as raw little-endian binary in an `<AppendedData encoding="raw">` block
//! (each array preceded by its byte count as a `UInt64`), which is compact and fast to write
//! and read. [`PvdSeries`] keeps a ParaView collection file (`.pvd`) that lists the time steps
//! written so far, so a series can be opened as one animated data set.
//!
//! Both files are written to `<name>.tmp` first and then renamed over the target, so a run
//! that stops (or crashes) mid-write never leaves a truncated file behind: the target is
//! either the previous complete version or the new complete version. (The data is not
//! `fsync`ed: this guards against a stopped process, not against a power cut.)
//!
//! Units are those of [`ParticleSet`]: positions in m, velocities in m/s, densities in
//! kg/m^3, pressures in Pa, masses in kg (kg per metre of span in 2D), smoothing lengths in
//! m, time in s.

use std::fmt::Write as _;
use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use crate::{at, format_real, write_atomically, IoError};
use sph_core::{ParticleId, ParticleKind, ParticleSet, Real, Vector};

/// `VTK_VERTEX`, the VTK cell type of a single point.
const VTK_VERTEX: u8 = 1;

/// Names of the built-in point-data arrays; an extra field with one of these names is
/// written with the suffix `_extra` so that no two arrays share a name.
const BUILTIN_NAMES: [&str; 7] =
    ["velocity", "density", "pressure", "mass", "smoothing_length", "kind", "id"];

/// The data of one array of the appended block.
enum Data<'a, const D: usize> {
    /// A D-vector per particle, written with 3 components (zero-padded in 2D).
    Vectors(&'a [Vector<D>]),
    /// One `Float64` per entry.
    Scalars(&'a [Real]),
    /// Particle kinds as `UInt8` codes.
    Kinds(&'a [ParticleKind]),
    /// Particle ids as `UInt64`.
    Ids(&'a [ParticleId]),
    /// `0, 1, .., n-1` as `Int64` (cell connectivity).
    Connectivity(usize),
    /// `1, 2, .., n` as `Int64` (cell offsets).
    Offsets(usize),
    /// `n` times `VTK_VERTEX` as `UInt8` (cell types).
    Types(usize),
}

impl<const D: usize> Data<'_, D> {
    /// VTK type name, number of components.
    fn vtk_type(&self) -> (&'static str, usize) {
        match self {
            Data::Vectors(_) => ("Float64", 3),
            Data::Scalars(_) => ("Float64", 1),
            Data::Kinds(_) | Data::Types(_) => ("UInt8", 1),
            Data::Ids(_) => ("UInt64", 1),
            Data::Connectivity(_) | Data::Offsets(_) => ("Int64", 1),
        }
    }

    /// Size of the binary payload in bytes (without the 8-byte header).
    fn byte_len(&self) -> u64 {
        let n = match self {
            Data::Vectors(v) => 3 * 8 * v.len(),
            Data::Scalars(v) => 8 * v.len(),
            Data::Kinds(v) => v.len(),
            Data::Ids(v) => 8 * v.len(),
            Data::Connectivity(n) | Data::Offsets(n) => 8 * n,
            Data::Types(n) => *n,
        };
        n as u64
    }

    /// Writes the header (byte count, `UInt64`) and the payload, little-endian.
    fn write_to(&self, w: &mut impl Write) -> io::Result<()> {
        w.write_all(&self.byte_len().to_le_bytes())?;
        match self {
            Data::Vectors(v) => {
                for p in *v {
                    for k in 0..3 {
                        let c = if k < D { p[k] } else { 0.0 };
                        w.write_all(&c.to_le_bytes())?;
                    }
                }
            }
            Data::Scalars(v) => {
                for x in *v {
                    w.write_all(&x.to_le_bytes())?;
                }
            }
            Data::Kinds(v) => {
                for k in *v {
                    w.write_all(&[k.code()])?;
                }
            }
            Data::Ids(v) => {
                for id in *v {
                    w.write_all(&id.0.to_le_bytes())?;
                }
            }
            Data::Connectivity(n) => {
                for i in 0..*n as i64 {
                    w.write_all(&i.to_le_bytes())?;
                }
            }
            Data::Offsets(n) => {
                for i in 1..=*n as i64 {
                    w.write_all(&i.to_le_bytes())?;
                }
            }
            Data::Types(n) => {
                // Write in chunks rather than byte by byte.
                let chunk = [VTK_VERTEX; 4096];
                let mut left = *n;
                while left > 0 {
                    let m = left.min(chunk.len());
                    w.write_all(&chunk[..m])?;
                    left -= m;
                }
            }
        }
        Ok(())
    }
}

/// One `<DataArray>` of the file: its name and data.
struct Array<'a, const D: usize> {
    name: String,
    data: Data<'a, D>,
}

/// Writes one time step of `particles` as a VTK XML UnstructuredGrid file (`.vtu`).
///
/// The file holds:
/// - the points: particle positions in m, always with 3 components (z = 0 in 2D);
/// - one `VTK_VERTEX` cell per particle;
/// - point-data arrays `velocity` (m/s, 3 components), `density` (kg/m^3), `pressure` (Pa),
///   `mass` (kg; kg/m in 2D), `smoothing_length` (m), `kind` (`UInt8`: 0 fluid, 1 boundary,
///   2 buffer), `id` (`UInt64`), then every extra scalar field (1 component) and every extra
///   vector field (3 components) of the set under its own name (with `_extra` appended if
///   that name is one of the built-in array names);
/// - a field-data array `TimeValue` holding `time` in s, which ParaView uses as the time of
///   the file when it is opened on its own.
///
/// Floating-point arrays are `Float64`, so every value round-trips exactly. The binary data
/// is in a raw appended block with `UInt64` headers. The file is written to `path` with
/// `.tmp` appended and then renamed to `path`, so an interrupted write never leaves a
/// truncated `path`. The parent directory must exist.
///
/// # Errors
/// Any I/O error from creating, writing or renaming the file; the temporary file is removed
/// (best effort) on failure.
pub fn write_vtu<const D: usize>(path: &Path, particles: &ParticleSet<D>, time: Real) -> Result<(), IoError> {
    write_vtu_io(path, particles, time).map_err(at(path))
}

/// The point data arrays of a snapshot, in the order the file holds them.
fn point_arrays<const D: usize>(particles: &ParticleSet<D>) -> Vec<Array<'_, D>> {
    let extra_name = |name: &str| {
        if BUILTIN_NAMES.contains(&name) {
            format!("{name}_extra")
        } else {
            name.to_string()
        }
    };
    let mut point_data: Vec<Array<'_, D>> = vec![
        Array { name: "velocity".into(), data: Data::Vectors(particles.velocities()) },
        Array { name: "density".into(), data: Data::Scalars(particles.densities()) },
        Array { name: "pressure".into(), data: Data::Scalars(particles.pressures()) },
        Array { name: "mass".into(), data: Data::Scalars(particles.masses()) },
        Array { name: "smoothing_length".into(), data: Data::Scalars(particles.smoothing_lengths()) },
        Array { name: "kind".into(), data: Data::Kinds(particles.kinds()) },
        Array { name: "id".into(), data: Data::Ids(particles.ids()) },
    ];
    for (name, values) in particles.scalar_fields() {
        point_data.push(Array { name: extra_name(name), data: Data::Scalars(values) });
    }
    for (name, values) in particles.vector_fields() {
        point_data.push(Array { name: extra_name(name), data: Data::Vectors(values) });
    }
    point_data
}

/// Writes a parallel snapshot (`.pvtu`): the list of the pieces (`.vtu` files, one per rank,
/// named relative to the `.pvtu`'s folder) that ParaView opens as one data set, with the
/// arrays of `template` (a set with the fields every piece has). Written atomically, as
/// [`write_vtu`]. The time of the snapshot is in each piece and in the series that lists it.
pub fn write_pvtu<const D: usize>(
    path: &Path,
    template: &ParticleSet<D>,
    pieces: &[String],
) -> Result<(), IoError> {
    let mut xml = String::with_capacity(1024);
    xml.push_str("<?xml version=\"1.0\"?>\n");
    xml.push_str(
        "<VTKFile type=\"PUnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n",
    );
    xml.push_str("  <PUnstructuredGrid GhostLevel=\"0\">\n");
    // The time of the snapshot is in each piece and in the series (.pvd) that lists it.
    xml.push_str("    <PPointData Scalars=\"density\" Vectors=\"velocity\">\n");
    let tag = |xml: &mut String, a: &Array<'_, D>, named: bool| {
        let (ty, comps) = a.data.vtk_type();
        let _ = write!(xml, "      <PDataArray type=\"{ty}\"");
        if named {
            let _ = write!(xml, " Name=\"{}\"", escape_xml(&a.name));
        }
        if comps > 1 {
            let _ = write!(xml, " NumberOfComponents=\"{comps}\"");
        }
        xml.push_str("/>\n");
    };
    for a in &point_arrays(template) {
        tag(&mut xml, a, true);
    }
    xml.push_str("    </PPointData>\n    <PPoints>\n");
    tag(&mut xml, &Array { name: "Points".into(), data: Data::Vectors(template.positions()) }, false);
    xml.push_str("    </PPoints>\n");
    for piece in pieces {
        let _ = writeln!(xml, "    <Piece Source=\"{}\"/>", escape_xml(piece));
    }
    xml.push_str("  </PUnstructuredGrid>\n</VTKFile>\n");
    write_atomically(path, |w| w.write_all(xml.as_bytes())).map_err(at(path))
}

fn write_vtu_io<const D: usize>(path: &Path, particles: &ParticleSet<D>, time: Real) -> io::Result<()> {
    let n = particles.len();
    let point_data = point_arrays(particles);
    let points = Array { name: "Points".into(), data: Data::Vectors(particles.positions()) };
    let cells = [
        Array { name: "connectivity".into(), data: Data::Connectivity(n) },
        Array { name: "offsets".into(), data: Data::Offsets(n) },
        Array { name: "types".into(), data: Data::Types(n) },
    ];

    // XML header; offsets count from the byte after the `_` marker.
    let mut offset: u64 = 0;
    let mut array_tag = |xml: &mut String, a: &Array<'_, D>| {
        let (ty, comps) = a.data.vtk_type();
        let _ = write!(xml, "        <DataArray type=\"{ty}\" Name=\"{}\"", escape_xml(&a.name));
        if comps > 1 {
            let _ = write!(xml, " NumberOfComponents=\"{comps}\"");
        }
        let _ = writeln!(xml, " format=\"appended\" offset=\"{offset}\"/>");
        offset += 8 + a.data.byte_len();
    };
    let mut xml = String::with_capacity(2048);
    xml.push_str("<?xml version=\"1.0\"?>\n");
    xml.push_str(
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n",
    );
    xml.push_str("  <UnstructuredGrid>\n");
    xml.push_str("    <FieldData>\n");
    let _ = writeln!(
        xml,
        "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">{}</DataArray>",
        format_real(time)
    );
    xml.push_str("    </FieldData>\n");
    let _ = writeln!(xml, "    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">");
    xml.push_str("      <PointData Scalars=\"density\" Vectors=\"velocity\">\n");
    for a in &point_data {
        array_tag(&mut xml, a);
    }
    xml.push_str("      </PointData>\n");
    xml.push_str("      <Points>\n");
    array_tag(&mut xml, &points);
    xml.push_str("      </Points>\n");
    xml.push_str("      <Cells>\n");
    for a in &cells {
        array_tag(&mut xml, a);
    }
    xml.push_str("      </Cells>\n");
    xml.push_str("    </Piece>\n");
    xml.push_str("  </UnstructuredGrid>\n");
    xml.push_str("  <AppendedData encoding=\"raw\">\n   _");

    write_atomically(path, |w| {
        w.write_all(xml.as_bytes())?;
        for a in point_data.iter().chain(std::iter::once(&points)).chain(cells.iter()) {
            a.data.write_to(w)?;
        }
        w.write_all(b"\n  </AppendedData>\n</VTKFile>\n")
    })
}

/// A ParaView collection file (`.pvd`) listing the `.vtu` files of a run with their times.
///
/// The collection is rewritten (to a temporary file, then renamed) after every
/// [`add`](PvdSeries::add), so the series written so far stays readable if the run stops.
/// File names are stored relative to the directory of the `.pvd` file.
#[derive(Debug, Clone)]
pub struct PvdSeries {
    path: PathBuf,
    entries: Vec<(Real, String)>,
}

impl PvdSeries {
    /// Starts a new, empty series `dir/name.pvd`, creating `dir` if needed and writing the
    /// empty collection at once (so an unwritable directory is reported here). An existing
    /// file of that name is replaced.
    ///
    /// # Errors
    /// Any I/O error from creating the directory or writing the file.
    pub fn new(dir: &Path, name: &str) -> Result<Self, IoError> {
        fs::create_dir_all(dir).map_err(at(dir))?;
        let series = Self { path: dir.join(format!("{name}.pvd")), entries: Vec::new() };
        series.write()?;
        Ok(series)
    }

    /// Continues the series `dir/name.pvd` of a restarted run with the `entries` it had when
    /// its checkpoint was taken, rewriting the file with them (snapshots written after the
    /// checkpoint are dropped from it and written again).
    ///
    /// # Errors
    /// Any I/O error from writing the file.
    pub fn resume(dir: &Path, name: &str, entries: Vec<(Real, String)>) -> Result<Self, IoError> {
        let series = Self { path: dir.join(format!("{name}.pvd")), entries };
        series.write()?;
        Ok(series)
    }

    /// Records that `vtu_file_name` (relative to the directory of the `.pvd` file) holds the
    /// state at `time` (s), and rewrites the collection file.
    ///
    /// # Errors
    /// Any I/O error from writing the file; the entry stays recorded and is written by the
    /// next successful call.
    pub fn add(&mut self, time: Real, vtu_file_name: &str) -> Result<(), IoError> {
        self.entries.push((time, vtu_file_name.to_string()));
        self.write()
    }

    /// Path of the `.pvd` file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The recorded (time in s, file name) entries, in the order they were added.
    pub fn entries(&self) -> &[(Real, String)] {
        &self.entries
    }

    fn write(&self) -> Result<(), IoError> {
        let mut xml = String::with_capacity(128 + 80 * self.entries.len());
        xml.push_str("<?xml version=\"1.0\"?>\n");
        xml.push_str("<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
        xml.push_str("  <Collection>\n");
        for (time, file) in &self.entries {
            let _ = writeln!(
                xml,
                "    <DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}\"/>",
                format_real(*time),
                escape_xml(file)
            );
        }
        xml.push_str("  </Collection>\n");
        xml.push_str("</VTKFile>\n");
        write_atomically(&self.path, |w| w.write_all(xml.as_bytes())).map_err(at(&self.path))
    }
}

/// Escapes the five XML special characters for use in an attribute value.
fn escape_xml(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            _ => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{format_real, read_pvd, read_vtu, VtuFile};
    use sph_core::NewParticle;

    /// A fresh empty directory under the system temp dir.
    fn temp_dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("sph-io-vtu-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    fn set<const D: usize>(n: usize) -> ParticleSet<D> {
        let mut s = ParticleSet::<D>::new();
        let f = s.add_scalar_field("tag").unwrap();
        let g = s.add_vector_field("force").unwrap();
        for i in 0..n {
            let x = i as Real;
            let mut position = Vector::<D>::zeros();
            let mut velocity = Vector::<D>::zeros();
            for k in 0..D {
                position[k] = 0.1 * x + k as Real + 1.0 / 3.0;
                velocity[k] = -x * (k as Real + 1.0);
            }
            s.push(NewParticle {
                position,
                velocity,
                mass: 0.01 * (x + 1.0),
                density: 1000.0 + x / 7.0,
                pressure: 5.0 * x,
                smoothing_length: 0.013,
                kind: if i % 3 == 0 { ParticleKind::Boundary } else { ParticleKind::Fluid },
            });
            s.scalar_mut(f)[i] = x * x;
            s.vector_mut(g)[i][0] = 2.0 * x;
        }
        // Make the ids non-trivial.
        s.remove_where(|i| i == 1);
        s
    }

    /// The head of a .vtu (the XML before the appended block) and the file as the reader sees
    /// it; checks that the arrays are contiguous and the last ends where the closing tags begin.
    struct Parsed {
        head: String,
        file: VtuFile,
    }

    fn parse(path: &Path) -> Parsed {
        let bytes = fs::read(path).unwrap();
        let marker = b"<AppendedData encoding=\"raw\">";
        let pos = bytes.windows(marker.len()).position(|w| w == marker).expect("appended block");
        let head = String::from_utf8(bytes[..pos].to_vec()).unwrap();
        let underscore = pos + bytes[pos..].iter().position(|&b| b == b'_').unwrap();
        let data = &bytes[underscore + 1..];
        let tail = b"\n  </AppendedData>\n</VTKFile>\n";
        assert!(bytes.ends_with(tail));
        let file = VtuFile::read(path).unwrap();
        let used: usize = file.array_names().map(|n| 8 + file.raw(n).unwrap().2.len()).sum();
        assert_eq!(data.len(), used + tail.len());
        Parsed { head, file }
    }

    impl Parsed {
        fn names(&self) -> Vec<&str> {
            self.file.array_names().collect()
        }
        fn array(&self, name: &str) -> (&str, usize, &[u8]) {
            self.file.raw(name).unwrap_or_else(|e| panic!("array {name}: {e}"))
        }
        fn f64s(&self, name: &str) -> Vec<f64> {
            self.file.f64s(name).unwrap()
        }
        fn u64s(&self, name: &str) -> Vec<u64> {
            self.file.u64s(name).unwrap()
        }
    }

    fn check_round_trip<const D: usize>(s: &ParticleSet<D>, path: &Path, time: Real) {
        write_vtu(path, s, time).unwrap();
        let p = parse(path);
        let n = s.len();
        assert!(p.head.starts_with("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\""));
        assert!(p.head.contains("byte_order=\"LittleEndian\" header_type=\"UInt64\""));
        assert!(p.head.contains(&format!("<Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">")));
        assert!(p.head.contains(&format!(
            "Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">{}</DataArray>",
            format_real(time)
        )));
        let names = p.names();
        assert_eq!(
            names,
            [
                "velocity",
                "density",
                "pressure",
                "mass",
                "smoothing_length",
                "kind",
                "id",
                "tag",
                "force",
                "Points",
                "connectivity",
                "offsets",
                "types"
            ]
        );
        // Positions: 3 components, z = 0 in 2D, exact.
        let (_, comps, _) = p.array("Points");
        assert_eq!(comps, 3);
        let pts = p.f64s("Points");
        assert_eq!(pts.len(), 3 * n);
        for (i, x) in s.positions().iter().enumerate() {
            for k in 0..3 {
                let expected = if k < D { x[k] } else { 0.0 };
                assert_eq!(pts[3 * i + k].to_bits(), expected.to_bits());
            }
        }
        let vel = p.f64s("velocity");
        assert_eq!(vel[3 * (n - 1)], s.velocities()[n - 1][0]);
        assert_eq!(p.f64s("density"), s.densities());
        assert_eq!(p.f64s("pressure"), s.pressures());
        assert_eq!(p.f64s("mass"), s.masses());
        assert_eq!(p.f64s("smoothing_length"), s.smoothing_lengths());
        assert_eq!(p.f64s("tag"), s.scalar(s.scalar_field("tag").unwrap()));
        let force = p.f64s("force");
        assert_eq!(force.len(), 3 * n);
        assert_eq!(force[3 * (n - 1)], s.vector(s.vector_field("force").unwrap())[n - 1][0]);
        let ids: Vec<u64> = s.ids().iter().map(|i| i.0).collect();
        assert_eq!(p.u64s("id"), ids);
        let (ty, _, kinds) = p.array("kind");
        assert_eq!(ty, "UInt8");
        let expected: Vec<u8> = s.kinds().iter().map(|k| k.code()).collect();
        assert_eq!(kinds, expected.as_slice());
        assert_eq!(p.u64s("connectivity"), (0..n as u64).collect::<Vec<_>>());
        assert_eq!(p.u64s("offsets"), (1..=n as u64).collect::<Vec<_>>());
        assert_eq!(p.array("types").2, vec![VTK_VERTEX; n].as_slice());
        // No temporary left behind.
        let mut tmp = path.as_os_str().to_owned();
        tmp.push(".tmp");
        assert!(!Path::new(&tmp).exists());
    }

    #[test]
    fn vtu_2d_round_trips() {
        let dir = temp_dir("2d");
        let s = set::<2>(20);
        check_round_trip(&s, &dir.join("a.vtu"), 0.125);
        // Overwriting an existing file works.
        check_round_trip(&s, &dir.join("a.vtu"), 1.0e-9);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn vtu_3d_round_trips() {
        let dir = temp_dir("3d");
        let s = set::<3>(9);
        check_round_trip(&s, &dir.join("b.vtu"), 2.5);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn vtu_reads_back_what_was_written() {
        let dir = temp_dir("read");
        let s = set::<2>(20);
        write_vtu(&dir.join("a.vtu"), &s, 0.375).unwrap();
        let (t, r) = read_vtu::<2>(&dir.join("a.vtu")).unwrap();
        assert_eq!(t, 0.375);
        assert_eq!(r.len(), s.len());
        assert_eq!(r.positions(), s.positions());
        assert_eq!(r.velocities(), s.velocities());
        assert_eq!(r.densities(), s.densities());
        assert_eq!(r.pressures(), s.pressures());
        assert_eq!(r.masses(), s.masses());
        assert_eq!(r.smoothing_lengths(), s.smoothing_lengths());
        assert_eq!(r.kinds(), s.kinds());
        let s3 = set::<3>(7);
        write_vtu(&dir.join("b.vtu"), &s3, 2.0).unwrap();
        assert_eq!(read_vtu::<3>(&dir.join("b.vtu")).unwrap().1.positions(), s3.positions());
        // A 3D file with z != 0 is not a 2D set.
        assert!(read_vtu::<2>(&dir.join("b.vtu")).is_err());
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_cut_or_foreign_vtu_is_an_error_not_a_panic() {
        let dir = temp_dir("cut");
        let s = set::<2>(20);
        let path = dir.join("a.vtu");
        write_vtu(&path, &s, 0.0).unwrap();
        let bytes = fs::read(&path).unwrap();
        for keep in [bytes.len() / 2, bytes.len() - 40, 100] {
            fs::write(&path, &bytes[..keep]).unwrap();
            let e = read_vtu::<2>(&path).unwrap_err();
            assert!(matches!(e, IoError::Format { .. }), "{e}");
            assert!(e.to_string().contains("a.vtu"), "{e}");
        }
        fs::write(&path, "<VTKFile type=\"UnstructuredGrid\"><Piece NumberOfPoints=\"1\"/></VTKFile>")
            .unwrap();
        assert!(read_vtu::<2>(&path).unwrap_err().to_string().contains("little-endian"));
        fs::write(
            &path,
            "<VTKFile type=\"UnstructuredGrid\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\
             <Piece NumberOfPoints=\"1\"/></VTKFile>",
        )
        .unwrap();
        assert!(read_vtu::<2>(&path).unwrap_err().to_string().contains("AppendedData"));
        fs::write(&path, "<VTKFile type=\"Collection\"><Piece NumberOfPoints=\"1\"/></VTKFile>").unwrap();
        assert!(read_vtu::<2>(&path).unwrap_err().to_string().contains("UnstructuredGrid"));
        fs::write(&path, "<VTKFile <<<").unwrap();
        assert!(read_vtu::<2>(&path).unwrap_err().to_string().contains("XML"));
        assert!(read_vtu::<2>(&dir.join("missing.vtu")).is_err());
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn pvd_reads_back_its_entries() {
        let dir = temp_dir("pvd-read");
        let mut pvd = PvdSeries::new(&dir, "run").unwrap();
        pvd.add(0.0, "vtk/a.vtu").unwrap();
        pvd.add(0.25, "vtk/b.vtu").unwrap();
        let entries = read_pvd(pvd.path()).unwrap();
        assert_eq!(entries, vec![(0.0, dir.join("vtk/a.vtu")), (0.25, dir.join("vtk/b.vtu"))]);
        fs::write(pvd.path(), "<DataSet file=\"x.vtu\"/>").unwrap();
        assert!(read_pvd(pvd.path()).is_err());
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn vtu_of_an_empty_set_is_valid() {
        let dir = temp_dir("empty");
        let s = ParticleSet::<2>::new();
        write_vtu(&dir.join("e.vtu"), &s, 0.0).unwrap();
        let p = parse(&dir.join("e.vtu"));
        assert!(p.head.contains("<Piece NumberOfPoints=\"0\" NumberOfCells=\"0\">"));
        assert!(p.names().iter().all(|n| p.array(n).2.is_empty()));
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn extra_field_with_a_builtin_name_is_renamed() {
        let dir = temp_dir("rename");
        let mut s = set::<2>(3);
        s.add_scalar_field("density").unwrap();
        write_vtu(&dir.join("r.vtu"), &s, 0.0).unwrap();
        let p = parse(&dir.join("r.vtu"));
        assert_eq!(p.names().iter().filter(|n| **n == "density").count(), 1);
        assert_eq!(p.f64s("density_extra"), vec![0.0; s.len()]);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn write_error_is_returned_not_panicked() {
        let dir = temp_dir("err");
        let s = set::<2>(3);
        let e = write_vtu(&dir.join("missing").join("x.vtu"), &s, 0.0);
        assert!(e.is_err());
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn pvd_lists_the_time_steps() {
        let dir = temp_dir("pvd").join("series");
        let mut pvd = PvdSeries::new(&dir, "run").unwrap();
        assert_eq!(pvd.path(), dir.join("run.pvd"));
        let empty = fs::read_to_string(pvd.path()).unwrap();
        assert!(empty.contains("<Collection>\n  </Collection>"));
        let s = set::<2>(4);
        let times = [0.0, 0.05, 0.1, 1.0e-9];
        for (k, &t) in times.iter().enumerate() {
            let name = format!("run_{k:04}.vtu");
            write_vtu(&dir.join(&name), &s, t).unwrap();
            pvd.add(t, &name).unwrap();
            // Readable after every addition.
            let text = fs::read_to_string(pvd.path()).unwrap();
            assert!(text.starts_with("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\""));
            assert!(text.trim_end().ends_with("</VTKFile>"));
            let listed = read_pvd(pvd.path()).unwrap();
            assert_eq!(listed.len(), k + 1);
            let expected: Vec<(Real, PathBuf)> =
                pvd.entries().iter().map(|(t, f)| (*t, dir.join(f))).collect();
            assert_eq!(listed, expected);
            for (t2, f) in &listed {
                assert!(f.exists());
                assert!(times.contains(t2));
            }
        }
        fs::remove_dir_all(dir.parent().unwrap()).unwrap();
    }

    #[test]
    fn xml_specials_are_escaped() {
        assert_eq!(escape_xml("a<b>&\"c'"), "a&lt;b&gt;&amp;&quot;c&apos;");
    }

    #[test]
    fn reals_format_round_trip() {
        for x in [0.0, -0.0, 1.0, 0.1, 1.0 / 3.0, 1e-12, -2.5e9, 6.02e23, Real::MIN_POSITIVE, Real::MAX] {
            let s = format_real(x);
            assert_eq!(s.parse::<Real>().unwrap().to_bits(), x.to_bits(), "{s}");
        }
    }
}
