//! Error type of the core crate.

use thiserror::Error;

/// Errors raised by the particle set and the equations of state.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum CoreError {
    /// A parameter is outside its allowed range.
    #[error("invalid value for `{field}`: {value} ({allowed})")]
    InvalidParameter {
        /// Name of the parameter.
        field: &'static str,
        /// The value given, formatted.
        value: String,
        /// What is allowed.
        allowed: &'static str,
    },
    /// A permutation or index list does not match the particle count.
    #[error("length mismatch in {what}: expected {expected}, got {got}")]
    LengthMismatch {
        /// What was being checked.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A named extra field was requested that does not exist, or was added twice.
    #[error("extra field `{0}`: {1}")]
    Field(String, &'static str),
    /// A saved state (a checkpoint) lacks a record or holds one of the wrong type or size.
    #[error("saved state `{key}` {problem}")]
    State {
        /// The record's key.
        key: String,
        /// What is wrong with it.
        problem: String,
    },
}

/// Result alias of the core crate.
pub type Result<T> = std::result::Result<T, CoreError>;

impl CoreError {
    /// Builds an [`CoreError::InvalidParameter`].
    pub fn invalid(field: &'static str, value: impl std::fmt::Display, allowed: &'static str) -> Self {
        CoreError::InvalidParameter { field, value: value.to_string(), allowed }
    }
}
