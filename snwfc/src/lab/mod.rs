//! The NRC laboratory bench in simulation (paper section 2.3, eq. 4-5, Fig. 4, Fig. 5b).
//!
//! The bench: a 655 nm monochromatic source, the 11 x 11 ALPAO DM with 97 actuators in a
//! circular pupil ([`dm::ActuatorDm`]), a Shack-Hartmann of which 29 subapertures across are
//! used ([`wfs::ShackHartmann`]), and a science camera with photon, read, dark and background
//! noise ([`optics_core::Detector`]). The experiment is the deterministic nulling of
//! [`crate::null`] done the lab's way:
//!
//! 1. the sine waves go to the DM through the closed loop ([`wfs::ClosedLoop`]): target slopes
//!    are the eq. 4 closed form of the requested waves, reference slopes come from the flat DM;
//! 2. with spot + speckle on the DM, the anti-speckle's frequency and angle follow from geometry
//!    ([`crate::null::anti_speckle_geometry`]) and its amplitude from the exact first-order
//!    cancellation ([`crate::null::bessel_amplitude`]) of the amplitudes the loop *achieved*
//!    (eq. 1 with `f = 1` is the paper's rough estimate of the same quantity; the notes show that
//!    eq. 1 as printed cannot give Table 1's values);
//! 3. the anti-speckle phase is scanned coarse to fine; every trial phase is written through the
//!    loop, and the figure of merit is the **noisy** camera pixel nearest the point of interest,
//!    in contrast units (over the peak of the same image, as in the paper);
//! 4. the scan stops after the phase iteration (scan level) whose best value reaches the noise
//!    floor (`floor_factor` times the model's floor), like the lab "after two phase iterations we
//!    reached the SC detector noise floor ... and so we did not do any amplitude iterations";
//!    if the phase iterations end above the floor, amplitude iterations (the fudge factor of
//!    eq. 1, coarse to fine in `[fudge_min, fudge_max]` at the best phase) follow, with the same
//!    stopping rule.
//!
//! ## The 88 nm
//! We read the paper's anti-speckle amplitude "88 nm" as **wavefront** (optical path): at 655 nm
//! it is `2 pi 88 / 655 = 0.844` rad of phase, close to the exact cancellation amplitude
//! (0.883 rad for Table 1's 0.13 and 0.064 rad), whereas 88 nm of DM *surface* would be
//! 1.69 rad of phase (reflection doubles), twice what any reading of the nulling needs. Reports
//! give `amplitude_nm` (wavefront) and `amplitude_surface_nm` (half of it).
//!
//! ## Calibration of the noise floor (stated honestly)
//! The paper does not give the camera's flux, read noise or background. The defaults
//! (8e5 photo-electrons per exposure, 10 e- read noise, 20 e- background per pixel, a master
//! dark of 10 frames, 4 pixels per lambda/D) are **chosen** so the model's noise floor is of
//! the paper's order, `sigma / peak ~ 4.7e-4` per pixel (the peak of the three-wave image, `J0(a)^2` of each wave below the clear PSF) against the paper's final contrast
//! 5.6e-4: a calibration of the model to the paper, not a prediction. What the simulation then
//! tests is the rest: that the closed loop writes the waves faithfully enough, and the noisy
//! scan reaches that floor at the point of interest within a few phase iterations.
//!
//! ## Conventions
//! Everything in [`crate::null`]'s conventions (origin of eq. 5, `+1` copy at
//! `cpa (cos a, -sin a)`, y up). The sensor, DM and camera share one pupil of diameter D.

mod broadband;
mod config;
mod memory;
pub(crate) mod physics;
mod run;
mod summary;

pub use config::{
    CameraConfig, DmConfig, LabConfig, LabScanConfig, LoopSection, RegularisationKind, UsedRule,
    WfsConfig, BOUNDS,
};
pub use memory::LabBand;
pub use physics::{build_loop, noiseless_curves};
pub use run::{run, run_with_progress};
pub use summary::{
    AntiSpeckleSummary, LabContrast, LabCubes, LabResult, LabSummary, LoopSummary, NamedCurve,
    PerWave, ScanPoint,
};
