//! Errors of the `wfsc` crate: a parameter out of its range is optics-core's parameter error;
//! the errors of the crates below (optics-core, control, dm) pass through unchanged; the rest
//! name the vector or pixel and the numbers.

optics_core::error_enum! {
    /// Errors raised by the model, its Jacobian, the estimators, the controllers and the
    /// simulated plant.
    #[derive(Debug, Clone, PartialEq)]
    pub enum Error {
        /// A vector or map does not have the length its partner needs.
        #[error("{what} has {found} values, expected {expected}")]
        Shape {
            /// Which vector or map.
            what: &'static str,
            /// The length it must have.
            expected: usize,
            /// The length it has.
            found: usize,
        },
        /// A dark-hole pixel lies outside the frame.
        #[error("dark-hole pixel {pixel} is outside the {side}x{side} frame (flat indices 0 to {last})")]
        PixelOutOfRange {
            /// The offending flat index.
            pixel: usize,
            /// The side of the frame.
            side: usize,
            /// The largest valid flat index.
            last: usize,
        },
        /// A mode index is beyond the mode set.
        #[error("mode {mode} does not exist: the set has {modes} modes")]
        ModeOutOfRange {
            /// The offending index.
            mode: usize,
            /// Number of modes.
            modes: usize,
        },
        /// A pixel sampler of another crate failed.
        #[error("pixel sampler: {reason}")]
        Sampler {
            /// Its error.
            reason: String,
        },
    }
    transparent {
        Param(optics_core::ParamError),
        Core(optics_core::Error),
        Control(control::Error),
        Dm(dm::Error),
    }
}

/// Result type of `wfsc`.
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
