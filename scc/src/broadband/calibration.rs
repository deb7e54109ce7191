//! The broadband interaction matrix: the response of the broadband `I-` to
//! each DM mode, with every wavelength of the band.
//!
//! When the extraction mask holds each wavelength's whole side lobe and nothing else (what
//! the separation condition of [`super`] allows, and [`super::BroadbandScc::sideband_mask`]
//! cuts), the broadband `I-` is the weighted sum of the per-wavelength cross terms,
//!
//! `I-(u) = sum_k w_k A_k(u) conj R_k(u)`,
//!
//! `A_k` the science field (pupil window) and `R_k` the reference field (hole window) of
//! wavelength `k` on the fixed detector grid ([`super`] module docs). A DM mode of phase
//! `a phi_m` at `lambda_ref` is `a s_k phi_m` at wavelength `k` (an OPD), so the column of
//! mode `m` is the exact linear response
//!
//! `sum_k w_k [ A_k(dE_k) conj R_k(E0_k) + A_k(E0_k) conj R_k(dE_k) ]`, `dE_k = i a s_k phi_m E0_k`,
//!
//! at the dark-hole pixels, each field a separable matrix Fourier transform over the dark
//! hole's bounding block only. What this model leaves out, and the monochromatic exact path
//! ([`crate::LinearResponse`]) keeps, is the cut of the lobe's rim by a mask capped clear of
//! the central peak and the wrap of a lobe past the sampled extent; the `snwfc` broadband
//! run reports both calibrations side by side, and a physics check measures how far this
//! model is from the exact path in one wavelength.
//!
//! The per-wavelength transforms and Lyot kernels are made once (with the
//! [`super::BroadbandScc`]); the modes run in parallel (rayon), each thread with its own
//! buffers, one column per mode, so the bytes do not depend on the thread count.

use super::BroadbandScc;
use crate::error::{Error, Result};
use crate::model::LyotScratch;
use control::InteractionMatrix;
use ndarray::{Array2, Zip};
use num_complex::Complex64;
use rayon::prelude::*;

/// The broadband linear response around per-wavelength calibration fields (module docs).
pub struct BroadbandResponse<'a> {
    scc: &'a BroadbandScc,
    pixels: Vec<(usize, usize)>,
    rows: (usize, usize),
    cols: (usize, usize),
    e0: Vec<Array2<Complex64>>,
    science0: Vec<Array2<Complex64>>,
    reference0: Vec<Array2<Complex64>>,
}

/// Per-thread buffers of [`BroadbandResponse`].
pub struct BroadbandResponseScratch {
    lyot: Vec<LyotScratch>,
    de: Array2<Complex64>,
    phi: Array2<f64>,
    tmp_p: Array2<Complex64>,
    tmp_h: Array2<Complex64>,
    science: Array2<Complex64>,
    reference: Array2<Complex64>,
}

impl<'a> BroadbandResponse<'a> {
    /// The response of `scc` around `e0` (one calibration entrance field per wavelength) at
    /// the dark-hole `pixels` (`(row, col)` of the detector image, measurement order).
    pub fn new(
        scc: &'a BroadbandScc,
        e0: Vec<Array2<Complex64>>,
        pixels: &[(usize, usize)],
    ) -> Result<Self> {
        let n = scc.models()[0].image_size();
        if e0.len() != scc.models().len() || pixels.is_empty() {
            return Err(Error::Geometry {
                context: "broadband calibration",
                reason: "needs one entrance field per wavelength and at least one pixel".into(),
            });
        }
        if pixels.iter().any(|&(r, c)| r >= n || c >= n) {
            return Err(Error::Geometry {
                context: "broadband calibration",
                reason: format!("every pixel must lie on the {n}x{n} image"),
            });
        }
        let span = |f: fn(&(usize, usize)) -> usize| {
            let lo = pixels.iter().map(f).min().unwrap_or(0);
            (lo, pixels.iter().map(f).max().unwrap_or(0) + 1)
        };
        let (rows, cols) = (span(|p| p.0), span(|p| p.1));
        let mut out = Self {
            scc,
            pixels: pixels.to_vec(),
            rows,
            cols,
            e0: Vec::new(),
            science0: Vec::new(),
            reference0: Vec::new(),
        };
        let mut s = out.make_scratch();
        for (k, e) in e0.iter().enumerate() {
            out.fields(k, e, &mut s)?;
            out.science0.push(s.science.clone());
            out.reference0.push(s.reference.clone());
        }
        out.e0 = e0;
        Ok(out)
    }

    /// Buffers for one thread.
    pub fn make_scratch(&self) -> BroadbandResponseScratch {
        let models = self.scc.models();
        let (p, hs) = (models[0].grid().n(), models[0].hole_side());
        let w = models[0].window_grid().n();
        let (nr, nc) = (self.rows.1 - self.rows.0, self.cols.1 - self.cols.0);
        BroadbandResponseScratch {
            lyot: models.iter().map(|m| m.make_scratch()).collect(),
            de: Array2::zeros((p, p)),
            phi: Array2::zeros((p, p)),
            tmp_p: Array2::zeros((nr, w)),
            tmp_h: Array2::zeros((nr, hs)),
            science: Array2::zeros((nr, nc)),
            reference: Array2::zeros((nr, nc)),
        }
    }

    /// The science and reference fields of wavelength `k`'s entrance field `e` on the dark
    /// hole's block, into `s.science` and `s.reference`.
    fn fields(
        &self,
        k: usize,
        e: &Array2<Complex64>,
        s: &mut BroadbandResponseScratch,
    ) -> Result<()> {
        let lyot = &mut s.lyot[k];
        self.scc.models()[k].lyot_windows(e, true, lyot)?;
        let fa = self.scc.resampler(k);
        fa.field_block(
            lyot.pupil.view(),
            false,
            self.rows,
            self.cols,
            &mut s.tmp_p,
            s.science.view_mut(),
        );
        fa.field_block(
            lyot.hole.view(),
            true,
            self.rows,
            self.cols,
            &mut s.tmp_h,
            s.reference.view_mut(),
        );
        Ok(())
    }

    /// The weighted sum over wavelengths of `term(A_k, R_k)` at the pixels, for one entrance
    /// field per wavelength.
    fn weighted_sum<T: Copy + Default + std::ops::AddAssign + std::ops::Mul<f64, Output = T>>(
        &self,
        entrances: &[Array2<Complex64>],
        term: impl Fn(Complex64, Complex64) -> T,
    ) -> Result<Vec<T>> {
        let mut s = self.make_scratch();
        let mut acc = vec![T::default(); self.pixels.len()];
        let weights = self.scc.bandpass().weights();
        for (k, (e, &w)) in entrances.iter().zip(weights).enumerate() {
            self.fields(k, e, &mut s)?;
            for (a, &(r, c)) in acc.iter_mut().zip(&self.pixels) {
                let ij = [r - self.rows.0, c - self.cols.0];
                *a += term(s.science[ij], s.reference[ij]) * w;
            }
        }
        Ok(acc)
    }

    /// The ideal broadband `I-` (`sum_k w_k A_k conj R_k`) of per-wavelength entrance fields
    /// at the pixels, real parts then imaginary parts: what a perfect lobe extraction gives.
    pub fn ideal_measurement(&self, entrances: &[Array2<Complex64>]) -> Result<Vec<f64>> {
        let acc = self.weighted_sum(entrances, |a, r| a * r.conj())?;
        Ok(acc
            .iter()
            .map(|z| z.re)
            .chain(acc.iter().map(|z| z.im))
            .collect())
    }

    /// The incoherent sum of the per-wavelength fringe amplitudes `sum_k w_k |A_k R_k|` of
    /// per-wavelength entrance fields at the pixels: the modulus a broadband `I-` would have
    /// if the fringes of all wavelengths added in phase.
    pub fn fringe_amplitudes(&self, entrances: &[Array2<Complex64>]) -> Result<Vec<f64>> {
        self.weighted_sum(entrances, |a, r| a.norm() * r.norm())
    }

    /// The interaction matrix of `count` DM modes at `amplitude_rad` (radians of wavefront at
    /// `lambda_ref`): `phase_of(m, phi)` writes mode `m`'s unit phase on the entrance grid. In
    /// parallel over modes; `progress` once per mode.
    pub fn interaction_matrix(
        &self,
        count: usize,
        amplitude_rad: f64,
        phase_of: &(dyn Fn(usize, &mut Array2<f64>) + Sync),
        progress: &(dyn Fn() + Sync),
    ) -> Result<InteractionMatrix> {
        crate::calibration::check_amplitude(amplitude_rad)?;
        let npix = self.pixels.len();
        let rows = 2 * npix;
        let mut im = InteractionMatrix::zeros(rows, count)?;
        let weights = self.scc.bandpass().weights();
        let scales = self.scc.scales();
        let results: Vec<Result<()>> = im
            .responses_mut()
            .par_chunks_mut(rows)
            .enumerate()
            .map_init(
                || (self.make_scratch(), vec![Complex64::default(); npix]),
                |(s, acc), (m, col)| {
                    phase_of(m, &mut s.phi);
                    acc.fill(Complex64::default());
                    for k in 0..weights.len() {
                        let i_amp = Complex64::new(0.0, amplitude_rad * scales[k]);
                        let phi = std::mem::take(&mut s.phi);
                        Zip::from(&mut s.de)
                            .and(&self.e0[k])
                            .and(&phi)
                            .for_each(|d, e, p| *d = e * i_amp * *p);
                        s.phi = phi;
                        let de = std::mem::take(&mut s.de);
                        let r = self.fields(k, &de, s);
                        s.de = de;
                        r?;
                        let (a0, r0) = (&self.science0[k], &self.reference0[k]);
                        for (a, &(r, c)) in acc.iter_mut().zip(&self.pixels) {
                            let ij = [r - self.rows.0, c - self.cols.0];
                            *a += weights[k]
                                * (s.science[ij] * r0[ij].conj() + a0[ij] * s.reference[ij].conj());
                        }
                    }
                    for (j, z) in acc.iter().enumerate() {
                        col[j] = z.re;
                        col[npix + j] = z.im;
                    }
                    progress();
                    Ok(())
                },
            )
            .collect();
        for r in results {
            r?;
        }
        Ok(im)
    }
}
