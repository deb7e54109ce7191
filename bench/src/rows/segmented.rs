//! The segmented-pupil row (issue "beyond the paper": the ELT exoplanet case): the ELT pupil
//! (798 hexagons, central hole, six spiders) binned on 1024 x 1024 pixels with supersampling 8
//! (`pupil::elt`), beside HCIPy's `evaluate_supersampled(make_elt_aperture(), grid, 8)` on the
//! same grid (`bench/compare/elt.py`, measured in the same run).

use super::Plan;
use crate::report::Row;
use crate::timing::time;
use anyhow::Result;
use optics_core::Grid;

/// The row's pupil side and supersampling.
pub const ELT_PIXELS: usize = 1024;
/// Sub-pixels per pixel side.
pub const ELT_SUPERSAMPLING: usize = 8;

/// `elt_pupil_1024_ss8`.
pub fn rows(plan: &Plan, rows: &mut Vec<Row>) -> Result<()> {
    if !(plan.wanted)("elt_pupil") {
        return Ok(());
    }
    let reps = plan.repeats.min(5);
    let grid = Grid::pupil_across(ELT_PIXELS)?;
    let aperture = pupil::elt::aperture();
    let t = time(reps, || {
        pupil::SegmentedPupil::sample(&grid, &aperture, ELT_SUPERSAMPLING)?;
        Ok(())
    })?;
    rows.push(Row::ours(
        "elt_pupil_1024_ss8 (798 segments, grey pupil and segment map)",
        t,
        reps,
        "64 sub-pixel centres per pixel; HCIPy: evaluate_supersampled(make_elt_aperture(), grid, 8)",
    ));
    Ok(())
}
