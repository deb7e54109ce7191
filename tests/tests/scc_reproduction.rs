//! Reproduction of the paper's section 3 at full size (Fig. 6): 253-px GPI pupil in a
//! 1012 x 1012 image, APLC, 32x32 DM, 60 nm plate at 1.1 N_act, one SCC iteration.
//!
//! Paper: raw 7.3e-7, corrected 1.6e-7, gain about 5. Tolerances and why:
//! - gain >= 3 (issue 5): one seed is one realisation; the gain of one iteration depends on it
//!   (paper-notes.md: 1.3 to 4.4 seen across seeds and variants elsewhere);
//! - raw contrast within a factor 3 of 7.3e-7: the raw level depends on the apodizer design (ours
//!   is designed numerically, not GPI's `GPI_H_56_10` file), the screen normalisation (DM band)
//!   and the robust estimator (biweight), none of which the paper pins down.

use snwfc::super_nyquist::{run, NoProgress, SccConfig};

#[test]
fn paper_size_super_nyquist_scc_one_iteration() {
    let config = SccConfig::default();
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
}

/// Diagnostics over variants (ignored: run by hand).
#[test]
#[ignore]
fn explore_variants() {
    let mut variants: Vec<(&str, SccConfig)> = Vec::new();
    variants.push(("default", SccConfig::default()));
    let mut c = SccConfig::default();
    c.control.calibrate_with_aberrations = true;
    variants.push(("plate calib-ab", c));
    let mut c = SccConfig::default();
    c.aberrations.phase_rms_nm = 10.0;
    c.aberrations.amplitude_rms = 0.0025;
    variants.push(("plate 10 nm", c));
    let mut c = SccConfig::default();
    c.phase_plate.enabled = false;
    c.control.calibrate_with_aberrations = true;
    variants.push(("no plate calib-ab", c));
    for (name, c) in variants {
        let r = run(&c, &NoProgress).unwrap();
        let s = &r.summary;
        eprintln!(
            "{name}: raw {:.3e} (no plate {:.3e}) -> {:.3e} gain {:.2} kept {} cal {:.1}s corr {:.3}s",
            s.raw_contrast, s.raw_contrast_without_plate, s.corrected_contrast, s.gain, s.modes_kept, s.calibration_s, s.correction_s
        );
    }
}
