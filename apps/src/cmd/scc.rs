//! `snwfc scc`: not built yet (see the open issues).

use crate::RunArgs;
use anyhow::{bail, Result};

/// Runs the subcommand.
pub fn run(_args: &RunArgs) -> Result<()> {
    bail!("snwfc scc is not available yet in this build")
}
