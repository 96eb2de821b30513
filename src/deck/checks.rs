//! Value checks shared by every input that names its keys: the deck, the section deck, the vehicle
//! design and the HTTP service. The checks are pure functions returning a [`Violation`] (the value
//! and what is allowed), so each caller can name the offending key in its own error type;
//! [`KeyedCheck::key`] does that for [`DeckError`]. This module also owns `DeckError` itself and
//! the reading of deck text as TOML or JSON.

use nalgebra::Vector3;
use serde::de::DeserializeOwned;
use thiserror::Error;

use crate::solver::error::ModelError;

/// The parser's message (with line and column) is part of the Display text, so the variants carry
/// no separate `source` that error reporters would print a second time.
#[derive(Debug, Error)]
pub enum DeckError {
    /// The text is not valid TOML, or does not fit the deck's types (an unknown or missing key, a
    /// value of the wrong type); the parser's message names the place.
    #[error("cannot parse the deck as TOML: {0}")]
    Toml(toml::de::Error),
    /// The text starts with `{` but is not valid JSON, or does not fit the deck's types.
    #[error("cannot parse the deck as JSON: {0}")]
    Json(serde_json::Error),
    /// The deck parsed but a value failed validation, or the model rejected it; the message names
    /// the key and the problem.
    #[error("invalid deck: {0}")]
    Invalid(ModelError),
}

impl From<toml::de::Error> for DeckError {
    fn from(e: toml::de::Error) -> Self {
        DeckError::Toml(e)
    }
}

impl From<serde_json::Error> for DeckError {
    fn from(e: serde_json::Error) -> Self {
        DeckError::Json(e)
    }
}

impl From<ModelError> for DeckError {
    fn from(e: ModelError) -> Self {
        DeckError::Invalid(e)
    }
}

/// The error for `key` (e.g. `"beam[0] 'spar'.elements"`) with the problem found there.
pub fn invalid(key: impl Into<String>, problem: impl Into<String>) -> DeckError {
    DeckError::Invalid(ModelError::invalid(key, problem))
}

/// Reads TOML, or JSON when the text starts with '{'.
pub fn from_text<T: DeserializeOwned>(text: &str) -> Result<T, DeckError> {
    if text.trim_start().starts_with('{') {
        Ok(serde_json::from_str(text)?)
    } else {
        Ok(toml::from_str(text)?)
    }
}

/// A value that failed a check: the value as written and what is allowed ("a positive number").
/// Its Display, "must be {allowed}, got {value}", reads after the key that holds the value.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("must be {allowed}, got {value}")]
pub struct Violation {
    /// The offending value as written.
    pub value: String,
    /// What is allowed, e.g. "a positive number".
    pub allowed: String,
}

impl Violation {
    /// The violation of `allowed` by `value`.
    pub fn new(value: impl ToString, allowed: impl Into<String>) -> Self {
        Violation {
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}

/// Turns a check's [`Violation`] into a [`DeckError`] that names the key.
pub trait KeyedCheck<T> {
    /// The value, or the violation as a [`DeckError::Invalid`] for `key`.
    fn key(self, key: impl Into<String>) -> Result<T, DeckError>;
}

impl<T> KeyedCheck<T> for Result<T, Violation> {
    fn key(self, key: impl Into<String>) -> Result<T, DeckError> {
        self.map_err(|v| invalid(key, v.to_string()))
    }
}

/// Any finite number.
pub fn finite(v: f64) -> Result<f64, Violation> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(Violation::new(v, "a finite number"))
    }
}

/// A finite number > 0.
pub fn positive(v: f64) -> Result<f64, Violation> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(Violation::new(v, "a positive number"))
    }
}

/// A finite number ≥ 0.
pub fn non_negative(v: f64) -> Result<f64, Violation> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(Violation::new(v, "a non-negative number"))
    }
}

/// A finite number in [lo, hi] (use infinities for open ends).
pub fn range(v: f64, lo: f64, hi: f64) -> Result<f64, Violation> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(v)
    } else {
        Err(Violation::new(
            v,
            format!("a finite number in [{lo}, {hi}]"),
        ))
    }
}

/// A finite number in (0, hi].
pub fn positive_at_most(v: f64, hi: f64) -> Result<f64, Violation> {
    if v.is_finite() && v > 0.0 && v <= hi {
        Ok(v)
    } else {
        Err(Violation::new(v, format!("a finite number in (0, {hi}]")))
    }
}

/// An integer in [lo, hi].
pub fn count(n: usize, lo: usize, hi: usize) -> Result<usize, Violation> {
    if (lo..=hi).contains(&n) {
        Ok(n)
    } else {
        Err(Violation::new(n, format!("an integer in [{lo}, {hi}]")))
    }
}

/// An integer ≥ lo.
pub fn at_least(n: usize, lo: usize) -> Result<usize, Violation> {
    if n >= lo {
        Ok(n)
    } else {
        Err(Violation::new(n, format!("at least {lo}")))
    }
}

/// A vector of finite components.
pub fn finite3(key: &str, a: &[f64; 3]) -> Result<Vector3<f64>, DeckError> {
    if a.iter().all(|v| v.is_finite()) {
        Ok(Vector3::from(*a))
    } else {
        Err(invalid(key, "all components must be finite numbers"))
    }
}

/// A finite non-zero vector, normalised.
pub fn unit(key: &str, a: &[f64; 3]) -> Result<Vector3<f64>, DeckError> {
    let v = finite3(key, a)?;
    if v.norm() == 0.0 {
        return Err(invalid(key, "must be a non-zero vector"));
    }
    Ok(v.normalize())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn violations_say_what_is_allowed() {
        assert_eq!(positive(2.0), Ok(2.0));
        assert_eq!(
            positive(-1.0).unwrap_err().to_string(),
            "must be a positive number, got -1"
        );
        assert!(non_negative(f64::NAN).is_err());
        assert_eq!(non_negative(0.0), Ok(0.0));
        assert_eq!(
            range(1.5, 0.0, 1.0).unwrap_err().allowed,
            "a finite number in [0, 1]"
        );
        assert!(positive_at_most(0.0, 1.0).is_err());
        assert_eq!(count(3, 1, 10), Ok(3));
        assert_eq!(count(0, 1, 10).unwrap_err().value, "0");
        assert!(at_least(0, 1).is_err());
        let e = finite(f64::INFINITY).key("section.pivot").unwrap_err();
        assert_eq!(
            e.to_string(),
            "invalid deck: section.pivot: must be a finite number, got inf"
        );
    }
}
