//! The `snwfc coronagraph` experiment (paper section 3: "We used the GPI aperture and apodized
//! Lyot coronagraph (APLC) design"): the GPI pupil and APLC, the section's aberrations and the
//! two contrast images, from `configs/gpi-aplc.toml`; beyond the paper (its conclusion: "using
//! a segmented pupil, using different coronagraphs"), the segmented pupils (ELT, TMT, Keck,
//! GMT, each with a Lyot stop from its own geometry) and a vortex coronagraph (`kind =
//! "vortex"`, `configs/gpi-vortex.toml`).
//!
//! - [`config`]: the typed configuration and the paper's preset
//!   ([`CoronagraphConfig::gpi_paper`]); [`AplcConfig`] is the `[coronagraph]` table that the
//!   SCC experiment ([`crate::super_nyquist`]) shares, validated by the one
//!   [`AplcConfig::validate`];
//! - `aplc`: that table's bounds, validation and the elements it builds (pupil, occulting
//!   disk, designed apodizer, Lyot stop) with the `coronagraph` crate;
//! - `validate`: every field's declared bound ([`BOUNDS`]) and the checks;
//! - `physics`: the built coronagraph ([`AplcSetup`]), the aberrations and the images;
//! - `broadband`: the `[bandpass]` run: the coronagraph over the band
//!   ([`coronagraph::BroadbandCoronagraph`]), the broadband images and each wavelength's;
//! - [`registry`]: the one table from a config `kind` to its constructor (`Box<dyn
//!   Coronagraph>`, and its broadband coronagraph);
//! - `run`: the experiment through the [`crate::instrument::Instrument`] and its band path
//!   ([`CoronagraphConfig::run_instrument`]);
//! - `memory`: the peak-memory estimate.

pub mod config;

mod aplc;
mod broadband;
pub(crate) mod memory;
mod physics;
pub mod registry;
mod run;
mod validate;

pub use aplc::{
    lyot_outer_bound, APLC_MASK_BOUNDS, APLC_STOP_BOUNDS, DEFAULT_SEGMENTED_MARGINS,
    SEGMENTED_STOP_BOUNDS,
};
pub use broadband::{
    aplc_broadband, broadband_contrast, vortex_broadband, BroadbandContrast, WavelengthContrast,
};
pub use config::{
    AberrationConfig, AplcConfig, ApodizerConfig, ApodizerKind, ContrastConfig, CoronagraphConfig,
    CoronagraphKind, Criterion, FloatPrecision, FocalMaskConfig, LyotStopConfig, LyotStopKind,
    PupilKind, RmsBandChoice, VortexConfig,
};
pub use physics::{
    contrast_images, vortex_contrast_images, Aberrations, AplcSetup, ContrastImages, VortexSetup,
};
pub use registry::{entry, kind_entry, CoronagraphParts, KindEntry, KindOptions, KINDS};
pub use run::{
    coronagraph_instrument, entrance_aberration, instrument_broadband_contrast,
    instrument_contrast_images, CoronagraphRun,
};
pub use validate::{
    validate_kind, ABERRATION_BOUNDS, BOUNDS, TOP_BOUNDS, VORTEX_BOUNDS, VORTEX_MIN_PUPIL_PIXELS,
};
