//! The comparison machinery of `snwfc-bench`: `--export` writes the reference values
//! the library computes, and the scripts of `bench/compare/` refuse to time work whose numbers
//! differ from ours.
//!
//! The Rust half always runs: the exported references equal what the library computes, and
//! obey the physics they stand for (Parseval, the on-axis peak, the slopes' closed form against
//! the numeric edge integrals). The Python half runs only where `bench/compare/.venv` exists
//! (`bash bench/compare/setup.sh`; `.ci/run` makes it before the tests, so in CI it always
//! runs): the scripts' agreement checks pass on the true references and fail, with a non-zero
//! exit, on deliberately perturbed ones. The check of every row on the true references is CI's
//! `bench/compare/ci.sh` step, not repeated here.

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn export(dir: &Path, only: &str) {
    let out = Command::new(env!("CARGO_BIN_EXE_snwfc-bench"))
        .current_dir(repo())
        .args(["--only", only, "--export"])
        .arg(dir)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "export failed: {stderr}");
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// `a == b` up to serde_json's parsing (without its `float_roundtrip` feature a parsed float
/// may be one or two ulps off the written one; the scripts' parser is exact).
fn assert_parsed_eq(parsed: f64, value: f64) {
    assert!(
        (parsed - value).abs() <= 4.0 * f64::EPSILON * value.abs(),
        "{parsed} vs {value}"
    );
}

/// Runs the driver's check-only mode; returns the exit code and the report's failures.
fn check_only(python: &Path, dir: &Path, rows: &str) -> (i32, Vec<String>) {
    let out = Command::new(python)
        .arg(repo().join("bench/compare/run.py"))
        .arg("--ref")
        .arg(dir)
        .args(["--rows", rows, "--threads", "1", "--check-only"])
        .output()
        .unwrap();
    let report: serde_json::Value = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|_| panic!("no JSON report: {}", String::from_utf8_lossy(&out.stderr)));
    let failures = report["failures"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap().to_string())
        .collect();
    (out.status.code().unwrap_or(-1), failures)
}

/// Writes `bad` as the `ref.json` of `row` in `dir`, runs the check-only mode on `rows` and
/// asserts that it stops the timing (exit code 3) with one failure, which contains `needle`.
fn assert_perturbed_ref_fails(
    python: &Path,
    dir: &Path,
    row: &str,
    bad: &serde_json::Value,
    rows: &str,
    needle: &str,
) {
    std::fs::write(dir.join(row).join("ref.json"), bad.to_string()).unwrap();
    let (code, failures) = check_only(python, dir, rows);
    assert_eq!(code, 3, "a perturbed reference must fail: {failures:?}");
    assert_eq!(failures.len(), 1, "{failures:?}");
    assert!(failures[0].contains(needle), "{failures:?}");
}

fn venv_python() -> Option<PathBuf> {
    let p = repo().join("bench/compare/.venv/bin/python");
    if p.exists() {
        Some(p)
    } else {
        println!(
            "Python half skipped: bench/compare/.venv is absent (bash bench/compare/setup.sh)"
        );
        None
    }
}

#[test]
fn exported_psf_reference_is_the_library_psf_and_scripts_check_it() {
    let dir = tempfile::tempdir().unwrap();
    export(dir.path(), "psf_512");
    let d = dir.path().join("psf_512_in_2048");
    let r = json(&d.join("ref.json"));
    // The library's PSF, computed here independently of the export.
    let g = optics_core::Grid::pupil_across(512).unwrap();
    let a = pupil::circular_pupil(&g, 10).unwrap();
    let wf = optics_core::Wavefront::from_field(
        a.mapv(|v| num_complex::Complex64::new(v, 0.0)),
        g,
        1e-6,
    )
    .unwrap();
    let img = optics_core::FftPropagator::new(&g, 2048)
        .unwrap()
        .intensity(&wf)
        .unwrap();
    let peak = img.iter().fold(0.0, |m: f64, v| m.max(*v));
    assert_parsed_eq(r["peak"].as_f64().unwrap(), peak);
    assert_parsed_eq(r["total"].as_f64().unwrap(), img.sum());
    // Physics of the exported numbers: Parseval (unitary propagator), and the on-axis peak
    // |dx du sum P|^2 with dx du = 1 / 2048.
    let power = r["pupil_power"].as_f64().unwrap();
    assert!((r["total"].as_f64().unwrap() / power - 1.0).abs() < 1e-12);
    let on_axis = (a.sum() / 2048.0).powi(2);
    assert!((peak / on_axis - 1.0).abs() < 1e-12, "{peak} vs {on_axis}");

    let Some(python) = venv_python() else { return };
    let (code, failures) = check_only(&python, dir.path(), "psf_512_in_2048");
    assert_eq!(code, 0, "{failures:?}");
    assert!(failures.is_empty());
    // A reference peak off by 1e-5 (ten times the tolerance) must stop the timing.
    let mut bad = r.clone();
    bad["peak"] = serde_json::json!(peak * (1.0 + 1e-5));
    let rows = "psf_512_in_2048";
    assert_perturbed_ref_fails(
        &python,
        dir.path(),
        rows,
        &bad,
        rows,
        "psf_512_in_2048: peak",
    );
}

#[test]
fn exported_slopes_are_the_library_slopes_and_scripts_check_them() {
    use dm::{Origin, SineWave, SineWaveSet};
    let dir = tempfile::tempdir().unwrap();
    export(dir.path(), "shwfs");
    let closed = json(&dir.path().join("shwfs_slopes_closed_form/ref.json"));
    let numeric = json(&dir.path().join("shwfs_slopes_numeric/ref.json"));
    let set = SineWaveSet::new(
        vec![
            SineWave::new(0.13, 1.0, 4.0, 0.0).unwrap(),
            SineWave::new(0.064, 28.7, 2.95, 0.0).unwrap(),
        ],
        Origin::Corner,
    );
    let s = wfs::ShackHartmann::lab().closed_form_slopes(&set);
    let (cx, cy) = (floats(&closed["sx"]), floats(&closed["sy"]));
    assert_eq!((cx.len(), cy.len()), (s.x.len(), s.y.len()));
    for (a, b) in cx.iter().chain(&cy).zip(s.x.iter().chain(&s.y)) {
        assert_parsed_eq(*a, *b);
    }
    // Eq. 4's closed form is the exact subaperture mean of the gradient; the edge integrals of
    // the sampled phase (Simpson, 16 intervals) approach it at this level.
    let (nx, ny) = (floats(&numeric["sx"]), floats(&numeric["sy"]));
    let max = s.x.iter().chain(&s.y).fold(0.0, |m: f64, v| m.max(v.abs()));
    for (a, b) in s.x.iter().chain(&s.y).zip(nx.iter().chain(&ny)) {
        assert!((a - b).abs() < 1e-6 * max, "{a} vs {b}");
    }

    let Some(python) = venv_python() else { return };
    let rows = "shwfs_slopes_closed_form,shwfs_slopes_numeric";
    let (code, failures) = check_only(&python, dir.path(), rows);
    assert_eq!(code, 0, "{failures:?}");
    // One slope off by 1e-4 of the largest: the closed-form row fails, the numeric one passes.
    let mut bad = closed.clone();
    bad["sx"][100] = serde_json::json!(s.x[100] + 1e-4 * max);
    let row = "shwfs_slopes_closed_form";
    assert_perturbed_ref_fails(&python, dir.path(), row, &bad, rows, row);
}

#[test]
fn compare_without_the_venv_says_how_to_make_it_and_carries_on() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_snwfc-bench"))
        .current_dir(repo())
        .args(["--only", "shwfs", "--repeats", "1", "--compare"])
        .args(["--python", "/nonexistent/python", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let skip: Vec<_> = stdout
        .lines()
        .filter(|l| l.contains("bench/compare/setup.sh"))
        .collect();
    assert_eq!(skip.len(), 1, "{stdout}");
    let report = json(&dir.path().join("bench.json"));
    assert!(report["rows"].as_array().unwrap().len() >= 2);
    assert!(report.get("comparison").is_none());
}

#[test]
fn repeats_out_of_range_is_bad_input_in_one_line() {
    for repeats in ["0", "1001"] {
        let out = Command::new(env!("CARGO_BIN_EXE_snwfc-bench"))
            .current_dir(repo())
            .args(["--repeats", repeats, "--only", "shwfs"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(
            err.contains("repeats") && err.contains("[1, 1000]"),
            "{err}"
        );
    }
}
