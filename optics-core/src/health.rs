//! Numerical health: a NaN or an infinity anywhere in a pipeline stops the run with an
//! error naming the stage, instead of flowing into the images and the reports.
//!
//! Every experiment calls [`ensure_finite`] at its stage boundaries (entrance field, phase maps,
//! focal images, normalisations, measured signals), so the first stage that produced a
//! non-finite value is the one reported, with the flat (row-major) index of its first bad
//! sample.

use crate::error::{Error, Result};
use ndarray::{ArrayBase, Data, Dimension};
use num_complex::Complex64;

/// Values that can be scanned for NaN and infinities: real and complex samples, and slices,
/// vectors and `ndarray` arrays (real fields, phase maps, complex fields alike) of them.
pub trait FiniteCheck {
    /// Row-major index of the first non-finite sample, if any (a complex sample is non-finite
    /// when either part is).
    fn first_non_finite(&self) -> Option<usize>;
}

impl FiniteCheck for f64 {
    #[inline]
    fn first_non_finite(&self) -> Option<usize> {
        (!self.is_finite()).then_some(0)
    }
}

impl FiniteCheck for f32 {
    #[inline]
    fn first_non_finite(&self) -> Option<usize> {
        (!self.is_finite()).then_some(0)
    }
}

impl FiniteCheck for Complex64 {
    #[inline]
    fn first_non_finite(&self) -> Option<usize> {
        (!(self.re.is_finite() && self.im.is_finite())).then_some(0)
    }
}

impl<A: FiniteCheck> FiniteCheck for [A] {
    #[inline]
    fn first_non_finite(&self) -> Option<usize> {
        self.iter().position(|v| v.first_non_finite().is_some())
    }
}

impl<A: FiniteCheck, const N: usize> FiniteCheck for [A; N] {
    fn first_non_finite(&self) -> Option<usize> {
        self.as_slice().first_non_finite()
    }
}

impl<A: FiniteCheck> FiniteCheck for Vec<A> {
    fn first_non_finite(&self) -> Option<usize> {
        self.as_slice().first_non_finite()
    }
}

/// Any array of checkable samples, in its logical (row-major) order whatever its memory
/// layout: `ensure_finite("stage", wf.field())` for a complex field, as for a phase map. A
/// standard-layout array (logical order = memory order) is scanned as one slice.
impl<A: FiniteCheck, S: Data<Elem = A>, D: Dimension> FiniteCheck for ArrayBase<S, D> {
    #[inline]
    fn first_non_finite(&self) -> Option<usize> {
        match self.as_slice() {
            Some(samples) => samples.first_non_finite(),
            None => self.iter().position(|v| v.first_non_finite().is_some()),
        }
    }
}

/// `Ok(())` when every value is finite, otherwise [`Error::NonFinite`] naming `stage` and the
/// row-major index of the first NaN or infinity.
pub fn ensure_finite<T: FiniteCheck + ?Sized>(stage: &'static str, values: &T) -> Result<()> {
    match values.first_non_finite() {
        None => Ok(()),
        Some(index) => Err(Error::NonFinite { stage, index }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::Array2;

    #[test]
    fn finds_the_first_nan_or_infinity_and_names_the_stage() {
        let mut a = Array2::<f64>::zeros((3, 4));
        assert_eq!(ensure_finite("phase map", &a), Ok(()));
        a[[1, 2]] = f64::NAN;
        a[[2, 0]] = f64::INFINITY;
        let e = ensure_finite("phase map", &a).unwrap_err();
        assert_eq!(
            e,
            Error::NonFinite {
                stage: "phase map",
                index: 6
            }
        );
        assert!(e.to_string().contains("phase map"));
        assert!(ensure_finite("peak", &f64::NEG_INFINITY).is_err());
        assert!(ensure_finite("curve", &[1.0, 2.0][..]).is_ok());
        let mut f = Array2::<Complex64>::zeros((2, 2));
        assert!(ensure_finite("field", &f).is_ok());
        f[[1, 1]].im = f64::NAN;
        assert_eq!(
            ensure_finite("field", &f),
            Err(Error::NonFinite {
                stage: "field",
                index: 3
            })
        );
    }

    #[test]
    fn a_transposed_view_reports_the_index_in_its_own_logical_order() {
        let mut a = Array2::<f64>::zeros((2, 3));
        a[[0, 2]] = f64::NAN; // logical (2, 0) of the transpose: index 2 * 2 + 0 = 4
        assert_eq!(
            ensure_finite("t", &a.t()),
            Err(Error::NonFinite {
                stage: "t",
                index: 4
            })
        );
    }
}
