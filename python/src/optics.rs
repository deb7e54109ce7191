//! The optics from Python: [`PyGrid`] (`Grid`, pupil and focal planes), [`PyWavefront`]
//! (a complex field on a grid at a wavelength; numpy in and out), the pupils (circular, GPI),
//! sine waves (eq. 5 of the paper) and their DM phase, the Fraunhofer (FFT or MFT) and MFT
//! propagators, amplitude and phase elements, and [`PySystem`], a chain of operators with its
//! adjoint (`optics_core::System`). Every operator is a [`PyOperator`]: `forward` / `backward`
//! (the adjoint) on wavefronts.

use crate::errors::IntoPy;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2};
use optics_core::{
    AmplitudeMask, Complex64, FraunhoferPropagator, Grid, MftPropagator, Operator, PhaseScreen,
    Plane, Scratch, System, Wavefront,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::sync::Arc;

/// A square sampled plane: `n` pixels of `pixel_scale` (D in a pupil plane, lambda/D in a
/// focal plane).
#[pyclass(name = "Grid", module = "snwfc", frozen)]
#[derive(Clone, Copy)]
pub struct PyGrid(pub Grid);

#[pymethods]
impl PyGrid {
    /// A centred pupil grid of `n` pixels of `pixel_scale` D.
    #[staticmethod]
    fn pupil(n: usize, pixel_scale: f64) -> PyResult<Self> {
        Grid::pupil(n, pixel_scale).py().map(Self)
    }
    /// A pupil grid whose `n` pixels span one diameter.
    #[staticmethod]
    fn pupil_across(n: usize) -> PyResult<Self> {
        Grid::pupil_across(n).py().map(Self)
    }
    /// A focal grid of `n` pixels of `pixel_scale` lambda/D, the axis at index `n // 2`.
    #[staticmethod]
    fn focal(n: usize, pixel_scale: f64) -> PyResult<Self> {
        Grid::focal(n, pixel_scale).py().map(Self)
    }
    /// A focal grid of `n` pixels centred on the array (the axis between pixels for even `n`).
    #[staticmethod]
    fn focal_centred(n: usize, pixel_scale: f64) -> PyResult<Self> {
        Grid::focal_centred(n, pixel_scale).py().map(Self)
    }
    /// Pixels across.
    #[getter]
    fn n(&self) -> usize {
        self.0.n()
    }
    /// Pixel size (D or lambda/D).
    #[getter]
    fn pixel_scale(&self) -> f64 {
        self.0.pixel_scale()
    }
    /// The (fractional) index of coordinate 0.
    #[getter]
    fn origin(&self) -> f64 {
        self.0.origin()
    }
    /// `"pupil"` or `"focal"`.
    #[getter]
    fn plane(&self) -> &'static str {
        match self.0.plane() {
            Plane::Pupil => "pupil",
            Plane::Focal => "focal",
        }
    }
    /// The pixel coordinates along one axis.
    fn coords(&self) -> Vec<f64> {
        self.0.coords()
    }
    fn __repr__(&self) -> String {
        format!(
            "Grid.{}(n={}, pixel_scale={})",
            self.plane(),
            self.0.n(),
            self.0.pixel_scale()
        )
    }
    fn __eq__(&self, other: &Self) -> bool {
        self.0 == other.0
    }
}

/// A complex field on a grid at a wavelength (metres).
#[pyclass(name = "Wavefront", module = "snwfc")]
#[derive(Clone)]
pub struct PyWavefront(pub Wavefront);

#[pymethods]
impl PyWavefront {
    /// The wavefront of `field` (complex, `n x n`) on `grid` at `wavelength` m.
    #[new]
    fn new(
        field: PyReadonlyArray2<'_, Complex64>,
        grid: PyGrid,
        wavelength: f64,
    ) -> PyResult<Self> {
        Wavefront::from_field(field.as_array().to_owned(), grid.0, wavelength)
            .py()
            .map(Self)
    }
    /// A flat (unit) field.
    #[staticmethod]
    fn flat(grid: PyGrid, wavelength: f64) -> PyResult<Self> {
        Wavefront::flat(grid.0, wavelength).py().map(Self)
    }
    /// The field, a complex128 copy.
    #[getter]
    fn field<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<Complex64>> {
        self.0.field().clone().into_pyarray(py)
    }
    /// The grid.
    #[getter]
    fn grid(&self) -> PyGrid {
        PyGrid(*self.0.grid())
    }
    /// The wavelength, m.
    #[getter]
    fn wavelength(&self) -> f64 {
        self.0.wavelength()
    }
    /// `|field|^2`.
    fn intensity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.0.intensity().into_pyarray(py)
    }
    /// The sum of `|field|^2`.
    fn power(&self) -> f64 {
        self.0.power()
    }
    fn __repr__(&self) -> String {
        format!(
            "Wavefront(n={}, wavelength={:e})",
            self.0.grid().n(),
            self.0.wavelength()
        )
    }
}

/// A linear map between two planes and its adjoint (`optics_core::Operator`).
#[pyclass(name = "Operator", module = "snwfc", frozen)]
#[derive(Clone)]
pub struct PyOperator {
    /// The operator, shared with every `System` it is pushed into.
    pub op: Arc<dyn Operator>,
    /// What it is, for `repr`.
    pub kind: String,
}

impl PyOperator {
    /// An operator named `kind`.
    pub fn new(op: impl Operator + 'static, kind: &str) -> Self {
        Self {
            op: Arc::new(op),
            kind: kind.into(),
        }
    }
}

/// An operator reached through a pointer (an `Arc<dyn Operator>`, or a field of a shared
/// instrument) as an [`Operator`]: what `System::push` takes.
pub struct Delegate<P>(pub P);

impl<P> Operator for Delegate<P>
where
    P: std::ops::Deref + Send + Sync,
    P::Target: Operator,
{
    fn grids(&self) -> (&Grid, &Grid) {
        self.0.grids()
    }
    fn scratch_bytes(&self) -> usize {
        self.0.scratch_bytes()
    }
    fn make_scratch(&self) -> Scratch {
        self.0.make_scratch()
    }
    fn forward_into(
        &self,
        i: &Wavefront,
        o: &mut Wavefront,
        s: &mut Scratch,
    ) -> optics_core::Result<()> {
        self.0.forward_into(i, o, s)
    }
    fn backward_into(
        &self,
        i: &Wavefront,
        o: &mut Wavefront,
        s: &mut Scratch,
    ) -> optics_core::Result<()> {
        self.0.backward_into(i, o, s)
    }
}

#[pymethods]
impl PyOperator {
    /// `A wf` (the GIL is released while it runs).
    fn forward(&self, py: Python<'_>, wf: &PyWavefront) -> PyResult<PyWavefront> {
        let op = self.op.clone();
        let wf = &wf.0;
        py.detach(|| op.forward(wf)).py().map(PyWavefront)
    }
    /// The adjoint, `A* wf`.
    fn backward(&self, py: Python<'_>, wf: &PyWavefront) -> PyResult<PyWavefront> {
        let op = self.op.clone();
        let wf = &wf.0;
        py.detach(|| op.backward(wf)).py().map(PyWavefront)
    }
    /// The grid a `forward` input lives on.
    #[getter]
    fn input_grid(&self) -> PyGrid {
        PyGrid(*self.op.input_grid())
    }
    /// The grid a `forward` output lives on.
    #[getter]
    fn output_grid(&self) -> PyGrid {
        PyGrid(*self.op.output_grid())
    }
    fn __repr__(&self) -> String {
        format!("Operator({})", self.kind)
    }
}

/// A chain of operators applied in order, with its adjoint (`optics_core::System`).
#[pyclass(name = "System", module = "snwfc")]
pub struct PySystem {
    system: Arc<System>,
    kinds: Vec<String>,
}

#[pymethods]
impl PySystem {
    /// An empty system whose input lives on `entrance`.
    #[new]
    fn new(entrance: PyGrid) -> Self {
        Self {
            system: Arc::new(System::new(entrance.0)),
            kinds: Vec::new(),
        }
    }
    /// Appends `op` (its input grid must be the current output grid).
    fn push(&mut self, op: &PyOperator) -> PyResult<()> {
        let system = Arc::get_mut(&mut self.system)
            .ok_or_else(|| PyValueError::new_err("System is in use by an operator made from it"))?;
        system.push(Delegate(op.op.clone())).py()?;
        self.kinds.push(op.kind.clone());
        Ok(())
    }
    /// Number of operators.
    fn __len__(&self) -> usize {
        self.system.len()
    }
    /// The whole chain, `A_n ... A_1 wf`.
    fn forward(&self, py: Python<'_>, wf: &PyWavefront) -> PyResult<PyWavefront> {
        let s = self.system.clone();
        let wf = &wf.0;
        py.detach(|| s.forward(wf)).py().map(PyWavefront)
    }
    /// The adjoint chain, `A_1* ... A_n* wf`.
    fn backward(&self, py: Python<'_>, wf: &PyWavefront) -> PyResult<PyWavefront> {
        let s = self.system.clone();
        let wf = &wf.0;
        py.detach(|| s.backward(wf)).py().map(PyWavefront)
    }
    fn __repr__(&self) -> String {
        format!("System([{}])", self.kinds.join(", "))
    }
}

/// The Fraunhofer propagator from `pupil` to `focal` at `wavelength` m (a zero-padded FFT
/// when the focal grid is an FFT's, else an MFT).
#[pyfunction]
fn fraunhofer(pupil: PyGrid, focal: PyGrid, wavelength: f64) -> PyResult<PyOperator> {
    let p = FraunhoferPropagator::new(&pupil.0, &focal.0, wavelength).py()?;
    let kind = if p.uses_fft() {
        "fraunhofer FFT"
    } else {
        "fraunhofer MFT"
    };
    Ok(PyOperator::new(p, kind))
}

/// The matrix Fourier transform from `pupil` to `focal` (Soummer et al. 2007).
#[pyfunction]
fn mft(pupil: PyGrid, focal: PyGrid) -> PyResult<PyOperator> {
    Ok(PyOperator::new(
        MftPropagator::new(&pupil.0, &focal.0).py()?,
        "mft",
    ))
}

/// An amplitude mask (`transmission`, real, on `grid`).
#[pyfunction]
fn amplitude_mask(grid: PyGrid, transmission: PyReadonlyArray2<'_, f64>) -> PyResult<PyOperator> {
    let m = AmplitudeMask::new(grid.0, transmission.as_array().to_owned()).py()?;
    Ok(PyOperator::new(m, "amplitude mask"))
}

/// A phase screen (`phase`, radians, on `grid`).
#[pyfunction]
fn phase_screen(grid: PyGrid, phase: PyReadonlyArray2<'_, f64>) -> PyResult<PyOperator> {
    let m = PhaseScreen::new(grid.0, phase.as_array().to_owned()).py()?;
    Ok(PyOperator::new(m, "phase screen"))
}

/// The grey (area-sampled) circular pupil of diameter 1 D on `grid`.
#[pyfunction]
#[pyo3(signature = (grid, supersampling=8))]
fn circular_pupil<'py>(
    py: Python<'py>,
    grid: PyGrid,
    supersampling: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    Ok(pupil::circular_pupil(&grid.0, supersampling)
        .py()?
        .into_pyarray(py))
}

/// The grey GPI pupil (Gemini South: 7.7701 m, secondary, four spiders) on `grid`.
#[pyfunction]
#[pyo3(signature = (grid, supersampling=8))]
fn gpi_pupil<'py>(
    py: Python<'py>,
    grid: PyGrid,
    supersampling: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    Ok(pupil::gpi::pupil(&grid.0, supersampling)
        .py()?
        .into_pyarray(py))
}

/// A sine wave of the DM (eq. 5): `amplitude` rad, `angle_deg`, `cpa` cycles per aperture,
/// `phase` rad.
#[pyclass(name = "SineWave", module = "snwfc", frozen)]
#[derive(Clone, Copy)]
pub struct PySineWave(pub dm::SineWave);

#[pymethods]
impl PySineWave {
    /// The wave (errors name the parameter out of range).
    #[new]
    #[pyo3(signature = (amplitude, angle_deg, cpa, phase=0.0))]
    fn new(amplitude: f64, angle_deg: f64, cpa: f64, phase: f64) -> PyResult<Self> {
        dm::SineWave::new(amplitude, angle_deg, cpa, phase)
            .py()
            .map(Self)
    }
    /// Amplitude, rad.
    #[getter]
    fn amplitude(&self) -> f64 {
        self.0.amplitude()
    }
    /// Cycles per aperture.
    #[getter]
    fn cpa(&self) -> f64 {
        self.0.cpa()
    }
    /// Phase, rad.
    #[getter]
    fn phase(&self) -> f64 {
        self.0.phase()
    }
    fn __repr__(&self) -> String {
        format!(
            "SineWave(amplitude={}, cpa={}, phase={})",
            self.0.amplitude(),
            self.0.cpa(),
            self.0.phase()
        )
    }
}

fn wave_set(waves: Vec<PySineWave>, origin: &str) -> PyResult<dm::SineWaveSet> {
    let origin = match origin {
        "corner" => dm::Origin::Corner,
        "centre" | "center" => dm::Origin::Centre,
        o => {
            return Err(PyValueError::new_err(format!(
                "origin \"{o}\": allowed corner, centre"
            )))
        }
    };
    Ok(dm::SineWaveSet::new(
        waves.into_iter().map(|w| w.0).collect(),
        origin,
    ))
}

/// The DM phase (radians) of the sum of `waves` on `grid` (origin `"corner"`, the paper's,
/// or `"centre"`).
#[pyfunction]
#[pyo3(signature = (waves, grid, origin="corner"))]
fn sine_phase<'py>(
    py: Python<'py>,
    waves: Vec<PySineWave>,
    grid: PyGrid,
    origin: &str,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    Ok(wave_set(waves, origin)?
        .phase_map(&grid.0)
        .py()?
        .into_pyarray(py))
}

/// The DM of `waves` on `grid` as a phase element.
#[pyfunction]
#[pyo3(signature = (waves, grid, origin="corner"))]
fn sine_dm(waves: Vec<PySineWave>, grid: PyGrid, origin: &str) -> PyResult<PyOperator> {
    let e = wave_set(waves, origin)?.element(&grid.0).py()?;
    Ok(PyOperator::new(e, "sine-wave DM"))
}

/// Registers the classes and functions of this module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyGrid>()?;
    m.add_class::<PyWavefront>()?;
    m.add_class::<PyOperator>()?;
    m.add_class::<PySystem>()?;
    m.add_class::<PySineWave>()?;
    m.add_function(wrap_pyfunction!(fraunhofer, m)?)?;
    m.add_function(wrap_pyfunction!(mft, m)?)?;
    m.add_function(wrap_pyfunction!(amplitude_mask, m)?)?;
    m.add_function(wrap_pyfunction!(phase_screen, m)?)?;
    m.add_function(wrap_pyfunction!(circular_pupil, m)?)?;
    m.add_function(wrap_pyfunction!(gpi_pupil, m)?)?;
    m.add_function(wrap_pyfunction!(sine_phase, m)?)?;
    m.add_function(wrap_pyfunction!(sine_dm, m)?)?;
    Ok(())
}
