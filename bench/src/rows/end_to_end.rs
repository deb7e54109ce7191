//! Whole runs of the `snwfc` program, as a user runs them (process start, config, run, every
//! output file written): `snwfc lab` on `configs/lab.toml` (section 2.3) and `snwfc null` on the
//! Table 1 Airy-ring case (section 2.1-2.2).

use super::Plan;
use crate::report::Row;
use crate::timing::time;
use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};

/// `snwfc` in the folder of this program (`target/release` holds both after
/// `cargo build --release --workspace`).
pub fn snwfc_beside_this_program() -> Result<PathBuf> {
    let me = std::env::current_exe().context("cannot locate the snwfc-bench program")?;
    Ok(me.with_file_name(format!("snwfc{}", std::env::consts::EXE_SUFFIX)))
}

/// Whether the `snwfc` program is there; says in one line how to get it when it is not.
fn have_snwfc(plan: &Plan, row: &str) -> bool {
    let there = plan.snwfc.is_file();
    if !there {
        println!(
            "{row} skipped: {} not found (cargo build --release -p apps, or --snwfc PATH)",
            plan.snwfc.display()
        );
    }
    there
}

/// Runs `snwfc <sub> --quiet --config <config> --out <out>`; a failed run is an error with its
/// stderr.
fn run_snwfc(snwfc: &Path, sub: &str, config: &Path, out: &Path) -> Result<()> {
    let o = std::process::Command::new(snwfc)
        .args([sub, "--quiet", "--config"])
        .arg(config)
        .arg("--out")
        .arg(out)
        .output()
        .with_context(|| format!("cannot run {}", snwfc.display()))?;
    if !o.status.success() {
        bail!(
            "snwfc {sub} failed ({}): {}",
            o.status,
            String::from_utf8_lossy(&o.stderr).trim()
        );
    }
    Ok(())
}

/// `lab_run`: `snwfc lab` on `configs/lab.toml` (run from the repository root).
pub fn lab_row(plan: &Plan, rows: &mut Vec<Row>) -> Result<()> {
    let config = PathBuf::from("configs/lab.toml");
    if !(plan.wanted)("lab") || !config.is_file() || !have_snwfc(plan, "lab_run") {
        return Ok(());
    }
    let reps = plan.repeats.min(3);
    let out = std::env::temp_dir().join(format!("snwfc-bench-lab-{}", std::process::id()));
    let t = time(reps, || run_snwfc(plan.snwfc, "lab", &config, &out));
    let _ = std::fs::remove_dir_all(&out);
    rows.push(Row::ours(
        "lab_run (snwfc lab, configs/lab.toml)",
        t?,
        reps,
        "closed loops for each phase step, noisy camera images; the whole snwfc process",
    ));
    Ok(())
}

/// `null_table1_airy`: `snwfc null` on [`snwfc::null::NullConfig::airy_ring`].
pub fn null_row(plan: &Plan, rows: &mut Vec<Row>) -> Result<()> {
    if !(plan.wanted)("null_table1") || !have_snwfc(plan, "null_table1_airy") {
        return Ok(());
    }
    let dir = std::env::temp_dir().join(format!("snwfc-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let config = dir.join("airy-ring.toml");
    let text = toml::to_string(&snwfc::null::NullConfig::airy_ring())?;
    std::fs::write(&config, text).with_context(|| format!("cannot write {}", config.display()))?;
    let reps = plan.repeats.min(5);
    let t = time(reps, || {
        run_snwfc(plan.snwfc, "null", &config, &dir.join("out"))
    });
    let _ = std::fs::remove_dir_all(&dir);
    rows.push(Row::ours(
        "null_table1_airy (end to end, images written)",
        t?,
        reps,
        "grey pupil, 2 x 2048^2 images and 64 MiB of FITS, the whole snwfc process; the scans \
         cost microseconds per step",
    ));
    Ok(())
}
