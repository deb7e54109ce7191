//! The clear circular pupil (paper section 2.2).

use crate::error::Result;
use crate::grey::{grey_mask, Aperture};
use ndarray::Array2;
use optics_core::error::check;
use optics_core::Grid;

/// A clear circular aperture of `diameter` (units of D, 1 = the full pupil), centred.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Circular {
    radius: f64,
}

impl Circular {
    /// A circle of the given diameter in units of D (finite, in (0, 16]).
    pub fn new(diameter: f64) -> Result<Self> {
        check(
            "diameter",
            diameter,
            diameter.is_finite() && diameter > 0.0 && diameter <= 16.0,
            "finite, in (0, 16] pupil diameters",
        )?;
        Ok(Self {
            radius: diameter / 2.0,
        })
    }

    /// The full pupil (diameter 1 D).
    pub fn unit() -> Self {
        Self { radius: 0.5 }
    }

    /// Geometric area, `pi (d/2)^2`, in D^2.
    pub fn area(&self) -> f64 {
        std::f64::consts::PI * self.radius * self.radius
    }
}

impl Aperture for Circular {
    #[inline]
    fn contains(&self, x: f64, y: f64) -> bool {
        x * x + y * y < self.radius * self.radius
    }
}

/// The grey-scale clear circular pupil filling `grid` (diameter 1 D), binned from a binary
/// mask `supersampling` times finer (the paper: 10).
pub fn circular_pupil(grid: &Grid, supersampling: usize) -> Result<Array2<f64>> {
    grey_mask(grid, &Circular::unit(), supersampling)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grey::open_area;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(optics_core::testkit::fixed_seed_config(6, 0x5eed0202, "proptest-regressions/circular.txt"))]
        /// The grey pupil's area equals pi (D/2)^2 to 1e-4 relative for any
        /// supersampling >= 4 (here on the paper's 512-pixel pupil).
        #[test]
        fn grey_pupil_area_is_pi_over_four(s in 4usize..=12) {
            let g = Grid::pupil_across(512).unwrap();
            let m = circular_pupil(&g, s).unwrap();
            let rel = (open_area(&g, &m) - std::f64::consts::PI / 4.0).abs() / (std::f64::consts::PI / 4.0);
            prop_assert!(rel < 1e-4, "relative area error {rel:e} at supersampling {s}");
        }
    }

    #[test]
    fn pupil_is_symmetric_and_bounded() {
        let g = Grid::pupil_across(64).unwrap();
        let m = circular_pupil(&g, 10).unwrap();
        for ((r, c), v) in m.indexed_iter() {
            assert!((0.0..=1.0).contains(v));
            assert_eq!(*v, m[[63 - r, c]]);
            assert_eq!(*v, m[[c, r]]);
        }
        assert_eq!(m[[32, 32]], 1.0);
        assert_eq!(m[[0, 0]], 0.0);
    }

    #[test]
    fn bad_parameters_are_rejected() {
        let g = Grid::pupil_across(8).unwrap();
        assert!(circular_pupil(&g, 0).is_err());
        assert!(circular_pupil(&g, 65).is_err());
        assert!(Circular::new(-1.0).is_err());
        assert!(Circular::new(f64::NAN).is_err());
    }
}
