//! The library half of the `snwfc` program: its subcommands ([`cmd`]), the config layer
//! ([`config`]), the one experiment path ([`experiment`]), failure classes ([`failure`]),
//! memory checks, outputs and progress bars. The binary (`src/main.rs`) is the command line
//! over it; the Python package (`python/`) calls [`experiment::run_in_memory`] so a run from
//! Python parses, validates and reports exactly as the CLI does.

pub mod cmd;
pub mod config;
pub mod experiment;
pub mod failure;
pub mod memory;
pub mod output;
pub mod parameters;
pub mod progress;

use std::path::PathBuf;

/// The config file and the output folder every experiment takes.
#[derive(clap::Args, Debug, Clone)]
pub struct RunArgs {
    /// TOML configuration file.
    #[arg(long)]
    pub config: PathBuf,
    /// Override one config value, `key.path=value` (repeatable; the value is TOML, or else a
    /// string): layered defaults < file < --set, applied before validation.
    #[arg(long, value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Output folder (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// No progress bars.
    #[arg(long)]
    pub quiet: bool,
    /// Refuse the run when its estimated peak memory exceeds this many bytes (suffix K, M, G
    /// or T, powers of 1024, e.g. 512M or 2GiB); the machine's available memory is a limit too.
    #[arg(long, value_name = "BYTES", value_parser = memory::parse_bytes, allow_negative_numbers = true)]
    pub max_memory: Option<u64>,
    /// Colour-bar bottom of the image PNGs (set with --vmax): the value, in the units of the
    /// plotted quantity (contrast; rad / D for `slopes`), drawn darkest, as matplotlib's
    /// `vmin` or DS9's scale limits; > 0 where the images are on a log scale. The maps of
    /// optics and regions (apodizer, Lyot stop, dark hole) keep their own scale.
    #[arg(long, value_name = "VALUE", allow_negative_numbers = true)]
    #[arg(value_parser = output::parse_finite)]
    pub vmin: Option<f64>,
    /// Colour-bar top of the image PNGs (set with --vmin): the value drawn brightest, greater
    /// than --vmin.
    #[arg(long, value_name = "VALUE", allow_negative_numbers = true)]
    #[arg(value_parser = output::parse_finite)]
    pub vmax: Option<f64>,
}
