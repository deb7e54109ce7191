//! The experiments from Python: a config (TOML text, from a file, a dict or a preset) and
//! `--set`-style overrides in; the report out, with its images as numpy arrays and its
//! `summary.json` text exactly as the binary writes it. The run releases the GIL and reports
//! progress to a Python callback `progress(event, what, steps)` (`event` is `"start"`,
//! `"tick"` or `"step"`).

use crate::errors::IntoPy;
use apps::cmd;
use apps::experiment::{run_in_memory, Experiment, Report};
use apps::output::Artefact;
use numpy::IntoPyArray;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use snwfc::Progress;
use std::path::{Path, PathBuf};

/// The experiments, by subcommand name.
pub const EXPERIMENTS: &[&str] = &["psf", "null", "lab", "coronagraph", "scc", "slopes"];

/// Progress forwarded to a Python callable (called with the GIL re-acquired, from whichever
/// thread reports; an exception in the callback is printed and ignored).
pub(crate) struct PyProgress(pub(crate) Option<Py<PyAny>>);

impl PyProgress {
    fn call(&self, event: &str, what: &str, steps: u64) {
        if let Some(f) = &self.0 {
            Python::attach(|py| {
                if let Err(e) = f.call1(py, (event, what, steps)) {
                    e.print(py);
                }
            });
        }
    }
}

impl Progress for PyProgress {
    fn start(&self, what: &str, steps: u64) {
        self.call("start", what, steps);
    }
    fn tick(&self) {
        self.call("tick", "", 1);
    }
    fn step(&self, what: &str) {
        self.call("step", what, 0);
    }
}

/// Runs experiment `name` in memory (the binary's checks, then the run).
pub fn run_named(
    name: &str,
    text: &str,
    origin: &str,
    set: &[String],
    max_memory: Option<u64>,
    out: &Path,
    progress: &dyn Progress,
) -> anyhow::Result<Report> {
    fn go<E: Experiment>(
        a: (&str, &str, &[String], Option<u64>, &Path, &dyn Progress),
    ) -> anyhow::Result<Report> {
        run_in_memory::<E>(a.0, a.1, a.2, a.3, a.4, a.5)
    }
    let a = (text, origin, set, max_memory, out, progress);
    match name {
        "psf" => go::<cmd::psf::Psf>(a),
        "null" => go::<cmd::null::Null>(a),
        "lab" => go::<cmd::lab::Lab>(a),
        "coronagraph" => go::<cmd::coronagraph::Coronagraph>(a),
        "scc" => go::<cmd::scc::Scc>(a),
        "slopes" => go::<cmd::slopes::Slopes>(a),
        _ => Err(apps::failure::BadInput(format!(
            "unknown experiment \"{name}\": allowed {}",
            EXPERIMENTS.join(", ")
        ))
        .into()),
    }
}

/// A scratch folder for a run without `out` (removed after the run).
fn scratch_dir() -> PathBuf {
    use std::sync::atomic::{AtomicU64, Ordering};
    static N: AtomicU64 = AtomicU64::new(0);
    std::env::temp_dir().join(format!(
        "snwfc-py-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ))
}

/// Runs experiment `name` on the TOML `text` (named `origin` in error messages) with the
/// `set` overrides (`key.path=value`); returns a dict of `message`, `warnings`, `details`,
/// `json` (file name -> text, e.g. `summary.json`), `images` (stem -> float64 array, the
/// FITS images and cubes), `fields` (stem -> complex128 array) and `tables` (file name ->
/// (columns, float64 array)) and `rust_seconds` (the wall time of the Rust run inside this
/// call, for the overhead bench). `out` keeps a run's cache (the SCC calibration); without it a
/// scratch folder is used and removed.
#[pyfunction]
#[pyo3(signature = (name, text, origin, set, max_memory=None, out=None, progress=None))]
#[allow(clippy::too_many_arguments)]
fn run_experiment<'py>(
    py: Python<'py>,
    name: &str,
    text: &str,
    origin: &str,
    set: Vec<String>,
    max_memory: Option<u64>,
    out: Option<PathBuf>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let progress = PyProgress(progress);
    let (dir, scratch) = match out {
        Some(d) => (d, false),
        None => (scratch_dir(), true),
    };
    let (report, seconds) = py.detach(|| {
        let start = std::time::Instant::now();
        let r = run_named(name, text, origin, &set, max_memory, &dir, &progress);
        let seconds = start.elapsed().as_secs_f64();
        if scratch {
            let _ = std::fs::remove_dir_all(&dir);
        }
        (r, seconds)
    });
    let d = report_dict(py, report.py()?)?;
    d.set_item("rust_seconds", seconds)?;
    Ok(d)
}

/// The report as the dict of [`run_experiment`] (the arrays move into numpy, uncopied when
/// no other artefact shares them).
fn report_dict(py: Python<'_>, report: Report) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("message", &report.summary)?;
    d.set_item("warnings", PyList::new(py, &report.warnings)?)?;
    d.set_item("details", PyList::new(py, &report.details)?)?;
    let (json, images, fields, tables) = (
        PyDict::new(py),
        PyDict::new(py),
        PyDict::new(py),
        PyDict::new(py),
    );
    // The PNG views share their pixels with the FITS images: drop them first so that the
    // FITS arrays are uniquely held and move into numpy without a copy.
    let kept: Vec<Artefact> = report
        .artefacts
        .into_iter()
        .filter(|a| {
            !matches!(
                a,
                Artefact::Image { .. } | Artefact::Panels { .. } | Artefact::Lines { .. }
            )
        })
        .collect();
    for a in kept {
        match a {
            Artefact::Fits { stem, data, .. } => {
                images.set_item(stem, data.into_owned().into_pyarray(py))?
            }
            Artefact::ComplexNpy { stem, data } => fields.set_item(stem, data.into_pyarray(py))?,
            Artefact::Json { name, text } => json.set_item(name, text)?,
            Artefact::Csv { name, header, rows } => {
                let cols = header.len();
                let flat: Vec<f64> = rows.into_iter().flatten().collect();
                let n = flat.len().checked_div(cols).unwrap_or(0);
                let arr = ndarray::Array2::from_shape_vec((n, cols), flat)
                    .map_err(|e| PyValueError::new_err(e.to_string()))?;
                tables.set_item(name, (header, arr.into_pyarray(py)))?
            }
            _ => {}
        }
    }
    d.set_item("json", json)?;
    d.set_item("images", images)?;
    d.set_item("fields", fields)?;
    d.set_item("tables", tables)?;
    Ok(d)
}

/// The TOML text of an experiment's preset or a shipped config (`snwfc config print NAME`).
#[pyfunction]
fn preset(name: &str) -> PyResult<String> {
    match apps::config::preset(name) {
        Some(text) => text.py(),
        None => Err(PyValueError::new_err(format!(
            "unknown experiment \"{name}\": allowed {}",
            apps::config::PRESETS.join(", ")
        ))),
    }
}

/// The names [`preset`] knows.
#[pyfunction]
fn presets() -> Vec<&'static str> {
    apps::config::PRESETS.to_vec()
}

/// A config given as JSON text (a Python dict through `json.dumps`) as TOML text.
#[pyfunction]
fn toml_from_json(json: &str) -> PyResult<String> {
    let value: serde_json::Value =
        serde_json::from_str(json).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let table = toml::Value::try_from(value)
        .map_err(|e| PyValueError::new_err(format!("config dict: {e}")))?;
    if !table.is_table() {
        return Err(PyValueError::new_err("config dict: expected a dict"));
    }
    toml::to_string(&table).map_err(|e| PyValueError::new_err(format!("config dict: {e}")))
}

/// One override `key.path=value` of a value given as JSON text, written as TOML.
#[pyfunction]
fn override_from_json(key: &str, json: &str) -> PyResult<String> {
    let value: serde_json::Value =
        serde_json::from_str(json).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let value = toml::Value::try_from(value)
        .map_err(|e| PyValueError::new_err(format!("override {key}: {e}")))?;
    Ok(format!("{key}={value}"))
}

/// Seconds per run of experiment `name` timed in Rust alone (`repeat` runs of the same
/// in-memory path, no Python object made; caches in `out`): the baseline of the Python
/// overhead bench (`python/bench/overhead.py`).
#[pyfunction]
#[pyo3(signature = (name, text, repeat, out=None))]
fn bench_rust(
    py: Python<'_>,
    name: &str,
    text: &str,
    repeat: usize,
    out: Option<PathBuf>,
) -> PyResult<f64> {
    py.detach(|| {
        let dir = out.unwrap_or_else(scratch_dir);
        let start = std::time::Instant::now();
        for _ in 0..repeat.max(1) {
            let r = run_named(name, text, "<bench>", &[], None, &dir, &snwfc::NoProgress)?;
            std::hint::black_box(r);
        }
        Ok::<_, anyhow::Error>(start.elapsed().as_secs_f64() / repeat.max(1) as f64)
    })
    .py()
}

/// Registers the functions of this module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(run_experiment, m)?)?;
    m.add_function(wrap_pyfunction!(preset, m)?)?;
    m.add_function(wrap_pyfunction!(presets, m)?)?;
    m.add_function(wrap_pyfunction!(toml_from_json, m)?)?;
    m.add_function(wrap_pyfunction!(override_from_json, m)?)?;
    m.add_function(wrap_pyfunction!(bench_rust, m)?)?;
    m.add("EXPERIMENTS", EXPERIMENTS.to_vec())?;
    Ok(())
}
