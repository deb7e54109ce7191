//! Shared fixtures of the coronagraph crate's integration tests.

use coronagraph::{LyotStop, Vortex, VortexSampling};
use ndarray::Array2;
use optics_core::{AmplitudeMask, Grid};

/// A small vortex (24 px, light sampling) with a grey, non-symmetric stop (the adjoint test's).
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
