//! `snwfc coronagraph` end to end on a small config, and its bad-input behaviour: one line on
//! stderr, exit code 2, no panic, no output file.

use std::path::Path;
use std::process::Command;

const SMALL: &str = r#"
wavelength_m = 1.65e-6
pupil_pixels = 64
image_size = 256
supersampling = 2

[pupil]
kind = "gpi"

[focal_mask]
diameter_lambda_d = 5.6
samples_per_lambda_d = 4.0

[apodizer]
design = "eigen"
criterion = "max-peak-throughput"
candidates = 6

[lyot_stop]
kind = "gpi-080m12_04"

[aberrations]
phase_rms_nm = 40.0
amplitude_rms = 0.01
exponent = -2.0
rms_band = "dm"
n_actuators = 16
zernikes_removed = 21
seed = 3

[contrast]
bin_width_lambda_d = 1.0
max_radius_lambda_d = 30.0
"#;

fn run(config: &str, dir: &Path) -> std::process::Output {
    let cfg = dir.join("config.toml");
    std::fs::write(&cfg, config).unwrap();
    Command::new(env!("CARGO_BIN_EXE_snwfc"))
        .args(["coronagraph", "--quiet", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap()
}

#[test]
fn small_gpi_aplc_run_writes_every_output_and_the_summary_keys() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(SMALL, dir.path());
    assert!(
        o.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let out = dir.path().join("out");
    for f in [
        "pupil.fits",
        "apodizer.fits",
        "apodizer.png",
        "lyot_stop.fits",
        "lyot_stop.png",
        "image.fits",
        "image.png",
        "image_aberrated.fits",
        "image_aberrated.png",
        "phase_screen.fits",
        "contrast_curve.csv",
        "contrast_curve.png",
        "summary.json",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let eig = s["apodizer"]["eigenvalue"].as_f64().unwrap();
    let tp = s["apodizer"]["throughput"].as_f64().unwrap();
    assert!(eig > 0.5 && eig < 1.0, "eigenvalue {eig}");
    assert!(tp > 0.0 && tp < 1.0, "throughput {tp}");
    let area = s["pupil"]["area_m2"].as_f64().unwrap();
    let analytic = s["pupil"]["analytic_area_m2"].as_f64().unwrap();
    assert!((area - analytic).abs() / analytic < 1e-3);
    assert!((s["pupil"]["obscuration_ratio"].as_f64().unwrap() - 1.2968 / 7.701).abs() < 1e-9);
    let curve = s["contrast_curve"].as_array().unwrap();
    assert_eq!(curve.len(), 30);
    for p in curve {
        assert!(p["r_lambda_d"].is_f64() && p["mean"].is_f64() && p["robust_std"].is_f64());
    }
    let clean = s["mean_contrast_19_51"].as_f64();
    // 19-51 lambda/D lies beyond this small image's 32 lambda/D half field only in part.
    assert!(clean.is_some());
    let c5 = s["mean_contrast_5_15"].as_f64().unwrap();
    let c5_ab = s["mean_contrast_5_15_aberrated"].as_f64().unwrap();
    assert!(
        c5_ab > 10.0 * c5,
        "aberrations must raise the floor: {c5} -> {c5_ab}"
    );
    assert_eq!(s["aberrations"]["phase_rms_nm"].as_f64(), Some(40.0));
    assert_eq!(s["aberrations"]["amplitude_rms"].as_f64(), Some(0.01));
    assert_eq!(s["aberrations"]["zernikes_removed"].as_u64(), Some(21));
    // Same config, same bytes.
    let dir2 = tempfile::tempdir().unwrap();
    assert!(run(SMALL, dir2.path()).status.success());
    for f in [
        "image_aberrated.fits",
        "apodizer.fits",
        "contrast_curve.csv",
    ] {
        let a = std::fs::read(out.join(f)).unwrap();
        let b = std::fs::read(dir2.path().join("out").join(f)).unwrap();
        assert!(a == b, "{f} differs between identical runs");
    }
    let csv = std::fs::read_to_string(out.join("contrast_curve.csv")).unwrap();
    assert!(csv.starts_with("r_lambda_d,mean,robust_std,mean_aberrated,robust_std_aberrated"));
}

fn assert_rejected(config: &str, needle: &str) {
    let dir = tempfile::tempdir().unwrap();
    let o = run(config, dir.path());
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "stderr: {stderr}");
    assert_eq!(
        stderr.trim_end().lines().count(),
        1,
        "not one line: {stderr}"
    );
    assert!(stderr.contains(needle), "'{needle}' not in: {stderr}");
    assert!(!stderr.contains("panicked"));
    assert!(
        !dir.path().join("out").exists(),
        "output folder created on bad input"
    );
}

#[test]
fn bad_input_gives_one_line_exit_2_and_no_output() {
    // A focal mask smaller than 1 lambda/D.
    assert_rejected(
        &SMALL.replace("diameter_lambda_d = 5.6", "diameter_lambda_d = 0.5"),
        "focal_mask.diameter_lambda_d",
    );
    // A focal mask larger than the 64 lambda/D field of view.
    assert_rejected(
        &SMALL.replace(
            "diameter_lambda_d = 5.6\nsamples_per_lambda_d = 4.0",
            "diameter_lambda_d = 80.0\nsamples_per_lambda_d = 2.0",
        ),
        "field of view",
    );
    // A Lyot stop larger than its array (1 D across).
    assert_rejected(
        &SMALL.replace(
            "kind = \"gpi-080m12_04\"",
            "kind = \"annular\"\nouter_diameter = 1.3\ninner_diameter = 0.3\nspider_width = 0.04",
        ),
        "outer_diameter",
    );
    // Negative rms.
    assert_rejected(
        &SMALL.replace("phase_rms_nm = 40.0", "phase_rms_nm = -40.0"),
        "phase_rms_nm",
    );
    assert_rejected(
        &SMALL.replace("amplitude_rms = 0.01", "amplitude_rms = -0.01"),
        "amplitude_rms",
    );
    // Unknown keys and unknown presets.
    assert_rejected(&SMALL.replace("seed = 3", "seed = 3\nsed = 4"), "sed");
    assert_rejected(
        &SMALL.replace("kind = \"gpi\"", "kind = \"keck\""),
        "pupil.kind",
    );
}
