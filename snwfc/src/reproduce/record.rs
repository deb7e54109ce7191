//! `reproduction.json` read back: the fields of every run that the README's tables print, and
//! nothing else, so that the tables render from a saved reproduction exactly as from a fresh
//! one. [`Reproduction::tables`](super::Reproduction::tables) renders through this record too
//! (the run serialised, then read back as a [`Record`]), so `snwfc reproduce` and the README
//! test (`tests/tests/readme_pins.rs`, which reads the committed full run) share one rendering
//! path. The records mirror the JSON the summaries write (field names and nesting); fields the
//! tables do not print are skipped when read.

use super::aplc::AplcTable;
use super::coronagraph::CoronagraphComparison;
use super::markdown::Table;
use super::table1::Solution;
use super::{budget, lab, scc, scc_broadband, scc_segmented, table1, Section};
use crate::null::{FigureOfMerit, OriginChoice, Side};
use crate::super_nyquist::budget::{mean_sd, PAPER_CONTRAST};
use serde::{de::DeserializeOwned, Deserialize, Serialize};

/// A whole reproduction as the tables read it ([`super::Reproduction`]'s JSON).
#[derive(Debug, Clone, Deserialize)]
pub struct Record {
    /// Whether this is the fast (CI) subset.
    pub fast: bool,
    /// The sections run (empty: all).
    pub only: Vec<Section>,
    /// Table 1.
    pub table1: Option<Table1>,
    /// Table 1 in broadband.
    pub table1_broadband: Option<BroadbandTable1>,
    /// The lab bench.
    pub lab: Option<Lab>,
    /// The GPI APLC (read whole).
    pub aplc: Option<AplcTable>,
    /// The vortex beside the APLC (read whole).
    pub coronagraph: Option<CoronagraphComparison>,
    /// The SCC.
    pub scc: Option<Scc>,
    /// The SCC's error budget.
    pub budget: Option<Budget>,
    /// Section 3 in broadband light.
    pub scc_broadband: Option<SccBroadband>,
    /// Section 3 with the TMT pupil.
    pub scc_segmented: Option<SccSegmented>,
}

/// `value` (a section of a run, or a whole [`super::Reproduction`]) read back as its record:
/// the same rendering path as a saved `reproduction.json`. The records mirror what the run
/// types serialise, so a failure is a record out of step with a summary (a renamed field),
/// which the README test catches.
pub fn of<T: Serialize, R: DeserializeOwned>(value: &T) -> R {
    serde_json::to_value(value)
        .and_then(serde_json::from_value)
        .unwrap_or_else(|e| panic!("a reproduce record is out of step with its run: {e}"))
}

impl Record {
    /// A saved `reproduction.json`, every float read back bit for bit ([`super::json`]).
    pub fn from_json(text: &str) -> Result<Self, String> {
        let value = super::json::parse(text)?;
        serde_json::from_value(value).map_err(|e| format!("reproduction.json: {e}"))
    }

    fn wants(&self, section: Section) -> bool {
        self.only.is_empty() || self.only.contains(&section)
    }

    /// The README's tables of the sections run, in README order (the broadband Table 1 and
    /// the models' and variants' tables are empty in the fast subset and then left out).
    pub fn tables(&self) -> Vec<Table> {
        let mut t = Vec::new();
        if let Some(t1) = self.table1.as_ref().filter(|_| self.wants(Section::Table1)) {
            t.push(table1::geometry_table_from_record(t1));
            t.push(table1::results_table_from_record(t1));
        }
        let nonempty = |table: Table| (!table.rows.is_empty()).then_some(table);
        if let Some(b) = &self.table1_broadband {
            t.extend(nonempty(table1::broadband_table_from_record(b)));
        }
        t.extend(self.lab.as_ref().map(lab::table_from_record));
        t.extend(self.aplc.as_ref().map(super::aplc::table));
        t.extend(self.coronagraph.as_ref().map(super::coronagraph::table));
        if let Some(s) = &self.scc {
            t.push(scc::seeds_table_from_record(s));
            t.extend(nonempty(scc::models_table_from_record(s)));
            t.push(scc::cost_table_from_record(s));
            t.push(scc::geometry_table_from_record(s));
            t.extend(nonempty(scc::variants_table_from_record(s)));
        }
        t.extend(self.budget.as_ref().map(budget::table_from_record));
        t.extend(self.scc_broadband.as_ref().map(scc_broadband::table_from_record));
        t.extend(self.scc_segmented.as_ref().map(scc_segmented::table_from_record));
        t
    }
}

/// The three contrasts of a nulling run ([`crate::null::Contrasts`]).
#[derive(Debug, Clone, Copy, Deserialize)]
pub struct Contrasts {
    /// At the point of interest.
    pub point: f64,
    /// In its pixel.
    pub pixel: f64,
    /// Mean over the disc.
    pub disc: f64,
}

impl Contrasts {
    /// The value of one figure of merit.
    pub fn get(&self, fom: FigureOfMerit) -> f64 {
        match fom {
            FigureOfMerit::Point => self.point,
            FigureOfMerit::Pixel => self.pixel,
            FigureOfMerit::Disc => self.disc,
        }
    }
}

/// Table 1's runs ([`table1::Table1`]).
#[derive(Debug, Clone, Deserialize)]
pub struct Table1 {
    /// 24 runs, in table order.
    pub runs: Vec<NullRun>,
}

/// One nulling run ([`table1::NullRun`]).
#[derive(Debug, Clone, Deserialize)]
pub struct NullRun {
    /// What the geometry table selects on.
    pub config: NullConfig,
    /// The summary's printed fields.
    pub summary: NullSummary,
}

/// The fields of a [`crate::null::NullConfig`] the tables read.
#[derive(Debug, Clone, Deserialize)]
pub struct NullConfig {
    /// Origin of eq. 5.
    pub origin: OriginChoice,
    /// Figure of merit of the scans.
    pub figure_of_merit: FigureOfMerit,
}

/// The fields of a [`crate::null::NullSummary`] the tables print.
#[derive(Debug, Clone, Deserialize)]
pub struct NullSummary {
    /// The case's name.
    pub case: String,
    /// The origin of eq. 5.
    pub origin: OriginChoice,
    /// The side of the point of interest.
    pub side: Side,
    /// The figure of merit of the scans.
    pub figure_of_merit: FigureOfMerit,
    /// The anti-speckle found.
    pub anti_speckle: NullAntiSpeckle,
    /// The amplitude's fudge factor f.
    pub fudge_factor: f64,
    /// The contrasts before the anti-speckle.
    pub initial_contrast: Contrasts,
    /// The first phase + fudge pass.
    pub single_pass: Pass,
    /// The final contrasts.
    pub final_contrast: Contrasts,
    /// Only their number is printed.
    pub passes: Vec<serde::de::IgnoredAny>,
    /// Where the point of interest sits on the star's Airy pattern.
    pub point_geometry: PointGeometry,
    /// The point of interest, lambda/D.
    pub point_of_interest_lambda_d: [f64; 2],
    /// Eq. 1's initial amplitude, rad.
    pub initial_amplitude_eq1_rad: f64,
    /// The Bessel initial amplitude, rad.
    pub initial_amplitude_bessel_rad: f64,
}

/// The fields of a [`crate::null::AntiSpeckle`] the tables print.
#[derive(Debug, Clone, Deserialize)]
pub struct NullAntiSpeckle {
    /// Cycles per aperture.
    pub cpa: f64,
    /// Angle, degrees.
    pub angle_deg: f64,
    /// Phase, rad.
    pub phase_rad: f64,
    /// Amplitude, rad.
    pub amplitude_rad: f64,
    /// Table 1's cycles per aperture.
    pub paper_cpa: Option<f64>,
    /// Table 1's angle, degrees.
    pub paper_angle_deg: Option<f64>,
}

/// A scan pass's contrasts.
#[derive(Debug, Clone, Deserialize)]
pub struct Pass {
    /// Its contrasts.
    pub contrast: Contrasts,
}

/// The fields of a [`crate::null::PointGeometry`] the tables print.
#[derive(Debug, Clone, Deserialize)]
pub struct PointGeometry {
    /// Distance to the star, lambda/D.
    pub r_star_lambda_d: f64,
    /// Distance to the spot's copy, lambda/D.
    pub r_spot_lambda_d: f64,
    /// The star's own contrast there.
    pub star_contrast: f64,
}

/// Table 1 in broadband ([`table1::BroadbandTable1`]).
#[derive(Debug, Clone, Deserialize)]
pub struct BroadbandTable1 {
    /// Its rows.
    pub rows: Vec<BroadbandRow>,
}

/// One row of Table 1 in broadband ([`table1::BroadbandRow`]).
#[derive(Debug, Clone, Deserialize)]
pub struct BroadbandRow {
    /// The case's name.
    pub case: String,
    /// The side of the point of interest.
    pub side: Side,
    /// How the anti-speckle was chosen.
    pub solution: Solution,
    /// Fractional bandwidth.
    pub bandwidth: f64,
    /// Wavelength samples.
    pub samples: usize,
    /// Phase, rad.
    pub phase_rad: f64,
    /// Amplitude, rad.
    pub amplitude_rad: f64,
    /// The contrasts.
    pub contrast: Contrasts,
}

/// The two lab runs ([`lab::LabTable`]).
#[derive(Debug, Clone, Deserialize)]
pub struct Lab {
    /// Corner origin.
    pub corner: LabRun,
    /// Centre origin.
    pub centre: LabRun,
}

/// One lab run: its summary's printed fields.
#[derive(Debug, Clone, Deserialize)]
pub struct LabRun {
    /// The summary.
    pub summary: LabSummary,
}

/// The fields of a [`crate::lab::LabSummary`] the lab table prints.
#[derive(Debug, Clone, Deserialize)]
pub struct LabSummary {
    /// The closed loop.
    #[serde(rename = "loop")]
    pub control: LabLoop,
    /// The noise floor per pixel, contrast.
    pub noise_floor_contrast: f64,
    /// Phase iterations.
    pub phase_iterations: usize,
    /// Amplitude iterations.
    pub fudge_iterations: usize,
    /// Whether the noise floor was reached.
    pub reached_noise_floor: bool,
    /// The anti-speckle found.
    pub anti_speckle: LabAntiSpeckle,
    /// The final contrasts.
    pub final_contrast: LabContrast,
    /// The final contrasts without noise.
    pub final_contrast_noiseless: LabContrast,
}

/// The fields of a [`crate::lab::LoopSummary`] the lab table prints.
#[derive(Debug, Clone, Deserialize)]
pub struct LabLoop {
    /// Iterations.
    pub iterations: usize,
    /// Residual slope rms per iteration, rad/D.
    pub residual_slope_rms: Vec<f64>,
    /// Requested amplitude per wave, nm.
    pub requested_amplitude_nm: PerWave,
    /// Achieved amplitude per wave, nm.
    pub achieved_amplitude_nm: PerWave,
}

/// One value per wave of the lab's DM command.
#[derive(Debug, Clone, Copy, Deserialize)]
pub struct PerWave {
    /// The spot's.
    pub spot: f64,
    /// The speckle's.
    pub speckle: f64,
    /// The anti-speckle found.
    pub anti_speckle: f64,
}

/// The lab's contrasts.
#[derive(Debug, Clone, Copy, Deserialize)]
pub struct LabContrast {
    /// At the point of interest.
    pub point: f64,
    /// In its pixel.
    pub pixel: f64,
    /// Mean over the disc.
    pub disc: f64,
}

/// The fields of the lab's anti-speckle the table prints.
#[derive(Debug, Clone, Deserialize)]
pub struct LabAntiSpeckle {
    /// Amplitude, nm of wavefront.
    pub amplitude_nm: f64,
    /// Amplitude, nm of surface.
    pub amplitude_surface_nm: f64,
    /// Amplitude, rad.
    pub amplitude_rad: f64,
    /// Phase, rad.
    pub phase_rad: f64,
}

/// The SCC runs ([`scc::SccTable`]).
#[derive(Debug, Clone, Deserialize)]
pub struct Scc {
    /// Per seed: the default (Tikhonov) run.
    pub seeds: Vec<SccCase>,
    /// Per seed: the truncated-pinv run.
    pub truncated: Vec<SccCase>,
    /// The variants of seed 1.
    pub variants: Vec<SccCase>,
    /// Per calibration model: its runs over the seeds.
    pub models: Vec<Vec<SccCase>>,
    /// Whether this is the fast subset.
    pub fast: bool,
}

/// One SCC run ([`scc::SccCase`]).
#[derive(Debug, Clone, Deserialize)]
pub struct SccCase {
    /// What the run is.
    pub name: String,
    /// The configuration's printed fields.
    pub config: SccConfig,
    /// The summary's printed fields.
    pub summary: SccSummary,
}

/// The fields of an [`crate::super_nyquist::SccConfig`] the tables print.
#[derive(Debug, Clone, Deserialize)]
pub struct SccConfig {
    /// The aberrations.
    pub aberrations: SccAberrations,
    /// The closed loop.
    pub control: SccControl,
}

/// The aberrations' seed.
#[derive(Debug, Clone, Deserialize)]
pub struct SccAberrations {
    /// The seed.
    pub seed: u64,
}

/// The calibration's static fraction.
#[derive(Debug, Clone, Deserialize)]
pub struct SccControl {
    /// The static part of the aberrations the calibration model `static` uses.
    pub static_fraction: f64,
}

/// The fields of an [`crate::super_nyquist::SccSummary`] the tables print.
#[derive(Debug, Clone, Deserialize)]
pub struct SccSummary {
    /// Raw contrast, plate in.
    pub raw_contrast: f64,
    /// Raw contrast of the same region without the plate.
    pub raw_contrast_without_plate: f64,
    /// Corrected contrast.
    pub corrected_contrast: f64,
    /// Gain, plate in.
    pub gain: f64,
    /// Gain without the plate (the paper's).
    pub gain_without_plate: f64,
    /// Corrected contrast over the paper's 1.6e-7.
    pub corrected_over_paper: f64,
    /// The normalisation.
    pub normalisation: Normalisation,
    /// The cost of the control.
    pub cost: Cost,
    /// Iterations.
    pub iterations: Vec<Iteration>,
    /// DM modes.
    pub modes: usize,
    /// Modes kept by the regularisation.
    pub modes_kept: usize,
    /// The dark hole.
    pub dark_hole: DarkHole,
    /// Plate cpa.
    pub plate_cpa: f64,
    /// The reference hole.
    pub reference_hole: ReferenceHole,
    /// The side lobe.
    pub sideband: Sideband,
}

/// The normalisation's ratio.
#[derive(Debug, Clone, Deserialize)]
pub struct Normalisation {
    /// The initial over the unaberrated peak.
    pub initial_over_unaberrated: f64,
}

/// The fields of a [`crate::super_nyquist::ControlCost`] the cost table prints.
#[derive(Debug, Clone, Deserialize)]
pub struct Cost {
    /// Sub-Nyquist contrast before.
    pub sub_nyquist_before: f64,
    /// Sub-Nyquist contrast after.
    pub sub_nyquist_after: f64,
    /// DM stroke rms, nm of surface.
    pub dm_stroke_rms_nm_surface: f64,
    /// DM stroke peak, nm of surface.
    pub dm_stroke_peak_nm_surface: f64,
    /// Phase rms in the DM band after the Zernikes, nm.
    pub aberration_band_rms_nm: f64,
}

/// One iteration's contrast.
#[derive(Debug, Clone, Deserialize)]
pub struct Iteration {
    /// The dark hole's mean contrast after it.
    pub contrast: f64,
}

/// The fields of the dark hole the geometry table prints.
#[derive(Debug, Clone, Deserialize)]
pub struct DarkHole {
    /// Control pixels.
    pub pixels: usize,
    /// Scored pixels.
    pub scored_pixels: usize,
    /// Control region in x, lambda/D.
    pub x_range_lambda_d: (f64, f64),
    /// Control region in y, lambda/D.
    pub y_range_lambda_d: (f64, f64),
}

/// The reference hole's geometry.
#[derive(Debug, Clone, Deserialize)]
pub struct ReferenceHole {
    /// Separation, D.
    pub separation_d: f64,
    /// Diameter, D.
    pub diameter_d: f64,
}

/// The side lobe's geometry.
#[derive(Debug, Clone, Deserialize)]
pub struct Sideband {
    /// Side lobe radius, D.
    pub lobe_radius_d: f64,
    /// Side lobe reach, D.
    pub reach_d: f64,
    /// Sampled limit, D.
    pub limit_d: f64,
}

/// The error budget ([`budget::Budget`]).
#[derive(Debug, Clone, Deserialize)]
pub struct Budget {
    /// Each term, the default's first.
    pub terms: Vec<Term>,
    /// Whether this is the fast subset.
    pub fast: bool,
}

/// One term of the budget ([`crate::super_nyquist::budget::TermResult`]).
#[derive(Debug, Clone, Deserialize)]
pub struct Term {
    /// The term's name.
    pub name: String,
    /// The seeds.
    pub seeds: Vec<u64>,
    /// Each seed's summary.
    pub summaries: Vec<SccSummary>,
}

impl Term {
    /// The corrected contrast of each seed: its last iteration's
    /// ([`TermResult::contrasts`](crate::super_nyquist::budget::TermResult::contrasts)).
    pub fn contrasts(&self) -> Vec<f64> {
        self.summaries
            .iter()
            .map(|s| {
                s.iterations
                    .last()
                    .map_or(s.corrected_contrast, |i| i.contrast)
            })
            .collect()
    }

    /// Mean and sample standard deviation of [`Self::contrasts`].
    pub fn mean_sd(&self) -> (f64, f64) {
        mean_sd(&self.contrasts())
    }

    /// The share of the gap between `default`'s mean (over this term's seeds) and the paper's
    /// contrast that this term closes
    /// ([`TermResult::share_of_gap`](crate::super_nyquist::budget::TermResult::share_of_gap)).
    pub fn share_of_gap(&self, default: &Term) -> f64 {
        let d: Vec<f64> = default
            .seeds
            .iter()
            .zip(default.contrasts())
            .filter(|(s, _)| self.seeds.contains(s))
            .map(|(_, c)| c)
            .collect();
        let d = mean_sd(&d).0;
        (d - self.mean_sd().0) / (d - PAPER_CONTRAST)
    }
}

/// Section 3 in broadband ([`scc_broadband::SccBroadband`]).
#[derive(Debug, Clone, Deserialize)]
pub struct SccBroadband {
    /// `(width, seed, summary)`.
    pub runs: Vec<(f64, u64, BroadbandSummary)>,
}

/// The fields of a [`crate::super_nyquist::broadband::BroadbandSccSummary`] the tables print.
#[derive(Debug, Clone, Deserialize)]
pub struct BroadbandSummary {
    /// The wavelengths, m.
    pub wavelengths_m: Vec<f64>,
    /// Raw contrast, plate in.
    pub raw_contrast: f64,
    /// Corrected contrast per iteration, monochromatic calibration.
    pub corrected_monochromatic_calibration: Vec<f64>,
    /// Corrected contrast per iteration, broadband calibration.
    pub corrected_broadband_calibration: Vec<f64>,
    /// The spot's.
    pub spot: SpotSmear,
    /// The fringes' blur.
    pub fringe: FringeBlur,
}

/// The spot's smear.
#[derive(Debug, Clone, Deserialize)]
pub struct SpotSmear {
    /// Measured smear, lambda/D.
    pub smear_lambda_d: f64,
    /// Expected smear, lambda/D.
    pub expected_smear_lambda_d: f64,
}

/// The fringes' blur.
#[derive(Debug, Clone, Deserialize)]
pub struct FringeBlur {
    /// Fringe visibility.
    pub visibility: f64,
    /// Side-lobe energy.
    pub sidelobe_energy: f64,
}

/// Section 3 with the TMT pupil ([`scc_segmented::SccSegmented`]).
#[derive(Debug, Clone, Deserialize)]
pub struct SccSegmented {
    /// The runs, pistons outer, widths inner.
    pub runs: Vec<SegmentedRun>,
}

/// One run of the segmented table ([`scc_segmented::SegmentedRun`]).
#[derive(Debug, Clone, Deserialize)]
pub struct SegmentedRun {
    /// Segment piston rms, m of surface.
    pub piston_rms_m: f64,
    /// Fractional bandwidth.
    pub width: f64,
    /// The summary's printed fields.
    pub summary: BroadbandSummary,
}
