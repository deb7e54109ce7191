//! The nulling procedure of paper section 2.1-2.2: the dense phase curve of Fig. 5a, then
//! passes of the phase scan and the fudge-factor scan ([`crate::scan`], coarse to fine) until
//! the figure of merit stops improving, and the before/after images; progress is reported
//! after each stage.

use super::bandpass::optional_bandpass;
use super::broadband::BroadbandEngine;
use super::config::NullConfig;
use super::physics::{Contrasts, NullSetup};
use super::summary::{
    paper_anti_speckle, AntiSpeckle, NullResult, NullSummary, Pass, PointGeometry, StageTimes,
};
use crate::error::Result;
use crate::progress::{NoProgress, Progress};
use crate::scan::{scan_coarse_to_fine, scan_phase};
use optics_core::{ensure_finite, Bandpass, FftPropagator, Polychromatic};
use std::f64::consts::PI;

/// Runs the whole procedure of section 2.1 (plus the alternation) and the before/after images.
pub fn run(config: &NullConfig) -> Result<NullResult> {
    run_with_progress(config, &NoProgress)
}

/// [`run`], reporting its `3 + scan.max_alternations` stages (setup, each pass, the images)
/// to `progress`.
pub fn run_with_progress(config: &NullConfig, progress: &dyn Progress) -> Result<NullResult> {
    progress.start("nulling", 3 + config.scan.max_alternations as u64);
    let start = std::time::Instant::now();
    let setup = NullSetup::new(config)?;
    let t_setup = start.elapsed().as_secs_f64();
    progress.tick();
    let sc = config.scan;
    let fom = config.figure_of_merit;

    let (bessel, eq1, a0) = (setup.a_bessel, setup.a_eq1, setup.a0);
    let band = optional_bandpass(&config.bandpass, config.wavelength_m.get())?;
    let fft = FftPropagator::new(&setup.grid, config.image_size)?;
    // One band for the scans and the images: the wavelengths the images propagate (each moved
    // to its FFT's integer padding, at most 1/(2 M) relative; `Polychromatic`).
    let poly = band
        .map(|b| Polychromatic::new(&setup.grid, fft.output_grid_ref(), b))
        .transpose()?;
    let broadband = poly
        .as_ref()
        .map(|p| BroadbandEngine::new(&setup, p.propagated_bandpass()?, a0 * sc.fudge_max))
        .transpose()?;
    let contrasts = |a: f64, phi: f64| match &broadband {
        Some(b) => b.contrasts(a, phi),
        None => setup.engine.contrasts(a, phi),
    };
    let initial = contrasts(0.0, 0.0);

    // Dense noiseless phase curve at the initial amplitude (Fig. 5a).
    let phase_curve: Vec<(f64, Contrasts)> = (0..sc.curve_points.get())
        .map(|i| {
            let phi = -PI + 2.0 * PI * i as f64 / (sc.curve_points.get() - 1) as f64;
            (phi, contrasts(a0, phi))
        })
        .collect();

    let (passes, evaluations) = alternate_scans(&contrasts, a0, config, progress)?;
    // The best pass (the last one never worsens much, but keep the minimum honestly).
    let chosen = passes
        .iter()
        .min_by(|a, b| a.contrast.get(fom).total_cmp(&b.contrast.get(fom)))
        .cloned()
        .expect("at least one pass");
    let single_pass = passes[0].clone();

    let t_scans = start.elapsed().as_secs_f64();
    let anti = Some((chosen.fudge_factor * a0, chosen.phase_rad));
    // The images through the instrument's band path (the band's own wavelengths: the band
    // snaps each to the camera's FFT padding as `Polychromatic` does).
    let imaged = match &poly {
        None => Bandpass::monochromatic(config.wavelength_m.get())?,
        Some(poly) => poly.bandpass().clone(),
    };
    let focal = fft.output_grid_ref();
    let (before, after) = (
        setup.band_image(focal, &imaged, None)?,
        setup.band_image(focal, &imaged, anti)?,
    );
    progress.tick();
    let t_images = start.elapsed().as_secs_f64();

    let q = config.beam_ratio;
    let pixel = setup.engine.points()[2];
    let paper = paper_anti_speckle(&config.case);
    let summary = NullSummary {
        case: config.case.clone(),
        point_of_interest_lambda_d: [setup.poi.0, setup.poi.1],
        nearest_pixel_lambda_d: [pixel.0, pixel.1],
        point_geometry: PointGeometry::of(&setup)?,
        anti_speckle: AntiSpeckle {
            cpa: setup.anti.cpa(),
            angle_deg: setup.anti.angle().to_degrees(),
            phase_rad: chosen.phase_rad,
            amplitude_rad: chosen.fudge_factor * a0,
            paper_cpa: paper.map(|p| p.0),
            paper_angle_deg: paper.map(|p| p.1),
            paper_phase_rad: paper.map(|p| p.2),
            paper_amplitude_rad: paper.map(|p| p.3),
        },
        fudge_factor: chosen.fudge_factor,
        initial_amplitude_eq1_rad: eq1,
        initial_amplitude_bessel_rad: bessel,
        initial_amplitude: config.initial_amplitude,
        initial_contrast: initial,
        final_contrast: chosen.contrast,
        single_pass,
        passes,
        figure_of_merit: fom,
        origin: config.origin,
        side: config.side,
        disc_radius_lambda_d: config.disc_radius_lambda_d,
        image_size: config.image_size,
        beam_ratio: q,
        pupil_pixels: setup.grid.n(),
        supersampling: config.supersampling.get(),
        evaluations,
        peak_memory_estimate_bytes: config.peak_memory_bytes(),
        runtime_s: start.elapsed().as_secs_f64(),
        stage_times_s: StageTimes {
            setup: t_setup,
            scans: t_scans - t_setup,
            images: t_images - t_scans,
        },
    };
    Ok(NullResult {
        summary,
        before,
        after,
        phase_curve,
    })
}

/// The scans of section 2.1 on the contrasts `contrasts(a, phi)` (monochromatic or broadband):
/// pass 1 is the paper's (phase at f = 1, then the fudge factor at that phase), then the two
/// alternate until the figure of merit improves by less than `scan.tolerance`. Returns the
/// passes and the number of evaluations.
pub fn alternate_scans(
    contrasts: &dyn Fn(f64, f64) -> Contrasts,
    a0: f64,
    config: &NullConfig,
    progress: &dyn Progress,
) -> Result<(Vec<Pass>, usize)> {
    let sc = config.scan;
    let fom = config.figure_of_merit;
    // Pass 1 = the paper: phase scan at f = 1, then fudge scan at that phase.
    let mut evaluations = 0;
    let mut passes = Vec::new();
    let mut f = 1.0;
    let mut phi;
    let mut best = f64::INFINITY;
    for pass in 1..=(1 + sc.max_alternations) {
        let ps = scan_phase(
            |p| contrasts(f * a0, p).get(fom),
            sc.phase_points.get(),
            sc.phase_levels,
        );
        phi = ps.best;
        let fs = scan_coarse_to_fine(
            |x| contrasts(x * a0, phi).get(fom),
            sc.fudge_min,
            sc.fudge_max,
            sc.fudge_points.get(),
            sc.fudge_levels,
        );
        evaluations += ps.evaluations + fs.evaluations;
        // Keep the previous fudge factor if the scan found nothing better (it samples a grid).
        let current = contrasts(f * a0, phi).get(fom);
        if fs.value < current {
            f = fs.best;
        }
        let c = contrasts(f * a0, phi);
        ensure_finite(
            "phase and fudge scans (contrast of the pass)",
            &[phi, f, c.point, c.pixel, c.disc],
        )?;
        passes.push(Pass {
            pass,
            phase_rad: phi,
            fudge_factor: f,
            contrast: c,
        });
        progress.tick();
        let v = c.get(fom);
        let improved = v < best * (1.0 - sc.tolerance);
        best = best.min(v);
        if pass > 1 && !improved {
            break;
        }
    }
    Ok((passes, evaluations))
}
