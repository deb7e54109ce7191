//! The vortex coronagraph beside the APLC behind the GPI pupil (beyond the
//! paper's section 3: its conclusion's "using different coronagraphs"): the mean contrast in
//! the 5-15 and 19-51 lambda/D annuli, without and with the section's aberrations (seed 1), of
//! the APLC of [`CoronagraphConfig::gpi_paper`] and of the vortex of
//! [`CoronagraphConfig::gpi_vortex`] at charges 2, 4 and 6 (`configs/gpi-vortex.toml` with
//! `--set vortex.charge=4` / `6`): the same pupil, Lyot stop (080m12_04), grids and aberrations.

use super::markdown::{sci, Table};
use super::step;
use crate::coronagraph::{
    vortex_contrast_images, ContrastImages, CoronagraphConfig, CoronagraphKind, VortexConfig,
};
use crate::{Progress, Result};
use ::coronagraph::annulus_mean;
use optics_core::Grid;
use serde::{Deserialize, Serialize};

/// The vortex charges of the table.
pub const CHARGES: [u32; 3] = [2, 4, 6];

/// One coronagraph's mean contrasts.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CoronagraphRow {
    /// The vortex's charge; `None` for the APLC.
    pub vortex_charge: Option<u32>,
    /// Mean contrast 5-15 lambda/D, no aberrations.
    pub mean_5_15: f64,
    /// Mean contrast 19-51 lambda/D (the super-Nyquist dark hole), no aberrations.
    pub mean_19_51: f64,
    /// Mean contrast 5-15 lambda/D with the aberrations.
    pub mean_5_15_aberrated: f64,
    /// Mean contrast 19-51 lambda/D with the aberrations.
    pub mean_19_51_aberrated: f64,
}

/// The comparison: the APLC first, then the vortex at each of [`CHARGES`].
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CoronagraphComparison {
    /// The vortex configuration at charge 2 (the others change only `vortex.charge`; the APLC
    /// is the same with `kind = "aplc"`).
    pub config: CoronagraphConfig,
    /// One row per coronagraph.
    pub rows: Vec<CoronagraphRow>,
}

/// The number of runs of [`run`].
pub fn step_count() -> usize {
    1 + CHARGES.len()
}

/// The vortex configuration at `charge`.
pub fn vortex_config(charge: u32) -> CoronagraphConfig {
    let mut c = CoronagraphConfig::gpi_vortex();
    c.vortex = Some(VortexConfig {
        charge,
        compare_aplc: false,
    });
    c
}

/// The row of one coronagraph's contrast images on `grid`.
fn row(vortex_charge: Option<u32>, im: &ContrastImages, grid: &Grid) -> CoronagraphRow {
    let mean = |img, r0, r1| annulus_mean(img, grid, 1.0, r0, r1);
    CoronagraphRow {
        vortex_charge,
        mean_5_15: mean(&im.image, 5.0, 15.0),
        mean_19_51: mean(&im.image, 19.0, 51.0),
        mean_5_15_aberrated: mean(&im.image_aberrated, 5.0, 15.0),
        mean_19_51_aberrated: mean(&im.image_aberrated, 19.0, 51.0),
    }
}

/// Images the APLC and the vortex at each charge, one step each.
pub fn run(progress: &dyn Progress) -> Result<CoronagraphComparison> {
    let config = vortex_config(CHARGES[0]);
    let mut rows = Vec::with_capacity(step_count());
    let mut aplc = config.clone();
    aplc.kind = CoronagraphKind::Aplc;
    aplc.vortex = None;
    rows.push(step(progress, "coronagraph comparison: GPI APLC", || {
        let setup = aplc.build()?;
        let images = aplc.images(&setup, &aplc.aberrations(&setup)?)?;
        Ok(row(None, &images, setup.aplc.image_grid()))
    })?);
    for charge in CHARGES {
        let what = format!("coronagraph comparison: vortex, charge {charge}");
        rows.push(step(progress, &what, || {
            let c = vortex_config(charge);
            let setup = c.build_vortex()?;
            let ab = c.aberrations_on(&setup.grid, &setup.pupil)?;
            let v = &setup.vortex;
            let images = vortex_contrast_images(v, c.wavelength_m.get(), &ab.phase, &ab.amplitude)?;
            Ok(row(Some(charge), &images, v.image_grid()))
        })?);
    }
    Ok(CoronagraphComparison { config, rows })
}

/// The README table `coronagraph`: one row per coronagraph.
pub fn table(t: &CoronagraphComparison) -> Table {
    let c = &t.config;
    let header = format!(
        "GPI pupil, 080m12_04 stop, {} px, {}^2 | 5-15 lambda/D | 19-51 lambda/D | 5-15 / 19-51, \
         aberrated (seed {})",
        c.pupil_pixels, c.image_size, c.aberrations.seed
    );
    let mut tab = Table::new("coronagraph", &header, 1);
    for r in &t.rows {
        tab.push(vec![
            match r.vortex_charge {
                Some(l) => format!("vortex, charge {l}"),
                None => "APLC (the table above)".into(),
            },
            sci(r.mean_5_15, 2),
            sci(r.mean_19_51, 2),
            format!(
                "{} / {}",
                sci(r.mean_5_15_aberrated, 2),
                sci(r.mean_19_51_aberrated, 2)
            ),
        ]);
    }
    tab
}
