//! The `snwfc coronagraph` configuration (`configs/gpi-aplc.toml`) and the GPI APLC it
//! describes (paper section 3: "We used the GPI aperture and apodized Lyot coronagraph (APLC)
//! design"): validation of every field, then the pupil, the designed apodizer, the focal mask
//! and the Lyot stop, the section's aberrations, and the two contrast images.
//!
//! The sub-configurations build their own element ([`PupilConfig::build`],
//! [`FocalMaskConfig::build`], [`ApodizerConfig::build`], [`LyotStopConfig::build`]), so other
//! experiments that put a GPI APLC in their optical train (the SCC of section 3) use the same
//! code instead of a copy.
//!
//! Every field is checked by [`CoronagraphConfig::validate`] before anything is built; its
//! error names the field by its TOML key path (`aberrations.amplitude_rms`) and the allowed
//! range. The pipeline stops with [`optics_core::Error::NonFinite`] naming the stage if a NaN or
//! an infinity appears (entrance field, phase and amplitude screens, normalisation, images).

use crate::aplc::{lyot_grid_for, Aplc};
use crate::apodizer::{design_apodizer, Apodizer, ApodizerDesign, DesignCriterion};
use crate::error::{Error, Result};
use crate::fpm::{FocalPlaneMask, MAX_MASK_GRID};
use crate::lyot::LyotStop;
use ndarray::{Array2, Zip};
use num_complex::Complex64;
use optics_core::{
    ensure_finite, AmplitudeMask, Field, Grid, PowerLawScreen, Precision, RmsBand, ZernikeBasis,
};
use pupil::{gpi, ObstructedAperture};
use serde::{Deserialize, Serialize};
use std::fmt::Display;
use std::time::Instant;

/// Smallest pupil accepted, pixels across.
pub const MIN_PUPIL_PIXELS: usize = 8;
/// Largest pupil accepted, pixels across: the aberration screens are drawn on an array four
/// times the pupil (optics-core's `PowerLawScreen`, oversize 4), which allows at most 8192
/// samples, so a larger pupil would pass validation and fail at the screen stage.
pub const MAX_PUPIL_PIXELS: usize = 2048;
/// Largest image accepted, pixels across (optics-core's largest grid).
pub const MAX_IMAGE_SIZE: usize = 16384;
/// Largest number of eigenfunctions examined by `max-peak-throughput`.
pub const MAX_CANDIDATES: usize = 100;
/// Largest Noll index removed (radial orders n <= 20).
pub const MAX_ZERNIKES_REMOVED: usize = 231;
/// Most DM actuators across.
pub const MAX_ACTUATORS: usize = 256;
/// Narrowest contrast-curve annulus, lambda/D.
pub const MIN_BIN_WIDTH: f64 = 0.01;
/// Largest contrast-curve radius, lambda/D.
pub const MAX_CURVE_RADIUS: f64 = 10000.0;
/// Largest fractional amplitude error rms.
pub const MAX_AMPLITUDE_RMS: f64 = 0.5;

/// The config file (`configs/gpi-aplc.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoronagraphConfig {
    /// Wavelength, m (converts nm of wavefront error to radians; FITS headers).
    pub wavelength_m: f64,
    /// Pupil diameter in pixels (the grid is exactly one pupil across).
    pub pupil_pixels: usize,
    /// Side of the final image, pixels (beam ratio = image_size / pupil_pixels).
    pub image_size: usize,
    /// Supersampling of the grey pupil and Lyot stop.
    #[serde(default = "default_supersampling")]
    pub supersampling: usize,
    /// Lyot-plane grid side in pixels (default: the pupil's); larger lets a stop exceed 1 D.
    #[serde(default)]
    pub lyot_pixels: Option<usize>,
    /// Entrance pupil.
    pub pupil: PupilConfig,
    /// Focal-plane mask.
    pub focal_mask: FocalMaskConfig,
    /// Apodizer design.
    pub apodizer: ApodizerConfig,
    /// Lyot stop.
    pub lyot_stop: LyotStopConfig,
    /// Aberrations of the "aberrated" image.
    pub aberrations: AberrationConfig,
    /// Contrast curve binning.
    #[serde(default)]
    pub contrast: ContrastConfig,
    /// Precision of the final image FFT: `f64` (default) or `f32`. f32 halves the bytes the
    /// image FFT moves and changes the 5-15 and 19-51 lambda/D mean contrasts by about 1.5e-7
    /// relative (`coronagraph/tests/precision.rs`), single pixels by up to 0.34%; keep f64 for
    /// per-pixel work or differences of nearly equal images.
    #[serde(default = "default_precision")]
    pub precision: String,
}

fn default_supersampling() -> usize {
    4
}

fn default_precision() -> String {
    "f64".into()
}

/// Which entrance pupil.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PupilConfig {
    /// `gpi` (Gemini South, literature.md section 1), `gpi-symmetric` (four 0.01 m vanes) or
    /// `circular` (clear).
    pub kind: String,
}

/// The occulting disk.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FocalMaskConfig {
    /// Diameter, lambda/D (GPI H: 5.6).
    pub diameter_lambda_d: f64,
    /// MFT samples per lambda/D on the mask.
    #[serde(default = "default_mask_sampling")]
    pub samples_per_lambda_d: f64,
}

fn default_mask_sampling() -> f64 {
    6.0
}

/// The apodizer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ApodizerConfig {
    /// `eigen` (designed) or `none` (classical Lyot).
    pub design: String,
    /// `max-peak-throughput` or `largest-eigenvalue`.
    #[serde(default = "default_criterion")]
    pub criterion: String,
    /// Eigenfunctions examined by `max-peak-throughput`.
    #[serde(default = "default_candidates")]
    pub candidates: usize,
}

fn default_criterion() -> String {
    "max-peak-throughput".into()
}

fn default_candidates() -> usize {
    8
}

/// The Lyot stop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LyotStopConfig {
    /// `gpi-080m12_04` (GPI H), `pupil` (equal to the entrance pupil) or `annular`.
    pub kind: String,
    /// `annular`: outer diameter in D.
    #[serde(default)]
    pub outer_diameter: Option<f64>,
    /// `annular`: inner diameter in D.
    #[serde(default)]
    pub inner_diameter: Option<f64>,
    /// `annular`: spider width in D (angles and offsets of the GPI vanes).
    #[serde(default)]
    pub spider_width: Option<f64>,
}

/// Section 3's aberrations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AberrationConfig {
    /// Phase screen rms, nm of wavefront (paper: 40).
    pub phase_rms_nm: f64,
    /// Fractional amplitude error rms (paper: 0.01).
    pub amplitude_rms: f64,
    /// PSD exponent of both screens (paper: -2).
    #[serde(default = "default_exponent")]
    pub exponent: f64,
    /// `dm` (normalise the rms below n_actuators / 2 cycles per aperture, the first author's
    /// choice) or `all`.
    #[serde(default = "default_band")]
    pub rms_band: String,
    /// DM actuators across the pupil (sets the `dm` band; paper: 32).
    #[serde(default = "default_actuators")]
    pub n_actuators: usize,
    /// Zernikes (Noll) removed from the phase by least squares over the pupil (paper: 21).
    pub zernikes_removed: usize,
    /// Seed of the phase screen; the amplitude screen uses `seed + 1`.
    pub seed: u64,
}

fn default_exponent() -> f64 {
    -2.0
}

fn default_band() -> String {
    "dm".into()
}

fn default_actuators() -> usize {
    32
}

/// Contrast-curve binning.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContrastConfig {
    /// Annulus width, lambda/D.
    pub bin_width_lambda_d: f64,
    /// Outer radius of the curve, lambda/D.
    pub max_radius_lambda_d: f64,
}

impl Default for ContrastConfig {
    fn default() -> Self {
        Self {
            bin_width_lambda_d: 1.0,
            max_radius_lambda_d: 60.0,
        }
    }
}

fn bad(field: &'static str, value: impl Display, allowed: impl Into<String>) -> Error {
    Error::Config {
        field,
        value: value.to_string(),
        allowed: allowed.into(),
    }
}

fn check_f64(field: &'static str, v: f64, ok: bool, allowed: impl Into<String>) -> Result<()> {
    if v.is_finite() && ok {
        Ok(())
    } else {
        Err(bad(field, v, allowed))
    }
}

fn check_usize(field: &'static str, v: usize, lo: usize, hi: usize) -> Result<()> {
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(bad(field, v, format!("an integer in [{lo}, {hi}]")))
    }
}

impl PupilConfig {
    /// Checks `pupil.kind`.
    pub fn validate(&self) -> Result<()> {
        match self.kind.as_str() {
            "gpi" | "gpi-symmetric" | "circular" => Ok(()),
            other => Err(bad(
                "pupil.kind",
                format!("\"{other}\""),
                "\"gpi\", \"gpi-symmetric\" or \"circular\"",
            )),
        }
    }

    /// The grey pupil on `grid` and, for the GPI pupils, its aperture (for analytic areas and
    /// Lyot stops with the same vanes).
    pub fn build(
        &self,
        grid: &Grid,
        supersampling: usize,
    ) -> Result<(Array2<f64>, Option<ObstructedAperture>)> {
        self.validate()?;
        Ok(match self.kind.as_str() {
            "gpi" => {
                let ap = gpi::pupil_aperture();
                (ap.mask(grid, supersampling)?, Some(ap))
            }
            "gpi-symmetric" => {
                let ap = gpi::symmetric_pupil_aperture();
                (ap.mask(grid, supersampling)?, Some(ap))
            }
            _ => (pupil::circular_pupil(grid, supersampling)?, None),
        })
    }
}

impl FocalMaskConfig {
    /// Checks the disk against the image field of view, `field_lambda_d` lambda/D.
    pub fn validate(&self, field_lambda_d: f64) -> Result<()> {
        let s = self.samples_per_lambda_d;
        check_f64(
            "focal_mask.samples_per_lambda_d",
            s,
            (2.0..=64.0).contains(&s),
            "finite, in [2, 64]",
        )?;
        let d = self.diameter_lambda_d;
        // The mask grid (disk plus one guard sample each side) must fit MAX_MASK_GRID samples.
        let max_d = (MAX_MASK_GRID as f64 - 3.0) / s;
        let hi = max_d.min(field_lambda_d);
        check_f64(
            "focal_mask.diameter_lambda_d",
            d,
            d >= 1.0 && d <= hi,
            format!(
                "finite, in [1, {hi}] lambda/D (the image field of view, pupil_pixels = \
                 {field_lambda_d} lambda/D, and {max_d} lambda/D at {s} samples per lambda/D)"
            ),
        )
    }

    /// The occulting disk.
    pub fn build(&self) -> Result<FocalPlaneMask> {
        FocalPlaneMask::occulting_disk(self.diameter_lambda_d, self.samples_per_lambda_d)
    }

    /// Checks that the eigen apodizer design can take this mask: its unknowns are the blocked
    /// samples, at most [`crate::apodizer::MAX_DESIGN_SAMPLES`] (about
    /// `diameter x samples_per_lambda_d < 87`). The mask is built (milliseconds) only when its
    /// grid could hold more. `field` names the diameter in the caller's config.
    pub fn check_design_samples(&self, field: &'static str) -> Result<()> {
        let max = crate::apodizer::MAX_DESIGN_SAMPLES;
        let half = (0.5 * self.diameter_lambda_d * self.samples_per_lambda_d).ceil() as usize + 1;
        if (2 * half + 1).pow(2) <= max {
            return Ok(());
        }
        let n = self.build()?.n_blocked_samples();
        if n <= max {
            return Ok(());
        }
        Err(bad(
            field,
            self.diameter_lambda_d,
            format!(
                "a mask of at most {max} blocked samples for the eigen apodizer design ({n} at \
                 {} samples per lambda/D): diameter x samples per lambda/D below about 87",
                self.samples_per_lambda_d
            ),
        ))
    }
}

impl ApodizerConfig {
    /// Checks `apodizer.*`.
    pub fn validate(&self) -> Result<()> {
        match self.design.as_str() {
            "eigen" | "none" => {}
            other => {
                return Err(bad(
                    "apodizer.design",
                    format!("\"{other}\""),
                    "\"eigen\" or \"none\"",
                ))
            }
        }
        match self.criterion.as_str() {
            "max-peak-throughput" | "largest-eigenvalue" => {}
            other => {
                return Err(bad(
                    "apodizer.criterion",
                    format!("\"{other}\""),
                    "\"max-peak-throughput\" or \"largest-eigenvalue\"",
                ))
            }
        }
        check_usize("apodizer.candidates", self.candidates, 1, MAX_CANDIDATES)
    }

    /// The design criterion.
    pub fn criterion(&self) -> Result<DesignCriterion> {
        self.validate()?;
        Ok(match self.criterion.as_str() {
            "largest-eigenvalue" => DesignCriterion::LargestEigenvalue,
            _ => DesignCriterion::MaxPeakThroughput {
                candidates: self.candidates,
            },
        })
    }

    /// The apodizer for `pupil` and `fpm`: the designed one (and its design, with six
    /// eigenvalues reported) or a clear one.
    pub fn build(
        &self,
        pupil: &AmplitudeMask,
        fpm: &FocalPlaneMask,
    ) -> Result<(Apodizer, Option<ApodizerDesign>)> {
        let criterion = self.criterion()?;
        if self.design == "eigen" {
            let d = design_apodizer(pupil, fpm, criterion, 6)?;
            ensure_finite("apodizer design", d.apodizer.transmission())?;
            Ok((d.apodizer.clone(), Some(d)))
        } else {
            Ok((Apodizer::clear(*pupil.grid()), None))
        }
    }
}

impl LyotStopConfig {
    /// Checks `lyot_stop.*`; the annular stop's diameters are in D, the outer one at most
    /// `max_outer_d` (the Lyot grid's width).
    pub fn validate(&self, max_outer_d: f64) -> Result<()> {
        match self.kind.as_str() {
            "gpi-080m12_04" | "pupil" | "annular" => {}
            other => {
                return Err(bad(
                    "lyot_stop.kind",
                    format!("\"{other}\""),
                    "\"gpi-080m12_04\", \"pupil\" or \"annular\"",
                ))
            }
        }
        if self.kind == "annular" {
            for (name, v) in [
                ("lyot_stop.outer_diameter", self.outer_diameter),
                ("lyot_stop.inner_diameter", self.inner_diameter),
                ("lyot_stop.spider_width", self.spider_width),
            ] {
                if v.is_none() {
                    return Err(bad(name, "missing", "required for kind = \"annular\""));
                }
            }
        }
        if let Some(o) = self.outer_diameter {
            check_f64(
                "lyot_stop.outer_diameter",
                o,
                o > 0.0 && o <= max_outer_d,
                format!("finite, in (0, {max_outer_d}] D (the Lyot grid)"),
            )?;
        }
        if let Some(i) = self.inner_diameter {
            let o = self.outer_diameter.unwrap_or(max_outer_d);
            check_f64(
                "lyot_stop.inner_diameter",
                i,
                i >= 0.0 && i < o,
                format!("finite, in [0, {o}) D (below the outer diameter)"),
            )?;
        }
        if let Some(w) = self.spider_width {
            check_f64(
                "lyot_stop.spider_width",
                w,
                (0.0..=1.0).contains(&w),
                "finite, in [0, 1] D",
            )?;
        }
        Ok(())
    }

    /// The stop on `lyot_grid`; `aperture` is the entrance pupil's (its vanes for `annular`,
    /// its shape for `pupil`; the GPI pupil's vanes and a clear disk when `None`).
    pub fn build(
        &self,
        lyot_grid: &Grid,
        aperture: Option<&ObstructedAperture>,
        supersampling: usize,
    ) -> Result<LyotStop> {
        self.validate(lyot_grid.n() as f64 * lyot_grid.pixel_scale())?;
        match self.kind.as_str() {
            "gpi-080m12_04" => LyotStop::gpi_080m12_04(lyot_grid, supersampling),
            "pupil" => {
                let map = match aperture {
                    Some(ap) => ap.mask(lyot_grid, supersampling)?,
                    None => pupil::circular_pupil(lyot_grid, supersampling)?,
                };
                LyotStop::new(*lyot_grid, map)
            }
            _ => {
                let template = aperture.cloned().unwrap_or_else(gpi::pupil_aperture);
                let (o, i, w) = (
                    self.outer_diameter.unwrap_or_default(),
                    self.inner_diameter.unwrap_or_default(),
                    self.spider_width.unwrap_or_default(),
                );
                LyotStop::annular(lyot_grid, &template, o, i, w, supersampling)
            }
        }
    }
}

impl AberrationConfig {
    /// Checks `aberrations.*`.
    pub fn validate(&self) -> Result<()> {
        let p = self.phase_rms_nm;
        check_f64("aberrations.phase_rms_nm", p, p >= 0.0, "finite and >= 0")?;
        let a = self.amplitude_rms;
        check_f64(
            "aberrations.amplitude_rms",
            a,
            (0.0..=MAX_AMPLITUDE_RMS).contains(&a),
            format!("finite, in [0, {MAX_AMPLITUDE_RMS}]"),
        )?;
        let e = self.exponent;
        check_f64(
            "aberrations.exponent",
            e,
            (-6.0..=0.0).contains(&e),
            "finite, in [-6, 0]",
        )?;
        match self.rms_band.as_str() {
            "dm" | "all" => {}
            other => {
                return Err(bad(
                    "aberrations.rms_band",
                    format!("\"{other}\""),
                    "\"dm\" or \"all\"",
                ))
            }
        }
        check_usize(
            "aberrations.n_actuators",
            self.n_actuators,
            1,
            MAX_ACTUATORS,
        )?;
        check_usize(
            "aberrations.zernikes_removed",
            self.zernikes_removed,
            0,
            MAX_ZERNIKES_REMOVED,
        )
    }

    /// The power-law screen of `rms` (radians or fractional amplitude) over the configured band.
    pub fn screen(&self, rms: f64) -> Result<PowerLawScreen> {
        self.validate()?;
        let band = match self.rms_band.as_str() {
            "dm" => RmsBand::dm_band(self.n_actuators),
            _ => RmsBand::All,
        };
        Ok(PowerLawScreen::new(self.exponent, rms)?.with_band(band)?)
    }
}

impl ContrastConfig {
    /// Checks `contrast.*`.
    pub fn validate(&self) -> Result<()> {
        let (w, r) = (self.bin_width_lambda_d, self.max_radius_lambda_d);
        check_f64(
            "contrast.bin_width_lambda_d",
            w,
            w >= MIN_BIN_WIDTH && (!r.is_finite() || w <= r),
            format!("finite, in [{MIN_BIN_WIDTH}, max_radius_lambda_d] lambda/D"),
        )?;
        check_f64(
            "contrast.max_radius_lambda_d",
            r,
            r >= w && r <= MAX_CURVE_RADIUS,
            format!("finite, in [bin_width_lambda_d, {MAX_CURVE_RADIUS}] lambda/D"),
        )
    }
}

/// The built coronagraph of a [`CoronagraphConfig`].
pub struct AplcSetup {
    /// The entrance-pupil grid (one pupil across).
    pub grid: Grid,
    /// The grey entrance pupil.
    pub pupil: Array2<f64>,
    /// The GPI aperture behind it (`None` for the circular pupil).
    pub aperture: Option<ObstructedAperture>,
    /// The apodizer design (`None` for `design = "none"`).
    pub design: Option<ApodizerDesign>,
    /// Wall time of the apodizer design, s.
    pub design_seconds: f64,
    /// The coronagraph.
    pub aplc: Aplc,
}

/// Section 3's aberrations on the entrance grid.
#[derive(Debug, Clone)]
pub struct Aberrations {
    /// The phase screen before the Zernike removal, radians.
    pub raw_phase: Array2<f64>,
    /// The phase after the removal, radians.
    pub phase: Array2<f64>,
    /// The fractional amplitude error `a` (the field is multiplied by `1 + a`).
    pub amplitude: Array2<f64>,
    /// The phase screen's parameters (band, rms in radians).
    pub phase_screen: PowerLawScreen,
}

/// The two contrast images of the subcommand.
#[derive(Debug, Clone)]
pub struct ContrastImages {
    /// Contrast without aberrations.
    pub image: Array2<f64>,
    /// Contrast with the aberrations.
    pub image_aberrated: Array2<f64>,
    /// The normalisation: peak of the unaberrated image without the focal mask.
    pub peak: f64,
    /// Wall time of one APLC image, s.
    pub image_seconds: f64,
}

impl CoronagraphConfig {
    /// The paper's section 3 coronagraph (`configs/gpi-aplc.toml`): the 253-px grey GPI pupil
    /// in a 1012 x 1012 image (4 px per lambda/D) at 1.65 um, the 5.6 lambda/D GPI H occulter
    /// at 6 samples per lambda/D, the eigen-designed apodizer (max peak throughput of the top
    /// 8), the GPI 080m12_04 Lyot stop, and the section's 40 nm / 1% power-law aberrations.
    /// Every experiment and benchmark of section 3 builds its APLC from this one description.
    pub fn gpi_paper() -> Self {
        Self {
            wavelength_m: 1.65e-6,
            pupil_pixels: 253,
            image_size: 1012,
            supersampling: 4,
            lyot_pixels: None,
            pupil: PupilConfig { kind: "gpi".into() },
            focal_mask: FocalMaskConfig {
                diameter_lambda_d: 5.6,
                samples_per_lambda_d: 6.0,
            },
            apodizer: ApodizerConfig {
                design: "eigen".into(),
                criterion: default_criterion(),
                candidates: default_candidates(),
            },
            lyot_stop: LyotStopConfig {
                kind: "gpi-080m12_04".into(),
                outer_diameter: None,
                inner_diameter: None,
                spider_width: None,
            },
            aberrations: AberrationConfig {
                phase_rms_nm: 40.0,
                amplitude_rms: 0.01,
                exponent: -2.0,
                rms_band: "dm".into(),
                n_actuators: 32,
                zernikes_removed: 21,
                seed: 1,
            },
            contrast: ContrastConfig::default(),
            precision: default_precision(),
        }
    }

    /// Checks every field (the library constructors check the rest when building); the error
    /// names the field by its TOML key path.
    pub fn validate(&self) -> Result<()> {
        let w = self.wavelength_m;
        check_f64("wavelength_m", w, w > 0.0, "finite and > 0")?;
        self.image_precision()?;
        check_usize(
            "pupil_pixels",
            self.pupil_pixels,
            MIN_PUPIL_PIXELS,
            MAX_PUPIL_PIXELS,
        )?;
        check_usize(
            "supersampling",
            self.supersampling,
            1,
            pupil::grey::MAX_SUPERSAMPLING,
        )?;
        let lyot = self.lyot_pixels.unwrap_or(self.pupil_pixels);
        if let Some(l) = self.lyot_pixels {
            if !(l >= self.pupil_pixels && l <= self.image_size && (l - self.pupil_pixels) % 2 == 0)
            {
                return Err(bad(
                    "lyot_pixels",
                    l,
                    format!(
                        "an integer in [pupil_pixels = {}, image_size = {}] of the parity of \
                         pupil_pixels",
                        self.pupil_pixels, self.image_size
                    ),
                ));
            }
        }
        let lo = self.pupil_pixels.max(lyot);
        if !(lo..=MAX_IMAGE_SIZE).contains(&self.image_size) {
            return Err(bad(
                "image_size",
                self.image_size,
                format!("an integer in [pupil_pixels (or lyot_pixels) = {lo}, {MAX_IMAGE_SIZE}]"),
            ));
        }
        self.pupil.validate()?;
        // The image field of view is 1 / dx = pupil_pixels lambda/D wide.
        self.focal_mask.validate(self.pupil_pixels as f64)?;
        self.apodizer.validate()?;
        if self.apodizer.design == "eigen" {
            self.focal_mask
                .check_design_samples("focal_mask.diameter_lambda_d")?;
        }
        self.lyot_stop
            .validate(lyot as f64 / self.pupil_pixels as f64)?;
        self.aberrations.validate()?;
        let rad = self.phase_rms_rad();
        check_f64(
            "aberrations.phase_rms_nm",
            self.aberrations.phase_rms_nm,
            rad.is_finite(),
            format!("finite and >= 0, and finite in radians at wavelength_m = {w}"),
        )?;
        self.contrast.validate()
    }

    /// The image FFT's precision from `precision`.
    pub fn image_precision(&self) -> Result<Precision> {
        match self.precision.as_str() {
            "f64" => Ok(Precision::F64),
            "f32" => Ok(Precision::F32),
            other => Err(bad(
                "precision",
                format!("\"{other}\""),
                "\"f64\" or \"f32\"",
            )),
        }
    }

    /// The phase screen rms in radians at the wavelength.
    pub fn phase_rms_rad(&self) -> f64 {
        2.0 * std::f64::consts::PI * self.aberrations.phase_rms_nm * 1e-9 / self.wavelength_m
    }

    /// The entrance grid, pupil, focal mask, apodizer (designed here) and Lyot stop, and the
    /// coronagraph they make.
    pub fn build(&self) -> Result<AplcSetup> {
        self.validate()?;
        let grid = Grid::pupil_across(self.pupil_pixels)?;
        let ss = self.supersampling;
        let (pupil_map, aperture) = self.pupil.build(&grid, ss)?;
        let pupil_mask = AmplitudeMask::new(grid, pupil_map.clone())?;
        let fpm = self.focal_mask.build()?;
        let lyot_grid = lyot_grid_for(&grid, self.lyot_pixels.unwrap_or(self.pupil_pixels))?;
        let stop = self.lyot_stop.build(&lyot_grid, aperture.as_ref(), ss)?;
        let t0 = Instant::now();
        let (apodizer, design) = self.apodizer.build(&pupil_mask, &fpm)?;
        let design_seconds = t0.elapsed().as_secs_f64();
        let aplc = Aplc::new(pupil_mask, apodizer, fpm, stop, self.image_size)?
            .with_precision(self.image_precision()?)?;
        Ok(AplcSetup {
            grid,
            pupil: pupil_map,
            aperture,
            design,
            design_seconds,
            aplc,
        })
    }

    /// The phase screen (its rms from nm of wavefront at the wavelength), minus its first
    /// Zernikes by least squares over the pupil, and the amplitude screen (`seed + 1`).
    pub fn aberrations(&self, setup: &AplcSetup) -> Result<Aberrations> {
        let ab = &self.aberrations;
        let phase_screen = ab.screen(self.phase_rms_rad())?;
        let raw_phase = phase_screen.generate(&setup.grid, &setup.pupil, ab.seed)?;
        ensure_finite("phase screen", &raw_phase)?;
        let phase = if ab.zernikes_removed > 0 {
            let z = ZernikeBasis::new(&setup.grid, ab.zernikes_removed, 0.5)?;
            z.remove(&raw_phase, &setup.pupil, ab.zernikes_removed)?.0
        } else {
            raw_phase.clone()
        };
        ensure_finite("phase after the Zernike removal", &phase)?;
        let amplitude = ab.screen(ab.amplitude_rms)?.generate(
            &setup.grid,
            &setup.pupil,
            ab.seed.wrapping_add(1),
        )?;
        ensure_finite("amplitude screen", &amplitude)?;
        Ok(Aberrations {
            raw_phase,
            phase,
            amplitude,
            phase_screen,
        })
    }

    /// The contrast images without and with `aberrations`, normalised by the peak of the
    /// unaberrated image without the focal mask.
    pub fn images(&self, setup: &AplcSetup, aberrations: &Aberrations) -> Result<ContrastImages> {
        contrast_images(
            &setup.aplc,
            self.wavelength_m,
            &aberrations.phase,
            &aberrations.amplitude,
        )
    }
}

/// The contrast images of `aplc` at `wavelength` without and with a phase (radians) and a
/// fractional amplitude error on the entrance pupil; every stage is checked for NaN and
/// infinities ([`optics_core::Error::NonFinite`] names the first stage that has one).
pub fn contrast_images(
    aplc: &Aplc,
    wavelength: f64,
    phase: &Array2<f64>,
    amplitude: &Array2<f64>,
) -> Result<ContrastImages> {
    ensure_finite("entrance phase", phase)?;
    ensure_finite("entrance amplitude", amplitude)?;
    let star = aplc.entrance(wavelength)?;
    let mut aberrated = star.clone();
    if phase.dim() != star.field().dim() || amplitude.dim() != star.field().dim() {
        return Err(Error::Geometry {
            context: "aberrations",
            reason: format!(
                "phase {:?} and amplitude {:?} must match the entrance grid {:?}",
                phase.dim(),
                amplitude.dim(),
                star.field().dim()
            ),
        });
    }
    Zip::from(aberrated.field_mut())
        .and(phase)
        .and(amplitude)
        .for_each(|e, &p, &a| *e *= Complex64::from_polar(1.0 + a, p));
    ensure_finite("aberrated entrance field", &Field(aberrated.field()))?;
    let peak = aplc.reference_peak(wavelength)?;
    ensure_finite(
        "contrast normalisation (peak without the focal mask)",
        &peak,
    )?;
    if peak <= 0.0 {
        return Err(Error::Geometry {
            context: "contrast normalisation",
            reason: format!("the peak without the focal mask is {peak}, not > 0"),
        });
    }
    let n = aplc.image_grid().n();
    let mut scratch = aplc.make_scratch(wavelength)?;
    let mut image = Array2::zeros((n, n));
    let t1 = Instant::now();
    aplc.image_with_scratch(&star, &mut image, &mut scratch)?;
    let image_seconds = t1.elapsed().as_secs_f64();
    let mut image_aberrated = Array2::zeros((n, n));
    aplc.image_with_scratch(&aberrated, &mut image_aberrated, &mut scratch)?;
    image.mapv_inplace(|v| v / peak);
    image_aberrated.mapv_inplace(|v| v / peak);
    ensure_finite("coronagraphic image", &image)?;
    ensure_finite("aberrated coronagraphic image", &image_aberrated)?;
    Ok(ContrastImages {
        image,
        image_aberrated,
        peak,
        image_seconds,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small GPI APLC config (the shipped file at 32 pixels).
    fn small() -> CoronagraphConfig {
        CoronagraphConfig {
            wavelength_m: 1.65e-6,
            pupil_pixels: 32,
            image_size: 128,
            supersampling: 2,
            lyot_pixels: None,
            pupil: PupilConfig { kind: "gpi".into() },
            focal_mask: FocalMaskConfig {
                diameter_lambda_d: 5.6,
                samples_per_lambda_d: 3.0,
            },
            apodizer: ApodizerConfig {
                design: "eigen".into(),
                criterion: "largest-eigenvalue".into(),
                candidates: 1,
            },
            lyot_stop: LyotStopConfig {
                kind: "gpi-080m12_04".into(),
                outer_diameter: None,
                inner_diameter: None,
                spider_width: None,
            },
            aberrations: AberrationConfig {
                phase_rms_nm: 40.0,
                amplitude_rms: 0.01,
                exponent: -2.0,
                rms_band: "dm".into(),
                n_actuators: 16,
                zernikes_removed: 21,
                seed: 1,
            },
            contrast: ContrastConfig::default(),
            precision: "f64".into(),
        }
    }

    #[test]
    fn the_shipped_config_is_the_paper_preset() {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../configs/gpi-aplc.toml"
        ))
        .unwrap();
        let shipped: CoronagraphConfig = toml::from_str(&text).unwrap();
        assert_eq!(shipped, CoronagraphConfig::gpi_paper());
        shipped.validate().unwrap();
    }

    #[test]
    fn precision_f32_builds_an_f32_image_fft_and_anything_else_is_rejected() {
        let mut c = small();
        c.precision = "f32".into();
        assert_eq!(c.build().unwrap().aplc.precision(), Precision::F32);
        c.precision = "f16".into();
        let e = c.validate().unwrap_err().to_string();
        assert!(
            e.contains("precision") && e.contains("\"f64\" or \"f32\""),
            "{e}"
        );
    }

    #[test]
    fn the_small_config_builds_and_its_images_are_dark_behind_the_mask() {
        let c = small();
        let s = c.build().unwrap();
        let ab = c.aberrations(&s).unwrap();
        let im = c.images(&s, &ab).unwrap();
        let centre = im.image[[64, 64]];
        assert!(centre < 0.1, "on-axis contrast {centre}");
        assert!(im
            .image_aberrated
            .iter()
            .all(|v| v.is_finite() && *v >= 0.0));
    }

    #[test]
    fn validation_names_the_field_by_its_key_path() {
        let mut c = small();
        c.aberrations.amplitude_rms = f64::NAN;
        assert!(c
            .validate()
            .unwrap_err()
            .to_string()
            .contains("aberrations.amplitude_rms"));
        let mut c = small();
        c.lyot_stop.kind = "annular".into();
        assert!(c
            .validate()
            .unwrap_err()
            .to_string()
            .contains("lyot_stop.outer_diameter"));
        let mut c = small();
        c.contrast.bin_width_lambda_d = 1e-300;
        assert!(c
            .validate()
            .unwrap_err()
            .to_string()
            .contains("contrast.bin_width_lambda_d"));
        let mut c = small();
        c.lyot_pixels = Some(33);
        assert!(c
            .validate()
            .unwrap_err()
            .to_string()
            .contains("lyot_pixels"));
    }

    #[test]
    fn a_nan_in_the_phase_map_stops_the_images_and_names_the_stage() {
        let c = small();
        let s = c.build().unwrap();
        let mut ab = c.aberrations(&s).unwrap();
        ab.phase[[16, 16]] = f64::NAN;
        let e = c.images(&s, &ab).unwrap_err();
        assert!(e.to_string().contains("entrance phase"), "{e}");
        let mut ab = c.aberrations(&s).unwrap();
        ab.amplitude[[3, 4]] = f64::INFINITY;
        let e = c.images(&s, &ab).unwrap_err();
        assert!(e.to_string().contains("entrance amplitude"), "{e}");
    }
}
