//! Peak memory of the `scc` experiment (paper section 3), estimated from the config before
//! anything is allocated: the arrays the run holds at once at its largest stage, counted in the
//! code (listed in [`SccConfig::peak_memory_bytes`]).

use super::config::SccConfig;
use crate::error::Result;
use crate::memory::{
    apodizer_design_bytes, blocked_mask_samples, evd_workspace_bytes, fits_write_bytes,
    gemm_packing_bytes, image, line_png_bytes, panels_render_bytes, png_render_bytes, screen_bytes,
    threads, write_buffers, C64, F64, PROCESS_BASELINE_BYTES,
};
use dm::{FourierModeSet, SineWave};
use optics_core::Grid;
use scc::{HalfDarkHole, Region};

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
    /// (`K` modes, `D` control pixels, so `2D x K` interaction matrix and solution `R`), `P`
    /// pupil, `N` image pixels, `M` mask samples, `F` the correlation FFT side and `T` threads.
    ///
    /// Held through the run: the setup's maps (pupil, plate, model pupil, apodizer and stop,
    /// the aberration amplitude and phase, the zero DM: eight `P x P` f64), the two mask MFT
    /// matrices (`P x M` c64), the raw image and the first frame's `I-` (`N x N` c64, kept for
    /// its `.npy`). The largest stage is one of
    /// - the interaction matrix being filled: `R`, the two calibration entrance fields, the
    ///   correlation spectra `x0`, `y0` (`F x F` c64) and per thread the Lyot scratch
    ///   (`lyot_path_bytes`, the coronagraph's own) and three `F x F` c64 (the two spectra and the
    ///   FFT's transpose);
    /// - its least squares ([`SccConfig::solve_bytes`]);
    /// - an SCC frame after the calibration: the solution (and its f32 copy), the mode
    ///   synthesis (`K x P` c64), the images kept (raw, first, last: `N x N` f64) and the frame
    ///   being made (the padded rows `(P + hs) x N` and the spectrum `N x N` c64, the frame
    ///   and its noisy copy) with its Lyot scratch;
    /// - a phase screen ([`screen_bytes`]) with the Zernike basis (`z x P x P` f64);
    /// - the apodizer design (`crate::memory::apodizer_design_bytes`);
    /// - the writing stage ([`SccConfig::writing_bytes`]);
    ///
    /// plus [`PROCESS_BASELINE_BYTES`]. The product packing of the least squares
    /// ([`gemm_packing_bytes`]) stays with the pool's threads after it: it is counted in the
    /// stages that follow.
    pub fn peak_memory_bytes(&self) -> Result<u64> {
        let s = self.sizes()?;
        let (p, n) = (self.pupil_pixels as u64, self.image_size as u64);
        let (k, m) = (s.modes as u64, s.fpm_side as u64);
        let hs = s.hole_side as u64;
        let f = scc::fourier::smooth_size(self.pupil_pixels + s.hole_side - 1)? as u64;
        let t = threads();
        let r = F64 * 2 * s.control_pixels as u64 * k;
        let (coronagraph, lyot) = self.lyot_path_bytes(&s)?;
        let held =
            8 * F64 * p * p + 2 * C64 * p * m + image(self.image_size) + C64 * n * n + coronagraph;
        let fill = r + 2 * C64 * p * p + 2 * C64 * f * f + t * (lyot + 3 * C64 * f * f);
        let packing = gemm_packing_bytes(2 * s.control_pixels, s.modes, t);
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
        let optics = &self.coronagraph;
        let design = if optics.apodizer.design == crate::coronagraph::ApodizerKind::Eigen {
            let fm = &optics.focal_mask;
            let m = blocked_mask_samples(fm.diameter_lambda_d, fm.samples_per_lambda_d);
            apodizer_design_bytes(m, self.pupil_pixels)
        } else {
            0
        };
        let before = fill.max(screens).max(design);
        let after = self
            .solve_bytes(&s)
            .max(packing + frame.max(self.writing_bytes()));
        Ok(PROCESS_BASELINE_BYTES + held + before.max(after))
    }

    /// The Lyot-plane path's arrays, bytes: `(held, scratch)`, what its coronagraph holds
    /// through the run and one thread's scratch. The APLC's Babinet path holds nothing beyond
    /// the maps counted with the setup; its scratch is four `P x P` c64 with the entrance
    /// perturbation and the `M x M` mask field. Behind a vortex or an FQPM (`kind`), the
    /// general path on the grid padded for the hole (`L` pixels,
    /// [`scc::lyot_side_for_hole`]) holds the multi-scale engine's masks and MFT matrices
    /// ([`crate::coronagraph::memory::multiscale_engine_held_bytes`]); its scratch is the
    /// coronagraph's own, as the built one reports it
    /// ([`coronagraph::Vortex::scratch_bytes_for`], the registry's default sampling, the image
    /// FFT's buffers included), and two `L x L` c64 (the padded entrance and the Lyot field).
    fn lyot_path_bytes(&self, s: &SccSizes) -> Result<(u64, u64)> {
        let (p, m) = (self.pupil_pixels as u64, s.fpm_side as u64);
        let babinet = 4 * C64 * p * p;
        if crate::coronagraph::entry(self.kind).uses_apodizer {
            return Ok((0, babinet + C64 * m * m));
        }
        let h = &self.reference_hole;
        let diameter = h
            .diameter_d
            .unwrap_or_else(|| scc::ReferenceHole::mazoyer_diameter(self.n_actuators));
        let hole = scc::ReferenceHole::new(h.separation_d, diameter, h.angle_deg)?;
        let grid = Grid::pupil_across(self.pupil_pixels)?;
        let side = scc::lyot_side_for_hole(&grid, &hole);
        let padded = Grid::pupil(side, grid.pixel_scale())?;
        let sampling = coronagraph::VortexSampling::default();
        let engine = coronagraph::Vortex::scratch_bytes_for(&padded, &sampling, self.image_size)
            .map_err(crate::Error::from)? as u64;
        let l = side as u64;
        let held = crate::coronagraph::memory::multiscale_engine_held_bytes(p, l);
        Ok((held, engine + 2 * C64 * l * l))
    }

    /// The calibration's least squares (`control::Reconstructor` with
    /// `Method::NormalEquations`), bytes: the interaction matrix `R`, `S^T = R T` and the
    /// solution's copy of it (three `2D x K` f64; four with `weighting = "reference"`, which
    /// scales a copy of `R`; one more, the previous solution, with `recalibrate`), the packing
    /// of `R` for the product (a parallel faer product, [`gemm_packing_bytes`]) and the `K x K`
    /// Gram matrix, eigenvectors, filtered eigenvectors and `T`; or, while the Gram matrix is
    /// diagonalised, `R` (and its copies), the Gram matrix, the eigenvectors and faer's eigen
    /// workspace ([`crate::memory::evd_workspace_bytes`]).
    pub fn solve_bytes(&self, s: &SccSizes) -> u64 {
        let (k, d) = (s.modes as u64, s.control_pixels as u64);
        let r = F64 * 2 * d * k;
        let mut copies = 0;
        if self.control.weighting == crate::super_nyquist::Weighting::Reference {
            copies += 1;
        }
        if self.control.recalibrate && self.control.iterations > 1 {
            copies += 1;
        }
        let packing = gemm_packing_bytes(2 * s.control_pixels, s.modes, threads());
        let product = (3 + copies) * r + packing + 4 * F64 * k * k;
        let eigen = (1 + copies) * r + 2 * F64 * k * k + evd_workspace_bytes(s.modes);
        product.max(eigen)
    }

    /// The writing stage of `snwfc scc`, bytes: the run's images (before, after, the region
    /// image and the two region masks: five `N x N` f64), the DM phase (`P x P` f64), the
    /// three complex fields written as `.npy` (I- before and after, the focal field after
    /// correction: `N x N` c64 each) and the buffers of its files
    /// ([`crate::memory::write_buffers`]): the three images' FITS and the DM phase's, the three
    /// fields' `.npy`, three image PNGs, the dark-hole zoom's two panels and the contrast plot.
    pub fn writing_bytes(&self) -> u64 {
        let (p, n) = (self.pupil_pixels as u64, self.image_size);
        let nn = (n * n) as u64;
        let (fits, field, png) = (fits_write_bytes(nn), C64 * nn + 128, png_render_bytes(n, n));
        let files = [
            fits,
            fits,
            fits,
            fits_write_bytes(p * p),
            field,
            field,
            field,
            png,
            png,
            png,
            panels_render_bytes(&[(n, n), (n, n)]),
            line_png_bytes(),
        ];
        5 * image(n) + F64 * p * p + 3 * C64 * nn + write_buffers(&files)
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
}
