//! Ties [`CALIBRATION_VERSION`] to the code: the SCC calibration cache is
//! keyed on the configuration and that version, so a change to the physics that does not bump
//! it would reuse an old calibration. This test calibrates the small configuration of
//! `configs/scc-small.toml` (through the cache, so the saved bytes are what is measured) and
//! compares three numbers of the solution with [`CALIBRATION_FINGERPRINT`], recorded when the
//! version was set. When it fails: bump `CALIBRATION_VERSION` and record the printed values.
//!
//! It is a regression pin of the calibration, not a physics check.

use snwfc::super_nyquist::{
    run, CacheConfig, NoProgress, SccConfig, CALIBRATION_FINGERPRINT, CALIBRATION_VERSION,
};

/// The three numbers: sum of the eigenvalues, Frobenius norm of `S`, and `sum_ij S_ij r_ij`
/// with `r_ij` in [-1, 1) from a fixed 64-bit LCG (sensitive to any change of `S`, including a
/// permutation of its rows or columns, and continuous, so a tolerance can absorb rounding).
fn fingerprint(sol: &scc::Reconstructor) -> [f64; 3] {
    let mut state: u64 = 0x5eed_ca1b;
    let mut proj = 0.0;
    for v in sol.data() {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let r = (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
        proj += v * r;
    }
    let frob = sol.data().iter().map(|v| v * v).sum::<f64>().sqrt();
    [sol.eigenvalues().iter().sum(), frob, proj]
}

#[test]
fn regression_pin_calibration_fingerprint_matches_the_calibration_version() {
    let dir =
        std::env::temp_dir().join(format!("snwfc-calibration-version-{}", std::process::id()));
    let mut c = SccConfig {
        cache: CacheConfig {
            enabled: true,
            dir: Some(dir.clone()),
        },
        ..SccConfig::small()
    };
    c.control.iterations = 1;
    c.validate().unwrap();
    let r = run(&c, &NoProgress).unwrap();
    assert!(
        r.summary.cache.starts_with("computed"),
        "{}",
        r.summary.cache
    );
    let key = c.calibration_key();
    assert_eq!(
        key.version,
        format!("calibration-format {CALIBRATION_VERSION}")
    );
    let sol = scc::cache::load(&dir.join(key.file_name()), &key).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    let got = fingerprint(&sol);
    eprintln!(
        "calibration fingerprint: {got:?} (kept {} of {} modes)",
        sol.kept(),
        sol.modes()
    );
    for (i, (g, want)) in got.iter().zip(CALIBRATION_FINGERPRINT).enumerate() {
        // 1e-7 relative: far above the last-bit differences of FFT and eigen-solver orderings
        // (amplified at most 1/rcond = 1e4 times by the kept modes), far below what a change of
        // the models, modes or solve moves these sums by.
        assert!(
            (g - want).abs() <= 1e-7 * want.abs(),
            "calibration fingerprint [{i}] = {g:e}, recorded {want:e}: the calibration's values \
             changed; bump CALIBRATION_VERSION in snwfc/src/super_nyquist.rs and record \
             CALIBRATION_FINGERPRINT = {got:?}"
        );
    }
}
