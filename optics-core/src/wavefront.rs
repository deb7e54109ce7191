//! A complex field on a [`Grid`] at one wavelength.

use crate::error::{check_positive, Error, Result};
use crate::grid::Grid;
use ndarray::{Array2, ArrayViewMut2};
use num_complex::Complex64;

/// A monochromatic complex field sampled on a [`Grid`]. Array index `[row, col]` is `[y, x]`.
///
/// The field is private so that its shape always matches the grid: read it with
/// [`Wavefront::field`], write it with [`Wavefront::field_mut`] (a view of fixed shape), take
/// it with [`Wavefront::into_field`]. It is always in standard (row-major) layout.
#[derive(Debug, Clone)]
pub struct Wavefront {
    field: Array2<Complex64>,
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

    /// Wraps an existing field; its shape must match the grid. A field in another memory
    /// layout is copied into standard layout.
    pub fn from_field(field: Array2<Complex64>, grid: Grid, wavelength: f64) -> Result<Self> {
        check_positive("wavelength", wavelength)?;
        if field.dim() != (grid.n(), grid.n()) {
            return Err(Error::GridMismatch {
                context: "Wavefront::from_field",
                expected: format!("{0}x{0}", grid.n()),
                found: format!("{}x{}", field.nrows(), field.ncols()),
            });
        }
        let field = if field.is_standard_layout() {
            field
        } else {
            field.as_standard_layout().into_owned()
        };
        Ok(Self {
            field,
            grid,
            wavelength,
        })
    }

    /// A zero field on `grid` whose buffer can hold `capacity` samples, so that
    /// [`Wavefront::retarget`] to any grid of up to that many pixels never allocates. The
    /// wavelength is 1 m until the first re-target (buffers of a [`crate::System`]).
    pub(crate) fn with_capacity(grid: Grid, capacity: usize) -> Self {
        let len = grid.n() * grid.n();
        let mut samples = Vec::with_capacity(capacity.max(len));
        samples.resize(len, Complex64::new(0.0, 0.0));
        Self {
            field: Array2::from_shape_vec((grid.n(), grid.n()), samples)
                .expect("length is n * n by construction"),
            grid,
            wavelength: 1.0,
        }
    }

    /// The grid the field is sampled on.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Wavelength in metres.
    pub fn wavelength(&self) -> f64 {
        self.wavelength
    }

    /// The complex field, `grid.n() x grid.n()`, indexed `[row (y), col (x)]`.
    pub fn field(&self) -> &Array2<Complex64> {
        &self.field
    }

    /// A mutable view of the field (its shape cannot change).
    pub fn field_mut(&mut self) -> ArrayViewMut2<'_, Complex64> {
        self.field.view_mut()
    }

    /// The samples in row-major order.
    pub fn as_slice(&self) -> &[Complex64] {
        self.field
            .as_slice()
            .expect("a wavefront is always in standard layout")
    }

    /// The samples in row-major order, mutable.
    pub fn as_mut_slice(&mut self) -> &mut [Complex64] {
        self.field
            .as_slice_mut()
            .expect("a wavefront is always in standard layout")
    }

    /// Takes the field out.
    pub fn into_field(self) -> Array2<Complex64> {
        self.field
    }

    /// Moves this wavefront onto `grid` at `wavelength`, reusing its buffer (no allocation when
    /// the buffer's capacity holds the new grid). The samples are left as they were, or zero
    /// where the buffer grew: the caller overwrites them (every operator's output does).
    pub fn retarget(&mut self, grid: Grid, wavelength: f64) {
        if self.grid.n() != grid.n() {
            let len = grid.n() * grid.n();
            let mut samples = std::mem::take(&mut self.field).into_raw_vec_and_offset().0;
            samples.resize(len, Complex64::new(0.0, 0.0));
            self.field = Array2::from_shape_vec((grid.n(), grid.n()), samples)
                .expect("length is n * n by construction");
        }
        self.grid = grid;
        self.wavelength = wavelength;
    }

    /// Makes this wavefront a copy of `other` (grid, wavelength and samples), reusing its
    /// buffer.
    pub fn assign_from(&mut self, other: &Wavefront) {
        self.retarget(other.grid, other.wavelength);
        self.field.assign(&other.field);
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
        crate::health::ensure_finite(stage, &crate::health::Field(&self.field))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn retarget_keeps_the_buffer_and_from_field_fixes_the_layout() {
        let small = Grid::pupil_across(4).unwrap();
        let big = Grid::pupil_across(8).unwrap();
        let mut wf = Wavefront::with_capacity(small, 64);
        let before = wf.as_slice().as_ptr();
        wf.retarget(big, 2e-6);
        wf.retarget(small, 1e-6);
        wf.retarget(big, 1e-6);
        assert_eq!(wf.as_slice().as_ptr(), before);
        assert_eq!(wf.field().dim(), (8, 8));
        let t = Array2::from_shape_fn((4, 4), |(r, c)| Complex64::new(r as f64, c as f64));
        let transposed = Wavefront::from_field(t.clone().reversed_axes(), small, 1e-6).unwrap();
        assert!(transposed.field().is_standard_layout());
        assert_eq!(transposed.as_slice()[1], t[[1, 0]]);
        assert_eq!(transposed.field(), &t.t());
    }
}
