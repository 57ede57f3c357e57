//! Whether every number in a value is finite, found by walking its serde
//! form: a loaded FMU state is checked field by field without a list of
//! fields to keep in step with the structs (a new field is covered at once).
//! The walk allocates nothing; only a failure formats the field's path.

use serde::ser::{self, Serialize};

/// The path of the first NaN or infinite number in `value`
/// (`system.plant.state.velocity`), or `None` if every number is finite.
pub fn non_finite_field<T: Serialize + ?Sized>(value: &T) -> Option<String> {
    let mut walk = Walk::default();
    match value.serialize(&mut walk) {
        Ok(()) => None,
        Err(NonFinite) => Some(walk.path()),
    }
}

/// Struct fields deeper than this are still checked, only not named.
const DEPTH: usize = 16;

#[derive(Default)]
struct Walk {
    names: [&'static str; DEPTH],
    depth: usize,
}

impl Walk {
    fn path(&self) -> String {
        let named = self.depth.min(DEPTH);
        let path = self.names[..named].join(".");
        if path.is_empty() {
            "(top level)".into()
        } else {
            path
        }
    }

    fn number(&mut self, x: f64) -> Result<(), NonFinite> {
        if x.is_finite() {
            Ok(())
        } else {
            Err(NonFinite)
        }
    }

    fn field<T: Serialize + ?Sized>(
        &mut self,
        name: &'static str,
        value: &T,
    ) -> Result<(), NonFinite> {
        if self.depth < DEPTH {
            self.names[self.depth] = name;
        }
        self.depth += 1;
        value.serialize(&mut *self)?;
        // Not reached on failure: the path stays where the number was.
        self.depth -= 1;
        Ok(())
    }
}

#[derive(Debug)]
struct NonFinite;

impl std::fmt::Display for NonFinite {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("a number is not finite")
    }
}

impl std::error::Error for NonFinite {}

impl ser::Error for NonFinite {
    fn custom<T: std::fmt::Display>(_: T) -> Self {
        NonFinite
    }
}

type R = Result<(), NonFinite>;

/// Every integer, string and tag is fine; floats are checked.
impl ser::Serializer for &mut Walk {
    type Ok = ();
    type Error = NonFinite;
    type SerializeSeq = Self;
    type SerializeTuple = Self;
    type SerializeTupleStruct = Self;
    type SerializeTupleVariant = Self;
    type SerializeMap = Self;
    type SerializeStruct = Self;
    type SerializeStructVariant = Self;

    fn serialize_f64(self, v: f64) -> R {
        self.number(v)
    }
    fn serialize_f32(self, v: f32) -> R {
        self.number(v as f64)
    }
    fn serialize_bool(self, _: bool) -> R {
        Ok(())
    }
    fn serialize_i8(self, _: i8) -> R {
        Ok(())
    }
    fn serialize_i16(self, _: i16) -> R {
        Ok(())
    }
    fn serialize_i32(self, _: i32) -> R {
        Ok(())
    }
    fn serialize_i64(self, _: i64) -> R {
        Ok(())
    }
    fn serialize_u8(self, _: u8) -> R {
        Ok(())
    }
    fn serialize_u16(self, _: u16) -> R {
        Ok(())
    }
    fn serialize_u32(self, _: u32) -> R {
        Ok(())
    }
    fn serialize_u64(self, _: u64) -> R {
        Ok(())
    }
    fn serialize_u128(self, _: u128) -> R {
        Ok(())
    }
    fn serialize_i128(self, _: i128) -> R {
        Ok(())
    }
    fn serialize_char(self, _: char) -> R {
        Ok(())
    }
    fn serialize_str(self, _: &str) -> R {
        Ok(())
    }
    fn serialize_bytes(self, _: &[u8]) -> R {
        Ok(())
    }
    fn serialize_none(self) -> R {
        Ok(())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, value: &T) -> R {
        value.serialize(self)
    }
    fn serialize_unit(self) -> R {
        Ok(())
    }
    fn serialize_unit_struct(self, _: &'static str) -> R {
        Ok(())
    }
    fn serialize_unit_variant(self, _: &'static str, _: u32, _: &'static str) -> R {
        Ok(())
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(self, _: &'static str, v: &T) -> R {
        v.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        v: &T,
    ) -> R {
        self.field(variant, v)
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Self, NonFinite> {
        Ok(self)
    }
    fn serialize_tuple(self, _: usize) -> Result<Self, NonFinite> {
        Ok(self)
    }
    fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Self, NonFinite> {
        Ok(self)
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self, NonFinite> {
        Ok(self)
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Self, NonFinite> {
        Ok(self)
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Self, NonFinite> {
        Ok(self)
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self, NonFinite> {
        Ok(self)
    }
}

macro_rules! elements {
    ($($trait:ident :: $method:ident),+) => {$(
        impl ser::$trait for &mut Walk {
            type Ok = ();
            type Error = NonFinite;
            fn $method<T: Serialize + ?Sized>(&mut self, v: &T) -> R {
                v.serialize(&mut **self)
            }
            fn end(self) -> R {
                Ok(())
            }
        }
    )+};
}

elements!(
    SerializeSeq::serialize_element,
    SerializeTuple::serialize_element,
    SerializeTupleStruct::serialize_field,
    SerializeTupleVariant::serialize_field
);

impl ser::SerializeMap for &mut Walk {
    type Ok = ();
    type Error = NonFinite;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, k: &T) -> R {
        k.serialize(&mut **self)
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, v: &T) -> R {
        v.serialize(&mut **self)
    }
    fn end(self) -> R {
        Ok(())
    }
}

macro_rules! named_fields {
    ($($trait:ident),+) => {$(
        impl ser::$trait for &mut Walk {
            type Ok = ();
            type Error = NonFinite;
            fn serialize_field<T: Serialize + ?Sized>(&mut self, name: &'static str, v: &T) -> R {
                self.field(name, v)
            }
            fn end(self) -> R {
                Ok(())
            }
        }
    )+};
}

named_fields!(SerializeStruct, SerializeStructVariant);

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Serialize)]
    struct Inner {
        ok: f64,
        bad: Option<f64>,
    }

    #[derive(serde::Serialize)]
    struct Outer {
        n: u64,
        list: [f64; 2],
        inner: Inner,
    }

    #[test]
    fn names_the_first_non_finite_field() {
        let mut v = Outer {
            n: 3,
            list: [1.0, 2.0],
            inner: Inner { ok: 1.0, bad: None },
        };
        assert_eq!(non_finite_field(&v), None);
        v.inner.bad = Some(f64::NAN);
        assert_eq!(non_finite_field(&v).as_deref(), Some("inner.bad"));
        v.list[1] = f64::INFINITY;
        assert_eq!(non_finite_field(&v).as_deref(), Some("list"));
    }
}
