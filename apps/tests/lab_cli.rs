//! `snwfc lab` and `snwfc slopes` from the command line: the outputs of small runs,
//! and bad input (one line on stderr naming the field, exit code 2, no panic, no output file).

mod common;
use common::{
    assert_files, assert_png, assert_rejected, assert_reproducible, image_png_size, read_fits,
    run_ok, summary, LINE_PNG_SIZE,
};

/// The paper's lab (Table 1 Airy-ring spot and speckle) on a smaller camera simulation.
const SMALL_LAB: &str = concat!(
    common::table1_spot_and_speckle!(),
    "[camera]\npupil_pixels = 64\n"
);

const SLOPES: &str = r#"
subapertures_across = 29
dm_actuators_across = 11
[[waves]]
amplitude_rad = 0.3
angle_deg = 30.0
cpa = 2.5
phase_rad = 0.4
"#;

#[test]
fn small_lab_run_writes_every_output_with_the_issue_keys() {
    let (_dir, out) = run_ok("lab", SMALL_LAB);
    assert_files(
        &out,
        "summary.json before.fits after.fits before_noiseless.fits \
         after_noiseless.fits before.png after.png phase_scan.csv \
         noiseless_curves.csv phase_scan.png",
    );
    let s = summary(&out);
    let lp = &s["loop"];
    let iterations = lp["iterations"].as_u64().unwrap() as usize;
    assert_eq!(
        lp["residual_slope_rms"].as_array().unwrap().len(),
        iterations + 1
    );
    // Physics checks on the outputs. The loop converges on the three waves: the slope residual
    // drops 100-fold (measured 318x at 128 px, README section 2.3), and the DM writes each wave
    // within 25% of its request (the speckle's +16% fitting leak is the largest).
    let res = lp["residual_slope_rms"].as_array().unwrap();
    let (first, last) = (
        res[0].as_f64().unwrap(),
        res[res.len() - 1].as_f64().unwrap(),
    );
    assert!(last < first / 100.0, "loop residual {first} -> {last}");
    for wave in ["spot", "speckle", "anti_speckle"] {
        let got = lp["achieved_amplitude_nm"][wave].as_f64().unwrap();
        let want = lp["requested_amplitude_nm"][wave].as_f64().unwrap();
        assert!(
            (got / want - 1.0).abs() < 0.25,
            "{wave}: {got} nm vs {want} nm"
        );
    }
    // The camera noise in the files: after.fits minus after_noiseless.fits, over the pixels whose
    // noiseless contrast is below a tenth of the floor (there the signal's photon noise adds
    // under 1% to the read and sky variance), has the standard deviation the summary reports as
    // the per-pixel noise floor. Tolerance 5%: the sample std of the ~1e4 pixels is good to
    // ~1%, and the floor's peak is that of the ideal three waves, the image's that of the
    // waves the DM wrote (J0^2 of amplitudes a few % off).
    let floor = s["noise_floor_contrast"].as_f64().unwrap();
    let (n, _, noisy) = read_fits(&out.join("after.fits"));
    let (_, _, clean) = read_fits(&out.join("after_noiseless.fits"));
    let d: Vec<f64> = noisy
        .iter()
        .zip(&clean)
        .filter(|(_, c)| c.abs() < 0.1 * floor)
        .map(|(a, c)| a - c)
        .collect();
    assert!(d.len() > 1000, "{} dark pixels", d.len());
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    let std = (d.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (d.len() - 1) as f64).sqrt();
    eprintln!("noise std {std:e} over {} pixels, floor {floor:e}", d.len());
    assert!(
        (std / floor - 1.0).abs() < 0.05,
        "noise std {std:e} vs floor {floor:e}"
    );
    // Calibrated (background-subtracted) images keep their negative pixels (Fig. 4).
    assert!(noisy.iter().any(|v| *v < 0.0));
    for f in ["before.png", "after.png"] {
        assert_png(&out.join(f), image_png_size(n), 16);
    }
    assert_png(&out.join("phase_scan.png"), LINE_PNG_SIZE, 4);
    let scan = std::fs::read_to_string(out.join("phase_scan.csv")).unwrap();
    assert!(scan.starts_with("phase_iteration,phase_rad,contrast_pixel"));
}

#[test]
fn lab_output_is_reproducible_byte_for_byte() {
    assert_reproducible("lab", SMALL_LAB, "after.fits before.fits phase_scan.csv");
}

#[test]
fn slopes_writes_csv_with_the_issue_columns_and_two_maps() {
    let (_dir, out) = run_ok("slopes", SLOPES);
    let csv = std::fs::read_to_string(out.join("slopes.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "subaperture,x_centre,y_centre,x_slope_closed,y_slope_closed,x_slope_numeric,y_slope_numeric"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() > 600);
    for r in &rows {
        // Centres inside (0, D); closed form and numeric agree.
        assert!(r[1] > 0.0 && r[1] < 1.0 && r[2] > 0.0 && r[2] < 1.0);
        assert!(
            (r[3] - r[5]).abs() < 1e-6 && (r[4] - r[6]).abs() < 1e-6,
            "{r:?}"
        );
    }
    for f in ["x_slopes.png", "y_slopes.png"] {
        assert_png(&out.join(f), image_png_size(29), 8);
    }
}

#[test]
fn sine_above_the_dm_nyquist_frequency_is_refused() {
    let cfg = SMALL_LAB.replace("cpa = 4.0", "cpa = 5.6");
    assert_rejected("lab", &cfg, "spot.cpa");
    assert_rejected("lab", &cfg, "5.5");
    assert_rejected(
        "slopes",
        &SLOPES.replace("cpa = 2.5", "cpa = 5.5"),
        "waves[0].cpa",
    );
}

#[test]
fn actuator_count_with_no_actuator_in_the_pupil_is_refused() {
    let cfg = format!("{SMALL_LAB}[dm]\nactuators_across = 2\npupil_diameter_pitches = 0.5\n");
    assert_rejected("lab", &cfg, "at least one actuator");
    let cfg = format!("{SMALL_LAB}[dm]\nactuators_across = 0\n");
    assert_rejected("lab", &cfg, "dm.actuators_across");
}

#[test]
fn negative_flux_is_refused() {
    let cfg = SMALL_LAB.replace(
        "pupil_pixels = 64",
        "pupil_pixels = 64\nflux_photons = -5.0",
    );
    assert_rejected("lab", &cfg, "camera.flux_photons");
}

/// Regression (fuzz `lab_run`, crash-b17849a4): a flux of 2.2e-308 photo-electrons validated
/// and wrote an infinite noise floor into `summary.json`; below one photo-electron per exposure
/// it is refused, naming the key and its range.
#[test]
fn a_flux_below_one_photo_electron_is_refused() {
    for flux in ["2.2250738585072014e-308", "0.5"] {
        let cfg = SMALL_LAB.replace(
            "pupil_pixels = 64",
            &format!("pupil_pixels = 64\nflux_photons = {flux}"),
        );
        assert_rejected("lab", &cfg, "camera.flux_photons");
        assert_rejected("lab", &cfg, "[1, 1e18]");
    }
}

#[test]
fn unknown_fields_and_bad_toml_are_one_line_errors() {
    assert_rejected(
        "lab",
        &format!("{SMALL_LAB}[wfs]\nlenslets = 3\n"),
        "lenslets",
    );
    assert_rejected("slopes", "waves = 3", "line 1");
}

/// The small lab in a 10% band of three wavelengths.
fn small_lab_in_band() -> String {
    format!("{SMALL_LAB}[bandpass]\nfractional_width = 0.1\nsamples = 3\n")
}

/// A three-wavelength band writes the cubes: three planes on a `WAVE` axis at the band's
/// midpoints, with their weights; and (consistency of the files, not physics: the physics
/// check against a naive DFT per wavelength is in `snwfc::lab::broadband`) the noiseless
/// broadband image is `sum_k WGHTk plane_k` to rounding.
#[test]
fn a_band_writes_the_wavelength_cubes_and_their_weighted_sum() {
    use common::{card_float, read_fits_cards};
    use fitsio_pure::value::Value;
    let (_dir, out) = run_ok("lab", &small_lab_in_band());
    assert_files(
        &out,
        "summary.json before.fits after.fits before_noiseless.fits after_noiseless.fits \
         before_cube.fits after_cube.fits before_cube.npy after_cube.npy phase_scan.csv \
         noiseless_curves.csv",
    );
    let s = summary(&out);
    assert_eq!(s["wavelengths_m"].as_array().unwrap().len(), 3);
    assert_eq!(s["propagated_wavelengths_m"].as_array().unwrap().len(), 3);
    for stem in ["before", "after"] {
        let (cards, cube) = read_fits_cards(&out.join(format!("{stem}_cube.fits")));
        assert_eq!(card_float(&cards["NAXIS3"]), 3.0);
        assert_eq!(cards["CTYPE3"], Value::String("WAVE".into()));
        // Midpoints of 3 sub-bands of 655 nm +- 5%, 655 nm x 0.1 / 3 apart.
        assert!((card_float(&cards["CRVAL3"]) - 655e-9 * (1.0 - 0.1 / 3.0)).abs() < 1e-18);
        assert!((card_float(&cards["CDELT3"]) - 655e-9 * 0.1 / 3.0).abs() < 1e-18);
        let w: Vec<f64> = (1..=3)
            .map(|k| card_float(&cards[&format!("WGHT{k:03}")]))
            .collect();
        assert!(w.iter().all(|x| (x - 1.0 / 3.0).abs() < 1e-15), "{w:?}");
        let (_, image) = read_fits_cards(&out.join(format!("{stem}_noiseless.fits")));
        let plane = image.len();
        assert_eq!(cube.len(), 3 * plane);
        let peak = image.iter().cloned().fold(0.0, f64::max);
        for (i, b) in image.iter().enumerate() {
            let sum = (0..3).map(|k| w[k] * cube[k * plane + i]).sum::<f64>();
            assert!(
                (b - sum).abs() <= 1e-14 * peak,
                "{stem} {i}: {b:e} vs {sum:e}"
            );
        }
    }
}

#[test]
fn a_band_run_is_reproducible_byte_for_byte() {
    assert_reproducible(
        "lab",
        &small_lab_in_band(),
        "after.fits before.fits after_cube.fits before_cube.fits phase_scan.csv",
    );
}

/// Physics check (the limit of a zero-width band): a one-wavelength `[bandpass]` (the centre,
/// weight 1) is the monochromatic run: the same scan, the same final contrasts and the same
/// images bit for bit, and no cube (one plane).
#[test]
fn a_one_wavelength_band_is_the_monochromatic_run() {
    let (_m, mono) = run_ok("lab", SMALL_LAB);
    let (_b, one) = run_ok("lab", &format!("{SMALL_LAB}[bandpass]\nsamples = 1\n"));
    assert!(!one.join("after_cube.fits").exists());
    let read = |dir: &std::path::Path, f: &str| std::fs::read(dir.join(f)).unwrap();
    for f in ["phase_scan.csv", "noiseless_curves.csv"] {
        assert!(read(&mono, f) == read(&one, f), "{f} differs");
    }
    let (sm, so) = (summary(&mono), summary(&one));
    for key in [
        "final_contrast",
        "noise_floor_contrast",
        "anti_speckle",
        "loop",
    ] {
        assert_eq!(sm[key], so[key], "summary {key}");
    }
    // Bit for bit: the centre is an integer padding, so its plan is the monochromatic FFT.
    for f in ["before", "after", "before_noiseless", "after_noiseless"] {
        let (_, _, a) = read_fits(&mono.join(format!("{f}.fits")));
        let (_, _, b) = read_fits(&one.join(format!("{f}.fits")));
        assert!(a == b, "{f}.fits differs");
    }
}

/// Bad `[bandpass]` input is one line naming the key, exit code 2.
#[test]
fn a_bad_bandpass_is_refused_naming_the_key() {
    let cfg = small_lab_in_band();
    assert_rejected(
        "lab",
        &cfg.replace("fractional_width = 0.1", "fractional_width = 2.5"),
        "bandpass.fractional_width",
    );
    assert_rejected(
        "lab",
        &cfg.replace("samples = 3", "samples = 3\nweights = [1.0, 2.0]"),
        "bandpass.weights",
    );
    assert_rejected(
        "lab",
        &cfg.replace("samples = 3", "samples = 0"),
        "bandpass.samples",
    );
    assert_rejected(
        "lab",
        &cfg.replace("samples = 3", "samples = 3\nwavelengths_m = [655e-9, -1.0]"),
        "bandpass.wavelengths_m[1]",
    );
    assert_rejected(
        "lab",
        &cfg.replace("samples = 3", "samples = 3\nwidth = 0.2"),
        "width",
    );
}

/// Regression pins of the README's section 2.3 "In broadband" numbers, at their printed
/// precision: `configs/lab-broadband.toml` (the paper's lab in a 10% band of 5 samples, corner
/// origin, seed 1). The monochromatic numbers beside them are the `reproduce` lab table's.
#[test]
fn regression_pin_readme_lab_in_a_10_percent_band() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../configs/lab-broadband.toml"
    ))
    .unwrap();
    let (_dir, out) = run_ok("lab", &text);
    let s = summary(&out);
    let e2 = |v: &serde_json::Value| format!("{:.2e}", v.as_f64().unwrap());
    let e1 = |v: &serde_json::Value| format!("{:.1e}", v.as_f64().unwrap());
    assert_eq!(e2(&s["final_contrast_noiseless"]["point"]), "2.08e-4");
    assert_eq!(e2(&s["final_contrast_noiseless"]["pixel"]), "2.60e-4");
    assert_eq!(e1(&s["final_contrast"]["pixel"]), "9.6e-5");
    assert_eq!(e1(&s["final_contrast"]["disc"]), "6.3e-4");
    assert_eq!(e1(&s["noise_floor_contrast"]), "4.7e-4");
}
