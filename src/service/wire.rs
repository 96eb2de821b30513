//! The names a serde type accepts on the wire, read from its `Deserialize` implementation: the
//! variants of an enum, the fields of a struct. Error messages and the query extractor list
//! them from here, so the serde attributes stay the one place that spells them.

use std::fmt;

use serde::de::{self, DeserializeOwned, IntoDeserializer, Visitor};

/// What a type asked the deserializer for.
#[derive(Debug)]
enum Asked {
    Names(&'static [&'static str]),
    Other(String),
}

impl fmt::Display for Asked {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Names(names) => write!(f, "names {names:?}"),
            Self::Other(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for Asked {}

impl de::Error for Asked {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        Self::Other(msg.to_string())
    }
}

/// A deserializer that answers nothing and records the names it was asked about.
struct Introspect;

impl<'de> de::Deserializer<'de> for Introspect {
    type Error = Asked;

    fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Asked> {
        Err(Asked::Other("not an enum or a struct".into()))
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _: &'static str,
        variants: &'static [&'static str],
        _: V,
    ) -> Result<V::Value, Asked> {
        Err(Asked::Names(variants))
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _: &'static str,
        fields: &'static [&'static str],
        _: V,
    ) -> Result<V::Value, Asked> {
        Err(Asked::Names(fields))
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
        option unit unit_struct newtype_struct seq tuple tuple_struct map identifier ignored_any
    }
}

/// The wire names of an enum's variants or a struct's fields, in declaration order; empty for
/// other types.
pub fn names<T: DeserializeOwned>() -> &'static [&'static str] {
    match T::deserialize(Introspect) {
        Err(Asked::Names(names)) => names,
        _ => &[],
    }
}

/// The variant of a unit-variant enum that `text` names.
pub fn parse<T: DeserializeOwned>(text: &str) -> Option<T> {
    let de: de::value::StrDeserializer<'_, de::value::Error> = text.into_deserializer();
    T::deserialize(de).ok()
}

/// The choices as the API's messages put them: `a or b`, or `one of a, b, c`.
pub fn choices(names: &[&str]) -> String {
    match names {
        [a, b] => format!("{a} or {b}"),
        _ => format!("one of {}", names.join(", ")),
    }
}

/// `text` as a variant of `T`, or the message `'text' is not one of …`.
pub fn variant<T: DeserializeOwned>(text: &str) -> Result<T, String> {
    parse(text).ok_or_else(|| format!("'{text}' is not {}", choices(names::<T>())))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, PartialEq, serde::Deserialize)]
    #[serde(rename_all = "snake_case")]
    enum Colour {
        DeepRed,
        Blue,
    }

    #[derive(serde::Deserialize)]
    #[allow(dead_code)]
    struct Query {
        sort: Option<String>,
        #[serde(rename = "filter")]
        filters: Vec<String>,
    }

    #[test]
    fn names_come_from_serde() {
        assert_eq!(names::<Colour>(), ["deep_red", "blue"]);
        assert_eq!(names::<Query>(), ["sort", "filter"]);
        assert!(names::<String>().is_empty());
    }

    #[test]
    fn variants_parse_by_wire_name() {
        assert_eq!(parse::<Colour>("deep_red"), Some(Colour::DeepRed));
        assert_eq!(parse::<Colour>("DeepRed"), None);
        assert_eq!(
            variant::<Colour>("green"),
            Err("'green' is not deep_red or blue".to_string())
        );
        assert_eq!(choices(&["a", "b", "c"]), "one of a, b, c");
    }
}
