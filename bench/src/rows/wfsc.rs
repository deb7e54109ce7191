//! The model-based control rows at the paper's size (`configs/scc-pwp.toml`): the model's
//! Jacobian of the science field at the dark-hole pixels (one propagation per mode) through
//! the sampled science camera and through its whole `N x N` transform, for the paper's
//! Fourier modes and for a 34 x 34 actuator DM, and one propagation of each kind. The note of
//! each Jacobian row gives the one-propagation time it implies (its time over its modes, times
//! the threads), the number to set beside POPPY's reported 90 s on a 28-core node.

use super::Plan;
use crate::report::Row;
use crate::timing::time;
use anyhow::Result;
use snwfc::super_nyquist::{probing, setup, DmKind, SccConfig};
use std::path::PathBuf;

/// The paper-size configuration with pair-wise probing.
const CONFIG: &str = "configs/scc-pwp.toml";

/// The rows (none when `configs/scc-pwp.toml` is not there: run from the repository root).
pub fn rows(plan: &Plan, rows: &mut Vec<Row>) -> Result<()> {
    let path = PathBuf::from(CONFIG);
    if !(plan.wanted)("wfsc") || !path.is_file() {
        return Ok(());
    }
    let config = super::scc::load_config(&path)?;
    jacobian_rows(plan, &config, "", rows)?;
    let mut actuators = config.clone();
    actuators.n_actuators = 34;
    actuators.dm = DmKind::Actuator;
    jacobian_rows(plan, &actuators, "_actuators_34", rows)
}

/// The Jacobian of `config`'s model, sampled and whole, and one propagation of each.
fn jacobian_rows(plan: &Plan, config: &SccConfig, tag: &str, rows: &mut Vec<Row>) -> Result<()> {
    let s = setup(config)?;
    let ex = s.model.extractor(&s.control)?;
    let sampled = probing::known_model(config, &s, &ex)?;
    let whole = wfsc::LinearModel::new(
        sampled.operator().clone(),
        sampled.entrance_field().clone(),
        sampled.modes().clone(),
        sampled.pixels().to_vec(),
        sampled.scale(),
    )?;
    let modes = sampled.mode_count();
    let pixels = sampled.pixels().len();
    let flat = vec![0.0; modes];
    let reps = plan.repeats.clamp(1, 2);
    let threads = plan.threads as f64;
    for (model, kind, how) in [
        (
            &sampled,
            "",
            "the science camera sampled at the pixels (separable DFT)",
        ),
        (
            &whole,
            "_whole_fft",
            "the science camera's whole 1012^2 transform per mode",
        ),
    ] {
        let t = time(reps, || {
            std::hint::black_box(model.jacobian(&flat)?);
            Ok(())
        })?;
        rows.push(Row::ours(
            &format!("wfsc_jacobian{tag}{kind} (paper size, {modes} modes, {pixels} pixels)"),
            t,
            reps,
            &format!(
                "{how}, modes in parallel: {:.1} ms per propagation ({} threads)",
                t.0 / modes as f64 * threads,
                plan.threads
            ),
        ));
    }
    if tag.is_empty() {
        let camera = sampled.operator();
        let input = sampled.entrance_field().clone();
        let mut output = optics_core::Wavefront::zeros(*camera.output_grid(), input.wavelength())?;
        let mut scratch = camera.make_scratch();
        let t = time(plan.repeats.max(5), || {
            camera.forward_into(&input, &mut output, &mut scratch)?;
            Ok(())
        })?;
        rows.push(Row::ours(
            "wfsc_propagation (one science-camera forward, paper size)",
            t,
            plan.repeats.max(5),
            "the APLC's Lyot windows and the 1012^2 image transform",
        ));
        let mut y = vec![0.0; 2 * pixels];
        let t = time(plan.repeats.max(5), || {
            sampled.field_into(&flat, &mut y)?;
            Ok(())
        })?;
        rows.push(Row::ours(
            "wfsc_field (the model's field at the pixels, sampled)",
            t,
            plan.repeats.max(5),
            "entrance field, Lyot windows, separable DFT at the dark-hole pixels",
        ));
    }
    Ok(())
}
