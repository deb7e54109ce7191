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
pub use model::{LinearModel, Linearisation};
pub use modes::{ActuatorPhaseModes, FourierPhaseModes, ModeMaps, PhaseModes};
pub use perfect::PerfectEstimator;
pub use plant::{ModelPlant, NoiseHook};
pub use probing::{PairwiseProbing, ProbeSet};
