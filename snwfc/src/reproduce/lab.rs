//! The laboratory bench of section 2.3 in simulation: the default bench (corner origin of
//! eq. 5, seed 1) and the same bench with the centre origin, against the paper's values.

use super::markdown::{fixed, sci, Table};
use super::record;
use super::step;
use crate::lab::{self, LabConfig, LabSummary};
use crate::null::OriginChoice;
use crate::{Progress, Result};
use record::LabSummary as Printed;
use serde::Serialize;

/// One lab run: its config and its whole summary.
#[derive(Debug, Clone, Serialize)]
pub struct LabRun {
    /// The configuration ([`LabConfig::paper`], origin set).
    pub config: LabConfig,
    /// The run's `summary.json`.
    pub summary: LabSummary,
}

/// The two lab runs.
#[derive(Debug, Clone, Serialize)]
pub struct LabTable {
    /// Corner origin (the default and the paper's footnote).
    pub corner: LabRun,
    /// Centre origin.
    pub centre: LabRun,
}

/// Runs both benches.
pub fn run(progress: &dyn Progress) -> Result<LabTable> {
    let one = |origin: OriginChoice, label: &str| -> Result<LabRun> {
        step(progress, &format!("lab, {label} origin"), || {
            let mut config = LabConfig::paper();
            config.origin = origin;
            let summary = lab::run(&config)?.summary;
            Ok(LabRun { config, summary })
        })
    };
    Ok(LabTable {
        corner: one(OriginChoice::Corner, "corner")?,
        centre: one(OriginChoice::Centre, "centre")?,
    })
}

/// A contrast of a lab summary.
type Contrast = fn(&Printed) -> f64;

/// How a row of the lab table prints a summary's value.
#[derive(Clone, Copy)]
enum Cell {
    /// As the function writes it.
    Text(fn(&Printed) -> String),
    /// A contrast, with two significant digits.
    Contrast(Contrast),
}

impl Cell {
    fn print(self, s: &Printed) -> String {
        match self {
            Cell::Text(f) => f(s),
            Cell::Contrast(f) => sci(f(s), 1),
        }
    }
}

/// A row of the lab table: the quantity, how to print it from a summary, the paper's value.
type Row = (&'static str, Cell, &'static str);

/// The lab table: one row per quantity, columns corner, centre, paper.
pub fn table(t: &LabTable) -> Table {
    table_from_record(&record::of(t))
}

/// [`table`] from a saved reproduction.
pub fn table_from_record(t: &record::Lab) -> Table {
    let mut tab = Table::new(
        "lab",
        "quantity | corner origin (seed 1) | centre origin (seed 1) | paper",
        1,
    );
    use Cell::Text;
    let rows: [Row; 7] = [
        (
            "loop residual, three waves",
            Text(|s| {
                let r = &s.control.residual_slope_rms;
                let (a, b) = (r[0], r[r.len() - 1]);
                format!(
                    "{} -> {} rad/D ({}x) in {} iterations",
                    fixed(a, 2),
                    fixed(b, 3),
                    fixed(a / b, 0),
                    s.control.iterations
                )
            }),
            "-",
        ),
        (
            "achieved spot / speckle / anti-speckle amplitude (requested)",
            Text(|s| {
                let (a, r) = (
                    &s.control.achieved_amplitude_nm,
                    &s.control.requested_amplitude_nm,
                );
                format!(
                    "{} / {} / {} nm ({} / {} / {})",
                    fixed(a.spot, 2),
                    fixed(a.speckle, 2),
                    fixed(a.anti_speckle, 1),
                    fixed(r.spot, 2),
                    fixed(r.speckle, 2),
                    fixed(r.anti_speckle, 1)
                )
            }),
            "-",
        ),
        (
            "noise floor per pixel, contrast",
            Cell::Contrast(|s| s.noise_floor_contrast),
            "reached after two phase iterations",
        ),
        (
            "phase / amplitude iterations",
            Text(|s| format!("{} / {}", s.phase_iterations, s.fudge_iterations)),
            "2 / -",
        ),
        (
            "reached the noise floor",
            Text(|s| if s.reached_noise_floor { "yes" } else { "no" }.into()),
            "yes",
        ),
        (
            "anti-speckle amplitude",
            Text(|s| {
                let a = &s.anti_speckle;
                format!(
                    "{} nm of wavefront ({} rad; {} nm of surface)",
                    fixed(a.amplitude_nm, 1),
                    fixed(a.amplitude_rad, 3),
                    fixed(a.amplitude_surface_nm, 1)
                )
            }),
            "88 nm",
        ),
        (
            "anti-speckle phase (rad)",
            Text(|s| fixed(s.anti_speckle.phase_rad, 3)),
            "-0.12",
        ),
    ];
    // The final contrasts, exact and noisy.
    let finals: [(&str, Contrast, &str); 3] = [
        (
            "exact point (noiseless)",
            |s| s.final_contrast_noiseless.point,
            "-",
        ),
        ("noisy pixel", |s| s.final_contrast.pixel, "5.6e-4"),
        ("noisy disc mean", |s| s.final_contrast.disc, "-"),
    ];
    let finals =
        finals.map(|(q, f, paper)| (format!("final contrast, {q}"), Cell::Contrast(f), paper));
    let rows = rows.map(|(q, cell, paper)| (q.to_string(), cell, paper));
    for (quantity, cell, paper) in rows.into_iter().chain(finals) {
        tab.push(vec![
            quantity,
            cell.print(&t.corner.summary),
            cell.print(&t.centre.summary),
            paper.into(),
        ]);
    }
    tab
}
