//! The boundary-layer artefact, measured: the same cases run with every wall model, and the
//! numbers that say how much each model thickens walls and bodies (the measures themselves are
//! in `sph_analysis::gaps` and `sph_analysis::poiseuille`; docs/boundaries.md explains them
//! and holds the tables).
//!
//! - the still tank: the gap ratio G of the tank walls and the hydrostatic wall-pressure
//!   error e_p, averaged over the last quarter of the run;
//! - the still tank with bodies: G and t_eff / t of each body;
//! - the Poiseuille channel: the relative L2 velocity error at t = 0.1, 0.5 and 1 s.
//!
//! Everything here is 2D: bodies exist in 2D only.

use crate::build;
use crate::case::{BoundaryName, Case, KernelName, ViscosityConfig};
use crate::CaseError;
use sph_analysis::gaps::{
    self, BinGap, BodyGaps, GapBody, Resolution, StillFluid, SurfaceGap, TankGeometry, TankMeasure,
};
use sph_analysis::poiseuille::poiseuille_error;
use sph_core::{ParticleSet, Real};
use sph_io::{bar_chart, BarPanel};
use sph_kernels::{CubicSpline, QuinticSpline, WendlandC2};
use sph_solver::Solver;

/// The tank of a 2D case as the gap measures see it.
fn tank_geometry(case: &Case) -> Result<TankGeometry, CaseError> {
    if case.dimension != 2 {
        return Err(CaseError::invalid("dimension", case.dimension, "2 (the artefact measures are 2D)"));
    }
    let g = &case.geometry;
    Ok(TankGeometry::new(
        [g.tank_min[0], g.tank_min[1]],
        [g.tank_max[0], g.tank_max[1]],
        case.fluid_top(),
        !case.is_periodic(0),
        g.closed_top,
        gap_bodies(case)?,
    ))
}

/// The resolution of a case, as the gap measures need it.
pub fn resolution(case: &Case) -> Resolution {
    Resolution { dp: case.dp, h: case.h(), support: case.kernel.support() }
}

/// Measures gaps and the hydrostatic wall pressure on one snapshot of a still tank, with the
/// case's kernel.
pub fn measure_tank(case: &Case, particles: &ParticleSet<2>) -> Result<TankMeasure, CaseError> {
    let geo = tank_geometry(case)?;
    let (res, fluid) = (resolution(case), StillFluid { rho0: case.rho0, gravity: case.gravity_magnitude() });
    Ok(match case.kernel {
        KernelName::CubicSpline => gaps::measure_tank(&CubicSpline, &geo, res, fluid, particles),
        KernelName::WendlandC2 => gaps::measure_tank(&WendlandC2, &geo, res, fluid, particles),
        KernelName::QuinticSpline => gaps::measure_tank(&QuinticSpline, &geo, res, fluid, particles),
    }?)
}

/// The gaps around the bodies of any 2D case (a still tank, a towing tank) on one snapshot.
pub fn measure_bodies(case: &Case, particles: &ParticleSet<2>) -> Result<BodyGaps, CaseError> {
    if case.dimension != 2 {
        return Err(CaseError::invalid("dimension", case.dimension, "2 (the artefact measures are 2D)"));
    }
    Ok(gaps::measure_bodies(&gap_bodies(case)?, resolution(case), particles)?)
}

/// The gaps around the bodies of a 3D case on one snapshot (`sph_analysis::gaps3d`), below
/// the case's still level less 2h and above its floor.
pub fn measure_bodies_3d(case: &Case, particles: &ParticleSet<3>) -> Result<BodyGaps, CaseError> {
    if case.dimension != 3 {
        return Err(CaseError::invalid("dimension", case.dimension, "3 (the gaps around 3D bodies)"));
    }
    let solids = case.body_solids()?;
    let named: Vec<(&dyn sph_geometry::Shape3, String)> = solids.iter().map(|s| (&**s, s.label())).collect();
    let water = sph_analysis::gaps3d::Water {
        level: case.still_level(),
        floor: case.geometry.tank_min[2],
        mirror: case.symmetry_plane(),
    };
    Ok(sph_analysis::gaps3d::measure_bodies_3d(&named, resolution(case), water, particles)?)
}

/// The bodies of a 2D case for the gap measures, each at the spacing of its walls (the finest
/// level of refinement that holds it, [`build::refine::body_wall_spacings`]).
fn gap_bodies(case: &Case) -> Result<Vec<GapBody>, CaseError> {
    let spacings = build::refine::body_wall_spacings(case);
    Ok(case
        .body_shapes()?
        .into_iter()
        .zip(spacings)
        .map(|(shape, s)| GapBody { shape, scale: s / case.dp })
        .collect())
}

/// The case with another wall model (and the wall-slip field left to the model's default).
pub fn with_boundary(case: &Case, model: BoundaryName) -> Case {
    let mut c = case.clone();
    c.boundary = model;
    c.wall_slip = None;
    c
}

/// Steps `solver` until its time reaches `t` (s).
pub fn advance<const D: usize>(solver: &mut Solver<D>, t: Real) -> Result<(), CaseError> {
    while solver.time() < t {
        solver.step()?;
    }
    Ok(())
}

/// Runs the still tank with one wall model and averages the tank measures over the snapshots
/// taken every `case.diagnostics_interval` in the last quarter of `case.end_time`.
pub fn run_tank(case: &Case) -> Result<TankMeasure, CaseError> {
    // The wall model is swapped after the case file was read: the pairing of model and bodies
    // is checked here (Monaghan refuses NACA sections).
    case.validate()?;
    let (mut solver, _) = build::solver::<2>(case)?;
    let start = 0.75 * case.end_time;
    let mut t = start;
    let mut measures = Vec::new();
    while t <= case.end_time + 1e-12 {
        advance(&mut solver, t)?;
        measures.push(measure_tank(case, &solver.own_particles())?);
        t += case.diagnostics_interval;
    }
    gaps::average(&measures)
        .ok_or_else(|| CaseError::invalid("end_time", case.end_time, "a positive run time"))
}

/// Times (s) at which the Poiseuille error is reported.
pub const POISEUILLE_TIMES: [Real; 3] = [0.1, 0.5, 1.0];

/// Runs the Poiseuille channel (2D, or 3D periodic in x and y) with one wall model and
/// returns the relative L2 velocity error at each of [`POISEUILLE_TIMES`] (measured at the
/// first step at or after each time, against the exact solution at the solver's time).
pub fn run_channel(case: &Case) -> Result<[Real; 3], CaseError> {
    let nu = match case.viscosity {
        ViscosityConfig::Morris { nu } | ViscosityConfig::LoShao { nu } => nu,
        ViscosityConfig::Artificial { .. } => {
            return Err(CaseError::invalid("viscosity", "Artificial", "Morris or LoShao for the channel"))
        }
    };
    let d = case.dimension;
    let across = (0..d - 1).all(|k| case.is_periodic(k));
    if !(d == 2 || d == 3) || !across || !case.geometry.closed_top {
        return Err(CaseError::invalid(
            "geometry",
            "the channel case",
            "a 2D or 3D channel periodic along every axis but the last, with floor and lid (closed_top: true)",
        ));
    }
    if d == 2 {
        channel_in::<2>(case, nu)
    } else {
        channel_in::<3>(case, nu)
    }
}

fn channel_in<const D: usize>(case: &Case, nu: Real) -> Result<[Real; 3], CaseError> {
    let (mut solver, _) = build::solver::<D>(case)?;
    let mut out = [Real::NAN; 3];
    for (k, &t) in POISEUILLE_TIMES.iter().enumerate() {
        advance(&mut solver, t)?;
        let walls = (case.geometry.tank_min[D - 1], case.geometry.tank_max[D - 1]);
        out[k] =
            poiseuille_error(&solver.own_particles(), walls, case.gravity[0], case.dp, nu, solver.time());
    }
    Ok(out)
}

/// The case with dp divided by `factor` (the artefact command's `--refine`).
pub fn refined(case: &Case, factor: Real) -> Result<Case, CaseError> {
    if !(factor.is_finite() && factor >= 1.0) {
        return Err(CaseError::invalid("--refine", factor, "a number >= 1 (dp is divided by it)"));
    }
    let mut c = case.clone();
    c.dp /= factor;
    c.validate()?;
    Ok(c)
}

/// What one wall model gave on the three cases.
#[derive(Debug, Clone)]
pub struct ModelResult {
    /// The wall model.
    pub model: BoundaryName,
    /// Still-tank measures (walls and e_p), or why the run failed.
    pub tank: Result<TankMeasure, String>,
    /// Measures of the tank with bodies, or why the run failed.
    pub bodies: Result<TankMeasure, String>,
    /// Poiseuille errors at [`POISEUILLE_TIMES`], or why the run failed.
    pub channel: Result<[Real; 3], String>,
    /// Wall-clock time of both runs, s.
    pub wall_seconds: Real,
}

/// The three cases of the artefact measurement.
#[derive(Debug, Clone)]
pub struct ArtefactCases {
    /// Still tank without bodies: tank-wall gaps and the hydrostatic wall pressure.
    pub tank: Case,
    /// Still tank with bodies: body gaps and effective thickness.
    pub bodies: Case,
    /// Periodic Poiseuille channel.
    pub channel: Case,
}

/// Runs the three cases with each model. A failing run is recorded, not fatal.
pub fn run_all(cases: &ArtefactCases, models: &[BoundaryName], log: bool) -> Vec<ModelResult> {
    models
        .iter()
        .map(|&model| {
            let start = std::time::Instant::now();
            if log {
                eprintln!("artefact: {} ...", model.as_str());
            }
            let t = run_tank(&with_boundary(&cases.tank, model)).map_err(|e| e.to_string());
            let b = run_tank(&with_boundary(&cases.bodies, model)).map_err(|e| e.to_string());
            let c = run_channel(&with_boundary(&cases.channel, model)).map_err(|e| e.to_string());
            let wall_seconds = start.elapsed().as_secs_f64();
            if log {
                eprintln!("artefact: {} done in {wall_seconds:.1} s", model.as_str());
            }
            ModelResult { model, tank: t, bodies: b, channel: c, wall_seconds }
        })
        .collect()
}

fn fmt(v: Real, digits: usize) -> String {
    if v.is_finite() {
        format!("{v:.digits$}")
    } else {
        "-".into()
    }
}

/// The surfaces of one model's results: the still tank's walls, then the bodies of the
/// bodies tank (None where a run failed).
fn model_surfaces(r: &ModelResult) -> Vec<Option<SurfaceGap>> {
    let mut out = vec![r.tank.as_ref().ok().and_then(|m| m.surfaces.first().cloned())];
    let bodies = r.bodies.as_ref().ok().map(|m| m.surfaces.iter().skip(1).cloned().collect::<Vec<_>>());
    match bodies {
        Some(b) => out.extend(b.into_iter().map(Some)),
        None => out.extend(std::iter::repeat_n(None, body_count(r))),
    }
    out
}

fn body_count(r: &ModelResult) -> usize {
    r.bodies.as_ref().map_or(0, |m| m.surfaces.len().saturating_sub(1))
}

/// Surface names of the results (tank walls, then bodies), from the first successful runs.
fn surface_names(cases: &ArtefactCases) -> Vec<(String, bool)> {
    let mut out = vec![("tank walls".to_string(), false)];
    for body in &cases.bodies.geometry.bodies {
        if let Ok(shape) = body.shape() {
            out.push((shape.label(), true));
        }
    }
    out
}

/// Per-bin gaps of one model: the still tank's wall bins, then the bodies tank's body bins.
fn model_bins(r: &ModelResult) -> Vec<BinGap> {
    let mut out: Vec<BinGap> = r.tank.as_ref().map(|m| m.bins.clone()).unwrap_or_default();
    if let Ok(m) = &r.bodies {
        let bodies: Vec<&String> = m.surfaces.iter().skip(1).map(|s| &s.surface).collect();
        out.extend(m.bins.iter().filter(|b| bodies.contains(&&b.surface)).cloned());
    }
    out
}

/// The summary table: its header and one row per model (gap ratios, t_eff / t, e_p, the
/// Poiseuille errors and the wall-clock time).
fn summary_table(results: &[ModelResult], surfaces: &[(String, bool)]) -> (Vec<String>, Vec<Vec<String>>) {
    let mut head = vec!["model".to_string()];
    for (name, body) in surfaces {
        head.push(format!("G {name}"));
        if *body {
            head.push(format!("t_eff/t {name}"));
        }
    }
    head.push("e_p still tank %".into());
    for t in POISEUILLE_TIMES {
        head.push(format!("Poiseuille L2 % t={t} s"));
    }
    head.push("wall-clock s".into());
    let mut rows = Vec::new();
    for r in results {
        let mut row = vec![r.model.as_str().to_string()];
        let got = model_surfaces(r);
        for (k, (_, body)) in surfaces.iter().enumerate() {
            let s = got.get(k).cloned().flatten();
            row.push(s.as_ref().map_or("failed".into(), |s| fmt(s.gap_ratio, 3)));
            if *body {
                row.push(s.and_then(|s| s.thickness_ratio).map_or("failed".into(), |q| fmt(q, 3)));
            }
        }
        row.push(r.tank.as_ref().map_or("failed".into(), |m| fmt(100.0 * m.pressure_error, 2)));
        match &r.channel {
            Ok(e) => row.extend(e.iter().map(|v| fmt(100.0 * v, 2))),
            Err(_) => row.extend(std::iter::repeat_n("failed".to_string(), 3)),
        }
        row.push(fmt(r.wall_seconds, 1));
        rows.push(row);
    }
    (head, rows)
}

/// A markdown table.
fn markdown_table(head: &[String], rows: &[Vec<String>]) -> String {
    let mut md = format!("| {} |\n|{}|\n", head.join(" | "), vec!["---"; head.len()].join("|"));
    for row in rows {
        md.push_str(&format!("| {} |\n", row.join(" | ")));
    }
    md
}

/// artefact.md: the cases, the summary table, the failures and the gap ratio per bin.
fn report_markdown(
    results: &[ModelResult],
    cases: &ArtefactCases,
    table: &(Vec<String>, Vec<Vec<String>>),
    bins: &[Vec<BinGap>],
    command: &str,
) -> String {
    let (t, b, c) = (&cases.tank, &cases.bodies, &cases.channel);
    let mut md = format!("Made by `{command}`.\n\n");
    md.push_str(&format!(
        "Still tank `{}`: dp = {} m, h = {} m. Bodies tank `{}`: dp = {} m, h = {} m. \
         Channel `{}`: dp = {} m, h = {} m.\n\n",
        t.name,
        t.dp,
        t.h(),
        b.name,
        b.dp,
        b.h(),
        c.name,
        c.dp,
        c.h()
    ));
    md.push_str(&markdown_table(&table.0, &table.1));
    for r in results {
        for (what, res) in [("still tank", r.tank.as_ref().err()), ("bodies tank", r.bodies.as_ref().err())] {
            if let Some(e) = res {
                md.push_str(&format!("\n{} {what} failed: {e}\n", r.model.as_str()));
            }
        }
        if let Err(e) = &r.channel {
            md.push_str(&format!("\n{} channel failed: {e}\n", r.model.as_str()));
        }
    }
    let names: Vec<(String, String)> = bins
        .iter()
        .max_by_key(|b| b.len())
        .map(|b| b.iter().map(|x| (x.surface.clone(), x.bin.clone())).collect())
        .unwrap_or_default();
    let mut head = vec!["surface".to_string(), "bin".to_string()];
    head.extend(results.iter().map(|r| r.model.as_str().to_string()));
    let rows: Vec<Vec<String>> = names
        .iter()
        .map(|(surface, bin)| {
            let mut row = vec![surface.clone(), bin.clone()];
            row.extend(bins.iter().map(|bs| {
                bs.iter()
                    .find(|x| &x.surface == surface && &x.bin == bin)
                    .map_or("-".into(), |x| fmt(x.gap_ratio, 3))
            }));
            row
        })
        .collect();
    md.push_str("\nGap ratio G per bin:\n\n");
    md.push_str(&markdown_table(&head, &rows));
    md
}

/// artefact_bins.csv: the gap of every bin of every model.
fn bins_csv(results: &[ModelResult], bins: &[Vec<BinGap>], command: &str) -> String {
    let mut csv = format!(
        "# gap ratio per bin, made by: {command}\nmodel,surface,bin,mean_distance_m,gap_ratio,samples\n"
    );
    for (r, bs) in results.iter().zip(bins) {
        for x in bs {
            csv.push_str(&format!(
                "{},{},{},{:.6e},{:.6},{}\n",
                r.model.as_str(),
                x.surface.replace(',', ";"),
                x.bin,
                x.mean_distance,
                x.gap_ratio,
                x.samples
            ));
        }
    }
    csv
}

/// artefact.png: the gap ratios and the errors of every model, as bar charts.
fn report_chart(
    results: &[ModelResult],
    surfaces: &[(String, bool)],
    png: &std::path::Path,
) -> Result<(), CaseError> {
    let mut gap_panel = BarPanel {
        title: "gap ratio G = (<d1> - dp/2)/h".into(),
        y_label: "G".into(),
        groups: surfaces.iter().map(|s| s.0.clone()).collect(),
        series: Vec::new(),
        y_max: None,
    };
    let mut err_panel = BarPanel {
        title: "wall-pressure and Poiseuille errors".into(),
        y_label: "%".into(),
        groups: std::iter::once("still-tank e_p".to_string())
            .chain(POISEUILLE_TIMES.iter().map(|t| format!("Poiseuille t={t}")))
            .collect(),
        series: Vec::new(),
        // The frictionless repulsive wall is off the scale in the channel; cut at 25%.
        y_max: Some(25.0),
    };
    for r in results {
        let gaps = model_surfaces(r).iter().map(|s| s.as_ref().map_or(Real::NAN, |s| s.gap_ratio)).collect();
        gap_panel.series.push((r.model.as_str().into(), gaps));
        let mut errs = vec![r.tank.as_ref().map_or(Real::NAN, |m| 100.0 * m.pressure_error)];
        errs.extend(r.channel.as_ref().map_or([Real::NAN; 3], |e| e.map(|v| 100.0 * v)));
        err_panel.series.push((r.model.as_str().into(), errs));
    }
    Ok(bar_chart(png, &[gap_panel, err_panel])?)
}

/// Writes artefact.md, artefact.csv, artefact_bins.csv and artefact.png to `out_dir`.
/// `command` is the command line that made them, quoted in the markdown.
pub fn write_report(
    results: &[ModelResult],
    cases: &ArtefactCases,
    out_dir: &std::path::Path,
    command: &str,
) -> Result<(), CaseError> {
    std::fs::create_dir_all(out_dir).map_err(|e| CaseError::output(out_dir, e))?;
    let surfaces = surface_names(cases);
    let table = summary_table(results, &surfaces);
    let bins: Vec<Vec<BinGap>> = results.iter().map(model_bins).collect();
    let mut csv = format!("# boundary-layer artefact, made by: {command}\n");
    csv.push_str(&table.0.iter().map(|h| h.replace(',', ";")).collect::<Vec<_>>().join(","));
    csv.push('\n');
    for row in &table.1 {
        csv.push_str(&row.join(","));
        csv.push('\n');
    }
    let write = |name: &str, text: &str| {
        let path = out_dir.join(name);
        std::fs::write(&path, text).map_err(|e| CaseError::output(&path, e))
    };
    write("artefact.md", &report_markdown(results, cases, &table, &bins, command))?;
    write("artefact.csv", &csv)?;
    write("artefact_bins.csv", &bins_csv(results, &bins, command))?;
    report_chart(results, &surfaces, &out_dir.join("artefact.png"))
}
