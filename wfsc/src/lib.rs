//! # wfsc
//!
//! Model-based wavefront sensing and control for a coronagraph's dark hole.

pub mod error;
pub mod model;
pub mod modes;

pub use error::{Error, Result};
pub use model::{LinearModel, Linearisation};
pub use modes::{ActuatorPhaseModes, FourierPhaseModes, ModeMaps, PhaseModes};
