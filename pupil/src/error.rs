//! Errors of the `pupil` crate.

optics_core::error_enum! {
    /// Errors raised when building apertures.
    #[derive(Debug, Clone, PartialEq)]
    pub enum Error {}
    transparent { Param(optics_core::ParamError), Core(optics_core::Error) }
}

/// Result type of `pupil`.
pub type Result<T> = std::result::Result<T, Error>;
