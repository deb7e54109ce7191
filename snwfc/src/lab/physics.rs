//! The bench's optics and measurements (paper section 2.3, eq. 4-5): the closed loop (sensor,
//! 11 x 11 actuator DM, interaction matrix, reconstructor, reference slopes), the science camera
//! (grey pupil, focal points of the scan, full images, detector noise), one DM setting written
//! through the loop and exposed, and the noiseless curves of Fig. 5a at the camera's sampling.

use super::broadband::BroadbandCamera;
use super::config::{LabConfig, UsedRule};
use super::summary::{loop_summary, LabContrast, LoopSummary, NamedCurve};
use crate::bounded::{Int, Real};
use crate::error::{config_error, Error, Result};
use crate::instrument::{self, Instrument};
use crate::null::{bessel_amplitude, optional_bandpass, BroadbandEngine, NullConfig, NullSetup};
use dm::{SineFit, SineWaveSet};
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::{
    ensure_finite, AmplitudeMask, Bandpass, Detector, FftPropagator, FocalPoints, Grid, OpdElement,
    Operator, Wavefront,
};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;
use wfs::{ClosedLoop, EdgeLattice, EdgeRule, LoopConfig, ShackHartmann, UsedCriterion};

/// Maps a `wfs` error to the experiment's error (snwfc's error enum has no `wfs` variant yet).
pub(crate) fn wfs_error(e: wfs::Error) -> Error {
    match e {
        wfs::Error::Param(p) => Error::Param(p),
        wfs::Error::Dm(d) => Error::Dm(d),
        wfs::Error::Core(c) => Error::Core(c),
        other => config_error("closed loop", other.to_string(), "a well-posed loop"),
    }
}

/// The science camera: pupil, focal points for the scan, full images for the figures.
pub(crate) struct Camera {
    pub(crate) grid: Grid,
    pub(crate) amplitude: Array2<f64>,
    pub(crate) power: f64,
    /// `(du / dx)^2`: converts `|FocalPoints field|^2` to unitary-FFT pixel intensity.
    pub(crate) scale: f64,
    /// Points: axis, exact point of interest, nearest pixel, then the disc's pixels.
    pub(crate) points: FocalPoints,
    pub(crate) detector: Detector,
    pub(crate) n_image: usize,
    pub(crate) wavelength: f64,
    pub(crate) pixel_index: (usize, usize),
    pub(crate) disc_count: usize,
    /// The band's propagated wavelengths and points, with a `[bandpass]`
    /// ([`super::broadband`]).
    pub(crate) broadband: Option<BroadbandCamera>,
    /// The camera's optics as an instrument: the grey pupil, the DM (flat here, set per image
    /// by [`Camera::with_dm`]) and the focal grid fixed in angle at `wavelength_m`.
    instrument: Instrument,
}

/// A full camera image: calibrated (noisy) and noiseless contrast, and with a `[bandpass]` of
/// more than one sample the noiseless per-wavelength images over the same (broadband) axis
/// pixel, unweighted.
pub(crate) struct CameraImage {
    pub(crate) noisy: Array2<f64>,
    pub(crate) noiseless: Array2<f64>,
    pub(crate) per_wavelength: Option<Vec<Array2<f64>>>,
}

/// A noiseless band image and, for a band of more than one sample, its per-wavelength images
/// (unweighted, the band's order).
pub(crate) type BandImage = (Array2<f64>, Option<Vec<Array2<f64>>>);

/// A scan exposure: contrasts from the noisy camera and the noiseless truth.
pub(crate) struct Exposure {
    /// From the noisy, calibrated exposure.
    pub(crate) noisy: LabContrast,
    /// Noiseless, for the same DM state.
    pub(crate) noiseless: LabContrast,
}

impl Camera {
    /// The camera of `cfg` with its focal points around the point of interest `poi`.
    pub(crate) fn new(cfg: &LabConfig, poi: (f64, f64)) -> Result<Self> {
        let c = &cfg.camera;
        let grid = Grid::pupil_across(c.pupil_pixels)?;
        let amplitude = pupil::circular_pupil(&grid, c.supersampling.get())?;
        let power: f64 = amplitude.iter().map(|a| a * a).sum();
        let q = c.beam_ratio as f64;
        let du = 1.0 / q;
        let n_image = c.pupil_pixels * q as usize;
        let h = (n_image / 2) as f64;
        let (ix, iy) = ((poi.0 * q).round(), (poi.1 * q).round());
        let pixel = (ix * du, iy * du);
        let m = (c.disc_radius_lambda_d * q).ceil() as i64;
        let mut pts = vec![(0.0, 0.0), poi, pixel];
        let r2 = c.disc_radius_lambda_d.powi(2) * (1.0 + 1e-12);
        for dy in -m..=m {
            for dx in -m..=m {
                let p = ((ix + dx as f64) * du, (iy + dy as f64) * du);
                if (p.0 - poi.0).powi(2) + (p.1 - poi.1).powi(2) <= r2 {
                    pts.push(p);
                }
            }
        }
        let disc_count = pts.len() - 3;
        if disc_count == 0 {
            return Err(config_error(
                "camera.disc_radius_lambda_d",
                c.disc_radius_lambda_d,
                "a radius that holds at least one camera pixel",
            ));
        }
        let dx = grid.pixel_scale();
        let wavelength = cfg.wavelength_m.get();
        let broadband = match optional_bandpass(&cfg.bandpass, wavelength)? {
            Some(band) => Some(BroadbandCamera::new(&grid, n_image, &pts, band)?),
            None => None,
        };
        let focal = *FftPropagator::new(&grid, n_image)?.output_grid_ref();
        let flat_dm = OpdElement::from_phase(grid, Array2::zeros(amplitude.dim()), wavelength)?;
        let instrument = Instrument::new(
            AmplitudeMask::new(grid, amplitude.clone())?,
            instrument::Camera::new(focal, wavelength)?,
        )
        .with_dm(flat_dm)?;
        Ok(Self {
            broadband,
            instrument,
            points: FocalPoints::new(&grid, &pts)?,
            scale: (du / dx).powi(2),
            detector: Detector::new(
                c.flux_photons,
                c.read_noise_e,
                c.dark_e,
                c.background_e,
                c.calibration_frames,
            )?,
            n_image,
            wavelength,
            pixel_index: ((iy + h) as usize, (ix + h) as usize),
            disc_count,
            grid,
            amplitude,
            power,
        })
    }

    /// The camera's instrument with the DM phase `phase` (radians at `wavelength_m` on the
    /// camera grid, an OPD: at `lambda` the phase is `phase lambda_ref / lambda`, and
    /// `phase` itself, bit for bit, at `wavelength_m`); stops with
    /// [`optics_core::Error::NonFinite`] if the phase (the loop's output) holds a NaN or an
    /// infinity. The pupil map is shared, the DM's copied.
    pub(crate) fn with_dm(&self, phase: &Array2<f64>) -> Result<Instrument> {
        ensure_finite("DM phase on the camera grid", phase)?;
        let mut instrument = self.instrument.clone();
        instrument.set_dm(0, phase)?;
        Ok(instrument)
    }

    /// The pupil field for a DM phase at `wavelength` (metres): a flat wavefront through the
    /// instrument's pupil optics ([`Camera::with_dm`]).
    pub(crate) fn field_at(&self, phase: &Array2<f64>, wavelength: f64) -> Result<Wavefront> {
        let flat = Wavefront::flat(self.grid, wavelength)?;
        Ok(self.with_dm(phase)?.pupil_optics()?.forward(&flat)?)
    }

    /// The pupil field for a DM phase at `wavelength_m` ([`Camera::field_at`]).
    pub(crate) fn field(&self, phase: &Array2<f64>) -> Result<Array2<Complex64>> {
        Ok(self.field_at(phase, self.wavelength)?.into_field())
    }

    /// Peak fraction of the flux in the axis pixel for this pupil field.
    pub(crate) fn peak_fraction(&self, field: &Array2<Complex64>) -> f64 {
        let f = self.points.field_of(field);
        f[0].norm_sqr() * self.scale / self.power
    }

    /// A scan exposure: the noisy axis, point pixel and disc pixels only.
    pub(crate) fn expose_points(
        &self,
        field: &Array2<Complex64>,
        rng: &mut ChaCha8Rng,
    ) -> Result<Exposure> {
        let f = self.points.field_of(field);
        let i: Vec<f64> = f.iter().map(|z| z.norm_sqr() * self.scale).collect();
        self.expose_intensities(&i, rng)
    }

    /// A scan exposure of the DM phase `phase` (radians at `wavelength_m`): monochromatic,
    /// [`Camera::expose_points`] of its field; with a `[bandpass]`, of the broadband intensities
    /// at the points ([`BroadbandCamera::point_intensities`]).
    pub(crate) fn expose_phase(
        &self,
        phase: &Array2<f64>,
        rng: &mut ChaCha8Rng,
    ) -> Result<Exposure> {
        match &self.broadband {
            None => self.expose_points(&self.field(phase)?, rng),
            Some(b) => self.expose_intensities(&b.point_intensities(self, phase)?, rng),
        }
    }

    /// Peak fraction of the flux in the axis pixel for the DM phase `phase` (broadband with a
    /// `[bandpass]`).
    pub(crate) fn peak_fraction_of_phase(&self, phase: &Array2<f64>) -> Result<f64> {
        match &self.broadband {
            None => Ok(self.peak_fraction(&self.field(phase)?)),
            Some(b) => Ok(b.point_intensities(self, phase)?[0] / self.power),
        }
    }

    /// The noisy and noiseless contrasts of the per-pixel energies `i` at the points.
    fn expose_intensities(&self, i: &[f64], rng: &mut ChaCha8Rng) -> Result<Exposure> {
        ensure_finite("camera intensities at the scan points", i)?;
        let e = self.detector.expose_pixels(i, self.power, rng);
        ensure_finite("camera exposure at the scan points", &e)?;
        let disc_noisy = e[3..].iter().sum::<f64>() / self.disc_count as f64;
        let disc_true = i[3..].iter().sum::<f64>() / self.disc_count as f64;
        Ok(Exposure {
            noisy: LabContrast {
                point: i[1] / i[0],
                pixel: e[2] / e[0],
                disc: disc_noisy / e[0],
            },
            noiseless: LabContrast {
                point: i[1] / i[0],
                pixel: i[2] / i[0],
                disc: disc_true / i[0],
            },
        })
    }

    /// The noiseless image of the DM phase `phase` on the camera's grid through the
    /// instrument's band path ([`crate::instrument::Band`]): over the `[bandpass]`, or over
    /// the one wavelength `wavelength_m` without one (the FFT image, the intensity fused into
    /// its last pass); with more than one sample, the per-wavelength images too (unweighted,
    /// the band's order). The band's plans and buffers are made here and freed on return.
    pub(crate) fn band_image(&self, phase: &Array2<f64>) -> Result<BandImage> {
        let imaged = match &self.broadband {
            Some(b) => b.bandpass().clone(),
            None => Bandpass::monochromatic(self.wavelength)?,
        };
        let band = self.with_dm(phase)?.band(&imaged)?;
        let mut scratch = band.make_scratch()?;
        let n = self.n_image;
        let mut image = Array2::zeros((n, n));
        if band.len() == 1 {
            band.image_into(None, &mut image, &mut scratch)?;
            return Ok((image, None));
        }
        let mut cube = vec![Array2::zeros((n, n)); band.len()];
        band.cube_into(None, &mut cube, &mut image, &mut scratch)?;
        Ok((image, Some(cube)))
    }

    /// A full image of the DM phase `phase` ([`Camera::band_image`]), exposed once: the
    /// calibrated (noisy) and noiseless contrasts, and with a band of more than one sample the
    /// per-wavelength images over the band image's axis pixel (a one-sample band's only image
    /// is the band image: no cube is written, so none is kept through the run).
    pub(crate) fn image_of_phase(
        &self,
        phase: &Array2<f64>,
        rng: &mut ChaCha8Rng,
    ) -> Result<CameraImage> {
        let (image, cube) = self.band_image(phase)?;
        let c = self.n_image / 2;
        let peak = image[[c, c]];
        let per_wavelength = cube.map(|mut planes| {
            for plane in &mut planes {
                plane.mapv_inplace(|v| v / peak);
            }
            planes
        });
        let (noisy, noiseless) = self.calibrate(image, rng)?;
        Ok(CameraImage {
            noisy,
            noiseless,
            per_wavelength,
        })
    }

    /// The calibrated exposure of the intensity `img` and `img` itself, each over its own axis
    /// pixel.
    fn calibrate(
        &self,
        img: Array2<f64>,
        rng: &mut ChaCha8Rng,
    ) -> Result<(Array2<f64>, Array2<f64>)> {
        ensure_finite("science camera intensity", &img)?;
        let e = self.detector.expose(&img, rng);
        let c = self.n_image / 2;
        let peak_e = e[[c, c]];
        let peak = img[[c, c]];
        let (noisy, noiseless) = (e.mapv(|v| v / peak_e), img.mapv(|v| v / peak));
        ensure_finite("science image (contrast, noisy)", &noisy)?;
        ensure_finite("science image (contrast, noiseless)", &noiseless)?;
        Ok((noisy, noiseless))
    }

    /// Robust sigma of `image` in the outer corners (beyond 0.8 of the half field), where the
    /// star's halo is far below the noise.
    pub(crate) fn corner_sigma(&self, image: &Array2<f64>) -> f64 {
        let n = self.n_image;
        let h = n as f64 / 2.0;
        let vals: Vec<f64> = image
            .indexed_iter()
            .filter(|((r, c), _)| {
                let (x, y) = (*c as f64 - h, *r as f64 - h);
                (x * x + y * y).sqrt() > 0.8 * h * std::f64::consts::SQRT_2
            })
            .map(|(_, v)| *v)
            .collect();
        optics_core::robust_sigma(&vals)
    }
}

/// Writes `set` through the loop (`iterations` integrator steps from the current DM) and takes
/// a scan exposure of the DM it reached.
pub(crate) fn settle_and_expose(
    lp: &mut ClosedLoop,
    camera: &Camera,
    set: &SineWaveSet,
    iterations: usize,
    rng: &mut ChaCha8Rng,
) -> Result<Exposure> {
    let t = lp.target_for(set).map_err(wfs_error)?;
    lp.run(&t, iterations).map_err(wfs_error)?;
    camera.expose_phase(&lp.dm_phase(&camera.grid), rng)
}

/// Closes the loop on `set` from the flat DM (`iterations` steps): the sines achieved on the
/// DM (projected on the camera's pupil) and the loop's summary.
pub(crate) fn close_from_flat(
    lp: &mut ClosedLoop,
    camera: &Camera,
    set: &SineWaveSet,
    iterations: usize,
    wavelength: f64,
) -> Result<(Vec<SineFit>, LoopSummary)> {
    let target = lp.target_for(set).map_err(wfs_error)?;
    lp.dm_mut().flatten();
    let report = lp.run(&target, iterations).map_err(wfs_error)?;
    let fits = lp
        .achieved_sines(set, &camera.grid, &camera.amplitude)
        .map_err(wfs_error)?;
    let summary = loop_summary(&report, &fits, set.waves(), lp, wavelength);
    Ok((fits, summary))
}

/// Builds the bench's closed loop (sensor, DM, interaction matrix, reconstructor, reference).
pub fn build_loop(cfg: &LabConfig) -> Result<ClosedLoop> {
    let w = &cfg.wfs;
    let criterion = match w.used {
        UsedRule::HalfIlluminated => UsedCriterion::IlluminatedFraction(0.5),
        UsedRule::CentreInside => UsedCriterion::CentreInside,
    };
    let sensor = ShackHartmann::new(w.subapertures_across, criterion).map_err(wfs_error)?;
    let lattice = EdgeLattice::new(w.lattice_intervals, EdgeRule::Simpson).map_err(wfs_error)?;
    let l = &cfg.control;
    let regularisation = l.regularisation_kind.with_value(l.regularisation);
    let config = LoopConfig {
        wavelength: cfg.wavelength_m.get(),
        poke: optics_core::units::nm_to_m(l.poke_nm),
        regularisation,
        gain: l.gain,
        slope_noise: w.slope_noise_rad_per_d,
        reference_frames: w.reference_frames,
        seed: cfg.seed.wrapping_add(1),
    };
    ClosedLoop::new(&sensor, &lattice, cfg.build_dm()?, config).map_err(wfs_error)
}

/// Noiseless phase curves of Table 1's Airy-ring and dark-ring cases at the camera's sampling
/// (pixel figure of merit, at each case's exact-cancellation amplitude), for the Fig. 5a/5b
/// overlay. Uses [`crate::null::NullSetup`]; with a `[bandpass]`, the broadband contrast over
/// the requested band ([`crate::null::BroadbandEngine`]).
pub fn noiseless_curves(cfg: &LabConfig) -> Result<Vec<NamedCurve>> {
    let band = optional_bandpass(&cfg.bandpass, cfg.wavelength_m.get())?;
    noiseless_curves_in(cfg, band.as_ref())
}

/// [`noiseless_curves`] over `band` (the run passes the camera's propagated band).
pub(crate) fn noiseless_curves_in(
    cfg: &LabConfig,
    band: Option<&Bandpass>,
) -> Result<Vec<NamedCurve>> {
    let mut out = Vec::new();
    for base in [NullConfig::airy_ring(), NullConfig::dark_ring()] {
        let nc = NullConfig {
            image_size: cfg.camera.pupil_pixels * cfg.camera.beam_ratio,
            beam_ratio: cfg.camera.beam_ratio as f64,
            supersampling: Int::new(cfg.camera.supersampling.get())?,
            origin: cfg.origin,
            wavelength_m: Real::new(cfg.wavelength_m.get())?,
            ..base
        };
        let setup = NullSetup::new(&nc)?;
        let a0 = bessel_amplitude(setup.spot.amplitude(), setup.speckle.amplitude()).unwrap_or(0.0);
        let n = cfg.scan.curve_points.get();
        let phases = (0..n).map(|i| -PI + 2.0 * PI * i as f64 / (n - 1) as f64);
        // A one-sample band is the monochromatic curve: the band engine of one wavelength at
        // the centre is the setup's own engine again.
        let curve = match band.filter(|b| b.len() > 1) {
            None => phases
                .map(|phi| (phi, setup.engine.contrasts(a0, phi).pixel))
                .collect(),
            Some(b) => {
                let engine = BroadbandEngine::new(&setup, b.clone(), a0)?;
                phases
                    .map(|phi| (phi, engine.contrasts(a0, phi).pixel))
                    .collect()
            }
        };
        out.push((nc.case.clone(), curve));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn a_nan_in_the_dm_phase_or_the_field_stops_the_camera_and_names_the_stage() {
        let cfg = LabConfig::paper();
        let camera = Camera::new(&cfg, (4.0, 1.0)).unwrap();
        let n = camera.grid.n();
        let mut phase = Array2::zeros((n, n));
        phase[[n / 2, n / 3]] = f64::NAN;
        let e = camera.field(&phase).unwrap_err().to_string();
        assert!(e.contains("DM phase on the camera grid"), "{e}");
        let mut field = camera.field(&Array2::zeros((n, n))).unwrap();
        field[[n / 2, n / 2]] = Complex64::new(f64::INFINITY, 0.0);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let e = camera
            .expose_points(&field, &mut rng)
            .err()
            .expect("a non-finite field is rejected")
            .to_string();
        assert!(e.contains("camera intensities at the scan points"), "{e}");
        let mut image = camera.band_image(&Array2::zeros((n, n))).unwrap().0;
        image[[0, 0]] = f64::INFINITY;
        let e = camera.calibrate(image, &mut rng).unwrap_err().to_string();
        assert!(e.contains("science camera intensity"), "{e}");
    }
}
