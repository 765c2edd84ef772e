//! `forces.csv`: the force and moment of the fluid on each body, averaged over each
//! diagnostics interval (time-weighted over the steps), the force's pressure and viscous
//! parts, and drag and lift coefficients when the case gives a reference speed. Rows: `t,
//! body, fx, fy[, fz], moment (2D: mz; 3D: mx, my, mz), fx_pressure, fy_pressure[,
//! fz_pressure], fx_viscous, fy_viscous[, fz_viscous][, cd, cl]`; drag is along x, lift along
//! the vertical axis.

use super::observer::{state_error, state_key, Ending, Findings, Observer, RunState, Start};
use crate::case::Case;
use crate::CaseError;
use sph_analysis::loads::coefficient_scale;
use sph_core::{Real, State, Vector};
use sph_io::CsvWriter;
use sph_solver::BodyLoad;
use std::path::Path;

/// The load log of a case with bodies.
pub(super) struct ForceLog<const D: usize> {
    csv: CsvWriter,
    /// Time-integrated loads since the last row, N s, and the time span, s.
    sums: Vec<BodyLoad<D>>,
    span: Real,
    /// 1 / (rho0 U^2 L / 2) per body, when coefficients are asked for.
    scale: Option<Vec<Real>>,
    row: Vec<Real>,
    interval: Real,
}

impl<const D: usize> ForceLog<D> {
    /// The log of a case with bodies; `None` without bodies. When the wall model gives no
    /// loads (a repulsive force) the run says so on stderr and writes no file.
    pub(super) fn create(
        case: &Case,
        dir: &Path,
        available: bool,
        start: Start,
    ) -> Result<Option<Self>, CaseError> {
        let bodies = case.geometry.bodies.len();
        if bodies == 0 {
            return Ok(None);
        }
        if !available {
            eprintln!(
                "forces.csv not written: wall model {} adds a force and leaves its particles out of \
                 the fluid's sums, so the loads on bodies are not computed",
                case.boundary.as_str()
            );
            return Ok(None);
        }
        let mut header = vec!["t", "body", "fx", "fy"];
        if D == 3 {
            header.extend(["fz", "mx", "my", "mz", "fx_pressure", "fy_pressure", "fz_pressure"]);
            header.extend(["fx_viscous", "fy_viscous", "fz_viscous"]);
        } else {
            header.extend(["moment", "fx_pressure", "fy_pressure", "fx_viscous", "fy_viscous"]);
        }
        // 2D: per metre of span, over the diameter or chord; 3D: over the reference area
        // (a hull's wetted surface, another body's frontal area).
        let scale = case.force_coefficients.map(|f| {
            header.extend(["cd", "cl"]);
            let side_wall = case.geometry.tank_min.get(1).copied().unwrap_or(0.0);
            case.geometry
                .bodies
                .iter()
                .map(|b| match (D, b.reference_area(side_wall, case.dp)) {
                    (3, Some(area)) => 2.0 / (case.rho0 * f.speed * f.speed * area),
                    _ => coefficient_scale(case.rho0, f.speed, b.reference_length()),
                })
                .collect()
        });
        let key = state_key(NAME);
        let csv = start.csv(&dir.join("forces.csv"), &header, &format!("{key}.csv"))?;
        let (mut sums, mut span) = (vec![BodyLoad::default(); bodies], 0.0);
        if let Start::Resume(s) = start {
            let width = 3 * D + 3;
            let v = s.reals_n(&format!("{key}.sums"), width * bodies + 1).map_err(state_error)?;
            for (sum, c) in sums.iter_mut().zip(v.chunks_exact(width)) {
                sum.force = Vector::<D>::from_column_slice(&c[..D]);
                sum.pressure = Vector::<D>::from_column_slice(&c[D..2 * D]);
                sum.viscous = Vector::<D>::from_column_slice(&c[2 * D..3 * D]);
                sum.moment.copy_from_slice(&c[3 * D..]);
            }
            span = v[width * bodies];
        }
        Ok(Some(Self { csv, sums, span, scale, row: Vec::new(), interval: case.diagnostics_interval }))
    }
}

const NAME: &str = "forces";

impl<const D: usize> Observer<D> for ForceLog<D> {
    fn name(&self) -> &'static str {
        NAME
    }

    fn save_state(&mut self, key: &str, s: &mut State) -> Result<(), CaseError> {
        s.put_count(format!("{key}.csv"), self.csv.flushed_len()?);
        let mut v: Vec<Real> = Vec::new();
        for sum in &self.sums {
            v.extend(
                sum.force.iter().chain(sum.pressure.iter()).chain(sum.viscous.iter()).chain(&sum.moment),
            );
        }
        v.push(self.span);
        s.put_reals(format!("{key}.sums"), &v);
        Ok(())
    }

    fn interval(&self) -> Real {
        self.interval
    }

    fn observes_start(&self) -> bool {
        false
    }

    fn after_step(&mut self, s: &dyn RunState<D>) -> Result<(), CaseError> {
        let Some(loads) = s.body_loads() else { return Ok(()) };
        let dt = s.last_dt();
        for (sum, load) in self.sums.iter_mut().zip(loads) {
            sum.force += load.force * dt;
            sum.pressure += load.pressure * dt;
            sum.viscous += load.viscous * dt;
            for (a, m) in sum.moment.iter_mut().zip(load.moment) {
                *a += m * dt;
            }
        }
        self.span += dt;
        Ok(())
    }

    /// One row per body: the mean load since the last row (none if no time has passed).
    fn observe(&mut self, s: &dyn RunState<D>) -> Result<(), CaseError> {
        if self.span <= 0.0 {
            return Ok(());
        }
        for (b, sum) in self.sums.iter_mut().enumerate() {
            let f = sum.force / self.span;
            self.row.clear();
            self.row.push(s.time());
            self.row.push(b as Real);
            self.row.extend(f.iter());
            if D == 3 {
                self.row.extend(sum.moment.iter().map(|m| m / self.span));
            } else {
                self.row.push(sum.moment[2] / self.span);
            }
            self.row.extend((sum.pressure / self.span).iter());
            self.row.extend((sum.viscous / self.span).iter());
            if let Some(scale) = &self.scale {
                self.row.push(f[0] * scale[b]);
                self.row.push(f[D - 1] * scale[b]);
            }
            self.csv.row(&self.row)?;
            *sum = BodyLoad::default();
        }
        self.span = 0.0;
        Ok(())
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
