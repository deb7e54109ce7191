//! The SCC's calibration (paper section 3: "the interaction matrix ... least squares"): the
//! response of the estimator (`I-`, eq. 1-3, through the model's linear response, or the true
//! field) to each DM mode around an entrance field, and its regularised least-squares solution.
//! What it needs of a configuration is [`CalibrationSettings`], not the whole config.

use super::config::{DmKind, FieldEstimator, ReferenceResponse, SccConfig, Weighting};
use super::physics::Setup;
use crate::error::Result;
use crate::progress::Progress;
use dm::{ActuatorModes, CommandSynthesis, ModeSynthesis};
use ndarray::Array2;
use num_complex::Complex64;
use scc::{
    reference_weights, Extractor, InteractionMatrix, LinearResponse, Method, Reconstructor,
    Regularisation, TrueField,
};
use std::time::Instant;

/// What a calibration needs of a configuration ([`SccConfig::calibration_settings`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibrationSettings {
    /// The estimator whose response is calibrated (`field_estimator`).
    pub field_estimator: FieldEstimator,
    /// The DM that makes the modes (`dm`).
    pub dm: DmKind,
    /// Each mode's poke, radians of wavefront (`control.reference_amplitude_nm` at
    /// `wavelength_m`).
    pub amplitude_rad: f64,
    /// The reference's response (`control.reference_response`).
    pub reference_response: ReferenceResponse,
    /// The least squares' weights (`control.weighting`).
    pub weighting: Weighting,
    /// The least squares' regularisation (`control.regularisation`).
    pub regularisation: Regularisation,
}

impl SccConfig {
    /// The calibration's part of the configuration.
    pub fn calibration_settings(&self) -> CalibrationSettings {
        CalibrationSettings {
            field_estimator: self.field_estimator,
            dm: self.dm,
            amplitude_rad: self.phase_rad(self.control.reference_amplitude_nm),
            reference_response: self.control.reference_response,
            weighting: self.control.weighting,
            regularisation: self.regularisation(),
        }
    }
}

/// Calibrates around `e0` (interaction matrix and solution): the response of the settings'
/// estimator (`I-`, or the true field) to each mode as their DM makes it.
pub(crate) fn calibrate(
    c: &CalibrationSettings,
    s: &Setup,
    ex: &Extractor,
    e0: Array2<Complex64>,
    progress: &dyn Progress,
) -> Result<(Reconstructor, f64)> {
    let (im, rate) = interaction_matrix(c, s, ex, &e0, progress)?;
    Ok((solve(c, s, ex, &e0, &im)?, rate))
}

/// The interaction matrix of [`calibrate`] around `e0` and its rate (modes per second).
pub(crate) fn interaction_matrix(
    c: &CalibrationSettings,
    s: &Setup,
    ex: &Extractor,
    e0: &Array2<Complex64>,
    progress: &dyn Progress,
) -> Result<(InteractionMatrix, f64)> {
    progress.start("calibration", s.modes.len() as u64);
    let t = Instant::now();
    let amplitude = c.amplitude_rad;
    let tick = || progress.tick();
    let actuator = command_synthesis(c.dm, amplitude, s)?;
    let grid = *s.model.grid();
    let phase_of = |m: usize, phi: &mut Array2<f64>| match &actuator {
        CommandSynthesis::Actuator(a) => a.mode_phase_into(m, phi),
        CommandSynthesis::Fourier(_) => phi.assign(&s.modes.modes()[m].phase_map(&grid)),
    };
    let n = s.modes.len();
    let response = || -> Result<LinearResponse<'_>> {
        let lr = LinearResponse::new(&s.model, ex, e0.clone())?;
        Ok(if c.reference_response == ReferenceResponse::Frozen {
            lr.with_frozen_reference()
        } else {
            lr
        })
    };
    let im = match (c.field_estimator, &actuator) {
        (FieldEstimator::Scc, CommandSynthesis::Fourier(_)) => {
            response()?.interaction_matrix(&s.modes, amplitude, &tick)?
        }
        (FieldEstimator::Scc, CommandSynthesis::Actuator(_)) => {
            response()?.interaction_matrix_of_phases(n, amplitude, &phase_of, &tick)?
        }
        (FieldEstimator::Perfect, _) => TrueField::new(&s.model, ex.pixels())?
            .interaction_matrix(&s.model, e0, n, amplitude, &phase_of, &tick)?,
        (FieldEstimator::Pwp, _) => {
            return Err(crate::error::config_error(
                "field_estimator",
                "pwp",
                "\"scc\" or \"perfect\" for the SCC's interaction matrix (pair-wise probing's EFC takes the model's Jacobian)",
            ))
        }
    };
    let rate = s.modes.len() as f64 / t.elapsed().as_secs_f64().max(1e-9);
    Ok((im, rate))
}

/// The regularised least-squares solution of the interaction matrix `im` calibrated around
/// `e0` (the settings' regularisation, and their weighting's weights from `e0`'s reference).
pub(crate) fn solve(
    c: &CalibrationSettings,
    s: &Setup,
    ex: &Extractor,
    e0: &Array2<Complex64>,
    im: &InteractionMatrix,
) -> Result<Reconstructor> {
    Ok(if c.weighting == Weighting::Reference {
        let a_ref = s.model.reference_field(e0, ex.pixels())?;
        Reconstructor::weighted(
            im,
            c.regularisation,
            Method::NormalEquations,
            &reference_weights(&a_ref, 0.05),
        )
        .map_err(scc::Error::from)?
    } else {
        Reconstructor::new(im, c.regularisation, Method::NormalEquations)
            .map_err(scc::Error::from)?
    })
}

/// The DM `kind` ([`SccConfig::dm`]) for the setup's modes, each poked by `amplitude_rad`
/// (radians of wavefront: [`SccConfig::phase_rad`] of `control.reference_amplitude_nm`).
pub(crate) fn command_synthesis(
    kind: DmKind,
    amplitude_rad: f64,
    s: &Setup,
) -> Result<CommandSynthesis> {
    let grid = s.model.grid();
    Ok(match kind {
        DmKind::Fourier => {
            CommandSynthesis::Fourier(ModeSynthesis::new(&s.modes, grid, amplitude_rad))
        }
        DmKind::Actuator => CommandSynthesis::Actuator(ActuatorModes::new(
            &s.modes,
            grid,
            amplitude_rad,
            dm::actuator_modes::DEFAULT_COUPLING,
        )?),
    })
}
