//! The self-coherent camera rows of section 3 at the paper's size (`configs/scc-gpi.toml`):
//! one calibration mode by the exact linear response, the whole calibration, the run cold and
//! cached, the correction step in f64 and f32, the simulated SCC frame.

use super::Plan;
use crate::report::Row;
use crate::timing::{median_and_min, time};
use anyhow::{Context, Result};
use ndarray::Array2;
use num_complex::Complex64;
use snwfc::super_nyquist::{run as scc_run, setup as scc_setup, NoProgress, SccConfig};
use std::path::{Path, PathBuf};

/// The paper-size SCC configuration the rows and the export use.
pub const SCC_CONFIG: &str = "configs/scc-gpi.toml";

/// Reads and parses the SCC configuration at `path`.
pub fn load_config(path: &Path) -> Result<SccConfig> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read config {}", path.display()))?;
    toml::from_str(&text).with_context(|| format!("config {}", path.display()))
}

/// The rows (none when `configs/scc-gpi.toml` is not there: run from the repository root).
pub fn rows(plan: &Plan, rows: &mut Vec<Row>) -> Result<()> {
    let path = PathBuf::from(SCC_CONFIG);
    if !(plan.wanted)("scc") || !path.is_file() {
        return Ok(());
    }
    let reps = plan.repeats;
    let mut config = load_config(&path)?;
    config.cache.enabled = false;
    rows.push(calibration_mode_row(&config, reps)?);
    let cold_reps = reps.clamp(1, 2);
    let mut calibration = Vec::new();
    let mut modes = 0;
    let cold = time(cold_reps, || {
        let r = scc_run(&config, &NoProgress)?;
        calibration.push(r.summary.calibration_s * 1e3);
        modes = r.summary.modes;
        Ok(())
    })?;
    rows.push(Row::ours(
        &format!("scc_calibration (paper size, {modes} modes)"),
        median_and_min(&mut calibration),
        cold_reps,
        "interaction matrix from the exact linear response, parallel over modes",
    ));
    rows.push(Row::ours(
        "scc_run_cold (whole snwfc scc, no cache)",
        cold,
        cold_reps,
        "dominated by the calibration",
    ));
    let dir = std::env::temp_dir().join(format!("snwfc-bench-scc-{}", std::process::id()));
    config.cache.enabled = true;
    config.cache.dir = Some(dir.clone());
    scc_run(&config, &NoProgress)?; // fills the cache
    let cached = time(reps.min(3), || {
        scc_run(&config, &NoProgress)?;
        Ok(())
    })?;
    // The correction step, repeated: one cached run of several iterations.
    let mut steps = config.clone();
    steps.control.iterations = reps.clamp(5, 20);
    let r = scc_run(&steps, &NoProgress)?;
    let mut correction: Vec<f64> = r.step_times.iter().map(|t| t.correction_s * 1e3).collect();
    let mut frame: Vec<f64> = r.step_times.iter().map(|t| t.frame_s * 1e3).collect();
    steps.control.precision = snwfc::coronagraph::FloatPrecision::F32;
    let r32 = scc_run(&steps, &NoProgress)?;
    let mut single: Vec<f64> = r32
        .step_times
        .iter()
        .map(|t| t.correction_s * 1e3)
        .collect();
    let mb = (r.summary.modes * 2 * r.summary.dark_hole.pixels * 8) as f64 / 1e6;
    rows.push(Row::ours(
        "scc_correction_step (I- at the dark hole, least squares, DM command)",
        median_and_min(&mut correction),
        correction.len(),
        &format!(
            "I- from the frame (506 paired-row FFTs of 1012, the side lobe's ~258 columns, \
             inverse on its rows and the dark hole's columns), the {mb:.0} MB solution read \
             once, the DM phase; excludes the simulated frame (scc_frame) and the science image"
        ),
    ));
    let _ = std::fs::remove_dir_all(&dir);
    rows.push(Row::ours(
        "scc_correction_step_f32 (the same, control.precision = \"f32\")",
        median_and_min(&mut single),
        single.len(),
        &format!(
            "the same step reading the solution in f32 ({:.0} MB)",
            mb / 2.0
        ),
    ));
    rows.push(Row::ours(
        "scc_frame (simulated SCC image, hole open)",
        median_and_min(&mut frame),
        frame.len(),
        "the detector frame the step reads: about 1,300 FFTs of 1012 and |A|^2",
    ));
    rows.push(Row::ours(
        "scc_run_cached (whole snwfc scc, calibration cached)",
        cached,
        reps.min(3),
        &format!("reading and checking the {mb:.0} MB cache, aberrations, images"),
    ));
    Ok(())
}

/// One calibration mode on one thread: the Lyot windows of the mode's perturbation
/// (propagation) and its I- at the dark-hole pixels by the exact linear response.
fn calibration_mode_row(config: &SccConfig, reps: usize) -> Result<Row> {
    let s = scc_setup(config)?;
    let ex = s.model.extractor(&s.control)?;
    let e0: Array2<Complex64> = ndarray::Zip::from(&s.pupil)
        .and(&s.plate)
        .map_collect(|p, f| Complex64::from_polar(*p, *f));
    let phi = s.modes.modes()[s.modes.len() / 2].phase_map(s.model.grid());
    let de = ndarray::Zip::from(&e0)
        .and(&phi)
        .map_collect(|e, p| e * Complex64::new(0.0, 0.08 * p));
    let lr = scc::LinearResponse::new(&s.model, &ex, e0)?;
    let mut scratch = lr.make_scratch();
    let mode_reps = reps.max(20);
    // On a one-thread pool: the row times one mode, not the pool.
    let one_thread = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    let t = one_thread.install(|| {
        time(mode_reps, || {
            std::hint::black_box(lr.response(&de, &mut scratch)?);
            Ok(())
        })
    })?;
    Ok(Row::ours(
        "scc_calibration_mode (one mode: propagation plus I-, 1 thread)",
        t,
        mode_reps,
        "two MFTs to the Lyot windows and a 270^2 cross-correlation by FFT",
    ))
}
