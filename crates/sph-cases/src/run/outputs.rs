//! Observers that write the state of a run: VTK snapshots, the gauges and the picture of the
//! final state.

use super::observer::{state_error, state_key, Ending, Findings, Observer, RunState, Start};
use crate::case::{Case, Gauge, KernelName};
use crate::CaseError;
use sph_analysis::gauge::{self, water_level, water_level_beside_walls};
use sph_core::{ParticleKind, ParticleSet, Real, State};
use sph_io::{scatter_field_plot, write_vtu, CsvWriter, PvdSeries};
use sph_kernels::{CubicSpline, Kernel, QuinticSpline, WendlandC2};
use std::path::{Path, PathBuf};

/// `particles.pvd` and `vtk/particles_NNNNN.vtu`, every output interval.
pub(super) struct Snapshots {
    dir: PathBuf,
    pvd: PvdSeries,
    written: usize,
    interval: Real,
}

impl Snapshots {
    pub(super) fn create(case: &Case, dir: &Path, start: Start) -> Result<Self, CaseError> {
        let pvd = particle_series(dir, start, &state_key(SNAPSHOTS))?;
        let written = pvd.entries().len();
        Ok(Self { dir: dir.to_path_buf(), pvd, written, interval: case.output_interval })
    }
}

/// `particles.pvd` in `dir`: new, or for a resumed run the entries saved under `key`
/// ([`save_particle_series`]).
pub(crate) fn particle_series(dir: &Path, start: Start, key: &str) -> Result<PvdSeries, CaseError> {
    let Start::Resume(s) = start else { return Ok(PvdSeries::new(dir, "particles")?) };
    let times = s.reals(&format!("{key}.times")).map_err(state_error)?;
    let names = s.text(&format!("{key}.files")).map_err(state_error)?;
    let names: Vec<&str> = if names.is_empty() { Vec::new() } else { names.split('\n').collect() };
    if names.len() != times.len() {
        return Err(state_error(sph_core::CoreError::State {
            key: format!("{key}.files"),
            problem: format!("names {} files for {} times", names.len(), times.len()),
        }));
    }
    let entries = times.iter().zip(names).map(|(&t, n)| (t, n.to_string())).collect();
    Ok(PvdSeries::resume(dir, "particles", entries)?)
}

/// Writes the entries of a snapshot series under `key`, for [`particle_series`].
pub(crate) fn save_particle_series(pvd: &PvdSeries, key: &str, s: &mut State) {
    let e = pvd.entries();
    s.put_reals(format!("{key}.times"), &e.iter().map(|(t, _)| *t).collect::<Vec<_>>());
    s.put_text(format!("{key}.files"), &e.iter().map(|(_, n)| n.as_str()).collect::<Vec<_>>().join("\n"));
}

const SNAPSHOTS: &str = "snapshots";

impl<const D: usize> Observer<D> for Snapshots {
    fn name(&self) -> &'static str {
        SNAPSHOTS
    }

    /// The series so far; the .vtu files are complete when written (renamed into place).
    fn save_state(&mut self, key: &str, s: &mut State) -> Result<(), CaseError> {
        save_particle_series(&self.pvd, key, s);
        Ok(())
    }

    fn interval(&self) -> Real {
        self.interval
    }

    fn observe(&mut self, s: &dyn RunState<D>) -> Result<(), CaseError> {
        let name = format!("vtk/particles_{:05}.vtu", self.written);
        write_vtu(&self.dir.join(&name), s.particles(), s.time())?;
        self.pvd.add(s.time(), &name)?;
        self.written += 1;
        Ok(())
    }
}

/// The water level above the floor at `gauge`, m, with the case's kernel
/// ([`sph_analysis::gauge::water_level`], or `water_level_beside_walls` for a gauge beside a wall).
pub fn gauge_level<const D: usize>(case: &Case, p: &ParticleSet<D>, gauge: &Gauge) -> Real {
    let g = gauge::Gauge {
        at: &gauge.position,
        floor: case.geometry.tank_min[D - 1],
        dp: case.dp,
        step: gauge.step(case.dp),
        mirror: case.symmetry_plane(),
    };
    let beside = gauge.beside_walls;
    match case.kernel {
        KernelName::CubicSpline => level_with(p, &CubicSpline, &g, beside),
        KernelName::WendlandC2 => level_with(p, &WendlandC2, &g, beside),
        KernelName::QuinticSpline => level_with(p, &QuinticSpline, &g, beside),
    }
}

/// A gauge's level with kernel `K`, beside walls or not.
fn level_with<const D: usize, K: Kernel<D>>(
    p: &ParticleSet<D>,
    kernel: &K,
    g: &gauge::Gauge<'_>,
    beside_walls: bool,
) -> Real {
    if beside_walls {
        water_level_beside_walls(p, kernel, g)
    } else {
        water_level(p, kernel, g)
    }
}

/// `gauges.csv`: the water level at each gauge of the case, every diagnostics interval.
pub(super) struct Gauges<'a> {
    case: &'a Case,
    csv: CsvWriter,
    row: Vec<Real>,
}

impl<'a> Gauges<'a> {
    /// The gauges of a case; `None` for a case without any.
    pub(super) fn create(case: &'a Case, dir: &Path, start: Start) -> Result<Option<Self>, CaseError> {
        if case.gauges.is_empty() {
            return Ok(None);
        }
        let names: Vec<&str> =
            std::iter::once("t").chain(case.gauges.iter().map(|g| g.name.as_str())).collect();
        let csv = start.csv(&dir.join("gauges.csv"), &names, &format!("{}.csv", state_key(GAUGES)))?;
        Ok(Some(Self { case, csv, row: Vec::with_capacity(names.len()) }))
    }
}

const GAUGES: &str = "gauges";

impl<const D: usize> Observer<D> for Gauges<'_> {
    fn name(&self) -> &'static str {
        GAUGES
    }

    fn save_state(&mut self, key: &str, s: &mut State) -> Result<(), CaseError> {
        s.put_count(format!("{key}.csv"), self.csv.flushed_len()?);
        Ok(())
    }

    fn interval(&self) -> Real {
        self.case.diagnostics_interval
    }

    fn observe(&mut self, s: &dyn RunState<D>) -> Result<(), CaseError> {
        self.row.clear();
        self.row.push(s.time());
        for gauge in &self.case.gauges {
            self.row.push(gauge_level(self.case, s.particles(), gauge));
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

/// `final_state.png`: the particles in the x-(vertical) plane at the end of a finished run,
/// fluid coloured by speed and walls grey.
pub(super) struct FinalPicture {
    pub(super) dir: PathBuf,
}

impl<const D: usize> Observer<D> for FinalPicture {
    fn name(&self) -> &'static str {
        "final_picture"
    }

    /// Draws only at the end, from the final state: nothing to keep.
    fn save_state(&mut self, _key: &str, _s: &mut State) -> Result<(), CaseError> {
        Ok(())
    }

    fn finish(
        &mut self,
        s: &dyn RunState<D>,
        ending: Ending,
        _findings: &mut Findings,
    ) -> Result<(), CaseError> {
        if ending == Ending::Unstable {
            return Ok(());
        }
        let p = s.particles();
        let points: Vec<(Real, Real)> = p.positions().iter().map(|x| (x[0], x[D - 1])).collect();
        let values: Vec<Real> = p
            .velocities()
            .iter()
            .zip(p.kinds())
            .map(|(v, &k)| if k == ParticleKind::Fluid { v.norm() } else { Real::NAN })
            .collect();
        let path = self.dir.join("final_state.png");
        scatter_field_plot(&path, &format!("t = {:.4} s", s.time()), &points, &values, "speed [m/s]")?;
        // A run of several resolutions also gets its particles coloured by spacing,
        // (m / rho)^(1/D), the size each particle stands for.
        let fluid = (0..p.len()).filter(|&i| p.kinds()[i] == ParticleKind::Fluid);
        let (lo, hi) = fluid
            .map(|i| p.smoothing_lengths()[i])
            .fold((Real::INFINITY, 0.0 as Real), |(a, b), h| (a.min(h), b.max(h)));
        if lo < hi {
            let spacing: Vec<Real> = (0..p.len())
                .map(|i| {
                    if p.kinds()[i] == ParticleKind::Fluid {
                        1e3 * (p.masses()[i] / p.densities()[i]).powf(1.0 / D as Real)
                    } else {
                        Real::NAN
                    }
                })
                .collect();
            let path = self.dir.join("final_spacing.png");
            scatter_field_plot(
                &path,
                &format!("t = {:.4} s", s.time()),
                &points,
                &spacing,
                "particle spacing [mm]",
            )?;
        }
        Ok(())
    }
}
