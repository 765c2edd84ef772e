//! Measures of the numerical towing tank (open boundaries): the free-surface current, the
//! closed channel and the drag of a body, each an accumulator that takes a sample of the run
//! at a time and gives its report at the end.

use crate::probes::{mean_fluid_pressure, probe_velocity, strip_velocity};
use crate::summary::summary;
use sph_boundary::open::Exchange;
use sph_core::{ParticleSet, Real};

/// What the free-surface current reports.
#[derive(Debug, Clone, PartialEq)]
pub struct CurrentReport {
    /// Inlet speed U, m/s.
    pub speed: Real,
    /// Prescribed depth (the inlet's level above the floor), m.
    pub depth: Real,
    /// Flow-through time, s.
    pub flow_through: Real,
    /// Stations (x, m) and their mean depth over the last flow-through time, m.
    pub stations: Vec<(Real, Real)>,
    /// Largest |mean depth - prescribed depth| over the stations, m.
    pub depth_error: Real,
    /// Mean mass flux in and out over the last flow-through time, kg/s (2D: per metre of span).
    pub flux_in: Real,
    /// See `flux_in`.
    pub flux_out: Real,
    /// Fluid mass at the start and at the end, kg (per metre).
    pub mass_start: Real,
    /// See `mass_start`.
    pub mass_end: Real,
    /// Largest relative deviation of the fluid mass from its start-up value over the run.
    pub mass_deviation: Real,
    /// Relative deviation of the mean fluid mass over the last flow-through time from its
    /// start-up value (the mean removes the swing of one column of particles, dp / length of
    /// the mass, between an inlet column entering and an outlet column leaving).
    pub mass_mean_deviation: Real,
    /// Mean horizontal velocity at mid-depth mid-tank (3D: across the whole width) over the
    /// last flow-through time, m/s.
    pub mid_velocity: Real,
    /// Particles created and removed.
    pub created: u64,
    /// See `created`.
    pub removed: u64,
    /// Steps taken.
    pub steps: u64,
}

/// The set-up of a free-surface current as the measure needs it.
#[derive(Debug, Clone, PartialEq)]
pub struct CurrentSetup {
    /// Inlet speed U, m/s.
    pub speed: Real,
    /// Prescribed depth, m.
    pub depth: Real,
    /// Flow-through time, s; the measure covers the last one before `end_time`.
    pub flow_through: Real,
    /// End of the run, s.
    pub end_time: Real,
    /// Height of the floor, m.
    pub floor: Real,
    /// Horizontal positions of the depth stations, m.
    pub stations: Vec<Real>,
    /// x of the mid-depth velocity probe (mid-tank), m.
    pub probe_x: Real,
    /// Particle spacing, m.
    pub dp: Real,
}

/// Samples a free-surface current: the mass over the whole run, the depth at the stations,
/// the mean mass, the velocity at mid-depth and the books over the last flow-through time.
#[derive(Debug, Clone)]
pub struct CurrentMeasure {
    setup: CurrentSetup,
    mass_start: Real,
    mass_deviation: Real,
    depth_sums: Vec<Real>,
    samples: usize,
    mass_sum: Real,
    velocity: (Real, usize),
    books_at_start: Option<(Real, Exchange)>,
}

impl CurrentMeasure {
    /// The measure of a run whose initial state is `start`.
    pub fn new<const D: usize>(setup: CurrentSetup, start: &ParticleSet<D>) -> Self {
        let stations = setup.stations.len();
        Self {
            setup,
            mass_start: summary(start).mass,
            mass_deviation: 0.0,
            depth_sums: vec![0.0; stations],
            samples: 0,
            mass_sum: 0.0,
            velocity: (0.0, 0),
            books_at_start: None,
        }
    }

    /// Takes a sample of the state at `time` (s) with the open-boundary books since the start
    /// and the water level at each station, m (`levels`, in the order of the set-up's).
    pub fn sample<const D: usize>(
        &mut self,
        p: &ParticleSet<D>,
        time: Real,
        books: Exchange,
        levels: &[Real],
    ) {
        let s = &self.setup;
        let mass = summary(p).mass;
        self.mass_deviation = self.mass_deviation.max((mass / self.mass_start - 1.0).abs());
        if time < s.end_time - s.flow_through {
            return;
        }
        self.books_at_start.get_or_insert((time, books));
        for (sum, level) in self.depth_sums.iter_mut().zip(levels) {
            *sum += level;
        }
        self.samples += 1;
        self.mass_sum += mass;
        if let Some(u) = probe_velocity(p, [s.probe_x, s.floor + 0.5 * s.depth], s.dp) {
            self.velocity = (self.velocity.0 + u[0], self.velocity.1 + 1);
        }
    }

    /// The report, from the final state at `time` with the books and steps of the run; `None`
    /// when no sample fell in the last flow-through time.
    pub fn report<const D: usize>(
        &self,
        p: &ParticleSet<D>,
        time: Real,
        books: Exchange,
        steps: u64,
    ) -> Option<CurrentReport> {
        let s = &self.setup;
        let (t0, b0) = self.books_at_start?;
        let span = time - t0;
        let n = self.samples as Real;
        let stations: Vec<(Real, Real)> =
            s.stations.iter().zip(&self.depth_sums).map(|(x, d)| (*x, d / n)).collect();
        let depth_error = stations.iter().map(|st| (st.1 - s.depth).abs()).fold(0.0, Real::max);
        let (u, nu) = self.velocity;
        Some(CurrentReport {
            speed: s.speed,
            depth: s.depth,
            flow_through: s.flow_through,
            stations,
            depth_error,
            flux_in: (books.mass_in - b0.mass_in) / span,
            flux_out: (books.mass_out - b0.mass_out) / span,
            mass_start: self.mass_start,
            mass_end: summary(p).mass,
            mass_deviation: self.mass_deviation,
            mass_mean_deviation: self.mass_sum / n / self.mass_start - 1.0,
            mid_velocity: if nu > 0 { u / nu as Real } else { Real::NAN },
            created: books.created,
            removed: books.removed,
            steps,
        })
    }
}

/// What the closed channel reports.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelReport {
    /// Inlet speed U, m/s.
    pub speed: Real,
    /// Mean fluid pressure at each sample time (t, p), s and Pa.
    pub pressure: Vec<(Real, Real)>,
    /// Largest |mean pressure - its value at the first sample| over the run, Pa.
    pub drift: Real,
    /// The drift over rho0 U^2.
    pub drift_ratio: Real,
    /// Fluid mass at the start and the end, kg (per metre).
    pub mass_start: Real,
    /// See `mass_start`.
    pub mass_end: Real,
}

/// The drift of the mean fluid pressure of a closed channel, from the samples `pressure`
/// ((t, mean p) from the start) and the masses at the start and the end.
pub fn channel_report(
    speed: Real,
    rho0: Real,
    pressure: Vec<(Real, Real)>,
    mass: (Real, Real),
) -> ChannelReport {
    let p0 = pressure.first().map_or(0.0, |p| p.1);
    let drift = pressure.iter().map(|(_, p)| (p - p0).abs()).fold(0.0, Real::max);
    ChannelReport {
        speed,
        drift,
        drift_ratio: drift / (rho0 * speed * speed),
        pressure,
        mass_start: mass.0,
        mass_end: mass.1,
    }
}

/// The mean fluid pressure of a state, for [`channel_report`].
pub fn channel_sample<const D: usize>(p: &ParticleSet<D>, time: Real) -> (Real, Real) {
    (time, mean_fluid_pressure(p))
}

/// What the drag of a body reports.
#[derive(Debug, Clone, PartialEq)]
pub struct DragReport {
    /// Drag coefficient at each sample (t, C_d), averaged over the sample interval.
    pub series: Vec<(Real, Real)>,
    /// Mean drag and lift coefficients over the averaging window at the end of the run.
    pub cd: Real,
    /// See `cd`.
    pub cl: Real,
    /// Blockage: in 2D the diameter over the channel width, in 3D the frontal area over the
    /// channel's cross-section.
    pub blockage: Real,
    /// The mean velocity along x of the fluid across the channel at the upstream probe
    /// ([`UpstreamProbe`]), over the averaging window, m/s: the stream the body is in.
    pub upstream_speed: Real,
    /// Reynolds number of that stream, U_upstream D / nu.
    pub reynolds: Real,
}

/// The mean stream upstream of a body: samples of the mean velocity across a strip one dp
/// wide, 10 body lengths upstream or, where the inlet is closer than that, halfway between the
/// inlet plane and the body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UpstreamProbe {
    x: Real,
    half: Real,
    sum: Real,
    samples: usize,
}

impl UpstreamProbe {
    /// The probe 10 `length`s upstream (along -x) of `body_x`, or halfway to `inlet_x` where
    /// that is closer, a strip of width `dp` (m).
    pub fn new(body_x: Real, inlet_x: Real, length: Real, dp: Real) -> Self {
        let far = body_x - 10.0 * length;
        let x = if far > inlet_x { far } else { 0.5 * (inlet_x + body_x) };
        Self { x, half: 0.5 * dp, sum: 0.0, samples: 0 }
    }

    /// Adds the mean horizontal velocity across the strip.
    pub fn sample<const D: usize>(&mut self, p: &ParticleSet<D>) {
        if let Some(u) = strip_velocity(p, 0, (self.x - self.half, self.x + self.half)) {
            self.sum += u[0];
            self.samples += 1;
        }
    }

    /// The mean over the samples, m/s (NaN without any).
    pub fn mean(&self) -> Real {
        if self.samples > 0 {
            self.sum / self.samples as Real
        } else {
            Real::NAN
        }
    }
}
