//! `control.reference_response` (README, section 3, error budget term 4): the SCC's
//! interaction matrix with the DM's change of the reference (`full`, the default) or without it
//! (`frozen`). The physics check of the frozen matrix itself (against brute-force differences
//! with the hole's window held) is `scc`'s `fast_paths` test; these check the option's wiring.

use snwfc::super_nyquist::{run, NoProgress, ReferenceResponse, SccConfig};

fn small() -> SccConfig {
    let mut c = SccConfig::small();
    c.cache.enabled = false;
    c
}

/// The option is in the calibration's identity when set, and left out when it is the
/// default, so that every cache key and printed config made before it keeps its bytes.
#[test]
fn frozen_has_its_own_cache_key_and_the_default_is_left_out() {
    let full = small();
    let mut frozen = small();
    frozen.control.reference_response = ReferenceResponse::Frozen;
    assert!(!full.calibration_identity().contains("reference_response"));
    assert!(frozen
        .calibration_identity()
        .contains("\"reference_response\":\"frozen\""));
    assert_ne!(
        full.calibration_key().file_name(),
        frozen.calibration_key().file_name()
    );
    let parsed: SccConfig = toml::from_str("[control]\nreference_response = \"frozen\"\n").unwrap();
    assert_eq!(parsed.control.reference_response, ReferenceResponse::Frozen);
    assert!(toml::from_str::<SccConfig>("[control]\nreference_response = \"frozn\"\n").is_err());
}

/// Regression pin of the behaviour term 4 measures, on the small configuration of
/// `configs/scc-small.toml` (4 iterations recalibrated around the current field; measured
/// 7.3e-6 -> 5.99e-7, 3.57e-7, 5.35e-7, 7.64e-7 with the full response and 5.78e-7, 3.23e-7,
/// 3.08e-7, 3.21e-7 frozen): the full response's loop turns back up (its last iteration 2.1x
/// its best), the frozen one holds (its last within 5% of its best).
#[test]
fn regression_pin_recalibrated_loop_diverges_with_the_full_response_only() {
    let last_over_best = |r: ReferenceResponse| {
        let mut c = small();
        c.control.iterations = 4;
        c.control.recalibrate = true;
        c.control.reference_response = r;
        let s = run(&c, &NoProgress).unwrap().summary;
        let it: Vec<f64> = s.iterations.iter().skip(1).map(|i| i.contrast).collect();
        eprintln!("{r:?}: {it:?}");
        it[it.len() - 1] / it.iter().cloned().fold(f64::INFINITY, f64::min)
    };
    let full = last_over_best(ReferenceResponse::Full);
    let frozen = last_over_best(ReferenceResponse::Frozen);
    assert!(full > 1.5, "full response: last / best {full}");
    assert!(frozen < 1.05, "frozen reference: last / best {frozen}");
}
