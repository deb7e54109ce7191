//! The optional `[bandpass]` table of `psf` and `null` (polychromatic light, the paper's
//! conclusion): absent, a run is monochromatic at `wavelength_m`, exactly as before; present, it
//! propagates each sample of an [`optics_core::Bandpass`] centred on `wavelength_m` (eq. 5's
//! amplitudes stay radians at that centre wavelength, so the phase at `lambda` is
//! `a lambda_ref / lambda`) onto one focal grid fixed in angle, and sums the intensities with
//! the weights.
//!
//! ```toml
//! [bandpass]
//! fractional_width = 0.1   # dlambda / lambda_ref, in [0, 2)
//! samples = 11             # midpoints of equal sub-bands
//! # weights = [...]        # one per sample (default uniform), normalised
//! # wavelengths_m = [...]  # or an explicit list (then `weights` one per wavelength)
//! ```

use crate::bounds::declare_bounds;
use crate::error::{config_error, Result};
use optics_core::Bandpass;
use serde::{Deserialize, Serialize};

declare_bounds! {
    /// The bounds of the `[bandpass]` table's numeric fields.
    pub BANDPASS_BOUNDS {
        WIDTH = Bound::real("bandpass.fractional_width", Closed(0.0), Open(2.0), "dλ/λ");
        SAMPLES = Bound::int("bandpass.samples", Closed(1.0), Closed(1001.0), "wavelengths");
    }
}

declare_bounds! {
    /// The bounds of each element of the `[bandpass]` table's lists (checked per element, named
    /// `bandpass.wavelengths_m[i]`; not scalar keys, so not in the README's table).
    #[allow(dead_code)]
    pub(crate) ELEMENT_BOUNDS {
        WAVELENGTHS = Bound::real("bandpass.wavelengths_m[i]", Open(0.0), Infinite, "m");
    }
}

/// The `[bandpass]` table of a config (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BandpassConfig {
    /// Fractional width `dlambda / lambda_ref` of a uniform band (ignored with `wavelengths_m`).
    #[serde(default)]
    pub fractional_width: f64,
    /// Number of samples of a uniform band (ignored with `wavelengths_m`).
    #[serde(default = "one")]
    pub samples: usize,
    /// Relative weights, one per sample (default: uniform).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weights: Option<Vec<f64>>,
    /// An explicit list of wavelengths (metres) instead of a uniform band.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wavelengths_m: Option<Vec<f64>>,
}

fn one() -> usize {
    1
}

impl BandpassConfig {
    /// A uniform band of `samples` midpoints over the fractional width `fractional_width`.
    pub fn uniform(fractional_width: f64, samples: usize) -> Self {
        Self {
            fractional_width,
            samples,
            weights: None,
            wavelengths_m: None,
        }
    }

    /// The validated [`Bandpass`] about the config's `centre` wavelength (metres); errors name
    /// the `bandpass.*` key and its range.
    pub fn bandpass(&self, centre: f64) -> Result<Bandpass> {
        if let Some(list) = &self.wavelengths_m {
            for (i, &l) in list.iter().enumerate() {
                WAVELENGTHS.check_named(&format!("bandpass.wavelengths_m[{i}]"), l)?;
            }
            let weights = self
                .weights
                .clone()
                .unwrap_or_else(|| vec![1.0; list.len()]);
            if weights.len() != list.len() {
                return Err(config_error(
                    "bandpass.weights",
                    format!("{} values", weights.len()),
                    format!("one weight per wavelength ({})", list.len()),
                ));
            }
            let pairs: Vec<(f64, f64)> = list.iter().cloned().zip(weights).collect();
            return Ok(Bandpass::explicit(centre, &pairs)?);
        }
        WIDTH.check(self.fractional_width)?;
        SAMPLES.check_int(self.samples)?;
        let weights = match &self.weights {
            Some(w) if w.len() != self.samples => {
                return Err(config_error(
                    "bandpass.weights",
                    format!("{} values", w.len()),
                    format!(
                        "one weight per sample (bandpass.samples = {})",
                        self.samples
                    ),
                ))
            }
            Some(w) => w.clone(),
            None => vec![1.0; self.samples],
        };
        Ok(Bandpass::weighted(centre, self.fractional_width, &weights)?)
    }
}

/// The band of an optional `[bandpass]` table: `None` when absent (the monochromatic path).
pub fn optional_bandpass(table: &Option<BandpassConfig>, centre: f64) -> Result<Option<Bandpass>> {
    table.as_ref().map(|b| b.bandpass(centre)).transpose()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_tables_name_the_key() {
        let err = |b: BandpassConfig| b.bandpass(1e-6).unwrap_err().to_string();
        assert!(err(BandpassConfig::uniform(2.5, 3)).contains("bandpass.fractional_width"));
        assert!(err(BandpassConfig::uniform(0.1, 0)).contains("bandpass.samples"));
        let mut b = BandpassConfig::uniform(0.1, 3);
        b.weights = Some(vec![1.0, 2.0]);
        assert!(err(b.clone()).contains("bandpass.weights"));
        b.weights = Some(vec![1.0, -2.0, 1.0]);
        assert!(err(b.clone()).contains("bandpass.weights[1]"));
        b.weights = None;
        b.wavelengths_m = Some(vec![1e-6, 0.0]);
        assert!(err(b).contains("bandpass.wavelengths_m[1]"));
    }

    #[test]
    fn a_table_gives_the_band() {
        let b = BandpassConfig::uniform(0.1, 5).bandpass(1e-6).unwrap();
        assert_eq!(b.len(), 5);
        assert_eq!(b.wavelengths()[2], 1e-6);
        assert_eq!(optional_bandpass(&None, 1e-6).unwrap(), None);
    }
}
