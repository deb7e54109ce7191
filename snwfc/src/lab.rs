//! The NRC laboratory bench in simulation (paper section 2.3, eq. 4-5, Fig. 4, Fig. 5b).
//!
//! The bench: a 655 nm monochromatic source, the 11 x 11 ALPAO DM with 97 actuators in a
//! circular pupil ([`dm::ActuatorDm`]), a Shack-Hartmann of which 29 subapertures across are
//! used ([`wfs::ShackHartmann`]), and a science camera with photon, read, dark and background
//! noise ([`optics_core::Detector`]). The experiment is the deterministic nulling of
//! [`crate::null`] done the lab's way:
//!
//! 1. the sine waves go to the DM through the closed loop ([`wfs::ClosedLoop`]): target slopes
//!    are the eq. 4 closed form of the requested waves, reference slopes come from the flat DM;
//! 2. with spot + speckle on the DM, the anti-speckle's frequency and angle follow from geometry
//!    ([`crate::null::anti_speckle_geometry`]) and its amplitude from the exact first-order
//!    cancellation ([`crate::null::bessel_amplitude`]) of the amplitudes the loop *achieved*
//!    (eq. 1 with `f = 1` is the paper's rough estimate of the same quantity; the notes show that
//!    eq. 1 as printed cannot give Table 1's values);
//! 3. the anti-speckle phase is scanned coarse to fine; every trial phase is written through the
//!    loop, and the figure of merit is the **noisy** camera pixel nearest the point of interest,
//!    in contrast units (over the peak of the same image, as in the paper);
//! 4. the scan stops after the phase iteration (scan level) whose best value reaches the noise
//!    floor (`floor_factor` times the model's floor), like the lab "after two phase iterations we
//!    reached the SC detector noise floor ... and so we did not do any amplitude iterations";
//!    if the phase iterations end above the floor, amplitude iterations (the fudge factor of
//!    eq. 1, coarse to fine in `[fudge_min, fudge_max]` at the best phase) follow, with the same
//!    stopping rule.
//!
//! ## The 88 nm
//! We read the paper's anti-speckle amplitude "88 nm" as **wavefront** (optical path): at 655 nm
//! it is `2 pi 88 / 655 = 0.844` rad of phase, close to the exact cancellation amplitude
//! (0.883 rad for Table 1's 0.13 and 0.064 rad), whereas 88 nm of DM *surface* would be
//! 1.69 rad of phase (reflection doubles), twice what any reading of the nulling needs. Reports
//! give `amplitude_nm` (wavefront) and `amplitude_surface_nm` (half of it).
//!
//! ## Calibration of the noise floor (stated honestly)
//! The paper does not give the camera's flux, read noise or background. The defaults
//! (8e5 photo-electrons per exposure, 10 e- read noise, 20 e- background per pixel, a master
//! dark of 10 frames, 4 pixels per lambda/D) are **chosen** so the model's noise floor is of
//! the paper's order, `sigma / peak ~ 4.7e-4` per pixel (the peak of the three-wave image, `J0(a)^2` of each wave below the clear PSF) against the paper's final contrast
//! 5.6e-4: a calibration of the model to the paper, not a prediction. What the simulation then
//! tests is the rest: that the closed loop writes the waves faithfully enough, and the noisy
//! scan reaches that floor at the point of interest within a few phase iterations.
//!
//! ## Conventions
//! Everything in [`crate::null`]'s conventions (origin of eq. 5, `+1` copy at
//! `cpa (cos a, -sin a)`, y up). The sensor, DM and camera share one pupil of diameter D.

use crate::error::{config_error, Error, Result};
use crate::null::{
    anti_speckle_geometry, bessel_amplitude, point_of_interest, NullConfig, NullSetup,
    OriginChoice, SineSpec,
};
use dm::{ActuatorDm, ActuatorDmConfig, SineFit, SineWave, SineWaveSet, StrokePolicy};
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::error::{check_range, check_size};
use optics_core::{ensure_finite, Detector, FftPropagator, FocalPoints, Grid, Wavefront};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use wfs::{
    ClosedLoop, EdgeLattice, EdgeRule, LoopConfig, LoopReport, Regularisation, ShackHartmann,
    UsedCriterion,
};

/// The science camera.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraConfig {
    /// Pupil samples across D for the camera simulation.
    pub pupil_pixels: usize,
    /// Camera pixels per lambda/D (an integer; the image is `pupil_pixels * beam_ratio`).
    pub beam_ratio: f64,
    /// Supersampling of the grey pupil.
    pub supersampling: usize,
    /// Photo-electrons per exposure in the whole image (> 0).
    pub flux_photons: f64,
    /// Read noise, electrons rms per pixel (>= 0).
    pub read_noise_e: f64,
    /// Dark current, electrons per pixel per exposure (>= 0).
    pub dark_e: f64,
    /// Background, electrons per pixel per exposure (>= 0).
    pub background_e: f64,
    /// Frames in the subtracted master dark + background (>= 1).
    pub calibration_frames: usize,
    /// Radius of the disc figure of merit around the point of interest, lambda/D.
    pub disc_radius_lambda_d: f64,
}

impl Default for CameraConfig {
    fn default() -> Self {
        Self {
            pupil_pixels: 128,
            beam_ratio: 4.0,
            supersampling: 4,
            flux_photons: 8e5,
            read_noise_e: 10.0,
            dark_e: 0.0,
            background_e: 20.0,
            calibration_frames: 10,
            disc_radius_lambda_d: 0.5,
        }
    }
}

/// The actuator DM (default: the ALPAO DM97).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DmConfig {
    /// Actuators across the square grid.
    pub actuators_across: usize,
    /// Pupil diameter in actuator pitches (Nyquist = half of it, in cpa).
    pub pupil_diameter_pitches: f64,
    /// Gaussian influence one pitch away.
    pub coupling: f64,
    /// Stroke limit, nm of surface.
    pub max_stroke_nm: f64,
    /// Clip commands beyond the stroke (true) or refuse them (false).
    pub clip: bool,
}

impl Default for DmConfig {
    fn default() -> Self {
        let d = ActuatorDmConfig::default();
        Self {
            actuators_across: d.actuators_across,
            pupil_diameter_pitches: d.pupil_diameter_pitches,
            coupling: d.coupling,
            max_stroke_nm: d.max_stroke * 1e9,
            clip: true,
        }
    }
}

/// Which subapertures are used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UsedRule {
    /// At least half the subaperture inside the pupil.
    HalfIlluminated,
    /// The subaperture centre inside the pupil.
    CentreInside,
}

/// The Shack-Hartmann.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WfsConfig {
    /// Subapertures across D (the lab used 29).
    pub subapertures_across: usize,
    /// Used-subaperture rule.
    pub used: UsedRule,
    /// Edge-lattice intervals per subaperture side for the numeric slopes (even: Simpson).
    pub lattice_intervals: usize,
    /// Gaussian noise per slope and frame, radians per D.
    pub slope_noise_rad_per_d: f64,
    /// Frames averaged for the reference slopes.
    pub reference_frames: usize,
}

impl Default for WfsConfig {
    fn default() -> Self {
        Self {
            subapertures_across: 29,
            used: UsedRule::HalfIlluminated,
            lattice_intervals: 4,
            slope_noise_rad_per_d: 0.1,
            reference_frames: 10,
        }
    }
}

/// Reconstructor regularisation in the config.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RegularisationKind {
    /// Truncated SVD, `regularisation` = relative cutoff.
    Tsvd,
    /// Tikhonov, `regularisation` = relative lambda.
    Tikhonov,
}

impl RegularisationKind {
    /// The `control` regularisation of this kind at the config's `value`, which is relative to
    /// the largest singular value (the one place the config's convention is mapped).
    pub fn with_value(self, value: f64) -> Regularisation {
        match self {
            RegularisationKind::Tsvd => Regularisation::truncated_singular(value),
            RegularisationKind::Tikhonov => Regularisation::tikhonov_singular(value),
        }
    }
}

/// The closed loop.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LoopSection {
    /// Integrator gain.
    pub gain: f64,
    /// Interaction-matrix poke, nm of surface.
    pub poke_nm: f64,
    /// Reconstructor kind.
    pub regularisation_kind: RegularisationKind,
    /// Relative cutoff (TSVD) or relative lambda (Tikhonov).
    pub regularisation: f64,
    /// Iterations when the loop closes from a flat DM.
    pub settle_iterations: usize,
    /// Iterations after each change of the anti-speckle phase during the scan.
    pub iterations_per_setting: usize,
}

impl Default for LoopSection {
    fn default() -> Self {
        Self {
            gain: 0.5,
            poke_nm: 10.0,
            regularisation_kind: RegularisationKind::Tsvd,
            regularisation: 1e-3,
            settle_iterations: 20,
            iterations_per_setting: 10,
        }
    }
}

/// The anti-speckle phase scan.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LabScanConfig {
    /// Phases per phase iteration (over [-pi, pi) first, then around the best).
    pub phase_points: usize,
    /// Most phase iterations (scan levels).
    pub max_phase_iterations: usize,
    /// Stop when the best noisy contrast is <= this times the noise floor.
    pub floor_factor: f64,
    /// Samples of the noiseless simulation curves (Fig. 5a overlay).
    pub curve_points: usize,
    /// Amplitude (fudge-factor) iterations when the phase scan did not reach the floor (0: the
    /// lab's phase-only procedure).
    pub max_fudge_iterations: usize,
    /// Fudge factors per amplitude iteration.
    pub fudge_points: usize,
    /// Smallest fudge factor (paper: 0.5).
    pub fudge_min: f64,
    /// Largest fudge factor (paper: 2).
    pub fudge_max: f64,
}

impl Default for LabScanConfig {
    fn default() -> Self {
        Self {
            phase_points: 12,
            max_phase_iterations: 5,
            floor_factor: 1.0,
            curve_points: 181,
            max_fudge_iterations: 3,
            fudge_points: 9,
            fudge_min: 0.5,
            fudge_max: 2.0,
        }
    }
}

fn default_wavelength() -> f64 {
    655e-9
}
fn default_origin() -> OriginChoice {
    OriginChoice::Corner
}
fn default_seed() -> u64 {
    1
}

/// Configuration of `snwfc lab`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LabConfig {
    /// Wavelength, metres (the lab: 655 nm).
    #[serde(default = "default_wavelength")]
    pub wavelength_m: f64,
    /// Origin of eq. 5.
    #[serde(default = "default_origin")]
    pub origin: OriginChoice,
    /// The spot (Table 1, Airy-ring case, in the lab).
    pub spot: SineSpec,
    /// The speckle.
    pub speckle: SineSpec,
    /// Science camera.
    #[serde(default)]
    pub camera: CameraConfig,
    /// DM.
    #[serde(default)]
    pub dm: DmConfig,
    /// Shack-Hartmann.
    #[serde(default)]
    pub wfs: WfsConfig,
    /// Closed loop.
    #[serde(default, rename = "loop")]
    pub control: LoopSection,
    /// Phase scan.
    #[serde(default)]
    pub scan: LabScanConfig,
    /// Seed of every noise source (camera: `seed`, sensor: `seed + 1`).
    #[serde(default = "default_seed")]
    pub seed: u64,
}

impl LabConfig {
    /// The paper's lab: Table 1's Airy-ring spot and speckle at 655 nm, default bench.
    pub fn paper() -> Self {
        let n = NullConfig::airy_ring();
        Self {
            wavelength_m: 655e-9,
            origin: OriginChoice::Corner,
            spot: n.spot,
            speckle: n.speckle,
            camera: CameraConfig::default(),
            dm: DmConfig::default(),
            wfs: WfsConfig::default(),
            control: LoopSection::default(),
            scan: LabScanConfig::default(),
            seed: 1,
        }
    }

    /// Checks every field (errors name the TOML field and the allowed range), builds nothing
    /// expensive.
    pub fn validate(&self) -> Result<()> {
        // The workspace's one range check, under the names this function reads best with.
        let range = |field: &'static str, v, lo, hi| check_range(field, v, lo, hi).map(drop);
        let size = |field: &'static str, v, lo, hi| check_size(field, v, lo, hi).map(drop);
        range("wavelength_m", self.wavelength_m, 1e-8, 1e-4)?;
        let c = &self.camera;
        size("camera.pupil_pixels", c.pupil_pixels, 16, 1024)?;
        range("camera.beam_ratio", c.beam_ratio, 2.0, 16.0)?;
        if (c.beam_ratio - c.beam_ratio.round()).abs() > 1e-9 {
            return Err(config_error(
                "camera.beam_ratio",
                c.beam_ratio,
                "an integer in [2, 16]",
            ));
        }
        size("camera.supersampling", c.supersampling, 1, 64)?;
        if !(c.flux_photons.is_finite() && c.flux_photons > 0.0) {
            return Err(config_error(
                "camera.flux_photons",
                c.flux_photons,
                "finite and > 0 (photo-electrons per exposure)",
            ));
        }
        range("camera.read_noise_e", c.read_noise_e, 0.0, 1e6)?;
        range("camera.dark_e", c.dark_e, 0.0, 1e9)?;
        range("camera.background_e", c.background_e, 0.0, 1e9)?;
        size(
            "camera.calibration_frames",
            c.calibration_frames,
            1,
            100_000,
        )?;
        range(
            "camera.disc_radius_lambda_d",
            c.disc_radius_lambda_d,
            0.05,
            5.0,
        )?;
        let d = &self.dm;
        size("dm.actuators_across", d.actuators_across, 1, 128)?;
        range(
            "dm.pupil_diameter_pitches",
            d.pupil_diameter_pitches,
            1e-3,
            512.0,
        )?;
        range("dm.coupling", d.coupling, 1e-6, 0.999_999)?;
        range("dm.max_stroke_nm", d.max_stroke_nm, 1e-3, 1e9)?;
        let w = &self.wfs;
        size("wfs.subapertures_across", w.subapertures_across, 2, 256)?;
        size("wfs.lattice_intervals", w.lattice_intervals, 2, 64)?;
        if w.lattice_intervals % 2 == 1 {
            return Err(config_error(
                "wfs.lattice_intervals",
                w.lattice_intervals,
                "an even integer in [2, 64] (Simpson's rule)",
            ));
        }
        range(
            "wfs.slope_noise_rad_per_d",
            w.slope_noise_rad_per_d,
            0.0,
            1e3,
        )?;
        size("wfs.reference_frames", w.reference_frames, 1, 100_000)?;
        let l = &self.control;
        range("loop.gain", l.gain, 1e-3, 1.999)?;
        range("loop.poke_nm", l.poke_nm, 1e-3, 1e4)?;
        range("loop.regularisation", l.regularisation, 0.0, 0.999)?;
        size("loop.settle_iterations", l.settle_iterations, 1, 10_000)?;
        size(
            "loop.iterations_per_setting",
            l.iterations_per_setting,
            1,
            10_000,
        )?;
        let s = &self.scan;
        size("scan.phase_points", s.phase_points, 3, 10_000)?;
        size("scan.max_phase_iterations", s.max_phase_iterations, 1, 30)?;
        range("scan.floor_factor", s.floor_factor, 0.0, 1e6)?;
        size("scan.curve_points", s.curve_points, 2, 100_000)?;
        size("scan.max_fudge_iterations", s.max_fudge_iterations, 0, 30)?;
        size("scan.fudge_points", s.fudge_points, 3, 10_000)?;
        if !(s.fudge_min.is_finite()
            && s.fudge_max.is_finite()
            && 0.0 < s.fudge_min
            && s.fudge_min < s.fudge_max
            && s.fudge_max <= 10.0)
        {
            return Err(config_error(
                "scan.fudge_min/fudge_max",
                format!("{}/{}", s.fudge_min, s.fudge_max),
                "0 < fudge_min < fudge_max <= 10",
            ));
        }
        for (name, spec) in [("spot", &self.spot), ("speckle", &self.speckle)] {
            let wave = spec.wave(name)?;
            if wave.amplitude > 3.0 {
                return Err(config_error(
                    format!("{name}.amplitude_rad"),
                    wave.amplitude,
                    "in [0, 3] radians",
                ));
            }
        }
        // Geometry that needs the DM (a pupil without actuators, a wave above its Nyquist).
        let dm = self.build_dm()?;
        let spot = self.spot.wave("spot")?;
        let speckle = self.speckle.wave("speckle")?;
        let (cpa, angle) = anti_speckle_geometry(&spot, &speckle);
        let anti = SineWave::new(0.0, angle, cpa, 0.0)?;
        let sensor_nyquist = w.subapertures_across as f64 / 2.0;
        for (name, wave) in [("spot", spot), ("speckle", speckle), ("anti-speckle", anti)] {
            let field = if name == "anti-speckle" {
                "spot/speckle (the anti-speckle k_speckle - k_spot)".to_string()
            } else {
                format!("{name}.cpa")
            };
            if wave.cpa >= dm.nyquist_cpa() {
                return Err(config_error(
                    field,
                    wave.cpa,
                    format!(
                        "< {} (the Nyquist frequency of the {n}x{n}-actuator DM)",
                        dm.nyquist_cpa(),
                        n = d.actuators_across
                    ),
                ));
            }
            if wave.cpa >= sensor_nyquist {
                return Err(config_error(
                    field,
                    wave.cpa,
                    format!("< {sensor_nyquist} (the sensor's Nyquist frequency)"),
                ));
            }
            let half = c.pupil_pixels as f64 / 4.0;
            if wave.cpa >= half {
                return Err(config_error(
                    field,
                    wave.cpa,
                    format!("< {half} (a quarter of camera.pupil_pixels)"),
                ));
            }
        }
        Ok(())
    }

    fn build_dm(&self) -> Result<ActuatorDm> {
        let d = &self.dm;
        ActuatorDm::new(ActuatorDmConfig {
            actuators_across: d.actuators_across,
            pupil_diameter_pitches: d.pupil_diameter_pitches,
            coupling: d.coupling,
            max_stroke: d.max_stroke_nm * 1e-9,
            stroke_policy: if d.clip {
                StrokePolicy::Clip
            } else {
                StrokePolicy::Error
            },
        })
        .map_err(|e| match e {
            dm::Error::Param(p) => {
                let name = format!("dm.{}", p.name());
                Error::Param(p.renamed(name))
            }
            other => Error::Dm(other),
        })
    }
}

/// Maps a `wfs` error to the experiment's error (snwfc's error enum has no `wfs` variant yet).
fn wfs_error(e: wfs::Error) -> Error {
    match e {
        wfs::Error::Param(p) => Error::Param(p),
        wfs::Error::Dm(d) => Error::Dm(d),
        wfs::Error::Core(c) => Error::Core(c),
        other => config_error("closed loop", other.to_string(), "a well-posed loop"),
    }
}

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
    /// Wavelength, metres.
    pub wavelength_m: f64,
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
    /// Camera pixel scale, lambda/D.
    pub pixel_scale: f64,
}

/// The science camera: pupil, focal points for the scan, full images for the figures.
struct Camera {
    grid: Grid,
    amplitude: Array2<f64>,
    power: f64,
    /// `(du / dx)^2`: converts `|FocalPoints field|^2` to unitary-FFT pixel intensity.
    scale: f64,
    /// Points: axis, exact point of interest, nearest pixel, then the disc's pixels.
    points: FocalPoints,
    detector: Detector,
    n_image: usize,
    wavelength: f64,
    pixel_index: (usize, usize),
    disc_count: usize,
}

struct Exposure {
    noisy: LabContrast,
    noiseless: LabContrast,
}

impl Camera {
    fn new(cfg: &LabConfig, poi: (f64, f64)) -> Result<Self> {
        let c = &cfg.camera;
        let grid = Grid::pupil_across(c.pupil_pixels)?;
        let amplitude = pupil::circular_pupil(&grid, c.supersampling)?;
        let power: f64 = amplitude.iter().map(|a| a * a).sum();
        let q = c.beam_ratio.round();
        let du = 1.0 / q;
        let n_image = c.pupil_pixels * q as usize;
        let h = (n_image / 2) as f64;
        let (ix, iy) = ((poi.0 * q).round(), (poi.1 * q).round());
        let pixel = (ix * du, iy * du);
        let m = (c.disc_radius_lambda_d * q).ceil() as i64;
        let mut pts = vec![(0.0, 0.0), poi, pixel];
        let r2 = c.disc_radius_lambda_d.powi(2) * (1.0 + 1e-12);
        for dy in -m..=m {
            for dx in -m..=m {
                let p = ((ix + dx as f64) * du, (iy + dy as f64) * du);
                if (p.0 - poi.0).powi(2) + (p.1 - poi.1).powi(2) <= r2 {
                    pts.push(p);
                }
            }
        }
        let disc_count = pts.len() - 3;
        if disc_count == 0 {
            return Err(config_error(
                "camera.disc_radius_lambda_d",
                c.disc_radius_lambda_d,
                "a radius that holds at least one camera pixel",
            ));
        }
        let dx = grid.pixel_scale();
        Ok(Self {
            points: FocalPoints::new(&grid, &pts)?,
            scale: (du / dx).powi(2),
            detector: Detector::new(
                c.flux_photons,
                c.read_noise_e,
                c.dark_e,
                c.background_e,
                c.calibration_frames,
            )?,
            n_image,
            wavelength: cfg.wavelength_m,
            pixel_index: ((iy + h) as usize, (ix + h) as usize),
            disc_count,
            grid,
            amplitude,
            power,
        })
    }

    /// The pupil field for a DM phase; stops with [`optics_core::Error::NonFinite`] if the
    /// phase (the loop's output) holds a NaN or an infinity.
    fn field(&self, phase: &Array2<f64>) -> Result<Array2<Complex64>> {
        ensure_finite("DM phase on the camera grid", phase)?;
        let mut f = Array2::zeros(phase.dim());
        ndarray::Zip::from(&mut f)
            .and(&self.amplitude)
            .and(phase)
            .for_each(|o, &a, &p| *o = Complex64::from_polar(a, p));
        Ok(f)
    }

    /// Peak fraction of the flux in the axis pixel for this pupil field.
    fn peak_fraction(&self, field: &Array2<Complex64>) -> f64 {
        let f = self.points.field_of(field);
        f[0].norm_sqr() * self.scale / self.power
    }

    /// A scan exposure: the noisy axis, point pixel and disc pixels only.
    fn expose_points(&self, field: &Array2<Complex64>, rng: &mut ChaCha8Rng) -> Result<Exposure> {
        let f = self.points.field_of(field);
        let i: Vec<f64> = f.iter().map(|z| z.norm_sqr() * self.scale).collect();
        ensure_finite("camera intensities at the scan points", &i)?;
        let e = self.detector.expose_pixels(&i, self.power, rng);
        ensure_finite("camera exposure at the scan points", &e)?;
        let disc_noisy = e[3..].iter().sum::<f64>() / self.disc_count as f64;
        let disc_true = i[3..].iter().sum::<f64>() / self.disc_count as f64;
        Ok(Exposure {
            noisy: LabContrast {
                point: i[1] / i[0],
                pixel: e[2] / e[0],
                disc: disc_noisy / e[0],
            },
            noiseless: LabContrast {
                point: i[1] / i[0],
                pixel: i[2] / i[0],
                disc: disc_true / i[0],
            },
        })
    }

    /// A full calibrated image (contrast over the noisy axis pixel) and the noiseless one.
    fn image(
        &self,
        field: Array2<Complex64>,
        rng: &mut ChaCha8Rng,
    ) -> Result<(Array2<f64>, Array2<f64>)> {
        let fft = FftPropagator::new(&self.grid, self.n_image)?;
        let wf = Wavefront::from_field(field, self.grid, self.wavelength)?;
        let img = fft.intensity(&wf)?;
        ensure_finite("science camera intensity", &img)?;
        let e = self.detector.expose(&img, rng);
        let c = self.n_image / 2;
        let peak_e = e[[c, c]];
        let peak = img[[c, c]];
        let (noisy, noiseless) = (e.mapv(|v| v / peak_e), img.mapv(|v| v / peak));
        ensure_finite("science image (contrast, noisy)", &noisy)?;
        ensure_finite("science image (contrast, noiseless)", &noiseless)?;
        Ok((noisy, noiseless))
    }

    /// Robust sigma of `image` in the outer corners (beyond 0.8 of the half field), where the
    /// star's halo is far below the noise.
    fn corner_sigma(&self, image: &Array2<f64>) -> f64 {
        let n = self.n_image;
        let h = n as f64 / 2.0;
        let vals: Vec<f64> = image
            .indexed_iter()
            .filter(|((r, c), _)| {
                let (x, y) = (*c as f64 - h, *r as f64 - h);
                (x * x + y * y).sqrt() > 0.8 * h * std::f64::consts::SQRT_2
            })
            .map(|(_, v)| *v)
            .collect();
        optics_core::robust_sigma(&vals)
    }
}

fn to_nm(rad: f64, wavelength: f64) -> f64 {
    rad * wavelength / (2.0 * PI) * 1e9
}

fn loop_summary(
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
        requested_amplitude_nm: get(&|i| to_nm(requested[i].amplitude, wavelength)),
        achieved_amplitude_nm: get(&|i| to_nm(fits[i].amplitude, wavelength)),
        achieved_amplitude_rad: get(&|i| fits[i].amplitude),
        requested_phase_rad: get(&|i| requested[i].phase),
        achieved_phase_rad: get(&|i| fits[i].phase),
        clipped: report.clipped,
        actuators: lp.dm().n_actuators(),
        subapertures: lp.sensor().n_used(),
        modes_kept: lp.reconstructor().kept(),
    }
}

fn wrap(x: f64) -> f64 {
    let y = (x + PI).rem_euclid(2.0 * PI) - PI;
    if y >= PI {
        -PI
    } else {
        y
    }
}

/// Builds the bench's closed loop (sensor, DM, interaction matrix, reconstructor, reference).
pub fn build_loop(cfg: &LabConfig) -> Result<ClosedLoop> {
    let w = &cfg.wfs;
    let criterion = match w.used {
        UsedRule::HalfIlluminated => UsedCriterion::IlluminatedFraction(0.5),
        UsedRule::CentreInside => UsedCriterion::CentreInside,
    };
    let sensor = ShackHartmann::new(w.subapertures_across, criterion).map_err(wfs_error)?;
    let lattice = EdgeLattice::new(w.lattice_intervals, EdgeRule::Simpson).map_err(wfs_error)?;
    let l = &cfg.control;
    let regularisation = l.regularisation_kind.with_value(l.regularisation);
    let config = LoopConfig {
        wavelength: cfg.wavelength_m,
        poke: l.poke_nm * 1e-9,
        regularisation,
        gain: l.gain,
        slope_noise: w.slope_noise_rad_per_d,
        reference_frames: w.reference_frames,
        seed: cfg.seed.wrapping_add(1),
    };
    ClosedLoop::new(&sensor, &lattice, cfg.build_dm()?, config).map_err(wfs_error)
}

/// Noiseless phase curves of Table 1's Airy-ring and dark-ring cases at the camera's sampling
/// (pixel figure of merit, at each case's exact-cancellation amplitude), for the Fig. 5a/5b
/// overlay. Uses [`crate::null::NullSetup`].
pub fn noiseless_curves(cfg: &LabConfig) -> Result<Vec<NamedCurve>> {
    let mut out = Vec::new();
    for base in [NullConfig::airy_ring(), NullConfig::dark_ring()] {
        let nc = NullConfig {
            image_size: cfg.camera.pupil_pixels * cfg.camera.beam_ratio.round() as usize,
            beam_ratio: cfg.camera.beam_ratio.round(),
            supersampling: cfg.camera.supersampling,
            origin: cfg.origin,
            wavelength_m: cfg.wavelength_m,
            ..base
        };
        let setup = NullSetup::new(&nc)?;
        let a0 = bessel_amplitude(setup.spot.amplitude, setup.speckle.amplitude).unwrap_or(0.0);
        let n = cfg.scan.curve_points;
        let curve = (0..n)
            .map(|i| {
                let phi = -PI + 2.0 * PI * i as f64 / (n - 1) as f64;
                (phi, setup.engine.contrasts(a0, phi).pixel)
            })
            .collect();
        out.push((nc.case.clone(), curve));
    }
    Ok(out)
}

/// Runs the simulated lab experiment (see the module docs).
pub fn run(cfg: &LabConfig) -> Result<LabResult> {
    run_with_progress(cfg, &mut |_| {})
}

/// [`run`] with a progress callback called after each stage.
pub fn run_with_progress(cfg: &LabConfig, progress: &mut dyn FnMut(&str)) -> Result<LabResult> {
    let start = std::time::Instant::now();
    cfg.validate()?;
    let origin = cfg.origin.origin();
    let spot = cfg.spot.wave("spot")?;
    let speckle = cfg.speckle.wave("speckle")?;
    let (anti_cpa, anti_angle) = anti_speckle_geometry(&spot, &speckle);
    let poi = point_of_interest(&spot, &speckle);
    let camera = Camera::new(cfg, poi)?;
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    let mut lp = build_loop(cfg)?;
    progress("loop calibrated");

    // 1. Spot + speckle through the loop, from the flat DM.
    let two = SineWaveSet::new(vec![spot, speckle], origin);
    let target = lp.target_for(&two).map_err(wfs_error)?;
    let rep2 = lp
        .run(&target, cfg.control.settle_iterations)
        .map_err(wfs_error)?;
    let fit2 = lp
        .achieved_sines(&two, &camera.grid, &camera.amplitude)
        .map_err(wfs_error)?;
    let two_wave_loop = loop_summary(&rep2, &fit2, &two.waves, &lp, cfg.wavelength_m);
    let field_before = camera.field(&lp.dm_phase(&camera.grid))?;
    let initial = camera.expose_points(&field_before, &mut rng)?.noisy;
    progress("two waves");

    // 2. Anti-speckle amplitude from the achieved amplitudes.
    let a_anti = bessel_amplitude(fit2[0].amplitude, fit2[1].amplitude).ok_or_else(|| {
        config_error(
            "spot.amplitude_rad/speckle.amplitude_rad",
            format!("{}/{}", spot.amplitude, speckle.amplitude),
            "amplitudes for which J1(a_spot) J1(a) = J1(a_speckle) J0(a_spot) J0(a) has a solution a < 2.4",
        )
    })?;
    let anti_with = |fudge: f64, phi: f64| SineWave::new(fudge * a_anti, anti_angle, anti_cpa, phi);
    let anti_at = |phi: f64| anti_with(1.0, phi);
    // The noise floor of the images the scan reads: the anti-speckle takes its share of the
    // peak (J0(a_anti)^2), so the floor in contrast units is computed for the three waves.
    let floor = {
        let three = SineWaveSet::new(vec![spot, speckle, anti_at(0.0)?], origin);
        let ideal = three.pupil_field(&camera.grid, &camera.amplitude)?;
        camera.detector.floor_contrast(camera.peak_fraction(&ideal))
    };
    let floor_disc = floor / (camera.disc_count as f64).sqrt();

    // 3. Coarse-to-fine phase scan on the noisy camera, stopping at the noise floor.
    let sc = cfg.scan;
    let mut scan = Vec::new();
    let mut best = (0.0, f64::INFINITY);
    let mut step = 2.0 * PI / sc.phase_points as f64;
    let mut phase_iterations = 0;
    let mut reached = false;
    for level in 0..sc.max_phase_iterations {
        let phases: Vec<f64> = if level == 0 {
            (0..sc.phase_points)
                .map(|i| -PI + i as f64 * step)
                .collect()
        } else {
            let fine = 2.0 * step / (sc.phase_points - 1) as f64;
            let v = (0..sc.phase_points)
                .map(|i| wrap(best.0 - step + i as f64 * fine))
                .collect();
            step = fine;
            v
        };
        for phi in phases {
            let set = SineWaveSet::new(vec![spot, speckle, anti_at(phi)?], origin);
            let t = lp.target_for(&set).map_err(wfs_error)?;
            lp.run(&t, cfg.control.iterations_per_setting)
                .map_err(wfs_error)?;
            let ex = camera.expose_points(&camera.field(&lp.dm_phase(&camera.grid))?, &mut rng)?;
            scan.push(ScanPoint {
                iteration: level + 1,
                phase_rad: phi,
                contrast_pixel: ex.noisy.pixel,
                contrast_disc: ex.noisy.disc,
                contrast_point_noiseless: ex.noiseless.point,
            });
            if ex.noisy.pixel < best.1 {
                best = (phi, ex.noisy.pixel);
            }
        }
        phase_iterations = level + 1;
        progress("phase iteration");
        if best.1 <= sc.floor_factor * floor {
            reached = true;
            break;
        }
    }

    // 3b. Amplitude iterations (eq. 1's fudge factor), only if the phase scan did not reach the
    // floor (the lab reached it and did none).
    let mut fudge_scan = Vec::new();
    let mut fudge = (1.0, best.1);
    let mut fudge_iterations = 0;
    if !reached {
        let (mut lo, mut hi) = (sc.fudge_min, sc.fudge_max);
        for _ in 0..sc.max_fudge_iterations {
            let step = (hi - lo) / (sc.fudge_points - 1) as f64;
            for i in 0..sc.fudge_points {
                let f = lo + i as f64 * step;
                let set = SineWaveSet::new(vec![spot, speckle, anti_with(f, best.0)?], origin);
                let t = lp.target_for(&set).map_err(wfs_error)?;
                lp.run(&t, cfg.control.iterations_per_setting)
                    .map_err(wfs_error)?;
                let ex =
                    camera.expose_points(&camera.field(&lp.dm_phase(&camera.grid))?, &mut rng)?;
                fudge_scan.push([f, ex.noisy.pixel, ex.noisy.disc, ex.noiseless.point]);
                if ex.noisy.pixel < fudge.1 {
                    fudge = (f, ex.noisy.pixel);
                }
            }
            fudge_iterations += 1;
            progress("amplitude iteration");
            if fudge.1 <= sc.floor_factor * floor {
                reached = true;
                break;
            }
            lo = (fudge.0 - step).max(sc.fudge_min);
            hi = (fudge.0 + step).min(sc.fudge_max);
        }
    }

    // 4. Final: close the loop from the flat DM on the three waves at the best phase.
    let three = SineWaveSet::new(vec![spot, speckle, anti_with(fudge.0, best.0)?], origin);
    let target = lp.target_for(&three).map_err(wfs_error)?;
    lp.dm_mut().flatten();
    let rep3 = lp
        .run(&target, cfg.control.settle_iterations)
        .map_err(wfs_error)?;
    let fit3 = lp
        .achieved_sines(&three, &camera.grid, &camera.amplitude)
        .map_err(wfs_error)?;
    let control = loop_summary(&rep3, &fit3, &three.waves, &lp, cfg.wavelength_m);
    let field_after = camera.field(&lp.dm_phase(&camera.grid))?;
    let peak_electrons = camera.detector.flux() * camera.peak_fraction(&field_after);
    let (before, before_noiseless) = camera.image(field_before, &mut rng)?;
    let (after, after_noiseless) = camera.image(field_after.clone(), &mut rng)?;
    let (pr, pc) = camera.pixel_index;
    let exact = camera
        .expose_points(&field_after, &mut ChaCha8Rng::seed_from_u64(0))?
        .noiseless;
    // Disc mean from the after image's own pixels.
    let du = 1.0 / cfg.camera.beam_ratio.round();
    let h = (camera.n_image / 2) as f64;
    let disc_pixels: Vec<f64> = camera.points.points()[3..]
        .iter()
        .map(|&(u, v)| after[[(v / du + h).round() as usize, (u / du + h).round() as usize]])
        .collect();
    let final_contrast = LabContrast {
        point: exact.point,
        pixel: after[[pr, pc]],
        disc: disc_pixels.iter().sum::<f64>() / disc_pixels.len() as f64,
    };
    let measured_floor = camera.corner_sigma(&after);
    progress("final images");
    let noiseless_curves = noiseless_curves(cfg)?;
    let pix = camera.points.points()[2];
    let summary = LabSummary {
        control,
        two_wave_loop,
        noise_floor_contrast: floor,
        noise_floor_disc_contrast: floor_disc,
        noise_floor_measured_contrast: measured_floor,
        phase_iterations,
        fudge_iterations,
        fudge_factor: fudge.0,
        reached_noise_floor: reached,
        scan_evaluations: scan.len(),
        anti_speckle: AntiSpeckleSummary {
            amplitude_nm: to_nm(fudge.0 * a_anti, cfg.wavelength_m),
            amplitude_surface_nm: 0.5 * to_nm(fudge.0 * a_anti, cfg.wavelength_m),
            amplitude_rad: fudge.0 * a_anti,
            phase_rad: best.0,
            cpa: anti_cpa,
            angle_deg: anti_angle,
            paper_amplitude_nm: 88.0,
            paper_phase_rad: -0.12,
            reading: "88 nm read as wavefront (0.844 rad at 655 nm); surface = half".into(),
        },
        initial_contrast: initial,
        final_contrast,
        final_contrast_noiseless: exact,
        paper_final_contrast: 5.6e-4,
        point_of_interest_lambda_d: [poi.0, poi.1],
        nearest_pixel_lambda_d: [pix.0, pix.1],
        peak_electrons,
        origin: cfg.origin,
        wavelength_m: cfg.wavelength_m,
        seed: cfg.seed,
        peak_memory_estimate_bytes: cfg.peak_memory_bytes(),
        runtime_s: start.elapsed().as_secs_f64(),
    };
    Ok(LabResult {
        summary,
        before,
        after,
        before_noiseless,
        after_noiseless,
        scan,
        fudge_scan,
        noiseless_curves,
        pixel_scale: du,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_config_validates_and_bad_values_name_the_field() {
        LabConfig::paper().validate().unwrap();
        let mut c = LabConfig::paper();
        c.camera.flux_photons = -1.0;
        assert!(c
            .validate()
            .unwrap_err()
            .to_string()
            .contains("camera.flux_photons"));
        let mut c = LabConfig::paper();
        c.spot.cpa = 5.6;
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("spot.cpa") && e.contains("5.5"), "{e}");
        let mut c = LabConfig::paper();
        c.dm.actuators_across = 2;
        c.dm.pupil_diameter_pitches = 0.5;
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("at least one actuator"), "{e}");
    }

    #[test]
    fn a_nan_in_the_dm_phase_or_the_field_stops_the_camera_and_names_the_stage() {
        let cfg = LabConfig::paper();
        let camera = Camera::new(&cfg, (4.0, 1.0)).unwrap();
        let n = camera.grid.n();
        let mut phase = Array2::zeros((n, n));
        phase[[n / 2, n / 3]] = f64::NAN;
        let e = camera.field(&phase).unwrap_err().to_string();
        assert!(e.contains("DM phase on the camera grid"), "{e}");
        let mut field = camera.field(&Array2::zeros((n, n))).unwrap();
        field[[n / 2, n / 2]] = Complex64::new(f64::INFINITY, 0.0);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let e = camera
            .expose_points(&field, &mut rng)
            .err()
            .expect("a non-finite field is rejected")
            .to_string();
        assert!(e.contains("camera intensities at the scan points"), "{e}");
        let e = camera.image(field, &mut rng).unwrap_err().to_string();
        assert!(e.contains("science camera intensity"), "{e}");
    }

    #[test]
    fn wavelength_conversion() {
        assert!((to_nm(0.844, 655e-9) - 88.0).abs() < 0.05);
    }
}
