//! The boundary-layer artefact, measured: the same cases run with every wall model, and the
//! numbers that say how much each model thickens walls and bodies.
//!
//! Metrics (docs/boundaries.md explains them and holds the tables):
//! - **gap ratio** G = (<d1> - dp/2) / h, in bins along each wall and around each body, where
//!   d1 is, for each sample point of the surface (spacing dp/2), the distance from the surface
//!   to the centre of the nearest fluid particle. A fluid lattice that touches the wall has its
//!   first row dp/2 from the surface, so G = 0 means no artefact; G h is the extra gap.
//! - **effective thickness** of a body, t_eff = t + 2 G h, and t_eff / t;
//! - **hydrostatic wall-pressure error** e_p = RMS(p_wall - rho0 g (H - z)) / (rho0 g H) in a
//!   still tank, p_wall being the fluid pressure interpolated to probe points on the wall
//!   surface (side walls below H - 2h, and the floor) with the first-order corrected
//!   interpolation of [`sph_boundary::interpolation`] (fluid particles only, so every model
//!   is measured the same way);
//! - **Poiseuille velocity error**: relative L2 error of the row-averaged velocity profile of
//!   a body-force-driven periodic channel against the start-up series solution
//!   ([`poiseuille_velocity`]), at t = 0.1, 0.5 and 1 s.
//!
//! Everything here is 2D: bodies exist in 2D only.

use crate::build;
use crate::case::{BoundaryName, Case, KernelName};
use crate::geometry::{body_shape, body_shapes};
use crate::shapes::Shape2;
use crate::CaseError;
use sph_boundary::interpolation::{interpolate, FluidView};
use sph_core::{ParticleKind, ParticleSet, Real, Vector};
use sph_kernels::{CubicSpline, Kernel, QuinticSpline, WendlandC2};
use sph_neighbours::{CellList, NeighbourSearch};
use sph_solver::Solver;

/// A straight wall of the tank: from `a` to `b`, with the unit normal into the fluid.
#[derive(Debug, Clone)]
struct Segment {
    name: &'static str,
    a: Vector<2>,
    b: Vector<2>,
    normal: Vector<2>,
    bins: usize,
}

impl Segment {
    /// The length along the segment that is measured: side walls stop 2h below the still
    /// level (the meniscus), floor and lid are measured whole, m.
    fn usable_length(&self, geo: &TankGeometry, h: Real) -> Real {
        if self.normal[0] != 0.0 {
            (geo.level - 2.0 * h - geo.floor).max(0.0)
        } else {
            (self.b - self.a).norm()
        }
    }

    /// Sample points every `spacing` over the first `usable` metres, at the centres of the
    /// intervals: (distance from `a`, point).
    fn samples(&self, usable: Real, spacing: Real) -> impl Iterator<Item = (Real, Vector<2>)> + '_ {
        let along = (self.b - self.a).normalize();
        let n = (usable / spacing).floor() as usize;
        (0..n).map(move |k| {
            let s = (k as Real + 0.5) * spacing;
            (s, self.a + along * s)
        })
    }
}

/// Mean gap of one bin.
#[derive(Debug, Clone, PartialEq)]
pub struct BinGap {
    /// Surface the bin belongs to ("floor", "left wall", "cylinder D=...", ...).
    pub surface: String,
    /// Bin name along the surface.
    pub bin: String,
    /// Mean distance from the surface to the nearest fluid particle centre, m.
    pub mean_distance: Real,
    /// Gap ratio G of the bin.
    pub gap_ratio: Real,
    /// Surface sample points that found a fluid particle.
    pub samples: usize,
}

/// The gap of a whole surface (a tank wall group or a body).
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceGap {
    /// Name of the surface.
    pub surface: String,
    /// Gap ratio over all its samples.
    pub gap_ratio: Real,
    /// True thickness (bodies), m.
    pub thickness: Option<Real>,
    /// t_eff / t = 1 + 2 G h / t (bodies).
    pub thickness_ratio: Option<Real>,
}

/// Everything measured on one snapshot of the still tank.
#[derive(Debug, Clone, PartialEq)]
pub struct TankMeasure {
    /// Per-bin gaps.
    pub bins: Vec<BinGap>,
    /// Per-surface gaps: "tank walls" first, then each body.
    pub surfaces: Vec<SurfaceGap>,
    /// Hydrostatic wall-pressure error e_p (of the time-averaged probe pressures, after
    /// [`average`]).
    pub pressure_error: Real,
    /// Number of pressure probes.
    pub probes: usize,
    /// Pressure at each probe (None: no fluid in its support), Pa.
    pub probe_pressure: Vec<Option<Real>>,
    /// Hydrostatic pressure rho0 g (H - z) at each probe, Pa.
    pub probe_exact: Vec<Real>,
    /// rho0 g H, Pa.
    pub pressure_scale: Real,
}

/// Geometry of a still tank needed by the measures.
struct TankGeometry {
    segments: Vec<Segment>,
    bodies: Vec<Box<dyn Shape2>>,
    /// Still-water level, m.
    level: Real,
    floor: Real,
}

fn tank_geometry(case: &Case) -> Result<TankGeometry, CaseError> {
    if case.dimension != 2 {
        return Err(CaseError::invalid("dimension", case.dimension, "2 (the artefact measures are 2D)"));
    }
    let g = &case.geometry;
    let (x0, y0, x1, y1) = (g.tank_min[0], g.tank_min[1], g.tank_max[0], g.tank_max[1]);
    let level = g.fluid.iter().map(|b| b.max[1]).fold(Real::NEG_INFINITY, Real::max);
    let mut segments = vec![Segment {
        name: "floor",
        a: Vector::<2>::new(x0, y0),
        b: Vector::<2>::new(x1, y0),
        normal: Vector::<2>::new(0.0, 1.0),
        bins: 4,
    }];
    if !case.is_periodic(0) {
        let top = level.min(y1);
        segments.push(Segment {
            name: "left wall",
            a: Vector::<2>::new(x0, y0),
            b: Vector::<2>::new(x0, top),
            normal: Vector::<2>::new(1.0, 0.0),
            bins: 2,
        });
        segments.push(Segment {
            name: "right wall",
            a: Vector::<2>::new(x1, y0),
            b: Vector::<2>::new(x1, top),
            normal: Vector::<2>::new(-1.0, 0.0),
            bins: 2,
        });
    }
    if g.closed_top {
        segments.push(Segment {
            name: "lid",
            a: Vector::<2>::new(x0, y1),
            b: Vector::<2>::new(x1, y1),
            normal: Vector::<2>::new(0.0, -1.0),
            bins: 4,
        });
    }
    let bodies = body_shapes(case)?;
    Ok(TankGeometry { segments, bodies, level, floor: y0 })
}

/// Cell list over the particles of `p` with the given radius.
fn cells(p: &ParticleSet<2>, radius: Real) -> Result<CellList<2>, CaseError> {
    let mut c = CellList::<2>::new();
    c.update(p.positions(), radius).map_err(|e| CaseError::Solver(e.into()))?;
    Ok(c)
}

/// Distance to the centre of the fluid particle nearest to `s` (within the search radius).
fn nearest_fluid(c: &CellList<2>, p: &ParticleSet<2>, s: &Vector<2>) -> Option<usize> {
    let kind = p.kinds();
    let mut best: Option<(usize, Real)> = None;
    c.for_each_within(p.positions(), s, |j, _, r2| {
        if kind[j] == ParticleKind::Fluid && best.is_none_or(|(_, b)| r2 < b) {
            best = Some((j, r2));
        }
    });
    best.map(|b| b.0)
}

/// Accumulates d1 per bin.
#[derive(Default, Clone)]
struct Acc {
    sum: Real,
    n: usize,
}

/// Measures gaps and the hydrostatic wall pressure on one snapshot of a still tank.
pub fn measure_tank(case: &Case, particles: &ParticleSet<2>) -> Result<TankMeasure, CaseError> {
    let geo = tank_geometry(case)?;
    let (dp, h) = (case.dp, case.h());
    let c = cells(particles, case.kernel.support() * h)?;
    let pos = particles.positions();
    let mut bins = Vec::new();
    let mut surfaces = Vec::new();
    // Tank walls: samples every dp/2; the side walls stop 2h below the still level.
    let mut walls_all = Acc::default();
    for seg in &geo.segments {
        let usable = seg.usable_length(&geo, h);
        let mut acc = vec![Acc::default(); seg.bins];
        for (s_len, s) in seg.samples(usable, 0.5 * dp) {
            if let Some(j) = nearest_fluid(&c, particles, &s) {
                let d = (pos[j] - s).dot(&seg.normal);
                let bin = ((s_len / usable * seg.bins as Real) as usize).min(seg.bins - 1);
                acc[bin].sum += d;
                acc[bin].n += 1;
                walls_all.sum += d;
                walls_all.n += 1;
            }
        }
        for (b, a) in acc.iter().enumerate() {
            let name = match (seg.bins, b) {
                (2, 0) => "lower".to_string(),
                (2, _) => "upper".to_string(),
                (_, b) => format!("{}/{}", b + 1, seg.bins),
            };
            bins.push(bin_gap(seg.name.to_string(), name, a, dp, h));
        }
    }
    surfaces.push(SurfaceGap {
        surface: "tank walls".into(),
        gap_ratio: gap(&walls_all, dp, h),
        thickness: None,
        thickness_ratio: None,
    });
    body_gaps(&geo.bodies, particles, &c, dp, h, &mut bins, &mut surfaces);
    let (probe_pressure, probe_exact, pressure_scale) = pressure_probes(case, particles, &geo, &c);
    let (pressure_error, probes) = rms_error(&probe_pressure, &probe_exact, pressure_scale);
    Ok(TankMeasure { bins, surfaces, pressure_error, probes, probe_pressure, probe_exact, pressure_scale })
}

/// Appends the per-bin and whole-surface gaps of each body to `bins` and `surfaces`.
fn body_gaps(
    bodies: &[Box<dyn Shape2>],
    particles: &ParticleSet<2>,
    c: &CellList<2>,
    dp: Real,
    h: Real,
    bins: &mut Vec<BinGap>,
    surfaces: &mut Vec<SurfaceGap>,
) {
    let pos = particles.positions();
    for shape in bodies {
        let names = shape.bin_names();
        let mut acc = vec![Acc::default(); names.len()];
        let mut all = Acc::default();
        for sample in shape.surface_samples(0.5 * dp) {
            if let Some(j) = nearest_fluid(c, particles, &sample.point) {
                let d = shape.signed_distance(&pos[j]);
                let b = shape.bin_of(&sample.point);
                acc[b].sum += d;
                acc[b].n += 1;
                all.sum += d;
                all.n += 1;
            }
        }
        for (b, a) in acc.iter().enumerate() {
            bins.push(bin_gap(shape.label(), names[b].clone(), a, dp, h));
        }
        let g = gap(&all, dp, h);
        let t = shape.thickness();
        surfaces.push(SurfaceGap {
            surface: shape.label(),
            gap_ratio: g,
            thickness: Some(t),
            thickness_ratio: Some(1.0 + 2.0 * g * h / t),
        });
    }
}

/// The gaps around the bodies of any 2D case (a still tank, a towing tank) on one snapshot:
/// the same gap ratio G and t_eff / t as [`measure_tank`] gives for bodies, for a particle
/// set in flow. Buffer particles are not fluid here.
///
/// # Errors
/// A case that is not 2D, a body shape that cannot be built, or a particle set that the cell
/// list refuses.
pub fn measure_bodies(case: &Case, particles: &ParticleSet<2>) -> Result<BodyGaps, CaseError> {
    if case.dimension != 2 {
        return Err(CaseError::invalid("dimension", case.dimension, "2 (the artefact measures are 2D)"));
    }
    let bodies = body_shapes(case)?;
    let c = cells(particles, case.kernel.support() * case.h())?;
    let mut out = BodyGaps { bins: Vec::new(), surfaces: Vec::new() };
    body_gaps(&bodies, particles, &c, case.dp, case.h(), &mut out.bins, &mut out.surfaces);
    Ok(out)
}

/// The gaps around the bodies of one snapshot, or their average over several.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyGaps {
    /// Per-bin gaps, body by body.
    pub bins: Vec<BinGap>,
    /// One entry per body: G over all its samples, t and t_eff / t.
    pub surfaces: Vec<SurfaceGap>,
}

/// Mean of `f` over the measures, skipping NaN; NaN when none is finite.
fn mean_of<T>(measures: &[T], f: impl Fn(&T) -> Real) -> Real {
    let v: Vec<Real> = measures.iter().map(f).filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        Real::NAN
    } else {
        v.iter().sum::<Real>() / v.len() as Real
    }
}

/// Averages gaps bin by bin and surface by surface into `bins` and `surfaces` (the first
/// measure's entries), from measures that list the same bins and surfaces.
fn average_gaps<T>(
    measures: &[T],
    parts: impl Fn(&T) -> (&[BinGap], &[SurfaceGap]),
    bins: &mut [BinGap],
    surfaces: &mut [SurfaceGap],
) {
    for (b, bin) in bins.iter_mut().enumerate() {
        bin.gap_ratio = mean_of(measures, |m| parts(m).0[b].gap_ratio);
        bin.mean_distance = mean_of(measures, |m| parts(m).0[b].mean_distance);
    }
    for (s, surf) in surfaces.iter_mut().enumerate() {
        surf.gap_ratio = mean_of(measures, |m| parts(m).1[s].gap_ratio);
        surf.thickness_ratio =
            surf.thickness.map(|_| mean_of(measures, |m| parts(m).1[s].thickness_ratio.unwrap_or(Real::NAN)));
    }
}

impl BodyGaps {
    /// The average of several snapshots of the same case (NaN entries skipped); None for none.
    pub fn average(measures: &[BodyGaps]) -> Option<BodyGaps> {
        let mut out = measures.first()?.clone();
        average_gaps(measures, |m| (&m.bins, &m.surfaces), &mut out.bins, &mut out.surfaces);
        Some(out)
    }
}

fn gap(a: &Acc, dp: Real, h: Real) -> Real {
    if a.n == 0 {
        Real::NAN
    } else {
        (a.sum / a.n as Real - 0.5 * dp) / h
    }
}

fn bin_gap(surface: String, bin: String, a: &Acc, dp: Real, h: Real) -> BinGap {
    let mean = if a.n == 0 { Real::NAN } else { a.sum / a.n as Real };
    BinGap { surface, bin, mean_distance: mean, gap_ratio: gap(a, dp, h), samples: a.n }
}

/// Pressure probes every dp on the floor and on the side walls up to 2h below the still
/// level: (interpolated pressure, hydrostatic pressure, rho0 g H), Pa.
fn pressure_probes(
    case: &Case,
    p: &ParticleSet<2>,
    geo: &TankGeometry,
    c: &CellList<2>,
) -> (Vec<Option<Real>>, Vec<Real>, Real) {
    let (dp, h) = (case.dp, case.h());
    let g = case.gravity_magnitude();
    let scale = case.rho0 * g * (geo.level - geo.floor);
    let view = FluidView {
        position: p.positions(),
        mass: p.masses(),
        density: p.densities(),
        smoothing_length: p.smoothing_lengths(),
        kind: p.kinds(),
        include_buffers: false,
    };
    let pre = p.pressures();
    let (mut values, mut exact) = (Vec::new(), Vec::new());
    for seg in geo.segments.iter().filter(|s| s.name != "lid") {
        for (_, s) in seg.samples(seg.usable_length(geo, h), dp) {
            values.push(match case.kernel {
                KernelName::CubicSpline => probe(&CubicSpline, c, &view, &s, h, pre),
                KernelName::WendlandC2 => probe(&WendlandC2, c, &view, &s, h, pre),
                KernelName::QuinticSpline => probe(&QuinticSpline, c, &view, &s, h, pre),
            });
            exact.push(case.rho0 * g * (geo.level - s[1]));
        }
    }
    (values, exact, scale)
}

/// RMS of (value - exact) over the probes that have a value, over `scale`; and their count.
fn rms_error(values: &[Option<Real>], exact: &[Real], scale: Real) -> (Real, usize) {
    let (mut sum, mut n) = (0.0, 0);
    for (v, e) in values.iter().zip(exact) {
        if let Some(v) = v {
            sum += (v - e) * (v - e);
            n += 1;
        }
    }
    if n == 0 {
        (Real::NAN, 0)
    } else {
        ((sum / n as Real).sqrt() / scale, n)
    }
}

fn probe<K: Kernel<2>>(
    k: &K,
    c: &CellList<2>,
    view: &FluidView<'_, 2>,
    s: &Vector<2>,
    h: Real,
    pre: &[Real],
) -> Option<Real> {
    let r = interpolate(k, c, view, s, h, |j| [pre[j]]);
    (r.order != sph_boundary::interpolation::Order::Empty).then_some(r.value[0])
}

/// Averages several snapshot measures: bin and surface gaps are averaged over the snapshots
/// (NaN entries skipped); the probe pressures are averaged first and e_p is the error of the
/// mean pressure, so that the acoustic ringing of a WCSPH tank (which averages out) does not
/// count as a wall error.
pub fn average(measures: &[TankMeasure]) -> Option<TankMeasure> {
    let mut out = measures.first()?.clone();
    average_gaps(measures, |m| (&m.bins, &m.surfaces), &mut out.bins, &mut out.surfaces);
    for (k, v) in out.probe_pressure.iter_mut().enumerate() {
        let vals: Vec<Real> =
            measures.iter().filter_map(|m| m.probe_pressure.get(k).copied().flatten()).collect();
        *v = (vals.len() == measures.len()).then(|| vals.iter().sum::<Real>() / vals.len() as Real);
    }
    (out.pressure_error, out.probes) = rms_error(&out.probe_pressure, &out.probe_exact, out.pressure_scale);
    Some(out)
}

/// Start-up plane Poiseuille flow between plates at y = 0 and y = L driven by the body force
/// F from rest (Morris, Fox & Zhu 1997, eq. 21): u(y, t) = F/(2 nu) y (L - y) - sum_n
/// 4 F L^2 / (nu pi^3 (2n+1)^3) sin((2n+1) pi y / L) exp(-(2n+1)^2 pi^2 nu t / L^2), m/s.
pub fn poiseuille_velocity(y: Real, t: Real, width: Real, nu: Real, force: Real) -> Real {
    let pi = std::f64::consts::PI;
    let mut u = force / (2.0 * nu) * y * (width - y);
    for n in 0..400 {
        let k = (2 * n + 1) as Real;
        let term = 4.0 * force * width * width / (nu * pi.powi(3) * k.powi(3))
            * (k * pi * y / width).sin()
            * (-(k * k) * pi * pi * nu * t / (width * width)).exp();
        u -= term;
        if term.abs() < 1e-16 * u.abs().max(1e-300) && n > 3 {
            break;
        }
    }
    u
}

/// Relative L2 error of the velocity profile of a periodic channel (walls at the tank's floor
/// and lid, flow along x) against [`poiseuille_velocity`] at the solver's time: fluid
/// particles are binned in rows of height dp, and the mean u_x of each row is compared with
/// the exact value at the row's mean height.
pub fn poiseuille_error(case: &Case, particles: &ParticleSet<2>, time: Real, nu: Real) -> Real {
    let g = &case.geometry;
    let (y0, y1) = (g.tank_min[1], g.tank_max[1]);
    let width = y1 - y0;
    let force = case.gravity[0];
    let rows = (width / case.dp).round().max(1.0) as usize;
    let mut sums = vec![(0.0, 0.0, 0usize); rows];
    for i in 0..particles.len() {
        if particles.kinds()[i] != ParticleKind::Fluid {
            continue;
        }
        let y = particles.positions()[i][1] - y0;
        let r = ((y / width * rows as Real).floor().max(0.0) as usize).min(rows - 1);
        sums[r].0 += y;
        sums[r].1 += particles.velocities()[i][0];
        sums[r].2 += 1;
    }
    let (mut num, mut den) = (0.0, 0.0);
    for (y, u, n) in sums {
        if n == 0 {
            continue;
        }
        let (y, u) = (y / n as Real, u / n as Real);
        let exact = poiseuille_velocity(y, time, width, nu, force);
        num += (u - exact) * (u - exact);
        den += exact * exact;
    }
    (num / den).sqrt()
}

/// The case with another wall model (and the wall-slip field left to the model's default).
pub fn with_boundary(case: &Case, model: BoundaryName) -> Case {
    let mut c = case.clone();
    c.boundary = model;
    c.wall_slip = None;
    c
}

/// Steps `solver` until its time reaches `t` (s).
pub fn advance(solver: &mut Solver<2>, t: Real) -> Result<(), CaseError> {
    while solver.time() < t {
        solver.step()?;
    }
    Ok(())
}

/// Runs the still tank with one wall model and averages the tank measures over the snapshots
/// taken every `case.diagnostics_interval` in the last quarter of `case.end_time`.
pub fn run_tank(case: &Case) -> Result<TankMeasure, CaseError> {
    let (mut solver, _) = build::solver::<2>(case)?;
    let start = 0.75 * case.end_time;
    let mut t = start;
    let mut measures = Vec::new();
    while t <= case.end_time + 1e-12 {
        advance(&mut solver, t)?;
        measures.push(measure_tank(case, solver.particles())?);
        t += case.diagnostics_interval;
    }
    average(&measures).ok_or_else(|| CaseError::invalid("end_time", case.end_time, "a positive run time"))
}

/// Times (s) at which the Poiseuille error is reported.
pub const POISEUILLE_TIMES: [Real; 3] = [0.1, 0.5, 1.0];

/// Runs the Poiseuille channel with one wall model and returns the relative L2 velocity error
/// at each of [`POISEUILLE_TIMES`] (measured at the first step at or after each time, against
/// the exact solution at the solver's time).
pub fn run_channel(case: &Case) -> Result<[Real; 3], CaseError> {
    let nu = match case.viscosity {
        crate::case::ViscosityConfig::Morris { nu } | crate::case::ViscosityConfig::LoShao { nu } => nu,
        crate::case::ViscosityConfig::Artificial { .. } => {
            return Err(CaseError::invalid("viscosity", "Artificial", "Morris or LoShao for the channel"))
        }
    };
    if case.dimension != 2 || !case.is_periodic(0) || !case.geometry.closed_top {
        return Err(CaseError::invalid(
            "geometry",
            "the channel case",
            "a 2D channel periodic in x with floor and lid (closed_top: true)",
        ));
    }
    let (mut solver, _) = build::solver::<2>(case)?;
    let mut out = [Real::NAN; 3];
    for (k, &t) in POISEUILLE_TIMES.iter().enumerate() {
        advance(&mut solver, t)?;
        out[k] = poiseuille_error(case, solver.particles(), solver.time(), nu);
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
        if let Ok(shape) = body_shape(body) {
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

/// Writes artefact.md, artefact.csv, artefact_bins.csv and artefact.png to `out_dir`.
/// `command` is the command line that made them, quoted in the markdown.
pub fn write_report(
    results: &[ModelResult],
    cases: &ArtefactCases,
    out_dir: &std::path::Path,
    command: &str,
) -> Result<(), CaseError> {
    use std::fmt::Write as _;
    std::fs::create_dir_all(out_dir).map_err(|e| CaseError::output(out_dir, e))?;
    let surfaces = surface_names(cases);
    let mut head = vec!["model".to_string()];
    for (name, body) in &surfaces {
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
    let (t, b, c) = (&cases.tank, &cases.bodies, &cases.channel);
    let mut md = String::new();
    let _ = writeln!(md, "Made by `{command}`.\n");
    let _ = writeln!(
        md,
        "Still tank `{}`: dp = {} m, h = {} m. Bodies tank `{}`: dp = {} m, h = {} m. \
         Channel `{}`: dp = {} m, h = {} m.\n",
        t.name,
        t.dp,
        t.h(),
        b.name,
        b.dp,
        b.h(),
        c.name,
        c.dp,
        c.h()
    );
    let _ = writeln!(md, "| {} |", head.join(" | "));
    let _ = writeln!(md, "|{}|", vec!["---"; head.len()].join("|"));
    for row in &rows {
        let _ = writeln!(md, "| {} |", row.join(" | "));
    }
    for r in results {
        for (what, res) in [("still tank", r.tank.as_ref().err()), ("bodies tank", r.bodies.as_ref().err())] {
            if let Some(e) = res {
                let _ = writeln!(md, "\n{} {what} failed: {e}", r.model.as_str());
            }
        }
        if let Err(e) = &r.channel {
            let _ = writeln!(md, "\n{} channel failed: {e}", r.model.as_str());
        }
    }
    let bins: Vec<Vec<BinGap>> = results.iter().map(model_bins).collect();
    let names: Vec<(String, String)> = bins
        .iter()
        .max_by_key(|b| b.len())
        .map(|b| b.iter().map(|x| (x.surface.clone(), x.bin.clone())).collect())
        .unwrap_or_default();
    let models: Vec<&str> = results.iter().map(|r| r.model.as_str()).collect();
    let _ = writeln!(md, "\nGap ratio G per bin:\n");
    let _ = writeln!(md, "| surface | bin | {} |", models.join(" | "));
    let _ = writeln!(md, "|---|---|{}|", vec!["---"; models.len()].join("|"));
    for (surface, bin) in &names {
        let cells: Vec<String> = bins
            .iter()
            .map(|bs| {
                bs.iter()
                    .find(|x| &x.surface == surface && &x.bin == bin)
                    .map_or("-".into(), |x| fmt(x.gap_ratio, 3))
            })
            .collect();
        let _ = writeln!(md, "| {surface} | {bin} | {} |", cells.join(" | "));
    }
    let mut csv_bins = format!(
        "# gap ratio per bin, made by: {command}\nmodel,surface,bin,mean_distance_m,gap_ratio,samples\n"
    );
    for (r, bs) in results.iter().zip(&bins) {
        for x in bs {
            let _ = writeln!(
                csv_bins,
                "{},{},{},{:.6e},{:.6},{}",
                r.model.as_str(),
                x.surface.replace(',', ";"),
                x.bin,
                x.mean_distance,
                x.gap_ratio,
                x.samples
            );
        }
    }
    let mut csv = format!("# boundary-layer artefact, made by: {command}\n");
    let _ = writeln!(csv, "{}", head.iter().map(|h| h.replace(',', ";")).collect::<Vec<_>>().join(","));
    for row in &rows {
        let _ = writeln!(csv, "{}", row.join(","));
    }
    let write = |name: &str, text: &str| {
        let path = out_dir.join(name);
        std::fs::write(&path, text).map_err(|e| CaseError::output(&path, e))
    };
    write("artefact.md", &md)?;
    write("artefact.csv", &csv)?;
    write("artefact_bins.csv", &csv_bins)?;
    let mut gap_panel = crate::output::BarPanel {
        title: "gap ratio G = (<d1> - dp/2)/h".into(),
        y_label: "G".into(),
        groups: surfaces.iter().map(|s| s.0.clone()).collect(),
        series: Vec::new(),
        y_max: None,
    };
    let mut err_panel = crate::output::BarPanel {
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
    let png = out_dir.join("artefact.png");
    crate::output::bar_chart(&png, &[gap_panel, err_panel]).map_err(|e| CaseError::output(&png, e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_tends_to_the_parabola_and_starts_at_rest() {
        let (l, nu, f) = (1e-3, 1e-6, 1e-4);
        let steady = poiseuille_velocity(0.5 * l, 100.0, l, nu, f);
        assert!((steady - 1.25e-5).abs() < 1e-15);
        // At t = 0 the series converges as 1/n^2: 400 terms leave about 1e-6 of u_max.
        assert!(poiseuille_velocity(0.3 * l, 0.0, l, nu, f).abs() < 1e-5 * 1.25e-5);
    }
}
