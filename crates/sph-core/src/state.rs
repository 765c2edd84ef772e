//! The saved state of a run, for checkpoints: named records of numbers, counts, bytes or
//! text that each part of a run (particles, neighbour list, integrator, open boundaries,
//! observers) writes and reads back under its own keys.
//!
//! A [`State`] holds values bit for bit (an `f64` goes in and comes out with the same bits),
//! so a run restored from it continues exactly as the run that saved it. Reading a key that
//! is missing, of another type or of the wrong length is a [`CoreError::State`] naming the
//! key, never a panic or a default. The file format (header, version, checksum) belongs to
//! `sph-io`; this type knows no files.

use crate::{CoreError, Real, Result, Vector};
use std::collections::BTreeMap;

/// One value of a [`State`].
#[derive(Debug, Clone, PartialEq)]
pub enum Record {
    /// Floating-point numbers (bit-exact).
    Reals(Vec<Real>),
    /// Unsigned integers.
    Counts(Vec<u64>),
    /// Raw bytes (particle kinds, flags).
    Bytes(Vec<u8>),
    /// UTF-8 text (the case as run, names).
    Text(String),
}

impl Record {
    /// The type's name, for error messages and the file format.
    pub fn type_name(&self) -> &'static str {
        match self {
            Record::Reals(_) => "reals",
            Record::Counts(_) => "counts",
            Record::Bytes(_) => "bytes",
            Record::Text(_) => "text",
        }
    }
}

/// Named records, in key order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct State {
    records: BTreeMap<String, Record>,
}

fn missing(key: &str, problem: String) -> CoreError {
    CoreError::State { key: key.to_string(), problem }
}

impl State {
    /// An empty state.
    pub fn new() -> Self {
        Self::default()
    }

    /// Stores `record` under `key`, replacing what was there.
    pub fn put(&mut self, key: impl Into<String>, record: Record) {
        self.records.insert(key.into(), record);
    }

    /// Stores numbers.
    pub fn put_reals(&mut self, key: impl Into<String>, v: &[Real]) {
        self.put(key, Record::Reals(v.to_vec()));
    }

    /// Stores one number.
    pub fn put_real(&mut self, key: impl Into<String>, v: Real) {
        self.put(key, Record::Reals(vec![v]));
    }

    /// Stores counts.
    pub fn put_counts(&mut self, key: impl Into<String>, v: &[u64]) {
        self.put(key, Record::Counts(v.to_vec()));
    }

    /// Stores one count.
    pub fn put_count(&mut self, key: impl Into<String>, v: u64) {
        self.put(key, Record::Counts(vec![v]));
    }

    /// Stores bytes.
    pub fn put_bytes(&mut self, key: impl Into<String>, v: &[u8]) {
        self.put(key, Record::Bytes(v.to_vec()));
    }

    /// Stores text.
    pub fn put_text(&mut self, key: impl Into<String>, v: &str) {
        self.put(key, Record::Text(v.to_string()));
    }

    /// Stores vectors, flattened component by component.
    pub fn put_vectors<const D: usize>(&mut self, key: impl Into<String>, v: &[Vector<D>]) {
        self.put(key, Record::Reals(v.iter().flat_map(|x| x.iter().copied()).collect()));
    }

    /// The record under `key`, if any.
    pub fn get(&self, key: &str) -> Option<&Record> {
        self.records.get(key)
    }

    /// Whether `key` is present.
    pub fn contains(&self, key: &str) -> bool {
        self.records.contains_key(key)
    }

    /// Every record, in key order.
    pub fn records(&self) -> impl Iterator<Item = (&str, &Record)> {
        self.records.iter().map(|(k, r)| (k.as_str(), r))
    }

    /// The keys that start with `prefix`, in order.
    pub fn keys_with_prefix<'a>(&'a self, prefix: &'a str) -> impl Iterator<Item = &'a str> + 'a {
        self.records
            .range(prefix.to_string()..)
            .map(|(k, _)| k.as_str())
            .take_while(move |k| k.starts_with(prefix))
    }

    fn typed(&self, key: &str, want: &'static str) -> Result<&Record> {
        let r = self.records.get(key).ok_or_else(|| missing(key, "is missing".into()))?;
        if r.type_name() != want {
            return Err(missing(key, format!("holds {}, expected {want}", r.type_name())));
        }
        Ok(r)
    }

    /// Numbers under `key`.
    pub fn reals(&self, key: &str) -> Result<&[Real]> {
        match self.typed(key, "reals")? {
            Record::Reals(v) => Ok(v),
            _ => unreachable!("typed() checked the type"),
        }
    }

    /// Exactly `n` numbers under `key`.
    pub fn reals_n(&self, key: &str, n: usize) -> Result<&[Real]> {
        let v = self.reals(key)?;
        if v.len() != n {
            return Err(missing(key, format!("holds {} numbers, expected {n}", v.len())));
        }
        Ok(v)
    }

    /// One number under `key`.
    pub fn real(&self, key: &str) -> Result<Real> {
        Ok(self.reals_n(key, 1)?[0])
    }

    /// Counts under `key`.
    pub fn counts(&self, key: &str) -> Result<&[u64]> {
        match self.typed(key, "counts")? {
            Record::Counts(v) => Ok(v),
            _ => unreachable!("typed() checked the type"),
        }
    }

    /// Exactly `n` counts under `key`.
    pub fn counts_n(&self, key: &str, n: usize) -> Result<&[u64]> {
        let v = self.counts(key)?;
        if v.len() != n {
            return Err(missing(key, format!("holds {} counts, expected {n}", v.len())));
        }
        Ok(v)
    }

    /// One count under `key`.
    pub fn count(&self, key: &str) -> Result<u64> {
        Ok(self.counts_n(key, 1)?[0])
    }

    /// One count under `key` that must fit a `usize`.
    pub fn index(&self, key: &str) -> Result<usize> {
        let c = self.count(key)?;
        usize::try_from(c).map_err(|_| missing(key, format!("holds {c}, more than this machine can index")))
    }

    /// Bytes under `key`.
    pub fn bytes(&self, key: &str) -> Result<&[u8]> {
        match self.typed(key, "bytes")? {
            Record::Bytes(v) => Ok(v),
            _ => unreachable!("typed() checked the type"),
        }
    }

    /// Text under `key`.
    pub fn text(&self, key: &str) -> Result<&str> {
        match self.typed(key, "text")? {
            Record::Text(v) => Ok(v),
            _ => unreachable!("typed() checked the type"),
        }
    }

    /// Vectors under `key`: `n` of them if `n` is given, else as many as the numbers make
    /// (which must be a multiple of D).
    pub fn vectors<const D: usize>(&self, key: &str, n: Option<usize>) -> Result<Vec<Vector<D>>> {
        let v = self.reals(key)?;
        if !v.len().is_multiple_of(D) || n.is_some_and(|n| v.len() != n * D) {
            let want = n.map_or(format!("a multiple of {D}"), |n| (n * D).to_string());
            return Err(missing(key, format!("holds {} numbers, expected {want}", v.len())));
        }
        Ok(v.chunks_exact(D).map(Vector::<D>::from_column_slice).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_come_back_bit_for_bit_and_wrong_reads_name_the_key() {
        let mut s = State::new();
        let x = [0.1 + 0.2, -0.0, Real::MIN_POSITIVE / 3.0, Real::NAN];
        s.put_reals("a.x", &x);
        s.put_count("a.n", 7);
        s.put_text("case", "Case(...)");
        let back = s.reals("a.x").unwrap();
        assert!(back.iter().zip(&x).all(|(a, b)| a.to_bits() == b.to_bits()));
        assert_eq!(s.count("a.n").unwrap(), 7);
        assert_eq!(s.keys_with_prefix("a.").collect::<Vec<_>>(), ["a.n", "a.x"]);
        let e = s.count("a.x").unwrap_err().to_string();
        assert!(e.contains("a.x") && e.contains("reals"), "{e}");
        let e = s.real("nope").unwrap_err().to_string();
        assert!(e.contains("nope") && e.contains("missing"), "{e}");
        let e = s.vectors::<3>("a.x", None).unwrap_err().to_string();
        assert!(e.contains("multiple of 3"), "{e}");
        assert_eq!(s.vectors::<2>("a.x", Some(2)).unwrap().len(), 2);
    }
}
