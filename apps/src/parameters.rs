//! The README's "Validated parameters" table (also `snwfc config table`), rendered from the
//! bounds each experiment registers with its subcommand ([`Experiment::BOUNDS`]): the same
//! declarations its `validate()` checks, so the documented range and the check cannot differ.
//! A new experiment appears in the table, and in the sweep's list of experiments, by its
//! `Experiment` impl and one line of [`registered`].

use crate::cmd::slopes::Slopes;
use crate::cmd::{coronagraph::Coronagraph, lab::Lab, null::Null, psf::Psf, scc::Scc};
use crate::experiment::Experiment;
use snwfc::bounds::Bound;
use std::fmt::Write as _;

/// An experiment's name and its groups of bounds, in order.
pub type ExperimentBounds = (&'static str, &'static [&'static [Bound]]);

/// `E`'s registration: its name and its bounds.
const fn entry<E: Experiment>() -> ExperimentBounds {
    (E::NAME, E::BOUNDS)
}

/// Every experiment's registration, in the README's order.
pub const REGISTERED: [ExperimentBounds; 6] = [
    entry::<Null>(),
    entry::<Psf>(),
    entry::<Lab>(),
    entry::<Slopes>(),
    entry::<Coronagraph>(),
    entry::<Scc>(),
];

/// Every experiment's registration ([`REGISTERED`]).
pub fn registered() -> &'static [ExperimentBounds] {
    &REGISTERED
}

/// The experiments' names, in the README's order (what a sweep's `experiment` may be).
pub const EXPERIMENTS: [&str; 6] = [
    REGISTERED[0].0,
    REGISTERED[1].0,
    REGISTERED[2].0,
    REGISTERED[3].0,
    REGISTERED[4].0,
    REGISTERED[5].0,
];

/// The Markdown table of `tables` (each an experiment's name and its bounds): the rows of the
/// README's "Validated parameters" section, header included.
pub fn markdown_table(tables: &[ExperimentBounds]) -> String {
    let mut s = String::from("| subcommand | key | type | range | unit |\n|---|---|---|---|---|\n");
    for (sub, groups) in tables {
        for b in groups.iter().flat_map(|g| g.iter()) {
            let kind = if b.integer { "int" } else { "float" };
            let _ = writeln!(
                s,
                "| `{sub}` | `{}` | {kind} | {} | {} |",
                b.key,
                b.range(),
                b.unit
            );
        }
    }
    s
}

/// The README's "Validated parameters" table, rendered from [`registered`].
pub fn readme_table() -> String {
    markdown_table(registered())
}

/// The marker lines around the table in the README.
pub const README_MARKERS: (&str, &str) = ("<!-- params:begin -->", "<!-- params:end -->");

/// `readme` with the text between [`README_MARKERS`] replaced by [`readme_table`]; `None` when
/// a marker is missing.
pub fn with_readme_table(readme: &str) -> Option<String> {
    let (begin, end) = README_MARKERS;
    let start = readme.find(begin)? + begin.len();
    let stop = start + readme[start..].find(end)?;
    Some(format!(
        "{}\n{}{}",
        &readme[..start],
        readme_table(),
        &readme[stop..]
    ))
}
