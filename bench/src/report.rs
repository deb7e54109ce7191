//! What `snwfc-bench` reports: its [`Row`]s, the [`Machine`], the terminal table and
//! `bench.json`.

use crate::compare::{self, Comparison};
use anyhow::{Context, Result};
use serde::Serialize;
use std::path::Path;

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
    pub fn ours(name: &str, (median_ms, min_ms): (f64, f64), repeats: usize, note: &str) -> Self {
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
    pub comparison: Option<Comparison>,
}

/// This machine: cores, CPU model, rayon threads, the workspace version.
pub fn machine() -> Machine {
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

impl Report {
    /// The terminal table: one line per row, the comparison's lines under the row they match,
    /// then the comparison's rows without a row of ours and the Python versions.
    pub fn print(&self) {
        println!(
            "snwfc-bench: {} ({} cores, {} rayon threads), snwfc-rs {}",
            self.machine.cpu, self.machine.cores, self.machine.rayon_threads, self.machine.version
        );
        println!(
            "{:<58} {:>11} {:>11} {:>13} {:>7}",
            "row", "median ms", "min ms", "other ms", "ratio"
        );
        let or_dash = |v: Option<f64>| v.map(|v| format!("{v:.2}")).unwrap_or_else(|| "-".into());
        for r in &self.rows {
            println!(
                "{:<58} {:>11.2} {:>11.2} {:>13} {:>7}",
                r.name,
                r.median_ms,
                r.min_ms,
                or_dash(r.other_median_ms),
                or_dash(r.ratio)
            );
            if let Some(c) = &self.comparison {
                compare::print_matches(c, compare::row_key(&r.name));
            }
        }
        if let Some(c) = &self.comparison {
            compare::print_unmatched(c, &self.rows);
        }
    }
}

/// Writes `value` as pretty JSON at `path`, atomically through the workspace's one atomic-write
/// path, [`scc::cache::write_atomic`].
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let mut s = serde_json::to_string_pretty(value)?;
    s.push('\n');
    write_bytes(path, s.as_bytes())
}

/// Writes `bytes` at `path` atomically ([`scc::cache::write_atomic`]).
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<()> {
    scc::cache::write_atomic(path, bytes)
        .with_context(|| format!("cannot write {}", path.display()))
}
