//! A complex field on a [`Grid`] at one wavelength.

use crate::error::{check_positive, Error, Result};
use crate::grid::Grid;
use ndarray::Array2;
use num_complex::Complex64;

/// A monochromatic complex field sampled on a [`Grid`]. Array index `[row, col]` is `[y, x]`.
#[derive(Debug, Clone)]
pub struct Wavefront {
    /// The complex field, `grid.n() x grid.n()`, indexed `[row (y), col (x)]`.
    pub field: Array2<Complex64>,
    grid: Grid,
    wavelength: f64,
}

impl Wavefront {
    /// A field of ones (a flat, unit-amplitude wave) on `grid`; `wavelength` in metres.
    pub fn flat(grid: Grid, wavelength: f64) -> Result<Self> {
        check_positive("wavelength", wavelength)?;
        Ok(Self {
            field: Array2::from_elem((grid.n(), grid.n()), Complex64::new(1.0, 0.0)),
            grid,
            wavelength,
        })
    }

    /// A field of zeros on `grid`.
    pub fn zeros(grid: Grid, wavelength: f64) -> Result<Self> {
        check_positive("wavelength", wavelength)?;
        Ok(Self {
            field: Array2::zeros((grid.n(), grid.n())),
            grid,
            wavelength,
        })
    }

    /// Wraps an existing field; its shape must match the grid.
    pub fn from_field(field: Array2<Complex64>, grid: Grid, wavelength: f64) -> Result<Self> {
        check_positive("wavelength", wavelength)?;
        if field.dim() != (grid.n(), grid.n()) {
            return Err(Error::GridMismatch {
                context: "Wavefront::from_field",
                expected: format!("{0}x{0}", grid.n()),
                found: format!("{}x{}", field.nrows(), field.ncols()),
            });
        }
        Ok(Self {
            field,
            grid,
            wavelength,
        })
    }

    /// The grid the field is sampled on.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Wavelength in metres.
    pub fn wavelength(&self) -> f64 {
        self.wavelength
    }

    /// `|E|^2` per pixel.
    pub fn intensity(&self) -> Array2<f64> {
        self.field.mapv(|c| c.norm_sqr())
    }

    /// Total power `sum |E|^2` (Parseval's invariant of a unitary propagator).
    pub fn power(&self) -> f64 {
        self.field.iter().map(|c| c.norm_sqr()).sum()
    }

    /// Errors with [`Error::NonFinite`] naming `stage` if any sample is NaN or infinite.
    pub fn check_finite(&self, stage: &'static str) -> Result<()> {
        crate::health::ensure_finite(stage, &self.field)
    }
}
