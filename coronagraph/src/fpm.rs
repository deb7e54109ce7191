//! The focal-plane mask: a hard-edged occulting disk (GPI H: 246.7 mas = 5.58 lambda/D, the
//! "56" of the apodizer `GPI_H_56_10`; literature.md section 1).
//!
//! The mask is sampled on its own small focal grid (odd side, a sample on the optical axis,
//! `samples_per_lambda_d` samples per lambda/D), which is where the Lyot coronagraph's MFTs go
//! (Soummer et al. 2007). Each sample holds the *blocked* fraction `b` in `[0, 1]` (1 = opaque)
//! of the disk over that sample, by supersampled binning like the grey pupil, so the sampled
//! mask is the quadrature of the continuous disk. The grid is symmetric about the axis, so the
//! sampled mask is too (`b(u, v) = b(-u, -v)`), which makes the APLC operator real.

use crate::error::Result;
use crate::kernel::FocalMask;
use ndarray::{Array2, ArrayViewMut2, Zip};
use num_complex::Complex64;
use optics_core::error::{check, check_range, ParamError};
use optics_core::Grid;

/// Sub-samples per axis and per mask sample used to grey the disk edge (the APLC's; the SCC's
/// fast test models use 8, see [`FocalPlaneMask::occulting_disk_supersampled`]).
pub const EDGE_SUPERSAMPLING: usize = 16;
/// Largest side of the mask's focal grid (keeps the MFTs and the apodizer design bounded).
pub const MAX_MASK_GRID: usize = 1025;

/// A hard-edged occulting disk sampled for MFT propagation.
#[derive(Debug, Clone)]
pub struct FocalPlaneMask {
    diameter: f64,
    samples_per_lambda_d: f64,
    grid: Grid,
    blocked: Array2<f64>,
}

impl FocalPlaneMask {
    /// An occulting disk of `diameter` lambda/D (at least 1; at most what fits
    /// [`MAX_MASK_GRID`] samples), sampled at `samples_per_lambda_d` (in [2, 64]).
    pub fn occulting_disk(diameter: f64, samples_per_lambda_d: f64) -> Result<Self> {
        Self::occulting_disk_supersampled(diameter, samples_per_lambda_d, EDGE_SUPERSAMPLING)
    }

    /// As [`FocalPlaneMask::occulting_disk`] with `supersampling` sub-samples per axis and per
    /// mask sample on the edge (in [1, 64]). The APLC and the paper's SCC runs use
    /// [`EDGE_SUPERSAMPLING`] (16); the SCC crate's small Lyot models use 8.
    // Maintainer note: the scc tests' numbers were pinned with 8 (the former
    // `scc::occulting_disk`, same arithmetic).
    pub fn occulting_disk_supersampled(
        diameter: f64,
        samples_per_lambda_d: f64,
        supersampling: usize,
    ) -> Result<Self> {
        check_range("edge supersampling", supersampling as f64, 1.0, 64.0)?;
        check_range("samples_per_lambda_d", samples_per_lambda_d, 2.0, 64.0)?;
        check(
            "focal mask diameter",
            diameter,
            diameter.is_finite() && diameter >= 1.0,
            "finite and >= 1 lambda/D",
        )?;
        let radius = 0.5 * diameter;
        // Half side in samples: the disk plus one guard sample.
        let half = (radius * samples_per_lambda_d).ceil() as usize + 1;
        let side = 2 * half + 1;
        if side > MAX_MASK_GRID {
            return Err(ParamError::new(
                "focal mask diameter",
                diameter,
                format!(
                    "at most {} lambda/D at {samples_per_lambda_d} samples per lambda/D",
                    (MAX_MASK_GRID as f64 - 3.0) / samples_per_lambda_d
                ),
            )
            .into());
        }
        let du = 1.0 / samples_per_lambda_d;
        // Odd side: `Grid::focal` puts the axis at index side / 2 = half, on a sample.
        let grid = Grid::focal(side, du)?;
        let s = supersampling;
        let offsets: Vec<f64> = (0..s)
            .map(|k| du * (-0.5 + (k as f64 + 0.5) / s as f64))
            .collect();
        let r2 = radius * radius;
        let blocked = Array2::from_shape_fn((side, side), |(r, c)| {
            let (u, v) = (grid.coord(c), grid.coord(r));
            let mut count = 0usize;
            for ov in &offsets {
                for ou in &offsets {
                    let (a, b) = (u + ou, v + ov);
                    if a * a + b * b < r2 {
                        count += 1;
                    }
                }
            }
            count as f64 / (s * s) as f64
        });
        Ok(Self {
            diameter,
            samples_per_lambda_d,
            grid,
            blocked,
        })
    }

    /// The same disk, fixed in angle, in `lambda/D` of another wavelength: `factor` is
    /// `lambda_ref / lambda` (a mask of `d` `lambda_ref/D` is `d lambda_ref / lambda`
    /// `lambda/D` at `lambda`, smaller at the red end). The samples and their blocked fractions
    /// are this mask's, at the same angles: the diameter and the pixel scale are multiplied by
    /// `factor` (`factor = 1` is this mask). `factor` must be finite and > 0; the scaled
    /// diameter may be below the 1 `lambda/D` that [`FocalPlaneMask::occulting_disk`] asks of a
    /// designed mask.
    pub fn scaled(&self, factor: f64) -> Result<Self> {
        check(
            "focal mask scale (lambda_ref / lambda)",
            factor,
            factor.is_finite() && factor > 0.0,
            "finite and > 0",
        )?;
        let grid = Grid::focal(self.grid.n(), self.grid.pixel_scale() * factor)?;
        Ok(Self {
            diameter: self.diameter * factor,
            samples_per_lambda_d: self.samples_per_lambda_d / factor,
            grid,
            blocked: self.blocked.clone(),
        })
    }

    /// Diameter in lambda/D.
    pub fn diameter(&self) -> f64 {
        self.diameter
    }

    /// Samples per lambda/D of the mask grid.
    pub fn samples_per_lambda_d(&self) -> f64 {
        self.samples_per_lambda_d
    }

    /// The mask's focal grid (odd side, axis on the centre sample).
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Blocked fraction per sample, `[row (v), col (u)]`, 1 = opaque.
    pub fn blocked(&self) -> &Array2<f64> {
        &self.blocked
    }

    /// Number of samples with a non-zero blocked fraction (the size of the apodizer design's
    /// eigenproblem).
    pub fn n_blocked_samples(&self) -> usize {
        self.blocked.iter().filter(|b| **b > 0.0).count()
    }

    /// Blocked area in (lambda/D)^2 (the quadrature of the disk, `pi d^2 / 4`).
    pub fn blocked_area(&self) -> f64 {
        self.blocked.sum() * self.grid.pixel_scale().powi(2)
    }
}

impl FocalMask for FocalPlaneMask {
    fn grid(&self) -> &Grid {
        &self.grid
    }

    fn diameter(&self) -> f64 {
        self.diameter
    }

    fn remove(&self, mut focal: ArrayViewMut2<'_, Complex64>) {
        Zip::from(&mut focal)
            .and(&self.blocked)
            .for_each(|f, &b| *f *= b);
    }

    fn remove_adjoint(&self, focal: ArrayViewMut2<'_, Complex64>) {
        // The blocked fraction is real: self-adjoint.
        self.remove(focal)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn disk_area_and_symmetry() {
        let m = FocalPlaneMask::occulting_disk(5.6, 8.0).unwrap();
        let exact = std::f64::consts::PI * 5.6 * 5.6 / 4.0;
        assert!((m.blocked_area() - exact).abs() / exact < 1e-3);
        let n = m.grid().n();
        assert_eq!(n % 2, 1);
        assert_eq!(m.grid().coord(n / 2), 0.0);
        for ((r, c), b) in m.blocked().indexed_iter() {
            assert_eq!(*b, m.blocked()[[n - 1 - r, n - 1 - c]]);
        }
        // Guard ring: the border samples are clear.
        assert!(m.blocked().row(0).iter().all(|b| *b == 0.0));
    }

    #[test]
    fn bad_masks_are_rejected() {
        assert!(FocalPlaneMask::occulting_disk(0.5, 8.0).is_err());
        assert!(FocalPlaneMask::occulting_disk(f64::NAN, 8.0).is_err());
        assert!(FocalPlaneMask::occulting_disk(5.6, 1.0).is_err());
        let e = FocalPlaneMask::occulting_disk(500.0, 8.0).unwrap_err();
        assert!(e.to_string().contains("focal mask diameter"));
    }
}
