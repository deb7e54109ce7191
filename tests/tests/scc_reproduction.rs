//! Reproduction of the paper's section 3 at full size (Fig. 6): 253-px GPI pupil in a
//! 1012 x 1012 image, APLC, 32x32 DM, 60 nm plate at 1.1 N_act, one SCC iteration.
//!
//! Paper: raw 7.3e-7, corrected 1.6e-7, gain about 5. Measured here (seed 1, Tikhonov
//! `alpha = 1e-3`): raw 1.64e-6 with the plate (8.2e-7 in the same region without it, the other
//! reading of "raw", 12% from the paper's number), corrected 4.2e-7, gain 3.88; seeds 2-4 give
//! 3.11, 4.60, 4.22. Gerard's truncated `pinv(rcond = 1e-4)` gives 3.04, 3.25, 2.61, 2.76.
//! Why our gain is below the paper's 5 (physics, not tolerance):
//! - the SCC reference is starlight diffracted by the 5.6 lambda/D mask of an APLC whose
//!   apodizer puts little light at the mask edge, so the 40 nm of aberrations change the
//!   reference: calibrating without them gains only 2.0 (seed 1, truncated), with them 3.0;
//! - Mazoyer's `D_R = 1.22 sqrt(2) / N_act` puts the reference PSF's second null at 41.4
//!   lambda/D, across the far half dark hole (35.2-51.2 lambda/D): pixels there are barely
//!   observed;
//! - at beam ratio 4 the side lobe wraps (reaches 2.02 D > 2 D; `sidelobe_wraps`); the
//!   calibration models the wrap exactly, so it costs conditioning, not bias;
//! - the same machinery on the sub-Nyquist half dark hole gains 5.5 at 40 nm and 30 at 10 nm.
//!
//! Tolerances and why:
//! - gain >= 3 (issue 5): one seed is one realisation; the gain of one iteration depends on it
//!   (paper-notes.md: 1.3 to 4.4 seen across seeds and variants elsewhere);
//! - raw contrast within a factor 3 of 7.3e-7: the raw level depends on the apodizer design (ours
//!   is designed numerically, not GPI's `GPI_H_56_10` file), the screen normalisation (DM band)
//!   and the robust estimator (biweight), none of which the paper pins down.

use snwfc::super_nyquist::{run, NoProgress, SccConfig};

#[test]
fn paper_size_super_nyquist_scc_one_iteration() {
    let mut config = SccConfig::default();
    let dir = std::env::temp_dir().join(format!("snwfc-scc-repro-{}", std::process::id()));
    config.cache.dir = Some(dir.clone());
    let r = run(&config, &NoProgress).unwrap();
    let s = &r.summary;
    eprintln!("{}", serde_json::to_string_pretty(s).unwrap());
    assert!(s.modes > 900 && s.modes <= 1024);
    assert!(
        s.sidelobe_wraps,
        "at beam ratio 4 with epsilon0 = 1.5 D the lobe wraps"
    );
    assert!(
        s.raw_contrast > 7.3e-7 / 3.0 && s.raw_contrast < 7.3e-7 * 3.0,
        "raw {}",
        s.raw_contrast
    );
    assert!(s.gain >= 3.0, "gain {}", s.gain);
    // The f32 solution (half the bytes per correction) reports the same corrected contrast to
    // well within 1% (issue 6: f32 is offered only where this holds), from the same cached
    // calibration (the precision is not part of the cache key).
    config.control.precision = snwfc::coronagraph::FloatPrecision::F32;
    let r32 = run(&config, &NoProgress).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(r32.summary.cache, "reused");
    let change = (r32.summary.corrected_contrast / s.corrected_contrast - 1.0).abs();
    eprintln!("f32 solution: corrected contrast changes by {change:e} (relative)");
    assert!(
        change < 0.01,
        "f32 changes the corrected contrast by {change}"
    );
}

/// Issue 6: f32 is offered for the solution only where the contrast it reports changes by less
/// than 1% at the 1e-8 level. The paper-size run above corrects to 4e-7; this one corrects to
/// the 1e-8 level: the sub-Nyquist half dark hole (no phase plate) with 10 nm of DM-band phase
/// and 0.1% amplitude aberrations, same size and calibration otherwise. Measured: raw 7.3e-7,
/// corrected 2.66e-8 in f64; f32 changes it by 1.1e-8 relative (the f32 rounding of the
/// solution, ~6e-8 relative per element, averaged over the dark hole). Tolerance: 1%, the
/// issue's; the level is checked too (corrected between 1e-9 and 1e-7), so that the test keeps
/// testing what it says.
#[test]
fn f32_solution_keeps_the_contrast_within_one_percent_at_the_1e8_level() {
    let mut config = SccConfig::default();
    let dir = std::env::temp_dir().join(format!("snwfc-scc-f32-{}", std::process::id()));
    config.cache.dir = Some(dir.clone());
    config.phase_plate.enabled = false;
    config.aberrations.phase_rms_nm = 10.0;
    config.aberrations.amplitude_rms = 0.001;
    let r = run(&config, &NoProgress).unwrap();
    config.control.precision = snwfc::coronagraph::FloatPrecision::F32;
    let r32 = run(&config, &NoProgress).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    let (raw, c64, c32) = (
        r.summary.raw_contrast,
        r.summary.corrected_contrast,
        r32.summary.corrected_contrast,
    );
    let change = (c32 / c64 - 1.0).abs();
    eprintln!("raw {raw:e}, corrected f64 {c64:e}, f32 {c32:e}, change {change:e}");
    assert_eq!(r32.summary.cache, "reused");
    assert!(
        c64 > 1e-9 && c64 < 1e-7,
        "this test is meant for the 1e-8 level: raw {raw:e}, corrected {c64:e}"
    );
    assert!(
        change < 0.01,
        "f32 changes the corrected contrast by {change:e}"
    );
}
