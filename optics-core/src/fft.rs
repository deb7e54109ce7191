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
//! two passes and touches each big array once per pass, as FFTW's out-of-place 2D plan does:
//! 1. *columns*: per block of input columns ([`COL_BLOCK_BYTES`] of each input row; only the `P`
//!    non-zero columns in `forward`), gather the `P` rows into a cache-resident block (the
//!    input phase factors fused, the `N - P` zero rows written in cache), FFT each column, and
//!    write the block's kept rows to the intermediate, block-major and contiguous;
//! 2. *rows*: per group of [`ROW_GROUP`] output rows, gather the intermediate's pieces (the
//!    `N - P` zero columns again in cache), FFT each row, multiply by the output phase factors
//!    and the `sqrt(dx du)` normalisation (fused) and write whole output rows, in standard
//!    layout (`|.|^2` fused too in [`FftPropagator::intensity_with_scratch`]).
//!
//! `backward` runs the same kernel with the inverse transform, keeping only the `P x P` pupil
//! window. Big arrays moved per call: input read once, the `P x N` intermediate written once
//! and read once, output written once; no separate transpose or phase pass. What is left is
//! the strided read of the first pass (each input row visited once per column block), which
//! the block width trades against the L2 size. Rows and blocks run in parallel with rayon;
//! [`FftScratch`] holds every buffer, so `*_with_scratch` never allocates.
//!
//! ## Precision
//! [`FftPropagator`] is generic over the working precision `T` ([`FftFloat`]: `f64`, the
//! default, or `f32`). Wavefronts stay `Complex64` at the interface: an f32 propagator converts
//! on the first pass and back on the last, so the intermediate and the arithmetic are f32
//! (half the bytes moved over the intermediate). Its relative rounding error is about `1e-7`
//! of the field's peak per sample (tested), against `1e-15` for f64; the contrast levels at
//! which that matters are stated where f32 is offered ([`Precision`]).
//! [`FftPropagator::forward_array_with_scratch`] takes and returns arrays in the working
//! precision, for callers that keep f32 fields.

use crate::error::{check_size, Error, Result};
use crate::grid::{Grid, Plane, MAX_GRID_SIZE};
use crate::propagator::{prepare_output, Propagator};
use crate::wavefront::Wavefront;
use ndarray::Array2;
use num_complex::{Complex, Complex64};
use rayon::prelude::*;
use rustfft::{Fft, FftPlanner};
use std::f64::consts::PI;
use std::sync::Arc;

/// Rows transformed together in the second pass (`ROW_GROUP x N` values, FFT-ed in cache; 4, 8
/// and 16 measured at 2048 c64, 16 the fastest).
pub const ROW_GROUP: usize = 16;
/// Bytes of each input row read per column block in the first pass (128 c64 or 256 c32
/// columns; a block of 2048-point c64 columns is then 4 MiB, in L3). The strided read of the
/// first pass is what this trades: 128 to 2048 measured at 2048 c64 on 2 cores, time falling
/// with the width (256: ~38-45 ms, 2048: ~34-40 ms, same run).
pub const COL_BLOCK_BYTES: usize = 2048;

/// Bytes between successive columns (rows) of a worker's block beyond `N` values: breaks the
/// power-of-two stride that would put every column of a block in the same L1 cache set.
pub const BLOCK_PAD_BYTES: usize = 64;

/// Stride in values between the columns (rows) of a worker's block.
fn block_stride<T>(n: usize) -> usize {
    n + (BLOCK_PAD_BYTES / std::mem::size_of::<Complex<T>>()).max(1)
}

/// Columns per block in the column pass for precision `T`.
fn col_block<T>() -> usize {
    (COL_BLOCK_BYTES / std::mem::size_of::<Complex<T>>()).max(1)
}

mod sealed {
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

/// The working precision of an [`FftPropagator`]: `f64` or `f32` (sealed).
pub trait FftFloat: rustfft::FftNum + sealed::Sealed {
    /// `"f64"` or `"f32"`.
    const NAME: &'static str;
    /// Rounds an `f64` to this precision.
    fn of_f64(v: f64) -> Self;
    /// Widens to `f64` (exact).
    fn as_f64(self) -> f64;
}

impl FftFloat for f64 {
    const NAME: &'static str = "f64";
    fn of_f64(v: f64) -> Self {
        v
    }
    fn as_f64(self) -> f64 {
        self
    }
}

impl FftFloat for f32 {
    const NAME: &'static str = "f32";
    fn of_f64(v: f64) -> Self {
        v as f32
    }
    fn as_f64(self) -> f64 {
        self as f64
    }
}

/// A `Complex64` rounded to the working precision.
#[inline(always)]
fn narrow<T: FftFloat>(c: Complex64) -> Complex<T> {
    Complex::new(T::of_f64(c.re), T::of_f64(c.im))
}

/// A working-precision complex value widened to `Complex64`.
#[inline(always)]
fn widen<T: FftFloat>(c: Complex<T>) -> Complex64 {
    Complex64::new(c.re.as_f64(), c.im.as_f64())
}

/// The working precision of a propagation, as a run-time choice (for options and configs).
///
/// `F64` is the default and the reference. `F32` halves the memory moved by the FFT; its
/// rounding (about `1e-7` of the field's peak per sample) limits the *intensity* it can resolve
/// to roughly `1e-14` of the peak intensity in a single pixel, but in a coronagraphic image the
/// error is relative to the residual (not the star's) field, so where f32 is good enough depends
/// on the optics: see the measured levels in the coronagraph crate's `Aplc` docs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub enum Precision {
    /// Double precision (the default).
    #[default]
    F64,
    /// Single precision.
    F32,
}

/// Per-thread buffers: one block of columns (or group of rows) and RustFFT's scratch.
struct Worker<T> {
    block: Vec<Complex<T>>,
    fft: Vec<Complex<T>>,
}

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
        return Err(Error::OutOfRange {
            name: "beam_ratio",
            value: beam_ratio,
            allowed: format!(
                "a value giving an integer image size (beam_ratio x {} px)",
                1.0 / pupil.pixel_scale()
            ),
        });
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
        let len = self
            .forward_fft
            .get_inplace_scratch_len()
            .max(self.inverse_fft.get_inplace_scratch_len());
        let zero = Complex::new(T::zero(), T::zero());
        FftScratch {
            tiles: vec![zero; self.p * self.n],
            workers: (0..self.chunks)
                .map(|_| Worker {
                    block: vec![zero; ROW_GROUP.max(col_block::<T>()) * block_stride::<T>(self.n)],
                    fft: vec![zero; len],
                })
                .collect(),
        }
    }

    fn check_scratch(&self, s: &FftScratch<T>) -> Result<()> {
        let block = ROW_GROUP.max(col_block::<T>()) * block_stride::<T>(self.n);
        if s.tiles.len() != self.p * self.n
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

    /// The kernel of both directions (module docs). `input` is `m_in x m_in`, row-major; it
    /// sits at `pad_off` of each length-`N` transform; of each transform's output, the window
    /// `keep_off..keep_off + keep_len` is kept; `output` is `keep_len x keep_len`, row-major:
    ///
    /// `output[y][x] = store(fout[x] fout[y] sum_{r, j} fin[r] fin[j] load(input[r][j]) w^(...))`
    ///
    /// Pass 1 transforms input columns in blocks of `cols` (strided reads of `cols` values per
    /// row) and writes the kept window to the tiles, block-major (`keep_len x cols` per block,
    /// contiguous). Pass 2 transforms groups of [`ROW_GROUP`] output rows gathered from the
    /// tiles and writes them out, contiguous.
    #[allow(clippy::too_many_arguments)]
    fn two_pass<I: Sync, O: Send>(
        &self,
        fft: &Arc<dyn Fft<T>>,
        input: &[I],
        m_in: usize,
        pad_off: usize,
        load: impl Fn(&I) -> Complex<T> + Sync,
        fin: &[Complex<T>],
        output: &mut [O],
        keep_off: usize,
        keep_len: usize,
        store: impl Fn(Complex<T>) -> O + Sync,
        fout: &[Complex<T>],
        s: &mut FftScratch<T>,
    ) {
        let n = self.n;
        let ld = block_stride::<T>(n);
        let cols = col_block::<T>();
        let zero = Complex::new(T::zero(), T::zero());
        let n_blocks = m_in.div_ceil(cols);
        let blocks_per_chunk = n_blocks.div_ceil(self.chunks).max(1);
        let tiles = &mut s.tiles[..m_in * keep_len];
        // Pass 1: column blocks.
        tiles
            .par_chunks_mut(cols * keep_len * blocks_per_chunk)
            .zip(s.workers.par_iter_mut())
            .enumerate()
            .for_each(|(c, (region, w))| {
                for (i, piece) in region.chunks_mut(cols * keep_len).enumerate() {
                    let j0 = (c * blocks_per_chunk + i) * cols;
                    let width = piece.len() / keep_len;
                    let block = &mut w.block[..width * ld];
                    let fx = &fin[j0..j0 + width];
                    for col in block.chunks_exact_mut(ld) {
                        col[..pad_off].fill(zero);
                        col[pad_off + m_in..n].fill(zero);
                    }
                    for (r, fr) in fin.iter().enumerate() {
                        let src = &input[r * m_in + j0..r * m_in + j0 + width];
                        let dst = &mut block[pad_off + r..];
                        for (b, (v, f)) in src.iter().zip(fx).enumerate() {
                            dst[b * ld] = load(v) * (*f * *fr);
                        }
                    }
                    for col in block.chunks_exact_mut(ld) {
                        fft.process_with_scratch(&mut col[..n], &mut w.fft);
                    }
                    for (y, dst) in piece.chunks_exact_mut(width).enumerate() {
                        let src = &block[keep_off + y..];
                        for (b, d) in dst.iter_mut().enumerate() {
                            *d = src[b * ld];
                        }
                    }
                }
            });
        // Pass 2: groups of output rows.
        let tiles = &s.tiles[..m_in * keep_len];
        let rows_per_chunk = keep_len.div_ceil(self.chunks).max(1);
        output
            .par_chunks_mut(keep_len * rows_per_chunk)
            .zip(s.workers.par_iter_mut())
            .enumerate()
            .for_each(|(c, (out_chunk, w))| {
                let y_chunk = c * rows_per_chunk;
                for (g, out_group) in out_chunk.chunks_mut(keep_len * ROW_GROUP).enumerate() {
                    let y0 = y_chunk + g * ROW_GROUP;
                    let gh = out_group.len() / keep_len;
                    let buf = &mut w.block[..gh * ld];
                    for row in buf.chunks_exact_mut(ld) {
                        row[..pad_off].fill(zero);
                        row[pad_off + m_in..n].fill(zero);
                    }
                    for kb in 0..n_blocks {
                        let j0 = kb * cols;
                        let width = cols.min(m_in - j0);
                        let base = j0 * keep_len + y0 * width;
                        let src = &tiles[base..base + gh * width];
                        for (row, vals) in buf.chunks_exact_mut(ld).zip(src.chunks_exact(width)) {
                            for (d, v) in
                                row[pad_off + j0..pad_off + j0 + width].iter_mut().zip(vals)
                            {
                                *d = *v;
                            }
                        }
                    }
                    for row in buf.chunks_exact_mut(ld) {
                        fft.process_with_scratch(&mut row[..n], &mut w.fft);
                    }
                    for (i, (orow, row)) in out_group
                        .chunks_exact_mut(keep_len)
                        .zip(buf.chunks_exact(ld))
                        .enumerate()
                    {
                        let fy = fout[y0 + i];
                        for ((o, v), f) in orow
                            .iter_mut()
                            .zip(&row[keep_off..keep_off + keep_len])
                            .zip(fout)
                        {
                            *o = store(*v * (*f * fy));
                        }
                    }
                }
            });
    }

    /// `forward` core: the `P x P` input to the `N x N` output.
    fn forward_core<I: Sync, O: Send>(
        &self,
        input: &[I],
        load: impl Fn(&I) -> Complex<T> + Sync,
        output: &mut [O],
        store: impl Fn(Complex<T>) -> O + Sync,
        s: &mut FftScratch<T>,
    ) {
        let (p, n) = (self.p, self.n);
        self.two_pass(
            &self.forward_fft,
            input,
            p,
            self.offset,
            load,
            &self.a,
            output,
            0,
            n,
            store,
            &self.b,
            s,
        );
    }

    /// `backward` core: the `N x N` input to the `P x P` pupil window.
    fn backward_core<I: Sync, O: Send>(
        &self,
        input: &[I],
        load: impl Fn(&I) -> Complex<T> + Sync,
        output: &mut [O],
        store: impl Fn(Complex<T>) -> O + Sync,
        s: &mut FftScratch<T>,
    ) {
        let (p, n) = (self.p, self.n);
        self.two_pass(
            &self.inverse_fft,
            input,
            n,
            0,
            load,
            &self.b_conj,
            output,
            self.offset,
            p,
            store,
            &self.a_conj,
            s,
        );
    }

    /// `forward` without allocation: `to` must already be on the output grid (use
    /// [`FftPropagator::output_wavefront`]).
    pub fn forward_with_scratch(
        &self,
        from: &Wavefront,
        to: &mut Wavefront,
        scratch: &mut FftScratch<T>,
    ) -> Result<()> {
        self.input
            .check_same(from.grid(), "FftPropagator::forward input")?;
        self.output
            .check_same(to.grid(), "FftPropagator::forward output")?;
        self.check_scratch(scratch)?;
        let input = standard(&from.field, "FftPropagator::forward input", self.p)?;
        let output = standard_mut(&mut to.field, "FftPropagator::forward output", self.n)?;
        self.forward_core(input, |v| narrow(*v), output, widen, scratch);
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
        self.forward_core(input, |v| *v, output, |c| c, scratch);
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
        self.input
            .check_same(from.grid(), "FftPropagator::intensity input")?;
        self.check_scratch(scratch)?;
        let input = standard(&from.field, "FftPropagator::intensity input", self.p)?;
        let output = standard_mut(out, "FftPropagator::intensity output", self.n)?;
        self.forward_core(
            input,
            |v| narrow(*v),
            output,
            |c| c.norm_sqr().as_f64(),
            scratch,
        );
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
        self.output
            .check_same(from.grid(), "FftPropagator::backward input")?;
        self.input
            .check_same(to.grid(), "FftPropagator::backward output")?;
        self.check_scratch(scratch)?;
        let input = standard(&from.field, "FftPropagator::backward input", self.n)?;
        let output = standard_mut(&mut to.field, "FftPropagator::backward output", self.p)?;
        self.backward_core(input, |v| narrow(*v), output, widen, scratch);
        Ok(())
    }

    /// The focal grid (same as [`Propagator::output_grid`], without importing the trait).
    pub fn output_grid_ref(&self) -> &Grid {
        &self.output
    }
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

impl<T: FftFloat> Propagator for FftPropagator<T> {
    fn input_grid(&self) -> &Grid {
        &self.input
    }
    fn output_grid(&self) -> &Grid {
        &self.output
    }
    fn forward(&self, from: &Wavefront, to: &mut Wavefront) -> Result<()> {
        prepare_output(to, &self.output, from.wavelength())?;
        let mut s = self.make_scratch();
        self.forward_with_scratch(from, to, &mut s)
    }
    fn backward(&self, from: &Wavefront, to: &mut Wavefront) -> Result<()> {
        prepare_output(to, &self.input, from.wavelength())?;
        let mut s = self.make_scratch();
        self.backward_with_scratch(from, to, &mut s)
    }
}
