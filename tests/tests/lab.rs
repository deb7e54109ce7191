//! Reproduction of the paper's lab result (section 2.3) with the simulated bench (issue 3).

use snwfc::lab::{run, LabConfig};

/// The simulated lab nulling reaches the camera noise floor at the point of interest within a
/// few phase iterations, with a final contrast of the paper's order.
///
/// Tolerances and why:
/// - The noise floor itself is a **calibration**: the camera's flux, read noise and background
///   are not in the paper, and the defaults are chosen so the model's per-pixel floor is of the
///   paper's order (4.7e-4). The test checks that floor lies within a factor 2 of 5.6e-4, so a
///   change of the detector model that moves it is caught.
/// - What is *not* calibrated: that the loop writes the three waves well enough, and that the
///   noisy coarse-to-fine phase scan gets the point of interest down to the floor within
///   at most 3 phase iterations (the paper: 2) from an initial speckle several times brighter.
/// - Final contrast: the noisy pixel at the best phase is a noise draw around a small true
///   value, so it is checked in absolute value against 3x the paper's 5.6e-4, and the
///   noiseless truth at the point must be below the floor (the null is real, not noise).
/// - The achieved DM amplitudes must be within 10% of the requests for the spot and the
///   anti-speckle on the 97-actuator DM, and within 25% for the small speckle: the fitting error
///   of the two big waves leaks into the speckle's projection (measured: +7% with spot +
///   speckle, +16% with the three waves). That leak is part of what the camera sees and the scan
///   corrects; and the anti-speckle amplitude (the exact cancellation of the *achieved*
///   amplitudes, so it inherits that +7%) within 15% of 88 nm read as wavefront.
#[test]
fn lab_nulling_reaches_the_noise_floor_like_the_paper() {
    let res = run(&LabConfig::paper()).unwrap();
    let s = &res.summary;
    eprintln!("{}", serde_json::to_string_pretty(s).unwrap());
    let paper = 5.6e-4;
    assert!(s.noise_floor_contrast > paper / 2.0 && s.noise_floor_contrast < paper * 2.0);
    // The measured floor of the calibrated image agrees with the model within 20%.
    assert!(
        (s.noise_floor_measured_contrast / s.noise_floor_contrast - 1.0).abs() < 0.2,
        "measured floor {} vs model {}",
        s.noise_floor_measured_contrast,
        s.noise_floor_contrast
    );
    // Reaching the floor is not free: at a wrong anti-speckle phase the point of interest is
    // far above it (the anti-speckle's copy adds to the speckle and the Airy ring).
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
    // Like the lab: the floor came within the phase iterations, no amplitude iterations.
    assert_eq!(s.fudge_iterations, 0);
    assert!(
        (1..=3).contains(&s.phase_iterations),
        "{} phase iterations",
        s.phase_iterations
    );
    assert!(
        s.final_contrast.pixel.abs() < 3.0 * paper,
        "final pixel contrast {}",
        s.final_contrast.pixel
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
        s.fudge_iterations * cfg.scan.fudge_points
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
    assert!(res.fudge_scan.iter().all(|r| (0.5..=2.0).contains(&r[0])));
}
