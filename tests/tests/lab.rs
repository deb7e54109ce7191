//! Reproduction of the paper's lab result (section 2.3) with the simulated bench.

use optics_core::bessel::j0;
use snwfc::lab::{run, LabConfig};

/// The simulated lab nulling reaches the camera noise floor at the point of interest within a
/// few phase iterations.
///
/// Physics checks, and why each tolerance:
/// - The noise floor is the calibrated pixel's noise over the peak pixel's electrons. Written
///   here from the camera model's parts: a calibrated pixel is `raw - master`, with variance
///   `sky + read^2` for the frame and `(sky + read^2) / n` for the master of `n` frames
///   (`sky` = background + dark); the peak pixel holds `flux pi / (4 q^2)` electrons for a
///   clear circular pupil at `q` pixels per lambda/D (Parseval: on-axis intensity `A^2 / N^2`,
///   total `A`), times `J0(a)^2` for each of the three waves (Jacobi-Anger). Within 1%: the
///   grey pupil's area differs from `pi/4 p^2` by ~1e-4, and the three waves' cross term
///   (`k_spot - k_speckle + k_anti = 0`, `J1^3` ~ 1e-3 of the `J0^3` field) lands on the axis.
///   (Its *value*, 4.7e-4, is a calibration to the paper's order, not a prediction: the camera's
///   flux, read noise and background are not in the paper; the README says so.)
/// - The floor measured in the calibrated image's corners agrees with the model within 20%
///   (a sample standard deviation of the corner pixels).
/// - The final noisy pixel is a noise draw around the noiseless truth: within 4 sigma of it
///   (sigma = the floor: the truth is far below it, so the pixel's photon noise is negligible
///   against the read and sky noise), and the noiseless truth is below the floor (the null is
///   real, not noise). This replaces a check against 3x the paper's 5.6e-4, 73x above the
///   value.
/// - Reaching the floor is not free: at a wrong phase the point is 5x above it.
/// - The achieved DM amplitudes within 10% of the requests for the spot and the anti-speckle on
///   the 97-actuator DM, and within 25% for the small speckle: the fitting error of the two big
///   waves leaks into the speckle's projection (measured: +7% with spot + speckle, +16% with the
///   three waves); the anti-speckle amplitude (the exact cancellation of the *achieved*
///   amplitudes, so it inherits that +7%) within 15% of the paper's 88 nm read as wavefront.
#[test]
fn physics_lab_nulling_reaches_the_noise_floor() {
    let cfg = LabConfig::paper();
    let res = run(&cfg).unwrap();
    let s = &res.summary;
    eprintln!("{}", serde_json::to_string_pretty(s).unwrap());
    let cam = &cfg.camera;
    let sky = cam.background_e + cam.dark_e;
    let n = cam.calibration_frames as f64;
    let sigma = ((sky + cam.read_noise_e.powi(2)) * (1.0 + 1.0 / n)).sqrt();
    let waves = j0(cfg.spot.amplitude_rad).powi(2)
        * j0(cfg.speckle.amplitude_rad).powi(2)
        * j0(s.anti_speckle.amplitude_rad).powi(2);
    let peak =
        cam.flux_photons * std::f64::consts::PI / (4.0 * (cam.beam_ratio as f64).powi(2)) * waves;
    let floor = sigma / peak;
    eprintln!(
        "noise floor {:.4e}, independent {floor:.4e}",
        s.noise_floor_contrast
    );
    assert!(
        (s.noise_floor_contrast / floor - 1.0).abs() < 0.01,
        "model floor {} vs {floor}",
        s.noise_floor_contrast
    );
    assert!(
        (s.noise_floor_measured_contrast / s.noise_floor_contrast - 1.0).abs() < 0.2,
        "measured floor {} vs model {}",
        s.noise_floor_measured_contrast,
        s.noise_floor_contrast
    );
    let worst = res
        .scan
        .iter()
        .map(|p| p.contrast_pixel)
        .fold(f64::MIN, f64::max);
    assert!(
        worst > 5.0 * s.noise_floor_contrast,
        "brightest scan point {worst}"
    );
    assert!(s.reached_noise_floor);
    let draw = s.final_contrast.pixel - s.final_contrast_noiseless.pixel;
    assert!(
        draw.abs() < 4.0 * s.noise_floor_contrast,
        "noisy pixel {} vs noiseless {}: {} sigma",
        s.final_contrast.pixel,
        s.final_contrast_noiseless.pixel,
        draw / s.noise_floor_contrast
    );
    assert!(s.final_contrast_noiseless.pixel < s.noise_floor_contrast);
    let a = &s.control.achieved_amplitude_nm;
    let r = &s.control.requested_amplitude_nm;
    for (got, want, tol) in [
        (a.spot, r.spot, 0.1),
        (a.speckle, r.speckle, 0.25),
        (a.anti_speckle, r.anti_speckle, 0.1),
    ] {
        assert!(
            (got / want - 1.0).abs() < tol,
            "achieved {got} nm vs {want} nm"
        );
    }
    // 88 nm read as wavefront; 88 nm of surface would be 176 nm of wavefront, twice this.
    assert!(
        (s.anti_speckle.amplitude_nm / 88.0 - 1.0).abs() < 0.15,
        "{}",
        s.anti_speckle.amplitude_nm
    );
    // The loop converged on the three waves.
    let rr = &s.control.residual_slope_rms;
    assert!(rr[rr.len() - 1] < rr[0] / 100.0, "{rr:?}");
}

/// Same seed, same numbers; another seed, other noise.
#[test]
fn lab_run_is_seeded() {
    let mut cfg = LabConfig::paper();
    cfg.scan.max_phase_iterations = 1;
    cfg.camera.pupil_pixels = 64;
    let a = run(&cfg).unwrap();
    let b = run(&cfg).unwrap();
    assert_eq!(a.after, b.after);
    assert_eq!(a.scan, b.scan);
    cfg.seed = 2;
    let c = run(&cfg).unwrap();
    assert_ne!(a.after, c.after);
}

/// When the phase iterations end above the floor, amplitude (fudge-factor) iterations follow at
/// the best phase, and they never make the figure of merit worse than the phase scan's best.
#[test]
fn amplitude_iterations_follow_when_the_floor_is_not_reached() {
    let mut cfg = LabConfig::paper();
    cfg.camera.pupil_pixels = 64;
    cfg.scan.max_phase_iterations = 1;
    // With the centre origin the speckle adds to the star's Airy ring at the point of interest
    // (initial contrast ~4e-3) and one phase iteration cannot reach the floor.
    cfg.origin = snwfc::null::OriginChoice::Centre;
    let res = run(&cfg).unwrap();
    let s = &res.summary;
    assert_eq!(s.phase_iterations, 1);
    assert!(s.initial_contrast.point > 5.0 * s.noise_floor_contrast);
    assert!((1..=cfg.scan.max_fudge_iterations).contains(&s.fudge_iterations));
    assert_eq!(
        res.fudge_scan.len(),
        s.fudge_iterations * cfg.scan.fudge_points.get()
    );
    // Stopping early means the floor was reached by an amplitude iteration.
    assert!(s.fudge_iterations == cfg.scan.max_fudge_iterations || s.reached_noise_floor);
    let best_phase = res
        .scan
        .iter()
        .map(|p| p.contrast_pixel)
        .fold(f64::MAX, f64::min);
    let best_fudge = res.fudge_scan.iter().map(|r| r[1]).fold(f64::MAX, f64::min);
    assert!(best_fudge <= best_phase || (s.fudge_factor - 1.0).abs() < 1e-12);
}
