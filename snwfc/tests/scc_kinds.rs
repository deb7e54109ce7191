//! The SCC experiment behind any registry coronagraph (`kind = "vortex"` or `"fqpm"` in
//! `snwfc scc`): the camera is the general Lyot-plane path with its entrance on the pupil
//! grid, so the run's aberrations are the APLC run's arrays, bit for bit; a vortex or FQPM run
//! corrects its dark hole; the kind is in the calibration's identity only when it is not the
//! APLC; a band is refused for the kinds without the SCC's broadband model.
//!
//! Physics checks, on `configs/scc-small.toml` (64-pixel GPI pupil, 16-actuator DM; the
//! vortex's multi-scale Lyot field per mode makes its calibration about 100x the APLC's: 18 s
//! against 0.14 s measured. At 40 pixels and 10 actuators the SCC estimate fails behind the
//! APLC too, 2.96e-6 -> 5.03e-6, so the size is not cut further).

use snwfc::coronagraph::CoronagraphKind;
use snwfc::reproduce::markdown::sci;
use snwfc::super_nyquist::{run, setup, FieldEstimator, NoProgress, SccConfig};

/// The README, white space collapsed.
fn readme() -> String {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../README.md"));
    text.unwrap()
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}

fn small(kind: CoronagraphKind) -> SccConfig {
    let mut c = SccConfig::small();
    c.cache.enabled = false;
    c.kind = kind;
    c
}

#[test]
fn the_kind_is_in_the_identity_only_when_not_the_aplc() {
    let aplc = small(CoronagraphKind::Aplc);
    // (`"kind"` alone is also the Lyot stop's key.)
    assert!(!aplc.calibration_identity().contains("\"kind\":\"aplc\""));
    let vortex = small(CoronagraphKind::Vortex);
    assert!(vortex
        .calibration_identity()
        .contains("\"kind\":\"vortex\""));
    assert_ne!(
        aplc.calibration_key().file_name(),
        vortex.calibration_key().file_name()
    );
    let parsed: SccConfig = toml::from_str("kind = \"fqpm\"\n").unwrap();
    assert_eq!(parsed.kind, CoronagraphKind::Fqpm);
}

#[test]
fn a_band_is_refused_behind_the_kinds_without_a_broadband_model() {
    let mut c = small(CoronagraphKind::Vortex);
    c.bandpass = toml::from_str("fractional_width = 0.1\nsamples = 3\n").unwrap();
    let e = c.validate().unwrap_err().to_string();
    assert!(e.contains("kind") && e.contains("aplc"), "{e}");
    let mut c = small(CoronagraphKind::Fqpm);
    (c.pupil_pixels, c.image_size, c.n_actuators) = (24, 96, 10);
    c.phase_plate.enabled = false;
    let e = c.validate().unwrap_err().to_string();
    assert!(
        e.contains("pupil_pixels") && e.contains("at least 32"),
        "{e}"
    );
}

#[test]
fn the_aberrations_and_the_camera_grid_are_the_aplcs() {
    let aplc = setup(&small(CoronagraphKind::Aplc)).unwrap();
    for kind in [CoronagraphKind::Vortex, CoronagraphKind::Fqpm] {
        let s = setup(&small(kind)).unwrap();
        let coronagraph = s.model.general_coronagraph().expect("the general path");
        assert_eq!(coronagraph.kind(), kind.name());
        // The coronagraph's own grid is padded for the hole; the model's is the pupil's.
        assert!(coronagraph.pupil().grid().n() > 64);
        assert_eq!(s.model.grid(), aplc.model.grid());
        assert_eq!(s.pupil, aplc.pupil);
        assert_eq!(s.aberrations.phase, aplc.aberrations.phase);
        assert_eq!(s.aberrations.amplitude, aplc.aberrations.amplitude);
        assert_eq!(s.plate, aplc.plate);
        assert_eq!(s.modes.modes().len(), aplc.modes.modes().len());
    }
}

/// One noise-free correction step with the exact model (`calibration = "static"`, seed 3):
/// measured 5.73e-6 -> 4.59e-6 (vortex) and 3.77e-6 -> 2.97e-6 (FQPM) with the SCC's `I-`,
/// 5.73e-6 -> 6.86e-7 behind the vortex with the true field (the APLC: 7.30e-6 -> 5.99e-7 and
/// 2.33e-7). The SCC behind these kinds keeps 15-20% of the true field's gain where the
/// APLC's keeps 39%: a weaker reference, not yet explained.
#[test]
fn an_scc_behind_a_vortex_or_an_fqpm_corrects_its_dark_hole() {
    for (kind, name) in [
        (CoronagraphKind::Vortex, "vortex"),
        (CoronagraphKind::Fqpm, "FQPM"),
    ] {
        let mut c = small(kind);
        c.field_estimator = FieldEstimator::Scc;
        let s = run(&c, &NoProgress).unwrap().summary;
        let (raw, corrected) = (s.raw_contrast, s.corrected_contrast);
        eprintln!("{name}: {raw:.3e} -> {corrected:.3e}");
        assert!(raw.is_finite() && corrected.is_finite());
        assert!(corrected < raw, "{name}: {raw:e} -> {corrected:e}");
        // Regression pin of the README's sentence (its printed precision).
        let text = format!(
            "from {} to {} behind the {name}",
            sci(raw, 2),
            sci(corrected, 2)
        );
        assert!(readme().contains(&text), "README should print {text:?}");
    }
}
