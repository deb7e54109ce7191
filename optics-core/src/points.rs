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
    /// `kx[k][j] = dx exp(-2 pi i u_k x_j)`.
    kx: Array2<Complex64>,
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
        let kx = Array2::from_shape_fn((points.len(), p), |(k, j)| {
            Complex64::from_polar(dx, -2.0 * PI * points[k].0 * coords[j])
        });
        let ky = Array2::from_shape_fn((points.len(), p), |(k, i)| {
            Complex64::from_polar(dx, -2.0 * PI * points[k].1 * coords[i])
        });
        Ok(Self {
            grid: *grid,
            points: points.to_vec(),
            kx,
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
        Ok(self.field_of(&wf.field))
    }

    /// The focal field at every point for a raw pupil array on this grid (rows = y).
    pub fn field_of(&self, pupil_field: &Array2<Complex64>) -> Vec<Complex64> {
        (0..self.points.len())
            .into_par_iter()
            .map(|k| {
                let kx = self.kx.row(k);
                let ky = self.ky.row(k);
                pupil_field
                    .outer_iter()
                    .zip(ky.iter())
                    .map(|(row, wy)| {
                        let s: Complex64 = row.iter().zip(kx.iter()).map(|(e, w)| e * w).sum();
                        s * wy
                    })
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
