//! What a nulling run reports (paper section 2.1-2.2, Table 1, Fig. 5a): the summary with the
//! anti-speckle found, every phase + fudge pass and its contrasts, Table 1's values beside
//! them, and where the point of interest sits on the star's Airy pattern.

use super::config::{FigureOfMerit, InitialAmplitude, OriginChoice, Side};
use super::physics::{Contrasts, NullSetup};
use super::rings::nearest_ring;
use crate::error::Result;
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::FocalPoints;
use serde::Serialize;

/// Where the point of interest sits relative to the star's own Airy pattern.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointGeometry {
    /// Distance from the star, lambda/D.
    pub r_star_lambda_d: f64,
    /// Distance from the spot's copy, lambda/D.
    pub r_spot_lambda_d: f64,
    /// The nearest dark ring of a clear circular pupil (zero of J1(pi r)), lambda/D.
    pub nearest_dark_ring_lambda_d: f64,
    /// The nearest bright ring (zero of J2(pi r)), lambda/D.
    pub nearest_bright_ring_lambda_d: f64,
    /// The star's own contrast there, from the grey pupil without sine waves.
    pub star_contrast: f64,
}
impl PointGeometry {
    /// The geometry of `setup`'s point of interest: its distances from the star and from the
    /// spot's copy, the nearest rings of a clear pupil, and the star's own contrast there (a
    /// direct DFT of the grey pupil without sine waves).
    pub fn of(setup: &NullSetup) -> Result<Self> {
        let (poi, spot_copy) = (setup.poi, setup.spot_copy);
        let r_star = (poi.0.powi(2) + poi.1.powi(2)).sqrt();
        let r_spot = ((poi.0 - spot_copy.0).powi(2) + (poi.1 - spot_copy.1).powi(2)).sqrt();
        let star = FocalPoints::new(&setup.grid, &[(0.0, 0.0), poi])?;
        let star_field: Array2<Complex64> = setup.amplitude.mapv(|a| Complex64::new(a, 0.0));
        let sf = star.field_of(&star_field);
        Ok(Self {
            r_star_lambda_d: r_star,
            r_spot_lambda_d: r_spot,
            nearest_dark_ring_lambda_d: nearest_ring(r_star, 1),
            nearest_bright_ring_lambda_d: nearest_ring(r_star, 2),
            star_contrast: sf[1].norm_sqr() / sf[0].norm_sqr(),
        })
    }
}

/// The anti-speckle found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AntiSpeckle {
    /// Exact cycles per aperture.
    pub cpa: f64,
    /// Exact position angle, degrees.
    pub angle_deg: f64,
    /// Final phase, radians.
    pub phase_rad: f64,
    /// Final amplitude (`fudge_factor x initial`), radians.
    pub amplitude_rad: f64,
    /// Table 1's rounded cpa, when the case is a Table 1 case.
    pub paper_cpa: Option<f64>,
    /// Table 1's rounded angle.
    pub paper_angle_deg: Option<f64>,
    /// Table 1's phase.
    pub paper_phase_rad: Option<f64>,
    /// Table 1's amplitude.
    pub paper_amplitude_rad: Option<f64>,
}

/// One phase + fudge pass.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Pass {
    /// Pass number (1 = the paper's single pass).
    pub pass: usize,
    /// Phase after the pass.
    pub phase_rad: f64,
    /// Fudge factor after the pass.
    pub fudge_factor: f64,
    /// The three contrasts after the pass.
    pub contrast: Contrasts,
}

/// `summary.json` of `snwfc null` (stable keys, plus more).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NullSummary {
    /// Case name.
    pub case: String,
    /// Point of interest, lambda/D, `[x, y]` (y up).
    pub point_of_interest_lambda_d: [f64; 2],
    /// The nearest pixel's centre, lambda/D.
    pub nearest_pixel_lambda_d: [f64; 2],
    /// Where the point sits on the star's Airy pattern.
    pub point_geometry: PointGeometry,
    /// The anti-speckle.
    pub anti_speckle: AntiSpeckle,
    /// Final fudge factor `f` (amplitude / initial amplitude).
    pub fudge_factor: f64,
    /// The initial amplitude of eq. 1 as printed.
    pub initial_amplitude_eq1_rad: f64,
    /// The initial amplitude of the exact first-order cancellation.
    pub initial_amplitude_bessel_rad: f64,
    /// Which one the scan started from.
    pub initial_amplitude: InitialAmplitude,
    /// Contrasts with spot and speckle only.
    pub initial_contrast: Contrasts,
    /// Contrasts after the scans.
    pub final_contrast: Contrasts,
    /// The paper's single pass (phase scan then fudge scan once).
    pub single_pass: Pass,
    /// Every pass, the first being the single pass.
    pub passes: Vec<Pass>,
    /// The figure of merit minimised.
    pub figure_of_merit: FigureOfMerit,
    /// Origin of eq. 5.
    pub origin: OriginChoice,
    /// Which copy of the speckle is the point of interest.
    pub side: Side,
    /// Radius of the disc figure of merit, lambda/D.
    pub disc_radius_lambda_d: f64,
    /// Image size, beam ratio, pupil pixels and supersampling.
    pub image_size: usize,
    /// Pixels per lambda/D.
    pub beam_ratio: f64,
    /// Pupil pixels across.
    pub pupil_pixels: usize,
    /// Grey-pupil supersampling.
    pub supersampling: usize,
    /// Figure-of-merit evaluations in the scans.
    pub evaluations: usize,
    /// Peak memory estimated from the config before the run (bytes; [`crate::memory`]).
    pub peak_memory_estimate_bytes: u64,
    /// Wall time of the run (seconds).
    pub runtime_s: f64,
    /// Wall time per stage: `setup` (pupil, engine), `scans`, `images` (seconds).
    pub stage_times_s: StageTimes,
}

/// Wall time per stage of a nulling run, seconds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StageTimes {
    /// Grey pupil, waves and the engine's precomputed DFTs.
    pub setup: f64,
    /// Initial amplitudes, phase curve and every scan.
    pub scans: f64,
    /// The two full-size images.
    pub images: f64,
}

/// Everything a run produces.
pub struct NullResult {
    /// The summary.
    pub summary: NullSummary,
    /// Contrast image with spot and speckle only (`image_size` square, row 0 at the bottom).
    pub before: Array2<f64>,
    /// Contrast image with the final anti-speckle.
    pub after: Array2<f64>,
    /// Dense noiseless phase curve at the initial amplitude: `(phase, contrasts)` (Fig. 5a).
    pub phase_curve: Vec<(f64, Contrasts)>,
}

/// Table 1's anti-speckle `(cpa, angle, phase, amplitude)` for the two paper cases.
pub fn paper_anti_speckle(case: &str) -> Option<(f64, f64, f64, f64)> {
    match case {
        "airy-ring" => Some((2.0, 135.0, -2.57, 0.94)),
        "dark-ring" => Some((2.4, 142.0, 0.84, 0.85)),
        _ => None,
    }
}
