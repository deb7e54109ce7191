//! The one path every experiment subcommand takes (`null`, `psf`, `lab`, `slopes`,
//! `coronagraph`, `scc`): load the TOML config, validate it, check its peak memory, run it
//! with the library's progress protocol, then create the output folder, write every declared
//! [`Artefact`] atomically and print the one-line summary.
//!
//! Everything that can reject user input (parsing, the `--vmin` / `--vmax` colour range,
//! validation, the memory check) happens before the output folder exists; then the folder is
//! created and checked writable ([`OutputFolder::prepare`]: an unwritable folder is a failure
//! at run time, exit code 1, before any compute), and an experiment's own checks at the start
//! of [`Experiment::run`] that refuse remove it again while it is empty, so bad input leaves no
//! file behind (exit code 2, [`crate::failure`]). The colour range, when set, replaces the ends
//! of every image plot's scale that is not fixed ([`crate::output::ColourRange`]).

use crate::output::temporary::OutputFolder;
use crate::output::{Artefact, ColourRange, Provenance};
use crate::RunArgs;
use anyhow::{Context, Result};
use serde::de::DeserializeOwned;
use serde::Serialize;
use snwfc::Progress;
use std::path::Path;

/// One peak-memory estimate of a run and the parameters that lower it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MemoryEstimate {
    /// Estimated peak, bytes.
    pub bytes: u64,
    /// The parameters to reduce when it does not fit, e.g. `"image_size, beam_ratio"`.
    pub reduce: String,
}

impl MemoryEstimate {
    /// An estimate of `bytes` lowered by `reduce`.
    pub fn new(bytes: u64, reduce: &str) -> Self {
        Self {
            bytes,
            reduce: reduce.into(),
        }
    }
}

/// Where a run writes (only the SCC calibration cache needs it while running).
#[derive(Debug, Clone, Copy)]
pub struct RunContext<'a> {
    /// The output folder (created and checked writable before [`Experiment::run`] starts; a
    /// run refused for its input there has it removed while it is still empty).
    pub out: &'a Path,
}

impl RunContext<'_> {
    /// Creates the output folder (again, after the last bad-input check: a concurrent run into
    /// the same folder that was refused may have removed it while it was empty).
    pub fn create_out_dir(&self) -> Result<()> {
        std::fs::create_dir_all(self.out)
            .with_context(|| format!("cannot create output folder {}", self.out.display()))
    }
}

/// What a run produced: its files, declared, and what it prints.
#[derive(Debug, Clone, Default)]
pub struct Report {
    /// The files, written in this order.
    pub artefacts: Vec<Artefact>,
    /// The one-line summary printed on stdout (unless `--quiet`).
    pub summary: String,
    /// Lines printed on stdout after the summary (a sweep's table).
    pub details: Vec<String>,
    /// Warnings printed on stderr as `snwfc: warning: ...` (unless `--quiet`).
    pub warnings: Vec<String>,
}

/// A library config's own checks, one signature for every experiment: its validation (every
/// error is bad input naming the parameter), then its peak-memory estimate in bytes.
pub trait Checked {
    /// Validates the whole config, then estimates the run's peak memory (bytes).
    fn checked_peak_memory(&self) -> Result<u64>;
}

/// A peak-memory estimate as a library config returns it: bytes, or bytes or an error.
trait PeakBytes {
    fn bytes(self) -> Result<u64>;
}

impl PeakBytes for u64 {
    fn bytes(self) -> Result<u64> {
        Ok(self)
    }
}

impl PeakBytes for snwfc::Result<u64> {
    fn bytes(self) -> Result<u64> {
        Ok(self?)
    }
}

/// [`Checked`] for the configs whose `validate()` and `peak_memory_bytes()` are the library's
/// whole check (a macro: the two are inherent methods of unrelated types).
macro_rules! validate_then_estimate {
    ($($config:ty),+) => {$(
        impl Checked for $config {
            fn checked_peak_memory(&self) -> Result<u64> {
                self.validate()?;
                self.peak_memory_bytes().bytes()
            }
        }
    )+};
}

validate_then_estimate!(
    snwfc::null::NullConfig,
    snwfc::psf::PsfConfig,
    snwfc::lab::LabConfig,
    snwfc::coronagraph::CoronagraphConfig,
    snwfc::super_nyquist::SccConfig
);

/// An experiment of the paper as a subcommand: its config, its checks, its run.
pub trait Experiment {
    /// The TOML config (strict: unknown fields are errors).
    type Config: DeserializeOwned + Serialize + Checked;

    /// The subcommand's name (`snwfc <NAME>`, a sweep's `experiment`).
    const NAME: &'static str;

    /// The config's declared numeric bounds, registered here: the groups of
    /// [`snwfc::bounds::Bound`]s its `validate` checks, in the order the parameters table
    /// lists them ([`crate::parameters`]).
    const BOUNDS: &'static [&'static [snwfc::bounds::Bound]];

    /// The parameters to reduce when the run's memory estimate does not fit, e.g.
    /// `"image_size, beam_ratio"`.
    const REDUCE: &'static str;

    /// The experiment's images are on a log scale (so `--vmin` must be > 0).
    const LOG_IMAGES: bool = true;

    /// Validates the config and returns the run's peak-memory estimates (each checked against
    /// the machine and `--max-memory`): by default the config's one [`Checked`] estimate.
    fn peak_memory(config: &Self::Config) -> Result<Vec<MemoryEstimate>> {
        Ok(vec![MemoryEstimate::new(
            config.checked_peak_memory()?,
            Self::REDUCE,
        )])
    }

    /// Runs the experiment; reports progress through `progress`. Must not write into
    /// `ctx.out` before its last bad-input check.
    fn run(config: Self::Config, ctx: RunContext, progress: &dyn Progress) -> Result<Report>;
}

/// Loads the config of `args` (the one place a subcommand reads its config).
fn load<C: DeserializeOwned>(args: &RunArgs) -> Result<C> {
    crate::config::load(args)
}

/// Runs experiment `E` on a config given as TOML `text` (named `origin` in the messages) with
/// the `set` overrides, in memory: the checks of [`run`] (parsing, validation, the memory
/// check against the machine and `max_memory`), then the run; returns the [`Report`] with
/// its artefacts unwritten (the Python package's path). `out` is where a run may keep a
/// cache (the SCC calibration); nothing else is written.
pub fn run_in_memory<E: Experiment>(
    text: &str,
    origin: &str,
    set: &[String],
    max_memory: Option<u64>,
    out: &Path,
    progress: &dyn Progress,
) -> Result<Report> {
    let config: E::Config = crate::config::load_text(text, origin, set)?;
    check_memory::<E>(&config, max_memory)?;
    E::run(config, RunContext { out }, progress)
}

/// Validates `config` and checks each of its peak-memory estimates against the machine and
/// `max_memory` (the checks of [`run`] between parsing and running).
fn check_memory<E: Experiment>(config: &E::Config, max_memory: Option<u64>) -> Result<()> {
    for m in E::peak_memory(config)? {
        crate::memory::check(max_memory, m.bytes, &m.reduce)?;
    }
    Ok(())
}

/// Runs experiment `E` on `args`: the sequence of the module docs.
pub fn run<E: Experiment>(args: &RunArgs) -> Result<()> {
    let config: E::Config = load(args)?;
    let range = ColourRange::from_args(args.vmin, args.vmax, E::LOG_IMAGES)?;
    check_memory::<E>(&config, args.max_memory)?;
    let provenance = Provenance::new(&config)?;
    let folder = OutputFolder::prepare(&args.out)?;
    let bar = crate::progress::Bar::new("running", args.quiet);
    let ctx = RunContext { out: &args.out };
    let report = E::run(config, ctx, &bar);
    bar.finish();
    let mut report = report.inspect_err(|e| {
        if crate::failure::exit_code(e) == crate::failure::BAD_INPUT {
            folder.remove_if_empty();
        }
    })?;
    if let Some(range) = range {
        report.artefacts.iter_mut().for_each(|a| range.set(a));
    }
    ctx.create_out_dir()?;
    check_destinations(&report.artefacts, &args.out)?;
    // Each artefact is its own file, written in parallel ([`write_largest_first`]), and
    // `summary.json` after all of them, so that a folder with a summary holds the whole run (a
    // run killed while writing leaves no summary).
    let (summary, files): (Vec<&Artefact>, Vec<&Artefact>) = report
        .artefacts
        .iter()
        .partition(|a| matches!(a, Artefact::Json { name, .. } if name == "summary.json"));
    write_largest_first(files, &args.out, &provenance)?;
    for a in summary {
        a.write(&args.out, &provenance)?;
    }
    if !args.quiet {
        for w in &report.warnings {
            eprintln!("snwfc: warning: {w}");
        }
        println!("{}; outputs in {}", report.summary, args.out.display());
        for line in &report.details {
            println!("{line}");
        }
    }
    Ok(())
}

/// Fails, before any file is written, when a folder stands at the name of one of the files
/// (a rename over it would fail half-way through the writing stage, and the folder would mix
/// this run's files with an earlier run's).
fn check_destinations(artefacts: &[Artefact], out: &Path) -> Result<()> {
    for name in artefacts.iter().flat_map(Artefact::file_names) {
        let path = out.join(&name);
        if std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_dir()) {
            anyhow::bail!(
                "cannot write {}: a folder is in the way (nothing was written)",
                path.display()
            );
        }
    }
    Ok(())
}

/// Writes `files` into `out` in parallel, largest first: each of rayon's threads takes the next
/// largest file ([`Artefact::size_hint`]) until none is left, so the writing stage starts with
/// the largest files, one per thread, and holds at most one encoded file per thread: the peak
/// the memory estimates count ([`snwfc::memory::write_buffers`]), reached at every run rather
/// than when the work stealing happens to pair two large files. The same bytes in every file;
/// the first error in the files' order is not guaranteed when several fail.
fn write_largest_first(
    mut files: Vec<&Artefact>,
    out: &Path,
    provenance: &Provenance,
) -> Result<()> {
    use rayon::prelude::*;
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    files.sort_by_key(|a| std::cmp::Reverse(a.size_hint()));
    let (next, failed) = (AtomicUsize::new(0), AtomicBool::new(false));
    let workers = rayon::current_num_threads().clamp(1, files.len().max(1));
    (0..workers).into_par_iter().try_for_each(|_| loop {
        let i = next.fetch_add(1, Ordering::Relaxed);
        if i >= files.len() || failed.load(Ordering::Relaxed) {
            return Ok(());
        }
        if let Err(e) = files[i].write(out, provenance) {
            failed.store(true, Ordering::Relaxed);
            return Err(e);
        }
    })
}
