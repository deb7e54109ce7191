//! The side-by-side comparison of `snwfc bench` with the tools users would pick instead:
//! numpy, pyFFTW and HCIPy, through the scripts in `bench/compare/` (issue 6).
//!
//! Two halves:
//! - [`export`] writes, for each compared row, the inputs the Python scripts need (FITS images
//!   of 64-bit floats, complex fields as `_re`/`_im` pairs) and the reference outputs computed
//!   here by the library (`ref.json`, plus FITS images where a whole image is compared). The
//!   scripts recompute the same quantities and refuse to time a row whose numbers differ from
//!   ours beyond the tolerance written in the script: a comparison of different work is no
//!   comparison.
//! - [`run_python`] runs `bench/compare/run.py` from the local virtual environment
//!   (`bench/compare/setup.sh` creates it), reads its JSON (medians, minimums, package
//!   versions, the agreement reached) and [`Comparison::attach`] pairs each result with our
//!   row of the same key (the name's first word).

use anyhow::{bail, Context, Result};
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::{FftPropagator, Grid, Wavefront};
use serde::{Deserialize, Serialize};
use serde_json::json;
use std::path::{Path, PathBuf};

use super::Row;
use crate::output::{write_fits, write_json};

/// Python of the comparison's virtual environment, relative to the repository root.
pub const VENV_PYTHON: &str = "bench/compare/.venv/bin/python";
/// The comparison driver, relative to the repository root.
pub const DRIVER: &str = "bench/compare/run.py";

/// The rows the Python scripts compare, by key (the first word of our row's name).
pub const COMPARED_ROWS: &[&str] = &[
    "fft_2048_c64",
    "psf_512_in_2048",
    "shwfs_slopes_closed_form",
    "shwfs_slopes_numeric",
    "aplc_gpi_253_in_1012",
    "scc_calibration_mode",
    "scc_correction_step",
    "scc_frame",
    "scc_run_cold",
    "scc_run_cached",
    "null_table1_airy",
];

/// The rows the SCC export serves (one folder, `scc/`).
const SCC_ROWS: &[&str] = &[
    "scc_calibration_mode",
    "scc_correction_step",
    "scc_frame",
    "scc_run_cold",
    "scc_run_cached",
];

/// The key of a row: the first word of its name.
pub fn row_key(name: &str) -> &str {
    name.split_whitespace().next().unwrap_or(name)
}

/// The deterministic, non-trivial field of the FFT row's agreement check (the timed field is a
/// constant; an FFT's time does not depend on the values). The same integer formula is in
/// `bench/compare/rows/fft.py`.
pub fn fft_check_field(n: usize) -> Array2<Complex64> {
    Array2::from_shape_fn((n, n), |(r, c)| {
        let k = (r * r * 7 + c * 13 + r * c * 3) % 1009;
        let theta = 2.0 * std::f64::consts::PI * k as f64 / 1009.0;
        let amp = 1.0 + 0.5 * (0.01 * (r + 2 * c) as f64).sin();
        Complex64::from_polar(amp, theta)
    })
}

fn write_complex(dir: &Path, name: &str, field: &Array2<Complex64>) -> Result<()> {
    write_fits(
        &dir.join(format!("{name}_re.fits")),
        &field.mapv(|z| z.re),
        &[],
    )?;
    write_fits(
        &dir.join(format!("{name}_im.fits")),
        &field.mapv(|z| z.im),
        &[],
    )
}

fn grid_json(g: &Grid) -> serde_json::Value {
    json!({"n": g.n(), "pixel_scale": g.pixel_scale(), "origin": g.origin()})
}

fn sub(dir: &Path, key: &str) -> Result<PathBuf> {
    let d = dir.join(key);
    std::fs::create_dir_all(&d).with_context(|| format!("cannot create {}", d.display()))?;
    Ok(d)
}

/// Writes the inputs and reference outputs of every compared row `wanted` selects into `dir`
/// (one folder per row key). Returns the keys written.
pub fn export(dir: &Path, wanted: &dyn Fn(&str) -> bool) -> Result<Vec<&'static str>> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut done = Vec::new();
    for &key in COMPARED_ROWS {
        if !wanted(key) {
            continue;
        }
        let write: fn(&Path) -> Result<()> = match key {
            "fft_2048_c64" => export_fft,
            "psf_512_in_2048" => export_psf,
            "shwfs_slopes_closed_form" => export_shwfs_closed,
            "shwfs_slopes_numeric" => export_shwfs_numeric,
            "aplc_gpi_253_in_1012" => export_aplc,
            "null_table1_airy" => export_null,
            _ => continue,
        };
        write(&sub(dir, key)?)?;
        done.push(key);
    }
    if SCC_ROWS.iter().any(|k| wanted(k)) {
        export_scc(&sub(dir, "scc")?)?;
        done.extend(SCC_ROWS.iter().filter(|k| wanted(k)));
    }
    Ok(done)
}

fn export_fft(d: &Path) -> Result<()> {
    let n = 2048;
    let g = Grid::pupil_across(n)?;
    let wf = Wavefront::from_field(fft_check_field(n), g, 1e-6)?;
    let fft = FftPropagator::new(&g, n)?;
    let mut out = fft.output_wavefront(1e-6)?;
    let mut s = fft.make_scratch();
    fft.forward_with_scratch(&wf, &mut out, &mut s)?;
    let f = out.field();
    let power: f64 = f.iter().map(|z| z.norm_sqr()).sum();
    let max_abs = f.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let samples: Vec<[f64; 4]> = (0..64)
        .map(|i| {
            let (r, c) = ((i * 331 + 7) % n, (i * 977 + 1024) % n);
            [r as f64, c as f64, f[[r, c]].re, f[[r, c]].im]
        })
        .collect();
    write_json(
        &d.join("ref.json"),
        &json!({
            "n": n, "grid": grid_json(&g), "focal": grid_json(fft.output_grid_ref()),
            "power": power, "max_abs": max_abs, "samples": samples,
        }),
    )
}

fn export_psf(d: &Path) -> Result<()> {
    let g = Grid::pupil_across(512)?;
    let a = pupil::circular_pupil(&g, 10)?;
    let wf = Wavefront::from_field(a.mapv(|v| Complex64::new(v, 0.0)), g, 1e-6)?;
    let fft = FftPropagator::new(&g, 2048)?;
    let img = fft.intensity(&wf)?;
    write_fits(&d.join("pupil.fits"), &a, &[])?;
    write_fits(&d.join("image.fits"), &img, &[])?;
    write_json(
        &d.join("ref.json"),
        &json!({
            "pupil_pixels": 512, "image_size": 2048, "beam_ratio": fft.beam_ratio(),
            "supersampling": 10,
            "peak": img.iter().fold(0.0, |m: f64, v| m.max(*v)),
            "total": img.sum(), "pupil_power": a.mapv(|v| v * v).sum(),
        }),
    )
}

/// The bench row's sensor and waves (29x29 lab sensor, two sine waves, corner origin).
fn shwfs_setup() -> Result<(wfs::ShackHartmann, dm::SineWaveSet)> {
    use dm::{Origin, SineWave, SineWaveSet};
    let set = SineWaveSet::new(
        vec![
            SineWave::new(0.13, 1.0, 4.0, 0.0)?,
            SineWave::new(0.064, 28.7, 2.95, 0.0)?,
        ],
        Origin::Corner,
    );
    Ok((wfs::ShackHartmann::lab(), set))
}

fn waves_json(set: &dm::SineWaveSet) -> serde_json::Value {
    let shift = set.origin().offset() - dm::Origin::Corner.offset();
    let waves: Vec<_> = set
        .waves()
        .iter()
        .map(|w| json!({"amplitude": w.amplitude(), "angle_rad": w.angle(), "cpa": w.cpa(), "phase": w.phase()}))
        .collect();
    json!({"waves": waves, "shift": shift})
}

fn export_shwfs_closed(d: &Path) -> Result<()> {
    let (sensor, set) = shwfs_setup()?;
    let slopes = sensor.closed_form_slopes(&set);
    let centres: Vec<[f64; 2]> = (0..sensor.n_used())
        .map(|i| {
            let (x, y) = sensor.centre(i);
            [x, y]
        })
        .collect();
    write_json(
        &d.join("ref.json"),
        &json!({
            "n_across": sensor.n_across(), "subaperture_side": sensor.subaperture_side(),
            "set": waves_json(&set), "centres": centres, "sx": slopes.x, "sy": slopes.y,
        }),
    )
}

fn export_shwfs_numeric(d: &Path) -> Result<()> {
    use wfs::{EdgeLattice, EdgeRule};
    let (sensor, set) = shwfs_setup()?;
    let lattice = EdgeLattice::new(16, EdgeRule::Simpson)?;
    let phase = sensor.sample_sine_set(&lattice, &set);
    let slopes = sensor.numeric_slopes(&lattice, &phase)?;
    let used: Vec<[usize; 2]> = (0..sensor.n_used())
        .map(|i| {
            let (r, c) = sensor.index(i);
            [r, c]
        })
        .collect();
    write_fits(&d.join("phase.fits"), &phase, &[])?;
    write_json(
        &d.join("ref.json"),
        &json!({
            "n_across": sensor.n_across(), "intervals": lattice.intervals(), "rule": "simpson",
            "used": used, "sx": slopes.x, "sy": slopes.y,
        }),
    )
}

fn export_aplc(d: &Path) -> Result<()> {
    // The bench row's coronagraph, the paper's (`CoronagraphConfig::gpi_paper`): 253-px GPI
    // pupil, 5.6 lambda/D mask at 6 samples per lambda/D, designed apodizer, GPI Lyot stop,
    // 1012^2 image at 1.65 um.
    let config = coronagraph::config::CoronagraphConfig::gpi_paper();
    let setup = config.build()?;
    let g = setup.grid;
    let pupil_map = setup.pupil.clone();
    let design = setup
        .design
        .as_ref()
        .context("the paper's apodizer is designed")?;
    let apod = design.apodizer.transmission().clone();
    let fpm = config.focal_mask.build()?;
    let blocked = fpm.blocked().clone();
    let fpm_grid = *fpm.grid();
    let stop_map = config
        .lyot_stop
        .build(&g, setup.aperture.as_ref(), config.supersampling)?
        .transmission()
        .clone();
    let aplc = setup.aplc;
    let img = aplc.image(&aplc.entrance(1.65e-6)?)?;
    let peak = aplc.reference_peak(1.65e-6)?;
    write_fits(&d.join("pupil.fits"), &pupil_map, &[])?;
    write_fits(&d.join("apodizer.fits"), &apod, &[])?;
    write_fits(&d.join("blocked.fits"), &blocked, &[])?;
    write_fits(&d.join("lyot_stop.fits"), &stop_map, &[])?;
    write_fits(&d.join("image.fits"), &img, &[])?;
    // Mean contrast in the 3-20 lambda/D annulus.
    let n = img.nrows();
    let (h, q) = ((n / 2) as f64, 4.0);
    let (mut sum, mut count) = (0.0, 0usize);
    for ((r, c), v) in img.indexed_iter() {
        let rad = ((r as f64 - h).hypot(c as f64 - h)) / q;
        if (3.0..=20.0).contains(&rad) {
            sum += v / peak;
            count += 1;
        }
    }
    write_json(
        &d.join("ref.json"),
        &json!({
            "grid": grid_json(&g), "fpm_grid": grid_json(&fpm_grid), "image_size": n,
            "beam_ratio": q, "reference_peak": peak, "peak": img.iter().fold(0.0, |m: f64, v| m.max(*v)),
            "total": img.sum(), "annulus_lambda_d": [3.0, 20.0],
            "annulus_mean_contrast": sum / count as f64,
        }),
    )
}

fn export_null(d: &Path) -> Result<()> {
    use snwfc::null::{run as null_run, NullConfig, NullSetup};
    let config = NullConfig::airy_ring();
    let setup = NullSetup::new(&config)?;
    let result = null_run(&config)?;
    let s = &result.summary;
    let wave = |w: &dm::SineWave| json!({"amplitude": w.amplitude(), "angle_rad": w.angle(), "cpa": w.cpa(), "phase": w.phase()});
    let anti = setup
        .anti
        .with_amplitude(s.anti_speckle.amplitude_rad)?
        .with_phase(s.anti_speckle.phase_rad)?;
    write_fits(&d.join("pupil.fits"), &setup.amplitude, &[])?;
    write_fits(&d.join("after.fits"), &result.after, &[])?;
    write_json(
        &d.join("ref.json"),
        &json!({
            "grid": grid_json(&setup.grid), "image_size": s.image_size,
            "origin_offset": config.origin.origin().offset(),
            "waves": [wave(&setup.spot), wave(&setup.speckle), wave(&anti)],
            "evaluations": s.evaluations,
            "point_of_interest_lambda_d": s.point_of_interest_lambda_d,
            "nearest_pixel_lambda_d": s.nearest_pixel_lambda_d,
            "beam_ratio": s.beam_ratio,
            "final_pixel_contrast": s.final_contrast.pixel,
        }),
    )
}

fn export_scc(d: &Path) -> Result<()> {
    use scc::interaction_matrix_by_differences;
    use snwfc::super_nyquist::{aberrations, run as scc_run, setup, NoProgress, SccConfig};
    let path = PathBuf::from("configs/scc-gpi.toml");
    if !path.is_file() {
        bail!(
            "the SCC comparison needs {} (run from the repository root)",
            path.display()
        );
    }
    let mut c: SccConfig = crate::config::load(&path)?;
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
    let (amp, phase) = aberrations(&c, &s)?;
    let model = &s.model;
    let grid = *model.grid();
    let p = grid.n();
    // The maps the model was built from.
    let apodizer = model.apodizer().clone();
    let stop = model.lyot_stop().clone();
    let rad = 2.0 * std::f64::consts::PI * 1e-9 / c.wavelength_m;
    let amplitude_rad = c.control.reference_amplitude_nm * rad;
    let zero = Array2::<f64>::zeros((p, p));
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
    let e0 = if c.control.calibrate_with_aberrations {
        aberrated.clone()
    } else {
        field(&zero, &zero)
    };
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
    write_fits(&d.join("pupil.fits"), &s.pupil, &[])?;
    write_fits(&d.join("apodizer.fits"), &apodizer, &[])?;
    write_fits(&d.join("blocked.fits"), model.fpm_blocked(), &[])?;
    write_fits(&d.join("lyot_stop.fits"), &stop, &[])?;
    write_fits(&d.join("mode_phase.fits"), &mode.phase_map(&grid), &[])?;
    write_complex(d, "e0", &e0)?;
    write_complex(d, "aberrated", &aberrated)?;
    write_fits(&d.join("solution.fits"), &sm, &[])?;
    write_fits(&d.join("after_first.fits"), &run.after_first, &[])?;
    write_fits(&d.join("dm_phase.fits"), &run.dm_phase, &[])?;
    // The first SCC frame of the run (hole open, DM flat, no photon noise).
    write_fits(&d.join("frame.fits"), &model.image(&aberrated, true)?, &[])?;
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
            "gain": c.control.gain, "peak": s.peak,
            "column": column.response(0),
            "after_first_score_mean": s.score.values(&run.after_first).iter().sum::<f64>()
                / s.score.len() as f64,
            "corrected_contrast": run.summary.corrected_contrast,
            "run_iterations": run_iterations, "run_plate": run_plate,
        }),
    )
}

/// One result of the Python driver.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PythonRow {
    /// Our row's key.
    pub row: String,
    /// The tool and how it was used (e.g. `numpy.fft (pocketfft), 1 thread`).
    pub tool: String,
    /// Median, milliseconds.
    pub median_ms: f64,
    /// Minimum, milliseconds.
    pub min_ms: f64,
    /// Repeats timed.
    pub repeats: usize,
    /// True when the time is an estimate (e.g. one mode timed, times the number of modes).
    #[serde(default)]
    pub estimate: bool,
    /// How it was checked against our numbers before timing.
    pub agreement: String,
    /// Ours over theirs (below 1 is faster), filled by [`Comparison::attach`].
    #[serde(default)]
    pub ratio: Option<f64>,
    /// Our median it was divided by, milliseconds.
    #[serde(default)]
    pub ours_median_ms: Option<f64>,
    /// Our minimum over theirs: less sensitive than the medians' ratio to load from other
    /// processes, since ours and theirs are timed one after the other.
    #[serde(default)]
    pub ratio_min: Option<f64>,
}

/// The Python side of `bench.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Comparison {
    /// The interpreter and its version.
    pub python: String,
    /// Package versions (numpy, scipy, hcipy, pyfftw, astropy).
    pub packages: std::collections::BTreeMap<String, String>,
    /// Threads given to the tools that can use several (pyFFTW, BLAS).
    pub threads: usize,
    /// The results.
    pub rows: Vec<PythonRow>,
    /// Rows whose agreement check failed (not timed), one line each.
    #[serde(default)]
    pub failures: Vec<String>,
}

impl Comparison {
    /// Fills each result's ratio from our row with the same key. The per-mode SCC calibration
    /// has no row of ours of its own: ours is the whole calibration's median over its modes
    /// (written in the result's tool text).
    pub fn attach(&mut self, ours: &[Row], modes: Option<usize>) {
        for r in &mut self.rows {
            let mine = ours.iter().find(|o| row_key(&o.name) == r.row);
            let (med, min) = match (mine, r.row.as_str(), modes) {
                (Some(o), _, _) => (Some(o.median_ms), Some(o.min_ms)),
                (None, "scc_calibration_mode", Some(m)) => {
                    let cal = ours.iter().find(|o| row_key(&o.name) == "scc_calibration");
                    (
                        cal.map(|o| o.median_ms / m as f64),
                        cal.map(|o| o.min_ms / m as f64),
                    )
                }
                _ => (None, None),
            };
            r.ours_median_ms = med;
            r.ratio = med.map(|m| m / r.median_ms);
            r.ratio_min = min.map(|m| m / r.min_ms);
        }
    }
}

/// Runs the driver in `python` on the exported `dir` for `rows`; `check_only` runs the
/// agreement checks without timing. Returns the parsed report (failed checks are listed in
/// it, not errors); errors only when the driver cannot run or prints no report.
pub fn run_python(
    python: &Path,
    dir: &Path,
    rows: &[&str],
    repeats: usize,
    threads: usize,
    check_only: bool,
) -> Result<Comparison> {
    let mut cmd = std::process::Command::new(python);
    cmd.arg(DRIVER)
        .arg("--ref")
        .arg(dir)
        .arg("--rows")
        .arg(rows.join(","))
        .arg("--repeats")
        .arg(repeats.to_string())
        .arg("--threads")
        .arg(threads.to_string());
    if check_only {
        cmd.arg("--check-only");
    }
    let out = cmd
        .stderr(std::process::Stdio::inherit())
        .output()
        .with_context(|| format!("cannot run {}", python.display()))?;
    let text = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(&text).with_context(|| {
        format!(
            "{DRIVER} exited with {} and printed no report: {}",
            out.status,
            text.chars().take(300).collect::<String>()
        )
    })
}

/// `snwfc bench --compare`: exports the references into a temporary folder, runs the driver,
/// attaches the ratios. Without the virtual environment, says in one line how to make it and
/// returns `None`.
pub fn compare(
    args: &super::BenchArgs,
    wanted: &dyn Fn(&str) -> bool,
    ours: &[Row],
) -> Result<Option<Comparison>> {
    let python = args
        .python
        .clone()
        .unwrap_or_else(|| PathBuf::from(VENV_PYTHON));
    if !python.exists() {
        println!(
            "python comparison skipped: {} not found; create it with `bash bench/compare/setup.sh`",
            python.display()
        );
        return Ok(None);
    }
    if !Path::new(DRIVER).is_file() {
        println!("python comparison skipped: {DRIVER} not found (run from the repository root)");
        return Ok(None);
    }
    let dir = std::env::temp_dir().join(format!("snwfc-bench-compare-{}", std::process::id()));
    let keys = export(&dir, wanted)?;
    if keys.is_empty() {
        return Ok(None);
    }
    let result = run_python(
        &python,
        &dir,
        &keys,
        args.repeats,
        rayon::current_num_threads(),
        false,
    );
    let modes = std::fs::read_to_string(dir.join("scc").join("ref.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v["modes"].as_array().map(|m| m.len()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut c = match result {
        Ok(c) => c,
        Err(e) => {
            println!(
                "python comparison failed: {}",
                format!("{e:#}").replace('\n', " ")
            );
            return Ok(None);
        }
    };
    c.attach(ours, modes);
    for f in &c.failures {
        println!("python comparison: {f}");
    }
    Ok(Some(c))
}

/// Prints the comparison lines under our row `key`.
pub fn print_matches(c: &Comparison, key: &str) {
    for r in c.rows.iter().filter(|r| r.row == key) {
        print_one(r);
    }
}

fn print_one(r: &PythonRow) {
    let tool = format!("{}{}", r.tool, if r.estimate { " (estimate)" } else { "" });
    println!(
        "  {:<56} {:>11.2} {:>11.2} {:>13} {:>7}  {}",
        format!("vs {}", tool.chars().take(53).collect::<String>()),
        r.median_ms,
        r.min_ms,
        r.ours_median_ms
            .map(|v| format!("ours {v:.2}"))
            .unwrap_or_else(|| "-".into()),
        r.ratio
            .map(|v| format!("{v:.3}"))
            .unwrap_or_else(|| "-".into()),
        match r.ratio {
            Some(v) if v <= 1.0 => format!("{:.1}x faster", 1.0 / v),
            Some(v) => format!("{v:.1}x slower"),
            None => String::new(),
        }
    );
}

/// Prints the comparison results whose key matches none of our rows (e.g. the per-mode SCC
/// calibration, compared with our calibration's time per mode), then the Python versions.
pub fn print_unmatched(c: &Comparison, ours: &[Row]) {
    let orphans: Vec<&PythonRow> = c
        .rows
        .iter()
        .filter(|r| !ours.iter().any(|o| row_key(&o.name) == r.row))
        .collect();
    if !orphans.is_empty() {
        println!("compared rows without a row of their own (ours derived as stated):");
        for r in orphans {
            if r.row == "scc_calibration_mode" {
                println!("{} (ours: the scc_calibration median / its modes)", r.row);
            } else {
                println!("{}", r.row);
            }
            print_one(r);
        }
    }
    println!(
        "python {} ({}), {} thread(s) for pyFFTW and BLAS",
        c.python,
        c.packages
            .iter()
            .map(|(k, v)| format!("{k} {v}"))
            .collect::<Vec<_>>()
            .join(", "),
        c.threads
    );
}
