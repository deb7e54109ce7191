//! `snwfc null` and `snwfc psf` from the command line: outputs of a small run, and bad input
//! (one line on stderr naming the field, exit code 2, no panic, no output file).

mod common;
use common::{
    assert_edits_rejected, assert_files, assert_keys, assert_png, assert_rejected, image_png_size,
    read_fits, run, run_ok, summary, LINE_PNG_SIZE,
};

const SMALL: &str = concat!(
    "case = \"small\"\nimage_size = 256\nbeam_ratio = 4.0\nsupersampling = 4\n",
    common::table1_spot_and_speckle!(),
    "[scan]\nmax_alternations = 3\n"
);

#[test]
fn small_null_run_writes_every_output() {
    let (_dir, out) = run_ok("null", SMALL);
    assert_files(
        &out,
        "summary.json before.fits after.fits before.png after.png \
         phase_scan.csv phase_scan.png",
    );
    let s = summary(&out);
    assert_keys(
        &s,
        &[
            "case",
            "point_of_interest_lambda_d",
            "anti_speckle",
            "fudge_factor",
            "initial_amplitude_eq1_rad",
            "initial_amplitude_bessel_rad",
            "initial_contrast",
            "final_contrast",
            "figure_of_merit",
            "origin",
            "evaluations",
            "runtime_s",
        ],
    );
    assert_keys(
        &s["anti_speckle"],
        &["cpa", "angle_deg", "phase_rad", "amplitude_rad"],
    );
    // Physics check: the summary's pixel contrasts come from the Jacobi-Anger engine (a direct
    // DFT at a few points); the FITS images from a full FFT of the pupil. They must agree at the
    // point of interest's nearest pixel (row 0 at the bottom, the axis at index n/2, 4 px per
    // lambda/D), to the FITS file's f64 values and the two propagators' rounding.
    let px = &s["nearest_pixel_lambda_d"];
    let (x, y) = (px[0].as_f64().unwrap(), px[1].as_f64().unwrap());
    for (file, key) in [
        ("before.fits", "initial_contrast"),
        ("after.fits", "final_contrast"),
    ] {
        let (rows, cols, data) = read_fits(&out.join(file));
        assert_eq!((rows, cols), (256, 256));
        let (col, row) = (
            (x * 4.0).round() as i64 + 128,
            (y * 4.0).round() as i64 + 128,
        );
        let from_fits = data[row as usize * cols + col as usize];
        let from_engine = s[key]["pixel"].as_f64().unwrap();
        // Field error 1e-12 of the peak (the engine-vs-direct-DFT check of tests/null.rs): at a
        // pixel of contrast c the intensities differ by up to 2 sqrt(c) 1e-12 (the cross term),
        // which dominates at a nulled pixel (c ~ 1e-15).
        let tol = 1e-9 * from_engine + 2e-12 * from_engine.sqrt() + 1e-24;
        assert!(
            (from_fits - from_engine).abs() < tol,
            "{file}: pixel {from_fits:e} vs the summary's {from_engine:e}"
        );
        // The image is normalised to its own on-axis pixel.
        assert!((data[128 * cols + 128] - 1.0).abs() < 1e-12);
    }
    for f in ["before.png", "after.png"] {
        assert_png(&out.join(f), image_png_size(256), 16);
    }
    assert_png(&out.join("phase_scan.png"), LINE_PNG_SIZE, 4);
    let fits = std::fs::read(out.join("after.fits")).unwrap();
    assert_eq!(fits.len() % 2880, 0);
    let head = String::from_utf8_lossy(&fits[..2880]).to_string();
    assert!(
        head.contains("BEAMRAT")
            && head.contains("BUNIT")
            && head.contains("NAXIS1  =                  256")
    );
    // No temporary file is left behind.
    assert!(std::fs::read_dir(&out).unwrap().all(|e| !e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .ends_with(".tmp")));
}

#[test]
fn psf_run_writes_its_summary() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = "image_size = 256\nbeam_ratio = 8.0\nsupersampling = 4\n";
    let (code, _, err) = run("psf", cfg, dir.path());
    assert_eq!(code, 0, "{err}");
    let s = summary(&dir.path().join("out"));
    assert_eq!(s["lambda_d_per_pixel"].as_f64().unwrap(), 0.125);
    // Unitary FFT: total power = pupil power sum(t^2), about pi/4 * 32^2 = 804 for this 32-px
    // pupil; grey edge pixels (t^2 < t) and the 128-sample binary circle behind a 4x
    // supersampling put it 1.6% lower, so allow 3%.
    let p = s["total_power"].as_f64().unwrap();
    let area = std::f64::consts::FRAC_PI_4 * 1024.0;
    assert!((p - area).abs() < 0.03 * area && p < area, "{p}");
    assert!(s["peak"].as_f64().unwrap() > 0.0);
}

#[test]
fn bad_null_configs_are_rejected_with_one_line() {
    assert_edits_rejected(
        "null",
        SMALL,
        &[
            (
                "amplitude_rad = 0.064",
                "amplitude_rad = -0.064",
                "speckle.amplitude_rad",
            ),
            ("cpa = 4.0", "cpa = 70.0", "spot.cpa"),
            ("beam_ratio = 4.0", "beam_ratio = 1.5", "beam_ratio"),
            ("angle_deg = 28.7", "angle_deg = nan", "speckle.angle_deg"),
            (
                "supersampling = 4",
                "supersampling = 4\nsupersampleing = 3",
                "supersampleing",
            ),
            ("[scan]", "[scan]\nfudge_min = 3.0", "fudge"),
        ],
    );
    assert_rejected("null", "case = 'x'\n", "spot");
}

/// Regression (fuzz `null_run`, crash-cf64aa08): a band sample at 2.2e-308 m about 655 nm took
/// the anti-speckle to 4e300 rad, the Jacobi-Anger order wrapped and the engine panicked. A
/// band whose shortest wavelength takes the anti-speckle (fudge_max x its initial amplitude,
/// here 2 x 0.883 rad at wavelength_m) past 20 rad is refused, naming the field that sets it.
#[test]
fn a_band_far_below_the_wavelength_is_rejected_with_one_line() {
    let band = |table: &str| format!("{SMALL}[bandpass]\n{table}\n");
    assert_rejected(
        "null",
        &band("wavelengths_m = [2.2250738585072014e-308, 1.3e-321]"),
        "bandpass.wavelengths_m[1]",
    );
    assert_rejected(
        "null",
        &band("wavelengths_m = [655e-9, 1e-9]"),
        "bandpass.wavelengths_m[1] = 1e-9 is out of range: allowed >= 5.78",
    );
    // 21 midpoints of a 1.99 band: the shortest at 0.052 times wavelength_m.
    assert_rejected(
        "null",
        &band("fractional_width = 1.99\nsamples = 21"),
        "bandpass.fractional_width",
    );
}

#[test]
fn bad_psf_configs_are_rejected_with_one_line() {
    let base = "image_size = 256\nbeam_ratio = 8.0\nsupersampling = 4\n";
    assert_rejected("psf", &base.replace("8.0", "1.0"), "beam_ratio");
    assert_rejected("psf", &base.replace("8.0", "5.0"), "beam_ratio");
    assert_rejected(
        "psf",
        &format!("{base}[[sine_waves]]\namplitude_rad = 0.1\nangle_deg = 0.0\ncpa = 40.0\n"),
        "sine_waves[0].cpa",
    );
    assert_rejected(
        "psf",
        &format!("{base}[[sine_waves]]\namplitude_rad = inf\nangle_deg = 0.0\ncpa = 4.0\n"),
        "sine_waves[0].amplitude_rad",
    );
}
