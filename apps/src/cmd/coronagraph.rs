//! `snwfc coronagraph`: the GPI pupil and APLC of the paper's section 3, with and without the
//! section's aberrations (power-law phase and amplitude screens, first Zernikes removed).
//!
//! Writes into the output folder: `pupil.fits`, `apodizer.fits` / `.png`, `lyot_stop.fits` /
//! `.png`, `image.fits` / `.png` (contrast, no aberrations), `image_aberrated.fits` / `.png`,
//! `phase_screen.fits` (radians, after the Zernike removal), `contrast_curve.csv` / `.png`
//! (mean and robust std per lambda/D annulus, log y-axis) and `summary.json`. Contrast is the
//! intensity over the peak of the matching non-coronagraphic image (focal mask removed,
//! apodizer and Lyot stop in place, no aberrations).
//!
//! The whole config is validated and every optical element is built and designed before the
//! output folder is created, so a bad config leaves no file behind.

use crate::output::{self, Curve, HeaderCard, ImagePlot, LinePlot, Scale};
use crate::RunArgs;
use anyhow::{bail, Context, Result};
use coronagraph::{
    annulus_mean, design_apodizer, radial_profile, Aplc, Apodizer, ApodizerDesign, DesignCriterion,
    FocalPlaneMask, LyotStop, RadialBin,
};
use ndarray::{Array2, Zip};
use num_complex::Complex64;
use optics_core::{weighted_rms, AmplitudeMask, Grid, PowerLawScreen, RmsBand, ZernikeBasis};
use pupil::{gpi, ObstructedAperture};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// The config file (`configs/gpi-aplc.toml`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoronagraphConfig {
    /// Wavelength, m (converts nm of wavefront error to radians; FITS headers).
    pub wavelength_m: f64,
    /// Pupil diameter in pixels (the grid is exactly one pupil across).
    pub pupil_pixels: usize,
    /// Side of the final image, pixels (beam ratio = image_size / pupil_pixels).
    pub image_size: usize,
    /// Supersampling of the grey pupil and Lyot stop.
    #[serde(default = "default_supersampling")]
    pub supersampling: usize,
    /// Lyot-plane grid side in pixels (default: the pupil's); larger lets a stop exceed 1 D.
    #[serde(default)]
    pub lyot_pixels: Option<usize>,
    /// Entrance pupil.
    pub pupil: PupilConfig,
    /// Focal-plane mask.
    pub focal_mask: FocalMaskConfig,
    /// Apodizer design.
    pub apodizer: ApodizerConfig,
    /// Lyot stop.
    pub lyot_stop: LyotStopConfig,
    /// Aberrations of the "aberrated" image.
    pub aberrations: AberrationConfig,
    /// Contrast curve binning.
    #[serde(default)]
    pub contrast: ContrastConfig,
}

fn default_supersampling() -> usize {
    4
}

/// Which entrance pupil.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PupilConfig {
    /// `gpi` (Gemini South, literature.md section 1), `gpi-symmetric` (four 0.01 m vanes) or
    /// `circular` (clear).
    pub kind: String,
}

/// The occulting disk.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FocalMaskConfig {
    /// Diameter, lambda/D (GPI H: 5.6).
    pub diameter_lambda_d: f64,
    /// MFT samples per lambda/D on the mask.
    #[serde(default = "default_mask_sampling")]
    pub samples_per_lambda_d: f64,
}

fn default_mask_sampling() -> f64 {
    6.0
}

/// The apodizer.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ApodizerConfig {
    /// `eigen` (designed) or `none` (classical Lyot).
    pub design: String,
    /// `max-peak-throughput` or `largest-eigenvalue`.
    #[serde(default = "default_criterion")]
    pub criterion: String,
    /// Eigenfunctions examined by `max-peak-throughput`.
    #[serde(default = "default_candidates")]
    pub candidates: usize,
}

fn default_criterion() -> String {
    "max-peak-throughput".into()
}

fn default_candidates() -> usize {
    8
}

/// The Lyot stop.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LyotStopConfig {
    /// `gpi-080m12_04` (GPI H), `pupil` (equal to the entrance pupil) or `annular`.
    pub kind: String,
    /// `annular`: outer diameter in D.
    #[serde(default)]
    pub outer_diameter: Option<f64>,
    /// `annular`: inner diameter in D.
    #[serde(default)]
    pub inner_diameter: Option<f64>,
    /// `annular`: spider width in D (angles and offsets of the GPI vanes).
    #[serde(default)]
    pub spider_width: Option<f64>,
}

/// Section 3's aberrations.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AberrationConfig {
    /// Phase screen rms, nm of wavefront (paper: 40).
    pub phase_rms_nm: f64,
    /// Fractional amplitude error rms (paper: 0.01).
    pub amplitude_rms: f64,
    /// PSD exponent of both screens (paper: -2).
    #[serde(default = "default_exponent")]
    pub exponent: f64,
    /// `dm` (normalise the rms below n_actuators / 2 cycles per aperture, the first author's
    /// choice) or `all`.
    #[serde(default = "default_band")]
    pub rms_band: String,
    /// DM actuators across the pupil (sets the `dm` band; paper: 32).
    #[serde(default = "default_actuators")]
    pub n_actuators: usize,
    /// Zernikes (Noll) removed from the phase by least squares over the pupil (paper: 21).
    pub zernikes_removed: usize,
    /// Seed of the phase screen; the amplitude screen uses `seed + 1`.
    pub seed: u64,
}

fn default_exponent() -> f64 {
    -2.0
}

fn default_band() -> String {
    "dm".into()
}

fn default_actuators() -> usize {
    32
}

/// Contrast-curve binning.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContrastConfig {
    /// Annulus width, lambda/D.
    pub bin_width_lambda_d: f64,
    /// Outer radius of the curve, lambda/D.
    pub max_radius_lambda_d: f64,
}

impl Default for ContrastConfig {
    fn default() -> Self {
        Self {
            bin_width_lambda_d: 1.0,
            max_radius_lambda_d: 60.0,
        }
    }
}

/// `apodizer` in summary.json.
#[derive(Debug, Serialize)]
struct ApodizerSummary {
    design: String,
    criterion: String,
    eigenvalue: f64,
    top_eigenvalues: Vec<f64>,
    throughput: f64,
    peak_throughput: f64,
    mask_samples: usize,
    eigen_residual: f64,
    design_seconds: f64,
}

/// `pupil` in summary.json.
#[derive(Debug, Serialize)]
struct PupilSummary {
    kind: String,
    diameter_m: f64,
    area_m2: f64,
    analytic_area_m2: Option<f64>,
    area_relative_error: Option<f64>,
    obscuration_ratio: f64,
    pixels: usize,
}

/// `aberrations` in summary.json.
#[derive(Debug, Serialize)]
struct AberrationSummary {
    phase_rms_nm: f64,
    amplitude_rms: f64,
    zernikes_removed: usize,
    exponent: f64,
    rms_band: String,
    rms_band_cutoff_cpa: Option<f64>,
    phase_rms_after_zernike_removal_nm: f64,
    phase_rms_total_before_removal_nm: f64,
    seed: u64,
}

#[derive(Debug, Serialize)]
struct CurvePoint {
    r_lambda_d: f64,
    mean: f64,
    robust_std: f64,
}

#[derive(Debug, Serialize)]
struct Summary {
    wavelength_m: f64,
    pupil_pixels: usize,
    image_size: usize,
    beam_ratio: f64,
    focal_mask_diameter_lambda_d: f64,
    focal_mask_samples_per_lambda_d: f64,
    lyot_stop: String,
    apodizer: ApodizerSummary,
    pupil: PupilSummary,
    contrast_normalisation: &'static str,
    robust_std: &'static str,
    contrast_curve: Vec<CurvePoint>,
    contrast_curve_aberrated: Vec<CurvePoint>,
    mean_contrast_5_15: f64,
    mean_contrast_19_51: f64,
    mean_contrast_5_15_aberrated: f64,
    mean_contrast_19_51_aberrated: f64,
    aberrations: AberrationSummary,
    aplc_image_seconds: f64,
}

/// Everything computed before any file is written.
struct Results {
    summary: Summary,
    pupil: Array2<f64>,
    apodizer: Array2<f64>,
    lyot_stop: Array2<f64>,
    image: Array2<f64>,
    image_aberrated: Array2<f64>,
    phase: Array2<f64>,
    curve: Vec<RadialBin>,
    curve_aberrated: Vec<RadialBin>,
}

fn check(cond: bool, msg: impl FnOnce() -> String) -> Result<()> {
    if cond {
        Ok(())
    } else {
        bail!("{}", msg())
    }
}

/// Range checks the library constructors do not make (they check the rest).
fn validate(c: &CoronagraphConfig) -> Result<()> {
    check(c.wavelength_m.is_finite() && c.wavelength_m > 0.0, || {
        format!("wavelength_m = {} must be finite and > 0", c.wavelength_m)
    })?;
    check((8..=4096).contains(&c.pupil_pixels), || {
        format!("pupil_pixels = {} must be in [8, 4096]", c.pupil_pixels)
    })?;
    check(
        c.image_size >= c.pupil_pixels && c.image_size <= 16384,
        || {
            format!(
                "image_size = {} must be in [pupil_pixels = {}, 16384]",
                c.image_size, c.pupil_pixels
            )
        },
    )?;
    let a = &c.aberrations;
    check(a.phase_rms_nm.is_finite() && a.phase_rms_nm >= 0.0, || {
        format!(
            "aberrations.phase_rms_nm = {} must be finite and >= 0",
            a.phase_rms_nm
        )
    })?;
    check(
        a.amplitude_rms.is_finite() && (0.0..=0.5).contains(&a.amplitude_rms),
        || {
            format!(
                "aberrations.amplitude_rms = {} must be in [0, 0.5]",
                a.amplitude_rms
            )
        },
    )?;
    check((1..=256).contains(&a.n_actuators), || {
        format!(
            "aberrations.n_actuators = {} must be in [1, 256]",
            a.n_actuators
        )
    })?;
    check(a.zernikes_removed <= 231, || {
        format!(
            "aberrations.zernikes_removed = {} must be at most 231",
            a.zernikes_removed
        )
    })?;
    let k = &c.contrast;
    check(
        k.bin_width_lambda_d.is_finite()
            && k.bin_width_lambda_d > 0.0
            && k.max_radius_lambda_d.is_finite()
            && k.max_radius_lambda_d >= k.bin_width_lambda_d,
        || {
            format!(
                "contrast: bin_width_lambda_d = {} must be > 0 and max_radius_lambda_d = {} at \
                 least one bin",
                k.bin_width_lambda_d, k.max_radius_lambda_d
            )
        },
    )?;
    Ok(())
}

fn screen(a: &AberrationConfig, rms: f64) -> Result<PowerLawScreen> {
    let band = match a.rms_band.as_str() {
        "dm" => RmsBand::dm_band(a.n_actuators),
        "all" => RmsBand::All,
        other => bail!("aberrations.rms_band = \"{other}\": expected \"dm\" or \"all\""),
    };
    Ok(PowerLawScreen::new(a.exponent, rms)
        .context("aberrations")?
        .with_band(band)?)
}

fn to_points(bins: &[RadialBin]) -> Vec<CurvePoint> {
    bins.iter()
        .map(|b| CurvePoint {
            r_lambda_d: b.r_lambda_d,
            mean: b.mean,
            robust_std: b.robust_std,
        })
        .collect()
}

fn compute(c: &CoronagraphConfig) -> Result<Results> {
    validate(c)?;
    let grid = Grid::pupil_across(c.pupil_pixels)?;
    let ss = c.supersampling;
    let (pupil_map, aperture): (Array2<f64>, Option<ObstructedAperture>) =
        match c.pupil.kind.as_str() {
            "gpi" => {
                let ap = gpi::pupil_aperture();
                (ap.mask(&grid, ss)?, Some(ap))
            }
            "gpi-symmetric" => {
                let ap = gpi::symmetric_pupil_aperture();
                (ap.mask(&grid, ss)?, Some(ap))
            }
            "circular" => (pupil::circular_pupil(&grid, ss)?, None),
            other => bail!(
                "pupil.kind = \"{other}\": expected \"gpi\", \"gpi-symmetric\" or \"circular\""
            ),
        };
    let pupil_mask = AmplitudeMask::new(grid, pupil_map.clone())?;
    let fm = &c.focal_mask;
    let fpm = FocalPlaneMask::occulting_disk(fm.diameter_lambda_d, fm.samples_per_lambda_d)?;
    // The image field of view is 1 / dx = pupil_pixels lambda/D wide.
    let field = c.pupil_pixels as f64;
    check(fm.diameter_lambda_d <= field, || {
        format!(
            "focal mask diameter = {} lambda/D is larger than the image field of view, {field} \
             lambda/D",
            fm.diameter_lambda_d
        )
    })?;
    let lyot_pixels = c.lyot_pixels.unwrap_or(c.pupil_pixels);
    let lyot_grid = coronagraph::lyot_grid_for(&grid, lyot_pixels)?;
    let ls = &c.lyot_stop;
    let template = aperture.clone().unwrap_or_else(gpi::pupil_aperture);
    let stop = match ls.kind.as_str() {
        "gpi-080m12_04" => LyotStop::gpi_080m12_04(&lyot_grid, ss)?,
        "pupil" => {
            let map = match &aperture {
                Some(ap) => ap.mask(&lyot_grid, ss)?,
                None => pupil::circular_pupil(&lyot_grid, ss)?,
            };
            LyotStop::new(lyot_grid, map)?
        }
        "annular" => {
            let get = |v: Option<f64>, name: &str| {
                v.with_context(|| format!("lyot_stop.{name} is required for kind = \"annular\""))
            };
            LyotStop::annular(
                &lyot_grid,
                &template,
                get(ls.outer_diameter, "outer_diameter")?,
                get(ls.inner_diameter, "inner_diameter")?,
                get(ls.spider_width, "spider_width")?,
                ss,
            )
            .context("lyot_stop")?
        }
        other => bail!(
            "lyot_stop.kind = \"{other}\": expected \"gpi-080m12_04\", \"pupil\" or \"annular\""
        ),
    };
    let ab = &c.aberrations;
    let phase_rms_rad = 2.0 * std::f64::consts::PI * ab.phase_rms_nm * 1e-9 / c.wavelength_m;
    let phase_screen = screen(ab, phase_rms_rad)?;
    let amp_screen = screen(ab, ab.amplitude_rms)?;
    let criterion = match c.apodizer.criterion.as_str() {
        "max-peak-throughput" => DesignCriterion::MaxPeakThroughput {
            candidates: c.apodizer.candidates.max(1),
        },
        "largest-eigenvalue" => DesignCriterion::LargestEigenvalue,
        other => bail!(
            "apodizer.criterion = \"{other}\": expected \"max-peak-throughput\" or \
             \"largest-eigenvalue\""
        ),
    };
    let t0 = Instant::now();
    let (apodizer, design): (Apodizer, Option<ApodizerDesign>) = match c.apodizer.design.as_str() {
        "eigen" => {
            let d = design_apodizer(&pupil_mask, &fpm, criterion, 6)?;
            (d.apodizer.clone(), Some(d))
        }
        "none" => (Apodizer::clear(grid), None),
        other => bail!("apodizer.design = \"{other}\": expected \"eigen\" or \"none\""),
    };
    let design_seconds = t0.elapsed().as_secs_f64();
    let apod_map = apodizer.transmission().clone();
    let stop_map = stop.transmission().clone();
    let aplc = Aplc::new(pupil_mask, apodizer, fpm, stop, c.image_size)?;

    // Aberrations: phase screen minus its first Zernikes (least squares over the pupil), and
    // an amplitude screen 1 + a.
    let wl = c.wavelength_m;
    let raw_phase = phase_screen.generate(&grid, &pupil_map, ab.seed)?;
    let phase = if ab.zernikes_removed > 0 {
        let z = ZernikeBasis::new(&grid, ab.zernikes_removed, 0.5)?;
        z.remove(&raw_phase, &pupil_map, ab.zernikes_removed)?.0
    } else {
        raw_phase.clone()
    };
    let amplitude = amp_screen.generate(&grid, &pupil_map, ab.seed.wrapping_add(1))?;
    let star = aplc.entrance(wl)?;
    let mut aberrated = star.clone();
    Zip::from(&mut aberrated.field)
        .and(&phase)
        .and(&amplitude)
        .for_each(|e, &p, &a| *e *= Complex64::from_polar(1.0 + a, p));

    let peak = aplc.reference_peak(wl)?;
    let mut scratch = aplc.make_scratch(wl)?;
    let mut image = Array2::zeros((c.image_size, c.image_size));
    let t1 = Instant::now();
    aplc.image_with_scratch(&star, &mut image, &mut scratch)?;
    let aplc_image_seconds = t1.elapsed().as_secs_f64();
    let mut image_aberrated = Array2::zeros((c.image_size, c.image_size));
    aplc.image_with_scratch(&aberrated, &mut image_aberrated, &mut scratch)?;
    image.mapv_inplace(|v| v / peak);
    image_aberrated.mapv_inplace(|v| v / peak);

    let ig = *aplc.image_grid();
    let k = &c.contrast;
    let curve = radial_profile(
        &image,
        &ig,
        1.0,
        k.bin_width_lambda_d,
        k.max_radius_lambda_d,
    );
    let curve_aberrated = radial_profile(
        &image_aberrated,
        &ig,
        1.0,
        k.bin_width_lambda_d,
        k.max_radius_lambda_d,
    );
    let to_nm = |rad: f64| rad * wl / (2.0 * std::f64::consts::PI) * 1e9;
    let d_m = gpi::PRIMARY_DIAMETER_M;
    let area_d2 = pupil::open_area(&grid, &pupil_map);
    let analytic = match &aperture {
        Some(ap) => Some(ap.analytic_area()),
        None => Some(std::f64::consts::PI / 4.0),
    };
    let summary = Summary {
        wavelength_m: wl,
        pupil_pixels: c.pupil_pixels,
        image_size: c.image_size,
        beam_ratio: c.image_size as f64 / c.pupil_pixels as f64,
        focal_mask_diameter_lambda_d: fm.diameter_lambda_d,
        focal_mask_samples_per_lambda_d: fm.samples_per_lambda_d,
        lyot_stop: ls.kind.clone(),
        apodizer: match &design {
            Some(d) => ApodizerSummary {
                design: "eigen".into(),
                criterion: c.apodizer.criterion.clone(),
                eigenvalue: d.eigenvalue,
                top_eigenvalues: d.top_eigenvalues.clone(),
                throughput: d.throughput,
                peak_throughput: d.peak_throughput,
                mask_samples: d.mask_samples,
                eigen_residual: d.residual,
                design_seconds,
            },
            None => ApodizerSummary {
                design: "none".into(),
                criterion: "none".into(),
                eigenvalue: 0.0,
                top_eigenvalues: Vec::new(),
                throughput: 1.0,
                peak_throughput: 1.0,
                mask_samples: 0,
                eigen_residual: 0.0,
                design_seconds,
            },
        },
        pupil: PupilSummary {
            kind: c.pupil.kind.clone(),
            diameter_m: d_m,
            area_m2: area_d2 * d_m * d_m,
            analytic_area_m2: analytic.map(|a| a * d_m * d_m),
            area_relative_error: analytic.map(|a| (area_d2 - a) / a),
            obscuration_ratio: aperture.as_ref().map_or(0.0, |a| a.obscuration_ratio()),
            pixels: c.pupil_pixels,
        },
        contrast_normalisation: "peak of the image without the focal-plane mask (apodizer and \
                                 Lyot stop in place, no aberrations)",
        robust_std: "biweight (IDL ROBUST_SIGMA)",
        contrast_curve: to_points(&curve),
        contrast_curve_aberrated: to_points(&curve_aberrated),
        mean_contrast_5_15: annulus_mean(&image, &ig, 1.0, 5.0, 15.0),
        mean_contrast_19_51: annulus_mean(&image, &ig, 1.0, 19.0, 51.0),
        mean_contrast_5_15_aberrated: annulus_mean(&image_aberrated, &ig, 1.0, 5.0, 15.0),
        mean_contrast_19_51_aberrated: annulus_mean(&image_aberrated, &ig, 1.0, 19.0, 51.0),
        aberrations: AberrationSummary {
            phase_rms_nm: ab.phase_rms_nm,
            amplitude_rms: ab.amplitude_rms,
            zernikes_removed: ab.zernikes_removed,
            exponent: ab.exponent,
            rms_band: ab.rms_band.clone(),
            rms_band_cutoff_cpa: match phase_screen.band() {
                RmsBand::Below { cutoff_cpa } => Some(cutoff_cpa),
                _ => None,
            },
            phase_rms_after_zernike_removal_nm: to_nm(weighted_rms(&phase, &pupil_map)),
            phase_rms_total_before_removal_nm: to_nm(weighted_rms(&raw_phase, &pupil_map)),
            seed: ab.seed,
        },
        aplc_image_seconds,
    };
    Ok(Results {
        summary,
        pupil: pupil_map,
        apodizer: apod_map,
        lyot_stop: stop_map,
        image,
        image_aberrated,
        phase,
        curve,
        curve_aberrated,
    })
}

/// The central `2 half + 1` lambda/D of an image (axis at N / 2).
/// Runs the subcommand.
pub fn run(args: &RunArgs) -> Result<()> {
    let config: CoronagraphConfig = crate::config::load(&args.config)?;
    let pb = crate::progress::bar(2, "coronagraph", args.quiet);
    let r = compute(&config)?;
    pb.inc(1);
    super::create_out_dir(&args.out)?;
    let out = &args.out;
    let s = &r.summary;
    let cards = vec![
        HeaderCard::float("WAVELEN", s.wavelength_m, "wavelength (m)"),
        HeaderCard::float("BEAMRAT", s.beam_ratio, "pixels per lambda/D"),
        HeaderCard::float(
            "FPMDIAM",
            s.focal_mask_diameter_lambda_d,
            "focal mask (lambda/D)",
        ),
        HeaderCard::text("PUPIL", s.pupil.kind.clone(), "entrance pupil"),
        HeaderCard::text("LYOT", s.lyot_stop.clone(), "Lyot stop"),
    ];
    let pupil_cards = vec![HeaderCard::float(
        "PIXSCALE",
        1.0 / config.pupil_pixels as f64,
        "pixel (pupil diameters)",
    )];
    output::write_fits(&out.join("pupil.fits"), &r.pupil, &pupil_cards)?;
    output::write_fits(&out.join("apodizer.fits"), &r.apodizer, &pupil_cards)?;
    output::write_fits(&out.join("lyot_stop.fits"), &r.lyot_stop, &pupil_cards)?;
    output::write_fits(&out.join("phase_screen.fits"), &r.phase, &pupil_cards)?;
    output::write_fits(&out.join("image.fits"), &r.image, &cards)?;
    output::write_fits(
        &out.join("image_aberrated.fits"),
        &r.image_aberrated,
        &cards,
    )?;
    let half_d = |m: &Array2<f64>| 0.5 * (m.nrows() as f64 - 1.0) / config.pupil_pixels as f64;
    for (name, map, title) in [
        ("apodizer.png", &r.apodizer, "APLC apodizer (amplitude)"),
        ("lyot_stop.png", &r.lyot_stop, "Lyot stop"),
    ] {
        let lo = map.iter().cloned().fold(0.0, f64::min);
        output::write_image_png(
            &out.join(name),
            map,
            &ImagePlot {
                title,
                bar_label: "transmission",
                axis_label: "D",
                extent: (-half_d(map), half_d(map)),
                scale: Scale::Linear { lo, hi: 1.0 },
            },
        )?;
    }
    let view = config.contrast.max_radius_lambda_d;
    for (name, img, title) in [
        ("image.png", &r.image, "APLC, no aberrations"),
        (
            "image_aberrated.png",
            &r.image_aberrated,
            "APLC with section 3 aberrations",
        ),
    ] {
        let (v, half) = output::crop_focal(img, s.beam_ratio, view);
        output::write_image_png(
            &out.join(name),
            &v,
            &ImagePlot {
                title,
                bar_label: "contrast",
                axis_label: "lambda/D",
                extent: (-half, half),
                scale: Scale::Log {
                    lo: 1e-11,
                    hi: 1e-2,
                },
            },
        )?;
    }
    let rows: Vec<Vec<f64>> = r
        .curve
        .iter()
        .zip(r.curve_aberrated.iter())
        .map(|(a, b)| vec![a.r_lambda_d, a.mean, a.robust_std, b.mean, b.robust_std])
        .collect();
    output::write_csv(
        &out.join("contrast_curve.csv"),
        &[
            "r_lambda_d",
            "mean",
            "robust_std",
            "mean_aberrated",
            "robust_std_aberrated",
        ],
        &rows,
    )?;
    let pts = |bins: &[RadialBin], f: fn(&RadialBin) -> f64| {
        bins.iter()
            .map(|b| (b.r_lambda_d, f(b)))
            .filter(|(_, v)| v.is_finite() && *v > 0.0)
            .collect::<Vec<_>>()
    };
    output::write_line_png(
        &out.join("contrast_curve.png"),
        &[
            Curve {
                label: "mean, no aberrations",
                points: pts(&r.curve, |b| b.mean),
            },
            Curve {
                label: "robust std, no aberrations",
                points: pts(&r.curve, |b| b.robust_std),
            },
            Curve {
                label: "mean, aberrated",
                points: pts(&r.curve_aberrated, |b| b.mean),
            },
            Curve {
                label: "robust std, aberrated",
                points: pts(&r.curve_aberrated, |b| b.robust_std),
            },
        ],
        &LinePlot {
            title: "APLC azimuthal contrast",
            x_label: "separation (lambda/D)",
            y_label: "contrast",
            log_y: true,
        },
    )?;
    output::write_json(&out.join("summary.json"), s)?;
    pb.finish_and_clear();
    if !args.quiet {
        println!(
            "APLC: eigenvalue {:.6}, throughput {:.4} (peak {:.4}); mean contrast 5-15 {:.3e}, \
             19-51 {:.3e} (aberrated {:.3e}, {:.3e}); outputs in {}",
            s.apodizer.eigenvalue,
            s.apodizer.throughput,
            s.apodizer.peak_throughput,
            s.mean_contrast_5_15,
            s.mean_contrast_19_51,
            s.mean_contrast_5_15_aberrated,
            s.mean_contrast_19_51_aberrated,
            out.display()
        );
    }
    Ok(())
}
