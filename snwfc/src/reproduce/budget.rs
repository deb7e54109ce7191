//! The error budget of the corrected dark hole (section 3; [`crate::super_nyquist::budget`]):
//! every term of the default configuration over its seeds, with the calibrations cached (the
//! gain terms reuse the default's), and its README table. The fast (CI) subset runs each term's
//! seed 1 alone: its table fills the `seed 1` column and leaves the columns over every seed
//! [`NOT_RUN`], so CI pins every term's seed-1 contrast and the full run the rest.

use super::markdown::{fixed, sci, Table, NOT_RUN};
use super::record;
use super::step;
use crate::super_nyquist::budget::{self, TermResult, PAPER_CONTRAST};
use crate::super_nyquist::{self, NoProgress, SccConfig};
use crate::{Progress, Result};
use serde::Serialize;
use std::path::Path;

/// The budget's runs, the default's first.
#[derive(Debug, Clone, Serialize)]
pub struct Budget {
    /// Each term with its seeds' summaries.
    pub terms: Vec<TermResult>,
    /// Whether this is the fast subset (each term's first seed only; [`run_seeds`]).
    pub fast: bool,
}

/// The number of runs of [`run`] (`fast`: one per term).
pub fn step_count(fast: bool) -> usize {
    let terms = budget::terms(&SccConfig::default());
    if fast {
        return terms.len();
    }
    terms.iter().map(|t| t.seeds.len()).sum()
}

/// Runs every term of the default configuration at its seeds (`fast`: its first seed alone),
/// caching the calibrations in `cache`.
pub fn run(fast: bool, cache: &Path, progress: &dyn Progress) -> Result<Budget> {
    run_seeds(cache, progress, if fast { 1 } else { usize::MAX })
}

/// [`run`] with each term's first `max_seeds` seeds only. With one seed the table is the fast
/// one (the seed-1 column alone); with more, the seeds column says which ran.
pub fn run_seeds(cache: &Path, progress: &dyn Progress, max_seeds: usize) -> Result<Budget> {
    let mut terms = Vec::new();
    for mut t in budget::terms(&SccConfig::default()) {
        t.seeds = &t.seeds[..t.seeds.len().min(max_seeds)];
        let mut summaries = Vec::new();
        for &seed in t.seeds {
            let mut c = t.config.clone();
            c.aberrations.seed = seed;
            c.cache.enabled = true;
            c.cache.dir = Some(cache.to_path_buf());
            let what = format!("SCC budget, {}, seed {seed}", t.name);
            summaries.push(step(progress, &what, || {
                Ok(super_nyquist::run(&c, &NoProgress)?.summary)
            })?);
        }
        terms.push(TermResult {
            name: t.name,
            config: t.config,
            seeds: t.seeds.to_vec(),
            summaries,
        });
    }
    Ok(Budget {
        terms,
        fast: max_seeds == 1,
    })
}

/// `1-8`, or the seeds listed.
fn seed_list(seeds: &[u64]) -> String {
    let run = seeds.windows(2).all(|w| w[1] == w[0] + 1);
    match (seeds.first(), seeds.last()) {
        (Some(a), Some(b)) if run && seeds.len() > 1 => format!("{a}-{b}"),
        _ => seeds
            .iter()
            .map(u64::to_string)
            .collect::<Vec<_>>()
            .join(", "),
    }
}

/// The README's table: each term's corrected contrast (mean and sd over its seeds, and at its
/// seed 1) and its share of the gap between the default and the paper. The fast budget fills
/// the seed-1 column alone (the others [`NOT_RUN`]).
pub fn table(b: &Budget) -> Table {
    table_from_record(&record::of(b))
}

/// [`table`] from a saved reproduction.
pub fn table_from_record(b: &record::Budget) -> Table {
    let mut tab = Table::new(
        "scc-budget",
        "default but | seeds | corrected, mean | sd | seed 1 | share of the gap to 1.6e-7",
        1,
    );
    let Some(default) = b.terms.first() else {
        return tab;
    };
    let seed1 = |t: &record::Term| {
        t.seeds
            .iter()
            .zip(t.contrasts())
            .find(|(s, _)| **s == 1)
            .map_or_else(String::new, |(_, c)| sci(c, 2))
    };
    for t in &b.terms {
        if b.fast {
            let not_run = || NOT_RUN.to_string();
            let share = if std::ptr::eq(t, default) {
                String::new()
            } else {
                not_run()
            };
            tab.push(vec![
                t.name.clone(),
                not_run(),
                not_run(),
                not_run(),
                seed1(t),
                share,
            ]);
            continue;
        }
        let (m, s) = t.mean_sd();
        let share = if std::ptr::eq(t, default) {
            "".into()
        } else {
            format!("{}%", fixed(100.0 * t.share_of_gap(default), 0))
        };
        let sd = if t.seeds.len() > 1 {
            sci(s, 1)
        } else {
            "".into()
        };
        tab.push(vec![
            t.name.clone(),
            seed_list(&t.seeds),
            sci(m, 2),
            sd,
            seed1(t),
            share,
        ]);
    }
    tab.push(vec![
        "paper".into(),
        "".into(),
        sci(PAPER_CONTRAST, 1),
        "".into(),
        "".into(),
        "100%".into(),
    ]);
    tab
}
