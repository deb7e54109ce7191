//! The GPI APLC of a [`CoronagraphConfig`] (paper section 3): the entrance grid, the pupil,
//! the designed apodizer, the focal mask and the Lyot stop built with the `coronagraph` crate,
//! the section's aberrations (a power-law phase screen minus its first Zernikes, a power-law
//! amplitude screen), and the two contrast images. The pipeline stops with
//! [`optics_core::Error::NonFinite`] naming the stage if a NaN or an infinity appears.

use super::config::CoronagraphConfig;
use crate::error::{Error, Result};
use coronagraph::{lyot_grid_for, Aplc, ApodizerDesign};
use ndarray::{Array2, Zip};
use num_complex::Complex64;
use optics_core::{ensure_finite, AmplitudeMask, Grid, PowerLawScreen, Wavefront, ZernikeBasis};
use pupil::ObstructedAperture;
use std::time::Instant;

/// The built coronagraph of a [`CoronagraphConfig`].
pub struct AplcSetup {
    /// The entrance-pupil grid (one pupil across).
    pub grid: Grid,
    /// The grey entrance pupil.
    pub pupil: Array2<f64>,
    /// The GPI aperture behind it (`None` for the circular pupil).
    pub aperture: Option<ObstructedAperture>,
    /// The apodizer design (`None` for `design = "none"`).
    pub design: Option<ApodizerDesign>,
    /// Wall time of the apodizer design, s.
    pub design_seconds: f64,
    /// The coronagraph.
    pub aplc: Aplc,
}

/// Section 3's aberrations on the entrance grid.
#[derive(Debug, Clone)]
pub struct Aberrations {
    /// The phase screen before the Zernike removal, radians.
    pub raw_phase: Array2<f64>,
    /// The phase after the removal, radians.
    pub phase: Array2<f64>,
    /// The fractional amplitude error `a` (the field is multiplied by `1 + a`).
    pub amplitude: Array2<f64>,
    /// The phase screen's parameters (band, rms in radians).
    pub phase_screen: PowerLawScreen,
}

/// The two contrast images of the subcommand.
#[derive(Debug, Clone)]
pub struct ContrastImages {
    /// Contrast without aberrations.
    pub image: Array2<f64>,
    /// Contrast with the aberrations.
    pub image_aberrated: Array2<f64>,
    /// The normalisation: peak of the unaberrated image without the focal mask.
    pub peak: f64,
    /// Wall time of one APLC image, s.
    pub image_seconds: f64,
    /// The coronagraphic focal-plane field of [`ContrastImages::image`] over the square root
    /// of `peak` (so `|field|^2` is `image` to rounding).
    pub field: Array2<Complex64>,
    /// The field of [`ContrastImages::image_aberrated`], normalised the same way.
    pub field_aberrated: Array2<Complex64>,
}

impl CoronagraphConfig {
    /// The entrance grid, pupil, focal mask, apodizer (designed here) and Lyot stop, and the
    /// coronagraph they make.
    pub fn build(&self) -> Result<AplcSetup> {
        self.validate()?;
        let grid = Grid::pupil_across(self.pupil_pixels)?;
        let ss = self.supersampling.get();
        let c = &self.coronagraph;
        let (pupil_map, aperture) = c.pupil.build(&grid, ss)?;
        let pupil_mask = AmplitudeMask::new(grid, pupil_map.clone())?;
        let fpm = c.focal_mask.build()?;
        let lyot_grid = lyot_grid_for(&grid, self.lyot_pixels.unwrap_or(self.pupil_pixels))?;
        let stop = c.lyot_stop.build(&lyot_grid, aperture.as_ref(), ss)?;
        let t0 = Instant::now();
        let (apodizer, design) = c.apodizer.build(&pupil_mask, &fpm)?;
        let design_seconds = t0.elapsed().as_secs_f64();
        let aplc = Aplc::new(pupil_mask, apodizer, fpm, stop, self.image_size)?
            .with_precision(self.precision.into())?;
        Ok(AplcSetup {
            grid,
            pupil: pupil_map,
            aperture,
            design,
            design_seconds,
            aplc,
        })
    }

    /// The phase screen (its rms from nm of wavefront at the wavelength), minus its first
    /// Zernikes by least squares over the pupil, and the amplitude screen (`seed + 1`).
    pub fn aberrations(&self, setup: &AplcSetup) -> Result<Aberrations> {
        let ab = &self.aberrations;
        let phase_screen = ab.screen(self.phase_rms_rad())?;
        let raw_phase = phase_screen.generate(&setup.grid, &setup.pupil, ab.seed)?;
        ensure_finite("phase screen", &raw_phase)?;
        let phase = if ab.zernikes_removed > 0 {
            let z = ZernikeBasis::new(&setup.grid, ab.zernikes_removed, 0.5)?;
            z.remove(&raw_phase, &setup.pupil, ab.zernikes_removed)?.0
        } else {
            raw_phase.clone()
        };
        ensure_finite("phase after the Zernike removal", &phase)?;
        let amplitude = ab.screen(ab.amplitude_rms)?.generate(
            &setup.grid,
            &setup.pupil,
            ab.seed.wrapping_add(1),
        )?;
        ensure_finite("amplitude screen", &amplitude)?;
        Ok(Aberrations {
            raw_phase,
            phase,
            amplitude,
            phase_screen,
        })
    }

    /// The contrast images without and with `aberrations`, normalised by the peak of the
    /// unaberrated image without the focal mask.
    pub fn images(&self, setup: &AplcSetup, aberrations: &Aberrations) -> Result<ContrastImages> {
        contrast_images(
            &setup.aplc,
            self.wavelength_m.get(),
            &aberrations.phase,
            &aberrations.amplitude,
        )
    }
}

/// The contrast images of `aplc` at `wavelength` without and with a phase (radians) and a
/// fractional amplitude error on the entrance pupil; every stage is checked for NaN and
/// infinities ([`optics_core::Error::NonFinite`] names the first stage that has one).
pub fn contrast_images(
    aplc: &Aplc,
    wavelength: f64,
    phase: &Array2<f64>,
    amplitude: &Array2<f64>,
) -> Result<ContrastImages> {
    ensure_finite("entrance phase", phase)?;
    ensure_finite("entrance amplitude", amplitude)?;
    let star = aplc.entrance(wavelength)?;
    let mut aberrated = star.clone();
    if phase.dim() != star.field().dim() || amplitude.dim() != star.field().dim() {
        return Err(Error::Coronagraph(coronagraph::Error::Geometry {
            context: "aberrations",
            reason: format!(
                "phase {:?} and amplitude {:?} must match the entrance grid {:?}",
                phase.dim(),
                amplitude.dim(),
                star.field().dim()
            ),
        }));
    }
    Zip::from(aberrated.field_mut())
        .and(phase)
        .and(amplitude)
        .for_each(|e, &p, &a| *e *= Complex64::from_polar(1.0 + a, p));
    ensure_finite("aberrated entrance field", aberrated.field())?;
    let peak = aplc.reference_peak(wavelength)?;
    ensure_finite(
        "contrast normalisation (peak without the focal mask)",
        &peak,
    )?;
    if peak <= 0.0 {
        return Err(Error::Coronagraph(coronagraph::Error::Geometry {
            context: "contrast normalisation",
            reason: format!("the peak without the focal mask is {peak}, not > 0"),
        }));
    }
    let n = aplc.image_grid().n();
    let mut scratch = aplc.make_scratch(wavelength)?;
    let mut image = Array2::zeros((n, n));
    let t1 = Instant::now();
    aplc.image_with_scratch(&star, &mut image, &mut scratch)?;
    let image_seconds = t1.elapsed().as_secs_f64();
    let mut image_aberrated = Array2::zeros((n, n));
    aplc.image_with_scratch(&aberrated, &mut image_aberrated, &mut scratch)?;
    image.mapv_inplace(|v| v / peak);
    image_aberrated.mapv_inplace(|v| v / peak);
    ensure_finite("coronagraphic image", &image)?;
    ensure_finite("aberrated coronagraphic image", &image_aberrated)?;
    let mut field = |entrance: &Wavefront, stage: &'static str| -> Result<Array2<Complex64>> {
        let mut out = Wavefront::zeros(*aplc.image_grid(), wavelength)?;
        aplc.focal_field_with_scratch(entrance, &mut out, &mut scratch)?;
        let mut field = out.into_field();
        let scale = 1.0 / peak.sqrt();
        field.mapv_inplace(|e| e * scale);
        ensure_finite(stage, &field)?;
        Ok(field)
    };
    let field_unaberrated = field(&star, "coronagraphic focal field")?;
    let field_aberrated = field(&aberrated, "aberrated coronagraphic focal field")?;
    Ok(ContrastImages {
        image,
        image_aberrated,
        field: field_unaberrated,
        field_aberrated,
        peak,
        image_seconds,
    })
}
