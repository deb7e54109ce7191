//! # scc
//!
//! The self-coherent camera (Baudoz et al. 2006; Mazoyer et al. 2014) as used by the paper's
//! section 3 for super-Nyquist wavefront control:
//! - [`geometry`]: the off-axis reference hole in the Lyot stop (Mazoyer's `epsilon0 > 1.5 D`,
//!   `D_R < 1.22 sqrt(2) / N_act D`) and the MTF side lobe, with the check that the image's
//!   sampling holds it ([`SidebandReport::wraps`]);
//! - [`model`]: the camera, a coronagraph plus the reference hole, as a linear map from the
//!   entrance field to two small Lyot-plane windows, and the SCC image: the APLC by its
//!   Babinet kernel ([`SccModel::new`]), any [`coronagraph::Coronagraph`] (vortex, FQPM...)
//!   by its full Lyot-plane field ([`SccModel::with_coronagraph`], [`padded_for_hole`]);
//! - [`extract`]: `I-` extraction (FFT, side-lobe mask, inverse FFT), full and partial;
//! - [`region`]: half dark holes (either side of the star or of the super-Nyquist spot) and the
//!   paper's robust-std contrast;
//! - [`calibration`]: the interaction matrix of sine/cosine DM modes by the exact linear
//!   response, its regularised least squares (the `control` crate's, through faer), the
//!   correction;
//! - [`perfect`]: the perfect estimator of the error budget, the true science field at the
//!   dark-hole pixels in place of `I-`;
//! - [`broadband`]: the camera in broadband light (one model per wavelength, the detector
//!   image on a grid fixed in angle), the side-lobe separation condition over a band and the
//!   broadband interaction matrix;
//! - [`cache`]: the calibration saved keyed by a BLAKE3 of the configuration, verified by a
//!   checksum of its contents.
//!
//! ## Architecture note
//! `coronagraph -> scc`: the SCC camera is a coronagraph plus the reference hole, and keeps
//! only the two Lyot-plane windows the SCC needs (pupil and reference hole): for the
//! `coronagraph::Aplc` through its one Lyot kernel and the hole's own MFTs, for any other
//! kind through the `coronagraph::Coronagraph` trait's Lyot-plane access and its adjoint.
//!
//! ## Quick start: a classical Lyot coronagraph with an SCC on a small clear pupil
//! ```
//! use scc::{classical_lyot, ReferenceHole, SccModel};
//! use optics_core::{AmplitudeMask, Grid};
//! let grid = Grid::pupil_across(32).unwrap();
//! let pupil = pupil::circular_pupil(&grid, 4).unwrap();
//! let stop = pupil.mapv(|t| if t > 0.999 { 1.0 } else { 0.0 });
//! let pupil = AmplitudeMask::new(grid, pupil).unwrap();
//! let coronagraph = classical_lyot(pupil, stop, 4.0, 2.0, 8, 6 * 32).unwrap();
//! let hole = ReferenceHole::new(1.6, 0.1, 0.0).unwrap();
//! let model = SccModel::new(coronagraph, hole, 1.65e-6, None).unwrap();
//! assert!(!model.sideband().wraps);
//! let image = model.image(&model.entrance(), true).unwrap();
//! assert!(image.iter().all(|v| v.is_finite()));
//! ```
//!
//! ## Conventions
//! optics-core's: arrays `[row (y), col (x)]` with y up, pupil lengths in D, focal in lambda/D,
//! `F = dx du sum E exp(-2 pi i u x)`; phases in radians (wavefront), the DM command a
//! wavefront phase. rustfft's unnormalised transforms for the image's transfer function.

pub mod broadband;
pub mod cache;
pub mod calibration;
pub mod error;
pub mod extract;
pub mod fourier;
pub mod geometry;
pub mod model;
pub mod operator;
pub mod perfect;
pub mod region;

pub use broadband::calibration::{BroadbandResponse, BroadbandResponseScratch};
pub use broadband::{minimum_separation_d, BroadbandScc, BroadbandScratch};
pub use cache::{CacheKey, CacheStatus};
pub use calibration::{
    interaction_matrix_by_differences, reference_weights, Calibration, LinearResponse,
};
/// The `control` crate's types the calibration is built from, re-exported for its callers.
pub use control::{InteractionMatrix, Method, Reconstructor, ReconstructorF32, Regularisation};
/// The DM command's synthesis lives with the modes, in the `dm` crate.
pub use dm::ModeSynthesis;
pub use error::{Error, Result};
pub use extract::{Extractor, MeasureScratch};
pub use geometry::{ReferenceHole, SidebandReport};
pub use model::{
    classical_lyot, lyot_side_for_hole, pad_to_side, padded_for_hole, ImageScratch, SccCoronagraph,
    SccModel,
};
pub use operator::SccOperatorScratch;
pub use operator::ScienceCamera;
pub use perfect::{TrueField, TrueFieldScratch};
pub use region::{contrast, mean_contrast, HalfDarkHole, Region};
