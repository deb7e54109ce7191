//! Grey-scale masks by supersampled mean binning (paper section 2.2: "the pupil mask is mean
//! binned 10x10 from an original binary mask of image size of 20480x20480 to prevent
//! numerical pixelation effects").
//!
//! Each pixel's transmission is the fraction of its `s x s` sub-pixel centres that fall inside
//! the aperture: exactly the mean of an `s`-times finer binary mask, but computed pixel by
//! pixel, so the supersampled array is never allocated (20480^2 booleans would be 400 MB).

use crate::error::Result;
use ndarray::{Array2, Axis};
use optics_core::ParamError;
use optics_core::{AmplitudeMask, Grid};
use rayon::prelude::*;

/// Largest supersampling factor accepted.
pub const MAX_SUPERSAMPLING: usize = 64;

/// A binary aperture: `contains(x, y)` with `x, y` in units of D from the pupil centre.
pub trait Aperture: Sync {
    /// True when the point is open (transmits).
    fn contains(&self, x: f64, y: f64) -> bool;
}

impl<F: Fn(f64, f64) -> bool + Sync> Aperture for F {
    fn contains(&self, x: f64, y: f64) -> bool {
        self(x, y)
    }
}

/// Checks a supersampling factor (1 = plain binary sampling at pixel centres).
pub fn check_supersampling(supersampling: usize) -> Result<usize> {
    if (1..=MAX_SUPERSAMPLING).contains(&supersampling) {
        Ok(supersampling)
    } else {
        Err(ParamError::new(
            "supersampling",
            supersampling,
            format!("an integer in [1, {MAX_SUPERSAMPLING}]"),
        )
        .into())
    }
}

/// The offsets (D) of the `s` sub-pixel centres from a pixel centre along either axis:
/// `dx (-1/2 + (k + 1/2) / s)`, `k = 0..s`.
pub(crate) fn subpixel_offsets(grid: &Grid, s: usize) -> Vec<f64> {
    let dx = grid.pixel_scale();
    (0..s)
        .map(|k| dx * (-0.5 + (k as f64 + 0.5) / s as f64))
        .collect()
}

/// The grey-scale transmission of `aperture` on `grid`: per pixel, the mean of the binary
/// aperture over `supersampling x supersampling` sub-pixel centres. Rows in parallel.
pub fn grey_mask(
    grid: &Grid,
    aperture: &impl Aperture,
    supersampling: usize,
) -> Result<Array2<f64>> {
    let s = check_supersampling(supersampling)?;
    let n = grid.n();
    let offsets = subpixel_offsets(grid, s);
    let inv = 1.0 / (s * s) as f64;
    let mut out = Array2::zeros((n, n));
    out.axis_iter_mut(Axis(0))
        .into_par_iter()
        .enumerate()
        .for_each(|(r, mut row)| {
            let y = grid.coord(r);
            for (c, v) in row.iter_mut().enumerate() {
                let x = grid.coord(c);
                let mut count = 0usize;
                for oy in &offsets {
                    for ox in &offsets {
                        if aperture.contains(x + ox, y + oy) {
                            count += 1;
                        }
                    }
                }
                *v = count as f64 * inv;
            }
        });
    Ok(out)
}

/// Open area of a grey mask, in units of `D^2` (sum of transmissions times the pixel area).
pub fn open_area(grid: &Grid, mask: &Array2<f64>) -> f64 {
    mask.sum() * grid.pixel_scale() * grid.pixel_scale()
}

/// Wraps a grey mask as an optical element on `grid`.
pub fn as_element(grid: &Grid, mask: Array2<f64>) -> Result<AmplitudeMask> {
    Ok(AmplitudeMask::new(*grid, mask)?)
}

/// The grey transmission of `aperture` on `grid` ([`grey_mask`]) as an amplitude element: an
/// [`optics_core::Element`] whose adjoint is itself (a real mask), the same numbers as
/// `grey_mask` applied by hand.
pub fn grey_element(
    grid: &Grid,
    aperture: &impl Aperture,
    supersampling: usize,
) -> Result<AmplitudeMask> {
    as_element(grid, grey_mask(grid, aperture, supersampling)?)
}
