//! The configuration of the super-Nyquist SCC experiment (paper section 3, Fig. 6): the
//! optics (pupil, APLC focal mask, apodizer, Lyot stop), the SCC reference hole, the
//! aberrations, the phase plate, the dark hole, the control and its calibration cache, their
//! defaults (the paper's values), the validation of every field, and the calibration's
//! identity (the cache key).

use crate::bounds::{check, finite_within, one_of};
use crate::error::Result;
use coronagraph::config::FocalMaskConfig;
use optics_core::RobustStd;
use scc::cache::CacheKey;
use scc::Regularisation;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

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
        let pupil_ok = (16..=2048).contains(&c.pupil_pixels);
        check(pupil_ok, "pupil_pixels", c.pupil_pixels, "16 to 2048")?;
        let image_ok = c.image_size >= 2 * c.pupil_pixels && c.image_size <= 8192;
        let size = c.image_size;
        check(image_ok, "image_size", size, "2 x pupil_pixels to 8192")?;
        let ss_ok = (1..=16).contains(&c.supersampling);
        check(ss_ok, "supersampling", c.supersampling, "1 to 16")?;
        let act_ok = (4..=128).contains(&c.n_actuators);
        check(act_ok, "n_actuators", c.n_actuators, "4 to 128")?;
        let act = c.n_actuators;
        let sampled = act as f64 <= c.pupil_pixels as f64 / 2.0;
        check(sampled, "n_actuators", act, "at most pupil_pixels / 2")?;
        one_of("pupil", &c.pupil, &["gpi", "circular"])?;
        let fpm = c.fpm_diameter_lambda_d;
        finite_within("fpm_diameter_lambda_d", fpm, 1.0, 32.0, "[1, 32] lambda/D")?;
        let fpm_samples = c.fpm_samples_per_lambda_d;
        finite_within(
            "fpm_samples_per_lambda_d",
            fpm_samples,
            2.0,
            16.0,
            "[2, 16]",
        )?;
        one_of("apodizer", &c.apodizer, &["eigen", "none"])?;
        if c.apodizer == "eigen" {
            FocalMaskConfig {
                diameter_lambda_d: c.fpm_diameter_lambda_d,
                samples_per_lambda_d: c.fpm_samples_per_lambda_d,
            }
            .check_design_samples("fpm_diameter_lambda_d")
            .map_err(|e| match e {
                coronagraph::Error::Param(p) => crate::Error::Param(p),
                other => other.into(),
            })?;
        }
        let candidates_ok = (1..=32).contains(&c.apodizer_candidates);
        check(
            candidates_ok,
            "apodizer_candidates",
            c.apodizer_candidates,
            "1 to 32",
        )?;
        one_of("lyot_stop", &c.lyot_stop, &["gpi-080m12_04", "pupil"])?;
        let a = &c.aberrations;
        finite_within(
            "aberrations.phase_rms_nm",
            a.phase_rms_nm,
            0.0,
            500.0,
            "[0, 500] nm",
        )?;
        finite_within(
            "aberrations.amplitude_rms",
            a.amplitude_rms,
            0.0,
            0.2,
            "[0, 0.2]",
        )?;
        finite_within("aberrations.exponent", a.exponent, -6.0, 0.0, "[-6, 0]")?;
        one_of("aberrations.rms_band", &a.rms_band, &["dm", "all"])?;
        let z = a.zernikes_removed;
        check(z <= 66, "aberrations.zernikes_removed", z, "0 to 66")?;
        let p = &c.phase_plate;
        finite_within(
            "phase_plate.amplitude_nm",
            p.amplitude_nm,
            0.0,
            500.0,
            "[0, 500] nm",
        )?;
        let finite_angle = p.angle_deg.is_finite();
        check(
            finite_angle,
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
        one_of("dark_hole.side", &d.side, &["far", "near"])?;
        let finite_direction = d.direction_deg.is_finite();
        check(
            finite_direction,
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
        one_of(
            "control.regularisation",
            &k.regularisation,
            &["truncated", "tikhonov"],
        )?;
        check(
            k.regularisation_parameter.is_finite()
                && k.regularisation_parameter > 0.0
                && k.regularisation_parameter < 1.0,
            "control.regularisation_parameter",
            k.regularisation_parameter,
            "(0, 1)",
        )?;
        one_of("control.weighting", &k.weighting, &["none", "reference"])?;
        check(
            k.gain.is_finite() && k.gain > 0.0 && k.gain <= 2.0,
            "control.gain",
            k.gain,
            "(0, 2]",
        )?;
        one_of("control.precision", &k.precision, &["f64", "f32"])?;
        let iterations_ok = (1..=20).contains(&k.iterations);
        check(iterations_ok, "control.iterations", k.iterations, "1 to 20")?;
        let n = &c.photon_noise;
        finite_within(
            "photon_noise.peak_photons",
            n.peak_photons,
            1.0,
            1e18,
            "[1, 1e18]",
        )?;
        one_of(
            "contrast_estimator",
            &c.contrast_estimator,
            &["biweight", "mad"],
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
            let ok = v.is_finite() && *v > 0.0 && *v <= 0.5;
            check(ok, "sweep.hole_diameters_d", v, "(0, 0.5] D each")?;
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

    /// The least squares' regularisation of `control`.
    pub(crate) fn regularisation(&self) -> Regularisation {
        let v = self.control.regularisation_parameter;
        if self.control.regularisation == "tikhonov" {
            Regularisation::Tikhonov { alpha: v }
        } else {
            Regularisation::Truncated { rcond: v }
        }
    }

    /// Radians of phase for `nm` of wavefront at the wavelength.
    pub(crate) fn phase_rad(&self, nm: f64) -> f64 {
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
