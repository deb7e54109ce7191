//! The coronagraphs and the SCC camera from Python, built from the experiments' own config
//! tables (so a Python instrument is the one the `coronagraph` and `scc` subcommands run):
//! [`PyCoronagraph`] is the GPI APLC of section 3 of the paper (apodizer designed for the
//! config) or the vortex (`kind = "vortex"`) or the four-quadrant phase mask (`kind = "fqpm"`); [`PySccCamera`] is the self-coherent camera
//! behind it (the `scc` config's optics: pupil, plate, coronagraph, reference hole).

use crate::errors::IntoPy;
use crate::optics::{Delegate, PyGrid, PyOperator, PyWavefront};
use apps::experiment::Checked;
use numpy::{IntoPyArray, PyArray2};
use optics_core::{Grid, Operator};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use snwfc::coronagraph::{CoronagraphConfig, CoronagraphKind};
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

/// The built coronagraph.
enum Built {
    Aplc(Arc<coronagraph::Aplc>),
    Vortex(Arc<coronagraph::Vortex>),
    Fqpm(Arc<coronagraph::Fqpm>),
}

/// A coronagraph of a `coronagraph` config: the APLC (default) or the vortex.
#[pyclass(name = "Coronagraph", module = "snwfc", frozen)]
pub struct PyCoronagraph {
    built: Built,
    grid: Grid,
    pupil: ndarray::Array2<f64>,
    wavelength: f64,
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
            Ok(match c.kind {
                CoronagraphKind::Aplc => {
                    let s = c.build()?;
                    Self {
                        built: Built::Aplc(Arc::new(s.aplc)),
                        grid: s.grid,
                        pupil: s.pupil,
                        wavelength,
                    }
                }
                CoronagraphKind::Vortex => {
                    let s = c.build_vortex()?;
                    Self {
                        built: Built::Vortex(Arc::new(s.vortex)),
                        grid: s.grid,
                        pupil: s.pupil,
                        wavelength,
                    }
                }
                CoronagraphKind::Fqpm => {
                    let parts = c.parts("fqpm")?;
                    let fqpm = snwfc::coronagraph::registry::fqpm(&c.kind_options(), &parts)?;
                    Self {
                        built: Built::Fqpm(Arc::new(fqpm)),
                        grid: parts.grid,
                        pupil: parts.pupil,
                        wavelength,
                    }
                }
            })
        })
        .py()
    }
    /// `"aplc"` or `"vortex"`.
    #[getter]
    fn kind(&self) -> &'static str {
        match self.built {
            Built::Aplc(_) => "aplc",
            Built::Vortex(_) => "vortex",
            Built::Fqpm(_) => "fqpm",
        }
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
        match &self.built {
            Built::Aplc(a) => a.entrance(wl),
            Built::Vortex(v) => v.entrance(wl),
            Built::Fqpm(f) => f.entrance(wl),
        }
        .py()
        .map(PyWavefront)
    }
    /// The coronagraphic image (intensity) of entrance wavefront `wf`.
    fn image<'py>(&self, py: Python<'py>, wf: &PyWavefront) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let w = &wf.0;
        let img = py.detach(|| match &self.built {
            Built::Aplc(a) => a.image(w),
            Built::Vortex(v) => v.image(w),
            Built::Fqpm(f) => f.image(w),
        });
        Ok(img.py()?.into_pyarray(py))
    }
    /// The image of `wf` without the focal mask (the contrast's reference).
    fn image_without_mask<'py>(
        &self,
        py: Python<'py>,
        wf: &PyWavefront,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let w = &wf.0;
        let img = py.detach(|| match &self.built {
            Built::Aplc(a) => a.image_without_mask(w),
            Built::Vortex(v) => v.image_without_mask(w),
            Built::Fqpm(f) => f.image_without_mask(w),
        });
        Ok(img.py()?.into_pyarray(py))
    }
    /// The peak of the unaberrated image without the mask at `wavelength` m (default: the
    /// config's): contrast = image / this.
    #[pyo3(signature = (wavelength=None))]
    fn reference_peak(&self, py: Python<'_>, wavelength: Option<f64>) -> PyResult<f64> {
        let wl = wavelength.unwrap_or(self.wavelength);
        py.detach(|| match &self.built {
            Built::Aplc(a) => a.reference_peak(wl),
            Built::Vortex(v) => v.reference_peak(wl),
            Built::Fqpm(f) => f.reference_peak(wl),
        })
        .py()
    }
    /// The APLC's optics as arrays: `apodizer` (on the entrance grid), `lyot_stop` (on the
    /// Lyot grid), `blocked` (the focal mask's blocked fraction per sample); for the vortex
    /// only `lyot_stop`.
    fn maps<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        match &self.built {
            Built::Aplc(a) => {
                d.set_item(
                    "apodizer",
                    a.apodizer().transmission().clone().into_pyarray(py),
                )?;
                d.set_item(
                    "lyot_stop",
                    a.lyot_stop().transmission().clone().into_pyarray(py),
                )?;
                d.set_item("blocked", a.focal_mask().blocked().clone().into_pyarray(py))?;
            }
            Built::Vortex(v) => {
                d.set_item(
                    "lyot_stop",
                    v.lyot_stop().transmission().clone().into_pyarray(py),
                )?;
            }
            Built::Fqpm(f) => {
                d.set_item(
                    "lyot_stop",
                    f.lyot_stop().transmission().clone().into_pyarray(py),
                )?;
            }
        }
        Ok(d)
    }
    /// The APLC's focal-mask sampling grid (lambda/D), `None` for the vortex.
    #[getter]
    fn focal_mask_grid(&self) -> Option<PyGrid> {
        match &self.built {
            Built::Aplc(a) => Some(PyGrid(*a.focal_mask().grid())),
            Built::Vortex(_) | Built::Fqpm(_) => None,
        }
    }
    /// The APLC's Lyot grid (the entrance grid for the vortex).
    #[getter]
    fn lyot_grid(&self) -> PyGrid {
        match &self.built {
            Built::Aplc(a) => PyGrid(*a.lyot_grid()),
            Built::Vortex(v) => PyGrid(*v.pupil_grid()),
            Built::Fqpm(f) => PyGrid(*f.pupil_grid()),
        }
    }
    /// The coronagraph as an operator (entrance field to image field, with its adjoint).
    fn operator(&self) -> PyOperator {
        match &self.built {
            Built::Aplc(a) => PyOperator {
                op: a.clone(),
                kind: "aplc".into(),
            },
            Built::Vortex(v) => PyOperator {
                op: v.clone(),
                kind: "vortex".into(),
            },
            Built::Fqpm(f) => PyOperator {
                op: f.clone(),
                kind: "fqpm".into(),
            },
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
