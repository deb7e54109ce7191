//! Pointwise optical elements: precomputed maps that act on a [`Wavefront`] in place
//! ([`Element`]s, hence [`crate::Operator`]s).
//!
//! As in HCIPy, `backward` is the adjoint of `forward`: a real mask is self-adjoint, a phase
//! element multiplies by the conjugate phase. Elements are built once on their grid; applying
//! is one pass.

use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::operator::Element;
use crate::wavefront::Wavefront;
use ndarray::{Array2, Zip};
use num_complex::Complex64;

/// A real amplitude transmission map (pupil, apodizer, stop): `E <- t E`. Self-adjoint.
#[derive(Debug, Clone)]
pub struct AmplitudeMask {
    grid: Grid,
    transmission: Array2<f64>,
}

impl AmplitudeMask {
    /// Wraps a transmission map sampled on `grid`; every value must be finite.
    pub fn new(grid: Grid, transmission: Array2<f64>) -> Result<Self> {
        check_map("AmplitudeMask::new", &grid, &transmission)?;
        crate::health::ensure_finite("amplitude mask", &transmission)?;
        Ok(Self { grid, transmission })
    }

    /// The grid of the mask.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Transmission per pixel, `[row (y), col (x)]`.
    pub fn transmission(&self) -> &Array2<f64> {
        &self.transmission
    }

    /// Sum of `t^2`: the transmitted power of a unit flat wave.
    pub fn power(&self) -> f64 {
        self.transmission.iter().map(|t| t * t).sum()
    }
}

impl Element for AmplitudeMask {
    fn grid(&self) -> &Grid {
        &self.grid
    }
    fn forward_in_place(&self, wf: &mut Wavefront) -> Result<()> {
        self.grid.check_same(wf.grid(), "AmplitudeMask::forward")?;
        Zip::from(wf.field_mut())
            .and(&self.transmission)
            .par_for_each(|e, &t| *e *= t);
        Ok(())
    }
    fn backward_in_place(&self, wf: &mut Wavefront) -> Result<()> {
        self.forward_in_place(wf)
    }
}

/// A phase map in radians: `E <- exp(i phi) E`; the adjoint multiplies by `exp(-i phi)`.
#[derive(Debug, Clone)]
pub struct PhaseScreen {
    grid: Grid,
    phase: Array2<f64>,
}

impl PhaseScreen {
    /// Wraps a phase map (radians) sampled on `grid`; every value must be finite.
    pub fn new(grid: Grid, phase: Array2<f64>) -> Result<Self> {
        check_map("PhaseScreen::new", &grid, &phase)?;
        crate::health::ensure_finite("phase screen", &phase)?;
        Ok(Self { grid, phase })
    }

    /// The grid of the screen.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Phase per pixel in radians, `[row (y), col (x)]`.
    pub fn phase(&self) -> &Array2<f64> {
        &self.phase
    }

    fn apply(&self, wf: &mut Wavefront, sign: f64) -> Result<()> {
        self.grid.check_same(wf.grid(), "PhaseScreen")?;
        multiply_by_phase(wf, &self.phase, |p| sign * p);
        Ok(())
    }
}

/// The [`Element`](crate::Element) impl of a pointwise element that multiplies by a phase: a
/// type with a `grid: Grid` field and a method `apply(&self, wf: &mut Wavefront, sign: f64) ->
/// Result<()>` multiplying by `exp(i sign phase)` gets `forward_in_place` with `+1` and the
/// adjoint with `-1` (any crate's phase element: `optics_core::phase_element!(MyElement);`).
#[macro_export]
macro_rules! phase_element {
    ($t:ty) => {
        impl $crate::Element for $t {
            fn grid(&self) -> &$crate::Grid {
                &self.grid
            }
            fn forward_in_place(&self, wf: &mut $crate::Wavefront) -> $crate::Result<()> {
                self.apply(wf, 1.0)
            }
            fn backward_in_place(&self, wf: &mut $crate::Wavefront) -> $crate::Result<()> {
                self.apply(wf, -1.0)
            }
        }
    };
}

crate::phase_element!(PhaseScreen);

/// `E <- exp(i phase(m)) E` per pixel, `m` the map's value there (the one pass of every
/// phase-type element; `phase` gives radians).
pub(crate) fn multiply_by_phase(
    wf: &mut Wavefront,
    map: &Array2<f64>,
    phase: impl Fn(f64) -> f64 + Sync + Send,
) {
    Zip::from(wf.field_mut())
        .and(map)
        .par_for_each(|e, &m| *e *= Complex64::from_polar(1.0, phase(m)));
}

/// Checks that a map has the grid's shape.
pub(crate) fn check_map(context: &'static str, grid: &Grid, map: &Array2<f64>) -> Result<()> {
    if map.dim() == (grid.n(), grid.n()) {
        Ok(())
    } else {
        Err(Error::GridMismatch {
            context,
            expected: format!("{0}x{0}", grid.n()),
            found: format!("{}x{}", map.nrows(), map.ncols()),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::operator::{Operator, System};

    #[test]
    fn phase_backward_undoes_forward_and_mask_is_self_adjoint() {
        let g = Grid::pupil_across(8).unwrap();
        let phase = Array2::from_shape_fn((8, 8), |(r, c)| 0.1 * r as f64 - 0.3 * c as f64);
        let mask = Array2::from_shape_fn((8, 8), |(r, c)| ((r + c) % 3) as f64 / 2.0);
        let sys = System::new(g)
            .then(PhaseScreen::new(g, phase).unwrap())
            .unwrap()
            .then(AmplitudeMask::new(g, mask.clone()).unwrap())
            .unwrap();
        let wf = Wavefront::flat(g, 1e-6).unwrap();
        let back = sys.backward(&sys.forward(&wf).unwrap()).unwrap();
        for ((r, c), e) in back.field().indexed_iter() {
            let t = mask[[r, c]];
            assert!((e - Complex64::new(t * t, 0.0)).norm() < 1e-14);
        }
    }

    #[test]
    fn non_finite_maps_are_rejected() {
        let g = Grid::pupil_across(4).unwrap();
        let mut m = Array2::zeros((4, 4));
        m[[1, 1]] = f64::NAN;
        assert!(AmplitudeMask::new(g, m.clone()).is_err());
        assert!(PhaseScreen::new(g, m).is_err());
        assert!(AmplitudeMask::new(g, Array2::zeros((3, 4))).is_err());
    }
}
