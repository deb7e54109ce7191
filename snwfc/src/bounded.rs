//! Newtypes for the constrained numbers of the configs: a field of type [`Real<B>`] (a float)
//! or [`Int<B>`] (an integer), both a [`Bounded`] number, holds only values within the bound
//! its marker `B` declares ([`Declared::BOUND`], one row of the README's "Validated
//! parameters", [`crate::bounds`]).
//! Deserialisation goes through that bound, so a value out of range fails at parse time with
//! the one line that names the TOML key and the allowed range (the same
//! [`optics_core::ParamError`] that `validate()` returns); the value serialises back as the
//! plain number, so the TOML and JSON of a config are unchanged. The markers are declared with
//! the bounds (`declare_bounds!`: `WAVELENGTH: Wavelength = Bound::real(...)`); a field whose
//! bound also depends on other fields keeps that cross-check in its `validate()`.

use crate::bounds::Bound;
use crate::error::Result;
use serde::{de::Error as _, Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;
use std::marker::PhantomData;

/// A marker type that declares the bound of one config field.
pub trait Declared {
    /// The field's declared bound (its TOML key, range and unit).
    const BOUND: Bound;
}

/// A number of a config field within the bound `B` declares: [`Real`] or [`Int`].
pub struct Bounded<T, B>(T, PhantomData<B>);

/// A float config field within the bound `B` declares (finite, within its ends).
pub type Real<B> = Bounded<f64, B>;

/// An integer config field within the bound `B` declares.
pub type Int<B> = Bounded<usize, B>;

/// The numbers a [`Bounded`] holds: checked against a [`Bound`] as a real or an integer.
pub trait Number: Copy + PartialEq + fmt::Debug + fmt::Display + Serialize {
    /// `Ok` when `self` is within `bound`, else its config error.
    fn check(self, bound: &Bound) -> Result<()>;
}

impl Number for f64 {
    fn check(self, bound: &Bound) -> Result<()> {
        bound.check(self)
    }
}

impl Number for usize {
    fn check(self, bound: &Bound) -> Result<()> {
        bound.check_int(self)
    }
}

impl<T: Number, B: Declared> Bounded<T, B> {
    /// `v` when it is within the declared bound, else the error naming the field and range.
    pub fn new(v: T) -> Result<Self> {
        v.check(&B::BOUND)?;
        Ok(Self(v, PhantomData))
    }

    /// A preset's value.
    ///
    /// # Panics
    /// When `v` is outside the declared bound: a preset written out of its own range (the
    /// presets' tests validate each one).
    pub fn of(v: T) -> Self {
        Self::new(v).unwrap_or_else(|e| panic!("preset: {e}"))
    }
}

impl<T: Copy, B> Bounded<T, B> {
    /// The value.
    pub const fn get(self) -> T {
        self.0
    }
}

// By hand rather than derived: the marker needs none of these traits, and `Debug` and
// `Display` show the number alone.
impl<T: Copy, B> Clone for Bounded<T, B> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T: Copy, B> Copy for Bounded<T, B> {}
impl<T: PartialEq, B> PartialEq for Bounded<T, B> {
    fn eq(&self, other: &Self) -> bool {
        self.0 == other.0
    }
}
impl<T: Eq, B> Eq for Bounded<T, B> {}
impl<T: fmt::Debug, B> fmt::Debug for Bounded<T, B> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}
impl<T: fmt::Display, B> fmt::Display for Bounded<T, B> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

impl<T: Serialize, B> Serialize for Bounded<T, B> {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        self.0.serialize(s)
    }
}

/// Deserialised through the declared bound: a value out of range is a parse error, the one
/// line of [`Bound::check`].
impl<'de, T: Number + Deserialize<'de>, B: Declared> Deserialize<'de> for Bounded<T, B> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        Self::new(T::deserialize(d)?).map_err(D::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bounds::End;
    use proptest::prelude::*;

    struct Fraction;
    impl Declared for Fraction {
        const BOUND: Bound = Bound::real("a.fraction", End::Closed(0.0), End::Open(1.0), "");
    }
    struct Count;
    impl Declared for Count {
        const BOUND: Bound = Bound::int("a.count", End::Closed(1.0), End::Closed(20.0), "");
    }

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Table {
        fraction: Real<Fraction>,
        count: Int<Count>,
    }

    fn parse(text: &str) -> std::result::Result<Table, String> {
        toml::from_str(text).map_err(|e| e.message().to_string())
    }

    #[test]
    fn the_ends_are_accepted_or_refused_at_parse_time_naming_the_key() {
        let t = parse("fraction = 0.0\ncount = 20\n").unwrap();
        assert_eq!((t.fraction.get(), t.count.get()), (0.0, 20));
        // Serialised back as the plain numbers.
        assert_eq!(toml::to_string(&t).unwrap(), "fraction = 0.0\ncount = 20\n");
        let e = parse("fraction = 1.0\ncount = 1\n").unwrap_err();
        assert_eq!(
            e,
            "a.fraction = 1 is out of range: allowed finite, in [0, 1)"
        );
        let e = parse("fraction = 0.5\ncount = 0\n").unwrap_err();
        assert_eq!(
            e,
            "a.count = 0 is out of range: allowed an integer in [1, 20]"
        );
        assert!(parse("fraction = nan\ncount = 1\n").is_err());
        assert!(parse("fraction = 0.5\ncount = 21\n").is_err());
        assert!(Real::<Fraction>::new(f64::INFINITY).is_err());
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            rng_seed: proptest::test_runner::RngSeed::Fixed(14),
            ..ProptestConfig::default()
        })]
        /// A value is accepted exactly when the declaration admits it, and parses back to
        /// itself.
        #[test]
        fn accepted_exactly_within_the_declaration(v in -0.5f64..1.5, n in 0usize..40) {
            prop_assert_eq!(Real::<Fraction>::new(v).is_ok(), (0.0..1.0).contains(&v));
            prop_assert_eq!(Int::<Count>::new(n).is_ok(), (1..=20).contains(&n));
            if let (Ok(f), Ok(c)) = (Real::<Fraction>::new(v), Int::<Count>::new(n)) {
                let t = Table { fraction: f, count: c };
                prop_assert_eq!(parse(&toml::to_string(&t).unwrap()).unwrap(), t);
            }
        }
    }
}
