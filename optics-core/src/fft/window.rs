//! The zero-padded FFT of size `M` kept on a focal window of `n` pixels (a crop for `n <= M`,
//! the periodic continuation for `n > M`): a broadband run's plan at a wavelength whose
//! sampling is an integer padding `M` of the pupil other than the detector's side
//! ([`crate::FraunhoferPropagator::snapped`]; the design's budget: "an N-wavelength image costs
//! at most 1.1 x N monochromatic images").
//!
//! The transform is [`crate::propagator`]'s convention, `F(u) = dx du sum_j E_j exp(-2 pi i u
//! (j - o_p) dx)` with `du = 1 / (M dx)`, so it is exact at every focal pixel: the FFT gives
//! it at `u_k = (k - M/2) du`, `k` in `0..M`, and `F(u + M du) = F(u) exp(2 pi i o_p)` (the
//! sampled pupil's transform is `1/dx`-periodic up to the phase of its origin `o_p`), so focal
//! index `x` (axis at `origin`) is FFT index `k(x) = (x - origin + M/2) mod M` times
//! `exp(2 pi i w(x) o_p)`, `w(x)` the number of periods crossed. Both passes of the FFT keep
//! exactly those indices, with the factor folded into the output factors (`kernel`'s
//! [`super::kernel::Pass`]): the intensity costs what an `M`-point image of `n` kept rows costs,
//! and the field and the adjoint are the full `M x M` transform gathered onto (folded from) the
//! window.

use super::{standard, standard_mut, FftPropagator, FftScratch};
use crate::error::{Error, Result};
use crate::grid::{Grid, Plane};
use crate::operator::{Operator, Scratch};
use crate::wavefront::Wavefront;
use ndarray::Array2;
use num_complex::{Complex, Complex64};
use std::f64::consts::PI;

/// The indices of the `M`-periodic FFT output kept along either axis, and their factors.
pub(super) struct FocalWindow<T> {
    /// FFT index of the first kept one, `k(0)`.
    pub(super) start: usize,
    /// Number of kept indices (the focal side `n`).
    pub(super) len: usize,
    /// Output factor per kept index: the FFT's own `b[k(x)]` times the alias phase.
    pub(super) fout: Vec<Complex<T>>,
}

/// An `M`-point zero-padded FFT propagator kept on an `n`-pixel focal grid of `1 / (M dx)`
/// `lambda/D` whose axis is at the integer index `origin` (module docs).
pub struct WindowedFft {
    fft: FftPropagator<f64>,
    focal: Grid,
    window: FocalWindow<f64>,
    /// `k(x)` per focal index.
    index: Vec<usize>,
    /// `exp(2 pi i w(x) o_p)` per focal index.
    alias: Vec<Complex64>,
}

impl WindowedFft {
    /// The `fft_size`-point FFT of `pupil` (`fft_size >= pupil.n()`) kept on `n` focal pixels
    /// with the optical axis at index `origin` (`< n`).
    pub fn new(pupil: &Grid, fft_size: usize, n: usize, origin: usize) -> Result<Self> {
        let fft = FftPropagator::new(pupil, fft_size)?;
        if n == 0 || origin >= n {
            return Err(crate::ParamError::new(
                "focal window",
                format!("n {n}, origin {origin}"),
                "n >= 1 with the axis inside it (origin < n)",
            )
            .into());
        }
        let m = fft_size as i64;
        let h = (fft_size / 2) as i64;
        let o_p = pupil.origin();
        let (mut index, mut alias) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for x in 0..n as i64 {
            let t = x - origin as i64 + h;
            let w = t.div_euclid(m);
            index.push(t.rem_euclid(m) as usize);
            alias.push(if w == 0 {
                Complex64::new(1.0, 0.0)
            } else {
                Complex64::from_polar(1.0, 2.0 * PI * (w as f64 * o_p).rem_euclid(1.0))
            });
        }
        let fout = index
            .iter()
            .zip(&alias)
            .map(|(&k, g)| fft.b[k] * g)
            .collect();
        let focal = Grid::new(n, fft.output.pixel_scale(), origin as f64, Plane::Focal)?;
        Ok(Self {
            window: FocalWindow {
                start: index[0],
                len: n,
                fout,
            },
            fft,
            focal,
            index,
            alias,
        })
    }

    /// The FFT size `M`.
    pub fn fft_size(&self) -> usize {
        self.fft.n
    }

    /// The focal grid (in `lambda/D` of the planned wavelength).
    pub fn focal_grid(&self) -> &Grid {
        &self.focal
    }

    /// Buffers for [`WindowedFft::add_intensity_with_scratch`] (the FFT's, with room for the
    /// `P x n` kept rows).
    pub fn make_intensity_scratch(&self) -> FftScratch<f64> {
        self.fft
            .scratch_with_tiles(self.fft.p * self.fft.n.max(self.window.len))
    }

    /// `out += weight |F|^2` on the window (`n x n`), `|.|^2` and the weight fused into the
    /// last pass. Does not allocate.
    pub fn add_intensity_with_scratch(
        &self,
        from: &Wavefront,
        weight: f64,
        out: &mut Array2<f64>,
        scratch: &mut FftScratch<f64>,
    ) -> Result<()> {
        self.fft
            .input
            .check_same(from.grid(), "WindowedFft::intensity input")?;
        if scratch.tiles.len() < self.fft.p * self.window.len {
            return Err(Error::GridMismatch {
                context: "WindowedFft scratch",
                expected: format!("tiles of {} values", self.fft.p * self.window.len),
                found: format!("{}", scratch.tiles.len()),
            });
        }
        self.fft.check_scratch(scratch)?;
        let input = standard(from.field(), "WindowedFft::intensity input", self.fft.p)?;
        let output = standard_mut(out, "WindowedFft::intensity output", self.window.len)?;
        self.fft.core_pass(
            self.fft.window_pass(&self.window),
            input,
            |v| *v,
            output,
            |o, c| *o += weight * c.norm_sqr(),
            scratch,
        );
        Ok(())
    }

    /// The intensity `|F|^2` on the window (allocating convenience).
    pub fn intensity(&self, from: &Wavefront) -> Result<Array2<f64>> {
        let n = self.window.len;
        let mut out = Array2::zeros((n, n));
        let mut s = self.make_intensity_scratch();
        self.add_intensity_with_scratch(from, 1.0, &mut out, &mut s)?;
        Ok(out)
    }
}

impl std::fmt::Debug for WindowedFft {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WindowedFft")
            .field("fft_size", &self.fft.n)
            .field("focal", &self.focal)
            .finish()
    }
}

/// A [`WindowedFft`]'s field scratch: the FFT's and its full `M x M` output.
struct WindowScratch {
    fft: FftScratch<f64>,
    full: Wavefront,
}

impl Operator for WindowedFft {
    fn grids(&self) -> (&Grid, &Grid) {
        (&self.fft.input, &self.focal)
    }
    fn scratch_bytes(&self) -> usize {
        let m = self.fft.n;
        Operator::scratch_bytes(&self.fft) + m * m * std::mem::size_of::<Complex64>()
    }
    fn make_scratch(&self) -> Scratch {
        Scratch::new(WindowScratch {
            fft: self.fft.make_scratch(),
            full: Wavefront::zeros(self.fft.output, 1.0).expect("a positive wavelength"),
        })
    }
    fn forward_into(&self, from: &Wavefront, to: &mut Wavefront, s: &mut Scratch) -> Result<()> {
        let s = s.get_mut::<WindowScratch>("WindowedFft")?;
        s.full.retarget(self.fft.output, from.wavelength());
        self.fft
            .forward_with_scratch(from, &mut s.full, &mut s.fft)?;
        to.retarget(self.focal, from.wavelength());
        let m = self.fft.n;
        let full = s.full.as_slice();
        for ((row, &ky), gy) in to
            .as_mut_slice()
            .chunks_exact_mut(self.window.len)
            .zip(&self.index)
            .zip(&self.alias)
        {
            let src = &full[ky * m..(ky + 1) * m];
            for ((o, &kx), gx) in row.iter_mut().zip(&self.index).zip(&self.alias) {
                *o = src[kx] * (gx * gy);
            }
        }
        Ok(())
    }
    fn backward_into(&self, from: &Wavefront, to: &mut Wavefront, s: &mut Scratch) -> Result<()> {
        self.focal
            .check_same(from.grid(), "WindowedFft::backward input")?;
        let s = s.get_mut::<WindowScratch>("WindowedFft")?;
        s.full.retarget(self.fft.output, from.wavelength());
        let m = self.fft.n;
        let full = s.full.as_mut_slice();
        full.fill(Complex64::new(0.0, 0.0));
        for ((row, &ky), gy) in from
            .as_slice()
            .chunks_exact(self.window.len)
            .zip(&self.index)
            .zip(&self.alias)
        {
            let dst = &mut full[ky * m..(ky + 1) * m];
            for ((v, &kx), gx) in row.iter().zip(&self.index).zip(&self.alias) {
                dst[kx] += v * (gx * gy).conj();
            }
        }
        to.retarget(self.fft.input, from.wavelength());
        self.fft.backward_with_scratch(&s.full, to, &mut s.fft)
    }
}
