//! One correction step of section 3 from a frame made outside the loop (a camera, a notebook,
//! a test injecting non-finite values): `I-` from the SCC frame (paper eq. 1-3), the
//! least-squares coefficients and the DM command increment, and the three stages it shares with
//! the loop's estimator, controller and plant ([`super::correction`]), each checking its
//! output as soon as it is made: `SCC frame`, `I- measurement`, `DM coefficients`,
//! `DM command`.

use crate::error::Result;
use dm::{CommandSynthesis, ModeSynthesis};
use ndarray::{Array2, ArrayBase, ArrayView2, AsArray, DataMut, Ix2};
use num_complex::Complex64;
use optics_core::{ensure_finite, Grid};
use scc::{Calibration, Extractor, TrueField, TrueFieldScratch};

/// `I-` of `frame` at `extractor`'s dark-hole pixels into `y`, the frame and the measurement
/// checked for NaN and infinity (`SCC frame`, `I- measurement`).
pub(crate) fn measure_frame(
    extractor: &Extractor,
    frame: ArrayView2<'_, f64>,
    scratch: &mut scc::MeasureScratch,
    y: &mut [f64],
) -> Result<()> {
    ensure_finite("SCC frame", &frame)?;
    extractor.measure(frame, scratch, y)?;
    ensure_finite("I- measurement", &*y)?;
    Ok(())
}

/// The least-squares increment `-gain S y` of `calibration` (with `single`, the f32 copy of
/// `S`) into `coefficients`, checked (`DM coefficients`).
pub(crate) fn least_squares_increment(
    calibration: &Calibration,
    gain: f64,
    single: Option<&scc::ReconstructorF32>,
    y: &[f64],
    coefficients: &mut [f64],
) -> Result<()> {
    calibration.coefficients_into(y, gain, single, coefficients)?;
    ensure_finite("DM coefficients", &*coefficients)?;
    Ok(())
}

/// Adds the map of `coefficients` (made by `synthesis` into `delta`) to `dm`, checked
/// (`DM command`).
pub(crate) fn add_synthesised<S: DataMut<Elem = f64>>(
    synthesis: &CommandSynthesis,
    scratch: &mut (Vec<f64>, Vec<f64>),
    coefficients: &[f64],
    delta: &mut Array2<f64>,
    dm: &mut ArrayBase<S, Ix2>,
) -> Result<()> {
    synthesis.phase_into(coefficients, scratch, delta)?;
    *dm += &*delta;
    ensure_finite("DM command", &*dm)?;
    Ok(())
}

/// One correction step of section 3 with its buffers (made once): `I-` from an SCC frame
/// ([`Extractor::measure`]), the least-squares coefficients ([`Calibration::coefficients_into`])
/// and the DM command increment ([`ModeSynthesis::phase_into`]). Each stage's output is checked
/// as soon as it is made, and a NaN or infinity fails with an error naming that stage:
/// `SCC frame`, `I- measurement`, `DM coefficients`, `DM command`. The loop ([`super::run`]) takes
/// the same stages through its estimator, controller and plant; this is public so that a frame from elsewhere (a camera, or a test injecting
/// non-finite values) takes the same path.
pub struct CorrectionStep {
    synthesis: CommandSynthesis,
    synthesis_scratch: (Vec<f64>, Vec<f64>),
    measure_scratch: scc::MeasureScratch,
    y: Vec<f64>,
    coefficients: Vec<f64>,
    delta: Array2<f64>,
}

impl CorrectionStep {
    /// Buffers for `extractor`'s measurements and `controller`'s modes on the entrance `grid`.
    pub fn new(extractor: &Extractor, controller: &Calibration, grid: &Grid) -> Self {
        let synthesis = ModeSynthesis::new(&controller.modes, grid, controller.amplitude_rad);
        Self::with_dm(
            extractor,
            controller,
            grid,
            CommandSynthesis::Fourier(synthesis),
        )
    }

    /// [`CorrectionStep::new`] with the DM `synthesis` (e.g. an actuator DM's) making the
    /// command.
    pub fn with_dm(
        extractor: &Extractor,
        controller: &Calibration,
        grid: &Grid,
        synthesis: CommandSynthesis,
    ) -> Self {
        Self {
            synthesis_scratch: synthesis.make_scratch(),
            synthesis,
            measure_scratch: extractor.make_measure_scratch(),
            y: vec![0.0; 2 * extractor.pixels().len()],
            coefficients: vec![0.0; controller.modes.len()],
            delta: Array2::zeros((grid.n(), grid.n())),
        }
    }

    /// Adds to `dm` (radians of wavefront) the correction computed from `frame` at loop `gain`
    /// (with `single`, the f32 copy of the solution). Errors name the first non-finite stage.
    /// `frame` is an owned array or a view, `dm` an owned array or a mutable view (e.g. numpy
    /// arrays borrowed without a copy).
    pub fn apply<'a, S: DataMut<Elem = f64>>(
        &mut self,
        extractor: &Extractor,
        controller: &Calibration,
        gain: f64,
        single: Option<&scc::ReconstructorF32>,
        frame: impl AsArray<'a, f64, Ix2>,
        dm: &mut ArrayBase<S, Ix2>,
    ) -> Result<()> {
        self.measure(extractor, frame)?;
        self.correct(controller, gain, single, dm)
    }

    /// [`CorrectionStep::apply`] with the perfect estimator: the true science field of
    /// `entrance` at the dark-hole pixels in place of `I-` from a frame.
    #[allow(clippy::too_many_arguments)]
    pub fn apply_true_field(
        &mut self,
        truth: &TrueField,
        scratch: &mut TrueFieldScratch,
        model: &scc::SccModel,
        entrance: &Array2<Complex64>,
        controller: &Calibration,
        gain: f64,
        single: Option<&scc::ReconstructorF32>,
        dm: &mut Array2<f64>,
    ) -> Result<()> {
        truth.measure(model, entrance, scratch, &mut self.y)?;
        ensure_finite("true-field measurement", &self.y[..])?;
        self.correct(controller, gain, single, dm)
    }

    /// Least squares and DM command from the last measurement.
    fn correct<S: DataMut<Elem = f64>>(
        &mut self,
        controller: &Calibration,
        gain: f64,
        single: Option<&scc::ReconstructorF32>,
        dm: &mut ArrayBase<S, Ix2>,
    ) -> Result<()> {
        least_squares_increment(controller, gain, single, &self.y, &mut self.coefficients)?;
        add_synthesised(
            &self.synthesis,
            &mut self.synthesis_scratch,
            &self.coefficients,
            &mut self.delta,
            dm,
        )
    }

    /// Measures `I-` (paper eq. 1-3) from `frame` at the extractor's dark-hole pixels, the
    /// first half of [`CorrectionStep::apply`]; errors name the first non-finite stage.
    pub fn measure<'a>(
        &mut self,
        extractor: &Extractor,
        frame: impl AsArray<'a, f64, Ix2>,
    ) -> Result<()> {
        measure_frame(
            extractor,
            frame.into(),
            &mut self.measure_scratch,
            &mut self.y,
        )
    }

    /// The last `I-` measurement (real parts then imaginary parts, one per dark-hole pixel).
    pub fn measurement(&self) -> &[f64] {
        &self.y
    }

    /// The last least-squares coefficients (one per mode, gain applied).
    pub fn coefficients(&self) -> &[f64] {
        &self.coefficients
    }
}
