//! `snwfc-bench`: the performance report of snwfc-rs, a tool of the repository (not published,
//! not part of the `snwfc` program). One row per hot path: median and minimum wall time over
//! repeated runs, and, where a comparison tool is available in the same run (FFTW through
//! `bench/fftw.sh`, numpy / pyFFTW / HCIPy through `bench/compare/`), its time and the ratio.
//! Writes a terminal table and `bench.json` with the machine (cores, CPU model) and versions.
//! Speed is measured here and in the criterion benches, never in tests.
//!
//! Run from the repository root (the SCC and lab rows read `configs/`):
//!
//! ```text
//! cargo build --release --workspace
//! target/release/snwfc-bench --only scc --repeats 3
//! ```
//!
//! Bad input (a `--repeats` out of range, an unknown flag) prints one line and exits with code
//! 2; a failure at run time one line and code 1.

mod compare;
mod report;
mod rows;
mod timing;

use anyhow::{Context, Result};
use clap::Parser;
use std::path::PathBuf;

/// Performance report of snwfc-rs: timings of the hot paths, optionally against FFTW and
/// numpy, pyFFTW and HCIPy.
#[derive(Parser, Debug, Clone)]
#[command(name = "snwfc-bench", version, about)]
pub struct BenchArgs {
    /// Output folder for bench.json.
    #[arg(long, default_value = "out/bench")]
    pub out: PathBuf,
    /// Repetitions per row (median and minimum are reported), an integer in [1, 1000].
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
    /// The `snwfc` program timed by the end-to-end rows (`lab_run`, `null_table1_airy`);
    /// default: `snwfc` beside this program (both are in `target/release` after
    /// `cargo build --release --workspace`).
    #[arg(long)]
    pub snwfc: Option<PathBuf>,
}

fn main() {
    let args = BenchArgs::parse();
    if args.repeats == 0 || args.repeats > 1000 {
        eprintln!(
            "snwfc-bench: error: repeats = {} is out of range: allowed an integer in [1, 1000]",
            args.repeats
        );
        std::process::exit(2);
    }
    if let Err(e) = run(&args) {
        let msg = format!("{e:#}").replace('\n', " ");
        eprintln!("snwfc-bench: error: {msg}");
        std::process::exit(1);
    }
}

/// Runs the rows `--only` selects (or the export), prints the table, writes `bench.json`.
fn run(args: &BenchArgs) -> Result<()> {
    let wanted = |name: &str| args.only.as_deref().is_none_or(|o| name.contains(o));
    if let Some(dir) = &args.export {
        let keys = compare::export::export(dir, &wanted)?;
        println!("exported {} to {}", keys.join(", "), dir.display());
        return Ok(());
    }
    let snwfc = match &args.snwfc {
        Some(p) => p.clone(),
        None => rows::end_to_end::snwfc_beside_this_program()?,
    };
    let plan = rows::Plan {
        repeats: args.repeats,
        threads: rayon::current_num_threads(),
        fftw: args.fftw.as_deref(),
        snwfc: &snwfc,
        wanted: &wanted,
    };
    let mut rows = Vec::new();
    rows::fourier::fft_rows(&plan, &mut rows)?;
    rows::fourier::psf_rows(&plan, &mut rows)?;
    rows::broadband::broadband_rows(&plan, &mut rows)?;
    rows::aplc::rows(&plan, &mut rows)?;
    rows::segmented::rows(&plan, &mut rows)?;
    rows::shwfs::rows(&plan, &mut rows)?;
    rows::end_to_end::lab_row(&plan, &mut rows)?;
    rows::scc::rows(&plan, &mut rows)?;
    rows::scc_cached::rows(&plan, &mut rows)?;
    rows::scc_broadband::rows(&plan, &mut rows)?;
    rows::wfsc::rows(&plan, &mut rows)?;
    rows::end_to_end::null_row(&plan, &mut rows)?;

    let comparison = if args.compare {
        compare::compare(args, &wanted, &rows)?
    } else {
        None
    };
    let report = report::Report {
        machine: report::machine(),
        rows,
        comparison,
    };
    report.print();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create output folder {}", args.out.display()))?;
    report::write_json(&args.out.join("bench.json"), &report)
}
