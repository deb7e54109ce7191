//! A simulated plant for closing the loop in tests and studies: the truth (an operator, an
//! entrance field with its aberrations, the DM modes, the frame's scale) behind control's
//! [`Plant`], [`Camera`] and [`TrueField`], so that an estimator (pair-wise probing, the
//! perfect estimator) and a controller (EFC) run in control's one [`control::CorrectionLoop`].
//!
//! The frame of command `c` with probe `p` is `s^2 |C(E0 exp(i phi(c + p)))|^2` on the
//! operator's whole output grid, then the optional noise hook (photon noise, read noise, a
//! detector) applied in place with the exposure's frame id (so a hook can seed its noise from
//! it). The truth may differ from the controller's model (another entrance, another operator):
//! that is the model error a study measures.

use crate::error::{check_len, Error, Result};
use crate::model::{check_pixels, modulate_into, sample_into};
use crate::modes::PhaseModes;
use control::{Camera, Plant, TrueField};
use ndarray::Array2;
use optics_core::{Operator, Scratch, Wavefront};
use std::sync::Arc;

/// A frame's noise, applied in place: `(frame, frame id)`.
pub type NoiseHook = Box<dyn FnMut(&mut [f64], u64) + Send>;

/// The simulated plant (module docs).
pub struct ModelPlant {
    operator: Arc<dyn Operator>,
    entrance: Wavefront,
    modes: Arc<dyn PhaseModes>,
    scale: f64,
    command: Vec<f64>,
    probed: Vec<f64>,
    phase: Array2<f64>,
    field: Wavefront,
    focal: Wavefront,
    scratch: Scratch,
    frame: Vec<f64>,
    noise: Option<NoiseHook>,
}

impl std::fmt::Debug for ModelPlant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ModelPlant")
            .field("entrance_grid", self.entrance.grid())
            .field("output_grid", self.operator.output_grid())
            .field("modes", &self.modes.len())
            .field("scale", &self.scale)
            .field("noise", &self.noise.is_some())
            .finish()
    }
}

impl ModelPlant {
    /// The plant of the true `operator`, the true `entrance` field (on the operator's input
    /// grid, finite), the DM `modes` (on the same grid) and the frame's `scale` (finite, > 0),
    /// with a zero DM command and no noise.
    pub fn new(
        operator: Arc<dyn Operator>,
        entrance: Wavefront,
        modes: Arc<dyn PhaseModes>,
        scale: f64,
    ) -> Result<Self> {
        let names = ["ModelPlant entrance field", "ModelPlant mode grid"];
        crate::model::check_parts(operator.as_ref(), &entrance, modes.as_ref(), scale, names)?;
        let n = entrance.grid().n();
        let side = operator.output_grid().n();
        let wavelength = entrance.wavelength();
        Ok(Self {
            command: vec![0.0; modes.len()],
            probed: vec![0.0; modes.len()],
            phase: Array2::zeros((n, n)),
            field: entrance.clone(),
            focal: Wavefront::zeros(*operator.output_grid(), wavelength)?,
            scratch: operator.make_scratch(),
            frame: vec![0.0; side * side],
            noise: None,
            operator,
            entrance,
            modes,
            scale,
        })
    }

    /// The plant with `noise` applied to every frame (not to the true field).
    pub fn with_noise(mut self, noise: NoiseHook) -> Self {
        self.noise = Some(noise);
        self
    }

    /// The frame's scale.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// The focal field (unscaled) of the command in the `probed` buffer, into `focal`.
    fn propagate_probed(&mut self) -> Result<()> {
        self.modes.combine_into(&self.probed, &mut self.phase)?;
        modulate_into(&self.entrance, &self.phase, &mut self.field);
        self.operator
            .forward_into(&self.field, &mut self.focal, &mut self.scratch)?;
        Ok(())
    }

    /// The current command's focal field, propagated into the plant's buffer.
    fn propagate_command(&mut self, probe: Option<&[f64]>) -> Result<()> {
        self.probed.copy_from_slice(&self.command);
        if let Some(probe) = probe {
            check_len("probe", self.command.len(), probe.len())?;
            for (p, d) in self.probed.iter_mut().zip(probe) {
                *p += d;
            }
        }
        self.propagate_probed()
    }

    /// The noise-free mean normalised intensity `s^2 |F|^2` of the current command over
    /// `pixels` (the dark hole's contrast when `s` normalises by the off-axis peak).
    pub fn mean_intensity(&mut self, pixels: &[usize]) -> Result<f64> {
        check_pixels(pixels, self.operator.output_grid().n())?;
        self.propagate_command(None)?;
        let samples = self.focal.as_slice();
        let sum: f64 = pixels.iter().map(|p| samples[*p].norm_sqr()).sum();
        Ok(self.scale * self.scale * sum / pixels.len() as f64)
    }
}

impl Plant for ModelPlant {
    type Error = Error;

    fn modes(&self) -> usize {
        self.command.len()
    }

    fn command(&self) -> &[f64] {
        &self.command
    }

    fn add_command(&mut self, increment: &[f64]) -> Result<()> {
        check_len("DM command increment", self.command.len(), increment.len())?;
        if let Some(v) = increment.iter().find(|v| !v.is_finite()) {
            optics_core::error::check_finite("DM command increment", *v)?;
        }
        for (c, d) in self.command.iter_mut().zip(increment) {
            *c += d;
        }
        Ok(())
    }
}

impl Camera for ModelPlant {
    fn frame(&mut self, probe: Option<&[f64]>, frame: u64) -> Result<&[f64]> {
        self.propagate_command(probe)?;
        let s2 = self.scale * self.scale;
        for (i, f) in self.frame.iter_mut().zip(self.focal.as_slice()) {
            *i = s2 * f.norm_sqr();
        }
        if let Some(noise) = self.noise.as_mut() {
            noise(&mut self.frame, frame);
        }
        Ok(&self.frame)
    }

    fn side(&self) -> usize {
        self.operator.output_grid().n()
    }
}

impl TrueField for ModelPlant {
    fn true_field_into(&mut self, pixels: &[usize], out: &mut [f64]) -> Result<()> {
        check_pixels(pixels, self.operator.output_grid().n())?;
        check_len("true field", 2 * pixels.len(), out.len())?;
        self.propagate_command(None)?;
        sample_into(&self.focal, pixels, self.scale, out);
        Ok(())
    }
}
