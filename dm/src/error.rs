//! Errors of the `dm` crate.

optics_core::error_enum! {
    /// Errors raised when building DM shapes.
    #[derive(Debug, Clone, PartialEq)]
    pub enum Error {
        /// A sine wave's frequency is beyond what the grid or the DM can represent.
        #[error("cpa {cpa} exceeds the Nyquist limit {nyquist} of {what}")]
        AboveNyquist {
            /// Requested cycles per aperture.
            cpa: f64,
            /// The limit.
            nyquist: f64,
            /// What sets the limit (the grid, the DM).
            what: String,
        },
    }
    transparent { Param(optics_core::ParamError), Core(optics_core::Error) }
}

/// Result type of `dm`.
pub type Result<T> = std::result::Result<T, Error>;
