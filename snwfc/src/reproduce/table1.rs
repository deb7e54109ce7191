//! Table 1 of the paper (section 2.1-2.2): both cases x both origins of eq. 5 x both sides x the
//! three figures of merit, at the paper's full size, and the geometry of each case (the exact
//! anti-speckle against Table 1's rounding, the point of interest, the star's own contrast
//! there, eq. 1's and the Bessel initial amplitudes); and Table 1 in broadband (the presets'
//! contrast at the point of interest against bandwidth, [`broadband`]).

use super::markdown::{contrast, fixed, sci, Table};
use super::record;
use super::step;
use crate::null::{self, FigureOfMerit, NullConfig, NullSummary, OriginChoice, Side};

use crate::{Progress, Result};
use serde::{Deserialize, Serialize};

/// One nulling run of the grid: its config and its whole summary.
#[derive(Debug, Clone, Serialize)]
pub struct NullRun {
    /// The configuration that produced it (a Table 1 preset with origin, side and figure of
    /// merit set).
    pub config: NullConfig,
    /// The run's `summary.json`.
    pub summary: NullSummary,
}

/// Every run of the Table 1 grid, in table order.
#[derive(Debug, Clone, Serialize)]
pub struct Table1 {
    /// 24 runs: case, origin, side, figure of merit.
    pub runs: Vec<NullRun>,
}

fn name<T: Serialize>(v: T) -> String {
    serde_json::to_value(v)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// The grid's configurations, in table order.
pub fn configs() -> Vec<NullConfig> {
    let mut out = Vec::new();
    for base in [NullConfig::airy_ring(), NullConfig::dark_ring()] {
        for origin in [OriginChoice::Corner, OriginChoice::Centre] {
            for side in [Side::Plus, Side::Minus] {
                for fom in [
                    FigureOfMerit::Point,
                    FigureOfMerit::Pixel,
                    FigureOfMerit::Disc,
                ] {
                    let mut c = base.clone();
                    c.origin = origin;
                    c.side = side;
                    c.figure_of_merit = fom;
                    out.push(c);
                }
            }
        }
    }
    out
}

/// Runs the grid (24 full-size nulling runs).
pub fn run(progress: &dyn Progress) -> Result<Table1> {
    let mut runs = Vec::new();
    for config in configs() {
        let what = format!(
            "Table 1 {} {} {} {}",
            config.case,
            name(config.origin),
            name(config.side),
            name(config.figure_of_merit)
        );
        let summary = step(progress, &what, || Ok(null::run(&config)?.summary))?;
        runs.push(NullRun { config, summary });
    }
    Ok(Table1 { runs })
}

/// The results table.
pub fn results_table(t: &Table1) -> Table {
    results_table_from_record(&record::of(t))
}

/// [`results_table`] from a saved reproduction.
pub fn results_table_from_record(t: &record::Table1) -> Table {
    let mut tab = Table::new(
        "table1",
        "case | origin | side | FoM | phase (rad) | amplitude (rad) | f | \
         initial | single pass | final point | final pixel | final disc | \
         passes",
        4,
    );
    for r in &t.runs {
        let s = &r.summary;
        let fom = s.figure_of_merit;
        tab.push(vec![
            s.case.clone(),
            name(s.origin),
            name(s.side),
            name(fom),
            fixed(s.anti_speckle.phase_rad, 3),
            fixed(s.anti_speckle.amplitude_rad, 3),
            fixed(s.fudge_factor, 3),
            contrast(s.initial_contrast.get(fom)),
            contrast(s.single_pass.contrast.get(fom)),
            contrast(s.final_contrast.point),
            contrast(s.final_contrast.pixel),
            contrast(s.final_contrast.disc),
            s.passes.len().to_string(),
        ]);
    }
    tab
}

/// The geometry table: one row per case and side (from the corner-origin pixel runs; the
/// geometry and the initial amplitudes do not depend on the origin or the figure of merit).
pub fn geometry_table(t: &Table1) -> Table {
    geometry_table_from_record(&record::of(t))
}

/// [`geometry_table`] from a saved reproduction.
pub fn geometry_table_from_record(t: &record::Table1) -> Table {
    let mut tab = Table::new(
        "table1-geometry",
        "case | side | anti-speckle, ours | Table 1 | \
         point of interest (lambda/D) | from the spot | star's own contrast | \
         eq. 1 amplitude | Bessel amplitude",
        2,
    );
    for r in t.runs.iter().filter(|r| {
        r.config.origin == OriginChoice::Corner && r.config.figure_of_merit == FigureOfMerit::Pixel
    }) {
        let s = &r.summary;
        let a = &s.anti_speckle;
        let g = &s.point_geometry;
        let [x, y] = s.point_of_interest_lambda_d;
        tab.push(vec![
            s.case.clone(),
            name(s.side),
            format!("{} cpa, {} deg", fixed(a.cpa, 4), fixed(a.angle_deg, 2)),
            match (a.paper_cpa, a.paper_angle_deg) {
                (Some(c), Some(d)) => format!("{} cpa, {} deg", fixed(c, 1), fixed(d, 1)),
                _ => "-".into(),
            },
            format!(
                "({}, {}), r = {}",
                fixed(x, 3),
                fixed(y, 3),
                fixed(g.r_star_lambda_d, 2)
            ),
            fixed(g.r_spot_lambda_d, 3),
            sci(g.star_contrast, 2),
            format!("{} rad", fixed(s.initial_amplitude_eq1_rad, 3)),
            format!("{} rad", fixed(s.initial_amplitude_bessel_rad, 3)),
        ]);
    }
    tab
}

/// The bandwidths (fractional, `dlambda / lambda`) of Table 1 in broadband.
pub const BANDWIDTHS: [f64; 5] = [0.0, 0.02, 0.05, 0.10, 0.20];

/// Samples of each non-zero band (midpoints of equal sub-bands, uniform weights): the
/// midpoint rule's error on the contrast is ~ (1 / samples)^2 of the band's own effect.
pub const BAND_SAMPLES: usize = 11;

/// How the anti-speckle of a broadband row was chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Solution {
    /// The monochromatic Table 1 solution (amplitude and phase at the centre wavelength).
    Monochromatic,
    /// The scans of section 2.1 re-run on the broadband contrast.
    InBand,
}

/// One row of Table 1 in broadband.
#[derive(Debug, Clone, Serialize)]
pub struct BroadbandRow {
    /// Case name.
    pub case: String,
    /// The side of the point of interest.
    pub side: Side,
    /// How the anti-speckle was chosen.
    pub solution: Solution,
    /// Fractional bandwidth.
    pub bandwidth: f64,
    /// Wavelength samples.
    pub samples: usize,
    /// Anti-speckle phase, radians.
    pub phase_rad: f64,
    /// Anti-speckle amplitude, radians at the centre wavelength.
    pub amplitude_rad: f64,
    /// The broadband contrasts at the point of interest.
    pub contrast: null::Contrasts,
}

/// Table 1 in broadband: the two cases as their presets run them (`configs/airy-ring.toml`,
/// `configs/dark-ring.toml`: corner origin, pixel figure of merit, plus and minus side).
#[derive(Debug, Clone, Serialize)]
pub struct BroadbandTable1 {
    /// Rows: case, solution, bandwidth.
    pub rows: Vec<BroadbandRow>,
}

/// The runs of `t` that Table 1 in broadband starts from: the presets' configurations.
fn preset_runs(t: &Table1) -> Vec<&NullRun> {
    [NullConfig::airy_ring(), NullConfig::dark_ring()]
        .into_iter()
        .filter_map(|p| t.runs.iter().find(|r| r.config == p))
        .collect()
}

/// The number of steps of [`broadband`] (one per case; none in the fast subset: even one cell
/// costs 11 engines, ~6 s quiet, too much for CI's budget).
pub fn broadband_steps(fast: bool) -> usize {
    if fast {
        0
    } else {
        2
    }
}

/// Table 1 in broadband ([`BroadbandTable1`]): each preset's monochromatic solution evaluated
/// in 0, 2, 5, 10 and 20% bands, and the scans re-run in each band
/// ([`null::BroadbandEngine`]). `fast`: no rows ([`broadband_steps`]).
pub fn broadband(t: &Table1, fast: bool, progress: &dyn Progress) -> Result<BroadbandTable1> {
    let mut rows = Vec::new();
    let runs = preset_runs(t);
    for run in runs.iter().take(broadband_steps(fast)) {
        let what = format!("Table 1 in broadband, {}", run.config.case);
        step(progress, &what, || {
            let config = &run.config;
            let setup = null::NullSetup::new(config)?;
            let a_max = setup.a0 * config.scan.fudge_max;
            let mono = (
                run.summary.anti_speckle.amplitude_rad,
                run.summary.anti_speckle.phase_rad,
            );
            for &bw in &BANDWIDTHS {
                let samples = if bw == 0.0 { 1 } else { BAND_SAMPLES };
                let band = optics_core::Bandpass::uniform(config.wavelength_m.get(), bw, samples)?;
                let engine = null::BroadbandEngine::new(&setup, band, a_max)?;
                let row = |solution, (a, phi): (f64, f64)| BroadbandRow {
                    case: config.case.clone(),
                    side: config.side,
                    solution,
                    bandwidth: bw,
                    samples,
                    phase_rad: phi,
                    amplitude_rad: a,
                    contrast: engine.contrasts(a, phi),
                };
                rows.push(row(Solution::Monochromatic, mono));
                if bw > 0.0 {
                    let contrasts = |a: f64, phi: f64| engine.contrasts(a, phi);
                    let (passes, _) =
                        null::alternate_scans(&contrasts, setup.a0, config, &crate::NoProgress)?;
                    let fom = config.figure_of_merit;
                    let best = passes
                        .iter()
                        .min_by(|a, b| a.contrast.get(fom).total_cmp(&b.contrast.get(fom)))
                        .expect("at least one pass");
                    rows.push(row(
                        Solution::InBand,
                        (best.fudge_factor * setup.a0, best.phase_rad),
                    ));
                }
            }
            Ok(())
        })?;
    }
    rows.sort_by(|a, b| {
        (a.case.as_str(), a.solution as u8)
            .cmp(&(b.case.as_str(), b.solution as u8))
            .then(a.bandwidth.total_cmp(&b.bandwidth))
    });
    Ok(BroadbandTable1 { rows })
}

/// The table of Table 1 in broadband (pixel contrast = the presets' figure of merit).
pub fn broadband_table(t: &BroadbandTable1) -> Table {
    broadband_table_from_record(&record::of(t))
}

/// [`broadband_table`] from a saved reproduction.
pub fn broadband_table_from_record(t: &record::BroadbandTable1) -> Table {
    let mut tab = Table::new(
        "table1-broadband",
        "case | side | anti-speckle | bandwidth | samples | phase (rad) | amplitude (rad) | \
         pixel | point | disc",
        4,
    );
    for r in &t.rows {
        tab.push(vec![
            r.case.clone(),
            name(r.side),
            name(r.solution),
            format!("{:.0}%", 100.0 * r.bandwidth),
            r.samples.to_string(),
            fixed(r.phase_rad, 3),
            fixed(r.amplitude_rad, 3),
            contrast(r.contrast.pixel),
            contrast(r.contrast.point),
            contrast(r.contrast.disc),
        ]);
    }
    tab
}
