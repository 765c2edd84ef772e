//! Measures of the numerical towing tank (open boundaries), shared by the validation tests
//! and docs/validation.md: the free-surface current, the closed channel and the drag of a
//! cylinder.
//!
//! Each function builds the solver of a case, steps it, samples every
//! `case.diagnostics_interval` and returns what the checks need. The flow-through time is the
//! distance between the inlet and outlet planes over the inlet's speed along its normal.

use crate::artefact::{self, advance};
use crate::build;
use crate::case::{BufferVelocityConfig, Case, OpenBoundaryConfig, OpenKind};
use crate::run::gauge_level;
use crate::CaseError;
use sph_analysis::gaps::BodyGaps;
use sph_analysis::loads::coefficient_scale;
use sph_analysis::summary::summary;
use sph_analysis::towing::{
    channel_report, channel_sample, ChannelReport, CurrentMeasure, CurrentReport, CurrentSetup, DragReport,
    UpstreamProbe,
};
use sph_core::{ParticleSet, Real};

fn missing() -> CaseError {
    CaseError::invalid("geometry.open_boundaries", "-", "an inlet and an outlet")
}

/// The inlet and the outlet of a towing-tank case.
fn zones(case: &Case) -> Result<(&OpenBoundaryConfig, &OpenBoundaryConfig), CaseError> {
    let zones = &case.geometry.open_boundaries;
    let inlet = zones.iter().find(|z| z.kind == OpenKind::Inlet).ok_or_else(missing)?;
    let outlet = zones.iter().find(|z| z.kind == OpenKind::Outlet).ok_or_else(missing)?;
    Ok((inlet, outlet))
}

/// The inlet speed along its normal and the flow-through time between the planes, s.
pub fn flow_through(case: &Case) -> Result<(Real, Real), CaseError> {
    let (inlet, outlet) = zones(case)?;
    let a = Case::open_axis(inlet);
    let speed = match &inlet.velocity {
        BufferVelocityConfig::Uniform(v) => v[a] * inlet.normal[a],
        BufferVelocityConfig::Profile(p) => p.iter().map(|x| x.1).sum::<Real>() / p.len() as Real,
        BufferVelocityConfig::Extrapolated => return Err(missing()),
    };
    let length = (outlet.point[a] - inlet.point[a]).abs();
    Ok((speed, length / speed))
}

/// Runs a free-surface current case (inlet, outlet, gauges along the tank) to its end time and
/// measures it over the last flow-through time. `case.gauges` are the depth stations.
pub fn run_current(case: &Case) -> Result<CurrentReport, CaseError> {
    match case.dimension {
        2 => current_in::<2>(case),
        3 => current_in::<3>(case),
        d => Err(CaseError::invalid("dimension", d, "2 or 3")),
    }
}

fn current_in<const D: usize>(case: &Case) -> Result<CurrentReport, CaseError> {
    let (speed, flow_through) = flow_through(case)?;
    let (inlet, outlet) = zones(case)?;
    let floor = case.geometry.tank_min[D - 1];
    let (mut solver, _) = build::solver::<D>(case)?;
    let setup = CurrentSetup {
        speed,
        depth: inlet.level - floor,
        flow_through,
        end_time: case.end_time,
        floor,
        stations: case.gauges.iter().map(|g| g.position[0]).collect(),
        probe_x: 0.5 * (inlet.point[0] + outlet.point[0]),
        dp: case.dp,
    };
    let mut measure = CurrentMeasure::new(setup, &solver.own_particles());
    let mut t = case.diagnostics_interval;
    while t <= case.end_time + 1e-12 {
        advance(&mut solver, t)?;
        let levels: Vec<Real> =
            case.gauges.iter().map(|g| gauge_level(case, &solver.own_particles(), g)).collect();
        measure.sample(&solver.own_particles(), solver.time(), solver.exchanged(), &levels);
        t += case.diagnostics_interval;
    }
    measure
        .report(&solver.own_particles(), solver.time(), solver.exchanged(), solver.steps())
        .ok_or_else(|| CaseError::invalid("end_time", case.end_time, "longer than one flow-through time"))
}

/// Runs a closed channel (no free surface) to its end time and measures the drift of the mean
/// fluid pressure.
pub fn run_closed_channel(case: &Case) -> Result<ChannelReport, CaseError> {
    let (speed, _) = flow_through(case)?;
    let (mut solver, _) = build::solver::<2>(case)?;
    let mass_start = summary(&solver.own_particles()).mass;
    let mut pressure = vec![channel_sample(&solver.own_particles(), 0.0)];
    let mut t = case.diagnostics_interval;
    while t <= case.end_time + 1e-12 {
        advance(&mut solver, t)?;
        pressure.push(channel_sample(&solver.own_particles(), solver.time()));
        t += case.diagnostics_interval;
    }
    Ok(channel_report(speed, case.rho0, pressure, (mass_start, summary(&solver.own_particles()).mass)))
}

/// Runs a case with one body and `force_coefficients`, and averages the drag and lift
/// coefficients over the last `average_over` seconds. In 2D the coefficients are per unit span
/// over the body's reference length; in 3D over its frontal area ([`BodyConfig::reference_area`]),
/// with the lift the force along y.
///
/// [`BodyConfig::reference_area`]: crate::case::BodyConfig::reference_area
pub fn run_drag(case: &Case, average_over: Real) -> Result<DragReport, CaseError> {
    match case.dimension {
        2 => drag_in::<2, _>(case, average_over, |_| Ok(())).map(|r| r.0),
        3 => drag_in::<3, _>(case, average_over, |_| Ok(())).map(|r| r.0),
        d => Err(CaseError::invalid("dimension", d, "2 or 3")),
    }
}

/// [`run_drag`], and the gap ratio around the bodies on the last state of the run: the
/// boundary-layer artefact in flow ([`artefact::measure_bodies`] in 2D,
/// [`artefact::measure_bodies_3d`] in 3D).
pub fn run_drag_and_gaps(case: &Case, average_over: Real) -> Result<(DragReport, BodyGaps), CaseError> {
    match case.dimension {
        2 => drag_in::<2, _>(case, average_over, |p| artefact::measure_bodies(case, p)),
        3 => drag_in::<3, _>(case, average_over, |p| artefact::measure_bodies_3d(case, p)),
        d => Err(CaseError::invalid("dimension", d, "2 or 3")),
    }
}

/// How a body's loads become coefficients: the scale 2 / (rho0 U^2 A) (A the reference length
/// in 2D, the frontal area in 3D), the blockage (A over the channel's width or
/// cross-section), and the reference length of the Reynolds number.
struct DragScale {
    scale: Real,
    blockage: Real,
    length: Real,
}

fn drag_scale<const D: usize>(case: &Case, speed: Real) -> Result<DragScale, CaseError> {
    let body = case
        .geometry
        .bodies
        .first()
        .ok_or_else(|| CaseError::invalid("geometry.bodies", "[]", "one body"))?;
    let g = &case.geometry;
    let width = |k: usize| g.tank_max[k] - g.tank_min[k];
    let length = body.reference_length();
    if D == 2 {
        let scale = coefficient_scale(case.rho0, speed, length);
        return Ok(DragScale { scale, blockage: length / width(1), length });
    }
    let area = body.reference_area(g.tank_min[1], case.dp).ok_or_else(|| {
        CaseError::invalid("geometry.bodies[0]", body.kind_name(), "a 3D body with a frontal area")
    })?;
    let scale = 2.0 / (case.rho0 * speed * speed * area);
    Ok(DragScale { scale, blockage: area / (width(1) * width(2)), length })
}

/// The drag run of [`run_drag`]; `at_end` measures what else is wanted of the last state.
fn drag_in<const D: usize, T>(
    case: &Case,
    average_over: Real,
    at_end: impl FnOnce(&ParticleSet<D>) -> Result<T, CaseError>,
) -> Result<(DragReport, T), CaseError> {
    let speed = case
        .force_coefficients
        .ok_or_else(|| CaseError::invalid("force_coefficients", "None", "a reference speed"))?
        .speed;
    let DragScale { scale, blockage, length } = drag_scale::<D>(case, speed)?;
    let body = &case.geometry.bodies[0];
    let (inlet, _) = zones(case)?;
    let (mut solver, info) = build::solver::<D>(case)?;
    let mut upstream = UpstreamProbe::new(body.reference_point()[0], inlet.point[0], length, case.dp);
    let mut series = Vec::new();
    let (mut sum, mut span) = ([0.0; 2], 0.0);
    let (mut mean, mut mean_span) = ([0.0; 2], 0.0);
    let mut t = case.diagnostics_interval;
    while t <= case.end_time + 1e-12 {
        while solver.time() < t {
            solver.step()?;
            let loads = solver.model().body_loads().ok_or_else(|| {
                CaseError::invalid("boundary", case.boundary.as_str(), "a wall model that gives body loads")
            })?;
            let dt = solver.last_dt();
            sum[0] += loads[0].force[0] * dt;
            sum[1] += loads[0].force[1] * dt;
            span += dt;
            if solver.time() > case.end_time - average_over {
                mean[0] += loads[0].force[0] * dt;
                mean[1] += loads[0].force[1] * dt;
                mean_span += dt;
            }
        }
        if span > 0.0 {
            series.push((solver.time(), sum[0] / span * scale));
        }
        if solver.time() > case.end_time - average_over {
            upstream.sample(&solver.own_particles());
        }
        (sum, span) = ([0.0; 2], 0.0);
        t += case.diagnostics_interval;
    }
    if mean_span <= 0.0 {
        return Err(CaseError::invalid("average_over", average_over, "a positive time within the run (s)"));
    }
    let upstream_speed = upstream.mean();
    let measured = at_end(&solver.own_particles())?;
    let report = DragReport {
        series,
        cd: mean[0] / mean_span * scale,
        cl: mean[1] / mean_span * scale,
        blockage,
        upstream_speed,
        reynolds: upstream_speed * length / info.nu_equivalent,
    };
    Ok((report, measured))
}
