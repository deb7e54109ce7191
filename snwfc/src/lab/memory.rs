//! Peak memory of the `lab` experiment (paper section 2.3), estimated from the config before
//! anything is allocated: the arrays the run holds at once at its largest stage, counted in the
//! code (listed in [`LabConfig::peak_memory_bytes`]).

use super::config::{LabConfig, UsedRule};
use crate::memory::{
    fft_workers, fits_write_bytes, image, line_png_bytes, png_render_bytes, tiles, write_buffers,
    C64, F64, PROCESS_BASELINE_BYTES,
};
use crate::null::NullConfig;

impl LabConfig {
    /// Peak memory of `snwfc lab` (a validated config), bytes. With `P` the camera's pupil,
    /// `N = P x beam_ratio` its image and an `N x N` f64 image of `8 N^2` bytes, held through
    /// the compute: the camera's grey pupil, its instrument's copy and the flat DM (three
    /// `P x P` f64) and the closed loop's two matrices ([`LabConfig::loop_bytes`]); the largest
    /// stage is one of
    /// - the closed loop's least squares ([`LabConfig::loop_bytes`]);
    /// - the last camera image while the first one's two images (and its per-wavelength images)
    ///   are kept: the instrument's band path (the DM's copy, `P x P` f64, and per wavelength
    ///   its buffers, [`LabBand::channels`]) and the intensity, then (the band path freed)
    ///   the intensity, the electrons and the two contrast images; with a band, the
    ///   per-wavelength images of both ([`LabBand::cube`] each);
    /// - the noiseless curves (Table 1's two cases at the camera's sampling, one after the
    ///   other, [`NullConfig::setup_bytes`], with a band its engines, [`LabBand::engines`])
    ///   with the run's four images and the two per-wavelength cubes kept;
    /// - once the run has returned, the writing stage: the four images, the two cubes and the
    ///   buffers of the files written at once ([`crate::memory::write_buffers`] of the four
    ///   images' and the two cubes' FITS, the two PNG views and the curves' plot);
    ///
    /// plus [`PROCESS_BASELINE_BYTES`].
    pub fn peak_memory_bytes(&self) -> u64 {
        let p = self.camera.pupil_pixels;
        let n = p * self.camera.beam_ratio.max(1);
        let band = self.band();
        let (held_loop, solve) = self.loop_bytes();
        let held = 3 * F64 * (p * p) as u64 + held_loop;
        let imaging = F64 * (p * p) as u64 + band.channels + image(n);
        let exposure = 2 * image(n) + 2 * band.cube + imaging.max(4 * image(n));
        let setup = self
            .curve_cases()
            .iter()
            .map(NullConfig::setup_bytes)
            .max()
            .unwrap_or(0);
        let kept = 4 * image(n) + 2 * band.cube;
        let curves = kept + setup + band.engines;
        // Four images' FITS, two PNG views, the curves' plot and, with a band, two cubes' FITS.
        let mut files = vec![fits_write_bytes((n * n) as u64); 4];
        files.extend([
            png_render_bytes(n, n),
            png_render_bytes(n, n),
            line_png_bytes(),
        ]);
        if band.cube > 0 {
            files.extend([fits_write_bytes(band.cube / F64); 2]);
        }
        let writing = kept + write_buffers(&files);
        PROCESS_BASELINE_BYTES + (held + solve.max(exposure).max(curves)).max(writing)
    }

    /// The closed loop's arrays, bytes: `(held, solve)`. With `S` used subapertures (`2 S`
    /// slopes) and `A` actuators, the loop holds the interaction matrix and the least-squares
    /// solution (`2 S x A` f64 each) through the run; while it solves (faer's thin SVD,
    /// `control::Reconstructor` with `Method::Svd`) it holds besides the matrix's copy, `U`
    /// (`2 S x k`, `k = min(2 S, A)`), `V` (`A x k`) and the SVD's workspace
    /// (`svd_scratch`), then the solution (`A x 2 S`).
    pub fn loop_bytes(&self) -> (u64, u64) {
        let w = &self.wfs;
        let criterion = match w.used {
            UsedRule::HalfIlluminated => wfs::UsedCriterion::IlluminatedFraction(0.5),
            UsedRule::CentreInside => wfs::UsedCriterion::CentreInside,
        };
        let (Ok(sensor), Ok(dm)) = (
            wfs::ShackHartmann::new(w.subapertures_across, criterion),
            self.build_dm(),
        ) else {
            return (0, 0);
        };
        let (rows, cols) = (2 * sensor.n_used(), dm.n_actuators());
        let k = rows.min(cols);
        let matrix = F64 * (rows * cols) as u64;
        let workspace = {
            use faer::linalg::svd::{svd_scratch, ComputeSvdVectors};
            let thin = ComputeSvdVectors::Thin;
            svd_scratch::<f64>(rows, cols, thin, thin, faer::Par::Seq, Default::default())
                .size_bytes() as u64
        };
        let factors = F64 * (rows * k + cols * k) as u64;
        (2 * matrix, matrix + factors + workspace.max(matrix))
    }

    /// Table 1's two cases at the camera's sampling, as the noiseless curves set them up
    /// ([`crate::lab::noiseless_curves`]).
    fn curve_cases(&self) -> [NullConfig; 2] {
        let n = self.camera.pupil_pixels * self.camera.beam_ratio.max(1);
        [NullConfig::airy_ring(), NullConfig::dark_ring()].map(|base| NullConfig {
            image_size: n,
            beam_ratio: self.camera.beam_ratio as f64,
            ..base
        })
    }

    /// The arrays of the band path ([`LabBand`]: one wavelength without a `[bandpass]`, no
    /// cube and no engines), each wavelength `lambda_k` at its own sizes: its FFT padding `M_k = round(N lambda_k / lambda_ref)`
    /// ([`optics_core::Polychromatic`]'s snapped plans; the propagated wavelength is
    /// `lambda_ref M_k / N`, so `s_k = N / M_k`) and its Jacobi-Anger order `n_k`
    /// ([`crate::null::jacobi_anger_order`] of `a0 s_k`).
    ///
    /// Measured (`apps/tests/memory.rs`): within 10% at 1, 5 and 9 samples of
    /// `configs/lab-broadband.toml`.
    pub fn band(&self) -> LabBand {
        let p = self.camera.pupil_pixels;
        let n = p * self.camera.beam_ratio.max(1);
        let channel = |m: usize| 2 * C64 * (p * p) as u64 + tiles(p, m.max(n)) + fft_workers(m);
        let band = match crate::null::optional_bandpass(&self.bandpass, self.wavelength_m.get()) {
            Ok(Some(b)) => b,
            _ => {
                return LabBand {
                    channels: channel(n),
                    ..LabBand::default()
                }
            }
        };
        let centre = band.centre();
        let paddings: Vec<usize> = band
            .wavelengths()
            .iter()
            .map(|&l| ((n as f64 * l / centre).round() as usize).max(p))
            .collect();
        let scales: Vec<f64> = band
            .wavelengths()
            .iter()
            .zip(&paddings)
            .map(|(&l, &m)| {
                if l == centre {
                    1.0
                } else {
                    n as f64 / m as f64
                }
            })
            .collect();
        let samples = paddings.len() as u64;
        let channels = paddings.iter().map(|&m| channel(m)).sum();
        let engines = if samples == 1 {
            0
        } else {
            self.curve_engines(p, &scales)
        };
        let cube = if samples > 1 { samples * image(n) } else { 0 };
        LabBand {
            channels,
            cube,
            engines,
        }
    }

    /// [`LabBand::engines`] for the band's phase scales `scales` on a `p`-pixel pupil.
    fn curve_engines(&self, p: usize, scales: &[f64]) -> u64 {
        let q = self.camera.beam_ratio.max(1) as f64;
        self.curve_cases()
            .iter()
            .map(|c| {
                let disc = optics_core::disc_points((0.0, 0.0), c.disc_radius_lambda_d, 1.0 / q);
                let a0 =
                    crate::null::bessel_amplitude(c.spot.amplitude_rad, c.speckle.amplitude_rad)
                        .unwrap_or(0.0);
                let points = scales.iter().map(|&s| {
                    let order = crate::null::jacobi_anger_order(a0 * s) as u64;
                    (3 + disc.len() as u64) * (2 * (order + 2) + 1)
                });
                let kept: u64 = points.clone().map(|k| C64 * k).sum();
                let making = points
                    .map(|k| C64 * (p * p) as u64 + 3 * C64 * p as u64 * k)
                    .max()
                    .unwrap_or(0);
                kept + making
            })
            .max()
            .unwrap_or(0)
    }
}

/// The arrays a lab `[bandpass]` adds to the stages of [`LabConfig::peak_memory_bytes`],
/// bytes ([`LabConfig::band`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LabBand {
    /// The band path's buffers while an image is made (the instrument's
    /// [`crate::instrument::BandScratch`]), per wavelength: the entrance and pupil fields (two
    /// `P x P` c64), the FFT's intermediate (`P x max(M_k, N)` c64, its intensity scratch) and
    /// its workers' buffers (two a thread: a 128-column block and RustFFT's scratch), all made before the band is
    /// imaged (its wavelengths in parallel).
    pub channels: u64,
    /// One image's per-wavelength images (`samples` `N x N` f64; none for a single sample):
    /// the run keeps two, before and after, and writes them as two FITS cubes.
    pub cube: u64,
    /// The noiseless curves' broadband engine of the larger of Table 1's two cases (none for a
    /// one-sample band, whose curve is the monochromatic one): per
    /// wavelength its coefficients at `K_k = (3 + disc) (2 (n_k + 2) + 1)` points (`K_k` c64,
    /// held while the curve is computed), and while one wavelength's are made its spot +
    /// speckle field (`P x P` c64) and its focal-point kernels `K_x^T`, `K_y` and `E K_x^T`
    /// (three `P x K_k` c64, freed before the next wavelength's).
    pub engines: u64,
}
