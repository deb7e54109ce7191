//! `snwfc scc` end to end on a small config: every output, the summary keys, the calibration
//! cache (reused, then rejected when corrupted or from another configuration), and bad input:
//! one line on stderr, exit code 2, no panic, no output file.

mod common;
use common::{assert_files, summary};
use std::path::Path;
use std::process::Command;

const SMALL: &str = include_str!("../../configs/scc-small.toml");

fn run(config: &str, dir: &Path, out: &str) -> std::process::Output {
    common::snwfc("scc", &common::write_config(dir, config), &dir.join(out))
        .output()
        .unwrap()
}

#[test]
fn small_run_writes_outputs_and_reuses_a_verified_cache() {
    let (dir, out) = common::run_ok("scc", SMALL);
    assert_files(
        &out,
        "summary.json before.fits after.fits before.png after.png \
         dark_hole.fits dark_hole.png dark_hole_zoom.png dm_phase.fits contrast.csv contrast.png",
    );
    let s = summary(&out);
    for k in [
        "raw_contrast",
        "corrected_contrast",
        "gain",
        "gain_without_plate",
        "paper_comparable_gain",
        "corrected_over_paper",
        "normalisation",
        "calibration",
        "cost",
        "iterations",
        "modes",
        "dark_hole",
        "reference_hole",
        "sidelobe_wraps",
        "calibration_s",
        "correction_s",
        "runtime_s",
    ] {
        assert!(!s[k].is_null(), "summary lacks {k}");
    }
    for k in ["pixels", "x_range_lambda_d", "y_range_lambda_d"] {
        assert!(!s["dark_hole"][k].is_null(), "dark_hole lacks {k}");
    }
    assert!(!s["reference_hole"]["separation_d"].is_null());
    assert!(!s["reference_hole"]["diameter_d"].is_null());
    // Beam ratio 4, hole at 1.5 D along x: the side lobe wraps, and the summary says so.
    assert_eq!(s["sidelobe_wraps"].as_bool(), Some(true));
    let (raw, cor) = (
        s["raw_contrast"].as_f64().unwrap(),
        s["corrected_contrast"].as_f64().unwrap(),
    );
    // One SCC iteration lowers the dark hole's contrast.
    assert!(cor > 0.0 && cor < raw, "raw {raw:e}, corrected {cor:e}");
    for f in ["before.png", "after.png", "dark_hole.png"] {
        common::assert_png(&out.join(f), common::image_png_size(256), 16);
    }
    common::assert_png(&out.join("contrast.png"), common::LINE_PNG_SIZE, 4);
    // The Fig. 6 zoom: two panels side by side, each a crop of at most 256 pixels (shown at
    // the 560-pixel minimum display side).
    let (w, h) = common::image_png_size(256);
    common::assert_png(&out.join("dark_hole_zoom.png"), (2 * w, h), 16);
    assert!(
        s["cache"].as_str().unwrap().starts_with("computed"),
        "{}",
        s["cache"]
    );
    let first = std::fs::read(out.join("after.fits")).unwrap();
    // Second run: the cache is reused and the result is the same bytes.
    let o = run(SMALL, dir.path(), "out");
    assert!(o.status.success());
    let s2 = summary(&out);
    assert_eq!(s2["cache"].as_str(), Some("reused"));
    assert!(std::fs::read(out.join("after.fits")).unwrap() == first);
    // Corrupt the calibration cache (the folder also holds the apodizer design's and the
    // aberrations' files): detected, reported, recomputed, same result.
    let cache_dir = out.join("cache");
    let file = std::fs::read_dir(&cache_dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("scc-calibration-"))
        })
        .expect("a calibration file in the cache folder");
    let mut bytes = std::fs::read(&file).unwrap();
    let at = bytes.len() / 2;
    bytes[at] ^= 0x40;
    std::fs::write(&file, &bytes).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_snwfc"))
        .env("SOURCE_DATE_EPOCH", "1797552000") // the FITS DATE of common::snwfc's runs
        .args(["scc", "--config"])
        .arg(dir.path().join("config.toml"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("corrupted"), "stderr: {err}");
    let s3 = summary(&out);
    assert!(s3["cache"].as_str().unwrap().contains("corrupted"));
    assert!(std::fs::read(out.join("after.fits")).unwrap() == first);
    // Truncated: detected too.
    let bytes = std::fs::read(&file).unwrap();
    std::fs::write(&file, &bytes[..bytes.len() - 8]).unwrap();
    assert!(run(SMALL, dir.path(), "out").status.success());
    assert!(summary(&out)["cache"]
        .as_str()
        .unwrap()
        .contains("truncated"));
}

fn bad(config: &str, needle: &str) {
    common::assert_rejected("scc", config, needle);
}

#[test]
fn bad_input_is_one_line_exit_2_and_no_output() {
    bad(
        &format!("{SMALL}\n[reference_hole]\nseparation_d = 0.5\n"),
        "overlaps the Lyot stop",
    );
    bad(
        &format!("{SMALL}\n[phase_plate]\ncpa_factor = 1.9\n"),
        "outside the image",
    );
    bad(
        &format!("{SMALL}\n[phase_plate]\ncpa_factor = 0.4\n"),
        "phase_plate.cpa_factor",
    );
    bad(&format!("{SMALL}\nbogus = 1\n"), "bogus");
    bad(
        &format!("{SMALL}\n[control]\ngain = -1.0\n"),
        "control.gain",
    );
    // The removed boolean names its replacement.
    bad(
        &format!("{SMALL}\n[control]\ncalibrate_with_aberrations = true\n"),
        "control.calibration",
    );
    bad(
        &format!("{SMALL}\n[control]\nstatic_fraction = 1.5\n"),
        "control.static_fraction",
    );
}

/// Regression (fuzz `scc_run`, crash-fb8f522e): `wavelength_m = 1e-300` validated and the
/// summary's static phase rms came out infinite (a 20 nm screen is 1e293 rad there); below
/// 10 nm the wavelength is refused, naming the key and its range.
#[test]
fn a_wavelength_below_10_nm_is_refused() {
    for wavelength in ["1e-300", "9.9e-9"] {
        let config = format!("wavelength_m = {wavelength}\n{SMALL}");
        bad(&config, "wavelength_m");
        bad(&config, "[1e-8, 0.001)");
    }
}

fn run_threads(config: &Path, out: &Path, threads: &str) {
    let o = Command::new(env!("CARGO_BIN_EXE_snwfc"))
        .env("RAYON_NUM_THREADS", threads)
        .env("SOURCE_DATE_EPOCH", "1797552000") // same FITS DATE, same bytes
        .args(["scc", "--quiet", "--config"])
        .arg(config)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn same_seed_same_bytes_across_thread_counts() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("config.toml");
    // No cache, so each run calibrates with its own thread count.
    std::fs::write(&cfg, format!("{SMALL}\n[cache]\nenabled = false\n")).unwrap();
    let (a, b) = (dir.path().join("t1"), dir.path().join("t2"));
    run_threads(&cfg, &a, "1");
    run_threads(&cfg, &b, "2");
    for f in ["before.fits", "after.fits", "dm_phase.fits", "contrast.csv"] {
        let (x, y) = (
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
        );
        assert!(x == y, "{f} differs between 1 and 2 threads");
    }
    let strip = |p: &Path| {
        let mut s = summary(p);
        for k in ["calibration_s", "correction_s", "runtime_s", "modes_per_s"] {
            s.as_object_mut().unwrap().remove(k);
        }
        s
    };
    assert_eq!(strip(&a), strip(&b));
}

/// The sweeps of the README's "beyond the paper" (`[sweep]`: the plate's cpa and the reference
/// hole's diameter, one full one-iteration run per value, `sweep.csv`): each row is the run
/// of that one configuration. Row 1 (cpa factor 1.1, the default hole) is the main run in the
/// same folder; rows 2 and 3 are checked against separate single runs. The hole diameter
/// column is the hole actually used (the default is Mazoyer's `1.22 sqrt(2) / N_act`).
#[test]
fn sweep_rows_are_the_single_runs_of_their_configurations() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = format!("{SMALL}\n[sweep]\ncpa_factors = [1.1, 1.3]\nhole_diameters_d = [0.12]\n");
    let o = run(&cfg, dir.path(), "out");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(dir.path().join("out/sweep.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("cpa_factor,hole_diameter_d,raw_contrast,corrected_contrast,gain")
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 3);
    let mazoyer = 1.22 * 2f64.sqrt() / 16.0;
    let check = |row: &[f64], s: &serde_json::Value| {
        for (k, key) in [(2, "raw_contrast"), (3, "corrected_contrast"), (4, "gain")] {
            let v = s[key].as_f64().unwrap();
            // sweep.csv holds 11 significant digits.
            assert!(
                (row[k] / v - 1.0).abs() < 1e-10,
                "{key}: sweep {} vs single run {v}",
                row[k]
            );
        }
        let d = s["reference_hole"]["diameter_d"].as_f64().unwrap();
        assert!((row[1] / d - 1.0).abs() < 1e-10);
    };
    assert_eq!(rows[0][0], 1.1);
    assert!((rows[0][1] / mazoyer - 1.0).abs() < 1e-10);
    check(&rows[0], &summary(&dir.path().join("out")));
    for (row, extra) in [
        (&rows[1], "[phase_plate]\ncpa_factor = 1.3\n"),
        (&rows[2], "[reference_hole]\ndiameter_d = 0.12\n"),
    ] {
        let single = tempfile::tempdir().unwrap();
        let o = run(&format!("{SMALL}\n{extra}"), single.path(), "out");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        check(row, &summary(&single.path().join("out")));
    }
    // The plate's cpa moves its spot, hence the dark hole and its raw contrast.
    assert_ne!(rows[0][2], rows[1][2]);
}
