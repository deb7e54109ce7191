//! Errors of the `pupil` crate.

use thiserror::Error;

/// Errors raised when building apertures.
#[non_exhaustive]
#[derive(Debug, Error, Clone, PartialEq)]
pub enum Error {
    /// A parameter is out of its allowed range.
    #[error("{name} = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        /// Parameter name.
        name: &'static str,
        /// Offending value.
        value: f64,
        /// Allowed range.
        allowed: String,
    },
    /// An error from optics-core.
    #[error(transparent)]
    Core(#[from] optics_core::Error),
}

/// Result type of `pupil`.
pub type Result<T> = std::result::Result<T, Error>;
