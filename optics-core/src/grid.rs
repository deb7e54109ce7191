//! Square sampling of one optical plane.
//!
//! A [`Grid`] is `n x n` pixels of side `pixel_scale`, in units of the pupil diameter `D` for a
//! pupil plane and of `lambda/D` for a focal plane. Pixel `(row, col)` has coordinates
//! `x = (col - origin) * pixel_scale`, `y = (row - origin) * pixel_scale`: **columns run along
//! +x, rows along +y** (row 0 at the bottom, as FITS viewers such as DS9 display it). The
//! coordinates of pixel centres come from here only.
//!
//! ## Focal grids fixed in angle
//! A plain focal grid is in `lambda/D` at whatever wavelength the wavefront has (today's
//! monochromatic convention). A focal grid with a **reference wavelength**
//! ([`Grid::with_reference_wavelength`]) has pixels of `pixel_scale` `lambda_ref/D`: it is fixed
//! in angle (a detector), and at a wavelength `lambda` it samples `pixel_scale lambda_ref /
//! lambda` `lambda/D` per pixel ([`Grid::at_wavelength`]). [`Grid::focal_in_angle`] names the
//! pixel in radians for a pupil of diameter `D` metres (the same thing, with `lambda_ref` the
//! wavelength whose `lambda/D` is one pixel). [`crate::FraunhoferPropagator`] rescales by
//! `lambda_ref / lambda`.

use crate::error::{check_finite, check_positive, check_size, Error, Result};

/// Largest grid side accepted (keeps a complex field under 2 GiB).
pub const MAX_GRID_SIZE: usize = 16384;

/// Which plane a grid samples, and therefore the unit of its coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Plane {
    /// Pupil plane: coordinates in units of the pupil diameter `D`.
    Pupil,
    /// Focal plane: coordinates in units of `lambda/D`.
    Focal,
}

/// A square sampling of one plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    n: usize,
    pixel_scale: f64,
    origin: f64,
    plane: Plane,
    /// `Some(lambda_ref)` (metres): a focal grid fixed in angle, pixels in `lambda_ref/D`.
    reference_wavelength: Option<f64>,
}

impl Grid {
    /// A pupil-plane grid of `n` pixels of `pixel_scale` D, centred: the origin of x, y lies at
    /// the centre of the array (index `(n - 1) / 2`, between pixels for even `n`).
    pub fn pupil(n: usize, pixel_scale: f64) -> Result<Self> {
        Self::new(n, pixel_scale, (n as f64 - 1.0) / 2.0, Plane::Pupil)
    }

    /// A pupil grid whose `n` pixels span exactly one pupil diameter (`pixel_scale = 1/n`).
    pub fn pupil_across(n: usize) -> Result<Self> {
        check_size("pupil_pixels", n, 1, MAX_GRID_SIZE)?;
        Self::pupil(n, 1.0 / n as f64)
    }

    /// A focal-plane grid of `n` pixels of `pixel_scale` lambda/D with the FFT convention: the
    /// optical axis (zero frequency) is at index `n / 2` (as after `fftshift`).
    pub fn focal(n: usize, pixel_scale: f64) -> Result<Self> {
        Self::new(n, pixel_scale, (n / 2) as f64, Plane::Focal)
    }

    /// A focal grid whose optical axis is at the array centre `(n - 1) / 2` (symmetric sampling,
    /// used by the MFT of small focal-plane masks).
    pub fn focal_centred(n: usize, pixel_scale: f64) -> Result<Self> {
        Self::new(n, pixel_scale, (n as f64 - 1.0) / 2.0, Plane::Focal)
    }

    /// A general grid. `origin` is the (possibly fractional) index of the coordinate origin.
    pub fn new(n: usize, pixel_scale: f64, origin: f64, plane: Plane) -> Result<Self> {
        check_size("grid size", n, 1, MAX_GRID_SIZE)?;
        check_positive("pixel_scale", pixel_scale)?;
        check_finite("grid origin", origin)?;
        Ok(Self {
            n,
            pixel_scale,
            origin,
            plane,
            reference_wavelength: None,
        })
    }

    /// This focal grid fixed in angle: its pixel is `pixel_scale` `lambda_ref/D` at the
    /// reference wavelength `reference_wavelength` (metres, > 0), whatever the wavefront's
    /// wavelength (module docs). Errors for a pupil grid.
    pub fn with_reference_wavelength(mut self, reference_wavelength: f64) -> Result<Self> {
        if self.plane != Plane::Focal {
            return Err(Error::GridMismatch {
                context: "Grid::with_reference_wavelength",
                expected: "a focal-plane grid".into(),
                found: format!("{self:?}"),
            });
        }
        self.reference_wavelength = Some(check_positive(
            "reference wavelength",
            reference_wavelength,
        )?);
        Ok(self)
    }

    /// A focal grid of `n` pixels of `pixel_angle` radians on the sky for a pupil of
    /// `pupil_diameter` metres (FFT convention, axis at index `n / 2`): one pixel is one
    /// `lambda_ref/D` for `lambda_ref = pixel_angle D`, which is how it is stored.
    pub fn focal_in_angle(n: usize, pixel_angle: f64, pupil_diameter: f64) -> Result<Self> {
        check_positive("pixel angle (rad)", pixel_angle)?;
        check_positive("pupil diameter (m)", pupil_diameter)?;
        Self::focal(n, 1.0)?.with_reference_wavelength(pixel_angle * pupil_diameter)
    }

    /// The reference wavelength (metres) of a focal grid fixed in angle, `None` for a grid in
    /// `lambda/D` of the wavefront's own wavelength (and for pupil grids).
    pub fn reference_wavelength(&self) -> Option<f64> {
        self.reference_wavelength
    }

    /// The same pixels seen at `wavelength` (metres): for a grid fixed in angle, pixels of
    /// `pixel_scale lambda_ref / lambda` `lambda/D` and no reference wavelength (the sampling a
    /// propagator computes at that wavelength); any other grid is returned unchanged. At
    /// `lambda = lambda_ref` the pixel scale is the grid's own, bit for bit.
    pub fn at_wavelength(&self, wavelength: f64) -> Result<Self> {
        check_positive("wavelength", wavelength)?;
        Ok(match self.reference_wavelength {
            None => *self,
            Some(reference) => Self {
                pixel_scale: if reference == wavelength {
                    self.pixel_scale
                } else {
                    self.pixel_scale * reference / wavelength
                },
                reference_wavelength: None,
                ..*self
            },
        })
    }

    /// Number of pixels along each side.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Side of one pixel, in D (pupil) or lambda/D (focal).
    pub fn pixel_scale(&self) -> f64 {
        self.pixel_scale
    }

    /// Fractional index of the coordinate origin.
    pub fn origin(&self) -> f64 {
        self.origin
    }

    /// The plane sampled.
    pub fn plane(&self) -> Plane {
        self.plane
    }

    /// Coordinate of pixel centre `index` along either axis.
    #[inline]
    pub fn coord(&self, index: usize) -> f64 {
        (index as f64 - self.origin) * self.pixel_scale
    }

    /// Coordinates of all pixel centres along one axis.
    pub fn coords(&self) -> Vec<f64> {
        (0..self.n).map(|i| self.coord(i)).collect()
    }

    /// Fractional index of coordinate `c` (inverse of [`Grid::coord`]).
    #[inline]
    pub fn index_of(&self, c: f64) -> f64 {
        c / self.pixel_scale + self.origin
    }

    /// Full width covered by the grid, `n * pixel_scale`.
    pub fn extent(&self) -> f64 {
        self.n as f64 * self.pixel_scale
    }

    /// Checks that `other` equals this grid (same size, scale, origin, plane and reference
    /// wavelength).
    pub fn check_same(&self, other: &Grid, context: &'static str) -> Result<()> {
        let same_reference = match (self.reference_wavelength, other.reference_wavelength) {
            (None, None) => true,
            (Some(a), Some(b)) => (a - b).abs() <= 1e-12 * a,
            _ => false,
        };
        if self.n == other.n
            && self.plane == other.plane
            && same_reference
            && (self.pixel_scale - other.pixel_scale).abs() <= 1e-12 * self.pixel_scale
            && (self.origin - other.origin).abs() <= 1e-9
        {
            Ok(())
        } else {
            Err(Error::GridMismatch {
                context,
                expected: format!("{self:?}"),
                found: format!("{other:?}"),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pupil_grid_is_centred_and_spans_one_diameter() {
        let g = Grid::pupil_across(512).unwrap();
        assert!((g.coord(0) + g.coord(511)).abs() < 1e-15);
        assert!((g.extent() - 1.0).abs() < 1e-15);
        assert!((g.coord(0) - (-0.5 + 0.5 / 512.0)).abs() < 1e-15);
    }

    #[test]
    fn focal_grid_has_axis_at_half_n() {
        let g = Grid::focal(2048, 0.25).unwrap();
        assert_eq!(g.coord(1024), 0.0);
        assert_eq!(g.coord(1028), 1.0);
        assert!((g.index_of(-2.0) - 1016.0).abs() < 1e-12);
    }

    #[test]
    fn bad_grids_are_rejected() {
        assert!(Grid::pupil(0, 1.0).is_err());
        assert!(Grid::pupil(8, -1.0).is_err());
        assert!(Grid::pupil(8, f64::NAN).is_err());
        assert!(Grid::focal(MAX_GRID_SIZE + 1, 1.0).is_err());
        assert!(Grid::pupil_across(8)
            .unwrap()
            .with_reference_wavelength(1e-6)
            .is_err());
        assert!(Grid::focal(8, 0.5)
            .unwrap()
            .with_reference_wavelength(-1e-6)
            .is_err());
    }

    #[test]
    fn a_grid_fixed_in_angle_rescales_with_the_wavelength() {
        let g = Grid::focal(64, 0.25)
            .unwrap()
            .with_reference_wavelength(1.6e-6)
            .unwrap();
        assert_eq!(
            g.at_wavelength(1.6e-6).unwrap(),
            Grid::focal(64, 0.25).unwrap()
        );
        // Twice the wavelength: lambda/D is twice as wide, so a pixel is half a lambda/D.
        let long = g.at_wavelength(3.2e-6).unwrap();
        assert!((long.pixel_scale() - 0.125).abs() < 1e-15);
        assert_eq!(long.origin(), g.origin());
        // The fixed-angle grid differs from the plain one it samples at lambda_ref.
        assert!(g
            .check_same(&Grid::focal(64, 0.25).unwrap(), "test")
            .is_err());
        // 8 m pupil, 20 mas pixels: lambda_ref = 0.02 / 206264.8 * 8 m.
        let sky = Grid::focal_in_angle(32, 0.02 / 206_264.806, 8.0).unwrap();
        let lref = sky.reference_wavelength().unwrap();
        assert!((lref - 7.757e-7).abs() < 1e-10, "{lref}");
        assert_eq!(sky.pixel_scale(), 1.0);
    }
}
