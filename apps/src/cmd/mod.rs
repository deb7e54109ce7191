//! One module per subcommand. The six experiments (`null`, `psf`, `lab`, `slopes`,
//! `coronagraph`, `scc`) are [`crate::experiment::Experiment`]s run by the one generic path;
//! `reproduce`, `sweep` and `bench` have their own drivers.

pub mod coronagraph;
pub mod lab;
pub mod null;
pub mod psf;
pub mod reproduce;
pub mod scc;
pub mod slopes;
pub mod sweep;

use anyhow::Result;
use std::path::Path;

/// Creates the output folder (after validation succeeded) and checks it writable, before
/// any compute ([`crate::output::temporary::OutputFolder::prepare`]).
pub fn create_out_dir(out: &Path) -> Result<()> {
    crate::output::temporary::OutputFolder::prepare(out).map(drop)
}
