//! The perfect estimator of the error budget (paper section 3): the true science focal field
//! at the dark-hole pixels in place of the SCC's `I-`, so that a correction with it shows the
//! floor set by the controller and the DM basis alone (no side-lobe wrap, no reference-field
//! nulls, no estimation error).
//!
//! The science field (reference hole closed) is the model's image transform of the stopped
//! pupil window ([`SccModel::focal_field`]),
//!
//! `A(ky, kx) = (1/N) sum_{r, c} X[r, c] s_{o+r} s_{o+c} e^{-2 pi i (ky (o+r) + kx (o+c)) / N}`,
//!
//! `o` the window's offset in the `N x N` array and `s_n = e^{2 pi i (N/2) n / N}` the centring
//! phase. [`TrueField`] evaluates it only at the dark-hole pixels as a separable DFT,
//! `W_y X W_x^T` over the pixels' distinct rows and columns (`O(n_rows P^2)` instead of an
//! `N^2 log N` FFT). Its measurement is laid out as the SCC's (real parts, then imaginary
//! parts, one per pixel), and its interaction matrix is the field's exact linear response to
//! each mode, `A(i a phi_m E0)` ([`crate::calibration::interaction_matrix_of_maps`]).

use crate::calibration::interaction_matrix_of_maps;
use crate::error::{Error, Result};
use crate::model::{LyotScratch, SccModel};
use control::InteractionMatrix;
use ndarray::linalg::general_mat_mul;
use ndarray::Array2;
use num_complex::Complex64;
use std::f64::consts::PI;

/// The true science field at a set of image pixels (module docs).
#[derive(Debug, Clone)]
pub struct TrueField {
    pixels: Vec<(usize, usize)>,
    /// Per pixel: its row in `wy` and its column in `wx_t`.
    index: Vec<(usize, usize)>,
    /// `n_rows x P`: `(1/N) s_{o+r} e^{-2 pi i ky (o+r) / N}`.
    wy: Array2<Complex64>,
    /// `P x n_cols`: `s_{o+c} e^{-2 pi i kx (o+c) / N}`.
    wx_t: Array2<Complex64>,
}

/// Buffers of [`TrueField::measure`].
pub struct TrueFieldScratch {
    lyot: LyotScratch,
    rows: Array2<Complex64>,
    field: Array2<Complex64>,
}

impl TrueField {
    /// The field of `model` at `pixels` (`(row, col)` of its `N x N` image, e.g. an
    /// [`crate::Extractor`]'s dark-hole pixels).
    pub fn new(model: &SccModel, pixels: &[(usize, usize)]) -> Result<Self> {
        let (n, p, o) = (model.n, model.window.n(), model.offset);
        if pixels.is_empty() || pixels.iter().any(|&(r, c)| r >= n || c >= n) {
            return Err(Error::Geometry {
                context: "perfect estimator",
                reason: format!("needs at least one pixel, each inside the {n}x{n} image"),
            });
        }
        let distinct = |take: fn(&(usize, usize)) -> usize| {
            let mut v: Vec<usize> = pixels.iter().map(take).collect();
            v.sort_unstable();
            v.dedup();
            v
        };
        let (rows, cols) = (distinct(|p| p.0), distinct(|p| p.1));
        let term = |k: usize, m: usize| {
            let phase = -2.0 * PI * ((k * (o + m)) % n) as f64 / n as f64;
            model.shift[o + m] * Complex64::from_polar(1.0, phase)
        };
        let inv = 1.0 / n as f64;
        let wy = Array2::from_shape_fn((rows.len(), p), |(i, m)| term(rows[i], m) * inv);
        let wx_t = Array2::from_shape_fn((p, cols.len()), |(m, j)| term(cols[j], m));
        let find = |v: &[usize], x: usize| v.binary_search(&x).unwrap_or_default();
        let index = pixels
            .iter()
            .map(|&(r, c)| (find(&rows, r), find(&cols, c)))
            .collect();
        Ok(Self {
            pixels: pixels.to_vec(),
            index,
            wy,
            wx_t,
        })
    }

    /// The pixels, in measurement order.
    pub fn pixels(&self) -> &[(usize, usize)] {
        &self.pixels
    }

    /// Buffers for [`TrueField::measure`] with `model`.
    pub fn make_scratch(&self, model: &SccModel) -> TrueFieldScratch {
        let p = model.window.n();
        TrueFieldScratch {
            lyot: model.make_scratch(),
            rows: Array2::zeros((self.wy.nrows(), p)),
            field: Array2::zeros((self.wy.nrows(), self.wx_t.ncols())),
        }
    }

    /// The science field (hole closed, unnormalised as the model's focal field) of `entrance`
    /// at the pixels into `out`: real parts then imaginary parts (`2 n_pixels` values).
    pub fn measure(
        &self,
        model: &SccModel,
        entrance: &Array2<Complex64>,
        s: &mut TrueFieldScratch,
        out: &mut [f64],
    ) -> Result<()> {
        let npix = self.pixels.len();
        if out.len() != 2 * npix {
            return Err(Error::Geometry {
                context: "perfect estimator",
                reason: format!(
                    "the measurement holds {} values, not {}",
                    2 * npix,
                    out.len()
                ),
            });
        }
        model.lyot_windows(entrance, true, &mut s.lyot)?;
        let (one, zero) = (Complex64::new(1.0, 0.0), Complex64::default());
        general_mat_mul(one, &self.wy, &s.lyot.pupil, zero, &mut s.rows);
        general_mat_mul(one, &s.rows, &self.wx_t, zero, &mut s.field);
        let (re, im) = out.split_at_mut(npix);
        for ((&(i, j), re), im) in self.index.iter().zip(re).zip(im) {
            let z = s.field[[i, j]];
            *re = z.re;
            *im = z.im;
        }
        Ok(())
    }

    /// The interaction matrix of `count` DM modes around the entrance field `e0`: column `m`
    /// is the field's linear response to the phase `amplitude_rad phi_m`, `phase_of(m, phi)`
    /// writing `phi_m` on the entrance grid; in parallel over modes, `progress` once per mode.
    pub fn interaction_matrix(
        &self,
        model: &SccModel,
        e0: &Array2<Complex64>,
        count: usize,
        amplitude_rad: f64,
        phase_of: &(dyn Fn(usize, &mut Array2<f64>) + Sync),
        progress: &(dyn Fn() + Sync),
    ) -> Result<InteractionMatrix> {
        interaction_matrix_of_maps(
            e0,
            2 * self.pixels.len(),
            count,
            amplitude_rad,
            &|| self.make_scratch(model),
            phase_of,
            &|de, s, col| self.measure(model, de, s, col),
            progress,
        )
    }
}
