//! The control loop of paper section 3: the raw image, the calibration (or its cache), then
//! each iteration's SCC frame, `I-` extraction, least-squares coefficients and DM command, and
//! the corrected science image; progress is reported per calibrated mode.

use super::config::{FieldEstimator, Normalisation, SccConfig};
use super::controller::{cached_calibration, preload_calibration};
use super::correction::{SccCamera, SccEstimate, SccLeastSquares, SccPlant};
use super::optics::Aberrated;
use super::physics::{dm_stroke_nm_surface, normalisation_peak, science_image_with, setup, Setup};
use super::summary::{
    CalibrationSummary, ComplexFields, ControlCost, DarkHoleSummary, HoleSummary,
    IterationContrast, NormalisationSummary, SccRun, SccSummary, SidebandSummary, StepTimes,
    PAPER_COMPARABLE_GAIN, PAPER_CORRECTED_CONTRAST,
};
use crate::coronagraph::FloatPrecision;
use crate::error::{Error, Result};
use control::{CorrectionLoop, Estimator, Recalibration};
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::{ensure_finite, weighted_rms};
use scc::{contrast, Extractor, ImageScratch};
use std::time::Instant;

pub use crate::progress::{NoProgress, Progress};

/// Runs the experiment (module docs) without the complex fields ([`run_with_fields`]). The
/// cache is used when `cache.enabled` and `cache.dir` is set.
pub fn run(c: &SccConfig, progress: &dyn Progress) -> Result<SccRun> {
    run_computing(c, progress, false)
}

/// [`run`], and the complex focal fields of [`SccRun::fields`] (what the CLI writes).
pub fn run_with_fields(c: &SccConfig, progress: &dyn Progress) -> Result<SccRun> {
    run_computing(c, progress, true)
}

/// [`run_with_fields`] on a setup already made from `c` (`setup(c)`, e.g. the CLI's
/// validation), so that it is not built twice.
pub fn run_with_fields_from(c: &SccConfig, s: Setup, progress: &dyn Progress) -> Result<SccRun> {
    run_on(c, s, Instant::now(), progress, true)
}

fn run_computing(c: &SccConfig, progress: &dyn Progress, complex_fields: bool) -> Result<SccRun> {
    let t0 = Instant::now();
    run_on(c, setup(c)?, t0, progress, complex_fields)
}

fn run_on(
    c: &SccConfig,
    s: Setup,
    t0: Instant,
    progress: &dyn Progress,
    complex_fields: bool,
) -> Result<SccRun> {
    let peak_memory_estimate_bytes = c.peak_memory_bytes()?;
    s.save_caches()?;
    // `setup` made the aberrations and the contrast normalisation (paper: "the peak value in
    // the initial non-coronagraphic image").
    let ab = &s.aberrations;
    let est = c.estimator();
    let ex = s.model.extractor(&s.control)?;
    let zero = Array2::zeros(s.pupil.dim());
    let plate = c.phase_plate.enabled;
    // The buffers of the SCC images (science images and frames), reused from one image to
    // the next; dropped while the calibration holds its matrices (the run's peak).
    let mut images = s.model.make_image_scratch();
    let science = |dm: &Array2<f64>, with_plate: bool, images: &mut ImageScratch| {
        let e = s.optics.entrance(Aberrated::Truth, with_plate, dm)?;
        science_image_with(&s, &e, images)
    };
    // The raw images; beside them, the calibration's cache file is read and checked (the
    // 113 MB of the paper's size: I/O, BLAKE3 and decoding, independent of the images).
    let (preloaded, raws) = rayon::join(
        || preload_calibration(c),
        || -> Result<(Array2<f64>, Option<f64>)> {
            let before = science(&zero, plate, &mut images)?;
            let raw_no_plate = if plate {
                let image = science(&zero, false, &mut images)?;
                Some(contrast(&image, &s.score, 1.0, est))
            } else {
                None
            };
            Ok((before, raw_no_plate))
        },
    );
    let (before, raw_no_plate) = raws?;
    let raw = contrast(&before, &s.score, 1.0, est);
    let sub_nyquist_before = contrast(&before, &s.sub_nyquist, 1.0, est);
    let raw_no_plate = raw_no_plate.unwrap_or(raw);
    drop(images);
    // Calibration (cached), linearised around what the calibration knows
    // (`control.calibration`); `calibration_s` is what is left of a cached read after the
    // overlap.
    let tc = Instant::now();
    let (ctrl, status, rate) = cached_calibration(c, &s, &ex, preloaded, progress)?;
    let calibration_s = tc.elapsed().as_secs_f64();
    // Iterations: the one correction loop on the simulated instrument behind the SCC.
    let mut iterations = vec![IterationContrast {
        iteration: 0,
        contrast: raw,
    }];
    let mut after = before.clone();
    let mut after_first = before.clone();
    let dm_synthesis = super::calibration::command_synthesis(
        c.dm,
        c.phase_rad(c.control.reference_amplitude_nm),
        &s,
    )?;
    let camera = SccCamera::monochromatic(&s, &c.photon_noise);
    let mut plant = SccPlant::new(camera, plate, dm_synthesis, ctrl.modes.len());
    let estimator = match c.field_estimator {
        FieldEstimator::Perfect => SccEstimate::perfect(&s, &ex)?,
        FieldEstimator::Scc => SccEstimate::scc(&ex),
    };
    let single = (c.control.precision == FloatPrecision::F32).then(|| ctrl.solution.to_f32());
    let controller = SccLeastSquares {
        calibration: ctrl,
        gain: c.control.gain,
        single,
        settings: c.calibration_settings(),
        extractor: &ex,
    };
    let estimate_len = control::Estimator::<SccPlant>::len(&estimator);
    let modes = control::Plant::modes(&plant);
    let recalibration = if c.control.recalibrate {
        Recalibration::Every { period: 1 }
    } else {
        Recalibration::Never
    };
    let mut correction = CorrectionLoop::new(estimator, controller, modes, estimate_len)
        .with_recalibration(recalibration);
    let mut step_times = Vec::with_capacity(c.control.iterations);
    let mut estimate_before = None;
    for it in 1..=c.control.iterations {
        let tk = Instant::now();
        correction.step(&mut plant, it)?;
        let frame_s = plant.take_frame_seconds();
        let correction_s = tk.elapsed().as_secs_f64() - frame_s;
        if it == 1 && complex_fields {
            estimate_before = Some(estimate_image(&ex, correction.last_estimate(), &s));
        }
        // The science image (hole closed), for the report.
        let ts = Instant::now();
        after = plant.science()?;
        step_times.push(StepTimes {
            frame_s,
            correction_s,
            science_s: ts.elapsed().as_secs_f64(),
        });
        if it == 1 {
            after_first = after.clone();
        }
        iterations.push(IterationContrast {
            iteration: it,
            contrast: contrast(&after, &s.score, 1.0, est),
        });
    }
    // What the SCC measures after the correction (one more frame), and the truth.
    let fields = if complex_fields {
        let mut y = vec![0.0; estimate_len];
        let last = c.control.iterations + 1;
        match correction.estimator_mut() {
            scc_estimate @ SccEstimate::Scc { .. } => {
                scc_estimate.estimate(&mut plant, last, &mut y)
            }
            SccEstimate::Perfect { .. } => SccEstimate::scc(&ex).estimate(&mut plant, last, &mut y),
        }?;
        let estimate_after = estimate_image(&ex, &y, &s);
        let entrance = plant.entrance(Aberrated::Truth)?;
        let images = plant.camera_mut().images().ok_or(Error::Unsupported {
            what: "the science field of a band camera",
        })?;
        Some(ComplexFields {
            estimate_before: estimate_before.unwrap_or_else(|| estimate_after.clone()),
            estimate_after,
            field_after: science_field(&s, &entrance, images)?,
        })
    } else {
        None
    };
    let ctrl = &correction.controller().calibration;
    let dm = plant.into_dm();
    let corrected = iterations[1].contrast;
    let sub_nyquist_after = contrast(&after_first, &s.sub_nyquist, 1.0, est);
    let (stroke_rms, stroke_peak) = dm_stroke_nm_surface(&s, &dm);
    let nm = optics_core::units::nm_opd_per_radian(c.wavelength_m.get());
    let inner = 0.5 * c.coronagraph.focal_mask.diameter_lambda_d;
    let unaberrated_peak = s.unaberrated_peak;
    let initial_peak = match c.normalisation {
        Normalisation::Initial => s.peak,
        Normalisation::Unaberrated => normalisation_peak(Normalisation::Initial, &s)?,
    };
    let sb = *s.model.sideband();
    let ((x0, x1), (y0, y1)) = s.dark_hole.ranges();
    let summary = SccSummary {
        raw_contrast: raw,
        raw_contrast_without_plate: raw_no_plate,
        corrected_contrast: corrected,
        gain: raw / corrected,
        gain_without_plate: raw_no_plate / corrected,
        paper_comparable_gain: PAPER_COMPARABLE_GAIN.into(),
        corrected_over_paper: corrected / PAPER_CORRECTED_CONTRAST,
        normalisation: NormalisationSummary {
            kind: c.normalisation.name().into(),
            initial_over_unaberrated: initial_peak / unaberrated_peak,
        },
        calibration: CalibrationSummary {
            model: c.control.calibration.name().into(),
            static_fraction: c.control.static_fraction,
            static_phase_rms_nm: weighted_rms(&ab.static_phase, &s.pupil) * nm,
            target_phase_rms_nm: weighted_rms(&ab.phase, &s.pupil) * nm,
        },
        cost: ControlCost {
            sub_nyquist_before,
            sub_nyquist_after,
            region: format!(
                "the sub-Nyquist half on the dark hole's side, {inner} to {} lambda/D \
                 ({} lambda/D removed at each edge)",
                c.n_actuators as f64 / 2.0,
                c.dark_hole.edge_lambda_d
            ),
            dm_stroke_rms_nm_surface: stroke_rms,
            dm_stroke_peak_nm_surface: stroke_peak,
            aberration_band_rms_nm: ab.band_rms_after_zernikes_nm,
        },
        iterations,
        modes: s.modes.len(),
        modes_kept: ctrl.solution.kept(),
        dark_hole: DarkHoleSummary {
            pixels: s.control.len(),
            scored_pixels: s.score.len(),
            x_range_lambda_d: (x0, x1),
            y_range_lambda_d: (y0, y1),
            kind: if plate {
                c.dark_hole.side.name().into()
            } else {
                "sub-nyquist".into()
            },
        },
        reference_hole: HoleSummary {
            separation_d: s.model.hole().separation_d(),
            diameter_d: s.model.hole().diameter_d(),
            angle_deg: s.model.hole().angle_deg(),
        },
        sidelobe_wraps: sb.wraps,
        sideband: SidebandSummary {
            lobe_radius_d: sb.lobe_radius_d,
            mask_radius_d: sb.mask_radius_d,
            reach_d: sb.reach_d,
            limit_d: sb.limit_d,
        },
        warnings: sb.warning().into_iter().collect(),
        plate_cpa: if plate {
            c.phase_plate.cpa_factor * c.n_actuators as f64
        } else {
            0.0
        },
        spot_lambda_d: s.spot,
        contrast_estimator: est.name().into(),
        regularisation: c.regularisation().describe(),
        apodizer_eigenvalue: s.apodizer_eigenvalue,
        cache: status.to_string(),
        calibration_s,
        modes_per_s: rate,
        correction_s: step_times.first().map_or(0.0, |t| t.correction_s),
        peak_memory_estimate_bytes,
        runtime_s: t0.elapsed().as_secs_f64(),
    };
    Ok(SccRun {
        summary,
        before,
        after,
        after_first,
        control_mask: s.control.mask(),
        score_mask: s.score.mask(),
        dm_phase: dm,
        fields,
        beam_ratio: s.model.beam_ratio(),
        step_times,
    })
}

/// The `I-` measurement `y` (real parts then imaginary parts at `extractor`'s dark-hole
/// pixels) as an `N x N` complex image over the setup's peak (the science images'
/// normalisation), zero outside the dark hole.
fn estimate_image(extractor: &Extractor, y: &[f64], s: &Setup) -> Array2<Complex64> {
    let n = s.model.image_size();
    let (re, im) = y.split_at(extractor.pixels().len());
    let mut out = Array2::zeros((n, n));
    for ((&pixel, &re), &im) in extractor.pixels().iter().zip(re).zip(im) {
        out[pixel] = Complex64::new(re, im) / s.peak;
    }
    out
}

/// The science focal field (reference hole closed) of an entrance field over the square root
/// of the setup's peak, so that its `|E|^2` is the science image to rounding; through the
/// run's image buffers `images` (a second set would hold a second Lyot scratch at the run's
/// last stage: 24 MiB behind a vortex at 96 px).
fn science_field(
    s: &Setup,
    entrance: &Array2<Complex64>,
    images: &mut ImageScratch,
) -> Result<Array2<Complex64>> {
    s.model.lyot_windows(entrance, true, &mut images.lyot)?;
    let pupil = images.lyot.pupil.clone();
    let n = s.model.image_size();
    let mut field = Array2::zeros((n, n));
    s.model
        .focal_field_with_scratch(&pupil, None, images, field.view_mut())?;
    let scale = 1.0 / s.peak.sqrt();
    field.mapv_inplace(|e| e * scale);
    ensure_finite("science focal field", &field)?;
    Ok(field)
}
