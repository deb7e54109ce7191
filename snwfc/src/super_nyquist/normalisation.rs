//! The contrast normalisation of the super-Nyquist SCC experiment (paper section 3: "the peak
//! value in the initial non-coronagraphic image").

use serde::{Deserialize, Serialize};

/// The contrast normalisation: the peak of a non-coronagraphic image (focal mask removed,
/// reference hole closed, apodizer and stop in place).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Normalisation {
    /// The paper's "peak value in the initial non-coronagraphic image" (section 3): the
    /// initial entrance field, aberrations and (when enabled) the plate in, DM flat. The plate
    /// takes `1 - J0(a)^2` of the peak into its spots (2.6% at 60 nm) and the aberrations'
    /// Strehl the rest (the default).
    #[default]
    Initial,
    /// The unaberrated, plate-free pupil (before the paper's normalisation was followed).
    Unaberrated,
}

impl Normalisation {
    /// The config's spelling.
    pub fn name(self) -> &'static str {
        match self {
            Self::Initial => "initial",
            Self::Unaberrated => "unaberrated",
        }
    }
}
