//! Table 1 of the paper (section 2.1-2.2): both cases x both origins of eq. 5 x both sides x the
//! three figures of merit, at the paper's full size, and the geometry of each case (the exact
//! anti-speckle against Table 1's rounding, the point of interest, the star's own contrast
//! there, eq. 1's and the Bessel initial amplitudes).

use super::markdown::{contrast, fixed, sci, Table};
use super::step;
use crate::null::{self, FigureOfMerit, NullConfig, NullSummary, OriginChoice, Side};
use crate::{Progress, Result};
use serde::Serialize;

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
