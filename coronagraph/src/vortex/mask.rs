//! The vortex phase mask `V(u) = exp(i l theta)` by the multi-scale Fourier method (Mawet et
//! al. 2005 for the mask; the multi-scale sampling of its singularity as in HCIPy's
//! `VortexCoronagraph` and prysm's vortex): the Lyot-plane field before the stop is
//!
//! `E_Lyot = F^H[ V F[E] ] = sum_k G_k^H[ V w_k G_k[E] ]`,
//!
//! a partition of unity `sum_k w_k = 1` of the focal plane into smooth radial pieces, each
//! sampled on its own grid `G_k`:
//! - level 0: the whole focal plane (the zero-padded FFT's `1 / dx` lambda/D field at
//!   `coarse_sampling` samples per lambda/D), with `w_0 = 1 - W_0`;
//! - level `k` (MFT): a square window of half-width `b_{k-1}` at `coarse_sampling x scaling^k`
//!   samples per lambda/D, with `w_k = W_{k-1} - W_k`; the last level takes `W_{L-2}` whole,
//!   the singular point included.
//!
//! `W_k(r)` is 1 inside `b_k / 2`, 0 outside `b_k = window_radius / scaling^k`, with a C-infinity
//! step between (`g(1 - t) / (g(1 - t) + g(t))`, `g(t) = exp(-1 / t)`), so every level's
//! product is smooth where it is sampled and its Riemann sum converges faster than any power
//! of the sampling; the inner edge of each piece lies `window_radius x coarse_sampling / 2`
//! samples from the axis at every level. The fine grids are centred (an even number of samples,
//! none on the axis, where `V` is undefined); the last level's unresolved core
//! (`~ (delta)^2` of `F(0)`) is what limits the on-axis rejection.
//!
//! The same method serves the four-quadrant phase mask ([`crate::Fqpm`], its module docs say
//! what limits it there): only the mask's value at each sample differs (`AzimuthalMask`).
//!
//! Every level is `G^H M G` with `|M| <= 1`, so the adjoint is the same sum with `conj(M)`.
//! Level 0 leaves out the FFT's Nyquist row and column (`-n0/2`, which has no `+n0/2`
//! partner), so every level has the quarter-turn symmetry of the mask: `L[R E] = i^l R L[E]`.

use crate::error::{Error, Result};
use ndarray::{Array2, Zip};
use num_complex::Complex64;
use optics_core::{
    FftPropagator, FftScratch, Grid, MftPropagator, MftScratch, Operator, ParamError, Plane,
    Wavefront,
};

/// The sampling of the multi-scale vortex (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VortexSampling {
    /// Samples per lambda/D of level 0 (the FFT): an integer in `[2, 16]`.
    pub coarse_sampling: usize,
    /// Sampling ratio between successive levels, an integer in `[2, 8]`.
    pub scaling: usize,
    /// Outer radius `b_0` of the first window, lambda/D, in `[2, 64]` (and inside the field).
    pub window_radius: f64,
    /// Number of levels (the FFT included), in `[2, 8]`.
    pub levels: usize,
}

impl Default for VortexSampling {
    /// 4 samples per lambda/D, a window of 8 lambda/D, four times finer per level, five levels:
    /// the finest sampling is 1/1024 lambda/D (HCIPy's default `q = 1024`), each fine grid
    /// 258 samples across.
    fn default() -> Self {
        Self {
            coarse_sampling: 4,
            scaling: 4,
            window_radius: 8.0,
            levels: 5,
        }
    }
}

impl VortexSampling {
    /// Checks every field (one line naming the parameter and its range).
    pub fn validate(&self) -> Result<()> {
        let int = |name: &'static str, v: usize, lo: usize, hi: usize| -> Result<()> {
            if (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(ParamError::new(name, v, format!("an integer in [{lo}, {hi}]")).into())
            }
        };
        int("vortex coarse_sampling", self.coarse_sampling, 2, 16)?;
        int("vortex scaling", self.scaling, 2, 8)?;
        int("vortex levels", self.levels, 2, 8)?;
        let r = self.window_radius;
        if !(r.is_finite() && (2.0..=64.0).contains(&r)) {
            return Err(
                ParamError::new("vortex window_radius", r, "finite, in [2, 64] lambda/D").into(),
            );
        }
        Ok(())
    }

    /// The finest sampling, lambda/D per sample (of a grid one pupil across).
    pub fn finest_pixel(&self) -> f64 {
        1.0 / (self.coarse_sampling as f64 * (self.scaling as f64).powi(self.levels as i32 - 1))
    }
}

/// An MFT level: its focal grid, propagator and mask `V w_k`.
struct FineLevel {
    mft: MftPropagator,
    mask: Array2<Complex64>,
}

/// The vortex of even charge `l` on an entrance grid: entrance field -> Lyot-plane field before
/// the stop (same grid), by the multi-scale method (module docs).
pub struct VortexMask {
    grid: Grid,
    charge: u32,
    sampling: VortexSampling,
    coarse: FftPropagator,
    coarse_mask: Array2<Complex64>,
    fine: Vec<FineLevel>,
}

/// Buffers of [`VortexMask`]; its calls do not allocate.
pub struct VortexMaskScratch {
    coarse_focal: Wavefront,
    coarse_fft: FftScratch,
    back: Wavefront,
    fine_focal: Vec<Wavefront>,
    fine_mft: Vec<MftScratch>,
}

/// The C-infinity step: 1 for `t <= 0`, 0 for `t >= 1`.
fn smooth_step(t: f64) -> f64 {
    if t <= 0.0 {
        return 1.0;
    }
    if t >= 1.0 {
        return 0.0;
    }
    let g = |s: f64| (-1.0 / s).exp();
    g(1.0 - t) / (g(1.0 - t) + g(t))
}

/// Window `W(r)` of outer radius `b`: 1 inside `b / 2`, 0 outside `b`.
fn window(r: f64, b: f64) -> f64 {
    smooth_step((r - 0.5 * b) / (0.5 * b))
}

/// The vortex phase `exp(i l theta)` at `(u, v)`, 0 on the axis.
fn vortex(charge: u32, u: f64, v: f64) -> Complex64 {
    if u == 0.0 && v == 0.0 {
        return Complex64::default();
    }
    Complex64::from_polar(1.0, charge as f64 * v.atan2(u))
}

/// `sign(x)` with `sign(0) = 0` (the mean of the two sides of a step).
fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// The azimuthal focal-plane masks the multi-scale method samples: each depends on the
/// azimuth only, so the same radial partition of unity applies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum AzimuthalMask {
    /// `exp(i l theta)` of charge `l`, 0 on the axis.
    Vortex(u32),
    /// The four-quadrant phase mask (Rouan et al. 2000): `sign(u) sign(v)`, +1 in quadrants 1
    /// and 3, -1 in 2 and 4 (a pi phase step), 0 on the axes (the mean across each step).
    FourQuadrant,
}

impl AzimuthalMask {
    /// The mask's transmission at `(u, v)` lambda/D.
    fn value(self, u: f64, v: f64) -> Complex64 {
        match self {
            Self::Vortex(charge) => vortex(charge, u, v),
            Self::FourQuadrant => Complex64::new(sign(u) * sign(v), 0.0),
        }
    }
}

/// The levels of the multi-scale method on an entrance `grid` (module docs), from the geometry
/// alone: the coarse level's FFT to `coarse_sampling` samples per lambda/D over the whole `1/dx`
/// field (an even side, at least the grid's), and each finer level's centred focal grid,
/// `scaling` times finer, reaching the previous level's window radius.
fn levels(grid: &Grid, sampling: &VortexSampling) -> Result<(FftPropagator, Vec<Grid>)> {
    sampling.validate()?;
    if grid.plane() != Plane::Pupil {
        return Err(Error::Geometry {
            context: "vortex entrance grid",
            reason: "must be a pupil-plane grid".into(),
        });
    }
    let (p, dx) = (grid.n(), grid.pixel_scale());
    let n0 = (sampling.coarse_sampling as f64 / dx - 1e-9).ceil() as usize;
    let n0 = (n0 + n0 % 2).max(p + (p % 2));
    let field = 0.5 / dx;
    if sampling.window_radius > 0.5 * field {
        return Err(ParamError::new(
            "vortex window_radius",
            sampling.window_radius,
            format!(
                "at most half the focal field's half-width, {} lambda/D",
                0.5 * field
            ),
        )
        .into());
    }
    let coarse = FftPropagator::new(grid, n0)?;
    let delta0 = coarse.output_grid_ref().pixel_scale();
    let b = |k: usize| sampling.window_radius / (sampling.scaling as f64).powi(k as i32);
    let fine = (1..sampling.levels)
        .map(|k| {
            let delta = delta0 / (sampling.scaling as f64).powi(k as i32);
            let m = 2 * ((b(k - 1) / delta).ceil() as usize + 1);
            Ok(Grid::focal_centred(m, delta)?)
        })
        .collect::<Result<_>>()?;
    Ok((coarse, fine))
}

/// Bytes of the scratch of `levels` on an entrance grid of `p` pixels: the coarse focal field
/// (`n0^2` c64) and its FFT's, the field back on the entrance grid (`p^2` c64), and per finer
/// level its focal field (`m^2` c64) and its MFT's two `m x p` intermediates.
fn levels_scratch_bytes(p: usize, coarse: &FftPropagator, fine: &[Grid]) -> usize {
    let n0 = coarse.output_grid_ref().n();
    let fine: usize = fine.iter().map(|g| g.n() * g.n() + 2 * g.n() * p).sum();
    (n0 * n0 + p * p + fine) * std::mem::size_of::<Complex64>() + coarse.scratch_bytes()
}

impl VortexMask {
    /// The vortex of `charge` (2, 4 or 6) on the entrance `grid` (a centred pupil grid).
    pub fn new(grid: Grid, charge: u32, sampling: VortexSampling) -> Result<Self> {
        if !matches!(charge, 2 | 4 | 6) {
            return Err(ParamError::new(
                "vortex charge",
                charge as usize,
                "2, 4 or 6 (an even charge: only those reject an on-axis star)",
            )
            .into());
        }
        Self::multi_scale(grid, AzimuthalMask::Vortex(charge), charge, sampling)
    }

    /// The multi-scale method for any azimuthal `mask` (module docs); `charge` is what
    /// [`VortexMask::charge`] reports.
    pub(crate) fn multi_scale(
        grid: Grid,
        mask: AzimuthalMask,
        charge: u32,
        sampling: VortexSampling,
    ) -> Result<Self> {
        let (coarse, fine_grids) = levels(&grid, &sampling)?;
        let cg = *coarse.output_grid_ref();
        let n0 = cg.n();
        let b = |k: usize| sampling.window_radius / (sampling.scaling as f64).powi(k as i32);
        // Row and column 0 (the Nyquist frequency -n0/2, its own alias) are left out: they
        // have no partner at +n0/2, so keeping them would break the quarter-turn symmetry.
        let coarse_mask = Array2::from_shape_fn((n0, n0), |(r, c)| {
            if r == 0 || c == 0 {
                return Complex64::default();
            }
            let (u, v) = (cg.coord(c), cg.coord(r));
            mask.value(u, v) * (1.0 - window(u.hypot(v), b(0)))
        });
        let mut fine = Vec::with_capacity(sampling.levels - 1);
        for (k, fg) in (1..sampling.levels).zip(fine_grids) {
            let (half, m) = (b(k - 1), fg.n());
            let last = k + 1 == sampling.levels;
            let level_mask = Array2::from_shape_fn((m, m), |(r, c)| {
                let (u, v) = (fg.coord(c), fg.coord(r));
                let rho = u.hypot(v);
                let outer = window(rho, half);
                let inner = if last { 0.0 } else { window(rho, b(k)) };
                mask.value(u, v) * (outer - inner)
            });
            fine.push(FineLevel {
                mft: MftPropagator::new(&grid, &fg)?,
                mask: level_mask,
            });
        }
        Ok(Self {
            grid,
            charge,
            sampling,
            coarse,
            coarse_mask,
            fine,
        })
    }

    /// The entrance (and Lyot) grid.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// The topological charge.
    pub fn charge(&self) -> u32 {
        self.charge
    }

    /// The sampling.
    pub fn sampling(&self) -> &VortexSampling {
        &self.sampling
    }

    /// The side of each level's focal grid (level 0 first).
    pub fn level_sides(&self) -> Vec<usize> {
        std::iter::once(self.coarse_mask.nrows())
            .chain(self.fine.iter().map(|l| l.mask.nrows()))
            .collect()
    }

    /// Bytes of [`VortexMask::make_mask_scratch`].
    pub fn scratch_bytes(&self) -> usize {
        let (p, n0) = (self.grid.n(), self.coarse_mask.nrows());
        let fine: usize = self
            .fine
            .iter()
            .map(|l| l.mask.len() + 2 * l.mask.nrows() * p)
            .sum();
        (n0 * n0 + p * p + fine) * std::mem::size_of::<Complex64>() + self.coarse.scratch_bytes()
    }

    /// What [`VortexMask::scratch_bytes`] reports for a mask on `grid` with `sampling`, from the
    /// geometry alone: the coarse FFT is planned, no mask or MFT matrix is built. For memory
    /// estimates made before anything is allocated; the same errors as [`VortexMask::new`]'s
    /// for the grid and the sampling.
    pub fn scratch_bytes_for(grid: &Grid, sampling: &VortexSampling) -> Result<usize> {
        let (coarse, fine) = levels(grid, sampling)?;
        Ok(levels_scratch_bytes(grid.n(), &coarse, &fine))
    }

    /// Buffers for the calls, labelled `wavelength` (re-labelled by each call).
    pub fn make_mask_scratch(&self, wavelength: f64) -> Result<VortexMaskScratch> {
        Ok(VortexMaskScratch {
            coarse_focal: self.coarse.output_wavefront(wavelength)?,
            coarse_fft: self.coarse.make_scratch(),
            back: Wavefront::zeros(self.grid, wavelength)?,
            fine_focal: self
                .fine
                .iter()
                .map(|l| Wavefront::zeros(*l.mft.output_grid(), wavelength))
                .collect::<optics_core::Result<_>>()?,
            fine_mft: self.fine.iter().map(|l| l.mft.make_scratch()).collect(),
        })
    }

    /// `out = sum_k G_k^H[ M_k G_k[input] ]` with `M_k` the masks (`conj` for the adjoint).
    /// `out` must be on the grid. No allocation.
    pub fn apply_into(
        &self,
        input: &Wavefront,
        out: &mut Wavefront,
        adjoint: bool,
        s: &mut VortexMaskScratch,
    ) -> Result<()> {
        self.grid.check_same(input.grid(), "vortex input")?;
        let wl = input.wavelength();
        optics_core::error::check_positive("wavelength", wl)?;
        out.retarget(self.grid, wl);
        let cg = *self.coarse.output_grid_ref();
        s.coarse_focal.retarget(cg, wl);
        s.back.retarget(self.grid, wl);
        self.coarse
            .forward_with_scratch(input, &mut s.coarse_focal, &mut s.coarse_fft)?;
        multiply(s.coarse_focal.field_mut(), &self.coarse_mask, adjoint);
        self.coarse
            .backward_with_scratch(&s.coarse_focal, out, &mut s.coarse_fft)?;
        for ((level, focal), ms) in self.fine.iter().zip(&mut s.fine_focal).zip(&mut s.fine_mft) {
            let fg = *level.mft.output_grid();
            focal.retarget(fg, wl);
            level.mft.forward_with_scratch(input, focal, ms)?;
            multiply(focal.field_mut(), &level.mask, adjoint);
            level.mft.backward_with_scratch(focal, &mut s.back, ms)?;
            Zip::from(out.field_mut())
                .and(s.back.field())
                .for_each(|o, &b| *o += b);
        }
        Ok(())
    }
}

/// `field <- mask field` (or `conj(mask) field`).
fn multiply(field: ndarray::ArrayViewMut2<'_, Complex64>, mask: &Array2<Complex64>, conj: bool) {
    if conj {
        Zip::from(field).and(mask).for_each(|f, &m| *f *= m.conj());
    } else {
        Zip::from(field).and(mask).for_each(|f, &m| *f *= m);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The levels' weights sum to 1 at every radius (the partition of unity the method rests
    /// on), and the step is monotone between its ends.
    #[test]
    fn the_windows_partition_unity() {
        let s = VortexSampling::default();
        let b = |k: usize| s.window_radius / (s.scaling as f64).powi(k as i32);
        for i in 0..4000 {
            let r = 10.0 * (i as f64 / 4000.0).powi(3);
            let mut sum = 1.0 - window(r, b(0));
            for k in 1..s.levels {
                let inner = if k + 1 == s.levels {
                    0.0
                } else {
                    window(r, b(k))
                };
                sum += window(r, b(k - 1)) - inner;
            }
            assert!((sum - 1.0).abs() < 1e-15, "r = {r}: {sum}");
        }
        assert!(
            (1..100).all(|i| smooth_step(i as f64 / 100.0) <= smooth_step((i - 1) as f64 / 100.0))
        );
    }
}
