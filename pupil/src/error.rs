//! Errors of the `pupil` crate.

use thiserror::Error;

/// Errors raised when building apertures.
#[non_exhaustive]
#[derive(Debug, Error, Clone, PartialEq)]
pub enum Error {
    /// A parameter is out of its allowed range (the workspace's one parameter error).
    #[error(transparent)]
    Param(#[from] optics_core::ParamError),
    /// An error from optics-core.
    #[error(transparent)]
    Core(#[from] optics_core::Error),
}

/// Result type of `pupil`.
pub type Result<T> = std::result::Result<T, Error>;
