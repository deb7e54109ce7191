//! # snwfc
//!
//! The paper's three experiments composed from the lower crates:
//! [`null`] (deterministic three-sine-wave speckle nulling, section 2.1-2.2, Table 1),
//! [`lab`] (the NRC bench in simulation, section 2.3) and [`super_nyquist`] (super-Nyquist
//! wavefront control with the self-coherent camera behind a GPI-like APLC, section 3).
//!
//! ```no_run
//! let result = snwfc::null::run(&snwfc::null::NullConfig::airy_ring()).unwrap();
//! println!("final contrast {:e}", result.summary.final_contrast.pixel);
//! ```

pub mod error;
pub mod lab;
pub mod memory;
pub mod null;
pub mod psf;
pub mod reproduce;
pub mod super_nyquist;

pub use error::{Error, Result};
