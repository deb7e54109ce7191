//! Errors of the `coronagraph` crate: each names the parameter, its value and the allowed range.

optics_core::error_enum! {
    /// Errors raised when building or running a coronagraph.
    #[derive(Debug, Clone, PartialEq)]
    pub enum Error {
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
    }
    transparent { Param(optics_core::ParamError), Core(optics_core::Error), Pupil(pupil::Error) }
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
