//! What the calibration of the super-Nyquist SCC experiment knows of the aberrations (paper
//! section 3: the interaction matrix "could be implemented on an instrument during daytime
//! calibrations").

use serde::{Deserialize, Serialize};

/// The field the interaction matrix is linearised around (plate in, DM flat): what the
/// instrument knows of its aberrations when it calibrates (paper section 3: "could be
/// implemented on an instrument during daytime calibrations").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CalibrationModel {
    /// (a) Around the unaberrated pupil: the calibration knows nothing of the aberrations.
    Unaberrated,
    /// (b) Around the static part of the aberrations only (`control.static_fraction` of the
    /// phase and amplitude screens' power, the rest an uncalibrated residual): a daytime
    /// calibration sees the instrument's static aberrations, not the AO residual or the drift
    /// that the night adds. The default, the most defensible physical reading.
    #[default]
    Static,
    /// (c) Around the full target aberrations: an upper bound (no instrument knows its AO
    /// residual when it calibrates).
    Full,
}

impl CalibrationModel {
    /// The config's spelling.
    pub fn name(self) -> &'static str {
        match self {
            Self::Unaberrated => "unaberrated",
            Self::Static => "static",
            Self::Full => "full",
        }
    }
}
