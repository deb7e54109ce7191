//! The image of a grey circular pupil with any set of sine waves of eq. 5 (`snwfc psf`).

use crate::bounded::{Int, Real};
use crate::bounds::declare_bounds;
use crate::error::{config_error, Result};
use crate::instrument::{Camera, Instrument};
use crate::null::Supersampling;
use crate::null::{optional_bandpass, BandpassConfig, OriginChoice, SineSpec};
use dm::SineWaveSet;
use ndarray::Array2;
use optics_core::{AmplitudeMask, Bandpass, FftPropagator, Grid, System};
use serde::{Deserialize, Serialize};

pub use crate::quantities::Wavelength;

declare_bounds! {
    /// The bounds of `snwfc psf`'s numeric fields (the README's "Validated parameters"); the
    /// image geometry's are `null`'s ([`crate::null::IMAGE_BOUNDS`]).
    pub BOUNDS {
        IMAGE_SIZE = crate::null::IMAGE_BOUNDS[0];
        BEAM_RATIO = crate::null::IMAGE_BOUNDS[1];
        SUPERSAMPLING = crate::null::IMAGE_BOUNDS[2];
        WAVELENGTH = crate::quantities::WAVELENGTH;
        VIEW = Bound::real("view_half_width_lambda_d", Open(0.0), Infinite, "λ/D");
    }
}

/// Configuration of `snwfc psf`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PsfConfig {
    /// Image side in pixels.
    pub image_size: usize,
    /// Pixels per lambda/D (>= 2); `image_size / beam_ratio` must be an integer.
    pub beam_ratio: f64,
    /// Supersampling of the grey pupil.
    #[serde(default = "default_supersampling")]
    pub supersampling: Int<Supersampling>,
    /// Wavelength, metres (FITS headers).
    #[serde(default = "default_wavelength")]
    pub wavelength_m: Real<Wavelength>,
    /// Origin of eq. 5.
    #[serde(default = "default_origin")]
    pub origin: OriginChoice,
    /// Sine waves on the DM (none: the clear pupil's Airy pattern).
    #[serde(default)]
    pub sine_waves: Vec<SineSpec>,
    /// Half width of the PNG view, lambda/D.
    #[serde(default = "default_view")]
    pub view_half_width_lambda_d: f64,
    /// Optional band about `wavelength_m` (absent: monochromatic, the FFT image as before;
    /// [`crate::null::BandpassConfig`]): the sine waves are radians at `wavelength_m`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bandpass: Option<BandpassConfig>,
}

fn default_supersampling() -> Int<Supersampling> {
    Int::of(10)
}
fn default_wavelength() -> Real<Wavelength> {
    Real::of(655e-9)
}
fn default_origin() -> OriginChoice {
    OriginChoice::Corner
}
fn default_view() -> f64 {
    16.0
}

/// `summary.json` of `snwfc psf`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PsfSummary {
    /// Peak intensity (unitary FFT: pupil power = total focal power).
    pub peak: f64,
    /// Total focal-plane power.
    pub total_power: f64,
    /// Focal pixel, lambda/D.
    pub lambda_d_per_pixel: f64,
    /// Pupil pixels across.
    pub pupil_pixels: usize,
    /// Image size.
    pub image_size: usize,
    /// Origin of eq. 5.
    pub origin: OriginChoice,
    /// Number of sine waves.
    pub sine_waves: usize,
    /// Peak memory estimated from the config before the run (bytes; [`crate::memory`]).
    pub peak_memory_estimate_bytes: u64,
    /// Wall time, seconds.
    pub runtime_s: f64,
    /// The band's wavelengths (metres), when a `[bandpass]` is set.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wavelengths_m: Option<Vec<f64>>,
    /// The band's normalised weights, when a `[bandpass]` is set.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub weights: Option<Vec<f64>>,
    /// The wavelengths (metres) each image was propagated at, when a `[bandpass]` is set: the
    /// band's own, each moved to its FFT's integer padding (at most `1 / (2 M)` relative,
    /// [`optics_core::Polychromatic`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub propagated_wavelengths_m: Option<Vec<f64>>,
}

impl PsfConfig {
    /// The clear grey circular pupil without sine waves: the Airy pattern at 8 pixels per
    /// lambda/D in a 2048^2 image (`configs/psf-clear.toml`).
    pub fn clear() -> Self {
        Self {
            image_size: 2048,
            beam_ratio: 8.0,
            supersampling: default_supersampling(),
            wavelength_m: default_wavelength(),
            origin: OriginChoice::Corner,
            sine_waves: Vec::new(),
            view_half_width_lambda_d: 8.0,
            bandpass: None,
        }
    }
}

impl PsfConfig {
    /// Validates the config and returns the pupil grid.
    pub fn validate(&self) -> Result<Grid> {
        let p = crate::null::pupil_pixels(self.image_size, self.beam_ratio)?;
        VIEW.check(self.view_half_width_lambda_d)?;
        optional_bandpass(&self.bandpass, self.wavelength_m.get())?;
        for (i, w) in self.sine_waves.iter().enumerate() {
            let wave = w.wave(&format!("sine_waves[{i}]"))?;
            let nyquist = p as f64 / 2.0;
            if wave.cpa() >= nyquist {
                return Err(config_error(
                    format!("sine_waves[{i}].cpa"),
                    wave.cpa(),
                    format!("< {nyquist} (the Nyquist limit of a {p}-pixel pupil)"),
                ));
            }
        }
        Ok(Grid::pupil_across(p)?)
    }
}

impl PsfConfig {
    /// The pupil-plane optics as an [`optics_core::System`]: the grey circular pupil
    /// ([`AmplitudeMask`]), then the sine waves of eq. 5 on the DM ([`dm::SineWaveSet`]'s
    /// [`optics_core::PhaseScreen`]). The image plane is [`PsfConfig::propagator`]'s.
    pub fn pupil_optics(&self) -> Result<System> {
        let (grid, amplitude, waves) = self.pupil_and_waves()?;
        Ok(System::new(grid)
            .then(AmplitudeMask::new(grid, amplitude)?)?
            .then(waves.element(&grid)?)?)
    }

    /// [`PsfConfig::pupil_optics`] for a band: the sine waves as an [`optics_core::OpdElement`]
    /// whose amplitudes are radians at `wavelength_m` (`a lambda_ref / lambda` at `lambda`).
    pub fn broadband_optics(&self) -> Result<System> {
        let (grid, amplitude, waves) = self.pupil_and_waves()?;
        Ok(System::new(grid)
            .then(AmplitudeMask::new(grid, amplitude)?)?
            .then(waves.opd_element(&grid, self.wavelength_m.get())?)?)
    }

    /// The pupil grid, the grey circular pupil and the sine waves of eq. 5.
    fn pupil_and_waves(&self) -> Result<(Grid, Array2<f64>, SineWaveSet)> {
        let grid = self.validate()?;
        let amplitude = pupil::circular_pupil(&grid, self.supersampling.get())?;
        let waves = self
            .sine_waves
            .iter()
            .enumerate()
            .map(|(i, w)| w.wave(&format!("sine_waves[{i}]")))
            .collect::<Result<Vec<_>>>()?;
        Ok((
            grid,
            amplitude,
            SineWaveSet::new(waves, self.origin.origin()),
        ))
    }

    /// The instrument of the experiment: the grey circular pupil, the sine waves of eq. 5 on a
    /// DM as an OPD (radians at `wavelength_m`, [`dm::SineWaveSet::opd_element`]), and the
    /// camera on [`PsfConfig::propagator`]'s image grid fixed in angle at `wavelength_m`.
    pub fn instrument(&self) -> Result<Instrument> {
        let (grid, amplitude, waves) = self.pupil_and_waves()?;
        let lambda = self.wavelength_m.get();
        let camera = Camera::new(*self.propagator()?.output_grid_ref(), lambda)?;
        Instrument::new(AmplitudeMask::new(grid, amplitude)?, camera)
            .with_dm(waves.opd_element(&grid, lambda)?)
    }

    /// The unitary FFT from the pupil to the `image_size` image plane.
    pub fn propagator(&self) -> Result<FftPropagator> {
        Ok(FftPropagator::new(&self.validate()?, self.image_size)?)
    }
}

/// Computes the PSF (intensity, unitary normalisation) and its summary ([`run_with_cube`]'s
/// broadband image, without the cube).
pub fn run(config: &PsfConfig) -> Result<(Array2<f64>, PsfSummary)> {
    let out = run_with_cube(config)?;
    Ok((out.image, out.summary))
}

/// A broadband PSF's per-wavelength images (each on the focal grid fixed in angle,
/// [`optics_core::Polychromatic`]), with the band.
#[derive(Debug, Clone)]
pub struct WavelengthCube {
    /// The band.
    pub bandpass: Bandpass,
    /// One intensity image per wavelength (unweighted, the band's order).
    pub images: Vec<Array2<f64>>,
}

/// What [`run_with_cube`] computes.
#[derive(Debug, Clone)]
pub struct PsfOutput {
    /// The (broadband) intensity.
    pub image: Array2<f64>,
    /// The per-wavelength images when the band has more than one sample.
    pub cube: Option<WavelengthCube>,
    /// The summary.
    pub summary: PsfSummary,
}

/// Computes the PSF through the config's [`crate::instrument::Instrument`]
/// ([`PsfConfig::instrument`]): the band path ([`crate::instrument::Band`]) over the
/// `[bandpass]`, or over the one wavelength `wavelength_m` without one (the FFT image, the
/// intensity fused into its last pass). The sine waves are an OPD (radians at `wavelength_m`);
/// each wavelength is propagated onto the same grid fixed in angle and the intensities summed
/// with the weights (the per-wavelength images kept when the band has more than one sample).
/// Every map is checked finite.
pub fn run_with_cube(config: &PsfConfig) -> Result<PsfOutput> {
    let start = std::time::Instant::now();
    let band = optional_bandpass(&config.bandpass, config.wavelength_m.get())?;
    let grid = config.validate()?;
    let instrument = config.instrument()?;
    let imaged = match &band {
        Some(b) => b.clone(),
        None => Bandpass::monochromatic(config.wavelength_m.get())?,
    };
    let systems = instrument.band(&imaged)?;
    let propagated = band.as_ref().map(|_| systems.wavelengths());
    let mut scratch = systems.make_scratch()?;
    let n = config.image_size;
    let mut img = Array2::zeros((n, n));
    let cube = if imaged.len() > 1 {
        let mut images = vec![Array2::zeros((n, n)); imaged.len()];
        systems.cube_into(None, &mut images, &mut img, &mut scratch)?;
        Some(WavelengthCube {
            bandpass: imaged,
            images,
        })
    } else {
        systems.image_into(None, &mut img, &mut scratch)?;
        None
    };
    optics_core::ensure_finite("psf image", &img)?;
    let peak = img.iter().cloned().fold(0.0, f64::max);
    let summary = PsfSummary {
        peak,
        total_power: img.sum(),
        lambda_d_per_pixel: 1.0 / config.beam_ratio,
        pupil_pixels: grid.n(),
        image_size: config.image_size,
        origin: config.origin,
        sine_waves: config.sine_waves.len(),
        peak_memory_estimate_bytes: config.peak_memory_bytes(),
        runtime_s: start.elapsed().as_secs_f64(),
        wavelengths_m: band.as_ref().map(|b| b.wavelengths().to_vec()),
        weights: band.as_ref().map(|b| b.weights().to_vec()),
        propagated_wavelengths_m: propagated,
    };
    Ok(PsfOutput {
        image: img,
        cube,
        summary,
    })
}
