//! The run loop: steps the solver to the end time, writing snapshots, diagnostics, gauges and
//! the validation metric. A run that goes unstable stops with the solver's message, after
//! writing a last snapshot; everything written so far stays readable.

use crate::build::{self, BuildInfo};
use crate::case::{Case, Validation};
use crate::hydrofoil;
use crate::output::{self, CsvWriter, PvdSeries, Series};
use crate::validation::{self, FrontError, PressureBin};
use crate::CaseError;
use indicatif::{ProgressBar, ProgressStyle};
use sph_boundary::open::Exchange;
use sph_core::Real;
use sph_solver::diagnostics::summary;
use sph_solver::{BodyLoad, Solver};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// How to run a case.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Output folder (created if missing).
    pub out_dir: PathBuf,
    /// Show a progress bar on the terminal.
    pub progress: bool,
    /// Stop after this many steps (for smoke tests), whatever the end time.
    pub max_steps: Option<u64>,
    /// Override of the case's end time, s.
    pub end_time: Option<Real>,
    /// Write VTK snapshots.
    pub write_vtk: bool,
}

/// What a finished run reports.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// Build facts.
    pub info: BuildInfo,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time reached, s.
    pub time: Real,
    /// Wall-clock time of the time loop, s.
    pub wall_seconds: Real,
    /// Particle-steps per second of the time loop (particles summed over steps / wall time).
    pub throughput: Real,
    /// Dam-break front error, for cases that define it.
    pub front: Option<FrontError>,
    /// Hydrostatic pressure profile at the end, for cases that ask for it.
    pub hydrostatic: Option<Vec<PressureBin>>,
    /// The wave train and lift, for cases that ask for it.
    pub waves: Option<WaveReport>,
    /// One line naming the models.
    pub description: String,
}

/// The steady wave train behind a body and its lift (see [`crate::hydrofoil`]).
#[derive(Debug, Clone)]
pub struct WaveReport {
    /// Mean free-surface elevation (x, eta) over the steady part, m.
    pub elevation: Vec<(Real, Real)>,
    /// The waves found in it.
    pub train: hydrofoil::WaveTrain,
    /// The flow speed U (the case's force_coefficients.speed), m/s.
    pub flow_speed: Real,
    /// Linear wavelength 2 pi U^2 / g, m.
    pub wavelength_linear: Real,
    /// Mean drag and lift on body 0 over the steady part, N/m; the lift is the vertical load
    /// less the body's buoyancy rho0 g A.
    pub drag: Real,
    /// See `drag`.
    pub lift: Real,
    /// Lift coefficient L / (rho0 U^2 c / 2).
    pub lift_coefficient: Real,
    /// Circulation L / (rho0 U), m^2/s.
    pub circulation: Real,
    /// Depth of the body's reference point (mid-chord) below the level, m.
    pub depth: Real,
    /// Linear amplitudes of that circulation: a point vortex, and the thin-airfoil load, m.
    pub amplitude_point_vortex: Real,
    /// See `amplitude_point_vortex`.
    pub amplitude_thin_airfoil: Real,
    /// The current the waves ride on: the time-averaged horizontal velocity over the train's
    /// whole wavelengths (from its first zero crossing to the last that ends a wavelength), in
    /// the layers under the troughs
    /// ([`hydrofoil::full_layers`]), weighted over depth as a wave of the train's length feels
    /// it ([`hydrofoil::effective_current`]), m/s. Faster than the flow speed
    /// where the body's wake, slower than the stream, pushes the rest of the depth faster.
    /// NaN without a mean velocity field or a wave train.
    pub current: Real,
    /// The length of the wave that stands still in that stream with the train's mean
    /// amplitude (linear theory with Stokes' correction, [`hydrofoil::stationary_wave`]), m:
    /// what theory predicts for the train that was measured. NaN as for `current`.
    pub wavelength_in_current: Real,
}

/// The time-averaged velocity field a WaveTrain case collects over its steady part: the
/// wave-analysis x range, from the bed to a quarter of the depth above the level, cells of
/// 2 dp. The run and the re-analysis of its snapshots use the same one.
pub(crate) fn wave_field(case: &Case, level: Real, x_range: (Real, Real)) -> hydrofoil::MeanField {
    let floor = case.geometry.tank_min.last().copied().unwrap_or(0.0);
    let top = level + 0.25 * (level - floor);
    hydrofoil::MeanField::new([x_range.0, floor], [x_range.1, top], 2.0 * case.dp)
}

/// Reads, validates and runs a case file.
pub fn run_file(path: &Path, opts: &RunOptions) -> Result<RunReport, CaseError> {
    run_file_with(path, &[], opts)
}

/// Reads a case file, applies `FIELD=VALUE` overrides, validates and runs it.
pub fn run_file_with(
    path: &Path,
    sets: &[(String, String)],
    opts: &RunOptions,
) -> Result<RunReport, CaseError> {
    let case = Case::from_file_with(path, sets)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    run_case(&case, dir, opts)
}

/// Runs a validated case; `case_dir` resolves relative paths in the case.
pub fn run_case(case: &Case, case_dir: &Path, opts: &RunOptions) -> Result<RunReport, CaseError> {
    match case.dimension {
        2 => run_dim::<2>(case, case_dir, opts),
        3 => run_dim::<3>(case, case_dir, opts),
        d => Err(CaseError::invalid("dimension", d, "2 or 3")),
    }
}

struct Outputs {
    dir: PathBuf,
    pvd: Option<PvdSeries>,
    snapshots: usize,
    diagnostics: CsvWriter,
    gauges: Option<CsvWriter>,
}

impl Outputs {
    fn snapshot<const D: usize>(&mut self, s: &Solver<D>) -> Result<(), CaseError> {
        let Some(pvd) = self.pvd.as_mut() else { return Ok(()) };
        let name = format!("vtk/particles_{:05}.vtu", self.snapshots);
        let path = self.dir.join(&name);
        output::write_vtu(&path, s.particles(), s.time()).map_err(|e| CaseError::output(&path, e))?;
        pvd.add(s.time(), &name).map_err(|e| CaseError::output(pvd.path(), e))?;
        self.snapshots += 1;
        Ok(())
    }

    fn flush(&mut self) -> Result<(), CaseError> {
        self.diagnostics.flush().map_err(|e| CaseError::output(self.diagnostics.path(), e))?;
        if let Some(g) = self.gauges.as_mut() {
            g.flush().map_err(|e| CaseError::output(g.path(), e))?;
        }
        Ok(())
    }
}

fn run_dim<const D: usize>(case: &Case, case_dir: &Path, opts: &RunOptions) -> Result<RunReport, CaseError> {
    let (mut solver, info) = build::solver::<D>(case)?;
    let dir = opts.out_dir.clone();
    std::fs::create_dir_all(dir.join("vtk")).map_err(|e| CaseError::output(&dir, e))?;
    // The case as run, overrides applied: what `sweep --reuse` checks a folder against, and
    // what reruns the run.
    let case_path = dir.join("case.ron");
    std::fs::write(&case_path, case.to_ron()?).map_err(|e| CaseError::output(&case_path, e))?;
    let reference = match &case.validation {
        Some(Validation::DamBreakFront { reference, .. }) => {
            let path = case_dir.join(reference);
            let (_, rows) = output::read_reference_csv(&path)
                .map_err(|e| CaseError::Io { path: path.display().to_string(), source: e })?;
            Some(rows.into_iter().map(|r| (r[0], r[1])).collect::<Vec<_>>())
        }
        _ => None,
    };
    let mut header = vec![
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
    if case.front.is_some() {
        header.push("front_x");
    }
    let csv = |name: &str, header: &[&str]| {
        let path = dir.join(name);
        CsvWriter::create(&path, header).map_err(|e| CaseError::output(&path, e))
    };
    let gauge_names: Vec<&str> =
        std::iter::once("t").chain(case.gauges.iter().map(|g| g.name.as_str())).collect();
    let mut out = Outputs {
        dir: dir.clone(),
        pvd: if opts.write_vtk {
            Some(PvdSeries::new(&dir, "particles").map_err(|e| CaseError::output(&dir, e))?)
        } else {
            None
        },
        snapshots: 0,
        diagnostics: csv("diagnostics.csv", &header)?,
        gauges: if case.gauges.is_empty() { None } else { Some(csv("gauges.csv", &gauge_names)?) },
    };
    let end_time = opts.end_time.unwrap_or(case.end_time);
    let floor = case.geometry.tank_min[D - 1];
    let mut front_series = Vec::new();
    let mut row = Vec::with_capacity(header.len());
    let mut gauge_row = Vec::with_capacity(gauge_names.len());
    // Open-boundary books at the previous row, for the fluxes over the interval.
    let mut last_books = (0.0, Exchange::default());
    let mut diagnose = |s: &Solver<D>, out: &mut Outputs, front_series: &mut Vec<(Real, Real)>| {
        let sm = summary(s.particles());
        let books = s.exchanged();
        let span = s.time() - last_books.0;
        let rate = |now: Real, then: Real| if span > 0.0 { (now - then) / span } else { 0.0 };
        let (flux_in, flux_out) =
            (rate(books.mass_in, last_books.1.mass_in), rate(books.mass_out, last_books.1.mass_out));
        last_books = (s.time(), books);
        row.clear();
        row.extend_from_slice(&[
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
        if let Some(f) = case.front {
            let x = validation::front_position(s.particles(), f.wall_x, case.dp);
            row.push(x);
            front_series.push((s.time(), x));
        }
        out.diagnostics.row(&row).map_err(|e| CaseError::output(out.diagnostics.path(), e))?;
        if let Some(g) = out.gauges.as_mut() {
            gauge_row.clear();
            gauge_row.push(s.time());
            for gauge in &case.gauges {
                gauge_row.push(validation::water_height(s.particles(), &gauge.position, floor, case.dp));
            }
            g.row(&gauge_row).map_err(|e| CaseError::output(g.path(), e))?;
        }
        Ok::<(), CaseError>(())
    };

    let mut forces = ForceLog::<D>::create(case, &dir, solver.model().body_loads().is_some())?;
    let mut surface = hydrofoil::ElevationMean::default();
    let mut steady_load = ([0.0; 2], 0.0);
    let (mut mean_field, mut paths) = match &case.validation {
        Some(Validation::WaveTrain { level, x_range, paths, .. }) => {
            let starts: Vec<[Real; 2]> = paths.iter().map(|p| [p[0], p[1]]).collect();
            let mut followed = hydrofoil::Paths::choose(solver.particles(), &starts);
            followed.record(solver.particles(), solver.time());
            (Some(wave_field(case, *level, *x_range)), Some(followed))
        }
        _ => (None, None),
    };
    let bar = progress_bar(opts.progress);
    out.snapshot(&solver)?;
    diagnose(&solver, &mut out, &mut front_series)?;
    let mut next_output = case.output_interval;
    let mut next_diag = case.diagnostics_interval;
    let mut particle_steps: Real = 0.0;
    let start = Instant::now();
    let mut last_draw = Instant::now();
    let result = loop {
        if solver.time() >= end_time || opts.max_steps.is_some_and(|m| solver.steps() >= m) {
            break Ok(());
        }
        let n = solver.particles().len() as Real;
        if let Err(e) = solver.step() {
            break Err(e);
        }
        particle_steps += n;
        if let Some(f) = forces.as_mut() {
            f.accumulate(&solver);
        }
        if let Some(Validation::WaveTrain { steady_from, .. }) = &case.validation {
            if solver.time() >= *steady_from {
                if let Some(load) = solver.model().body_loads().and_then(|l| l.first()) {
                    steady_load.0[0] += load.force[0] * solver.last_dt();
                    steady_load.0[1] += load.force[D - 1] * solver.last_dt();
                    steady_load.1 += solver.last_dt();
                }
            }
        }
        if solver.time() >= next_diag {
            if let Some(Validation::WaveTrain { level, steady_from, x_range, .. }) = &case.validation {
                if let Some(p) = paths.as_mut() {
                    p.record(solver.particles(), solver.time());
                }
                if solver.time() >= *steady_from {
                    if let Some(f) = mean_field.as_mut() {
                        f.add(solver.particles());
                    }
                    surface.add(&hydrofoil::surface_elevation(
                        solver.particles(),
                        x_range.0,
                        x_range.1,
                        case.dp,
                        *level,
                        case.dp,
                    ));
                }
            }
            diagnose(&solver, &mut out, &mut front_series)?;
            if let Some(f) = forces.as_mut() {
                f.write(solver.time())?;
            }
            while next_diag <= solver.time() {
                next_diag += case.diagnostics_interval;
            }
        }
        if solver.time() >= next_output {
            out.snapshot(&solver)?;
            while next_output <= solver.time() {
                next_output += case.output_interval;
            }
        }
        if last_draw.elapsed() > Duration::from_millis(200) {
            last_draw = Instant::now();
            let rate = particle_steps / start.elapsed().as_secs_f64();
            bar.set_position(((solver.time() / end_time).min(1.0) * 1000.0) as u64);
            bar.set_message(format!(
                "t = {:.4} s  step {}  dt {:.2e} s  {:.2e} particle-steps/s",
                solver.time(),
                solver.steps(),
                solver.last_dt(),
                rate
            ));
        }
    };
    let wall_seconds = start.elapsed().as_secs_f64();
    bar.finish_and_clear();
    if let Err(e) = result {
        // Keep the state that went wrong for inspection, then report.
        diagnose(&solver, &mut out, &mut front_series)?;
        if let Some(f) = forces.as_mut() {
            f.write(solver.time())?;
            f.flush()?;
        }
        out.snapshot(&solver)?;
        out.flush()?;
        return Err(e.into());
    }
    diagnose(&solver, &mut out, &mut front_series)?;
    if let Some(f) = forces.as_mut() {
        f.write(solver.time())?;
        f.flush()?;
    }
    if solver.time() > next_output - case.output_interval + 1e-12 {
        out.snapshot(&solver)?;
    }
    out.flush()?;

    final_state_plot(&solver, &dir)?;
    let g = case.gravity_magnitude();
    let mut front = None;
    let mut hydrostatic = None;
    let mut waves = None;
    match &case.validation {
        Some(Validation::DamBreakFront { column_width, t_range, .. }) => {
            let reference = reference.unwrap_or_default();
            let e = validation::dam_break_front_error(&front_series, *column_width, g, &reference, *t_range);
            let path = dir.join("front.png");
            output::line_plot(
                &path,
                &format!(
                    "Dam-break front: mean error {:.1}% over T in {:?}",
                    100.0 * e.mean_relative,
                    t_range
                ),
                "T = t sqrt(2g/a)",
                "Z = x/a",
                &[
                    Series::line("naval-sph", e.simulated.clone()),
                    Series::markers("Martin & Moyce (1952)", reference.clone()),
                ],
            )
            .map_err(|err| CaseError::output(&path, err))?;
            front = Some(e);
        }
        Some(Validation::Hydrostatic) => {
            let top = case.geometry.fluid.iter().map(|b| b.max[D - 1]).fold(Real::NEG_INFINITY, Real::max);
            let bins =
                validation::hydrostatic_profile(solver.particles(), case.rho0, g, floor, top, 2.0 * case.dp);
            let path = dir.join("hydrostatic.png");
            output::line_plot(
                &path,
                "Still water: pressure against depth",
                "z [m]",
                "p [Pa]",
                &[
                    Series::markers("naval-sph (bin means)", bins.iter().map(|b| (b.z, b.p_mean)).collect()),
                    Series::line("rho0 g (H - z)", bins.iter().map(|b| (b.z, b.p_exact)).collect()),
                ],
            )
            .map_err(|err| CaseError::output(&path, err))?;
            hydrostatic = Some(bins);
        }
        Some(Validation::WaveTrain { level, waves_from, .. }) => {
            let load = if steady_load.1 > 0.0 {
                Some([steady_load.0[0] / steady_load.1, steady_load.0[1] / steady_load.1])
            } else {
                None
            };
            let elevation = surface.mean();
            let n = surface.snapshots();
            waves =
                Some(wave_report(case, &dir, elevation, n, load, mean_field.as_ref(), *level, *waves_from)?);
            if let (Some(field), Some(followed)) = (&mean_field, &paths) {
                flow_pictures(
                    case,
                    &dir,
                    field,
                    followed,
                    waves.as_ref().map(|w| &w.elevation[..]).unwrap_or(&[]),
                    *level,
                )?;
            }
        }
        None => {}
    }
    Ok(RunReport {
        info,
        steps: solver.steps(),
        time: solver.time(),
        wall_seconds,
        throughput: if wall_seconds > 0.0 { particle_steps / wall_seconds } else { 0.0 },
        front,
        hydrostatic,
        waves,
        description: solver.describe(),
    })
}

/// free_surface.csv, free_surface.png and waves.csv of a WaveTrain case, and the report, from
/// the mean `elevation` (x, eta) of `snapshots` snapshots and the mean load on body 0 over the
/// same time (horizontal, vertical; N/m, buoyancy included; `None` when the wall model gives
/// no loads). With the time-averaged velocity `field` ([`wave_field`]) it also measures the
/// current under the train and writes its profile to current.csv. The run and
/// [`crate::sweep::reanalyse_waves`] both end here.
#[allow(clippy::too_many_arguments)]
pub(crate) fn wave_report(
    case: &Case,
    dir: &Path,
    elevation: Vec<(Real, Real)>,
    snapshots: usize,
    load: Option<[Real; 2]>,
    field: Option<&hydrofoil::MeanField>,
    level: Real,
    waves_from: Real,
) -> Result<WaveReport, CaseError> {
    let path = dir.join("free_surface.csv");
    let mut csv = CsvWriter::create(&path, &["x", "eta"]).map_err(|e| CaseError::output(&path, e))?;
    for (x, eta) in &elevation {
        csv.row(&[*x, *eta]).map_err(|e| CaseError::output(&path, e))?;
    }
    csv.flush().map_err(|e| CaseError::output(&path, e))?;
    let g = case.gravity_magnitude();
    let u = case.force_coefficients.map(|f| f.speed).ok_or_else(|| {
        CaseError::invalid("force_coefficients", "None", "the flow speed, which WaveTrain needs")
    })?;
    let lambda = 2.0 * std::f64::consts::PI * u * u / g;
    let train = hydrofoil::analyse_waves(&elevation, waves_from, 2.0 * case.dp, 0.25 * lambda);
    // The load includes the buoyancy of the body, rho0 g A; the lift is what remains.
    let shape = crate::geometry::body_shapes(case)?.remove(0);
    let outline: Vec<_> = shape.surface_samples(0.1 * case.dp).iter().map(|s| s.point).collect();
    let buoyancy = case.rho0 * g * hydrofoil::polygon_area(&outline);
    let (drag, lift) = load.map_or((Real::NAN, Real::NAN), |[fx, fy]| (fx, fy - buoyancy));
    let chord = build::body_lengths(case)[0];
    let reference = build::body_references::<2>(case)[0];
    let depth = level - reference[1];
    let alpha = match &case.geometry.bodies[0] {
        crate::case::BodyConfig::Naca { angle_of_attack, .. } => angle_of_attack.to_radians(),
        crate::case::BodyConfig::Cylinder { .. } => 0.0,
    };
    let circulation = lift / (case.rho0 * u);
    // The window spans whole wavelengths (an even number of half waves), so the waves' own
    // first-order orbital velocity averages out of the mean current.
    let crossings = &train.zero_crossings;
    let whole = crossings.len().saturating_sub(1) / 2 * 2;
    let (current, wavelength_in_current) = match (field, crossings.first(), crossings.get(whole)) {
        (Some(field), Some(&x0), Some(&x1)) if x1 > x0 => {
            let layers = field.layers(x0, x1);
            let full = hydrofoil::full_layers(&layers);
            let n = train.heights.len().max(1) as Real;
            let amplitude = 0.5 * train.heights.iter().sum::<Real>() / n;
            let (k, current) = hydrofoil::stationary_wave(&layers[..full], g, amplitude);
            let path = dir.join("current.csv");
            let mut csv = CsvWriter::create(&path, &["z", "u", "samples", "full"])
                .map_err(|e| CaseError::output(&path, e))?;
            for (j, (z, u, n)) in layers.iter().enumerate() {
                let used = if j < full { 1.0 } else { 0.0 };
                csv.row(&[*z, *u, *n, used]).map_err(|e| CaseError::output(&path, e))?;
            }
            csv.flush().map_err(|e| CaseError::output(&path, e))?;
            let profile: Vec<(Real, Real)> = layers.iter().map(|l| (l.1, l.0)).collect();
            let (bottom, top) = (layers.first().map_or(0.0, |l| l.0), layers.last().map_or(0.0, |l| l.0));
            let path = dir.join("current.png");
            output::line_plot(
                &path,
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
            )
            .map_err(|e| CaseError::output(&path, e))?;
            (current, 2.0 * std::f64::consts::PI / k)
        }
        _ => (Real::NAN, Real::NAN),
    };
    let report = WaveReport {
        flow_speed: u,
        current,
        wavelength_in_current,
        wavelength_linear: lambda,
        drag,
        lift,
        lift_coefficient: lift / (0.5 * case.rho0 * u * u * chord),
        circulation,
        depth,
        amplitude_point_vortex: hydrofoil::point_vortex_amplitude(circulation, u, g, depth),
        amplitude_thin_airfoil: hydrofoil::thin_airfoil_amplitude(circulation, u, g, chord, alpha, depth),
        train,
        elevation,
    };
    let path = dir.join("waves.csv");
    let mut csv = CsvWriter::create(&path, &["x", "eta", "kind"]).map_err(|e| CaseError::output(&path, e))?;
    for (x, e) in &report.train.crests {
        csv.row(&[*x, *e, 1.0]).map_err(|err| CaseError::output(&path, err))?;
    }
    for (x, e) in &report.train.troughs {
        csv.row(&[*x, *e, -1.0]).map_err(|err| CaseError::output(&path, err))?;
    }
    csv.flush().map_err(|e| CaseError::output(&path, e))?;
    let path = dir.join("free_surface.png");
    output::line_plot(
        &path,
        &format!(
            "Mean free surface over {} snapshots: wavelength {:.3} m (linear {:.3} m)",
            snapshots, report.train.wavelength, report.wavelength_linear
        ),
        "x [m]",
        "eta [m]",
        &[
            Series::line("naval-sph", report.elevation.clone()),
            // Crests and troughs are heights above the fitted mean level; drawn on the curve.
            Series::markers(
                "crests and troughs",
                report
                    .train
                    .crests
                    .iter()
                    .chain(&report.train.troughs)
                    .map(|&(x, e)| (x, e + report.train.mean_level.0 + report.train.mean_level.1 * x))
                    .collect(),
            ),
        ],
    )
    .map_err(|e| CaseError::output(&path, e))?;
    Ok(report)
}

/// paths.csv and paths.png (the followed particles over the mean surface and the body), and
/// streamlines.png (streamlines of the time-averaged velocity, seeded across the depth at the
/// upstream end of the measured range).
fn flow_pictures(
    case: &Case,
    dir: &Path,
    field: &hydrofoil::MeanField,
    paths: &hydrofoil::Paths,
    elevation: &[(Real, Real)],
    level: Real,
) -> Result<(), CaseError> {
    let floor = case.geometry.tank_min[case.dimension - 1];
    let surface: Vec<(Real, Real)> = elevation.iter().map(|(x, e)| (*x, level + e)).collect();
    let mut body = Vec::new();
    for shape in crate::geometry::body_shapes(case)? {
        let mut outline: Vec<(Real, Real)> =
            shape.surface_samples(0.5 * case.dp).iter().map(|s| (s.point[0], s.point[1])).collect();
        if let Some(&first) = outline.first() {
            outline.push(first);
        }
        body.push(Series::line("", outline));
    }
    let path = dir.join("paths.csv");
    let mut csv =
        CsvWriter::create(&path, &["t", "path", "x", "z"]).map_err(|e| CaseError::output(&path, e))?;
    let mut series = vec![Series::line("mean free surface", surface.clone())];
    series.extend(body.iter().cloned());
    for (k, p) in paths.points.iter().enumerate() {
        for &(t, x, z) in p {
            csv.row(&[t, k as Real, x, z]).map_err(|e| CaseError::output(&path, e))?;
        }
        series.push(Series::line(&format!("particle {k}"), p.iter().map(|&(_, x, z)| (x, z)).collect()));
    }
    csv.flush().map_err(|e| CaseError::output(&path, e))?;
    let png = dir.join("paths.png");
    output::line_plot(&png, "Particle paths", "x [m]", "z [m]", &series)
        .map_err(|e| CaseError::output(&png, e))?;
    let x0 = elevation.first().map_or(case.geometry.tank_min[0], |p| p.0) + case.dp;
    let seeds = 16;
    let mut series = vec![Series::line("mean free surface", surface)];
    series.extend(body);
    for k in 0..seeds {
        let z = floor + (k as Real + 0.5) / seeds as Real * (level - floor);
        let line = field.streamline([x0, z], 0.5 * case.dp, 20_000);
        series.push(Series::line("", line));
    }
    let png = dir.join("streamlines.png");
    output::line_plot(&png, "Streamlines of the time-averaged velocity", "x [m]", "z [m]", &series)
        .map_err(|e| CaseError::output(&png, e))
}

/// `forces.csv`: the force and moment of the fluid on each body, averaged over each
/// diagnostics interval (time-weighted over the steps), with drag and lift coefficients when
/// the case gives a reference speed. Rows: `t, body, fx, fy[, fz], moment (2D: mz; 3D: mx, my,
/// mz)[, cd, cl]`; drag is along x, lift along the vertical axis.
struct ForceLog<const D: usize> {
    csv: CsvWriter,
    /// Time-integrated loads since the last row, N s, and the time span, s.
    sums: Vec<BodyLoad<D>>,
    span: Real,
    /// 1 / (rho0 U^2 L / 2) per body, when coefficients are asked for.
    scale: Option<Vec<Real>>,
    row: Vec<Real>,
}

impl<const D: usize> ForceLog<D> {
    /// The log of a case with bodies; `None` without bodies. When the wall model gives no
    /// loads (a repulsive force) the run says so on stderr and writes no file.
    fn create(case: &Case, dir: &Path, available: bool) -> Result<Option<Self>, CaseError> {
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
            header.extend(["fz", "mx", "my", "mz"]);
        } else {
            header.push("moment");
        }
        let scale = case.force_coefficients.map(|f| {
            header.extend(["cd", "cl"]);
            build::body_lengths(case).iter().map(|l| 2.0 / (case.rho0 * f.speed * f.speed * l)).collect()
        });
        let path = dir.join("forces.csv");
        let csv = CsvWriter::create(&path, &header).map_err(|e| CaseError::output(&path, e))?;
        Ok(Some(Self { csv, sums: vec![BodyLoad::default(); bodies], span: 0.0, scale, row: Vec::new() }))
    }

    fn accumulate(&mut self, s: &Solver<D>) {
        let Some(loads) = s.model().body_loads() else { return };
        let dt = s.last_dt();
        for (sum, load) in self.sums.iter_mut().zip(loads) {
            sum.force += load.force * dt;
            for (a, m) in sum.moment.iter_mut().zip(load.moment) {
                *a += m * dt;
            }
        }
        self.span += dt;
    }

    fn write(&mut self, t: Real) -> Result<(), CaseError> {
        if self.span <= 0.0 {
            return Ok(());
        }
        for (b, sum) in self.sums.iter_mut().enumerate() {
            let f = sum.force / self.span;
            self.row.clear();
            self.row.push(t);
            self.row.push(b as Real);
            self.row.extend(f.iter());
            if D == 3 {
                self.row.extend(sum.moment.iter().map(|m| m / self.span));
            } else {
                self.row.push(sum.moment[2] / self.span);
            }
            if let Some(scale) = &self.scale {
                self.row.push(f[0] * scale[b]);
                self.row.push(f[D - 1] * scale[b]);
            }
            self.csv.row(&self.row).map_err(|e| CaseError::output(self.csv.path(), e))?;
            *sum = BodyLoad::default();
        }
        self.span = 0.0;
        Ok(())
    }

    fn flush(&mut self) -> Result<(), CaseError> {
        self.csv.flush().map_err(|e| CaseError::output(self.csv.path(), e))
    }
}

/// `final_state.png`: the particles in the x-(vertical) plane, fluid coloured by speed and
/// walls grey.
fn final_state_plot<const D: usize>(s: &Solver<D>, dir: &Path) -> Result<(), CaseError> {
    let p = s.particles();
    let points: Vec<(Real, Real)> = p.positions().iter().map(|x| (x[0], x[D - 1])).collect();
    let values: Vec<Real> = p
        .velocities()
        .iter()
        .zip(p.kinds())
        .map(|(v, &k)| if k == sph_core::ParticleKind::Fluid { v.norm() } else { Real::NAN })
        .collect();
    let path = dir.join("final_state.png");
    output::scatter_field_plot(&path, &format!("t = {:.4} s", s.time()), &points, &values, "speed [m/s]")
        .map_err(|e| CaseError::output(&path, e))
}

fn progress_bar(show: bool) -> ProgressBar {
    if !show {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(1000);
    bar.set_style(
        ProgressStyle::with_template("{bar:30.cyan/blue} {msg}  [{elapsed_precise}, {eta} left]")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}
