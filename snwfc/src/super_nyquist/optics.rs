//! The instrument of section 3 ([`crate::instrument::Instrument`]): the pupil, the
//! aberrations (the amplitude error, then the phase screen in radians at `wavelength_m`), one
//! DM (its command in radians of wavefront at `wavelength_m`: the OPD `dm lambda_ref / (2 pi)`)
//! and, when enabled, the super-Nyquist phase plate after it. The pupil plane's phases add
//! before the one exponential, the paper's `exp(i (phi + dm + plate))`
//! ([`crate::instrument::pupil_phase`]), so the entrance field is
//!
//! `E = P (1 + a) exp(i (lambda_ref / lambda) (phi + dm + plate))`,
//!
//! and at `lambda_ref` the monochromatic field. Two instruments are built once: the simulated
//! truth and what the calibration knows (`control.calibration`: the static part of the
//! aberrations); the unaberrated and plate-free variants are views of them
//! ([`Instrument::without_aberrations`], [`Instrument::without_plates`]). The SCC camera
//! ([`scc::SccModel`], any coronagraph) images the instrument's pupil optics.

use super::aberrations::Aberrations;
use crate::error::Result;
use crate::instrument::{Camera, EntranceAberration, Instrument};
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::{AmplitudeMask, Grid, OpdElement, Operator, System, Wavefront};

/// Which aberrations an entrance field carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Aberrated {
    /// The simulated truth (quasi-static and, with `aberrations.non_static`, the rest).
    Truth,
    /// What the calibration knows (`control.calibration`: the static part).
    Known,
    /// None: the unaberrated pupil.
    Unaberrated,
}

/// The two instruments of the module docs.
#[derive(Clone)]
pub struct SccOptics {
    truth: Instrument,
    known: Instrument,
    grid: Grid,
    wavelength: f64,
}

impl SccOptics {
    /// The instruments on the setup's pupil `pupil` (entrance grid `model`'s) with the
    /// aberrations `ab`, the `plate` phase (radians at `wavelength`; `None`: no plate).
    pub(crate) fn new(
        model: &scc::SccModel,
        pupil: &Array2<f64>,
        ab: &Aberrations,
        plate: Option<&Array2<f64>>,
    ) -> Result<Self> {
        let grid = *model.grid();
        let wavelength = model.wavelength();
        let camera = Camera::new(model.image_grid(), wavelength)?;
        let flat = Array2::zeros(pupil.dim());
        let mut bare = Instrument::new(AmplitudeMask::new(grid, pupil.clone())?, camera)
            .with_dm(OpdElement::from_phase(grid, flat, wavelength)?)?;
        if let Some(plate) = plate {
            bare = bare.with_plate(OpdElement::from_phase(grid, plate.clone(), wavelength)?)?;
        }
        let aberrated = |amplitude: &Array2<f64>, phase: &Array2<f64>| -> Result<Instrument> {
            bare.clone()
                .with_aberration(EntranceAberration::amplitude_only(grid, amplitude.clone())?)?
                .with_aberration(EntranceAberration::from_phase(
                    grid,
                    phase.clone(),
                    wavelength,
                )?)
        };
        Ok(Self {
            truth: aberrated(&ab.amplitude, &ab.phase)?,
            known: aberrated(&ab.static_amplitude, &ab.static_phase)?,
            grid,
            wavelength,
        })
    }

    /// Whether the configuration has the phase plate.
    pub fn has_plate(&self) -> bool {
        self.truth.plates().next().is_some()
    }

    /// The instrument with `aberrated`'s aberrations, with the plate when `plate` (and the
    /// configuration has one), its DM flat.
    pub fn instrument(&self, aberrated: Aberrated, plate: bool) -> Instrument {
        let base = match aberrated {
            Aberrated::Truth => self.truth.clone(),
            Aberrated::Known => self.known.clone(),
            Aberrated::Unaberrated => self.truth.without_aberrations(),
        };
        if plate {
            base
        } else {
            base.without_plates()
        }
    }

    /// The pupil optics of [`SccOptics::instrument`] with the DM command `dm` (radians of
    /// wavefront at `wavelength_m`, on the entrance grid).
    pub fn pupil_optics(
        &self,
        aberrated: Aberrated,
        plate: bool,
        dm: &Array2<f64>,
    ) -> Result<System> {
        let mut instrument = self.instrument(aberrated, plate);
        instrument.set_dm(0, dm)?;
        instrument.pupil_optics()
    }

    /// The entrance field of the SCC camera at `wavelength` (metres): a flat wave through
    /// [`SccOptics::pupil_optics`].
    pub fn entrance_at(
        &self,
        aberrated: Aberrated,
        plate: bool,
        dm: &Array2<f64>,
        wavelength: f64,
    ) -> Result<Array2<Complex64>> {
        let optics = self.pupil_optics(aberrated, plate, dm)?;
        let flat = Wavefront::flat(self.grid, wavelength)?;
        Ok(optics.forward(&flat)?.into_field())
    }

    /// [`SccOptics::entrance_at`] at `wavelength_m`.
    pub fn entrance(
        &self,
        aberrated: Aberrated,
        plate: bool,
        dm: &Array2<f64>,
    ) -> Result<Array2<Complex64>> {
        self.entrance_at(aberrated, plate, dm, self.wavelength)
    }
}
