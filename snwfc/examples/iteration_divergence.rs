//! Why the iterations of section 3 diverge (README, error budget): the default
//! configuration's loop, three iterations, instrumented per iteration
//! ([`snwfc::super_nyquist::iteration_diagnosis`]): the SCC estimate's error against the true
//! field, the least squares' predicted and actual residual, the step's nonlinearity and the
//! error of the interaction matrix's linearisation point, the command's norm, its share on the
//! damped eigenvectors of `R^T R` and its stroke, for the SCC and the perfect estimator,
//! recalibrated around the current DM and not.
//!
//! `cargo run --release -p snwfc --example iteration_divergence -- [SEEDS] [VARIANT...]`:
//! `SEEDS` like `1` or `1,2` (default 1); a `VARIANT` is `key=value[;key=value]` of
//! `estimator` (`scc`, `perfect`), `recalibrate` (`true`, `false`), `gain`, `alpha` (the
//! Tikhonov parameter), `weighting` (`none`, `reference`), `reference` (`full`, `frozen`: the
//! SCC's interaction matrix without the reference's change), `iterations`, `calibration` (`static`, `full`, `unaberrated`); the
//! default variants are the SCC and the perfect estimator recalibrated and the SCC not
//! recalibrated. Each recalibrated iteration is one calibration (about 10-20 s on 2 cores).

use snwfc::super_nyquist::iteration_diagnosis::diagnose;
use snwfc::super_nyquist::{
    CalibrationModel, FieldEstimator, NoProgress, ReferenceResponse, SccConfig, Weighting,
};

fn variant(spec: &str, seed: u64) -> Result<SccConfig, String> {
    let mut c = SccConfig::default();
    c.cache.enabled = false;
    c.aberrations.seed = seed;
    c.control.iterations = 3;
    c.control.recalibrate = true;
    for kv in spec.split(';').filter(|s| !s.is_empty()) {
        let (k, v) = kv.split_once('=').ok_or(format!("{kv}: not key=value"))?;
        let bad = |_| format!("{k}={v}: bad value");
        match k {
            "estimator" => {
                c.field_estimator = match v {
                    "scc" => FieldEstimator::Scc,
                    "perfect" => FieldEstimator::Perfect,
                    _ => return Err(format!("estimator={v}: scc or perfect")),
                }
            }
            "reference" => {
                c.control.reference_response = match v {
                    "full" => ReferenceResponse::Full,
                    "frozen" => ReferenceResponse::Frozen,
                    _ => return Err(format!("reference={v}: full or frozen")),
                }
            }
            "weighting" => {
                c.control.weighting = match v {
                    "none" => Weighting::None,
                    "reference" => Weighting::Reference,
                    _ => return Err(format!("weighting={v}: none or reference")),
                }
            }
            "recalibrate" => c.control.recalibrate = v.parse().map_err(|_| bad(()))?,
            "gain" => c.control.gain = v.parse().map_err(|_| bad(()))?,
            "alpha" => c.control.regularisation_parameter = v.parse().map_err(|_| bad(()))?,
            "iterations" => c.control.iterations = v.parse().map_err(|_| bad(()))?,
            "calibration" => {
                c.control.calibration = match v {
                    "static" => CalibrationModel::Static,
                    "full" => CalibrationModel::Full,
                    "unaberrated" => CalibrationModel::Unaberrated,
                    _ => return Err(format!("calibration={v}: static, full or unaberrated")),
                }
            }
            _ => return Err(format!("{k}: unknown key")),
        }
    }
    c.validate().map_err(|e| e.to_string())?;
    Ok(c)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let seeds: Vec<u64> = match args.first() {
        Some(a) => match a.split(',').map(str::parse).collect() {
            Ok(s) => s,
            Err(_) => {
                eprintln!("SEEDS: comma-separated integers, e.g. 1,2 (got {a})");
                std::process::exit(2);
            }
        },
        None => vec![1],
    };
    let mut variants: Vec<String> = args.iter().skip(1).cloned().collect();
    if variants.is_empty() {
        variants = vec![
            "estimator=scc".into(),
            "estimator=perfect".into(),
            "estimator=scc;recalibrate=false".into(),
        ];
    }
    for seed in &seeds {
        for v in &variants {
            let c = match variant(v, *seed) {
                Ok(c) => c,
                Err(e) => {
                    eprintln!("{e}");
                    std::process::exit(2);
                }
            };
            let t = std::time::Instant::now();
            let d = match diagnose(&c, &NoProgress) {
                Ok(d) => d,
                Err(e) => {
                    eprintln!("{e}");
                    std::process::exit(1);
                }
            };
            println!(
                "\nseed {seed}, {v} (gain {}, alpha {:e}, {:.0} s)\n",
                c.control.gain,
                c.control.regularisation_parameter,
                t.elapsed().as_secs_f64()
            );
            println!(
                "| it | contrast before -> after | sub-Nyquist after | I- error | \
                 predicted / actual residual | field residual | reference change | nonlinearity | linearisation point | \
                 abs(c) | damped / weak share | increment / DM rms (nm surface) |"
            );
            println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
            for i in &d {
                println!(
                    "| {} | {:.2e} -> {:.2e} | {:.2e} | {:.4} | {:.3} / {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | \
                     {:.1} | {:.3} / {:.3} | {:.1} / {:.1} |",
                    i.iteration,
                    i.contrast_before,
                    i.contrast_after,
                    i.sub_nyquist_after,
                    i.estimate_error,
                    i.predicted_residual,
                    i.actual_residual,
                    i.field_residual,
                    i.reference_change,
                    i.nonlinearity,
                    i.linearisation_point_error,
                    i.coefficient_norm,
                    i.damped_share,
                    i.weak_share,
                    i.increment_rms_nm,
                    i.dm_rms_nm
                );
            }
        }
    }
}
