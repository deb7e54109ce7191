//! # snwfc
//!
//! The paper's three experiments composed from the lower crates:
//! [`null`] (deterministic three-sine-wave speckle nulling, section 2.1-2.2, Table 1),
//! [`lab`] (the NRC bench in simulation, section 2.3) and [`super_nyquist`] (super-Nyquist
//! wavefront control with the self-coherent camera behind a GPI-like APLC, section 3), and
//! [`psf`] (the image of a pupil with sine waves of eq. 5), [`coronagraph`] (the GPI pupil and
//! APLC of section 3 with its aberrations and contrast images) and [`slopes`] (the expected
//! Shack-Hartmann slopes of eq. 4). Each experiment is a folder of `config` (the typed serde
//! config, its presets and validation), `physics` (the optics and the measurement), `run` (the
//! loop or scan) and `summary` (what it reports); [`scan`] is the coarse-to-fine scan of
//! section 2.1-2.2 that `null` and `lab` share. The configs are the one config layer: the
//! `[coronagraph]` table ([`coronagraph::AplcConfig`]) is shared by `coronagraph` and
//! `super_nyquist`, and every numeric field's bound is declared once ([`bounds`]; the fields of type
//! [`bounded::Real`] and [`bounded::Int`] are checked against it at parse time).
//!
//! [`instrument`] is the optical train as typed data (entrance, DMs, any
//! [`::coronagraph::Coronagraph`], camera): [`instrument::Instrument::at`] builds the
//! `System` of one wavelength once, and a band is the weighted sum over the same Systems. The
//! `psf` and `coronagraph` experiments image through it; the coronagraph kinds come from one
//! registry ([`coronagraph::KINDS`]).
//!
//! ```no_run
//! let result = snwfc::null::run(&snwfc::null::NullConfig::airy_ring()).unwrap();
//! println!("final contrast {:e}", result.summary.final_contrast.pixel);
//! ```

pub mod bounded;
pub mod bounds;
pub mod coronagraph;
pub mod error;
pub mod instrument;
pub mod lab;
pub mod memory;
pub mod null;
pub mod progress;
pub mod psf;
pub mod quantities;
pub mod reproduce;
pub mod scan;
pub mod slopes;
pub mod super_nyquist;

pub use error::{Error, Result};
pub use progress::{NoProgress, Progress};
