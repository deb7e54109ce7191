//! Errors of the `snwfc` experiments: configuration errors name the field and the allowed
//! range; errors of the lower crates pass through.

use thiserror::Error;

/// Errors raised by the experiments.
#[non_exhaustive]
#[derive(Debug, Error)]
pub enum Error {
    /// A configuration value is out of range.
    #[error("{field} = {value} is out of range: allowed {allowed}")]
    Config {
        /// Field name as written in the TOML config.
        field: String,
        /// Offending value, as text.
        value: String,
        /// Allowed range.
        allowed: String,
    },
    /// From optics-core.
    #[error(transparent)]
    Core(#[from] optics_core::Error),
    /// From pupil.
    #[error(transparent)]
    Pupil(#[from] pupil::Error),
    /// From dm.
    #[error(transparent)]
    Dm(#[from] dm::Error),
    /// From scc (issue 5).
    #[error(transparent)]
    Scc(#[from] scc::Error),
    /// From coronagraph (issue 5).
    #[error(transparent)]
    Coronagraph(#[from] coronagraph::Error),
}

/// Result type of `snwfc`.
pub type Result<T> = std::result::Result<T, Error>;

/// A configuration error for `field`.
pub fn config_error(
    field: impl Into<String>,
    value: impl ToString,
    allowed: impl Into<String>,
) -> Error {
    Error::Config {
        field: field.into(),
        value: value.to_string(),
        allowed: allowed.into(),
    }
}
