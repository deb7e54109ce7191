//! `snwfc lab`: the NRC laboratory bench of the paper's section 2.3 in simulation (closed loop
//! through the Shack-Hartmann on the 97-actuator DM, noisy science camera, phase scan stopped at
//! the noise floor). Writes into the output folder:
//! - `summary.json` (keys `loop`, `noise_floor_contrast`, `phase_iterations`, `anti_speckle`,
//!   `final_contrast`, `runtime_s`, ...),
//! - `before.fits` / `after.fits` (calibrated camera images in contrast, negative pixels kept),
//!   `before_noiseless.fits` / `after_noiseless.fits`,
//! - `before.png` / `after.png` (linear scale with negative values, like Fig. 4),
//! - `phase_scan.csv` (the measured scan, Fig. 5b), `noiseless_curves.csv` (Fig. 5a) and
//!   `phase_scan.png` with both on the same axes; `fudge_scan.csv` when amplitude iterations
//!   were needed (the phase scan ended above the noise floor).

use crate::output::{self, Curve, HeaderCard, ImagePlot, LinePlot, Scale};
use crate::RunArgs;
use anyhow::Result;
use snwfc::lab::{LabConfig, LabSummary};

/// Half width of the PNG views, lambda/D.
const VIEW_HALF_WIDTH: f64 = 8.0;

/// Runs the subcommand.
pub fn run(args: &RunArgs) -> Result<()> {
    let config: LabConfig = crate::config::load(args)?;
    config.validate()?;
    crate::memory::check(
        args.max_memory,
        config.peak_memory_bytes(),
        "camera.pupil_pixels, camera.beam_ratio",
    )?;
    let pb = crate::progress::bar(
        4 + config.scan.max_phase_iterations as u64,
        "lab bench",
        args.quiet,
    );
    let result = snwfc::lab::run_with_progress(&config, &mut |_| pb.inc(1))?;
    pb.finish_and_clear();
    super::create_out_dir(&args.out)?;
    let s = &result.summary;
    let q = config.camera.beam_ratio as f64;
    let n = result.after.nrows();
    let cards = fits_cards(s, q, n, config.wavelength_m)?;
    output::write_fits(&args.out.join("before.fits"), &result.before, &cards)?;
    output::write_fits(&args.out.join("after.fits"), &result.after, &cards)?;
    output::write_fits(
        &args.out.join("before_noiseless.fits"),
        &result.before_noiseless,
        &cards,
    )?;
    output::write_fits(
        &args.out.join("after_noiseless.fits"),
        &result.after_noiseless,
        &cards,
    )?;
    let floor = s.noise_floor_contrast;
    for (name, img, title) in [
        (
            "before.png",
            &result.before,
            "lab: spot + speckle (dark/background subtracted)".to_string(),
        ),
        (
            "after.png",
            &result.after,
            format!(
                "lab: spot + speckle + anti-speckle, phase {:.2} rad",
                s.anti_speckle.phase_rad
            ),
        ),
    ] {
        let (view, half) = output::crop_focal(img, q, VIEW_HALF_WIDTH);
        output::write_image_png(
            &args.out.join(name),
            &view,
            &ImagePlot {
                title: &title,
                bar_label: "contrast",
                axis_label: "lambda/D",
                extent: (-half, half),
                scale: Scale::Linear {
                    lo: -4.0 * floor,
                    hi: 20.0 * floor,
                },
            },
        )?;
    }
    let rows: Vec<Vec<f64>> = result
        .scan
        .iter()
        .map(|p| {
            vec![
                p.iteration as f64,
                p.phase_rad,
                p.contrast_pixel,
                p.contrast_disc,
                p.contrast_point_noiseless,
            ]
        })
        .collect();
    output::write_csv(
        &args.out.join("phase_scan.csv"),
        &[
            "phase_iteration",
            "phase_rad",
            "contrast_pixel",
            "contrast_disc",
            "contrast_point_noiseless",
        ],
        &rows,
    )?;
    if !result.fudge_scan.is_empty() {
        let rows: Vec<Vec<f64>> = result.fudge_scan.iter().map(|r| r.to_vec()).collect();
        output::write_csv(
            &args.out.join("fudge_scan.csv"),
            &[
                "fudge_factor",
                "contrast_pixel",
                "contrast_disc",
                "contrast_point_noiseless",
            ],
            &rows,
        )?;
    }
    let names: Vec<&str> = result
        .noiseless_curves
        .iter()
        .map(|(n, _)| n.as_str())
        .collect();
    let mut header = vec!["phase_rad"];
    header.extend(names.iter().copied());
    let len = result.noiseless_curves.first().map_or(0, |(_, c)| c.len());
    let curve_rows: Vec<Vec<f64>> = (0..len)
        .map(|i| {
            let mut r = vec![result.noiseless_curves[0].1[i].0];
            r.extend(result.noiseless_curves.iter().map(|(_, c)| c[i].1));
            r
        })
        .collect();
    output::write_csv(&args.out.join("noiseless_curves.csv"), &header, &curve_rows)?;
    // Fig. 5a/5b on one log axis: noisy values at or below zero are drawn at floor / 10.
    let clip = floor / 10.0;
    let labels: Vec<String> = result
        .noiseless_curves
        .iter()
        .map(|(n, _)| format!("noiseless simulation, {n}"))
        .collect();
    let mut curves: Vec<Curve> = result
        .noiseless_curves
        .iter()
        .zip(&labels)
        .map(|((_, c), label)| Curve {
            label,
            points: c.iter().map(|&(p, v)| (p, v.max(clip))).collect(),
        })
        .collect();
    let iter_labels: Vec<String> = (1..=s.phase_iterations)
        .map(|k| format!("simulated lab, phase iteration {k} (noisy pixel)"))
        .collect();
    for (k, label) in iter_labels.iter().enumerate() {
        let mut pts: Vec<(f64, f64)> = result
            .scan
            .iter()
            .filter(|p| p.iteration == k + 1)
            .map(|p| (p.phase_rad, p.contrast_pixel.max(clip)))
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        curves.push(Curve { label, points: pts });
    }
    curves.push(Curve {
        label: "camera noise floor (1 sigma, pixel)",
        points: vec![
            (-std::f64::consts::PI, floor),
            (std::f64::consts::PI, floor),
        ],
    });
    output::write_line_png(
        &args.out.join("phase_scan.png"),
        &curves,
        &LinePlot {
            title: &format!(
                "contrast at the point of interest vs anti-speckle phase (a = {:.1} nm)",
                s.anti_speckle.amplitude_nm
            ),
            x_label: "anti-speckle phase (rad)",
            y_label: "contrast",
            log_y: true,
        },
    )?;
    output::write_json(&args.out.join("summary.json"), s)?;
    if !args.quiet {
        println!(
            "lab: loop {} iterations (residual {:.2e} -> {:.2e} rad/D); anti-speckle {:.1} nm wavefront at phase {:.3} rad; \
             {} phase iteration(s), noise floor {:.2e}; final contrast pixel {:.2e} (noiseless point {:.2e}; paper 5.6e-4); {:.2} s; outputs in {}",
            s.control.iterations,
            s.control.residual_slope_rms.first().copied().unwrap_or(f64::NAN),
            s.control.residual_slope_rms.last().copied().unwrap_or(f64::NAN),
            s.anti_speckle.amplitude_nm,
            s.anti_speckle.phase_rad,
            s.phase_iterations,
            floor,
            s.final_contrast.pixel,
            s.final_contrast.point,
            s.runtime_s,
            args.out.display()
        );
    }
    Ok(())
}

fn fits_cards(
    s: &LabSummary,
    beam_ratio: f64,
    n: usize,
    wavelength: f64,
) -> Result<Vec<HeaderCard>> {
    let mut cards = vec![HeaderCard::text(
        "BUNIT",
        "contrast",
        "calibrated e- / axis pixel of the same image",
    )];
    cards.extend(output::focal_plane_cards(n, beam_ratio, wavelength)?);
    cards.extend([
        HeaderCard::text("ORIGIN5", s.origin.origin().name(), "origin of eq. 5"),
        HeaderCard::float(
            "NOISEFLR",
            s.noise_floor_contrast,
            "model noise floor, contrast",
        ),
        HeaderCard::float(
            "PEAKE",
            s.peak_electrons,
            "axis pixel electrons (noiseless)",
        ),
        HeaderCard::int("SEED", s.seed as i64, "noise seed"),
    ]);
    Ok(cards)
}
