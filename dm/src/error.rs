//! Errors of the `dm` crate.

use thiserror::Error;

/// Errors raised when building DM shapes.
#[non_exhaustive]
#[derive(Debug, Error, Clone, PartialEq)]
pub enum Error {
    /// A parameter is out of its allowed range (the workspace's one parameter error).
    #[error(transparent)]
    Param(#[from] optics_core::ParamError),
    /// A sine wave's frequency is beyond what the grid or the DM can represent.
    #[error("cpa {cpa} exceeds the Nyquist limit {nyquist} of {what}")]
    AboveNyquist {
        /// Requested cycles per aperture.
        cpa: f64,
        /// The limit.
        nyquist: f64,
        /// What sets the limit (the grid, the DM).
        what: String,
    },
    /// An error from optics-core.
    #[error(transparent)]
    Core(#[from] optics_core::Error),
}

/// Result type of `dm`.
pub type Result<T> = std::result::Result<T, Error>;
