//! How a least-squares inverse is regularised: truncation or Tikhonov damping of the spectrum
//! of the interaction matrix `R` (HCIPy's `inverse_truncated` / `inverse_tikhonov`; Gerard's
//! `pinv(R^T R, rcond)` for the SCC).
//!
//! Both parameters are relative to the largest eigenvalue `lambda_max` of `R^T R` (the square
//! of the largest singular value `s_max` of `R`), so that one number means the same thing
//! whichever factorisation computes the inverse ([`crate::Method`]). With `R = U diag(s) V^T`
//! the regularised inverse is `V diag(f(s)) U^T`:
//!
//! - [`Regularisation::Truncated`]: `f(s) = 1/s` for `s^2 >= rcond s_max^2` (and `s > 0`),
//!   else 0: the pseudo-inverse of the modes above the cut;
//! - [`Regularisation::Tikhonov`]: `f(s) = s / (s^2 + alpha s_max^2)`, the minimiser of
//!   `|R c - y|^2 + alpha lambda_max |c|^2`, i.e. `(R^T R + alpha lambda_max I)^-1 R^T`.
//!
//! A cut of `c` on the singular values themselves (HCIPy's `rcond`, the lab config's relative
//! cutoff) is `rcond = c^2`; a Tikhonov `lambda = l s_max` (HCIPy, the lab) is `alpha = l^2`.
//! The SVD path takes `sqrt(rcond)` and `sqrt(alpha)` back, which returns `c` and `l` exactly
//! (`sqrt(x^2) = |x|` in binary floating point), so both conventions give the same bytes.

use crate::error::Result;
use optics_core::error::check_range;

/// The regularisation of a least-squares inverse (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Regularisation {
    /// Keep the modes whose eigenvalue of `R^T R` is at least `rcond lambda_max`.
    Truncated {
        /// Relative cut on the eigenvalues of `R^T R`, in [0, 1].
        rcond: f64,
    },
    /// Tikhonov: `(R^T R + alpha lambda_max I)^-1 R^T`.
    Tikhonov {
        /// Relative damping on the eigenvalues of `R^T R`, >= 0.
        alpha: f64,
    },
}

impl Default for Regularisation {
    /// Truncation of the singular values below 1e-3 of the largest (`rcond = 1e-3 * 1e-3`).
    fn default() -> Self {
        Regularisation::truncated_singular(1e-3)
    }
}

impl Regularisation {
    /// A truncation at `relative_cutoff` of the largest *singular value* (`rcond` its square).
    pub fn truncated_singular(relative_cutoff: f64) -> Self {
        Regularisation::Truncated {
            rcond: relative_cutoff * relative_cutoff,
        }
    }

    /// Tikhonov with `lambda = relative_lambda s_max` on the *singular values* (`alpha` its
    /// square).
    pub fn tikhonov_singular(relative_lambda: f64) -> Self {
        Regularisation::Tikhonov {
            alpha: relative_lambda * relative_lambda,
        }
    }

    /// Checks the parameter: `rcond` finite in [0, 1], `alpha` finite and >= 0.
    pub fn validate(&self) -> Result<()> {
        match *self {
            Regularisation::Truncated { rcond } => {
                check_range("regularisation.rcond", rcond, 0.0, 1.0)?;
            }
            Regularisation::Tikhonov { alpha } => {
                check_range("regularisation.alpha", alpha, 0.0, f64::MAX)?;
            }
        }
        Ok(())
    }

    /// A short description for reports.
    pub fn describe(&self) -> String {
        match self {
            Regularisation::Truncated { rcond } => {
                format!("truncated eigenvalues of R^T R below {rcond:e} x max")
            }
            Regularisation::Tikhonov { alpha } => {
                format!("Tikhonov, alpha = {alpha:e} x max eigenvalue of R^T R")
            }
        }
    }

    /// The filter on an eigenvalue `lambda` of `R^T R` (largest `lambda_max`): the factor
    /// `f` of `V diag(f) V^T R^T`; 0 for a dropped mode.
    pub(crate) fn eigenvalue_filter(&self, lambda: f64, lambda_max: f64) -> f64 {
        match *self {
            Regularisation::Truncated { rcond } => {
                if lambda > 0.0 && lambda >= rcond * lambda_max {
                    1.0 / lambda
                } else {
                    0.0
                }
            }
            Regularisation::Tikhonov { alpha } => {
                let d = lambda.max(0.0) + alpha * lambda_max;
                if d > 0.0 {
                    1.0 / d
                } else {
                    0.0
                }
            }
        }
    }

    /// The filter on a singular value `s` of `R` (largest `s_max`): the factor `f(s)` of
    /// `V diag(f) U^T`; 0 for a dropped mode.
    pub(crate) fn singular_filter(&self, s: f64, s_max: f64) -> f64 {
        match *self {
            Regularisation::Truncated { rcond } => {
                if s > 0.0 && s >= rcond.sqrt() * s_max {
                    1.0 / s
                } else {
                    0.0
                }
            }
            Regularisation::Tikhonov { alpha } => {
                let l = alpha.sqrt() * s_max;
                let d = s * s + l * l;
                if d > 0.0 {
                    s / d
                } else {
                    0.0
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `sqrt(x^2) = x` in binary floating point: the singular-value constructors round-trip
    /// through the SVD filter exactly (the lab's relative cutoff keeps its bytes).
    #[test]
    fn singular_conventions_round_trip_exactly() {
        let mut x = 1.234_567e-7_f64;
        while x < 10.0 {
            for v in [x, 1e-3, 1e-2, 0.1, 0.5] {
                assert_eq!((v * v).sqrt(), v);
            }
            x *= 1.000_123_7;
        }
    }

    #[test]
    fn validation_names_the_parameter() {
        let e = Regularisation::Truncated { rcond: 1.5 }
            .validate()
            .unwrap_err();
        assert!(e.to_string().contains("regularisation.rcond"), "{e}");
        let e = Regularisation::Tikhonov { alpha: f64::NAN }
            .validate()
            .unwrap_err();
        assert!(e.to_string().contains("regularisation.alpha"), "{e}");
        assert!(Regularisation::default().validate().is_ok());
    }
}
