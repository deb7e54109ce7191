//! Shared fixtures of the coronagraph crate's integration tests.

use coronagraph::{Coronagraph, LyotStop, Vortex, VortexSampling};
use ndarray::Array2;
use optics_core::{AmplitudeMask, Grid, Operator, Scratch, Wavefront};

/// A small vortex (24 px, light sampling) with a grey, non-symmetric stop (the adjoint test's).
#[allow(dead_code)] // not every test binary uses every fixture
pub fn small_vortex(charge: u32) -> Vortex {
    let grid = Grid::pupil_across(24).unwrap();
    let pupil = AmplitudeMask::new(grid, pupil::circular_pupil(&grid, 2).unwrap()).unwrap();
    let stop = Array2::from_shape_fn((24, 24), |(r, c)| ((r + 2 * c) % 5) as f64 / 4.0);
    let sampling = VortexSampling {
        window_radius: 4.0,
        levels: 4,
        ..Default::default()
    };
    Vortex::new(
        pupil,
        charge,
        sampling,
        LyotStop::new(grid, stop).unwrap(),
        48,
    )
    .unwrap()
}

/// The Lyot-plane access of a coronagraph as an [`Operator`] entrance grid -> Lyot grid, so
/// optics-core's dot-product test applies to it.
#[allow(dead_code)] // not every test binary uses every fixture
pub struct LyotAccess<'a, C: Coronagraph>(pub &'a C);

impl<C: Coronagraph> Operator for LyotAccess<'_, C> {
    fn grids(&self) -> (&Grid, &Grid) {
        (self.0.input_grid(), self.0.lyot_grid())
    }

    fn make_scratch(&self) -> Scratch {
        self.0.make_scratch()
    }

    fn forward_into(
        &self,
        input: &Wavefront,
        out: &mut Wavefront,
        s: &mut Scratch,
    ) -> optics_core::Result<()> {
        Ok(self.0.lyot_field_into(input, out, s)?)
    }

    fn backward_into(
        &self,
        input: &Wavefront,
        out: &mut Wavefront,
        s: &mut Scratch,
    ) -> optics_core::Result<()> {
        Ok(self.0.lyot_field_adjoint_into(input, out, s)?)
    }
}
