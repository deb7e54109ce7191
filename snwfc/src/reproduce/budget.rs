//! The error budget of the corrected dark hole (section 3; [`crate::super_nyquist::budget`]):
//! every term of the default configuration over its seeds, with the calibrations cached (the
//! gain terms reuse the default's), and its README table (full run only).

use super::markdown::{fixed, sci, Table};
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
}

/// The number of runs of [`run`].
pub fn step_count() -> usize {
    budget::terms(&SccConfig::default())
        .iter()
        .map(|t| t.seeds.len())
        .sum()
}

/// Runs every term of the default configuration at its seeds, caching the calibrations in
/// `cache`.
pub fn run(cache: &Path, progress: &dyn Progress) -> Result<Budget> {
    run_seeds(cache, progress, usize::MAX)
}

/// [`run`] with each term's first `max_seeds` seeds only (a quick look: the table's seeds
/// column says which ran).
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
    Ok(Budget { terms })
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

/// The README's table: each term's corrected contrast (mean and sd over its seeds) and its
/// share of the gap between the default and the paper.
pub fn table(b: &Budget) -> Table {
    let mut tab = Table::new(
        "scc-budget",
        "default but | seeds | corrected, mean | sd | share of the gap to 1.6e-7",
        1,
    );
    let Some(default) = b.terms.first() else {
        return tab;
    };
    for t in &b.terms {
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
            share,
        ]);
    }
    tab.push(vec![
        "paper".into(),
        "".into(),
        sci(PAPER_CONTRAST, 1),
        "".into(),
        "100%".into(),
    ]);
    tab
}
