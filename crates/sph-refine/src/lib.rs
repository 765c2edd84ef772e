//! Variable resolution for SPH: particle splitting and merging (Feldman & Bonet 2007;
//! Vacondio et al. 2013, 2016; Kitsionas & Whitworth 2002).
//!
//! - [`pattern`]: where the daughters of a split go ([`Pattern`]) and with what separation,
//!   smoothing length and masses ([`Stencil`]).
//! - [`optimise`]: the density error of a split, in the field (Feldman & Bonet) and on a
//!   lattice, and the stencils that minimise it.
//! - [`region`]: boxes and bands at a distance from a body, each with a level.
//! - [`Refiner`]: the pass the solver runs after each step, behind a trait like the open
//!   boundaries; [`NoRefinement`] (the default) and [`Refinement`], which splits particles
//!   below the level of their region and merges those above it, keeping a [`Ledger`].
//!
//! Levels: a level-k particle has the mass m_0 / N^k of N-daughter splits, so its spacing is
//! dp / r^k with r = N^(1/D) ([`Pattern::level_ratio`]). The level is kept in the particle
//! field [`LEVEL`].
#![deny(missing_docs)]

mod ledger;
pub mod optimise;
pub mod pattern;
mod refiner;
pub mod region;

pub use ledger::Ledger;
pub use pattern::{Pattern, Stencil};
pub use refiner::{NoRefinement, Refinement, RefinementParams, Refiner, SMOOTHING_WIDTH};
pub use region::{Band, BoxRegion, Region};

use thiserror::Error;

/// The particle field holding each particle's refinement level (0, 1, 2, ...).
pub const LEVEL: &str = "refinement_level";

/// Errors of refinement.
#[derive(Debug, Error)]
pub enum RefineError {
    /// A parameter is out of range.
    #[error("invalid value for `{field}`: {value} ({allowed})")]
    Config {
        /// Parameter name.
        field: String,
        /// The value given.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// A particle-set or neighbour-search operation failed.
    #[error("{0}")]
    Particles(String),
}

impl RefineError {
    fn config(field: impl Into<String>, value: impl std::fmt::Display, allowed: impl Into<String>) -> Self {
        Self::Config { field: field.into(), value: value.to_string(), allowed: allowed.into() }
    }
}
