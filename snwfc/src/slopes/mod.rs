//! `snwfc slopes`: the expected Shack-Hartmann slopes (eq. 4) of any set of sine waves
//! (eq. 5), the closed form and the numeric one on an edge lattice (paper section 2.3). The
//! configuration, its bounds and the sensor it builds are in `config`; the binary writes the
//! outputs.

mod config;

pub use config::{SlopesConfig, SlopesSetup, Used, BOUNDS};
