//! `snwfc bench`: the performance report (grows with issue 6).

use anyhow::{bail, Result};

/// Arguments of `snwfc bench`.
#[derive(clap::Args, Debug, Clone)]
pub struct BenchArgs {
    /// Output folder for bench.json.
    #[arg(long, default_value = "out/bench")]
    pub out: std::path::PathBuf,
    /// Repetitions per row.
    #[arg(long, default_value_t = 5)]
    pub repeats: usize,
}

/// Runs the benchmarks.
pub fn run(_args: &BenchArgs) -> Result<()> {
    bail!("snwfc bench is not available yet in this build")
}
