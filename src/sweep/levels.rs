//! The values one varied parameter takes (`Levels`) as a request writes them: a list, or a range
//! by count or by step. Read by hand rather than as an untagged enum, so that a misspelt key, a
//! negative count or a range with both `count` and `step` gets a message naming the key and the
//! accepted forms; the OpenAPI schema (`sweep::schema`) spells out the same three forms.

use std::fmt;

use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// The accepted forms, as error messages list them.
const FORMS: &str = "a list [v1, v2, …], a range {\"start\", \"stop\", \"count\"} or a range \
                     {\"start\", \"stop\", \"step\"}";

/// The values one parameter takes.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Levels {
    /// The values themselves: numbers, or names (`vein_layout`), or booleans (`rigid_wing`).
    List(Vec<Value>),
    /// `count` values evenly from `start` to `stop`, both included.
    Count {
        /// First value.
        start: f64,
        /// Last value.
        stop: f64,
        /// Number of values, at least 1 (one value is `start`).
        count: usize,
    },
    /// `start`, `start + step`, … up to `stop` (included when the step divides the range).
    Step {
        /// First value.
        start: f64,
        /// Upper (or, with a negative step, lower) end of the range.
        stop: f64,
        /// Increment: non-zero, with the sign of `stop` − `start`.
        step: f64,
    },
}

impl<'de> Deserialize<'de> for Levels {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_any(LevelsVisitor)
    }
}

struct LevelsVisitor;

impl<'de> Visitor<'de> for LevelsVisitor {
    type Value = Levels;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(FORMS)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Levels, A::Error> {
        let mut values = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(1024));
        while let Some(v) = seq.next_element::<Value>()? {
            values.push(v);
        }
        Ok(Levels::List(values))
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Levels, A::Error> {
        let (mut start, mut stop, mut count, mut step) = (None, None, None, None);
        while let Some(key) = map.next_key::<String>()? {
            let duplicate = match key.as_str() {
                "start" => start.replace(map.next_value::<f64>()?).is_some(),
                "stop" => stop.replace(map.next_value::<f64>()?).is_some(),
                "step" => step.replace(map.next_value::<f64>()?).is_some(),
                "count" => count.replace(map.next_value::<Count>()?.0).is_some(),
                other => {
                    return Err(de::Error::custom(format!(
                        "unknown key '{other}'; the accepted forms are {FORMS}"
                    )))
                }
            };
            if duplicate {
                return Err(de::Error::custom(format!("'{key}' is given twice")));
            }
        }
        let (Some(start), Some(stop)) = (start, stop) else {
            let missing = if start.is_none() { "start" } else { "stop" };
            return Err(de::Error::custom(format!(
                "a range needs '{missing}'; the accepted forms are {FORMS}"
            )));
        };
        match (count, step) {
            (Some(count), None) => Ok(Levels::Count { start, stop, count }),
            (None, Some(step)) => Ok(Levels::Step { start, stop, step }),
            (Some(_), Some(_)) => Err(de::Error::custom(format!(
                "a range takes 'count' or 'step', not both; the accepted forms are {FORMS}"
            ))),
            (None, None) => Err(de::Error::custom(format!(
                "a range needs 'count' or 'step'; the accepted forms are {FORMS}"
            ))),
        }
    }
}

/// A range's number of values: any whole number here; `levels_of` refuses 0 with its own message.
struct Count(usize);

impl<'de> Deserialize<'de> for Count {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct CountVisitor;
        impl Visitor<'_> for CountVisitor {
            type Value = Count;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a whole number of values")
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Count, E> {
                usize::try_from(v)
                    .map(Count)
                    .map_err(|_| E::custom(format!("{v} values are too many")))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Count, E> {
                match u64::try_from(v) {
                    Ok(v) => self.visit_u64(v),
                    Err(_) => Err(E::custom(format!(
                        "{v} is negative; a count is a whole number of values, at least 1 (the \
                         accepted forms are {FORMS})"
                    ))),
                }
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Count, E> {
                // Below 2^53 every whole double is exact, so the cast loses nothing.
                if v.fract() == 0.0 && (0.0..9.0e15).contains(&v) {
                    self.visit_u64(v as u64)
                } else {
                    Err(E::custom(format!(
                        "{v} is not a count; a count is a whole number of values, at least 1 (the \
                         accepted forms are {FORMS})"
                    )))
                }
            }
        }
        deserializer.deserialize_any(CountVisitor)
    }
}

#[cfg(all(test, feature = "service"))]
mod tests {
    use super::*;

    fn parse(json: &str) -> Result<Levels, String> {
        let mut de = serde_json::Deserializer::from_str(json);
        serde_path_to_error::deserialize::<_, Levels>(&mut de).map_err(|e| {
            let path = e.path().to_string();
            format!("{path} | {}", e.into_inner())
        })
    }

    #[test]
    fn the_three_forms_parse() {
        assert_eq!(
            parse("[10, 12.5, \"x\"]"),
            Ok(Levels::List(vec![10.into(), 12.5.into(), "x".into()]))
        );
        assert_eq!(
            parse(r#"{"start": 9, "stop": 14, "count": 6}"#),
            Ok(Levels::Count {
                start: 9.0,
                stop: 14.0,
                count: 6
            })
        );
        assert_eq!(
            parse(r#"{"stop": 14, "step": 0.5, "start": 9}"#),
            Ok(Levels::Step {
                start: 9.0,
                stop: 14.0,
                step: 0.5
            })
        );
    }

    #[test]
    fn wrong_forms_name_the_key_and_list_the_accepted_ones() {
        for (json, path, words) in [
            (
                r#"{"start": 9, "stop": 14, "count": 6, "step": 1}"#,
                ".",
                "not both",
            ),
            (
                r#"{"start": 9, "stop": 14, "cout": 6}"#,
                ".",
                "unknown key 'cout'",
            ),
            (
                r#"{"start": 9, "stop": 14}"#,
                ".",
                "needs 'count' or 'step'",
            ),
            (r#"{"start": 9, "count": 3}"#, ".", "needs 'stop'"),
            (
                r#"{"start": 9, "stop": 14, "count": -3}"#,
                "count",
                "-3 is negative",
            ),
            (
                r#"{"start": 9, "stop": 14, "count": 2.5}"#,
                "count",
                "2.5 is not a count",
            ),
            (
                r#"{"start": "a", "stop": 14, "count": 2}"#,
                "start",
                "invalid type",
            ),
            (r#""9 to 14""#, ".", "a list [v1, v2, …]"),
        ] {
            let err = parse(json).expect_err(json);
            let (at, message) = err.split_once(" | ").expect("path | message");
            assert_eq!(at, path, "{json}: {err}");
            assert!(message.contains(words), "{json}: {err}");
        }
        for wrong in [
            r#"{"start": 9, "stop": 14, "cout": 6}"#,
            r#"{"start": 9, "stop": 14, "count": -3}"#,
            r#"{"start": 9, "stop": 14, "count": 2.5}"#,
        ] {
            let err = parse(wrong).expect_err(wrong);
            assert!(err.contains(FORMS), "{err}");
        }
    }
}
