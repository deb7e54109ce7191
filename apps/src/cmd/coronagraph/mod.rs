//! `snwfc coronagraph`: the GPI pupil and APLC of the paper's section 3, with and without the
//! section's aberrations (power-law phase and amplitude screens, first Zernikes removed).
//!
//! Writes into the output folder: `pupil.fits`, `apodizer.fits` / `.png`, `lyot_stop.fits` /
//! `.png`, `image.fits` / `.png` (contrast, no aberrations), `image_aberrated.fits` / `.png`,
//! `phase_screen.fits` (radians, after the Zernike removal), `contrast_curve.csv` / `.png`
//! (mean and robust std per lambda/D annulus, log y-axis) and `summary.json`; every FITS has
//! its `.npy` twin (pupil maps with a WCS in metres on the GPI primary, images in arcsec and
//! lambda/D), and `image_field.npy` / `image_aberrated_field.npy` are the complex (complex128)
//! coronagraphic focal fields of the two images, normalised so that `|E|^2` is the image
//! (no FITS twin: FITS has no complex image type). With a `[bandpass]` (as `psf`'s) the two
//! images, their curves and means are broadband (the occulting disk fixed in angle, the phase
//! screen an OPD), `image_cube.fits` / `image_aberrated_cube.fits` hold each wavelength's
//! image (`CTYPE3 = 'WAVE'`), `summary.json`'s `bandpass` each wavelength's means, and the
//! complex fields stay those of `wavelength_m` (monochromatic). Contrast is the
//! intensity over the peak of the matching non-coronagraphic image (focal mask removed,
//! apodizer and Lyot stop in place, no aberrations).
//!
//! The config, its validation and the optics are the `snwfc` library's
//! ([`snwfc::coronagraph::CoronagraphConfig`]); this module writes the outputs. The whole config is
//! validated and every optical element is built and designed before the output folder is
//! created, so a bad config leaves no file behind; `report` turns the results into the files.

mod report;

use crate::experiment::{Experiment, Report, RunContext};
use anyhow::Result;
use coronagraph::{annulus_mean, radial_profile, RadialBin};
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::{weighted_rms, Grid, RmsBand};
use serde::Serialize;
use snwfc::coronagraph::{
    Aberrations, BroadbandContrast, ContrastImages, CoronagraphConfig, CoronagraphKind,
    FloatPrecision, LyotStopKind, PupilKind, RmsBandChoice, WavelengthContrast,
};
use snwfc::Progress;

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
    /// The apodizer's minimum over the open pupil (an amplitude mask: not below -1e-6).
    minimum: f64,
    /// The candidates skipped for a negative (pi-phase) lobe.
    rejected_candidates: Vec<RejectedCandidate>,
}

/// An eigenfunction the design skipped, and why.
#[derive(Debug, Serialize)]
struct RejectedCandidate {
    eigenvalue: f64,
    peak_throughput: f64,
    minimum: f64,
    reason: &'static str,
}

/// `aplc_comparison` in summary.json (`[vortex] compare_aplc = true`): the APLC of the same
/// `[coronagraph]` table behind the same pupil.
#[derive(Debug, Serialize)]
struct ComparisonSummary {
    apodizer_eigenvalue: f64,
    #[serde(flatten)]
    contrast: ContrastSummary,
}

/// The contrast keys of summary.json for one coronagraph's pair of images (no aberrations,
/// aberrated), flattened into the run's summary and into `aplc_comparison`: the radial
/// curves and the annulus means at 5-15 and 19-51 `lambda/D`.
#[derive(Debug, Serialize)]
struct ContrastSummary {
    contrast_curve: Vec<CurvePoint>,
    contrast_curve_aberrated: Vec<CurvePoint>,
    mean_contrast_5_15: f64,
    mean_contrast_19_51: f64,
    mean_contrast_5_15_aberrated: f64,
    mean_contrast_19_51_aberrated: f64,
}

impl ContrastSummary {
    /// The curves and the annulus means of `image` and `aberrated` on the image grid `ig`.
    fn new(
        image: &Array2<f64>,
        aberrated: &Array2<f64>,
        ig: &Grid,
        curve: &[RadialBin],
        curve_aberrated: &[RadialBin],
    ) -> Self {
        Self {
            contrast_curve: to_points(curve),
            contrast_curve_aberrated: to_points(curve_aberrated),
            mean_contrast_5_15: annulus_mean(image, ig, 1.0, 5.0, 15.0),
            mean_contrast_19_51: annulus_mean(image, ig, 1.0, 19.0, 51.0),
            mean_contrast_5_15_aberrated: annulus_mean(aberrated, ig, 1.0, 5.0, 15.0),
            mean_contrast_19_51_aberrated: annulus_mean(aberrated, ig, 1.0, 19.0, 51.0),
        }
    }

    /// `5-15 m, 19-51 m (aberrated m, m)`: the means of the one-line summary.
    fn means_line(&self) -> String {
        format!(
            "5-15 {:.3e}, 19-51 {:.3e} (aberrated {:.3e}, {:.3e})",
            self.mean_contrast_5_15,
            self.mean_contrast_19_51,
            self.mean_contrast_5_15_aberrated,
            self.mean_contrast_19_51_aberrated
        )
    }
}

/// `pupil` in summary.json.
#[derive(Debug, Serialize)]
struct PupilSummary {
    kind: PupilKind,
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
    rms_band: RmsBandChoice,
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
    /// `vortex` (absent for the APLC, so its summary keeps its keys).
    #[serde(skip_serializing_if = "CoronagraphKind::is_aplc")]
    coronagraph: CoronagraphKind,
    #[serde(skip_serializing_if = "Option::is_none")]
    vortex_charge: Option<u32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    aplc_comparison: Option<ComparisonSummary>,
    wavelength_m: f64,
    pupil_pixels: usize,
    image_size: usize,
    beam_ratio: f64,
    focal_mask_diameter_lambda_d: f64,
    focal_mask_samples_per_lambda_d: f64,
    lyot_stop: LyotStopKind,
    apodizer: ApodizerSummary,
    pupil: PupilSummary,
    contrast_normalisation: &'static str,
    robust_std: &'static str,
    #[serde(flatten)]
    contrast: ContrastSummary,
    aberrations: AberrationSummary,
    aplc_image_seconds: f64,
    /// Precision of the image FFT (`f64` or `f32`).
    precision: FloatPrecision,
    /// Peak memory estimated from the config before the run (bytes).
    peak_memory_estimate_bytes: u64,
    /// The `[bandpass]` run: the band and each wavelength's contrasts (the means above are
    /// then broadband).
    #[serde(skip_serializing_if = "Option::is_none")]
    bandpass: Option<BandSummary>,
}

/// `bandpass` in summary.json.
#[derive(Debug, Serialize)]
struct BandSummary {
    centre_m: f64,
    fractional_width: f64,
    reference_peak: f64,
    per_wavelength: Vec<WavelengthContrast>,
}

/// Everything computed before any file is written.
struct Results {
    summary: Summary,
    pupil: Array2<f64>,
    apodizer: Array2<f64>,
    lyot_stop: Array2<f64>,
    image: Array2<f64>,
    image_aberrated: Array2<f64>,
    /// The complex focal fields of the two images (`|field|^2 = image`).
    field: Array2<Complex64>,
    field_aberrated: Array2<Complex64>,
    phase: Array2<f64>,
    curve: Vec<RadialBin>,
    curve_aberrated: Vec<RadialBin>,
    /// The APLC's two curves beside the vortex's (`compare_aplc`).
    aplc_curves: Option<(Vec<RadialBin>, Vec<RadialBin>)>,
    /// The grid of the two images (the star at its origin).
    image_grid: Grid,
    /// The per-wavelength images and the band (`[bandpass]`).
    cubes: Option<Cubes>,
}

/// The per-wavelength images without and with the aberrations, and their band.
type Cubes = (Vec<Array2<f64>>, Vec<Array2<f64>>, optics_core::Bandpass);

/// The built coronagraph of either kind, as `compute` needs it.
struct Built {
    grid: Grid,
    pupil: Array2<f64>,
    aperture: Option<pupil::ObstructedAperture>,
    design: Option<coronagraph::ApodizerDesign>,
    design_seconds: f64,
    apodizer: Array2<f64>,
    lyot_stop: Array2<f64>,
    image_grid: Grid,
    images: ContrastImages,
    aberrations: Aberrations,
    /// The `[bandpass]` run (its images replace `images`' two images).
    broadband: Option<BroadbandContrast>,
}

/// The coronagraph of `c` through the instrument's band path
/// ([`CoronagraphConfig::run_instrument`], any registry kind).
fn build(c: &CoronagraphConfig) -> Result<Built> {
    let run = c.run_instrument()?;
    let parts = run.parts;
    Ok(Built {
        apodizer: parts.apodizer.transmission().clone(),
        lyot_stop: run.lyot_stop,
        image_grid: run.image_grid,
        grid: parts.grid,
        pupil: parts.pupil,
        aperture: parts.aperture,
        design: parts.design,
        design_seconds: parts.design_seconds,
        images: run.images,
        aberrations: run.aberrations,
        broadband: run.broadband,
    })
}

/// The APLC's summary and its two curves (no aberrations, aberrated).
type Comparison = (ComparisonSummary, Vec<RadialBin>, Vec<RadialBin>);

/// The APLC of the same table beside a vortex run (`[vortex] compare_aplc = true`).
fn aplc_comparison(c: &CoronagraphConfig) -> Result<Option<Comparison>> {
    if c.kind != CoronagraphKind::Vortex || !c.vortex.as_ref().is_some_and(|v| v.compare_aplc) {
        return Ok(None);
    }
    let mut aplc = c.clone();
    aplc.kind = CoronagraphKind::Aplc;
    aplc.vortex = None;
    let b = build(&aplc)?;
    let (ig, k) = (b.image_grid, &c.contrast);
    let prof = |img: &Array2<f64>| {
        radial_profile(img, &ig, 1.0, k.bin_width_lambda_d, k.max_radius_lambda_d)
    };
    let (curve, curve_ab) = (prof(&b.images.image), prof(&b.images.image_aberrated));
    let (im, ia) = (&b.images.image, &b.images.image_aberrated);
    let summary = ComparisonSummary {
        apodizer_eigenvalue: b.design.as_ref().map_or(0.0, |d| d.eigenvalue),
        contrast: ContrastSummary::new(im, ia, &ig, &curve, &curve_ab),
    };
    Ok(Some((summary, curve, curve_ab)))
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
    let setup = build(c)?;
    let comparison = aplc_comparison(c)?;
    let (ab, mut images) = (setup.aberrations, setup.images);
    let (band_summary, cubes) = match setup.broadband {
        Some(b) => {
            images.image = b.image;
            images.image_aberrated = b.image_aberrated;
            let summary = BandSummary {
                centre_m: b.bandpass.centre(),
                fractional_width: b.bandpass.fractional_width(),
                reference_peak: b.peak,
                per_wavelength: b.per_wavelength,
            };
            (Some(summary), Some((b.cube, b.cube_aberrated, b.bandpass)))
        }
        None => (None, None),
    };
    let Aberrations {
        raw_phase,
        phase,
        phase_screen,
        ..
    } = ab;
    let ContrastImages {
        image,
        image_aberrated,
        field,
        field_aberrated,
        image_seconds: aplc_image_seconds,
        ..
    } = images;
    let (apod_map, stop_map) = (setup.apodizer, setup.lyot_stop);
    let (fm, ls) = (&c.coronagraph.focal_mask, &c.coronagraph.lyot_stop);
    let ab = &c.aberrations;
    let wl = c.wavelength_m.get();
    let ig = setup.image_grid;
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
    let to_nm = |rad: f64| optics_core::units::phase_to_nm_opd(rad, wl);
    let d_m = c.coronagraph.pupil.diameter_m();
    let area_d2 = pupil::open_area(&setup.grid, &setup.pupil);
    let analytic = match &setup.aperture {
        Some(ap) => Some(ap.analytic_area()),
        None => c.coronagraph.pupil.analytic_area(),
    };
    let (aplc_comparison, aplc_curves) = match comparison {
        Some((s, a, b)) => (Some(s), Some((a, b))),
        None => (None, None),
    };
    let summary = Summary {
        coronagraph: c.kind,
        vortex_charge: (c.kind == CoronagraphKind::Vortex)
            .then(|| c.vortex.clone().unwrap_or_default().charge),
        aplc_comparison,
        wavelength_m: wl,
        pupil_pixels: c.pupil_pixels,
        image_size: c.image_size,
        beam_ratio: c.image_size as f64 / c.pupil_pixels as f64,
        focal_mask_diameter_lambda_d: fm.diameter_lambda_d,
        focal_mask_samples_per_lambda_d: fm.samples_per_lambda_d,
        lyot_stop: ls.kind,
        apodizer: match &setup.design {
            Some(d) => ApodizerSummary {
                design: "eigen".into(),
                criterion: c.coronagraph.apodizer.criterion.name().into(),
                eigenvalue: d.eigenvalue,
                top_eigenvalues: d.top_eigenvalues.clone(),
                throughput: d.throughput,
                peak_throughput: d.peak_throughput,
                mask_samples: d.mask_samples,
                eigen_residual: d.residual,
                design_seconds: setup.design_seconds,
                minimum: d.minimum,
                rejected_candidates: d
                    .candidates
                    .iter()
                    .zip(&d.candidate_minima)
                    .filter(|(_, &m)| m < -coronagraph::NEGATIVE_LOBE_TOLERANCE)
                    .map(
                        |(&(eigenvalue, peak_throughput), &minimum)| RejectedCandidate {
                            eigenvalue,
                            peak_throughput,
                            minimum,
                            reason: "negative lobe (a pi-phase apodizer, not an amplitude mask)",
                        },
                    )
                    .collect(),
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
                design_seconds: setup.design_seconds,
                minimum: 1.0,
                rejected_candidates: Vec::new(),
            },
        },
        pupil: PupilSummary {
            kind: c.coronagraph.pupil,
            diameter_m: d_m,
            area_m2: area_d2 * d_m * d_m,
            analytic_area_m2: analytic.map(|a| a * d_m * d_m),
            area_relative_error: analytic.map(|a| (area_d2 - a) / a),
            obscuration_ratio: setup
                .aperture
                .as_ref()
                .map_or(0.0, |a| a.obscuration_ratio()),
            pixels: c.pupil_pixels,
        },
        contrast_normalisation: "peak of the image without the focal-plane mask (apodizer and \
                                 Lyot stop in place, no aberrations)",
        robust_std: "biweight (IDL ROBUST_SIGMA)",
        contrast: ContrastSummary::new(&image, &image_aberrated, &ig, &curve, &curve_aberrated),
        aberrations: AberrationSummary {
            phase_rms_nm: ab.phase_rms_nm,
            amplitude_rms: ab.amplitude_rms,
            zernikes_removed: ab.zernikes_removed,
            exponent: ab.exponent,
            rms_band: ab.rms_band,
            rms_band_cutoff_cpa: match phase_screen.band() {
                RmsBand::Below { cutoff_cpa } => Some(cutoff_cpa),
                _ => None,
            },
            phase_rms_after_zernike_removal_nm: to_nm(weighted_rms(&phase, &setup.pupil)),
            phase_rms_total_before_removal_nm: to_nm(weighted_rms(&raw_phase, &setup.pupil)),
            seed: ab.seed,
        },
        aplc_image_seconds,
        precision: c.precision,
        peak_memory_estimate_bytes: c.peak_memory_bytes(),
        bandpass: band_summary,
    };
    Ok(Results {
        summary,
        pupil: setup.pupil,
        apodizer: apod_map,
        lyot_stop: stop_map,
        image,
        image_aberrated,
        field,
        field_aberrated,
        phase,
        curve,
        curve_aberrated,
        aplc_curves,
        image_grid: ig,
        cubes,
    })
}

/// The APLC experiment.
pub struct Coronagraph;

impl Experiment for Coronagraph {
    type Config = CoronagraphConfig;
    const NAME: &'static str = "coronagraph";
    const BOUNDS: &'static [&'static [snwfc::bounds::Bound]] = snwfc::coronagraph::BOUNDS;
    const REDUCE: &'static str = "pupil_pixels, image_size, aberrations.zernikes_removed";

    fn run(config: CoronagraphConfig, _: RunContext, progress: &dyn Progress) -> Result<Report> {
        progress.start("coronagraph", 1);
        let r = compute(&config)?;
        progress.tick();
        report::report(&config, r)
    }
}
