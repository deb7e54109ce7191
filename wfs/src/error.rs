//! Errors of the `wfs` crate: each variant names the offending parameter and its allowed range.

optics_core::error_enum! {
    /// Errors raised by the Shack-Hartmann model and the closed loop.
    #[derive(Debug, Clone, PartialEq)]
    pub enum Error {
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
    }
    transparent {
        Param(optics_core::ParamError), Core(optics_core::Error), Dm(dm::Error),
        Control(control::Error),
    }
}

/// Result type of `wfs`.
pub type Result<T> = std::result::Result<T, Error>;
