//! How a failed run ends: exit code 2 for bad input, 1 for a failure at
//! run time. The class comes from the error's type, never from its message: a config that
//! cannot be read or parsed, or a check of the CLI's own, is a [`BadInput`]; the library
//! crates' parameter errors (what the `validate()` functions and the constructors return for a
//! value out of its range: the one `optics_core::ParamError`, in every crate's `Param` variant,
//! and the wrappers that carry them) are bad input wherever they are raised; everything else (I/O, a non-finite stage, a failed solve, a rejected cache) is a
//! failure at run time.

use std::error::Error as StdError;
use std::fmt;

/// Exit code of a run refused for its input (no output written).
pub const BAD_INPUT: i32 = 2;
/// Exit code of a run that failed while it ran (I/O, a non-finite stage...).
pub const RUN_TIME: i32 = 1;

/// Bad input that no library type names: an unreadable or unparsable config, a check the CLI
/// makes itself. Its message is the one line shown to the user.
#[derive(Debug)]
pub struct BadInput(pub String);

impl fmt::Display for BadInput {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl StdError for BadInput {}

/// Marks any error as bad input, keeping its one-line message (with its causes).
pub fn bad_input(e: impl Into<anyhow::Error>) -> anyhow::Error {
    let e: anyhow::Error = e.into();
    BadInput(format!("{e:#}")).into()
}

/// The exit code for `e`: [`BAD_INPUT`] when any error of its chain is bad input, else
/// [`RUN_TIME`].
pub fn exit_code(e: &anyhow::Error) -> i32 {
    if e.chain().any(is_bad_input) {
        BAD_INPUT
    } else {
        RUN_TIME
    }
}

fn is_bad_input(e: &(dyn StdError + 'static)) -> bool {
    if e.is::<BadInput>() || e.is::<optics_core::ParamError>() {
        return true;
    }
    // Each crate's error, opened by its own classifier (the type is the classifier's argument).
    e.downcast_ref()
        .map(experiment)
        .or_else(|| e.downcast_ref().map(self_coherent))
        .or_else(|| e.downcast_ref().map(coronagraph_input))
        .or_else(|| e.downcast_ref().map(sensor))
        .or_else(|| e.downcast_ref().map(mirror))
        .or_else(|| e.downcast_ref().map(aperture))
        .or_else(|| e.downcast_ref().map(core))
        .unwrap_or(false)
}

// The wrappers are `#[error(transparent)]`: their `source()` skips the wrapped error, so each
// is opened here rather than found in the chain.

/// One classifier per crate error, as a table: `name(Type) [bad-input variants] {wrapping
/// variant => the classifier of what it wraps}` (a macro: the variants are each type's own).
macro_rules! classifiers {
    ($($name:ident($($ty:ident)::+) [$($leaf:ident)|+] {$($wrap:ident => $open:ident),*})*) => {$(
        fn $name(e: &$($ty)::+) -> bool {
            use $($ty)::+ as E;
            #[allow(unreachable_patterns)]
            match e {
                $(E::$leaf { .. })|+ => true,
                $(E::$wrap(e) => $open(e),)*
                _ => false,
            }
        }
    )*};
}

classifiers! {
    core(optics_core::Error) [Param] {}
    aperture(pupil::Error) [Param] { Core => core }
    mirror(dm::Error) [Param | AboveNyquist] { Core => core }
    sensor(wfs::Error) [Param] { Dm => mirror, Core => core, Control => steering }
    coronagraph_input(coronagraph::Error) [Param | Geometry] { Core => core, Pupil => aperture }
    self_coherent(scc::Error) [Param | Geometry] {
        Core => core, Dm => mirror, Control => steering, Coronagraph => coronagraph_input
    }
    steering(control::Error) [Param] { Core => core }
    experiment(snwfc::Error) [Param] {
        Core => core, Pupil => aperture, Dm => mirror, Scc => self_coherent,
        Coronagraph => coronagraph_input
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use anyhow::Context;

    fn range() -> optics_core::Error {
        optics_core::ParamError::new("beam_ratio", 0.0, "> 0").into()
    }

    #[test]
    fn parameter_errors_are_bad_input_through_every_wrapper() {
        let wrapped = [
            anyhow::Error::from(range()),
            anyhow::Error::from(optics_core::ParamError::new(
                "n",
                1_usize,
                "an integer in [2, 8]",
            )),
            snwfc::Error::Param(optics_core::ParamError::new("spot.cpa", 70.0, "< 64")).into(),
            coronagraph::Error::Param(optics_core::ParamError::new("precision", "f16", "f64"))
                .into(),
            snwfc::Error::Core(range()).into(),
            snwfc::Error::Scc(scc::Error::Core(range())).into(),
            snwfc::Error::Coronagraph(coronagraph::Error::Pupil(pupil::Error::Core(range())))
                .into(),
            snwfc::Error::Dm(dm::Error::Core(range())).into(),
            wfs::Error::Dm(dm::Error::Core(range())).into(),
            snwfc::Error::Scc(scc::Error::Control(control::Error::Core(range()))).into(),
            // The SCC camera's coronagraph (its mask or Lyot stop) rejecting a parameter.
            snwfc::Error::Scc(scc::Error::Coronagraph(coronagraph::Error::Param(
                optics_core::ParamError::new("lyot_stop.outer_diameter", 1.2, "(0, 1]"),
            )))
            .into(),
            wfs::Error::Control(control::Error::Core(range())).into(),
            snwfc::error::config_error("image_size", 3, "in [16, 8192]").into(),
            anyhow::Error::from(snwfc::error::config_error("x", 1, "y"))
                .context("while validating"),
            bad_input(anyhow::anyhow!("config c.toml: line 2: unknown field")),
        ];
        for e in &wrapped {
            assert_eq!(exit_code(e), BAD_INPUT, "{e:#}");
        }
        // Context added on top of a typed result keeps the type in the chain.
        let r: Result<(), snwfc::Error> = Err(snwfc::Error::Core(range()));
        let e = r.context("sweep.cpa_factors[0]").unwrap_err();
        assert_eq!(exit_code(&e), BAD_INPUT);
        assert_eq!(
            format!("{e:#}"),
            format!("sweep.cpa_factors[0]: {}", range())
        );
    }

    #[test]
    fn run_time_failures_are_not_bad_input() {
        let nan = optics_core::Error::NonFinite {
            stage: "image",
            index: 3,
        };
        let failures = [
            anyhow::Error::from(std::io::Error::other("disk full")),
            snwfc::Error::Core(nan.clone()).into(),
            snwfc::Error::Scc(scc::Error::NonFinite { stage: "I-" }).into(),
            snwfc::Error::Scc(scc::Error::Cache {
                path: "c.bin".into(),
                reason: "cannot write".into(),
            })
            .into(),
            coronagraph::Error::Design {
                reason: "no eigenvalue".into(),
            }
            .into(),
            anyhow::anyhow!("cannot create output folder out"),
        ];
        for e in &failures {
            assert_eq!(exit_code(e), RUN_TIME, "{e:#}");
        }
    }
}
