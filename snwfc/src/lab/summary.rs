//! What the simulated bench reports (paper section 2.3, Fig. 4, Fig. 5b): the closed loop's
//! requested and achieved waves, the measured scan, the anti-speckle found (the 88 nm read as
//! wavefront), the noise floor and the contrasts beside the paper's.

use crate::null::OriginChoice;
use dm::{SineFit, SineWave};
use ndarray::Array2;
use serde::Serialize;
use wfs::{ClosedLoop, LoopReport};

/// A value per sine wave of the experiment.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PerWave {
    /// The spot.
    pub spot: f64,
    /// The speckle.
    pub speckle: f64,
    /// The anti-speckle (NaN before it exists).
    pub anti_speckle: f64,
}

/// The closed loop's report for the summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoopSummary {
    /// Integrator steps (the final closing from the flat DM on the three waves).
    pub iterations: usize,
    /// Rms of the correctable slope error, rad/D, before each step and after the last.
    pub residual_slope_rms: Vec<f64>,
    /// Rms of the whole slope error (includes the DM fitting error), rad/D.
    pub total_residual_slope_rms: Vec<f64>,
    /// Requested amplitudes, nm of wavefront.
    pub requested_amplitude_nm: PerWave,
    /// Achieved amplitudes on the DM (projection onto the requested sines), nm of wavefront.
    pub achieved_amplitude_nm: PerWave,
    /// Achieved amplitudes, radians.
    pub achieved_amplitude_rad: PerWave,
    /// Requested phases, radians.
    pub requested_phase_rad: PerWave,
    /// Achieved phases, radians.
    pub achieved_phase_rad: PerWave,
    /// Actuators clipped during the closing.
    pub clipped: usize,
    /// Actuators of the DM.
    pub actuators: usize,
    /// Used subapertures of the sensor.
    pub subapertures: usize,
    /// Reconstructor modes kept.
    pub modes_kept: usize,
}

/// Contrasts at the point of interest.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LabContrast {
    /// Noiseless contrast at the exact point of interest (the simulation's truth).
    pub point: f64,
    /// Contrast of the camera pixel nearest the point (noisy, calibrated image).
    pub pixel: f64,
    /// Mean contrast over the camera pixels within the disc radius (noisy).
    pub disc: f64,
}

/// One measured point of the phase scan (Fig. 5b).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ScanPoint {
    /// Phase iteration (1-based scan level).
    pub iteration: usize,
    /// Anti-speckle phase, radians.
    pub phase_rad: f64,
    /// Noisy camera contrast at the pixel nearest the point of interest (the figure of merit).
    pub contrast_pixel: f64,
    /// Noisy mean over the disc.
    pub contrast_disc: f64,
    /// Noiseless contrast at the exact point, for the same DM state.
    pub contrast_point_noiseless: f64,
}

/// The anti-speckle found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AntiSpeckleSummary {
    /// Amplitude, nm of wavefront (the reading of the paper's 88 nm).
    pub amplitude_nm: f64,
    /// Amplitude, nm of DM surface (half the wavefront).
    pub amplitude_surface_nm: f64,
    /// Amplitude, radians of phase.
    pub amplitude_rad: f64,
    /// Phase, radians.
    pub phase_rad: f64,
    /// Cycles per aperture (geometry).
    pub cpa: f64,
    /// Angle, degrees (geometry).
    pub angle_deg: f64,
    /// The paper's lab values, for comparison.
    pub paper_amplitude_nm: f64,
    /// The paper's lab phase.
    pub paper_phase_rad: f64,
    /// How 88 nm is read.
    pub reading: String,
}

/// Everything `snwfc lab` reports (`summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LabSummary {
    /// The final closing of the loop (three waves from the flat DM).
    #[serde(rename = "loop")]
    pub control: LoopSummary,
    /// The first closing (spot + speckle from the flat DM).
    pub two_wave_loop: LoopSummary,
    /// Model noise floor of one camera pixel, contrast units (`sigma / peak`).
    pub noise_floor_contrast: f64,
    /// Model noise floor of the disc mean, contrast units.
    pub noise_floor_disc_contrast: f64,
    /// Measured robust standard deviation of the after image far from the star, contrast units.
    pub noise_floor_measured_contrast: f64,
    /// Phase iterations (scan levels) done.
    pub phase_iterations: usize,
    /// Amplitude (fudge-factor) iterations done (0 when the phase scan reached the floor).
    pub fudge_iterations: usize,
    /// The fudge factor applied to the anti-speckle amplitude (1 without amplitude iterations).
    pub fudge_factor: f64,
    /// Whether the scan reached `floor_factor` times the noise floor.
    pub reached_noise_floor: bool,
    /// Camera exposures taken by the scan.
    pub scan_evaluations: usize,
    /// The anti-speckle.
    pub anti_speckle: AntiSpeckleSummary,
    /// Contrast at the point of interest with spot + speckle only.
    pub initial_contrast: LabContrast,
    /// Final contrast at the point of interest.
    pub final_contrast: LabContrast,
    /// Noiseless final contrasts (point, pixel, disc) for the same DM state.
    pub final_contrast_noiseless: LabContrast,
    /// The paper's lab final contrast.
    pub paper_final_contrast: f64,
    /// Point of interest, lambda/D.
    pub point_of_interest_lambda_d: [f64; 2],
    /// Centre of the camera pixel nearest to it, lambda/D.
    pub nearest_pixel_lambda_d: [f64; 2],
    /// Peak electrons of the after image (axis pixel, noiseless).
    pub peak_electrons: f64,
    /// Origin of eq. 5.
    pub origin: OriginChoice,
    /// Wavelength, metres (the band's centre with a `[bandpass]`).
    pub wavelength_m: f64,
    /// The band's wavelengths (metres), with a `[bandpass]` (absent without one).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wavelengths_m: Option<Vec<f64>>,
    /// The band's normalised weights, with a `[bandpass]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub weights: Option<Vec<f64>>,
    /// The wavelengths (metres) the camera propagated, with a `[bandpass]`: each moved to its
    /// FFT's integer padding ([`optics_core::Polychromatic`]); the scan's points and the noiseless
    /// curves use the same ones.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub propagated_wavelengths_m: Option<Vec<f64>>,
    /// Seed.
    pub seed: u64,
    /// Peak memory estimated from the config before the run (bytes; [`crate::memory`]).
    pub peak_memory_estimate_bytes: u64,
    /// Wall time of the run, seconds.
    pub runtime_s: f64,
}

/// A named curve of `(phase, contrast)` points.
pub type NamedCurve = (String, Vec<(f64, f64)>);

/// The run's outputs: summary, images, curves.
#[derive(Debug, Clone)]
pub struct LabResult {
    /// The summary.
    pub summary: LabSummary,
    /// Calibrated camera image with spot + speckle, contrast units (Fig. 4 left).
    pub before: Array2<f64>,
    /// Calibrated camera image with the three waves at the best phase (Fig. 4 right).
    pub after: Array2<f64>,
    /// Camera pixel scale of the images, lambda/D.
    pub pixel_scale: f64,
    /// Noiseless images (contrast), same states.
    pub before_noiseless: Array2<f64>,
    /// Noiseless after image.
    pub after_noiseless: Array2<f64>,
    /// The measured phase scan (Fig. 5b).
    pub scan: Vec<ScanPoint>,
    /// The measured amplitude scan, if any: (fudge factor, noisy pixel, noisy disc, noiseless
    /// point) contrasts at the best phase.
    pub fudge_scan: Vec<[f64; 4]>,
    /// Noiseless simulation curves (Fig. 5a) of the Airy-ring and dark-ring cases: (name,
    /// (phase, pixel contrast)).
    pub noiseless_curves: Vec<NamedCurve>,
    /// With a `[bandpass]` of more than one wavelength, the noiseless per-wavelength images.
    pub cubes: Option<LabCubes>,
}

/// The noiseless before/after images per wavelength of a `[bandpass]` run: each over the
/// broadband image's axis pixel and unweighted, so `sum_k w_k plane_k` is `before_noiseless` /
/// `after_noiseless`.
#[derive(Debug, Clone)]
pub struct LabCubes {
    /// The requested band (the FITS wavelength axis).
    pub bandpass: optics_core::Bandpass,
    /// Spot + speckle, one image per wavelength.
    pub before: Vec<Array2<f64>>,
    /// The three waves at the best phase, one image per wavelength.
    pub after: Vec<Array2<f64>>,
}

/// Radians of phase to nm of wavefront at `wavelength`.
pub(crate) fn to_nm(rad: f64, wavelength: f64) -> f64 {
    optics_core::units::phase_to_nm_opd(rad, wavelength)
}

/// The summary of one closing of the loop on `requested` (`fits`: what the DM achieved).
pub(crate) fn loop_summary(
    report: &LoopReport,
    fits: &[SineFit],
    requested: &[SineWave],
    lp: &ClosedLoop,
    wavelength: f64,
) -> LoopSummary {
    let get = |v: &dyn Fn(usize) -> f64| PerWave {
        spot: v(0),
        speckle: v(1),
        anti_speckle: if requested.len() > 2 { v(2) } else { f64::NAN },
    };
    LoopSummary {
        iterations: report.iterations,
        residual_slope_rms: report.residual_slope_rms.clone(),
        total_residual_slope_rms: report.total_residual_slope_rms.clone(),
        requested_amplitude_nm: get(&|i| to_nm(requested[i].amplitude(), wavelength)),
        achieved_amplitude_nm: get(&|i| to_nm(fits[i].amplitude, wavelength)),
        achieved_amplitude_rad: get(&|i| fits[i].amplitude),
        requested_phase_rad: get(&|i| requested[i].phase()),
        achieved_phase_rad: get(&|i| fits[i].phase),
        clipped: report.clipped,
        actuators: lp.dm().n_actuators(),
        subapertures: lp.sensor().n_used(),
        modes_kept: lp.reconstructor().kept(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wavelength_conversion() {
        assert!((to_nm(0.844, 655e-9) - 88.0).abs() < 0.05);
    }
}
