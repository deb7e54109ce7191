//! Super-Nyquist wavefront control with the SCC (section 3, Fig. 6): the default configuration
//! ([`SccConfig::default`], what `configs/scc-gpi.toml` describes) for aberration seeds 1-4
//! under both regularisations, each calibration model over seeds 1-8 (mean and standard
//! deviation of the raw contrasts, the corrected one and both gains), the cost of the control,
//! the geometry the default implies (modes, dark-hole pixels, reference hole, side lobe), and
//! the variants the README's "why ours differ" and "beyond the paper" paragraphs quote, each
//! the default with one thing changed.

use super::markdown::{fixed, sci, Table};
use super::record;
use super::step;
use crate::super_nyquist::{self, CalibrationModel, NoProgress, SccConfig, SccSummary};
use crate::{Progress, Result};
use serde::Serialize;
use std::path::Path;

/// The aberration seeds of the per-seed table (both regularisations); the fast run has the
/// first.
pub const SEEDS: [u64; 4] = [1, 2, 3, 4];

/// The aberration seeds of the calibration models' table (the fast run has the first: the
/// variants table's model rows, no models table).
pub const MODEL_SEEDS: [u64; 8] = [1, 2, 3, 4, 5, 6, 7, 8];

/// The calibration models in the table's order.
pub const MODELS: [CalibrationModel; 3] = [
    CalibrationModel::Unaberrated,
    CalibrationModel::Static,
    CalibrationModel::Full,
];

/// Gerard's truncated pseudo-inverse: rcond of `R^T R`.
pub const TRUNCATED_RCOND: f64 = 1e-4;

/// One SCC run: a name, its config and its whole summary.
#[derive(Debug, Clone, Serialize)]
pub struct SccCase {
    /// What the run is (`seed 1`, `seed 1, truncated pinv`, a variant's description).
    pub name: String,
    /// The configuration.
    pub config: SccConfig,
    /// The run's `summary.json`.
    pub summary: SccSummary,
}

/// The SCC runs.
#[derive(Debug, Clone, Serialize)]
pub struct SccTable {
    /// Per seed: the default (Tikhonov) run.
    pub seeds: Vec<SccCase>,
    /// Per seed: the truncated-pinv run.
    pub truncated: Vec<SccCase>,
    /// The variants of seed 1.
    pub variants: Vec<SccCase>,
    /// Per calibration model ([`MODELS`]): its runs over [`MODEL_SEEDS`] (seed 1 alone in the
    /// fast run).
    pub models: Vec<Vec<SccCase>>,
    /// Whether this is the fast subset: seed 1 alone, so the tables over seeds are left out.
    pub fast: bool,
}

fn case(
    name: String,
    mut config: SccConfig,
    cache: &Path,
    progress: &dyn Progress,
) -> Result<SccCase> {
    config.cache.enabled = true;
    config.cache.dir = Some(cache.to_path_buf());
    let summary = step(progress, &format!("SCC, {name}"), || {
        Ok(super_nyquist::run(&config, &NoProgress)?.summary)
    })?;
    // The cache folder is the reproduction's, not part of the configuration a user reruns.
    config.cache.dir = None;
    Ok(SccCase {
        name,
        config,
        summary,
    })
}

fn seed(s: u64) -> SccConfig {
    let mut c = SccConfig::default();
    c.aberrations.seed = s;
    c
}

/// One variant's change to the default configuration.
type Edit = fn(&mut SccConfig);

/// The variants of the default configuration (seed 1) that the README quotes (the calibration
/// models' seed-1 runs come first in the table, from [`SccTable::models`]).
pub fn variants() -> Vec<(&'static str, SccConfig)> {
    let edits: [(&'static str, Edit); 7] = [
        ("normalised to the unaberrated, plate-free peak", |c| {
            c.normalisation = crate::super_nyquist::Normalisation::Unaberrated;
        }),
        ("reference hole at 45 deg (no side-lobe wrap)", |c| {
            c.reference_hole.angle_deg = 45.0;
        }),
        ("no plate: sub-Nyquist half dark hole, 40 nm", |c| {
            c.phase_plate.enabled = false;
        }),
        ("no plate: sub-Nyquist half dark hole, 10 nm", |c| {
            c.phase_plate.enabled = false;
            c.aberrations.phase_rms_nm = 10.0;
        }),
        ("3 iterations, no recalibration", |c| {
            c.control.iterations = 3
        }),
        ("3 iterations, recalibrated around the current DM", |c| {
            c.control.iterations = 3;
            c.control.recalibrate = true;
        }),
        ("photon noise, 1e9 photons in the peak", |c| {
            c.photon_noise.enabled = true;
            c.photon_noise.peak_photons = 1e9;
        }),
    ];
    edits
        .into_iter()
        .map(|(name, edit)| {
            let mut c = SccConfig::default();
            edit(&mut c);
            (name, c)
        })
        .collect()
}

/// The number of SCC runs [`run`] makes: the seeds under both regularisations (the default
/// model's come from the models' table in the full run), the models over [`MODEL_SEEDS`] and
/// the variants.
pub fn run_count(fast: bool) -> usize {
    let (models, seeds) = if fast {
        (MODELS.len(), 1)
    } else {
        (MODELS.len() * MODEL_SEEDS.len(), SEEDS.len())
    };
    models + seeds + variants().len()
}

/// Runs the calibration models and the seeds under both regularisations (the first seed only
/// when `fast`) and the variants; calibrations are cached in `cache` and reused where they
/// coincide.
pub fn run(fast: bool, cache: &Path, progress: &dyn Progress) -> Result<SccTable> {
    let seeds: &[u64] = if fast { &SEEDS[..1] } else { &SEEDS };
    let model_seeds: &[u64] = if fast {
        &MODEL_SEEDS[..1]
    } else {
        &MODEL_SEEDS
    };
    let mut t = SccTable {
        seeds: Vec::new(),
        truncated: Vec::new(),
        variants: Vec::new(),
        models: Vec::new(),
        fast,
    };
    // Model (a)'s calibration is seed-free: one calibration for its eight runs.
    for model in MODELS {
        let mut runs = Vec::new();
        for &s in model_seeds {
            let mut c = seed(s);
            c.control.calibration = model;
            runs.push(case(
                format!("seed {s}, {} calibration", model.name()),
                c,
                cache,
                progress,
            )?);
        }
        t.models.push(runs);
    }
    let default = MODELS
        .iter()
        .position(|m| *m == SccConfig::default().control.calibration);
    for (i, &s) in seeds.iter().enumerate() {
        // The default model's runs of the models' table are the per-seed table's.
        match default.and_then(|d| t.models.get(d)).and_then(|r| r.get(i)) {
            Some(run) if run.config == seed(s) => t.seeds.push(SccCase {
                name: format!("seed {s}"),
                ..run.clone()
            }),
            _ => t
                .seeds
                .push(case(format!("seed {s}"), seed(s), cache, progress)?),
        }
        let mut c = seed(s);
        c.control.regularisation = crate::super_nyquist::RegularisationChoice::Truncated;
        c.control.regularisation_parameter = TRUNCATED_RCOND;
        t.truncated.push(case(
            format!("seed {s}, truncated pinv"),
            c,
            cache,
            progress,
        )?);
    }
    for (name, c) in variants() {
        t.variants.push(case(name.into(), c, cache, progress)?);
    }
    Ok(t)
}

/// The per-seed table (default calibration model), with the paper's row: the paper's raw
/// 7.3e-7 is the image without the plate, so its gain compares with the gain without it.
pub fn seeds_table(t: &SccTable) -> Table {
    seeds_table_from_record(&record::of(t))
}

/// [`seeds_table`] from a saved reproduction.
pub fn seeds_table_from_record(t: &record::Scc) -> Table {
    let mut tab = Table::new(
        "scc",
        "seed | raw (plate in) | raw, same region without the plate | \
         corrected | gain (plate in) | gain without the plate (the paper's) | \
         gain (plate in), truncated pinv",
        1,
    );
    for (a, b) in t.seeds.iter().zip(&t.truncated) {
        let s = &a.summary;
        tab.push(vec![
            a.config.aberrations.seed.to_string(),
            sci(s.raw_contrast, 2),
            sci(s.raw_contrast_without_plate, 2),
            sci(s.corrected_contrast, 2),
            fixed(s.gain, 2),
            fixed(s.gain_without_plate, 2),
            fixed(b.summary.gain, 2),
        ]);
    }
    if t.seeds.len() > 1 {
        let range = |g: &dyn Fn(&record::SccSummary) -> f64| {
            let (lo, hi) = t
                .seeds
                .iter()
                .map(|c| g(&c.summary))
                .fold((f64::INFINITY, 0.0f64), |(l, h), g| (l.min(g), h.max(g)));
            format!("{}-{}", fixed(lo, 2), fixed(hi, 2))
        };
        tab.push(vec![
            format!("{} seeds", t.seeds.len()),
            "".into(),
            "".into(),
            "".into(),
            range(&|s| s.gain),
            range(&|s| s.gain_without_plate),
            "".into(),
        ]);
    }
    tab.push(vec![
        "paper".into(),
        "".into(),
        "7.3e-7".into(),
        "1.6e-7".into(),
        "".into(),
        "about 5".into(),
        "".into(),
    ]);
    tab
}

/// Mean and sample standard deviation (`n - 1`) of `v`.
pub fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (mean, var.sqrt())
}

/// `mean ± sd` of `f` over `runs`, each printed by `print`.
fn spread(
    runs: &[record::SccCase],
    f: impl Fn(&record::SccSummary) -> f64,
    print: impl Fn(f64) -> String,
) -> String {
    let v: Vec<f64> = runs.iter().map(|c| f(&c.summary)).collect();
    let (m, sd) = mean_sd(&v);
    if v.len() == 1 {
        return print(m);
    }
    format!("{} ± {}", print(m), print(sd))
}

/// The calibration models' table (full run; empty in the fast one): mean ± sample sd over
/// [`MODEL_SEEDS`].
pub fn models_table(t: &SccTable) -> Table {
    models_table_from_record(&record::of(t))
}

/// [`models_table`] from a saved reproduction.
pub fn models_table_from_record(t: &record::Scc) -> Table {
    let mut tab = Table::new(
        "scc-models",
        "calibration model (seeds 1-8, mean ± sd) | raw (plate in) | raw without the plate | \
         corrected | corrected / 1.6e-7 | gain (plate in) | gain without the plate (the paper's)",
        1,
    );
    if t.fast {
        return tab;
    }
    let c2 = |x: f64| sci(x, 2);
    let f2 = |x: f64| fixed(x, 2);
    for (model, runs) in MODELS.iter().zip(&t.models) {
        let Some(first) = runs.first() else { continue };
        let name = match model {
            CalibrationModel::Unaberrated => "(a) unaberrated".to_string(),
            CalibrationModel::Static => format!(
                "(b) static part, static_fraction = {} (default)",
                first.config.control.static_fraction
            ),
            CalibrationModel::Full => "(c) full target screen (upper bound)".to_string(),
        };
        tab.push(vec![
            name,
            spread(runs, |s| s.raw_contrast, c2),
            spread(runs, |s| s.raw_contrast_without_plate, c2),
            spread(runs, |s| s.corrected_contrast, c2),
            spread(runs, |s| s.corrected_over_paper, f2),
            spread(runs, |s| s.gain, f2),
            spread(runs, |s| s.gain_without_plate, f2),
        ]);
    }
    if !tab.rows.is_empty() {
        tab.push(vec![
            "paper".into(),
            "".into(),
            "7.3e-7".into(),
            "1.6e-7".into(),
            "1".into(),
            "".into(),
            "about 5".into(),
        ]);
    }
    tab
}

/// The cost of super-Nyquist control and the normalisation: seed 1 of the default model, and
/// (full run) mean ± sd over the default model's [`MODEL_SEEDS`].
pub fn cost_table(t: &SccTable) -> Table {
    cost_table_from_record(&record::of(t))
}

/// [`cost_table`] from a saved reproduction.
pub fn cost_table_from_record(t: &record::Scc) -> Table {
    let mut tab = Table::new(
        "scc-cost",
        "default calibration | sub-Nyquist contrast before -> after | \
         DM stroke rms / peak (nm of surface) | phase rms in the DM band after the Zernikes (nm) | \
         normalisation: initial / unaberrated peak",
        1,
    );
    let c2 = |x: f64| sci(x, 2);
    let f1 = |x: f64| fixed(x, 1);
    let f4 = |x: f64| fixed(x, 4);
    let mut row = |name: String, runs: &[record::SccCase]| {
        tab.push(vec![
            name,
            format!(
                "{} -> {}",
                spread(runs, |s| s.cost.sub_nyquist_before, c2),
                spread(runs, |s| s.cost.sub_nyquist_after, c2)
            ),
            format!(
                "{} / {}",
                spread(runs, |s| s.cost.dm_stroke_rms_nm_surface, f1),
                spread(runs, |s| s.cost.dm_stroke_peak_nm_surface, f1)
            ),
            spread(runs, |s| s.cost.aberration_band_rms_nm, f1),
            spread(runs, |s| s.normalisation.initial_over_unaberrated, f4),
        ]);
    };
    if let Some(first) = t.seeds.first() {
        row("seed 1".into(), std::slice::from_ref(first));
    }
    let default = SccConfig::default().control.calibration;
    if let Some(runs) = MODELS
        .iter()
        .position(|m| *m == default)
        .and_then(|i| t.models.get(i))
        .filter(|_| !t.fast)
    {
        row(format!("seeds 1-{}, mean ± sd", runs.len()), runs);
    }
    tab
}

/// The second zero of J1, over pi: the second dark ring of an Airy pattern in lambda/D.
fn second_dark_ring() -> f64 {
    let (mut a, mut b) = (6.5, 7.5);
    for _ in 0..60 {
        let m = 0.5 * (a + b);
        if optics_core::bessel::j1(a) * optics_core::bessel::j1(m) <= 0.0 {
            b = m;
        } else {
            a = m;
        }
    }
    0.5 * (a + b) / std::f64::consts::PI
}

/// The geometry of the default configuration (from seed 1's run).
pub fn geometry_table(t: &SccTable) -> Table {
    geometry_table_from_record(&record::of(t))
}

/// [`geometry_table`] from a saved reproduction.
pub fn geometry_table_from_record(t: &record::Scc) -> Table {
    let mut tab = Table::new("scc-geometry", "quantity | value", 1);
    let Some(first) = t.seeds.first() else {
        return tab;
    };
    let s = &first.summary;
    let mut row = |q: &str, v: String| tab.push(vec![q.into(), v]);
    row(
        "DM modes (sine and cosine; copies within the spot exclusion dropped)",
        s.modes.to_string(),
    );
    row(
        "control pixels / scored pixels",
        format!("{} / {}", s.dark_hole.pixels, s.dark_hole.scored_pixels),
    );
    row(
        "control region x / y (lambda/D)",
        format!(
            "{} to {} / {} to {}",
            fixed(s.dark_hole.x_range_lambda_d.0, 1),
            fixed(s.dark_hole.x_range_lambda_d.1, 1),
            fixed(s.dark_hole.y_range_lambda_d.0, 1),
            fixed(s.dark_hole.y_range_lambda_d.1, 1)
        ),
    );
    row("plate cpa", fixed(s.plate_cpa, 1));
    row(
        "reference hole separation / diameter (D)",
        format!(
            "{} / {}",
            fixed(s.reference_hole.separation_d, 2),
            fixed(s.reference_hole.diameter_d, 4)
        ),
    );
    row(
        "reference PSF's second null (lambda/D)",
        fixed(second_dark_ring() / s.reference_hole.diameter_d, 1),
    );
    row(
        "side lobe radius / reach / sampled limit (D)",
        format!(
            "{} / {} / {}",
            fixed(s.sideband.lobe_radius_d, 3),
            fixed(s.sideband.reach_d, 3),
            fixed(s.sideband.limit_d, 3)
        ),
    );
    row(
        "sampling that avoids the wrap (px per lambda/D)",
        fixed(2.0 * s.sideband.reach_d, 2),
    );
    row("modes kept by the regularisation", s.modes_kept.to_string());
    tab
}

/// The variants table (full run).
pub fn variants_table(t: &SccTable) -> Table {
    variants_table_from_record(&record::of(t))
}

/// [`variants_table`] from a saved reproduction.
pub fn variants_table_from_record(t: &record::Scc) -> Table {
    let mut tab = Table::new(
        "scc-variants",
        "seed 1, default but | raw | corrected | gain | contrast per iteration",
        1,
    );
    // The calibration models other than the default, seed 1 (from the models' table).
    let default = SccConfig::default().control.calibration;
    let models = MODELS.iter().zip(&t.models).filter(|(m, _)| **m != default);
    let model_rows = models.filter_map(|(m, runs)| {
        let first = runs.first()?;
        let name = match m {
            CalibrationModel::Full => "calibrated around the full target (upper bound)".into(),
            m => format!("calibrated around the {} field", m.name()),
        };
        Some(record::SccCase {
            name,
            ..first.clone()
        })
    });
    let rows: Vec<record::SccCase> = model_rows.chain(t.variants.iter().cloned()).collect();
    for v in &rows {
        let s = &v.summary;
        tab.push(vec![
            v.name.clone(),
            sci(s.raw_contrast, 2),
            sci(s.corrected_contrast, 2),
            fixed(s.gain, 2),
            s.iterations
                .iter()
                .map(|i| sci(i.contrast, 2))
                .collect::<Vec<_>>()
                .join(" -> "),
        ]);
    }
    tab
}
