//! The `snwfc coronagraph` configuration (`configs/gpi-aplc.toml`, paper section 3: "We used
//! the GPI aperture and apodized Lyot coronagraph (APLC) design"): the typed fields, their
//! defaults and the paper's preset. [`AplcConfig`], the coronagraph itself (pupil, focal mask,
//! apodizer, Lyot stop), is the one nested `[coronagraph]` table that the SCC experiment
//! (`snwfc scc`) shares.
//!
//! Every choice is a serde enum (an unknown spelling fails at parse time with serde's
//! "expected one of"); the numeric bounds are declared in [`crate::bounds`].

use super::validate::{Supersampling, Wavelength};
use crate::bounded::{Int, Real};
use optics_core::{Precision, RmsBand};
use serde::{Deserialize, Serialize};

/// The config file (`configs/gpi-aplc.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoronagraphConfig {
    /// Wavelength, m (converts nm of wavefront error to radians; FITS headers).
    pub wavelength_m: Real<Wavelength>,
    /// Pupil diameter in pixels (the grid is exactly one pupil across).
    pub pupil_pixels: usize,
    /// Side of the final image, pixels (beam ratio = image_size / pupil_pixels).
    pub image_size: usize,
    /// Supersampling of the grey pupil and Lyot stop.
    #[serde(default = "default_supersampling")]
    pub supersampling: Int<Supersampling>,
    /// Lyot-plane grid side in pixels (default: the pupil's); larger lets a stop exceed 1 D.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lyot_pixels: Option<usize>,
    /// Precision of the final image FFT: `f64` (default) or `f32`. f32 halves the bytes the
    /// image FFT moves and changes the 5-15 and 19-51 lambda/D mean contrasts by about 1.5e-7
    /// relative (`snwfc/tests/aplc_precision.rs`), single pixels by up to 0.34%; keep f64 for
    /// per-pixel work or differences of nearly equal images.
    #[serde(default)]
    pub precision: FloatPrecision,
    /// Which coronagraph: `aplc` (default: the `[coronagraph]` table's APLC) or `vortex` (the
    /// table's pupil and Lyot stop behind a vortex of `[vortex]`'s charge; the focal mask and
    /// apodizer are not used).
    #[serde(default, skip_serializing_if = "CoronagraphKind::is_aplc")]
    pub kind: CoronagraphKind,
    /// The vortex (`kind = "vortex"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vortex: Option<VortexConfig>,
    /// The coronagraph: pupil, focal mask, apodizer, Lyot stop.
    pub coronagraph: AplcConfig,
    /// Aberrations of the "aberrated" image.
    pub aberrations: AberrationConfig,
    /// Contrast curve binning.
    #[serde(default)]
    pub contrast: ContrastConfig,
    /// Optional `[bandpass]` (the table of `psf` and `null`, [`crate::null::BandpassConfig`])
    /// centred on `wavelength_m`: broadband images, the occulting disk fixed in angle, the
    /// phase screen an OPD (its radians are at `wavelength_m`); absent, monochromatic.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bandpass: Option<crate::null::BandpassConfig>,
}

fn default_supersampling() -> Int<Supersampling> {
    Int::of(4)
}

/// Which coronagraph `snwfc coronagraph` builds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CoronagraphKind {
    /// The apodized pupil Lyot coronagraph of the `[coronagraph]` table (the paper's).
    #[default]
    Aplc,
    /// A vortex coronagraph (`coronagraph::Vortex`) behind the table's pupil and Lyot stop.
    Vortex,
    /// A four-quadrant phase mask (`coronagraph::Fqpm`, Rouan et al. 2000) behind the table's
    /// pupil and Lyot stop (on the entrance grid, as the vortex's).
    Fqpm,
}

impl CoronagraphKind {
    /// Whether this is the default APLC (not written out, so APLC configs keep their bytes).
    pub fn is_aplc(&self) -> bool {
        *self == Self::Aplc
    }

    /// The config's spelling.
    pub fn name(self) -> &'static str {
        match self {
            Self::Aplc => "aplc",
            Self::Vortex => "vortex",
            Self::Fqpm => "fqpm",
        }
    }
}

/// The vortex of `kind = "vortex"` (the `[vortex]` table).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VortexConfig {
    /// Topological charge: 2, 4 or 6.
    pub charge: u32,
    /// Also build the APLC of the `[coronagraph]` table and write its contrast curves beside
    /// the vortex's (`contrast_curve.csv` / `.png`, `summary.json`): the side-by-side
    /// comparison behind the same pupil.
    pub compare_aplc: bool,
}

impl Default for VortexConfig {
    fn default() -> Self {
        Self {
            charge: 2,
            compare_aplc: false,
        }
    }
}

/// The coronagraph (the `[coronagraph]` table of `snwfc coronagraph` and `snwfc scc`); every
/// field defaults to the paper's GPI APLC.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AplcConfig {
    /// Entrance pupil.
    pub pupil: PupilKind,
    /// Focal-plane mask.
    pub focal_mask: FocalMaskConfig,
    /// Apodizer design.
    pub apodizer: ApodizerConfig,
    /// Lyot stop.
    pub lyot_stop: LyotStopConfig,
}

impl Default for AplcConfig {
    /// The GPI H APLC: the GPI pupil, the 5.6 lambda/D occulter at 6 samples per lambda/D, the
    /// eigen-designed apodizer (max peak throughput of the top 8), the 080m12_04 Lyot stop.
    fn default() -> Self {
        Self {
            pupil: PupilKind::Gpi,
            focal_mask: FocalMaskConfig::default(),
            apodizer: ApodizerConfig::default(),
            lyot_stop: LyotStopConfig::default(),
        }
    }
}

/// Which entrance pupil.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PupilKind {
    /// Gemini South (literature.md section 1).
    Gpi,
    /// The GPI pupil with four 0.01 m vanes.
    GpiSymmetric,
    /// A clear disk.
    Circular,
    /// The ELT: 798 hexagonal segments, central hole, six spiders (`pupil::elt`).
    Elt,
    /// The TMT: 492 segments, central obscuration, six spiders (`pupil::tmt`).
    Tmt,
    /// Keck: 36 segments (`pupil::keck`).
    Keck,
    /// The GMT: seven circular 8.4 m segments (`pupil::GmtAperture`).
    Gmt,
}

impl PupilKind {
    /// The config's spelling (`gpi-symmetric`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Gpi => "gpi",
            Self::GpiSymmetric => "gpi-symmetric",
            Self::Circular => "circular",
            Self::Elt => "elt",
            Self::Tmt => "tmt",
            Self::Keck => "keck",
            Self::Gmt => "gmt",
        }
    }

    /// Whether this is one of the segmented pupils (ELT, TMT, Keck, GMT).
    pub fn is_segmented(self) -> bool {
        matches!(self, Self::Elt | Self::Tmt | Self::Keck | Self::Gmt)
    }

    /// The pupil's diameter in metres (the unit D of its geometry).
    pub fn diameter_m(self) -> f64 {
        match self {
            Self::Gpi | Self::GpiSymmetric | Self::Circular => pupil::gpi::PRIMARY_DIAMETER_M,
            Self::Elt => pupil::elt::diameter_m(),
            Self::Tmt => pupil::tmt::diameter_m(),
            Self::Keck => pupil::keck::diameter_m(),
            Self::Gmt => pupil::segmented::gmt::DIAMETER_M,
        }
    }
}

/// The occulting disk.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FocalMaskConfig {
    /// Diameter, lambda/D (GPI H: 5.6).
    pub diameter_lambda_d: f64,
    /// MFT samples per lambda/D on the mask.
    pub samples_per_lambda_d: f64,
}

impl Default for FocalMaskConfig {
    fn default() -> Self {
        Self {
            diameter_lambda_d: 5.6,
            samples_per_lambda_d: 6.0,
        }
    }
}

/// Which apodizer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ApodizerKind {
    /// The eigenfunction of pupil -> mask -> pupil (Soummer, Aime & Falloon 2003).
    Eigen,
    /// A clear apodizer (the classical Lyot coronagraph).
    #[serde(rename = "none")]
    Clear,
}

/// How the eigen design picks its eigenfunction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Criterion {
    /// The largest peak throughput among the top `candidates` eigenfunctions.
    MaxPeakThroughput,
    /// The largest eigenvalue.
    LargestEigenvalue,
}

impl Criterion {
    /// The config's spelling (`max-peak-throughput`).
    pub fn name(self) -> &'static str {
        match self {
            Self::MaxPeakThroughput => "max-peak-throughput",
            Self::LargestEigenvalue => "largest-eigenvalue",
        }
    }
}

/// The apodizer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ApodizerConfig {
    /// `eigen` (designed) or `none` (classical Lyot).
    pub design: ApodizerKind,
    /// `max-peak-throughput` or `largest-eigenvalue`.
    pub criterion: Criterion,
    /// Eigenfunctions examined by `max-peak-throughput`.
    pub candidates: usize,
}

impl Default for ApodizerConfig {
    fn default() -> Self {
        Self {
            design: ApodizerKind::Eigen,
            criterion: Criterion::MaxPeakThroughput,
            candidates: 8,
        }
    }
}

/// Which Lyot stop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum LyotStopKind {
    /// The GPI H stop 080m12_04.
    #[serde(rename = "gpi-080m12_04")]
    Gpi080m12_04,
    /// The entrance pupil itself.
    #[serde(rename = "pupil")]
    Pupil,
    /// An annulus with the GPI vanes: `outer_diameter`, `inner_diameter`, `spider_width`.
    #[serde(rename = "annular")]
    Annular,
    /// A segmented pupil's own geometry with margins (`outer_margin`, `inner_margin`,
    /// `spider_margin`, in D): the outer edge undersized, the obscuration and the spiders
    /// oversized (`pupil::LyotMargins`). Only for the segmented pupils.
    #[serde(rename = "segmented")]
    Segmented,
}

impl LyotStopKind {
    /// The config's spelling (`gpi-080m12_04`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Gpi080m12_04 => "gpi-080m12_04",
            Self::Pupil => "pupil",
            Self::Annular => "annular",
            Self::Segmented => "segmented",
        }
    }
}

/// The Lyot stop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LyotStopConfig {
    /// `gpi-080m12_04` (GPI H), `pupil` (equal to the entrance pupil) or `annular`.
    pub kind: LyotStopKind,
    /// `annular`: outer diameter in D.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub outer_diameter: Option<f64>,
    /// `annular`: inner diameter in D.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub inner_diameter: Option<f64>,
    /// `annular`: spider width in D (angles and offsets of the GPI vanes).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub spider_width: Option<f64>,
    /// `segmented`: inward shift of the outer edge, D (default 0.01).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub outer_margin: Option<f64>,
    /// `segmented`: outward shift of the central obscuration's edge, D (default 0.01).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub inner_margin: Option<f64>,
    /// `segmented`: extra half-width of each spider, D (default 0.005).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub spider_margin: Option<f64>,
}

impl Default for LyotStopConfig {
    fn default() -> Self {
        Self {
            kind: LyotStopKind::Gpi080m12_04,
            outer_diameter: None,
            inner_diameter: None,
            spider_width: None,
            outer_margin: None,
            inner_margin: None,
            spider_margin: None,
        }
    }
}

/// Where the rms of a power-law screen is normalised.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RmsBandChoice {
    /// Below `n_actuators / 2` cycles per aperture (the first author's choice).
    Dm,
    /// The whole screen.
    All,
}

impl RmsBandChoice {
    /// The screen's band for a DM of `n_actuators` across.
    pub fn band(self, n_actuators: usize) -> RmsBand {
        match self {
            Self::Dm => RmsBand::dm_band(n_actuators),
            Self::All => RmsBand::All,
        }
    }
}

/// The floating-point precision of an FFT or a stored solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FloatPrecision {
    /// Double precision (the default).
    #[default]
    F64,
    /// Single precision.
    F32,
}

impl From<FloatPrecision> for Precision {
    fn from(p: FloatPrecision) -> Self {
        match p {
            FloatPrecision::F64 => Precision::F64,
            FloatPrecision::F32 => Precision::F32,
        }
    }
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
    pub rms_band: RmsBandChoice,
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

fn default_band() -> RmsBandChoice {
    RmsBandChoice::Dm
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

impl CoronagraphConfig {
    /// The paper's section 3 coronagraph (`configs/gpi-aplc.toml`): the 253-px grey GPI pupil
    /// in a 1012 x 1012 image (4 px per lambda/D) at 1.65 um, the GPI H APLC
    /// ([`AplcConfig::default`]) and the section's 40 nm / 1% power-law aberrations. Every
    /// experiment and benchmark of section 3 builds its APLC from this one description.
    pub fn gpi_paper() -> Self {
        Self {
            wavelength_m: Real::of(1.65e-6),
            pupil_pixels: 253,
            image_size: 1012,
            supersampling: default_supersampling(),
            lyot_pixels: None,
            precision: FloatPrecision::F64,
            kind: CoronagraphKind::Aplc,
            vortex: None,
            coronagraph: AplcConfig::default(),
            aberrations: AberrationConfig {
                phase_rms_nm: 40.0,
                amplitude_rms: 0.01,
                exponent: -2.0,
                rms_band: RmsBandChoice::Dm,
                n_actuators: 32,
                zernikes_removed: 21,
                seed: 1,
            },
            contrast: ContrastConfig::default(),
            bandpass: None,
        }
    }

    /// `configs/gpi-vortex.toml`: [`CoronagraphConfig::gpi_paper`] with a charge-2 vortex in
    /// place of the APLC's mask and apodizer, and the APLC's curves beside it
    /// (`compare_aplc`).
    pub fn gpi_vortex() -> Self {
        Self {
            kind: CoronagraphKind::Vortex,
            vortex: Some(VortexConfig {
                charge: 2,
                compare_aplc: true,
            }),
            ..Self::gpi_paper()
        }
    }

    /// `configs/tmt-aplc.toml`: [`CoronagraphConfig::gpi_paper`] behind the TMT pupil with its
    /// own Lyot stop (`segmented`, the default margins) and a 4 lambda/D mask: at 5.6 every
    /// one of the top 40 eigenfunctions of the TMT pupil has a negative lobe.
    pub fn tmt_aplc() -> Self {
        let mut c = Self::gpi_paper();
        c.coronagraph.pupil = PupilKind::Tmt;
        c.coronagraph.focal_mask.diameter_lambda_d = 4.0;
        c.coronagraph.lyot_stop = LyotStopConfig {
            kind: LyotStopKind::Segmented,
            outer_margin: Some(0.01),
            inner_margin: Some(0.01),
            spider_margin: Some(0.005),
            ..LyotStopConfig::default()
        };
        c
    }

    /// The phase screen rms in radians at the wavelength.
    pub fn phase_rms_rad(&self) -> f64 {
        optics_core::units::nm_opd_to_phase(self.aberrations.phase_rms_nm, self.wavelength_m.get())
    }
}
