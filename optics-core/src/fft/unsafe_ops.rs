//! All the `unsafe` code of `optics-core` (the `fft` module docs, "Passes over memory"), in one
//! small module that alone allows it: the prefetch hint and the streaming stores of the column
//! pass (x86_64 intrinsics, each a no-op or a plain store elsewhere), and the hand-out of
//! disjoint column blocks of one `N x N` output to the workers of that pass. Every `unsafe`
//! block carries its SAFETY argument; the safe functions here check what the argument needs
//! (alignment, bounds, disjoint blocks) so that the kernel itself stays safe code.
#![allow(unsafe_code)]

use super::kernel::plain_store;
use num_complex::Complex;
use rayon::prelude::*;

/// Asks for the cache line holding `values[0]` (a hint; a no-op off x86_64).
#[inline(always)]
#[allow(unused_unsafe)]
pub(super) fn prefetch<V>(values: &[V]) {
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
#[allow(unused_unsafe)]
pub(super) fn store_fence() {
    // SAFETY: SSE is part of the x86_64 baseline; the fence has no memory operands.
    #[cfg(target_arch = "x86_64")]
    unsafe {
        std::arch::x86_64::_mm_sfence()
    }
}

/// `dst[i] = value(i)` for `Complex<f64>` with non-temporal stores where the target has them
/// (x86_64) and `dst` is 16-byte aligned, with ordinary stores otherwise (the
/// `Sealed::stream_store` of `f64`).
pub(super) fn stream_store_c64(dst: &mut [Complex<f64>], value: impl Fn(usize) -> Complex<f64>) {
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

/// [`stream_store_c64`] for `Complex<f32>` (8-byte stores of both parts at once).
pub(super) fn stream_store_c32(dst: &mut [Complex<f32>], value: impl Fn(usize) -> Complex<f32>) {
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

/// The `N x N` output of the in-place kernel (`kernel::Dest::Output`) shared by the workers of the column pass: each
/// block of columns is processed by one worker, which writes that block's row segments and
/// nothing else, so no two threads touch the same element. (Rows of a column block are not
/// contiguous, so `split_at_mut` cannot hand them out, and an `ndarray` view per row costs a
/// tenth of the FFT at 2048.)
pub(super) struct ColumnShare<'a, T> {
    ptr: *mut Complex<T>,
    n: usize,
    _output: std::marker::PhantomData<&'a mut [Complex<T>]>,
}

// SAFETY: the workers write disjoint elements (see the type's docs); `Complex<T>` is `Send`.
unsafe impl<T: Send> Sync for ColumnShare<'_, T> {}

/// Where one block of the column pass writes its kept rows.
pub(super) enum BlockDest<'b, T> {
    /// Contiguous, `keep_len x width` (a block of the tiles).
    Piece(&'b mut [Complex<T>]),
    /// Columns of a shared output, owned by this block (made only by
    /// [`for_each_column_block`]).
    Share(SharedBlock<'b, T>),
}

/// The columns `col..col + width` of a [`ColumnShare`], owned by one worker; the fields are
/// private, so that safe code cannot make one for columns it does not own.
pub(super) struct SharedBlock<'b, T> {
    share: &'b ColumnShare<'b, T>,
    col: usize,
    width: usize,
}

impl<'b, T> BlockDest<'b, T> {
    /// The columns `col..col + width` of `share`.
    ///
    /// # Safety
    /// The caller owns those columns for the life of the result: no other thread reads or
    /// writes them meanwhile.
    unsafe fn share(share: &'b ColumnShare<'b, T>, col: usize, width: usize) -> Self {
        BlockDest::Share(SharedBlock { share, col, width })
    }

    /// Kept row `y` of the block, `width` values (for a shared output, the width it was
    /// handed out with).
    pub(super) fn row(&mut self, y: usize, width: usize) -> &mut [Complex<T>] {
        match self {
            BlockDest::Piece(p) => &mut p[y * width..(y + 1) * width],
            BlockDest::Share(b) => {
                debug_assert_eq!(width, b.width, "a block writes its own columns");
                // SAFETY: exclusive by the contract of `BlockDest::share`, for the columns
                // `col..col + width` that the segment covers.
                unsafe { b.share.segment(y, b.col, b.width) }
            }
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
    #[allow(clippy::mut_from_ref)]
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

/// Runs `block(j0, width, worker, dest)` for every block of `cols` columns of an `m`-column
/// input, `j0 = kb * cols`, `width = cols.min(m - j0)`, `kb` in `0..m.div_ceil(cols)`: the
/// blocks go to the workers in runs of `blocks_per_worker` (worker `c` takes
/// `c * blocks_per_worker..`), and block `kb` writes the columns `col0 + j0..col0 + j0 + width`
/// of the `n x n` `output` through `dest`. Blocks never overlap, so neither do the writes.
#[allow(clippy::too_many_arguments)]
pub(super) fn for_each_column_block<T: Send, W: Send>(
    output: &mut [Complex<T>],
    n: usize,
    col0: usize,
    m: usize,
    cols: usize,
    blocks_per_worker: usize,
    workers: &mut [W],
    block: impl Fn(usize, usize, &mut W, BlockDest<'_, T>) + Sync,
) {
    assert!(col0 + m <= n, "the blocks lie inside the output");
    let n_blocks = m.div_ceil(cols);
    let share = ColumnShare::new(output, n);
    workers.par_iter_mut().enumerate().for_each(|(c, w)| {
        for kb in c * blocks_per_worker..((c + 1) * blocks_per_worker).min(n_blocks) {
            let j0 = kb * cols;
            let width = cols.min(m - j0);
            // SAFETY: block `kb` (output columns `col0 + j0..` of width `width`) is processed
            // by this worker only: the runs of blocks of different workers do not overlap.
            let target = unsafe { BlockDest::share(&share, col0 + j0, width) };
            block(j0, width, w, target);
        }
    });
}
