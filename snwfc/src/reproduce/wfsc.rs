//! Section 3's closed loop with each estimator and controller of the one correction loop
//! ([`VARIANTS`]): the SCC's `I-` with the least squares on its interaction matrix (the
//! paper's), the same with the reference's response frozen, the perfect estimator with the
//! same least squares (the floor of the controller and the DM basis), and pair-wise probing
//! with EFC on the model's Jacobian ([`crate::super_nyquist::probing`],
//! `configs/scc-pwp.toml`), with a fixed and a re-linearised Jacobian; at the paper's size
//! over [`ITERATIONS`] iterations, noise-free, the calibration and the model knowing the
//! static part of the aberrations (`control.calibration = "static"`), the DM flat at the
//! start; seeds 1-4 (the fast run: seed 1's [`FAST`] variants). Two probing variants run seed 1
//! only: the condition bound at 100, and the exact model (what the estimate's model error
//! costs). The README table `wfsc`.

use super::markdown::{fixed, sci, Table};
use super::record;
use super::step;
use crate::super_nyquist::{
    self, CalibrationModel, FieldEstimator, NoProgress, ReferenceResponse, SccConfig, SccSummary,
};
use crate::{Progress, Result};
use serde::Serialize;
use std::path::Path;

/// The iterations of every run.
pub const ITERATIONS: usize = 10;

/// The seeds of the full run (the fast run: the first, with the [`FAST`] variants).
pub const SEEDS: [u64; 4] = [1, 2, 3, 4];

/// The iterations the table prints.
pub const PRINTED: [usize; 4] = [0, 1, 3, 10];

/// One estimator and controller of the table, with its options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Variant {
    /// The name the record keeps.
    pub name: &'static str,
    /// The estimator (and so the controller: the SCC's least squares for `scc` and `perfect`,
    /// EFC for `pwp`).
    pub estimator: FieldEstimator,
    /// The SCC's interaction matrix without the reference's change
    /// (`control.reference_response = "frozen"`).
    pub frozen_reference: bool,
    /// Re-linearised around the current DM before every iteration after the first
    /// (`control.recalibrate`).
    pub recalibrate: bool,
    /// Pair-wise probing's condition bound (`probing.max_condition`; `None`: the default).
    pub max_condition: Option<f64>,
    /// What the calibration and the model know (`control.calibration`).
    pub model: CalibrationModel,
    /// How many of [`SEEDS`] it runs (the first ones).
    pub seeds: usize,
    /// The table's description, and what the model knows.
    pub describe: (&'static str, &'static str),
}

/// The variants, in table order.
pub const VARIANTS: [Variant; 7] = [
    Variant {
        name: "scc",
        estimator: FieldEstimator::Scc,
        frozen_reference: false,
        recalibrate: false,
        max_condition: None,
        model: CalibrationModel::Static,
        seeds: SEEDS.len(),
        describe: (
            "SCC I- (eq. 1-3), least squares on its interaction matrix",
            "static part (calibration)",
        ),
    },
    Variant {
        name: "scc-frozen",
        estimator: FieldEstimator::Scc,
        frozen_reference: true,
        recalibrate: false,
        max_condition: None,
        model: CalibrationModel::Static,
        seeds: SEEDS.len(),
        describe: (
            "SCC I-, least squares, the reference's response frozen",
            "static part (calibration)",
        ),
    },
    Variant {
        name: "perfect",
        estimator: FieldEstimator::Perfect,
        frozen_reference: false,
        recalibrate: false,
        max_condition: None,
        model: CalibrationModel::Static,
        seeds: SEEDS.len(),
        describe: (
            "true field, least squares on its interaction matrix",
            "static part (calibration)",
        ),
    },
    Variant {
        name: "pwp",
        estimator: FieldEstimator::Pwp,
        frozen_reference: false,
        recalibrate: false,
        max_condition: None,
        model: CalibrationModel::Static,
        seeds: SEEDS.len(),
        describe: (
            "pair-wise probing (3 sinc pairs), EFC on the model's Jacobian",
            "static part (probe fields, Jacobian)",
        ),
    },
    Variant {
        name: "pwp-relinearised",
        estimator: FieldEstimator::Pwp,
        frozen_reference: false,
        recalibrate: true,
        max_condition: None,
        model: CalibrationModel::Static,
        seeds: SEEDS.len(),
        describe: (
            "pair-wise probing, EFC re-linearised every iteration",
            "static part (probe fields, Jacobian)",
        ),
    },
    Variant {
        name: "pwp-condition-100",
        estimator: FieldEstimator::Pwp,
        frozen_reference: false,
        recalibrate: false,
        max_condition: Some(100.0),
        model: CalibrationModel::Static,
        seeds: 1,
        describe: (
            "pair-wise probing, EFC, probing.max_condition = 100",
            "static part (probe fields, Jacobian)",
        ),
    },
    Variant {
        name: "pwp-exact-model",
        estimator: FieldEstimator::Pwp,
        frozen_reference: false,
        recalibrate: false,
        max_condition: None,
        model: CalibrationModel::Full,
        seeds: 1,
        describe: (
            "pair-wise probing, EFC",
            "the truth (control.calibration = \"full\")",
        ),
    },
];

/// The variants of the fast run (the first seed only).
pub const FAST: [&str; 3] = ["scc", "perfect", "pwp"];

/// One run of the table.
#[derive(Debug, Clone, Serialize)]
pub struct WfscRun {
    /// The variant ([`Variant::name`]).
    pub variant: String,
    /// The aberrations' seed.
    pub seed: u64,
    /// The run's summary.
    pub summary: SccSummary,
}

/// The section's runs: the fast run's first (seed 1, [`FAST`]), then the rest of seed 1, then
/// seeds 2-4 of the variants that run them, each in [`VARIANTS`] order.
#[derive(Debug, Clone, Serialize)]
pub struct Wfsc {
    /// The runs.
    pub runs: Vec<WfscRun>,
}

/// The `(variant, seed)` runs of the full or the fast run, in record order.
fn cases(fast: bool) -> Vec<(Variant, u64)> {
    let in_fast = |v: &Variant| FAST.contains(&v.name);
    let mut cases: Vec<(Variant, u64)> = VARIANTS
        .iter()
        .filter(|v| in_fast(v))
        .map(|v| (*v, SEEDS[0]))
        .collect();
    if !fast {
        let rest = VARIANTS.iter().filter(|v| !in_fast(v));
        cases.extend(rest.map(|v| (*v, SEEDS[0])));
        for (k, &seed) in SEEDS.iter().enumerate().skip(1) {
            cases.extend(VARIANTS.iter().filter(|v| v.seeds > k).map(|v| (*v, seed)));
        }
    }
    cases
}

/// The number of runs of [`run`].
pub fn step_count(fast: bool) -> usize {
    cases(fast).len()
}

/// The paper's configuration of `variant` at `seed` over [`ITERATIONS`] iterations
/// ([`SccConfig::pair_wise_probing`] for pair-wise probing), the SCC's calibration cached in
/// `cache`.
pub fn config(variant: &Variant, seed: u64, cache: &Path) -> SccConfig {
    let mut c = match variant.estimator {
        FieldEstimator::Pwp => SccConfig::pair_wise_probing(),
        FieldEstimator::Scc | FieldEstimator::Perfect => SccConfig {
            field_estimator: variant.estimator,
            ..SccConfig::default()
        },
    };
    if variant.frozen_reference {
        c.control.reference_response = ReferenceResponse::Frozen;
    }
    c.control.recalibrate = variant.recalibrate;
    c.control.calibration = variant.model;
    if let (Some(bound), Some(probing)) = (variant.max_condition, c.probing.as_mut()) {
        probing.max_condition = bound;
    }
    c.aberrations.seed = seed;
    c.control.iterations = ITERATIONS;
    c.cache.enabled = true;
    c.cache.dir = Some(cache.to_path_buf());
    c
}

/// Runs every case of the full or the fast run.
pub fn run(fast: bool, cache: &Path, progress: &dyn Progress) -> Result<Wfsc> {
    let mut runs = Vec::new();
    for (variant, seed) in cases(fast) {
        let what = format!("loop, {}, seed {seed}", variant.name);
        let summary = step(progress, &what, || {
            Ok(super_nyquist::run(&config(&variant, seed, cache), &NoProgress)?.summary)
        })?;
        runs.push(WfscRun {
            variant: variant.name.into(),
            seed,
            summary,
        });
    }
    Ok(Wfsc { runs })
}

/// The README table `wfsc`.
pub fn table(w: &Wfsc) -> Table {
    table_from_record(&record::of(w))
}

/// [`table`] from a saved reproduction.
pub fn table_from_record(w: &record::Wfsc) -> Table {
    let mut t = Table::new(
        "wfsc",
        "estimator, controller | model knows | seed | iteration 0 | 1 | 3 | 10 | best (iteration) | DM stroke after 10, nm rms surface | pixels unestimated at 10",
        3,
    );
    // Rows by variant, then seed.
    let mut runs: Vec<&record::WfscRun> = w.runs.iter().collect();
    let order = |name: &str| VARIANTS.iter().position(|v| v.name == name);
    runs.sort_by_key(|r| (order(&r.variant), r.seed));
    for r in runs {
        let Some(variant) = order(&r.variant).map(|i| VARIANTS[i]) else {
            continue;
        };
        let (what, knows) = variant.describe;
        // The record's iterations are in order from 0.
        let contrasts: Vec<f64> = r.summary.iterations.iter().map(|i| i.contrast).collect();
        let at = |k: usize| contrasts.get(k).copied().unwrap_or(f64::NAN);
        let best = contrasts
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1));
        let mut row = vec![what.to_string(), knows.to_string(), r.seed.to_string()];
        row.extend(PRINTED.iter().map(|&k| sci(at(k), 2)));
        row.push(best.map_or("-".into(), |(k, c)| format!("{} ({k})", sci(*c, 2))));
        row.push(fixed(r.summary.cost.dm_stroke_rms_nm_surface, 2));
        row.push(match &r.summary.probing {
            Some(p) => format!(
                "{} of {}",
                p.unestimated_pixels.last().copied().unwrap_or(0),
                p.pixels
            ),
            None => "-".into(),
        });
        t.push(row);
    }
    t
}
