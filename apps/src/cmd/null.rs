//! `snwfc null`: the deterministic three-sine-wave speckle nulling of the paper's section
//! 2.1-2.2 (Table 1). Writes `summary.json`, `before.fits` / `after.fits` (contrast images,
//! with `.npy` twins), `before.png` / `after.png` (log scale, colour bar, like Fig. 2),
//! `phase_scan.csv` and `phase_scan.png` (Fig. 5a) into the output folder.

use crate::experiment::{Experiment, Report, RunContext};
use crate::output::{Artefact, Curve, FocalView, Header, HeaderCard, LinePlot, Quantity, Scale};
use anyhow::Result;
use optics_core::Grid;
use snwfc::null::{Contrasts, FigureOfMerit, NullConfig, NullSummary};
use snwfc::Progress;

/// The nulling experiment.
pub struct Null;

impl Experiment for Null {
    type Config = NullConfig;
    const NAME: &'static str = "null";
    const BOUNDS: &'static [&'static [snwfc::bounds::Bound]] =
        &[snwfc::null::BOUNDS, snwfc::null::BANDPASS_BOUNDS];
    const REDUCE: &'static str = "image_size, beam_ratio";

    fn run(config: NullConfig, _: RunContext, progress: &dyn Progress) -> Result<Report> {
        let result = snwfc::null::run_with_progress(&config, progress)?;
        let s = &result.summary;
        let header = header(s, config.wavelength_m.get())?;
        let view = FocalView::around_point(
            s.point_of_interest_lambda_d,
            s.beam_ratio,
            Scale::Log { lo: 1e-8, hi: 1.0 },
        );
        let views = [
            view.image(
                "before.png",
                &result.before,
                format!("{}: spot + speckle", s.case),
            )?,
            view.image(
                "after.png",
                &result.after,
                format!("{}: spot + speckle + anti-speckle", s.case),
            )?,
        ];
        let mut artefacts = vec![
            Artefact::fits("before", result.before, header.clone()),
            Artefact::fits("after", result.after, header),
        ];
        artefacts.extend(views);
        let rows = result
            .phase_curve
            .iter()
            .map(|(p, c)| vec![*p, c.point, c.pixel, c.disc])
            .collect();
        artefacts.push(Artefact::csv(
            "phase_scan.csv",
            &["phase_rad", "point", "pixel", "disc"],
            rows,
        ));
        let curve = |label: &str, f: fn(&Contrasts) -> f64| Curve {
            label: label.into(),
            points: result.phase_curve.iter().map(|(p, c)| (*p, f(c))).collect(),
        };
        artefacts.push(Artefact::lines(
            "phase_scan.png",
            vec![
                curve("exact point", |c| c.point),
                curve("nearest pixel", |c| c.pixel),
                curve("disc r = 0.5 lambda/D", |c| c.disc),
            ],
            LinePlot {
                title: format!(
                    "{}: contrast vs anti-speckle phase (a = {:.3} rad)",
                    s.case,
                    s.anti_speckle.amplitude_rad / s.fudge_factor
                ),
                x_label: "anti-speckle phase (rad)".into(),
                y_label: "contrast at the point of interest".into(),
                log_y: true,
            },
        ));
        artefacts.push(Artefact::json("summary.json", s)?);
        let summary = format!(
            "{}: anti-speckle {:.4} cpa at {:.2} deg, phase {:.3} rad, amplitude {:.4} rad (f = {:.3}); contrast {:.3e} -> {:.3e} ({}); origin {}; {:.2} s",
            s.case,
            s.anti_speckle.cpa,
            s.anti_speckle.angle_deg,
            s.anti_speckle.phase_rad,
            s.anti_speckle.amplitude_rad,
            s.fudge_factor,
            s.initial_contrast.get(s.figure_of_merit),
            s.final_contrast.get(s.figure_of_merit),
            match s.figure_of_merit {
                FigureOfMerit::Point => "point",
                FigureOfMerit::Pixel => "pixel",
                FigureOfMerit::Disc => "disc",
            },
            s.origin.origin().name(),
            s.runtime_s,
        );
        Ok(Report {
            artefacts,
            summary,
            ..Report::default()
        })
    }
}

/// The header of the before/after contrast images.
fn header(s: &NullSummary, wavelength: f64) -> Result<Header> {
    let grid = Grid::focal(s.image_size, 1.0 / s.beam_ratio)?;
    Ok(Header::focal(&grid, wavelength, None)
        .quantity(Quantity::Dimensionless(
            "contrast: intensity / on-axis peak of the same image",
        ))
        .with([
            HeaderCard::text("ORIGIN5", s.origin.origin().name(), "origin of eq. 5"),
            HeaderCard::text("CASE", s.case.clone(), "nulling case"),
            HeaderCard::int("PUPILPX", s.pupil_pixels as i64, "pupil pixels across"),
            HeaderCard::logical("NOISELES", true, "noiseless simulation"),
        ]))
}

/// Runs the subcommand through the one experiment path (`snwfc bench` times this call).
pub fn run(args: &crate::RunArgs) -> Result<()> {
    crate::experiment::run::<Null>(args)
}
