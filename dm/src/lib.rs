//! # dm
//!
//! Deformable mirrors: the sine waves of the paper's eq. 5 and sets of them as phase elements
//! ([`sine`]); Fourier sine/cosine mode sets for the SCC interaction matrix ([`modes`]); actuator
//! DMs with influence functions, such as the 11x11 ALPAO DM97 of the lab and a 32x32 DM
//! ([`actuator`]), and the Fourier modes as such a DM samples them ([`actuator_modes`]). Each is also a wavelength-aware phase element with an adjoint ([`opd`]).
//!
//! ```
//! use dm::{SineWave, SineWaveSet, Origin};
//! use optics_core::Grid;
//! let spot = SineWave::new(0.13, 1.0, 4.0, 0.0).unwrap();
//! let set = SineWaveSet::new(vec![spot], Origin::Corner);
//! let phase = set.phase_map(&Grid::pupil_across(64).unwrap()).unwrap();
//! assert!(phase.iter().all(|p| p.abs() <= 0.13 + 1e-12));
//! ```
//!
//! ## Conventions
//! Phase in radians, angles counter-clockwise from +x, x along columns and y along rows (up).
//! A reflective DM surface `s` (metres) gives the wavefront phase `4 pi s / lambda`.

pub mod actuator;
pub mod actuator_modes;
pub mod error;
pub mod modes;
pub mod opd;
pub mod sine;
pub mod synthesis;

pub use actuator::{fit_sines, ActuatorDm, ActuatorDmConfig, SineFit, StrokePolicy, StrokeReport};
pub use actuator_modes::{ActuatorModes, CommandSynthesis};
pub use error::{Error, Result};
pub use sine::{Origin, SineWave, SineWaveSet};

pub use modes::{FourierMode, FourierModeSet, Quadrature};
pub use opd::ModalPhase;
/// Wavefront phase (radians) of a reflective surface displacement `surface` (metres) at
/// `wavelength` (metres): `4 pi s / lambda` (reflection doubles the path), the one conversion
/// of [`optics_core::units`].
pub use optics_core::units::surface_to_phase;
pub use synthesis::ModeSynthesis;
