//! `snwfc lab`: the NRC laboratory bench of the paper's section 2.3 in simulation (closed loop
//! through the Shack-Hartmann on the 97-actuator DM, noisy science camera, phase scan stopped at
//! the noise floor). Writes into the output folder:
//! - `summary.json` (keys `loop`, `noise_floor_contrast`, `phase_iterations`, `anti_speckle`,
//!   `final_contrast`, `runtime_s`, ...),
//! - `before.fits` / `after.fits` (calibrated camera images in contrast, negative pixels kept),
//!   `before_noiseless.fits` / `after_noiseless.fits` (each with its `.npy` twin),
//! - `before.png` / `after.png` (linear scale with negative values, like Fig. 4),
//! - `phase_scan.csv` (the measured scan, Fig. 5b), `noiseless_curves.csv` (Fig. 5a) and
//!   `phase_scan.png` with both on the same axes; `fudge_scan.csv` when amplitude iterations
//!   were needed (the phase scan ended above the noise floor);
//! - with a `[bandpass]` of more than one wavelength the images are broadband (the weighted sum
//!   of the per-wavelength images, one exposure of the summed electrons), and
//!   `before_cube.fits` / `after_cube.fits` hold the noiseless per-wavelength images, unweighted
//!   and over the broadband image's axis pixel (`NAXIS3` = wavelengths, `CTYPE3 = 'WAVE'` with
//!   `CRVAL3` / `CDELT3` for a uniform band), so `sum_k WGHTk plane_k` is `*_noiseless.fits`.

use crate::experiment::{Experiment, Report, RunContext};
use crate::output::{Artefact, Curve, FocalView, Header, HeaderCard, LinePlot, Quantity, Scale};
use anyhow::Result;
use optics_core::Grid;
use snwfc::lab::{LabConfig, LabSummary};
use snwfc::Progress;

/// The simulated lab bench.
pub struct Lab;

impl Experiment for Lab {
    type Config = LabConfig;
    const NAME: &'static str = "lab";
    const BOUNDS: &'static [&'static [snwfc::bounds::Bound]] =
        &[snwfc::lab::BOUNDS, snwfc::null::BANDPASS_BOUNDS];
    const REDUCE: &'static str = "camera.pupil_pixels, camera.beam_ratio";
    // Calibrated camera images keep their negative pixels.
    const LOG_IMAGES: bool = false;

    fn run(config: LabConfig, _: RunContext, progress: &dyn Progress) -> Result<Report> {
        let result = snwfc::lab::run_with_progress(&config, progress)?;
        let s = &result.summary;
        let q = config.camera.beam_ratio as f64;
        let header = header(s, q, result.after.nrows(), config.wavelength_m.get())?;
        let floor = s.noise_floor_contrast;
        let view = FocalView::around_point(
            s.point_of_interest_lambda_d,
            q,
            Scale::Linear {
                lo: -4.0 * floor,
                hi: 20.0 * floor,
            },
        );
        let views = [
            view.image(
                "before.png",
                &result.before,
                "lab: spot + speckle (dark/background subtracted)".to_string(),
            )?,
            view.image(
                "after.png",
                &result.after,
                format!(
                    "lab: spot + speckle + anti-speckle, phase {:.2} rad",
                    s.anti_speckle.phase_rad
                ),
            )?,
        ];
        let images = [
            ("before", result.before),
            ("after", result.after),
            ("before_noiseless", result.before_noiseless),
            ("after_noiseless", result.after_noiseless),
        ];
        let mut artefacts: Vec<Artefact> = images
            .into_iter()
            .map(|(stem, image)| Artefact::fits(stem, image, header.clone()))
            .chain(views)
            .collect();
        if let Some(cubes) = &result.cubes {
            for (stem, planes) in [("before_cube", &cubes.before), ("after_cube", &cubes.after)] {
                artefacts.push(Artefact::wavelength_cube(
                    stem,
                    planes,
                    &cubes.bandpass,
                    header.clone(),
                    Quantity::Dimensionless(
                        "noiseless contrast per wavelength over the broadband axis pixel, unweighted",
                    ),
                ));
            }
        }
        let rows = result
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
        artefacts.push(Artefact::csv(
            "phase_scan.csv",
            &[
                "phase_iteration",
                "phase_rad",
                "contrast_pixel",
                "contrast_disc",
                "contrast_point_noiseless",
            ],
            rows,
        ));
        if !result.fudge_scan.is_empty() {
            artefacts.push(Artefact::csv(
                "fudge_scan.csv",
                &[
                    "fudge_factor",
                    "contrast_pixel",
                    "contrast_disc",
                    "contrast_point_noiseless",
                ],
                result.fudge_scan.iter().map(|r| r.to_vec()).collect(),
            ));
        }
        let curves = &result.noiseless_curves;
        let mut columns = vec!["phase_rad"];
        columns.extend(curves.iter().map(|(n, _)| n.as_str()));
        let len = curves.first().map_or(0, |(_, c)| c.len());
        let curve_rows = (0..len)
            .map(|i| {
                let mut r = vec![curves[0].1[i].0];
                r.extend(curves.iter().map(|(_, c)| c[i].1));
                r
            })
            .collect();
        artefacts.push(Artefact::csv("noiseless_curves.csv", &columns, curve_rows));
        // Fig. 5a/5b on one log axis: noisy values at or below zero are drawn at floor / 10.
        let clip = floor / 10.0;
        let mut lines: Vec<Curve> = curves
            .iter()
            .map(|(n, c)| Curve {
                label: format!("noiseless simulation, {n}"),
                points: c.iter().map(|&(p, v)| (p, v.max(clip))).collect(),
            })
            .collect();
        for k in 1..=s.phase_iterations {
            let mut points: Vec<(f64, f64)> = result
                .scan
                .iter()
                .filter(|p| p.iteration == k)
                .map(|p| (p.phase_rad, p.contrast_pixel.max(clip)))
                .collect();
            points.sort_by(|a, b| a.0.total_cmp(&b.0));
            lines.push(Curve {
                label: format!("simulated lab, phase iteration {k} (noisy pixel)"),
                points,
            });
        }
        lines.push(Curve {
            label: "camera noise floor (1 sigma, pixel)".into(),
            points: vec![
                (-std::f64::consts::PI, floor),
                (std::f64::consts::PI, floor),
            ],
        });
        artefacts.push(Artefact::lines(
            "phase_scan.png",
            lines,
            LinePlot {
                title: format!(
                    "contrast at the point of interest vs anti-speckle phase (a = {:.1} nm)",
                    s.anti_speckle.amplitude_nm
                ),
                x_label: "anti-speckle phase (rad)".into(),
                y_label: "contrast".into(),
                log_y: true,
            },
        ));
        artefacts.push(Artefact::json("summary.json", s)?);
        let summary = format!(
            "lab: loop {} iterations (residual {:.2e} -> {:.2e} rad/D); anti-speckle {:.1} nm wavefront at phase {:.3} rad; \
             {} phase iteration(s), noise floor {:.2e}; final contrast pixel {:.2e} (noiseless point {:.2e}; paper 5.6e-4); {:.2} s",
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
        );
        Ok(Report {
            artefacts,
            summary,
            ..Report::default()
        })
    }
}

/// The header of the camera images: an `n x n` focal plane at `beam_ratio` pixels per
/// lambda/D.
fn header(s: &LabSummary, beam_ratio: f64, n: usize, wavelength: f64) -> Result<Header> {
    let grid = Grid::focal(n, 1.0 / beam_ratio)?;
    Ok(Header::focal(&grid, wavelength, None)
        .quantity(Quantity::Dimensionless(
            "contrast: calibrated e- / axis pixel of the same image",
        ))
        .with([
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
        ]))
}

/// Runs the subcommand through the one experiment path (`snwfc bench` times this call).
pub fn run(args: &crate::RunArgs) -> Result<()> {
    crate::experiment::run::<Lab>(args)
}
