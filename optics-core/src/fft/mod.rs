//! Zero-padded FFT Fraunhofer propagator (pupil <-> focal plane), unitary, in f64 or f32.
//!
//! The pupil array (`P x P`) is placed at the centre of an `N x N` array, `N = beam_ratio * P`
//! pixels for a pupil that fills its grid, so a focal pixel is `1 / beam_ratio` lambda/D. The
//! result is the DFT of [`crate::propagator`]'s convention *exactly*, phase included: the
//! centring and the origin of the pupil coordinates are folded into precomputed phase factors,
//! so the FFT agrees with a direct DFT ([`crate::FocalPoints`]) to rounding.
//!
//! ## Passes over memory
//! The FFT of a big field is bound by memory bandwidth, not arithmetic, so each direction makes
//! two passes and touches each big array once per pass, as FFTW's 2D plans do:
//! 1. *columns*: per block of input columns (only the `P` non-zero columns in `forward`),
//!    gather the `P` rows into a cache-resident block, transposed four rows at a time (the
//!    input phase factors fused, the `N - P` zero rows written in cache), FFT each column, and
//!    write the block's kept rows out, each multiplied by its output factor (which includes the
//!    `sqrt(dx du)` normalisation);
//! 2. *rows*: FFT each output row, multiply by the output factors along the row and store it,
//!    in standard layout.
//!
//! Two kernels share pass 1:
//! - **in place** (`forward` into a complex array of the working precision: f64 wavefronts,
//!   [`FftPropagator::forward_array_with_scratch`]): pass 1 writes its rows straight into the
//!   output's non-zero columns, blocks of `IN_PLACE_COL_BYTES` per row (with streaming
//!   stores when the output is at least `STREAM_MIN_BYTES`); pass 2 completes each output
//!   row in cache (its `N - P` zero columns) and transforms it in place. One big array, read
//!   and written once per pass; no intermediate.
//! - **through the tiles** ([`FftPropagator::intensity_with_scratch`] with `|.|^2` fused into
//!   the store, `backward` keeping only the `P x P` pupil window, f32 propagators with
//!   `Complex64` wavefronts): pass 1 writes a `P x N` intermediate, block-major (`COL_BLOCK_BYTES`
//!   per row); pass 2 gathers groups of `ROW_GROUP` rows from it (zero columns in cache),
//!   transforms them and writes the output.
//!
//! At even `N` the forward input factor is `(-1)^m` on the padded index `m`, so it is not
//! multiplied at all: the transforms' outputs are read shifted by `N / 2` (the shift theorem).
//! What is left is the strided read of the first pass (each input row visited once per column
//! block), which the block width trades against the cache sizes. Rows and blocks run in
//! parallel with rayon; [`FftScratch`] holds every buffer, so `*_with_scratch` never
//! allocates. Pass 1 prefetches the input rows `PREFETCH_ROWS` ahead of its gather (they are
//! pages apart, beyond the hardware prefetchers; measured 5-15% on a loaded machine). The tuning
//! constants (block widths, row groups, the streaming threshold, the prefetch distance) are
//! crate-private, in `kernel`, each with what was measured to choose it.

//! ## Precision
//! [`FftPropagator`] is generic over the working precision `T` ([`FftFloat`]: `f64`, the
//! default, or `f32`). Wavefronts stay `Complex64` at the interface: an f32 propagator converts
//! on the first pass and back on the last, so the intermediate and the arithmetic are f32
//! (half the bytes moved over the intermediate). Its relative rounding error is about `1e-7`
//! of the field's peak per sample (tested), against `1e-15` for f64; the contrast levels at
//! which that matters are stated where f32 is offered ([`Precision`]).
//! [`FftPropagator::forward_array_with_scratch`] takes and returns arrays in the working
//! precision, for callers that keep f32 fields.
//!
//! ## Modules
//! - this module: the API ([`FftPropagator`], [`FftScratch`], [`image_size_for_beam_ratio`])
//!   and the [`Operator`] implementation;
//! - `precision`: [`FftFloat`] (`f64`, `f32`) and the run-time [`Precision`];
//! - `kernel`: the two-pass algorithm above and its tuning constants;
//! - `unsafe_ops`: the only `unsafe` code of the crate, each block behind a bounds or
//!   alignment check with its SAFETY argument: the prefetch hint, the streaming stores and
//!   the hand-out of disjoint column blocks of one output to the workers of pass 1.

mod kernel;
mod precision;
mod unsafe_ops;
mod window;

pub use precision::{FftFloat, Precision};
pub use window::WindowedFft;

use crate::error::{check_size, Error, ParamError, Result};
use crate::grid::{Grid, Plane, MAX_GRID_SIZE};
use crate::operator::{Operator, Scratch};
use crate::wavefront::Wavefront;
use kernel::{
    worker_block_len,
    Direction::{self, Backward, Forward},
    Worker,
};
use ndarray::Array2;
use num_complex::{Complex, Complex64};
use precision::{narrow, widen};
use rustfft::{Fft, FftPlanner};
use std::f64::consts::PI;
use std::sync::Arc;

/// Reusable buffers for [`FftPropagator`]; make one with [`FftPropagator::make_scratch`].
pub struct FftScratch<T: FftFloat = f64> {
    /// The `P x N` intermediate, block-major (see the module docs).
    tiles: Vec<Complex<T>>,
    workers: Vec<Worker<T>>,
}

/// Zero-padded FFT propagator from a pupil grid to an `N x N` focal grid, computing in `T`.
pub struct FftPropagator<T: FftFloat = f64> {
    input: Grid,
    output: Grid,
    p: usize,
    n: usize,
    offset: usize,
    forward_fft: Arc<dyn Fft<T>>,
    inverse_fft: Arc<dyn Fft<T>>,
    /// Input factor per pupil index (x and y alike).
    a: Vec<Complex<T>>,
    /// Output factor per focal index, including `sqrt(dx du)` normalisation.
    b: Vec<Complex<T>>,
    /// `conj(a)` and `conj(b)`, for `backward`.
    a_conj: Vec<Complex<T>>,
    b_conj: Vec<Complex<T>>,
    chunks: usize,
}

impl FftPropagator<f64> {
    /// A double-precision propagator from `pupil` to an `n_focal x n_focal` focal grid. The
    /// focal pixel is `1 / (n_focal * dx)` lambda/D, i.e. the beam ratio is `n_focal * dx` (4
    /// for a 512-pixel pupil in 2048). Requires `n_focal >= pupil.n()`.
    pub fn new(pupil: &Grid, n_focal: usize) -> Result<Self> {
        Self::in_precision(pupil, n_focal)
    }

    /// A double-precision propagator at a given beam ratio (focal pixels per lambda/D);
    /// `beam_ratio / dx` must be an integer number of pixels (within 1e-9).
    pub fn with_beam_ratio(pupil: &Grid, beam_ratio: f64) -> Result<Self> {
        Self::in_precision(pupil, image_size_for_beam_ratio(pupil, beam_ratio)?)
    }
}

/// The image side `beam_ratio / dx` for a pupil grid, checked to be an integer (within 1e-9)
/// with `beam_ratio` in `[2, 64]`.
pub fn image_size_for_beam_ratio(pupil: &Grid, beam_ratio: f64) -> Result<usize> {
    crate::error::check_range("beam_ratio", beam_ratio, 2.0, 64.0)?;
    let n = beam_ratio / pupil.pixel_scale();
    if (n - n.round()).abs() > 1e-9 {
        return Err(ParamError::new(
            "beam_ratio",
            beam_ratio,
            format!(
                "a value giving an integer image size (beam_ratio x {} px)",
                1.0 / pupil.pixel_scale()
            ),
        )
        .into());
    }
    Ok(n.round() as usize)
}

impl<T: FftFloat> FftPropagator<T> {
    /// A propagator computing in precision `T` (`FftPropagator::<f32>::in_precision(..)`);
    /// otherwise as [`FftPropagator::new`].
    pub fn in_precision(pupil: &Grid, n_focal: usize) -> Result<Self> {
        if pupil.plane() != Plane::Pupil {
            return Err(Error::GridMismatch {
                context: "FftPropagator::new",
                expected: "a pupil-plane grid".into(),
                found: format!("{pupil:?}"),
            });
        }
        let p = pupil.n();
        let n = check_size("image size", n_focal, p.max(2), MAX_GRID_SIZE)?;
        let dx = pupil.pixel_scale();
        let du = 1.0 / (n as f64 * dx);
        let output = Grid::focal(n, du)?;
        let offset = (n - p) / 2;
        let h = (n / 2) as f64;
        let nf = n as f64;
        // Padded index of the pupil coordinate origin.
        let p0 = pupil.origin() + offset as f64;
        let a = (0..p)
            .map(|j| {
                narrow(Complex64::from_polar(
                    1.0,
                    2.0 * PI * h * (j + offset) as f64 / nf,
                ))
            })
            .collect::<Vec<_>>();
        let scale = (dx * du).sqrt();
        let b = (0..n)
            .map(|k| {
                narrow(Complex64::from_polar(
                    scale,
                    2.0 * PI * (k as f64 - h) * p0 / nf,
                ))
            })
            .collect::<Vec<_>>();
        let mut planner = FftPlanner::new();
        let forward_fft = planner.plan_fft_forward(n);
        let inverse_fft = planner.plan_fft_inverse(n);
        Ok(Self {
            input: *pupil,
            output,
            p,
            n,
            offset,
            forward_fft,
            inverse_fft,
            a_conj: a.iter().map(|c| c.conj()).collect(),
            b_conj: b.iter().map(|c| c.conj()).collect(),
            a,
            b,
            chunks: rayon::current_num_threads().max(1) * 2,
        })
    }

    /// Focal pixels per lambda/D.
    pub fn beam_ratio(&self) -> f64 {
        1.0 / self.output.pixel_scale()
    }

    /// The working precision.
    pub fn precision(&self) -> Precision {
        if T::NAME == "f32" {
            Precision::F32
        } else {
            Precision::F64
        }
    }

    /// Buffers for the `*_with_scratch` calls: the `P x N` intermediate plus one block of
    /// `max(ROW_GROUP, columns per block) x N` values per rayon chunk.
    pub fn make_scratch(&self) -> FftScratch<T> {
        self.scratch_with_tiles(self.p * self.n)
    }

    /// [`FftPropagator::make_scratch`] with an intermediate of `tiles` values (at least
    /// `P x N`; more for a focal window wider than `N`, `window`).
    fn scratch_with_tiles(&self, tiles: usize) -> FftScratch<T> {
        let len = self
            .forward_fft
            .get_inplace_scratch_len()
            .max(self.inverse_fft.get_inplace_scratch_len());
        let zero = Complex::new(T::zero(), T::zero());
        FftScratch {
            tiles: vec![zero; tiles.max(self.p * self.n)],
            workers: (0..self.chunks)
                .map(|_| Worker {
                    block: vec![zero; worker_block_len::<T>(self.n)],
                    fft: vec![zero; len],
                })
                .collect(),
        }
    }

    fn check_scratch(&self, s: &FftScratch<T>) -> Result<()> {
        let block = worker_block_len::<T>(self.n);
        if s.tiles.len() < self.p * self.n
            || s.workers.len() != self.chunks
            || s.workers.iter().any(|w| w.block.len() != block)
        {
            return Err(Error::GridMismatch {
                context: "FftScratch",
                expected: format!("scratch for P={} N={}", self.p, self.n),
                found: format!("tiles {} workers {}", s.tiles.len(), s.workers.len()),
            });
        }
        Ok(())
    }
}

impl<T: FftFloat> FftPropagator<T> {
    /// `forward` without allocation: `to` must already be on the output grid (use
    /// [`FftPropagator::output_wavefront`]).
    pub fn forward_with_scratch(
        &self,
        from: &Wavefront,
        to: &mut Wavefront,
        scratch: &mut FftScratch<T>,
    ) -> Result<()> {
        let input = self.checked_input(Forward, from, to, scratch)?;
        let output = to.as_mut_slice();
        match T::as_working_mut(output) {
            Some(output) => self.forward_in_place(input, |v| narrow(*v), output, scratch),
            None => self.core(
                Forward,
                input,
                |v| narrow(*v),
                output,
                store_widened,
                scratch,
            ),
        }
        Ok(())
    }

    /// `forward` on bare arrays in the working precision (`P x P` in, `N x N` out, standard
    /// layout), e.g. an f32 field kept in f32. Does not allocate.
    pub fn forward_array_with_scratch(
        &self,
        from: &Array2<Complex<T>>,
        to: &mut Array2<Complex<T>>,
        scratch: &mut FftScratch<T>,
    ) -> Result<()> {
        self.check_scratch(scratch)?;
        let input = standard(from, "FftPropagator::forward_array input", self.p)?;
        let output = standard_mut(to, "FftPropagator::forward_array output", self.n)?;
        self.forward_in_place(input, |v| *v, output, scratch);
        Ok(())
    }

    /// The focal-plane intensity `|F|^2` of `from`, written into `out` (`N x N`), with the
    /// modulus fused into the last pass. Does not allocate.
    pub fn intensity_with_scratch(
        &self,
        from: &Wavefront,
        out: &mut Array2<f64>,
        scratch: &mut FftScratch<T>,
    ) -> Result<()> {
        self.intensity_stored(from, out, scratch, |o, c| *o = c.norm_sqr().as_f64())
    }

    /// `out += weight |F|^2` (`out` is `N x N`): the accumulation of a weighted broadband
    /// image ([`crate::Polychromatic`]), the modulus and the weight fused into the last pass.
    /// Does not allocate.
    pub fn add_intensity_with_scratch(
        &self,
        from: &Wavefront,
        weight: f64,
        out: &mut Array2<f64>,
        scratch: &mut FftScratch<T>,
    ) -> Result<()> {
        self.intensity_stored(from, out, scratch, |o, c| {
            *o += weight * c.norm_sqr().as_f64()
        })
    }

    /// The forward transform of `from` with `store` writing each value of `out` (`N x N`).
    fn intensity_stored(
        &self,
        from: &Wavefront,
        out: &mut Array2<f64>,
        scratch: &mut FftScratch<T>,
        store: impl Fn(&mut f64, Complex<T>) + Sync,
    ) -> Result<()> {
        self.input
            .check_same(from.grid(), "FftPropagator::intensity input")?;
        self.check_scratch(scratch)?;
        let input = standard(from.field(), "FftPropagator::intensity input", self.p)?;
        let output = standard_mut(out, "FftPropagator::intensity output", self.n)?;
        self.core(Forward, input, |v| narrow(*v), output, store, scratch);
        Ok(())
    }

    /// The focal-plane intensity of `from` (allocating convenience).
    pub fn intensity(&self, from: &Wavefront) -> Result<Array2<f64>> {
        let mut s = self.make_scratch();
        let mut out = Array2::zeros((self.n, self.n));
        self.intensity_with_scratch(from, &mut out, &mut s)?;
        Ok(out)
    }

    /// A zero wavefront on the output grid, to pass to `forward_with_scratch`.
    pub fn output_wavefront(&self, wavelength: f64) -> Result<Wavefront> {
        Wavefront::zeros(self.output, wavelength)
    }

    /// `backward` (the adjoint, here also the inverse on the pupil window) without allocation:
    /// `to` must already be on the input grid.
    pub fn backward_with_scratch(
        &self,
        from: &Wavefront,
        to: &mut Wavefront,
        scratch: &mut FftScratch<T>,
    ) -> Result<()> {
        let input = self.checked_input(Backward, from, to, scratch)?;
        let output = to.as_mut_slice();
        self.core(
            Backward,
            input,
            |v| narrow(*v),
            output,
            store_widened,
            scratch,
        );
        Ok(())
    }

    /// The checks of both directions' `_with_scratch`, in order: `from` on the direction's
    /// input grid, `to` on its output grid, the scratch made for this plan, `from`'s field in
    /// standard layout (returned as a slice).
    fn checked_input<'a>(
        &self,
        direction: Direction,
        from: &'a Wavefront,
        to: &Wavefront,
        scratch: &FftScratch<T>,
    ) -> Result<&'a [Complex64]> {
        let (from_grid, to_grid, side, [input, output]) = match direction {
            Forward => (
                &self.input,
                &self.output,
                self.p,
                [
                    "FftPropagator::forward input",
                    "FftPropagator::forward output",
                ],
            ),
            Backward => (
                &self.output,
                &self.input,
                self.n,
                [
                    "FftPropagator::backward input",
                    "FftPropagator::backward output",
                ],
            ),
        };
        from_grid.check_same(from.grid(), input)?;
        to_grid.check_same(to.grid(), output)?;
        self.check_scratch(scratch)?;
        standard(from.field(), input, side)
    }

    /// The focal grid (same as [`Operator::output_grid`], without importing the trait).
    pub fn output_grid_ref(&self) -> &Grid {
        &self.output
    }
}

/// `*o = widen(c)`: the store of a `Complex64` output.
fn store_widened<T: FftFloat>(o: &mut Complex64, c: Complex<T>) {
    *o = widen(c);
}

/// The samples of a `side x side` array in standard (row-major) layout, or an error.
fn standard<'a, V>(a: &'a Array2<V>, context: &'static str, side: usize) -> Result<&'a [V]> {
    match a.as_slice() {
        Some(v) if a.dim() == (side, side) => Ok(v),
        _ => Err(layout_error(context, side, a.dim())),
    }
}

/// [`standard`] for a mutable array.
fn standard_mut<'a, V>(
    a: &'a mut Array2<V>,
    context: &'static str,
    side: usize,
) -> Result<&'a mut [V]> {
    let dim = a.dim();
    match a.as_slice_mut() {
        Some(v) if dim == (side, side) => Ok(v),
        _ => Err(layout_error(context, side, dim)),
    }
}

fn layout_error(context: &'static str, side: usize, dim: (usize, usize)) -> Error {
    Error::GridMismatch {
        context,
        expected: format!("a {side}x{side} array in standard layout"),
        found: format!("{}x{}", dim.0, dim.1),
    }
}

impl<T: FftFloat> Operator for FftPropagator<T> {
    fn grids(&self) -> (&Grid, &Grid) {
        (&self.input, &self.output)
    }
    fn scratch_bytes(&self) -> usize {
        let block = worker_block_len::<T>(self.n);
        let fft = self
            .forward_fft
            .get_inplace_scratch_len()
            .max(self.inverse_fft.get_inplace_scratch_len());
        (self.p * self.n + self.chunks * (block + fft)) * std::mem::size_of::<Complex<T>>()
    }
    fn make_scratch(&self) -> Scratch {
        Scratch::new(FftPropagator::make_scratch(self))
    }
    fn forward_into(&self, from: &Wavefront, to: &mut Wavefront, s: &mut Scratch) -> Result<()> {
        to.retarget(self.output, from.wavelength());
        self.forward_with_scratch(from, to, s.get_mut("FftPropagator")?)
    }
    fn backward_into(&self, from: &Wavefront, to: &mut Wavefront, s: &mut Scratch) -> Result<()> {
        to.retarget(self.input, from.wavelength());
        self.backward_with_scratch(from, to, s.get_mut("FftPropagator")?)
    }
}
