//! `snwfc lab` and `snwfc slopes` from the command line (issue 3): the outputs of small runs,
//! and bad input (one line on stderr naming the field, exit code 2, no panic, no output file).

mod common;
use common::{assert_rejected, run};

/// The paper's lab (Table 1 Airy-ring spot and speckle) on a smaller camera simulation.
const SMALL_LAB: &str = r#"
[spot]
amplitude_rad = 0.13
angle_deg = 1.0
cpa = 4.0
[speckle]
amplitude_rad = 0.064
angle_deg = 28.7
cpa = 2.95
[camera]
pupil_pixels = 64
"#;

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
    let dir = tempfile::tempdir().unwrap();
    let (code, _, err) = run("lab", SMALL_LAB, dir.path());
    assert_eq!(code, 0, "{err}");
    let out = dir.path().join("out");
    for f in [
        "summary.json",
        "before.fits",
        "after.fits",
        "before_noiseless.fits",
        "after_noiseless.fits",
        "before.png",
        "after.png",
        "phase_scan.csv",
        "noiseless_curves.csv",
        "phase_scan.png",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let lp = &s["loop"];
    let iterations = lp["iterations"].as_u64().unwrap() as usize;
    assert_eq!(
        lp["residual_slope_rms"].as_array().unwrap().len(),
        iterations + 1
    );
    for wave in ["spot", "speckle", "anti_speckle"] {
        assert!(lp["achieved_amplitude_nm"][wave].as_f64().unwrap() > 0.0);
        assert!(lp["achieved_phase_rad"][wave].as_f64().unwrap().is_finite());
    }
    assert!(s["noise_floor_contrast"].as_f64().unwrap() > 0.0);
    assert!(s["phase_iterations"].as_u64().unwrap() >= 1);
    assert!(s["anti_speckle"]["amplitude_nm"].as_f64().unwrap() > 0.0);
    assert!(s["anti_speckle"]["phase_rad"].as_f64().unwrap().abs() <= std::f64::consts::PI);
    for k in ["point", "pixel", "disc"] {
        assert!(s["final_contrast"][k].as_f64().unwrap().is_finite());
    }
    assert!(s["runtime_s"].as_f64().unwrap() > 0.0);
    // Calibrated images keep their negative pixels (Fig. 4).
    let fits = std::fs::read(out.join("after.fits")).unwrap();
    assert!(fits.len() % 2880 == 0 && fits.starts_with(b"SIMPLE"));
    let scan = std::fs::read_to_string(out.join("phase_scan.csv")).unwrap();
    assert!(scan.starts_with("phase_iteration,phase_rad,contrast_pixel"));
}

#[test]
fn lab_output_is_reproducible_byte_for_byte() {
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    assert_eq!(run("lab", SMALL_LAB, a.path()).0, 0);
    assert_eq!(run("lab", SMALL_LAB, b.path()).0, 0);
    for f in ["after.fits", "before.fits", "phase_scan.csv"] {
        let x = std::fs::read(a.path().join("out").join(f)).unwrap();
        let y = std::fs::read(b.path().join("out").join(f)).unwrap();
        assert!(x == y, "{f} differs between two runs with the same seed");
    }
}

#[test]
fn slopes_writes_csv_with_the_issue_columns_and_two_maps() {
    let dir = tempfile::tempdir().unwrap();
    let (code, _, err) = run("slopes", SLOPES, dir.path());
    assert_eq!(code, 0, "{err}");
    let out = dir.path().join("out");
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
    assert!(out.join("x_slopes.png").is_file() && out.join("y_slopes.png").is_file());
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

#[test]
fn unknown_fields_and_bad_toml_are_one_line_errors() {
    assert_rejected(
        "lab",
        &format!("{SMALL_LAB}[wfs]\nlenslets = 3\n"),
        "lenslets",
    );
    assert_rejected("slopes", "waves = 3", "line 1");
}
