//! The instrument model of model-based wavefront control (the "compact model" of EFC, Bordé &
//! Traub 2006; Give'on et al. 2011): its nonlinear field, its Jacobian, and the Jacobian's
//! products `J dc` and `J^T v` without the matrix.
//!
//! **The model.** An entrance field `E0` (pupil amplitude and known aberrations) meets the DM
//! phase `phi(c) = sum_m c_m phi_m` ([`PhaseModes`]); a linear operator `C` (a coronagraph,
//! a camera: any [`Operator`]) takes the entrance field to the focal field, and the dark-hole
//! field is `s C(E(c))` at the dark-hole `pixels`, with `E(c) = E0 exp(i phi(c))` and `s`
//! the real `scale` that makes `s^2 |C E|^2` the plant's normalised frame. As a real vector
//! (control's convention):
//!
//! `y(c) = [Re F_p, Im F_p]_{p in pixels}`, `F = s C(E(c))`.
//!
//! **The Jacobian.** `d E / d c_m = i phi_m E(c)` and `C` is linear, so column `m` is
//!
//! `J_m = s C(i phi_m E(c))` at the pixels, real parts then imaginary parts,
//!
//! one forward propagation per mode ([`LinearModel::jacobian`], modes in parallel, one
//! operator scratch and one set of buffers per task, no allocation per mode; each column is
//! computed by the same operations whatever the thread, so the bytes do not depend on the
//! thread count). By linearity of the same derivative, `J dc = s C(i phi(dc) E(c))`: one
//! propagation whatever the number of modes ([`Linearisation::product_into`]).
//!
//! **The adjoint product.** For `v = [v_re, v_im]` let `w = v_re + i v_im`, embedded at the
//! pixels of a zero focal field (`P^T w`). Since `Re(conj(a) b) = Re a Re b + Im a Im b`,
//!
//! `(J^T v)_m = Re <P^T w, s C(i phi_m E)> = s Re <C^H P^T w, i phi_m E>`
//! `= s sum_x phi_m(x) Re(i conj(g(x)) E(x)) = sum_x phi_m(x) h(x)`,
//!
//! with `<a, b> = sum conj(a) b`, `g = C^H(P^T w)` (the operator's adjoint, one backward
//! propagation), `Re(i z) = -Im z` and `-Im(conj(g) E) = Im(conj(E) g)`:
//!
//! `h = s Im(conj(E(c)) g)`, `J^T v = [<phi_m, h>]_m`,
//!
//! one backward propagation and the modes' transpose ([`PhaseModes::transpose_into`]) whatever
//! the number of modes ([`Linearisation::adjoint_product_into`]).
//!
//! **Sampled propagation.** The field and the Jacobian need `C` only at the pixels. An
//! operator whose output at a few pixels costs less than its whole focal plane (a separable
//! DFT over the pixels' rows and columns in place of an `N^2` FFT) gives a
//! [`PixelSampler`]; [`LinearModel::with_sampler`] then makes every forward propagation of
//! the field and of the Jacobian through it (the adjoint product keeps the operator's
//! backward propagation).

use crate::error::{check_len, Error, Result};
use crate::modes::PhaseModes;
use control::InteractionMatrix;
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::error::check;
use optics_core::{Grid, Operator, Scratch, Wavefront};
use rayon::prelude::*;
use std::sync::Arc;

/// The output of a linear operator at a fixed set of pixels, computed without its whole focal
/// plane (module docs: sampled propagation).
pub trait PixelSampler: Send + Sync {
    /// The pixels it samples (flat row-major indices of the operator's output grid).
    fn pixels(&self) -> &[usize];

    /// Buffers for [`PixelSampler::sample_into`] (one per thread).
    fn make_scratch(&self) -> Scratch;

    /// `out = [Re F_p, Im F_p]` of `F = C(input)` at the pixels (unscaled; `2 pixels().len()`
    /// values), through `scratch`.
    fn sample_into(&self, input: &Wavefront, out: &mut [f64], scratch: &mut Scratch) -> Result<()>;
}

/// The instrument model (module docs): operator, entrance field, DM modes, dark-hole pixels
/// and the frame's scale, and optionally a sampled propagation of the operator.
#[derive(Clone)]
pub struct LinearModel {
    operator: Arc<dyn Operator>,
    entrance: Wavefront,
    modes: Arc<dyn PhaseModes>,
    pixels: Vec<usize>,
    scale: f64,
    sampler: Option<Arc<dyn PixelSampler>>,
}

impl std::fmt::Debug for LinearModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LinearModel")
            .field("entrance_grid", self.entrance.grid())
            .field("output_grid", self.operator.output_grid())
            .field("modes", &self.modes.len())
            .field("pixels", &self.pixels.len())
            .field("scale", &self.scale)
            .field("sampled", &self.sampler.is_some())
            .finish()
    }
}

/// Checks that every pixel lies inside a `side x side` frame and that there is at least one.
pub(crate) fn check_pixels(pixels: &[usize], side: usize) -> Result<()> {
    if pixels.is_empty() {
        return Err(Error::Shape {
            what: "dark-hole pixels (at least one)",
            expected: 1,
            found: 0,
        });
    }
    let frame = side * side;
    match pixels.iter().find(|p| **p >= frame) {
        Some(&pixel) => Err(Error::PixelOutOfRange {
            pixel,
            side,
            last: frame.saturating_sub(1),
        }),
        None => Ok(()),
    }
}

/// Checks the parts of a model or a plant: the entrance field and the modes on the operator's
/// input grid (named `names[0]` and `names[1]` in the error), the entrance finite, at least one
/// mode, the scale finite and positive.
pub(crate) fn check_parts(
    operator: &dyn Operator,
    entrance: &Wavefront,
    modes: &dyn PhaseModes,
    scale: f64,
    names: [&'static str; 2],
) -> Result<()> {
    let input = operator.input_grid();
    input.check_same(entrance.grid(), names[0])?;
    input.check_same(modes.grid(), names[1])?;
    entrance.check_finite(names[0])?;
    check(
        "scale",
        scale,
        scale.is_finite() && scale > 0.0,
        "finite and > 0",
    )?;
    if modes.is_empty() {
        return Err(Error::Shape {
            what: "DM modes (at least one)",
            expected: 1,
            found: 0,
        });
    }
    Ok(())
}

/// `out = e0 exp(i phase)`, sample by sample (`out` on `e0`'s grid and wavelength).
pub(crate) fn modulate_into(e0: &Wavefront, phase: &Array2<f64>, out: &mut Wavefront) {
    out.retarget(*e0.grid(), e0.wavelength());
    for ((o, e), p) in out
        .as_mut_slice()
        .iter_mut()
        .zip(e0.as_slice())
        .zip(phase.iter())
    {
        *o = e * Complex64::from_polar(1.0, *p);
    }
}

/// `out = i phase field` (the field's derivative along `phase`), on the field's grid.
fn derivative_into(field: &Wavefront, phase: &Array2<f64>, out: &mut Wavefront) {
    out.retarget(*field.grid(), field.wavelength());
    for ((o, e), p) in out
        .as_mut_slice()
        .iter_mut()
        .zip(field.as_slice())
        .zip(phase.iter())
    {
        *o = Complex64::new(-p * e.im, p * e.re);
    }
}

/// `out = [Re scale F_p, Im scale F_p]` at `pixels` of the focal field `focal`.
pub(crate) fn sample_into(focal: &Wavefront, pixels: &[usize], scale: f64, out: &mut [f64]) {
    let samples = focal.as_slice();
    let (re, im) = out.split_at_mut(pixels.len());
    for ((r, i), &p) in re.iter_mut().zip(im.iter_mut()).zip(pixels) {
        *r = scale * samples[p].re;
        *i = scale * samples[p].im;
    }
}

/// One task's buffers for a forward propagation of a mode's derivative (the output and the
/// operator's scratch, or the sampler's).
struct ModeBuffers {
    phase: Array2<f64>,
    input: Wavefront,
    output: Wavefront,
    scratch: Scratch,
}

impl ModeBuffers {
    /// The buffers of `model` at `wavelength`: a full output plane only without a sampler.
    fn new(model: &LinearModel, wavelength: f64) -> Result<Self> {
        let n = model.entrance.grid().n();
        let (output, scratch) = match &model.sampler {
            Some(sampler) => (
                Wavefront::zeros(Grid::pupil_across(1)?, wavelength)?,
                sampler.make_scratch(),
            ),
            None => (
                Wavefront::zeros(*model.operator.output_grid(), wavelength)?,
                model.operator.make_scratch(),
            ),
        };
        Ok(Self {
            phase: Array2::zeros((n, n)),
            input: Wavefront::zeros(*model.entrance.grid(), wavelength)?,
            output,
            scratch,
        })
    }

    /// `out = [Re s F_p, Im s F_p]` of `F = C(input)` at the model's pixels, by the sampler or
    /// by the whole propagation.
    fn propagate(&mut self, model: &LinearModel, out: &mut [f64]) -> Result<()> {
        match &model.sampler {
            Some(sampler) => {
                sampler.sample_into(&self.input, out, &mut self.scratch)?;
                for v in out.iter_mut() {
                    *v *= model.scale;
                }
            }
            None => {
                model
                    .operator
                    .forward_into(&self.input, &mut self.output, &mut self.scratch)?;
                sample_into(&self.output, &model.pixels, model.scale, out);
            }
        }
        Ok(())
    }
}

impl LinearModel {
    /// The model of `operator` (entrance field -> focal field) for the entrance field
    /// `entrance` (on the operator's input grid, finite), the DM `modes` (on the same grid),
    /// the dark-hole `pixels` (flat row-major indices of the operator's output grid, at least
    /// one) and `scale` (finite, > 0: the frame is `scale^2 |C E|^2`).
    pub fn new(
        operator: Arc<dyn Operator>,
        entrance: Wavefront,
        modes: Arc<dyn PhaseModes>,
        pixels: Vec<usize>,
        scale: f64,
    ) -> Result<Self> {
        let names = ["LinearModel entrance field", "LinearModel mode grid"];
        check_parts(operator.as_ref(), &entrance, modes.as_ref(), scale, names)?;
        check_pixels(&pixels, operator.output_grid().n())?;
        Ok(Self {
            operator,
            entrance,
            modes,
            pixels,
            scale,
            sampler: None,
        })
    }

    /// The model with its forward propagations (field and Jacobian) through `sampler`, which
    /// must sample the model's operator at the model's pixels (its pixels are checked; its
    /// values are the caller's to test against the operator).
    pub fn with_sampler(mut self, sampler: Arc<dyn PixelSampler>) -> Result<Self> {
        if sampler.pixels() != self.pixels.as_slice() {
            return Err(Error::Shape {
                what: "pixel sampler (the model's pixels, in order)",
                expected: self.pixels.len(),
                found: sampler.pixels().len(),
            });
        }
        self.sampler = Some(sampler);
        Ok(self)
    }

    /// Whether forward propagations go through a [`PixelSampler`].
    pub fn is_sampled(&self) -> bool {
        self.sampler.is_some()
    }

    /// The operator.
    pub fn operator(&self) -> &Arc<dyn Operator> {
        &self.operator
    }

    /// The entrance field without DM, `E0`.
    pub fn entrance_field(&self) -> &Wavefront {
        &self.entrance
    }

    /// The DM modes.
    pub fn modes(&self) -> &Arc<dyn PhaseModes> {
        &self.modes
    }

    /// Number of DM modes (the command's length).
    pub fn mode_count(&self) -> usize {
        self.modes.len()
    }

    /// The dark-hole pixels.
    pub fn pixels(&self) -> &[usize] {
        &self.pixels
    }

    /// The length of a field vector: `2 pixels().len()`.
    pub fn measurements(&self) -> usize {
        2 * self.pixels.len()
    }

    /// The frame's scale `s`.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// The entrance field of `command`, `E(c) = E0 exp(i phi(c))`.
    pub fn entrance(&self, command: &[f64]) -> Result<Wavefront> {
        let n = self.entrance.grid().n();
        let mut phase = Array2::zeros((n, n));
        self.modes.combine_into(command, &mut phase)?;
        let mut out = self.entrance.clone();
        modulate_into(&self.entrance, &phase, &mut out);
        Ok(out)
    }

    /// The focal field `C(E(c))` on the operator's output grid (unscaled).
    pub fn focal_field(&self, command: &[f64]) -> Result<Wavefront> {
        Ok(self.operator.forward(&self.entrance(command)?)?)
    }

    /// The nonlinear model's field vector `[Re F_p, Im F_p]`, `F = s C(E(c))` (module docs),
    /// into `out` (`measurements()` long).
    pub fn field_into(&self, command: &[f64], out: &mut [f64]) -> Result<()> {
        check_len("field vector", self.measurements(), out.len())?;
        let mut buffers = ModeBuffers::new(self, self.entrance.wavelength())?;
        buffers.input = self.entrance(command)?;
        buffers.propagate(self, out)
    }

    /// [`LinearModel::field_into`], allocated.
    pub fn field(&self, command: &[f64]) -> Result<Vec<f64>> {
        let mut out = vec![0.0; self.measurements()];
        self.field_into(command, &mut out)?;
        Ok(out)
    }

    /// The Jacobian `d y / d c` at `command` (module docs): `measurements() x mode_count()`,
    /// one forward propagation per mode, modes in parallel; the same bytes for any thread
    /// count.
    pub fn jacobian(&self, command: &[f64]) -> Result<InteractionMatrix> {
        let field = self.entrance(command)?;
        let measurements = self.measurements();
        let mut jacobian = InteractionMatrix::zeros(measurements, self.modes.len())?;
        let wavelength = self.entrance.wavelength();
        let make_buffers = || ModeBuffers::new(self, wavelength);
        jacobian
            .responses_mut()
            .par_chunks_mut(measurements)
            .enumerate()
            .try_for_each_init(make_buffers, |buffers, (m, column)| {
                let buffers = buffers.as_mut().map_err(|e| e.clone())?;
                self.modes.mode_into(m, &mut buffers.phase)?;
                derivative_into(&field, &buffers.phase, &mut buffers.input);
                buffers.propagate(self, column)
            })?;
        Ok(jacobian)
    }

    /// The model linearised at `command`: its entrance field and the buffers of the
    /// matrix-free products (one operator scratch).
    pub fn linearise(&self, command: &[f64]) -> Result<Linearisation> {
        Linearisation::new(self.clone(), command)
    }

    /// `out = J dc` at `command` (one forward propagation; module docs).
    pub fn jacobian_product(&self, command: &[f64], dc: &[f64], out: &mut [f64]) -> Result<()> {
        self.linearise(command)?.product_into(dc, out)
    }

    /// `out = J^T v` at `command` (one backward propagation; module docs).
    pub fn adjoint_product(&self, command: &[f64], v: &[f64], out: &mut [f64]) -> Result<()> {
        self.linearise(command)?.adjoint_product_into(v, out)
    }
}

/// A [`LinearModel`] linearised at one command: `E(c)` and the buffers of
/// [`Linearisation::product_into`] and [`Linearisation::adjoint_product_into`], which do not
/// allocate after construction (but for what the mode set's own synthesis and transpose
/// make).
pub struct Linearisation {
    model: LinearModel,
    field: Wavefront,
    phase: Array2<f64>,
    entrance_buffer: Wavefront,
    focal_buffer: Wavefront,
    scratch: Scratch,
}

impl std::fmt::Debug for Linearisation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Linearisation")
            .field("model", &self.model)
            .finish()
    }
}

impl Linearisation {
    /// `model` linearised at `command`.
    pub fn new(model: LinearModel, command: &[f64]) -> Result<Self> {
        let field = model.entrance(command)?;
        let n = field.grid().n();
        let wavelength = field.wavelength();
        Ok(Self {
            phase: Array2::zeros((n, n)),
            entrance_buffer: Wavefront::zeros(*field.grid(), wavelength)?,
            focal_buffer: Wavefront::zeros(*model.operator.output_grid(), wavelength)?,
            scratch: model.operator.make_scratch(),
            field,
            model,
        })
    }

    /// The model.
    pub fn model(&self) -> &LinearModel {
        &self.model
    }

    /// The entrance field at the linearisation point, `E(c)`.
    pub fn field(&self) -> &Wavefront {
        &self.field
    }

    /// `out = J dc = s C(i phi(dc) E(c))` at the pixels (one forward propagation).
    pub fn product_into(&mut self, dc: &[f64], out: &mut [f64]) -> Result<()> {
        check_len("field vector", self.model.measurements(), out.len())?;
        self.model.modes.combine_into(dc, &mut self.phase)?;
        derivative_into(&self.field, &self.phase, &mut self.entrance_buffer);
        self.model.operator.forward_into(
            &self.entrance_buffer,
            &mut self.focal_buffer,
            &mut self.scratch,
        )?;
        sample_into(
            &self.focal_buffer,
            &self.model.pixels,
            self.model.scale,
            out,
        );
        Ok(())
    }

    /// `out = J^T v`: `w = v_re + i v_im` at the pixels of a zero focal field, `g = C^H w`
    /// (one backward propagation), `h = s Im(conj(E(c)) g)`, then `<phi_m, h>` per mode
    /// (module docs).
    pub fn adjoint_product_into(&mut self, v: &[f64], out: &mut [f64]) -> Result<()> {
        let pixels = &self.model.pixels;
        check_len("field vector", 2 * pixels.len(), v.len())?;
        check_len("mode coefficients", self.model.modes.len(), out.len())?;
        let output_grid = *self.model.operator.output_grid();
        self.focal_buffer
            .retarget(output_grid, self.field.wavelength());
        let focal = self.focal_buffer.as_mut_slice();
        focal.fill(Complex64::new(0.0, 0.0));
        let (re, im) = v.split_at(pixels.len());
        for ((&p, r), i) in pixels.iter().zip(re).zip(im) {
            // A pixel listed twice contributes twice, as its two rows of J do.
            focal[p] += Complex64::new(*r, *i);
        }
        self.model.operator.backward_into(
            &self.focal_buffer,
            &mut self.entrance_buffer,
            &mut self.scratch,
        )?;
        let scale = self.model.scale;
        for ((h, g), e) in self
            .phase
            .iter_mut()
            .zip(self.entrance_buffer.as_slice())
            .zip(self.field.as_slice())
        {
            *h = scale * (e.conj() * g).im;
        }
        self.model.modes.transpose_into(&self.phase, out)
    }
}
