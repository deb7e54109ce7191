//! Peak-memory estimates of the experiments, from the config alone, and the refusal
//! when a run would not fit.
//!
//! A large allocation that fails aborts the process, so every experiment estimates its peak
//! before it allocates: each estimate is the sum of the arrays the run holds at once at its
//! largest stage, counted in the code (named in each function's docs), plus
//! [`PROCESS_BASELINE_BYTES`]. The estimates are reported as `peak_memory_estimate_bytes` in
//! each `summary.json`; a test compares them with the measured peak resident set of the binary
//! (within 1.5x at two sizes of `null` and `scc`).
//!
//! Per-thread buffers are counted for every core ([`std::thread::available_parallelism`],
//! rayon's default pool), so the estimate does not change with `RAYON_NUM_THREADS` (the
//! summary stays the same bytes) and bounds a run on fewer threads.

use crate::error::Result;
use crate::lab::LabConfig;
use crate::null::NullConfig;
use crate::psf::PsfConfig;
use crate::super_nyquist::SccConfig;
use dm::{FourierModeSet, SineWave};
use optics_core::Grid;
use scc::{HalfDarkHole, Region};

pub use coronagraph::memory::{screen_bytes, PROCESS_BASELINE_BYTES};

/// Bytes of one `f64`.
const F64: u64 = 8;
/// Bytes of one `Complex64`.
const C64: u64 = 16;

/// The cores rayon's default pool uses.
pub fn threads() -> u64 {
    std::thread::available_parallelism().map_or(1, |n| n.get() as u64)
}

/// The write buffers of the writing stage: the `snwfc` binary writes a run's files in
/// parallel (one rayon task per file), so up to one encoded file per core is in memory at once, each at most `largest` bytes (the largest artefact's FITS or
/// `.npy` bytes). Measured: with 2 threads `snwfc coronagraph` peaked 23 MB above its 1-thread
/// run (121 against 98 MB, `configs/gpi-aplc.toml`).
pub fn write_buffers(largest: u64) -> u64 {
    threads() * largest
}

/// Bytes of rendering one image PNG of a `rows x cols` image (the `snwfc` binary's image
/// plots): the RGB canvas (the plot side `s = clamp(max(rows, cols), 560, 800)` plus 240 x 90
/// pixels of axes and colour bar), its copy handed to the encoder, and the plot area's bitmap
/// (at most `s x s` RGB). A run's writing stage holds one per core ([`write_buffers`]) where
/// its PNGs are the largest files.
pub fn png_render_bytes(rows: usize, cols: usize) -> u64 {
    let side = rows.max(cols).clamp(560, 800) as u64;
    3 * (2 * (side + 240) * (side + 90) + side * side)
}

/// The refusal when `estimate` exceeds `limit_bytes`: the configuration error that
/// `validate()` returns, naming the parameters to reduce (`reduce`) and the limit's source.
pub fn check_peak(estimate: u64, limit_bytes: u64, limit_source: &str, reduce: &str) -> Result<()> {
    match coronagraph::memory::memory_refusal(estimate, limit_bytes, limit_source, reduce) {
        None => Ok(()),
        Some(e) => Err(e.into()),
    }
}

/// An `n x n` image of `f64`.
fn image(n: usize) -> u64 {
    F64 * (n as u64) * (n as u64)
}

/// The FFT propagator's `P x N` intermediate (optics-core `FftScratch::tiles`).
fn tiles(p: usize, n: usize) -> u64 {
    C64 * p as u64 * n as u64
}

impl NullConfig {
    /// Columns of the nulling engine's focal-point kernels: the axis, the point, its pixel and
    /// the disc points, each shifted by `n k_anti` for `|n| <= n_max + 2`, with `n_max` from
    /// the truncation [`crate::null::NullSetup::new`] uses ([`crate::null::jacobi_anger_order`]
    /// at the Bessel start, which eq. 1's start is within a few percent of).
    pub fn engine_points(&self) -> u64 {
        self.engine_points_at(1.0)
    }

    /// [`NullConfig::engine_points`] of the engine at the wavelength `lambda_ref / scale`,
    /// where the anti-speckle's amplitude is `scale` times larger.
    fn engine_points_at(&self, scale: f64) -> u64 {
        let q = self.beam_ratio;
        let disc = optics_core::disc_points((0.0, 0.0), self.disc_radius_lambda_d, 1.0 / q).len();
        let a0 = crate::null::bessel_amplitude(self.spot.amplitude_rad, self.speckle.amplitude_rad)
            .unwrap_or(0.0);
        let n_max = crate::null::jacobi_anger_order(a0 * self.scan.fudge_max * scale);
        ((3 + disc) * (2 * (n_max as usize + 2) + 1)) as u64
    }

    /// The setup stage's largest arrays: the grey pupil (f64), the spot+speckle field (c64) and
    /// the engine's focal-point kernels (`K_x^T`, `K_y` and the product `E K_x^T`: three
    /// `P x K` c64 for the [`NullConfig::engine_points`] `K`).
    pub fn setup_bytes(&self) -> u64 {
        let p = (self.image_size as f64 / self.beam_ratio).round() as u64;
        (F64 + C64) * p * p + 3 * C64 * p * self.engine_points()
    }

    /// Peak memory of `snwfc null` (a validated config), bytes: the largest of
    /// - the setup stage ([`NullConfig::setup_bytes`]);
    /// - the images stage: the grey pupil (f64) and the spot+speckle field (c64) of the setup,
    ///   the pupil field with the anti-speckle (c64), the FFT's `P x N` intermediate (c64) and
    ///   the two `N x N` images (f64);
    /// - the writing stage: the two images and one file's bytes per core
    ///   ([`write_buffers`]);
    /// - with a `[bandpass]`, the images stage adds every wavelength's plan and one MFT
    ///   propagation;
    ///
    /// plus [`PROCESS_BASELINE_BYTES`].
    pub fn peak_memory_bytes(&self) -> u64 {
        let n = self.image_size;
        let p = (n as f64 / self.beam_ratio).round() as usize;
        let pupil = (p * p) as u64;
        let images = (F64 + 2 * C64) * pupil + tiles(p, n) + 2 * image(n);
        let writing = 2 * image(n) + write_buffers(image(n).max(png_render_bytes(n, n)));
        // A band: the images stage holds every wavelength's plan (an MFT: four `N x P` c64) and
        // one MFT propagation (two `N x P` products, the `N x N` c64 field) at a time; the
        // per-wavelength engines are built one after the other, the largest at the shortest
        // wavelength (its anti-speckle `lambda_ref / lambda` times the centre's), beside the
        // setup's pupil and field.
        let band = crate::null::optional_bandpass(&self.bandpass, self.wavelength_m.get())
            .ok()
            .flatten();
        let samples = band.as_ref().map_or(0, |b| b.len() as u64);
        let np = (n * p) as u64;
        let (band, engines) = match band {
            None => (0, 0),
            Some(b) => {
                let shortest = b
                    .wavelengths()
                    .iter()
                    .copied()
                    .fold(f64::INFINITY, f64::min);
                let scale = (b.centre() / shortest).max(1.0);
                let engine =
                    (F64 + C64) * pupil + 3 * C64 * p as u64 * self.engine_points_at(scale);
                (
                    samples * 4 * C64 * np + 2 * C64 * np + C64 * (n * n) as u64,
                    engine,
                )
            }
        };
        PROCESS_BASELINE_BYTES
            + self
                .setup_bytes()
                .max(engines)
                .max(images + band)
                .max(writing)
    }
}

impl PsfConfig {
    /// Peak memory of `snwfc psf` (a validated config), bytes: the larger of the FFT stage (the
    /// grey pupil, the pupil field, the FFT's `P x N` intermediate and the image) and the
    /// writing stage (the intensity and contrast images and one file's bytes per core,
    /// [`write_buffers`]), plus
    /// [`PROCESS_BASELINE_BYTES`]; with a `[bandpass]`, the per-wavelength plans, one
    /// propagation and the cube (counted in the code).
    pub fn peak_memory_bytes(&self) -> u64 {
        let n = self.image_size;
        let p = (n as f64 / self.beam_ratio).round() as usize;
        let pupil = (p * p) as u64;
        let fft = (F64 + C64) * pupil + tiles(p, n) + image(n);
        let writing = 2 * image(n) + write_buffers(image(n).max(png_render_bytes(n, n)));
        let samples = crate::null::optional_bandpass(&self.bandpass, self.wavelength_m.get())
            .ok()
            .flatten()
            .map_or(0, |b| b.len() as u64);
        if samples == 0 {
            return PROCESS_BASELINE_BYTES + fft.max(writing);
        }
        // A band: every wavelength's plan is held (an MFT keeps four `N x P` c64 matrices), one
        // wavelength is propagated at a time (the MFT's two `N x P` products and the `N x N` c64
        // field), the cube and the sum are kept, and the writing stage adds the cube's FITS
        // buffer.
        let (np, cube) = ((n * p) as u64, samples * image(n));
        let plans = samples * 4 * C64 * np;
        let propagation = (F64 + C64) * pupil + 2 * C64 * np + C64 * (n * n) as u64 + image(n);
        let band = plans + propagation + cube + image(n);
        PROCESS_BASELINE_BYTES + band.max(writing + 2 * cube)
    }
}

impl LabConfig {
    /// Peak memory of `snwfc lab` (a validated config), bytes: the camera's last exposure
    /// while the first one's two images are kept (the pupil field, the FFT's `P x N`
    /// intermediate, the intensity, the electrons and the two contrast images: 32 bytes per
    /// image pixel), the writing stage (four images and a FITS buffer) or the setup of the
    /// noiseless curves (Table 1's two cases at the camera's sampling,
    /// [`NullConfig::setup_bytes`]), plus [`PROCESS_BASELINE_BYTES`]. The DM (separable
    /// influence), the sensor and the loop hold small matrices. With a `[bandpass]`, the
    /// band's arrays at their actual sizes ([`LabConfig::band_bytes`]) are added.
    ///
    /// This estimate over the measured maximum resident set (`/usr/bin/time -v`): 0.75 without
    /// a band (`configs/lab.toml`: 21.3 MiB against 28.3 MiB); with one, see
    /// [`LabConfig::band_bytes`].
    pub fn peak_memory_bytes(&self) -> u64 {
        let p = self.camera.pupil_pixels;
        let n = p * self.camera.beam_ratio.max(1);
        let exposure = C64 * (p * p) as u64 + tiles(p, n) + 4 * image(n);
        let kept = 2 * image(n);
        let writing = 5 * image(n);
        let curves = self
            .curve_cases()
            .iter()
            .map(NullConfig::setup_bytes)
            .max()
            .unwrap_or(0);
        PROCESS_BASELINE_BYTES + (kept + exposure).max(writing).max(curves) + self.band_bytes()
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

/// The sizes an SCC run's largest arrays depend on, from the geometry alone (no optics).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SccSizes {
    /// DM modes (sine and cosine of each spatial frequency) kept for the control.
    pub modes: usize,
    /// Pixels of the control region (the measurement has two values per pixel).
    pub control_pixels: usize,
    /// Side of the focal-plane mask's sample grid.
    pub fpm_side: usize,
    /// Side of the reference hole's window, pupil pixels.
    pub hole_side: usize,
}

impl SccConfig {
    /// The modes and the control region exactly as [`crate::super_nyquist::setup`] builds them
    /// (same functions, same arguments; a test ties the two), without building the optics.
    pub fn sizes(&self) -> Result<SccSizes> {
        let c = self;
        let grid = Grid::pupil_across(c.pupil_pixels)?;
        let dx = grid.pixel_scale();
        let ig = Grid::focal(c.image_size, 1.0 / (c.image_size as f64 * dx))?;
        let half = c.n_actuators as f64 / 2.0;
        let (dh, exclude, min_f) = if c.phase_plate.enabled {
            let cpa = c.phase_plate.cpa_factor * c.n_actuators as f64;
            let wave = SineWave::new(0.0, c.phase_plate.angle_deg, cpa, 0.0)?;
            let spot = wave.copy_position();
            let mut dir = spot.1.atan2(spot.0).to_degrees();
            if c.dark_hole.side == crate::super_nyquist::DarkHoleSide::Near {
                dir += 180.0;
            }
            let r = c.dark_hole.spot_exclusion_lambda_d;
            (
                HalfDarkHole::new(spot, dir, (0.0, half), half)?,
                vec![(spot, r)],
                r,
            )
        } else {
            let inner = 0.5 * c.coronagraph.focal_mask.diameter_lambda_d;
            (
                HalfDarkHole::new((0.0, 0.0), c.dark_hole.direction_deg, (inner, half), half)?,
                vec![],
                inner,
            )
        };
        let control = Region::from_half_dark_hole(&ig, &dh, &exclude, "dark hole")?;
        let modes =
            FourierModeSet::half_nyquist(c.n_actuators, dh.direction_deg, c.control.mode_offset)?
                .filtered(|m| m.radius() >= min_f);
        let fm = &c.coronagraph.focal_mask;
        let fpm_half = (0.5 * fm.diameter_lambda_d * fm.samples_per_lambda_d).ceil() as usize + 1;
        let diameter = c
            .reference_hole
            .diameter_d
            .unwrap_or_else(|| scc::ReferenceHole::mazoyer_diameter(c.n_actuators));
        Ok(SccSizes {
            modes: modes.len(),
            control_pixels: control.len(),
            fpm_side: 2 * fpm_half + 1,
            hole_side: (diameter / dx).ceil() as usize + 4,
        })
    }

    /// Peak memory of `snwfc scc` (a validated config), bytes, from [`SccConfig::sizes`]
    /// (`K` modes, `D` control pixels, so `2D x K` interaction matrix and solution), `P`
    /// pupil, `N` image pixels, `M` mask samples, `F` the correlation FFT side and `T` threads.
    ///
    /// Held through the run: the setup's maps (pupil, plate, model pupil, apodizer and stop,
    /// the aberration amplitude and phase, the zero DM: eight `P x P` f64), the two mask MFT
    /// matrices (`P x M` c64) and the raw image. The largest stage is one of
    /// - the calibration's least squares (`Reconstructor::weighted`): the interaction matrix `R`,
    ///   `S^T = R T` and the solution's copy of it (three `2D x K` f64; four with
    ///   `weighting = "reference"`, which scales a copy of `R`; one more, the previous solution,
    ///   with `recalibrate`), the `K x K` Gram matrix, eigenvectors, eigen workspace, filtered
    ///   eigenvectors and `T` (five), the two calibration entrance fields, the correlation
    ///   spectra `x0`, `y0` (`F x F` c64) and per thread the Lyot scratch (four `P x P` c64
    ///   with the entrance perturbation) and two `F x F` c64;
    /// - an SCC frame after the calibration: the solution (and its f32 copy), the mode
    ///   synthesis (`K x P` c64), the images kept (raw, first, last: `N x N` f64) and the frame
    ///   being made (the padded rows `(P + hs) x N` and the spectrum `N x N` c64, the frame
    ///   and its noisy copy) with its Lyot scratch;
    /// - a phase screen ([`screen_bytes`]) with the Zernike basis (`z x P x P` f64);
    /// - the apodizer design (`m x m` f64 three times, `m` the blocked mask samples);
    /// - the writing stage: five `N x N` images of the run, the region sum and a FITS buffer,
    ///   and the three complex fields written as `.npy` (I- before and after, the focal field
    ///   after correction: `N x N` c64 each);
    ///
    /// plus [`PROCESS_BASELINE_BYTES`].
    pub fn peak_memory_bytes(&self) -> Result<u64> {
        let s = self.sizes()?;
        let (p, n) = (self.pupil_pixels as u64, self.image_size as u64);
        let (k, d, m) = (s.modes as u64, s.control_pixels as u64, s.fpm_side as u64);
        let hs = s.hole_side as u64;
        let f = scc::fourier::smooth_size(self.pupil_pixels + s.hole_side - 1)? as u64;
        let t = threads();
        let r = F64 * 2 * d * k;
        // The I- of the first frame is kept for its `.npy` (`N x N` c64).
        let held = 8 * F64 * p * p + 2 * C64 * p * m + image(self.image_size) + C64 * n * n;
        let lyot = 4 * C64 * p * p + C64 * m * m;
        let mut copies = 3;
        if self.control.weighting == crate::super_nyquist::Weighting::Reference {
            copies += 1;
        }
        if self.control.recalibrate && self.control.iterations > 1 {
            copies += 1;
        }
        let calibration = copies * r
            + 5 * F64 * k * k
            + 2 * C64 * p * p
            + 2 * C64 * f * f
            + t * (lyot + 2 * C64 * f * f);
        let single = if self.control.precision == crate::coronagraph::FloatPrecision::F32 {
            r / 2
        } else {
            0
        };
        let frame = r
            + single
            + C64 * k * p
            + 3 * image(self.image_size)
            + C64 * (p + hs) * n
            + C64 * n * n
            + 2 * image(self.image_size)
            + lyot;
        let zernikes = self.aberrations.zernikes_removed as u64;
        let screens = if self.aberrations.phase_rms_nm > 0.0 || self.aberrations.amplitude_rms > 0.0
        {
            screen_bytes(self.pupil_pixels).max(F64 * (zernikes + 2) * p * p)
        } else {
            0
        };
        // The apodizer design: the `m x m` eigenproblem on the blocked mask samples (about
        // pi/4 (diameter x samples + 1)^2 of them), its eigenvectors and workspace, as in
        // `coronagraph`'s estimate; it does not depend on the pupil size, so it dominates the
        // small configurations (the 64-px one measured 0.63x without it).
        let optics = &self.coronagraph;
        let design = if optics.apodizer.design == crate::coronagraph::ApodizerKind::Eigen {
            let fm = &optics.focal_mask;
            let across = fm.diameter_lambda_d * fm.samples_per_lambda_d + 1.0;
            let blocked = (std::f64::consts::FRAC_PI_4 * across * across).ceil() as u64;
            let m = blocked.min(coronagraph::apodizer::MAX_DESIGN_SAMPLES as u64);
            3 * F64 * m * m + C64 * p * p + 2 * F64 * p * p
        } else {
            0
        };
        let writing = 7 * image(self.image_size) + 3 * C64 * n * n;
        Ok(PROCESS_BASELINE_BYTES
            + (held + calibration.max(frame).max(screens).max(design)).max(writing))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The geometry the estimate counts is the run's own (a drift here would make the
    /// estimate count another run).
    #[test]
    fn scc_sizes_are_the_setups() {
        let mut c = SccConfig::small();
        c.coronagraph.apodizer.candidates = 2;
        for plate in [true, false] {
            c.phase_plate.enabled = plate;
            let s = crate::super_nyquist::setup(&c).unwrap();
            let z = c.sizes().unwrap();
            assert_eq!(z.modes, s.modes.len(), "plate {plate}");
            assert_eq!(z.control_pixels, s.control.len(), "plate {plate}");
            assert_eq!(z.fpm_side, s.model.fpm_grid().n(), "plate {plate}");
            assert_eq!(z.hole_side, s.model.hole_side(), "plate {plate}");
        }
    }

    /// The refusal is the configuration error and names what to reduce and the limit.
    #[test]
    fn refusal_names_the_parameters() {
        assert!(check_peak(10, 10, "--max-memory", "image_size").is_ok());
        let e =
            check_peak(3 << 30, 1 << 30, "--max-memory", "pupil_pixels, image_size").unwrap_err();
        assert!(matches!(e, crate::Error::Param(_)));
        let msg = e.to_string();
        for part in [
            "pupil_pixels/image_size",
            "3.00 GiB",
            "1.00 GiB",
            "--max-memory",
        ] {
            assert!(msg.contains(part), "{msg}");
        }
        assert!(!msg.contains('\n'));
    }
}
