//! The configuration of a nulling run (paper section 2.1-2.2, Table 1): the sine waves of
//! eq. 5 as written in a config, the conventions (origin, side, figure of merit), the scan
//! settings, the two Table 1 presets and the validation of every field.

use crate::bounded::{Int, Real};
use crate::bounds::{declare_bounds, fudge_range};
use crate::error::{config_error, Error, Result};
use crate::scan::{self, CurvePoints, FudgePoints, PhasePoints};
use dm::{Origin, SineWave};
use serde::{Deserialize, Serialize};

pub use crate::quantities::Wavelength;

declare_bounds! {
    /// The bounds of `snwfc null`'s numeric fields (the README's "Validated parameters"); `psf`
    /// shares the image, beam ratio and supersampling ones ([`IMAGE_BOUNDS`]).
    pub BOUNDS {
        NULL_IMAGE_SIZE = IMAGE_SIZE.coupled_low();
        NULL_BEAM_RATIO = BEAM_RATIO;
        NULL_SUPERSAMPLING = SUPERSAMPLING;
        WAVELENGTH = crate::quantities::WAVELENGTH;
        DISC = Bound::real("disc_radius_lambda_d", Open(0.0), Closed(5.0), "λ/D");
        SPOT_AMPLITUDE = Bound::real("spot.amplitude_rad", Closed(0.0), Closed(3.0), "rad");
        SPOT_CPA = Bound::real("spot.cpa", Closed(0.0), Depends("pupil_pixels/4", false), "cycles per D");
        SPECKLE_AMPLITUDE = Bound::real("speckle.amplitude_rad", Closed(0.0), Closed(3.0), "rad");
        SPECKLE_CPA = Bound::real("speckle.cpa", Closed(0.0), Depends("pupil_pixels/4", false), "cycles per D");
        PHASE_POINTS = scan::PHASE_POINTS;
        PHASE_LEVELS = Bound::int("scan.phase_levels", Closed(1.0), Closed(30.0), "levels");
        FUDGE_POINTS = scan::FUDGE_POINTS;
        FUDGE_LEVELS = Bound::int("scan.fudge_levels", Closed(1.0), Closed(30.0), "levels");
        FUDGE_MIN = scan::FUDGE_MIN;
        FUDGE_MAX = scan::FUDGE_MAX;
        ALTERNATIONS = Bound::int("scan.max_alternations", Closed(0.0), Closed(1000.0), "passes");
        TOLERANCE = Bound::real("scan.tolerance", Closed(0.0), Open(1.0), "relative");
        CURVE_POINTS = scan::CURVE_POINTS;
    }
}

declare_bounds! {
    /// The image geometry's bounds, shared by `null` and `psf`: image size, beam ratio (must
    /// divide the image size) and the grey pupil's supersampling.
    pub IMAGE_BOUNDS {
        IMAGE_SIZE = Bound::int("image_size", Closed(16.0), Closed(8192.0), "px");
        BEAM_RATIO = Bound::real("beam_ratio", Closed(2.0), Closed(64.0), "px per λ/D (must divide image_size)");
        SUPERSAMPLING: Supersampling = Bound::int("supersampling", Closed(1.0), Closed(64.0), "sub-pixels per pixel side");
    }
}

/// A sine wave as written in a config (eq. 5).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SineSpec {
    /// Semi-amplitude of the wavefront phase, radians.
    pub amplitude_rad: f64,
    /// Position angle, degrees counter-clockwise from +x.
    pub angle_deg: f64,
    /// Cycles per aperture.
    pub cpa: f64,
    /// Phase, radians.
    #[serde(default)]
    pub phase_rad: f64,
}

impl SineSpec {
    /// The validated [`SineWave`]; errors name `field.amplitude_rad` etc.
    pub fn wave(&self, field: &str) -> Result<SineWave> {
        SineWave::new(self.amplitude_rad, self.angle_deg, self.cpa, self.phase_rad).map_err(|e| {
            match e {
                dm::Error::Param(p) => {
                    let name = format!("{field}.{}", spec_field(p.name()));
                    Error::Param(p.renamed(name))
                }
                other => Error::Dm(other),
            }
        })
    }
}

fn spec_field(name: &str) -> &str {
    match name {
        "amplitude" => "amplitude_rad",
        "angle" => "angle_deg",
        "phase" => "phase_rad",
        other => other,
    }
}

/// The figure of merit minimised by the scans.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FigureOfMerit {
    /// Contrast at the exact point of interest (degenerate: two real parameters can zero it).
    Point,
    /// Contrast at the image pixel nearest the point of interest (what a camera reads).
    Pixel,
    /// Mean contrast over a disc of `disc_radius_lambda_d` around the point (a planet's view).
    Disc,
}

/// Where `x = y = 0` is for eq. 5 (see [`dm::Origin`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OriginChoice {
    /// Lower-left corner of the pupil, y up (the paper's footnote to eq. 4).
    Corner,
    /// The pupil centre.
    Centre,
}

impl OriginChoice {
    /// As a [`dm::Origin`].
    pub fn origin(self) -> Origin {
        match self {
            OriginChoice::Corner => Origin::Corner,
            OriginChoice::Centre => Origin::Centre,
        }
    }
}

/// Which copy of the speckle is the point of interest.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    /// The `+1` copy, at `cpa (cos a, -sin a)` lambda/D.
    Plus,
    /// The `-1` copy, opposite.
    Minus,
}

impl Side {
    /// `+1` or `-1`: which copy of the speckle the point of interest is.
    pub(crate) fn sign(self) -> f64 {
        match self {
            Side::Plus => 1.0,
            Side::Minus => -1.0,
        }
    }
}

/// Where the anti-speckle amplitude scan starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InitialAmplitude {
    /// Exact first-order Jacobi-Anger cancellation ([`super::bessel_amplitude`]).
    Bessel,
    /// Eq. 1 as printed, `a_speckle sqrt(im_spot / im_speckle)` ([`super::eq1_amplitude`]).
    Eq1,
}

/// Scan settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScanConfig {
    /// Phase samples per level over [-pi, pi) (level 0) or around the best (finer levels).
    pub phase_points: Int<PhasePoints>,
    /// Coarse-to-fine levels of the phase scan.
    pub phase_levels: usize,
    /// Smallest fudge factor f (paper: 0.5).
    pub fudge_min: f64,
    /// Largest fudge factor f (paper: 2).
    pub fudge_max: f64,
    /// Fudge samples per level.
    pub fudge_points: Int<FudgePoints>,
    /// Coarse-to-fine levels of the fudge scan.
    pub fudge_levels: usize,
    /// Most phase+fudge alternations after the first pass (0 = the paper's single pass).
    pub max_alternations: usize,
    /// Stop alternating when the figure of merit improves by less than this fraction.
    pub tolerance: f64,
    /// Samples of the dense phase curve written for Fig. 5a.
    pub curve_points: Int<CurvePoints>,
}

impl Default for ScanConfig {
    fn default() -> Self {
        Self {
            phase_points: Int::of(24),
            phase_levels: 6,
            fudge_min: 0.5,
            fudge_max: 2.0,
            fudge_points: Int::of(16),
            fudge_levels: 6,
            max_alternations: 100,
            tolerance: 1e-7,
            curve_points: Int::of(361),
        }
    }
}

/// Configuration of one nulling run (`snwfc null`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NullConfig {
    /// Name of the case (reported).
    #[serde(default = "default_case")]
    pub case: String,
    /// Image side in pixels (paper: 2048).
    #[serde(default = "default_image_size")]
    pub image_size: usize,
    /// Pixels per lambda/D (paper: 4); the pupil is `image_size / beam_ratio` pixels across.
    #[serde(default = "default_beam_ratio")]
    pub beam_ratio: f64,
    /// Supersampling of the grey pupil (paper: 10).
    #[serde(default = "default_supersampling")]
    pub supersampling: Int<Supersampling>,
    /// Origin of eq. 5.
    #[serde(default = "default_origin")]
    pub origin: OriginChoice,
    /// Which speckle copy is the point of interest.
    #[serde(default = "default_side")]
    pub side: Side,
    /// Figure of merit of the scans.
    #[serde(default = "default_fom")]
    pub figure_of_merit: FigureOfMerit,
    /// Radius of the disc figure of merit, lambda/D.
    #[serde(default = "default_disc_radius")]
    pub disc_radius_lambda_d: f64,
    /// Start of the amplitude scan.
    #[serde(default = "default_initial")]
    pub initial_amplitude: InitialAmplitude,
    /// Wavelength, metres (recorded in the FITS headers; the experiment is in radians at this
    /// wavelength, the centre of the `[bandpass]` when there is one).
    #[serde(default = "default_wavelength")]
    pub wavelength_m: Real<Wavelength>,
    /// The spot (user-defined).
    pub spot: SineSpec,
    /// The speckle (user-defined).
    pub speckle: SineSpec,
    /// Scan settings.
    #[serde(default)]
    pub scan: ScanConfig,
    /// Optional band about `wavelength_m` (absent: monochromatic; [`super::BandpassConfig`]):
    /// the scans minimise the broadband contrast and the images are broadband.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bandpass: Option<super::BandpassConfig>,
}

fn default_case() -> String {
    "custom".into()
}
fn default_image_size() -> usize {
    2048
}
fn default_beam_ratio() -> f64 {
    4.0
}
fn default_supersampling() -> Int<Supersampling> {
    Int::of(10)
}
fn default_origin() -> OriginChoice {
    OriginChoice::Corner
}
fn default_side() -> Side {
    Side::Plus
}
fn default_fom() -> FigureOfMerit {
    FigureOfMerit::Pixel
}
fn default_disc_radius() -> f64 {
    0.5
}
fn default_initial() -> InitialAmplitude {
    InitialAmplitude::Bessel
}
fn default_wavelength() -> Real<Wavelength> {
    Real::of(655e-9)
}

impl NullConfig {
    /// Table 1, Airy-ring case: spot 1 deg / 4 cpa / 0.13 rad, speckle 28.7 deg / 2.95 cpa /
    /// 0.064 rad, at the paper's full size.
    pub fn airy_ring() -> Self {
        Self::table1("airy-ring", 28.7, 2.95)
    }

    /// Table 1, dark-ring case: speckle 35 deg / 2.57 cpa / 0.064 rad, with the point of
    /// interest at the speckle's `-1` copy ([`Side::Minus`]): the reading that reproduces the
    /// paper (the disc scan lands on f = 0.998 and 0.881 rad against its f = 1.004 and 0.85 rad,
    /// and the pixel is nulled). On the plus side the star's bright ring at 2.68 lambda/D is
    /// more than the anti-speckle can cancel: the amplitude runs to the fudge bound and the
    /// pixel stops near 2e-4 (set `side = Side::Plus` to see it).
    pub fn dark_ring() -> Self {
        Self {
            side: Side::Minus,
            ..Self::table1("dark-ring", 35.0, 2.57)
        }
    }

    fn table1(case: &str, angle: f64, cpa: f64) -> Self {
        Self {
            case: case.into(),
            image_size: 2048,
            beam_ratio: 4.0,
            supersampling: default_supersampling(),
            origin: OriginChoice::Corner,
            side: Side::Plus,
            figure_of_merit: FigureOfMerit::Pixel,
            disc_radius_lambda_d: 0.5,
            initial_amplitude: InitialAmplitude::Bessel,
            wavelength_m: default_wavelength(),
            spot: SineSpec {
                amplitude_rad: 0.13,
                angle_deg: 1.0,
                cpa: 4.0,
                phase_rad: 0.0,
            },
            speckle: SineSpec {
                amplitude_rad: 0.064,
                angle_deg: angle,
                cpa,
                phase_rad: 0.0,
            },
            scan: ScanConfig::default(),
            bandpass: None,
        }
    }

    /// Pupil pixels across (`image_size / beam_ratio`, validated to be an integer).
    pub fn pupil_pixels(&self) -> Result<usize> {
        pupil_pixels(self.image_size, self.beam_ratio)
    }

    /// Validates every field; called by [`super::run`] before any work.
    pub fn validate(&self) -> Result<()> {
        let p = self.pupil_pixels()?;
        super::optional_bandpass(&self.bandpass, self.wavelength_m.get())?;
        let nyquist = p as f64 / 2.0;
        let waves = [
            ("spot", &self.spot, SPOT_AMPLITUDE),
            ("speckle", &self.speckle, SPECKLE_AMPLITUDE),
        ];
        for (name, spec, amplitude) in waves {
            let w = spec.wave(name)?;
            // The copies (and the anti-speckle and the points around them) must stay well
            // inside the image: cpa below half the pupil sampling's Nyquist limit.
            if w.cpa() >= nyquist / 2.0 {
                return Err(config_error(
                    format!("{name}.cpa"),
                    w.cpa(),
                    format!(
                        "< {} (half the Nyquist limit {nyquist} of a {p}-pixel pupil)",
                        nyquist / 2.0
                    ),
                ));
            }
            amplitude.check(w.amplitude())?;
        }
        DISC.check(self.disc_radius_lambda_d)?;
        let s = &self.scan;
        fudge_range(s.fudge_min, s.fudge_max)?;
        PHASE_LEVELS.check_int(s.phase_levels)?;
        FUDGE_LEVELS.check_int(s.fudge_levels)?;
        ALTERNATIONS.check_int(s.max_alternations)?;
        TOLERANCE.check(s.tolerance)
    }
}

/// Pupil pixels across for an `image_size` image at `beam_ratio` pixels per lambda/D,
/// validated: beam ratio finite in [2, 64], image size in [16, 8192], and an integer ratio.
pub fn pupil_pixels(image_size: usize, beam_ratio: f64) -> Result<usize> {
    BEAM_RATIO.check(beam_ratio)?;
    IMAGE_SIZE.check_int(image_size)?;
    let p = image_size as f64 / beam_ratio;
    if (p - p.round()).abs() > 1e-9 {
        return Err(config_error(
            "beam_ratio",
            beam_ratio,
            format!("a divisor of image_size {image_size} giving an integer pupil size"),
        ));
    }
    Ok(p.round() as usize)
}
