//! Errors of the `control` crate: a parameter out of its range is optics-core's parameter
//! error, wrapped transparently; the rest name the stage and the numbers.

optics_core::error_enum! {
    /// Errors raised by the regularised least squares, the estimators and the controllers.
    #[derive(Debug, Clone, PartialEq)]
    pub enum Error {
        /// A vector or matrix does not have the length its partner needs.
        #[error("{what} has {found} values, expected {expected}")]
        Shape {
            /// Which vector or matrix.
            what: &'static str,
            /// The length it must have.
            expected: usize,
            /// The length it has.
            found: usize,
        },
        /// A NaN or infinity reached a stage that cannot use it.
        #[error("non-finite value (NaN or infinity) in {stage}")]
        NonFinite {
            /// The stage.
            stage: &'static str,
        },
        /// A factorisation failed, or the matrix cannot be inverted at all.
        #[error("linear algebra failed in {context}: {reason}")]
        LinearAlgebra {
            /// Where.
            context: &'static str,
            /// Why.
            reason: String,
        },
    }
    transparent { Param(optics_core::ParamError), Core(optics_core::Error) }
}

/// Result type of `control`.
pub type Result<T> = std::result::Result<T, Error>;

/// `Ok` when `found == expected`, else [`Error::Shape`] naming `what`.
pub(crate) fn check_len(what: &'static str, expected: usize, found: usize) -> Result<()> {
    if found == expected {
        Ok(())
    } else {
        Err(Error::Shape {
            what,
            expected,
            found,
        })
    }
}
