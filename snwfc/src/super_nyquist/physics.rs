//! The optics and measurements of the super-Nyquist SCC experiment (paper section 3): the
//! GPI pupil, the APLC and the SCC model with its reference hole built from the coronagraph
//! crate's config builders, the phase plate, the dark-hole regions and the DM modes (the
//! seeded aberrations are in [`super::aberrations`], the instrument that makes every entrance
//! field in [`super::optics`]), the science image and its normalisation (the paper's "peak value
//! in the initial non-coronagraphic image"), photon noise on the SCC frame (the calibration is
//! in [`super::calibration`]), and the costs of the control (sub-Nyquist contrast, DM stroke).

use super::aberration_cache::{self, AberrationCache};
use super::apodizer_cache::{self, DesignCache};
use super::config::{DarkHoleSide, Normalisation, PhotonNoiseConfig, SccConfig};
use crate::error::Result;
use dm::{FourierModeSet, Origin, SineWave, SineWaveSet};
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::{ensure_finite, AmplitudeMask, Grid};
use rand::SeedableRng;
use rand_distr::{Distribution, Poisson};
use scc::{HalfDarkHole, ImageScratch, ReferenceHole, Region, SccModel};
use std::sync::Arc;

pub use super::aberrations::{aberration_parts, aberrations, Aberrations};
use super::optics::{Aberrated, SccOptics};

/// The built optics of a configuration.
pub struct Setup {
    /// The SCC model.
    pub model: Arc<SccModel>,
    /// Pupil amplitude on the entrance grid.
    pub pupil: Array2<f64>,
    /// Plate phase (zeros without the plate).
    pub plate: Array2<f64>,
    /// Spot position, lambda/D.
    pub spot: (f64, f64),
    /// Control region.
    pub control: Region,
    /// Scored region.
    pub score: Region,
    /// Control rectangle.
    pub dark_hole: HalfDarkHole,
    /// The sub-Nyquist half of the DM's region on the dark hole's side (from the focal mask's
    /// edge to `N_act / 2` lambda/D, 1 lambda/D removed at each edge as for the contrast):
    /// where super-Nyquist control costs contrast.
    pub sub_nyquist: Region,
    /// The modes.
    pub modes: FourierModeSet,
    /// Apodizer eigenvalue.
    pub apodizer_eigenvalue: f64,
    /// Whether the apodizer design came from the cache, was computed (and saved), or no cache
    /// was used.
    pub apodizer_cache: DesignCache,
    /// What became of the aberrations' cache ([`super::aberration_cache`]).
    pub aberration_cache: AberrationCache,
    /// The aberrations of the configuration ([`aberration_parts`]), made once here.
    pub aberrations: Aberrations,
    /// The peak of the non-coronagraphic image of the unaberrated, plate-free pupil
    /// ([`SccModel::reference_peak`]).
    pub unaberrated_peak: f64,
    /// The contrast normalisation of the configuration ([`normalisation_peak`] of
    /// `c.normalisation` with [`Setup::aberrations`]): what every science image and frame of
    /// the run is divided by, set here once.
    pub peak: f64,
    /// The instrument with [`Setup::aberrations`] and the plate, and what the calibration
    /// knows of it ([`super::optics`]): every entrance field of the run comes from it.
    pub optics: SccOptics,
}

/// Builds the optics, the regions, the modes, the aberrations and the contrast normalisation
/// (all geometry errors surface here). With `c.cache.enabled` and a `c.cache.dir`, the
/// apodizer design and the aberrations are read from that folder when it holds valid ones
/// ([`super::apodizer_cache`], [`super::aberration_cache`]); computed ones are saved there by
/// the run ([`Setup::save_caches`]).
pub fn setup(c: &SccConfig) -> Result<Setup> {
    c.validate()?;
    let grid = Grid::pupil_across(c.pupil_pixels)?;
    // The optics come from the `[coronagraph]` table's builders, the same ones the
    // `coronagraph` experiment uses, so the two experiments cannot drift apart.
    let optics = &c.coronagraph;
    let (pupil, aperture) = optics.pupil.build(&grid, c.supersampling.get())?;
    let dir = c.cache.dir.as_deref().filter(|_| c.cache.enabled);
    let h = &c.reference_hole;
    let hole = ReferenceHole::new(
        h.separation_d,
        h.diameter_d
            .unwrap_or_else(|| ReferenceHole::mazoyer_diameter(c.n_actuators)),
        h.angle_deg,
    )?;
    let (model, eig, apodizer_cache) = scc_model(c, &grid, &pupil, aperture.as_ref(), hole, dir)?;
    let half = c.n_actuators as f64 / 2.0;
    let (plate, spot, dh, kind) = if c.phase_plate.enabled {
        let cpa = c.phase_plate.cpa_factor * c.n_actuators as f64;
        let wave = SineWave::new(
            c.phase_rad(c.phase_plate.amplitude_nm),
            c.phase_plate.angle_deg,
            cpa,
            0.0,
        )?;
        let spot = wave.copy_position();
        let plate = SineWaveSet::new(vec![wave], Origin::Centre).phase_map(&grid)?;
        let mut dir = spot.1.atan2(spot.0).to_degrees();
        if c.dark_hole.side == DarkHoleSide::Near {
            dir += 180.0;
        }
        let dh = HalfDarkHole::new(spot, dir, (0.0, half), half)?;
        (plate, spot, dh, c.dark_hole.side.name().to_string())
    } else {
        let inner = 0.5 * c.coronagraph.focal_mask.diameter_lambda_d;
        let dh = HalfDarkHole::new((0.0, 0.0), c.dark_hole.direction_deg, (inner, half), half)?;
        (
            Array2::zeros((c.pupil_pixels, c.pupil_pixels)),
            (0.0, 0.0),
            dh,
            "sub-nyquist".to_string(),
        )
    };
    let _ = kind;
    let ig = model.image_grid();
    let inner = 0.5 * c.coronagraph.focal_mask.diameter_lambda_d;
    // On the star's side of the spot (the plate's direction), where the dark hole is.
    let side_deg = if c.phase_plate.enabled {
        spot.1.atan2(spot.0).to_degrees()
    } else {
        c.dark_hole.direction_deg
    };
    let sub = HalfDarkHole::new((0.0, 0.0), side_deg, (inner, half), half)?
        .shrunk(c.dark_hole.edge_lambda_d)?;
    let sub_nyquist = Region::from_half_dark_hole(&ig, &sub, &[], "sub-Nyquist region")?;
    // The control region leaves out the plate's spot (its core and first rings are the plate's
    // own light, which the DM cannot cancel in the linear regime) over the same radius as the
    // contrast; modes whose copy falls there are dropped (Gerard's scripts likewise zero the
    // modes next to the core).
    let (control_exclude, min_f) = if c.phase_plate.enabled {
        let r = c.dark_hole.spot_exclusion_lambda_d;
        (vec![(spot, r)], r)
    } else {
        (vec![], 0.5 * c.coronagraph.focal_mask.diameter_lambda_d)
    };
    let control = Region::from_half_dark_hole(&ig, &dh, &control_exclude, "dark hole")?;
    let scored = dh.shrunk(c.dark_hole.edge_lambda_d)?;
    let exclude = if c.phase_plate.enabled {
        vec![(spot, c.dark_hole.spot_exclusion_lambda_d)]
    } else {
        vec![]
    };
    let score = Region::from_half_dark_hole(&ig, &scored, &exclude, "dark hole")?;
    let modes =
        FourierModeSet::half_nyquist(c.n_actuators, dh.direction_deg, c.control.mode_offset)?
            .filtered(|m| m.radius() >= min_f);
    let zeros = Array2::zeros(pupil.dim());
    let unaberrated = Aberrations {
        amplitude: zeros.clone(),
        phase: zeros.clone(),
        static_amplitude: zeros.clone(),
        static_phase: zeros,
        band_rms_after_zernikes_nm: 0.0,
    };
    let with_plate = c.phase_plate.enabled.then_some(&plate);
    let optics = SccOptics::new(&model, &pupil, &unaberrated, with_plate)?;
    let mut s = Setup {
        model: Arc::new(model),
        pupil,
        plate,
        spot,
        control,
        score,
        dark_hole: dh,
        sub_nyquist,
        modes,
        apodizer_eigenvalue: eig,
        apodizer_cache,
        aberration_cache: AberrationCache::Disabled,
        aberrations: unaberrated,
        unaberrated_peak: 0.0,
        peak: 0.0,
        optics,
    };
    // The reference peak and the aberrations are independent: computed in parallel.
    let (unaberrated_peak, ab) = rayon::join(
        || s.model.reference_peak(),
        || aberration_cache::build(c, &s.pupil, dir, || aberration_parts(c, &s)),
    );
    let unaberrated_peak = unaberrated_peak?;
    ensure_finite("reference peak", &unaberrated_peak)?;
    (s.unaberrated_peak, s.peak) = (unaberrated_peak, unaberrated_peak);
    let (ab, aberration_cache) = ab?;
    s.aberration_cache = aberration_cache;
    ensure_finite("aberrations (amplitude)", &ab.amplitude)?;
    ensure_finite("aberrations (phase)", &ab.phase)?;
    ensure_finite("calibrated aberrations (amplitude)", &ab.static_amplitude)?;
    ensure_finite("calibrated aberrations (phase)", &ab.static_phase)?;
    let with_plate = c.phase_plate.enabled.then_some(&s.plate);
    s.optics = SccOptics::new(&s.model, &s.pupil, &ab, with_plate)?;
    s.aberrations = ab;
    s.peak = normalisation_peak(c.normalisation, &s)?;
    Ok(s)
}

/// The SCC camera of the configuration, its apodizer eigenvalue (0 without a design) and
/// what became of the apodizer's cache. `kind = "aplc"` (the paper's): the `[coronagraph]`
/// table's APLC on the Babinet path ([`SccModel::new`]). Any other registry kind (vortex,
/// FQPM): the table's pupil and Lyot stop zero-padded to the grid the reference hole needs
/// ([`scc::padded_for_hole`]), the kind's registry constructor on them, and the general path
/// with the entrance on the pupil grid ([`SccModel::with_coronagraph_on`]), so the
/// aberrations, the plate and the DM modes are the APLC's arrays.
fn scc_model(
    c: &SccConfig,
    grid: &Grid,
    pupil: &Array2<f64>,
    aperture: Option<&pupil::ObstructedAperture>,
    hole: ReferenceHole,
    dir: Option<&std::path::Path>,
) -> Result<(SccModel, f64, DesignCache)> {
    let optics = &c.coronagraph;
    let ss = c.supersampling.get();
    let pupil_mask = AmplitudeMask::new(*grid, pupil.clone())?;
    let fpm = optics.focal_mask.build()?;
    // A segmented pupil's stop from its own geometry; the others' exactly as before.
    let stop = optics.build_lyot_stop(grid, aperture, ss)?;
    let (wavelength, sideband) = (c.wavelength_m.get(), c.reference_hole.sideband_radius_d);
    let entry = crate::coronagraph::entry(c.kind);
    if entry.uses_apodizer {
        let (apodizer, design, cache) =
            apodizer_cache::build(&optics.apodizer, &pupil_mask, &fpm, dir)?;
        let eig = design.map_or(0.0, |d| d.eigenvalue);
        // The SCC camera is this APLC (the coronagraph crate's one Lyot kernel) plus the hole.
        let aplc = coronagraph::Aplc::new(pupil_mask, apodizer, fpm, stop, c.image_size)?;
        return Ok((SccModel::new(aplc, hole, wavelength, sideband)?, eig, cache));
    }
    let (padded_pupil, lyot_stop) = scc::padded_for_hole(&pupil_mask, stop.transmission(), &hole)?;
    let padded = *padded_pupil.grid();
    let parts = crate::coronagraph::CoronagraphParts {
        grid: padded,
        pupil: padded_pupil.transmission().clone(),
        aperture: None,
        design: None,
        design_seconds: 0.0,
        apodizer: coronagraph::Apodizer::clear(padded),
        focal_mask: fpm,
        lyot_stop,
    };
    let options = crate::coronagraph::KindOptions {
        image_size: c.image_size,
        vortex: c.vortex.clone().unwrap_or_default(),
        precision: crate::coronagraph::FloatPrecision::F64,
    };
    let coronagraph = (entry.build)(&options, &parts)?;
    let model = SccModel::with_coronagraph_on(coronagraph, grid, hole, wavelength, sideband)?;
    Ok((model, 0.0, DesignCache::Disabled))
}

impl Setup {
    /// Saves a freshly computed apodizer design and aberrations to the cache
    /// ([`Setup::apodizer_cache`], [`Setup::aberration_cache`]); a no-op for what was reused or
    /// not cached. [`super::run`] calls it, so that a setup made only to validate a
    /// configuration writes nothing.
    pub fn save_caches(&self) -> Result<()> {
        if let DesignCache::Computed {
            path, key, design, ..
        } = &self.apodizer_cache
        {
            apodizer_cache::save(path, key, design)?;
        }
        if let AberrationCache::Computed { path, key, .. } = &self.aberration_cache {
            aberration_cache::save(path, key, &self.aberrations)?;
        }
        Ok(())
    }
}

/// The contrast normalisation `normalisation`: the peak of the non-coronagraphic image (focal
/// mask removed, hole closed, apodizer and stop in place) of the initial entrance field
/// (`initial`: the true aberrations and, when enabled, the plate; DM flat) or of the
/// unaberrated plate-free pupil (`unaberrated`: [`SccModel::reference_peak`]).
pub fn normalisation_peak(normalisation: Normalisation, s: &Setup) -> Result<f64> {
    let peak = match normalisation {
        Normalisation::Unaberrated => s.unaberrated_peak,
        Normalisation::Initial => {
            let zero = Array2::zeros(s.pupil.dim());
            let e = s.optics.entrance(Aberrated::Truth, true, &zero)?;
            non_coronagraphic_peak(s, &e)?
        }
    };
    ensure_finite("normalisation peak", &peak)?;
    Ok(peak)
}

/// The peak of the image of `entrance` with the focal mask removed and the hole closed.
pub fn non_coronagraphic_peak(s: &Setup, entrance: &Array2<Complex64>) -> Result<f64> {
    let mut lyot = s.model.make_scratch();
    s.model.lyot_windows(entrance, false, &mut lyot)?;
    let n = s.model.image_size();
    let mut image = Array2::zeros((n, n));
    s.model.image_of_windows(&lyot.pupil, None, &mut image)?;
    Ok(image.iter().fold(0.0, |m: f64, v| m.max(*v)))
}

/// The DM stroke of a command (radians of wavefront at the setup's wavelength) over the pupil (pixels of non-zero
/// transmission): rms and peak `|.|` about its mean, nm of **surface** (wavefront / 2, the
/// DM's reflection doubles its surface).
pub fn dm_stroke_nm_surface(s: &Setup, dm: &Array2<f64>) -> (f64, f64) {
    let surface_nm = optics_core::units::nm_surface_per_radian(s.model.wavelength());
    let inside: Vec<f64> = dm
        .iter()
        .zip(&s.pupil)
        .filter(|(_, p)| **p > 0.0)
        .map(|(d, _)| *d)
        .collect();
    if inside.is_empty() {
        return (0.0, 0.0);
    }
    let mean = inside.iter().sum::<f64>() / inside.len() as f64;
    let ms = inside.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / inside.len() as f64;
    let peak = inside.iter().fold(0.0f64, |m, d| m.max((d - mean).abs()));
    (ms.sqrt() * surface_nm, peak * surface_nm)
}

/// Adds photon noise (Poisson, Gaussian above 1e7 photons) to `image` in place when `noise`
/// is enabled, seeded per `iteration`; `peak` is the non-coronagraphic peak of `peak_photons`.
pub(crate) fn add_noise(
    image: &mut Array2<f64>,
    noise: &PhotonNoiseConfig,
    peak: f64,
    iteration: usize,
) {
    if !noise.enabled {
        return;
    }
    let scale = noise.peak_photons / peak;
    let mut rng =
        rand_chacha::ChaCha8Rng::seed_from_u64(noise.seed.wrapping_add(iteration as u64 * 7919));
    // Row-major order, the order the former `mapv` drew in (images are standard layout).
    image.mapv_inplace(|v| {
        let mean = (v * scale).max(0.0);
        let k = if mean <= 0.0 {
            0.0
        } else if mean > 1e7 {
            let g: f64 = rand_distr::StandardNormal.sample(&mut rng);
            (mean + g * mean.sqrt()).max(0.0)
        } else {
            Poisson::new(mean)
                .map(|p| p.sample(&mut rng))
                .unwrap_or(mean)
        };
        k / scale
    })
}
/// The science image (reference hole closed, contrast units: over the setup's peak) of an
/// entrance field; errors name the stage `science image` when it holds a NaN or infinity.
/// [`super::run`] images every science frame this way (through its reused
/// [`ImageScratch`]); it is public so that the guard can be reached with any entrance field.
pub fn science_image(s: &Setup, entrance: &Array2<Complex64>) -> Result<Array2<f64>> {
    science_image_with(s, entrance, &mut s.model.make_image_scratch())
}

/// [`science_image`] through reused buffers (only the returned image is allocated).
pub(crate) fn science_image_with(
    s: &Setup,
    entrance: &Array2<Complex64>,
    scratch: &mut ImageScratch,
) -> Result<Array2<f64>> {
    let n = s.model.image_size();
    let mut image = Array2::zeros((n, n));
    s.model
        .image_with_scratch(entrance, false, scratch, &mut image)?;
    image.mapv_inplace(|v| v / s.peak);
    ensure_finite("science image", &image)?;
    Ok(image)
}
