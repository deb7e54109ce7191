//! Peak memory of the `coronagraph` experiment (paper section 3), estimated from the config
//! before anything is allocated, and the refusal message shared by every
//! experiment.
//!
//! A large allocation that fails aborts the process, so the estimate must come first: it sums
//! the arrays the run holds at once at its largest stage, counted in the code (listed in
//! [`CoronagraphConfig::peak_memory_bytes`]).

use crate::apodizer::MAX_DESIGN_SAMPLES;
use crate::config::CoronagraphConfig;
use crate::error::Result;
use optics_core::ParamError;

/// The process without its arrays: code, the allocator's arenas, thread stacks.
pub const PROCESS_BASELINE_BYTES: u64 = 8 << 20;

const F64: u64 = 8;
const C64: u64 = 16;

/// Bytes in GiB with two decimals (`34.12 GiB`), or MiB below 1 GiB.
pub fn format_bytes(bytes: u64) -> String {
    let b = bytes as f64;
    if bytes >= 1 << 30 {
        format!("{:.2} GiB", b / (1u64 << 30) as f64)
    } else {
        format!("{:.1} MiB", b / (1u64 << 20) as f64)
    }
}

/// `None` when `estimate <= limit_bytes`; otherwise the configuration error, named by the
/// parameters to reduce (`reduce`, a comma-separated list, joined by `/`), with the estimate as
/// its value and the limit and its source as the allowed range.
pub fn memory_refusal(
    estimate: u64,
    limit_bytes: u64,
    limit_source: &str,
    reduce: &str,
) -> Option<ParamError> {
    (estimate > limit_bytes).then(|| {
        ParamError::new(
            reduce.replace(", ", "/"),
            format!("an estimated peak memory of {}", format_bytes(estimate)),
            format!(
                "at most {} ({limit_source}): reduce {reduce}",
                format_bytes(limit_bytes)
            ),
        )
    })
}

/// The peak of one power-law screen (optics-core `PowerLawScreen::periodic` on its `M x M`
/// array, `M = 4 x` the pupil grid): the complex spectrum, its band-limited copy, the
/// transposed copy of the inverse FFT and the real result (56 bytes per oversized sample).
pub fn screen_bytes(pupil: usize) -> u64 {
    let m = 4 * pupil as u64;
    (3 * C64 + F64) * m * m
}

impl CoronagraphConfig {
    /// Peak memory of `snwfc coronagraph` (a validated config), bytes. With `P` the pupil, `L`
    /// the Lyot grid, `N` the image, `M` the mask grid and `z` the Zernikes removed:
    ///
    /// held through the run: the pupil map, its mask copy, the apodizer and the coronagraph's
    /// pupil (four `P x P` f64), the Lyot stop twice (`L x L` f64); the largest stage is one of
    /// - the apodizer design: the `m x m` matrix `S`, its eigenvectors and the eigen workspace
    ///   (`m <= min(M^2, 6000)` blocked samples), the squared pupil (c64) and two
    ///   eigenfunctions;
    /// - a phase screen ([`screen_bytes`]) with the raw phase kept;
    /// - the Zernike basis (`z x P x P` f64) with the raw and cleaned phases;
    /// - the images: the two entrance fields, the scratch (apodized field, mask field, two Lyot
    ///   fields, the FFT's `L x N` intermediate), the two images (f64) and the three aberration
    ///   maps;
    /// - the writing stage: the two images, one FITS buffer and the maps;
    ///
    /// plus [`PROCESS_BASELINE_BYTES`].
    pub fn peak_memory_bytes(&self) -> u64 {
        let p = self.pupil_pixels as u64;
        let l = self.lyot_pixels.unwrap_or(self.pupil_pixels) as u64;
        let n = self.image_size as u64;
        let fm = &self.focal_mask;
        let half = (0.5 * fm.diameter_lambda_d * fm.samples_per_lambda_d).ceil() as u64 + 1;
        let side = 2 * half + 1;
        let (pp, ll, nn) = (p * p, l * l, n * n);
        let held = 4 * F64 * pp + 2 * F64 * ll;
        let design = if self.apodizer.design == "eigen" {
            let m = (side * side).min(MAX_DESIGN_SAMPLES as u64);
            3 * F64 * m * m + C64 * pp + 2 * F64 * pp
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
            + 3 * F64 * pp;
        let writing = 3 * F64 * nn + 3 * F64 * pp;
        PROCESS_BASELINE_BYTES + held + design.max(screens).max(zernikes).max(images).max(writing)
    }

    /// [`CoronagraphConfig::peak_memory_bytes`] against a limit: the configuration error
    /// naming the parameters to reduce when the estimate exceeds `limit_bytes`.
    pub fn check_memory(&self, limit_bytes: u64, limit_source: &str) -> Result<()> {
        let reduce = "pupil_pixels, image_size, aberrations.zernikes_removed";
        match memory_refusal(self.peak_memory_bytes(), limit_bytes, limit_source, reduce) {
            None => Ok(()),
            Some(e) => Err(e.into()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bytes_in_words() {
        assert_eq!(format_bytes(3 << 30), "3.00 GiB");
        assert_eq!(format_bytes(3 << 20), "3.0 MiB");
        assert!(memory_refusal(5, 5, "x", "y").is_none());
        let e = memory_refusal(6 << 30, 5 << 30, "--max-memory", "image_size, beam_ratio").unwrap();
        assert_eq!(e.name(), "image_size/beam_ratio");
        assert_eq!(
            e.value().to_string(),
            "an estimated peak memory of 6.00 GiB"
        );
        assert_eq!(
            e.allowed(),
            "at most 5.00 GiB (--max-memory): reduce image_size, beam_ratio"
        );
    }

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
