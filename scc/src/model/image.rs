//! The SCC image of the two stopped Lyot windows (paper section 3): the zero-padded `N x N`
//! transform `A = (1/N) sum_n E_n exp(2 pi i h n / N) exp(-2 pi i k n / N)` (`h = N / 2`), row
//! pass on the rows that hold a window only, then the column pass; and `|A|^2`.
//!
//! Every buffer lives in an [`ImageScratch`] made once ([`SccModel::make_image_scratch`]): the
//! `*_with_scratch` calls do not allocate, so a control loop that images a frame per iteration
//! reuses the same memory. The rows and columns are transformed in parallel over fixed blocks,
//! each block with its own FFT scratch; each row's and column's transform is independent of
//! the split, so the bytes are the same for any thread count.

use super::{LyotScratch, SccModel};
use crate::error::{Error, Result};
use ndarray::{Array2, ArrayViewMut2, Axis};
use num_complex::Complex64;
use rayon::prelude::*;

/// Rows (first pass) or columns (second pass) per parallel block.
const BLOCK: usize = 8;

/// Buffers of the image transform and of the Lyot windows ([`SccModel::make_image_scratch`]).
pub struct ImageScratch {
    /// The Lyot windows of the last entrance field.
    pub lyot: LyotScratch,
    pub(crate) transform: TransformBuffers,
    /// A zero pupil window (the reference field alone).
    zero_pupil: Array2<Complex64>,
}

/// Buffers of [`SccModel::transform_into`].
pub(crate) struct TransformBuffers {
    /// The transformed rows (`rows x N`).
    rows: Vec<Complex64>,
    /// The column-major spectrum `t[kx * N + ky]` (`N x N`).
    spectrum: Vec<Complex64>,
    /// One FFT scratch per block of rows, then per block of columns.
    row_fft: Vec<Complex64>,
    col_fft: Vec<Complex64>,
}

impl SccModel {
    /// Buffers for the `*_with_scratch` image calls (and the Lyot windows).
    pub fn make_image_scratch(&self) -> ImageScratch {
        let n = self.n;
        let len = self.fft_scratch_len();
        let p = self.window.n();
        ImageScratch {
            lyot: self.make_scratch(),
            transform: TransformBuffers {
                rows: vec![Complex64::default(); self.rows.len() * n],
                spectrum: vec![Complex64::default(); n * n],
                row_fft: vec![Complex64::default(); self.rows.len().div_ceil(BLOCK) * len],
                col_fft: vec![Complex64::default(); n.div_ceil(BLOCK) * len],
            },
            zero_pupil: Array2::zeros((p, p)),
        }
    }

    /// Length of one FFT scratch block (at least 1, so that the blocks can be split).
    fn fft_scratch_len(&self) -> usize {
        self.fft.get_inplace_scratch_len().max(1)
    }

    /// Complex samples an [`ImageScratch`] holds beyond its Lyot windows.
    pub(crate) fn image_scratch_samples(&self) -> usize {
        let (n, p, len) = (self.n, self.window.n(), self.fft_scratch_len());
        let rows = self.rows.len();
        rows * n + n * n + (rows.div_ceil(BLOCK) + n.div_ceil(BLOCK)) * len + p * p
    }

    /// The focal-plane field `A` (`N x N`, axis at `N/2`, `[row (y), col (x)]`) of the two
    /// stopped windows (`hole = None` closes the hole). Allocating convenience of
    /// [`SccModel::focal_field_with_scratch`].
    pub fn focal_field(
        &self,
        pupil: &Array2<Complex64>,
        hole: Option<&Array2<Complex64>>,
    ) -> Array2<Complex64> {
        let mut s = self.make_image_scratch();
        let mut out = Array2::zeros((self.n, self.n));
        self.focal_field_with_scratch(pupil, hole, &mut s, out.view_mut())
            .expect("the buffers are made for this model");
        out
    }

    /// [`SccModel::focal_field`] into `out` (`N x N`). Does not allocate.
    pub fn focal_field_with_scratch(
        &self,
        pupil: &Array2<Complex64>,
        hole: Option<&Array2<Complex64>>,
        s: &mut ImageScratch,
        out: ArrayViewMut2<'_, Complex64>,
    ) -> Result<()> {
        self.focal_field_into(pupil, hole, &mut s.transform, out)
    }

    /// The focal field of two windows through `s`'s transform buffers.
    pub(crate) fn focal_field_into(
        &self,
        pupil: &Array2<Complex64>,
        hole: Option<&Array2<Complex64>>,
        s: &mut TransformBuffers,
        out: ArrayViewMut2<'_, Complex64>,
    ) -> Result<()> {
        let inv = 1.0 / self.n as f64;
        self.write_image(pupil, hole, s, out, |t| t * inv)
    }

    /// The transform of two windows into `out` (`N x N`, `[ky, kx]`), each sample
    /// `value(t[kx * N + ky])`.
    fn write_image<T: Send + Sync>(
        &self,
        pupil: &Array2<Complex64>,
        hole: Option<&Array2<Complex64>>,
        s: &mut TransformBuffers,
        mut out: ArrayViewMut2<'_, T>,
        value: impl Fn(Complex64) -> T + Sync,
    ) -> Result<()> {
        let n = self.n;
        self.check_image("SCC image", out.dim())?;
        self.transform_into(pupil, hole, s)?;
        let t = &s.spectrum;
        out.axis_iter_mut(Axis(0))
            .into_par_iter()
            .enumerate()
            .for_each(|(ky, mut row)| {
                for (kx, v) in row.iter_mut().enumerate() {
                    *v = value(t[kx * n + ky]);
                }
            });
        Ok(())
    }

    /// The image `|A|^2` of the two stopped windows into `out` (`N x N`).
    pub fn image_of_windows(
        &self,
        pupil: &Array2<Complex64>,
        hole: Option<&Array2<Complex64>>,
        out: &mut Array2<f64>,
    ) -> Result<()> {
        let mut s = self.make_image_scratch();
        self.image_of_windows_with_scratch(pupil, hole, &mut s, out)
    }

    /// [`SccModel::image_of_windows`] with reused buffers. Does not allocate.
    pub fn image_of_windows_with_scratch(
        &self,
        pupil: &Array2<Complex64>,
        hole: Option<&Array2<Complex64>>,
        s: &mut ImageScratch,
        out: &mut Array2<f64>,
    ) -> Result<()> {
        self.intensity_into(pupil, hole, &mut s.transform, out)
    }

    /// `|A|^2` of two windows through `s`'s transform buffers.
    pub(crate) fn intensity_into(
        &self,
        pupil: &Array2<Complex64>,
        hole: Option<&Array2<Complex64>>,
        s: &mut TransformBuffers,
        out: &mut Array2<f64>,
    ) -> Result<()> {
        let inv = 1.0 / (self.n as f64 * self.n as f64);
        self.write_image(pupil, hole, s, out.view_mut(), |t| t.norm_sqr() * inv)
    }

    /// The SCC image of an entrance field (hole open or closed) into `out` (`N x N`), through
    /// the Lyot windows: the frame of a control loop. Does not allocate.
    pub fn image_with_scratch(
        &self,
        entrance: &Array2<Complex64>,
        hole_open: bool,
        s: &mut ImageScratch,
        out: &mut Array2<f64>,
    ) -> Result<()> {
        self.lyot_windows(entrance, true, &mut s.lyot)?;
        let hole = hole_open.then_some(&s.lyot.hole);
        self.intensity_into(&s.lyot.pupil, hole, &mut s.transform, out)
    }

    /// The SCC image of an entrance field (hole open or closed); allocating convenience of
    /// [`SccModel::image_with_scratch`].
    pub fn image(&self, entrance: &Array2<Complex64>, hole_open: bool) -> Result<Array2<f64>> {
        let mut s = self.make_image_scratch();
        let mut out = Array2::zeros((self.n, self.n));
        self.image_with_scratch(entrance, hole_open, &mut s, &mut out)?;
        Ok(out)
    }

    /// The reference (hole) field in the image plane at `pixels` for an entrance field.
    pub fn reference_field(
        &self,
        entrance: &Array2<Complex64>,
        pixels: &[(usize, usize)],
    ) -> Result<Vec<Complex64>> {
        let mut s = self.make_image_scratch();
        self.lyot_windows(entrance, true, &mut s.lyot)?;
        let mut a = Array2::zeros((self.n, self.n));
        let hole = Some(&s.lyot.hole);
        self.focal_field_into(&s.zero_pupil, hole, &mut s.transform, a.view_mut())?;
        Ok(pixels.iter().map(|&(r, c)| a[[r, c]]).collect())
    }

    /// The contrast normalisation: the peak of the image of the unaberrated entrance field
    /// with the focal-plane mask removed and the hole closed (apodizer and stop in place).
    pub fn reference_peak(&self) -> Result<f64> {
        let mut s = self.make_image_scratch();
        self.lyot_windows(&self.entrance(), false, &mut s.lyot)?;
        let mut out = Array2::zeros((self.n, self.n));
        self.intensity_into(&s.lyot.pupil, None, &mut s.transform, &mut out)?;
        Ok(out.iter().fold(0.0, |a: f64, v| a.max(*v)))
    }

    fn check_image(&self, context: &'static str, dim: (usize, usize)) -> Result<()> {
        let n = self.n;
        if dim == (n, n) {
            Ok(())
        } else {
            Err(Error::Geometry {
                context,
                reason: format!("output must be {n}x{n}"),
            })
        }
    }

    /// The column-major spectrum `t[kx * N + ky]` of the padded windows, into `s.spectrum`.
    fn transform_into(
        &self,
        pupil: &Array2<Complex64>,
        hole: Option<&Array2<Complex64>>,
        s: &mut TransformBuffers,
    ) -> Result<()> {
        let (n, p, hs) = (self.n, self.window.n(), self.hole_side);
        if pupil.dim() != (p, p) || hole.is_some_and(|h| h.dim() != (hs, hs)) {
            return Err(Error::Geometry {
                context: "SCC Lyot windows",
                reason: format!("expected a {p}x{p} pupil window and a {hs}x{hs} hole window"),
            });
        }
        let len = self.fft_scratch_len();
        if s.rows.len() != self.rows.len() * n || s.spectrum.len() != n * n {
            return Err(Error::Geometry {
                context: "SCC ImageScratch",
                reason: "made for another model: make it with this model".into(),
            });
        }
        let o = self.offset;
        let hole_c = (o as isize + self.hole_origin.1) as usize;
        let fft = &self.fft;
        let fft_len = fft.get_inplace_scratch_len();
        s.rows
            .par_chunks_mut(n * BLOCK)
            .zip(self.rows.par_chunks(BLOCK))
            .zip(s.row_fft.par_chunks_mut(len))
            .for_each(|((bufs, sources), scratch)| {
                for (buf, src) in bufs.chunks_mut(n).zip(sources) {
                    buf.fill(Complex64::default());
                    let sy = self.shift[src.row];
                    if let Some(pr) = src.pupil_row {
                        for c in 0..p {
                            buf[o + c] = pupil[[pr, c]] * self.shift[o + c] * sy;
                        }
                    }
                    if let (Some(hr), Some(h)) = (src.hole_row, hole) {
                        for c in 0..hs {
                            buf[hole_c + c] += h[[hr, c]] * self.shift[hole_c + c] * sy;
                        }
                    }
                    fft.process_with_scratch(buf, &mut scratch[..fft_len]);
                }
            });
        let rows = &s.rows;
        s.spectrum
            .par_chunks_mut(n * BLOCK)
            .zip(s.col_fft.par_chunks_mut(len))
            .enumerate()
            .for_each(|(block, (cols, scratch))| {
                for (j, col) in cols.chunks_mut(n).enumerate() {
                    let kx = block * BLOCK + j;
                    col.fill(Complex64::default());
                    for (i, src) in self.rows.iter().enumerate() {
                        col[src.row] = rows[i * n + kx];
                    }
                    fft.process_with_scratch(col, &mut scratch[..fft_len]);
                }
            });
        Ok(())
    }
}
