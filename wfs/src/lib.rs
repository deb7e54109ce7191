//! # wfs
//!
//! Shack-Hartmann wavefront sensing for the paper's lab bench (Gerard & Marois 2016, section
//! 2.3): subaperture geometry after the footnote to eq. 4, slopes per eq. 4 in closed form for
//! the sine waves of eq. 5 and numerically for any sampled phase ([`shack_hartmann`]), a lenslet
//! imaging model with centre-of-gravity centroiding, photon and read noise ([`lenslet`]), and
//! the closed loop: interaction matrix by poking, the `control` crate's truncated-SVD or
//! Tikhonov reconstructor and integrator ([`mod@control`]).
//!
//! ## Quick start: a sine wave's expected slopes, closed form against numeric
//! ```
//! use dm::{Origin, SineWave, SineWaveSet};
//! use wfs::{EdgeLattice, EdgeRule, ShackHartmann};
//! let sensor = ShackHartmann::lab(); // 29 across, half-illuminated subapertures used
//! let set = SineWaveSet::new(vec![SineWave::new(0.1, 28.7, 2.95, 0.0).unwrap()], Origin::Corner);
//! let closed = sensor.closed_form_slopes(&set);
//! let lattice = EdgeLattice::new(8, EdgeRule::Simpson).unwrap();
//! let numeric = sensor.numeric_slopes(&lattice, &sensor.sample_sine_set(&lattice, &set)).unwrap();
//! let err = closed.x.iter().zip(&numeric.x).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
//! assert!(err < 1e-6 * closed.rms());
//! ```
//!
//! ## Conventions
//! - Sensor coordinates are the footnote's: units of D, origin at the lower-left corner of the
//!   lower-left subaperture, `(D, D)` at the upper-right corner, x along columns, y up.
//! - Slopes are the mean phase gradient over a subaperture, radians of phase per D.
//! - A reflective DM surface `s` gives the phase `4 pi s / lambda`; commands are metres of
//!   surface.

pub mod control;
pub mod error;
pub mod lenslet;
pub mod shack_hartmann;

pub use self::control::{ClosedLoop, DmOnSensor, LabPlant, LoopConfig, LoopReport, SlopeEstimate};
/// The `control` crate's types the loop is built from, re-exported for its callers.
pub use ::control::{InteractionMatrix, Method, Reconstructor, Regularisation};
pub use error::{Error, Result};
pub use lenslet::{LensletImager, LensletNoise};
pub use shack_hartmann::{EdgeLattice, EdgeRule, ShackHartmann, Slopes, UsedCriterion};
