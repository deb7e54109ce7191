//! # optics-core
//!
//! The shared abstractions of snwfc-rs: a [`Grid`] per plane, a complex [`Wavefront`], the
//! [`Operator`] trait for every optic that maps a wavefront to a wavefront (HCIPy-style
//! `forward` / `backward`, backward being the adjoint; [`Element`]s act in place) and the
//! [`System`] that chains them, a unitary zero-padded [`FftPropagator`], a [`MftPropagator`]
//! (Soummer et al. 2007) for any focal sampling, [`FocalPoints`] for the exact field at a few
//! points, Bessel functions, and the robust statistics the paper's contrast uses. Beside the
//! optics, [`atomic`] is the workspace's one crash-safe file writer (the CLI's outputs and the
//! SCC's caches).
//!
//! The wavelength is used, not carried: an [`OpdElement`] is an optical path in metres whose
//! phase `2 pi OPD / lambda` is read at each wavefront's wavelength, and a focal [`Grid`] can be
//! fixed in angle ([`Grid::with_reference_wavelength`]) so that a [`FraunhoferPropagator`]
//! planned per wavelength rescales by `lambda_ref / lambda` (FFT at an integer padding, MFT
//! otherwise).
//!
//! ## Quick start: the PSF of a square pupil
//! ```
//! use optics_core::{Grid, Wavefront, FftPropagator};
//! let pupil = Grid::pupil_across(32).unwrap();
//! let wf = Wavefront::flat(pupil, 1.65e-6).unwrap();
//! let fft = FftPropagator::with_beam_ratio(&pupil, 4.0).unwrap();
//! let psf = fft.intensity(&wf).unwrap();
//! // Unitary: the focal power equals the pupil power.
//! assert!((psf.sum() - wf.power()).abs() < 1e-9 * wf.power());
//! // The peak sits on the optical axis, at index N/2.
//! assert_eq!(fft.output_grid_ref().coord(64), 0.0);
//! ```
//!
//! ## Conventions
//! - Arrays are indexed `[row, col]` = `[y, x]`; columns run along +x and rows along +y (row 0 at
//!   the bottom, as DS9 shows a FITS image).
//! - Pupil coordinates in units of the pupil diameter `D`, focal coordinates in `lambda/D`.
//! - Phase in radians; lengths in metres (nm only in configs and reports). A reflective DM
//!   surface `s` gives the phase `4 pi s / lambda`; the conversions are [`units`]'.
//! - Angles counter-clockwise from +x (degrees in configs, radians inside).
//! - Fourier convention: `F(u, v) = dx du sum E(x, y) exp(-2 pi i (u x + v y))`, unitary for
//!   the FFT ([`propagator`] module docs). With this sign, a pupil phase
//!   `a sin(2 pi (u0 x + v0 y))` puts its `+1` copy at `(u0, v0)` lambda/D.
//! - Contrast = intensity / peak of the matching non-coronagraphic image.

pub mod atomic;
pub mod bandpass;
pub mod bessel;
pub mod detector;
pub mod element;
pub mod error;
pub mod fft;
pub mod fraunhofer;
pub mod grid;
pub mod health;
pub mod mft;
pub mod opd;
pub mod operator;
pub mod points;
pub mod polychromatic;
pub mod propagator;
pub mod screens;
pub mod stats;
pub mod units;
pub mod wavefront;
pub mod zernike;

#[cfg(any(test, feature = "testkit"))]
pub mod testkit;

pub use bandpass::Bandpass;
pub use detector::Detector;
pub use element::{AmplitudeMask, PhaseScreen};
pub use error::{Error, ParamError, ParamName, ParamResult, ParamValue, Result};
pub use fft::{image_size_for_beam_ratio, FftFloat, FftPropagator, FftScratch, Precision};
pub use fraunhofer::FraunhoferPropagator;
pub use grid::{Grid, Plane};
pub use health::{ensure_finite, FiniteCheck};
pub use mft::{MftPropagator, MftScratch};
pub use opd::{OpdElement, Passage};
pub use operator::{Element, Operator, Scratch, System};
pub use points::{disc_points, FocalPoints};
pub use polychromatic::{BroadbandImage, Polychromatic};
pub use screens::{weighted_mean, weighted_rms, PowerLawScreen, RmsBand, Screen};
pub use stats::{mad_sigma, mean, median, robust_sigma, RobustStd};
pub use wavefront::Wavefront;
pub use zernike::{noll_to_nm, ZernikeBasis};

/// Re-exported so downstream crates use the same complex type.
pub use num_complex::Complex64;
