//! CSV tables: [`CsvWriter`] writes numeric time series one row at a time; [`CsvTable`]
//! reads a numeric table back (reference data, or what a run wrote), with the `csv` crate.
//!
//! [`CsvWriter`] writes a header line and then one line of numbers per call to
//! [`row`](CsvWriter::row). Numbers are written in Rust's shortest round-trip form, so
//! reading a file back gives exactly the values written. The writer flushes every
//! [`DEFAULT_FLUSH_EVERY`] rows (configurable), on [`flush`](CsvWriter::flush) and when
//! dropped, so the rows written so far survive a run that is stopped.
//!
//! [`CsvTable::read`] reads the comma-separated reference data of the validation cases
//! (experimental or analytical curves) and the files of a run: `#` comment lines, a header
//! line, numeric rows.
//!
//! The values carry whatever units the columns name; by convention SI (m, s, Pa, N, kg/m^3)
//! with the unit in the column name, e.g. `time_s`.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::{at, format_real, IoError};
use sph_core::Real;

/// Number of rows after which [`CsvWriter`] flushes its buffer unless told otherwise.
pub const DEFAULT_FLUSH_EVERY: usize = 32;

/// Writes a CSV file of numbers with a fixed header, one row at a time.
#[derive(Debug)]
pub struct CsvWriter {
    out: BufWriter<File>,
    path: PathBuf,
    columns: usize,
    rows: usize,
    unflushed: usize,
    flush_every: usize,
    /// Bytes written so far (header and rows, buffered ones included).
    bytes: u64,
}

impl CsvWriter {
    /// Creates (or truncates) `path` and writes the header line, flushed at once.
    ///
    /// # Errors
    /// An `InvalidInput` error if the header is empty or a column name contains a comma, a
    /// double quote or a line break (these would need quoting, which the reader does not
    /// do); any I/O error from creating or writing the file.
    pub fn create(path: &Path, header: &[&str]) -> Result<Self, IoError> {
        Self::create_io(path, header).map_err(at(path))
    }

    fn create_io(path: &Path, header: &[&str]) -> io::Result<Self> {
        if header.is_empty() {
            return Err(io::Error::new(io::ErrorKind::InvalidInput, "CSV header has no columns"));
        }
        if let Some(bad) = header.iter().find(|h| h.contains([',', '"', '\n', '\r'])) {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("CSV column name {bad:?} contains a comma, quote or line break"),
            ));
        }
        let mut out = BufWriter::new(File::create(path)?);
        let line = format!("{}\n", header.join(","));
        out.write_all(line.as_bytes())?;
        out.flush()?;
        Ok(Self {
            out,
            path: path.to_path_buf(),
            columns: header.len(),
            rows: 0,
            unflushed: 0,
            flush_every: DEFAULT_FLUSH_EVERY,
            bytes: line.len() as u64,
        })
    }

    /// Reopens a file this writer wrote, to continue it after a restart: checks that it
    /// starts with `header`, cuts it to `length` bytes (what [`CsvWriter::flushed_len`]
    /// returned when the checkpoint was taken, so rows written after it are dropped and
    /// written again) and appends from there.
    ///
    /// # Errors
    /// A `Format` error if the file is shorter than `length`, starts with another header or
    /// `length` does not end a line; any I/O error.
    pub fn resume(path: &Path, header: &[&str], length: u64) -> Result<Self, IoError> {
        use std::io::{Read, Seek, SeekFrom};
        let line = format!("{}\n", header.join(","));
        let mut f = std::fs::OpenOptions::new().read(true).write(true).open(path).map_err(at(path))?;
        let have = f.metadata().map_err(at(path))?.len();
        if have < length || length < line.len() as u64 {
            return Err(IoError::format(
                path,
                format!(
                    "has {have} bytes, the checkpoint expects at least {length} (of which the header is {})",
                    line.len()
                ),
            ));
        }
        let mut head = vec![0u8; length as usize];
        f.read_exact(&mut head).map_err(at(path))?;
        if !head.starts_with(line.as_bytes()) {
            return Err(IoError::format(
                path,
                format!("does not start with the header `{}`", header.join(",")),
            ));
        }
        if head.last() != Some(&b'\n') {
            return Err(IoError::format(path, format!("byte {length} of the checkpoint does not end a row")));
        }
        let rows = head.iter().filter(|&&b| b == b'\n').count() - 1;
        f.set_len(length).map_err(at(path))?;
        f.seek(SeekFrom::End(0)).map_err(at(path))?;
        Ok(Self {
            out: BufWriter::new(f),
            path: path.to_path_buf(),
            columns: header.len(),
            rows,
            unflushed: 0,
            flush_every: DEFAULT_FLUSH_EVERY,
            bytes: length,
        })
    }

    /// Flushes and returns the length of the file in bytes, for a checkpoint (see
    /// [`CsvWriter::resume`]).
    ///
    /// # Errors
    /// Any I/O error from writing.
    pub fn flushed_len(&mut self) -> Result<u64, IoError> {
        self.flush()?;
        // On the disk, not only in the page cache: a checkpoint that survives a power loss
        // must not record more than the file kept.
        self.out.get_ref().sync_data().map_err(at(&self.path))?;
        Ok(self.bytes)
    }

    /// Sets the number of rows after which the buffer is flushed to the file (at least 1;
    /// 1 flushes every row).
    pub fn with_flush_every(mut self, rows: usize) -> Self {
        self.flush_every = rows.max(1);
        self
    }

    /// Appends one row. Non-finite values are written as `NaN`, `inf` or `-inf`.
    ///
    /// # Errors
    /// An `InvalidInput` error (and nothing written) if `values` does not have one value per
    /// header column; any I/O error from writing.
    pub fn row(&mut self, values: &[Real]) -> Result<(), IoError> {
        self.row_io(values).map_err(at(&self.path))
    }

    fn row_io(&mut self, values: &[Real]) -> io::Result<()> {
        if values.len() != self.columns {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "{}: CSV row has {} values, header has {} columns",
                    self.path.display(),
                    values.len(),
                    self.columns
                ),
            ));
        }
        let mut line = String::with_capacity(24 * values.len());
        for (k, v) in values.iter().enumerate() {
            if k > 0 {
                line.push(',');
            }
            line.push_str(&format_real(*v));
        }
        line.push('\n');
        self.out.write_all(line.as_bytes())?;
        self.bytes += line.len() as u64;
        self.rows += 1;
        self.unflushed += 1;
        if self.unflushed >= self.flush_every {
            self.out.flush()?;
            self.unflushed = 0;
        }
        Ok(())
    }

    /// Writes the buffered rows to the file.
    ///
    /// # Errors
    /// Any I/O error from writing.
    pub fn flush(&mut self) -> Result<(), IoError> {
        self.out.flush().map_err(at(&self.path))?;
        self.unflushed = 0;
        Ok(())
    }

    /// Number of data rows written so far (the header not counted).
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns of the header.
    pub fn columns(&self) -> usize {
        self.columns
    }

    /// The file written.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for CsvWriter {
    /// Flushes the buffered rows; an error here cannot be reported and is ignored (call
    /// [`CsvWriter::flush`] first to see it).
    fn drop(&mut self) {
        let _ = self.out.flush();
    }
}

/// A numeric CSV table: its column names and rows.
///
/// Format: lines that start with `#` are comments and blank lines are skipped, anywhere in
/// the file; the first other line is the header (comma-separated names, trimmed, quotes
/// removed); every following line is a row of comma-separated numbers (surrounding blanks
/// allowed; `NaN` and `inf` accepted) with as many values as the header has names. A UTF-8
/// byte-order mark and `\r\n` line ends are accepted.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvTable {
    /// The file read.
    pub path: PathBuf,
    /// Column names.
    pub header: Vec<String>,
    /// Numeric rows, one value per column.
    pub rows: Vec<Vec<Real>>,
}

impl CsvTable {
    /// Reads a table.
    ///
    /// # Errors
    /// [`IoError::Io`] if the file cannot be read; [`IoError::Format`] naming the file and the
    /// 1-based line for a value that is not a number, a row with the wrong number of values,
    /// or a file with no header line.
    pub fn read(path: &Path) -> Result<Self, IoError> {
        let bytes = std::fs::read(path).map_err(at(path))?;
        let text = String::from_utf8_lossy(bytes.strip_prefix(b"\xEF\xBB\xBF".as_slice()).unwrap_or(&bytes));
        // A comment may be indented; blank it, keeping the line, so errors count lines of the
        // file (the reader skips blank lines).
        let text: String = text
            .split_inclusive('\n')
            .map(|line| if line.trim_start().starts_with('#') { "\n" } else { line })
            .collect();
        let mut reader =
            csv::ReaderBuilder::new().trim(csv::Trim::All).has_headers(true).from_reader(text.as_bytes());
        let fail = |e: csv::Error| {
            let line = e.position().map_or(String::new(), |p| format!("line {}: ", p.line()));
            IoError::format(path, format!("{line}{e}"))
        };
        let header: Vec<String> =
            reader.headers().map_err(fail)?.iter().map(|h| h.trim_matches('"').to_string()).collect();
        if header.iter().all(String::is_empty) {
            return Err(IoError::format(path, "no header line"));
        }
        let mut rows = Vec::new();
        for record in reader.records() {
            let record = record.map_err(fail)?;
            let line = record.position().map_or(0, |p| p.line());
            let row = record
                .iter()
                .enumerate()
                .map(|(col, field)| {
                    field.parse::<Real>().map_err(|_| {
                        IoError::format(
                            path,
                            format!("line {line}: column {}: {field:?} is not a number", col + 1),
                        )
                    })
                })
                .collect::<Result<Vec<Real>, IoError>>()?;
            rows.push(row);
        }
        Ok(Self { path: path.to_path_buf(), header, rows })
    }

    /// The index of the column `name`.
    ///
    /// # Errors
    /// [`IoError::Format`] naming the file, its header and the missing column.
    pub fn column(&self, name: &str) -> Result<usize, IoError> {
        self.header.iter().position(|n| n == name).ok_or_else(|| {
            IoError::format(
                &self.path,
                format!("no column `{name}` in the header `{}`", self.header.join(",")),
            )
        })
    }

    /// The values of column `name`, row by row.
    ///
    /// # Errors
    /// As [`CsvTable::column`].
    pub fn values(&self, name: &str) -> Result<Vec<Real>, IoError> {
        let c = self.column(name)?;
        Ok(self.rows.iter().map(|r| r[c]).collect())
    }

    /// The rows as (x, y) pairs of the first two columns (a reference curve).
    pub fn pairs(&self) -> Vec<(Real, Real)> {
        self.rows.iter().filter(|r| r.len() >= 2).map(|r| (r[0], r[1])).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;

    fn temp_file(name: &str) -> PathBuf {
        std::env::temp_dir().join(format!("sph-output-csv-{}-{name}", std::process::id()))
    }

    #[test]
    fn a_resumed_file_drops_the_rows_after_the_checkpoint_and_continues() {
        let path = temp_file("resume.csv");
        let mut w = CsvWriter::create(&path, &["t", "x"]).unwrap();
        w.row(&[0.0, 1.0]).unwrap();
        let len = w.flushed_len().unwrap();
        w.row(&[0.5, 2.0]).unwrap();
        drop(w);
        let mut w = CsvWriter::resume(&path, &["t", "x"], len).unwrap();
        assert_eq!(w.rows(), 1);
        w.row(&[0.5, 3.0]).unwrap();
        drop(w);
        assert_eq!(fs::read_to_string(&path).unwrap(), "t,x\n0,1\n0.5,3\n");
        // Another header, a length past the end or inside a row: errors naming the file.
        for (header, at) in [(["t", "y"], len), (["t", "x"], 1000), (["t", "x"], len - 1)] {
            let e = CsvWriter::resume(&path, &header, at).unwrap_err().to_string();
            assert!(e.contains("resume.csv"), "{e}");
        }
        fs::remove_file(&path).unwrap();
    }

    #[test]
    fn written_rows_read_back_exactly() {
        let path = temp_file("rt.csv");
        let rows = vec![
            vec![0.0, 1.0 / 3.0, -2.5e-12],
            vec![1e-3, 6.02e23, 998.2071],
            vec![Real::MIN_POSITIVE, Real::MAX, -0.0],
        ];
        {
            let mut w = CsvWriter::create(&path, &["time_s", "x_m", "p_Pa"]).unwrap();
            for r in &rows {
                w.row(r).unwrap();
            }
            assert_eq!(w.rows(), 3);
            assert_eq!(w.columns(), 3);
        }
        let t = CsvTable::read(&path).unwrap();
        let (header, back) = (t.header, t.rows);
        assert_eq!(header, ["time_s", "x_m", "p_Pa"]);
        assert_eq!(back.len(), rows.len());
        for (a, b) in back.iter().zip(&rows) {
            let a: Vec<u64> = a.iter().map(|x| x.to_bits()).collect();
            let b: Vec<u64> = b.iter().map(|x| x.to_bits()).collect();
            assert_eq!(a, b);
        }
        fs::remove_file(&path).unwrap();
    }

    #[test]
    fn non_finite_values_round_trip() {
        let path = temp_file("nan.csv");
        let mut w = CsvWriter::create(&path, &["a", "b", "c"]).unwrap();
        w.row(&[Real::NAN, Real::INFINITY, Real::NEG_INFINITY]).unwrap();
        w.flush().unwrap();
        let t = CsvTable::read(&path).unwrap();
        let (_, rows) = (t.header, t.rows);
        assert!(rows[0][0].is_nan());
        assert_eq!(rows[0][1], Real::INFINITY);
        assert_eq!(rows[0][2], Real::NEG_INFINITY);
        drop(w);
        fs::remove_file(&path).unwrap();
    }

    #[test]
    fn wrong_row_length_is_an_error() {
        let path = temp_file("len.csv");
        let mut w = CsvWriter::create(&path, &["a", "b"]).unwrap();
        let e = w.row(&[1.0]).unwrap_err();
        assert!(
            matches!(&e, IoError::Io { source, .. } if source.kind() == io::ErrorKind::InvalidInput),
            "{e}"
        );
        assert!(w.row(&[1.0, 2.0, 3.0]).is_err());
        w.row(&[1.0, 2.0]).unwrap();
        assert_eq!(w.rows(), 1);
        drop(w);
        assert_eq!(fs::read_to_string(&path).unwrap(), "a,b\n1,2\n");
        fs::remove_file(&path).unwrap();
    }

    #[test]
    fn bad_header_is_rejected() {
        let path = temp_file("hdr.csv");
        assert!(CsvWriter::create(&path, &[]).is_err());
        assert!(CsvWriter::create(&path, &["a,b"]).is_err());
        let _ = fs::remove_file(&path);
    }

    #[test]
    fn header_is_on_disk_at_once_and_rows_after_flush_interval() {
        let path = temp_file("flush.csv");
        let mut w = CsvWriter::create(&path, &["t"]).unwrap().with_flush_every(3);
        assert_eq!(fs::read_to_string(&path).unwrap(), "t\n");
        w.row(&[1.0]).unwrap();
        w.row(&[2.0]).unwrap();
        // Not yet flushed (2 < 3 rows buffered).
        assert_eq!(fs::read_to_string(&path).unwrap(), "t\n");
        w.row(&[3.0]).unwrap();
        assert_eq!(fs::read_to_string(&path).unwrap(), "t\n1\n2\n3\n");
        w.row(&[4.5]).unwrap();
        w.flush().unwrap();
        assert_eq!(fs::read_to_string(&path).unwrap(), "t\n1\n2\n3\n4.5\n");
        w.row(&[5.0]).unwrap();
        drop(w);
        assert_eq!(fs::read_to_string(&path).unwrap(), "t\n1\n2\n3\n4.5\n5\n");
        fs::remove_file(&path).unwrap();
    }

    #[test]
    fn create_in_missing_directory_is_an_error() {
        let path = temp_file("nodir").join("x.csv");
        assert!(CsvWriter::create(&path, &["a"]).is_err());
        assert!(CsvTable::read(&path).is_err());
    }

    #[test]
    fn reference_file_with_comments() {
        let path = temp_file("ref.csv");
        fs::write(
            &path,
            "\u{feff}# Lobovsky et al. (2014), sensor P1\r\n# t in s, p in Pa\n\n\"t_s\", p_Pa \r\n0.0, 0\n  # mid comment\n1.5e-1,  2.25E3\n0.3,-4\n",
        )
        .unwrap();
        let t = CsvTable::read(&path).unwrap();
        let (header, rows) = (t.header, t.rows);
        assert_eq!(header, ["t_s", "p_Pa"]);
        assert_eq!(rows, vec![vec![0.0, 0.0], vec![0.15, 2250.0], vec![0.3, -4.0]]);
        fs::remove_file(&path).unwrap();
    }

    #[test]
    fn reference_file_errors_name_the_line() {
        let path = temp_file("bad.csv");
        fs::write(&path, "# c\na,b\n1,2\n3,x4\n").unwrap();
        let e = CsvTable::read(&path).unwrap_err();
        assert!(matches!(e, IoError::Format { .. }), "{e}");
        let msg = e.to_string();
        assert!(msg.contains("line 4") && msg.contains("column 2") && msg.contains("x4"), "{msg}");

        fs::write(&path, "a,b\n1,2\n3\n").unwrap();
        let msg = CsvTable::read(&path).unwrap_err().to_string();
        assert!(msg.contains("line 3") && msg.contains("1 fields"), "{msg}");

        fs::write(&path, "a,b\n1,,2\n").unwrap();
        assert!(CsvTable::read(&path).unwrap_err().to_string().contains("line 2"));

        fs::write(&path, "# only comments\n\n").unwrap();
        assert!(CsvTable::read(&path).unwrap_err().to_string().contains("no header"));

        // Header only: no rows, not an error.
        fs::write(&path, "a,b\n").unwrap();
        let t = CsvTable::read(&path).unwrap();
        assert_eq!((t.header, t.rows), (vec!["a".to_string(), "b".to_string()], Vec::<Vec<Real>>::new()));
        fs::remove_file(&path).unwrap();
    }
}
