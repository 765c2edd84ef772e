//! `diagnostics.csv`: the state of the whole run every diagnostics interval, with the books of
//! the open boundaries and, for a dam break, the front.

use super::observer::{state_error, state_key, Ending, Findings, Observer, RunState, Start};
use crate::case::Case;
use crate::CaseError;
use sph_analysis::front::front_position;
use sph_analysis::summary::summary;
use sph_boundary::open::Exchange;
use sph_core::{Real, State};
use sph_io::CsvWriter;
use std::path::Path;

/// The columns of every run.
const COLUMNS: [&str; 15] = [
    "t",
    "dt",
    "step",
    "particles",
    "mass",
    "kinetic_energy",
    "rho_min",
    "rho_max",
    "speed_max",
    "created",
    "removed",
    "mass_in",
    "mass_out",
    "flux_in",
    "flux_out",
];

/// The refinement ledger's columns (runs with `refinement`), counts since the start, the
/// initial refinement included; masses in kg (2D: kg/m).
const REFINEMENT_COLUMNS: [&str; 8] = [
    "splits",
    "merges",
    "split_blocked",
    "merge_blocked",
    "refine_created",
    "refine_removed",
    "refine_mass_created",
    "refine_mass_removed",
];

/// Writes one row of `diagnostics.csv` per observation.
pub(super) struct Diagnostics<'a> {
    case: &'a Case,
    csv: CsvWriter,
    row: Vec<Real>,
    /// Time and open-boundary books at the previous row, for the fluxes over the interval.
    last_books: (Real, Exchange),
}

impl<'a> Diagnostics<'a> {
    pub(super) fn create(case: &'a Case, dir: &Path, start: Start) -> Result<Self, CaseError> {
        let mut header = COLUMNS.to_vec();
        if case.front.is_some() {
            header.push("front_x");
        }
        if case.refinement.is_some() {
            header.extend_from_slice(&REFINEMENT_COLUMNS);
        }
        let key = state_key(NAME);
        let csv = start.csv(&dir.join("diagnostics.csv"), &header, &format!("{key}.csv"))?;
        let last_books = match start {
            Start::Fresh => (0.0, Exchange::default()),
            Start::Resume(s) => (
                s.real(&format!("{key}.books_time")).map_err(state_error)?,
                Exchange::restore_state(&format!("{key}.books"), s).map_err(state_error)?,
            ),
        };
        Ok(Self { case, csv, row: Vec::with_capacity(header.len()), last_books })
    }
}

const NAME: &str = "diagnostics";

impl<const D: usize> Observer<D> for Diagnostics<'_> {
    fn name(&self) -> &'static str {
        NAME
    }

    fn save_state(&mut self, key: &str, s: &mut State) -> Result<(), CaseError> {
        s.put_count(format!("{key}.csv"), self.csv.flushed_len()?);
        let (t, books) = self.last_books;
        s.put_real(format!("{key}.books_time"), t);
        books.save_state(&format!("{key}.books"), s);
        Ok(())
    }

    fn interval(&self) -> Real {
        self.case.diagnostics_interval
    }

    fn observe(&mut self, s: &dyn RunState<D>) -> Result<(), CaseError> {
        let sm = summary(s.particles());
        let books = s.exchanged();
        let (then, before) = self.last_books;
        let span = s.time() - then;
        let rate = |now: Real, then: Real| if span > 0.0 { (now - then) / span } else { 0.0 };
        let (flux_in, flux_out) =
            (rate(books.mass_in, before.mass_in), rate(books.mass_out, before.mass_out));
        self.last_books = (s.time(), books);
        self.row.clear();
        self.row.extend_from_slice(&[
            s.time(),
            s.last_dt(),
            s.steps() as Real,
            s.particles().len() as Real,
            sm.mass,
            sm.kinetic_energy,
            sm.rho_min,
            sm.rho_max,
            sm.speed_max,
            books.created as Real,
            books.removed as Real,
            books.mass_in,
            books.mass_out,
            flux_in,
            flux_out,
        ]);
        if let Some(f) = self.case.front {
            self.row.push(front_position(s.particles(), f.wall_x, self.case.dp));
        }
        if self.case.refinement.is_some() {
            let l = s.refined();
            self.row.extend_from_slice(&[
                l.splits as Real,
                l.merges as Real,
                l.blocked as Real,
                l.merge_blocked as Real,
                l.created as Real,
                l.removed as Real,
                l.mass_created,
                l.mass_removed,
            ]);
        }
        Ok(self.csv.row(&self.row)?)
    }

    fn finish(
        &mut self,
        _s: &dyn RunState<D>,
        _ending: Ending,
        _findings: &mut Findings,
    ) -> Result<(), CaseError> {
        Ok(self.csv.flush()?)
    }
}
