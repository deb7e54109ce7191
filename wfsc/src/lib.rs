//! # wfsc
//!
//! Model-based wavefront sensing and control for a coronagraph's dark hole, on control's one
//! [`control::CorrectionLoop`]:
//! - [`modes`]: the DM's mode space as phase maps ([`PhaseModes`]: explicit maps, a Fourier
//!   mode set, an actuator DM's modes), never stored as full maps for big sets;
//! - [`model`]: the instrument model ([`LinearModel`]: entrance field, DM modes, any
//!   [`optics_core::Operator`] to the focal plane, dark-hole pixels), its Jacobian (one
//!   propagation per mode, in parallel) and the matrix-free products `J dc` and `J^T v`
//!   ([`Linearisation`]);
//! - [`efc`]: electric field conjugation (Bordé & Traub 2006), with the explicit Jacobian
//!   ([`Efc`]) or Jacobian-free by conjugate gradients ([`JacobianFreeEfc`]);
//! - [`probing`]: pair-wise probing (Give'on et al. 2011, Potier et al. 2020),
//!   [`PairwiseProbing`];
//! - [`perfect`]: the perfect estimator ([`PerfectEstimator`]);
//! - [`plant`]: a simulated plant ([`ModelPlant`]) to close the loop.
//!
//! ## Quick start: null a dark hole with EFC and the perfect estimator
//! ```
//! use control::{CorrectionLoop, Method, Recalibration, Regularisation};
//! use ndarray::Array2;
//! use optics_core::{AmplitudeMask, Grid, Operator, Wavefront};
//! use std::sync::Arc;
//! use wfsc::{Efc, FourierPhaseModes, LinearModel, ModelPlant, PerfectEstimator, PhaseModes};
//!
//! // A 32-px circular pupil, the perfect coronagraph onto 64^2 (2 px per lambda/D).
//! let grid = Grid::pupil_across(32)?;
//! let pupil = Array2::from_shape_fn((32, 32), |(r, c)| {
//!     f64::from(u8::from(grid.coord(c).hypot(grid.coord(r)) <= 0.5))
//! });
//! let mask = AmplitudeMask::new(grid, pupil.clone())?;
//! let coronagraph = coronagraph::PerfectCoronagraph::new(mask, 64)?;
//! let scale = 1.0 / coronagraph.reference_peak(1e-6)?.sqrt();
//! let operator: Arc<dyn Operator> = Arc::new(coronagraph);
//! // An 8-actuator Fourier DM (64 modes) and an aberration in its span.
//! let set = dm::FourierModeSet::half_nyquist(8, 0.0, 0.5)?;
//! let modes: Arc<dyn PhaseModes> = Arc::new(FourierPhaseModes::new(set, grid, 1.0)?);
//! let aberration: Vec<f64> = (0..64).map(|m| 0.01 * (m as f64).sin()).collect();
//! let mut phase = Array2::zeros((32, 32));
//! modes.combine_into(&aberration, &mut phase)?;
//! let field = ndarray::Zip::from(&pupil)
//!     .and(&phase)
//!     .map_collect(|a, p| *a * num_complex::Complex64::from_polar(1.0, *p));
//! let entrance = Wavefront::from_field(field, grid, 1e-6)?;
//! // The dark hole: 2 to 3.5 lambda/D in x, |y| <= 3.5 lambda/D.
//! let focal = *operator.output_grid();
//! let pixels: Vec<usize> = (0..64 * 64)
//!     .filter(|p| {
//!         let (x, y) = (focal.coord(p % 64), focal.coord(p / 64));
//!         (2.0..=3.5).contains(&x) && y.abs() <= 3.5
//!     })
//!     .collect();
//! let model = LinearModel::new(operator.clone(), entrance.clone(), modes.clone(), pixels.clone(), scale)?;
//! let mut plant = ModelPlant::new(operator, entrance, modes, scale)?;
//! let before = plant.mean_intensity(&pixels)?;
//! let efc = Efc::new(model, Regularisation::Tikhonov { alpha: 1e-6 }, Method::Svd, 1.0, &[0.0; 64])?;
//! let estimator = PerfectEstimator::new(pixels.clone())?;
//! let mut correction = CorrectionLoop::new(estimator, efc, 64, 2 * pixels.len())
//!     .with_recalibration(Recalibration::Every { period: 1 });
//! correction.run(&mut plant, 3, |_, _| Ok(()))?;
//! assert!(plant.mean_intensity(&pixels)? < 1e-6 * before);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! ## Conventions
//! - A command `c` is a vector of mode coefficients; the DM phase is `phi(c) = sum_m c_m
//!   phi_m` in radians, `phi_m` the phase per unit coefficient.
//! - The field vector at the dark-hole pixels is `[Re F_p..., Im F_p...]` (control's
//!   [`control::TrueField`] convention), `F = s C(E0 exp(i phi(c)))`, with `s` the real scale
//!   that makes the frame `s^2 |C E|^2` (the contrast when `s^2` is one over the peak of the
//!   off-axis image).
//! - Pixels are flat row-major indices of the operator's output grid.
//! - The Jacobian is control's [`control::InteractionMatrix`], one contiguous column per mode;
//!   every product gives the same bytes for any rayon thread count.

pub mod efc;
pub mod error;
pub mod model;
pub mod modes;
pub mod perfect;
pub mod plant;
pub mod probing;

pub use efc::{ConjugateGradient, Efc, JacobianFreeEfc};
pub use error::{Error, Result};
pub use model::{LinearModel, Linearisation, PixelSampler};
pub use modes::{ActuatorPhaseModes, FourierPhaseModes, ModeMaps, PhaseModes};
pub use perfect::PerfectEstimator;
pub use plant::{ModelPlant, NoiseHook};
pub use probing::{PairwiseProbing, ProbeSet};
