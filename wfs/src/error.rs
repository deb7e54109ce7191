//! Errors of the `wfs` crate: each variant names the offending parameter and its allowed range.

use thiserror::Error;

/// Errors raised by the Shack-Hartmann model and the closed loop.
#[non_exhaustive]
#[derive(Debug, Error, Clone, PartialEq)]
pub enum Error {
    /// A parameter is out of its allowed range (the workspace's one parameter error).
    #[error(transparent)]
    Param(#[from] optics_core::ParamError),
    /// An array does not have the shape the sensor expects.
    #[error("{what} has shape {found}, expected {expected}")]
    Shape {
        /// Which array.
        what: &'static str,
        /// The expected shape, as text.
        expected: String,
        /// The shape found.
        found: String,
    },
    /// A linear-algebra step failed.
    #[error("linear algebra failed in {context}: {reason}")]
    LinearAlgebra {
        /// Where.
        context: &'static str,
        /// Why.
        reason: String,
    },
    /// An error from the DM crate.
    #[error(transparent)]
    Dm(#[from] dm::Error),
    /// An error from optics-core.
    #[error(transparent)]
    Core(#[from] optics_core::Error),
    /// An error from the control crate (least squares, integrator).
    #[error(transparent)]
    Control(#[from] control::Error),
}

/// Result type of `wfs`.
pub type Result<T> = std::result::Result<T, Error>;
