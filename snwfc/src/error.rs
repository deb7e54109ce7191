//! Errors of the `snwfc` experiments: configuration errors name the field and the allowed
//! range; errors of the lower crates pass through.

use optics_core::{ParamError, ParamValue};
use thiserror::Error;

/// Errors raised by the experiments.
#[non_exhaustive]
#[derive(Debug, Error)]
pub enum Error {
    /// A configuration value is out of range: the workspace's one parameter error, named by
    /// its TOML key path.
    #[error(transparent)]
    Param(#[from] optics_core::ParamError),
    /// From optics-core.
    #[error(transparent)]
    Core(#[from] optics_core::Error),
    /// From pupil.
    #[error(transparent)]
    Pupil(#[from] pupil::Error),
    /// From dm.
    #[error(transparent)]
    Dm(#[from] dm::Error),
    /// From scc.
    #[error(transparent)]
    Scc(#[from] scc::Error),
    /// From coronagraph.
    #[error(transparent)]
    Coronagraph(#[from] coronagraph::Error),
}

/// Result type of `snwfc`.
pub type Result<T> = std::result::Result<T, Error>;

/// The configuration error for `field` (a TOML key path) with `value` and the `allowed` range,
/// as this crate's error.
pub fn config_error(
    field: impl Into<String>,
    value: impl Into<ParamValue>,
    allowed: impl Into<String>,
) -> Error {
    Error::Param(ParamError::new(field.into(), value, allowed))
}
