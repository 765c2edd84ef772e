//! Open boundaries: inlet and outlet buffer zones of a numerical towing tank, in the body's
//! frame (Rogers, Dalrymple, Gómez-Gesteira & Knio; Federico et al. 2012; the buffer layout of
//! Tafuni et al. 2018 as in DualSPHysics).
//!
//! A zone is the slab of thickness `layers * dp` behind a plane, given by a point on the
//! plane and the unit normal that points into the fluid domain. Everything behind the plane
//! belongs to the zone: particles there have kind [`ParticleKind::Buffer`]; they are
//! neighbours in the fluid's sums (continuity, momentum, viscosity, XSPH and density
//! diffusion), but the integrators leave them alone: the zone moves them with the velocity it
//! gives them and sets their density and pressure. A particle behind the outer face of the
//! slab is removed.
//!
//! - [`BufferInlet`]: prescribed velocity (uniform or a profile, optionally ramped up) and
//!   hydrostatic density under a prescribed level. A buffer particle that crosses the plane
//!   becomes fluid, and a new buffer particle is created one spacing behind the last one, so
//!   the slab stays full; fluid that flows back across the plane is removed.
//! - [`BufferOutlet`]: hydrostatic density under a prescribed level; velocity prescribed, or
//!   extrapolated from the fluid at the mirror image of each buffer particle across the
//!   plane. A fluid particle that crosses the plane becomes buffer; a buffer particle that
//!   comes back across it becomes fluid again.
//!
//! The solver's step owns the zones of a run as an [`OpenBoundaries`] object ([`Zones`] holds
//! them with their kernel): it calls [`OpenBoundary::prepare`] before each force evaluation,
//! before the wall model, and [`OpenBoundary::exchange`] once after each time step; the counts and masses that
//! cross are returned in an [`Exchange`], so the driver can keep the books. New particles get
//! new ids from the particle set, which never reuses one.

mod inlet;
mod outlet;

pub use inlet::BufferInlet;
pub use outlet::{BufferOutlet, OutletVelocity};

use crate::{BoundaryContext, BoundaryError};
use sph_core::{EquationOfState, ParticleKind, ParticleSet, Real, State, Vector};
use sph_kernels::Kernel;
use sph_neighbours::CellList;

/// Particles and mass that crossed the open boundaries during one step (or, summed, a run).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Exchange {
    /// Particles created (new buffer particles).
    pub created: u64,
    /// Particles removed (buffer particles behind the outer face, fluid flowing back into an
    /// inlet).
    pub removed: u64,
    /// Mass that entered the fluid domain (buffer turned fluid), kg (2D: kg/m).
    pub mass_in: Real,
    /// Mass that left the fluid domain (fluid turned buffer or removed), kg (2D: kg/m).
    pub mass_out: Real,
}

impl Exchange {
    /// Writes the books under `prefix` (a checkpoint).
    pub fn save_state(&self, prefix: &str, s: &mut State) {
        s.put_counts(format!("{prefix}.counts"), &[self.created, self.removed]);
        s.put_reals(format!("{prefix}.mass"), &[self.mass_in, self.mass_out]);
    }

    /// Reads back what [`Exchange::save_state`] wrote.
    pub fn restore_state(prefix: &str, s: &State) -> sph_core::Result<Self> {
        let c = s.counts_n(&format!("{prefix}.counts"), 2)?;
        let m = s.reals_n(&format!("{prefix}.mass"), 2)?;
        Ok(Self { created: c[0], removed: c[1], mass_in: m[0], mass_out: m[1] })
    }
}

impl std::ops::AddAssign for Exchange {
    fn add_assign(&mut self, o: Self) {
        self.created += o.created;
        self.removed += o.removed;
        self.mass_in += o.mass_in;
        self.mass_out += o.mass_out;
    }
}

/// An open boundary: a buffer zone that lets fluid in or out of the domain.
pub trait OpenBoundary<const D: usize, K: Kernel<D>>: Send + Sync + std::fmt::Debug {
    /// Name as used in the log ("inlet", "outlet").
    fn name(&self) -> &'static str;

    /// Called once before the run: fills the zone with buffer particles on the lattice.
    fn initialise(
        &mut self,
        particles: &mut ParticleSet<D>,
        eos: &dyn EquationOfState,
    ) -> Result<(), BoundaryError>;

    /// Called before each force evaluation, before the wall model: sets velocity, density and
    /// pressure of the zone's buffer particles.
    fn prepare(&mut self, particles: &mut ParticleSet<D>, ctx: &BoundaryContext<'_, D, K>);

    /// Called once after each time step `dt` that ended at `time`: moves the buffer
    /// particles, turns particles that crossed the plane from buffer to fluid or back, creates
    /// and removes particles. Returns what crossed.
    fn exchange(
        &mut self,
        particles: &mut ParticleSet<D>,
        eos: &dyn EquationOfState,
        time: Real,
        dt: Real,
    ) -> Exchange;

    /// Writes the zone's state beyond its particles (what its next exchange depends on)
    /// under `prefix`, for a checkpoint.
    fn save_state(&self, prefix: &str, s: &mut State);

    /// Reads back what [`OpenBoundary::save_state`] wrote, into a zone built from the same
    /// case.
    fn restore_state(&mut self, prefix: &str, s: &State) -> sph_core::Result<()>;
}

/// The open boundaries of a run as the solver's time step sees them, whatever the kernel:
/// set the buffer particles before each force evaluation, exchange particles after each step.
pub trait OpenBoundaries<const D: usize>: Send + Sync + std::fmt::Debug {
    /// Called once before the run: fills the zones with buffer particles.
    fn initialise(
        &mut self,
        particles: &mut ParticleSet<D>,
        eos: &dyn EquationOfState,
    ) -> Result<(), BoundaryError>;

    /// Called before each force evaluation, after the pressure of every particle has been set
    /// and before the wall model: sets velocity, density and pressure of the buffer particles.
    /// `cells` is the cell list of the last neighbour-list build (see [`BoundaryContext`]).
    fn prepare(
        &mut self,
        particles: &mut ParticleSet<D>,
        cells: &CellList<D>,
        eos: &dyn EquationOfState,
        gravity: Vector<D>,
        time: Real,
    );

    /// Called once after each time step `dt` that ended at `time`; returns what crossed.
    fn exchange(
        &mut self,
        particles: &mut ParticleSet<D>,
        eos: &dyn EquationOfState,
        time: Real,
        dt: Real,
    ) -> Exchange;

    /// Writes the zones' state under `prefix`, for a checkpoint.
    fn save_state(&self, prefix: &str, s: &mut State);

    /// Reads back what [`OpenBoundaries::save_state`] wrote.
    fn restore_state(&mut self, prefix: &str, s: &State) -> sph_core::Result<()>;
}

/// A run without open boundaries.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct NoOpenBoundaries;

impl<const D: usize> OpenBoundaries<D> for NoOpenBoundaries {
    fn initialise(&mut self, _: &mut ParticleSet<D>, _: &dyn EquationOfState) -> Result<(), BoundaryError> {
        Ok(())
    }

    fn prepare(
        &mut self,
        _: &mut ParticleSet<D>,
        _: &CellList<D>,
        _: &dyn EquationOfState,
        _: Vector<D>,
        _: Real,
    ) {
    }

    fn exchange(&mut self, _: &mut ParticleSet<D>, _: &dyn EquationOfState, _: Real, _: Real) -> Exchange {
        Exchange::default()
    }

    fn save_state(&self, _prefix: &str, _s: &mut State) {}

    fn restore_state(&mut self, _prefix: &str, _s: &State) -> sph_core::Result<()> {
        Ok(())
    }
}

/// The zones of a run with the kernel they interpolate with, in the order given (each zone
/// prepares and exchanges in turn).
#[derive(Debug)]
pub struct Zones<const D: usize, K: Kernel<D>> {
    kernel: K,
    zones: Vec<Box<dyn OpenBoundary<D, K>>>,
}

impl<const D: usize, K: Kernel<D>> Zones<D, K> {
    /// The zones `zones`, interpolating with `kernel`.
    pub fn new(kernel: K, zones: Vec<Box<dyn OpenBoundary<D, K>>>) -> Self {
        Self { kernel, zones }
    }
}

impl<const D: usize, K: Kernel<D>> OpenBoundaries<D> for Zones<D, K> {
    fn initialise(
        &mut self,
        particles: &mut ParticleSet<D>,
        eos: &dyn EquationOfState,
    ) -> Result<(), BoundaryError> {
        for zone in &mut self.zones {
            zone.initialise(particles, eos)?;
        }
        Ok(())
    }

    fn prepare(
        &mut self,
        particles: &mut ParticleSet<D>,
        cells: &CellList<D>,
        eos: &dyn EquationOfState,
        gravity: Vector<D>,
        time: Real,
    ) {
        let ctx = BoundaryContext { kernel: self.kernel, search: cells, eos, gravity, time };
        for zone in &mut self.zones {
            zone.prepare(particles, &ctx);
        }
    }

    fn exchange(
        &mut self,
        particles: &mut ParticleSet<D>,
        eos: &dyn EquationOfState,
        time: Real,
        dt: Real,
    ) -> Exchange {
        let mut total = Exchange::default();
        for zone in &mut self.zones {
            total += zone.exchange(particles, eos, time, dt);
        }
        total
    }

    fn save_state(&self, prefix: &str, s: &mut State) {
        let names: Vec<&str> = self.zones.iter().map(|z| z.name()).collect();
        s.put_text(format!("{prefix}.zones"), &names.join(","));
        for (k, zone) in self.zones.iter().enumerate() {
            zone.save_state(&format!("{prefix}.{k}"), s);
        }
    }

    fn restore_state(&mut self, prefix: &str, s: &State) -> sph_core::Result<()> {
        let names: Vec<&str> = self.zones.iter().map(|z| z.name()).collect();
        let key = format!("{prefix}.zones");
        let saved = s.text(&key)?;
        if saved != names.join(",") {
            return Err(sph_core::CoreError::State {
                key,
                problem: format!("names the zones `{saved}`, this run has `{}`", names.join(",")),
            });
        }
        for (k, zone) in self.zones.iter_mut().enumerate() {
            zone.restore_state(&format!("{prefix}.{k}"), s)?;
        }
        Ok(())
    }
}

/// The slab of a zone: a plane, its inward unit normal, and the lattice of the opening.
#[derive(Debug, Clone, PartialEq)]
pub struct Slab<const D: usize> {
    /// A point on the plane, m.
    pub point: Vector<D>,
    /// Unit normal pointing into the fluid domain.
    pub normal: Vector<D>,
    /// Layers of buffer particles; the slab is `layers * dp` thick.
    pub layers: usize,
    /// Particle spacing, m.
    pub dp: Real,
    /// Smoothing length of the buffer particles, m.
    pub h: Real,
    /// Lattice points of the opening, on the plane, m: one buffer particle per point and layer.
    pub opening: Vec<Vector<D>>,
}

impl<const D: usize> Slab<D> {
    /// Checks the slab: finite point, unit normal, at least two layers, a non-empty opening
    /// on the plane.
    pub fn validate(&self, model: &'static str) -> Result<(), BoundaryError> {
        let fail = |message: String| Err(BoundaryError::Setup { model, message });
        if !self.point.iter().all(|x| x.is_finite()) {
            return fail(format!("plane point {:?} is not finite", self.point.as_slice()));
        }
        if (self.normal.norm() - 1.0).abs() >= 1e-9 || !self.normal.iter().all(|c| c.is_finite()) {
            return fail(format!("normal {:?} is not a unit vector", self.normal.as_slice()));
        }
        if self.layers < 2 {
            return fail(format!("{} layers; at least 2 are needed", self.layers));
        }
        if !(self.dp > 0.0 && self.h > 0.0) {
            return fail(format!("dp = {} and h = {} must be > 0", self.dp, self.h));
        }
        if self.opening.is_empty() {
            return fail("the opening holds no lattice point".into());
        }
        if let Some(x) = self.opening.iter().find(|x| self.depth(x).abs() > 1e-9 * self.dp) {
            return fail(format!("opening point {:?} is not on the plane", x.as_slice()));
        }
        Ok(())
    }

    /// Signed distance of `x` from the plane along the inward normal, m: positive in the
    /// fluid domain, negative in the zone.
    #[inline]
    pub fn depth(&self, x: &Vector<D>) -> Real {
        (x - self.point).dot(&self.normal)
    }

    /// Thickness of the slab, m.
    pub fn thickness(&self) -> Real {
        self.layers as Real * self.dp
    }

    /// The lattice of the full slab: each opening point at depths -(k + 1/2) dp.
    pub fn lattice(&self) -> impl Iterator<Item = Vector<D>> + '_ {
        (0..self.layers).flat_map(move |k| {
            self.opening.iter().map(move |x| x - self.normal * ((k as Real + 0.5) * self.dp))
        })
    }
}

/// Hydrostatic pressure under a prescribed level: p = p_level + rho0 g max(level - z, 0),
/// with z the last coordinate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hydrostatic {
    /// Height of the free surface (or of the reference pressure in a closed channel), m.
    pub level: Real,
    /// Pressure at the level, Pa.
    pub pressure: Real,
    /// Downward gravitational acceleration, m/s^2 (0 without gravity).
    pub gravity: Real,
    /// Rest density, kg/m^3.
    pub rho0: Real,
}

impl Hydrostatic {
    /// Pressure at height `z`, Pa.
    #[inline]
    pub fn pressure_at(&self, z: Real) -> Real {
        self.pressure + self.rho0 * self.gravity * (self.level - z).max(0.0)
    }
}

/// How an inlet sets the density (and so the pressure) of its buffer particles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InletDensity {
    /// Hydrostatic under the zone's level: the free-surface current, where the depth upstream
    /// is known.
    #[default]
    Hydrostatic,
    /// The fluid density interpolated at the mirror image of each buffer particle across the
    /// plane (the characteristic that leaves the domain through a subsonic inlet, Lastiwka et
    /// al. 2009): a closed flow whose upstream pressure is set by what lies downstream (the
    /// drag of a body). Created particles start hydrostatic.
    Extrapolated,
}

/// The fluid state interpolated at the mirror image of `x` across the slab's plane, from fluid
/// particles only: `F` fields of particle j given by `fields(j)`; `None` without fluid there.
pub(crate) fn at_mirror_image<const D: usize, const F: usize, K: Kernel<D>>(
    slab: &Slab<D>,
    ctx: &BoundaryContext<'_, D, K>,
    view: &crate::interpolation::FluidView<'_, D>,
    x: &Vector<D>,
    fields: impl Fn(usize) -> [Real; F],
) -> Option<[Real; F]> {
    let image = x - slab.normal * (2.0 * slab.depth(x));
    let s = crate::interpolation::interpolate(&ctx.kernel, ctx.search, view, &image, slab.h, fields);
    (s.order != crate::interpolation::Order::Empty).then_some(s.value)
}

/// The view of the fluid (buffer particles excluded) that the zones extrapolate from.
pub(crate) fn fluid_view<const D: usize>(
    particles: &ParticleSet<D>,
) -> crate::interpolation::FluidView<'_, D> {
    crate::interpolation::FluidView {
        position: particles.positions(),
        mass: particles.masses(),
        density: particles.densities(),
        smoothing_length: particles.smoothing_lengths(),
        kind: particles.kinds(),
        include_buffers: false,
    }
}

/// A prescribed velocity of buffer particles.
#[derive(Debug, Clone, PartialEq)]
pub enum BufferVelocity<const D: usize> {
    /// The same velocity everywhere, m/s.
    Uniform(Vector<D>),
    /// A speed that varies with height, along the direction the zone passes to
    /// [`BufferVelocity::at`] (the inward normal at an inlet, the outward one at an outlet):
    /// `(z, speed)` pairs with increasing z, linearly interpolated and held constant beyond
    /// the ends, m and m/s.
    Profile(Vec<(Real, Real)>),
}

impl<const D: usize> BufferVelocity<D> {
    /// The velocity at `x`, a profile's speed taken along `direction`, m/s.
    pub fn at(&self, x: &Vector<D>, direction: &Vector<D>) -> Vector<D> {
        match self {
            BufferVelocity::Uniform(u) => *u,
            BufferVelocity::Profile(points) => direction * profile_speed(points, x[D - 1]),
        }
    }

    /// Checks the values: finite, and a profile with at least one point and increasing z.
    pub fn validate(&self, model: &'static str) -> Result<(), BoundaryError> {
        let fail = |message: String| Err(BoundaryError::Setup { model, message });
        match self {
            BufferVelocity::Uniform(u) if !u.iter().all(|c| c.is_finite()) => {
                fail(format!("velocity {:?} is not finite", u.as_slice()))
            }
            BufferVelocity::Profile(p) if p.is_empty() => fail("the velocity profile is empty".into()),
            BufferVelocity::Profile(p)
                if p.iter().any(|(z, u)| !(z.is_finite() && u.is_finite()))
                    || p.windows(2).any(|w| w[1].0 <= w[0].0) =>
            {
                fail("the velocity profile needs finite (z, speed) pairs with increasing z".into())
            }
            _ => Ok(()),
        }
    }
}

fn profile_speed(points: &[(Real, Real)], z: Real) -> Real {
    let (first, last) = (points[0], points[points.len() - 1]);
    if z <= first.0 {
        return first.1;
    }
    if z >= last.0 {
        return last.1;
    }
    let k = points.partition_point(|p| p.0 <= z);
    let (a, b) = (points[k - 1], points[k]);
    a.1 + (b.1 - a.1) * (z - a.0) / (b.0 - a.0)
}

/// The factor of a smooth start, 0.5 (1 - cos(pi t / T)) for t < T, else 1 (T = 0: always 1).
pub fn ramp(time: Real, ramp_time: Real) -> Real {
    if ramp_time <= 0.0 || time >= ramp_time {
        1.0
    } else {
        0.5 * (1.0 - (std::f64::consts::PI * time.max(0.0) / ramp_time).cos())
    }
}

/// Pushes the buffer particles of a slab's lattice, with the given velocity at each position
/// and hydrostatic density.
pub(crate) fn fill_slab<const D: usize>(
    particles: &mut ParticleSet<D>,
    slab: &Slab<D>,
    hydrostatic: &Hydrostatic,
    eos: &dyn EquationOfState,
    velocity: impl Fn(&Vector<D>) -> Vector<D>,
) {
    let points: Vec<Vector<D>> = slab.lattice().collect();
    particles.reserve(points.len());
    for x in points {
        particles.push(buffer_particle(slab, hydrostatic, eos, x, velocity(&x)));
    }
}

/// A new buffer particle at `x` with hydrostatic density, filling its lattice cell.
pub(crate) fn buffer_particle<const D: usize>(
    slab: &Slab<D>,
    hydrostatic: &Hydrostatic,
    eos: &dyn EquationOfState,
    x: Vector<D>,
    v: Vector<D>,
) -> sph_core::NewParticle<D> {
    let p = hydrostatic.pressure_at(x[D - 1]);
    let rho = eos.density(p);
    sph_core::NewParticle {
        position: x,
        velocity: v,
        mass: rho * slab.dp.powi(D as i32),
        density: rho,
        pressure: p,
        smoothing_length: slab.h,
        kind: ParticleKind::Buffer,
    }
}

/// Sets hydrostatic density and pressure on the particles behind the slab's plane that are
/// buffer particles.
pub(crate) fn set_hydrostatic<const D: usize>(
    particles: &mut ParticleSet<D>,
    slab: &Slab<D>,
    hydrostatic: &Hydrostatic,
    eos: &dyn EquationOfState,
) {
    use rayon::prelude::*;
    let f = particles.fields_mut();
    (&*f.position, f.pressure, f.density, &*f.kind).into_par_iter().with_min_len(2048).for_each(
        |(x, p, rho, kind)| {
            if *kind == ParticleKind::Buffer && slab.depth(x) < 0.0 {
                *p = hydrostatic.pressure_at(x[D - 1]);
                *rho = eos.density(*p);
            }
        },
    );
}

#[cfg(test)]
mod tests;
