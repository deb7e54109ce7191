//! The control loop of paper section 3: the raw image, the calibration (or its cache), then
//! each iteration's SCC frame, `I-` extraction, least-squares coefficients and DM command, and
//! the corrected science image; progress is reported per calibrated mode.

use super::calibration::calibrate;
use super::config::{FieldEstimator, Normalisation, SccConfig};
use super::controller::{cached_calibration, preload_calibration};
use super::optics::Aberrated;
use super::physics::{
    add_noise, dm_stroke_nm_surface, normalisation_peak, science_image_with, setup, Setup,
};
use super::summary::{
    CalibrationSummary, ComplexFields, ControlCost, DarkHoleSummary, HoleSummary,
    IterationContrast, NormalisationSummary, SccRun, SccSummary, SidebandSummary, StepTimes,
    PAPER_COMPARABLE_GAIN, PAPER_CORRECTED_CONTRAST,
};
use crate::coronagraph::FloatPrecision;
use crate::error::Result;
use dm::CommandSynthesis;
use ndarray::{Array2, ArrayBase, AsArray, DataMut, Ix2};
use num_complex::Complex64;
use optics_core::{ensure_finite, weighted_rms, Grid};
use scc::{contrast, Calibration, Extractor, ImageScratch, ModeSynthesis};
use scc::{TrueField, TrueFieldScratch};
use std::time::Instant;

pub use crate::progress::{NoProgress, Progress};

/// One correction step of section 3 with its buffers (made once): `I-` from an SCC frame
/// ([`Extractor::measure`]), the least-squares coefficients ([`Calibration::coefficients_into`])
/// and the DM command increment ([`ModeSynthesis::phase_into`]). Each stage's output is checked
/// as soon as it is made, and a NaN or infinity fails with an error naming that stage:
/// `SCC frame`, `I- measurement`, `DM coefficients`, `DM command`. [`run`] feeds it the
/// simulated frame; it is public so that a frame from elsewhere (a camera, or a test injecting
/// non-finite values) takes the same path.
pub struct CorrectionStep {
    synthesis: CommandSynthesis,
    synthesis_scratch: (Vec<f64>, Vec<f64>),
    measure_scratch: scc::MeasureScratch,
    y: Vec<f64>,
    coefficients: Vec<f64>,
    delta: Array2<f64>,
}

impl CorrectionStep {
    /// Buffers for `extractor`'s measurements and `controller`'s modes on the entrance `grid`.
    pub fn new(extractor: &Extractor, controller: &Calibration, grid: &Grid) -> Self {
        let synthesis = ModeSynthesis::new(&controller.modes, grid, controller.amplitude_rad);
        Self::with_dm(
            extractor,
            controller,
            grid,
            CommandSynthesis::Fourier(synthesis),
        )
    }

    /// [`CorrectionStep::new`] with the DM `synthesis` (e.g. an actuator DM's) making the
    /// command.
    pub fn with_dm(
        extractor: &Extractor,
        controller: &Calibration,
        grid: &Grid,
        synthesis: CommandSynthesis,
    ) -> Self {
        Self {
            synthesis_scratch: synthesis.make_scratch(),
            synthesis,
            measure_scratch: extractor.make_measure_scratch(),
            y: vec![0.0; 2 * extractor.pixels().len()],
            coefficients: vec![0.0; controller.modes.len()],
            delta: Array2::zeros((grid.n(), grid.n())),
        }
    }

    /// Adds to `dm` (radians of wavefront) the correction computed from `frame` at loop `gain`
    /// (with `single`, the f32 copy of the solution). Errors name the first non-finite stage.
    /// `frame` is an owned array or a view, `dm` an owned array or a mutable view (e.g. numpy
    /// arrays borrowed without a copy).
    pub fn apply<'a, S: DataMut<Elem = f64>>(
        &mut self,
        extractor: &Extractor,
        controller: &Calibration,
        gain: f64,
        single: Option<&scc::ReconstructorF32>,
        frame: impl AsArray<'a, f64, Ix2>,
        dm: &mut ArrayBase<S, Ix2>,
    ) -> Result<()> {
        self.measure(extractor, frame)?;
        self.correct(controller, gain, single, dm)
    }

    /// [`CorrectionStep::apply`] with the perfect estimator: the true science field of
    /// `entrance` at the dark-hole pixels in place of `I-` from a frame.
    #[allow(clippy::too_many_arguments)]
    pub fn apply_true_field(
        &mut self,
        truth: &TrueField,
        scratch: &mut TrueFieldScratch,
        model: &scc::SccModel,
        entrance: &Array2<Complex64>,
        controller: &Calibration,
        gain: f64,
        single: Option<&scc::ReconstructorF32>,
        dm: &mut Array2<f64>,
    ) -> Result<()> {
        truth.measure(model, entrance, scratch, &mut self.y)?;
        ensure_finite("true-field measurement", &self.y[..])?;
        self.correct(controller, gain, single, dm)
    }

    /// Least squares and DM command from the last measurement.
    fn correct<S: DataMut<Elem = f64>>(
        &mut self,
        controller: &Calibration,
        gain: f64,
        single: Option<&scc::ReconstructorF32>,
        dm: &mut ArrayBase<S, Ix2>,
    ) -> Result<()> {
        controller.coefficients_into(&self.y, gain, single, &mut self.coefficients)?;
        ensure_finite("DM coefficients", &self.coefficients[..])?;
        self.synthesis.phase_into(
            &self.coefficients,
            &mut self.synthesis_scratch,
            &mut self.delta,
        )?;
        *dm += &self.delta;
        ensure_finite("DM command", &*dm)?;
        Ok(())
    }

    /// Measures `I-` (paper eq. 1-3) from `frame` at the extractor's dark-hole pixels, the
    /// first half of [`CorrectionStep::apply`]; errors name the first non-finite stage.
    pub fn measure<'a>(
        &mut self,
        extractor: &Extractor,
        frame: impl AsArray<'a, f64, Ix2>,
    ) -> Result<()> {
        let frame = frame.into();
        ensure_finite("SCC frame", &frame)?;
        extractor.measure(frame, &mut self.measure_scratch, &mut self.y)?;
        ensure_finite("I- measurement", &self.y[..])?;
        Ok(())
    }

    /// The last `I-` measurement (real parts then imaginary parts, one per dark-hole pixel).
    pub fn measurement(&self) -> &[f64] {
        &self.y
    }

    /// The last least-squares coefficients (one per mode, gain applied).
    pub fn coefficients(&self) -> &[f64] {
        &self.coefficients
    }
}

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
    let (mut ctrl, status, rate) = cached_calibration(c, &s, &ex, preloaded, progress)?;
    let calibration_s = tc.elapsed().as_secs_f64();
    // Iterations.
    let mut dm = zero.clone();
    let mut iterations = vec![IterationContrast {
        iteration: 0,
        contrast: raw,
    }];
    let mut after = before.clone();
    let mut after_first = before.clone();
    // The correction step's buffers, made once: the DM synthesis with the modes' exponentials.
    let dm_synthesis = super::calibration::command_synthesis(
        c.dm,
        c.phase_rad(c.control.reference_amplitude_nm),
        &s,
    )?;
    let mut step = CorrectionStep::with_dm(&ex, &ctrl, s.model.grid(), dm_synthesis);
    // The perfect estimator (`field_estimator = "perfect"`): the true field at the pixels.
    let truth = match c.field_estimator {
        FieldEstimator::Perfect => Some(TrueField::new(&s.model, ex.pixels())?),
        FieldEstimator::Scc => None,
    };
    let mut truth_scratch = truth.as_ref().map(|t| t.make_scratch(&s.model));
    let mut step_times = Vec::with_capacity(c.control.iterations);
    // The SCC frame and the image buffers, made once and reused by every iteration.
    let mut images = s.model.make_image_scratch();
    let mut scc_image = Array2::zeros((s.model.image_size(), s.model.image_size()));
    let mut single = (c.control.precision == FloatPrecision::F32).then(|| ctrl.solution.to_f32());
    // The SCC frame of the entrance field for `dm` (photon noise drawn for `iteration`).
    let frame = |dm: &Array2<f64>, iteration, images: &mut ImageScratch, out: &mut Array2<f64>| {
        let e = s.optics.entrance(Aberrated::Truth, plate, dm)?;
        s.model.image_with_scratch(&e, true, images, out)?;
        add_noise(out, &c.photon_noise, s.peak, iteration);
        Result::Ok(())
    };
    let mut estimate_before = None;
    for it in 1..=c.control.iterations {
        if it > 1 && c.control.recalibrate {
            // Linearise around the current field: the current DM command on top of what the
            // first calibration knew (`control.calibration`).
            let e0 = s.optics.entrance(Aberrated::Known, plate, &dm)?;
            ctrl.solution = calibrate(&c.calibration_settings(), &s, &ex, e0, &NoProgress)?.0;
            single = single.map(|_| ctrl.solution.to_f32());
        }
        // The simulated SCC frame (what the camera would deliver; not part of the step).
        let tf = Instant::now();
        frame(&dm, it, &mut images, &mut scc_image)?;
        let frame_s = tf.elapsed().as_secs_f64();
        // The correction step: I- from the frame, least squares, DM command.
        let tk = Instant::now();
        if let (Some(t), Some(ts)) = (&truth, truth_scratch.as_mut()) {
            let e = s.optics.entrance(Aberrated::Truth, plate, &dm)?;
            let gain = c.control.gain;
            step.apply_true_field(t, ts, &s.model, &e, &ctrl, gain, single.as_ref(), &mut dm)?;
        } else {
            step.apply(
                &ex,
                &ctrl,
                c.control.gain,
                single.as_ref(),
                &scc_image,
                &mut dm,
            )?;
        }
        let correction_s = tk.elapsed().as_secs_f64();
        if it == 1 && complex_fields {
            estimate_before = Some(estimate_image(&ex, step.measurement(), &s));
        }
        // The science image (hole closed), for the report.
        let ts = Instant::now();
        after = science(&dm, plate, &mut images)?;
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
        frame(&dm, c.control.iterations + 1, &mut images, &mut scc_image)?;
        step.measure(&ex, &scc_image)?;
        let estimate_after = estimate_image(&ex, step.measurement(), &s);
        Some(ComplexFields {
            estimate_before: estimate_before.unwrap_or_else(|| estimate_after.clone()),
            estimate_after,
            field_after: science_field(
                &s,
                &s.optics.entrance(Aberrated::Truth, plate, &dm)?,
                &mut images,
            )?,
        })
    } else {
        None
    };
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
