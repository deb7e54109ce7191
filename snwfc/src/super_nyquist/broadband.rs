//! Section 3 in broadband light: the super-Nyquist SCC run of [`super`]
//! with a `[bandpass]` table. Each wavelength of the band is propagated with its own phase
//! (the aberrations, the sine plate and the DM are OPDs: radians at `lambda_ref` scale as
//! `lambda_ref / lambda`), through an occulter of fixed angular size (5.6 `lambda_ref/D` is
//! `5.6 lambda_ref / lambda` `lambda/D`), and the detector image is the weighted sum on one
//! grid fixed in angle ([`scc::BroadbandScc`]; the side-lobe separation condition over the
//! band is checked there and refuses `reference_hole.separation_d` below its limit).
//!
//! The run reports, with the monochromatic run's regions, modes and contrast estimator:
//! - the raw dark-hole contrast (with and without the plate), normalised to the broadband
//!   non-coronagraphic peak of the initial field (`normalisation`);
//! - the corrected contrast with the **monochromatic calibration** (the monochromatic run's
//!   interaction matrix and side-lobe mask at `lambda_ref`, applied to broadband frames) and
//!   with the **broadband calibration** ([`scc::BroadbandResponse`]: the interaction matrix
//!   with every wavelength, and the band's union side-lobe mask);
//! - the super-Nyquist spot's radial smear: each wavelength's copy of the plate's spot,
//!   located by a parabolic fit to its peak in that wavelength's image on the fixed grid,
//!   against the expected `f lambda / lambda_ref` (`f` the plate's cycles per D), and the
//!   spread `f (lambda_max - lambda_min) / lambda_ref` over the band;
//! - the fringe blurring: the fringe visibility `sum |I-| / sum_pixels sum_k w_k |A_k R_k|`
//!   over the dark hole (the extracted broadband fringe modulus over the incoherent sum of the
//!   per-wavelength fringe amplitudes; 1 for a monochromatic frame whose lobe is fully
//!   extracted) and the side-lobe energy (`sum |FFT I|^2` over the union mask, over the
//!   squared peak) of the initial SCC frame.

use super::calibration::{calibrate, CalibrationSettings};
use super::config::{Normalisation, SccConfig};
use super::correction::{SccCamera, SccEstimate, SccLeastSquares, SccPlant};
use super::optics::Aberrated;
use super::physics::{setup, Setup};
use super::run::Progress;
use crate::error::Result;
use control::CorrectionLoop;
use dm::{CommandSynthesis, ModeSynthesis};
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::{ensure_finite, Bandpass, Grid};
use scc::{
    contrast, BroadbandResponse, BroadbandScc, Calibration, Extractor, Method, Reconstructor,
    ReferenceHole, SccModel,
};
use serde::Serialize;
use std::time::Instant;

/// The spot's radial smear ([`super::broadband`] module docs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpotSmear {
    /// Each wavelength's measured copy, distance from the star, `lambda_ref/D`.
    pub measured_lambda_d: Vec<f64>,
    /// Each wavelength's expected copy, `f lambda / lambda_ref`.
    pub expected_lambda_d: Vec<f64>,
    /// Measured spread over the band (max - min), `lambda_ref/D`.
    pub smear_lambda_d: f64,
    /// Expected spread `f (lambda_max - lambda_min) / lambda_ref`.
    pub expected_smear_lambda_d: f64,
}

/// The fringe blurring ([`super::broadband`] module docs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FringeBlur {
    /// `sum |I-| / sum_pixels sum_k w_k |A_k R_k|` over the dark hole, initial frame.
    pub visibility: f64,
    /// Side-lobe energy of the initial frame over the squared normalisation peak.
    pub sidelobe_energy: f64,
}

/// What a broadband run reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BroadbandSccSummary {
    /// Fractional width of the band.
    pub fractional_width: f64,
    /// The band's wavelengths, m.
    pub wavelengths_m: Vec<f64>,
    /// The reference hole's separation, D.
    pub separation_d: f64,
    /// The band's limit on it, D ([`scc::minimum_separation_d`]).
    pub minimum_separation_d: f64,
    /// Raw contrast in the scored dark hole (plate in when enabled).
    pub raw_contrast: f64,
    /// Raw contrast without the plate.
    pub raw_contrast_without_plate: f64,
    /// Corrected contrast with the monochromatic calibration (per iteration after the raw).
    pub corrected_monochromatic_calibration: Vec<f64>,
    /// Corrected contrast with the broadband calibration (per iteration after the raw).
    pub corrected_broadband_calibration: Vec<f64>,
    /// The spot's radial smear (plate enabled; empty lists otherwise).
    pub spot: SpotSmear,
    /// The fringe blurring.
    pub fringe: FringeBlur,
    /// Seconds of the monochromatic calibration.
    pub monochromatic_calibration_s: f64,
    /// Seconds of the broadband calibration.
    pub broadband_calibration_s: f64,
    /// Calibrated modes.
    pub modes: usize,
    /// Seconds of the whole run.
    pub runtime_s: f64,
}

impl SccConfig {
    /// `configs/scc-broadband.toml`: the paper's set-up with a 10% band of 5 wavelengths and
    /// the reference hole at 1.75 D and 45 degrees (clear of the central MTF peak over a 20%
    /// band, and unwrapped at beam ratio 4).
    pub fn broadband() -> Self {
        let mut c = Self::default();
        c.reference_hole.separation_d = 1.75;
        c.reference_hole.angle_deg = 45.0;
        c.bandpass = Some(crate::null::BandpassConfig::uniform(0.1, 5));
        c
    }
}

/// The broadband optics of a configuration: the monochromatic setup at the band's centre
/// (regions, modes, the centre model) and the per-wavelength camera.
pub struct BroadbandSetup {
    /// The monochromatic setup at `wavelength_m`.
    pub setup: Setup,
    /// The camera over the band.
    pub scc: BroadbandScc,
}

/// Builds the monochromatic setup and one SCC model per wavelength of `band`: the same pupil,
/// apodizer, stop and hole, the occulter scaled to its fixed angular size.
pub fn broadband_setup(c: &SccConfig, band: &Bandpass) -> Result<BroadbandSetup> {
    let setup = setup(c)?;
    let centre = c.wavelength_m.get();
    let cor = setup.model.coronagraph();
    let mut models = Vec::with_capacity(band.len());
    for &l in band.wavelengths() {
        let mut fm = c.coronagraph.focal_mask.clone();
        fm.diameter_lambda_d *= centre / l;
        let aplc = coronagraph::Aplc::new(
            cor.pupil().clone(),
            cor.apodizer().clone(),
            fm.build()?,
            cor.lyot_stop().clone(),
            c.image_size,
        )?;
        let h = setup.model.hole();
        let hole = ReferenceHole::new(h.separation_d(), h.diameter_d(), h.angle_deg())?;
        models.push(SccModel::new(
            aplc,
            hole,
            l,
            c.reference_hole.sideband_radius_d,
        )?);
    }
    let scc = BroadbandScc::new(band.clone(), models)?;
    Ok(BroadbandSetup { setup, scc })
}

/// One entrance field per wavelength of `b`'s band, each at its own wavelength through the
/// setup's instrument ([`super::SccOptics::entrance_at`]: the phases are radians at
/// `wavelength_m`, so at `lambda` they are scaled by `lambda_ref / lambda`).
pub fn entrances(
    b: &BroadbandSetup,
    aberrated: Aberrated,
    plate: bool,
    dm: &Array2<f64>,
) -> Result<Vec<Array2<Complex64>>> {
    b.scc
        .bandpass()
        .wavelengths()
        .iter()
        .map(|&l| b.setup.optics.entrance_at(aberrated, plate, dm, l))
        .collect()
}

/// Runs the broadband experiment (module docs) for `c` and its `[bandpass]` table.
pub fn run_broadband(c: &SccConfig, progress: &dyn Progress) -> Result<BroadbandSccSummary> {
    let t0 = Instant::now();
    let band = crate::null::optional_bandpass(&c.bandpass, c.wavelength_m.get())?
        .unwrap_or(Bandpass::monochromatic(c.wavelength_m.get())?);
    let b = broadband_setup(c, &band)?;
    let s = &b.setup;
    let zero = Array2::zeros(s.pupil.dim());
    let plate = c.phase_plate.enabled;
    let mut scratch = b.scc.make_scratch();
    // Normalisation: the broadband non-coronagraphic peak (focal mask out, hole closed).
    let peak_field = match c.normalisation {
        Normalisation::Initial => entrances(&b, Aberrated::Truth, plate, &zero)?,
        Normalisation::Unaberrated => entrances(&b, Aberrated::Unaberrated, false, &zero)?,
    };
    let peak = b
        .scc
        .image(&peak_field, false, false, &mut scratch)?
        .iter()
        .fold(0.0f64, |m, v| m.max(*v));
    ensure_finite("broadband normalisation peak", &peak)?;
    let est = c.estimator();
    let mut science = |dm: &Array2<f64>, with_plate: bool| -> Result<Array2<f64>> {
        let e = entrances(&b, Aberrated::Truth, with_plate, dm)?;
        let mut img = b.scc.image(&e, false, true, &mut scratch)?;
        img.mapv_inplace(|v| v / peak);
        ensure_finite("broadband science image", &img)?;
        Ok(img)
    };
    let raw = contrast(&science(&zero, plate)?, &s.score, 1.0, est);
    let raw_no_plate = if plate {
        contrast(&science(&zero, false)?, &s.score, 1.0, est)
    } else {
        raw
    };
    let spot = spot_smear(&b)?;
    // The two extractors and calibrations.
    let mono_ex = s.model.extractor(&s.control)?;
    let band_ex = broadband_extractor(&b)?;
    let tc = Instant::now();
    let e0 = s.optics.entrance(Aberrated::Known, plate, &zero)?;
    let (mono_solution, _) = calibrate(&c.calibration_settings(), s, &mono_ex, e0, progress)?;
    let monochromatic_calibration_s = tc.elapsed().as_secs_f64();
    let tb = Instant::now();
    let (band_solution, response) =
        calibrate_broadband(&c.calibration_settings(), &b, &band_ex, progress)?;
    let broadband_calibration_s = tb.elapsed().as_secs_f64();
    let amplitude = c.phase_rad(c.control.reference_amplitude_nm);
    let grid = *s.model.grid();
    // Fringe blurring on the initial frame.
    let frame0 = b.scc.image(
        &entrances(&b, Aberrated::Truth, plate, &zero)?,
        true,
        true,
        &mut scratch,
    )?;
    let fringe = fringe_blur(&b, &band_ex, &response, &frame0, peak, plate)?;
    // Corrections: the one correction loop with the band camera.
    let correct = |ex: &Extractor, solution: Reconstructor| -> Result<Vec<f64>> {
        let calibration = Calibration {
            modes: s.modes.clone(),
            amplitude_rad: amplitude,
            solution,
        };
        let synthesis = CommandSynthesis::Fourier(ModeSynthesis::new(&s.modes, &grid, amplitude));
        let camera = SccCamera::broadband(&b, peak);
        let mut plant = SccPlant::new(camera, plate, synthesis, s.modes.len());
        let estimator = SccEstimate::scc(ex);
        let estimate_len = 2 * ex.pixels().len();
        let controller = SccLeastSquares {
            calibration,
            gain: c.control.gain,
            single: None,
            settings: c.calibration_settings(),
            extractor: ex,
        };
        let modes = s.modes.len();
        let mut correction = CorrectionLoop::new(estimator, controller, modes, estimate_len);
        let mut out = Vec::new();
        correction.run(&mut plant, c.control.iterations, |_, plant| {
            out.push(contrast(&plant.science()?, &s.score, 1.0, est));
            Ok(())
        })?;
        Ok(out)
    };
    let corrected_monochromatic_calibration = correct(&mono_ex, mono_solution)?;
    let corrected_broadband_calibration = correct(&band_ex, band_solution)?;
    Ok(BroadbandSccSummary {
        fractional_width: band.fractional_width(),
        wavelengths_m: band.wavelengths().to_vec(),
        separation_d: s.model.hole().separation_d(),
        minimum_separation_d: b.scc.minimum_separation_d(),
        raw_contrast: raw,
        raw_contrast_without_plate: raw_no_plate,
        corrected_monochromatic_calibration,
        corrected_broadband_calibration,
        spot,
        fringe,
        monochromatic_calibration_s,
        broadband_calibration_s,
        modes: s.modes.len(),
        runtime_s: t0.elapsed().as_secs_f64(),
    })
}

/// The broadband calibration ([`scc::BroadbandResponse`]): linearised around each
/// wavelength's entrance field with the aberrations the calibration knows
/// (`control.calibration`) and the plate, measured at `extractor`'s dark-hole pixels; the
/// interaction matrix of the setup's Fourier modes poked by `settings.amplitude_rad` and its
/// least squares with `settings.regularisation` (unweighted, whatever `settings.weighting`).
pub fn calibrate_broadband<'a>(
    settings: &CalibrationSettings,
    b: &'a BroadbandSetup,
    extractor: &Extractor,
    progress: &dyn Progress,
) -> Result<(Reconstructor, BroadbandResponse<'a>)> {
    let s = &b.setup;
    let zero = Array2::zeros(s.pupil.dim());
    let e0s = entrances(b, Aberrated::Known, true, &zero)?;
    let response = BroadbandResponse::new(&b.scc, e0s, extractor.pixels())?;
    let amplitude = settings.amplitude_rad;
    let grid = *s.model.grid();
    let modes = &s.modes;
    progress.start("broadband calibration", modes.len() as u64);
    let im = response.interaction_matrix(
        modes.len(),
        amplitude,
        &|m, phi| phi.assign(&modes.modes()[m].phase_map(&grid)),
        &|| progress.tick(),
    )?;
    let solution = Reconstructor::new(&im, settings.regularisation, Method::NormalEquations)
        .map_err(scc::Error::from)?;
    Ok((solution, response))
}

/// The broadband side-lobe extractor: the band's union mask on the control region.
pub fn broadband_extractor(b: &BroadbandSetup) -> Result<Extractor> {
    let s = &b.setup;
    Ok(Extractor::new(
        s.model.image_size(),
        b.scc.sideband_mask().to_vec(),
        &s.control,
        *s.model.sideband(),
    )?)
}

/// Each wavelength's spot copy (plate alone, no aberrations, hole closed; empty without a plate) located by a
/// parabolic fit to its peak pixel on the fixed grid.
pub fn spot_smear(b: &BroadbandSetup) -> Result<SpotSmear> {
    let s = &b.setup;
    let band = b.scc.bandpass();
    if !s.optics.has_plate() {
        return Ok(SpotSmear {
            measured_lambda_d: vec![],
            expected_lambda_d: vec![],
            smear_lambda_d: 0.0,
            expected_smear_lambda_d: 0.0,
        });
    }
    let zero = Array2::zeros(s.pupil.dim());
    let e = entrances(b, Aberrated::Unaberrated, true, &zero)?;
    let mut scratch = b.scc.make_scratch();
    b.scc.compute_images(&e, false, true, &mut scratch)?;
    let grid = s.model.image_grid();
    let r0 = s.spot.0.hypot(s.spot.1);
    let reach = 0.6 * r0 * band.fractional_width() + 2.0;
    let mut measured = Vec::new();
    for img in b.scc.images(&scratch) {
        let (x, y) = peak_near(img, &grid, s.spot, reach);
        measured.push(x.hypot(y));
    }
    let expected: Vec<f64> = band
        .wavelengths()
        .iter()
        .map(|l| r0 * l / band.centre())
        .collect();
    let spread = |v: &[f64]| {
        v.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b))
            - v.iter().fold(f64::INFINITY, |a, &b| a.min(b))
    };
    Ok(SpotSmear {
        smear_lambda_d: spread(&measured),
        expected_smear_lambda_d: spread(&expected),
        measured_lambda_d: measured,
        expected_lambda_d: expected,
    })
}

/// The sub-pixel peak `(x, y)` (`lambda_ref/D`) of `img` within `reach` of `near`: the
/// brightest pixel, refined by a parabola through it and its neighbours on each axis.
fn peak_near(img: &Array2<f64>, grid: &Grid, near: (f64, f64), reach: f64) -> (f64, f64) {
    let n = img.nrows();
    let mut best = (0, 0, f64::NEG_INFINITY);
    for r in 1..n - 1 {
        for col in 1..n - 1 {
            let (x, y) = (grid.coord(col), grid.coord(r));
            if (x - near.0).hypot(y - near.1) <= reach && img[[r, col]] > best.2 {
                best = (r, col, img[[r, col]]);
            }
        }
    }
    let (r, col, _) = best;
    let vertex = |m: f64, z: f64, p: f64| {
        let d = m - 2.0 * z + p;
        if d == 0.0 {
            0.0
        } else {
            0.5 * (m - p) / d
        }
    };
    let dxp = vertex(img[[r, col - 1]], img[[r, col]], img[[r, col + 1]]);
    let dyp = vertex(img[[r - 1, col]], img[[r, col]], img[[r + 1, col]]);
    let du = grid.pixel_scale();
    (grid.coord(col) + dxp * du, grid.coord(r) + dyp * du)
}

/// The fringe visibility and side-lobe energy of the initial frame (module docs).
fn fringe_blur(
    b: &BroadbandSetup,
    ex: &Extractor,
    response: &BroadbandResponse<'_>,
    frame: &Array2<f64>,
    peak: f64,
    plate: bool,
) -> Result<FringeBlur> {
    let measured = ex.extract_dh(frame)?;
    let zero = Array2::zeros(b.setup.pupil.dim());
    let e = entrances(b, Aberrated::Truth, plate, &zero)?;
    let incoherent = response.fringe_amplitudes(&e)?;
    let num: f64 = measured.iter().map(|z| z.norm()).sum();
    let den: f64 = incoherent.iter().sum();
    let mut spectrum = vec![Complex64::default(); ex.mask().len()];
    ex.mask_spectrum(frame, &mut spectrum)?;
    let energy: f64 = spectrum.iter().map(|z| z.norm_sqr()).sum();
    let n = frame.nrows() as f64;
    Ok(FringeBlur {
        visibility: num / den,
        sidelobe_energy: energy / (n * n * peak * peak),
    })
}
