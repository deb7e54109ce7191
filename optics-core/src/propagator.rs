//! The [`Propagator`] trait: Fraunhofer propagation between a pupil plane and a focal plane.
//!
//! Normalisation (shared by [`crate::FftPropagator`] and [`crate::MftPropagator`]): with pupil
//! pixels of `dx` D and focal pixels of `du` lambda/D,
//!
//! `F(u, v) = dx du * sum_{x, y} E(x, y) exp(-2 pi i (u x + v y))`,
//!
//! with `x, y` the pupil [`crate::Grid`] coordinates and `u, v` the focal ones. When the focal
//! sampling covers the whole FFT period (`n_focal * du * dx = 1`) this is unitary: Parseval's
//! `sum |F|^2 = sum |E|^2` holds to rounding. `backward` is the exact adjoint (conjugate
//! transpose) of `forward`, which for the FFT propagator is also its inverse on the pupil window.

use crate::error::Result;
use crate::grid::Grid;
use crate::wavefront::Wavefront;

/// Propagation between two planes. `backward` is the adjoint of `forward`.
pub trait Propagator: Send + Sync {
    /// The grid a `forward` input must live on.
    fn input_grid(&self) -> &Grid;
    /// The grid a `forward` output lives on.
    fn output_grid(&self) -> &Grid;
    /// Propagates `from` (on [`Propagator::input_grid`]) into `to` (on the output grid). `to`
    /// is resized if needed. May allocate scratch.
    fn forward(&self, from: &Wavefront, to: &mut Wavefront) -> Result<()>;
    /// The adjoint: from the output grid back to the input grid.
    fn backward(&self, from: &Wavefront, to: &mut Wavefront) -> Result<()>;
}

/// Makes sure `wf` is a wavefront on `grid` at `wavelength`, reallocating only if its grid
/// differs (so a reused output buffer costs nothing).
pub(crate) fn prepare_output(wf: &mut Wavefront, grid: &Grid, wavelength: f64) -> Result<()> {
    if wf.grid() != grid || (wf.wavelength() - wavelength).abs() > 0.0 {
        let field = if wf.field.dim() == (grid.n(), grid.n()) {
            std::mem::take(&mut wf.field)
        } else {
            ndarray::Array2::zeros((grid.n(), grid.n()))
        };
        *wf = Wavefront::from_field(field, *grid, wavelength)?;
    }
    Ok(())
}
