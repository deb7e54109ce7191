//! The configuration of the simulated bench (paper section 2.3): the science camera, the
//! ALPAO DM97, the Shack-Hartmann, the closed loop and the scan, the paper's preset, and the
//! validation of every field (ranges, then the geometry that needs the DM: every wave below
//! the DM's, the sensor's and the camera's limits).

use crate::bounded::{Int, Real};
use crate::bounds::{check, declare_bounds, fudge_range, wave_amplitude};
use crate::error::{config_error, Error, Result};
use crate::null::{
    anti_speckle_geometry, bessel_amplitude, check_band_amplitude, BandpassConfig, NullConfig,
    OriginChoice, SineSpec,
};
use crate::scan::{self, CurvePoints, FudgePoints, PhasePoints};
use dm::{ActuatorDm, ActuatorDmConfig, SineWave, StrokePolicy};
use serde::{Deserialize, Serialize};

pub use crate::quantities::Wavelength;

declare_bounds! {
    /// The bounds of `snwfc lab`'s numeric fields (the README's "Validated parameters").
    pub BOUNDS {
        WAVELENGTH = crate::quantities::WAVELENGTH;
        PUPIL_PIXELS = Bound::int("camera.pupil_pixels", ClosedCoupled(16.0), Closed(1024.0), "px (at least 4 × the largest cpa)");
        BEAM_RATIO = Bound::int("camera.beam_ratio", Closed(2.0), Closed(16.0), "px per λ/D");
        SUPERSAMPLING: Supersampling = Bound::int("camera.supersampling", Closed(1.0), Closed(64.0), "sub-pixels per pixel side");
        FLUX = Bound::real("camera.flux_photons", Closed(1.0), Closed(1e18), "photo-electrons per exposure");
        READ_NOISE = Bound::real("camera.read_noise_e", Closed(0.0), Closed(1e6), "e- rms per pixel");
        DARK = Bound::real("camera.dark_e", Closed(0.0), Closed(1e9), "e- per pixel per exposure");
        BACKGROUND = Bound::real("camera.background_e", Closed(0.0), Closed(1e9), "e- per pixel per exposure");
        CALIBRATION_FRAMES = Bound::int("camera.calibration_frames", Closed(1.0), Closed(1e5), "frames");
        DISC = Bound::real("camera.disc_radius_lambda_d", Closed(0.05), Closed(5.0), "λ/D");
        ACTUATORS = Bound::int("dm.actuators_across", ClosedCoupled(1.0), Closed(128.0), "actuators");
        PITCHES = Bound::real("dm.pupil_diameter_pitches", ClosedCoupled(1e-3), Closed(512.0), "actuator pitches");
        COUPLING = Bound::real("dm.coupling", Closed(1e-6), Closed(0.999999), "influence at one pitch");
        STROKE = Bound::real("dm.max_stroke_nm", Closed(1e-3), Closed(1e9), "nm of surface");
        SUBAPERTURES = Bound::int("wfs.subapertures_across", ClosedCoupled(2.0), Closed(256.0), "subapertures");
        LATTICE = Bound::int("wfs.lattice_intervals", Closed(2.0), Closed(64.0), "intervals (even)");
        SLOPE_NOISE = Bound::real("wfs.slope_noise_rad_per_d", Closed(0.0), Closed(1e3), "rad per D");
        REFERENCE_FRAMES = Bound::int("wfs.reference_frames", Closed(1.0), Closed(1e5), "frames");
        GAIN = Bound::real("loop.gain", Closed(1e-3), Closed(1.999), "—");
        POKE = Bound::real("loop.poke_nm", Closed(1e-3), Closed(1e4), "nm of surface");
        REGULARISATION = Bound::real("loop.regularisation", Closed(0.0), Closed(0.999), "relative");
        SETTLE = Bound::int("loop.settle_iterations", Closed(1.0), Closed(1e4), "iterations");
        PER_SETTING = Bound::int("loop.iterations_per_setting", Closed(1.0), Closed(1e4), "iterations");
        PHASE_POINTS = scan::PHASE_POINTS;
        PHASE_ITERATIONS = Bound::int("scan.max_phase_iterations", Closed(1.0), Closed(30.0), "iterations");
        FLOOR = Bound::real("scan.floor_factor", Closed(0.0), Closed(1e6), "× noise floor");
        CURVE_POINTS = scan::CURVE_POINTS;
        FUDGE_ITERATIONS = Bound::int("scan.max_fudge_iterations", Closed(0.0), Closed(30.0), "iterations");
        FUDGE_POINTS = scan::FUDGE_POINTS;
        FUDGE_MIN = scan::FUDGE_MIN;
        FUDGE_MAX = scan::FUDGE_MAX;
    }
}

/// The science camera.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraConfig {
    /// Pupil samples across D for the camera simulation.
    pub pupil_pixels: usize,
    /// Camera pixels per lambda/D (the image is `pupil_pixels * beam_ratio`).
    pub beam_ratio: usize,
    /// Supersampling of the grey pupil.
    pub supersampling: Int<Supersampling>,
    /// Photo-electrons per exposure in the whole image, in `[1, 1e18]`: below one the image
    /// holds no photo-electron on average and the contrasts, over a peak of a fraction of one
    /// electron, are noise (a flux of 1e-308 made the noise floor `sigma / (flux peak)`
    /// infinite); 1e18 is the detector model's own limit ([`optics_core::Detector::new`]).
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
            beam_ratio: 4,
            supersampling: Int::of(4),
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
            max_stroke_nm: optics_core::units::m_to_nm(d.max_stroke),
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
    pub fn with_value(self, value: f64) -> wfs::Regularisation {
        match self {
            RegularisationKind::Tsvd => wfs::Regularisation::truncated_singular(value),
            RegularisationKind::Tikhonov => wfs::Regularisation::tikhonov_singular(value),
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
    pub phase_points: Int<PhasePoints>,
    /// Most phase iterations (scan levels).
    pub max_phase_iterations: usize,
    /// Stop when the best noisy contrast is <= this times the noise floor.
    pub floor_factor: f64,
    /// Samples of the noiseless simulation curves (Fig. 5a overlay).
    pub curve_points: Int<CurvePoints>,
    /// Amplitude (fudge-factor) iterations when the phase scan did not reach the floor (0: the
    /// lab's phase-only procedure).
    pub max_fudge_iterations: usize,
    /// Fudge factors per amplitude iteration.
    pub fudge_points: Int<FudgePoints>,
    /// Smallest fudge factor (paper: 0.5).
    pub fudge_min: f64,
    /// Largest fudge factor (paper: 2).
    pub fudge_max: f64,
}

impl Default for LabScanConfig {
    fn default() -> Self {
        Self {
            phase_points: Int::of(12),
            max_phase_iterations: 5,
            floor_factor: 1.0,
            curve_points: Int::of(181),
            max_fudge_iterations: 3,
            fudge_points: Int::of(9),
            fudge_min: 0.5,
            fudge_max: 2.0,
        }
    }
}

fn default_wavelength() -> Real<Wavelength> {
    Real::of(655e-9)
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
    pub wavelength_m: Real<Wavelength>,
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
    /// Optional band about `wavelength_m` (the table of `psf` and `null`,
    /// [`crate::null::BandpassConfig`]; absent: the monochromatic bench, byte for byte as
    /// before): the science camera images every wavelength (`lab::broadband`); the loop,
    /// whose slopes are achromatic for the DM's optical path, is unchanged.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bandpass: Option<BandpassConfig>,
}

impl LabConfig {
    /// The paper's lab: Table 1's Airy-ring spot and speckle at 655 nm, default bench.
    pub fn paper() -> Self {
        let n = NullConfig::airy_ring();
        Self {
            wavelength_m: default_wavelength(),
            origin: OriginChoice::Corner,
            spot: n.spot,
            speckle: n.speckle,
            camera: CameraConfig::default(),
            dm: DmConfig::default(),
            wfs: WfsConfig::default(),
            control: LoopSection::default(),
            scan: LabScanConfig::default(),
            seed: 1,
            bandpass: None,
        }
    }

    /// `configs/lab-broadband.toml`: the paper's lab ([`LabConfig::paper`]) with the science
    /// camera in a 10% band of 5 wavelengths about 655 nm.
    pub fn broadband() -> Self {
        Self {
            bandpass: Some(BandpassConfig::uniform(0.1, 5)),
            ..Self::paper()
        }
    }

    /// Checks every field (errors name the TOML field and the allowed range, declared in
    /// [`BOUNDS`]), builds nothing expensive.
    pub fn validate(&self) -> Result<()> {
        let (c, d, w, l, s) = (&self.camera, &self.dm, &self.wfs, &self.control, &self.scan);
        PUPIL_PIXELS.check_int(c.pupil_pixels)?;
        BEAM_RATIO.check_int(c.beam_ratio)?;
        FLUX.check(c.flux_photons)?;
        READ_NOISE.check(c.read_noise_e)?;
        DARK.check(c.dark_e)?;
        BACKGROUND.check(c.background_e)?;
        CALIBRATION_FRAMES.check_int(c.calibration_frames)?;
        DISC.check(c.disc_radius_lambda_d)?;
        ACTUATORS.check_int(d.actuators_across)?;
        PITCHES.check(d.pupil_diameter_pitches)?;
        COUPLING.check(d.coupling)?;
        STROKE.check(d.max_stroke_nm)?;
        SUBAPERTURES.check_int(w.subapertures_across)?;
        LATTICE.check_int(w.lattice_intervals)?;
        check(
            w.lattice_intervals % 2 == 0,
            "wfs.lattice_intervals",
            w.lattice_intervals,
            "an even integer in [2, 64] (Simpson's rule)",
        )?;
        SLOPE_NOISE.check(w.slope_noise_rad_per_d)?;
        REFERENCE_FRAMES.check_int(w.reference_frames)?;
        GAIN.check(l.gain)?;
        POKE.check(l.poke_nm)?;
        REGULARISATION.check(l.regularisation)?;
        SETTLE.check_int(l.settle_iterations)?;
        PER_SETTING.check_int(l.iterations_per_setting)?;
        PHASE_ITERATIONS.check_int(s.max_phase_iterations)?;
        FLOOR.check(s.floor_factor)?;
        FUDGE_ITERATIONS.check_int(s.max_fudge_iterations)?;
        fudge_range(s.fudge_min, s.fudge_max)?;
        if let Some(table) = &self.bandpass {
            // The noiseless curves expand Table 1's anti-speckles at their exact-cancellation
            // amplitudes over the band (`noiseless_curves`).
            let band = table.bandpass(self.wavelength_m.get())?;
            for case in [NullConfig::airy_ring(), NullConfig::dark_ring()] {
                let a0 = bessel_amplitude(case.spot.amplitude_rad, case.speckle.amplitude_rad)
                    .unwrap_or(0.0);
                check_band_amplitude(table, &band, a0)?;
            }
        }
        for (name, spec) in [("spot", &self.spot), ("speckle", &self.speckle)] {
            wave_amplitude(name, &spec.wave(name)?)?;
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
            if wave.cpa() >= dm.nyquist_cpa() {
                return Err(config_error(
                    field,
                    wave.cpa(),
                    format!(
                        "< {} (the Nyquist frequency of the {n}x{n}-actuator DM)",
                        dm.nyquist_cpa(),
                        n = d.actuators_across
                    ),
                ));
            }
            if wave.cpa() >= sensor_nyquist {
                return Err(config_error(
                    field,
                    wave.cpa(),
                    format!("< {sensor_nyquist} (the sensor's Nyquist frequency)"),
                ));
            }
            let half = c.pupil_pixels as f64 / 4.0;
            if wave.cpa() >= half {
                return Err(config_error(
                    field,
                    wave.cpa(),
                    format!("< {half} (a quarter of camera.pupil_pixels)"),
                ));
            }
        }
        Ok(())
    }

    /// The actuator DM of the config (errors name the `dm.` field).
    pub(crate) fn build_dm(&self) -> Result<ActuatorDm> {
        let d = &self.dm;
        ActuatorDm::new(ActuatorDmConfig {
            actuators_across: d.actuators_across,
            pupil_diameter_pitches: d.pupil_diameter_pitches,
            coupling: d.coupling,
            max_stroke: optics_core::units::nm_to_m(d.max_stroke_nm),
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
        // Regression (fuzz `lab_run`, crash-b17849a4): 2.2e-308 photo-electrons validated and
        // made the noise floor infinite; below one photo-electron, or past the detector's 1e18,
        // the flux is refused by its key.
        for flux in [2.2250738585072014e-308, 0.999, 1.001e18, 1e300] {
            let mut c = LabConfig::paper();
            c.camera.flux_photons = flux;
            let e = c.validate().unwrap_err().to_string();
            assert!(
                e.contains("camera.flux_photons") && e.contains("[1, 1e18]"),
                "{e}"
            );
        }
        for flux in [1.0, 1e18] {
            let mut c = LabConfig::paper();
            c.camera.flux_photons = flux;
            c.validate().unwrap();
        }
        // A band whose shortest wavelength takes the noiseless curves' anti-speckle (Table 1's
        // 0.883 rad at wavelength_m) past 20 rad.
        let mut c = LabConfig::broadband();
        c.bandpass.as_mut().unwrap().wavelengths_m = Some(vec![655e-9, 1e-300]);
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("bandpass.wavelengths_m[1]"), "{e}");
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
}
