//! The DM shapes as wavelength-aware phase elements ([`optics_core::OpdElement`], hence
//! [`optics_core::Operator`]s with an adjoint):
//!
//! - a [`SineWaveSet`] (eq. 5) and a single [`SineWave`]: amplitudes are radians of wavefront
//!   phase at a design wavelength `lambda_ref`, so the element is the OPD `Phi lambda_ref /
//!   (2 pi)`, giving `Phi lambda_ref / lambda` at `lambda` and `Phi` itself, bit for bit, at
//!   `lambda_ref` ([`SineWaveSet::element`]'s numbers);
//! - a [`FourierModeSet`] with coefficients ([`ModalPhase`]): `a sum_m c_m phi_m` radians at
//!   `lambda_ref`, re-set per iteration without allocating;
//! - an [`ActuatorDm`]'s surface ([`ActuatorDm::surface_element`]): a reflective surface in
//!   metres, `4 pi s / lambda` at the wavefront's wavelength ([`ActuatorDm::phase_map`]'s
//!   numbers, bit for bit).

use crate::actuator::ActuatorDm;
use crate::error::Result;
use crate::modes::FourierModeSet;
use crate::sine::{Origin, SineWave, SineWaveSet};
use crate::synthesis::ModeSynthesis;
use ndarray::Array2;
use optics_core::{Element, Grid, OpdElement, Wavefront};

impl SineWaveSet {
    /// The summed sine waves on `grid` as a phase element whose amplitudes are radians at
    /// `reference_wavelength` (metres; module docs).
    pub fn opd_element(&self, grid: &Grid, reference_wavelength: f64) -> Result<OpdElement> {
        Ok(OpdElement::from_phase(
            *grid,
            self.phase_map(grid)?,
            reference_wavelength,
        )?)
    }
}

impl SineWave {
    /// This wave alone (eq. 5 with `origin`) on `grid`, as [`SineWaveSet::opd_element`].
    pub fn opd_element(
        &self,
        grid: &Grid,
        origin: Origin,
        reference_wavelength: f64,
    ) -> Result<OpdElement> {
        SineWaveSet::new(vec![*self], origin).opd_element(grid, reference_wavelength)
    }
}

impl ActuatorDm {
    /// The current surface on `grid` as a reflective phase element: `4 pi s / lambda` at the
    /// wavefront's wavelength.
    pub fn surface_element(&self, grid: &Grid) -> Result<OpdElement> {
        let c = grid.coords();
        Ok(OpdElement::reflective(*grid, self.surface_on(&c, &c))?)
    }

    /// Writes the current surface into an element made by [`ActuatorDm::surface_element`]
    /// (on the same grid), reusing its map.
    pub fn update_surface_element(&self, element: &mut OpdElement) -> Result<()> {
        let c = element.grid().coords();
        Ok(element.assign_map(&self.surface_on(&c, &c))?)
    }
}

/// A Fourier mode set with coefficients, applied as one phase element: `a sum_m c_m phi_m`
/// radians at the reference wavelength (the SCC's DM command, paper section 3). The modes'
/// exponentials and the phase map are made once ([`ModeSynthesis`]), so
/// [`ModalPhase::set_coefficients`] does not allocate.
#[derive(Debug, Clone)]
pub struct ModalPhase {
    set: FourierModeSet,
    synthesis: ModeSynthesis,
    synthesis_scratch: (Vec<f64>, Vec<f64>),
    phase: Array2<f64>,
    coefficients: Vec<f64>,
    element: OpdElement,
}

impl ModalPhase {
    /// The flat command (all coefficients 0) of `set` on `grid`, with mode amplitude
    /// `amplitude` radians at `reference_wavelength` (metres).
    pub fn new(
        set: FourierModeSet,
        grid: &Grid,
        amplitude: f64,
        reference_wavelength: f64,
    ) -> Result<Self> {
        optics_core::error::check(
            "amplitude",
            amplitude,
            amplitude.is_finite(),
            "finite (radians)",
        )?;
        let coefficients = vec![0.0; set.len()];
        let synthesis = ModeSynthesis::new(&set, grid, amplitude);
        let mut synthesis_scratch = synthesis.make_scratch();
        let mut phase = Array2::zeros((grid.n(), grid.n()));
        synthesis.phase_into(&coefficients, &mut synthesis_scratch, &mut phase)?;
        Ok(Self {
            element: OpdElement::from_phase(*grid, phase.clone(), reference_wavelength)?,
            set,
            synthesis,
            synthesis_scratch,
            phase,
            coefficients,
        })
    }

    /// Sets the coefficients (one per mode, finite) and recomputes the phase map, in place
    /// (no allocation).
    pub fn set_coefficients(&mut self, coefficients: &[f64]) -> Result<()> {
        self.synthesis
            .phase_into(coefficients, &mut self.synthesis_scratch, &mut self.phase)?;
        self.element.assign_map(&self.phase)?;
        self.coefficients.copy_from_slice(coefficients);
        Ok(())
    }

    /// The current coefficients.
    pub fn coefficients(&self) -> &[f64] {
        &self.coefficients
    }

    /// The mode set.
    pub fn set(&self) -> &FourierModeSet {
        &self.set
    }

    /// The element (its map is the phase at the reference wavelength).
    pub fn element(&self) -> &OpdElement {
        &self.element
    }
}

impl Element for ModalPhase {
    fn grid(&self) -> &Grid {
        self.element.grid()
    }
    fn forward_in_place(&self, wf: &mut Wavefront) -> optics_core::Result<()> {
        self.element.forward_in_place(wf)
    }
    fn backward_in_place(&self, wf: &mut Wavefront) -> optics_core::Result<()> {
        self.element.backward_in_place(wf)
    }
}
