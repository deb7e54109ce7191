//! # coronagraph
//!
//! The apodized pupil Lyot coronagraph (APLC) of the paper's section 3 ("We used the GPI
//! aperture and apodized Lyot coronagraph (APLC) design"), for any pupil and any occulting disk:
//! - [`kernel`]: the one Lyot kernel (Babinet / semi-analytic MFT, Soummer et al. 2007) behind
//!   the [`FocalMask`] trait, shared by the APLC and the SCC camera (crate `scc`);
//! - [`FocalPlaneMask`]: a hard-edged occulting disk sampled for MFTs (GPI H: 5.6 lambda/D);
//! - [`design_apodizer`]: the apodizer as the eigenfunction of pupil -> mask -> pupil with the
//!   largest eigenvalue (Soummer, Aime & Falloon 2003), by an exact faer eigen-solve;
//! - [`LyotStop`]: any stop on a Lyot grid that may exceed the pupil (SCC hole);
//! - [`Aplc`]: the semi-analytic propagation (Soummer et al. 2007), the Lyot-plane field of any
//!   entrance field, the image through one FFT;
//! - [`Vortex`]: the vortex coronagraph of even charge (2, 4, 6) by the multi-scale Fourier
//!   method ([`VortexMask`]), the second coronagraph behind the same operator model;
//! - [`Fqpm`]: the four-quadrant phase mask coronagraph (Rouan et al. 2000) on the vortex's
//!   multi-scale machinery (the mask `sign(u) sign(v)` instead of `exp(i l theta)`);
//! - [`Coronagraph`]: the trait every kind implements above [`optics_core::Operator`] (kind
//!   name, pupil, Lyot grid and stop, reference peak, Lyot-plane field and its adjoint), so
//!   the SCC camera and the instrument take any kind: [`Aplc`] (`"aplc"`, or `"lyot"` with a
//!   clear apodizer; Lyot grid: the stop's, possibly larger than the entrance grid),
//!   [`Vortex`] (`"vortex"`), [`Fqpm`] (`"fqpm"`) and [`PerfectCoronagraph`] (`"perfect"`, no
//!   stop), the last three with the entrance grid as Lyot grid;
//! - [`BroadbandCoronagraph`]: the APLC and the vortex over a band, one operator per
//!   wavelength ([`Channel`]), the occulting disk fixed in angle, the image on one focal grid
//!   fixed in angle (optics-core's `Polychromatic` convention);
//! - [`PerfectCoronagraph`]: the ideal reference;
//! - [`contrast`]: radial profiles and annulus means of normalised images.
//!
//! ## Quick start: an APLC on a small obscured pupil
//! ```
//! use coronagraph::{design_apodizer, Aplc, DesignCriterion, FocalPlaneMask, LyotStop};
//! use optics_core::{AmplitudeMask, Grid};
//! let grid = Grid::pupil_across(48).unwrap();
//! let pupil = AmplitudeMask::new(grid, pupil::gpi::pupil(&grid, 2).unwrap()).unwrap();
//! let fpm = FocalPlaneMask::occulting_disk(4.0, 3.0).unwrap();
//! let criterion = DesignCriterion::MaxPeakThroughput { candidates: 4 };
//! let design = design_apodizer(&pupil, &fpm, criterion, 3).unwrap();
//! assert!(design.eigenvalue > 0.5 && design.eigenvalue < 1.0);
//! let stop = LyotStop::gpi_080m12_04(&grid, 2).unwrap();
//! let aplc = Aplc::new(pupil, design.apodizer, fpm, stop, 4 * 48).unwrap();
//! let star = aplc.image(&aplc.entrance(1.65e-6).unwrap()).unwrap();
//! let peak = aplc.reference_peak(1.65e-6).unwrap();
//! assert!(star.iter().cloned().fold(0.0, f64::max) < 0.1 * peak);
//! ```
//!
//! ## Conventions
//! Pupil-plane lengths in units of D, focal in lambda/D, arrays `[row (y), col (x)]` with y up
//! (optics-core). The propagation convention is optics-core's (`F = dx du sum E exp(-2 pi i u
//! x)`), so the MFT and the zero-padded FFT agree sample for sample. Contrast = intensity / the
//! peak of the image with the focal mask removed ([`Aplc::reference_peak`]).

pub mod aplc;
pub mod apodizer;
pub mod broadband;
pub mod contrast;
pub mod error;
pub mod fpm;
pub mod fqpm;
pub mod interface;
pub mod kernel;
pub mod lyot;
pub mod memory;
pub mod perfect;
pub mod vortex;

pub use aplc::{lyot_grid_for, Aplc, AplcScratch};
pub use apodizer::{
    design_apodizer, Apodizer, ApodizerDesign, DesignCriterion, NEGATIVE_LOBE_TOLERANCE,
};
pub use broadband::{BroadbandCoronagraph, Channel, ChannelScratch};
pub use contrast::{annulus_mean, annulus_values, radial_profile, RadialBin};
pub use error::{Error, Result};
pub use fpm::{FocalPlaneMask, EDGE_SUPERSAMPLING};
pub use fqpm::{Fqpm, FqpmScratch};
pub use interface::Coronagraph;
pub use kernel::{FocalMask, LyotKernel, LyotKernelScratch};
pub use lyot::LyotStop;
pub use perfect::PerfectCoronagraph;
pub use vortex::{Vortex, VortexMask, VortexMaskScratch, VortexSampling, VortexScratch};
