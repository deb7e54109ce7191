//! The coronagraph rows of section 3: the GPI APLC image (253-px pupil, 5.6 lambda/D mask,
//! 1012^2 image) and the apodizer design by the eigen-solver.

use super::Plan;
use crate::report::Row;
use crate::timing::time;
use anyhow::Result;
use ndarray::Array2;

/// `aplc_gpi_253_in_1012` and `apodizer_design_gpi`.
pub fn rows(plan: &Plan, rows: &mut Vec<Row>) -> Result<()> {
    if !(plan.wanted)("aplc") {
        return Ok(());
    }
    let reps = plan.repeats;
    // The paper's section 3 coronagraph: 253-px GPI pupil, 5.6 lambda/D mask, 1012^2 image.
    let config = snwfc::coronagraph::CoronagraphConfig::gpi_paper();
    let setup = config.build()?;
    let mask = optics_core::AmplitudeMask::new(setup.grid, setup.pupil.clone())?;
    let fpm = config.coronagraph.focal_mask.build()?;
    let design = time(reps.min(3), || {
        config.coronagraph.apodizer.build(&mask, &fpm)?;
        Ok(())
    })?;
    let aplc = setup.aplc;
    let entrance = aplc.entrance(config.wavelength_m.get())?;
    let mut scratch = aplc.make_scratch(config.wavelength_m.get())?;
    let mut img = Array2::zeros((1012, 1012));
    let image = time(reps, || {
        Ok(aplc.image_with_scratch(&entrance, &mut img, &mut scratch)?)
    })?;
    rows.push(Row::ours(
        "aplc_gpi_253_in_1012 (apodizer, MFT mask, Lyot, image)",
        image,
        reps,
        "one 1012^2 FFT for the image; the 5.6 lambda/D mask by MFT",
    ));
    rows.push(Row::ours(
        "apodizer_design_gpi (eigen-solver, 949 unknowns)",
        design,
        reps.min(3),
        "dense symmetric eigenproblem (faer) on the focal-mask samples",
    ));
    Ok(())
}
