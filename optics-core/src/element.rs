//! Optical elements: precomputed maps that act on a [`Wavefront`] in place.
//!
//! As in HCIPy, every element has a `forward` and a `backward`, and `backward` is the adjoint
//! of `forward` (a mask multiplies by its conjugate), so Jacobians and interaction matrices can
//! be built by back-propagation. Elements are built once on their grid; applying is one pass.

use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::wavefront::Wavefront;
use ndarray::{Array2, Zip};
use num_complex::Complex64;

/// An element acting on a wavefront in place.
pub trait OpticalElement: Send + Sync {
    /// Applies the element.
    fn forward(&self, wf: &mut Wavefront) -> Result<()>;
    /// Applies the adjoint of [`OpticalElement::forward`].
    fn backward(&self, wf: &mut Wavefront) -> Result<()>;
}

/// A real amplitude transmission map (pupil, apodizer, stop): `E <- t E`. Self-adjoint.
#[derive(Debug, Clone)]
pub struct AmplitudeMask {
    grid: Grid,
    /// Transmission per pixel, `[row (y), col (x)]`.
    pub transmission: Array2<f64>,
}

impl AmplitudeMask {
    /// Wraps a transmission map sampled on `grid`; every value must be finite.
    pub fn new(grid: Grid, transmission: Array2<f64>) -> Result<Self> {
        if transmission.dim() != (grid.n(), grid.n()) {
            return Err(Error::GridMismatch {
                context: "AmplitudeMask::new",
                expected: format!("{0}x{0}", grid.n()),
                found: format!("{}x{}", transmission.nrows(), transmission.ncols()),
            });
        }
        crate::health::ensure_finite("amplitude mask", &transmission)?;
        Ok(Self { grid, transmission })
    }

    /// The grid of the mask.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Sum of `t^2`: the transmitted power of a unit flat wave.
    pub fn power(&self) -> f64 {
        self.transmission.iter().map(|t| t * t).sum()
    }
}

impl OpticalElement for AmplitudeMask {
    fn forward(&self, wf: &mut Wavefront) -> Result<()> {
        self.grid.check_same(wf.grid(), "AmplitudeMask::forward")?;
        Zip::from(&mut wf.field)
            .and(&self.transmission)
            .par_for_each(|e, &t| *e *= t);
        Ok(())
    }
    fn backward(&self, wf: &mut Wavefront) -> Result<()> {
        self.forward(wf)
    }
}

/// A phase map in radians: `E <- exp(i phi) E`; the adjoint multiplies by `exp(-i phi)`.
#[derive(Debug, Clone)]
pub struct PhaseScreen {
    grid: Grid,
    /// Phase per pixel in radians, `[row (y), col (x)]`.
    pub phase: Array2<f64>,
}

impl PhaseScreen {
    /// Wraps a phase map (radians) sampled on `grid`; every value must be finite.
    pub fn new(grid: Grid, phase: Array2<f64>) -> Result<Self> {
        if phase.dim() != (grid.n(), grid.n()) {
            return Err(Error::GridMismatch {
                context: "PhaseScreen::new",
                expected: format!("{0}x{0}", grid.n()),
                found: format!("{}x{}", phase.nrows(), phase.ncols()),
            });
        }
        crate::health::ensure_finite("phase screen", &phase)?;
        Ok(Self { grid, phase })
    }

    /// The grid of the screen.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    fn apply(&self, wf: &mut Wavefront, sign: f64) -> Result<()> {
        self.grid.check_same(wf.grid(), "PhaseScreen")?;
        Zip::from(&mut wf.field)
            .and(&self.phase)
            .par_for_each(|e, &p| *e *= Complex64::from_polar(1.0, sign * p));
        Ok(())
    }
}

impl OpticalElement for PhaseScreen {
    fn forward(&self, wf: &mut Wavefront) -> Result<()> {
        self.apply(wf, 1.0)
    }
    fn backward(&self, wf: &mut Wavefront) -> Result<()> {
        self.apply(wf, -1.0)
    }
}

/// An ordered list of elements applied in turn: an optical train reads like its layout.
#[derive(Default)]
pub struct System {
    elements: Vec<Box<dyn OpticalElement>>,
}

impl System {
    /// An empty system.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends an element (builder style).
    pub fn with(mut self, element: impl OpticalElement + 'static) -> Self {
        self.elements.push(Box::new(element));
        self
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        self.elements.len()
    }

    /// True when the system holds no element.
    pub fn is_empty(&self) -> bool {
        self.elements.is_empty()
    }
}

impl OpticalElement for System {
    fn forward(&self, wf: &mut Wavefront) -> Result<()> {
        self.elements.iter().try_for_each(|e| e.forward(wf))
    }
    fn backward(&self, wf: &mut Wavefront) -> Result<()> {
        self.elements.iter().rev().try_for_each(|e| e.backward(wf))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phase_backward_undoes_forward_and_mask_is_self_adjoint() {
        let g = Grid::pupil_across(8).unwrap();
        let phase = Array2::from_shape_fn((8, 8), |(r, c)| 0.1 * r as f64 - 0.3 * c as f64);
        let mask = Array2::from_shape_fn((8, 8), |(r, c)| ((r + c) % 3) as f64 / 2.0);
        let sys = System::new()
            .with(PhaseScreen::new(g, phase).unwrap())
            .with(AmplitudeMask::new(g, mask.clone()).unwrap());
        let mut wf = Wavefront::flat(g, 1e-6).unwrap();
        sys.forward(&mut wf).unwrap();
        sys.backward(&mut wf).unwrap();
        for ((r, c), e) in wf.field.indexed_iter() {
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
