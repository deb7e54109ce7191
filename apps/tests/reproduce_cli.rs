//! `snwfc reproduce --only`: one section run alone, and `--update-readme` then replacing only
//! that section's tables (so a section's README tables can be regenerated without the 27-min
//! full run), and a bad section name refused in one line with exit code 2.

mod common;
use std::process::Command;

/// The lab section (a few seconds) with `--update-readme` on a copy of the README whose lab
/// table and APLC table have one cell each made wrong: the lab cell comes back as the code
/// computes it (and as the README prints it), the APLC cell is left as it was, and `tables.md`
/// holds the lab table alone.
#[test]
fn only_lab_replaces_the_lab_table_and_leaves_the_others() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../README.md")).unwrap();
    let lab_cell = "| phase / amplitude iterations | 1 / 0 |";
    let aplc_begin = "<!-- reproduce:aplc:begin -->";
    assert!(readme.contains(lab_cell) && readme.contains(aplc_begin));
    let broken = readme
        .replacen(lab_cell, "| phase / amplitude iterations | 9 / 9 |", 1)
        .replacen(aplc_begin, &format!("{aplc_begin}\nAPLC LEFT ALONE"), 1);
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("README.md");
    std::fs::write(&copy, &broken).unwrap();
    let out = dir.path().join("out");
    let status = Command::new(env!("CARGO_BIN_EXE_snwfc"))
        .args(["reproduce", "--quiet", "--only", "lab", "--out"])
        .arg(&out)
        .arg("--update-readme")
        .arg(&copy)
        .status()
        .unwrap();
    assert!(status.success());
    let updated = std::fs::read_to_string(&copy).unwrap();
    assert!(
        updated.contains(lab_cell),
        "the lab table was not regenerated"
    );
    assert!(
        updated.contains("APLC LEFT ALONE"),
        "another table was touched"
    );
    let tables = std::fs::read_to_string(out.join("tables.md")).unwrap();
    let names: Vec<&str> = tables
        .lines()
        .filter_map(|l| l.strip_prefix("<!-- reproduce:"))
        .filter_map(|l| l.strip_suffix(":begin -->"))
        .collect();
    assert_eq!(names, ["lab"]);
}

#[test]
fn an_unknown_section_is_refused_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_snwfc"))
        .args(["reproduce", "--only", "hubble", "--out"])
        .arg(dir.path().join("out"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    common::assert_one_line_error(&err, "unknown section `hubble`");
    assert!(err.contains("table1-broadband") && err.contains("budget"));
    assert!(err.contains("coronagraph") && err.contains("scc-segmented"));
}

/// `scc_broadband.png` from a hand-made `scc-broadband` table (the section itself runs for
/// 12 min): the PNG is written, decodes, and has the line plots' size (900 x 600), with the
/// three curves drawn (the palette's first three colours present).
#[test]
fn the_scc_broadband_plot_is_written_from_a_table() {
    use snwfc::reproduce::scc_broadband::SccBroadband;
    use snwfc::super_nyquist::broadband::{BroadbandSccSummary, FringeBlur, SpotSmear};
    let run = |w: f64, raw: f64, mono: f64, broad: f64| BroadbandSccSummary {
        fractional_width: w,
        wavelengths_m: vec![1.6e-6],
        separation_d: 1.75,
        minimum_separation_d: 1.5,
        raw_contrast: raw,
        raw_contrast_without_plate: raw,
        corrected_monochromatic_calibration: vec![mono],
        corrected_broadband_calibration: vec![broad],
        spot: SpotSmear {
            measured_lambda_d: vec![],
            expected_lambda_d: vec![],
            smear_lambda_d: 0.0,
            expected_smear_lambda_d: 0.0,
        },
        fringe: FringeBlur {
            visibility: 1.0,
            sidelobe_energy: 1.0,
        },
        monochromatic_calibration_s: 0.0,
        broadband_calibration_s: 0.0,
        modes: 1,
        runtime_s: 0.0,
    };
    let table = SccBroadband {
        runs: vec![
            (0.0, 1, run(0.0, 1.7e-6, 2.5e-7, 2.5e-7)),
            (0.02, 1, run(0.02, 1.6e-6, 1.8e-6, 5.7e-7)),
            (0.1, 1, run(0.1, 1.7e-6, 1.8e-6, 9.1e-7)),
        ],
    };
    let dir = tempfile::tempdir().unwrap();
    apps::cmd::reproduce::write_scc_broadband_plot(dir.path(), &table).unwrap();
    let img = image::open(dir.path().join("scc_broadband.png"))
        .unwrap()
        .to_rgb8();
    assert_eq!(img.dimensions(), (900, 600));
    for colour in [[31, 119, 180], [214, 39, 40], [44, 160, 44]] {
        assert!(
            img.pixels().any(|p| p.0 == colour),
            "no curve in {colour:?}"
        );
    }
}
