//! The bodies of the run targets (`psf_run`, `null_run`, `lab_run`, `coronagraph_run`,
//! `scc_run`): each turns the fuzzer's bytes into a small but extreme config of one experiment
//! ([`input`]), runs the experiment's physics when the config validates, and asserts that no
//! number it returns is NaN or infinite ([`finite`]). A typed error is an accepted outcome (the
//! crates' own `ensure_finite` guards return one); a panic or a non-finite output is a failure.
//!
//! The same files are compiled into the fuzz targets (`fuzz/fuzz_targets/*_run.rs`) and into
//! the replay test of the committed corpus (`tests/tests/fuzz_replay.rs`), each through a
//! `#[path]` module, so the replay needs neither libFuzzer nor nightly.

pub mod coronagraph;
pub mod finite;
pub mod input;
pub mod lab;
pub mod null;
pub mod psf;
pub mod scc;

/// What one input came to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// The edited config did not parse, was beyond the target's small sizes or did not
    /// validate: nothing ran.
    Invalid,
    /// The config validated and the run returned a typed error.
    Error,
    /// The run returned and every output was finite.
    Ran,
}

/// [`Outcome::Invalid`], printing why when `FUZZ_BODY_DEBUG` is set (to see what a preset or
/// an input lacks).
pub fn invalid(why: impl std::fmt::Display) -> Outcome {
    if std::env::var_os("FUZZ_BODY_DEBUG").is_some() {
        eprintln!("invalid: {why}");
    }
    Outcome::Invalid
}

/// [`Outcome::Error`], printing the error when `FUZZ_BODY_DEBUG` is set.
pub fn error(why: impl std::fmt::Display) -> Outcome {
    if std::env::var_os("FUZZ_BODY_DEBUG").is_some() {
        eprintln!("error: {why}");
    }
    Outcome::Error
}
