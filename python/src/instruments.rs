//! The coronagraphs and the SCC camera from Python, built from the experiments' own config
//! tables (so a Python instrument is the one the `coronagraph` and `scc` subcommands run):
//! [`PyCoronagraph`] is any kind of the coronagraph registry (the GPI APLC of section 3 of the
//! paper with its apodizer designed for the config, the vortex, the four-quadrant phase mask),
//! built as the `coronagraph` subcommand builds it; [`PySccCamera`] is the self-coherent camera
//! behind it (the `scc` config's optics: pupil, plate, coronagraph, reference hole).

use crate::errors::IntoPy;
use crate::optics::{Delegate, PyGrid, PyOperator, PyWavefront};
use apps::experiment::Checked;
use numpy::{IntoPyArray, PyArray2};
use optics_core::{Grid, Operator};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use snwfc::coronagraph::CoronagraphConfig;
use snwfc::super_nyquist::{self as physics, SccConfig};
use std::sync::Arc;

/// The config of `experiment` from a Python config and overrides (the package's
/// `_config_text` and `_set_strings`: a dict, a TOML path or `None` for the preset), parsed
/// and validated as the CLI does (its peak memory estimated, which validates it whole).
pub(crate) fn load_checked<C: serde::de::DeserializeOwned + Checked>(
    py: Python<'_>,
    experiment: &str,
    config: Option<Bound<'_, PyAny>>,
    overrides: Option<Bound<'_, PyAny>>,
) -> PyResult<C> {
    let m = py.import("snwfc")?;
    let (text, origin): (String, String) = m
        .getattr("_config_text")?
        .call1((experiment, config))?
        .extract()?;
    let set: Vec<String> = m.getattr("_set_strings")?.call1((overrides,))?.extract()?;
    let c: C = apps::config::load_text(&text, &origin, &set).py()?;
    c.checked_peak_memory().py()?;
    Ok(c)
}

/// A coronagraph of a `coronagraph` config, any kind of the registry
/// ([`snwfc::coronagraph::registry`], the one the `coronagraph` subcommand builds from).
#[pyclass(name = "Coronagraph", module = "snwfc", frozen)]
pub struct PyCoronagraph {
    coronagraph: Arc<dyn coronagraph::Coronagraph>,
    /// The apodizer on the entrance grid, the focal mask's blocked fraction per sample and its
    /// grid: the kinds with an apodizer (APLC) only.
    aplc_maps: Option<AplcMaps>,
    grid: Grid,
    pupil: ndarray::Array2<f64>,
    wavelength: f64,
}

/// The APLC's own maps (module docs).
struct AplcMaps {
    apodizer: ndarray::Array2<f64>,
    blocked: ndarray::Array2<f64>,
    focal_mask_grid: Grid,
}

#[pymethods]
impl PyCoronagraph {
    /// The coronagraph of a `coronagraph` config (a dict, a TOML path, or `None` for the
    /// preset) with `overrides` (`{"key.path": value}`), validated as the CLI does; the APLC's
    /// apodizer is designed here.
    #[staticmethod]
    #[pyo3(signature = (config=None, overrides=None))]
    fn from_config(
        py: Python<'_>,
        config: Option<Bound<'_, PyAny>>,
        overrides: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let c: CoronagraphConfig = load_checked(py, "coronagraph", config, overrides)?;
        let wavelength = c.wavelength_m.get();
        py.detach(|| -> anyhow::Result<Self> {
            let kind = snwfc::coronagraph::entry(c.kind);
            let parts = c.parts(kind.name)?;
            let built = (kind.build)(&c.kind_options(), &parts)?;
            let aplc_maps = kind.uses_apodizer.then(|| AplcMaps {
                apodizer: parts.apodizer.transmission().clone(),
                blocked: parts.focal_mask.blocked().clone(),
                focal_mask_grid: *parts.focal_mask.grid(),
            });
            Ok(Self {
                coronagraph: Arc::from(built),
                aplc_maps,
                grid: parts.grid,
                pupil: parts.pupil,
                wavelength,
            })
        })
        .py()
    }
    /// The kind's name as configs spell it (`"aplc"`, `"vortex"`, `"fqpm"`).
    #[getter]
    fn kind(&self) -> &'static str {
        self.coronagraph.kind()
    }
    /// The entrance-pupil grid.
    #[getter]
    fn grid(&self) -> PyGrid {
        PyGrid(self.grid)
    }
    /// The config's wavelength, m.
    #[getter]
    fn wavelength(&self) -> f64 {
        self.wavelength
    }
    /// The grey entrance pupil.
    #[getter]
    fn pupil<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.pupil.clone().into_pyarray(py)
    }
    /// The unaberrated entrance wavefront (the pupil) at `wavelength` m (default: the
    /// config's).
    #[pyo3(signature = (wavelength=None))]
    fn entrance(&self, wavelength: Option<f64>) -> PyResult<PyWavefront> {
        let wl = wavelength.unwrap_or(self.wavelength);
        self.coronagraph.entrance(wl).py().map(PyWavefront)
    }
    /// The coronagraphic image (intensity) of entrance wavefront `wf`.
    fn image<'py>(&self, py: Python<'py>, wf: &PyWavefront) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let w = &wf.0;
        let img = py.detach(|| self.coronagraph.image(w));
        Ok(img.py()?.into_pyarray(py))
    }
    /// The image of `wf` without the focal mask (the contrast's reference).
    fn image_without_mask<'py>(
        &self,
        py: Python<'py>,
        wf: &PyWavefront,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let w = &wf.0;
        let img = py.detach(|| self.coronagraph.image_without_mask(w));
        Ok(img.py()?.into_pyarray(py))
    }
    /// The peak of the unaberrated image without the mask at `wavelength` m (default: the
    /// config's): contrast = image / this.
    #[pyo3(signature = (wavelength=None))]
    fn reference_peak(&self, py: Python<'_>, wavelength: Option<f64>) -> PyResult<f64> {
        let wl = wavelength.unwrap_or(self.wavelength);
        py.detach(|| self.coronagraph.reference_peak(wl)).py()
    }
    /// The optics as arrays: `lyot_stop` (on the Lyot grid) and, for the APLC, `apodizer` (on
    /// the entrance grid) and `blocked` (the focal mask's blocked fraction per sample).
    fn maps<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        if let Some(m) = &self.aplc_maps {
            d.set_item("apodizer", m.apodizer.clone().into_pyarray(py))?;
        }
        if let Some(stop) = self.coronagraph.lyot_stop() {
            d.set_item("lyot_stop", stop.transmission().clone().into_pyarray(py))?;
        }
        if let Some(m) = &self.aplc_maps {
            d.set_item("blocked", m.blocked.clone().into_pyarray(py))?;
        }
        Ok(d)
    }
    /// The APLC's focal-mask sampling grid (lambda/D), `None` for the other kinds.
    #[getter]
    fn focal_mask_grid(&self) -> Option<PyGrid> {
        self.aplc_maps.as_ref().map(|m| PyGrid(m.focal_mask_grid))
    }
    /// The Lyot grid (the entrance grid for the vortex and the FQPM).
    #[getter]
    fn lyot_grid(&self) -> PyGrid {
        PyGrid(*self.coronagraph.lyot_grid())
    }
    /// The coronagraph as an operator (entrance field to image field, with its adjoint).
    fn operator(&self) -> PyOperator {
        let op: Arc<dyn Operator> = self.coronagraph.clone();
        PyOperator {
            op,
            kind: self.coronagraph.kind().into(),
        }
    }
    fn __repr__(&self) -> String {
        format!("Coronagraph({}, pupil {} px)", self.kind(), self.grid.n())
    }
}

/// The SCC camera's model inside its shared setup (an operator through [`Delegate`]).
struct ModelOf(Arc<physics::Setup>);

impl std::ops::Deref for ModelOf {
    type Target = scc::SccModel;
    fn deref(&self) -> &scc::SccModel {
        &self.0.model
    }
}

/// The self-coherent camera of an `scc` config (section 3): the coronagraph with the
/// reference hole in its Lyot stop, the plate, the pupil, and the contrast normalisation.
#[pyclass(name = "SccCamera", module = "snwfc", frozen)]
pub struct PySccCamera {
    setup: Arc<physics::Setup>,
    grid: Grid,
    wavelength: f64,
}

#[pymethods]
impl PySccCamera {
    /// The camera of an `scc` config (a dict, a TOML path, or `None` for the preset) with
    /// `overrides`, validated as the CLI does.
    #[staticmethod]
    #[pyo3(signature = (config=None, overrides=None))]
    fn from_config(
        py: Python<'_>,
        config: Option<Bound<'_, PyAny>>,
        overrides: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let c: SccConfig = load_checked(py, "scc", config, overrides)?;
        let s = py.detach(|| physics::setup(&c)).py()?;
        Ok(Self {
            grid: *s.model.input_grid(),
            wavelength: c.wavelength_m.get(),
            setup: Arc::new(s),
        })
    }
    /// The entrance grid.
    #[getter]
    fn grid(&self) -> PyGrid {
        PyGrid(self.grid)
    }
    /// The wavelength, m.
    #[getter]
    fn wavelength(&self) -> f64 {
        self.wavelength
    }
    /// The grey entrance pupil.
    #[getter]
    fn pupil<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.setup.pupil.clone().into_pyarray(py)
    }
    /// The contrast normalisation (the unaberrated peak).
    #[getter]
    fn peak(&self) -> f64 {
        self.setup.peak
    }
    /// The SCC science image (intensity, fringed by the reference hole) of the entrance
    /// wavefront `wf` (the pupil field, aberrations and DM included).
    fn image<'py>(&self, py: Python<'py>, wf: &PyWavefront) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let s = &self.setup;
        let f = wf.0.field();
        let img = py.detach(|| physics::science_image(s, f));
        Ok(img.py()?.into_pyarray(py))
    }
    /// The camera as an operator (entrance field to image field, with its adjoint).
    fn operator(&self) -> PyOperator {
        PyOperator {
            op: Arc::new(Delegate(ModelOf(self.setup.clone()))),
            kind: "scc".into(),
        }
    }
    fn __repr__(&self) -> String {
        format!("SccCamera(pupil {} px)", self.grid.n())
    }
}

/// Registers the classes of this module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyCoronagraph>()?;
    m.add_class::<PySccCamera>()?;
    Ok(())
}
