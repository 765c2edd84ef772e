//! Plain CSV time series output, and a reader for reference-data CSV files.
//!
//! [`CsvWriter`] writes a header line and then one line of numbers per call to
//! [`row`](CsvWriter::row). Numbers are written in Rust's shortest round-trip form, so
//! reading a file back gives exactly the values written. The writer flushes every
//! [`DEFAULT_FLUSH_EVERY`] rows (configurable), on [`flush`](CsvWriter::flush) and when
//! dropped, so the rows written so far survive a run that is stopped.
//!
//! [`read_reference_csv`] reads the comma-separated reference data of the validation cases
//! (experimental or analytical curves): `#` comment lines, a header line, numeric rows.
//!
//! The values carry whatever units the columns name; by convention SI (m, s, Pa, N, kg/m^3)
//! with the unit in the column name, e.g. `time_s`.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use sph_core::Real;

use super::vtk::format_real;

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
}

impl CsvWriter {
    /// Creates (or truncates) `path` and writes the header line, flushed at once.
    ///
    /// # Errors
    /// An `InvalidInput` error if the header is empty or a column name contains a comma, a
    /// double quote or a line break (these would need quoting, which the reader does not
    /// do); any I/O error from creating or writing the file.
    pub fn create(path: &Path, header: &[&str]) -> io::Result<Self> {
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
        writeln!(out, "{}", header.join(","))?;
        out.flush()?;
        Ok(Self {
            out,
            path: path.to_path_buf(),
            columns: header.len(),
            rows: 0,
            unflushed: 0,
            flush_every: DEFAULT_FLUSH_EVERY,
        })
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
    pub fn row(&mut self, values: &[Real]) -> io::Result<()> {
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
        self.rows += 1;
        self.unflushed += 1;
        if self.unflushed >= self.flush_every {
            self.flush()?;
        }
        Ok(())
    }

    /// Writes the buffered rows to the file.
    ///
    /// # Errors
    /// Any I/O error from writing.
    pub fn flush(&mut self) -> io::Result<()> {
        self.out.flush()?;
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

/// Reads a reference-data CSV file: returns the column names and the numeric rows.
///
/// Format: lines whose first non-blank character is `#` are comments and blank lines are
/// skipped, anywhere in the file; the first other line is the header (comma-separated
/// names, trimmed, surrounding double quotes removed); every following line is a row of
/// comma-separated numbers (surrounding blanks allowed; `NaN` and `inf` accepted) with as
/// many values as the header has names. A UTF-8 byte-order mark and `\r\n` line ends are
/// accepted.
///
/// # Errors
/// Any I/O error from reading; an `InvalidData` error naming the file and the 1-based line
/// number for a value that is not a number, a row with the wrong number of values, or a
/// file with no header line.
pub fn read_reference_csv(path: &Path) -> io::Result<(Vec<String>, Vec<Vec<Real>>)> {
    let text = std::fs::read_to_string(path)?;
    let bad = |line: usize, msg: String| {
        io::Error::new(io::ErrorKind::InvalidData, format!("{}:{line}: {msg}", path.display()))
    };
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    let mut header: Option<Vec<String>> = None;
    let mut rows = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let number = k + 1;
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        match &header {
            None => {
                let names: Vec<String> =
                    line.split(',').map(|f| f.trim().trim_matches('"').trim().to_string()).collect();
                header = Some(names);
            }
            Some(names) => {
                let mut row = Vec::with_capacity(names.len());
                for (col, field) in line.split(',').enumerate() {
                    let field = field.trim();
                    let value = field
                        .parse::<Real>()
                        .map_err(|_| bad(number, format!("column {}: {field:?} is not a number", col + 1)))?;
                    row.push(value);
                }
                if row.len() != names.len() {
                    return Err(bad(
                        number,
                        format!("{} values, but the header has {} columns", row.len(), names.len()),
                    ));
                }
                rows.push(row);
            }
        }
    }
    let header = header.ok_or_else(|| {
        io::Error::new(io::ErrorKind::InvalidData, format!("{}: no header line", path.display()))
    })?;
    Ok((header, rows))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;

    fn temp_file(name: &str) -> PathBuf {
        std::env::temp_dir().join(format!("sph-output-csv-{}-{name}", std::process::id()))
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
        let (header, back) = read_reference_csv(&path).unwrap();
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
        let (_, rows) = read_reference_csv(&path).unwrap();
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
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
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
        assert!(read_reference_csv(&path).is_err());
    }

    #[test]
    fn reference_file_with_comments() {
        let path = temp_file("ref.csv");
        fs::write(
            &path,
            "\u{feff}# Lobovsky et al. (2014), sensor P1\r\n# t in s, p in Pa\n\n\"t_s\", p_Pa \r\n0.0, 0\n  # mid comment\n1.5e-1,  2.25E3\n0.3,-4\n",
        )
        .unwrap();
        let (header, rows) = read_reference_csv(&path).unwrap();
        assert_eq!(header, ["t_s", "p_Pa"]);
        assert_eq!(rows, vec![vec![0.0, 0.0], vec![0.15, 2250.0], vec![0.3, -4.0]]);
        fs::remove_file(&path).unwrap();
    }

    #[test]
    fn reference_file_errors_name_the_line() {
        let path = temp_file("bad.csv");
        fs::write(&path, "# c\na,b\n1,2\n3,x4\n").unwrap();
        let e = read_reference_csv(&path).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidData);
        let msg = e.to_string();
        assert!(msg.contains(":4:") && msg.contains("column 2") && msg.contains("x4"), "{msg}");

        fs::write(&path, "a,b\n1,2\n3\n").unwrap();
        let msg = read_reference_csv(&path).unwrap_err().to_string();
        assert!(msg.contains(":3:") && msg.contains("1 values"), "{msg}");

        fs::write(&path, "a,b\n1,,2\n").unwrap();
        assert!(read_reference_csv(&path).unwrap_err().to_string().contains(":2:"));

        fs::write(&path, "# only comments\n\n").unwrap();
        assert!(read_reference_csv(&path).unwrap_err().to_string().contains("no header"));

        // Header only: no rows, not an error.
        fs::write(&path, "a,b\n").unwrap();
        assert_eq!(read_reference_csv(&path).unwrap(), (vec!["a".to_string(), "b".to_string()], vec![]));
        fs::remove_file(&path).unwrap();
    }
}
