//! The options of `snwfc scc` that the README's section 3 quotes (paper section 3 and "beyond
//! the paper"), each run at `configs/scc-small.toml`'s size (64-px GPI pupil, 256^2 image,
//! 16 x 16 DM: a fraction of a second per calibration) and each asserting a physical property;
//! and the non-finite guards of the correction path, each reached by injecting NaN or infinity.

use ndarray::Array2;
use num_complex::Complex64;
use scc::{Calibration, Method, Reconstructor, Regularisation};
use snwfc::super_nyquist::{run, science_image, setup, CorrectionStep, NoProgress, SccConfig};

/// `configs/scc-small.toml` as a library config (no cache: each run calibrates).
fn small() -> SccConfig {
    let mut c = SccConfig::small();
    c.cache.enabled = false;
    c
}

/// Photon noise at a huge photon count tends to the noiseless run: the relative Poisson noise
/// of a pixel with `N` photons is `1/sqrt(N)`, so the change of the corrected contrast falls
/// with the flux, as `1/sqrt(flux)` once the correction is linear in the noise: from 1e12 to
/// 1e16 peak photons (1e-8 relative noise at the peak, the dark hole's pixels still holding
/// ~1e9) it falls at least 50 times (100 expected; one noise realisation each, hence the
/// factor 2), to about 1e-3 relative.
#[test]
fn physics_photon_noise_tends_to_the_noiseless_result_at_high_flux() {
    let c = small();
    let clean = run(&c, &NoProgress).unwrap().summary.corrected_contrast;
    let mut change = Vec::new();
    for photons in [1e8, 1e12, 1e16] {
        let mut n = c.clone();
        n.photon_noise.enabled = true;
        n.photon_noise.peak_photons = photons;
        let noisy = run(&n, &NoProgress).unwrap().summary.corrected_contrast;
        let d = (noisy / clean - 1.0).abs();
        eprintln!("{photons:e} peak photons: corrected {noisy:e} vs noiseless {clean:e} ({d:e})");
        change.push(d);
    }
    assert!(change[0] > change[1] && change[1] > change[2], "{change:?}");
    assert!(change[2] < change[1] / 50.0, "{change:?}");
}

/// Several iterations, without and with recalibration: the loop is causal (iteration 1 is the
/// one-iteration run, bit for bit, and recalibration starts at iteration 2, so it leaves
/// iteration 1 alone), and recalibrating around the corrected command changes what the second
/// iteration does.
#[test]
fn physics_iterations_and_recalibration() {
    let c = small();
    let one = run(&c, &NoProgress).unwrap().summary;
    let mut three = c.clone();
    three.control.iterations = 3;
    let plain = run(&three, &NoProgress).unwrap().summary;
    three.control.recalibrate = true;
    let recal = run(&three, &NoProgress).unwrap().summary;
    let seq = |s: &snwfc::super_nyquist::SccSummary| -> Vec<f64> {
        s.iterations.iter().map(|i| i.contrast).collect()
    };
    eprintln!(
        "one {:?}\nplain {:?}\nrecalibrated {:?}",
        seq(&one),
        seq(&plain),
        seq(&recal)
    );
    assert_eq!(plain.iterations.len(), 4);
    assert_eq!(seq(&plain)[..2], seq(&one)[..]);
    assert_eq!(seq(&recal)[..2], seq(&one)[..]);
    assert!(plain.corrected_contrast < plain.raw_contrast);
    assert_ne!(seq(&recal)[2], seq(&plain)[2]);
}

/// `control.calibration` (full against unaberrated): the interaction matrix depends on the field it is taken
/// around only at second order in the aberrations, so for 0.2 nm of phase and no amplitude
/// error the two calibrations give the same corrected contrast to 1%; at the small config's
/// 20 nm and 1% amplitude the SCC reference (starlight diffracted by the mask) changes and the
/// two differ (README: gain 2.0 without, 3.0 with, at the paper's size).
#[test]
fn physics_calibration_without_aberrations_matters_only_beyond_the_linear_regime() {
    for (phase_nm, amplitude, same) in [(0.2, 0.0, true), (20.0, 0.01, false)] {
        let mut c = small();
        c.aberrations.phase_rms_nm = phase_nm;
        c.aberrations.amplitude_rms = amplitude;
        c.control.calibration = snwfc::super_nyquist::CalibrationModel::Full;
        let with = run(&c, &NoProgress).unwrap().summary.corrected_contrast;
        c.control.calibration = snwfc::super_nyquist::CalibrationModel::Unaberrated;
        let without = run(&c, &NoProgress).unwrap().summary.corrected_contrast;
        let d = (with / without - 1.0).abs();
        eprintln!("{phase_nm} nm: corrected {with:e} (with) vs {without:e} (without): {d:e}");
        if same {
            assert!(d < 0.01, "{phase_nm} nm: {d:e}");
        } else {
            assert!(d > 0.05, "{phase_nm} nm: {d:e}");
        }
    }
}

/// Reference weighting (`control.weighting = "reference"`): a weighted least squares has the
/// same solution as the unweighted one when the measurement lies in the range of the
/// interaction matrix; with the run's measurement (which does not) it changes the correction,
/// and the correction still gains.
#[test]
fn physics_reference_weighting() {
    let c = small();
    let plain = run(&c, &NoProgress).unwrap().summary;
    let mut w = c.clone();
    w.control.weighting = snwfc::super_nyquist::Weighting::Reference;
    let weighted = run(&w, &NoProgress).unwrap().summary;
    eprintln!(
        "gain {} unweighted, {} weighted by the reference",
        plain.gain, weighted.gain
    );
    assert_eq!(weighted.raw_contrast, plain.raw_contrast);
    assert_ne!(weighted.corrected_contrast, plain.corrected_contrast);
    assert!(weighted.gain > 1.0, "gain {}", weighted.gain);
    // The exact, consistent case on a small matrix: y = M c0, tiny Tikhonov damping.
    let (rows, cols) = (12, 4);
    let data: Vec<f64> = (0..rows * cols)
        .map(|k| ((k * 7 + 3) % 11) as f64 - 5.0 + 0.1 * k as f64)
        .collect();
    let m = scc::InteractionMatrix::from_responses(rows, cols, data).unwrap();
    let c0 = [0.3, -1.2, 0.7, 2.0];
    let y = m.apply(&c0).unwrap();
    let reg = Regularisation::Tikhonov { alpha: 1e-12 };
    let weights: Vec<f64> = (0..rows).map(|k| 0.2 + k as f64).collect();
    for sol in [
        Reconstructor::new(&m, reg, Method::NormalEquations).unwrap(),
        Reconstructor::weighted(&m, reg, Method::NormalEquations, &weights).unwrap(),
    ] {
        let got = sol.apply(&y).unwrap();
        for (g, e) in got.iter().zip(&c0) {
            assert!((g - e).abs() < 1e-8, "{got:?} vs {c0:?}");
        }
    }
}

/// The pieces of one correction step for the small config, around the unaberrated pupil: the
/// setup, its extractor, the SCC frame of the unaberrated entrance field (hole open), and the
/// `I-` that frame gives (through a step with a zero solution).
struct Step {
    s: snwfc::super_nyquist::Setup,
    ex: scc::Extractor,
    frame: Array2<f64>,
    y: Vec<f64>,
}

fn controller(s: &snwfc::super_nyquist::Setup, meas: usize, data: Vec<f64>) -> Calibration {
    let modes = s.modes.len();
    Calibration {
        modes: s.modes.clone(),
        amplitude_rad: 0.08,
        solution: Reconstructor::from_parts(
            modes,
            meas,
            data,
            vec![1.0; modes],
            modes,
            Regularisation::Tikhonov { alpha: 1e-3 },
        )
        .unwrap(),
    }
}

fn step() -> Step {
    let s = setup(&small()).unwrap();
    let ex = s.model.extractor(&s.control).unwrap();
    let frame = s.model.image(&s.model.entrance(), true).unwrap() / s.peak;
    let meas = 2 * ex.pixels().len();
    let ctrl = controller(&s, meas, vec![0.0; s.modes.len() * meas]);
    let mut st = CorrectionStep::new(&ex, &ctrl, s.model.grid());
    let mut dm = Array2::zeros(s.pupil.dim());
    st.apply(&ex, &ctrl, 1.0, None, &frame, &mut dm).unwrap();
    let y = st.measurement().to_vec();
    assert!(y.iter().any(|v| *v != 0.0));
    Step { s, ex, frame, y }
}

/// Runs one step and returns the error message, which must name `stage`.
fn fails_at(p: &Step, ctrl: &Calibration, frame: &Array2<f64>, dm: &mut Array2<f64>, stage: &str) {
    let mut st = CorrectionStep::new(&p.ex, ctrl, p.s.model.grid());
    let e = st
        .apply(&p.ex, ctrl, 1.0, None, frame, dm)
        .expect_err("a non-finite stage must fail");
    let msg = e.to_string();
    assert!(msg.contains(stage), "expected stage '{stage}' in: {msg}");
}

/// Each non-finite guard of the correction step is reached, and its error names the stage:
/// a NaN in the SCC frame; a finite frame near `f64::MAX` whose `I-` overflows; a finite `I-`
/// (the frame x 1e200) against a solution of `+-f64::MAX` entries, whose coefficients
/// overflow; finite coefficients of about 1e300 added to a DM command at `f64::MAX`, which
/// overflows. And a NaN in the entrance field reaches the science image's guard.
#[test]
fn non_finite_values_are_caught_at_each_stage_of_the_correction() {
    let p = step();
    let meas = p.y.len();
    let modes = p.s.modes.len();
    let zero_ctrl = controller(&p.s, meas, vec![0.0; modes * meas]);
    let flat = Array2::zeros(p.s.pupil.dim());
    // SCC frame.
    let mut nan = p.frame.clone();
    nan[[7, 9]] = f64::NAN;
    fails_at(&p, &zero_ctrl, &nan, &mut flat.clone(), "SCC frame");
    // I- measurement: finite pixels whose Fourier sums overflow.
    let huge = p.frame.mapv(|_| f64::MAX / 4.0);
    fails_at(&p, &zero_ctrl, &huge, &mut flat.clone(), "I- measurement");
    // DM coefficients: I- finite (frame x 1e200), solution rows sign(y) f64::MAX.
    let big = &p.frame * 1e200;
    let signs: Vec<f64> = (0..modes)
        .flat_map(|_| p.y.iter().map(|v| f64::MAX.copysign(*v)))
        .collect();
    fails_at(
        &p,
        &controller(&p.s, meas, signs),
        &big,
        &mut flat.clone(),
        "DM coefficients",
    );
    // DM command: with the frame x 1e100 (I- is linear in it), each row y 1e300 / |y|^2, so
    // every coefficient is about -1e300 (finite), added to a command already at f64::MAX
    // (steps above its rounding unit, 2e292, overflow).
    let y_big: Vec<f64> = p.y.iter().map(|v| v * 1e100).collect();
    let norm2: f64 = y_big.iter().map(|v| v * v).sum();
    let rows: Vec<f64> = (0..modes)
        .flat_map(|_| y_big.iter().map(move |v| v * (1e300 / norm2)))
        .collect();
    let mut at_max = flat.mapv(|_: f64| f64::MAX);
    let frame_big = &p.frame * 1e100;
    fails_at(
        &p,
        &controller(&p.s, meas, rows),
        &frame_big,
        &mut at_max,
        "DM command",
    );
    // Science image.
    let mut e = p.s.model.entrance();
    let (r, c) = (p.s.pupil.nrows() / 2, p.s.pupil.ncols() / 2);
    e[[r, c]] = Complex64::new(f64::NAN, 0.0);
    let msg = science_image(&p.s, &e).unwrap_err().to_string();
    assert!(msg.contains("science image"), "{msg}");
}
