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
//!   output's non-zero columns, blocks of [`IN_PLACE_COL_BYTES`] per row (with streaming
//!   stores when the output is at least [`STREAM_MIN_BYTES`]); pass 2 completes each output
//!   row in cache (its `N - P` zero columns) and transforms it in place. One big array, read
//!   and written once per pass; no intermediate.
//! - **through the tiles** ([`FftPropagator::intensity_with_scratch`] with `|.|^2` fused into
//!   the store, `backward` keeping only the `P x P` pupil window, f32 propagators with
//!   `Complex64` wavefronts): pass 1 writes a `P x N` intermediate, block-major ([`COL_BLOCK_BYTES`]
//!   per row); pass 2 gathers groups of [`ROW_GROUP`] rows from it (zero columns in cache),
//!   transforms them and writes the output.
//!
//! At even `N` the forward input factor is `(-1)^m` on the padded index `m`, so it is not
//! multiplied at all: the transforms' outputs are read shifted by `N / 2` (the shift theorem).
//! What is left is the strided read of the first pass (each input row visited once per column
//! block), which the block width trades against the cache sizes. Rows and blocks run in
//! parallel with rayon; [`FftScratch`] holds every buffer, so `*_with_scratch` never
//! allocates. Pass 1 prefetches the input rows [`PREFETCH_ROWS`] ahead of its gather (they are
//! pages apart, beyond the hardware prefetchers; measured 5-15% on a loaded machine). The only
//! `unsafe` code of the crate is here: the prefetch hint, the streaming stores
//! (`stream_store`) and the hand-out of disjoint row segments of one output to the workers of
//! pass 1, each behind a bounds check.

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
use crate::operator::{Operator, Scratch};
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
/// Bytes of each input row read per column block in the first pass of the kernel through the
/// tiles (intensity and backward; 128 c64 or 256 c32 columns; a block of 2048-point c64
/// columns is then 4 MiB, in L3). The strided read of the first pass is what this trades:
/// 128 to 2048 measured at 2048 c64 on 2 cores, time falling with the width (256: ~38-45 ms,
/// 2048: ~34-40 ms, same run).
pub const COL_BLOCK_BYTES: usize = 2048;

/// [`COL_BLOCK_BYTES`] for the in-place forward kernel (32 c64 or 64 c32 columns: a block of
/// 2048-point columns is then 1 MiB, in L2). Its first pass writes rows of that width into the
/// output with streaming stores, and narrower blocks measured faster there (at 2048 c64, 2
/// cores, minima in one run: 16 B ~21 ms, 32 ~21 ms, 64 ~24 ms, 128 ~23-27 ms, whole FFT).
pub const IN_PLACE_COL_BYTES: usize = 512;

/// Input rows gathered together into the transposed block of the first pass, so that each
/// write fills `GATHER_ROWS` consecutive values of a column.
pub const GATHER_ROWS: usize = 4;

/// Outputs of at least this many bytes (the L3 cache of the machines measured) get the
/// intermediate of the in-place forward kernel written with non-temporal stores
/// (`stream_store`): it leaves the cache before the row pass reads it anyway, and
/// the stores save a read of each line (2048 c64: 64 MiB; ~10-20% of the FFT, measured).
pub const STREAM_MIN_BYTES: usize = 32 << 20;

/// Bytes between successive columns (rows) of a worker's block beyond `N` values: breaks the
/// power-of-two stride that would put every column of a block in the same L1 cache set.
pub const BLOCK_PAD_BYTES: usize = 64;

/// Stride in values between the columns (rows) of a worker's block.
fn block_stride<T>(n: usize) -> usize {
    n + (BLOCK_PAD_BYTES / std::mem::size_of::<Complex<T>>()).max(1)
}

/// Columns per block in a column pass of `bytes` per row for precision `T`.
fn col_block<T>(bytes: usize) -> usize {
    (bytes / std::mem::size_of::<Complex<T>>()).max(1)
}

mod sealed {
    use num_complex::{Complex, Complex64};

    /// The kernel's per-precision operations; private, so that [`super::FftFloat`] is sealed
    /// and these stay out of the public API.
    pub trait Sealed: Sized {
        /// `values` as this precision's complex type, where that is `Complex64` itself (`f64`), so
        /// that a `Complex64` output can hold the intermediate of the in-place forward kernel;
        /// `None` for `f32`.
        fn as_working_mut(values: &mut [Complex64]) -> Option<&mut [Complex<Self>]>;
        /// Writes `dst[i] = value(i)` with non-temporal (streaming) stores where the target has
        /// them (x86_64) and `dst` is aligned for them, with ordinary stores otherwise. For big
        /// arrays that will not be read again before they leave the cache: the stores skip the
        /// read of each cache line that an ordinary store makes. The streaming stores are weakly
        /// ordered: call `store_fence` before another thread may read `dst`.
        fn stream_store(dst: &mut [Complex<Self>], value: impl Fn(usize) -> Complex<Self>);
    }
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

/// `dst[i] = value(i)` with ordinary stores (the fallback of `stream_store`).
fn plain_store<T: Copy>(dst: &mut [T], value: impl Fn(usize) -> T) {
    for (i, d) in dst.iter_mut().enumerate() {
        *d = value(i);
    }
}

/// Input rows ahead of the gather of pass 1 whose cache lines are prefetched: the rows are
/// pages apart, which the hardware prefetchers do not cross.
pub const PREFETCH_ROWS: usize = 8;

/// Asks for the cache line holding `values[0]` (a hint; a no-op off x86_64).
#[inline(always)]
#[allow(unused_unsafe, unsafe_code)]
fn prefetch<V>(values: &[V]) {
    #[cfg(target_arch = "x86_64")]
    if !values.is_empty() {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        // SAFETY: a prefetch never faults and reads nothing architecturally; the pointer is
        // in bounds anyway. SSE is part of the x86_64 baseline.
        unsafe { _mm_prefetch::<_MM_HINT_T0>(values.as_ptr().cast::<i8>()) }
    }
}

/// A store fence after `Sealed::stream_store`: the streaming stores before it are visible
/// to every thread that synchronises with this one afterwards (a no-op off x86_64).
#[allow(unused_unsafe, unsafe_code)]
fn store_fence() {
    // SAFETY: SSE is part of the x86_64 baseline; the fence has no memory operands.
    #[cfg(target_arch = "x86_64")]
    unsafe {
        std::arch::x86_64::_mm_sfence()
    }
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

impl sealed::Sealed for f64 {
    fn as_working_mut(values: &mut [Complex64]) -> Option<&mut [Complex<Self>]> {
        Some(values)
    }
    #[allow(unused_unsafe, unsafe_code)]
    fn stream_store(dst: &mut [Complex<Self>], value: impl Fn(usize) -> Complex<Self>) {
        #[cfg(target_arch = "x86_64")]
        if (dst.as_ptr() as usize) % 16 == 0 {
            use std::arch::x86_64::{_mm_set_pd, _mm_stream_pd};
            let p = dst.as_mut_ptr().cast::<f64>();
            for i in 0..dst.len() {
                let v = value(i);
                // SAFETY: `i < dst.len()` and `Complex<f64>` is `repr(C)` `{re, im}`, so
                // `p + 2 i` is `dst[i]`, 16 bytes inside `dst`, 16-byte aligned (checked
                // above); SSE2 is part of the x86_64 baseline.
                unsafe { _mm_stream_pd(p.add(2 * i), _mm_set_pd(v.im, v.re)) };
            }
            return;
        }
        plain_store(dst, value);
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

impl sealed::Sealed for f32 {
    fn as_working_mut(_: &mut [Complex64]) -> Option<&mut [Complex<Self>]> {
        None
    }
    #[allow(unsafe_code)]
    fn stream_store(dst: &mut [Complex<Self>], value: impl Fn(usize) -> Complex<Self>) {
        #[cfg(target_arch = "x86_64")]
        if (dst.as_ptr() as usize) % 8 == 0 {
            use std::arch::x86_64::_mm_stream_si64;
            let p = dst.as_mut_ptr().cast::<i64>();
            for i in 0..dst.len() {
                let v = value(i);
                // Little endian: `re`, the first field, in the low half.
                let bits = (u64::from(v.im.to_bits()) << 32) | u64::from(v.re.to_bits());
                // SAFETY: `i < dst.len()` and `Complex<f32>` is `repr(C)` `{re, im}`, 8 bytes,
                // so `p + i` is `dst[i]`, 8-byte aligned (checked above); SSE2 is part of the
                // x86_64 baseline.
                unsafe { _mm_stream_si64(p.add(i), bits as i64) };
            }
            return;
        }
        plain_store(dst, value);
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

/// Where [`FftPropagator`]'s column pass writes its kept rows.
enum Dest<'a, T> {
    /// The block-major tiles of the scratch, read by the row pass of `two_pass`.
    Tiles(&'a mut [Complex<T>]),
    /// The `N x N` output, standard layout: the intermediate's rows land in the columns of the
    /// non-zero input, and the row pass runs in place.
    Output(&'a mut [Complex<T>]),
}

/// The `N x N` output of [`Dest::Output`] shared by the workers of the column pass: each
/// block of columns is processed by one worker, which writes that block's row segments and
/// nothing else, so no two threads touch the same element. (Rows of a column block are not
/// contiguous, so `split_at_mut` cannot hand them out, and an `ndarray` view per row costs a
/// tenth of the FFT at 2048.)
struct ColumnShare<'a, T> {
    ptr: *mut Complex<T>,
    n: usize,
    _output: std::marker::PhantomData<&'a mut [Complex<T>]>,
}

// SAFETY: the workers write disjoint elements (see the type's docs); `Complex<T>` is `Send`.
#[allow(unsafe_code)]
unsafe impl<T: Send> Sync for ColumnShare<'_, T> {}

/// Where one block of the column pass writes its kept rows.
enum BlockDest<'b, T> {
    /// Contiguous, `keep_len x width` (a block of the tiles).
    Piece(&'b mut [Complex<T>]),
    /// The columns `col..col + width` of a shared output.
    Share(&'b ColumnShare<'b, T>, usize),
}

impl<'b, T> BlockDest<'b, T> {
    /// The columns `col..` of `share`.
    ///
    /// # Safety
    /// The caller owns those columns (for the width it passes to [`BlockDest::row`]) for the
    /// life of the result: no other thread reads or writes them meanwhile.
    #[allow(unsafe_code)]
    unsafe fn share(share: &'b ColumnShare<'b, T>, col: usize) -> Self {
        BlockDest::Share(share, col)
    }

    /// Kept row `y` of the block, `width` values.
    #[allow(unsafe_code)]
    fn row(&mut self, y: usize, width: usize) -> &mut [Complex<T>] {
        match self {
            BlockDest::Piece(p) => &mut p[y * width..(y + 1) * width],
            // SAFETY: exclusive by the contract of `BlockDest::share`.
            BlockDest::Share(s, col) => unsafe { s.segment(y, *col, width) },
        }
    }
}

impl<'a, T> ColumnShare<'a, T> {
    fn new(output: &'a mut [Complex<T>], n: usize) -> Self {
        assert_eq!(output.len(), n * n, "the output is N x N");
        Self {
            ptr: output.as_mut_ptr(),
            n,
            _output: std::marker::PhantomData,
        }
    }

    /// Row `y`, columns `j0..j0 + width` (bounds checked).
    ///
    /// # Safety
    /// No other reference to these elements may exist while the slice lives: the caller owns
    /// the column range `j0..j0 + width` for the whole pass.
    #[allow(unsafe_code, clippy::mut_from_ref)]
    unsafe fn segment(&self, y: usize, j0: usize, width: usize) -> &mut [Complex<T>] {
        assert!(
            y < self.n && j0 + width <= self.n,
            "segment inside the output"
        );
        // SAFETY: in bounds (asserted), the output outlives `'a`, and the caller guarantees
        // exclusive access to the segment.
        unsafe { std::slice::from_raw_parts_mut(self.ptr.add(y * self.n + j0), width) }
    }
}

/// The input phase factor of a transform, per index of either axis.
#[derive(Clone, Copy)]
enum InputFactor<'a, T> {
    /// `fin[i]` multiplies input index `i` along both axes.
    Phases(&'a [Complex<T>]),
    /// `(-1)^m` on the padded index `m` (even `N`): applied as a shift of the output by `N / 2`.
    HalfShift,
}

impl<T> InputFactor<'_, T> {
    /// The shift of the transform's output that stands for the factor.
    fn shift(&self, n: usize) -> usize {
        match self {
            InputFactor::Phases(_) => 0,
            InputFactor::HalfShift => n / 2,
        }
    }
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
                    block: vec![
                        zero;
                        ROW_GROUP.max(col_block::<T>(COL_BLOCK_BYTES))
                            * block_stride::<T>(self.n)
                    ],
                    fft: vec![zero; len],
                })
                .collect(),
        }
    }

    fn check_scratch(&self, s: &FftScratch<T>) -> Result<()> {
        let block = ROW_GROUP.max(col_block::<T>(COL_BLOCK_BYTES)) * block_stride::<T>(self.n);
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

    /// Pass 1 of both directions (module docs): the column transforms. `input` is
    /// `m_in x m_in`, row-major; it sits at `pad_off` of each length-`N` transform; of each
    /// transform's output, the window `keep_off..keep_off + keep_len` is kept and written to
    /// `dest`, `keep_len x m_in`: either the block-major tiles (`keep_len x cols` per block,
    /// contiguous) or the non-zero columns of the output itself ([`Dest`]).
    ///
    /// Per block of `cols` input columns: gather the block, transposed, into the worker's
    /// buffer (input and phase factors `fin` fused; four rows at a time, so that each column
    /// line of the buffer is written whole), zero the `N - m_in` padding rows in cache, FFT
    /// each column, write the kept window out row by row, kept row `y` times `row_factor[y]`
    /// (the output factor along the columns, so that pass 2 multiplies once per sample).
    ///
    /// `fin` is [`InputFactor::HalfShift`] where the input factor is `(-1)^m` on the padded
    /// index `m` (the forward transform at even `N`): no multiplication then, the transform's
    /// output is read shifted by `N / 2` instead (the shift theorem), and the caller's row pass
    /// does the same along the rows.
    #[allow(clippy::too_many_arguments)]
    fn column_pass<I: Sync>(
        &self,
        fft: &Arc<dyn Fft<T>>,
        input: &[I],
        m_in: usize,
        pad_off: usize,
        load: impl Fn(&I) -> Complex<T> + Sync,
        fin: InputFactor<'_, T>,
        keep_off: usize,
        keep_len: usize,
        row_factor: &[Complex<T>],
        dest: Dest<'_, T>,
        workers: &mut [Worker<T>],
    ) {
        let n = self.n;
        let ld = block_stride::<T>(n);
        let cols = col_block::<T>(match dest {
            Dest::Tiles(_) => COL_BLOCK_BYTES,
            Dest::Output(_) => IN_PLACE_COL_BYTES,
        });
        let zero = Complex::new(T::zero(), T::zero());
        let n_blocks = m_in.div_ceil(cols);
        let blocks_per_chunk = n_blocks.div_ceil(self.chunks).max(1);
        let stream =
            matches!(&dest, Dest::Output(out) if std::mem::size_of_val(*out) >= STREAM_MIN_BYTES);
        let shift = fin.shift(n);
        // One block of input columns `j0..j0 + width`: gather, FFT, write to `target`.
        let block = |j0: usize, width: usize, w: &mut Worker<T>, mut target: BlockDest<'_, T>| {
            let block = &mut w.block[..width * ld];
            for col in block.chunks_exact_mut(ld) {
                col[..pad_off].fill(zero);
                col[pad_off + m_in..n].fill(zero);
            }
            for r0 in (0..m_in).step_by(GATHER_ROWS) {
                let rows = GATHER_ROWS.min(m_in - r0);
                let ahead = r0 + PREFETCH_ROWS;
                for r in ahead..(ahead + GATHER_ROWS).min(m_in) {
                    let row = &input[r * m_in + j0..r * m_in + j0 + width];
                    for piece in row.chunks(64 / std::mem::size_of::<I>().max(1)) {
                        prefetch(piece);
                    }
                }
                for b in 0..width {
                    let col = &mut block[b * ld + pad_off + r0..b * ld + pad_off + r0 + rows];
                    let src = input[r0 * m_in + j0 + b..].iter().step_by(m_in);
                    match fin {
                        InputFactor::HalfShift => {
                            for (d, v) in col.iter_mut().zip(src) {
                                *d = load(v);
                            }
                        }
                        InputFactor::Phases(fin) => {
                            let f = fin[j0 + b];
                            for ((d, v), fr) in col.iter_mut().zip(src).zip(&fin[r0..]) {
                                *d = load(v) * (f * *fr);
                            }
                        }
                    }
                }
            }
            for col in block.chunks_exact_mut(ld) {
                fft.process_with_scratch(&mut col[..n], &mut w.fft);
            }
            for (y, f) in row_factor[..keep_len].iter().enumerate() {
                let src = &block[(keep_off + y + shift) % n..];
                let dst = target.row(y, width);
                if stream {
                    T::stream_store(dst, |b| src[b * ld] * *f);
                } else {
                    plain_store(dst, |b| src[b * ld] * *f);
                }
            }
            if stream {
                store_fence();
            }
        };
        match dest {
            Dest::Tiles(tiles) => tiles[..m_in * keep_len]
                .par_chunks_mut(cols * keep_len * blocks_per_chunk)
                .zip(workers.par_iter_mut())
                .enumerate()
                .for_each(|(c, (region, w))| {
                    for (i, piece) in region.chunks_mut(cols * keep_len).enumerate() {
                        let width = piece.len() / keep_len;
                        let j0 = (c * blocks_per_chunk + i) * cols;
                        block(j0, width, w, BlockDest::Piece(piece));
                    }
                }),
            Dest::Output(out) => {
                let share = ColumnShare::new(out, n);
                workers.par_iter_mut().enumerate().for_each(|(c, w)| {
                    for kb in c * blocks_per_chunk..((c + 1) * blocks_per_chunk).min(n_blocks) {
                        let j0 = kb * cols;
                        let width = cols.min(m_in - j0);
                        // SAFETY: block `kb` (output columns `pad_off + j0..` of width `width`)
                        // is processed by this worker only: the blocks are split between the
                        // workers without overlap.
                        #[allow(unsafe_code)]
                        let target = unsafe { BlockDest::share(&share, pad_off + j0) };
                        block(j0, width, w, target);
                    }
                });
            }
        }
    }

    /// The kernel of both directions through the tiles (module docs): [`Self::column_pass`]
    /// into the block-major tiles, then pass 2 over groups of [`ROW_GROUP`] output rows,
    /// gathered from the tiles (the `N - m_in` zero columns written in cache), FFT-ed, multiplied
    /// by `fout` and stored; `output` is `keep_len x keep_len`, row-major:
    ///
    /// `output[y][x] = store(fout[x] fout[y] sum_{r, j} fin[r] fin[j] load(input[r][j]) w^(...))`
    #[allow(clippy::too_many_arguments)]
    fn two_pass<I: Sync, O: Send>(
        &self,
        fft: &Arc<dyn Fft<T>>,
        input: &[I],
        m_in: usize,
        pad_off: usize,
        load: impl Fn(&I) -> Complex<T> + Sync,
        fin: InputFactor<'_, T>,
        output: &mut [O],
        keep_off: usize,
        keep_len: usize,
        store: impl Fn(Complex<T>) -> O + Sync,
        fout: &[Complex<T>],
        s: &mut FftScratch<T>,
    ) {
        let n = self.n;
        let ld = block_stride::<T>(n);
        let cols = col_block::<T>(COL_BLOCK_BYTES);
        let zero = Complex::new(T::zero(), T::zero());
        let n_blocks = m_in.div_ceil(cols);
        let start = (keep_off + fin.shift(n)) % n;
        self.column_pass(
            fft,
            input,
            m_in,
            pad_off,
            load,
            fin,
            keep_off,
            keep_len,
            fout,
            Dest::Tiles(&mut s.tiles),
            &mut s.workers,
        );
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
                    for (orow, row) in out_group
                        .chunks_exact_mut(keep_len)
                        .zip(buf.chunks_exact(ld))
                    {
                        // orow[x] from row[(start + x) mod N], in two straight runs.
                        let first = keep_len.min(n - start);
                        let (o1, o2) = orow.split_at_mut(first);
                        let (f1, f2) = fout[..keep_len].split_at(first);
                        for ((o, v), f) in o1.iter_mut().zip(&row[start..]).zip(f1) {
                            *o = store(*v * *f);
                        }
                        for ((o, v), f) in o2.iter_mut().zip(&row[..n]).zip(f2) {
                            *o = store(*v * *f);
                        }
                    }
                }
            });
    }

    /// The forward kernel in place in an `N x N` output of the working precision (module
    /// docs): [`Self::column_pass`] writes the `P` non-zero columns of the intermediate into
    /// the output itself, then each output row is completed in cache (its `N - P` zero
    /// columns), FFT-ed in place and multiplied by the output factors. Two passes over one big
    /// array, no tiles.
    fn forward_in_place<I: Sync>(
        &self,
        input: &[I],
        load: impl Fn(&I) -> Complex<T> + Sync,
        output: &mut [Complex<T>],
        s: &mut FftScratch<T>,
    ) {
        let (p, n, off) = (self.p, self.n, self.offset);
        let fft = &self.forward_fft;
        let fin = self.forward_factor();
        self.column_pass(
            fft,
            input,
            p,
            off,
            load,
            fin,
            0,
            n,
            &self.b,
            Dest::Output(output),
            &mut s.workers,
        );
        let zero = Complex::new(T::zero(), T::zero());
        let rows_per_chunk = n.div_ceil(self.chunks).max(1);
        let b = &self.b;
        output
            .par_chunks_mut(n * rows_per_chunk)
            .zip(s.workers.par_iter_mut())
            .for_each(|(rows, w)| {
                for row in rows.chunks_exact_mut(n) {
                    row[..off].fill(zero);
                    row[off + p..].fill(zero);
                    fft.process_with_scratch(row, &mut w.fft);
                    match fin {
                        InputFactor::Phases(_) => {
                            for (v, f) in row.iter_mut().zip(b) {
                                *v = *v * *f;
                            }
                        }
                        // out[x] = b[x] b[y] row[(x + N/2) mod N]: swap the halves.
                        InputFactor::HalfShift => {
                            let (lo, hi) = row.split_at_mut(n / 2);
                            let (b_lo, b_hi) = b.split_at(n / 2);
                            for (((l, h), fl), fh) in lo.iter_mut().zip(hi).zip(b_lo).zip(b_hi) {
                                let v = *l;
                                *l = *h * *fl;
                                *h = v * *fh;
                            }
                        }
                    }
                }
            });
    }

    /// The forward transform's input factor: `a[j] = exp(2 pi i (N/2) (j + offset) / N)`, which
    /// is `(-1)^(j + offset)` at even `N`.
    fn forward_factor(&self) -> InputFactor<'_, T> {
        if self.n % 2 == 0 {
            InputFactor::HalfShift
        } else {
            InputFactor::Phases(&self.a)
        }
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
            self.forward_factor(),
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
            InputFactor::Phases(&self.b_conj),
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
        let input = standard(from.field(), "FftPropagator::forward input", self.p)?;
        let output = to.as_mut_slice();
        match T::as_working_mut(output) {
            Some(output) => self.forward_in_place(input, |v| narrow(*v), output, scratch),
            None => self.forward_core(input, |v| narrow(*v), output, widen, scratch),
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
        self.input
            .check_same(from.grid(), "FftPropagator::intensity input")?;
        self.check_scratch(scratch)?;
        let input = standard(from.field(), "FftPropagator::intensity input", self.p)?;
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
        let input = standard(from.field(), "FftPropagator::backward input", self.n)?;
        let output = to.as_mut_slice();
        self.backward_core(input, |v| narrow(*v), output, widen, scratch);
        Ok(())
    }

    /// The focal grid (same as [`Operator::output_grid`], without importing the trait).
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

impl<T: FftFloat> Operator for FftPropagator<T> {
    fn input_grid(&self) -> &Grid {
        &self.input
    }
    fn output_grid(&self) -> &Grid {
        &self.output
    }
    fn scratch_bytes(&self) -> usize {
        let block = ROW_GROUP.max(col_block::<T>(COL_BLOCK_BYTES)) * block_stride::<T>(self.n);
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
