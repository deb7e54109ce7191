//! Super-Nyquist wavefront control with the self-coherent camera (paper section 3, Fig. 6).
//!
//! GPI pupil x power-law phase screen (40 nm rms in the DM band, -2 PSD, first 21 Zernikes
//! removed) x 1% amplitude errors x 60 nm sine phase plate at `1.1 N_act` cycles per aperture
//! x DM -> APLC (numerically designed apodizer, 5.6 lambda/D occulter, GPI 080m12_04 Lyot stop
//! with the SCC reference hole) -> image -> `I-` -> least squares on the sine/cosine
//! interaction matrix -> DM command -> corrected image -> robust-std contrast in the half dark
//! hole on the far side of the plate's spot.
//!
//! ## Decisions (paper-notes.md, section 3), each a config field
//! - Amplitudes are **wavefront** nm (phase `2 pi nm / lambda`): the 60 nm plate is 0.228 rad,
//!   the 21 nm reference modes 0.080 rad. The plate is eq. 5 with the pupil-centre origin.
//! - "40 nm rms" is the rms of the screen's DM-band part (`rms_band = "dm"`, the first author's
//!   normalisation); the first 21 Noll Zernikes are removed by least squares over the pupil
//!   (the clean equivalent of the paper's fit on images); the amplitude screen is not.
//! - The interaction matrix is calibrated around the entrance field with the plate **and the
//!   static aberrations** (`calibrate_with_aberrations = true`, the default): a daytime
//!   calibration on the instrument sees its static aberrations, and the SCC reference is
//!   starlight diffracted by the focal mask, which the aberrations change (paper-notes.md). At
//!   the paper's size the unaberrated calibration gains about 2x, the aberrated one about 3x
//!   (seed 1). `false` calibrates around the unaberrated pupil with the plate.
//! - The control region leaves out the plate's spot (`spot_exclusion_lambda_d`, as the contrast
//!   does) and the modes whose copy falls there; without the plate, the modes inside the mask.
//! - Contrast: the science image with the reference hole closed, normalised to the peak of the
//!   unaberrated image without the focal mask (apodizer and stop in place, hole closed); the
//!   robust std is Tukey's biweight (IDL `ROBUST_SIGMA`) by default, `"mad"` otherwise.
//!   Both readings of the paper's "raw contrast" are reported: with the plate (the headline)
//!   and the same region without the plate.
//! - The least squares: Tikhonov with `alpha = 1e-3` of the largest eigenvalue of `R^T R` (the
//!   default: gain 3.9 at seed 1), or truncated eigenvalues below `rcond` of the largest
//!   (Gerard's `pinv(rcond=1e-4)`: gain 3.0 at seed 1).

use crate::error::{config_error, Result};
use coronagraph::config::{ApodizerConfig, FocalMaskConfig, LyotStopConfig, PupilConfig};
use coronagraph::Aplc;
use dm::{FourierModeSet, Origin, SineWave, SineWaveSet};
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::screens::{PowerLawScreen, RmsBand};
use optics_core::zernike::ZernikeBasis;
use optics_core::{ensure_finite, AmplitudeMask, Field, Grid, RobustStd};
use rand::SeedableRng;
use rand_distr::{Distribution, Poisson};
use scc::cache::{self, CacheKey, CacheStatus};
use scc::{
    contrast, reference_weights, Controller, Extractor, HalfDarkHole, LinearResponse,
    ModeSynthesis, ReferenceHole, Region, Regularisation, SccModel, Solution,
};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::time::Instant;

/// Version of the calibration's bytes (the cache key's second input, with
/// [`SccConfig::calibration_identity`]): bump it in any commit that changes what a given
/// configuration calibrates to (the models, the modes, the solve), so that an old cache is
/// recomputed instead of reused. The test `snwfc/tests/calibration_version.rs` ties it to the
/// code: it calibrates a small configuration and compares its values with
/// [`CALIBRATION_FINGERPRINT`], recorded with this version.
pub const CALIBRATION_VERSION: u32 = 2;

/// What the calibration of the small test configuration (`configs/scc-small.toml`) gave when
/// [`CALIBRATION_VERSION`] was set: the sum of its eigenvalues, the Frobenius norm of `S` and a
/// seeded projection of `S` (the definitions are in `snwfc/tests/calibration_version.rs`).
pub const CALIBRATION_FINGERPRINT: [f64; 3] =
    [2.1664033547686262e-10, 27565910.09780021, 897293.968434781];

/// Configuration of `snwfc scc` (defaults: the paper's section 3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SccConfig {
    /// Wavelength, m (1.65e-6).
    pub wavelength_m: f64,
    /// Pupil pixels across (253).
    pub pupil_pixels: usize,
    /// Image side (1012: beam ratio 4).
    pub image_size: usize,
    /// Supersampling of the grey pupil and stop.
    pub supersampling: usize,
    /// DM actuators across (32).
    pub n_actuators: usize,
    /// `gpi` or `circular`.
    pub pupil: String,
    /// Occulting disk diameter, lambda/D (5.6).
    pub fpm_diameter_lambda_d: f64,
    /// MFT samples per lambda/D on the mask (6).
    pub fpm_samples_per_lambda_d: f64,
    /// `eigen` (designed APLC apodizer) or `none` (classical Lyot).
    pub apodizer: String,
    /// Eigenfunctions examined for the largest peak throughput (1 = largest eigenvalue).
    pub apodizer_candidates: usize,
    /// `gpi-080m12_04` or `pupil`.
    pub lyot_stop: String,
    /// The SCC reference hole.
    pub reference_hole: HoleConfig,
    /// The aberrations.
    pub aberrations: AberrationConfig,
    /// The super-Nyquist phase plate.
    pub phase_plate: PlateConfig,
    /// The dark hole.
    pub dark_hole: DarkHoleConfig,
    /// Calibration and correction.
    pub control: ControlConfig,
    /// Photon noise on the SCC images (off by default).
    pub photon_noise: PhotonNoiseConfig,
    /// `biweight` (IDL ROBUST_SIGMA) or `mad`.
    pub contrast_estimator: String,
    /// Calibration cache.
    pub cache: CacheConfig,
    /// Sweeps printed as tables (empty: none).
    pub sweep: SweepConfig,
}

/// The reference hole.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HoleConfig {
    /// Separation `epsilon0`, D (1.5).
    pub separation_d: f64,
    /// Diameter, D (default `1.22 sqrt(2) / N_act`).
    pub diameter_d: Option<f64>,
    /// Position angle, degrees (0).
    pub angle_deg: f64,
    /// Radius of the side-lobe mask, D (default: the lobe, capped clear of the central peak).
    pub sideband_radius_d: Option<f64>,
}

/// The aberrations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AberrationConfig {
    /// Phase rms, nm of wavefront (40).
    pub phase_rms_nm: f64,
    /// Amplitude rms, fraction (0.01).
    pub amplitude_rms: f64,
    /// PSD power law (-2).
    pub exponent: f64,
    /// `dm` (rms of the part below N_act/2 cycles per D) or `all`.
    pub rms_band: String,
    /// Noll Zernikes removed from the phase (21).
    pub zernikes_removed: usize,
    /// Seed (phase: `seed`, amplitude: `seed + 1`).
    pub seed: u64,
}

/// The sine phase plate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlateConfig {
    /// Whether the plate is in (false: the sub-Nyquist control run).
    pub enabled: bool,
    /// Semi-amplitude, nm of wavefront (60).
    pub amplitude_nm: f64,
    /// Cycles per aperture as a multiple of N_act (1.1).
    pub cpa_factor: f64,
    /// Position angle of eq. 5, degrees (0: spot at +x).
    pub angle_deg: f64,
}

/// The half dark hole.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DarkHoleConfig {
    /// `far` (the side of the spot away from the star, the paper's) or `near`.
    pub side: String,
    /// Without the plate: direction of the half dark hole from the star, degrees (0: +x).
    pub direction_deg: f64,
    /// Removed from each edge for the contrast, lambda/D (1).
    pub edge_lambda_d: f64,
    /// Removed around the super-Nyquist spot for the contrast, lambda/D (5).
    pub spot_exclusion_lambda_d: f64,
}

/// Calibration and correction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControlConfig {
    /// Reference mode amplitude, nm of wavefront (21).
    pub reference_amplitude_nm: f64,
    /// Offset of the mode frequency grid, cycles per D (0.5).
    pub mode_offset: f64,
    /// `tikhonov` (default) or `truncated`.
    pub regularisation: String,
    /// Relative parameter (tikhonov: alpha, default 1e-3; truncated: rcond, e.g. 1e-4).
    pub regularisation_parameter: f64,
    /// Weight the least squares by `1 / |A_ref|` (`reference`) or not (`none`, the paper's).
    pub weighting: String,
    /// Loop gain (1).
    pub gain: f64,
    /// Iterations (1 in the paper).
    pub iterations: usize,
    /// Recalibrate around the current DM command at each iteration after the first (with the
    /// aberrations when `calibrate_with_aberrations`, as the first calibration).
    pub recalibrate: bool,
    /// Calibrate around the aberrated field (default) instead of the unaberrated one.
    pub calibrate_with_aberrations: bool,
    /// Storage of the least-squares solution in the correction: `f64` (default) or `f32`
    /// (half the bytes read per step; the corrected contrast moves by far less than 1%,
    /// tested). The calibration and its cache are f64 either way.
    pub precision: String,
}

/// Photon noise on the SCC images used for `I-`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhotonNoiseConfig {
    /// On or off.
    pub enabled: bool,
    /// Photons in the peak pixel of the non-coronagraphic image.
    pub peak_photons: f64,
    /// Seed.
    pub seed: u64,
}

/// The calibration cache.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CacheConfig {
    /// On or off.
    pub enabled: bool,
    /// Folder (default: `<out>/cache` for the CLI; none in the library).
    pub dir: Option<PathBuf>,
}

/// Sweeps (each value one full run with one iteration, printed as a table).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct SweepConfig {
    /// Plate cpa factors (multiples of N_act).
    pub cpa_factors: Vec<f64>,
    /// Reference-hole diameters, D.
    pub hole_diameters_d: Vec<f64>,
}

impl Default for SccConfig {
    fn default() -> Self {
        Self {
            wavelength_m: 1.65e-6,
            pupil_pixels: 253,
            image_size: 1012,
            supersampling: 4,
            n_actuators: 32,
            pupil: "gpi".into(),
            fpm_diameter_lambda_d: 5.6,
            fpm_samples_per_lambda_d: 6.0,
            apodizer: "eigen".into(),
            apodizer_candidates: 8,
            lyot_stop: "gpi-080m12_04".into(),
            reference_hole: HoleConfig::default(),
            aberrations: AberrationConfig::default(),
            phase_plate: PlateConfig::default(),
            dark_hole: DarkHoleConfig::default(),
            control: ControlConfig::default(),
            photon_noise: PhotonNoiseConfig::default(),
            contrast_estimator: "biweight".into(),
            cache: CacheConfig::default(),
            sweep: SweepConfig::default(),
        }
    }
}

impl Default for HoleConfig {
    fn default() -> Self {
        Self {
            separation_d: 1.5,
            diameter_d: None,
            angle_deg: 0.0,
            sideband_radius_d: None,
        }
    }
}

impl Default for AberrationConfig {
    fn default() -> Self {
        Self {
            phase_rms_nm: 40.0,
            amplitude_rms: 0.01,
            exponent: -2.0,
            rms_band: "dm".into(),
            zernikes_removed: 21,
            seed: 1,
        }
    }
}

impl Default for PlateConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            amplitude_nm: 60.0,
            cpa_factor: 1.1,
            angle_deg: 0.0,
        }
    }
}

impl Default for DarkHoleConfig {
    fn default() -> Self {
        Self {
            side: "far".into(),
            direction_deg: 0.0,
            edge_lambda_d: 1.0,
            spot_exclusion_lambda_d: 5.0,
        }
    }
}

impl Default for ControlConfig {
    fn default() -> Self {
        Self {
            reference_amplitude_nm: 21.0,
            mode_offset: 0.5,
            regularisation: "tikhonov".into(),
            regularisation_parameter: 1e-3,
            weighting: "none".into(),
            gain: 1.0,
            iterations: 1,
            recalibrate: false,
            calibrate_with_aberrations: true,
            precision: "f64".into(),
        }
    }
}

impl Default for PhotonNoiseConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            peak_photons: 1e10,
            seed: 7,
        }
    }
}

impl Default for CacheConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            dir: None,
        }
    }
}

fn check(ok: bool, field: &str, value: impl ToString, allowed: &str) -> Result<()> {
    if ok {
        Ok(())
    } else {
        Err(config_error(field, value, allowed))
    }
}

impl SccConfig {
    /// Checks every field's range (the geometry is checked when the model is built).
    pub fn validate(&self) -> Result<()> {
        let c = self;
        check(
            c.wavelength_m.is_finite() && c.wavelength_m > 0.0 && c.wavelength_m < 1e-3,
            "wavelength_m",
            c.wavelength_m,
            "(0, 1e-3) m",
        )?;
        check(
            (16..=2048).contains(&c.pupil_pixels),
            "pupil_pixels",
            c.pupil_pixels,
            "16 to 2048",
        )?;
        check(
            c.image_size >= 2 * c.pupil_pixels && c.image_size <= 8192,
            "image_size",
            c.image_size,
            "2 x pupil_pixels to 8192",
        )?;
        check(
            (1..=16).contains(&c.supersampling),
            "supersampling",
            c.supersampling,
            "1 to 16",
        )?;
        check(
            (4..=128).contains(&c.n_actuators),
            "n_actuators",
            c.n_actuators,
            "4 to 128",
        )?;
        check(
            c.n_actuators as f64 <= c.pupil_pixels as f64 / 2.0,
            "n_actuators",
            c.n_actuators,
            "at most pupil_pixels / 2",
        )?;
        check(
            ["gpi", "circular"].contains(&c.pupil.as_str()),
            "pupil",
            &c.pupil,
            "\"gpi\" or \"circular\"",
        )?;
        check(
            c.fpm_diameter_lambda_d.is_finite() && (1.0..=32.0).contains(&c.fpm_diameter_lambda_d),
            "fpm_diameter_lambda_d",
            c.fpm_diameter_lambda_d,
            "[1, 32] lambda/D",
        )?;
        check(
            c.fpm_samples_per_lambda_d.is_finite()
                && (2.0..=16.0).contains(&c.fpm_samples_per_lambda_d),
            "fpm_samples_per_lambda_d",
            c.fpm_samples_per_lambda_d,
            "[2, 16]",
        )?;
        check(
            ["eigen", "none"].contains(&c.apodizer.as_str()),
            "apodizer",
            &c.apodizer,
            "\"eigen\" or \"none\"",
        )?;
        if c.apodizer == "eigen" {
            FocalMaskConfig {
                diameter_lambda_d: c.fpm_diameter_lambda_d,
                samples_per_lambda_d: c.fpm_samples_per_lambda_d,
            }
            .check_design_samples("fpm_diameter_lambda_d")
            .map_err(|e| match e {
                coronagraph::Error::Config {
                    field,
                    value,
                    allowed,
                } => config_error(field, value, allowed),
                other => other.into(),
            })?;
        }
        check(
            (1..=32).contains(&c.apodizer_candidates),
            "apodizer_candidates",
            c.apodizer_candidates,
            "1 to 32",
        )?;
        check(
            ["gpi-080m12_04", "pupil"].contains(&c.lyot_stop.as_str()),
            "lyot_stop",
            &c.lyot_stop,
            "\"gpi-080m12_04\" or \"pupil\"",
        )?;
        let a = &c.aberrations;
        check(
            a.phase_rms_nm.is_finite() && (0.0..=500.0).contains(&a.phase_rms_nm),
            "aberrations.phase_rms_nm",
            a.phase_rms_nm,
            "[0, 500] nm",
        )?;
        check(
            a.amplitude_rms.is_finite() && (0.0..=0.2).contains(&a.amplitude_rms),
            "aberrations.amplitude_rms",
            a.amplitude_rms,
            "[0, 0.2]",
        )?;
        check(
            a.exponent.is_finite() && (-6.0..=0.0).contains(&a.exponent),
            "aberrations.exponent",
            a.exponent,
            "[-6, 0]",
        )?;
        check(
            ["dm", "all"].contains(&a.rms_band.as_str()),
            "aberrations.rms_band",
            &a.rms_band,
            "\"dm\" or \"all\"",
        )?;
        check(
            a.zernikes_removed <= 66,
            "aberrations.zernikes_removed",
            a.zernikes_removed,
            "0 to 66",
        )?;
        let p = &c.phase_plate;
        check(
            p.amplitude_nm.is_finite() && (0.0..=500.0).contains(&p.amplitude_nm),
            "phase_plate.amplitude_nm",
            p.amplitude_nm,
            "[0, 500] nm",
        )?;
        check(
            p.angle_deg.is_finite(),
            "phase_plate.angle_deg",
            p.angle_deg,
            "finite degrees",
        )?;
        if p.enabled {
            check(p.cpa_factor.is_finite() && p.cpa_factor > 0.5, "phase_plate.cpa_factor", p.cpa_factor, "> 0.5: the plate's spot must lie outside the DM's Nyquist region (cpa > N_act / 2)")?;
            let cpa = p.cpa_factor * c.n_actuators as f64;
            let limit = 0.5 * c.pupil_pixels as f64;
            check(
                cpa < limit,
                "phase_plate.cpa_factor",
                p.cpa_factor,
                &format!(
                    "below {:.3}: cpa must stay under the pupil grid's Nyquist limit {limit}",
                    limit / c.n_actuators as f64
                ),
            )?;
        }
        let d = &c.dark_hole;
        check(
            ["far", "near"].contains(&d.side.as_str()),
            "dark_hole.side",
            &d.side,
            "\"far\" or \"near\"",
        )?;
        check(
            d.direction_deg.is_finite(),
            "dark_hole.direction_deg",
            d.direction_deg,
            "finite degrees",
        )?;
        check(
            d.edge_lambda_d.is_finite()
                && d.edge_lambda_d >= 0.0
                && d.edge_lambda_d < 0.25 * c.n_actuators as f64,
            "dark_hole.edge_lambda_d",
            d.edge_lambda_d,
            "[0, N_act / 4) lambda/D",
        )?;
        check(
            d.spot_exclusion_lambda_d.is_finite()
                && (0.0..=c.n_actuators as f64 / 2.0).contains(&d.spot_exclusion_lambda_d),
            "dark_hole.spot_exclusion_lambda_d",
            d.spot_exclusion_lambda_d,
            "[0, N_act / 2] lambda/D",
        )?;
        let k = &c.control;
        check(
            k.reference_amplitude_nm.is_finite()
                && k.reference_amplitude_nm > 0.0
                && k.reference_amplitude_nm <= 100.0,
            "control.reference_amplitude_nm",
            k.reference_amplitude_nm,
            "(0, 100] nm",
        )?;
        check(
            k.mode_offset.is_finite() && (0.0..1.0).contains(&k.mode_offset),
            "control.mode_offset",
            k.mode_offset,
            "[0, 1)",
        )?;
        check(
            ["truncated", "tikhonov"].contains(&k.regularisation.as_str()),
            "control.regularisation",
            &k.regularisation,
            "\"truncated\" or \"tikhonov\"",
        )?;
        check(
            k.regularisation_parameter.is_finite()
                && k.regularisation_parameter > 0.0
                && k.regularisation_parameter < 1.0,
            "control.regularisation_parameter",
            k.regularisation_parameter,
            "(0, 1)",
        )?;
        check(
            ["none", "reference"].contains(&k.weighting.as_str()),
            "control.weighting",
            &k.weighting,
            "\"none\" or \"reference\"",
        )?;
        check(
            k.gain.is_finite() && k.gain > 0.0 && k.gain <= 2.0,
            "control.gain",
            k.gain,
            "(0, 2]",
        )?;
        check(
            ["f64", "f32"].contains(&k.precision.as_str()),
            "control.precision",
            &k.precision,
            "\"f64\" or \"f32\"",
        )?;
        check(
            (1..=20).contains(&k.iterations),
            "control.iterations",
            k.iterations,
            "1 to 20",
        )?;
        let n = &c.photon_noise;
        check(
            n.peak_photons.is_finite() && n.peak_photons >= 1.0 && n.peak_photons <= 1e18,
            "photon_noise.peak_photons",
            n.peak_photons,
            "[1, 1e18]",
        )?;
        check(
            ["biweight", "mad"].contains(&c.contrast_estimator.as_str()),
            "contrast_estimator",
            &c.contrast_estimator,
            "\"biweight\" or \"mad\"",
        )?;
        for v in &c.sweep.cpa_factors {
            check(
                v.is_finite() && *v > 0.5,
                "sweep.cpa_factors",
                v,
                "> 0.5 each",
            )?;
        }
        for v in &c.sweep.hole_diameters_d {
            check(
                v.is_finite() && *v > 0.0 && *v <= 0.5,
                "sweep.hole_diameters_d",
                v,
                "(0, 0.5] D each",
            )?;
        }
        Ok(())
    }

    /// The robust std estimator.
    pub fn estimator(&self) -> RobustStd {
        if self.contrast_estimator == "mad" {
            RobustStd::Mad
        } else {
            RobustStd::Biweight
        }
    }

    fn regularisation(&self) -> Regularisation {
        let v = self.control.regularisation_parameter;
        if self.control.regularisation == "tikhonov" {
            Regularisation::Tikhonov { relative: v }
        } else {
            Regularisation::Truncated { rcond: v }
        }
    }

    fn phase_rad(&self, nm: f64) -> f64 {
        2.0 * std::f64::consts::PI * nm * 1e-9 / self.wavelength_m
    }

    /// The canonical text of everything the calibration depends on (the cache key's input):
    /// optics, hole, plate, dark hole, modes and regularisation; not the aberrations (unless
    /// the calibration uses them), the noise, the iterations or the cache settings.
    pub fn calibration_identity(&self) -> String {
        let mut c = self.clone();
        c.control.iterations = 1;
        c.control.gain = 1.0;
        c.control.recalibrate = false;
        c.control.precision = "f64".into();
        c.photon_noise = PhotonNoiseConfig::default();
        c.cache = CacheConfig::default();
        c.sweep = SweepConfig::default();
        c.contrast_estimator = "biweight".into();
        c.dark_hole.edge_lambda_d = 0.0;
        c.dark_hole.spot_exclusion_lambda_d = 0.0;
        if !c.control.calibrate_with_aberrations {
            c.aberrations = AberrationConfig::default();
        }
        serde_json::to_string(&c).expect("config serialises")
    }

    /// The calibration cache key: [`SccConfig::calibration_identity`] and
    /// [`CALIBRATION_VERSION`] (what determines the calibration's bytes).
    pub fn calibration_key(&self) -> CacheKey {
        CacheKey::new(
            &self.calibration_identity(),
            &format!("calibration-format {CALIBRATION_VERSION}"),
        )
    }
}

/// One entry of the contrast per iteration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IterationContrast {
    /// 0 = raw, 1 = after the first correction, ...
    pub iteration: usize,
    /// Contrast in the scored half dark hole.
    pub contrast: f64,
}

/// The dark hole's extent in the summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DarkHoleSummary {
    /// Pixels of the control region (the measurement).
    pub pixels: usize,
    /// Pixels of the scored region (edges and spot removed).
    pub scored_pixels: usize,
    /// Range of x of the control region, lambda/D.
    pub x_range_lambda_d: (f64, f64),
    /// Range of y of the control region, lambda/D.
    pub y_range_lambda_d: (f64, f64),
    /// `far` or `near` of the spot, or `sub-nyquist`.
    pub kind: String,
}

/// The reference hole in the summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HoleSummary {
    /// Separation, D.
    pub separation_d: f64,
    /// Diameter, D.
    pub diameter_d: f64,
    /// Angle, degrees.
    pub angle_deg: f64,
}

/// The side lobe in the summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SidebandSummary {
    /// Lobe radius, D.
    pub lobe_radius_d: f64,
    /// Extraction mask radius, D.
    pub mask_radius_d: f64,
    /// Farthest reach along x or y, D.
    pub reach_d: f64,
    /// Sampled half extent, D.
    pub limit_d: f64,
}

/// `summary.json` of `snwfc scc`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SccSummary {
    /// Raw contrast (plate in, if enabled), before any correction.
    pub raw_contrast: f64,
    /// The same region without the plate (the other reading of "raw"; equals raw without it).
    pub raw_contrast_without_plate: f64,
    /// After the first iteration.
    pub corrected_contrast: f64,
    /// `raw_contrast / corrected_contrast`.
    pub gain: f64,
    /// Contrast per iteration, iteration 0 = raw.
    pub iterations: Vec<IterationContrast>,
    /// Number of DM modes.
    pub modes: usize,
    /// Eigenvalues kept by the regularisation.
    pub modes_kept: usize,
    /// The dark hole.
    pub dark_hole: DarkHoleSummary,
    /// The reference hole.
    pub reference_hole: HoleSummary,
    /// Whether the side lobe wraps at this sampling.
    pub sidelobe_wraps: bool,
    /// Side-lobe numbers.
    pub sideband: SidebandSummary,
    /// Warnings (side-lobe wrap, ...).
    pub warnings: Vec<String>,
    /// Plate cpa (0 without the plate).
    pub plate_cpa: f64,
    /// Spot position, lambda/D.
    pub spot_lambda_d: (f64, f64),
    /// Contrast estimator.
    pub contrast_estimator: String,
    /// Regularisation, in words.
    pub regularisation: String,
    /// APLC apodizer eigenvalue (0 for none).
    pub apodizer_eigenvalue: f64,
    /// Cache: `disabled`, `reused` or `computed: <reason>`.
    pub cache: String,
    /// Calibration (interaction matrix and solve, or cache load), s.
    pub calibration_s: f64,
    /// Modes per second of the interaction matrix (0 when cached).
    pub modes_per_s: f64,
    /// The first correction step, s: `I-` extraction from the SCC frame at the dark-hole
    /// pixels, the least-squares product and the DM command ([`StepTimes::correction_s`]);
    /// the simulated frame and the science image are timed apart ([`SccRun::step_times`]).
    pub correction_s: f64,
    /// Peak memory estimated from the config before the run (bytes; [`crate::memory`]).
    pub peak_memory_estimate_bytes: u64,
    /// Whole run, s.
    pub runtime_s: f64,
}

/// Everything a run produces.
#[derive(Debug, Clone)]
pub struct SccRun {
    /// The summary.
    pub summary: SccSummary,
    /// Contrast image before (hole closed, normalised).
    pub before: Array2<f64>,
    /// Contrast image after the last iteration.
    pub after: Array2<f64>,
    /// Contrast image after the first iteration.
    pub after_first: Array2<f64>,
    /// The control dark hole as a 0/1 image.
    pub control_mask: Array2<f64>,
    /// The scored dark hole as a 0/1 image.
    pub score_mask: Array2<f64>,
    /// The final DM phase, radians.
    pub dm_phase: Array2<f64>,
    /// Beam ratio.
    pub beam_ratio: f64,
    /// Wall-clock times of each iteration (not in the summary JSON, which stays the same
    /// bytes from run to run apart from its `*_s` fields).
    pub step_times: Vec<StepTimes>,
}

/// Wall-clock times of one iteration, s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepTimes {
    /// The simulated SCC frame (hole open; the camera's job on an instrument), photon noise
    /// included.
    pub frame_s: f64,
    /// The correction step a real loop runs on each frame: `I-` at the dark-hole pixels
    /// (FFT, side-lobe mask, inverse FFT), the least-squares product `S y` and the DM command
    /// (the phase of the mode coefficients on the pupil grid).
    pub correction_s: f64,
    /// The science image (hole closed) for the report.
    pub science_s: f64,
}

/// Progress callbacks: the number of modes, then one call per mode.
pub trait Progress: Sync {
    /// Calibration starts with `modes` modes.
    fn start(&self, _modes: usize) {}
    /// One mode done.
    fn tick(&self) {}
}

/// No progress reporting.
pub struct NoProgress;
impl Progress for NoProgress {}

/// The built optics of a configuration.
pub struct Setup {
    /// The SCC model.
    pub model: SccModel,
    /// Pupil amplitude on the entrance grid.
    pub pupil: Array2<f64>,
    /// Plate phase (zeros without the plate).
    pub plate: Array2<f64>,
    /// Spot position, lambda/D.
    pub spot: (f64, f64),
    /// Control region.
    pub control: Region,
    /// Scored region.
    pub score: Region,
    /// Control rectangle.
    pub dark_hole: HalfDarkHole,
    /// The modes.
    pub modes: FourierModeSet,
    /// Apodizer eigenvalue.
    pub apodizer_eigenvalue: f64,
    /// Contrast normalisation.
    pub peak: f64,
}

/// Builds the optics, the regions and the modes (all geometry errors surface here).
pub fn setup(c: &SccConfig) -> Result<Setup> {
    c.validate()?;
    let grid = Grid::pupil_across(c.pupil_pixels)?;
    // The optics come from the coronagraph crate's config builders, the same ones the
    // `coronagraph` subcommand uses, so the two experiments cannot drift apart.
    let (pupil, aperture) = PupilConfig {
        kind: c.pupil.clone(),
    }
    .build(&grid, c.supersampling)?;
    let pupil_mask = AmplitudeMask::new(grid, pupil.clone())?;
    let fpm = FocalMaskConfig {
        diameter_lambda_d: c.fpm_diameter_lambda_d,
        samples_per_lambda_d: c.fpm_samples_per_lambda_d,
    }
    .build()?;
    let apodizer_config = ApodizerConfig {
        design: c.apodizer.clone(),
        criterion: if c.apodizer_candidates <= 1 {
            "largest-eigenvalue"
        } else {
            "max-peak-throughput"
        }
        .into(),
        candidates: c.apodizer_candidates.max(1),
    };
    let (apodizer, design) = apodizer_config.build(&pupil_mask, &fpm)?;
    let eig = design.map_or(0.0, |d| d.eigenvalue);
    let stop = LyotStopConfig {
        kind: c.lyot_stop.clone(),
        outer_diameter: None,
        inner_diameter: None,
        spider_width: None,
    }
    .build(&grid, aperture.as_ref(), c.supersampling)?;
    // The SCC camera is this APLC (the coronagraph crate's one Lyot kernel) plus the hole.
    let coronagraph = Aplc::new(pupil_mask, apodizer, fpm, stop, c.image_size)?;
    let h = &c.reference_hole;
    let hole = ReferenceHole::new(
        h.separation_d,
        h.diameter_d
            .unwrap_or_else(|| ReferenceHole::mazoyer_diameter(c.n_actuators)),
        h.angle_deg,
    )?;
    let model = SccModel::new(coronagraph, hole, c.wavelength_m, h.sideband_radius_d)?;
    let half = c.n_actuators as f64 / 2.0;
    let (plate, spot, dh, kind) = if c.phase_plate.enabled {
        let cpa = c.phase_plate.cpa_factor * c.n_actuators as f64;
        let wave = SineWave::new(
            c.phase_rad(c.phase_plate.amplitude_nm),
            c.phase_plate.angle_deg,
            cpa,
            0.0,
        )?;
        let spot = wave.copy_position();
        let plate = SineWaveSet::new(vec![wave], Origin::Centre).phase_map(&grid)?;
        let mut dir = spot.1.atan2(spot.0).to_degrees();
        if c.dark_hole.side == "near" {
            dir += 180.0;
        }
        let dh = HalfDarkHole::new(spot, dir, (0.0, half), half)?;
        (plate, spot, dh, c.dark_hole.side.clone())
    } else {
        let inner = 0.5 * c.fpm_diameter_lambda_d;
        let dh = HalfDarkHole::new((0.0, 0.0), c.dark_hole.direction_deg, (inner, half), half)?;
        (
            Array2::zeros((c.pupil_pixels, c.pupil_pixels)),
            (0.0, 0.0),
            dh,
            "sub-nyquist".to_string(),
        )
    };
    let _ = kind;
    let ig = model.image_grid();
    // The control region leaves out the plate's spot (its core and first rings are the plate's
    // own light, which the DM cannot cancel in the linear regime) over the same radius as the
    // contrast; modes whose copy falls there are dropped (Gerard's scripts likewise zero the
    // modes next to the core).
    let (control_exclude, min_f) = if c.phase_plate.enabled {
        let r = c.dark_hole.spot_exclusion_lambda_d;
        (vec![(spot, r)], r)
    } else {
        (vec![], 0.5 * c.fpm_diameter_lambda_d)
    };
    let control = Region::from_half_dark_hole(&ig, &dh, &control_exclude, "dark hole")?;
    let scored = dh.shrunk(c.dark_hole.edge_lambda_d)?;
    let exclude = if c.phase_plate.enabled {
        vec![(spot, c.dark_hole.spot_exclusion_lambda_d)]
    } else {
        vec![]
    };
    let score = Region::from_half_dark_hole(&ig, &scored, &exclude, "dark hole")?;
    let modes =
        FourierModeSet::half_nyquist(c.n_actuators, dh.direction_deg, c.control.mode_offset)?
            .filtered(|m| m.radius() >= min_f);
    let peak = model.reference_peak()?;
    ensure_finite("reference peak", &peak)?;
    Ok(Setup {
        model,
        pupil,
        plate,
        spot,
        control,
        score,
        dark_hole: dh,
        modes,
        apodizer_eigenvalue: eig,
        peak,
    })
}

/// The aberrated entrance amplitude `(1 + a)` and phase `phi` (radians), seeded.
pub fn aberrations(c: &SccConfig, s: &Setup) -> Result<(Array2<f64>, Array2<f64>)> {
    let grid = *s.model.grid();
    let a = &c.aberrations;
    let band = if a.rms_band == "dm" {
        RmsBand::dm_band(c.n_actuators)
    } else {
        RmsBand::All
    };
    let phase_rms = c.phase_rad(a.phase_rms_nm);
    let mut phase = if phase_rms > 0.0 {
        PowerLawScreen::new(a.exponent, phase_rms)?
            .with_band(band)?
            .generate(&grid, &s.pupil, a.seed)?
    } else {
        Array2::zeros(s.pupil.dim())
    };
    if a.zernikes_removed > 0 && phase_rms > 0.0 {
        let basis = ZernikeBasis::new(&grid, a.zernikes_removed, 0.5)?;
        phase = basis.remove(&phase, &s.pupil, a.zernikes_removed)?.0;
    }
    let amp = if a.amplitude_rms > 0.0 {
        PowerLawScreen::new(a.exponent, a.amplitude_rms)?
            .with_band(band)?
            .generate(&grid, &s.pupil, a.seed.wrapping_add(1))?
    } else {
        Array2::zeros(s.pupil.dim())
    };
    Ok((amp, phase))
}

fn entrance(
    s: &Setup,
    amp: &Array2<f64>,
    phase: &Array2<f64>,
    plate: bool,
    dm: &Array2<f64>,
) -> Array2<Complex64> {
    ndarray::Zip::from(&s.pupil)
        .and(amp)
        .and(phase)
        .and(&s.plate)
        .and(dm)
        .map_collect(|p, a, f, pl, d| {
            Complex64::from_polar(p * (1.0 + a), f + d + if plate { *pl } else { 0.0 })
        })
}

/// Calibrates around `e0` (interaction matrix and solution).
fn calibrate(
    c: &SccConfig,
    s: &Setup,
    ex: &Extractor,
    e0: Array2<Complex64>,
    progress: &dyn Progress,
) -> Result<(Solution, f64)> {
    progress.start(s.modes.len());
    let t = Instant::now();
    let lr = LinearResponse::new(&s.model, ex, e0.clone())?;
    let im = lr.interaction_matrix(
        &s.modes,
        c.phase_rad(c.control.reference_amplitude_nm),
        &|| progress.tick(),
    )?;
    let rate = s.modes.len() as f64 / t.elapsed().as_secs_f64().max(1e-9);
    let sol = if c.control.weighting == "reference" {
        let a_ref = s.model.reference_field(&e0, ex.pixels())?;
        Solution::weighted(
            &im,
            c.regularisation(),
            Some(&reference_weights(&a_ref, 0.05)),
        )?
    } else {
        Solution::new(&im, c.regularisation())?
    };
    Ok((sol, rate))
}

fn noisy(image: &Array2<f64>, c: &SccConfig, peak: f64, iteration: usize) -> Array2<f64> {
    if !c.photon_noise.enabled {
        return image.clone();
    }
    let scale = c.photon_noise.peak_photons / peak;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(
        c.photon_noise.seed.wrapping_add(iteration as u64 * 7919),
    );
    image.mapv(|v| {
        let mean = (v * scale).max(0.0);
        let k = if mean <= 0.0 {
            0.0
        } else if mean > 1e7 {
            let g: f64 = rand_distr::StandardNormal.sample(&mut rng);
            (mean + g * mean.sqrt()).max(0.0)
        } else {
            Poisson::new(mean)
                .map(|p| p.sample(&mut rng))
                .unwrap_or(mean)
        };
        k / scale
    })
}

/// The science image (reference hole closed, contrast units: over the setup's peak) of an
/// entrance field; errors name the stage `science image` when it holds a NaN or infinity.
/// [`run`] images every science frame through this; it is public so that the guard can be
/// reached with any entrance field.
pub fn science_image(s: &Setup, entrance: &Array2<Complex64>) -> Result<Array2<f64>> {
    let image = s.model.image(entrance, false)? / s.peak;
    ensure_finite("science image", &image)?;
    Ok(image)
}

/// One correction step of section 3 with its buffers (made once): `I-` from an SCC frame
/// ([`Extractor::measure`]), the least-squares coefficients ([`Controller::coefficients_into`])
/// and the DM command increment ([`ModeSynthesis::phase_into`]). Each stage's output is checked
/// as soon as it is made, and a NaN or infinity fails with an error naming that stage:
/// `SCC frame`, `I- measurement`, `DM coefficients`, `DM command`. [`run`] feeds it the
/// simulated frame; it is public so that a frame from elsewhere (a camera, or a test injecting
/// non-finite values) takes the same path.
pub struct CorrectionStep {
    synthesis: ModeSynthesis,
    synthesis_scratch: (Vec<f64>, Vec<f64>),
    measure_scratch: scc::MeasureScratch,
    y: Vec<f64>,
    coefficients: Vec<f64>,
    delta: Array2<f64>,
}

impl CorrectionStep {
    /// Buffers for `extractor`'s measurements and `controller`'s modes on the entrance `grid`.
    pub fn new(extractor: &Extractor, controller: &Controller, grid: &Grid) -> Self {
        let synthesis = ModeSynthesis::new(&controller.modes, grid, controller.amplitude_rad);
        Self {
            synthesis_scratch: synthesis.make_scratch(),
            synthesis,
            measure_scratch: extractor.make_measure_scratch(),
            y: vec![0.0; 2 * extractor.pixels().len()],
            coefficients: vec![0.0; controller.modes.len()],
            delta: Array2::zeros((grid.n(), grid.n())),
        }
    }

    /// Adds to `dm` (radians of wavefront) the correction computed from `frame` at loop `gain`
    /// (with `single`, the f32 copy of the solution). Errors name the first non-finite stage.
    pub fn apply(
        &mut self,
        extractor: &Extractor,
        controller: &Controller,
        gain: f64,
        single: Option<&scc::SolutionF32>,
        frame: &Array2<f64>,
        dm: &mut Array2<f64>,
    ) -> Result<()> {
        ensure_finite("SCC frame", frame)?;
        extractor.measure(frame, &mut self.measure_scratch, &mut self.y)?;
        ensure_finite("I- measurement", &self.y[..])?;
        controller.coefficients_into(&self.y, gain, single, &mut self.coefficients)?;
        ensure_finite("DM coefficients", &self.coefficients[..])?;
        self.synthesis.phase_into(
            &self.coefficients,
            &mut self.synthesis_scratch,
            &mut self.delta,
        )?;
        *dm += &self.delta;
        ensure_finite("DM command", &*dm)?;
        Ok(())
    }

    /// The last `I-` measurement (real parts then imaginary parts, one per dark-hole pixel).
    pub fn measurement(&self) -> &[f64] {
        &self.y
    }

    /// The last least-squares coefficients (one per mode, gain applied).
    pub fn coefficients(&self) -> &[f64] {
        &self.coefficients
    }
}

/// Runs the experiment (module docs). The cache is used when `cache.enabled` and `cache.dir`
/// is set.
pub fn run(c: &SccConfig, progress: &dyn Progress) -> Result<SccRun> {
    let t0 = Instant::now();
    let peak_memory_estimate_bytes = c.peak_memory_bytes()?;
    let s = setup(c)?;
    let (amp, phase) = aberrations(c, &s)?;
    ensure_finite("aberrations (amplitude)", &amp)?;
    ensure_finite("aberrations (phase)", &phase)?;
    let est = c.estimator();
    let ex = s.model.extractor(&s.control)?;
    let zero = Array2::zeros(s.pupil.dim());
    let plate = c.phase_plate.enabled;
    let science = |dm: &Array2<f64>, with_plate: bool| -> Result<Array2<f64>> {
        science_image(&s, &entrance(&s, &amp, &phase, with_plate, dm))
    };
    let before = science(&zero, plate)?;
    let raw = contrast(&before, &s.score, 1.0, est);
    let raw_no_plate = if plate {
        contrast(&science(&zero, false)?, &s.score, 1.0, est)
    } else {
        raw
    };
    // Calibration (cached).
    let tc = Instant::now();
    let e0 = if c.control.calibrate_with_aberrations {
        entrance(&s, &amp, &phase, plate, &zero)
    } else {
        entrance(&s, &zero, &zero, plate, &zero)
    };
    ensure_finite("calibration entrance field", &Field(&e0))?;
    let key = c.calibration_key();
    let path = c.cache.dir.as_ref().map(|d| d.join(key.file_name()));
    let mut status = CacheStatus::Disabled;
    let mut rate = 0.0;
    let cached = match (&path, c.cache.enabled) {
        (Some(p), true) => match cache::load(p, &key) {
            Ok(sol)
                if sol.modes() == s.modes.len() && sol.measurements() == 2 * ex.pixels().len() =>
            {
                status = CacheStatus::Reused;
                Some(sol)
            }
            Ok(_) => {
                status = CacheStatus::Computed {
                    reason: "cache sizes do not match this configuration".into(),
                };
                None
            }
            Err(e) => {
                status = CacheStatus::Computed {
                    reason: e.to_string(),
                };
                None
            }
        },
        _ => None,
    };
    let solution = match cached {
        Some(sol) => sol,
        None => {
            let (sol, r) = calibrate(c, &s, &ex, e0, progress)?;
            rate = r;
            if let (Some(p), true) = (&path, c.cache.enabled) {
                if let Some(d) = p.parent() {
                    std::fs::create_dir_all(d).map_err(|e| scc::Error::Cache {
                        path: d.display().to_string(),
                        reason: format!("cannot create: {e}"),
                    })?;
                }
                cache::save(p, &key, &sol)?;
            }
            sol
        }
    };
    let calibration_s = tc.elapsed().as_secs_f64();
    let mut ctrl = Controller {
        modes: s.modes.clone(),
        amplitude_rad: c.phase_rad(c.control.reference_amplitude_nm),
        solution,
    };
    // Iterations.
    let mut dm = zero.clone();
    let mut iterations = vec![IterationContrast {
        iteration: 0,
        contrast: raw,
    }];
    let mut after = before.clone();
    let mut after_first = before.clone();
    // The correction step's buffers, made once: the DM synthesis with the modes' exponentials.
    let mut step = CorrectionStep::new(&ex, &ctrl, s.model.grid());
    let mut step_times = Vec::with_capacity(c.control.iterations);
    let mut single = (c.control.precision == "f32").then(|| ctrl.solution.to_f32());
    for it in 1..=c.control.iterations {
        if it > 1 && c.control.recalibrate {
            // Linearise around the current field: the current DM command on top of what the
            // first calibration assumed (the aberrations when it used them). Before, the
            // aberrations were left out here even with `calibrate_with_aberrations`, so the
            // recalibration linearised around a field the instrument never had.
            let e0 = if c.control.calibrate_with_aberrations {
                entrance(&s, &amp, &phase, plate, &dm)
            } else {
                entrance(&s, &zero, &zero, plate, &dm)
            };
            ctrl.solution = calibrate(c, &s, &ex, e0, &NoProgress)?.0;
            single = single.map(|_| ctrl.solution.to_f32());
        }
        // The simulated SCC frame (what the camera would deliver; not part of the step).
        let tf = Instant::now();
        let scc_image = s
            .model
            .image(&entrance(&s, &amp, &phase, plate, &dm), true)?;
        let scc_image = noisy(&scc_image, c, s.peak, it);
        let frame_s = tf.elapsed().as_secs_f64();
        // The correction step: I- from the frame, least squares, DM command.
        let tk = Instant::now();
        step.apply(
            &ex,
            &ctrl,
            c.control.gain,
            single.as_ref(),
            &scc_image,
            &mut dm,
        )?;
        let correction_s = tk.elapsed().as_secs_f64();
        // The science image (hole closed), for the report.
        let ts = Instant::now();
        after = science(&dm, plate)?;
        step_times.push(StepTimes {
            frame_s,
            correction_s,
            science_s: ts.elapsed().as_secs_f64(),
        });
        if it == 1 {
            after_first = after.clone();
        }
        iterations.push(IterationContrast {
            iteration: it,
            contrast: contrast(&after, &s.score, 1.0, est),
        });
    }
    let corrected = iterations[1].contrast;
    let sb = *s.model.sideband();
    let ((x0, x1), (y0, y1)) = s.dark_hole.ranges();
    let summary = SccSummary {
        raw_contrast: raw,
        raw_contrast_without_plate: raw_no_plate,
        corrected_contrast: corrected,
        gain: raw / corrected,
        iterations,
        modes: s.modes.len(),
        modes_kept: ctrl.solution.kept(),
        dark_hole: DarkHoleSummary {
            pixels: s.control.len(),
            scored_pixels: s.score.len(),
            x_range_lambda_d: (x0, x1),
            y_range_lambda_d: (y0, y1),
            kind: if plate {
                c.dark_hole.side.clone()
            } else {
                "sub-nyquist".into()
            },
        },
        reference_hole: HoleSummary {
            separation_d: s.model.hole().separation_d(),
            diameter_d: s.model.hole().diameter_d(),
            angle_deg: s.model.hole().angle_deg(),
        },
        sidelobe_wraps: sb.wraps,
        sideband: SidebandSummary {
            lobe_radius_d: sb.lobe_radius_d,
            mask_radius_d: sb.mask_radius_d,
            reach_d: sb.reach_d,
            limit_d: sb.limit_d,
        },
        warnings: sb.warning().into_iter().collect(),
        plate_cpa: if plate {
            c.phase_plate.cpa_factor * c.n_actuators as f64
        } else {
            0.0
        },
        spot_lambda_d: s.spot,
        contrast_estimator: est.name().into(),
        regularisation: c.regularisation().describe(),
        apodizer_eigenvalue: s.apodizer_eigenvalue,
        cache: match &status {
            CacheStatus::Disabled => "disabled".into(),
            CacheStatus::Reused => "reused".into(),
            CacheStatus::Computed { reason } => format!("computed: {reason}"),
        },
        calibration_s,
        modes_per_s: rate,
        correction_s: step_times.first().map_or(0.0, |t| t.correction_s),
        peak_memory_estimate_bytes,
        runtime_s: t0.elapsed().as_secs_f64(),
    };
    Ok(SccRun {
        summary,
        before,
        after,
        after_first,
        control_mask: s.control.mask(),
        score_mask: s.score.mask(),
        dm_phase: dm,
        beam_ratio: s.model.beam_ratio(),
        step_times,
    })
}
