//! The range checks of the experiments' config fields (DESIGN.md section 5: constructors
//! validate, errors name the TOML field and the allowed range). Each returns the
//! [`crate::Error::Config`] that names `field`, with the allowed range in the words the
//! experiments have always printed.

use crate::error::{config_error, Result};

/// `Ok` when `ok`, else the config error for `field = value` with `allowed`.
pub(crate) fn check(
    ok: bool,
    field: &str,
    value: impl Into<optics_core::ParamValue>,
    allowed: &str,
) -> Result<()> {
    if ok {
        Ok(())
    } else {
        Err(config_error(field, value, allowed))
    }
}

/// `v` finite and `> 0` (a wavelength, a flux, a view).
pub(crate) fn finite_positive(field: &str, v: f64) -> Result<()> {
    check(v.is_finite() && v > 0.0, field, v, "finite and > 0")
}

/// `v` finite and in `[lo, hi]`.
pub(crate) fn finite_in(field: &str, v: f64, lo: f64, hi: f64) -> Result<()> {
    check(
        v.is_finite() && v >= lo && v <= hi,
        field,
        v,
        &format!("finite, in [{lo}, {hi}]"),
    )
}

/// An integer `v` in `[lo, hi]`.
pub(crate) fn integer_in(field: &str, v: usize, lo: usize, hi: usize) -> Result<()> {
    check(
        (lo..=hi).contains(&v),
        field,
        v,
        &format!("an integer in [{lo}, {hi}]"),
    )
}

/// The grey pupil's supersampling (`supersampling` in the null and PSF configs).
pub(crate) fn supersampling(v: usize) -> Result<()> {
    pupil::grey::check_supersampling(v)
        .map(|_| ())
        .map_err(|_| config_error("supersampling", v, "an integer in [1, 64]"))
}

/// The fudge-factor range of eq. 1: `0 < fudge_min < fudge_max <= 10`.
pub(crate) fn fudge_range(fudge_min: f64, fudge_max: f64) -> Result<()> {
    check(
        fudge_min.is_finite()
            && fudge_max.is_finite()
            && 0.0 < fudge_min
            && fudge_min < fudge_max
            && fudge_max <= 10.0,
        "scan.fudge_min/fudge_max",
        format!("{fudge_min}/{fudge_max}"),
        "0 < fudge_min < fudge_max <= 10",
    )
}

/// A `choice` among `allowed` names, `"a" or "b"` in the error.
pub(crate) fn one_of(field: &str, choice: &str, allowed: &[&str]) -> Result<()> {
    let words: Vec<String> = allowed.iter().map(|a| format!("\"{a}\"")).collect();
    check(
        allowed.contains(&choice),
        field,
        choice,
        &words.join(" or "),
    )
}

/// `v` finite and in `[lo, hi]`, with the allowed range in the caller's words.
pub(crate) fn finite_within(field: &str, v: f64, lo: f64, hi: f64, allowed: &str) -> Result<()> {
    check(v.is_finite() && (lo..=hi).contains(&v), field, v, allowed)
}

/// One field's bound in a table of bounds, checked in order by [`all`].
#[derive(Debug, Clone, Copy)]
pub(crate) enum Bound {
    /// A real field, finite and in `[lo, hi]` ([`finite_in`]).
    Real(&'static str, f64, f64, f64),
    /// An integer field in `[lo, hi]` ([`integer_in`]).
    Integer(&'static str, usize, usize, usize),
}

/// Checks every bound of `table` in order; the first out of range is the error.
pub(crate) fn all(table: &[Bound]) -> Result<()> {
    for bound in table {
        match *bound {
            Bound::Real(field, v, lo, hi) => finite_in(field, v, lo, hi)?,
            Bound::Integer(field, v, lo, hi) => integer_in(field, v, lo, hi)?,
        }
    }
    Ok(())
}

/// A nulling wave's amplitude (`{name}.amplitude_rad`) at most 3 radians: beyond, the
/// Jacobi-Anger sums of the anti-speckle need too many orders (null and lab).
pub(crate) fn wave_amplitude(name: &str, wave: &dm::SineWave) -> Result<()> {
    check(
        wave.amplitude() <= 3.0,
        &format!("{name}.amplitude_rad"),
        wave.amplitude(),
        "in [0, 3] radians",
    )
}
