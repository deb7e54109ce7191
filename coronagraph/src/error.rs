//! Errors of the `coronagraph` crate: each names the parameter, its value and the allowed range.

use thiserror::Error;

/// Errors raised when building or running a coronagraph.
#[non_exhaustive]
#[derive(Debug, Error, Clone, PartialEq)]
pub enum Error {
    /// A real parameter is out of its allowed range (or not finite).
    #[error("{name} = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        /// Parameter name as the user knows it.
        name: &'static str,
        /// Offending value.
        value: f64,
        /// Allowed range, in words.
        allowed: String,
    },
    /// Two planes do not fit together (grid sizes, scales).
    #[error("{context}: {reason}")]
    Geometry {
        /// Where.
        context: &'static str,
        /// Why, with the numbers.
        reason: String,
    },
    /// A configuration field (TOML key path) is out of its allowed range or not one of its
    /// choices.
    #[error("{field} = {value}: allowed {allowed}")]
    Config {
        /// TOML key path, e.g. `aberrations.amplitude_rms`.
        field: &'static str,
        /// Offending value, as written.
        value: String,
        /// Allowed range or choices, in words.
        allowed: String,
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

/// Checks that `value` is finite and in `[lo, hi]`.
pub(crate) fn check_range(name: &'static str, value: f64, lo: f64, hi: f64) -> Result<f64> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(value)
    } else {
        Err(Error::OutOfRange {
            name,
            value,
            allowed: format!("finite, in [{lo}, {hi}]"),
        })
    }
}
