//! Typed errors for `optics-core`: every variant names the offending parameter and carries its
//! value and the allowed range, so a caller (and the CLI) can print one clear line.

use thiserror::Error;

/// Errors raised by constructors and operations of `optics-core`.
#[non_exhaustive]
#[derive(Debug, Error, Clone, PartialEq)]
pub enum Error {
    /// A real-valued parameter is outside its allowed range (or is NaN / infinite).
    #[error("{name} = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        /// Parameter name as the user knows it.
        name: &'static str,
        /// Offending value.
        value: f64,
        /// Human-readable allowed range.
        allowed: String,
    },
    /// An integer parameter (size, count) is outside its allowed range.
    #[error("{name} = {value} is out of range: allowed {allowed}")]
    InvalidSize {
        /// Parameter name as the user knows it.
        name: &'static str,
        /// Offending value.
        value: usize,
        /// Human-readable allowed range.
        allowed: String,
    },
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

/// Result type of `optics-core`.
pub type Result<T> = std::result::Result<T, Error>;

/// Checks that `value` is finite and within `[min, max]`.
pub fn check_range(name: &'static str, value: f64, min: f64, max: f64) -> Result<f64> {
    if value.is_finite() && value >= min && value <= max {
        Ok(value)
    } else {
        Err(Error::OutOfRange {
            name,
            value,
            allowed: format!("finite, in [{min}, {max}]"),
        })
    }
}

/// Checks that `value` is finite and strictly positive.
pub fn check_positive(name: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(Error::OutOfRange {
            name,
            value,
            allowed: "finite and > 0".to_string(),
        })
    }
}

/// Checks that `value` is finite and `>= 0`.
pub fn check_non_negative(name: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(Error::OutOfRange {
            name,
            value,
            allowed: "finite and >= 0".to_string(),
        })
    }
}

/// Checks that `value` is finite (any sign).
pub fn check_finite(name: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::OutOfRange {
            name,
            value,
            allowed: "finite".to_string(),
        })
    }
}

/// Checks that an integer lies in `[min, max]`.
pub fn check_size(name: &'static str, value: usize, min: usize, max: usize) -> Result<usize> {
    if value >= min && value <= max {
        Ok(value)
    } else {
        Err(Error::InvalidSize {
            name,
            value,
            allowed: format!("in [{min}, {max}]"),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn range_checks_reject_non_finite_and_name_the_field() {
        let e = check_range("amplitude", f64::NAN, 0.0, 1.0).unwrap_err();
        assert!(e.to_string().contains("amplitude"));
        assert!(check_positive("beam_ratio", 0.0).is_err());
        assert!(check_positive("beam_ratio", f64::INFINITY).is_err());
        assert!(check_non_negative("rms", -1e-12).is_err());
        assert_eq!(check_non_negative("rms", 0.0), Ok(0.0));
        assert!(check_size("n", 0, 1, 10).is_err());
        assert_eq!(check_size("n", 10, 1, 10), Ok(10));
    }
}
