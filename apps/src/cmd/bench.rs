//! `snwfc bench`: the performance report. One row per hot path: median and minimum wall time
//! over repeated runs, and, where a comparison tool is available in the same run (FFTW through
//! `bench/fftw.sh`), its time and the ratio. Writes a terminal table and `bench.json` with the
//! machine (cores, CPU model) and versions. Speed is measured here and in the criterion
//! benches, never in tests.

use crate::RunArgs;
use anyhow::{bail, Context, Result};
use ndarray::Array2;
use optics_core::{FftPropagator, Grid, Wavefront};
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

pub mod compare;

/// Arguments of `snwfc bench`.
#[derive(clap::Args, Debug, Clone)]
pub struct BenchArgs {
    /// Output folder for bench.json.
    #[arg(long, default_value = "out/bench")]
    pub out: PathBuf,
    /// Repetitions per row (median and minimum are reported).
    #[arg(long, default_value_t = 7)]
    pub repeats: usize,
    /// Path of the FFTW comparison program built by `bench/fftw.sh` (rows without it report
    /// no comparison).
    #[arg(long)]
    pub fftw: Option<PathBuf>,
    /// Only rows whose name contains this text.
    #[arg(long)]
    pub only: Option<String>,
    /// Write the inputs and reference outputs of the compared rows (FITS, JSON) into this
    /// folder for the scripts of `bench/compare/`, and exit.
    #[arg(long)]
    pub export: Option<PathBuf>,
    /// Also time the same work with numpy, pyFFTW and HCIPy (`bench/compare/`, in its virtual
    /// environment made by `bench/compare/setup.sh`) and report the ratios.
    #[arg(long)]
    pub compare: bool,
    /// Python of the comparison (default: bench/compare/.venv/bin/python).
    #[arg(long)]
    pub python: Option<PathBuf>,
}

/// One row of the report.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// Hot path.
    pub name: String,
    /// Median over the repeats, milliseconds.
    pub median_ms: f64,
    /// Minimum, milliseconds.
    pub min_ms: f64,
    /// Repeats.
    pub repeats: usize,
    /// The comparison tool, if measured.
    pub compared_with: Option<String>,
    /// Its median, milliseconds.
    pub other_median_ms: Option<f64>,
    /// Ours over theirs (below 1 is faster).
    pub ratio: Option<f64>,
    /// What bounds the row.
    pub note: String,
}

impl Row {
    /// A row without a comparison tool.
    fn ours(name: &str, median_ms: f64, min_ms: f64, repeats: usize, note: &str) -> Self {
        Self {
            name: name.into(),
            median_ms,
            min_ms,
            repeats,
            compared_with: None,
            other_median_ms: None,
            ratio: None,
            note: note.into(),
        }
    }
}

/// The machine and versions.
#[derive(Debug, Clone, Serialize)]
pub struct Machine {
    /// Logical cores available.
    pub cores: usize,
    /// CPU model from /proc/cpuinfo.
    pub cpu: String,
    /// rayon threads used.
    pub rayon_threads: usize,
    /// snwfc-rs version.
    pub version: String,
}

/// `bench.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// The machine.
    pub machine: Machine,
    /// The rows.
    pub rows: Vec<Row>,
    /// The same work in numpy, pyFFTW and HCIPy (`--compare`), with their versions.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub comparison: Option<compare::Comparison>,
}

fn time<F: FnMut() -> Result<()>>(repeats: usize, mut f: F) -> Result<(f64, f64)> {
    f()?; // warm-up (plans, page faults)
    let mut t = Vec::with_capacity(repeats);
    for _ in 0..repeats {
        let s = Instant::now();
        f()?;
        t.push(s.elapsed().as_secs_f64() * 1e3);
    }
    t.sort_by(f64::total_cmp);
    Ok((t[t.len() / 2], t[0]))
}

/// Median and minimum of the PSF of a 512-px grey circular pupil in 2048^2, computed in `T`.
fn time_psf<T: optics_core::FftFloat>(reps: usize) -> Result<(f64, f64)> {
    let g = Grid::pupil_across(512)?;
    let a = pupil::circular_pupil(&g, 10)?;
    let wf = Wavefront::from_field(a.mapv(|v| optics_core::Complex64::new(v, 0.0)), g, 1e-6)?;
    let fft = FftPropagator::<T>::in_precision(&g, 2048)?;
    let mut s = fft.make_scratch();
    let mut out = Array2::zeros((2048, 2048));
    time(reps, || {
        Ok(fft.intensity_with_scratch(&wf, &mut out, &mut s)?)
    })
}

/// What [`interleaved`] measured.
struct Interleaved {
    median: f64,
    min: f64,
    repeats: usize,
    /// FFTW's median and the median ratio ours / FFTW.
    other: Option<(f64, f64)>,
}

impl Interleaved {
    /// The row, compared with `tool` where FFTW was timed.
    fn row(self, name: &str, tool: &str, note: &str) -> Row {
        Row {
            name: name.into(),
            median_ms: self.median,
            min_ms: self.min,
            repeats: self.repeats,
            compared_with: self.other.map(|_| tool.to_string()),
            other_median_ms: self.other.map(|o| o.0),
            ratio: self.other.map(|o| o.1),
            note: note.into(),
        }
    }
}

/// Rounds in which an FFT row and FFTW are timed alternately (see [`interleaved`]).
const FFT_ROUNDS: usize = 3;

/// Our timing `ours(reps)` (median, min) and, with `other`, FFTW's median, alternated over
/// [`FFT_ROUNDS`] rounds so that a change of load from other processes hits both sides alike:
/// returns our median (of the rounds' medians) and minimum, the repeats timed, and FFTW's
/// median over the rounds' medians with the median of the per-round ratios (ours / FFTW).
fn interleaved(
    reps: usize,
    mut ours: impl FnMut(usize) -> Result<(f64, f64)>,
    mut other: Option<impl FnMut() -> Result<f64>>,
) -> Result<Interleaved> {
    let rounds = if other.is_some() { FFT_ROUNDS } else { 1 };
    let per_round = reps.div_ceil(rounds).max(1);
    let (mut med, mut min, mut theirs, mut ratios) =
        (Vec::new(), f64::INFINITY, Vec::new(), Vec::new());
    for _ in 0..rounds {
        let (m, lo) = ours(per_round)?;
        med.push(m);
        min = min.min(lo);
        if let Some(f) = other.as_mut() {
            let o = f()?;
            theirs.push(o);
            ratios.push(m / o);
        }
    }
    let middle = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let other = if theirs.is_empty() {
        None
    } else {
        Some((middle(&mut theirs), middle(&mut ratios)))
    };
    Ok(Interleaved {
        median: middle(&mut med),
        min,
        repeats: rounds * per_round,
        other,
    })
}

fn fftw(path: &PathBuf, n: usize, threads: usize, repeats: usize) -> Result<f64> {
    let out = std::process::Command::new(path)
        .args([n.to_string(), threads.to_string(), repeats.to_string()])
        .output()
        .with_context(|| format!("cannot run {}", path.display()))?;
    let text = String::from_utf8_lossy(&out.stdout);
    let med = text
        .split_whitespace()
        .find_map(|w| w.strip_prefix("med_ms="))
        .with_context(|| format!("unexpected FFTW output: {text}"))?;
    Ok(med.parse()?)
}

/// The single-precision FFTW program built beside `path` by `bench/fftw.sh` (`<path>_f32`).
fn fftw_f32(path: &std::path::Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push("_f32");
    PathBuf::from(name)
}

fn machine() -> Machine {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into());
    Machine {
        cores: std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1),
        cpu,
        rayon_threads: rayon::current_num_threads(),
        version: env!("CARGO_PKG_VERSION").to_string(),
    }
}

/// Runs the benchmarks.
pub fn run(args: &BenchArgs) -> Result<()> {
    if args.repeats == 0 || args.repeats > 1000 {
        bail!(
            "repeats = {} is out of range: allowed an integer in [1, 1000]",
            args.repeats
        );
    }
    let wanted = |name: &str| args.only.as_deref().is_none_or(|o| name.contains(o));
    if let Some(dir) = &args.export {
        let keys = compare::export(dir, &wanted)?;
        println!("exported {} to {}", keys.join(", "), dir.display());
        return Ok(());
    }
    let reps = args.repeats;
    let threads = rayon::current_num_threads();
    let mut rows = Vec::new();

    if wanted("fft_2048_c64") {
        let g = Grid::pupil_across(2048)?;
        let field = optics_core::Complex64::new(0.5, 0.25);
        let wf = Wavefront::from_field(Array2::from_elem((2048, 2048), field), g, 1e-6)?;
        let fft = FftPropagator::new(&g, 2048)?;
        let mut s = fft.make_scratch();
        let mut out = fft.output_wavefront(1e-6)?;
        let m = interleaved(
            reps,
            |r| time(r, || Ok(fft.forward_with_scratch(&wf, &mut out, &mut s)?)),
            args.fftw
                .as_ref()
                .map(|p| move || fftw(p, 2048, threads, reps.max(5))),
        )?;
        rows.push(m.row(
            "fft_2048_c64 (full 2D FFT, normalised, phase factors)",
            &format!("FFTW_MEASURE {threads} thread(s)"),
            "ours: Wavefront in and out, sqrt(dx du) normalisation and phase factors fused; in \
             place: pass 1 streams the column transforms into the output, pass 2 transforms its \
             rows in place (64 MiB read and written per pass); FFTW: out of place, unnormalised; \
             timed alternately with ours in 3 rounds, ratio = median of the rounds' ratios",
        ));
    }
    if wanted("fft_2048_c32") {
        let g = Grid::pupil_across(2048)?;
        let fft = FftPropagator::<f32>::in_precision(&g, 2048)?;
        let input = Array2::from_elem((2048, 2048), num_complex::Complex::<f32>::new(0.5, 0.25));
        let mut out = Array2::from_elem((2048, 2048), num_complex::Complex::<f32>::new(0.0, 0.0));
        let mut s = fft.make_scratch();
        let m = interleaved(
            reps,
            |r| {
                time(r, || {
                    Ok(fft.forward_array_with_scratch(&input, &mut out, &mut s)?)
                })
            },
            args.fftw
                .as_ref()
                .map(|p| move || fftw(&fftw_f32(p), 2048, threads, reps.max(5))),
        )?;
        rows.push(m.row(
            "fft_2048_c32 (full 2D FFT, f32 arrays, normalised, phase factors)",
            &format!("FFTW_MEASURE single {threads} thread(s)"),
            "as fft_2048_c64 on c32 arrays (32 MiB each); FFTW built with -DSINGLE",
        ));
    }
    for (name, f32, compared_with, note) in [
        (
            "psf_512_in_2048 (pad, FFT, |.|^2)",
            false,
            "one FFTW 2048^2 FFT, 1 thread",
            "only the 512 non-zero columns in the first pass; zero padding, phase, |.|^2 fused; \
             16 MiB intermediate, 32 MiB f64 image",
        ),
        (
            "psf_512_in_2048_f32 (pad, FFT in f32, |.|^2 in f64)",
            true,
            "one FFTW 2048^2 c64 FFT, 1 thread",
            "as psf_512_in_2048 with an 8 MiB c32 intermediate",
        ),
    ] {
        if !wanted(name.split(' ').next().unwrap_or(name)) {
            continue;
        }
        let (med, min) = if f32 {
            time_psf::<f32>(reps)?
        } else {
            time_psf::<f64>(reps)?
        };
        let other = match &args.fftw {
            Some(p) => Some(fftw(p, 2048, 1, reps.max(5))?),
            None => None,
        };
        rows.push(Row {
            name: name.into(),
            median_ms: med,
            min_ms: min,
            repeats: reps,
            compared_with: other.map(|_| compared_with.into()),
            other_median_ms: other,
            ratio: other.map(|o| med / o),
            note: note.into(),
        });
    }
    if wanted("aplc") {
        // The paper's section 3 coronagraph: 253-px GPI pupil, 5.6 lambda/D mask, 1012^2 image.
        let config = snwfc::coronagraph::CoronagraphConfig::gpi_paper();
        let setup = config.build()?;
        let mask = optics_core::AmplitudeMask::new(setup.grid, setup.pupil.clone())?;
        let fpm = config.coronagraph.focal_mask.build()?;
        let (design_med, design_min) = time(reps.min(3), || {
            config.coronagraph.apodizer.build(&mask, &fpm)?;
            Ok(())
        })?;
        let aplc = setup.aplc;
        let entrance = aplc.entrance(config.wavelength_m)?;
        let mut scratch = aplc.make_scratch(config.wavelength_m)?;
        let mut img = Array2::zeros((1012, 1012));
        let (med, min) = time(reps, || {
            Ok(aplc.image_with_scratch(&entrance, &mut img, &mut scratch)?)
        })?;
        rows.push(Row::ours(
            "aplc_gpi_253_in_1012 (apodizer, MFT mask, Lyot, image)",
            med,
            min,
            reps,
            "one 1012^2 FFT for the image; the 5.6 lambda/D mask by MFT",
        ));
        rows.push(Row::ours(
            "apodizer_design_gpi (eigen-solver, 949 unknowns)",
            design_med,
            design_min,
            reps.min(3),
            "dense symmetric eigenproblem (faer) on the focal-mask samples",
        ));
    }
    if wanted("shwfs") || wanted("loop") {
        use dm::{ActuatorDm, Origin, SineWave, SineWaveSet};
        use wfs::{
            ClosedLoop, DmOnSensor, EdgeLattice, EdgeRule, LoopConfig, Reconstructor,
            Regularisation, ShackHartmann,
        };
        let sensor = ShackHartmann::lab();
        let lattice = EdgeLattice::new(4, EdgeRule::Simpson)?;
        let dm97 = ActuatorDm::alpao_dm97();
        let set = SineWaveSet::new(
            vec![
                SineWave::new(0.13, 1.0, 4.0, 0.0)?,
                SineWave::new(0.064, 28.7, 2.95, 0.0)?,
            ],
            Origin::Corner,
        );
        let (med, min) = time(reps, || {
            std::hint::black_box(sensor.closed_form_slopes(&set));
            Ok(())
        })?;
        rows.push(Row::ours(
            "shwfs_slopes_closed_form (2 waves, 29x29)",
            med,
            min,
            reps,
            "eq. 4 closed form: two sinc factors per subaperture",
        ));
        let fine = EdgeLattice::new(16, EdgeRule::Simpson)?;
        let phase = sensor.sample_sine_set(&fine, &set);
        let (med, min) = time(reps, || {
            std::hint::black_box(sensor.numeric_slopes(&fine, &phase)?);
            Ok(())
        })?;
        rows.push(Row::ours(
            "shwfs_slopes_numeric (16 intervals per subaperture)",
            med,
            min,
            reps,
            "exact edge integrals of the sampled phase",
        ));
        let (med, min) = time(reps, || {
            let model = DmOnSensor::new(&sensor, &lattice, &dm97, 655e-9)?;
            let im = model.interaction_matrix(&dm97, 10e-9)?;
            std::hint::black_box(Reconstructor::new(
                &im,
                Regularisation::default(),
                wfs::Method::Svd,
            )?);
            Ok(())
        })?;
        rows.push(Row::ours(
            "loop_interaction_matrix_and_reconstructor (97 act)",
            med,
            min,
            reps,
            "97 pokes and a thin SVD (faer) of 1330 x 97",
        ));
        let mut lp = ClosedLoop::new(
            &sensor,
            &lattice,
            dm97.clone(),
            LoopConfig {
                slope_noise: 0.1,
                ..Default::default()
            },
        )?;
        let target = lp.target_for(&set)?;
        let (med, min) = time(reps.max(50), || {
            std::hint::black_box(lp.step(&target)?);
            Ok(())
        })?;
        rows.push(Row::ours(
            "loop_iteration (measure, reconstruct, integrate)",
            med,
            min,
            reps.max(50),
            "one matrix-vector product and the DM surface on the sensor lattice",
        ));
    }
    if wanted("lab") {
        let run_args = RunArgs {
            config: PathBuf::from("configs/lab.toml"),
            out: std::env::temp_dir().join(format!("snwfc-bench-lab-{}", std::process::id())),
            quiet: true,
            max_memory: None,
            set: Vec::new(),
        };
        if run_args.config.is_file() {
            let (med, min) = time(reps.min(3), || super::lab::run(&run_args))?;
            let _ = std::fs::remove_dir_all(&run_args.out);
            rows.push(Row::ours(
                "lab_run (snwfc lab, configs/lab.toml)",
                med,
                min,
                reps.min(3),
                "closed loops for each phase step, noisy camera images",
            ));
        }
    }
    if wanted("scc") {
        let path = PathBuf::from("configs/scc-gpi.toml");
        if path.is_file() {
            use snwfc::super_nyquist::{run as scc_run, setup as scc_setup, NoProgress, SccConfig};
            let mut config: SccConfig = crate::config::load(&path)?;
            config.cache.enabled = false;
            // One calibration mode on one thread: the Lyot windows of the mode's perturbation
            // (propagation) and its I- at the dark-hole pixels by the exact linear response.
            {
                let s = scc_setup(&config)?;
                let ex = s.model.extractor(&s.control)?;
                let e0: Array2<num_complex::Complex64> = ndarray::Zip::from(&s.pupil)
                    .and(&s.plate)
                    .map_collect(|p, f| num_complex::Complex64::from_polar(*p, *f));
                let phi = s.modes.modes()[s.modes.len() / 2].phase_map(s.model.grid());
                let de = ndarray::Zip::from(&e0)
                    .and(&phi)
                    .map_collect(|e, p| e * num_complex::Complex64::new(0.0, 0.08 * p));
                let lr = scc::LinearResponse::new(&s.model, &ex, e0)?;
                let mut scratch = lr.make_scratch();
                let mode_reps = reps.max(20);
                // On a one-thread pool: the row times one mode, not the pool.
                let one_thread = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
                let (med, min) = one_thread.install(|| {
                    time(mode_reps, || {
                        std::hint::black_box(lr.response(&de, &mut scratch)?);
                        Ok(())
                    })
                })?;
                rows.push(Row::ours(
                    "scc_calibration_mode (one mode: propagation plus I-, 1 thread)",
                    med,
                    min,
                    mode_reps,
                    "two MFTs to the Lyot windows and a 270^2 cross-correlation by FFT",
                ));
            }
            let cold_reps = reps.clamp(1, 2);
            let mut calibration = Vec::new();
            let mut modes = 0;
            let (med, min) = time(cold_reps, || {
                let r = scc_run(&config, &NoProgress)?;
                calibration.push(r.summary.calibration_s * 1e3);
                modes = r.summary.modes;
                Ok(())
            })?;
            let stats = |v: &mut Vec<f64>| {
                v.sort_by(f64::total_cmp);
                (v[v.len() / 2], v[0])
            };
            let (cal_med, cal_min) = stats(&mut calibration);
            rows.push(Row::ours(
                &format!("scc_calibration (paper size, {modes} modes)"),
                cal_med,
                cal_min,
                cold_reps,
                "interaction matrix from the exact linear response, parallel over modes",
            ));
            rows.push(Row::ours(
                "scc_run_cold (whole snwfc scc, no cache)",
                med,
                min,
                cold_reps,
                "dominated by the calibration",
            ));
            let dir = std::env::temp_dir().join(format!("snwfc-bench-scc-{}", std::process::id()));
            config.cache.enabled = true;
            config.cache.dir = Some(dir.clone());
            scc_run(&config, &NoProgress)?; // fills the cache
            let (med, min) = time(reps.min(3), || {
                scc_run(&config, &NoProgress)?;
                Ok(())
            })?;
            // The correction step, repeated: one cached run of several iterations.
            let mut steps = config.clone();
            steps.control.iterations = reps.clamp(5, 20);
            let r = scc_run(&steps, &NoProgress)?;
            let mut correction: Vec<f64> =
                r.step_times.iter().map(|t| t.correction_s * 1e3).collect();
            let mut frame: Vec<f64> = r.step_times.iter().map(|t| t.frame_s * 1e3).collect();
            let (cor_med, cor_min) = stats(&mut correction);
            let (fr_med, fr_min) = stats(&mut frame);
            steps.control.precision = snwfc::coronagraph::FloatPrecision::F32;
            let r32 = scc_run(&steps, &NoProgress)?;
            let mut single: Vec<f64> = r32
                .step_times
                .iter()
                .map(|t| t.correction_s * 1e3)
                .collect();
            let (f32_med, f32_min) = stats(&mut single);
            let mb = (r.summary.modes * 2 * r.summary.dark_hole.pixels * 8) as f64 / 1e6;
            rows.push(Row::ours(
                "scc_correction_step (I- at the dark hole, least squares, DM command)",
                cor_med,
                cor_min,
                correction.len(),
                &format!(
                    "I- from the frame (506 paired-row FFTs of 1012, the side lobe's ~258 \
                     columns, inverse on its rows and the dark hole's columns), the {mb:.0} MB \
                     solution read once, the DM phase; excludes the simulated frame (scc_frame) \
                     and the science image"
                ),
            ));
            let _ = std::fs::remove_dir_all(&dir);
            rows.push(Row::ours(
                "scc_correction_step_f32 (the same, control.precision = \"f32\")",
                f32_med,
                f32_min,
                single.len(),
                &format!(
                    "the same step reading the solution in f32 ({:.0} MB)",
                    mb / 2.0
                ),
            ));
            rows.push(Row::ours(
                "scc_frame (simulated SCC image, hole open)",
                fr_med,
                fr_min,
                frame.len(),
                "the detector frame the step reads: about 1,300 FFTs of 1012 and |A|^2",
            ));
            rows.push(Row::ours(
                "scc_run_cached (whole snwfc scc, calibration cached)",
                med,
                min,
                reps.min(3),
                &format!("reading and checking the {mb:.0} MB cache, aberrations, images"),
            ));
        }
    }
    if wanted("null_table1") {
        let dir = std::env::temp_dir().join(format!("snwfc-bench-{}", std::process::id()));
        std::fs::create_dir_all(&dir)?;
        let cfg = dir.join("airy-ring.toml");
        std::fs::write(
            &cfg,
            toml::to_string(&snwfc::null::NullConfig::airy_ring())?,
        )?;
        let run_args = RunArgs {
            config: cfg,
            out: dir.join("out"),
            quiet: true,
            max_memory: None,
            set: Vec::new(),
        };
        let (med, min) = time(reps.min(5), || super::null::run(&run_args))?;
        let _ = std::fs::remove_dir_all(&dir);
        rows.push(Row::ours("null_table1_airy (end to end, images written)", med, min, reps.min(5), "grey pupil, 2 x 2048^2 images and 64 MiB of FITS; the scans cost microseconds per step"));
    }

    let comparison = if args.compare {
        compare::compare(args, &wanted, &rows)?
    } else {
        None
    };
    let report = Report {
        machine: machine(),
        rows,
        comparison,
    };
    println!(
        "snwfc bench: {} ({} cores, {} rayon threads), snwfc-rs {}",
        report.machine.cpu,
        report.machine.cores,
        report.machine.rayon_threads,
        report.machine.version
    );
    println!(
        "{:<58} {:>11} {:>11} {:>13} {:>7}",
        "row", "median ms", "min ms", "other ms", "ratio"
    );
    for r in &report.rows {
        println!(
            "{:<58} {:>11.2} {:>11.2} {:>13} {:>7}",
            r.name,
            r.median_ms,
            r.min_ms,
            r.other_median_ms
                .map(|v| format!("{v:.2}"))
                .unwrap_or_else(|| "-".into()),
            r.ratio
                .map(|v| format!("{v:.2}"))
                .unwrap_or_else(|| "-".into())
        );
        if let Some(c) = &report.comparison {
            compare::print_matches(c, compare::row_key(&r.name));
        }
    }
    if let Some(c) = &report.comparison {
        compare::print_unmatched(c, &report.rows);
    }
    super::create_out_dir(&args.out)?;
    crate::output::write_json(&args.out.join("bench.json"), &report)?;
    Ok(())
}
