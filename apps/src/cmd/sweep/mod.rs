//! `snwfc sweep`: parameter sweeps over any experiment.
//!
//! `snwfc sweep --spec F --out DIR` expands the spec ([`spec`]) into its cases and checks, before
//! anything is written, every case's config (parse and validation), that no two cases are the
//! same config, the `metrics` ([`metrics`]), and the memory: each case's estimate, and the sum
//! of the `--jobs` largest (the cases running at once), against the machine's available memory
//! and `--max-memory` with the margin of [`crate::memory`] (bad input, exit code 2). Then it
//! creates `DIR`, checks it writable, and runs the cases that `DIR` does not hold yet, each an ordinary run of its experiment through the
//! one experiment path ([`crate::experiment`]), into `DIR/cases/<hash>/` (written in a
//! temporary folder and renamed when complete, so a killed sweep leaves no half case). The
//! hash is a BLAKE3 of the experiment's name and the case's full config as the experiment
//! parses it (defaults included). Then it writes the table ([`table`]) as `results.csv` and
//! `results.parquet`, the per-group table `groups.md` / `groups.csv` and the plots
//! (`plots/`, [`plot`]). Restarted, a sweep runs only the missing cases and writes the same
//! bytes. `--shard K/N` runs the cases `i` with `i mod N = K - 1` and writes
//! `shard-K-of-N.csv`; `--case HASH` runs one case (a Dask task); `--list` prints the cases as
//! JSON lines; `snwfc sweep merge DIR...` joins the folders of a sharded sweep into the table
//! of the serial run.

pub mod metrics;
mod parquet;
mod plot;
pub mod spec;
pub mod table;

use crate::experiment::{self, Experiment, MemoryEstimate};
use crate::failure::BadInput;
use crate::output::temporary::{self, OutputFolder};
use crate::output::write_atomic;
use crate::RunArgs;
use anyhow::{Context, Result};
use spec::{Case, Spec};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use table::Table;

/// `snwfc sweep` arguments.
#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub struct SweepArgs {
    /// `merge`: join the folders of a sharded sweep.
    #[command(subcommand)]
    pub command: Option<SweepCommand>,
    /// The sweep spec (TOML: experiment, config or [base], [[parameter]], [seeds], metrics).
    #[arg(long)]
    pub spec: Option<PathBuf>,
    /// The sweep folder: `cases/<hash>/`, `results.csv`, `results.parquet`, `groups.md`,
    /// `plots/` (created if missing; a folder of the same sweep is resumed).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run one slice only: the cases i with i mod N = K - 1 (K from 1 to N).
    #[arg(long, value_name = "K/N", value_parser = parse_shard)]
    pub shard: Option<(usize, usize)>,
    /// Run only the case with this hash (repeatable; no table is written).
    #[arg(long, value_name = "HASH")]
    pub case: Vec<String>,
    /// Print the cases (one JSON object a line: case, hash, done, parameters) and run nothing.
    #[arg(long)]
    pub list: bool,
    /// Cases run at the same time on this machine (each one an ordinary run).
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    pub jobs: usize,
    /// No progress bar, no summary line.
    #[arg(long)]
    pub quiet: bool,
    /// Refuse the sweep when a case's estimated peak memory, or the sum of the `--jobs`
    /// largest, exceeds this many bytes (suffix K, M, G or T, powers of 1024, e.g. 512M); the
    /// machine's available memory is a limit too. Each case is held to it as well.
    #[arg(long, value_name = "BYTES", value_parser = crate::memory::parse_bytes, allow_negative_numbers = true)]
    pub max_memory: Option<u64>,
}

/// `snwfc sweep` subcommands.
#[derive(clap::Subcommand, Debug)]
pub enum SweepCommand {
    /// Joins the folders of one sweep's shards into its table (the serial run's bytes).
    Merge {
        /// The sweep folders (each holds the same `sweep.toml`).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Where the table goes (default: the first folder).
        #[arg(long)]
        out: Option<PathBuf>,
        /// No summary line.
        #[arg(long)]
        quiet: bool,
    },
}

/// `K/N` with 1 <= K <= N.
fn parse_shard(s: &str) -> std::result::Result<(usize, usize), String> {
    let bad = || format!("--shard {s}: expected K/N with 1 <= K <= N (e.g. 3/10)");
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if k == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}

/// The full config text of an experiment `E` for `table`, validated, and its largest
/// peak-memory estimate.
fn canonical<E: Experiment>(table: &toml::Table) -> Result<(String, MemoryEstimate)> {
    let text = toml::to_string(table)?;
    let config: E::Config =
        toml::from_str(&text).map_err(|e| BadInput(e.message().replace('\n', " ")))?;
    let peak = E::peak_memory(&config)?
        .into_iter()
        .max_by_key(|m| m.bytes)
        .unwrap_or_else(|| MemoryEstimate::new(0, E::REDUCE));
    Ok((toml::to_string(&config)?, peak))
}

/// [`canonical`] for the experiment named `name`.
fn canonical_config(name: &str, table: &toml::Table) -> Result<(String, MemoryEstimate)> {
    use super::*;
    match name {
        "null" => canonical::<null::Null>(table),
        "psf" => canonical::<psf::Psf>(table),
        "lab" => canonical::<lab::Lab>(table),
        "slopes" => canonical::<slopes::Slopes>(table),
        "coronagraph" => canonical::<coronagraph::Coronagraph>(table),
        "scc" => canonical::<scc::Scc>(table),
        other => Err(BadInput(format!("experiment \"{other}\" cannot be swept")).into()),
    }
}

/// Runs the experiment `name` as its subcommand would.
fn run_experiment(name: &str, args: &RunArgs) -> Result<()> {
    use super::*;
    match name {
        "null" => null::run(args),
        "psf" => experiment::run::<psf::Psf>(args),
        "lab" => lab::run(args),
        "slopes" => experiment::run::<slopes::Slopes>(args),
        "coronagraph" => experiment::run::<coronagraph::Coronagraph>(args),
        "scc" => experiment::run::<scc::Scc>(args),
        other => Err(BadInput(format!("experiment \"{other}\" cannot be swept")).into()),
    }
}

/// A case with its full config text, hash and peak-memory estimate.
struct Planned {
    case: Case,
    config: String,
    hash: String,
    peak: MemoryEstimate,
}

/// Every case of `spec`, checked and hashed, and its `metrics`; a bad parameter is named by
/// its axis first; two cases of one config (`4` and `4.0`) are refused naming the parameter.
fn plan(spec: &Spec, path: &Path) -> Result<Vec<Planned>> {
    metrics::check(spec, path)?;
    let bad = |what: String, e: anyhow::Error| -> anyhow::Error {
        BadInput(format!("sweep spec {}: {what}: {e:#}", path.display())).into()
    };
    // Each axis alone on the base, so that an unknown key is named by its parameter.
    for axis in &spec.axes {
        let mut t = spec.base.clone();
        crate::config::apply(&mut t, &axis.key, axis.values[0].clone())
            .map_err(|e| bad(format!("parameter {}", axis.key), anyhow::anyhow!(e)))?;
        canonical_config(&spec.experiment, &t)
            .map_err(|e| bad(format!("parameter {} = {}", axis.key, axis.values[0]), e))?;
    }
    let planned = spec
        .cases()
        .into_iter()
        .map(|case| {
            let table = spec.config(&case).map_err(|e| bad(case.describe(), e))?;
            let (config, peak) =
                canonical_config(&spec.experiment, &table).map_err(|e| bad(case.describe(), e))?;
            let digest = blake3::hash(format!("{}\n{config}", spec.experiment).as_bytes());
            let hash = digest.to_hex()[..16].to_string();
            Ok(Planned {
                case,
                config,
                hash,
                peak,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let mut seen = std::collections::HashMap::new();
    for p in &planned {
        if let Some(first) = seen.insert(p.hash.as_str(), &p.case) {
            let same: Vec<String> = first
                .params
                .iter()
                .zip(&p.case.params)
                .filter(|(a, b)| a.1 != b.1)
                .map(|((k, a), (_, b))| format!("parameter {k}: values {a} and {b}"))
                .collect();
            return Err(BadInput(format!(
                "sweep spec {}: {} give the same case (hash {}): list each value once",
                path.display(),
                same.join(", "),
                p.hash
            ))
            .into());
        }
    }
    Ok(planned)
}

/// Checks the memory of the cases to run before any is written: each case's estimate, then,
/// with `jobs` cases at once, the sum of the `jobs` largest estimates (the worst moment), each
/// times the margin of [`crate::memory`] against the machine and `--max-memory`.
fn check_memory(todo: &[&&Planned], jobs: usize, max_memory: Option<u64>) -> Result<()> {
    let Some(limit) = crate::memory::limit(max_memory) else {
        return Ok(());
    };
    for p in todo {
        if let Some(e) = crate::memory::refusal(p.peak.bytes, &limit, &p.peak.reduce) {
            return Err(anyhow::Error::from(e).context(p.case.describe()));
        }
    }
    let at_once = jobs.min(todo.len());
    let mut peaks: Vec<u64> = todo.iter().map(|p| p.peak.bytes).collect();
    peaks.sort_unstable_by(|a, b| b.cmp(a));
    let total: u64 = peaks[..at_once].iter().sum();
    if total > crate::memory::usable(&limit) {
        return Err(optics_core::ParamError::new(
            "--jobs",
            at_once,
            format!(
                "as many cases at once as fit: the {at_once} largest of the {} to run sum to \
                 an estimated peak memory of {}, allowed {}: lower --jobs",
                todo.len(),
                crate::memory::format_bytes(total),
                crate::memory::allowance(&limit),
            ),
        )
        .into());
    }
    Ok(())
}

fn case_dir(out: &Path, hash: &str) -> PathBuf {
    out.join("cases").join(hash)
}

fn is_done(dir: &Path) -> bool {
    dir.join("summary.json").is_file()
}

/// Runs one case into `out/cases/<hash>/` through a temporary folder renamed when complete.
fn run_case(spec: &Spec, out: &Path, p: &Planned, max_memory: Option<u64>) -> Result<()> {
    let done = case_dir(out, &p.hash);
    // A fresh name (`.<hash>.<host>.<pid>.<serial>.tmp`); `create_dir` fails on any entry
    // already there, a symlink included.
    let tmp = out.join("cases").join(temporary::name(&p.hash));
    std::fs::create_dir(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?;
    let ran = run_case_in(spec, &tmp, p, max_memory);
    if ran.is_err() {
        // A failed case leaves nothing behind: its rerun starts afresh anyway.
        let _ = std::fs::remove_dir_all(&tmp);
    }
    ran?;
    if let Err(e) = std::fs::rename(&tmp, &done) {
        // Another process (a retried Dask task, an overlapping shard) finished it first.
        std::fs::remove_dir_all(&tmp)?;
        if !is_done(&done) {
            return Err(e).with_context(|| format!("cannot rename into {}", done.display()));
        }
    }
    Ok(())
}

/// Runs one case into its temporary folder `tmp`: its config, then the experiment.
fn run_case_in(spec: &Spec, tmp: &Path, p: &Planned, max_memory: Option<u64>) -> Result<()> {
    let config = tmp.join("case.toml");
    write_atomic(&config, p.config.as_bytes())?;
    let args = RunArgs {
        config,
        set: Vec::new(),
        out: tmp.to_path_buf(),
        quiet: true,
        max_memory,
        vmin: None,
        vmax: None,
    };
    run_experiment(&spec.experiment, &args).with_context(|| p.case.describe())
}

/// The table of `cases` read from the first of `dirs` that holds each.
fn collect(spec: &Spec, cases: &[&Planned], dirs: &[PathBuf]) -> Result<Table> {
    let mut rows = Vec::new();
    let mut missing = Vec::new();
    for p in cases {
        match dirs
            .iter()
            .map(|d| case_dir(d, &p.hash))
            .find(|d| is_done(d))
        {
            Some(d) => rows.push((p.case.clone(), p.hash.clone(), table::read_summary(&d)?)),
            None => missing.push(p),
        }
    }
    if let Some(first) = missing.first() {
        anyhow::bail!(
            "{} of {} cases are missing (first: {}, hash {}): run their shards",
            missing.len(),
            cases.len(),
            first.case.describe(),
            first.hash
        );
    }
    Ok(Table::build(spec, &rows))
}

/// Writes the whole table of a sweep into `out`: CSV, Parquet, the per-group table, plots.
fn write_outputs(spec: &Spec, t: &Table, out: &Path, quiet: bool) -> Result<()> {
    std::fs::create_dir_all(out)?;
    for m in spec.metrics.iter().filter(|m| t.column(m).is_none()) {
        if !quiet {
            eprintln!("snwfc: warning: metric {m} is in no case's summary (left out)");
        }
    }
    write_atomic(&out.join("results.csv"), t.csv().as_bytes())?;
    write_atomic(&out.join("results.parquet"), &parquet::bytes(t)?)?;
    if let Some((md, csv)) = table::groups(spec, t) {
        write_atomic(&out.join("groups.md"), md.as_bytes())?;
        write_atomic(&out.join("groups.csv"), csv.as_bytes())?;
    }
    plot::write(spec, t, &out.join("plots"))?;
    Ok(())
}

/// Runs `snwfc sweep ...`.
pub fn run(args: &SweepArgs) -> Result<()> {
    if let Some(SweepCommand::Merge { dirs, out, quiet }) = &args.command {
        return merge(dirs, out.as_deref(), *quiet);
    }
    let (Some(spec_path), Some(out)) = (&args.spec, &args.out) else {
        return Err(BadInput(
            "sweep needs --spec FILE and --out DIR (or: sweep merge DIR...)".into(),
        )
        .into());
    };
    if !(1..=256).contains(&args.jobs) {
        return Err(BadInput(format!("--jobs {}: allowed 1 to 256", args.jobs)).into());
    }
    let spec = Spec::load(spec_path)?;
    let planned = plan(&spec, spec_path)?;
    for h in &args.case {
        if !planned.iter().any(|p| &p.hash == h) {
            return Err(BadInput(format!("--case {h}: no case of the spec has this hash")).into());
        }
    }
    let selected: Vec<&Planned> = planned
        .iter()
        .filter(|p| args.case.is_empty() || args.case.contains(&p.hash))
        .filter(|p| args.shard.is_none_or(|(k, n)| p.case.index % n == k - 1))
        .collect();
    if args.list {
        return list(&selected, out);
    }
    let todo: Vec<&&Planned> = selected
        .iter()
        .filter(|p| !is_done(&case_dir(out, &p.hash)))
        .collect();
    check_memory(&todo, args.jobs, args.max_memory)
        .map_err(|e| BadInput(format!("sweep spec {}: {e:#}", spec_path.display())))?;
    OutputFolder::prepare(out)?;
    std::fs::create_dir_all(out.join("cases"))
        .with_context(|| format!("cannot create sweep folder {}", out.display()))?;
    write_atomic(&out.join("sweep.toml"), spec.to_toml()?.as_bytes())?;
    for folder in [out.join("cases"), out.join("plots")] {
        temporary::remove_stale(&folder);
    }
    let bar = crate::progress::bar(todo.len() as u64, "sweep", args.quiet);
    // Plain threads, each taking the next case: a case's own parallel work stays on the
    // global rayon pool (a rayon pool here would let a blocked case start another).
    let next = AtomicUsize::new(0);
    let failed = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..args.jobs.min(todo.len()) {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(p) = todo.get(i) else { break };
                if let Err(e) = run_case(&spec, out, p, args.max_memory) {
                    failed
                        .lock()
                        .unwrap_or_else(|e| e.into_inner())
                        .push((i, e));
                }
                bar.inc(1);
            });
        }
    });
    bar.finish_and_clear();
    let mut failed = failed.into_inner().unwrap_or_else(|e| e.into_inner());
    failed.sort_by_key(|(i, _)| *i);
    if let Some((_, first)) = failed.into_iter().next() {
        return Err(first.context(format!(
            "sweep {}: a case failed (the others finished are kept; rerun to resume)",
            spec_path.display()
        )));
    }
    if !args.case.is_empty() {
        return Ok(());
    }
    let t = collect(&spec, &selected, std::slice::from_ref(out))?;
    let name = match args.shard {
        Some((k, n)) => {
            let stem = format!("shard-{k}-of-{n}");
            write_atomic(&out.join(format!("{stem}.csv")), t.csv().as_bytes())?;
            format!("{stem}.csv")
        }
        None => {
            write_outputs(&spec, &t, out, args.quiet)?;
            "results.csv".into()
        }
    };
    if !args.quiet {
        println!(
            "sweep: {} cases ({} run now, {} already done); table in {}",
            selected.len(),
            todo.len(),
            selected.len() - todo.len(),
            out.join(name).display()
        );
    }
    Ok(())
}

/// Prints the cases `selected` as JSON lines (case, hash, done in `out`, parameters).
fn list(selected: &[&Planned], out: &Path) -> Result<()> {
    for p in selected {
        let params: serde_json::Map<String, serde_json::Value> = p
            .case
            .params
            .iter()
            .map(|(k, v)| Ok((k.clone(), serde_json::to_value(v)?)))
            .collect::<Result<_>>()?;
        let line = serde_json::json!({
            "case": p.case.index,
            "hash": p.hash,
            "done": is_done(&case_dir(out, &p.hash)),
            "parameters": params,
        });
        println!("{line}");
    }
    Ok(())
}

/// Runs `snwfc sweep merge DIR... [--out OUT]`.
fn merge(dirs: &[PathBuf], out: Option<&Path>, quiet: bool) -> Result<()> {
    let read = |d: &PathBuf| -> Result<String> {
        let p = d.join("sweep.toml");
        std::fs::read_to_string(&p)
            .map_err(|e| BadInput(format!("{}: not a sweep folder ({e})", p.display())).into())
    };
    let text = read(&dirs[0])?;
    for d in &dirs[1..] {
        if read(d)? != text {
            return Err(BadInput(format!(
                "{} holds another sweep than {}",
                d.display(),
                dirs[0].display()
            ))
            .into());
        }
    }
    let path = dirs[0].join("sweep.toml");
    let spec = Spec::from_toml(&text, &path)?;
    let planned = plan(&spec, &path)?;
    let all: Vec<&Planned> = planned.iter().collect();
    let out = out.unwrap_or(&dirs[0]);
    OutputFolder::prepare(out)?;
    let t = collect(&spec, &all, dirs)?;
    write_outputs(&spec, &t, out, quiet)?;
    if !quiet {
        println!(
            "sweep merge: {} cases from {} folders; table in {}",
            all.len(),
            dirs.len(),
            out.join("results.csv").display()
        );
    }
    Ok(())
}
