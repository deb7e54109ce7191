//! Errors of the `coronagraph` crate: each names the parameter, its value and the allowed range.

use thiserror::Error;

/// Errors raised when building or running a coronagraph.
#[non_exhaustive]
#[derive(Debug, Error, Clone, PartialEq)]
pub enum Error {
    /// A parameter is out of its allowed range (the workspace's one parameter error).
    #[error(transparent)]
    Param(#[from] optics_core::ParamError),
    /// Two planes do not fit together (grid sizes, scales).
    #[error("{context}: {reason}")]
    Geometry {
        /// Where.
        context: &'static str,
        /// Why, with the numbers.
        reason: String,
    },
    /// The eigen-solver of the apodizer design failed.
    #[error("apodizer design failed: {reason}")]
    Design {
        /// Why.
        reason: String,
    },
    /// An error from optics-core.
    #[error(transparent)]
    Core(#[from] optics_core::Error),
    /// An error from the pupil crate.
    #[error(transparent)]
    Pupil(#[from] pupil::Error),
}

/// Result type of `coronagraph`.
pub type Result<T> = std::result::Result<T, Error>;

/// A coronagraph error met inside an [`optics_core::Operator`] call, in optics-core's type (so
/// that `?` works in the operator impls): optics-core's errors pass through.
impl From<Error> for optics_core::Error {
    fn from(e: Error) -> Self {
        match e {
            Error::Core(c) => c,
            other => optics_core::Error::in_operator("coronagraph operator", other),
        }
    }
}
