//! Super-Nyquist wavefront control with the self-coherent camera (paper section 3, Fig. 6).
//!
//! GPI pupil x power-law phase screen (40 nm rms in the DM band, -2 PSD, first 21 Zernikes
//! removed) x 1% amplitude errors x 60 nm sine phase plate at `1.1 N_act` cycles per aperture
//! x DM -> APLC (numerically designed apodizer, 5.6 lambda/D occulter, GPI 080m12_04 Lyot stop
//! with the SCC reference hole) -> image -> `I-` -> least squares on the sine/cosine
//! interaction matrix -> DM command -> corrected image -> robust-std contrast in the half dark
//! hole on the far side of the plate's spot.
//!
//! ## Decisions (paper-notes.md, section 3), each a config field
//! - Amplitudes are **wavefront** nm (phase `2 pi nm / lambda`): the 60 nm plate is 0.228 rad,
//!   the 21 nm reference modes 0.080 rad. The plate is eq. 5 with the pupil-centre origin.
//! - "40 nm rms" is the rms of the screen's DM-band part (`rms_band = "dm"`, the first author's
//!   normalisation); the first 21 Noll Zernikes are removed by least squares over the pupil
//!   (the clean equivalent of the paper's fit on images); the amplitude screen is not.
//! - The interaction matrix is calibrated around the entrance field with the plate **and the
//!   static aberrations** (`calibrate_with_aberrations = true`, the default): a daytime
//!   calibration on the instrument sees its static aberrations, and the SCC reference is
//!   starlight diffracted by the focal mask, which the aberrations change (paper-notes.md). At
//!   the paper's size the unaberrated calibration gains about 2x, the aberrated one about 3x
//!   (seed 1). `false` calibrates around the unaberrated pupil with the plate.
//! - The control region leaves out the plate's spot (`spot_exclusion_lambda_d`, as the contrast
//!   does) and the modes whose copy falls there; without the plate, the modes inside the mask.
//! - Contrast: the science image with the reference hole closed, normalised to the peak of the
//!   unaberrated image without the focal mask (apodizer and stop in place, hole closed); the
//!   robust std is Tukey's biweight (IDL `ROBUST_SIGMA`) by default, `"mad"` otherwise.
//!   Both readings of the paper's "raw contrast" are reported: with the plate (the headline)
//!   and the same region without the plate.
//! - The least squares: Tikhonov with `alpha = 1e-3` of the largest eigenvalue of `R^T R` (the
//!   default: gain 3.9 at seed 1), or truncated eigenvalues below `rcond` of the largest
//!   (Gerard's `pinv(rcond=1e-4)`: gain 3.0 at seed 1).

pub mod budget;
mod config;
mod physics;
mod run;
mod summary;

pub use config::{
    AberrationConfig, CacheConfig, ContrastEstimator, ControlConfig, DarkHoleConfig, DarkHoleSide,
    DmKind, FieldEstimator, HoleConfig, PhotonNoiseConfig, PlateConfig, RegularisationChoice,
    SccConfig, SweepConfig, Weighting, BOUNDS, CALIBRATION_FINGERPRINT, CALIBRATION_VERSION,
    SCC_BOUNDS,
};
pub use physics::{aberrations, pupil_optics, science_image, setup, Setup};
pub use run::{run, run_with_fields, CorrectionStep, NoProgress, Progress};
pub use summary::{
    ComplexFields, DarkHoleSummary, HoleSummary, IterationContrast, SccRun, SccSummary,
    SidebandSummary, StepTimes,
};
