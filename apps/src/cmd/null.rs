//! `snwfc null`: being written.

use crate::RunArgs;
use anyhow::{bail, Result};

/// Runs the subcommand.
pub fn run(_args: &RunArgs) -> Result<()> {
    bail!("snwfc null is not available yet in this build")
}
