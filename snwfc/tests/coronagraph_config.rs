//! The `snwfc coronagraph` configuration (paper section 3): a small GPI APLC builds and its
//! image is dark behind the mask, the f32 image FFT is what `precision = "f32"` selects,
//! validation names the field by its TOML key path, unknown variants fail at parse time, and a
//! NaN in the aberrations stops the images naming the stage.

use snwfc::bounded::Int;
use snwfc::coronagraph::{
    CoronagraphConfig, Criterion, FloatPrecision, FocalMaskConfig, LyotStopKind,
};

/// A small GPI APLC config (the shipped file at 64 pixels (at 32 no top eigenfunction of the
/// GPI pupil is free of negative lobes), a 16-actuator aberration band, the
/// best-of-6 apodizer on a mask at 4 samples per lambda/D).
fn small() -> CoronagraphConfig {
    let mut c = CoronagraphConfig::gpi_paper();
    c.pupil_pixels = 64;
    c.image_size = 256;
    c.supersampling = Int::of(2);
    c.coronagraph.focal_mask = FocalMaskConfig {
        diameter_lambda_d: 5.6,
        samples_per_lambda_d: 4.0,
    };
    // The GPI pupil's top eigenfunction has a pi-phase lobe, which the design refuses.
    c.coronagraph.apodizer.criterion = Criterion::MaxPeakThroughput;
    c.coronagraph.apodizer.candidates = 6;
    c.aberrations.n_actuators = 16;
    c
}

#[test]
fn precision_f32_builds_an_f32_image_fft_and_unknown_variants_fail_to_parse() {
    let mut c = small();
    c.precision = FloatPrecision::F32;
    assert_eq!(
        c.build().unwrap().aplc.precision(),
        optics_core::Precision::F32
    );
    let text = toml::to_string(&small()).unwrap();
    let e = toml::from_str::<CoronagraphConfig>(
        &text.replace("precision = \"f64\"", "precision = \"f16\""),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("unknown variant `f16`") && e.contains("`f64` or `f32`"),
        "{e}"
    );
    let e =
        toml::from_str::<CoronagraphConfig>(&text.replace("pupil = \"gpi\"", "pupil = \"vlt\""))
            .unwrap_err()
            .to_string();
    assert!(e.contains("expected one of"), "{e}");
}

#[test]
fn the_small_config_builds_and_its_images_are_dark_behind_the_mask() {
    let c = small();
    let s = c.build().unwrap();
    let ab = c.aberrations(&s).unwrap();
    let im = c.images(&s, &ab).unwrap();
    let centre = im.image[[128, 128]];
    assert!(centre < 0.1, "on-axis contrast {centre}");
    assert!(im
        .image_aberrated
        .iter()
        .all(|v| v.is_finite() && *v >= 0.0));
}

#[test]
fn validation_names_the_field_by_its_key_path() {
    let message = |c: CoronagraphConfig| c.validate().unwrap_err().to_string();
    let mut c = small();
    c.aberrations.amplitude_rms = f64::NAN;
    assert!(message(c).contains("aberrations.amplitude_rms"));
    let mut c = small();
    c.coronagraph.lyot_stop.kind = LyotStopKind::Annular;
    assert!(message(c).contains("coronagraph.lyot_stop.outer_diameter"));
    let mut c = small();
    c.contrast.bin_width_lambda_d = 1e-300;
    assert!(message(c).contains("contrast.bin_width_lambda_d"));
    let mut c = small();
    c.lyot_pixels = Some(33);
    assert!(message(c).contains("lyot_pixels"));
    let mut c = small();
    c.coronagraph.focal_mask.diameter_lambda_d = 70.0;
    let e = message(c);
    assert!(
        e.contains("coronagraph.focal_mask.diameter_lambda_d") && e.contains("field of view"),
        "{e}"
    );
}

#[test]
fn a_nan_in_the_phase_map_stops_the_images_and_names_the_stage() {
    let c = small();
    let s = c.build().unwrap();
    let mut ab = c.aberrations(&s).unwrap();
    ab.phase[[16, 16]] = f64::NAN;
    let e = c.images(&s, &ab).unwrap_err();
    assert!(e.to_string().contains("entrance phase"), "{e}");
    let mut ab = c.aberrations(&s).unwrap();
    ab.amplitude[[3, 4]] = f64::INFINITY;
    let e = c.images(&s, &ab).unwrap_err();
    assert!(e.to_string().contains("entrance amplitude"), "{e}");
}
