//! Post-processing of hydrofoil runs: the submergence sweep of a wave-train case (Duncan's
//! experiment was such a sweep) and the boundary-layer gap around the bodies of a finished
//! run, read back from its VTK snapshots.
//!
//! Linear theory for a vortex of circulation Gamma at depth h below a stream U (deep water)
//! gives waves of amplitude A = (2 Gamma / U) exp(-k0 h), k0 = g / U^2. So ln(A / Gamma)
//! against h is a straight line of slope -k0 whatever the lift does with depth; the sweep
//! fits that slope to the runs ([`fit_line`]).

use crate::artefact;
use crate::case::{BodyConfig, Case, Validation};
use crate::run::{run_case, wave_field, wave_report, RunOptions};
use crate::CaseError;
use sph_analysis::fit::fit_line;
use sph_analysis::gaps::BodyGaps;
use sph_analysis::wave_train::WaveReport;
use sph_analysis::waves::{surface_elevation, wave_number, ElevationMean};
use sph_core::{ParticleSet, Real};
use sph_io::{line_plot, read_pvd, read_vtu, CsvTable, CsvWriter, Series};
use std::fmt::Write as _;
use std::path::Path;

/// One run of the sweep.
#[derive(Debug, Clone)]
pub struct SweepRow {
    /// Submergence of the body's pivot below the undisturbed level, m.
    pub submergence: Real,
    /// What the run measured.
    pub waves: WaveReport,
    /// Time steps and wall-clock seconds of the run.
    pub steps: u64,
    /// See `steps`.
    pub wall_seconds: Real,
    /// What the waves were measured from: the run's own mean surface, or N snapshots of a
    /// reused run that did not record its case.
    pub source: String,
}

impl SweepRow {
    /// Height of the first wave behind the body (crest to trough), m (NaN if none).
    pub fn first_height(&self) -> Real {
        self.waves.train.heights.first().copied().unwrap_or(Real::NAN)
    }

    /// ln(A / Gamma) with A half the first height (Gamma in m^2/s, A in m).
    pub fn log_amplitude_per_circulation(&self) -> Real {
        (0.5 * self.first_height() / self.waves.circulation).ln()
    }
}

/// The case with body 0 (a NACA section, whose pivot is the submergence reference) moved so
/// that its pivot is `submergence` below the wave-train level.
///
/// # Errors
/// A case without a WaveTrain validation or whose first body is not a NACA section, or a
/// submergence that fails the case's checks (the foil outside the water, in the bed).
pub fn at_submergence(case: &Case, submergence: Real) -> Result<Case, CaseError> {
    let Some(Validation::WaveTrain { level, .. }) = case.validation else {
        return Err(CaseError::invalid(
            "validation",
            "not WaveTrain",
            "a WaveTrain case for a submergence sweep",
        ));
    };
    let mut c = case.clone();
    match c.geometry.bodies.first_mut() {
        Some(BodyConfig::Naca { pivot, .. }) if pivot.len() == 2 => pivot[1] = level - submergence,
        _ => {
            return Err(CaseError::invalid(
                "geometry.bodies[0]",
                "not a 2D Naca section",
                "a NACA section whose pivot sets the submergence",
            ))
        }
    }
    if !(submergence.is_finite() && submergence > 0.0) {
        return Err(CaseError::invalid("--submergence", submergence, "a depth > 0 below the level, m"));
    }
    c.validate()?;
    Ok(c)
}

/// Runs `case` at each submergence (output, VTK snapshots included, in
/// `out_dir/h_<submergence>` with three decimals) and writes sweep.csv, sweep.md,
/// sweep_height.png and sweep_log.png to `out_dir`. Returns the rows and the fitted slope of
/// ln(A / Gamma) against h, 1/m.
///
/// With `reuse`, a submergence whose folder already holds a finished run (its last snapshot at
/// or after the case's end_time) is not run again. A run that recorded its case (case.ron)
/// must have been made with this case at this submergence, and its own mean surface is used;
/// an older run without the record is measured from its snapshots over
/// [steady_from, end_time] by [`reanalyse_waves`] (noisier: a snapshot every output interval
/// instead of a sample every diagnostics interval). Either way the analysis is written to the
/// folder's `reanalysed` folder. So a sweep too long for one sitting can be run a depth at a
/// time, or assembled from runs made by `sph-cases run` with the same case.
///
/// # Errors
/// As [`at_submergence`], a run that fails (its error is returned, naming the submergence), a
/// reused folder whose run stopped before end_time, or an output that cannot be written.
pub fn run_sweep(
    case: &Case,
    case_dir: &Path,
    submergences: &[Real],
    out_dir: &Path,
    progress: bool,
    reuse: bool,
) -> Result<(Vec<SweepRow>, Real), CaseError> {
    if submergences.len() < 2 {
        return Err(CaseError::invalid("--submergence", submergences.len(), "at least two submergences"));
    }
    let cases = submergences.iter().map(|&h| at_submergence(case, h)).collect::<Result<Vec<_>, _>>()?;
    let mut rows = Vec::new();
    for (c, &h) in cases.iter().zip(submergences) {
        let run_dir = out_dir.join(format!("h_{h:.3}"));
        if reuse && run_dir.join("particles.pvd").exists() {
            if progress {
                eprintln!("sweep: submergence {h} m: measuring the run in {}", run_dir.display());
            }
            rows.push(reused_row(c, h, &run_dir)?);
            continue;
        }
        let opts = RunOptions { progress, ..RunOptions::new(run_dir) };
        if progress {
            eprintln!("sweep: submergence {h} m -> {}", opts.out_dir.display());
        }
        let r = run_case(c, case_dir, &opts)
            .map_err(|e| CaseError::invalid(format!("run at submergence {h} m"), e, "a run that finishes"))?;
        let waves = r.waves.ok_or_else(|| CaseError::invalid("validation", "none", "WaveTrain"))?;
        rows.push(SweepRow {
            submergence: h,
            waves,
            steps: r.steps,
            wall_seconds: r.wall_seconds,
            source: "the run's mean surface".to_string(),
        });
    }
    let points: Vec<_> = rows.iter().map(|r| (r.submergence, r.log_amplitude_per_circulation())).collect();
    let fit = fit_line(&points);
    write_sweep(case, &rows, fit, out_dir)?;
    Ok((rows, fit.1))
}

/// The row of a finished run in `run_dir`, measured over [steady_from, end_time] of `case`.
/// A run that recorded its case (`case.ron`, written by every run) must have been made with
/// exactly `case`; its own mean surface (free_surface.csv, sampled at every diagnostics
/// interval) is then used. A run without the record is measured from its snapshots, which
/// the row says. Steps come from the last row of its diagnostics.csv; the wall-clock time is
/// unknown (NaN).
fn reused_row(case: &Case, h: Real, run_dir: &Path) -> Result<SweepRow, CaseError> {
    let Some(Validation::WaveTrain { level, steady_from, x_range, .. }) = case.validation else {
        return Err(CaseError::invalid(
            "validation",
            "not WaveTrain",
            "a WaveTrain case for a submergence sweep",
        ));
    };
    let folder = format!("{} (submergence {h} m)", run_dir.display());
    let pvd = run_dir.join("particles.pvd");
    let last = read_pvd(&pvd)?.last().map_or(Real::NAN, |e| e.0);
    let finished = last >= case.end_time * (1.0 - 1e-9);
    if !finished {
        return Err(CaseError::invalid(
            &folder,
            format!("a run whose last snapshot is at {last} s"),
            format!("a run that reached end_time = {} s: rerun it, or leave out --reuse", case.end_time),
        ));
    }
    let diagnostics = CsvTable::read(&run_dir.join("diagnostics.csv"))?;
    let (ct, cs) = (diagnostics.column("t")?, diagnostics.column("step")?);
    let rows = &diagnostics.rows;
    let steps = rows.last().map_or(0.0, |r| r[cs]) as u64;
    let out = run_dir.join("reanalysed");
    let recorded = run_dir.join("case.ron");
    let (waves, source) = if recorded.exists() {
        let text = std::fs::read_to_string(&recorded).map_err(|e| CaseError::output(&recorded, e))?;
        if Case::from_ron(&text)? != *case {
            return Err(CaseError::invalid(
                &folder,
                format!("a run made with another case ({})", recorded.display()),
                "a run of the sweep's case at this submergence (the same file and --set), or leave out --reuse",
            ));
        }
        let elevation = CsvTable::read(&run_dir.join("free_surface.csv"))?.pairs();
        let samples = rows.iter().filter(|r| r[ct] >= steady_from && r[ct] <= case.end_time).count();
        let load = Some(window_load(run_dir, steady_from, case.end_time)?);
        let mut field = wave_field(case, level, x_range);
        let (n, _) = visit_snapshots::<2>(run_dir, steady_from, case.end_time, |particles| {
            field.add(particles);
            Ok(())
        })?;
        if n == 0 {
            return Err(CaseError::invalid(
                &folder,
                format!("no snapshot in [{steady_from}, {}] s", case.end_time),
                "a run with VTK snapshots over its steady part",
            ));
        }
        std::fs::create_dir_all(&out).map_err(|e| CaseError::output(&out, e))?;
        let w = wave_report(case, &out, elevation, samples, load, Some(&field))?;
        (w, format!("the run's mean surface; current from {n} snapshots"))
    } else {
        let (w, n) = reanalyse_waves(case, run_dir, steady_from, case.end_time, &out)?;
        (w, format!("{n} snapshots"))
    };
    Ok(SweepRow { submergence: h, waves, steps, wall_seconds: Real::NAN, source })
}

/// Writes the sweep's files; `fit` is the line (a, b) through (h, ln(A / Gamma)).
fn write_sweep(case: &Case, rows: &[SweepRow], fit: (Real, Real), out_dir: &Path) -> Result<(), CaseError> {
    let (a, slope) = fit;
    let speed = case.force_coefficients.as_ref().map_or(Real::NAN, |f| f.speed);
    let k0 = wave_number(speed, case.gravity_magnitude());
    let csv_path = out_dir.join("sweep.csv");
    let header = [
        "submergence",
        "first_height",
        "wavelength",
        "current",
        "wavelength_in_current",
        "lift_coefficient",
        "circulation",
        "log_amplitude_per_circulation",
        "amplitude_point_vortex",
        "amplitude_thin_airfoil",
    ];
    let mut csv = CsvWriter::create(&csv_path, &header)?;
    for r in rows {
        let w = &r.waves;
        csv.row(&[
            r.submergence,
            r.first_height(),
            w.train.wavelength,
            w.current,
            w.wavelength_in_current,
            w.lift_coefficient,
            w.circulation,
            r.log_amplitude_per_circulation(),
            w.amplitude_point_vortex,
            w.amplitude_thin_airfoil,
        ])?;
    }
    csv.flush()?;

    let mut md = String::new();
    let _ = writeln!(md, "| h (m) | first wave height (m) | wavelength (m) | current U_e (m/s) | standing wavelength in U_e (m) | C_l | Gamma (m^2/s) | ln(A/Gamma) | 2 A point vortex (m) | 2 A thin-airfoil (m) | steps | wall-clock s | measured from |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for r in rows {
        let w = &r.waves;
        let _ = writeln!(
            md,
            "| {:.3} | {:.4} | {:.4} | {:.4} | {:.4} | {:.3} | {:.4} | {:.3} | {:.4} | {:.4} | {} | {} | {} |",
            r.submergence,
            r.first_height(),
            w.train.wavelength,
            w.current,
            w.wavelength_in_current,
            w.lift_coefficient,
            w.circulation,
            r.log_amplitude_per_circulation(),
            2.0 * w.amplitude_point_vortex,
            2.0 * w.amplitude_thin_airfoil,
            r.steps,
            if r.wall_seconds.is_finite() { format!("{:.0}", r.wall_seconds) } else { "-".to_string() },
            r.source
        );
    }
    let _ = writeln!(
        md,
        "\nFitted slope of ln(A/Gamma) against h: {slope:.2} 1/m; linear theory -k0 = -g/U^2 = {:.2} 1/m ({:+.1}%).",
        -k0,
        100.0 * (slope / -k0 - 1.0)
    );
    let _ = writeln!(
        md,
        "\nU_e: the time-averaged current under each train, weighted over depth as its waves feel it; \
         the standing wavelength in U_e is linear theory with Stokes' correction for the train's \
         mean amplitude (2 pi U^2 / g = {:.4} m at the flow speed).",
        2.0 * std::f64::consts::PI / k0
    );
    let md_path = out_dir.join("sweep.md");
    std::fs::write(&md_path, md).map_err(|e| CaseError::output(&md_path, e))?;

    let series =
        |f: &dyn Fn(&SweepRow) -> Real| rows.iter().map(|r| (r.submergence, f(r))).collect::<Vec<_>>();
    let png = out_dir.join("sweep_height.png");
    line_plot(
        &png,
        "First wave height behind the foil against submergence",
        "submergence h [m]",
        "wave height [m]",
        &[
            Series::markers("SPH, first crest to trough", series(&|r| r.first_height())),
            Series::line(
                "linear, point vortex of the measured lift",
                series(&|r| 2.0 * r.waves.amplitude_point_vortex),
            ),
            Series::line("linear, thin-airfoil load", series(&|r| 2.0 * r.waves.amplitude_thin_airfoil)),
        ],
    )?;
    let png = out_dir.join("sweep_log.png");
    let theory_a = a + (slope + k0) * rows.iter().map(|r| r.submergence).sum::<Real>() / rows.len() as Real;
    line_plot(
        &png,
        "ln(A / Gamma) against submergence",
        "submergence h [m]",
        "ln(A / Gamma) [ln(s/m)]",
        &[
            Series::markers("SPH", series(&|r| r.log_amplitude_per_circulation())),
            Series::line(&format!("fit, slope {slope:.2} 1/m"), series(&|r| a + slope * r.submergence)),
            Series::line(&format!("slope -k0 = {:.2} 1/m", -k0), series(&|r| theory_a - k0 * r.submergence)),
        ],
    )?;
    Ok(())
}

/// The wave train of a finished 2D WaveTrain run, analysed again over the time window
/// [`from`, `to`] (s): the mean free surface of its VTK snapshots in the window
/// (`run_dir/particles.pvd`), the mean load on body 0 of the rows of `run_dir/forces.csv`
/// that end in (`from`, `to`], and the same analysis as the run's own
/// (free_surface.csv, free_surface.png and waves.csv, written to `out_dir`). The run averages
/// the surface at every diagnostics interval, this at every snapshot, so the two agree to
/// within the unsteadiness of the window. Returns the report and the number of snapshots.
///
/// # Errors
/// A case without a WaveTrain validation, a window that is empty or holds no snapshot or no
/// load row, a missing or unreadable collection, snapshot or forces.csv, or an output that
/// cannot be written.
pub fn reanalyse_waves(
    case: &Case,
    run_dir: &Path,
    from: Real,
    to: Real,
    out_dir: &Path,
) -> Result<(WaveReport, usize), CaseError> {
    let Some(Validation::WaveTrain { level, x_range, .. }) = case.validation else {
        return Err(CaseError::invalid("validation", "not WaveTrain", "a WaveTrain case to analyse waves"));
    };
    if !(from.is_finite() && to.is_finite() && to > from) {
        return Err(CaseError::invalid("--to", to, format!("a time after --from = {from} s")));
    }
    let mut surface = ElevationMean::default();
    let mut field = wave_field(case, level, x_range);
    let (n, times) = visit_snapshots::<2>(run_dir, from, to, |particles| {
        surface.add(&surface_elevation(particles, x_range.0, x_range.1, case.dp, level, case.dp));
        field.add(particles);
        Ok(())
    })?;
    if n == 0 {
        let held = match (times.first(), times.last()) {
            (Some(a), Some(b)) => format!("snapshots from {a} s to {b} s"),
            _ => "no snapshots".to_string(),
        };
        return Err(CaseError::invalid(
            "--from",
            from,
            format!(
                "a window [--from, --to] that holds a snapshot ({} has {held})",
                run_dir.join("particles.pvd").display()
            ),
        ));
    }
    let load = Some(window_load(run_dir, from, to)?);
    std::fs::create_dir_all(out_dir).map_err(|e| CaseError::output(out_dir, e))?;
    let n = surface.snapshots();
    let report = wave_report(case, out_dir, surface.mean(), n, load, Some(&field))?;
    Ok((report, n))
}

/// Calls `visit` with the particles of each VTK snapshot of a finished run (its
/// particles.pvd) at times in [`from`, `to`] (s; `to` may be infinite), in order. Returns how
/// many it visited and the times of all the run's snapshots, for the caller's message when the
/// window holds none.
pub(crate) fn visit_snapshots<const D: usize>(
    run_dir: &Path,
    from: Real,
    to: Real,
    mut visit: impl FnMut(&ParticleSet<D>) -> Result<(), CaseError>,
) -> Result<(usize, Vec<Real>), CaseError> {
    let pvd = run_dir.join("particles.pvd");
    let entries = read_pvd(&pvd)?;
    let mut n = 0;
    for (_, path) in entries.iter().filter(|(t, _)| (from..=to).contains(t)) {
        let (_, particles) = read_vtu::<D>(path)?;
        visit(&particles)?;
        n += 1;
    }
    Ok((n, entries.into_iter().map(|(t, _)| t).collect()))
}

/// The mean load on body 0 (horizontal, vertical; N/m) of the rows of `run_dir/forces.csv`
/// that end in (`from`, `to`] (each row is the mean over one diagnostics interval).
fn window_load(run_dir: &Path, from: Real, to: Real) -> Result<[Real; 2], CaseError> {
    let forces = CsvTable::read(&run_dir.join("forces.csv"))?;
    let column = |name: &str| forces.column(name);
    let (ct, cb, cx, cy) = (column("t")?, column("body")?, column("fx")?, column("fy")?);
    let window: Vec<_> = forces.rows.iter().filter(|r| r[cb] == 0.0 && r[ct] > from && r[ct] <= to).collect();
    if window.is_empty() {
        return Err(CaseError::invalid(
            "--from",
            from,
            format!("a window with load rows in {}", forces.path.display()),
        ));
    }
    let mean = |c: usize| window.iter().map(|r| r[c]).sum::<Real>() / window.len() as Real;
    Ok([mean(cx), mean(cy)])
}

/// The gaps around the bodies of a finished 2D or 3D run, averaged over its VTK snapshots at
/// times in [`from`, `to`] (s; `to` may be infinite): reads `run_dir/particles.pvd`. Returns the average and the number
/// of snapshots.
///
/// # Errors
/// A missing or unreadable collection or snapshot, no snapshot at or after `from`, or a case
/// that [`artefact::measure_bodies`] refuses.
pub fn gaps_of_run(
    case: &Case,
    run_dir: &Path,
    from: Real,
    to: Real,
) -> Result<(BodyGaps, usize), CaseError> {
    let mut measures = Vec::new();
    let (n, times) = if case.dimension == 3 {
        visit_snapshots::<3>(run_dir, from, to, |particles| {
            measures.push(artefact::measure_bodies_3d(case, particles)?);
            Ok(())
        })?
    } else {
        visit_snapshots::<2>(run_dir, from, to, |particles| {
            measures.push(artefact::measure_bodies(case, particles)?);
            Ok(())
        })?
    };
    let gaps = BodyGaps::average(&measures).ok_or_else(|| no_snapshot(from, &times))?;
    Ok((gaps, n))
}

/// The error for a window [`from`, `to`] of a run that holds no snapshot, given the times of
/// all the run's snapshots.
pub(crate) fn no_snapshot(from: Real, times: &[Real]) -> CaseError {
    let last = times.last().copied().unwrap_or(Real::NAN);
    CaseError::invalid(
        "--from",
        from,
        format!("a window [--from, --to] with a snapshot (the last is at {last} s)"),
    )
}

/// Writes body_gap.csv (a `# comment` line, then `surface, bin, mean_distance_m, gap_ratio,
/// samples`, with the commas of surface names written as `;`, as artefact_bins.csv does) and
/// returns the same as a markdown table, with a line per body for G over the whole surface
/// and t_eff / t.
///
/// # Errors
/// The file cannot be written.
pub fn write_gaps(gaps: &BodyGaps, path: &Path, comment: &str) -> Result<String, CaseError> {
    let mut text = format!("# {comment}\nsurface,bin,mean_distance_m,gap_ratio,samples\n");
    let mut md = String::from("| surface | bin | mean distance (m) | G |\n|---|---|---|---|\n");
    for b in &gaps.bins {
        let _ = writeln!(
            text,
            "{},{},{:.6e},{:.6},{}",
            b.surface.replace(',', ";"),
            b.bin,
            b.mean_distance,
            b.gap_ratio,
            b.samples
        );
        let _ = writeln!(md, "| {} | {} | {:.5} | {:.3} |", b.surface, b.bin, b.mean_distance, b.gap_ratio);
    }
    for s in &gaps.surfaces {
        let _ = writeln!(
            md,
            "| {} | whole surface | - | {:.3} (t_eff/t = {:.3}) |",
            s.surface,
            s.gap_ratio,
            s.thickness_ratio.unwrap_or(Real::NAN)
        );
    }
    std::fs::write(path, text).map_err(|e| CaseError::output(path, e))?;
    Ok(md)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_of_a_run_read_its_snapshots_and_refuse_a_late_start() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases");
        let case = Case::from_file(&dir.join("artefact_bodies_2d.ron")).unwrap();
        let (solver, _) = crate::build::solver::<2>(&case).unwrap();
        let run = std::env::temp_dir().join(format!("naval-sph-gaps-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&run);
        let mut pvd = sph_io::PvdSeries::new(&run, "particles").unwrap();
        std::fs::create_dir_all(run.join("vtk")).unwrap();
        for (k, t) in [0.0, 0.5].into_iter().enumerate() {
            let name = format!("vtk/p{k}.vtu");
            sph_io::write_vtu(&run.join(&name), &solver.own_particles(), t).unwrap();
            pvd.add(t, &name).unwrap();
        }
        let direct = artefact::measure_bodies(&case, &solver.own_particles()).unwrap();
        let (gaps, n) = gaps_of_run(&case, &run, 0.25, Real::INFINITY).unwrap();
        assert_eq!(gaps_of_run(&case, &run, 0.0, 0.25).unwrap().1, 1, "the window's end is kept to");
        assert_eq!(n, 1);
        assert_eq!(gaps, direct);
        // Cylinder and foil, each with its bins; the initial lattice leaves a small gap.
        assert_eq!(gaps.surfaces.len(), 2);
        assert!(gaps.surfaces.iter().all(|s| s.gap_ratio.abs() < 0.3), "{:?}", gaps.surfaces);
        let md = write_gaps(&gaps, &run.join("body_gap.csv"), "test").unwrap();
        assert!(md.contains("t_eff/t"));
        let csv = std::fs::read_to_string(run.join("body_gap.csv")).unwrap();
        assert_eq!(csv.lines().count(), 2 + gaps.bins.len());
        assert!(csv.lines().skip(1).all(|l| l.split(',').count() == 5), "{csv}");
        let e = gaps_of_run(&case, &run, 1.0, Real::INFINITY).unwrap_err().to_string();
        assert!(e.contains("--from") && e.contains("0.5"), "{e}");
        std::fs::remove_dir_all(&run).unwrap();
    }

    /// A run folder as the solver writes it, made by hand: snapshots whose only fluid is one
    /// particle per surface bin, at the height that gives `eta(x, t)`, moving at
    /// [`SYNTHETIC_CURRENT`], the load rows of `forces` (t, fy) and a diagnostics.csv.
    fn synthetic_run(
        case: &Case,
        dir: &Path,
        times: &[Real],
        eta: impl Fn(Real, Real) -> Real,
        forces: &[(Real, Real)],
    ) {
        let Some(Validation::WaveTrain { level, x_range, .. }) = case.validation else { panic!() };
        let _ = std::fs::remove_dir_all(dir);
        std::fs::create_dir_all(dir.join("vtk")).unwrap();
        let mut pvd = sph_io::PvdSeries::new(dir, "particles").unwrap();
        let bins = ((x_range.1 - x_range.0) / case.dp).floor() as usize;
        for (k, &t) in times.iter().enumerate() {
            let mut p = sph_core::ParticleSet::<2>::new();
            for b in 0..bins {
                let x = x_range.0 + (b as Real + 0.5) * case.dp;
                p.push(sph_core::NewParticle {
                    position: sph_core::Vector::<2>::new(x, level + eta(x, t) - 0.5 * case.dp),
                    velocity: sph_core::Vector::<2>::new(SYNTHETIC_CURRENT, 0.0),
                    mass: 0.1,
                    density: 1000.0,
                    pressure: 0.0,
                    smoothing_length: case.dp,
                    kind: sph_core::ParticleKind::Fluid,
                });
            }
            let name = format!("vtk/p{k}.vtu");
            sph_io::write_vtu(&dir.join(&name), &p, t).unwrap();
            pvd.add(t, &name).unwrap();
        }
        let mut text = String::from("t,body,fx,fy,moment,cd,cl\n");
        for (t, fy) in forces {
            let _ = writeln!(text, "{t},0,5,{fy},0,0,0");
        }
        std::fs::write(dir.join("forces.csv"), text).unwrap();
        std::fs::write(dir.join("diagnostics.csv"), "t,step\n0,0\n2,1234\n").unwrap();
    }

    /// The speed of the fluid of [`synthetic_run`], m/s: 2.5% over the case's 0.8 m/s.
    const SYNTHETIC_CURRENT: Real = 0.82;

    /// The wavelength that stands still at [`SYNTHETIC_CURRENT`] with amplitude `a`:
    /// U^2 = (g / k) (1 + (k a)^2), solved by fixed-point iteration.
    fn standing_wavelength(a: Real) -> Real {
        let mut k: Real = 9.81 / (SYNTHETIC_CURRENT * SYNTHETIC_CURRENT);
        for _ in 0..50 {
            k = 9.81 * (1.0 + (k * a).powi(2)) / (SYNTHETIC_CURRENT * SYNTHETIC_CURRENT);
        }
        2.0 * std::f64::consts::PI / k
    }

    fn wave_case(end_time: Real, steady_from: Real) -> Case {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases");
        let mut case = Case::from_file(&dir.join("duncan_hydrofoil_2d.ron")).unwrap();
        case.end_time = end_time;
        if let Some(Validation::WaveTrain { steady_from: s, .. }) = case.validation.as_mut() {
            *s = steady_from;
        }
        case
    }

    /// A sine of amplitude 5 mm and wavelength 0.41 m behind x = 1.15 m during the window, a
    /// flat surface and a wrong load before it: the re-analysis sees only the window.
    fn steady_sine(x: Real, t: Real) -> Real {
        let k = 2.0 * std::f64::consts::PI / 0.41;
        if t < 1.0 || x < 1.15 {
            0.0
        } else {
            0.005 * (k * (x - 1.15)).sin()
        }
    }

    #[test]
    fn waves_are_reanalysed_over_the_window_only() {
        let case = wave_case(2.0, 1.0);
        let run = std::env::temp_dir().join(format!("naval-sph-waves-{}", std::process::id()));
        synthetic_run(
            &case,
            &run,
            &[0.5, 1.0, 1.5, 2.0],
            steady_sine,
            &[(0.5, 1000.0), (1.5, 60.0), (2.0, 80.0)],
        );
        let out = run.join("again");
        let (w, n) = reanalyse_waves(&case, &run, 1.0, 2.0, &out).unwrap();
        assert_eq!(n, 3);
        assert!((w.train.wavelength / 0.41 - 1.0).abs() < 0.02, "{}", w.train.wavelength);
        assert!(w.train.heights.len() >= 3, "{:?}", w.train.heights);
        assert!(
            w.train.heights.iter().take(3).all(|h| (h / 0.01 - 1.0).abs() < 0.05),
            "{:?}",
            w.train.heights
        );
        // The lift is the mean vertical load of the rows in (1, 2] s less the foil's buoyancy,
        // rho0 g times the NACA 0012 area 0.0822 c^2 (Abbott & von Doenhoff's 0.685 t c).
        let buoyancy = 1000.0 * 9.81 * 0.0822 * 0.203 * 0.203;
        assert!((w.lift - (70.0 - buoyancy)).abs() < 0.5, "{} against {}", w.lift, 70.0 - buoyancy);
        assert!((w.drag - 5.0).abs() < 1e-12);
        // The current under the train is the fluid's speed, and the wave that stands still in
        // it is Stokes' wave of the train's mean amplitude. (The fluid is uniform, so this
        // checks the plumbing; the weighting is tested in hydrofoil.rs.)
        assert!((w.current - SYNTHETIC_CURRENT).abs() < 1e-12, "{}", w.current);
        let a = 0.5 * w.train.heights.iter().sum::<Real>() / w.train.heights.len() as Real;
        assert!((w.wavelength_in_current / standing_wavelength(a) - 1.0).abs() < 1e-9);
        assert!(w.wavelength_in_current < 2.0 * std::f64::consts::PI * 0.82 * 0.82 / 9.81);
        for f in ["free_surface.csv", "free_surface.png", "waves.csv", "current.csv", "current.png"] {
            assert!(out.join(f).exists(), "{f}");
        }
        // A window with no snapshot, and one that ends before it starts, are refused.
        let e = reanalyse_waves(&case, &run, 2.1, 3.0, &out).unwrap_err().to_string();
        assert!(e.contains("--from") && e.contains("2 s"), "{e}");
        let e = reanalyse_waves(&case, &run, 1.5, 1.0, &out).unwrap_err().to_string();
        assert!(e.contains("--to"), "{e}");
        std::fs::remove_dir_all(&run).unwrap();
    }

    #[test]
    fn a_sweep_reuses_finished_runs_and_refuses_unfinished_ones() {
        let case = wave_case(2.0, 1.0);
        let out = std::env::temp_dir().join(format!("naval-sph-reuse-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let k0: Real = 9.81 / 0.64;
        // Amplitudes falling as exp(-k0 h) at a fixed lift: the fitted slope is -k0.
        for h in [0.21, 0.31] {
            let scaled = move |x: Real, t: Real| steady_sine(x, t) * (-k0 * (h - 0.21)).exp();
            let dir = out.join(format!("h_{h:.3}"));
            synthetic_run(&case, &dir, &[0.5, 1.0, 1.5, 2.0], scaled, &[(1.5, 70.0), (2.0, 70.0)]);
        }
        let (rows, slope) = run_sweep(&case, Path::new("."), &[0.21, 0.31], &out, false, true).unwrap();
        assert_eq!(rows.len(), 2);
        assert!(rows.iter().all(|r| r.steps == 1234 && r.wall_seconds.is_nan()));
        assert!((slope / -k0 - 1.0).abs() < 0.03, "slope {slope} against {}", -k0);
        let md = std::fs::read_to_string(out.join("sweep.md")).unwrap();
        assert!(md.contains("| 1234 | - | 3 snapshots |"), "{md}");
        // A run that recorded its case is measured from its own mean surface, and only if
        // the case is the sweep's at that depth.
        let dir = out.join("h_0.210");
        let own = at_submergence(&case, 0.21).unwrap();
        std::fs::write(dir.join("case.ron"), own.to_ron().unwrap()).unwrap();
        let mut text = String::from("# made by the test\nx,eta\n");
        for k in 0..600 {
            let x = 0.2 + 0.0055 * k as Real;
            let _ = writeln!(text, "{x},{}", 2.0 * steady_sine(x, 1.5));
        }
        std::fs::write(dir.join("free_surface.csv"), text).unwrap();
        let (rows, _) = run_sweep(&case, Path::new("."), &[0.21, 0.31], &out, false, true).unwrap();
        assert_eq!(rows[0].source, "the run's mean surface; current from 3 snapshots");
        assert!(rows.iter().all(|r| (r.waves.current - SYNTHETIC_CURRENT).abs() < 1e-12));
        assert!((rows[0].first_height() / 0.02 - 1.0).abs() < 0.05, "{}", rows[0].first_height());
        assert_eq!(rows[1].source, "3 snapshots");
        let other = at_submergence(&case, 0.25).unwrap();
        std::fs::write(dir.join("case.ron"), other.to_ron().unwrap()).unwrap();
        let e = run_sweep(&case, Path::new("."), &[0.21, 0.31], &out, false, true).unwrap_err().to_string();
        assert!(e.contains("h_0.210") && e.contains("another case"), "{e}");
        std::fs::write(dir.join("case.ron"), own.to_ron().unwrap()).unwrap();
        // A run that stopped early is not measured as if it had finished.
        let short = out.join("h_0.310");
        synthetic_run(&case, &short, &[0.5, 1.0, 1.5], steady_sine, &[(1.5, 70.0)]);
        let e = run_sweep(&case, Path::new("."), &[0.21, 0.31], &out, false, true).unwrap_err().to_string();
        assert!(e.contains("h_0.310") && e.contains("1.5 s") && e.contains("end_time"), "{e}");
        std::fs::remove_dir_all(&out).unwrap();
    }

    #[test]
    fn submergence_moves_the_foil_and_checks_the_case() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases");
        let case = Case::from_file(&dir.join("duncan_hydrofoil_2d.ron")).unwrap();
        let c = at_submergence(&case, 0.31).unwrap();
        let BodyConfig::Naca { pivot, .. } = &c.geometry.bodies[0] else { panic!() };
        assert!((pivot[1] - (0.436 - 0.31)).abs() < 1e-12);
        // Below the bed or above the surface is refused, naming the field.
        for bad in [0.5, -0.1] {
            let e = at_submergence(&case, bad).unwrap_err().to_string();
            assert!(e.contains("pivot") || e.contains("submergence"), "{e}");
        }
        let still = Case::from_file(&dir.join("still_water_2d.ron")).unwrap();
        assert!(at_submergence(&still, 0.1).unwrap_err().to_string().contains("WaveTrain"));
    }
}
