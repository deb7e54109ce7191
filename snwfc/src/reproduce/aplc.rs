//! The GPI pupil and APLC of section 3 ([`CoronagraphConfig::gpi_paper`], what
//! `configs/gpi-aplc.toml` describes): pupil area and obscuration, the apodizer's eigenvalues
//! and throughputs, and the mean contrast in the 5-15 and 19-51 lambda/D annuli without and with
//! the section's aberrations for seeds 1-4.

use super::markdown::{fixed, sci, Table};
use super::step;
use crate::coronagraph::CoronagraphConfig;
use crate::{Progress, Result};
use coronagraph::annulus_mean;
use optics_core::ParamError;
use serde::{Deserialize, Serialize};

/// The aberration seeds of the table.
pub const SEEDS: [u64; 4] = [1, 2, 3, 4];

/// Contrasts with the aberrations of one seed.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct AberratedContrast {
    /// Seed of the phase screen (the amplitude screen uses `seed + 1`).
    pub seed: u64,
    /// Mean contrast 5-15 lambda/D.
    pub mean_5_15: f64,
    /// Mean contrast 19-51 lambda/D (the super-Nyquist dark hole).
    pub mean_19_51: f64,
}

/// The APLC numbers.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct AplcTable {
    /// The configuration (seed 1; the other seeds change only `aberrations.seed`).
    pub config: CoronagraphConfig,
    /// Open area of the grey pupil, m^2.
    pub area_m2: f64,
    /// The analytic area (annulus minus spiders), m^2.
    pub analytic_area_m2: f64,
    /// Central obscuration over outer diameter.
    pub obscuration_ratio: f64,
    /// Unknowns of the eigenproblem (focal-mask samples).
    pub mask_samples: usize,
    /// The largest eigenvalues, descending.
    pub top_eigenvalues: Vec<f64>,
    /// The chosen apodizer's eigenvalue.
    pub eigenvalue: f64,
    /// Its energy throughput.
    pub throughput: f64,
    /// Its peak throughput.
    pub peak_throughput: f64,
    /// The largest-eigenvalue mode's peak throughput.
    pub top_mode_peak_throughput: f64,
    /// Candidates examined by the criterion.
    pub candidates: usize,
    /// Mean contrast 5-15 lambda/D, no aberrations.
    pub mean_5_15: f64,
    /// Mean contrast 19-51 lambda/D, no aberrations.
    pub mean_19_51: f64,
    /// With the aberrations, per seed.
    pub aberrated: Vec<AberratedContrast>,
}

/// Designs the APLC and images it for every seed (one step of the reproduction).
pub fn run(progress: &dyn Progress) -> Result<AplcTable> {
    step(progress, "GPI APLC: design and images", design_and_image)
}

/// The design and the images of [`run`].
fn design_and_image() -> Result<AplcTable> {
    let config = CoronagraphConfig::gpi_paper();
    let setup = config.build()?;
    let design = setup.design.as_ref().ok_or_else(|| {
        ParamError::new(
            "coronagraph.apodizer.design",
            "none",
            "eigen for the paper's APLC",
        )
    })?;
    let aperture = setup.aperture.as_ref().ok_or_else(|| {
        ParamError::new("coronagraph.pupil", "circular", "gpi for the paper's APLC")
    })?;
    let d2 = pupil::gpi::PRIMARY_DIAMETER_M.powi(2);
    let grid = *setup.aplc.image_grid();
    let mut aberrated = Vec::new();
    let mut clean = (0.0, 0.0);
    for seed in SEEDS {
        let mut c = config.clone();
        c.aberrations.seed = seed;
        let images = c.images(&setup, &c.aberrations(&setup)?)?;
        clean = (
            annulus_mean(&images.image, &grid, 1.0, 5.0, 15.0),
            annulus_mean(&images.image, &grid, 1.0, 19.0, 51.0),
        );
        aberrated.push(AberratedContrast {
            seed,
            mean_5_15: annulus_mean(&images.image_aberrated, &grid, 1.0, 5.0, 15.0),
            mean_19_51: annulus_mean(&images.image_aberrated, &grid, 1.0, 19.0, 51.0),
        });
    }
    Ok(AplcTable {
        area_m2: pupil::open_area(&setup.grid, &setup.pupil) * d2,
        analytic_area_m2: aperture.analytic_area() * d2,
        obscuration_ratio: aperture.obscuration_ratio(),
        mask_samples: design.mask_samples,
        top_eigenvalues: design.top_eigenvalues.clone(),
        eigenvalue: design.eigenvalue,
        throughput: design.throughput,
        peak_throughput: design.peak_throughput,
        top_mode_peak_throughput: design.candidates.first().map_or(f64::NAN, |c| c.1),
        candidates: design.candidates.len(),
        mean_5_15: clean.0,
        mean_19_51: clean.1,
        aberrated,
        config,
    })
}

/// The APLC table: one row per quantity.
pub fn table(t: &AplcTable) -> Table {
    let mut tab = Table::new("aplc", "quantity | value", 1);
    let c = &t.config;
    let mut row = |q: String, v: String| tab.push(vec![q, v]);
    row(
        format!(
            "pupil open area ({} px, {}x supersampling)",
            c.pupil_pixels, c.supersampling
        ),
        format!(
            "{} m^2 vs analytic {} m^2 ({})",
            fixed(t.area_m2, 5),
            fixed(t.analytic_area_m2, 5),
            sci(t.area_m2 / t.analytic_area_m2 - 1.0, 1)
        ),
    );
    row("obscuration ratio".into(), fixed(t.obscuration_ratio, 5));
    row(
        format!(
            "top eigenvalues ({} lambda/D, {} samples per lambda/D, {} unknowns)",
            c.coronagraph.focal_mask.diameter_lambda_d,
            c.coronagraph.focal_mask.samples_per_lambda_d,
            t.mask_samples
        ),
        t.top_eigenvalues
            .iter()
            .map(|e| fixed(*e, 6))
            .collect::<Vec<_>>()
            .join(", "),
    );
    row(
        format!(
            "chosen apodizer (`{}` over the top {})",
            c.coronagraph.apodizer.criterion.name(),
            t.candidates
        ),
        format!(
            "eigenvalue {}, energy throughput {}, peak throughput {}",
            fixed(t.eigenvalue, 6),
            fixed(t.throughput, 3),
            fixed(t.peak_throughput, 3)
        ),
    );
    row(
        "largest-eigenvalue mode's peak throughput".into(),
        sci(t.top_mode_peak_throughput, 1),
    );
    row(
        "mean contrast 5-15 lambda/D, no aberrations".into(),
        sci(t.mean_5_15, 2),
    );
    row(
        "mean contrast 19-51 lambda/D (the super-Nyquist dark hole), no aberrations".into(),
        sci(t.mean_19_51, 2),
    );
    for a in &t.aberrated {
        row(
            format!(
                "mean contrast 5-15 / 19-51 lambda/D, section 3 aberrations, seed {}",
                a.seed
            ),
            format!("{} / {}", sci(a.mean_5_15, 2), sci(a.mean_19_51, 2)),
        );
    }
    tab
}
