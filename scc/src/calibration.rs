//! The SCC interaction matrix, its regularised least-squares inverse and the correction
//! (paper section 3; Mazoyer et al. 2014).
//!
//! **Interaction matrix.** Column `m` is the measurement `[Re I-, Im I-]` over the dark hole
//! of DM mode `m` at the reference amplitude `a` (21 nm in the paper). The SCC's `I-` is
//! linear in the pupil-plane field, so the column is computed *exactly* from the linear
//! response ([`LinearResponse`]): with `E0` the calibration entrance field and
//! `dE = i a phi_m E0` (the first-order change of `E0 exp(i a phi_m)`),
//!
//! `column_m = S[ (I(E0 + dE) - I(E0 - dE)) / 2 ]`, `S` the extraction operator,
//!
//! and, since only the pupil-hole pairs of Lyot-plane pixels reach the side-lobe mask, the
//! transfer function there is
//!
//! `T(j) = e^{-2 pi i h (jx + jy) / N} [ Q(j) + conj Q(-j) ]`,
//! `Q(j) = sum_{n in hole} dE_pupil[n - j] conj E0_hole[n] + E0_pupil[n - j] conj dE_hole[n]`,
//!
//! a small linear cross-correlation (`P + hs - 1` pixels a side) computed with FFTs of a
//! smooth size near 270 for the paper's size, instead of two 1012^2 FFTs per mode. The
//! circular wrap of the `N`-point transform is kept exactly (both lobes are folded in), so a
//! wrapping side lobe is calibrated as the extraction will see it. A property test checks this
//! path against the straightforward one (two full SCC images per mode, full FFT extraction);
//! [`interaction_matrix_by_differences`] is that straightforward path, with the nonlinear
//! `E0 exp(+-i a phi)`.
//!
//! **Least squares.** With `R` the interaction matrix (`2 n_pix x n_modes`, the `control`
//! crate's [`InteractionMatrix`], one response per mode) and `y` a target measurement, the
//! coefficients minimising `|R c + y|^2` are `c = -S y`, `S` the `control` crate's
//! [`Reconstructor`] by the normal equations ([`Method::NormalEquations`]): `S = f(R^T R) R^T`,
//! `R^T R = V diag(lambda) V^T` (faer's self-adjoint eigendecomposition) and the stated
//! [`Regularisation`]: truncation `f = 1/lambda` for `lambda >= rcond lambda_max`, else 0
//! (Gerard's `pinv(R R^T, rcond=1e-4)`), or Tikhonov `f = 1 / (lambda + alpha lambda_max)`.
//! `S` is stored, so a correction is one matrix-vector product (deterministic: one dot
//! product per coefficient, whatever the thread count). [`ReconstructorF32`] stores `S` in
//! f32 for that product (half the bytes; sums in f64); tests show the corrected contrast
//! moves by about 3e-7 relative on the small case and 2e-8 at the paper's size.
//!
//! **Correction.** The DM command of the coefficients is synthesised by [`dm::ModeSynthesis`]
//! (the modes' exponentials computed once), the fast path of [`Calibration::phase`]; the
//! loop's step is the `control` crate's leak-free [`Integrator`] (`-gain S y`).

use crate::error::Result;
use crate::extract::{ExtractScratch, Extractor};
use crate::fourier::{smooth_size, Fft2, Fft2Scratch};
use crate::model::{LyotScratch, SccModel};
use control::{Integrator, InteractionMatrix, Reconstructor, ReconstructorF32};
#[cfg(doc)]
use control::{Method, Regularisation};
use dm::{FourierModeSet, Quadrature};
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::ParamError;
use rayon::prelude::*;
use std::f64::consts::PI;

/// The exact linear-response calibration (module docs).
pub struct LinearResponse<'a> {
    model: &'a SccModel,
    extractor: &'a Extractor,
    e0: Array2<Complex64>,
    fft: Fft2,
    x0: Vec<Complex64>,
    y0: Vec<Complex64>,
    /// Per mask pixel: flat index of `Q(j)` and of `Q(-j)` in the correlation, and the factor.
    gather: Vec<(Option<usize>, Option<usize>, Complex64)>,
    /// Drop the reference's change (`E0_pupil conj dE_hole`), [`Self::with_frozen_reference`].
    frozen_reference: bool,
}

/// Per-thread buffers of [`LinearResponse`].
pub struct ResponseScratch {
    lyot: LyotScratch,
    x: Vec<Complex64>,
    y: Vec<Complex64>,
    fft: Fft2Scratch,
    spectrum: Vec<Complex64>,
    dh: Vec<Complex64>,
    extract: ExtractScratch,
}

impl<'a> LinearResponse<'a> {
    /// The linear response of `model` around the calibration entrance field `e0` (entrance
    /// grid, pupil amplitude included: e.g. `P exp(i phi_plate)`), measured by `extractor`.
    pub fn new(
        model: &'a SccModel,
        extractor: &'a Extractor,
        e0: Array2<Complex64>,
    ) -> Result<Self> {
        let p = model.window_grid().n();
        let hs = model.hole_side();
        let f = smooth_size(p + hs - 1)?;
        let fft = Fft2::new(f)?;
        let mut ls = model.make_scratch();
        model.lyot_windows(&e0, true, &mut ls)?;
        let mut fs = fft.make_scratch();
        let mut x0 = vec![Complex64::default(); f * f];
        let mut y0 = vec![Complex64::default(); f * f];
        place(&ls.pupil, &mut x0, f);
        place(&ls.hole, &mut y0, f);
        fft.forward(&mut x0, p, &mut fs);
        fft.forward(&mut y0, hs, &mut fs);
        let n = model.image_size() as isize;
        let (dr, dc) = model.hole_origin();
        let h = (n / 2) as f64;
        let (pi, hsi, fi) = (p as isize, hs as isize, f as isize);
        // Q(j): t = j - delta (mod N) in [-(P-1), hs-1]; the value sits at (-t) mod F.
        let locate = |jy: isize, jx: isize| -> Option<usize> {
            let rep = |j: isize, d: isize| -> Option<isize> {
                let t = (j - d).rem_euclid(n);
                [t, t - n].into_iter().find(|t| *t > -pi && *t < hsi)
            };
            let (ty, tx) = (rep(jy, dr)?, rep(jx, dc)?);
            Some(((-ty).rem_euclid(fi) * fi + (-tx).rem_euclid(fi)) as usize)
        };
        let gather = extractor
            .mask()
            .iter()
            .map(|&(jy, jx, _)| {
                let (jy, jx) = (jy as isize, jx as isize);
                let factor = Complex64::from_polar(
                    1.0 / (f * f) as f64,
                    -2.0 * PI * h * (jx + jy) as f64 / n as f64,
                );
                (locate(jy, jx), locate(-jy, -jx), factor)
            })
            .collect();
        Ok(Self {
            model,
            extractor,
            e0,
            fft,
            x0,
            y0,
            gather,
            frozen_reference: false,
        })
    }

    /// This response without the reference's change: `Q(j) = sum dE_pupil[n - j]
    /// conj E0_hole[n]` only, the `I-` response of a DM mode with the reference field held at
    /// `E0`'s. The interaction matrix of a controller that does not steer the reference: with
    /// the full response the least squares can cancel `I- = A_S conj(A_R)` by dimming `A_R`
    /// (README, error budget: why the recalibrated iterations diverge).
    pub fn with_frozen_reference(mut self) -> Self {
        self.frozen_reference = true;
        self
    }

    /// Buffers for [`LinearResponse::response`].
    pub fn make_scratch(&self) -> ResponseScratch {
        let f = self.fft.n();
        ResponseScratch {
            lyot: self.model.make_scratch(),
            x: vec![Complex64::default(); f * f],
            y: vec![Complex64::default(); f * f],
            fft: self.fft.make_scratch(),
            spectrum: vec![Complex64::default(); self.gather.len()],
            dh: vec![Complex64::default(); self.extractor.pixels().len()],
            extract: self.extractor.make_scratch(),
        }
    }

    /// The linear `I-` response (dark-hole pixels) to an entrance perturbation `de`, into
    /// `s.dh` (returned). Sequential, no allocation.
    pub fn response<'s>(
        &self,
        de: &Array2<Complex64>,
        s: &'s mut ResponseScratch,
    ) -> Result<&'s [Complex64]> {
        let p = self.model.window_grid().n();
        let hs = self.model.hole_side();
        let f = self.fft.n();
        self.model.lyot_windows(de, true, &mut s.lyot)?;
        s.x.fill(Complex64::default());
        s.y.fill(Complex64::default());
        place(&s.lyot.pupil, &mut s.x, f);
        place(&s.lyot.hole, &mut s.y, f);
        self.fft.forward(&mut s.x, p, &mut s.fft);
        if self.frozen_reference {
            for (x, y0) in s.x.iter_mut().zip(&self.y0) {
                *x *= y0.conj();
            }
        } else {
            self.fft.forward(&mut s.y, hs, &mut s.fft);
            for (((x, y), x0), y0) in s.x.iter_mut().zip(&s.y).zip(&self.x0).zip(&self.y0) {
                *x = *x * y0.conj() + x0 * y.conj();
            }
        }
        self.fft.inverse(&mut s.x, f, &mut s.fft);
        for (o, (i1, i2, factor)) in s.spectrum.iter_mut().zip(&self.gather) {
            let q1 = i1.map_or(Complex64::default(), |i| s.x[i]);
            let q2 = i2.map_or(Complex64::default(), |i| s.x[i].conj());
            *o = (q1 + q2) * factor;
        }
        self.extractor
            .dh_from_spectrum(&s.spectrum, &mut s.dh, &mut s.extract)?;
        Ok(&s.dh)
    }

    /// The calibration entrance field.
    pub fn e0(&self) -> &Array2<Complex64> {
        &self.e0
    }

    /// The interaction matrix of `modes` at amplitude `amplitude_rad` (radians of wavefront
    /// phase), in parallel over modes; `progress` is called once per mode.
    pub fn interaction_matrix(
        &self,
        modes: &FourierModeSet,
        amplitude_rad: f64,
        progress: &(dyn Fn() + Sync),
    ) -> Result<InteractionMatrix> {
        let grid = *self.model.grid();
        let phase_of = |m: usize, phi: &mut Array2<f64>| {
            let mode = &modes.modes()[m];
            let ex = mode.exponentials(&grid, true);
            let ey = mode.exponentials(&grid, false);
            for ((r, c), v) in phi.indexed_iter_mut() {
                let z = ey[r] * ex[c];
                *v = match mode.quadrature {
                    Quadrature::Sin => z.im,
                    Quadrature::Cos => z.re,
                };
            }
        };
        self.interaction_matrix_of_phases(modes.len(), amplitude_rad, &phase_of, progress)
    }

    /// The interaction matrix of `count` DM modes given as phase maps: `phase_of(m, phi)`
    /// writes mode `m`'s unit phase on the entrance grid (e.g. a Fourier mode as an actuator
    /// DM makes it); in parallel over modes, `progress` once per mode.
    pub fn interaction_matrix_of_phases(
        &self,
        count: usize,
        amplitude_rad: f64,
        phase_of: &(dyn Fn(usize, &mut Array2<f64>) + Sync),
        progress: &(dyn Fn() + Sync),
    ) -> Result<InteractionMatrix> {
        let npix = self.extractor.pixels().len();
        let respond = |de: &Array2<Complex64>, s: &mut ResponseScratch, col: &mut [f64]| {
            let v = self.response(de, s)?;
            for (k, z) in v.iter().enumerate() {
                col[k] = z.re;
                col[npix + k] = z.im;
            }
            Ok(())
        };
        interaction_matrix_of_maps(
            &self.e0,
            2 * npix,
            count,
            amplitude_rad,
            &|| self.make_scratch(),
            phase_of,
            &respond,
            progress,
        )
    }
}

/// A linear sensor's response to an entrance perturbation, written into a column through its
/// per-thread buffers `S` ([`interaction_matrix_of_maps`]).
pub type Respond<'a, S> = dyn Fn(&Array2<Complex64>, &mut S, &mut [f64]) -> Result<()> + Sync + 'a;

/// The interaction matrix of any sensor linear in the entrance field: column `m` is
/// `respond(i a phi_m E0)` (`rows` values) with `phi_m` from `phase_of(m, phi)` on the
/// entrance grid, `E0 = e0` and `a = amplitude_rad` (the first-order change of
/// `E0 exp(i a phi_m)`, exact for a linear sensor: the SCC's `I-` through [`LinearResponse`],
/// the true field through [`crate::perfect::TrueField`]). In parallel over modes, each thread
/// with its own `make_scratch()`; `progress` is called once per mode.
#[allow(clippy::too_many_arguments)]
pub fn interaction_matrix_of_maps<S: Send>(
    e0: &Array2<Complex64>,
    rows: usize,
    count: usize,
    amplitude_rad: f64,
    make_scratch: &(dyn Fn() -> S + Sync),
    phase_of: &(dyn Fn(usize, &mut Array2<f64>) + Sync),
    respond: &Respond<'_, S>,
    progress: &(dyn Fn() + Sync),
) -> Result<InteractionMatrix> {
    check_amplitude(amplitude_rad)?;
    let mut im = InteractionMatrix::zeros(rows, count)?;
    let dim = e0.dim();
    let i_amp = Complex64::new(0.0, amplitude_rad);
    let results: Vec<Result<()>> = im
        .responses_mut()
        .par_chunks_mut(rows)
        .enumerate()
        .map_init(
            || (make_scratch(), Array2::zeros(dim), Array2::zeros(dim)),
            |(s, phi, de), (m, col)| {
                phase_of(m, phi);
                ndarray::Zip::from(&mut *de)
                    .and(e0)
                    .and(&*phi)
                    .for_each(|d, e, p| *d = e * i_amp * *p);
                let out = respond(de, s, col);
                progress();
                out
            },
        )
        .collect();
    for r in results {
        r?;
    }
    Ok(im)
}

pub(crate) fn check_amplitude(a: f64) -> Result<()> {
    if !(a.is_finite() && a > 0.0 && a < 1.0) {
        return Err(
            ParamError::new("reference amplitude", a, "(0, 1) radian of wavefront phase").into(),
        );
    }
    Ok(())
}

fn place(src: &Array2<Complex64>, dst: &mut [Complex64], f: usize) {
    for ((r, c), v) in src.indexed_iter() {
        dst[r * f + c] = *v;
    }
}

/// The straightforward interaction matrix: for each mode, the SCC images of
/// `E0 exp(+i a phi)` and `E0 exp(-i a phi)` through the full model, each extracted, and half
/// their difference. Two full images per mode: the reference the fast path is tested against.
pub fn interaction_matrix_by_differences(
    model: &SccModel,
    extractor: &Extractor,
    e0: &Array2<Complex64>,
    modes: &FourierModeSet,
    amplitude_rad: f64,
) -> Result<InteractionMatrix> {
    check_amplitude(amplitude_rad)?;
    let npix = extractor.pixels().len();
    let mut data = Vec::with_capacity(2 * npix * modes.len());
    for mode in modes.modes() {
        let phi = mode.phase_map(model.grid());
        let mut col = vec![Complex64::default(); npix];
        for sign in [1.0, -1.0] {
            let e = ndarray::Zip::from(e0)
                .and(&phi)
                .map_collect(|e, p| e * Complex64::from_polar(1.0, sign * amplitude_rad * p));
            let img = model.image(&e, true)?;
            let v = extractor.extract_dh(&img)?;
            for (c, z) in col.iter_mut().zip(&v) {
                *c += 0.5 * sign * z;
            }
        }
        data.extend(col.iter().map(|z| z.re));
        data.extend(col.iter().map(|z| z.im));
    }
    Ok(InteractionMatrix::from_responses(
        2 * npix,
        modes.len(),
        data,
    )?)
}

/// Per-measurement weights `1 / max(|A_ref|, floor max |A_ref|)` from the reference field at
/// the dark-hole pixels (measurement order, repeated for the real and imaginary parts).
pub fn reference_weights(reference: &[Complex64], floor: f64) -> Vec<f64> {
    let max = reference.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let w: Vec<f64> = reference
        .iter()
        .map(|z| max / z.norm().max(floor * max).max(f64::MIN_POSITIVE))
        .collect();
    w.iter().chain(w.iter()).copied().collect()
}

/// The stored calibration: the modes, their reference amplitude and the least-squares
/// solution, i.e. everything a correction needs.
#[derive(Debug, Clone)]
pub struct Calibration {
    /// The DM modes of the interaction matrix.
    pub modes: FourierModeSet,
    /// Reference amplitude of the modes, radians of wavefront phase.
    pub amplitude_rad: f64,
    /// The least-squares solution.
    pub solution: Reconstructor,
}

impl Calibration {
    /// The mode coefficients (in units of the reference amplitude) that cancel the measured
    /// `y = [Re I-, Im I-]`: `-gain S y`, the step of a leak-free [`Integrator`].
    pub fn coefficients(&self, y: &[f64], gain: f64) -> Result<Vec<f64>> {
        let mut out = vec![0.0; self.solution.modes()];
        self.coefficients_into(y, gain, None, &mut out)?;
        Ok(out)
    }

    /// [`Calibration::coefficients`] into `out` (one per mode), without allocating; with
    /// `single`, the product reads that f32 copy of the solution instead.
    pub fn coefficients_into(
        &self,
        y: &[f64],
        gain: f64,
        single: Option<&ReconstructorF32>,
        out: &mut [f64],
    ) -> Result<()> {
        if !(gain.is_finite() && gain > 0.0 && gain <= 2.0) {
            return Err(ParamError::new("gain", gain, "(0, 2]").into());
        }
        let integrator = Integrator::new(gain, 0.0)?;
        match single {
            Some(s) => s.apply_into(y, out)?,
            None => self.solution.apply_into(y, out)?,
        }
        integrator.increment_in_place(out);
        Ok(())
    }

    /// The DM phase (radians of wavefront) of `coefficients` on `grid`.
    pub fn phase(&self, grid: &optics_core::Grid, coefficients: &[f64]) -> Result<Array2<f64>> {
        Ok(self.modes.phase(grid, coefficients, self.amplitude_rad)?)
    }
}
