//! `snwfc reproduce`: every table of the README's paper sections, regenerated from the code.
//!
//! - [`table1`]: Table 1 of section 2.1-2.2 (both cases x both origins of eq. 5 x both sides x
//!   the three figures of merit, at the paper's full size), each case's geometry, and the
//!   presets' contrast against bandwidth (0-20%);
//! - [`lab`]: the section 2.3 bench in simulation, with the corner and the centre origin;
//! - [`aplc`]: the GPI pupil and APLC of section 3, with the aberrations of seeds 1-4;
//! - [`scc`]: super-Nyquist control with the SCC (section 3, Fig. 6) for seeds 1-4 under both
//!   regularisations, the calibration models over seeds 1-8, the cost of the control, its
//!   geometry, and the variants the README quotes;
//! - [`budget`]: the error budget of the SCC's corrected dark hole (full run only);
//! - [`scc_broadband`]: section 3 in broadband light, 0-20% (full run only).
//!
//! [`Options::fast`] runs the subset that fits CI (everything at the paper's size except the SCC
//! seeds 2-4 and the SCC variants). [`Reproduction::tables`] gives the README's tables, each
//! between `<!-- reproduce:NAME:begin/end -->` markers ([`markdown`]); the README's tables are
//! exactly the full run's, and a test regenerates the fast subset and compares every cell it
//! produces with the README's at the printed precision.
//!
//! ```no_run
//! let opts = snwfc::reproduce::Options { fast: true, cache_dir: std::env::temp_dir() };
//! let r = snwfc::reproduce::run(&opts, &snwfc::NoProgress).unwrap();
//! for t in r.tables() {
//!     print!("{}", t.markdown());
//! }
//! ```

pub mod aplc;
pub mod budget;
pub mod lab;
pub mod markdown;
pub mod scc;
pub mod scc_broadband;
pub mod table1;

use crate::{Progress, Result};
use markdown::Table;
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

/// What to run.
#[derive(Debug, Clone)]
pub struct Options {
    /// The CI subset: SCC seed 1 only, no SCC variants.
    pub fast: bool,
    /// Where the SCC calibrations are cached (reused between runs that share one).
    pub cache_dir: PathBuf,
}

/// The number of runs [`run`] makes: the steps of its one progress phase.
pub fn step_count(opts: &Options) -> usize {
    let full = budget::step_count() + scc_broadband::step_count();
    let scc = scc::run_count(opts.fast) + if opts.fast { 0 } else { full };
    table1::configs().len() + table1::broadband_steps(opts.fast) + 2 + 1 + scc
}

/// Every run of the reproduction, with its config and summary at full precision
/// (`reproduction.json`).
#[derive(Debug, Clone, Serialize)]
pub struct Reproduction {
    /// Whether this is the fast (CI) subset.
    pub fast: bool,
    /// Table 1.
    pub table1: table1::Table1,
    /// Table 1 in broadband.
    pub table1_broadband: table1::BroadbandTable1,
    /// The lab bench.
    pub lab: lab::LabTable,
    /// The GPI APLC.
    pub aplc: aplc::AplcTable,
    /// The SCC.
    pub scc: scc::SccTable,
    /// The SCC's error budget (full run only).
    pub budget: Option<budget::Budget>,
    /// Section 3 in broadband light (full run only).
    pub scc_broadband: Option<scc_broadband::SccBroadband>,
    /// Wall time of the whole reproduction, s.
    pub runtime_s: f64,
}

impl Reproduction {
    /// The README's tables, in README order (the broadband Table 1 and the variants tables are
    /// empty in the fast subset and then left out).
    pub fn tables(&self) -> Vec<Table> {
        let mut t = vec![
            table1::geometry_table(&self.table1),
            table1::results_table(&self.table1),
            lab::table(&self.lab),
            aplc::table(&self.aplc),
            scc::seeds_table(&self.scc),
        ];
        let b = table1::broadband_table(&self.table1_broadband);
        if !b.rows.is_empty() {
            t.insert(2, b);
        }
        let m = scc::models_table(&self.scc);
        if !m.rows.is_empty() {
            t.push(m);
        }
        t.push(scc::cost_table(&self.scc));
        t.push(scc::geometry_table(&self.scc));
        let v = scc::variants_table(&self.scc);
        if !v.rows.is_empty() {
            t.push(v);
        }
        t.extend(self.budget.as_ref().map(budget::table));
        t.extend(self.scc_broadband.as_ref().map(scc_broadband::table));
        t
    }

    /// `tables.md`: every table with its markers, separated by blank lines.
    pub fn tables_markdown(&self) -> String {
        self.tables()
            .iter()
            .map(Table::markdown)
            .collect::<Vec<_>>()
            .join("\n")
    }
}

/// Runs the reproduction, reporting one phase of [`step_count`] steps to `progress`: each run
/// is named ([`Progress::step`]) as it starts and ticked when it is done.
pub fn run(opts: &Options, progress: &dyn Progress) -> Result<Reproduction> {
    let t0 = Instant::now();
    progress.start("reproduce", step_count(opts) as u64);
    let table1 = table1::run(progress)?;
    let table1_broadband = table1::broadband(&table1, opts.fast, progress)?;
    let lab = lab::run(progress)?;
    let aplc = aplc::run(progress)?;
    let scc = scc::run(opts.fast, &opts.cache_dir, progress)?;
    let budget = (!opts.fast)
        .then(|| budget::run(&opts.cache_dir, progress))
        .transpose()?;
    let scc_broadband = (!opts.fast)
        .then(|| scc_broadband::run(progress))
        .transpose()?;
    Ok(Reproduction {
        fast: opts.fast,
        table1,
        table1_broadband,
        lab,
        aplc,
        scc,
        budget,
        scc_broadband,
        runtime_s: t0.elapsed().as_secs_f64(),
    })
}

/// Runs one step of the reproduction: names it `what`, runs `f`, ticks when it is done.
fn step<T>(progress: &dyn Progress, what: &str, f: impl FnOnce() -> Result<T>) -> Result<T> {
    progress.step(what);
    let r = f()?;
    progress.tick();
    Ok(r)
}
