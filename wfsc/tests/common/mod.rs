//! The small coronagraphic setup of the physics checks: a circular pupil of 64 pixels, the
//! perfect coronagraph onto a 128^2 image (2 pixels per lambda/D), a 16-actuator Fourier DM
//! (256 modes, the half plane x > 0) and a half dark hole inside its control radius.

#![allow(dead_code)]

use coronagraph::PerfectCoronagraph;
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::{AmplitudeMask, Grid, Operator, Wavefront};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;
use wfsc::{FourierPhaseModes, LinearModel, ModelPlant, PhaseModes};

/// Wavelength of the setup (m).
pub const WAVELENGTH: f64 = 1.6e-6;

/// The setup.
pub struct Setup {
    /// The entrance grid.
    pub grid: Grid,
    /// The coronagraph (entrance field -> focal field).
    pub coronagraph: Arc<PerfectCoronagraph>,
    /// The pupil amplitude.
    pub pupil: Array2<f64>,
    /// The DM modes.
    pub modes: Arc<FourierPhaseModes>,
    /// The dark-hole pixels.
    pub pixels: Vec<usize>,
    /// `1 / sqrt(peak of the non-coronagraphic image)`.
    pub scale: f64,
}

/// A hard-edged circular pupil of diameter `n` pixels on an `n x n` grid.
pub fn circular_pupil(grid: &Grid) -> Array2<f64> {
    let n = grid.n();
    Array2::from_shape_fn((n, n), |(r, c)| {
        let (x, y) = (grid.coord(c), grid.coord(r));
        if x.hypot(y) <= 0.5 {
            1.0
        } else {
            0.0
        }
    })
}

/// The pixels of the focal grid with `inner <= x <= outer` and `|y| <= outer` (lambda/D).
pub fn half_dark_hole(focal: &Grid, inner: f64, outer: f64) -> Vec<usize> {
    let n = focal.n();
    let mut pixels = Vec::new();
    for r in 0..n {
        for c in 0..n {
            let (x, y) = (focal.coord(c), focal.coord(r));
            if x >= inner - 1e-9 && x <= outer + 1e-9 && y.abs() <= outer + 1e-9 {
                pixels.push(r * n + c);
            }
        }
    }
    pixels
}

impl Setup {
    /// The setup of the module docs: dark hole 2.5 to 7 lambda/D.
    pub fn new() -> Setup {
        let grid = Grid::pupil_across(64).unwrap();
        let pupil = circular_pupil(&grid);
        let mask = AmplitudeMask::new(grid, pupil.clone()).unwrap();
        let coronagraph = Arc::new(PerfectCoronagraph::new(mask, 128).unwrap());
        let set = dm::FourierModeSet::half_nyquist(16, 0.0, 0.5).unwrap();
        let modes = Arc::new(FourierPhaseModes::new(set, grid, 1.0).unwrap());
        let pixels = half_dark_hole(coronagraph.image_grid(), 2.5, 7.0);
        let scale = 1.0 / coronagraph.reference_peak(WAVELENGTH).unwrap().sqrt();
        Setup {
            grid,
            coronagraph,
            pupil,
            modes,
            pixels,
            scale,
        }
    }

    /// Random mode coefficients, each uniform in `[-amplitude, amplitude]`.
    pub fn random_command(&self, amplitude: f64, seed: u64) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..self.modes.len())
            .map(|_| rng.gen_range(-amplitude..=amplitude))
            .collect()
    }

    /// The pupil times `exp(i phi(aberration))`: a phase aberration in the DM's span.
    pub fn aberrated_entrance(&self, aberration: &[f64]) -> Wavefront {
        let n = self.grid.n();
        let mut phase = Array2::zeros((n, n));
        self.modes.combine_into(aberration, &mut phase).unwrap();
        let field = Array2::from_shape_fn((n, n), |(r, c)| {
            self.pupil[[r, c]] * Complex64::from_polar(1.0, phase[[r, c]])
        });
        Wavefront::from_field(field, self.grid, WAVELENGTH).unwrap()
    }

    /// The model of an entrance field.
    pub fn model(&self, entrance: Wavefront) -> LinearModel {
        let operator: Arc<dyn Operator> = self.coronagraph.clone();
        let modes: Arc<dyn PhaseModes> = self.modes.clone();
        LinearModel::new(operator, entrance, modes, self.pixels.clone(), self.scale).unwrap()
    }

    /// The plant of a true entrance field.
    pub fn plant(&self, entrance: Wavefront) -> ModelPlant {
        let operator: Arc<dyn Operator> = self.coronagraph.clone();
        let modes: Arc<dyn PhaseModes> = self.modes.clone();
        ModelPlant::new(operator, entrance, modes, self.scale).unwrap()
    }
}

/// `|a| / |b|` (Euclidean).
pub fn relative_norm(difference: &[f64], reference: &[f64]) -> f64 {
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    norm(difference) / norm(reference)
}
