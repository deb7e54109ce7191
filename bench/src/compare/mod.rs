//! The side-by-side comparison with the tools users would pick instead: numpy, pyFFTW and
//! HCIPy, through the scripts in `bench/compare/`.
//!
//! Two halves:
//! - [`export`] writes, for each compared row, the inputs the Python scripts need (FITS images
//!   of 64-bit floats, complex fields as `_re`/`_im` pairs) and the reference outputs computed
//!   here by the library (`ref.json`, plus FITS images where a whole image is compared). The
//!   scripts recompute the same quantities and refuse to time a row whose numbers differ from
//!   ours beyond the tolerance written in the script: a comparison of different work is no
//!   comparison.
//! - [`run_python`] runs `bench/compare/run.py` from the local virtual environment
//!   (`bench/compare/setup.sh` creates it), reads its JSON (medians, minimums, package
//!   versions, the agreement reached) and [`Comparison::attach`] pairs each result with our
//!   row of the same key (the name's first word).

pub mod export;
mod export_scc;

use crate::report::Row;
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Python of the comparison's virtual environment, relative to the repository root.
pub const VENV_PYTHON: &str = "bench/compare/.venv/bin/python";
/// The comparison driver, relative to the repository root.
pub const DRIVER: &str = "bench/compare/run.py";

/// The key of a row: the first word of its name.
pub fn row_key(name: &str) -> &str {
    name.split_whitespace().next().unwrap_or(name)
}

/// One result of the Python driver.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PythonRow {
    /// Our row's key.
    pub row: String,
    /// The tool and how it was used (e.g. `numpy.fft (pocketfft), 1 thread`).
    pub tool: String,
    /// Median, milliseconds.
    pub median_ms: f64,
    /// Minimum, milliseconds.
    pub min_ms: f64,
    /// Repeats timed.
    pub repeats: usize,
    /// True when the time is an estimate (e.g. one mode timed, times the number of modes).
    #[serde(default)]
    pub estimate: bool,
    /// How it was checked against our numbers before timing.
    pub agreement: String,
    /// Ours over theirs (below 1 is faster), filled by [`Comparison::attach`].
    #[serde(default)]
    pub ratio: Option<f64>,
    /// Our median it was divided by, milliseconds.
    #[serde(default)]
    pub ours_median_ms: Option<f64>,
    /// Our minimum over theirs: less sensitive than the medians' ratio to load from other
    /// processes, since ours and theirs are timed one after the other.
    #[serde(default)]
    pub ratio_min: Option<f64>,
}

/// The Python side of `bench.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Comparison {
    /// The interpreter and its version.
    pub python: String,
    /// Package versions (numpy, scipy, hcipy, pyfftw, astropy).
    pub packages: std::collections::BTreeMap<String, String>,
    /// Threads given to the tools that can use several (pyFFTW, BLAS).
    pub threads: usize,
    /// The results.
    pub rows: Vec<PythonRow>,
    /// Rows whose agreement check failed (not timed), one line each.
    #[serde(default)]
    pub failures: Vec<String>,
}

impl Comparison {
    /// Fills each result's ratio from our row with the same key. The per-mode SCC calibration
    /// has no row of ours of its own: ours is the whole calibration's median over its modes
    /// (written in the result's tool text).
    pub fn attach(&mut self, ours: &[Row], modes: Option<usize>) {
        for r in &mut self.rows {
            let mine = ours.iter().find(|o| row_key(&o.name) == r.row);
            let (med, min) = match (mine, r.row.as_str(), modes) {
                (Some(o), _, _) => (Some(o.median_ms), Some(o.min_ms)),
                (None, "scc_calibration_mode", Some(m)) => {
                    let cal = ours.iter().find(|o| row_key(&o.name) == "scc_calibration");
                    (
                        cal.map(|o| o.median_ms / m as f64),
                        cal.map(|o| o.min_ms / m as f64),
                    )
                }
                _ => (None, None),
            };
            r.ours_median_ms = med;
            r.ratio = med.map(|m| m / r.median_ms);
            r.ratio_min = min.map(|m| m / r.min_ms);
        }
    }
}

/// Runs the driver in `python` on the exported `dir` for `rows`; `check_only` runs the
/// agreement checks without timing. Returns the parsed report (failed checks are listed in
/// it, not errors); errors only when the driver cannot run or prints no report.
pub fn run_python(
    python: &Path,
    dir: &Path,
    rows: &[&str],
    repeats: usize,
    threads: usize,
    check_only: bool,
) -> Result<Comparison> {
    let mut cmd = std::process::Command::new(python);
    cmd.arg(DRIVER)
        .arg("--ref")
        .arg(dir)
        .arg("--rows")
        .arg(rows.join(","))
        .arg("--repeats")
        .arg(repeats.to_string())
        .arg("--threads")
        .arg(threads.to_string());
    if check_only {
        cmd.arg("--check-only");
    }
    let out = cmd
        .stderr(std::process::Stdio::inherit())
        .output()
        .with_context(|| format!("cannot run {}", python.display()))?;
    let text = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(&text).with_context(|| {
        format!(
            "{DRIVER} exited with {} and printed no report: {}",
            out.status,
            text.chars().take(300).collect::<String>()
        )
    })
}

/// `snwfc-bench --compare`: exports the references into a temporary folder, runs the driver,
/// attaches the ratios. Without the virtual environment, says in one line how to make it and
/// returns `None`.
pub fn compare(
    args: &crate::BenchArgs,
    wanted: &dyn Fn(&str) -> bool,
    ours: &[Row],
) -> Result<Option<Comparison>> {
    let python = args
        .python
        .clone()
        .unwrap_or_else(|| PathBuf::from(VENV_PYTHON));
    if !python.exists() {
        println!(
            "python comparison skipped: {} not found; create it with `bash bench/compare/setup.sh`",
            python.display()
        );
        return Ok(None);
    }
    if !Path::new(DRIVER).is_file() {
        println!("python comparison skipped: {DRIVER} not found (run from the repository root)");
        return Ok(None);
    }
    let dir = std::env::temp_dir().join(format!("snwfc-bench-compare-{}", std::process::id()));
    let keys = export::export(&dir, wanted)?;
    if keys.is_empty() {
        return Ok(None);
    }
    let result = run_python(
        &python,
        &dir,
        &keys,
        args.repeats,
        rayon::current_num_threads(),
        false,
    );
    let modes = std::fs::read_to_string(dir.join("scc").join("ref.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v["modes"].as_array().map(|m| m.len()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut c = match result {
        Ok(c) => c,
        Err(e) => {
            println!(
                "python comparison failed: {}",
                format!("{e:#}").replace('\n', " ")
            );
            return Ok(None);
        }
    };
    c.attach(ours, modes);
    for f in &c.failures {
        println!("python comparison: {f}");
    }
    Ok(Some(c))
}

/// Prints the comparison lines under our row `key`.
pub fn print_matches(c: &Comparison, key: &str) {
    for r in c.rows.iter().filter(|r| r.row == key) {
        print_one(r);
    }
}

fn print_one(r: &PythonRow) {
    let tool = format!("{}{}", r.tool, if r.estimate { " (estimate)" } else { "" });
    println!(
        "  {:<56} {:>11.2} {:>11.2} {:>13} {:>7}  {}",
        format!("vs {}", tool.chars().take(53).collect::<String>()),
        r.median_ms,
        r.min_ms,
        r.ours_median_ms
            .map(|v| format!("ours {v:.2}"))
            .unwrap_or_else(|| "-".into()),
        r.ratio
            .map(|v| format!("{v:.3}"))
            .unwrap_or_else(|| "-".into()),
        match r.ratio {
            Some(v) if v <= 1.0 => format!("{:.1}x faster", 1.0 / v),
            Some(v) => format!("{v:.1}x slower"),
            None => String::new(),
        }
    );
}

/// Prints the comparison results whose key matches none of our rows (e.g. the per-mode SCC
/// calibration, compared with our calibration's time per mode), then the Python versions.
pub fn print_unmatched(c: &Comparison, ours: &[Row]) {
    let orphans: Vec<&PythonRow> = c
        .rows
        .iter()
        .filter(|r| !ours.iter().any(|o| row_key(&o.name) == r.row))
        .collect();
    if !orphans.is_empty() {
        println!("compared rows without a row of their own (ours derived as stated):");
        for r in orphans {
            if r.row == "scc_calibration_mode" {
                println!("{} (ours: the scc_calibration median / its modes)", r.row);
            } else {
                println!("{}", r.row);
            }
            print_one(r);
        }
    }
    println!(
        "python {} ({}), {} thread(s) for pyFFTW and BLAS",
        c.python,
        c.packages
            .iter()
            .map(|(k, v)| format!("{k} {v}"))
            .collect::<Vec<_>>()
            .join(", "),
        c.threads
    );
}
