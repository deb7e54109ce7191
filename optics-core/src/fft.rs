//! Zero-padded FFT Fraunhofer propagator (pupil <-> focal plane), unitary.
//!
//! The pupil array (`P x P`) is placed at the centre of an `N x N` array, `N = beam_ratio * P`
//! pixels for a pupil that fills its grid, so a focal pixel is `1 / beam_ratio` lambda/D. The
//! result is the DFT of [`crate::propagator`]'s convention *exactly*, phase included: the
//! centring and the origin of the pupil coordinates are folded into precomputed phase factors,
//! so the FFT agrees with a direct DFT ([`crate::FocalPoints`]) to rounding.
//!
//! Speed: plans (`Arc<dyn Fft>`) are made once; only the `P` non-zero rows are transformed in
//! the first pass; the second pass gathers columns in cache-sized blocks (the transpose is
//! fused with the zero padding and the column FFT); a final blocked transpose applies the
//! output phase factors (and `|.|^2` in [`FftPropagator::intensity_with_scratch`]). Rows and
//! blocks run in parallel with rayon; [`FftScratch`] holds every buffer, so
//! `*_with_scratch` never allocates.

use crate::error::{check_size, Error, Result};
use crate::grid::{Grid, Plane, MAX_GRID_SIZE};
use crate::propagator::{prepare_output, Propagator};
use crate::wavefront::Wavefront;
use ndarray::Array2;
use num_complex::Complex64;
use rayon::prelude::*;
use rustfft::{Fft, FftPlanner};
use std::f64::consts::PI;
use std::sync::Arc;

/// Columns gathered per block in the column pass (8 columns of 2048 c64 = 256 KiB: the
/// fastest of 4-64 measured here).
const BLOCK: usize = 8;
/// Tile side of the final blocked transpose.
const TILE: usize = 32;

/// Reusable buffers for [`FftPropagator`]; make one with [`FftPropagator::make_scratch`].
pub struct FftScratch {
    rows: Vec<Complex64>,
    cols: Vec<Complex64>,
    fft: Vec<Vec<Complex64>>,
}

/// Zero-padded FFT propagator from a pupil grid to an `N x N` focal grid.
pub struct FftPropagator {
    input: Grid,
    output: Grid,
    p: usize,
    n: usize,
    offset: usize,
    forward_fft: Arc<dyn Fft<f64>>,
    inverse_fft: Arc<dyn Fft<f64>>,
    /// Input factor per padded index (x and y alike), for the pupil window only.
    a: Vec<Complex64>,
    /// Output factor per focal index, including `sqrt(dx du)` normalisation.
    b: Vec<Complex64>,
    chunks: usize,
}

impl FftPropagator {
    /// A propagator from `pupil` to an `n_focal x n_focal` focal grid. The focal pixel is
    /// `1 / (n_focal * dx)` lambda/D, i.e. the beam ratio is `n_focal * dx` (4 for a 512-pixel
    /// pupil in 2048). Requires `n_focal >= pupil.n()`.
    pub fn new(pupil: &Grid, n_focal: usize) -> Result<Self> {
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
            .map(|j| Complex64::from_polar(1.0, 2.0 * PI * h * (j + offset) as f64 / nf))
            .collect();
        let scale = (dx * du).sqrt();
        let b = (0..n)
            .map(|k| Complex64::from_polar(scale, 2.0 * PI * (k as f64 - h) * p0 / nf))
            .collect();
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
            a,
            b,
            chunks: rayon::current_num_threads().max(1) * 2,
        })
    }

    /// A propagator at a given beam ratio (focal pixels per lambda/D); `beam_ratio / dx` must be
    /// an integer number of pixels (within 1e-9).
    pub fn with_beam_ratio(pupil: &Grid, beam_ratio: f64) -> Result<Self> {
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
        Self::new(pupil, n.round() as usize)
    }

    /// Focal pixels per lambda/D.
    pub fn beam_ratio(&self) -> f64 {
        1.0 / self.output.pixel_scale()
    }

    /// Buffers for the `*_with_scratch` calls (about `(P + N) * N` complex values).
    pub fn make_scratch(&self) -> FftScratch {
        let len = self
            .forward_fft
            .get_inplace_scratch_len()
            .max(self.inverse_fft.get_inplace_scratch_len());
        FftScratch {
            rows: vec![Complex64::default(); self.p * self.n],
            cols: vec![Complex64::default(); self.n * self.n],
            fft: (0..self.chunks)
                .map(|_| vec![Complex64::default(); len])
                .collect(),
        }
    }

    fn check_scratch(&self, s: &FftScratch) -> Result<()> {
        if s.rows.len() != self.p * self.n || s.cols.len() != self.n * self.n {
            return Err(Error::GridMismatch {
                context: "FftScratch",
                expected: format!("scratch for P={} N={}", self.p, self.n),
                found: format!("rows {} cols {}", s.rows.len(), s.cols.len()),
            });
        }
        Ok(())
    }

    /// The first two passes of `forward`: leaves `cols[kx * N + ky]` = spectrum (before the
    /// output factors).
    fn forward_core(&self, field: &Array2<Complex64>, s: &mut FftScratch) {
        let (p, n, off) = (self.p, self.n, self.offset);
        let fft = &self.forward_fft;
        let a = &self.a;
        let rows_per_chunk = p.div_ceil(self.chunks).max(1);
        // Pass 1: pad and FFT the P non-zero rows.
        s.rows
            .par_chunks_mut(n * rows_per_chunk)
            .zip(s.fft.par_iter_mut())
            .enumerate()
            .for_each(|(c, (chunk, scratch))| {
                for (i, row) in chunk.chunks_mut(n).enumerate() {
                    let r = c * rows_per_chunk + i;
                    row.fill(Complex64::default());
                    let ay = a[r];
                    for (j, v) in field.row(r).iter().enumerate() {
                        row[j + off] = v * a[j] * ay;
                    }
                    fft.process_with_scratch(row, scratch);
                }
            });
        // Pass 2: gather BLOCK columns at a time (transpose + zero-pad) and FFT them.
        let rows = &s.rows;
        let blocks_per_chunk = n.div_ceil(BLOCK).div_ceil(self.chunks).max(1);
        s.cols
            .par_chunks_mut(n * BLOCK * blocks_per_chunk)
            .zip(s.fft.par_iter_mut())
            .enumerate()
            .for_each(|(c, (chunk, scratch))| {
                for (bi, block) in chunk.chunks_mut(n * BLOCK).enumerate() {
                    let kx0 = (c * blocks_per_chunk + bi) * BLOCK;
                    let width = block.len() / n;
                    block.fill(Complex64::default());
                    for r in 0..p {
                        let src = &rows[r * n + kx0..r * n + kx0 + width];
                        for (b, v) in src.iter().enumerate() {
                            block[b * n + r + off] = *v;
                        }
                    }
                    for col in block.chunks_mut(n) {
                        fft.process_with_scratch(col, scratch);
                    }
                }
            });
    }

    /// Final pass: `out[ky][kx] = f(cols[kx][ky] * b[kx] * b[ky])`, blocked transpose.
    fn finish<T: Send>(
        &self,
        cols: &[Complex64],
        out: &mut [T],
        f: impl Fn(Complex64) -> T + Sync,
    ) {
        let n = self.n;
        let b = &self.b;
        out.par_chunks_mut(n * TILE)
            .enumerate()
            .for_each(|(t, band)| {
                let ky0 = t * TILE;
                let height = band.len() / n;
                for kx0 in (0..n).step_by(TILE) {
                    let kx1 = (kx0 + TILE).min(n);
                    for kx in kx0..kx1 {
                        let src = &cols[kx * n + ky0..kx * n + ky0 + height];
                        let bx = b[kx];
                        for (dy, v) in src.iter().enumerate() {
                            band[dy * n + kx] = f(v * bx * b[ky0 + dy]);
                        }
                    }
                }
            });
    }

    /// `forward` without allocation: `to` must already be on the output grid (use
    /// [`FftPropagator::output_wavefront`]).
    pub fn forward_with_scratch(
        &self,
        from: &Wavefront,
        to: &mut Wavefront,
        scratch: &mut FftScratch,
    ) -> Result<()> {
        self.input
            .check_same(from.grid(), "FftPropagator::forward input")?;
        self.output
            .check_same(to.grid(), "FftPropagator::forward output")?;
        self.check_scratch(scratch)?;
        self.forward_core(&from.field, scratch);
        let out = to
            .field
            .as_slice_mut()
            .expect("wavefront fields are in standard layout");
        self.finish(&scratch.cols, out, |c| c);
        Ok(())
    }

    /// The focal-plane intensity `|F|^2` of `from`, written into `out` (`N x N`), with the
    /// modulus fused into the last pass. Does not allocate.
    pub fn intensity_with_scratch(
        &self,
        from: &Wavefront,
        out: &mut Array2<f64>,
        scratch: &mut FftScratch,
    ) -> Result<()> {
        self.input
            .check_same(from.grid(), "FftPropagator::intensity input")?;
        self.check_scratch(scratch)?;
        if out.dim() != (self.n, self.n) || !out.is_standard_layout() {
            return Err(Error::GridMismatch {
                context: "FftPropagator::intensity output",
                expected: format!("{0}x{0} standard layout", self.n),
                found: format!("{:?}", out.dim()),
            });
        }
        self.forward_core(&from.field, scratch);
        let o = out.as_slice_mut().expect("checked standard layout");
        self.finish(&scratch.cols, o, |c| c.norm_sqr());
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
        scratch: &mut FftScratch,
    ) -> Result<()> {
        self.output
            .check_same(from.grid(), "FftPropagator::backward input")?;
        self.input
            .check_same(to.grid(), "FftPropagator::backward output")?;
        self.check_scratch(scratch)?;
        let (p, n, off) = (self.p, self.n, self.offset);
        let ifft = &self.inverse_fft;
        let b = &self.b;
        let field = &from.field;
        // Pass 1: transpose with conj(b) factors into cols[kx][ky], inverse FFT along ky.
        let kx_per_chunk = n.div_ceil(self.chunks).max(1);
        scratch
            .cols
            .par_chunks_mut(n * kx_per_chunk)
            .zip(scratch.fft.par_iter_mut())
            .enumerate()
            .for_each(|(c, (chunk, fs))| {
                let kx_start = c * kx_per_chunk;
                let width = chunk.len() / n;
                for ky in 0..n {
                    let src = field.row(ky);
                    let by = b[ky].conj();
                    for w in 0..width {
                        let kx = kx_start + w;
                        chunk[w * n + ky] = src[kx] * b[kx].conj() * by;
                    }
                }
                for col in chunk.chunks_mut(n) {
                    ifft.process_with_scratch(col, fs);
                }
            });
        // Pass 2: gather the P pupil rows (py in the window) as rows[r][kx], inverse FFT along kx.
        let cols = &scratch.cols;
        let rows_per_chunk = p.div_ceil(self.chunks).max(1);
        scratch
            .rows
            .par_chunks_mut(n * rows_per_chunk)
            .zip(scratch.fft.par_iter_mut())
            .enumerate()
            .for_each(|(c, (chunk, fs))| {
                for (i, row) in chunk.chunks_mut(n).enumerate() {
                    let r = c * rows_per_chunk + i;
                    for (kx, v) in row.iter_mut().enumerate() {
                        *v = cols[kx * n + r + off];
                    }
                    ifft.process_with_scratch(row, fs);
                }
            });
        let a = &self.a;
        let rows = &scratch.rows;
        to.field
            .axis_iter_mut(ndarray::Axis(0))
            .into_par_iter()
            .enumerate()
            .for_each(|(r, mut out_row)| {
                let ay = a[r].conj();
                for (j, v) in out_row.iter_mut().enumerate() {
                    *v = rows[r * n + j + off] * a[j].conj() * ay;
                }
            });
        Ok(())
    }
}

impl Propagator for FftPropagator {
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
