//! The assertion of the run targets: every number a run returns is finite. Summaries are
//! walked through their `Serialize` impl (a serializer that visits every field, sequence and
//! map value and fails at the first NaN or infinity, naming its path); arrays are walked
//! element by element.

use num_complex::Complex64;
use serde::ser::{self, Serialize};
use std::fmt;

/// A non-finite number at a path of a summary (or a serializer message).
#[derive(Debug)]
pub struct NonFinite(String);

impl fmt::Display for NonFinite {
    fn fmt(&self, formatter: &mut fmt::Formatter) -> fmt::Result {
        formatter.write_str(&self.0)
    }
}

impl std::error::Error for NonFinite {}

impl ser::Error for NonFinite {
    fn custom<T: fmt::Display>(message: T) -> Self {
        NonFinite(message.to_string())
    }
}

/// Panics unless every number in `value` (as serialized) is finite.
pub fn summary<T: Serialize>(name: &str, value: &T) {
    summary_except(name, value, &|_| false);
}

/// [`summary`], except that a NaN is accepted at the paths where `sentinel` is true (a NaN the
/// crate documents as "not applicable"; an infinity never is).
pub fn summary_except<T: Serialize>(name: &str, value: &T, sentinel: &dyn Fn(&str) -> bool) {
    if let Err(error) = value.serialize(Walker(name.to_string(), sentinel)) {
        panic!("non-finite summary number: {error}");
    }
}

/// Panics unless every element of `values` is finite.
pub fn reals<'a>(name: &str, values: impl IntoIterator<Item = &'a f64>) {
    if let Some((index, value)) = values.into_iter().enumerate().find(|(_, v)| !v.is_finite()) {
        panic!("non-finite output: {name}[{index}] = {value}");
    }
}

/// Panics unless every element of `values` is finite.
pub fn complexes<'a>(name: &str, values: impl IntoIterator<Item = &'a Complex64>) {
    if let Some((index, value)) = values.into_iter().enumerate().find(|(_, v)| !v.is_finite()) {
        panic!("non-finite output: {name}[{index}] = {value}");
    }
}

/// The serializer that checks; its state is the path of the value it is given and the paths
/// where a NaN is a documented sentinel.
struct Walker<'a>(String, &'a dyn Fn(&str) -> bool);

/// A compound value (struct, sequence, map) being walked: its path, the next index and the
/// sentinel paths.
struct Compound<'a>(String, usize, &'a dyn Fn(&str) -> bool);

impl Compound<'_> {
    fn child<T: Serialize + ?Sized>(&mut self, key: &str, value: &T) -> Result<(), NonFinite> {
        let path = if key.is_empty() {
            self.1 += 1;
            format!("{}[{}]", self.0, self.1 - 1)
        } else {
            format!("{}.{key}", self.0)
        };
        value.serialize(Walker(path, self.2))
    }
}

macro_rules! accept {
    ($($method:ident: $type:ty),*) => {
        $(fn $method(self, _: $type) -> Result<(), NonFinite> { Ok(()) })*
    };
}

impl<'a> ser::Serializer for Walker<'a> {
    type Ok = ();
    type Error = NonFinite;
    type SerializeSeq = Compound<'a>;
    type SerializeTuple = Compound<'a>;
    type SerializeTupleStruct = Compound<'a>;
    type SerializeTupleVariant = Compound<'a>;
    type SerializeMap = Compound<'a>;
    type SerializeStruct = Compound<'a>;
    type SerializeStructVariant = Compound<'a>;

    accept!(serialize_bool: bool, serialize_i8: i8, serialize_i16: i16, serialize_i32: i32,
        serialize_i64: i64, serialize_u8: u8, serialize_u16: u16, serialize_u32: u32,
        serialize_u64: u64, serialize_char: char, serialize_str: &str, serialize_bytes: &[u8],
        serialize_unit_struct: &'static str);

    fn serialize_f32(self, value: f32) -> Result<(), NonFinite> {
        self.serialize_f64(f64::from(value))
    }
    fn serialize_f64(self, value: f64) -> Result<(), NonFinite> {
        if value.is_finite() || (value.is_nan() && (self.1)(&self.0)) {
            Ok(())
        } else {
            Err(NonFinite(format!("{} = {value}", self.0)))
        }
    }
    fn serialize_none(self) -> Result<(), NonFinite> {
        Ok(())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, value: &T) -> Result<(), NonFinite> {
        value.serialize(self)
    }
    fn serialize_unit(self) -> Result<(), NonFinite> {
        Ok(())
    }
    fn serialize_unit_variant(self, _: &str, _: u32, _: &str) -> Result<(), NonFinite> {
        Ok(())
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        _: &str,
        value: &T,
    ) -> Result<(), NonFinite> {
        value.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &str,
        _: u32,
        variant: &str,
        value: &T,
    ) -> Result<(), NonFinite> {
        value.serialize(Walker(format!("{}.{variant}", self.0), self.1))
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Compound<'a>, NonFinite> {
        Ok(Compound(self.0, 0, self.1))
    }
    fn serialize_tuple(self, _: usize) -> Result<Compound<'a>, NonFinite> {
        Ok(Compound(self.0, 0, self.1))
    }
    fn serialize_tuple_struct(self, _: &str, _: usize) -> Result<Compound<'a>, NonFinite> {
        Ok(Compound(self.0, 0, self.1))
    }
    fn serialize_tuple_variant(
        self,
        _: &str,
        _: u32,
        variant: &str,
        _: usize,
    ) -> Result<Compound<'a>, NonFinite> {
        Ok(Compound(format!("{}.{variant}", self.0), 0, self.1))
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Compound<'a>, NonFinite> {
        Ok(Compound(self.0, 0, self.1))
    }
    fn serialize_struct(self, _: &str, _: usize) -> Result<Compound<'a>, NonFinite> {
        Ok(Compound(self.0, 0, self.1))
    }
    fn serialize_struct_variant(
        self,
        _: &str,
        _: u32,
        variant: &str,
        _: usize,
    ) -> Result<Compound<'a>, NonFinite> {
        Ok(Compound(format!("{}.{variant}", self.0), 0, self.1))
    }
}

macro_rules! elements {
    ($($trait:ident :: $method:ident),*) => {
        $(impl ser::$trait for Compound<'_> {
            type Ok = ();
            type Error = NonFinite;
            fn $method<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), NonFinite> {
                self.child("", value)
            }
            fn end(self) -> Result<(), NonFinite> {
                Ok(())
            }
        })*
    };
}
elements!(
    SerializeSeq::serialize_element,
    SerializeTuple::serialize_element,
    SerializeTupleStruct::serialize_field,
    SerializeTupleVariant::serialize_field
);

macro_rules! fields {
    ($($trait:ident),*) => {
        $(impl ser::$trait for Compound<'_> {
            type Ok = ();
            type Error = NonFinite;
            fn serialize_field<T: Serialize + ?Sized>(
                &mut self,
                key: &'static str,
                value: &T,
            ) -> Result<(), NonFinite> {
                self.child(key, value)
            }
            fn end(self) -> Result<(), NonFinite> {
                Ok(())
            }
        })*
    };
}
fields!(SerializeStruct, SerializeStructVariant);

impl ser::SerializeMap for Compound<'_> {
    type Ok = ();
    type Error = NonFinite;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, _: &T) -> Result<(), NonFinite> {
        Ok(())
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), NonFinite> {
        self.child("", value)
    }
    fn end(self) -> Result<(), NonFinite> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Serialize)]
    struct Nested {
        values: Vec<(f64, Option<f64>)>,
    }

    /// A NaN deep in a summary is found, with its path; a finite one passes; a sentinel
    /// path accepts a NaN but not an infinity.
    #[test]
    fn finds_a_nan_in_a_nested_summary() {
        let none = &|_: &str| false;
        let finite = Nested {
            values: vec![(1.0, None), (2.0, Some(3.0))],
        };
        assert!(finite.serialize(Walker("s".into(), none)).is_ok());
        let bad = Nested {
            values: vec![(1.0, None), (2.0, Some(f64::NAN))],
        };
        let error = bad.serialize(Walker("s".into(), none)).unwrap_err();
        assert_eq!(error.to_string(), "s.values[1][1] = NaN");
        let sentinel = &|path: &str| path == "s.values[1][1]";
        assert!(bad.serialize(Walker("s".into(), sentinel)).is_ok());
        let infinite = Nested {
            values: vec![(1.0, None), (2.0, Some(f64::INFINITY))],
        };
        assert!(infinite.serialize(Walker("s".into(), sentinel)).is_err());
    }
}
