//! Measures of a run of naval-sph: functions of particle sets and time series that compare a
//! run with an exact or published result, with no file formats (sph-io reads and writes the
//! files) and no knowledge of the case file (sph-cases hands in plain numbers).
//!
//! - [`front`]: the dam-break front against Martin & Moyce (1952);
//! - [`gauge`]: water height at a gauge;
//! - [`hydrostatic`]: the pressure profile of a tank at rest against rho0 g (H - z);
//! - [`poiseuille`]: start-up Poiseuille flow and the velocity error of a channel;
//! - [`gaps`]: the boundary-layer artefact (gap ratio G, t_eff / t, wall-pressure error);
//! - [`gaps3d`]: the gap ratio and t_eff / t around 3D bodies;
//! - [`waves`]: free-surface elevation, wave trains and their linear-theory amplitudes;
//! - [`wave_train`]: the steady train behind a foil against linear theory, with its current;
//! - [`current`]: the time-averaged velocity field and the current a wave train rides on;
//! - [`paths`]: trajectories of chosen fluid particles;
//! - [`probes`]: point probes of velocity and pressure;
//! - [`summary`]: integral quantities of the fluid (mass, kinetic energy, density range);
//! - [`surface`]: the free-surface elevation map (3D) and the cusp line of a ship's waves;
//! - [`towing`]: the towing tank's current, closed channel and drag, sampled through a run;
//! - [`loads`]: force coefficients, buoyancy, time means of loads;
//! - [`fit`]: least-squares lines and interpolation of series.
//!
//! Units are SI; each function says which.
#![deny(missing_docs)]

pub mod current;
pub mod fit;
pub mod front;
pub mod gaps;
pub mod gaps3d;
pub mod gauge;
pub mod hydrostatic;
pub mod loads;
pub mod paths;
pub mod poiseuille;
pub mod probes;
pub mod summary;
pub mod surface;
pub mod towing;
pub mod wave_train;
pub mod waves;

#[cfg(test)]
mod wave_tests;

use thiserror::Error;

/// Errors of the measures.
#[derive(Debug, Error)]
pub enum AnalysisError {
    /// The neighbour search refused the particle set (non-finite positions).
    #[error(transparent)]
    Neighbour(#[from] sph_neighbours::NeighbourError),
}
