//! `snwfc sweep` refuses a bad spec before it writes anything (exit code 2, one line, no output
//! folder, no temporary case folder): a case whose estimated peak memory does not fit, the
//! `--jobs` cases at once whose estimates sum past the limit, two values that are one config,
//! a metric that no summary has. Tiny PSF cases (64 px), a fraction of a second each.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A PSF spec: the top-level `head` (e.g. `metrics = [...]`), a base of `image_size` px, and
/// the `[[parameter]]` tables `parameters`.
fn psf_spec(head: &str, image_size: usize, parameters: &str) -> String {
    format!(
        "experiment = \"psf\"\n{head}\n[base]\nimage_size = {image_size}\nbeam_ratio = 4.0\n\
         supersampling = 1\n{parameters}"
    )
}

/// Runs `snwfc sweep --spec <dir>/spec.toml --out <dir>/out [extra]` on `spec`.
fn sweep(dir: &Path, spec: &str, extra: &[&str]) -> (Output, PathBuf) {
    let path = dir.join("spec.toml");
    std::fs::write(&path, spec).unwrap();
    let out = dir.join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_snwfc"))
        .args(["sweep", "--quiet", "--spec"])
        .arg(&path)
        .arg("--out")
        .arg(&out)
        .args(extra)
        .output()
        .unwrap();
    (o, out)
}

/// Asserts `spec` is refused: exit code 2, one line naming each of `needles`, no output folder.
fn assert_refused(spec: &str, extra: &[&str], needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let (o, out) = sweep(dir.path(), spec, extra);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{needles:?}: {err}");
    for n in needles {
        common::assert_one_line_error(&err, n);
    }
    assert!(
        !out.exists(),
        "{needles:?}: the sweep wrote {}",
        out.display()
    );
}

/// The estimated peak memory of the PSF case `config` (the library's own estimate).
fn psf_estimate(config: &str) -> u64 {
    let c: snwfc::psf::PsfConfig = toml::from_str(config).unwrap();
    c.validate().unwrap();
    c.peak_memory_bytes()
}

#[test]
fn a_case_over_the_memory_limit_is_refused_before_the_first_case_runs() {
    // Case 0 (64 px, 16 MiB estimated) fits 64 MiB; case 1 (2048 px, hundreds of MiB) does
    // not. Before the check case 0 ran and its folder, `sweep.toml` and a temporary folder
    // were on disk.
    let text = psf_spec(
        "",
        64,
        "[[parameter]]\nkey = \"image_size\"\nvalues = [64, 2048]\n",
    );
    assert_refused(
        &text,
        &["--max-memory", "64M"],
        &[
            "case 1 (image_size = 2048)",
            "estimated peak memory",
            "--max-memory",
            "/ 1.1",
        ],
    );
}

#[test]
fn jobs_at_once_are_held_to_the_sum_of_their_estimates() {
    // Two cases of the same size: one fits the limit with the margin, two at once do not.
    let one = psf_estimate("image_size = 96\nbeam_ratio = 4.0\nsupersampling = 1\n");
    let limit = format!("{}", (1.65 * one as f64) as u64 + 1024);
    let text = psf_spec(
        "",
        96,
        "[[parameter]]\nkey = \"wavelength_m\"\nvalues = [1.6e-6, 1.65e-6]\n",
    );
    assert_refused(
        &text,
        &["--max-memory", &limit, "--jobs", "2"],
        &[
            "--jobs = 2",
            "the 2 largest of the 2 to run",
            "lower --jobs",
        ],
    );
    let dir = tempfile::tempdir().unwrap();
    let (o, out) = sweep(dir.path(), &text, &["--max-memory", &limit, "--jobs", "1"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("results.csv").is_file());
}

#[test]
fn values_that_are_one_config_are_refused_naming_the_parameter() {
    let text = psf_spec(
        "",
        64,
        "[[parameter]]\nkey = \"beam_ratio\"\nvalues = [4, 4.0]\n",
    );
    assert_refused(
        &text,
        &[],
        &["parameter beam_ratio: values 4 and 4.0 give the same case"],
    );
}

#[test]
fn unknown_metrics_are_refused_naming_the_closest() {
    let text = psf_spec(
        "metrics = [\"peak\", \"totl_power\"]",
        64,
        "[[parameter]]\nkey = \"beam_ratio\"\nvalues = [4.0, 8.0]\n",
    );
    assert_refused(
        &text,
        &[],
        &[
            "metrics[1] = \"totl_power\"",
            "closest \"total_power\"",
            "allowed image_size",
        ],
    );
    // A summary number that is also a swept key is the column `summary.<key>`.
    let swept = psf_spec(
        "metrics = [\"image_size\"]",
        64,
        "[[parameter]]\nkey = \"image_size\"\nvalues = [64, 96]\n",
    );
    assert_refused(&swept, &[], &["\"summary.image_size\""]);
    let dir = tempfile::tempdir().unwrap();
    let (o, out) = sweep(
        dir.path(),
        &swept.replace("[\"image_size\"]", "[\"summary.image_size\"]"),
        &[],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("groups.md").is_file());
}

/// `sweep --max-memory` takes the other subcommands' syntax: a bad value is bad input, a
/// value that fits lets the sweep through.
#[test]
fn sweep_takes_max_memory() {
    let text = psf_spec(
        "",
        64,
        "[[parameter]]\nkey = \"beam_ratio\"\nvalues = [4.0]\n",
    );
    assert_refused(&text, &["--max-memory", "12 parsecs"], &["--max-memory"]);
    let dir = tempfile::tempdir().unwrap();
    let (o, out) = sweep(dir.path(), &text, &["--max-memory", "1G"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("results.csv").is_file());
}
