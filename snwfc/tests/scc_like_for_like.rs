//! Section 3 like for like: the paper's contrast normalisation ("the peak value in the initial
//! non-coronagraphic image"), the calibration models and their split of the aberrations into a
//! static and a residual part, and the cost-of-control numbers of the summary.
//!
//! Physics checks: the normalisation peak against a direct sum over the pupil (the on-axis
//! amplitude of the non-coronagraphic image) and against `J0(a)^2` times the aberrations'
//! Strehl ratio; the split's limits and its statistics; the DM stroke of a pure sine; the
//! DM-band rms without the Zernike removal equal to the configured rms (the normalisation's
//! band). Identity checks: what each calibration model puts in the cache key.

use ndarray::Array2;
use num_complex::Complex64;
use optics_core::bessel::j0;
use optics_core::weighted_rms;
use optics_core::{Operator, Wavefront};
use snwfc::super_nyquist::{
    aberration_parts, dm_stroke_nm_surface, normalisation_peak, run, setup, Aberrated,
    CalibrationModel, NoProgress, Normalisation, SccConfig,
};

fn small() -> SccConfig {
    let mut c = SccConfig::small();
    c.cache.enabled = false;
    c
}

/// The on-axis amplitude of the non-coronagraphic image (mask removed, hole closed) of the
/// entrance field: `sum E x apodizer x stop` over the entrance grid (the SCC's stop is on it).
fn on_axis(s: &snwfc::super_nyquist::Setup, e: &Array2<Complex64>) -> f64 {
    let apod = s.model.apodizer();
    let stop = s.model.lyot_stop();
    let sum: Complex64 = ndarray::Zip::from(e)
        .and(apod)
        .and(stop)
        .fold(Complex64::default(), |acc, e, a, t| acc + e * a * t);
    sum.norm_sqr()
}

fn entrance(
    s: &snwfc::super_nyquist::Setup,
    c: &SccConfig,
    aberrated: Aberrated,
    plate: bool,
) -> Array2<Complex64> {
    let zero = Array2::zeros(s.pupil.dim());
    let flat = Wavefront::flat(*s.model.grid(), c.wavelength_m.get()).unwrap();
    s.optics
        .pupil_optics(aberrated, plate, &zero)
        .unwrap()
        .forward(&flat)
        .unwrap()
        .into_field()
}

/// The initial peak over the unaberrated one: equal to the direct on-axis sums (the peak of
/// the non-coronagraphic image is on axis: the Zernike removal takes out the tilt), and close
/// to `J0(a)^2 x S` with `a` the plate's phase amplitude and `S` the aberrations' Strehl
/// ratio through the apodizer and stop: the plate's first orders take `1 - J0(a)^2` of the
/// on-axis light whatever the aberrations, up to the aberrations' own power at the plate's
/// frequency (the cross term), which the -2 law makes small at 1.1 N_act cycles per D.
#[test]
fn physics_normalisation_is_the_initial_non_coronagraphic_peak() {
    let c = small();
    let s = setup(&c).unwrap();
    let unaberrated = on_axis(&s, &entrance(&s, &c, Aberrated::Unaberrated, false));
    let initial = on_axis(&s, &entrance(&s, &c, Aberrated::Truth, true));
    let aberrated = on_axis(&s, &entrance(&s, &c, Aberrated::Truth, false));
    let plate_only = on_axis(&s, &entrance(&s, &c, Aberrated::Unaberrated, true));
    let a = 2.0 * std::f64::consts::PI * c.phase_plate.amplitude_nm * 1e-9 / c.wavelength_m.get();
    let (ratio_direct, strehl) = (initial / unaberrated, aberrated / unaberrated);
    let summary = run(&c, &NoProgress).unwrap().summary;
    let ratio = summary.normalisation.initial_over_unaberrated;
    eprintln!(
        "initial / unaberrated peak {ratio} (direct sums {ratio_direct}); J0(a)^2 = {}, \
         plate alone {}, Strehl {strehl}",
        j0(a).powi(2),
        plate_only / unaberrated
    );
    assert_eq!(summary.normalisation.kind, "initial");
    assert!(
        (ratio / ratio_direct - 1.0).abs() < 1e-9,
        "{ratio} vs {ratio_direct}"
    );
    // The plate alone on a finite pupil: J0(a)^2 to the pupil's edge effects (the pupil and
    // apodizer average the sine over a finite number of cycles: 1e-7 measured). With the
    // aberrations, the cross term (their power near the plate's frequency) is 3e-4 here.
    assert!((plate_only / unaberrated / j0(a).powi(2) - 1.0).abs() < 1e-5);
    assert!((ratio / (j0(a).powi(2) * strehl) - 1.0).abs() < 1e-3);
    // Through the model's own propagation, with the aberrations and the plate off the peak is
    // `SccModel::reference_peak` (the unaberrated normalisation).
    let mut off = c.clone();
    off.aberrations.phase_rms_nm = 0.0;
    off.aberrations.amplitude_rms = 0.0;
    off.phase_plate.enabled = false;
    let s_off = setup(&off).unwrap();
    let p = normalisation_peak(Normalisation::Initial, &s_off).unwrap();
    let reference = s_off.model.reference_peak().unwrap();
    assert!((p / reference - 1.0).abs() < 1e-12, "{p} vs {reference}");
}

/// The unaberrated normalisation divides by the larger, plate-free peak: every contrast of the
/// run scales by the peak ratio and the gains do not move.
#[test]
fn physics_normalisation_scales_the_contrasts_by_the_peak_ratio() {
    let c = small();
    let initial = run(&c, &NoProgress).unwrap().summary;
    let old = SccConfig {
        normalisation: Normalisation::Unaberrated,
        ..c
    };
    let unaberrated = run(&old, &NoProgress).unwrap().summary;
    let r = initial.normalisation.initial_over_unaberrated;
    assert_eq!(unaberrated.normalisation.initial_over_unaberrated, r);
    for (a, b) in [
        (initial.raw_contrast, unaberrated.raw_contrast),
        (initial.corrected_contrast, unaberrated.corrected_contrast),
        (
            initial.raw_contrast_without_plate,
            unaberrated.raw_contrast_without_plate,
        ),
        (
            initial.cost.sub_nyquist_after,
            unaberrated.cost.sub_nyquist_after,
        ),
    ] {
        assert!((b / (a * r) - 1.0).abs() < 1e-9, "{b:e} vs {a:e} x {r}");
    }
    assert!((initial.gain / unaberrated.gain - 1.0).abs() < 1e-9);
}

/// The split of the aberrations: `static_fraction = 1` is the full screen and 0 none, bit for
/// bit; at 0.5 the static part carries half the target's power and is uncorrelated with the
/// residual, pooled over 64 seeds (sums of powers and cross products over the seeds: one
/// seed's power of a -2 law screen is dominated by its few lowest frequencies and spreads by
/// tens of percent, its out-of-band part not being normalised, so a mean of per-seed ratios
/// is biased; the pooled ratio of 64 seeds spreads by about 0.04, the bounds are 0.1).
#[test]
fn physics_static_split_limits_and_statistics() {
    let mut c = small();
    c.control.calibration = CalibrationModel::Static;
    let s = setup(&c).unwrap();
    c.control.static_fraction = 1.0;
    let one = aberration_parts(&c, &s).unwrap();
    assert_eq!(one.static_phase, one.phase);
    assert_eq!(one.static_amplitude, one.amplitude);
    c.control.static_fraction = 0.0;
    let none = aberration_parts(&c, &s).unwrap();
    assert!(none.static_phase.iter().all(|v| *v == 0.0));
    assert!(none.static_amplitude.iter().all(|v| *v == 0.0));
    c.control.static_fraction = 0.5;
    let (mut ss, mut tt, mut rr, mut sr) = (0.0, 0.0, 0.0, 0.0);
    for seed in 1..=64u64 {
        c.aberrations.seed = seed;
        let ab = aberration_parts(&c, &s).unwrap();
        let residual = &ab.phase - &ab.static_phase;
        let w = &s.pupil;
        let dot = |x: &Array2<f64>, y: &Array2<f64>| -> f64 {
            ndarray::Zip::from(x)
                .and(y)
                .and(w)
                .fold(0.0, |acc, x, y, w| acc + w * x * y)
        };
        ss += dot(&ab.static_phase, &ab.static_phase);
        tt += dot(&ab.phase, &ab.phase);
        rr += dot(&residual, &residual);
        sr += dot(&ab.static_phase, &residual);
        // Both parts are Zernike-free like the target (the removal is linear).
        assert!(weighted_rms(&ab.static_phase, w) > 0.0);
    }
    let (power, corr) = (ss / tt, sr / (ss * rr).sqrt());
    eprintln!(
        "static part: pooled power fraction {power}, pooled correlation with the residual {corr}"
    );
    assert!((power - 0.5).abs() < 0.1, "power fraction {power}");
    assert!(corr.abs() < 0.1, "correlation {corr}");
}

/// What each calibration model puts in the cache key: (a) is seed-free, (b) depends on the
/// seed and the static fraction, (c) on the seed only; the normalisation is not in any.
#[test]
fn each_calibration_model_has_its_own_cache_key() {
    let key = |m: CalibrationModel, seed: u64, f: f64, n: Normalisation| {
        let mut c = small();
        c.control.calibration = m;
        c.aberrations.seed = seed;
        c.control.static_fraction = f;
        c.normalisation = n;
        c.calibration_key().file_name()
    };
    let init = Normalisation::Initial;
    let (a, b, f) = (
        CalibrationModel::Unaberrated,
        CalibrationModel::Static,
        CalibrationModel::Full,
    );
    assert_eq!(key(a, 1, 0.5, init), key(a, 2, 0.3, init));
    assert_ne!(key(a, 1, 0.5, init), key(b, 1, 0.5, init));
    assert_ne!(key(b, 1, 0.5, init), key(f, 1, 0.5, init));
    assert_ne!(key(b, 1, 0.5, init), key(b, 2, 0.5, init));
    assert_ne!(key(b, 1, 0.5, init), key(b, 1, 0.3, init));
    assert_ne!(key(f, 1, 0.5, init), key(f, 2, 0.5, init));
    assert_eq!(key(f, 1, 0.5, init), key(f, 1, 0.3, init));
    for m in [a, b, f] {
        assert_eq!(
            key(m, 1, 0.5, init),
            key(m, 1, 0.5, Normalisation::Unaberrated)
        );
    }
}

/// The removed `calibrate_with_aberrations` is rejected with a line naming its replacement.
#[test]
fn the_removed_boolean_names_the_new_key() {
    let mut c = small();
    c.control.calibrate_with_aberrations = Some(true);
    let e = c.validate().unwrap_err().to_string();
    assert!(
        e.contains("control.calibration") && e.contains("full"),
        "{e}"
    );
    assert!(!e.contains('\n'), "{e}");
}

/// The DM stroke of a pure sine of `A` radians of wavefront across many cycles of the pupil:
/// rms `A / sqrt 2` and peak `A`, in nm of surface (`A lambda / (4 pi)`).
#[test]
fn physics_dm_stroke_of_a_sine() {
    let c = small();
    let s = setup(&c).unwrap();
    let n = s.pupil.nrows();
    let a = 0.3;
    let cycles = 10.5;
    let dm = Array2::from_shape_fn((n, n), |(_, col)| {
        a * (2.0 * std::f64::consts::PI * cycles * col as f64 / n as f64).sin()
    });
    let (rms, peak) = dm_stroke_nm_surface(&s, &dm);
    let scale = a * c.wavelength_m.get() * 1e9 / (4.0 * std::f64::consts::PI);
    eprintln!("sine: rms {rms} nm, peak {peak} nm (A = {scale} nm of surface)");
    // Over the pupil's disc the sine's mean and mean square differ from one period's by the
    // partial cycles at the edge: a few parts in a hundred at 10 cycles across.
    assert!(
        (rms / (scale / 2f64.sqrt()) - 1.0).abs() < 0.03,
        "rms {rms}"
    );
    assert!((peak / scale - 1.0).abs() < 0.03, "peak {peak}");
}

/// The DM-band rms after the Zernike removal: without the removal it is the configured rms
/// (the screen is normalised in that band); the removal lowers it; without the plate the
/// sub-Nyquist region is the scored dark hole, so its contrast is the raw one.
#[test]
fn physics_band_rms_and_sub_nyquist_region() {
    let mut c = small();
    let s = setup(&c).unwrap();
    let after = aberration_parts(&c, &s).unwrap().band_rms_after_zernikes_nm;
    c.aberrations.zernikes_removed = 0;
    let before = aberration_parts(&c, &s).unwrap().band_rms_after_zernikes_nm;
    eprintln!("DM-band rms {before} nm before the Zernike removal, {after} nm after");
    assert!(
        (before / c.aberrations.phase_rms_nm - 1.0).abs() < 1e-9,
        "{before}"
    );
    assert!(after < before && after > 0.0);
    let mut no_plate = small();
    no_plate.phase_plate.enabled = false;
    let r = run(&no_plate, &NoProgress).unwrap().summary;
    assert_eq!(r.cost.sub_nyquist_before, r.raw_contrast);
    assert_eq!(r.cost.sub_nyquist_after, r.corrected_contrast);
}
