//! Peak memory of the `coronagraph` experiment (paper section 3), estimated from the config
//! before anything is allocated: the arrays the run holds at once at its largest
//! stage, counted in the code (listed in [`CoronagraphConfig::peak_memory_bytes`]).

use super::config::{ApodizerKind, CoronagraphConfig};
use crate::error::Result;
use crate::memory::{
    apodizer_design_bytes, blocked_mask_samples, check_peak, fits_write_bytes, line_png_bytes,
    png_render_bytes, screen_bytes, write_buffers, PROCESS_BASELINE_BYTES,
};

const F64: u64 = 8;
const C64: u64 = 16;

impl CoronagraphConfig {
    /// Peak memory of `snwfc coronagraph` (a validated config), bytes. With `P` the pupil, `L`
    /// the Lyot grid, `N` the image, `M` the mask grid and `z` the Zernikes removed:
    ///
    /// held through the run: the pupil map, its mask copy, the apodizer and the coronagraph's
    /// pupil (four `P x P` f64), the Lyot stop twice (`L x L` f64); the largest stage is one of
    /// - the apodizer design (`crate::memory::apodizer_design_bytes` of the mask's blocked
    ///   samples, `crate::memory::blocked_mask_samples`);
    /// - a phase screen ([`screen_bytes`]) with the raw phase kept;
    /// - the Zernike basis (`z x P x P` f64) with the raw and cleaned phases;
    /// - the images: the two entrance fields, the scratch (apodized field, mask field, two Lyot
    ///   fields, the FFT's `L x N` intermediate), the two images (f64), their two focal fields
    ///   (c64, written as complex `.npy`) and the three aberration maps;
    /// - the writing stage: the two images, their two focal fields, the copies of the maps
    ///   written (the pupil, apodizer, Lyot stop and phase as FITS, the apodizer and the stop
    ///   as PNG: six `P x P` f64) and the buffers of the files written at once
    ///   ([`CoronagraphConfig::file_buffers`]);
    /// - with a `[bandpass]` of `K` samples, its images and its writing
    ///   (`CoronagraphConfig::band_stages`): the band coronagraph's arrays, the reference and
    ///   the two cubes, one wavelength's buffers; then the cubes held and written;
    ///
    /// plus [`PROCESS_BASELINE_BYTES`]. With `kind = "vortex"` the image stage holds instead
    /// the vortex: its masks and MFT matrices (`multiscale_engine_held_bytes`) and one scratch
    /// as the built coronagraph reports it ([`coronagraph::Vortex::scratch_bytes_for`]: its
    /// focal fields, its MFTs' intermediates, its two FFTs' intermediates and workers) and the
    /// instrument's band scratch's entrance and pupil fields (the FQPM the same); with
    /// `compare_aplc` the APLC runs after the vortex's images, which it holds (the two images,
    /// their focal fields, the aberration maps and a band's images and cubes) while it reaches
    /// its own peak.
    pub fn peak_memory_bytes(&self) -> u64 {
        // The FQPM runs on the vortex's multi-scale engine: the same arrays.
        if !super::registry::entry(self.kind).uses_apodizer {
            return self.vortex_peak_memory_bytes();
        }
        let p = self.pupil_pixels as u64;
        let l = self.lyot_pixels.unwrap_or(self.pupil_pixels) as u64;
        let n = self.image_size as u64;
        let fm = &self.coronagraph.focal_mask;
        let half = (0.5 * fm.diameter_lambda_d * fm.samples_per_lambda_d).ceil() as u64 + 1;
        let side = 2 * half + 1;
        let (pp, ll, nn) = (p * p, l * l, n * n);
        let held = 4 * F64 * pp + 2 * F64 * ll;
        let design = if self.coronagraph.apodizer.design == ApodizerKind::Eigen {
            let m = blocked_mask_samples(fm.diameter_lambda_d, fm.samples_per_lambda_d);
            apodizer_design_bytes(m, self.pupil_pixels)
        } else {
            0
        };
        let screens = screen_bytes(self.pupil_pixels) + F64 * pp;
        let zernikes = F64 * (self.aberrations.zernikes_removed as u64 + 2) * pp;
        let images = 3 * C64 * pp
            + C64 * side * side
            + 2 * C64 * ll
            + C64 * l * n
            + 2 * F64 * nn
            + 2 * C64 * nn
            + 3 * F64 * pp;
        let writing = 2 * F64 * nn + 2 * C64 * nn + 6 * F64 * pp + self.file_buffers();
        // A `[bandpass]`: per wavelength a Lyot kernel (its apodizer copy and its MFT matrices,
        // four `M x P` c64, and four `M x L` with a Lyot grid of its own); one wavelength's
        // buffers at a time (the kernel's, the band scratch's entrance and pupil fields, the
        // image window's `P x N` intermediate).
        let kernel = F64 * pp + 4 * C64 * side * (p + if l == p { 0 } else { l });
        let band_held = self.band_samples() * kernel + F64 * pp + F64 * ll;
        let channel = 3 * C64 * pp + C64 * side * side + 2 * C64 * ll + 2 * C64 * pp + C64 * p * n;
        let (band, band_writing) = self.band_stages(band_held, channel);
        let stage = design.max(screens).max(zernikes).max(images).max(writing);
        PROCESS_BASELINE_BYTES + held + stage.max(band).max(band_writing)
    }

    /// The samples of the `[bandpass]` table, 0 without one.
    fn band_samples(&self) -> u64 {
        self.bandpass.as_ref().map_or(0, |b| {
            b.wavelengths_m
                .as_ref()
                .map_or(b.samples, |list| list.len()) as u64
        })
    }

    /// The two stages of a `[bandpass]` run, after the monochromatic images (which stay: the
    /// two images, their focal fields and the three aberration maps); `(0, 0)` without one.
    /// With `K` samples, the images: the band coronagraph's own arrays (`band_held`), the
    /// unaberrated reference and the two cubes, each `K` planes and their band image
    /// (`3 (K + 1) N x N` f64), and one wavelength's buffers (`channel`: the band scratch
    /// holds one at a time); the writing: the two band images, the two focal fields, the two
    /// cubes and the maps, with the cubes' FITS and `.npy` among the files written.
    fn band_stages(&self, band_held: u64, channel: u64) -> (u64, u64) {
        let k = self.band_samples();
        if k == 0 {
            return (0, 0);
        }
        let (p, n) = (self.pupil_pixels as u64, self.image_size as u64);
        let (pp, nn) = (p * p, n * n);
        let mono = 2 * F64 * nn + 2 * C64 * nn + 3 * F64 * pp;
        let imaging = mono + band_held + 3 * (k + 1) * F64 * nn + channel;
        let (cube, cube_npy) = (fits_write_bytes(k * nn), F64 * k * nn + 128);
        let files = self.file_buffers_with(&[cube, cube, cube_npy, cube_npy]);
        let writing = 2 * F64 * nn + 2 * C64 * nn + 2 * k * F64 * nn + 6 * F64 * pp + files;
        (imaging, writing)
    }

    fn vortex_peak_memory_bytes(&self) -> u64 {
        let p = self.pupil_pixels as u64;
        let n = self.image_size as u64;
        let (pp, nn) = (p * p, n * n);
        // The engine's masks and MFT matrices, and one scratch as the built coronagraph
        // reports it (its FFTs' workers included); the instrument path adds its band
        // scratch's entrance and pupil fields (the focal field is the output's).
        let grid = optics_core::Grid::pupil_across(self.pupil_pixels);
        let scratch = grid
            .ok()
            .and_then(|g| {
                coronagraph::Vortex::scratch_bytes_for(
                    &g,
                    &coronagraph::VortexSampling::default(),
                    self.image_size,
                )
                .ok()
            })
            .unwrap_or(0) as u64;
        let instrument = 2 * C64 * pp;
        let vortex = multiscale_engine_held_bytes(p, p) + scratch + instrument;
        let held = 4 * F64 * pp;
        let screens = screen_bytes(self.pupil_pixels) + F64 * pp;
        let zernikes = F64 * (self.aberrations.zernikes_removed as u64 + 2) * pp;
        let images = vortex + 2 * F64 * nn + 2 * C64 * nn + 3 * F64 * pp;
        let writing = 2 * F64 * nn + 2 * C64 * nn + 6 * F64 * pp + self.file_buffers();
        // A `[bandpass]`: the one scale-free engine with its pupil and stop; one wavelength's
        // buffers at a time (the engine's scratch, the Lyot field, the band scratch's entrance
        // and pupil fields, the image window's `P x N` intermediate).
        let mask_scratch = optics_core::Grid::pupil_across(self.pupil_pixels)
            .ok()
            .and_then(|g| {
                coronagraph::VortexMask::scratch_bytes_for(
                    &g,
                    &coronagraph::VortexSampling::default(),
                )
                .ok()
            })
            .unwrap_or(0) as u64;
        let band_held = multiscale_engine_held_bytes(p, p) + 2 * F64 * pp;
        let channel = mask_scratch + 3 * C64 * pp + C64 * p * n;
        let (band, band_writing) = self.band_stages(band_held, channel);
        let own = held
            + screens
                .max(zernikes)
                .max(images)
                .max(writing)
                .max(band)
                .max(band_writing);
        // The comparison APLC runs after the vortex's images, which stay (the two images, their
        // focal fields and the aberration maps).
        let aplc = if self.vortex.as_ref().is_some_and(|v| v.compare_aplc) {
            let mut a = self.clone();
            a.kind = super::config::CoronagraphKind::Aplc;
            a.vortex = None;
            // With a band, its images and cubes stay too.
            let k = self.band_samples();
            let band = if k == 0 { 0 } else { (2 * k + 2) * F64 * nn };
            let results = 2 * F64 * nn + 2 * C64 * nn + 3 * F64 * pp + band;
            held + results + a.peak_memory_bytes() - PROCESS_BASELINE_BYTES
        } else {
            0
        };
        PROCESS_BASELINE_BYTES + own.max(aplc)
    }

    /// The writing stage's buffers ([`crate::memory::write_buffers`]) of its files: the two
    /// focal fields' complex `.npy` (`N x N` c64), the two images' and four pupil maps' FITS,
    /// the two images' and two maps' PNG renderings and the contrast curve's plot.
    pub fn file_buffers(&self) -> u64 {
        self.file_buffers_with(&[])
    }

    /// [`CoronagraphConfig::file_buffers`] with more files (`extra`, bytes each).
    fn file_buffers_with(&self, extra: &[u64]) -> u64 {
        let (p, n) = (self.pupil_pixels, self.image_size);
        let (nn, pp) = ((n * n) as u64, (p * p) as u64);
        let (field, fits) = (C64 * nn + 128, fits_write_bytes(nn));
        let (map, image_png) = (fits_write_bytes(pp), png_render_bytes(n, n));
        let map_png = png_render_bytes(p, p);
        let files = [
            field, field, fits, fits, map, map, map, map, image_png, image_png,
        ];
        write_buffers(&[&files[..], &[map_png, map_png, line_png_bytes()], extra].concat())
    }

    /// [`CoronagraphConfig::peak_memory_bytes`] against a limit: the configuration error
    /// naming the parameters to reduce when the estimate exceeds `limit_bytes`.
    pub fn check_memory(&self, limit_bytes: u64, limit_source: &str) -> Result<()> {
        let reduce = "pupil_pixels, image_size, aberrations.zernikes_removed";
        check_peak(self.peak_memory_bytes(), limit_bytes, limit_source, reduce)
    }
}

/// What the multi-scale focal-mask engine of a vortex (or an FQPM) holds once, whatever the
/// threads, on a `p`-pixel entrance grid with `across` pixels across the pupil, bytes: the
/// coarse mask (`n0^2` c64, `n0 = max(4 across + 2, p)`, its window multiplied in) and per
/// refinement level its mask (`258^2` c64) and MFT matrices (forward and adjoint along each
/// axis: four `258 p` c64).
pub(crate) fn multiscale_engine_held_bytes(across: u64, p: u64) -> u64 {
    let n0 = (4 * across + 2).max(p + p % 2);
    C64 * n0 * n0 + 4 * (C64 * 258 * 258 + 4 * C64 * 258 * p)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's configuration and the refusal of a limit below its estimate.
    #[test]
    fn the_shipped_config_is_refused_below_its_estimate() {
        let c = CoronagraphConfig::gpi_paper();
        let e = c.peak_memory_bytes();
        assert!(c.check_memory(e, "--max-memory").is_ok());
        let msg = c
            .check_memory(e - 1, "--max-memory")
            .unwrap_err()
            .to_string();
        assert!(msg.starts_with("pupil_pixels/image_size"), "{msg}");
    }
}
