//! The boundary-layer artefact, measured on a particle set: how much a wall model thickens
//! walls and bodies, and how well the fluid next to a wall keeps its hydrostatic pressure.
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
//!
//! The Poiseuille velocity error of a channel is in [`crate::poiseuille`]. Everything here is
//! 2D; the gaps around 3D bodies are in [`crate::gaps3d`].

use crate::AnalysisError;
use sph_boundary::interpolation::{interpolate, FluidView, Order};
use sph_core::{ParticleKind, ParticleSet, Real, Vector};
use sph_geometry::Shape2;
use sph_kernels::Kernel;
use sph_neighbours::{CellList, NeighbourSearch};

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

/// A rectangular tank in 2D as the measures see it: its inner corners, which walls it has,
/// the still level and the bodies in it.
#[derive(Debug)]
pub struct TankGeometry {
    segments: Vec<Segment>,
    bodies: Vec<GapBody>,
    /// Still-water level, m.
    level: Real,
    floor: Real,
}

impl TankGeometry {
    /// The tank with inner corners `min`, `max` (m), the still level `level` (m), side walls
    /// unless the x axis is periodic (`side_walls`), a lid if `lid`, and `bodies` in it.
    pub fn new(
        min: [Real; 2],
        max: [Real; 2],
        level: Real,
        side_walls: bool,
        lid: bool,
        bodies: Vec<GapBody>,
    ) -> Self {
        let (x0, y0, x1, y1) = (min[0], min[1], max[0], max[1]);
        let segment = |name, a: [Real; 2], b: [Real; 2], n: [Real; 2], bins| Segment {
            name,
            a: Vector::<2>::new(a[0], a[1]),
            b: Vector::<2>::new(b[0], b[1]),
            normal: Vector::<2>::new(n[0], n[1]),
            bins,
        };
        let mut segments = vec![segment("floor", [x0, y0], [x1, y0], [0.0, 1.0], 4)];
        if side_walls {
            let top = level.min(y1);
            segments.push(segment("left wall", [x0, y0], [x0, top], [1.0, 0.0], 2));
            segments.push(segment("right wall", [x1, y0], [x1, top], [-1.0, 0.0], 2));
        }
        if lid {
            segments.push(segment("lid", [x0, y1], [x1, y1], [0.0, -1.0], 4));
        }
        Self { segments, bodies, level, floor: y0 }
    }
}

/// A body as the gap measures see it: its outline, and the particle spacing beside it as a
/// fraction of the case's dp (1 at uniform resolution; 1/2 where a refined band of one level
/// of the square pattern holds the body and its walls). Its gaps are measured against that
/// spacing and the h that goes with it: G = (<d1> - s/2) / h_s.
#[derive(Debug)]
pub struct GapBody {
    /// The outline.
    pub shape: Box<dyn Shape2>,
    /// Spacing beside the body over dp (in (0, 1]).
    pub scale: Real,
}

/// The resolution and fluid of a snapshot, as the measures need them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resolution {
    /// Particle spacing dp, m.
    pub dp: Real,
    /// Smoothing length h, m.
    pub h: Real,
    /// Kernel support radius as a multiple of h.
    pub support: Real,
}

/// The still fluid of a tank: rest density and |g|, for the hydrostatic wall pressure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StillFluid {
    /// Rest density rho0, kg/m^3.
    pub rho0: Real,
    /// |g|, m/s^2.
    pub gravity: Real,
}

/// Cell list over the particles of `p` with the given radius.
pub(crate) fn cells<const D: usize>(p: &ParticleSet<D>, radius: Real) -> Result<CellList<D>, AnalysisError> {
    let mut c = CellList::<D>::new();
    c.update(p.positions(), radius)?;
    Ok(c)
}

/// Distance to the centre of the fluid particle nearest to `s` (within the search radius).
pub(crate) fn nearest_fluid<const D: usize>(
    c: &CellList<D>,
    p: &ParticleSet<D>,
    s: &Vector<D>,
) -> Option<usize> {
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

/// Measures gaps and the hydrostatic wall pressure on one snapshot of a still tank, the
/// pressure interpolated with `kernel`.
///
/// # Errors
/// A particle set that the cell list refuses (non-finite positions).
pub fn measure_tank<K: Kernel<2>>(
    kernel: &K,
    geo: &TankGeometry,
    res: Resolution,
    fluid: StillFluid,
    particles: &ParticleSet<2>,
) -> Result<TankMeasure, AnalysisError> {
    let (dp, h) = (res.dp, res.h);
    let c = cells(particles, res.support * h)?;
    let pos = particles.positions();
    let mut bins = Vec::new();
    let mut surfaces = Vec::new();
    // Tank walls: samples every dp/2; the side walls stop 2h below the still level.
    let mut walls_all = Acc::default();
    for seg in &geo.segments {
        let usable = seg.usable_length(geo, h);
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
    let (probe_pressure, probe_exact, pressure_scale) =
        pressure_probes(kernel, geo, res, fluid, particles, &c);
    let (pressure_error, probes) = rms_error(&probe_pressure, &probe_exact, pressure_scale);
    Ok(TankMeasure { bins, surfaces, pressure_error, probes, probe_pressure, probe_exact, pressure_scale })
}

/// Appends the per-bin and whole-surface gaps of each body to `bins` and `surfaces`, each at
/// its own spacing (dp and h times its scale).
fn body_gaps(
    bodies: &[GapBody],
    particles: &ParticleSet<2>,
    c: &CellList<2>,
    dp: Real,
    h: Real,
    bins: &mut Vec<BinGap>,
    surfaces: &mut Vec<SurfaceGap>,
) {
    let pos = particles.positions();
    for body in bodies {
        let (shape, dp, h) = (&body.shape, dp * body.scale, h * body.scale);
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
/// A particle set that the cell list refuses.
pub fn measure_bodies(
    bodies: &[GapBody],
    res: Resolution,
    particles: &ParticleSet<2>,
) -> Result<BodyGaps, AnalysisError> {
    let c = cells(particles, res.support * res.h)?;
    let mut out = BodyGaps { bins: Vec::new(), surfaces: Vec::new() };
    body_gaps(bodies, particles, &c, res.dp, res.h, &mut out.bins, &mut out.surfaces);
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
fn pressure_probes<K: Kernel<2>>(
    kernel: &K,
    geo: &TankGeometry,
    res: Resolution,
    fluid: StillFluid,
    p: &ParticleSet<2>,
    c: &CellList<2>,
) -> (Vec<Option<Real>>, Vec<Real>, Real) {
    let (dp, h) = (res.dp, res.h);
    let scale = fluid.rho0 * fluid.gravity * (geo.level - geo.floor);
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
            values.push(probe(kernel, c, &view, &s, h, pre));
            exact.push(fluid.rho0 * fluid.gravity * (geo.level - s[1]));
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
    (r.order != Order::Empty).then_some(r.value[0])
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
