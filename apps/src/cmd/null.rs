//! `snwfc null`: the deterministic three-sine-wave speckle nulling of the paper's section
//! 2.1-2.2 (Table 1). Writes `summary.json`, `before.fits` / `after.fits` (contrast images),
//! `before.png` / `after.png` (log scale, colour bar, like Fig. 2), `phase_scan.csv` and
//! `phase_scan.png` (Fig. 5a) into the output folder.

use crate::output::{self, Curve, HeaderCard, ImagePlot, LinePlot, Scale};
use crate::RunArgs;
use anyhow::Result;
use snwfc::null::{NullConfig, NullSummary};

/// Half width of the PNG views, lambda/D.
const VIEW_HALF_WIDTH: f64 = 8.0;

/// Runs the subcommand.
pub fn run(args: &RunArgs) -> Result<()> {
    let config: NullConfig = crate::config::load(args)?;
    config.validate()?;
    crate::memory::check(
        args.max_memory,
        config.peak_memory_bytes(),
        "image_size, beam_ratio",
    )?;
    let pb = crate::progress::bar(
        3 + config.scan.max_alternations as u64,
        "nulling",
        args.quiet,
    );
    let result = snwfc::null::run_with_progress(&config, &mut |_| pb.inc(1))?;
    pb.finish_and_clear();
    super::create_out_dir(&args.out)?;
    let s = &result.summary;
    let cards = fits_cards(s, config.wavelength_m)?;
    output::write_fits(&args.out.join("before.fits"), &result.before, &cards)?;
    output::write_fits(&args.out.join("after.fits"), &result.after, &cards)?;
    for (name, img, title) in [
        (
            "before.png",
            &result.before,
            format!("{}: spot + speckle", s.case),
        ),
        (
            "after.png",
            &result.after,
            format!("{}: spot + speckle + anti-speckle", s.case),
        ),
    ] {
        let (view, half) = output::crop_focal(img, s.beam_ratio, VIEW_HALF_WIDTH);
        output::write_image_png(
            &args.out.join(name),
            &view,
            &ImagePlot {
                title: &title,
                bar_label: "contrast",
                axis_label: "lambda/D",
                extent: (-half, half),
                scale: Scale::Log { lo: 1e-8, hi: 1.0 },
            },
        )?;
    }
    let rows: Vec<Vec<f64>> = result
        .phase_curve
        .iter()
        .map(|(p, c)| vec![*p, c.point, c.pixel, c.disc])
        .collect();
    output::write_csv(
        &args.out.join("phase_scan.csv"),
        &["phase_rad", "point", "pixel", "disc"],
        &rows,
    )?;
    let curve = |label, f: fn(&snwfc::null::Contrasts) -> f64| Curve {
        label,
        points: result.phase_curve.iter().map(|(p, c)| (*p, f(c))).collect(),
    };
    output::write_line_png(
        &args.out.join("phase_scan.png"),
        &[
            curve("exact point", |c| c.point),
            curve("nearest pixel", |c| c.pixel),
            curve("disc r = 0.5 lambda/D", |c| c.disc),
        ],
        &LinePlot {
            title: &format!(
                "{}: contrast vs anti-speckle phase (a = {:.3} rad)",
                s.case,
                s.anti_speckle.amplitude_rad / s.fudge_factor
            ),
            x_label: "anti-speckle phase (rad)",
            y_label: "contrast at the point of interest",
            log_y: true,
        },
    )?;
    output::write_json(&args.out.join("summary.json"), s)?;
    if !args.quiet {
        println!(
            "{}: anti-speckle {:.4} cpa at {:.2} deg, phase {:.3} rad, amplitude {:.4} rad (f = {:.3}); contrast {:.3e} -> {:.3e} ({}); origin {}; {:.2} s; outputs in {}",
            s.case,
            s.anti_speckle.cpa,
            s.anti_speckle.angle_deg,
            s.anti_speckle.phase_rad,
            s.anti_speckle.amplitude_rad,
            s.fudge_factor,
            s.initial_contrast.get(s.figure_of_merit),
            s.final_contrast.get(s.figure_of_merit),
            match s.figure_of_merit {
                snwfc::null::FigureOfMerit::Point => "point",
                snwfc::null::FigureOfMerit::Pixel => "pixel",
                snwfc::null::FigureOfMerit::Disc => "disc",
            },
            s.origin.origin().name(),
            s.runtime_s,
            args.out.display()
        );
    }
    Ok(())
}

fn fits_cards(s: &NullSummary, wavelength: f64) -> Result<Vec<HeaderCard>> {
    let mut cards = vec![HeaderCard::text(
        "BUNIT",
        "contrast",
        "intensity / on-axis peak of the same image",
    )];
    cards.extend(output::focal_plane_cards(
        s.image_size,
        s.beam_ratio,
        wavelength,
    )?);
    cards.extend([
        HeaderCard::text("ORIGIN5", s.origin.origin().name(), "origin of eq. 5"),
        HeaderCard::text("CASE", s.case.clone(), "nulling case"),
        HeaderCard::int("PUPILPX", s.pupil_pixels as i64, "pupil pixels across"),
        HeaderCard::logical("NOISELES", true, "noiseless simulation"),
    ]);
    Ok(cards)
}
