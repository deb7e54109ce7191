//! Errors of the `snwfc` experiments: configuration errors name the field and the allowed
//! range; errors of the lower crates pass through.

use optics_core::{ParamError, ParamValue};

optics_core::error_enum! {
    /// Errors raised by the experiments: a configuration value out of range is the
    /// workspace's one parameter error in `Param`, named by its TOML key path.
    #[derive(Debug)]
    pub enum Error {
        /// A file could not be read or written, or holds the wrong thing.
        #[error("file {path}: {reason}")]
        File {
            /// The file.
            path: String,
            /// What is wrong (the shape expected for a map).
            reason: String,
        },
        /// A part was asked for what its kind cannot give (the single-wavelength buffers of a
        /// band camera, a frame buffer not laid out row-major).
        #[error("{what}")]
        Unsupported {
            /// What was asked, of what.
            what: &'static str,
        },
    }
    transparent {
        Param(optics_core::ParamError), Core(optics_core::Error), Pupil(pupil::Error),
        Dm(dm::Error), Scc(scc::Error), Coronagraph(coronagraph::Error),
        Control(control::Error), Wfsc(Box<wfsc::Error>),
    }
}

/// A model-based control error, boxed (it wraps every lower crate's errors, so inline it would
/// double the size of every `Result` of the crate).
impl From<wfsc::Error> for Error {
    fn from(e: wfsc::Error) -> Self {
        Error::Wfsc(Box::new(e))
    }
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
