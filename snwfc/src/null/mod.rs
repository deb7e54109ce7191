//! Deterministic three-sine-wave speckle nulling (paper section 2.1-2.2, Table 1, Fig. 2, 5a).
//!
//! Three sine waves of eq. 5 sit on the DM: the **spot** (standing in for a super-Nyquist phase
//! plate), the **speckle** (standing in for the speckle that hides a planet at the **point of
//! interest**) and the **anti-speckle**, whose copy around the spot must land on the point of
//! interest with the opposite field. Its frequency and angle follow from geometry
//! ([`anti_speckle_geometry`]: `k_anti = k_speckle - k_spot` exactly); its amplitude starts from
//! eq. 1 or from the exact first-order cancellation of the Jacobi-Anger expansion
//! ([`bessel_amplitude`]); its phase and a fudge factor on the amplitude are then scanned coarse
//! to fine, and beyond the paper's single pass the two scans alternate until the figure of merit
//! stops improving.
//!
//! ## Exact and fast evaluation
//! With the spot and speckle fixed, the pupil field is `base(x) exp(i a sin(theta(x) - phi))`
//! with `theta = 2 pi k_anti . x`. By Jacobi-Anger, `exp(i a sin t) = sum_n J_n(a) e^{i n t}`,
//! so the focal field at any point `u` is
//! `F(u) = sum_n J_n(a) e^{-i n phi} e^{2 pi i n k_anti . o} B(u - n k_anti)`
//! with `B` the DFT of `base` and `o` the origin offset. [`NullEngine`] computes the `B` values
//! once (a direct DFT at a few hundred points, [`optics_core::FocalPoints`]); each scan step then
//! costs a few microseconds, exact to the truncation `|n| <= n_max` (`J_n(a) < 1e-18` there).
//!
//! ## Conventions (reported in every summary)
//! - `origin`: `corner` (the paper's footnote to eq. 4) or `centre`; it changes the physics.
//! - `side`: eq. 5 with y up puts the `+1` copy of a wave at `cpa (cos a, -sin a)`; the point of
//!   interest is the speckle's `+1` copy (`plus`) or its `-1` copy (`minus`). Only one side can
//!   be nulled: on the other the anti-speckle's cross term adds to the speckle.
//! - Contrast: intensity over the peak of the *same* image (paper section 2.1), the peak being
//!   the on-axis intensity `I(0, 0)` (a pixel centre of the FFT image).

mod bandpass;
mod broadband;
mod config;
mod physics;
mod rings;
mod run;
mod summary;

pub use crate::scan::{scan_coarse_to_fine, scan_phase, Scan};
pub use bandpass::{optional_bandpass, BandpassConfig, BANDPASS_BOUNDS};
pub use broadband::BroadbandEngine;
pub use config::{
    pupil_pixels, FigureOfMerit, InitialAmplitude, NullConfig, OriginChoice, ScanConfig, Side,
    SineSpec, Supersampling, BOUNDS, IMAGE_BOUNDS,
};
pub use physics::{
    anti_speckle_geometry, bessel_amplitude, check_band_amplitude, eq1_amplitude,
    jacobi_anger_order, point_of_interest, pupil_optics, Contrasts, NullEngine, NullSetup,
    MAX_ANTI_SPECKLE_RAD, MAX_JACOBI_ANGER_ORDER,
};
pub use rings::{bright_rings, dark_rings};
pub use run::{alternate_scans, run, run_with_progress};
pub use summary::{
    paper_anti_speckle, AntiSpeckle, NullResult, NullSummary, Pass, PointGeometry, StageTimes,
};
