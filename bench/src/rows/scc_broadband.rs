//! The broadband SCC calibration row (the budget: "a broadband 5-wavelength SCC
//! calibration at the paper's size under 60 s on 2 cores"): `configs/scc-broadband.toml`
//! (253-px GPI pupil, 1012^2 image, 32 x 32 DM, 10% band of 5 wavelengths), the interaction
//! matrix with every wavelength ([`scc::BroadbandResponse`]) and its least squares; the
//! per-wavelength models, Lyot kernels and fixed-angle transforms are made once, before the
//! timing, and the modes run in parallel.

use super::Plan;
use crate::report::Row;
use crate::timing::time;
use anyhow::Result;
use snwfc::super_nyquist::broadband::{broadband_extractor, broadband_setup, calibrate_broadband};
use snwfc::NoProgress;
use std::path::PathBuf;

/// `scc_broadband_calibration_5`: one row, the median of `min(repeats, 2)` calibrations.
pub fn rows(plan: &Plan, rows: &mut Vec<Row>) -> Result<()> {
    let name = "scc_broadband_calibration_5";
    let path = PathBuf::from("configs/scc-broadband.toml");
    if !(plan.wanted)(name) || !path.is_file() {
        return Ok(());
    }
    let c = super::scc::load_config(&path)?;
    let band = snwfc::null::optional_bandpass(&c.bandpass, c.wavelength_m.get())?
        .ok_or_else(|| anyhow::anyhow!("{} has no [bandpass]", path.display()))?;
    let b = broadband_setup(&c, &band)?;
    let ex = broadband_extractor(&b)?;
    let reps = plan.repeats.clamp(1, 2);
    let t = time(reps, || {
        calibrate_broadband(&c.calibration_settings(), &b, &ex, &NoProgress)?;
        Ok(())
    })?;
    rows.push(Row::ours(
        &format!(
            "{name} (paper size, {} modes, {} wavelengths)",
            b.setup.modes.len(),
            band.len()
        ),
        t,
        reps,
        "budget 60 s on 2 cores; models, kernels and transforms made once, modes in parallel",
    ));
    Ok(())
}
