//! What the correction loop of paper section 3 senses and drives, for the error budget: the
//! focal-field estimator (the SCC's `I-` of eq. 1-3, or the true field) and the DM that makes
//! the modes (the ideal Fourier synthesiser, or the sampled actuators with their replicas).

use serde::{Deserialize, Serialize};

/// The focal-field estimator of the correction ([`SccConfig::field_estimator`](super::SccConfig::field_estimator)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FieldEstimator {
    /// The SCC's `I-` (paper eq. 1-3).
    #[default]
    Scc,
    /// The true science field at the dark-hole pixels ([`scc::TrueField`]).
    Perfect,
}

impl FieldEstimator {
    pub(crate) fn is_scc(&self) -> bool {
        *self == Self::Scc
    }
}

/// The DM that makes the modes ([`SccConfig::dm`](super::SccConfig::dm)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DmKind {
    /// Every sine and cosine exactly ([`dm::ModeSynthesis`]).
    #[default]
    Fourier,
    /// The modes sampled at the actuators of a Gaussian-influence DM ([`dm::ActuatorModes`]).
    Actuator,
}

impl DmKind {
    pub(crate) fn is_fourier(&self) -> bool {
        *self == Self::Fourier
    }
}
