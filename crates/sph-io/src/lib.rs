//! Files of naval-sph: particle snapshots for ParaView, CSV tables and PNG plots.
//!
//! - [`write_vtu`] writes a particle set as a VTK XML UnstructuredGrid (`.vtu`, raw appended
//!   binary); [`PvdSeries`] keeps the ParaView collection (`.pvd`) of a run; [`VtuFile`],
//!   [`read_vtu`] and [`read_pvd`] read them back with an XML parser (quick-xml) for
//!   post-processing.
//! - [`CsvWriter`] writes numeric time series; [`CsvTable`] reads any numeric CSV (reference
//!   data with `#` comment lines, or what a run wrote) with the `csv` crate, columns looked up
//!   by name.
//! - [`read_stl`] and [`write_stl`]: triangulated surfaces (hulls) through `stl_io`.
//! - [`line_plot`], [`scatter_field_plot`] and [`bar_chart`] draw 1000 x 700 PNGs with an
//!   embedded font, so they need no system fonts.
//! - [`write_checkpoint`] and [`read_checkpoint`]: a run's saved state (`sph_core::State`)
//!   with a format version and a checksum, written atomically.
//! - [`ron_path`]: a value of a RON document named by a path and replaced (the case layer's
//!   `--set` overrides).
//!
//! Files that a stopped run could leave half-written are protected: `.vtu` and `.pvd` files
//! are written to a temporary file and renamed, and CSV rows are flushed regularly. Every
//! error is returned as an [`IoError`] that names the file, never panicked on. Units are SI
//! throughout (m, s, kg, Pa).
#![deny(missing_docs)]

mod checkpoint;
mod csv;
mod plot;
pub mod ron_path;
mod stl;
mod vtu;
mod vtu_read;

pub use crate::csv::{CsvTable, CsvWriter, DEFAULT_FLUSH_EVERY};
pub use checkpoint::{
    decode_checkpoint, encode_checkpoint, read_checkpoint, write_checkpoint, CHECKPOINT_MAGIC,
    CHECKPOINT_VERSION,
};
pub use plot::{
    bar_chart, line_plot, scatter_field_plot, BarPanel, Series, SeriesStyle, PLOT_HEIGHT, PLOT_WIDTH,
};
pub use stl::{read_stl, write_stl, TriangleMesh};
pub use vtu::{write_pvtu, write_vtu, PvdSeries};
pub use vtu_read::{read_pvd, read_vtu, VtuFile};

use sph_core::Real;
use std::ffi::OsString;
use std::fs::{self, File};
use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Errors of reading and writing files; each names the file.
#[derive(Debug, Error)]
pub enum IoError {
    /// The operating system refused (missing file, read-only or full disk, ...).
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        source: io::Error,
    },
    /// A file does not have the expected format.
    #[error("{}: {message}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong, and where in the file.
        message: String,
    },
    /// A plot could not be drawn or saved.
    #[error("{}: plot: {message}", path.display())]
    Plot {
        /// The image file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

impl IoError {
    /// A format error of `path`.
    pub fn format(path: &Path, message: impl std::fmt::Display) -> Self {
        IoError::Format { path: path.to_path_buf(), message: message.to_string() }
    }
}

/// Wraps an I/O error with the path it concerns.
pub(crate) fn at(path: &Path) -> impl Fn(io::Error) -> IoError + '_ {
    move |source| IoError::Io { path: path.to_path_buf(), source }
}

/// Writes a file through a `BufWriter` to `path` + `.tmp`, then renames it to `path`.
/// Removes the temporary file (best effort) on failure.
pub(crate) fn write_atomically(
    path: &Path,
    body: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>,
) -> io::Result<()> {
    let mut tmp: OsString = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    let result = (|| {
        let mut w = BufWriter::with_capacity(1 << 16, File::create(&tmp)?);
        body(&mut w)?;
        let f = w.into_inner().map_err(io::IntoInnerError::into_error)?;
        // On the disk before the rename, so a power loss leaves the old file or the whole new one.
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// Formats a real so that it parses back to the same value: plain notation for moderate
/// magnitudes, exponent notation otherwise (both are Rust's shortest round-trip forms).
pub fn format_real(x: Real) -> String {
    let a = x.abs();
    if x == 0.0 || !x.is_finite() || (1e-4..1e7).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}
