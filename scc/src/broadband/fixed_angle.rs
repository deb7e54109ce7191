//! The image of one wavelength's stopped Lyot windows on the detector grid fixed in angle
//! ([`super`] module docs): `A(v, u) = (s / N) sum_{y, x} E(y, x) exp(-2 pi i s (v y + u x))`,
//! the separable matrix Fourier transform `W_y E W_x^T` of the pupil window plus that of the
//! hole window, with `x, y` in D from the pupil centre and `u, v` the detector's coordinates
//! in `lambda_ref/D`.

use crate::model::SccModel;
use ndarray::linalg::general_mat_mul;
use ndarray::{s, Array2, ArrayView2, ArrayViewMut2, Zip};
use num_complex::Complex64;
use optics_core::Grid;
use std::f64::consts::PI;

/// The transform matrices of one wavelength (module docs).
pub(crate) struct FixedAngle {
    /// `N x P`: `(s / N) exp(-2 pi i s v_k y_r)`, pupil rows.
    pub(crate) py: Array2<Complex64>,
    /// `P x N`: `exp(-2 pi i s u_k x_c)`, pupil columns.
    pub(crate) px_t: Array2<Complex64>,
    /// `N x hs`: hole rows.
    pub(crate) hy: Array2<Complex64>,
    /// `hs x N`: hole columns.
    pub(crate) hx_t: Array2<Complex64>,
}

/// Buffers of [`FixedAngle::intensity`].
pub(crate) struct FixedAngleScratch {
    rows_p: Array2<Complex64>,
    rows_h: Array2<Complex64>,
    field: Array2<Complex64>,
}

impl FixedAngle {
    /// The matrices of `model` at `s = lambda_ref / lambda` onto `detector` (`lambda_ref/D`).
    pub(crate) fn new(model: &SccModel, s: f64, detector: &Grid) -> Self {
        let grid = model.window_grid();
        let (p, n, hs) = (grid.n(), model.image_size(), model.hole_side());
        let (r0, c0) = model.hole_origin();
        let dx = grid.pixel_scale();
        let origin = grid.origin();
        let norm = s / n as f64;
        let e = |u: f64, x: f64, scale: f64| Complex64::from_polar(scale, -2.0 * PI * s * u * x);
        let pupil_x = |i: usize| (i as f64 - origin) * dx;
        let hole_y = |i: usize| ((r0 + i as isize) as f64 - origin) * dx;
        let hole_x = |i: usize| ((c0 + i as isize) as f64 - origin) * dx;
        Self {
            py: Array2::from_shape_fn((n, p), |(k, r)| e(detector.coord(k), pupil_x(r), norm)),
            px_t: Array2::from_shape_fn((p, n), |(c, k)| e(detector.coord(k), pupil_x(c), 1.0)),
            hy: Array2::from_shape_fn((n, hs), |(k, r)| e(detector.coord(k), hole_y(r), norm)),
            hx_t: Array2::from_shape_fn((hs, n), |(c, k)| e(detector.coord(k), hole_x(c), 1.0)),
        }
    }

    /// Buffers for [`FixedAngle::intensity`].
    pub(crate) fn make_scratch(&self) -> FixedAngleScratch {
        let (n, p, hs) = (self.py.nrows(), self.py.ncols(), self.hy.ncols());
        FixedAngleScratch {
            rows_p: Array2::zeros((n, p)),
            rows_h: Array2::zeros((n, hs)),
            field: Array2::zeros((n, n)),
        }
    }

    /// `|A|^2` of the pupil window and, when given, the hole window, into `out` (`N x N`).
    pub(crate) fn intensity(
        &self,
        pupil: &Array2<Complex64>,
        hole: Option<&Array2<Complex64>>,
        s: &mut FixedAngleScratch,
        out: &mut Array2<f64>,
    ) {
        let (one, zero) = (Complex64::new(1.0, 0.0), Complex64::default());
        general_mat_mul(one, &self.py, pupil, zero, &mut s.rows_p);
        general_mat_mul(one, &s.rows_p, &self.px_t, zero, &mut s.field);
        if let Some(h) = hole {
            general_mat_mul(one, &self.hy, h, zero, &mut s.rows_h);
            general_mat_mul(one, &s.rows_h, &self.hx_t, one, &mut s.field);
        }
        Zip::from(out)
            .and(&s.field)
            .for_each(|o, a| *o = a.norm_sqr());
    }

    /// The field of a window at the detector rows `rows` and columns `cols` (sub-blocks of the
    /// matrices, e.g. a dark hole's): `W_y[rows] window W_x^T[cols]` into `out`, through `tmp`
    /// (`rows x window side`). `hole` picks the hole window's matrices.
    pub(crate) fn field_block(
        &self,
        window: ArrayView2<'_, Complex64>,
        hole: bool,
        rows: (usize, usize),
        cols: (usize, usize),
        tmp: &mut Array2<Complex64>,
        out: ArrayViewMut2<'_, Complex64>,
    ) {
        let (one, zero) = (Complex64::new(1.0, 0.0), Complex64::default());
        let (wy, wx) = if hole {
            (&self.hy, &self.hx_t)
        } else {
            (&self.py, &self.px_t)
        };
        let wy = wy.slice(s![rows.0..rows.1, ..]);
        let wx = wx.slice(s![.., cols.0..cols.1]);
        general_mat_mul(one, &wy, &window, zero, tmp);
        let mut out = out;
        general_mat_mul(one, tmp, &wx, zero, &mut out);
    }
}
