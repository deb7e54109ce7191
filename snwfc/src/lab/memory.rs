//! Peak memory of the `lab` experiment (paper section 2.3), estimated from the config before
//! anything is allocated: the arrays the run holds at once at its largest stage, counted in the
//! code (listed in [`LabConfig::peak_memory_bytes`]).

use super::config::{LabConfig, UsedRule};
use crate::memory::{
    gemm_packing_bytes, image, image_writes, tiles, C64, F64, PROCESS_BASELINE_BYTES,
};
use crate::null::NullConfig;

impl LabConfig {
    /// Peak memory of `snwfc lab` (a validated config), bytes. With `P` the camera's pupil,
    /// `N = P x beam_ratio` its image and an `N x N` f64 image of `8 N^2` bytes, held through
    /// the run: the camera's grey pupil (`P x P` f64) and the closed loop's two matrices
    /// ([`LabConfig::loop_bytes`]); the largest stage is one of
    /// - the closed loop's least squares ([`LabConfig::loop_bytes`]);
    /// - the last camera image while the first one's two images are kept: the pupil field
    ///   (`P x P` c64), the FFT's `P x N` intermediate, the intensity, the electrons and the
    ///   two contrast images;
    /// - the noiseless curves (Table 1's two cases at the camera's sampling, one after the
    ///   other, [`NullConfig::setup_bytes`]) with the run's four images kept;
    /// - the writing stage: the four images and one file's bytes per core (the larger of an
    ///   image's FITS and its PNG rendering, [`crate::memory::write_buffers`]);
    ///
    /// plus [`PROCESS_BASELINE_BYTES`]. With a `[bandpass]`, the band's arrays at their actual
    /// sizes ([`LabConfig::band_bytes`]) are added.
    pub fn peak_memory_bytes(&self) -> u64 {
        let p = self.camera.pupil_pixels;
        let n = p * self.camera.beam_ratio.max(1);
        let (held_loop, solve) = self.loop_bytes();
        let held = F64 * (p * p) as u64 + held_loop;
        let exposure = 2 * image(n) + C64 * (p * p) as u64 + tiles(p, n) + 4 * image(n);
        let curves = self
            .curve_cases()
            .iter()
            .map(NullConfig::setup_bytes)
            .max()
            .unwrap_or(0);
        let kept = 4 * image(n);
        let last = exposure.max(kept + curves.max(image_writes(n)));
        PROCESS_BASELINE_BYTES + held + solve.max(last) + self.band_bytes()
    }

    /// The closed loop's arrays, bytes: `(held, solve)`. With `S` used subapertures (`2 S`
    /// slopes) and `A` actuators, the loop holds the interaction matrix and the least-squares
    /// solution (`2 S x A` f64 each) through the run, and the packing buffer its products
    /// left ([`gemm_packing_bytes`], one thread); while it solves (faer's thin SVD,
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
        let packing = gemm_packing_bytes(rows, cols, 1);
        let workspace = {
            use faer::linalg::svd::{svd_scratch, ComputeSvdVectors};
            let thin = ComputeSvdVectors::Thin;
            svd_scratch::<f64>(rows, cols, thin, thin, faer::Par::Seq, Default::default())
                .size_bytes() as u64
        };
        let factors = F64 * (rows * k + cols * k) as u64;
        (
            2 * matrix + packing,
            matrix + factors + workspace.max(matrix),
        )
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

    /// What a `[bandpass]` adds to [`LabConfig::peak_memory_bytes`], bytes (0 without one),
    /// each wavelength `lambda_k` at its own sizes: its FFT padding `M_k = round(N lambda_k /
    /// lambda_ref)` ([`optics_core::Polychromatic`]'s snapped plans; the propagated wavelength
    /// is `lambda_ref M_k / N`, so `s_k = N / M_k`) and its Jacobi-Anger order `n_k`
    /// ([`crate::null::jacobi_anger_order`] of `a0 s_k`), summed over the band:
    /// - the camera's plans: one intensity scratch per wavelength (the `P x max(M_k, N)` c64
    ///   intermediate), and an image of the band (every wavelength's `N x N` f64 image, the sum
    ///   and one more scratch);
    /// - the noiseless curves' broadband engines (the larger of Table 1's two cases): per
    ///   wavelength the focal-point kernels `K_x^T`, `K_y` and `E K_x^T` of its `K_k = (3 +
    ///   disc) (2 (n_k + 2) + 1)` points (three `P x K_k` c64). They are built one after the
    ///   other and freed; counted summed, an upper bound on what the allocator keeps;
    /// - with more than one wavelength, the per-wavelength noiseless cubes before and after
    ///   (`2 x samples` `N x N` f64) and one cube's FITS buffer when they are written.
    ///
    /// [`LabConfig::peak_memory_bytes`] with this term over the measured maximum resident set
    /// (`/usr/bin/time -v`) of `configs/lab-broadband.toml` (128 px, 10% band): 0.82 at 1
    /// sample (30.5 MiB against 37.4), 1.05 at 2, 0.98 at 3, 0.96 at 5 (85.8 against 89.3) and
    /// 1.10 at 9 (134.9 against 122.8); the estimate grows by 13.1 MiB per added wavelength,
    /// the measured peak by 10.7 (`apps/tests/memory.rs` holds it within 1.5x at 1, 5 and 9).
    pub fn band_bytes(&self) -> u64 {
        let band = match crate::null::optional_bandpass(&self.bandpass, self.wavelength_m.get()) {
            Ok(Some(b)) => b,
            _ => return 0,
        };
        let p = self.camera.pupil_pixels;
        let n = p * self.camera.beam_ratio.max(1);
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
        let plans: u64 = paddings.iter().map(|&m| tiles(p, m.max(n))).sum();
        let largest = paddings
            .iter()
            .map(|&m| tiles(p, m.max(n)))
            .max()
            .unwrap_or(0);
        let camera = plans + (samples + 1) * image(n) + largest;
        let q = self.camera.beam_ratio.max(1) as f64;
        let engines = self
            .curve_cases()
            .iter()
            .map(|c| {
                let disc = optics_core::disc_points((0.0, 0.0), c.disc_radius_lambda_d, 1.0 / q);
                let a0 =
                    crate::null::bessel_amplitude(c.spot.amplitude_rad, c.speckle.amplitude_rad)
                        .unwrap_or(0.0);
                scales
                    .iter()
                    .map(|&s| {
                        let order = crate::null::jacobi_anger_order(a0 * s) as u64;
                        let points = (3 + disc.len() as u64) * (2 * (order + 2) + 1);
                        3 * C64 * p as u64 * points
                    })
                    .sum::<u64>()
            })
            .max()
            .unwrap_or(0);
        let cubes = if samples > 1 {
            (2 * samples + samples) * image(n)
        } else {
            0
        };
        camera + engines + cubes
    }
}
