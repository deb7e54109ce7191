//! The focal field at a handful of arbitrary points, exactly (a direct DFT).
//!
//! A nulling scan needs the field near one point, not a whole 2048 x 2048 image: evaluating
//! `K` points costs `K P^2` multiply-adds on a `P x P` pupil instead of an `N^2 log N` FFT.
//! The value at `(u, v)` (lambda/D) is the same sum as [`crate::propagator`]'s convention with
//! the normalisation `dx^2` (the continuous Fraunhofer integral in units of `D^2`, independent
//! of any focal sampling): a clear pupil gives its area `pi / 4` on axis. To compare with an
//! FFT or MFT field of focal pixel `du`, multiply by `du / dx`.

use crate::error::{check_finite, Result};
use crate::grid::Grid;
use crate::wavefront::Wavefront;
use ndarray::Array2;
use num_complex::Complex64;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Precomputed DFT kernels for a fixed pupil grid and fixed focal points.
#[derive(Debug, Clone)]
pub struct FocalPoints {
    grid: Grid,
    points: Vec<(f64, f64)>,
    /// `kx_t[j][k] = dx exp(-2 pi i u_k x_j)` (transposed for one matrix product).
    kx_t: Array2<Complex64>,
    /// `ky[k][i] = dx exp(-2 pi i v_k y_i)`.
    ky: Array2<Complex64>,
}

impl FocalPoints {
    /// Kernels for `points` (`(u, v)` in lambda/D) on the pupil `grid`.
    pub fn new(grid: &Grid, points: &[(f64, f64)]) -> Result<Self> {
        for &(u, v) in points {
            check_finite("focal point u", u)?;
            check_finite("focal point v", v)?;
        }
        let dx = grid.pixel_scale();
        let p = grid.n();
        let coords = grid.coords();
        let kx_t = Array2::from_shape_fn((p, points.len()), |(j, k)| {
            Complex64::from_polar(dx, -2.0 * PI * points[k].0 * coords[j])
        });
        let ky = Array2::from_shape_fn((points.len(), p), |(k, i)| {
            Complex64::from_polar(dx, -2.0 * PI * points[k].1 * coords[i])
        });
        Ok(Self {
            grid: *grid,
            points: points.to_vec(),
            kx_t,
            ky,
        })
    }

    /// The points, in lambda/D.
    pub fn points(&self) -> &[(f64, f64)] {
        &self.points
    }

    /// The focal field at every point for the pupil field `wf`.
    pub fn field(&self, wf: &Wavefront) -> Result<Vec<Complex64>> {
        self.grid.check_same(wf.grid(), "FocalPoints::field")?;
        Ok(self.field_of(wf.field()))
    }

    /// The focal field at every point for a raw pupil array on this grid (rows = y): one
    /// complex matrix product `S = E K_x^T` (`P x K`, BLAS-like `zgemm`), then
    /// `F_k = sum_i K_y[k][i] S[i][k]`.
    pub fn field_of(&self, pupil_field: &Array2<Complex64>) -> Vec<Complex64> {
        let k = self.points.len();
        let mut s = Array2::zeros((pupil_field.nrows(), k));
        ndarray::linalg::general_mat_mul(
            Complex64::new(1.0, 0.0),
            pupil_field,
            &self.kx_t,
            Complex64::new(0.0, 0.0),
            &mut s,
        );
        (0..k)
            .into_par_iter()
            .map(|kk| {
                self.ky
                    .row(kk)
                    .iter()
                    .zip(s.column(kk).iter())
                    .map(|(w, v)| w * v)
                    .sum()
            })
            .collect()
    }

    /// `|F|^2` at every point.
    pub fn intensity(&self, wf: &Wavefront) -> Result<Vec<f64>> {
        Ok(self.field(wf)?.iter().map(|c| c.norm_sqr()).collect())
    }
}

/// Points sampling a disc of `radius` (lambda/D) around `centre` on a square lattice of
/// `step` lambda/D (centres inside the disc), for a planet's-eye mean intensity.
pub fn disc_points(centre: (f64, f64), radius: f64, step: f64) -> Vec<(f64, f64)> {
    let m = (radius / step).ceil() as i64;
    let mut pts = Vec::new();
    for iy in -m..=m {
        for ix in -m..=m {
            let (dx, dy) = (ix as f64 * step, iy as f64 * step);
            if dx * dx + dy * dy <= radius * radius * (1.0 + 1e-12) {
                pts.push((centre.0 + dx, centre.1 + dy));
            }
        }
    }
    pts
}
