//! The `snwfc coronagraph` experiment through the [`Instrument`]: the coronagraph of the config's
//! kind from the registry ([`super::registry`]), the entrance pupil, section 3's aberrations as
//! an [`EntranceAberration`] (the phase screen in radians at `wavelength_m`, the fractional
//! amplitude error achromatic), and the images by the one band path ([`crate::instrument::Band`]):
//! at `wavelength_m` (the two contrast images and their complex fields) and, with a
//! `[bandpass]`, over the band through the kind's broadband coronagraph.

use super::broadband::{BroadbandContrast, WavelengthContrast};
use super::config::CoronagraphConfig;
use super::physics::{Aberrations, ContrastImages};
use super::registry::{entry, CoronagraphParts};
use crate::error::{config_error, Error, Result};
use crate::instrument::{Camera, CoronagraphOptics, EntranceAberration, Instrument};
use coronagraph::{annulus_mean, Coronagraph};
use ndarray::Array2;
use optics_core::{ensure_finite, AmplitudeMask, Bandpass, Wavefront};
use std::time::Instant;

/// Everything the experiment computes before its outputs are written.
pub struct CoronagraphRun {
    /// What the coronagraph was built from (pupil, apodizer design, Lyot stop).
    pub parts: CoronagraphParts,
    /// The coronagraph's kind ([`Coronagraph::kind`]).
    pub kind: &'static str,
    /// The image grid (`lambda/D` at `wavelength_m`).
    pub image_grid: optics_core::Grid,
    /// The Lyot stop's transmission (ones where the kind has none).
    pub lyot_stop: Array2<f64>,
    /// Section 3's aberrations.
    pub aberrations: Aberrations,
    /// The two images at `wavelength_m` and their fields.
    pub images: ContrastImages,
    /// The `[bandpass]` run.
    pub broadband: Option<BroadbandContrast>,
}

/// The config's instrument: the entrance pupil and `coronagraph`, the camera on its image grid
/// fixed in angle at `wavelength` (m); no aberration.
pub fn coronagraph_instrument(
    coronagraph: Box<dyn Coronagraph>,
    wavelength: f64,
) -> Result<Instrument> {
    let pupil = coronagraph.pupil().clone();
    let camera = Camera::new(*coronagraph.image_grid(), wavelength)?;
    Instrument::new(pupil, camera).with_coronagraph(coronagraph)
}

/// Section 3's aberrations as one entrance element: the phase (radians at `wavelength`) and the
/// fractional amplitude error, on the entrance grid.
pub fn entrance_aberration(
    grid: optics_core::Grid,
    aberrations: &Aberrations,
    wavelength: f64,
) -> Result<EntranceAberration> {
    ensure_finite("entrance phase", &aberrations.phase)?;
    ensure_finite("entrance amplitude", &aberrations.amplitude)?;
    EntranceAberration::from_phase(grid, aberrations.phase.clone(), wavelength)?
        .with_amplitude(aberrations.amplitude.clone())
}

/// The contrast images of `instrument` (a monochromatic coronagraph, no aberration) at its
/// camera's reference wavelength without and with `aberration`, normalised by the coronagraph's
/// reference peak; the complex fields over the square root of the peak.
pub fn instrument_contrast_images(
    instrument: &Instrument,
    aberration: EntranceAberration,
) -> Result<ContrastImages> {
    let wavelength = instrument.camera().reference_wavelength();
    let Some(CoronagraphOptics::Monochromatic(coronagraph)) = instrument.coronagraph() else {
        return Err(config_error(
            "instrument coronagraph",
            "none",
            "a monochromatic coronagraph",
        ));
    };
    let peak = coronagraph.reference_peak(wavelength)?;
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
    let band = Bandpass::monochromatic(wavelength)?;
    let scale = 1.0 / peak.sqrt();
    // One instrument's band at a time (its plans and scratch dropped before the next is made),
    // so the peak holds one set of buffers; the coronagraph itself is shared.
    let (star, aberrated) = (instrument, &instrument.clone().with_aberration(aberration)?);
    let t1 = Instant::now();
    let names = ["coronagraphic image", "coronagraphic focal field"];
    let (image, field) = image_and_field(star, &band, peak, scale, names)?;
    let image_seconds = t1.elapsed().as_secs_f64();
    let names = [
        "aberrated coronagraphic image",
        "aberrated coronagraphic focal field",
    ];
    let (image_aberrated, field_aberrated) = image_and_field(aberrated, &band, peak, scale, names)?;
    Ok(ContrastImages {
        image,
        image_aberrated,
        peak,
        image_seconds,
        field,
        field_aberrated,
    })
}

/// The image of `instrument` over the one-wavelength `band` over `peak`, and its complex
/// focal field times `scale`, each checked finite (`names`: the two in an error).
fn image_and_field(
    instrument: &Instrument,
    band: &Bandpass,
    peak: f64,
    scale: f64,
    names: [&'static str; 2],
) -> Result<(Array2<f64>, Array2<num_complex::Complex64>)> {
    let systems = instrument.band(band)?;
    let mut scratch = systems.make_field_scratch()?;
    let grid = *systems.focal_grid();
    // One propagation: the one-wavelength band image is `0 + 1 |F|^2`, the field's squared
    // modulus bit for bit.
    let mut focal = Wavefront::zeros(grid, band.centre())?;
    systems.field_into(0, None, &mut focal, &mut scratch)?;
    drop(scratch);
    let mut field = focal.into_field();
    let image = field.mapv(|e| e.norm_sqr() / peak);
    ensure_finite(names[0], &image)?;
    field.mapv_inplace(|e| e * scale);
    ensure_finite(names[1], &field)?;
    Ok((image, field))
}

/// The broadband images of `instrument` (a band coronagraph, no aberration) over `bandpass`
/// without and with `aberration`; the normalisation is the band image with the focal mask
/// removed ([`coronagraph::BroadbandCoronagraph::reference`]), each wavelength's contrast over
/// its own peak.
pub fn instrument_broadband_contrast(
    instrument: &Instrument,
    bandpass: &Bandpass,
    aberration: EntranceAberration,
) -> Result<BroadbandContrast> {
    let Some(CoronagraphOptics::Band(bb)) = instrument.coronagraph() else {
        return Err(config_error(
            "instrument coronagraph",
            "none",
            "a band coronagraph",
        ));
    };
    let reference = bb.reference()?;
    let peak = reference.image.iter().fold(0.0, |a: f64, v| a.max(*v));
    ensure_finite("broadband contrast normalisation", &peak)?;
    let aberrated = instrument.clone().with_aberration(aberration)?;
    let (star, ab) = (instrument.band(bandpass)?, aberrated.band(bandpass)?);
    let n = star.focal_grid().n();
    // One-off images: one wavelength's buffers at a time (the held per-wavelength buffers
    // would be the run's peak).
    let cube_of = |band: &crate::instrument::Band| -> Result<(Array2<f64>, Vec<Array2<f64>>)> {
        let mut scratch = band.make_transient_scratch();
        let mut cube = vec![Array2::zeros((n, n)); band.len()];
        let mut image = Array2::zeros((n, n));
        band.cube_into(None, &mut cube, &mut image, &mut scratch)?;
        Ok((image, cube))
    };
    let ((image, cube), (image_ab, cube_ab)) = (cube_of(&star)?, cube_of(&ab)?);
    let grid = *bb.focal_grid();
    let per_wavelength = bandpass
        .samples()
        .enumerate()
        .map(|(k, (wavelength_m, weight))| {
            let p = reference.per_wavelength[k]
                .iter()
                .fold(0.0, |a: f64, v| a.max(*v));
            let (i, a) = (&cube[k], &cube_ab[k]);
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
        bandpass: bandpass.clone(),
        image: norm(image),
        image_aberrated: norm(image_ab),
        peak,
        cube: cube.into_iter().map(norm).collect(),
        cube_aberrated: cube_ab.into_iter().map(norm).collect(),
        per_wavelength,
    };
    ensure_finite("broadband coronagraphic image", &out.image)?;
    ensure_finite(
        "aberrated broadband coronagraphic image",
        &out.image_aberrated,
    )?;
    Ok(out)
}

impl CoronagraphConfig {
    /// The whole experiment through the instrument (module docs): the coronagraph of `kind`
    /// from the registry, the aberrations, the images at `wavelength_m` and over the
    /// `[bandpass]`.
    pub fn run_instrument(&self) -> Result<CoronagraphRun> {
        let kind = entry(self.kind);
        let parts = self.parts(kind.name)?;
        let coronagraph = (kind.build)(&self.kind_options(), &parts)?;
        let wavelength = self.wavelength_m.get();
        let aberrations = self.aberrations_on(&parts.grid, &parts.pupil)?;
        let aberration = entrance_aberration(parts.grid, &aberrations, wavelength)?;
        let (kind_name, image_grid) = (coronagraph.kind(), *coronagraph.image_grid());
        let lyot_stop = match coronagraph.lyot_stop() {
            Some(s) => s.transmission().clone(),
            None => Array2::ones((parts.grid.n(), parts.grid.n())),
        };
        let instrument = coronagraph_instrument(coronagraph, wavelength)?;
        let images = instrument_contrast_images(&instrument, aberration.clone())?;
        // The monochromatic coronagraph's plans are not held while the band's are built.
        drop(instrument);
        let broadband = match crate::null::optional_bandpass(&self.bandpass, wavelength)? {
            None => None,
            Some(band) => {
                let build = kind.build_band.ok_or_else(|| {
                    config_error(
                        "bandpass",
                        kind.name,
                        "a kind with a broadband model (aplc, vortex)",
                    )
                })?;
                let bb = build(&self.kind_options(), &parts, band.clone())?;
                let pupil = AmplitudeMask::new(parts.grid, parts.pupil.clone())?;
                let camera = Camera::new(*bb.focal_grid(), wavelength)?;
                let band_instrument = Instrument::new(pupil, camera).with_band_coronagraph(bb)?;
                Some(instrument_broadband_contrast(
                    &band_instrument,
                    &band,
                    aberration,
                )?)
            }
        };
        Ok(CoronagraphRun {
            parts,
            kind: kind_name,
            image_grid,
            lyot_stop,
            aberrations,
            images,
            broadband,
        })
    }
}
