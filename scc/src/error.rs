//! Errors of the `scc` crate: each names the parameter, its value and the allowed range.

optics_core::error_enum! {
    /// Errors raised by the SCC geometry, extraction, calibration and cache.
    #[derive(Debug)]
    pub enum Error {
        /// A geometric requirement fails (hole overlapping the stop, region outside the
        /// image...).
        #[error("{context}: {reason}")]
        Geometry {
            /// What was being built.
            context: &'static str,
            /// Why it is impossible, with the numbers.
            reason: String,
        },
        /// A linear-algebra step failed.
        #[error("linear algebra failed in {context}: {reason}")]
        LinearAlgebra {
            /// Where.
            context: &'static str,
            /// Why.
            reason: String,
        },
        /// A calibration cache file cannot be used (it is then recomputed by the caller).
        #[error("calibration cache {path}: {reason}")]
        Cache {
            /// The cache file.
            path: String,
            /// Why it was rejected (missing, other configuration, corrupted, truncated).
            reason: String,
        },
        /// A NaN or infinity appeared in a stage.
        #[error("non-finite value (NaN or infinity) produced in stage '{stage}'")]
        NonFinite {
            /// The stage.
            stage: &'static str,
        },
    }
    transparent {
        Param(optics_core::ParamError), Core(optics_core::Error), Dm(dm::Error),
        Control(control::Error), Coronagraph(coronagraph::Error),
    }
}

/// Result type of `scc`.
pub type Result<T> = std::result::Result<T, Error>;

/// An SCC error met inside the camera's [`optics_core::Operator`] calls, in optics-core's type
/// (so that `?` works there): optics-core's errors pass through, also through the coronagraph.
impl From<Error> for optics_core::Error {
    fn from(e: Error) -> Self {
        match e {
            Error::Core(c) => c,
            Error::Coronagraph(c) => c.into(),
            other => optics_core::Error::in_operator("SCC operator", other),
        }
    }
}
