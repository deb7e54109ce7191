//! `snwfc`: the command-line program of snwfc-rs.
//!
//! Subcommands run the paper's experiments (Gerard & Marois 2016) from TOML configs and write
//! `summary.json`, FITS images (with `.npy` twins), PNG images and CSV tables into an output
//! folder, each through the one [`experiment`] path. Bad input gives one
//! line on stderr and exit code 2, and no output file; a failure at run time (I/O, a
//! non-finite stage) one line and exit code 1 ([`failure`]).

use apps::{cmd, config, experiment, failure, RunArgs};
use clap::{Parser, Subcommand};

/// High-contrast imaging optics: the super-Nyquist wavefront control experiments.
#[derive(Parser, Debug)]
#[command(name = "snwfc", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Deterministic three-sine-wave speckle nulling (paper section 2.1-2.2, Table 1).
    Null(RunArgs),
    /// The image of a pupil with any set of sine waves.
    Psf(RunArgs),
    /// The laboratory bench in simulation: SHWFS closed loop, DM, noisy camera (section 2.3).
    Lab(RunArgs),
    /// Expected Shack-Hartmann slopes of a set of sine waves (eq. 4-5).
    Slopes(RunArgs),
    /// GPI pupil and APLC images and contrast curves (section 3).
    Coronagraph(RunArgs),
    /// Super-Nyquist wavefront control with the self-coherent camera (section 3).
    Scc(RunArgs),
    /// Every table of the README's paper sections, regenerated (`--fast`: the CI subset).
    Reproduce(cmd::reproduce::ReproduceArgs),
    /// Parameter sweeps over any experiment: the cases of a spec, resumable, sharded
    /// (`--shard K/N`, Slurm job arrays) and merged (`sweep merge DIR...`).
    Sweep(cmd::sweep::SweepArgs),
    /// The experiments' presets and the table of validated parameters.
    #[command(subcommand)]
    Config(ConfigCommand),
}

#[derive(Subcommand, Debug)]
enum ConfigCommand {
    /// Prints an experiment's preset as TOML (null, psf, lab, slopes, coronagraph, scc, or the
    /// name of a shipped config: airy-ring, dark-ring, psf-clear, slopes-lab, slopes-2.5cpa,
    /// gpi-aplc, scc-gpi, scc-small).
    Print {
        /// The experiment or preset.
        experiment: String,
    },
    /// Prints the README's "Validated parameters" table, rendered from the declared bounds.
    Table,
}

/// Runs `snwfc config ...`.
fn config_command(c: &ConfigCommand) -> anyhow::Result<()> {
    match c {
        ConfigCommand::Print { experiment } => match config::preset(experiment) {
            Some(text) => print!("{}", text?),
            None => {
                return Err(failure::BadInput(format!(
                    "unknown experiment \"{experiment}\": allowed {}",
                    config::PRESETS.join(", ")
                ))
                .into())
            }
        },
        ConfigCommand::Table => print!("{}", apps::parameters::readme_table()),
    }
    Ok(())
}

/// A clap error as one line: its first line with the indented lines under it (the names of
/// the missing required arguments), up to the usage.
fn one_line(text: &str) -> String {
    let mut lines = text.lines();
    let mut line = lines
        .next()
        .unwrap_or("bad arguments")
        .trim_start_matches("error: ")
        .trim_end()
        .to_string();
    for more in lines.take_while(|l| l.starts_with(char::is_whitespace)) {
        if !more.trim().is_empty() {
            line.push(' ');
            line.push_str(more.trim());
        }
    }
    line
}

/// The command line up to the missing subcommand (`snwfc` or `snwfc config`).
fn missing_subcommand_of() -> String {
    let words: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    std::iter::once("snwfc".to_string())
        .chain(words)
        .collect::<Vec<_>>()
        .join(" ")
}

fn main() {
    apps::memory::release_freed_arrays();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // --help and --version print in full; a bad argument (an unknown flag, a
        // `--max-memory` that does not parse, ...) is bad input: one line, exit code 2.
        Err(e) if !e.use_stderr() => e.exit(),
        // No subcommand: clap's message is the whole help; name what is missing instead.
        Err(e) if e.kind() == clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            eprintln!(
                "snwfc: error: a subcommand is required after `{}` (see `{} --help`)",
                missing_subcommand_of(),
                missing_subcommand_of()
            );
            std::process::exit(2);
        }
        Err(e) => {
            eprintln!(
                "snwfc: error: {} (see snwfc --help)",
                one_line(&e.to_string())
            );
            std::process::exit(2);
        }
    };
    let result = match &cli.command {
        Command::Null(a) => cmd::null::run(a),
        Command::Psf(a) => experiment::run::<cmd::psf::Psf>(a),
        Command::Lab(a) => cmd::lab::run(a),
        Command::Slopes(a) => experiment::run::<cmd::slopes::Slopes>(a),
        Command::Coronagraph(a) => experiment::run::<cmd::coronagraph::Coronagraph>(a),
        Command::Scc(a) => experiment::run::<cmd::scc::Scc>(a),
        Command::Reproduce(a) => cmd::reproduce::run(a),
        Command::Sweep(a) => cmd::sweep::run(a),
        Command::Config(c) => config_command(c),
    };
    if let Err(e) = result {
        let msg = format!("{e:#}").replace('\n', " ");
        eprintln!("snwfc: error: {msg}");
        std::process::exit(failure::exit_code(&e));
    }
}
