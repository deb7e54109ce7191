//! The `[bandpass]` run of `snwfc coronagraph` (the paper's conclusion: "performance in
//! polychromatic light"): the APLC or the vortex of the config over its band
//! ([`BroadbandCoronagraph`]: the occulting disk fixed in angle, the apodizer and the Lyot stop
//! achromatic, the ideal vortex scale-free, every image on one focal grid fixed in angle,
//! `lambda_ref/D` at `wavelength_m`), and section 3's aberrations as an OPD: the phase
//! screen's radians are at `lambda_ref`, so at `lambda` the phase is `phi lambda_ref / lambda`;
//! the fractional amplitude error is achromatic.
//!
//! The broadband contrast is `sum_k w_k I_k` over the peak of the same sum with the focal mask
//! removed (unaberrated); each wavelength's contrast is `I_k` over its own peak without the
//! mask.

use super::physics::{Aberrations, AplcSetup, VortexSetup};
use crate::error::Result;
use coronagraph::{annulus_mean, BroadbandCoronagraph};
use ndarray::{Array2, Zip};
use num_complex::Complex64;
use optics_core::{ensure_finite, Bandpass, Wavefront};
use serde::Serialize;

/// One wavelength's numbers (`bandpass.per_wavelength` in summary.json).
#[derive(Debug, Clone, Serialize)]
pub struct WavelengthContrast {
    /// The wavelength, m.
    pub wavelength_m: f64,
    /// Its weight in the band (the weights sum to 1).
    pub weight: f64,
    /// The peak of its image without the focal mask (energy per fixed detector pixel).
    pub reference_peak: f64,
    /// Mean contrast in 5-15 lambda_ref/D over its own peak, no aberrations.
    pub mean_contrast_5_15: f64,
    /// Mean contrast in 19-51 lambda_ref/D, no aberrations.
    pub mean_contrast_19_51: f64,
    /// Mean contrast in 5-15 lambda_ref/D with the aberrations.
    pub mean_contrast_5_15_aberrated: f64,
    /// Mean contrast in 19-51 lambda_ref/D with the aberrations.
    pub mean_contrast_19_51_aberrated: f64,
}

/// The broadband images of a `[bandpass]` run.
#[derive(Debug, Clone)]
pub struct BroadbandContrast {
    /// The band.
    pub bandpass: Bandpass,
    /// Broadband contrast without aberrations.
    pub image: Array2<f64>,
    /// Broadband contrast with the aberrations.
    pub image_aberrated: Array2<f64>,
    /// The normalisation: peak of the broadband image without the focal mask.
    pub peak: f64,
    /// Each wavelength's image over [`BroadbandContrast::peak`], unweighted (their weighted
    /// sum is [`BroadbandContrast::image`]).
    pub cube: Vec<Array2<f64>>,
    /// The same with the aberrations.
    pub cube_aberrated: Vec<Array2<f64>>,
    /// Each wavelength's numbers.
    pub per_wavelength: Vec<WavelengthContrast>,
}

/// The broadband contrast images of `bb` without and with `aberrations` (module docs).
pub fn broadband_contrast(
    bb: &BroadbandCoronagraph,
    aberrations: &Aberrations,
) -> Result<BroadbandContrast> {
    let (phase, amplitude) = (&aberrations.phase, &aberrations.amplitude);
    ensure_finite("entrance phase", phase)?;
    ensure_finite("entrance amplitude", amplitude)?;
    let centre = bb.bandpass().centre();
    let aberrated = |k: usize, lambda: f64| -> coronagraph::Result<Wavefront> {
        let mut e = bb.entrance(k)?;
        let s = optics_core::units::phase_scale(centre, lambda);
        Zip::from(e.field_mut())
            .and(phase)
            .and(amplitude)
            .for_each(|e, &p, &a| *e *= Complex64::from_polar(1.0 + a, p * s));
        Ok(e)
    };
    let reference = bb.reference()?;
    let peak = reference.image.iter().fold(0.0, |a: f64, v| a.max(*v));
    ensure_finite("broadband contrast normalisation", &peak)?;
    let star = bb.intensity(|k, _| bb.entrance(k))?;
    let ab = bb.intensity(aberrated)?;
    let grid = *bb.focal_grid();
    let per_wavelength = bb
        .bandpass()
        .samples()
        .enumerate()
        .map(|(k, (wavelength_m, weight))| {
            let p = reference.per_wavelength[k]
                .iter()
                .fold(0.0, |a: f64, v| a.max(*v));
            let (i, a) = (&star.per_wavelength[k], &ab.per_wavelength[k]);
            WavelengthContrast {
                wavelength_m,
                weight,
                reference_peak: p,
                mean_contrast_5_15: annulus_mean(i, &grid, p, 5.0, 15.0),
                mean_contrast_19_51: annulus_mean(i, &grid, p, 19.0, 51.0),
                mean_contrast_5_15_aberrated: annulus_mean(a, &grid, p, 5.0, 15.0),
                mean_contrast_19_51_aberrated: annulus_mean(a, &grid, p, 19.0, 51.0),
            }
        })
        .collect();
    let norm = |v: Array2<f64>| v.mapv(|x| x / peak);
    let out = BroadbandContrast {
        bandpass: bb.bandpass().clone(),
        image: norm(star.image),
        image_aberrated: norm(ab.image),
        peak,
        cube: star.per_wavelength.into_iter().map(norm).collect(),
        cube_aberrated: ab.per_wavelength.into_iter().map(norm).collect(),
        per_wavelength,
    };
    ensure_finite("broadband coronagraphic image", &out.image)?;
    ensure_finite(
        "aberrated broadband coronagraphic image",
        &out.image_aberrated,
    )?;
    Ok(out)
}

/// The APLC of `setup` over `bandpass` and its broadband images (consumes the setup's APLC).
pub fn aplc_broadband(
    setup: AplcSetup,
    bandpass: Bandpass,
    aberrations: &Aberrations,
) -> Result<BroadbandContrast> {
    let bb = BroadbandCoronagraph::aplc(setup.aplc, bandpass)?;
    broadband_contrast(&bb, aberrations)
}

/// The vortex of `setup` over `bandpass` and its broadband images.
pub fn vortex_broadband(
    setup: VortexSetup,
    bandpass: Bandpass,
    aberrations: &Aberrations,
) -> Result<BroadbandContrast> {
    let bb = BroadbandCoronagraph::vortex(setup.vortex, bandpass)?;
    broadband_contrast(&bb, aberrations)
}
