//! The steady wave train behind a submerged body (a `WaveTrain` case): its observer samples
//! the free surface, the velocity field, the load on the body and the followed particles; at
//! the end the measure of `sph_analysis::wave_train` is written out as free_surface.csv and
//! .png, waves.csv, current.csv and .png, paths.csv and .png and streamlines.png.

use super::observer::{state_error, state_key, Ending, Findings, Observer, RunState, Start};
use crate::case::{Case, PathRelease, Validation};
use crate::CaseError;
use sph_analysis::current::MeanField;
use sph_analysis::loads::TimeMean;
use sph_analysis::paths::Paths;
use sph_analysis::wave_train::{measure_wave_train, WaveReport, WaveSetup};
use sph_analysis::waves::{surface_elevation, ElevationMean};
use sph_core::{Real, State};
use sph_geometry::polygon_area;
use sph_io::{line_plot, CsvWriter, Series};
use std::path::{Path, PathBuf};

/// The time-averaged velocity field a WaveTrain case collects over its steady part: the
/// wave-analysis x range, from the bed to a quarter of the depth above the level, cells of
/// 2 dp. The run and the re-analysis of its snapshots use the same one.
pub fn wave_field(case: &Case, level: Real, x_range: (Real, Real)) -> MeanField {
    let floor = case.geometry.tank_min.last().copied().unwrap_or(0.0);
    let top = level + 0.25 * (level - floor);
    MeanField::new([x_range.0, floor], [x_range.1, top], 2.0 * case.dp)
}

/// Samples a wave-train case: the load on body 0 every step of the steady part, the free
/// surface and the velocity field every diagnostics interval of it, and the followed
/// particles every diagnostics interval from their release (the start of the steady part,
/// or t = 0).
pub(super) struct WaveTrainObserver<'a> {
    case: &'a Case,
    dir: PathBuf,
    level: Real,
    steady_from: Real,
    x_range: (Real, Real),
    surface: ElevationMean,
    field: MeanField,
    /// The start positions, until the paths are released; then the paths.
    starts: Vec<[Real; 2]>,
    paths: Option<Paths>,
    release: PathRelease,
    load: TimeMean<2>,
}

impl<'a> WaveTrainObserver<'a> {
    /// The observer of a WaveTrain case; `None` for other cases.
    pub(super) fn create<const D: usize>(
        case: &'a Case,
        dir: &Path,
        solver: &dyn RunState<D>,
        start: Start,
    ) -> Result<Option<Self>, CaseError> {
        let Some(Validation::WaveTrain { level, steady_from, x_range, paths, paths_release, .. }) =
            &case.validation
        else {
            return Ok(None);
        };
        let starts: Vec<[Real; 2]> = paths.iter().map(|p| [p[0], p[1]]).collect();
        let mut field = wave_field(case, *level, *x_range);
        let (surface, followed, load) = match start {
            Start::Fresh => {
                let followed = (*paths_release == PathRelease::Start).then(|| {
                    let mut followed = Paths::choose(solver.particles(), &starts);
                    followed.record(solver.particles(), solver.time());
                    followed
                });
                (ElevationMean::default(), followed, TimeMean::default())
            }
            Start::Resume(s) => {
                let key = state_key(NAME);
                field.restore_state(&format!("{key}.field"), s).map_err(state_error)?;
                let released = s.count(&format!("{key}.released")).map_err(state_error)? == 1;
                let followed = if released {
                    Some(Paths::restore_state(&format!("{key}.paths"), s).map_err(state_error)?)
                } else {
                    None
                };
                (
                    ElevationMean::restore_state(&format!("{key}.surface"), s).map_err(state_error)?,
                    followed,
                    TimeMean::restore_state(&format!("{key}.load"), s).map_err(state_error)?,
                )
            }
        };
        Ok(Some(Self {
            case,
            dir: dir.to_path_buf(),
            level: *level,
            steady_from: *steady_from,
            x_range: *x_range,
            surface,
            field,
            starts,
            paths: followed,
            release: *paths_release,
            load,
        }))
    }
}

const NAME: &str = "wave_train";

impl<const D: usize> Observer<D> for WaveTrainObserver<'_> {
    fn name(&self) -> &'static str {
        NAME
    }

    fn save_state(&mut self, key: &str, s: &mut State) -> Result<(), CaseError> {
        self.field.save_state(&format!("{key}.field"), s);
        self.surface.save_state(&format!("{key}.surface"), s);
        self.load.save_state(&format!("{key}.load"), s);
        s.put_count(format!("{key}.released"), self.paths.is_some() as u64);
        if let Some(p) = &self.paths {
            p.save_state(&format!("{key}.paths"), s);
        }
        Ok(())
    }

    fn interval(&self) -> Real {
        self.case.diagnostics_interval
    }

    /// Paths released at the start are chosen and recorded when the observer is made.
    fn observes_start(&self) -> bool {
        false
    }

    fn observes_end(&self) -> bool {
        false
    }

    fn after_step(&mut self, s: &dyn RunState<D>) -> Result<(), CaseError> {
        if s.time() >= self.steady_from {
            if let Some(load) = s.body_loads().and_then(|l| l.first()) {
                self.load.add([load.force[0], load.force[D - 1]], s.last_dt());
            }
        }
        Ok(())
    }

    fn observe(&mut self, s: &dyn RunState<D>) -> Result<(), CaseError> {
        if self.paths.is_none() && self.release == PathRelease::Steady && s.time() >= self.steady_from {
            self.paths = Some(Paths::choose(s.particles(), &self.starts));
        }
        if let Some(paths) = self.paths.as_mut() {
            paths.record(s.particles(), s.time());
        }
        if s.time() >= self.steady_from {
            self.field.add(s.particles());
            let (x0, x1) = self.x_range;
            self.surface.add(&surface_elevation(
                s.particles(),
                x0,
                x1,
                self.case.dp,
                self.level,
                self.case.dp,
            ));
        }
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
        let n = self.surface.snapshots();
        let report =
            wave_report(self.case, &self.dir, self.surface.mean(), n, self.load.mean(), Some(&self.field))?;
        let paths = self.paths.take().unwrap_or_default();
        flow_pictures(self.case, &self.dir, &self.field, &paths, &report.elevation, self.level)?;
        findings.waves = Some(report);
        Ok(())
    }
}

/// What the wave-train measure needs of a WaveTrain case with its first body.
fn setup(case: &Case) -> Result<(WaveSetup, Real), CaseError> {
    let Some(Validation::WaveTrain { level, waves_from, .. }) = case.validation else {
        return Err(CaseError::invalid("validation", "not WaveTrain", "a WaveTrain case"));
    };
    let speed = case.force_coefficients.map(|f| f.speed).ok_or_else(|| {
        CaseError::invalid("force_coefficients", "None", "the flow speed, which WaveTrain needs")
    })?;
    let body =
        case.geometry.bodies.first().ok_or_else(|| {
            CaseError::invalid("geometry.bodies", "[]", "a body, whose lift WaveTrain reports")
        })?;
    let shape = case.body_shapes()?.remove(0);
    let outline: Vec<_> = shape.surface_samples(0.1 * case.dp).iter().map(|s| s.point).collect();
    let setup = WaveSetup {
        gravity: case.gravity_magnitude(),
        rho0: case.rho0,
        speed,
        dp: case.dp,
        chord: body.reference_length(),
        depth: level - body.reference_point()[1],
        angle_of_attack: body.angle_of_attack(),
        area: polygon_area(&outline),
        waves_from,
    };
    Ok((setup, level))
}

/// free_surface.csv, free_surface.png, waves.csv, current.csv and current.png of a WaveTrain
/// case, and the report, from the mean `elevation` (x, eta) of `snapshots` snapshots, the mean
/// load on body 0 over the same time (horizontal, vertical; N/m, buoyancy included; `None`
/// when the wall model gives no loads) and the time-averaged velocity `field`
/// ([`wave_field`]). The run and [`crate::sweep::reanalyse_waves`] both end here.
pub fn wave_report(
    case: &Case,
    dir: &Path,
    elevation: Vec<(Real, Real)>,
    snapshots: usize,
    load: Option<[Real; 2]>,
    field: Option<&MeanField>,
) -> Result<WaveReport, CaseError> {
    let (setup, _) = setup(case)?;
    let report = measure_wave_train(&setup, elevation, load, field);
    let mut csv = CsvWriter::create(&dir.join("free_surface.csv"), &["x", "eta"])?;
    for (x, eta) in &report.elevation {
        csv.row(&[*x, *eta])?;
    }
    csv.flush()?;
    let mut csv = CsvWriter::create(&dir.join("waves.csv"), &["x", "eta", "kind"])?;
    for (x, e) in &report.train.crests {
        csv.row(&[*x, *e, 1.0])?;
    }
    for (x, e) in &report.train.troughs {
        csv.row(&[*x, *e, -1.0])?;
    }
    csv.flush()?;
    surface_plot(dir, &report, snapshots)?;
    if !report.current_layers.0.is_empty() {
        current_files(dir, &report)?;
    }
    Ok(report)
}

/// free_surface.png: the mean surface with its crests and troughs.
fn surface_plot(dir: &Path, report: &WaveReport, snapshots: usize) -> Result<(), CaseError> {
    let (a, b) = report.train.mean_level;
    // Crests and troughs are heights above the fitted mean level; drawn on the curve.
    let extrema =
        report.train.crests.iter().chain(&report.train.troughs).map(|&(x, e)| (x, e + a + b * x)).collect();
    line_plot(
        &dir.join("free_surface.png"),
        &format!(
            "Mean free surface over {} snapshots: wavelength {:.3} m (linear {:.3} m)",
            snapshots, report.train.wavelength, report.wavelength_linear
        ),
        "x [m]",
        "eta [m]",
        &[
            Series::line("naval-sph", report.elevation.clone()),
            Series::markers("crests and troughs", extrema),
        ],
    )?;
    Ok(())
}

/// current.csv and current.png: the mean current's profile under the train.
fn current_files(dir: &Path, report: &WaveReport) -> Result<(), CaseError> {
    let (layers, full) = (&report.current_layers.0, report.current_layers.1);
    let mut csv = CsvWriter::create(&dir.join("current.csv"), &["z", "u", "samples", "full"])?;
    for (j, (z, u, n)) in layers.iter().enumerate() {
        csv.row(&[*z, *u, *n, if j < full { 1.0 } else { 0.0 }])?;
    }
    csv.flush()?;
    let profile: Vec<(Real, Real)> = layers.iter().map(|l| (l.1, l.0)).collect();
    let (bottom, top) = (layers.first().map_or(0.0, |l| l.0), layers.last().map_or(0.0, |l| l.0));
    let (x0, x1) = report.current_window;
    let (u, current) = (report.flow_speed, report.current);
    line_plot(
        &dir.join("current.png"),
        &format!("Mean current under the wave train, x in [{x0:.2}, {x1:.2}] m"),
        "u [m/s]",
        "z [m]",
        &[
            Series::line("time-averaged u", profile.clone()),
            Series::markers("layers under the troughs", profile[..full].to_vec()),
            Series::line(&format!("flow speed U = {u} m/s"), vec![(u, bottom), (u, top)]),
            Series::line(
                &format!("current the waves ride on, {current:.4} m/s"),
                vec![(current, bottom), (current, top)],
            ),
        ],
    )?;
    Ok(())
}

/// paths.csv and paths.png (the followed particles over the mean surface and the body), and
/// streamlines.png (streamlines of the time-averaged velocity, seeded across the depth at the
/// upstream end of the measured range).
fn flow_pictures(
    case: &Case,
    dir: &Path,
    field: &MeanField,
    paths: &Paths,
    elevation: &[(Real, Real)],
    level: Real,
) -> Result<(), CaseError> {
    let floor = case.geometry.tank_min[case.dimension - 1];
    let surface: Vec<(Real, Real)> = elevation.iter().map(|(x, e)| (*x, level + e)).collect();
    let mut body = Vec::new();
    for shape in case.body_shapes()? {
        let mut outline: Vec<(Real, Real)> =
            shape.surface_samples(0.5 * case.dp).iter().map(|s| (s.point[0], s.point[1])).collect();
        if let Some(&first) = outline.first() {
            outline.push(first);
        }
        body.push(Series::line("", outline));
    }
    let mut csv = CsvWriter::create(&dir.join("paths.csv"), &["t", "path", "x", "z"])?;
    let mut series = vec![Series::line("mean free surface", surface.clone())];
    series.extend(body.iter().cloned());
    for (k, p) in paths.points.iter().enumerate() {
        for &(t, x, z) in p {
            csv.row(&[t, k as Real, x, z])?;
        }
        series.push(Series::line(&format!("particle {k}"), p.iter().map(|&(_, x, z)| (x, z)).collect()));
    }
    csv.flush()?;
    line_plot(&dir.join("paths.png"), "Particle paths", "x [m]", "z [m]", &series)?;
    let x0 = elevation.first().map_or(case.geometry.tank_min[0], |p| p.0) + case.dp;
    let seeds = 16;
    let mut series = vec![Series::line("mean free surface", surface)];
    series.extend(body);
    for k in 0..seeds {
        let z = floor + (k as Real + 0.5) / seeds as Real * (level - floor);
        series.push(Series::line("", field.streamline([x0, z], 0.5 * case.dp, 20_000)));
    }
    line_plot(
        &dir.join("streamlines.png"),
        "Streamlines of the time-averaged velocity",
        "x [m]",
        "z [m]",
        &series,
    )?;
    Ok(())
}
