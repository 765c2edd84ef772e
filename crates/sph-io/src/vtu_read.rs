//! Reading back the `.vtu` snapshots and the `.pvd` collection that [`crate::write_vtu`] and
//! [`crate::PvdSeries`] write, with an XML parser (quick-xml) for the head of the file.
//!
//! A `.vtu` of naval-sph is XML up to its `<AppendedData encoding="raw">` element, whose
//! content is raw little-endian binary after a `_` marker: each array is a `UInt64` byte count
//! followed by the bytes. The parser reads the XML events up to that element (the attributes
//! of `VTKFile`, `Piece` and every `DataArray`, the text of the `TimeValue` array), then the
//! binary block by the arrays' offsets. Every size and offset is checked before it is used,
//! so a cut, corrupted or foreign file is an error that names the file and what is wrong.

use crate::{at, IoError};
use quick_xml::events::{BytesStart, Event};
use quick_xml::{Reader, XmlVersion};
use sph_core::{ParticleKind, ParticleSet, Real, Vector};
use std::path::{Path, PathBuf};

/// One appended array of a `.vtu`: name, VTK type, components, payload bytes.
#[derive(Debug, Clone)]
struct Array {
    name: String,
    ty: String,
    components: usize,
    bytes: Vec<u8>,
}

/// The arrays of a `.vtu` file written by [`crate::write_vtu`], read back (raw appended
/// binary, little-endian, `UInt64` headers; other VTK files are refused with an error).
#[derive(Debug, Clone)]
pub struct VtuFile {
    path: PathBuf,
    /// The `TimeValue` of the file, s (NaN if the file has none).
    pub time: Real,
    /// Number of points (particles).
    pub points: usize,
    arrays: Vec<Array>,
}

/// A `DataArray` element of the head: its attributes, and its text for an ascii array.
#[derive(Debug, Default)]
struct ArrayTag {
    name: Option<String>,
    ty: Option<String>,
    components: Option<String>,
    format: Option<String>,
    offset: Option<String>,
}

/// The value of attribute `key` of an element.
fn attribute(e: &BytesStart<'_>, key: &str) -> Result<Option<String>, String> {
    for a in e.attributes() {
        let a = a.map_err(|err| format!("a malformed attribute in <{}>: {err}", tag_name(e)))?;
        if a.key.as_ref() == key {
            let v = a
                .normalized_value(XmlVersion::Implicit1_0)
                .map_err(|err| format!("attribute {key} of <{}>: {err}", tag_name(e)))?;
            return Ok(Some(v.into_owned()));
        }
    }
    Ok(None)
}

fn tag_name(e: &BytesStart<'_>) -> String {
    e.name().as_ref().to_string()
}

/// What the XML head of a `.vtu` says.
#[derive(Debug, Default)]
struct Head {
    points: Option<usize>,
    arrays: Vec<ArrayTag>,
    time: Option<Real>,
    /// Byte offset of the first byte after `<AppendedData ...>`.
    data_start: Option<usize>,
}

/// Reads the XML events of the head, up to the start of the raw appended block.
fn read_head(bytes: &[u8]) -> Result<Head, String> {
    let mut reader = Reader::from_reader(bytes);
    let mut head = Head::default();
    let mut in_time = false;
    loop {
        let event =
            reader.read_event().map_err(|e| format!("XML error at byte {}: {e}", reader.error_position()))?;
        match event {
            Event::Start(e) | Event::Empty(e) => match e.name().as_ref() {
                "VTKFile" => check_file_tag(&e)?,
                "Piece" => {
                    let n = attribute(&e, "NumberOfPoints")?.ok_or("<Piece> has no NumberOfPoints")?;
                    head.points =
                        Some(n.parse().map_err(|_| format!("NumberOfPoints `{n}` is not a count"))?);
                }
                "DataArray" => {
                    let tag = ArrayTag {
                        name: attribute(&e, "Name")?,
                        ty: attribute(&e, "type")?,
                        components: attribute(&e, "NumberOfComponents")?,
                        format: attribute(&e, "format")?,
                        offset: attribute(&e, "offset")?,
                    };
                    in_time =
                        tag.name.as_deref() == Some("TimeValue") && tag.format.as_deref() == Some("ascii");
                    head.arrays.push(tag);
                }
                "AppendedData" => {
                    if attribute(&e, "encoding")?.as_deref() != Some("raw") {
                        return Err("the <AppendedData> block is not raw (not written by naval-sph)".into());
                    }
                    head.data_start = Some(reader.buffer_position() as usize);
                    return Ok(head);
                }
                _ => {}
            },
            Event::Text(t) if in_time => {
                let text = t.xml10_content();
                head.time = Some(text.trim().parse().map_err(|_| format!("TimeValue `{}`", text.trim()))?);
            }
            Event::End(_) => in_time = false,
            Event::Eof => return Err("no raw <AppendedData> block (not written by naval-sph)".into()),
            _ => {}
        }
    }
}

/// The file must be a little-endian UnstructuredGrid with `UInt64` headers.
fn check_file_tag(e: &BytesStart<'_>) -> Result<(), String> {
    if attribute(e, "type")?.as_deref() != Some("UnstructuredGrid") {
        return Err("not a VTK UnstructuredGrid file".into());
    }
    if attribute(e, "byte_order")?.as_deref() != Some("LittleEndian")
        || attribute(e, "header_type")?.as_deref() != Some("UInt64")
    {
        return Err("only little-endian files with UInt64 headers are read".into());
    }
    Ok(())
}

/// The payload of the appended array at `offset` in `data`: its `UInt64` byte count, then
/// that many bytes.
fn payload<'a>(data: &'a [u8], offset: usize, name: &str) -> Result<&'a [u8], String> {
    let cut = || format!("array {name} is cut off (offset {offset}, {} bytes of data)", data.len());
    let header = data.get(offset..offset.checked_add(8).ok_or_else(cut)?).ok_or_else(cut)?;
    let len = u64::from_le_bytes(header.try_into().map_err(|_| cut())?);
    let len = usize::try_from(len).map_err(|_| cut())?;
    let start = offset + 8;
    data.get(start..start.checked_add(len).ok_or_else(cut)?).ok_or_else(cut)
}

impl VtuFile {
    /// Reads and checks a `.vtu` file.
    ///
    /// # Errors
    /// [`IoError::Io`] if the file cannot be read; [`IoError::Format`] naming the file and what
    /// is wrong with it: malformed XML, not raw appended data, a missing attribute, an array
    /// that runs past the end of the file.
    pub fn read(path: &Path) -> Result<Self, IoError> {
        let bytes = std::fs::read(path).map_err(at(path))?;
        Self::parse(path, &bytes).map_err(|m| IoError::format(path, m))
    }

    fn parse(path: &Path, bytes: &[u8]) -> Result<Self, String> {
        let head = read_head(bytes)?;
        let start = head.data_start.ok_or("no raw <AppendedData> block")?;
        let rest = &bytes[start.min(bytes.len())..];
        let underscore = rest.iter().position(|&b| b == b'_').ok_or("no `_` before the appended data")?;
        if !rest[..underscore].iter().all(u8::is_ascii_whitespace) {
            return Err("text between <AppendedData> and its `_` marker".into());
        }
        let data = &rest[underscore + 1..];
        let points = head.points.ok_or("no <Piece> with NumberOfPoints")?;
        let mut arrays = Vec::new();
        for tag in &head.arrays {
            let name = tag.name.clone().ok_or("a <DataArray> without Name")?;
            if tag.format.as_deref() != Some("appended") {
                continue;
            }
            let ty = tag.ty.clone().ok_or_else(|| format!("array {name} has no type"))?;
            let components = match &tag.components {
                None => 1,
                Some(c) => c.parse().map_err(|_| format!("array {name}: components `{c}`"))?,
            };
            let offset: usize = tag
                .offset
                .as_deref()
                .and_then(|o| o.parse().ok())
                .ok_or_else(|| format!("array {name} has no offset"))?;
            let bytes = payload(data, offset, &name)?.to_vec();
            arrays.push(Array { name, ty, components, bytes });
        }
        Ok(Self { path: path.to_path_buf(), time: head.time.unwrap_or(Real::NAN), points, arrays })
    }

    /// The names of the appended arrays, in file order.
    pub fn array_names(&self) -> impl Iterator<Item = &str> {
        self.arrays.iter().map(|a| a.name.as_str())
    }

    /// The VTK type, the number of components and the payload bytes of array `name`.
    ///
    /// # Errors
    /// [`IoError::Format`] if there is no such array.
    pub fn raw(&self, name: &str) -> Result<(&str, usize, &[u8]), IoError> {
        let a = self
            .arrays
            .iter()
            .find(|a| a.name == name)
            .ok_or_else(|| IoError::format(&self.path, format!("no array `{name}`")))?;
        Ok((&a.ty, a.components, &a.bytes))
    }

    /// Array `name` of one of `types`, with entries of `size` bytes, one per point and
    /// component: its bytes and components.
    fn array(&self, name: &str, types: &[&str], size: usize) -> Result<(&[u8], usize), IoError> {
        let (ty, comps, bytes) = self.raw(name)?;
        let expected = self.points.checked_mul(comps).and_then(|n| n.checked_mul(size));
        if !types.contains(&ty) || expected != Some(bytes.len()) {
            return Err(IoError::format(
                &self.path,
                format!("array `{name}` is {ty} x {comps}, {} bytes for {} points", bytes.len(), self.points),
            ));
        }
        Ok((bytes, comps))
    }

    /// A `Float64` array, all components in order.
    ///
    /// # Errors
    /// [`IoError::Format`] if the array is missing or not `Float64` of the right length.
    pub fn f64s(&self, name: &str) -> Result<Vec<f64>, IoError> {
        let (b, _) = self.array(name, &["Float64"], 8)?;
        Ok(b.chunks_exact(8)
            .map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
            .collect())
    }

    /// A `UInt64` or `Int64` array, as unsigned integers.
    ///
    /// # Errors
    /// [`IoError::Format`] if the array is missing or not 64-bit integers of the right length.
    pub fn u64s(&self, name: &str) -> Result<Vec<u64>, IoError> {
        let (b, _) = self.array(name, &["UInt64", "Int64"], 8)?;
        Ok(b.chunks_exact(8)
            .map(|c| u64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
            .collect())
    }

    /// A `UInt8` array.
    ///
    /// # Errors
    /// [`IoError::Format`] if the array is missing or not `UInt8` of the right length.
    pub fn u8s(&self, name: &str) -> Result<Vec<u8>, IoError> {
        Ok(self.array(name, &["UInt8"], 1)?.0.to_vec())
    }

    /// A `Float64` array of one component per point.
    fn scalars(&self, name: &str) -> Result<Vec<f64>, IoError> {
        let v = self.f64s(name)?;
        if v.len() != self.points {
            return Err(IoError::format(
                &self.path,
                format!(
                    "array `{name}` has {} values for {} points (one per point expected)",
                    v.len(),
                    self.points
                ),
            ));
        }
        Ok(v)
    }

    /// A vector array of 3 components per point as D-vectors, refusing non-zero components
    /// beyond dimension D.
    fn vectors<const D: usize>(&self, name: &str) -> Result<Vec<Vector<D>>, IoError> {
        let v = self.f64s(name)?;
        if v.len() != 3 * self.points {
            return Err(IoError::format(&self.path, format!("array `{name}` does not have 3 components")));
        }
        v.chunks_exact(3)
            .map(|c| {
                if c[D..].iter().any(|&z| z != 0.0) {
                    return Err(IoError::format(
                        &self.path,
                        format!("array `{name}` has components beyond dimension {D}"),
                    ));
                }
                Ok(Vector::<D>::from_fn(|k, _| c[k]))
            })
            .collect()
    }
}

/// Reads a `.vtu` snapshot written by [`crate::write_vtu`] into a particle set of dimension
/// D: positions, velocities, densities, pressures, masses, smoothing lengths and kinds.
/// Returns the snapshot's time (s) and the set. Extra fields are not read, and the particles
/// get fresh ids (0, 1, ...) in file order: this is for post-processing, not for an exact
/// restart.
///
/// # Errors
/// As [`VtuFile::read`], and [`IoError::Format`] if an array is missing, the third coordinate
/// of a 2D file is not zero, or a kind code is unknown.
pub fn read_vtu<const D: usize>(path: &Path) -> Result<(Real, ParticleSet<D>), IoError> {
    let f = VtuFile::read(path)?;
    let (x, v) = (f.vectors::<D>("Points")?, f.vectors::<D>("velocity")?);
    let (rho, p) = (f.scalars("density")?, f.scalars("pressure")?);
    let (m, h) = (f.scalars("mass")?, f.scalars("smoothing_length")?);
    let kinds = f.u8s("kind")?;
    if kinds.len() != f.points {
        return Err(IoError::format(
            path,
            format!("array `kind` has {} entries for {} points", kinds.len(), f.points),
        ));
    }
    let mut set = ParticleSet::<D>::new();
    set.reserve(f.points);
    for i in 0..f.points {
        let kind = [ParticleKind::Fluid, ParticleKind::Boundary, ParticleKind::Buffer]
            .into_iter()
            .find(|k| k.code() == kinds[i])
            .ok_or_else(|| {
                IoError::format(path, format!("particle {i} has the unknown kind code {}", kinds[i]))
            })?;
        set.push(sph_core::NewParticle {
            position: x[i],
            velocity: v[i],
            mass: m[i],
            density: rho[i],
            pressure: p[i],
            smoothing_length: h[i],
            kind,
        });
    }
    Ok((f.time, set))
}

/// The (time in s, `.vtu` path) entries of a `.pvd` collection written by
/// [`crate::PvdSeries`], with the paths resolved against the collection's folder.
///
/// # Errors
/// [`IoError::Io`] if the file cannot be read; [`IoError::Format`] for malformed XML, a
/// `<DataSet>` without a parsable `timestep` or `file`, or a file without its closing
/// `</Collection>` (cut off).
pub fn read_pvd(path: &Path) -> Result<Vec<(Real, PathBuf)>, IoError> {
    let bytes = std::fs::read(path).map_err(at(path))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut reader = Reader::from_reader(&bytes[..]);
    let mut out = Vec::new();
    let fail = |m: String| IoError::format(path, m);
    // A collection is complete once its </Collection> is read: one cut before it would list
    // fewer snapshots than it has.
    let mut closed = false;
    loop {
        match reader
            .read_event()
            .map_err(|e| fail(format!("XML error at byte {}: {e}", reader.error_position())))?
        {
            Event::Start(e) | Event::Empty(e) if e.name().as_ref() == "DataSet" => {
                let t = attribute(&e, "timestep").map_err(fail)?.and_then(|t| t.parse::<Real>().ok());
                let file = attribute(&e, "file").map_err(fail)?;
                match (t, file) {
                    (Some(t), Some(file)) if !closed => out.push((t, dir.join(file))),
                    (Some(_), Some(_)) => return Err(fail("a <DataSet> after </Collection>".into())),
                    _ => return Err(fail("a <DataSet> without timestep or file".into())),
                }
            }
            Event::Empty(e) if e.name().as_ref() == "Collection" => closed = true,
            Event::End(e) if e.name().as_ref() == "Collection" => closed = true,
            Event::Eof if closed => return Ok(out),
            Event::Eof => {
                let (n, at) = (out.len(), bytes.len());
                let why =
                    format!("no </Collection>: cut off or not a .pvd (after {n} entries, at byte {at})");
                return Err(fail(why));
            }
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sph_core::NewParticle;

    fn written(name: &str) -> (PathBuf, Vec<u8>) {
        let dir = std::env::temp_dir().join(format!("sph-io-vtu-read-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut set = ParticleSet::<2>::new();
        for i in 0..3 {
            set.push(NewParticle {
                position: Vector::<2>::new(i as Real, 0.5),
                velocity: Vector::<2>::zeros(),
                mass: 1.0,
                density: 1000.0,
                pressure: 0.0,
                smoothing_length: 0.1,
                kind: ParticleKind::Fluid,
            });
        }
        let path = dir.join("a.vtu");
        crate::write_vtu(&path, &set, 0.5).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        (path, bytes)
    }

    /// The file with the tag of array `name` given `NumberOfComponents="0"` and its byte count
    /// set to 0.
    fn with_no_components(bytes: &[u8], name: &str) -> Vec<u8> {
        let text = String::from_utf8_lossy(bytes).to_string();
        let tag = format!("Name=\"{name}\" format=\"appended\" offset=\"");
        let at = text.find(&tag).unwrap() + tag.len();
        let offset: usize = text[at..].split('"').next().unwrap().parse().unwrap();
        let data = text.find("<AppendedData encoding=\"raw\">").unwrap();
        let data = data + bytes[data..].iter().position(|&b| b == b'_').unwrap() + 1;
        let mut out = bytes.to_vec();
        out[data + offset..data + offset + 8].copy_from_slice(&0u64.to_le_bytes());
        let from = format!("Name=\"{name}\" format=");
        let to = format!("Name=\"{name}\" NumberOfComponents=\"0\" format=");
        let at = text.find(&from).unwrap();
        out.splice(at..at + from.len(), to.bytes());
        out
    }

    #[test]
    fn arrays_of_zero_components_are_refused_not_indexed() {
        // An array declared with 0 components and 0 bytes has the "right" length for any
        // number of points; read_vtu indexed it per point and panicked (issue 20).
        let (path, bytes) = written("zero");
        for name in ["density", "pressure", "mass", "smoothing_length", "kind"] {
            std::fs::write(&path, with_no_components(&bytes, name)).unwrap();
            let e = read_vtu::<2>(&path).unwrap_err().to_string();
            assert!(e.contains("a.vtu") && e.contains(name) && e.contains("3 points"), "{e}");
        }
    }

    #[test]
    fn a_collection_cut_before_its_end_is_refused() {
        // Issue 20's fuzzer: a .pvd cut after a complete <DataSet/> read as a shorter series.
        let dir = std::env::temp_dir().join(format!("sph-io-pvd-cut-{}", std::process::id()));
        let mut pvd = crate::PvdSeries::new(&dir, "run").unwrap();
        pvd.add(0.0, "a.vtu").unwrap();
        pvd.add(0.5, "b.vtu").unwrap();
        let text = std::fs::read_to_string(pvd.path()).unwrap();
        let cut = text.find("\n    <DataSet timestep=\"0.5\"").unwrap();
        std::fs::write(pvd.path(), &text[..cut]).unwrap();
        let e = read_pvd(pvd.path()).unwrap_err().to_string();
        assert!(e.contains("run.pvd") && e.contains("</Collection>") && e.contains("1 entries"), "{e}");
        std::fs::write(pvd.path(), text).unwrap();
        assert_eq!(read_pvd(pvd.path()).unwrap().len(), 2);
    }
}
