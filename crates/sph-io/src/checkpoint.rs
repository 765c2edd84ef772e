//! Checkpoint files: a [`State`] on disk, written atomically and read back with every size
//! checked, so that a truncated, corrupted or foreign file is an error naming the file and
//! what is wrong, never a panic, an unbounded allocation or a silently wrong run.
//!
//! Layout (all integers little-endian; the format is documented in docs/checkpoints.md):
//!
//! | bytes | content |
//! |---|---|
//! | 0..16 | magic `naval-sph ckpt\n\0` |
//! | 16..20 | format version (u32, [`CHECKPOINT_VERSION`]) |
//! | 20..24 | CRC-32 (IEEE) of the payload |
//! | 24..32 | payload length in bytes (u64) |
//! | 32.. | payload: record count (u64), then per record: key length (u32), key (UTF-8), type (u8: 0 reals, 1 counts, 2 bytes, 3 text), element count (u64), elements (8 bytes per real or count, 1 per byte) |
//!
//! Reals are stored as their IEEE-754 bits, so they come back bit for bit.

use crate::{at, IoError};
use sph_core::{Record, State};
use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The first 16 bytes of every checkpoint.
pub const CHECKPOINT_MAGIC: &[u8; 16] = b"naval-sph ckpt\n\0";
/// The format version this build writes and reads. 2 since the halo field tells a symmetry
/// plane's images (2) from a distributed run's copies (1) and an image's id is its
/// particle's with the top bit set: a version-1 checkpoint with images marked 1 would resume
/// with them taken for copies, so it is refused by its version.
pub const CHECKPOINT_VERSION: u32 = 2;
const HEADER: usize = 32;

/// The bytes of a checkpoint holding `state`.
pub fn encode_checkpoint(state: &State) -> Vec<u8> {
    let mut payload = Vec::new();
    let records: Vec<_> = state.records().collect();
    payload.extend_from_slice(&(records.len() as u64).to_le_bytes());
    for (key, r) in records {
        payload.extend_from_slice(&(key.len() as u32).to_le_bytes());
        payload.extend_from_slice(key.as_bytes());
        match r {
            Record::Reals(v) => {
                payload.push(0);
                payload.extend_from_slice(&(v.len() as u64).to_le_bytes());
                v.iter().for_each(|x| payload.extend_from_slice(&x.to_bits().to_le_bytes()));
            }
            Record::Counts(v) => {
                payload.push(1);
                payload.extend_from_slice(&(v.len() as u64).to_le_bytes());
                v.iter().for_each(|x| payload.extend_from_slice(&x.to_le_bytes()));
            }
            Record::Bytes(v) => {
                payload.push(2);
                payload.extend_from_slice(&(v.len() as u64).to_le_bytes());
                payload.extend_from_slice(v);
            }
            Record::Text(t) => {
                payload.push(3);
                payload.extend_from_slice(&(t.len() as u64).to_le_bytes());
                payload.extend_from_slice(t.as_bytes());
            }
        }
    }
    let mut out = Vec::with_capacity(HEADER + payload.len());
    out.extend_from_slice(CHECKPOINT_MAGIC);
    out.extend_from_slice(&CHECKPOINT_VERSION.to_le_bytes());
    out.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    out
}

/// Reads the bytes of a checkpoint; the error says what is wrong and at which byte.
pub fn decode_checkpoint(bytes: &[u8]) -> Result<State, String> {
    if bytes.len() < HEADER {
        if !bytes.is_empty() && !CHECKPOINT_MAGIC.starts_with(&bytes[..bytes.len().min(16)]) {
            return Err("not a naval-sph checkpoint (wrong magic bytes)".into());
        }
        return Err(format!("truncated: {} bytes, shorter than the {HEADER}-byte header", bytes.len()));
    }
    if &bytes[..16] != CHECKPOINT_MAGIC {
        return Err("not a naval-sph checkpoint (wrong magic bytes)".into());
    }
    let word = |k: usize| u32::from_le_bytes(bytes[k..k + 4].try_into().expect("4 bytes"));
    let version = word(16);
    if version != CHECKPOINT_VERSION {
        return Err(format!("format version {version}, this build reads version {CHECKPOINT_VERSION}"));
    }
    let crc = word(20);
    let declared = u64::from_le_bytes(bytes[24..32].try_into().expect("8 bytes"));
    let payload = &bytes[HEADER..];
    if declared != payload.len() as u64 {
        return Err(format!(
            "truncated or extended: the header gives {declared} bytes of records, the file has {}",
            payload.len()
        ));
    }
    let actual = crc32fast::hash(payload);
    if actual != crc {
        return Err(format!("corrupted: checksum {actual:08x}, the header says {crc:08x}"));
    }
    decode_records(payload)
}

/// A cursor over the payload that never reads past its end.
struct Cursor<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Cursor<'a> {
    fn take(&mut self, n: u64, what: &str) -> Result<&'a [u8], String> {
        let left = (self.bytes.len() - self.at) as u64;
        if n > left {
            return Err(format!("{what} at byte {} needs {n} bytes, {left} are left", HEADER + self.at));
        }
        let s = &self.bytes[self.at..self.at + n as usize];
        self.at += n as usize;
        Ok(s)
    }

    fn u64(&mut self, what: &str) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.take(8, what)?.try_into().expect("8 bytes")))
    }
}

fn decode_records(payload: &[u8]) -> Result<State, String> {
    let mut c = Cursor { bytes: payload, at: 0 };
    let count = c.u64("the record count")?;
    let mut state = State::new();
    for k in 0..count {
        let key_len = u32::from_le_bytes(c.take(4, "a key length")?.try_into().expect("4 bytes"));
        let key = std::str::from_utf8(c.take(key_len as u64, "a key")?)
            .map_err(|_| format!("record {k}: the key is not UTF-8"))?
            .to_string();
        let kind = c.take(1, "a record type")?[0];
        let n = c.u64("an element count")?;
        let width: u64 = if kind <= 1 { 8 } else { 1 };
        let size = n.checked_mul(width).ok_or_else(|| format!("record `{key}`: {n} elements overflow"))?;
        let data = c.take(size, &format!("record `{key}`"))?;
        let record = match kind {
            0 => Record::Reals(data.chunks_exact(8).map(|b| f64::from_bits(le64(b))).collect()),
            1 => Record::Counts(data.chunks_exact(8).map(le64).collect()),
            2 => Record::Bytes(data.to_vec()),
            3 => Record::Text(
                std::str::from_utf8(data)
                    .map_err(|_| format!("record `{key}`: the text is not UTF-8"))?
                    .to_string(),
            ),
            t => return Err(format!("record `{key}`: unknown type {t} (0 to 3)")),
        };
        if state.contains(&key) {
            return Err(format!("record `{key}` appears twice"));
        }
        state.put(key, record);
    }
    if c.at != payload.len() {
        return Err(format!("{} bytes after the last record", payload.len() - c.at));
    }
    Ok(state)
}

fn le64(b: &[u8]) -> u64 {
    u64::from_le_bytes(b.try_into().expect("8 bytes"))
}

/// Writes `state` to `path` atomically: to `path` + `.tmp`, flushed to the disk, then
/// renamed over `path`, so that a run killed at any moment leaves either the old file or the
/// new one, never a half-written one.
pub fn write_checkpoint(path: &Path, state: &State) -> Result<(), IoError> {
    let bytes = encode_checkpoint(state);
    let tmp = tmp_path(path);
    {
        let mut f = File::create(&tmp).map_err(at(&tmp))?;
        f.write_all(&bytes).map_err(at(&tmp))?;
        f.sync_all().map_err(at(&tmp))?;
    }
    fs::rename(&tmp, path).map_err(at(path))?;
    // The rename itself reaches the disk with the folder's metadata.
    if let Some(dir) = path.parent() {
        if let Ok(d) = File::open(dir) {
            let _ = d.sync_all();
        }
    }
    Ok(())
}

/// Reads a checkpoint written by [`write_checkpoint`].
pub fn read_checkpoint(path: &Path) -> Result<State, IoError> {
    let bytes = fs::read(path).map_err(at(path))?;
    decode_checkpoint(&bytes).map_err(|m| IoError::format(path, m))
}

fn tmp_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_os_string();
    s.push(".tmp");
    PathBuf::from(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> State {
        let mut s = State::new();
        s.put_reals("x", &[0.1 + 0.2, -0.0, f64::NAN, f64::INFINITY]);
        s.put_counts("n", &[0, u64::MAX]);
        s.put_bytes("k", &[0, 1, 2]);
        s.put_text("case", "Case(dp: 0.01)");
        s
    }

    #[test]
    fn a_state_comes_back_bit_for_bit() {
        let s = sample();
        let back = decode_checkpoint(&encode_checkpoint(&s)).unwrap();
        assert_eq!(back.counts("n").unwrap(), s.counts("n").unwrap());
        let bits = |st: &State| st.reals("x").unwrap().iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&back), bits(&s));
        assert_eq!(back.text("case").unwrap(), "Case(dp: 0.01)");
    }

    #[test]
    fn every_truncation_and_every_flipped_byte_is_an_error() {
        let bytes = encode_checkpoint(&sample());
        for n in 0..bytes.len() {
            let e = decode_checkpoint(&bytes[..n]).unwrap_err();
            assert!(e.contains("truncated") || e.contains("magic"), "{n}: {e}");
        }
        for k in 0..bytes.len() {
            let mut b = bytes.clone();
            b[k] ^= 0x10;
            assert!(decode_checkpoint(&b).is_err(), "flipped byte {k} accepted");
        }
        let e = decode_checkpoint(b"<?xml version=\"1.0\"?><VTKFile>....................").unwrap_err();
        assert!(e.contains("not a naval-sph checkpoint"), "{e}");
    }

    #[test]
    fn a_huge_declared_count_is_refused_before_allocating() {
        // A valid checksum over a payload that declares 2^58 reals (2 EiB).
        let mut payload = Vec::new();
        payload.extend_from_slice(&1u64.to_le_bytes());
        payload.extend_from_slice(&1u32.to_le_bytes());
        payload.push(b'x');
        payload.push(0);
        payload.extend_from_slice(&(1u64 << 58).to_le_bytes());
        let mut b = CHECKPOINT_MAGIC.to_vec();
        b.extend_from_slice(&CHECKPOINT_VERSION.to_le_bytes());
        b.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
        b.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        b.extend_from_slice(&payload);
        let e = decode_checkpoint(&b).unwrap_err();
        assert!(e.contains("record `x`") && e.contains("are left"), "{e}");
    }

    #[test]
    fn the_file_is_named_in_errors_and_written_atomically() {
        let dir = std::env::temp_dir().join(format!("sph-io-ckpt-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.ckpt");
        write_checkpoint(&path, &sample()).unwrap();
        assert!(!tmp_path(&path).exists());
        assert_eq!(encode_checkpoint(&read_checkpoint(&path).unwrap()), encode_checkpoint(&sample()));
        fs::write(&path, b"naval-sph ckpt\n\0\x09\0\0\0").unwrap();
        let e = read_checkpoint(&path).unwrap_err().to_string();
        assert!(e.contains("a.ckpt") && e.contains("truncated"), "{e}");
        let _ = fs::remove_dir_all(&dir);
    }
}
