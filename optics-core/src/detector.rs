//! A science-camera detector model (paper section 2.3, Fig. 4: "the images are
//! background/dark-subtracted, hence the negative contrast scale").
//!
//! An exposure of a noiseless image `I` (any units, `I >= 0`) with `flux` photo-electrons in the
//! whole image gives, per pixel,
//!
//! `raw = Poisson(flux I / sum(I) + background + dark) + Normal(0, read_noise^2)`,
//!
//! and a master calibration frame, the mean of `calibration_frames` exposures with the source
//! off, `master = Poisson(n (background + dark)) / n + Normal(0, read_noise^2 / n)` (the sum of
//! `n` Poisson variables is Poisson, so this draws the mean of `n` frames exactly). The model
//! returns `raw - master`: zero-mean noise where there is no light, hence negative pixels. The
//! noise floor of a dark pixel is
//!
//! `sigma_floor = sqrt((background + dark + read_noise^2) (1 + 1/n))` electrons,
//!
//! and in contrast units `sigma_floor / peak` ([`Detector::floor_contrast`]). Randomness comes
//! only from the caller's seeded generator (ChaCha8 by convention): same seed, same bytes.

use crate::error::{check_non_negative, check_range, check_size, Result};
use ndarray::Array2;
use rand::Rng;
use rand_distr::{Distribution, Normal, Poisson};

/// Detector parameters and the exposure model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detector {
    flux: f64,
    read_noise: f64,
    dark: f64,
    background: f64,
    calibration_frames: usize,
}

impl Detector {
    /// A detector with `flux` photo-electrons per exposure in the whole image (> 0), read noise
    /// (electrons rms per pixel, >= 0), dark current and sky/bench background (electrons per
    /// pixel per exposure, >= 0), and the number of frames averaged in the subtracted master
    /// dark + background (1..=100000).
    pub fn new(
        flux: f64,
        read_noise: f64,
        dark: f64,
        background: f64,
        calibration_frames: usize,
    ) -> Result<Self> {
        check_range("flux", flux, f64::MIN_POSITIVE, 1e18)?;
        check_non_negative("read_noise", read_noise)?;
        check_non_negative("dark", dark)?;
        check_non_negative("background", background)?;
        check_size("calibration_frames", calibration_frames, 1, 100_000)?;
        Ok(Self {
            flux,
            read_noise,
            dark,
            background,
            calibration_frames,
        })
    }

    /// Photo-electrons per exposure in the whole image.
    pub fn flux(&self) -> f64 {
        self.flux
    }

    /// Read noise, electrons rms.
    pub fn read_noise(&self) -> f64 {
        self.read_noise
    }

    /// Dark current, electrons per pixel per exposure.
    pub fn dark(&self) -> f64 {
        self.dark
    }

    /// Background, electrons per pixel per exposure.
    pub fn background(&self) -> f64 {
        self.background
    }

    /// Frames averaged in the master calibration frame.
    pub fn calibration_frames(&self) -> usize {
        self.calibration_frames
    }

    /// Standard deviation (electrons) of a calibrated pixel that received `signal` electrons.
    pub fn sigma(&self, signal: f64) -> f64 {
        let dark_var = self.background + self.dark + self.read_noise * self.read_noise;
        (signal.max(0.0) + dark_var * (1.0 + 1.0 / self.calibration_frames as f64)).sqrt()
    }

    /// The noise floor of a dark pixel in contrast units, for a peak of `peak_fraction` of the
    /// flux in the brightest pixel: `sigma(0) / (flux peak_fraction)`.
    pub fn floor_contrast(&self, peak_fraction: f64) -> f64 {
        self.sigma(0.0) / (self.flux * peak_fraction)
    }

    /// One calibrated pixel that receives `electrons` of signal on average.
    pub fn expose_value<R: Rng>(&self, electrons: f64, rng: &mut R) -> f64 {
        let sky = self.background + self.dark;
        let n = self.calibration_frames as f64;
        let raw = poisson(electrons.max(0.0) + sky, rng) + gauss(self.read_noise, rng);
        let master = poisson(n * sky, rng) / n + gauss(self.read_noise / n.sqrt(), rng);
        raw - master
    }

    /// Calibrated pixels for noiseless intensities `values` of an image whose total intensity
    /// is `total` (same units): pixel `k` receives `flux values[k] / total` electrons.
    pub fn expose_pixels<R: Rng>(&self, values: &[f64], total: f64, rng: &mut R) -> Vec<f64> {
        values
            .iter()
            .map(|v| self.expose_value(self.flux * v / total, rng))
            .collect()
    }

    /// A calibrated exposure (electrons) of the noiseless image `intensity`, pixel by pixel in
    /// row-major order (so the result depends only on the generator's state).
    pub fn expose<R: Rng>(&self, intensity: &Array2<f64>, rng: &mut R) -> Array2<f64> {
        let total: f64 = intensity.sum();
        let scale = if total > 0.0 { self.flux / total } else { 0.0 };
        intensity.mapv(|v| self.expose_value(v * scale, rng))
    }
}

fn poisson<R: Rng>(mean: f64, rng: &mut R) -> f64 {
    if mean <= 0.0 {
        return 0.0;
    }
    match Poisson::new(mean) {
        Ok(d) => d.sample(rng),
        Err(_) => mean,
    }
}

fn gauss<R: Rng>(sigma: f64, rng: &mut R) -> f64 {
    if sigma <= 0.0 {
        return 0.0;
    }
    match Normal::new(0.0, sigma) {
        Ok(d) => d.sample(rng),
        Err(_) => 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn dark_pixels_are_zero_mean_with_the_predicted_floor() {
        let d = Detector::new(1e6, 5.0, 2.0, 20.0, 4).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let n = 40_000;
        let v: Vec<f64> = (0..n).map(|_| d.expose_value(0.0, &mut rng)).collect();
        let mean = v.iter().sum::<f64>() / n as f64;
        let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
        assert!(
            mean.abs() < 5.0 * d.sigma(0.0) / (n as f64).sqrt(),
            "mean {mean}"
        );
        assert!(
            (sd / d.sigma(0.0) - 1.0).abs() < 0.02,
            "sd {sd} vs {}",
            d.sigma(0.0)
        );
        assert!(
            v.iter().any(|x| *x < 0.0),
            "subtraction must give negative pixels"
        );
    }

    #[test]
    fn bright_pixels_follow_photon_noise_and_flux() {
        let d = Detector::new(1e6, 0.0, 0.0, 0.0, 1).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let img = Array2::from_shape_fn((4, 4), |(r, c)| if (r, c) == (1, 2) { 3.0 } else { 1.0 });
        let e = d.expose(&img, &mut rng);
        // 3/18 of the flux in the bright pixel, within 5 sigma of Poisson noise.
        let expect = 1e6 * 3.0 / 18.0;
        assert!((e[[1, 2]] - expect).abs() < 5.0 * expect.sqrt());
        // Same seed, same bytes.
        let again = d.expose(&img, &mut ChaCha8Rng::seed_from_u64(9));
        assert_eq!(e, again);
    }

    #[test]
    fn bad_parameters_name_the_field() {
        let e = Detector::new(-1.0, 1.0, 0.0, 0.0, 1)
            .unwrap_err()
            .to_string();
        assert!(e.contains("flux"), "{e}");
        assert!(Detector::new(1.0, -1.0, 0.0, 0.0, 1).is_err());
        assert!(Detector::new(1.0, 1.0, f64::NAN, 0.0, 1).is_err());
        assert!(Detector::new(1.0, 1.0, 0.0, 0.0, 0).is_err());
    }
}
