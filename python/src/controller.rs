//! The section 3 loop one correction step at a time from Python ([`PySccController`] over
//! [`snwfc::super_nyquist::SccController`]): the calibration (cached in `cache_dir` when given),
//! then `step(frame, dm)` with both numpy arrays borrowed without a copy and the DM updated in
//! place, the GIL released. `frame(dm, iteration)` is the simulated SCC frame the `scc` run
//! uses; a frame from elsewhere takes the same path.

use crate::errors::IntoPy;
use crate::experiments::PyProgress;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2, PyReadwriteArray2};
use pyo3::prelude::*;
use snwfc::super_nyquist::{self as physics, SccConfig, SccController};
use std::path::PathBuf;

/// The calibrated SCC loop of an `scc` config, one correction step per call.
#[pyclass(name = "SccController", module = "snwfc")]
pub struct PySccController(SccController, f64);

#[pymethods]
impl PySccController {
    /// The controller of an `scc` config (a dict, a TOML path, or `None` for the preset)
    /// with `overrides`, validated as the CLI does; the calibration is read from `cache_dir`
    /// when it holds this configuration's, else computed (progress to the callable
    /// `progress(event, what, steps)`) and saved there. Without `cache_dir` nothing is cached.
    #[staticmethod]
    #[pyo3(signature = (config=None, overrides=None, cache_dir=None, progress=None))]
    fn from_config(
        py: Python<'_>,
        config: Option<Bound<'_, PyAny>>,
        overrides: Option<Bound<'_, PyAny>>,
        cache_dir: Option<PathBuf>,
        progress: Option<Py<PyAny>>,
    ) -> PyResult<Self> {
        let mut c: SccConfig = crate::instruments::load_checked(py, "scc", config, overrides)?;
        c.cache.enabled = cache_dir.is_some();
        c.cache.dir = cache_dir;
        let progress = PyProgress(progress);
        let ctrl = py
            .detach(|| {
                let s = physics::setup(&c)?;
                SccController::new(&c, s, &progress)
            })
            .py()?;
        Ok(Self(ctrl, 0.0))
    }

    /// The number of calibrated modes.
    #[getter]
    fn modes(&self) -> usize {
        self.0.modes()
    }

    /// What the cache did: `"disabled"`, `"reused"` or `"computed: <why>"`.
    #[getter]
    fn cache(&self) -> String {
        self.0.cache_status().to_string()
    }

    /// A flat DM command (zeros on the entrance grid, radians of wavefront).
    fn flat_dm<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        ndarray::Array2::<f64>::zeros(self.0.setup().pupil.dim()).into_pyarray(py)
    }

    /// The simulated SCC frame (reference hole open, the run's photon noise for `iteration`)
    /// of the config's aberrated entrance with the DM phase `dm`.
    #[pyo3(signature = (dm, iteration=1))]
    fn frame<'py>(
        &mut self,
        py: Python<'py>,
        dm: PyReadonlyArray2<'_, f64>,
        iteration: usize,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let dm = dm.as_array().to_owned();
        let f = py.detach(|| self.0.frame(&dm, iteration)).py()?;
        Ok(f.into_pyarray(py))
    }

    /// One correction step: `I-` from the SCC `frame`, the least-squares coefficients and the
    /// DM command, added to `dm` in place (a writeable float64 array on the entrance grid;
    /// neither array is copied).
    fn step(
        &mut self,
        py: Python<'_>,
        frame: PyReadonlyArray2<'_, f64>,
        mut dm: PyReadwriteArray2<'_, f64>,
    ) -> PyResult<()> {
        let frame = frame.as_array();
        let mut dm = dm.as_array_mut();
        let ctrl = &mut self.0;
        let (r, seconds) = py.detach(|| {
            let start = std::time::Instant::now();
            let r = ctrl.step(frame, &mut dm);
            (r, start.elapsed().as_secs_f64())
        });
        self.1 = seconds;
        r.py()
    }

    /// The wall time of the last `step`'s Rust work inside the call, seconds (for the
    /// overhead bench: the rest of the call's wall time is the binding's).
    #[getter]
    fn last_step_seconds(&self) -> f64 {
        self.1
    }

    /// The science image (reference hole closed, contrast units) with the DM phase `dm`.
    fn science<'py>(
        &mut self,
        py: Python<'py>,
        dm: PyReadonlyArray2<'_, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let dm = dm.as_array().to_owned();
        let img = py.detach(|| self.0.science(&dm)).py()?;
        Ok(img.into_pyarray(py))
    }

    /// The dark-hole contrast of a science image (the run's scored pixels and estimator).
    fn contrast(&self, science: PyReadonlyArray2<'_, f64>) -> PyResult<f64> {
        let s = science.as_array().to_owned();
        let n = self.0.setup().model.image_size();
        if s.dim() != (n, n) {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "science: must be {n}x{n} (the image size), got {}x{}",
                s.nrows(),
                s.ncols()
            )));
        }
        Ok(self.0.contrast(&s))
    }

    /// The last step's `I-` measurement (real parts then imaginary parts).
    fn measurement<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.0.measurement().to_vec().into_pyarray(py)
    }

    /// The last step's coefficients (one per mode, gain applied).
    fn coefficients<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.0.coefficients().to_vec().into_pyarray(py)
    }

    /// `repeat` correction steps on `frame` and a copy of `dm` timed in Rust alone (seconds
    /// per step; for the overhead bench `python/bench/overhead.py`, not a user API).
    fn bench_step(
        &mut self,
        py: Python<'_>,
        frame: PyReadonlyArray2<'_, f64>,
        dm: PyReadonlyArray2<'_, f64>,
        repeat: usize,
    ) -> PyResult<f64> {
        let frame = frame.as_array();
        let mut dm = dm.as_array().to_owned();
        py.detach(|| {
            let start = std::time::Instant::now();
            for _ in 0..repeat.max(1) {
                self.0.step(frame, &mut dm)?;
            }
            Ok::<_, snwfc::Error>(start.elapsed().as_secs_f64() / repeat.max(1) as f64)
        })
        .py()
    }

    fn __repr__(&self) -> String {
        format!(
            "SccController({} modes, cache {})",
            self.0.modes(),
            self.0.cache_status()
        )
    }
}

/// Registers the class of this module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySccController>()
}
