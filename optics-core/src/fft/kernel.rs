//! The two-pass algorithm of [`super::FftPropagator`] (the `fft` module docs, "Passes over
//! memory"): the column pass shared by both kernels, the kernel through the tiles and the
//! in-place forward kernel, with the tuning constants they were measured with (crate-private).

use super::precision::FftFloat;
use super::unsafe_ops::{for_each_column_block, prefetch, store_fence, BlockDest};
use super::window::FocalWindow;
use super::{FftPropagator, FftScratch};
use num_complex::Complex;
use rayon::prelude::*;
use rustfft::Fft;
use std::sync::Arc;

/// Rows transformed together in the second pass (`ROW_GROUP x N` values, FFT-ed in cache; 4, 8
/// and 16 measured at 2048 c64, 16 the fastest).
pub(crate) const ROW_GROUP: usize = 16;
/// Bytes of each input row read per column block in the first pass of the kernel through the
/// tiles (intensity and backward; 128 c64 or 256 c32 columns; a block of 2048-point c64
/// columns is then 4 MiB, in L3). The strided read of the first pass is what this trades:
/// 128 to 2048 measured at 2048 c64 on 2 cores, time falling with the width (256: ~38-45 ms,
/// 2048: ~34-40 ms, same run).
pub(crate) const COL_BLOCK_BYTES: usize = 2048;

/// [`COL_BLOCK_BYTES`] for the in-place forward kernel (32 c64 or 64 c32 columns: a block of
/// 2048-point columns is then 1 MiB, in L2). Its first pass writes rows of that width into the
/// output with streaming stores, and narrower blocks measured faster there (at 2048 c64, 2
/// cores, minima in one run: 16 B ~21 ms, 32 ~21 ms, 64 ~24 ms, 128 ~23-27 ms, whole FFT).
pub(crate) const IN_PLACE_COL_BYTES: usize = 512;

/// Input rows gathered together into the transposed block of the first pass, so that each
/// write fills `GATHER_ROWS` consecutive values of a column.
pub(crate) const GATHER_ROWS: usize = 4;

/// Outputs of at least this many bytes (the L3 cache of the machines measured) get the
/// intermediate of the in-place forward kernel written with non-temporal stores
/// (`stream_store`): it leaves the cache before the row pass reads it anyway, and
/// the stores save a read of each line (2048 c64: 64 MiB; ~10-20% of the FFT, measured).
pub(crate) const STREAM_MIN_BYTES: usize = 32 << 20;
// `tests/fft_fast_paths.rs::streamed_outputs_equal_the_reference` streams a 1500^2 c64 and a
// 2048^2 c32 output: both must reach the threshold for it to cover the streamed stores.
const _: () = assert!(1500 * 1500 * 16 >= STREAM_MIN_BYTES && 2048 * 2048 * 8 >= STREAM_MIN_BYTES);

/// Bytes between successive columns (rows) of a worker's block beyond `N` values: breaks the
/// power-of-two stride that would put every column of a block in the same L1 cache set.
pub(crate) const BLOCK_PAD_BYTES: usize = 64;

/// Stride in values between the columns (rows) of a worker's block.
fn block_stride<T>(n: usize) -> usize {
    n + (BLOCK_PAD_BYTES / std::mem::size_of::<Complex<T>>()).max(1)
}

/// Columns per block in a column pass of `bytes` per row for precision `T`.
fn col_block<T>(bytes: usize) -> usize {
    (bytes / std::mem::size_of::<Complex<T>>()).max(1)
}

/// Values of each worker's block: `max(ROW_GROUP, columns per block)` columns (rows) of
/// [`block_stride`] values, for the widest pass (through the tiles).
pub(super) fn worker_block_len<T>(n: usize) -> usize {
    ROW_GROUP.max(col_block::<T>(COL_BLOCK_BYTES)) * block_stride::<T>(n)
}

/// Input rows ahead of the gather of pass 1 whose cache lines are prefetched: the rows are
/// pages apart, which the hardware prefetchers do not cross.
pub(crate) const PREFETCH_ROWS: usize = 8;

/// `dst[i] = value(i)` with ordinary stores (the fallback of `stream_store`).
pub(super) fn plain_store<T: Copy>(dst: &mut [T], value: impl Fn(usize) -> T) {
    for (i, d) in dst.iter_mut().enumerate() {
        *d = value(i);
    }
}

/// Where [`FftPropagator`]'s column pass writes its kept rows.
enum Dest<'a, T> {
    /// The block-major tiles of the scratch, read by the row pass of `two_pass`.
    Tiles(&'a mut [Complex<T>]),
    /// The `N x N` output, standard layout: the intermediate's rows land in the columns of the
    /// non-zero input, and the row pass runs in place.
    Output(&'a mut [Complex<T>]),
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

/// One direction's transform (module docs): its plan, where the `m_in x m_in` input sits in
/// each length-`N` transform (at `pad_off`), the input factor `fin`, the window
/// `keep_off..keep_off + keep_len` kept of each transform's output and the output factors
/// `fout` (per kept index of either axis).
#[derive(Clone, Copy)]
pub(super) struct Pass<'a, T> {
    fft: &'a Arc<dyn Fft<T>>,
    m_in: usize,
    pad_off: usize,
    fin: InputFactor<'a, T>,
    keep_off: usize,
    keep_len: usize,
    fout: &'a [Complex<T>],
}

/// Per-thread buffers: one block of columns (or group of rows) and RustFFT's scratch.
pub(super) struct Worker<T> {
    /// One block of columns (or group of rows), `worker_block_len` values.
    pub(super) block: Vec<Complex<T>>,
    /// RustFFT's scratch.
    pub(super) fft: Vec<Complex<T>>,
}

impl<T: FftFloat> FftPropagator<T> {
    /// Pass 1 of both directions (module docs): the column transforms of `pass`. `input` is
    /// `m_in x m_in`, row-major; it sits at `pad_off` of each length-`N` transform; of each
    /// transform's output, the window `keep_off..keep_off + keep_len` is kept and written to
    /// `dest`, `keep_len x m_in`: either the block-major tiles (`keep_len x cols` per block,
    /// contiguous) or the non-zero columns of the output itself ([`Dest`]).
    ///
    /// Per block of `cols` input columns: gather the block, transposed, into the worker's
    /// buffer (input and phase factors `fin` fused; four rows at a time, so that each column
    /// line of the buffer is written whole), zero the `N - m_in` padding rows in cache, FFT
    /// each column, write the kept window out row by row, kept row `y` times `fout[y]`
    /// (the output factor along the columns, so that pass 2 multiplies once per sample).
    ///
    /// `fin` is [`InputFactor::HalfShift`] where the input factor is `(-1)^m` on the padded
    /// index `m` (the forward transform at even `N`): no multiplication then, the transform's
    /// output is read shifted by `N / 2` instead (the shift theorem), and the caller's row pass
    /// does the same along the rows.
    fn column_pass<I: Sync>(
        &self,
        pass: Pass<'_, T>,
        input: &[I],
        load: impl Fn(&I) -> Complex<T> + Sync,
        dest: Dest<'_, T>,
        workers: &mut [Worker<T>],
    ) {
        let (fft, m_in, pad_off, fin) = (pass.fft, pass.m_in, pass.pad_off, pass.fin);
        let (keep_off, keep_len, fout) = (pass.keep_off, pass.keep_len, pass.fout);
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
            for (y, f) in fout[..keep_len].iter().enumerate() {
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
            Dest::Output(out) => for_each_column_block(
                out,
                n,
                pad_off,
                m_in,
                cols,
                blocks_per_chunk,
                workers,
                block,
            ),
        }
    }

    /// The forward kernel in place in an `N x N` output of the working precision (module
    /// docs): [`Self::column_pass`] writes the `P` non-zero columns of the intermediate into
    /// the output itself, then each output row is completed in cache (its `N - P` zero
    /// columns), FFT-ed in place and multiplied by the output factors. Two passes over one big
    /// array, no tiles.
    pub(super) fn forward_in_place<I: Sync>(
        &self,
        input: &[I],
        load: impl Fn(&I) -> Complex<T> + Sync,
        output: &mut [Complex<T>],
        s: &mut FftScratch<T>,
    ) {
        let (p, n, off) = (self.p, self.n, self.offset);
        let pass = self.pass(Direction::Forward);
        let (fft, fin) = (pass.fft, pass.fin);
        self.column_pass(pass, input, load, Dest::Output(output), &mut s.workers);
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

    /// The transform of `direction`: [`Direction::Forward`], the `P x P` input to the
    /// `N x N` output; [`Direction::Backward`] (the adjoint), the `N x N` input to the
    /// `P x P` pupil window.
    fn pass(&self, direction: Direction) -> Pass<'_, T> {
        let (p, n) = (self.p, self.n);
        match direction {
            Direction::Forward => Pass {
                fft: &self.forward_fft,
                m_in: p,
                pad_off: self.offset,
                fin: self.forward_factor(),
                keep_off: 0,
                keep_len: n,
                fout: &self.b,
            },
            Direction::Backward => Pass {
                fft: &self.inverse_fft,
                m_in: n,
                pad_off: 0,
                fin: InputFactor::Phases(&self.b_conj),
                keep_off: self.offset,
                keep_len: p,
                fout: &self.a_conj,
            },
        }
    }

    /// The two-pass transform of `direction` ([`Self::pass`]) through the tiles (module
    /// docs): [`Self::column_pass`] into the block-major tiles, then pass 2 over groups of
    /// [`ROW_GROUP`] output rows, gathered from the tiles (the `N - m_in` zero columns written
    /// in cache), FFT-ed, multiplied by `fout` and stored; `output` is `keep_len x keep_len`,
    /// row-major:
    ///
    /// `output[y][x] = store(fout[x] fout[y] sum_{r, j} fin[r] fin[j] load(input[r][j]) w^(...))`
    pub(super) fn core<I: Sync, O: Send>(
        &self,
        direction: Direction,
        input: &[I],
        load: impl Fn(&I) -> Complex<T> + Sync,
        output: &mut [O],
        store: impl Fn(&mut O, Complex<T>) + Sync,
        s: &mut FftScratch<T>,
    ) {
        self.core_pass(self.pass(direction), input, load, output, store, s);
    }

    /// The forward transform kept on a [`FocalWindow`] of its output (crop or periodic wrap
    /// of the `N`-periodic DFT, `super::window`).
    pub(super) fn window_pass<'a>(&'a self, window: &'a FocalWindow<T>) -> Pass<'a, T> {
        Pass {
            keep_off: window.start,
            keep_len: window.len,
            fout: &window.fout,
            ..self.pass(Direction::Forward)
        }
    }

    /// [`Self::core`] for any [`Pass`]: `keep_len` may exceed `N` (the kept window then wraps
    /// around the periodic output, each kept index with its own factor in `fout`). `store`
    /// writes (or accumulates) one output value.
    pub(super) fn core_pass<I: Sync, O: Send>(
        &self,
        pass: Pass<'_, T>,
        input: &[I],
        load: impl Fn(&I) -> Complex<T> + Sync,
        output: &mut [O],
        store: impl Fn(&mut O, Complex<T>) + Sync,
        s: &mut FftScratch<T>,
    ) {
        let (fft, m_in, pad_off, fin) = (pass.fft, pass.m_in, pass.pad_off, pass.fin);
        let (keep_off, keep_len, fout) = (pass.keep_off, pass.keep_len, pass.fout);
        let n = self.n;
        let ld = block_stride::<T>(n);
        let cols = col_block::<T>(COL_BLOCK_BYTES);
        let zero = Complex::new(T::zero(), T::zero());
        let n_blocks = m_in.div_ceil(cols);
        let start = (keep_off + fin.shift(n)) % n;
        self.column_pass(pass, input, load, Dest::Tiles(&mut s.tiles), &mut s.workers);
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
                        // orow[x] from row[(start + x) mod N], in straight runs (two
                        // for a crop, more where a window wraps the periodic output).
                        let (mut x, mut from) = (0, start);
                        while x < keep_len {
                            let run = (keep_len - x).min(n - from);
                            let o = &mut orow[x..x + run];
                            for ((o, v), f) in o.iter_mut().zip(&row[from..]).zip(&fout[x..]) {
                                store(o, *v * *f);
                            }
                            x += run;
                            from = 0;
                        }
                    }
                }
            });
    }
}

/// Which way [`FftPropagator`]'s two-pass transform goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Direction {
    /// Pupil window to focal grid.
    Forward,
    /// Focal grid back to the pupil window (the adjoint).
    Backward,
}
