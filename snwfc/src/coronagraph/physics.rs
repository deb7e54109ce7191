//! The GPI APLC of a [`CoronagraphConfig`] (paper section 3): the entrance grid, the pupil,
//! the designed apodizer, the focal mask and the Lyot stop built with the `coronagraph` crate,
//! the section's aberrations (a power-law phase screen minus its first Zernikes, a power-law
//! amplitude screen), and the two contrast images. The pipeline stops with
//! [`optics_core::Error::NonFinite`] naming the stage if a NaN or an infinity appears.

use super::config::CoronagraphConfig;
use crate::error::{Error, Result};
use coronagraph::{lyot_grid_for, Aplc, ApodizerDesign, Vortex, VortexSampling};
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
        let stop = c.build_lyot_stop(&lyot_grid, aperture.as_ref(), ss)?;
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

    /// The vortex coronagraph of `kind = "vortex"`: the table's pupil and Lyot stop (on the
    /// entrance grid) behind a vortex of `[vortex]`'s charge, default sampling
    /// ([`VortexSampling::default`]).
    pub fn build_vortex(&self) -> Result<VortexSetup> {
        self.validate()?;
        let grid = Grid::pupil_across(self.pupil_pixels)?;
        let ss = self.supersampling.get();
        let c = &self.coronagraph;
        let (pupil_map, aperture) = c.pupil.build(&grid, ss)?;
        let pupil_mask = AmplitudeMask::new(grid, pupil_map.clone())?;
        let stop = c.build_lyot_stop(&grid, aperture.as_ref(), ss)?;
        let charge = self.vortex.clone().unwrap_or_default().charge;
        let vortex = Vortex::new(
            pupil_mask,
            charge,
            VortexSampling::default(),
            stop,
            self.image_size,
        )?;
        Ok(VortexSetup {
            grid,
            pupil: pupil_map,
            aperture,
            vortex,
        })
    }

    /// The phase screen (its rms from nm of wavefront at the wavelength), minus its first
    /// Zernikes by least squares over the pupil, and the amplitude screen (`seed + 1`).
    pub fn aberrations(&self, setup: &AplcSetup) -> Result<Aberrations> {
        self.aberrations_on(&setup.grid, &setup.pupil)
    }

    /// [`CoronagraphConfig::aberrations`] on any entrance `grid` and grey `pupil`.
    pub fn aberrations_on(&self, grid: &Grid, pupil: &Array2<f64>) -> Result<Aberrations> {
        let ab = &self.aberrations;
        let phase_screen = ab.screen(self.phase_rms_rad())?;
        let raw_phase = phase_screen.generate(grid, pupil, ab.seed)?;
        ensure_finite("phase screen", &raw_phase)?;
        let phase = if ab.zernikes_removed > 0 {
            let z = ZernikeBasis::new(grid, ab.zernikes_removed, 0.5)?;
            z.remove(&raw_phase, pupil, ab.zernikes_removed)?.0
        } else {
            raw_phase.clone()
        };
        ensure_finite("phase after the Zernike removal", &phase)?;
        let amplitude =
            ab.screen(ab.amplitude_rms)?
                .generate(grid, pupil, ab.seed.wrapping_add(1))?;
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

/// The built vortex coronagraph of a [`CoronagraphConfig`] (`kind = "vortex"`).
pub struct VortexSetup {
    /// The entrance-pupil grid (one pupil across; also the Lyot grid).
    pub grid: Grid,
    /// The grey entrance pupil.
    pub pupil: Array2<f64>,
    /// The GPI aperture behind it (`None` for the other pupils).
    pub aperture: Option<ObstructedAperture>,
    /// The coronagraph.
    pub vortex: Vortex,
}

/// What [`contrast_images`] needs of a coronagraph: the APLC and the vortex alike.
trait Imaging {
    type Scratch;
    fn entrance(&self, wavelength: f64) -> coronagraph::Result<Wavefront>;
    fn reference_peak(&self, wavelength: f64) -> coronagraph::Result<f64>;
    fn image_grid(&self) -> &Grid;
    fn scratch(&self, wavelength: f64) -> coronagraph::Result<Self::Scratch>;
    fn image_into(
        &self,
        e: &Wavefront,
        out: &mut Array2<f64>,
        s: &mut Self::Scratch,
    ) -> coronagraph::Result<()>;
    fn field_into(
        &self,
        e: &Wavefront,
        out: &mut Wavefront,
        s: &mut Self::Scratch,
    ) -> coronagraph::Result<()>;
}

/// One implementation of [`Imaging`] per coronagraph type, by delegation.
macro_rules! imaging {
    ($t:ty, $s:ty) => {
        impl Imaging for $t {
            type Scratch = $s;
            fn entrance(&self, wavelength: f64) -> coronagraph::Result<Wavefront> {
                <$t>::entrance(self, wavelength)
            }
            fn reference_peak(&self, wavelength: f64) -> coronagraph::Result<f64> {
                <$t>::reference_peak(self, wavelength)
            }
            fn image_grid(&self) -> &Grid {
                <$t>::image_grid(self)
            }
            fn scratch(&self, wavelength: f64) -> coronagraph::Result<$s> {
                <$t>::make_scratch(self, wavelength)
            }
            fn image_into(
                &self,
                e: &Wavefront,
                out: &mut Array2<f64>,
                s: &mut $s,
            ) -> coronagraph::Result<()> {
                self.image_with_scratch(e, out, s)
            }
            fn field_into(
                &self,
                e: &Wavefront,
                out: &mut Wavefront,
                s: &mut $s,
            ) -> coronagraph::Result<()> {
                self.focal_field_with_scratch(e, out, s)
            }
        }
    };
}
imaging!(Aplc, coronagraph::AplcScratch);
imaging!(Vortex, coronagraph::VortexScratch);

/// The contrast images of `aplc` at `wavelength` without and with a phase (radians) and a
/// fractional amplitude error on the entrance pupil; every stage is checked for NaN and
/// infinities ([`optics_core::Error::NonFinite`] names the first stage that has one).
pub fn contrast_images(
    aplc: &Aplc,
    wavelength: f64,
    phase: &Array2<f64>,
    amplitude: &Array2<f64>,
) -> Result<ContrastImages> {
    images_of(aplc, wavelength, phase, amplitude)
}

/// [`contrast_images`] of a vortex coronagraph (normalised by its image without the vortex,
/// Lyot stop in place).
pub fn vortex_contrast_images(
    vortex: &Vortex,
    wavelength: f64,
    phase: &Array2<f64>,
    amplitude: &Array2<f64>,
) -> Result<ContrastImages> {
    images_of(vortex, wavelength, phase, amplitude)
}

fn images_of<C: Imaging>(
    aplc: &C,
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
    let mut scratch = aplc.scratch(wavelength)?;
    let mut image = Array2::zeros((n, n));
    let t1 = Instant::now();
    aplc.image_into(&star, &mut image, &mut scratch)?;
    let image_seconds = t1.elapsed().as_secs_f64();
    let mut image_aberrated = Array2::zeros((n, n));
    aplc.image_into(&aberrated, &mut image_aberrated, &mut scratch)?;
    image.mapv_inplace(|v| v / peak);
    image_aberrated.mapv_inplace(|v| v / peak);
    ensure_finite("coronagraphic image", &image)?;
    ensure_finite("aberrated coronagraphic image", &image_aberrated)?;
    let mut field = |entrance: &Wavefront, stage: &'static str| -> Result<Array2<Complex64>> {
        let mut out = Wavefront::zeros(*aplc.image_grid(), wavelength)?;
        aplc.field_into(entrance, &mut out, &mut scratch)?;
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
