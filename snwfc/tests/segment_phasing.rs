//! Segment phasing errors (`aberrations.segment_piston_rms_m`,
//! `snwfc::super_nyquist::segment_phasing`): physics checks of the applied
//! piston map and the refusal on a pupil without segments.

use optics_core::Grid;
use snwfc::super_nyquist::segment_phasing::{
    segment_mirror, segment_piston_phase, segment_pistons, SEGMENT_SEED_OFFSET,
};
use snwfc::super_nyquist::{aberration_parts, setup, SccConfig};

/// The small TMT set-up of `tests/tests/scc_broadband.rs` (4 lambda/D occulter, the apodizer
/// designed for it, the segmented stop) at `pupil_pixels`, with `rms` m of segment piston.
fn tmt(pupil_pixels: usize, rms: f64) -> SccConfig {
    let mut c: SccConfig = toml::from_str(&format!(
        r#"
pupil_pixels = {pupil_pixels}
image_size = {}
supersampling = 4
n_actuators = 16
[coronagraph]
pupil = "tmt"
[coronagraph.focal_mask]
diameter_lambda_d = 4.0
samples_per_lambda_d = 4.0
[coronagraph.apodizer]
candidates = 6
[coronagraph.lyot_stop]
kind = "segmented"
[aberrations]
phase_rms_nm = 20.0
seed = 3
segment_piston_rms_m = {rms:e}
"#,
        4 * pupil_pixels
    ))
    .unwrap();
    c.cache.enabled = false;
    c
}

/// Physics check: the piston map's transmission-weighted rms over the sampled TMT pupil is
/// the requested 10 nm. The draw fixes the rms over the 492 segments exactly; over the pupil
/// each segment weighs by its sampled open area, which differs between segments by the
/// spiders' and gaps' share and the binning of a segment about 12 px across at 256 px, so the
/// two agree to that area scatter: `|rms_pupil^2 / sigma^2 - 1| <= max_k |A_k / mean A - 1|`
/// (a weighted mean of `p_k^2` against the plain one), which the test also computes.
#[test]
fn physics_piston_map_rms_is_the_requested_rms() {
    let sigma = 10e-9;
    let c = tmt(256, sigma);
    let grid = Grid::pupil_across(256).unwrap();
    let (pupil, mirror) = segment_mirror(&c, &grid).unwrap().unwrap();
    let t = pupil.transmission();
    let (mut w, mut w2) = (0.0, 0.0);
    let mut areas = vec![0.0; pupil.segment_count()];
    for ((h, &tr), &id) in mirror.map().iter().zip(t).zip(pupil.segment_map()) {
        w += tr;
        w2 += tr * h * h;
        if id > 0 {
            areas[id as usize - 1] += tr;
        }
    }
    let rms = (w2 / w).sqrt();
    let mean_area = areas.iter().sum::<f64>() / areas.len() as f64;
    let scatter = areas
        .iter()
        .map(|a| (a / mean_area - 1.0).abs())
        .fold(0.0f64, f64::max);
    let rel = (rms * rms / (sigma * sigma) - 1.0).abs();
    eprintln!("pupil rms {rms:e} m (requested {sigma:e}); rel {rel:e}, area scatter {scatter:e}");
    assert_eq!(pupil.segments_present(), 492);
    assert!(rel <= scatter, "{rel} > {scatter}");
    assert!((rms - sigma).abs() < 0.05 * sigma, "{rms}");
}

/// Physics check: inside each segment the phase the aberrations gain is constant and equals
/// `4 pi p_k / lambda` (the piston is a surface met in reflection, an OPD of `2 p`), with
/// `p_k` the documented draw (seed + 2000000), computed here from the segment index map
/// alone; outside the segments it gains nothing. Exact to the rounding of adding the map to
/// the screen (< 1e-12 rad).
#[test]
fn physics_segment_phase_is_4_pi_p_over_lambda() {
    let sigma = 10e-9;
    let c = tmt(64, sigma);
    let s = setup(&c).unwrap();
    let with = aberration_parts(&c, &s).unwrap();
    let without = aberration_parts(&tmt(64, 0.0), &s).unwrap();
    let p = segment_pistons(492, sigma, c.aberrations.seed + SEGMENT_SEED_OFFSET);
    let grid = *s.model.grid();
    let (pupil, _) = segment_mirror(&c, &grid).unwrap().unwrap();
    let lambda = c.wavelength_m.get();
    let mut worst = 0.0f64;
    for ((a, b), &id) in with
        .phase
        .iter()
        .zip(&without.phase)
        .zip(pupil.segment_map())
    {
        let expected = match id {
            0 => 0.0,
            id => 4.0 * std::f64::consts::PI * p[id as usize - 1] / lambda,
        };
        worst = worst.max((a - b - expected).abs());
    }
    eprintln!("largest deviation {worst:e} rad");
    assert!(worst < 1e-12, "{worst}");
    // The amplitude screen is untouched.
    assert_eq!(with.amplitude, without.amplitude);
}

/// Physics check: a zero rms is the run without segment errors, bit for bit (the phase, the
/// static phase and the calibration key, whose serialised config leaves the zero out).
#[test]
fn physics_zero_rms_is_the_unsegmented_run() {
    let c = tmt(64, 0.0);
    let mut plain = c.clone();
    plain.aberrations = toml::from_str("phase_rms_nm = 20.0\nseed = 3").unwrap();
    assert_eq!(c, plain);
    assert!(segment_piston_phase(&c, &Grid::pupil_across(64).unwrap())
        .unwrap()
        .is_none());
    let s = setup(&c).unwrap();
    let a = aberration_parts(&c, &s).unwrap();
    let b = aberration_parts(&plain, &s).unwrap();
    assert_eq!(a.phase, b.phase);
    assert_eq!(a.static_phase, b.static_phase);
    assert!(!c.calibration_identity().contains("segment_piston"));
}

/// A pupil without segments refuses a non-zero rms with one line naming the field.
#[test]
fn gpi_pupil_refuses_segment_pistons() {
    let mut c = SccConfig::small();
    c.aberrations.segment_piston_rms_m = 1e-8;
    let e = c.validate().unwrap_err().to_string();
    eprintln!("{e}");
    assert!(e.contains("aberrations.segment_piston_rms_m"), "{e}");
    assert!(e.contains("segmented pupil"), "{e}");
    assert!(!e.contains('\n'));
}
