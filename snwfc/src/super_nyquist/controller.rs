//! The loop of paper section 3 as an object whose caller owns the frames and the DM: the
//! calibration (read from the cache, or computed and cached, as [`super::run`] does), then one
//! correction step per call ([`SccController::step`]: `I-` from an SCC frame, paper eq. 1-3, the
//! least-squares coefficients and the DM command). [`super::run`] drives the same steps on the
//! frames it simulates; a Python notebook, a bench or a real camera drives this one, with the
//! simulated frame of [`SccController::frame`] or its own.
//!
//! With `control.recalibrate = false`, the perfect estimator off and the frames of
//! [`SccController::frame`] for iterations `1..=control.iterations`, the DM after the last step
//! is bit for bit the run's `dm_phase` (the Python package's round-trip test).

use super::calibration::{calibrate, command_synthesis};
use super::config::SccConfig;
use super::optics::Aberrated;
use super::physics::{add_noise, science_image_with, Setup};
use super::step::CorrectionStep;
use crate::coronagraph::FloatPrecision;
use crate::error::{config_error, Result};
use crate::progress::Progress;
use ndarray::{Array2, ArrayBase, AsArray, DataMut, Ix2};
use optics_core::ensure_finite;
use scc::cache::{self, CacheStatus};
use scc::{contrast, Calibration, Extractor, ImageScratch, ReconstructorF32};

/// The calibration of `c` around what it knows (`control.calibration`: the static part of the
/// aberrations, with the plate and a flat DM): read from `cache.dir` when `cache.enabled` and
/// the cached solution matches this configuration's sizes, else computed (and then cached).
/// Returns the calibration, what the cache did, and the calibration's rate (modes per second;
/// 0 when read). `preloaded` is the cache file already read ([`preload_calibration`]), if the
/// caller read it while it did something else.
pub(crate) fn cached_calibration(
    c: &SccConfig,
    s: &Setup,
    ex: &Extractor,
    preloaded: Option<scc::Result<scc::Reconstructor>>,
    progress: &dyn Progress,
) -> Result<(Calibration, CacheStatus, f64)> {
    let zero = Array2::zeros(s.pupil.dim());
    let e0 = s.optics.entrance(Aberrated::Known, true, &zero)?;
    ensure_finite("calibration entrance field", &e0)?;
    let key = c.calibration_key();
    let path = c.cache.dir.as_ref().map(|d| d.join(key.file_name()));
    let mut status = CacheStatus::Disabled;
    let cached = match (&path, c.cache.enabled) {
        (Some(p), true) => match preloaded.unwrap_or_else(|| cache::load(p, &key)) {
            Ok(sol)
                if sol.modes() == s.modes.len() && sol.measurements() == 2 * ex.pixels().len() =>
            {
                status = CacheStatus::Reused;
                Some(sol)
            }
            Ok(_) => {
                status = CacheStatus::Computed {
                    reason: "cache sizes do not match this configuration".into(),
                };
                None
            }
            Err(e) => {
                status = CacheStatus::Computed {
                    reason: e.to_string(),
                };
                None
            }
        },
        _ => None,
    };
    let mut rate = 0.0;
    let solution = match cached {
        Some(sol) => sol,
        None => {
            let (sol, r) = calibrate(&c.calibration_settings(), s, ex, e0, progress)?;
            rate = r;
            if let (Some(p), true) = (&path, c.cache.enabled) {
                if let Some(d) = p.parent() {
                    std::fs::create_dir_all(d).map_err(|e| scc::Error::Cache {
                        path: d.display().to_string(),
                        reason: format!("cannot create: {e}"),
                    })?;
                }
                cache::save(p, &key, &sol)?;
            }
            sol
        }
    };
    let calibration = Calibration {
        modes: s.modes.clone(),
        amplitude_rad: c.phase_rad(c.control.reference_amplitude_nm),
        solution,
    };
    Ok((calibration, status, rate))
}

/// The cache file of `c`'s calibration read and checked (BLAKE3, sizes of the header), when the
/// cache is on: what [`cached_calibration`] reads, for a caller that reads it beside other
/// work (the run reads it while it makes the raw images).
pub(crate) fn preload_calibration(c: &SccConfig) -> Option<scc::Result<scc::Reconstructor>> {
    let dir = c.cache.dir.as_ref().filter(|_| c.cache.enabled)?;
    let key = c.calibration_key();
    Some(cache::load(&dir.join(key.file_name()), &key))
}

/// The calibrated section 3 loop, one correction step per call (module docs).
pub struct SccController {
    config: SccConfig,
    setup: Setup,
    extractor: Extractor,
    calibration: Calibration,
    single: Option<ReconstructorF32>,
    step: CorrectionStep,
    images: ImageScratch,
    cache: CacheStatus,
}

impl SccController {
    /// The controller of `c` on its setup `s` (`setup(c)`): the extractor, the calibration
    /// (the run's cached calibration, progress per mode when computed) and the step's buffers.
    pub fn new(c: &SccConfig, s: Setup, progress: &dyn Progress) -> Result<Self> {
        let extractor = s.model.extractor(&s.control)?;
        let (calibration, cache, _) = cached_calibration(c, &s, &extractor, None, progress)?;
        let synthesis = command_synthesis(c.dm, c.phase_rad(c.control.reference_amplitude_nm), &s)?;
        let step = CorrectionStep::with_dm(&extractor, &calibration, s.model.grid(), synthesis);
        let single =
            (c.control.precision == FloatPrecision::F32).then(|| calibration.solution.to_f32());
        Ok(Self {
            images: s.model.make_image_scratch(),
            config: c.clone(),
            setup: s,
            extractor,
            calibration,
            single,
            step,
            cache,
        })
    }

    /// The setup (pupil, model, regions, aberrations, normalisation peak).
    pub fn setup(&self) -> &Setup {
        &self.setup
    }

    /// What the cache did for the calibration.
    pub fn cache_status(&self) -> &CacheStatus {
        &self.cache
    }

    /// The number of calibrated modes.
    pub fn modes(&self) -> usize {
        self.calibration.modes.len()
    }

    /// The simulated SCC frame (reference hole open, photon noise of `photon_noise` drawn for
    /// `iteration` as the run draws it) of the config's aberrated entrance with the DM phase
    /// `dm` (radians of wavefront on the entrance grid).
    pub fn frame(&mut self, dm: &Array2<f64>, iteration: usize) -> Result<Array2<f64>> {
        let (s, c) = (&self.setup, &self.config);
        let e = s
            .optics
            .entrance(Aberrated::Truth, c.phase_plate.enabled, dm)?;
        let n = s.model.image_size();
        let mut out = Array2::zeros((n, n));
        s.model
            .image_with_scratch(&e, true, &mut self.images, &mut out)?;
        add_noise(&mut out, &c.photon_noise, s.peak, iteration);
        Ok(out)
    }

    /// The science image (reference hole closed, over the normalisation peak) of the
    /// aberrated entrance with the DM phase `dm`.
    pub fn science(&mut self, dm: &Array2<f64>) -> Result<Array2<f64>> {
        let (s, c) = (&self.setup, &self.config);
        let e = s
            .optics
            .entrance(Aberrated::Truth, c.phase_plate.enabled, dm)?;
        science_image_with(s, &e, &mut self.images)
    }

    /// The dark-hole contrast of a science image (the run's scored pixels and estimator).
    pub fn contrast(&self, science: &Array2<f64>) -> f64 {
        contrast(science, &self.setup.score, 1.0, self.config.estimator())
    }

    /// One correction step: adds to `dm` (radians of wavefront, the entrance grid) the
    /// correction computed from the SCC `frame` (the model's image size) at the config's loop
    /// gain. Both may be views (e.g. numpy arrays borrowed without a copy). Errors name the
    /// first non-finite stage ([`CorrectionStep`]) or the wrong shape.
    pub fn step<'a, S: DataMut<Elem = f64>>(
        &mut self,
        frame: impl AsArray<'a, f64, Ix2>,
        dm: &mut ArrayBase<S, Ix2>,
    ) -> Result<()> {
        let frame = frame.into();
        let m = self.setup.model.image_size();
        if frame.dim() != (m, m) {
            return Err(config_error(
                "frame",
                format!("{}x{}", frame.nrows(), frame.ncols()),
                format!("{m}x{m} (the image size)"),
            ));
        }
        let n = self.setup.pupil.dim();
        if dm.dim() != n {
            return Err(config_error(
                "dm",
                format!("{}x{}", dm.nrows(), dm.ncols()),
                format!("{}x{} (the entrance grid)", n.0, n.1),
            ));
        }
        self.step.apply(
            &self.extractor,
            &self.calibration,
            self.config.control.gain,
            self.single.as_ref(),
            frame,
            dm,
        )
    }

    /// The last step's `I-` measurement (real parts then imaginary parts, one per dark-hole
    /// pixel).
    pub fn measurement(&self) -> &[f64] {
        self.step.measurement()
    }

    /// The last step's least-squares coefficients (one per mode, gain applied).
    pub fn coefficients(&self) -> &[f64] {
        self.step.coefficients()
    }
}
