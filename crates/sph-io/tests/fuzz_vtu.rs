//! Bad input, fuzzed (issue 20): `.vtu` and `.pvd` files that `write_vtu` and `PvdSeries`
//! wrote, then cut, corrupted and given wrong sizes and offsets, read back.
//!
//! Every input must be read, or refused with an [`IoError`] that names the file and says what
//! is wrong; none may panic (caught, and the test fails with the input) or allocate more than
//! a bound proportional to the file (a counting allocator measures each input's peak; a
//! single request above 1 GiB is refused, so a huge declared size cannot become a huge
//! allocation).
//!
//! `cargo test --release -p sph-io --test fuzz_vtu -- --nocapture` prints the counts
//! (docs/validation.md, "Bad input, fuzzed").

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestCaseError, TestRunner};
use sph_core::{NewParticle, ParticleKind, ParticleSet, Real, Vector};
use sph_io::{read_pvd, read_vtu, write_vtu, IoError, PvdSeries, VtuFile};
use std::alloc::{GlobalAlloc, Layout, System};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// The largest single allocation an input may ask for, bytes.
const REQUEST_LIMIT: usize = 1 << 30;

struct Counting;

static CURRENT: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

fn grew(size: usize) {
    let now = CURRENT.fetch_add(size, Ordering::Relaxed) + size;
    PEAK.fetch_max(now, Ordering::Relaxed);
}

// SAFETY: every call is passed to the system allocator unchanged; only counters are kept.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if layout.size() > REQUEST_LIMIT {
            return std::ptr::null_mut();
        }
        let p = System.alloc(layout);
        if !p.is_null() {
            grew(layout.size());
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout);
        CURRENT.fetch_sub(layout.size(), Ordering::Relaxed);
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if new_size > REQUEST_LIMIT {
            return std::ptr::null_mut();
        }
        let p = System.realloc(ptr, layout, new_size);
        if !p.is_null() {
            CURRENT.fetch_sub(layout.size(), Ordering::Relaxed);
            grew(new_size);
        }
        p
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// The memory reading a file of `len` bytes may use at its peak.
fn memory_bound(len: usize) -> usize {
    32 * len + (1 << 20)
}

/// The tests of this binary run one at a time, so that each input's memory peak is its own.
static SERIAL: Mutex<()> = Mutex::new(());

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sph-io-fuzz-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A small particle set of every kind, with an extra scalar and vector field.
fn particles<const D: usize>(n: usize) -> ParticleSet<D> {
    let mut s = ParticleSet::<D>::new();
    let f = s.add_scalar_field("tag").unwrap();
    let g = s.add_vector_field("force").unwrap();
    let kinds = [ParticleKind::Fluid, ParticleKind::Boundary, ParticleKind::Buffer];
    for i in 0..n {
        let x = i as Real;
        s.push(NewParticle {
            position: Vector::<D>::from_fn(|k, _| 0.1 * x + k as Real),
            velocity: Vector::<D>::from_fn(|k, _| -x * (k as Real + 1.0)),
            mass: 0.01 * (x + 1.0),
            density: 1000.0 + x / 7.0,
            pressure: 5.0 * x,
            smoothing_length: 0.013,
            kind: kinds[i % 3],
        });
        s.scalar_mut(f)[i] = x * x;
        s.vector_mut(g)[i][0] = 2.0 * x;
    }
    s
}

/// The files to mutate: a 2D and a 3D snapshot and a collection of three.
fn originals(dir: &Path) -> (Vec<u8>, Vec<u8>, Vec<u8>) {
    write_vtu(&dir.join("a.vtu"), &particles::<2>(7), 0.25).unwrap();
    write_vtu(&dir.join("b.vtu"), &particles::<3>(5), 1.5).unwrap();
    let mut pvd = PvdSeries::new(dir, "run").unwrap();
    for (k, t) in [0.0, 0.125, 1e-7].into_iter().enumerate() {
        pvd.add(t, &format!("particles_{k:06}.vtu")).unwrap();
    }
    let read = |name: &str| std::fs::read(dir.join(name)).unwrap();
    (read("a.vtu"), read("b.vtu"), read("run.pvd"))
}

/// What became of the inputs.
#[derive(Debug, Default)]
struct Counts {
    tried: usize,
    read: usize,
    refused: usize,
    peak: usize,
}

impl Counts {
    fn print(&self, what: &str, start: Instant) {
        println!(
            "fuzz {what}: {} inputs, {} read, {} refused with an error naming the file, 0 panics, \
             peak memory of one input {:.2} MiB, {:.1} s",
            self.tried,
            self.read,
            self.refused,
            self.peak as f64 / (1u64 << 20) as f64,
            start.elapsed().as_secs_f64()
        );
    }
}

fn panic_message(p: Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<String>()
        .cloned()
        .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_default()
}

/// An error must name the file, and say what is wrong.
fn names_the_file(e: &IoError, path: &Path) -> Result<(), String> {
    let shown = e.to_string();
    let what = shown.strip_prefix(&format!("{}: ", path.display()));
    match what {
        Some(what) if !what.trim().is_empty() => Ok(()),
        _ => {
            Err(format!("an error that does not name the file {} and what is wrong: {shown}", path.display()))
        }
    }
}

/// Reads a `.vtu` every way the crate offers: `read_vtu` in 2D and 3D, and every array of
/// [`VtuFile`] as each type. Returns whether `read_vtu` read it in either dimension.
fn read_every_way(path: &Path) -> Result<bool, String> {
    let mut read = false;
    for r in [read_vtu::<2>(path).map(|_| ()), read_vtu::<3>(path).map(|_| ())] {
        match r {
            Ok(()) => read = true,
            Err(e) => names_the_file(&e, path)?,
        }
    }
    match VtuFile::read(path) {
        Ok(f) => {
            let names: Vec<String> = f.array_names().map(String::from).collect();
            for name in names.iter().map(String::as_str).chain(["missing"]) {
                let errors = [f.f64s(name).err(), f.u64s(name).err(), f.u8s(name).err(), f.raw(name).err()];
                for e in errors.iter().flatten() {
                    names_the_file(e, path)?;
                }
            }
        }
        Err(e) => names_the_file(&e, path)?,
    }
    Ok(read)
}

/// Reads a `.pvd`; returns whether it was read.
fn read_collection(path: &Path) -> Result<bool, String> {
    match read_pvd(path) {
        Ok(_) => Ok(true),
        Err(e) => names_the_file(&e, path).map(|()| false),
    }
}

/// Writes `bytes` to `path` and reads them with `reader`, catching a panic and measuring the
/// peak memory.
fn judge(
    path: &Path,
    bytes: &[u8],
    reader: fn(&Path) -> Result<bool, String>,
    counts: &mut Counts,
) -> Result<(), String> {
    std::fs::write(path, bytes).unwrap();
    let before = CURRENT.load(Ordering::Relaxed);
    PEAK.store(before, Ordering::Relaxed);
    let r = catch_unwind(AssertUnwindSafe(|| reader(path)))
        .map_err(|p| format!("PANIC: {}", panic_message(p)))?;
    let peak = PEAK.load(Ordering::Relaxed).saturating_sub(before);
    let read = r?;
    if peak > memory_bound(bytes.len()) {
        return Err(format!("{peak} bytes at the peak for a file of {} bytes", bytes.len()));
    }
    counts.tried += 1;
    counts.peak = counts.peak.max(peak);
    if read {
        counts.read += 1;
    } else {
        counts.refused += 1;
    }
    Ok(())
}

fn show(bytes: &[u8]) -> String {
    let cut = bytes.len().min(4000);
    format!("{}{}", String::from_utf8_lossy(&bytes[..cut]), if cut < bytes.len() { "[...]" } else { "" })
}

// ---------------------------------------------------------------------------------------------
// Mutations.

/// Where the appended block starts (after the `_` marker), if the file still has one.
fn data_start(bytes: &[u8]) -> Option<usize> {
    let tag = b"<AppendedData encoding=\"raw\">";
    let at = bytes.windows(tag.len()).position(|w| w == tag)? + tag.len();
    Some(at + bytes[at..].iter().position(|&b| b == b'_')? + 1)
}

/// The spans of every attribute value of the XML head (`key="value"`), before `data`.
fn attribute_values(bytes: &[u8], data: usize) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut k = 0;
    while k + 1 < data {
        if bytes[k] == b'=' && bytes[k + 1] == b'"' {
            let start = k + 2;
            let len = bytes[start..data].iter().position(|&b| b == b'"').unwrap_or(0);
            spans.push((start, start + len));
            k = start + len;
        }
        k += 1;
    }
    spans
}

/// The positions of the `UInt64` byte counts in the appended block, from the offsets of the
/// `DataArray` tags.
fn byte_count_positions(bytes: &[u8], data: usize) -> Vec<usize> {
    let head = String::from_utf8_lossy(&bytes[..data]);
    head.match_indices("offset=\"")
        .filter_map(|(at, m)| head[at + m.len()..].split('"').next()?.parse::<usize>().ok())
        .map(|o| data + o)
        .collect()
}

/// Attribute values that are wrong for a count, an offset, a type or a name.
const VALUES: &[&str] = &[
    "",
    "0",
    "1",
    "-1",
    "2",
    "3",
    "4",
    "7",
    "8",
    "9",
    "255",
    "4294967296",
    "9223372036854775807",
    "18446744073709551615",
    "18446744073709551616",
    "99999999999999999999999",
    "1e3",
    "0x10",
    " 8",
    "nan",
    "inf",
    "Float32",
    "Int64",
    "UInt8",
    "UInt64",
    "ascii",
    "binary",
    "appended",
    "raw",
    "base64",
    "BigEndian",
    "UInt32",
    "Points",
    "kind",
    "density",
    "&amp;",
    "&bogus;",
    "<",
    "\u{e9}",
];

/// Byte counts that are wrong for an array.
fn count_values(len: u64) -> impl Strategy<Value = u64> {
    prop_oneof![
        Just(0u64),
        Just(1),
        Just(len.saturating_sub(1)),
        Just(len + 1),
        Just(len + 8),
        Just(u64::MAX),
        Just(u64::MAX - 7),
        Just(1 << 62),
        Just(1 << 40),
        Just(usize::MAX as u64 / 8 + 1),
        any::<u64>(),
    ]
}

#[derive(Debug, Clone)]
enum Mutation {
    Truncate(prop::sample::Index),
    FlipData(prop::sample::Index, u8),
    FlipAny(prop::sample::Index, u8),
    Attribute(prop::sample::Index, &'static str),
    AttributeNumber(prop::sample::Index, i128),
    ByteCount(prop::sample::Index, u64),
    Components(prop::sample::Index, &'static str),
    Insert(prop::sample::Index, Vec<u8>),
    Delete(prop::sample::Index, usize),
}

fn mutation(file_len: u64) -> impl Strategy<Value = Mutation> {
    use prop::sample::Index;
    prop_oneof![
        1 => any::<Index>().prop_map(Mutation::Truncate),
        3 => (any::<Index>(), 1u8..=255).prop_map(|(i, x)| Mutation::FlipData(i, x)),
        1 => (any::<Index>(), 1u8..=255).prop_map(|(i, x)| Mutation::FlipAny(i, x)),
        3 => (any::<Index>(), prop::sample::select(VALUES)).prop_map(|(i, v)| Mutation::Attribute(i, v)),
        1 => (any::<Index>(), any::<i128>()).prop_map(|(i, v)| Mutation::AttributeNumber(i, v)),
        3 => (any::<Index>(), count_values(file_len)).prop_map(|(i, v)| Mutation::ByteCount(i, v)),
        2 => (any::<Index>(), prop::sample::select(&["0", "1", "2", "3", "4", "18446744073709551615"][..]))
            .prop_map(|(i, v)| Mutation::Components(i, v)),
        1 => (any::<Index>(), prop::collection::vec(any::<u8>(), 1..8)).prop_map(|(i, b)| Mutation::Insert(i, b)),
        1 => (any::<Index>(), 1usize..64).prop_map(|(i, n)| Mutation::Delete(i, n)),
    ]
}

fn apply(bytes: &[u8], m: &Mutation) -> Vec<u8> {
    let mut out = bytes.to_vec();
    if bytes.is_empty() {
        return out;
    }
    let data = data_start(bytes);
    match m {
        Mutation::Truncate(i) => out.truncate(i.index(bytes.len() + 1)),
        Mutation::FlipData(i, x) => {
            let start = data.unwrap_or(0).min(bytes.len().saturating_sub(1));
            let k = start + i.index(bytes.len() - start);
            out[k] ^= x;
        }
        Mutation::FlipAny(i, x) => out[i.index(bytes.len())] ^= x,
        Mutation::Attribute(i, _) | Mutation::AttributeNumber(i, _) => {
            let spans = attribute_values(bytes, data.unwrap_or(bytes.len()));
            if !spans.is_empty() {
                let (s, e) = spans[i.index(spans.len())];
                let v = match m {
                    Mutation::AttributeNumber(_, n) => n.to_string(),
                    Mutation::Attribute(_, v) => v.to_string(),
                    _ => unreachable!(),
                };
                out.splice(s..e, v.into_bytes());
            }
        }
        Mutation::ByteCount(i, v) => {
            let at = data.map(|d| byte_count_positions(bytes, d)).unwrap_or_default();
            let at: Vec<usize> = at.into_iter().filter(|&k| k + 8 <= bytes.len()).collect();
            if !at.is_empty() {
                let k = at[i.index(at.len())];
                out[k..k + 8].copy_from_slice(&v.to_le_bytes());
            }
        }
        Mutation::Components(i, v) => {
            // A NumberOfComponents attribute given (or given again) to the i-th array.
            let tags: Vec<usize> = bytes
                .windows(18)
                .enumerate()
                .filter(|(_, w)| w == b" format=\"appended\"")
                .map(|(k, _)| k)
                .collect();
            if !tags.is_empty() {
                let k = tags[i.index(tags.len())];
                out.splice(k..k, format!(" NumberOfComponents=\"{v}\"").into_bytes());
            }
        }
        Mutation::Insert(i, b) => {
            let k = i.index(bytes.len() + 1);
            out.splice(k..k, b.iter().copied());
        }
        Mutation::Delete(i, n) => {
            let k = i.index(bytes.len() + 1);
            out.drain(k..(k + n).min(bytes.len()));
        }
    }
    out
}

// ---------------------------------------------------------------------------------------------
// The tests.

#[test]
fn vtu_and_pvd_cut_at_every_length_are_read_or_refused() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = temp_dir("cut");
    let (a, b, pvd) = originals(&dir);
    let start = Instant::now();
    let mut counts = Counts::default();
    let path = dir.join("cut.vtu");
    for original in [&a, &b] {
        // The arrays end where the closing tags begin: a file cut in the tags after them
        // still holds all its data and may be read; one cut before must be refused.
        let tail = original.windows(15).rposition(|w| w == b"</AppendedData>").unwrap();
        let data_end = tail - original[..tail].iter().rev().take_while(|c| c.is_ascii_whitespace()).count();
        for len in 0..=original.len() {
            let read = counts.read;
            judge(&path, &original[..len], read_every_way, &mut counts)
                .unwrap_or_else(|e| panic!("{e}\nfile cut at {len} bytes:\n{}", show(&original[..len])));
            let was_read = counts.read > read;
            assert!(!was_read || len >= data_end, "a .vtu cut at {len} of {} bytes was read", original.len());
            assert!(was_read || len < original.len(), "the whole .vtu was refused");
        }
    }
    // A collection cut before its closing </Collection> would list fewer snapshots than it
    // has: refused.
    let end = pvd.windows(13).position(|w| w == b"</Collection>").unwrap() + 13;
    let path = dir.join("cut.pvd");
    for len in 0..=pvd.len() {
        let read = counts.read;
        judge(&path, &pvd[..len], read_collection, &mut counts)
            .unwrap_or_else(|e| panic!("{e}\nfile cut at {len} bytes:\n{}", show(&pvd[..len])));
        let was_read = counts.read > read;
        assert!(!was_read || len >= end, "a .pvd cut at {len} of {} bytes was read", pvd.len());
        assert!(was_read || len < pvd.len(), "the whole .pvd was refused");
    }
    counts.print("VTU/PVD cut at every length", start);
    assert_eq!(counts.tried, a.len() + b.len() + pvd.len() + 3);
    let _ = std::fs::remove_dir_all(&dir);
}

fn fuzz_file(name: &str, original: &[u8], reader: fn(&Path) -> Result<bool, String>, cases: u32, seed: u64) {
    let dir = temp_dir(name);
    let path = dir.join(name);
    let start = Instant::now();
    let counts = Mutex::new(Counts::default());
    let config =
        Config { cases, rng_seed: RngSeed::Fixed(seed), failure_persistence: None, ..Config::default() };
    let strategy = prop::collection::vec(mutation(original.len() as u64), 1..=3);
    let result = TestRunner::new(config).run(&strategy, |mutations| {
        let mut bytes = original.to_vec();
        for m in &mutations {
            bytes = apply(&bytes, m);
        }
        judge(&path, &bytes, reader, &mut counts.lock().unwrap()).map_err(|e| {
            TestCaseError::fail(format!("{e}\nmutations {mutations:?}, file:\n{}", show(&bytes)))
        })
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    let counts = counts.into_inner().unwrap();
    counts.print(&format!("{name}, mutated"), start);
    assert_eq!(counts.tried, cases as usize);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn mutated_vtu_files_are_read_or_refused_naming_the_file() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = temp_dir("originals");
    let (a, b, _) = originals(&dir);
    fuzz_file("fuzz2d.vtu", &a, read_every_way, 3_000, 30);
    fuzz_file("fuzz3d.vtu", &b, read_every_way, 1_000, 31);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn mutated_pvd_files_are_read_or_refused_naming_the_file() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = temp_dir("originals-pvd");
    let (_, _, pvd) = originals(&dir);
    fuzz_file("fuzz.pvd", &pvd, read_collection, 1_000, 32);
    let _ = std::fs::remove_dir_all(&dir);
}
