//! Observers of the validation metrics that a case asks for (its `validation` field): the
//! dam-break front against Martin & Moyce, and the hydrostatic profile of still water. The wave
//! train has its own module ([`super::wave_train`]).

use super::observer::{state_error, state_key, Ending, Findings, Observer, RunState, Start};
use crate::case::{Case, Validation};
use crate::CaseError;
use sph_analysis::front::{dam_break_front_error, front_position};
use sph_analysis::hydrostatic::hydrostatic_profile;
use sph_core::{Real, State};
use sph_io::{line_plot, CsvTable, Series};
use std::path::{Path, PathBuf};

/// The validation observers of a case (none, or one).
pub(super) fn observers<'a, const D: usize>(
    case: &'a Case,
    case_dir: &Path,
    dir: &Path,
    start: Start,
) -> Result<Vec<Box<dyn Observer<D> + 'a>>, CaseError> {
    let mut out: Vec<Box<dyn Observer<D> + 'a>> = Vec::new();
    match &case.validation {
        Some(Validation::DamBreakFront { reference, column_width, t_range }) => {
            let Some(front) = case.front else {
                return Err(CaseError::invalid("front", "None", "a front is required by DamBreakFront"));
            };
            let reference = CsvTable::read(&case_dir.join(reference))?.pairs();
            let series = match start {
                Start::Fresh => Vec::new(),
                Start::Resume(s) => {
                    let v = s.reals(&format!("{}.series", state_key(FRONT))).map_err(state_error)?;
                    v.chunks_exact(2).map(|c| (c[0], c[1])).collect()
                }
            };
            out.push(Box::new(FrontValidation {
                dir: dir.to_path_buf(),
                wall_x: front.wall_x,
                dp: case.dp,
                gravity: case.gravity_magnitude(),
                column_width: *column_width,
                t_range: *t_range,
                interval: case.diagnostics_interval,
                reference,
                series,
            }));
        }
        Some(Validation::Hydrostatic) => {
            out.push(Box::new(HydrostaticValidation { case, dir: dir.to_path_buf() }))
        }
        _ => {}
    }
    Ok(out)
}

/// The front position every diagnostics interval, compared with the experiment at the end
/// (`front.png`).
struct FrontValidation {
    dir: PathBuf,
    wall_x: Real,
    dp: Real,
    gravity: Real,
    column_width: Real,
    t_range: (Real, Real),
    interval: Real,
    /// The experiment's (T, Z).
    reference: Vec<(Real, Real)>,
    /// The run's (t, front distance from the wall).
    series: Vec<(Real, Real)>,
}

const FRONT: &str = "front_validation";

impl<const D: usize> Observer<D> for FrontValidation {
    fn name(&self) -> &'static str {
        FRONT
    }

    fn save_state(&mut self, key: &str, s: &mut State) -> Result<(), CaseError> {
        s.put_reals(
            format!("{key}.series"),
            &self.series.iter().flat_map(|&(t, x)| [t, x]).collect::<Vec<_>>(),
        );
        Ok(())
    }

    fn interval(&self) -> Real {
        self.interval
    }

    fn observe(&mut self, s: &dyn RunState<D>) -> Result<(), CaseError> {
        self.series.push((s.time(), front_position(s.particles(), self.wall_x, self.dp)));
        Ok(())
    }

    fn finish(
        &mut self,
        _s: &dyn RunState<D>,
        ending: Ending,
        findings: &mut Findings,
    ) -> Result<(), CaseError> {
        if ending == Ending::Unstable {
            return Ok(());
        }
        let e = dam_break_front_error(
            &self.series,
            self.column_width,
            self.gravity,
            &self.reference,
            self.t_range,
        );
        line_plot(
            &self.dir.join("front.png"),
            &format!(
                "Dam-break front: mean error {:.1}% over T in {:?}",
                100.0 * e.mean_relative,
                self.t_range
            ),
            "T = t sqrt(2g/a)",
            "Z = x/a",
            &[
                Series::line("naval-sph", e.simulated.clone()),
                Series::markers("Martin & Moyce (1952)", self.reference.clone()),
            ],
        )?;
        findings.front = Some(e);
        Ok(())
    }
}

/// The pressure profile of the final state against rho0 g (H - z) (`hydrostatic.png`).
struct HydrostaticValidation<'a> {
    case: &'a Case,
    dir: PathBuf,
}

impl<const D: usize> Observer<D> for HydrostaticValidation<'_> {
    fn name(&self) -> &'static str {
        "hydrostatic_validation"
    }

    /// Measures only the final state: nothing to keep.
    fn save_state(&mut self, _key: &str, _s: &mut State) -> Result<(), CaseError> {
        Ok(())
    }

    fn finish(
        &mut self,
        s: &dyn RunState<D>,
        ending: Ending,
        findings: &mut Findings,
    ) -> Result<(), CaseError> {
        if ending == Ending::Unstable {
            return Ok(());
        }
        let c = self.case;
        let floor = c.geometry.tank_min[D - 1];
        let bins = hydrostatic_profile(
            s.particles(),
            c.rho0,
            c.gravity_magnitude(),
            floor,
            c.fluid_top(),
            2.0 * c.dp,
        );
        line_plot(
            &self.dir.join("hydrostatic.png"),
            "Still water: pressure against depth",
            "z [m]",
            "p [Pa]",
            &[
                Series::markers("naval-sph (bin means)", bins.iter().map(|b| (b.z, b.p_mean)).collect()),
                Series::line("rho0 g (H - z)", bins.iter().map(|b| (b.z, b.p_exact)).collect()),
            ],
        )?;
        findings.hydrostatic = Some(bins);
        Ok(())
    }
}
