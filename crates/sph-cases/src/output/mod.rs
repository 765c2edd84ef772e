//! Output of the validation cases: particle snapshots for ParaView, CSV time series, and PNG
//! plots.
//!
//! - [`vtk`]: [`write_vtu`] writes a particle set as a VTK XML UnstructuredGrid (`.vtu`,
//!   binary appended data); [`PvdSeries`] keeps the ParaView collection (`.pvd`) of a run;
//!   [`read_vtu`] and [`read_pvd`] read them back for post-processing.
//! - [`csv`]: [`CsvWriter`] writes numeric time series; [`read_reference_csv`] reads the
//!   reference data (experiments, analytical solutions) the results are compared with.
//! - [`plot`]: [`line_plot`] and [`scatter_field_plot`] draw 1000 x 700 PNGs with an embedded
//!   font, so they need no system fonts.
//!
//! Files that a stopped run could leave half-written are protected: `.vtu` and `.pvd` files
//! are written to a temporary file and renamed, and CSV rows are flushed regularly. All I/O
//! errors are returned, never panicked on. Units are SI throughout (m, s, kg, Pa).

pub mod csv;
pub mod plot;
pub mod vtk;

pub use self::csv::{read_reference_csv, CsvWriter, DEFAULT_FLUSH_EVERY};
pub use self::plot::{
    bar_chart, line_plot, scatter_field_plot, BarPanel, PlotError, Series, SeriesStyle, PLOT_HEIGHT,
    PLOT_WIDTH,
};
pub use self::vtk::{read_pvd, read_vtu, write_vtu, PvdSeries, VtuFile};
