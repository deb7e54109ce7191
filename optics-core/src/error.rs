//! Typed errors for `optics-core`, and the workspace's one parameter error:
//! [`ParamError`] names the offending parameter, carries its value (a float, an integer or
//! text, [`ParamValue`]) and the allowed range in words, so a caller (and the CLI) can print one
//! clear line. Every crate of the workspace wraps it transparently
//! (`#[error(transparent)] Param(#[from] optics_core::ParamError)`), and every range check goes
//! through the one helper family below ([`check_range`], [`check_positive`],
//! [`check_non_negative`], [`check_finite`], [`check_size`]).

use std::borrow::Cow;
use std::fmt;
use thiserror::Error;

/// The name of a parameter in a [`ParamError`]: borrowed where it is a literal (`"beam_ratio"`),
/// owned where it is built (a TOML key path).
pub type ParamName = Cow<'static, str>;

/// The offending value of a [`ParamError`], as the user gave it.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamValue {
    /// A real value (shown as Rust prints an `f64`: `4`, `0.5`, `NaN`, `inf`).
    Float(f64),
    /// An integer (sizes, counts, seeds): `i128` holds every `usize`, `u64` and `i64` exactly.
    Int(i128),
    /// Anything else, as text (a choice, a pair of values, an estimate with its unit).
    Text(String),
}

impl fmt::Display for ParamValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Float(v) => v.fmt(f),
            Self::Int(v) => v.fmt(f),
            Self::Text(v) => f.write_str(v),
        }
    }
}

impl From<f64> for ParamValue {
    fn from(v: f64) -> Self {
        Self::Float(v)
    }
}

impl From<f32> for ParamValue {
    fn from(v: f32) -> Self {
        Self::Float(f64::from(v))
    }
}

macro_rules! int_value {
    ($($t:ty),*) => {$(
        impl From<$t> for ParamValue {
            fn from(v: $t) -> Self {
                Self::Int(i128::from(v))
            }
        }
    )*};
}
int_value!(u8, u16, u32, u64, i8, i16, i32, i64);

impl From<usize> for ParamValue {
    fn from(v: usize) -> Self {
        // usize is at most 64 bits on every supported target.
        Self::Int(v as i128)
    }
}

impl From<&f64> for ParamValue {
    fn from(v: &f64) -> Self {
        Self::Float(*v)
    }
}

impl From<&usize> for ParamValue {
    fn from(v: &usize) -> Self {
        (*v).into()
    }
}

impl From<String> for ParamValue {
    fn from(v: String) -> Self {
        Self::Text(v)
    }
}

impl From<&str> for ParamValue {
    fn from(v: &str) -> Self {
        Self::Text(v.to_string())
    }
}

impl From<&String> for ParamValue {
    fn from(v: &String) -> Self {
        Self::Text(v.clone())
    }
}

/// A parameter outside its allowed range (or NaN, or not one of its choices): the one
/// parameter error of the workspace. Shown as `name = value is out of range: allowed ...`.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("{name} = {value} is out of range: allowed {allowed}")]
pub struct ParamError {
    name: ParamName,
    value: ParamValue,
    allowed: String,
}

impl ParamError {
    /// `name` (as the user knows it: a TOML key path where the value came from a config) has
    /// the offending `value`; `allowed` says what would have been accepted, in words.
    pub fn new(
        name: impl Into<ParamName>,
        value: impl Into<ParamValue>,
        allowed: impl Into<String>,
    ) -> Self {
        Self {
            name: name.into(),
            value: value.into(),
            allowed: allowed.into(),
        }
    }

    /// The parameter's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The offending value.
    pub fn value(&self) -> &ParamValue {
        &self.value
    }

    /// The allowed range or choices, in words.
    pub fn allowed(&self) -> &str {
        &self.allowed
    }

    /// The same error under another name (a library parameter renamed to the config key it
    /// came from, e.g. `amplitude` to `spot.amplitude_rad`).
    pub fn renamed(self, name: impl Into<ParamName>) -> Self {
        Self {
            name: name.into(),
            ..self
        }
    }
}

/// Declares a crate's error enum in the workspace's one shape: the crate's own variants as
/// written (with their `thiserror` `#[error(...)]` messages), then one `#[error(transparent)]`
/// variant with `#[from]` per wrapped error (optics-core's [`ParamError`] and the errors of
/// the crates below), so that a wrapped error prints its own message and `?` converts it.
/// The enum is `#[non_exhaustive]` and derives `thiserror::Error` (the calling crate depends
/// on `thiserror`); the attributes given (docs, other derives) come first.
///
/// ```
/// optics_core::error_enum! {
///     /// Errors of a crate.
///     #[derive(Debug, Clone, PartialEq)]
///     pub enum Error {
///         /// A sample is missing.
///         #[error("no sample at {index}")]
///         Missing {
///             /// Where.
///             index: usize,
///         },
///     }
///     transparent { Param(optics_core::ParamError), Core(optics_core::Error) }
/// }
/// let e = Error::from(optics_core::ParamError::new("n", 0_usize, "an integer >= 1"));
/// assert_eq!(e.to_string(), "n = 0 is out of range: allowed an integer >= 1");
/// ```
#[macro_export]
macro_rules! error_enum {
    (
        $(#[$attr:meta])*
        pub enum $name:ident {
            $($own:tt)*
        }
        transparent { $($wrap:ident($from:ty)),+ $(,)? }
    ) => {
        $(#[$attr])*
        #[non_exhaustive]
        #[derive(::thiserror::Error)]
        pub enum $name {
            $($own)*
            $(
                #[doc = concat!("A `", stringify!($from), "`, passed through unchanged.")]
                #[error(transparent)]
                $wrap(#[from] $from),
            )+
        }
    };
}

crate::error_enum! {
/// Errors raised by constructors and operations of `optics-core`; a parameter outside its
/// allowed range (or NaN / infinite) is the [`ParamError`] in `Param`.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// A wavefront or array does not live on the grid an element or propagator expects.
    #[error("grid mismatch in {context}: expected {expected}, found {found}")]
    GridMismatch {
        /// Where the mismatch was found.
        context: &'static str,
        /// The grid expected, as text.
        expected: String,
        /// The grid found, as text.
        found: String,
    },
    /// A NaN or infinite value appeared in a pipeline stage.
    #[error("non-finite value (NaN or infinity) produced in stage '{stage}' (first at flat index {index})")]
    NonFinite {
        /// The stage that produced it.
        stage: &'static str,
        /// Row-major index of the first non-finite sample.
        index: usize,
    },
    /// A scratch made by one operator type was passed to another.
    #[error("scratch mismatch in {context}: pass the scratch this operator's make_scratch made")]
    ScratchMismatch {
        /// The operator that received it.
        context: &'static str,
    },
    /// A linear-algebra step failed (singular system, no convergence).
    #[error("linear algebra failed in {context}: {reason}")]
    LinearAlgebra {
        /// Where it failed.
        context: &'static str,
        /// Why.
        reason: String,
    },
}
transparent { Param(ParamError) }
}

impl Error {
    /// A domain crate's failure inside an operator call, in optics-core's type: what the domain
    /// crates' conversions to [`enum@Error`] give for an error that does not wrap one of
    /// optics-core's (an operator checks its grids first, so in practice only optics-core's
    /// own errors reach there).
    pub fn in_operator(context: &'static str, error: impl fmt::Display) -> Self {
        Error::GridMismatch {
            context,
            expected: "fields on the operator's grids".into(),
            found: error.to_string(),
        }
    }
}

/// Result type of `optics-core`.
pub type Result<T> = std::result::Result<T, Error>;

/// Result of the range checks: `Ok(value)` or the [`ParamError`] that every crate's error
/// converts from (`?` works in any crate of the workspace).
pub type ParamResult<T> = std::result::Result<T, ParamError>;

/// `Ok(value)` when `ok`, else the [`ParamError`] for `name` with `allowed`: the general form
/// of the checks below, for ranges with open ends, units or conditions between parameters.
pub fn check<T: Into<ParamValue>>(
    name: impl Into<ParamName>,
    value: T,
    ok: bool,
    allowed: impl Into<String>,
) -> ParamResult<T> {
    check_with(name, value, ok, || allowed.into())
}

/// [`check`] with the allowed range written only on failure (a `format!` of the bounds).
fn check_with<T: Into<ParamValue>>(
    name: impl Into<ParamName>,
    value: T,
    ok: bool,
    allowed: impl FnOnce() -> String,
) -> ParamResult<T> {
    if ok {
        Ok(value)
    } else {
        Err(ParamError::new(name, value, allowed()))
    }
}

/// Checks that `value` is finite and within `[min, max]`.
pub fn check_range(name: impl Into<ParamName>, value: f64, min: f64, max: f64) -> ParamResult<f64> {
    let ok = value.is_finite() && value >= min && value <= max;
    check_with(name, value, ok, || format!("finite, in [{min}, {max}]"))
}

/// Checks that `value` is finite and strictly positive.
pub fn check_positive(name: impl Into<ParamName>, value: f64) -> ParamResult<f64> {
    check(
        name,
        value,
        value.is_finite() && value > 0.0,
        "finite and > 0",
    )
}

/// Checks that `value` is finite and `>= 0`.
pub fn check_non_negative(name: impl Into<ParamName>, value: f64) -> ParamResult<f64> {
    check(
        name,
        value,
        value.is_finite() && value >= 0.0,
        "finite and >= 0",
    )
}

/// Checks that `value` is finite (any sign).
pub fn check_finite(name: impl Into<ParamName>, value: f64) -> ParamResult<f64> {
    check(name, value, value.is_finite(), "finite")
}

/// Checks that an integer lies in `[min, max]`.
pub fn check_size(
    name: impl Into<ParamName>,
    value: usize,
    min: usize,
    max: usize,
) -> ParamResult<usize> {
    let ok = (min..=max).contains(&value);
    check_with(name, value, ok, || format!("an integer in [{min}, {max}]"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn range_checks_reject_non_finite_and_name_the_field() {
        let e = check_range("amplitude", f64::NAN, 0.0, 1.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "amplitude = NaN is out of range: allowed finite, in [0, 1]"
        );
        assert!(check_positive("beam_ratio", 0.0).is_err());
        assert!(check_positive("beam_ratio", f64::INFINITY).is_err());
        assert!(check_non_negative("rms", -1e-12).is_err());
        assert_eq!(check_non_negative("rms", 0.0), Ok(0.0));
        assert_eq!(
            check_size("n", 0, 1, 10).unwrap_err().to_string(),
            "n = 0 is out of range: allowed an integer in [1, 10]"
        );
        assert_eq!(check_size("n", 10, 1, 10), Ok(10));
    }

    #[test]
    fn values_print_as_given_and_names_can_be_rewritten() {
        // A whole float prints without a fraction, as the f64 the error used to carry did.
        assert_eq!(ParamValue::from(4.0).to_string(), "4");
        assert_eq!(
            ParamValue::from(u64::MAX).to_string(),
            "18446744073709551615"
        );
        assert_eq!(ParamValue::from(-3_i64), ParamValue::Int(-3));
        let e = ParamError::new("amplitude", "0.1/0.2", "a < 2.4").renamed("spot.amplitude_rad");
        assert_eq!(e.name(), "spot.amplitude_rad");
        assert_eq!(e.value(), &ParamValue::Text("0.1/0.2".into()));
        assert_eq!(e.allowed(), "a < 2.4");
        // Wrapped transparently: the core error prints the same line.
        assert_eq!(Error::from(e.clone()).to_string(), e.to_string());
    }
}
