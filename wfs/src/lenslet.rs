//! The Shack-Hartmann as an imaging sensor: each lenslet forms a spot from its subaperture's
//! field, and the slope is the spot's centre of gravity (paper section 2.3: the HASO measures
//! eq. 4's mean gradient this way).
//!
//! For subaperture `i` with the pupil field `E = A exp(i Phi)` sampled on `m x m` pixels, the
//! lenslet focal field is the Fraunhofer transform in the convention of `optics-core`,
//! `F(u, v) = sum E(x, y) exp(-2 pi i (u x + v y))`, evaluated as a small matrix Fourier
//! transform on a `K x K` window of focal pixels of `1/q` lambda/d (`u` in cycles per D; one
//! lambda/d is `N` cycles per D). A tilt `Phi = g x` moves the spot to `u = g / 2 pi`, so the
//! slope estimate is `2 pi` times the intensity centroid. Centre-of-gravity centroiding over a
//! finite window underestimates large displacements slightly (the spot's wings are cut); the
//! tests bound this for the lab's regime.
//!
//! **Noise** ([`LensletNoise`]): each spot holds `photons` photo-electrons (times the
//! subaperture's illuminated fraction), distributed over the window in proportion to the
//! noiseless intensity; each pixel gets Poisson noise plus Gaussian read noise, negative pixels
//! are set to 0 before centroiding. Seeded (ChaCha8): same seed, same slopes.

use crate::error::{Error, Result};
use crate::shack_hartmann::{ShackHartmann, Slopes};
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::error::{check, check_range, check_size, ParamError};
use rand::Rng;
use rand_distr::{Distribution, Normal, Poisson};
use std::f64::consts::PI;

/// Photon and read noise of the lenslet detector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LensletNoise {
    /// Photo-electrons per fully illuminated subaperture and frame (> 0).
    pub photons: f64,
    /// Read noise, electrons rms per pixel (>= 0).
    pub read_noise: f64,
}

impl LensletNoise {
    /// Validated noise parameters.
    pub fn new(photons: f64, read_noise: f64) -> Result<Self> {
        check_range("photons per subaperture", photons, 1e-300, 1e15)?;
        check_range("read_noise", read_noise, 0.0, 1e6)?;
        Ok(Self {
            photons,
            read_noise,
        })
    }
}

/// Lenslet spots by MFT on each subaperture and centre-of-gravity centroiding.
#[derive(Debug, Clone)]
pub struct LensletImager {
    sensor: ShackHartmann,
    samples: usize,
    window: usize,
    /// Focal coordinate of each window pixel, cycles per D.
    u: Vec<f64>,
    /// `kernel[k][j] = exp(-2 pi i u_k x_j)`, `x_j` from the subaperture centre.
    kernel: Array2<Complex64>,
}

impl LensletImager {
    /// `samples` pupil pixels per subaperture side (2..=64), `oversampling` focal pixels per
    /// lambda/d (1..=16), a centroid window of `window` pixels across (2..=256).
    pub fn new(
        sensor: &ShackHartmann,
        samples: usize,
        oversampling: usize,
        window: usize,
    ) -> Result<Self> {
        check_size("pupil samples per subaperture", samples, 2, 64)?;
        check_size("focal pixels per lambda/d", oversampling, 1, 16)?;
        check(
            "centroid window",
            window,
            (2..=256).contains(&window),
            "an integer in [2, 256] pixels",
        )?;
        let n = sensor.n_across() as f64;
        let du = n / oversampling as f64;
        let u: Vec<f64> = (0..window)
            .map(|k| (k as f64 - (window as f64 - 1.0) / 2.0) * du)
            .collect();
        let dx = 1.0 / (n * samples as f64);
        let kernel = Array2::from_shape_fn((window, samples), |(k, j)| {
            let x = (j as f64 + 0.5 - samples as f64 / 2.0) * dx;
            Complex64::from_polar(1.0, -2.0 * PI * u[k] * x)
        });
        Ok(Self {
            sensor: sensor.clone(),
            samples,
            window,
            u,
            kernel,
        })
    }

    /// Pupil pixels across the whole sensor (`N * samples`): the side of the maps to pass.
    pub fn pupil_pixels(&self) -> usize {
        self.sensor.n_across() * self.samples
    }

    /// The spot intensity (noiseless, arbitrary units) of used subaperture `i`, `[v, u]`.
    pub fn spot(&self, i: usize, amplitude: &Array2<f64>, phase: &Array2<f64>) -> Array2<f64> {
        let m = self.samples;
        let (r, c) = self.sensor.index(i);
        let block = Array2::from_shape_fn((m, m), |(a, b)| {
            let (y, x) = (r * m + a, c * m + b);
            Complex64::from_polar(amplitude[[y, x]], phase[[y, x]])
        });
        // F = K E K^T (rows v, columns u).
        let f = self.kernel.dot(&block).dot(&self.kernel.t());
        f.mapv(|z| z.norm_sqr())
    }

    /// Noiseless centroid slopes ([`LensletImager::slopes`] without noise).
    pub fn slopes_noiseless(&self, amplitude: &Array2<f64>, phase: &Array2<f64>) -> Result<Slopes> {
        self.slopes::<rand_chacha::ChaCha8Rng>(amplitude, phase, None)
    }

    /// Slopes (radians per D) by centroiding every used subaperture's spot; `amplitude` and
    /// `phase` are `pupil_pixels()` square maps on `Grid::pupil_across(pupil_pixels())`
    /// (rows = y up). With `noise`, each spot is a noisy frame drawn from `rng`.
    pub fn slopes<R: Rng>(
        &self,
        amplitude: &Array2<f64>,
        phase: &Array2<f64>,
        noise: Option<(&LensletNoise, &mut R)>,
    ) -> Result<Slopes> {
        let p = self.pupil_pixels();
        for (what, a) in [
            ("lenslet amplitude map", amplitude),
            ("lenslet phase map", phase),
        ] {
            if a.dim() != (p, p) {
                return Err(Error::Shape {
                    what,
                    expected: format!("{p} x {p}"),
                    found: format!("{} x {}", a.nrows(), a.ncols()),
                });
            }
        }
        let mut out = Slopes::zeros(self.sensor.n_used());
        let mut noise = noise;
        let read = match &noise {
            Some((n, _)) if n.read_noise > 0.0 => {
                Some(Normal::new(0.0, n.read_noise).map_err(|e| {
                    ParamError::new(
                        "read_noise",
                        n.read_noise,
                        format!("a valid standard deviation ({e})"),
                    )
                })?)
            }
            _ => None,
        };
        for i in 0..self.sensor.n_used() {
            let mut img = self.spot(i, amplitude, phase);
            if let Some((n, rng)) = noise.as_mut() {
                let total: f64 = img.sum();
                let flux = n.photons * self.sensor.illuminated_fraction(i);
                for v in img.iter_mut() {
                    let mean = if total > 0.0 { flux * *v / total } else { 0.0 };
                    let mut e = if mean > 0.0 {
                        Poisson::new(mean).map(|d| d.sample(*rng)).unwrap_or(mean)
                    } else {
                        0.0
                    };
                    if let Some(r) = read {
                        e += r.sample(*rng);
                    }
                    *v = e.max(0.0);
                }
            }
            let (mut s, mut su, mut sv) = (0.0, 0.0, 0.0);
            for ((kv, ku), &v) in img.indexed_iter() {
                s += v;
                su += v * self.u[ku];
                sv += v * self.u[kv];
            }
            if s > 0.0 {
                out.x[i] = 2.0 * PI * su / s;
                out.y[i] = 2.0 * PI * sv / s;
            }
        }
        debug_assert_eq!(self.window, self.u.len());
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shack_hartmann::{rms, UsedCriterion};
    use rand::SeedableRng;

    fn tilt_maps(im: &LensletImager, gx: f64, gy: f64) -> (Array2<f64>, Array2<f64>) {
        let p = im.pupil_pixels();
        let a = Array2::from_elem((p, p), 1.0);
        let ph = Array2::from_shape_fn((p, p), |(r, c)| {
            let (x, y) = ((c as f64 + 0.5) / p as f64, (r as f64 + 0.5) / p as f64);
            gx * x + gy * y
        });
        (a, ph)
    }

    #[test]
    fn centroid_of_a_small_tilt_is_its_slope() {
        let s = ShackHartmann::new(9, UsedCriterion::default()).unwrap();
        let im = LensletImager::new(&s, 8, 4, 32).unwrap();
        // 0.1 lambda/d of spot motion: g = 2 pi 0.1 N.
        let (gx, gy) = (2.0 * PI * 0.1 * 9.0, -2.0 * PI * 0.05 * 9.0);
        let (a, ph) = tilt_maps(&im, gx, gy);
        let sl = im.slopes::<rand_chacha::ChaCha8Rng>(&a, &ph, None).unwrap();
        for i in 0..s.n_used() {
            assert!(
                (sl.x[i] - gx).abs() < 0.05 * gx.abs(),
                "{} vs {gx}",
                sl.x[i]
            );
            assert!(
                (sl.y[i] - gy).abs() < 0.05 * gy.abs(),
                "{} vs {gy}",
                sl.y[i]
            );
        }
    }

    #[test]
    fn photon_noise_falls_with_flux_and_is_seeded() {
        let s = ShackHartmann::new(9, UsedCriterion::default()).unwrap();
        let im = LensletImager::new(&s, 8, 4, 16).unwrap();
        let (a, ph) = tilt_maps(&im, 0.0, 0.0);
        let run = |photons: f64, seed: u64| {
            let n = LensletNoise::new(photons, 1.0).unwrap();
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            im.slopes(&a, &ph, Some((&n, &mut rng))).unwrap()
        };
        let lo = rms(&run(1e3, 3).to_vector());
        let hi = rms(&run(1e5, 3).to_vector());
        assert!(
            hi < 0.3 * lo,
            "noise rms {hi} at 1e5 photons vs {lo} at 1e3"
        );
        assert_eq!(run(1e3, 7), run(1e3, 7));
        assert!(LensletNoise::new(-1.0, 0.0).is_err());
    }
}
