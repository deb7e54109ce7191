//! A spectral bandpass: the wavelengths a broadband run propagates and their weights (the
//! paper's conclusion, "performance in polychromatic light").
//!
//! A [`Bandpass`] has a centre wavelength `lambda_ref` (the reference of the focal grid fixed in
//! angle, and of phases given in radians: eq. 5's amplitudes are radians at `lambda_ref`), a
//! fractional width `w = dlambda / lambda_ref` and samples `(lambda_k, weight_k)` whose weights
//! sum to 1 (the fraction of the band's energy each sample stands for). The uniform band takes
//! the midpoints of `n` equal sub-bands of `[lambda_ref (1 - w/2), lambda_ref (1 + w/2)]`,
//!
//! `lambda_k = lambda_ref (1 + w ((k + 1/2) / n - 1/2))`, `weight_k = 1 / n`,
//!
//! the midpoint rule for the band integral: one sample is `lambda_ref` itself, the monochromatic
//! case, bit for bit (a broadband image of one sample is the monochromatic image's bytes).

use crate::error::{check_positive, ParamError, Result};

/// Largest number of samples in a band (each is one propagation per image).
pub const MAX_SAMPLES: usize = 1001;

/// The wavelengths of a broadband run and their normalised weights (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Bandpass {
    centre: f64,
    fractional_width: f64,
    wavelengths: Vec<f64>,
    weights: Vec<f64>,
    uniform: bool,
}

fn width_error(w: f64) -> ParamError {
    ParamError::new(
        "bandpass.fractional_width",
        w,
        "finite, in [0, 2) (dlambda / lambda_ref; 2 would reach zero wavelength)",
    )
}

fn samples_error(n: usize) -> ParamError {
    ParamError::new(
        "bandpass.samples",
        n,
        format!("an integer in [1, {MAX_SAMPLES}]"),
    )
}

/// The weights normalised to sum 1; each must be finite and >= 0, their sum > 0.
fn normalised(weights: &[f64]) -> Result<Vec<f64>> {
    for (i, &w) in weights.iter().enumerate() {
        if !(w.is_finite() && w >= 0.0) {
            return Err(
                ParamError::new(format!("bandpass.weights[{i}]"), w, "finite, >= 0").into(),
            );
        }
    }
    let sum: f64 = weights.iter().sum();
    if !(sum > 0.0 && sum.is_finite()) {
        return Err(ParamError::new(
            "bandpass.weights",
            format!("sum {sum}"),
            "a positive, finite sum (at least one weight > 0)",
        )
        .into());
    }
    Ok(weights.iter().map(|w| w / sum).collect())
}

impl Bandpass {
    /// One wavelength (metres, > 0) with weight 1: the monochromatic case.
    pub fn monochromatic(wavelength: f64) -> Result<Self> {
        Self::uniform(wavelength, 0.0, 1)
    }

    /// `samples` equal-weight midpoints of the band of fractional width `fractional_width`
    /// (in `[0, 2)`) about `centre` (metres, > 0); module docs.
    pub fn uniform(centre: f64, fractional_width: f64, samples: usize) -> Result<Self> {
        if samples == 0 {
            return Err(samples_error(samples).into());
        }
        Self::weighted(centre, fractional_width, &vec![1.0; samples])
    }

    /// The uniform band's midpoints (one per weight) with the given relative weights (each
    /// >= 0, positive sum; normalised here).
    pub fn weighted(centre: f64, fractional_width: f64, weights: &[f64]) -> Result<Self> {
        check_positive("bandpass centre wavelength (m)", centre)?;
        if !(fractional_width.is_finite() && (0.0..2.0).contains(&fractional_width)) {
            return Err(width_error(fractional_width).into());
        }
        let n = weights.len();
        if n == 0 || n > MAX_SAMPLES {
            return Err(samples_error(n).into());
        }
        let wavelengths = (0..n)
            .map(|k| {
                let x = (k as f64 + 0.5) / n as f64 - 0.5;
                if x == 0.0 {
                    centre
                } else {
                    centre * (1.0 + fractional_width * x)
                }
            })
            .collect();
        Ok(Self {
            centre,
            fractional_width,
            wavelengths,
            weights: normalised(weights)?,
            uniform: true,
        })
    }

    /// An explicit list of `(wavelength m, relative weight)` about the reference `centre`
    /// (metres, > 0); every wavelength > 0, weights >= 0 with a positive sum (normalised here).
    /// The fractional width is the list's span over the centre (must be < 2).
    pub fn explicit(centre: f64, samples: &[(f64, f64)]) -> Result<Self> {
        check_positive("bandpass centre wavelength (m)", centre)?;
        if samples.is_empty() || samples.len() > MAX_SAMPLES {
            return Err(ParamError::new(
                "bandpass.wavelengths_m",
                format!("{} values", samples.len()),
                format!("1 to {MAX_SAMPLES} wavelengths"),
            )
            .into());
        }
        for (i, &(l, _)) in samples.iter().enumerate() {
            check_positive(format!("bandpass.wavelengths_m[{i}]"), l)?;
        }
        let weights: Vec<f64> = samples.iter().map(|s| s.1).collect();
        let wavelengths: Vec<f64> = samples.iter().map(|s| s.0).collect();
        let lo = wavelengths.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = wavelengths.iter().cloned().fold(0.0, f64::max);
        let fractional_width = (hi - lo) / centre;
        if fractional_width >= 2.0 {
            return Err(width_error(fractional_width).into());
        }
        Ok(Self {
            centre,
            fractional_width,
            wavelengths,
            weights: normalised(&weights)?,
            uniform: false,
        })
    }

    /// The centre (reference) wavelength, metres.
    pub fn centre(&self) -> f64 {
        self.centre
    }

    /// The fractional width `dlambda / lambda_ref` (for an explicit list, its span).
    pub fn fractional_width(&self) -> f64 {
        self.fractional_width
    }

    /// The sampled wavelengths, metres.
    pub fn wavelengths(&self) -> &[f64] {
        &self.wavelengths
    }

    /// The normalised weights (sum 1), one per wavelength.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// `(wavelength, weight)` pairs.
    pub fn samples(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.wavelengths
            .iter()
            .cloned()
            .zip(self.weights.iter().cloned())
    }

    /// The number of samples.
    pub fn len(&self) -> usize {
        self.wavelengths.len()
    }

    /// Never true (a bandpass has at least one sample); for clippy's `len` convention.
    pub fn is_empty(&self) -> bool {
        self.wavelengths.is_empty()
    }

    /// True for a single sample at the centre wavelength.
    pub fn is_monochromatic(&self) -> bool {
        self.len() == 1 && self.wavelengths[0] == self.centre
    }

    /// `(first wavelength, step)` when the samples are the uniform grid of
    /// [`Bandpass::uniform`] / [`Bandpass::weighted`] (a FITS `CRVAL3` / `CDELT3` axis),
    /// `None` for an explicit list.
    pub fn uniform_axis(&self) -> Option<(f64, f64)> {
        self.uniform.then(|| {
            (
                self.wavelengths[0],
                self.centre * self.fractional_width / self.len() as f64,
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_sample_is_the_centre_with_weight_one() {
        let b = Bandpass::uniform(1.6e-6, 0.2, 1).unwrap();
        assert_eq!(b.wavelengths(), &[1.6e-6]);
        assert_eq!(b.weights(), &[1.0]);
        assert!(b.is_monochromatic());
        assert_eq!(
            Bandpass::monochromatic(1.6e-6).unwrap().wavelengths(),
            &[1.6e-6]
        );
    }

    #[test]
    fn uniform_band_is_the_midpoints_of_equal_sub_bands() {
        let b = Bandpass::uniform(1.0e-6, 0.2, 4).unwrap();
        let want = [0.925e-6, 0.975e-6, 1.025e-6, 1.075e-6];
        for (l, w) in b.wavelengths().iter().zip(want) {
            assert!((l - w).abs() < 1e-18, "{l} {w}");
        }
        assert!(b.weights().iter().all(|&w| w == 0.25));
        let (start, step) = b.uniform_axis().unwrap();
        assert!((start - 0.925e-6).abs() < 1e-18 && (step - 0.05e-6).abs() < 1e-18);
        // An odd count has the centre itself in the middle.
        assert_eq!(
            Bandpass::uniform(1.0e-6, 0.1, 5).unwrap().wavelengths()[2],
            1.0e-6
        );
    }

    #[test]
    fn bad_input_names_the_field_and_its_range() {
        let msg = |r: Result<Bandpass>| r.unwrap_err().to_string();
        let m = msg(Bandpass::uniform(1e-6, 2.0, 3));
        assert!(
            m.contains("bandpass.fractional_width") && m.contains("[0, 2)"),
            "{m}"
        );
        let m = msg(Bandpass::uniform(1e-6, f64::NAN, 3));
        assert!(m.contains("bandpass.fractional_width"), "{m}");
        let m = msg(Bandpass::uniform(1e-6, 0.1, 0));
        assert!(m.contains("bandpass.samples") && m.contains("[1, "), "{m}");
        let m = msg(Bandpass::weighted(1e-6, 0.1, &[1.0, -1.0]));
        assert!(
            m.contains("bandpass.weights[1]") && m.contains(">= 0"),
            "{m}"
        );
        let m = msg(Bandpass::weighted(1e-6, 0.1, &[0.0, 0.0]));
        assert!(
            m.contains("bandpass.weights") && m.contains("positive"),
            "{m}"
        );
        let m = msg(Bandpass::explicit(1e-6, &[(1e-6, 1.0), (-1e-7, 1.0)]));
        assert!(m.contains("bandpass.wavelengths_m[1]"), "{m}");
        let m = msg(Bandpass::explicit(1e-6, &[]));
        assert!(m.contains("bandpass.wavelengths_m"), "{m}");
    }

    #[test]
    fn explicit_list_is_normalised_and_has_no_uniform_axis() {
        let b = Bandpass::explicit(1e-6, &[(0.9e-6, 1.0), (1.1e-6, 3.0)]).unwrap();
        assert_eq!(b.weights(), &[0.25, 0.75]);
        assert!((b.fractional_width() - 0.2).abs() < 1e-12);
        assert_eq!(b.uniform_axis(), None);
        assert!(!b.is_monochromatic());
    }
}
