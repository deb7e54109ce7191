//! The simulated lab procedure (paper section 2.3): spot + speckle through the closed loop,
//! the anti-speckle amplitude from what the loop achieved, the coarse-to-fine phase scan on the
//! noisy camera ([`crate::scan`]) stopped at the noise floor, the amplitude (fudge-factor)
//! iterations when the phase scan did not reach it, and the final closing and images.

use super::config::LabConfig;
use super::physics::{build_loop, close_from_flat, noiseless_curves_in, settle_and_expose, Camera};
use super::summary::{to_nm, AntiSpeckleSummary, LabContrast, LabResult, LabSummary, ScanPoint};
use crate::error::{config_error, Error, Result};
use crate::null::{anti_speckle_geometry, bessel_amplitude, point_of_interest};
use crate::progress::{NoProgress, Progress};
use crate::scan::{minimise, CoarseToFine, PeriodicWindow};
use dm::{SineWave, SineWaveSet};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::ops::ControlFlow;

/// Runs the simulated lab experiment (see the module docs).
pub fn run(cfg: &LabConfig) -> Result<LabResult> {
    run_with_progress(cfg, &NoProgress)
}

/// [`run`], reporting its `4 + scan.max_phase_iterations` stages (the loop calibration, the
/// two waves, each scan level, the final images) to `progress`.
pub fn run_with_progress(cfg: &LabConfig, progress: &dyn Progress) -> Result<LabResult> {
    progress.start("lab bench", 4 + cfg.scan.max_phase_iterations as u64);
    let start = std::time::Instant::now();
    cfg.validate()?;
    let origin = cfg.origin.origin();
    let spot = cfg.spot.wave("spot")?;
    let speckle = cfg.speckle.wave("speckle")?;
    let (anti_cpa, anti_angle) = anti_speckle_geometry(&spot, &speckle);
    let poi = point_of_interest(&spot, &speckle);
    let camera = Camera::new(cfg, poi)?;
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    let mut lp = build_loop(cfg)?;
    progress.tick();

    // 1. Spot + speckle through the loop, from the flat DM.
    let (settle, per_setting) = (
        cfg.control.settle_iterations,
        cfg.control.iterations_per_setting,
    );
    let two = SineWaveSet::new(vec![spot, speckle], origin);
    let (fit2, two_wave_loop) =
        close_from_flat(&mut lp, &camera, &two, settle, cfg.wavelength_m.get())?;
    let phase_before = lp.dm_phase(&camera.grid);
    let initial = camera.expose_phase(&phase_before, &mut rng)?.noisy;
    progress.tick();

    // 2. Anti-speckle amplitude from the achieved amplitudes.
    let a_anti = bessel_amplitude(fit2[0].amplitude, fit2[1].amplitude).ok_or_else(|| {
        config_error(
            "spot.amplitude_rad/speckle.amplitude_rad",
            format!("{}/{}", spot.amplitude(), speckle.amplitude()),
            "amplitudes for which J1(a_spot) J1(a) = J1(a_speckle) J0(a_spot) J0(a) has a solution a < 2.4",
        )
    })?;
    // The three waves with the anti-speckle at `fudge` times its amplitude and phase `phi`.
    let three_waves = |fudge: f64, phi: f64| -> Result<SineWaveSet> {
        let anti = SineWave::new(fudge * a_anti, anti_angle, anti_cpa, phi)?;
        Ok(SineWaveSet::new(vec![spot, speckle, anti], origin))
    };
    // The noise floor of the images the scan reads: the anti-speckle takes its share of the
    // peak (J0(a_anti)^2), so the floor in contrast units is computed for the three waves.
    let floor = {
        let ideal = three_waves(1.0, 0.0)?;
        let fraction = match camera.broadband {
            None => camera.peak_fraction(&ideal.pupil_field(&camera.grid, &camera.amplitude)?),
            Some(_) => camera.peak_fraction_of_phase(&ideal.phase_map(&camera.grid)?)?,
        };
        camera.detector.floor_contrast(fraction)
    };
    let floor_disc = floor / (camera.disc_count as f64).sqrt();

    // 3. Coarse-to-fine phase scan on the noisy camera, stopping at the noise floor.
    let sc = cfg.scan;
    // After each level: report it, stop at the noise floor.
    let level_done = |_stage: &str, best: f64| {
        progress.tick();
        if best <= sc.floor_factor * floor {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    };
    // One trial: the three waves through the loop, then a camera exposure.
    let mut expose = |fudge: f64, phi: f64| {
        settle_and_expose(
            &mut lp,
            &camera,
            &three_waves(fudge, phi)?,
            per_setting,
            &mut rng,
        )
    };
    let mut scan = Vec::new();
    let phase = minimise::<Error>(
        CoarseToFine::phase(sc.phase_points.get(), PeriodicWindow::TwiceStep),
        sc.max_phase_iterations,
        (0.0, f64::INFINITY),
        |level, phi| {
            let ex = expose(1.0, phi)?;
            scan.push(ScanPoint {
                iteration: level + 1,
                phase_rad: phi,
                contrast_pixel: ex.noisy.pixel,
                contrast_disc: ex.noisy.disc,
                contrast_point_noiseless: ex.noiseless.point,
            });
            Ok(ex.noisy.pixel)
        },
        |_, _, best| level_done("phase iteration", best),
    )?;
    let best_phase = phase.best;

    // 3b. Amplitude iterations (eq. 1's fudge factor), only if the phase scan did not reach the
    // floor (the lab reached it and did none).
    let mut fudge_scan = Vec::new();
    let (fudge, fudge_iterations, reached) = if phase.stopped {
        (1.0, 0, true)
    } else {
        let found = minimise::<Error>(
            CoarseToFine::interval(sc.fudge_min, sc.fudge_max, sc.fudge_points.get()),
            sc.max_fudge_iterations,
            (1.0, phase.value),
            |_, f| {
                let ex = expose(f, best_phase)?;
                fudge_scan.push([f, ex.noisy.pixel, ex.noisy.disc, ex.noiseless.point]);
                Ok(ex.noisy.pixel)
            },
            |_, _, best| level_done("amplitude iteration", best),
        )?;
        (found.best, found.levels, found.stopped)
    };

    // 4. Final: close the loop from the flat DM on the three waves at the best phase.
    let three = three_waves(fudge, best_phase)?;
    let (_, control) = close_from_flat(&mut lp, &camera, &three, settle, cfg.wavelength_m.get())?;
    let phase_after = lp.dm_phase(&camera.grid);
    let peak_electrons = camera.detector.flux() * camera.peak_fraction_of_phase(&phase_after)?;
    let before = camera.image_of_phase(&phase_before, &mut rng)?;
    let after_image = camera.image_of_phase(&phase_after, &mut rng)?;
    let after = after_image.noisy;
    let (pr, pc) = camera.pixel_index;
    let exact = camera
        .expose_phase(&phase_after, &mut ChaCha8Rng::seed_from_u64(0))?
        .noiseless;
    // Disc mean from the after image's own pixels.
    let du = 1.0 / cfg.camera.beam_ratio as f64;
    let h = (camera.n_image / 2) as f64;
    let disc_pixels: Vec<f64> = camera.points.points()[3..]
        .iter()
        .map(|&(u, v)| after[[(v / du + h).round() as usize, (u / du + h).round() as usize]])
        .collect();
    let final_contrast = LabContrast {
        point: exact.point,
        pixel: after[[pr, pc]],
        disc: disc_pixels.iter().sum::<f64>() / disc_pixels.len() as f64,
    };
    let measured_floor = camera.corner_sigma(&after);
    progress.tick();
    let propagated = match &camera.broadband {
        Some(b) => Some(b.propagated_bandpass()?),
        None => None,
    };
    let noiseless_curves = noiseless_curves_in(cfg, propagated.as_ref())?;
    let pix = camera.points.points()[2];
    let summary = LabSummary {
        control,
        two_wave_loop,
        noise_floor_contrast: floor,
        noise_floor_disc_contrast: floor_disc,
        noise_floor_measured_contrast: measured_floor,
        phase_iterations: phase.levels,
        fudge_iterations,
        fudge_factor: fudge,
        reached_noise_floor: reached,
        scan_evaluations: scan.len(),
        anti_speckle: AntiSpeckleSummary {
            amplitude_nm: to_nm(fudge * a_anti, cfg.wavelength_m.get()),
            amplitude_surface_nm: 0.5 * to_nm(fudge * a_anti, cfg.wavelength_m.get()),
            amplitude_rad: fudge * a_anti,
            phase_rad: best_phase,
            cpa: anti_cpa,
            angle_deg: anti_angle,
            paper_amplitude_nm: 88.0,
            paper_phase_rad: -0.12,
            reading: "88 nm read as wavefront (0.844 rad at 655 nm); surface = half".into(),
        },
        initial_contrast: initial,
        final_contrast,
        final_contrast_noiseless: exact,
        paper_final_contrast: 5.6e-4,
        point_of_interest_lambda_d: [poi.0, poi.1],
        nearest_pixel_lambda_d: [pix.0, pix.1],
        peak_electrons,
        origin: cfg.origin,
        wavelength_m: cfg.wavelength_m.get(),
        wavelengths_m: camera
            .broadband
            .as_ref()
            .map(|b| b.bandpass().wavelengths().to_vec()),
        weights: camera
            .broadband
            .as_ref()
            .map(|b| b.bandpass().weights().to_vec()),
        propagated_wavelengths_m: propagated.as_ref().map(|b| b.wavelengths().to_vec()),
        seed: cfg.seed,
        peak_memory_estimate_bytes: cfg.peak_memory_bytes(),
        runtime_s: start.elapsed().as_secs_f64(),
    };
    Ok(LabResult {
        summary,
        before: before.noisy,
        after,
        before_noiseless: before.noiseless,
        after_noiseless: after_image.noiseless,
        cubes: match (
            before.per_wavelength,
            after_image.per_wavelength,
            &camera.broadband,
        ) {
            (Some(b), Some(a), Some(bb)) => Some(super::LabCubes {
                bandpass: bb.bandpass().clone(),
                before: b,
                after: a,
            }),
            _ => None,
        },
        scan,
        fudge_scan,
        noiseless_curves,
        pixel_scale: du,
    })
}
