//! The numeric bounds of the experiments' config fields, declared once (errors name the TOML
//! field and the allowed range). Each config module declares one
//! [`Bound`] per numeric field next to its type and lists them in a `BOUNDS` table; its
//! `validate()` checks the field with that declaration ([`Bound::check`]). Each experiment
//! registers its tables with its subcommand (`apps`' `Experiment::BOUNDS`), and `apps` renders
//! the README's "Validated parameters" table from them, so the check and the documented range
//! cannot differ (`apps/tests/readme_params.rs`).
//!
//! A bound that also depends on other fields (`†` in the table) is declared with an
//! [`End::Depends`] end: the declaration renders it, and the code beside the field checks it with
//! a message that gives the value for the config at hand.

use crate::error::{config_error, Result};

/// One end of an allowed range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum End {
    /// Inclusive.
    Closed(f64),
    /// Exclusive.
    Open(f64),
    /// Inclusive, and other fields tighten it (`†`; the code beside the field checks the rest).
    ClosedCoupled(f64),
    /// No bound but finiteness (`inf`).
    Infinite,
    /// Depends on other fields (`†`), in words: the expression and whether it is inclusive. The
    /// code beside the field checks it.
    Depends(&'static str, bool),
}

impl End {
    fn closed(self) -> bool {
        match self {
            End::Closed(_) | End::ClosedCoupled(_) => true,
            End::Open(_) | End::Infinite => false,
            End::Depends(_, closed) => closed,
        }
    }

    fn text(self, dagger: bool) -> String {
        let d = if dagger { "†" } else { "" };
        match self {
            End::Closed(v) | End::Open(v) => number(v),
            End::ClosedCoupled(v) => format!("{}{d}", number(v)),
            End::Infinite => "inf".into(),
            End::Depends(t, _) => format!("{t}{d}"),
        }
    }

    /// Whether `v` is on the allowed side of this end, `upper` for the high end (an end that
    /// depends on other fields is checked by the code beside the field).
    fn admits(self, v: f64, upper: bool) -> bool {
        let side = |b: f64, closed: bool| match (upper, closed) {
            (true, true) => v <= b,
            (true, false) => v < b,
            (false, true) => v >= b,
            (false, false) => v > b,
        };
        match self {
            End::Closed(b) | End::ClosedCoupled(b) => side(b, true),
            End::Open(b) => side(b, false),
            End::Infinite | End::Depends(..) => true,
        }
    }
}

/// A number as the table prints it: plain, or in exponent form outside `[1e-3, 1e5)`.
fn number(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// The declared range of one numeric config field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bound {
    /// The TOML key path (`coronagraph.focal_mask.diameter_lambda_d`).
    pub key: &'static str,
    /// An integer field (`int` in the table) or a real one (`float`).
    pub integer: bool,
    /// The low end.
    pub lo: End,
    /// The high end.
    pub hi: End,
    /// The unit and any note, as the table prints it.
    pub unit: &'static str,
}

impl Bound {
    /// A real field, finite and within `lo` to `hi`.
    pub const fn real(key: &'static str, lo: End, hi: End, unit: &'static str) -> Self {
        Self {
            key,
            integer: false,
            lo,
            hi,
            unit,
        }
    }

    /// An integer field within `lo` to `hi`.
    pub const fn int(key: &'static str, lo: End, hi: End, unit: &'static str) -> Self {
        Self {
            key,
            integer: true,
            lo,
            hi,
            unit,
        }
    }

    /// This bound with its low end marked as tightened by other fields (`†`): the same check
    /// where another experiment constrains the field further.
    pub const fn coupled_low(self) -> Self {
        let lo = match self.lo {
            End::Closed(v) => End::ClosedCoupled(v),
            other => other,
        };
        Self { lo, ..self }
    }

    /// The range as the table prints it (`[0, 500]`, `(0, inf)`, `[16†, 8192]`).
    pub fn range(&self) -> String {
        self.range_text(true)
    }

    fn range_text(&self, dagger: bool) -> String {
        let open = if self.lo.closed() { '[' } else { '(' };
        let close = if self.hi.closed() { ']' } else { ')' };
        format!(
            "{open}{}, {}{close}",
            self.lo.text(dagger),
            self.hi.text(dagger)
        )
    }

    /// Whether `v` is finite and within the ends this declaration checks.
    pub fn admits(&self, v: f64) -> bool {
        v.is_finite() && self.lo.admits(v, false) && self.hi.admits(v, true)
    }

    /// The allowed range in an error message (`finite, in [0, 500]`, `an integer in [1, 20]`).
    pub fn allowed(&self) -> String {
        if self.integer {
            format!("an integer in {}", self.range_text(false))
        } else {
            format!("finite, in {}", self.range_text(false))
        }
    }

    /// `Ok` when the real `v` is within the declared range, else the config error naming the
    /// field and the range.
    pub fn check(&self, v: f64) -> Result<()> {
        self.check_named(self.key, v)
    }

    /// [`Bound::check`] for an integer field.
    pub fn check_int(&self, v: usize) -> Result<()> {
        if self.admits(v as f64) {
            Ok(())
        } else {
            Err(config_error(self.key, v, self.allowed()))
        }
    }

    /// [`Bound::check`] under another name (an element of an array: `waves[2].cpa`).
    pub fn check_named(&self, name: &str, v: f64) -> Result<()> {
        if self.admits(v) {
            Ok(())
        } else {
            Err(config_error(name, v, self.allowed()))
        }
    }
}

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

/// Declares one crate-visible `const` [`Bound`] per numeric field (`GAIN = Bound::real("loop.gain",
/// Closed(1e-3), Closed(1.999), "—");`, with the [`End`] variants in scope) and the public
/// table that lists them in order. `NAME: Marker = ...` also declares the public marker type
/// of the field's newtype ([`crate::bounded::Real<Marker>`] or [`crate::bounded::Int<Marker>`],
/// checked at parse time).
macro_rules! declare_bounds {
    ($(#[$m:meta])* $vis:vis $table:ident { $($name:ident $(: $marker:ident)? = $e:expr;)* }) => {
        $(pub(crate) const $name: $crate::bounds::Bound = {
            #[allow(unused_imports)]
            use $crate::bounds::{Bound, End::*};
            $e
        };
        $(
            #[doc = concat!("The bound of a config field: `", stringify!($e), "`.")]
            #[derive(Debug, Clone, Copy, PartialEq, Eq)]
            pub struct $marker;
            impl $crate::bounded::Declared for $marker {
                const BOUND: $crate::bounds::Bound = $name;
            }
        )?)*
        $(#[$m])* $vis const $table: &[$crate::bounds::Bound] = &[$($name),*];
    };
}
pub(crate) use declare_bounds;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_render_and_check() {
        let b = Bound::real("a.b", End::Open(0.0), End::Closed(1e-3), "m");
        assert_eq!(b.range(), "(0, 0.001]");
        assert!(b.admits(1e-3) && !b.admits(0.0) && !b.admits(f64::NAN));
        let e = b.check(2e-3).unwrap_err().to_string();
        assert!(
            e.contains("a.b") && e.contains("finite, in (0, 0.001]"),
            "{e}"
        );
        let c = Bound::int("n", End::ClosedCoupled(16.0), End::Closed(1e18), "px");
        assert_eq!(c.range(), "[16†, 1e18]");
        assert_eq!(c.allowed(), "an integer in [16, 1e18]");
        let d = Bound::real("x", End::Closed(0.0), End::Depends("y", false), "");
        assert_eq!(d.range(), "[0, y†)");
        assert!(d.admits(1e300) && !d.admits(-1.0));
        let inf = Bound::real("w", End::Open(0.0), End::Infinite, "m");
        assert_eq!(inf.range(), "(0, inf)");
        assert!(!inf.admits(f64::INFINITY));
    }
}
