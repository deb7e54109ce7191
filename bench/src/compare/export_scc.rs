//! The SCC part of `--export` (folder `scc/`): the maps of the paper-size camera
//! (`configs/scc-gpi.toml`), one interaction-matrix column the straightforward way, the first
//! correction of a deterministic one-iteration run and its solution, the first SCC frame.

use super::export::{grid_json, write_complex, write_fits};
use crate::report::write_json;
use crate::rows::scc::{load_config, SCC_CONFIG};
use anyhow::{bail, Result};
use ndarray::Array2;
use num_complex::Complex64;
use serde_json::json;
use std::path::{Path, PathBuf};

/// Writes the SCC rows' inputs and references into `d`.
pub(super) fn export_scc(d: &Path) -> Result<()> {
    use scc::interaction_matrix_by_differences;
    use snwfc::super_nyquist::{aberration_parts, run as scc_run, setup, NoProgress, SccConfig};
    let path = PathBuf::from(SCC_CONFIG);
    if !path.is_file() {
        bail!(
            "the SCC comparison needs {} (run from the repository root)",
            path.display()
        );
    }
    let mut c: SccConfig = load_config(&path)?;
    // What the whole-run rows run (their numpy estimates are composed from the timed pieces).
    let (run_iterations, run_plate) = (c.control.iterations, c.phase_plate.enabled);
    // One deterministic correction step: no photon noise, one iteration.
    c.photon_noise.enabled = false;
    c.control.iterations = 1;
    c.control.recalibrate = false;
    let cache = d.join("cache");
    c.cache.enabled = true;
    c.cache.dir = Some(cache.clone());
    let s = setup(&c)?;
    let ab = aberration_parts(&c, &s)?;
    let (amp, phase) = (ab.amplitude.clone(), ab.phase.clone());
    let model = &s.model;
    let grid = *model.grid();
    // The maps the model was built from.
    let apodizer = model.apodizer().clone();
    let stop = model.lyot_stop().clone();
    let rad = 2.0 * std::f64::consts::PI * 1e-9 / c.wavelength_m.get();
    let amplitude_rad = c.control.reference_amplitude_nm * rad;
    let field = |a: &Array2<f64>, f: &Array2<f64>| {
        ndarray::Zip::from(&s.pupil)
            .and(a)
            .and(f)
            .and(&s.plate)
            .map_collect(|p, a, f, pl| {
                Complex64::from_polar(
                    p * (1.0 + a),
                    f + if c.phase_plate.enabled { *pl } else { 0.0 },
                )
            })
    };
    let aberrated = field(&amp, &phase);
    // Around what the calibration model knows (the run's own choice).
    let e0 = field(&ab.static_amplitude, &ab.static_phase);
    let ex = model.extractor(&s.control)?;
    // Reference of one calibration mode: the straightforward path (two full SCC images).
    let mode = s.modes.modes()[0];
    let one = s.modes.clone().filtered(|m| *m == mode);
    let column = interaction_matrix_by_differences(model, &ex, &e0, &one, amplitude_rad)?;
    // Reference of the correction step: the run's own first correction.
    let run = scc_run(&c, &NoProgress)?;
    let key = c.calibration_key();
    let solution = scc::cache::load(&cache.join(key.file_name()), &key)?;
    let sm = Array2::from_shape_vec(
        (solution.modes(), solution.measurements()),
        solution.data().to_vec(),
    )?;
    let _ = std::fs::remove_dir_all(&cache);
    write_fits(&d.join("pupil.fits"), &s.pupil)?;
    write_fits(&d.join("apodizer.fits"), &apodizer)?;
    write_fits(&d.join("blocked.fits"), model.fpm_blocked())?;
    write_fits(&d.join("lyot_stop.fits"), &stop)?;
    write_fits(&d.join("mode_phase.fits"), &mode.phase_map(&grid))?;
    write_complex(d, "e0", &e0)?;
    write_complex(d, "aberrated", &aberrated)?;
    write_fits(&d.join("solution.fits"), &sm)?;
    write_fits(&d.join("after_first.fits"), &run.after_first)?;
    write_fits(&d.join("dm_phase.fits"), &run.dm_phase)?;
    // The first SCC frame of the run (hole open, DM flat, no photon noise).
    write_fits(&d.join("frame.fits"), &model.image(&aberrated, true)?)?;
    let hole = model.hole();
    let modes: Vec<_> = s
        .modes
        .modes()
        .iter()
        .map(|m| {
            json!([
                m.fx,
                m.fy,
                matches!(m.quadrature, dm::Quadrature::Sin) as u8
            ])
        })
        .collect();
    let mask: Vec<_> = model
        .sideband_mask()
        .iter()
        .map(|(r, c, w)| json!([r, c, w]))
        .collect();
    let score_mask: Vec<[usize; 2]> = s.score.pixels().iter().map(|&(r, c)| [r, c]).collect();
    write_json(
        &d.join("ref.json"),
        &json!({
            "config": path, "grid": grid_json(&grid), "fpm_grid": grid_json(model.fpm_grid()),
            "image_size": model.image_size(), "wavelength_m": c.wavelength_m,
            "hole": {"centre_d": hole.centre(), "diameter_d": hole.diameter_d(),
                     "origin": model.hole_origin(), "side": model.hole_side(), "supersampling": 8},
            "sideband_mask": mask, "dark_hole": ex.pixels(), "score": score_mask,
            "modes": modes, "mode_index": 0, "amplitude_rad": amplitude_rad,
            "gain": c.control.gain, "peak": s.unaberrated_peak,
            "column": column.response(0),
            "after_first_score_mean": s.score.values(&run.after_first).iter().sum::<f64>()
                / s.score.len() as f64,
            "corrected_contrast": run.summary.corrected_contrast,
            "run_iterations": run_iterations, "run_plate": run_plate,
            "normalisation": run.summary.normalisation.kind,
            "initial_over_unaberrated": run.summary.normalisation.initial_over_unaberrated,
        }),
    )
}
