//! The validation gate: field errors that name the field (a JSON pointer), a machine-readable
//! code, the reason and the limit, collected all at once.
//!
//! Deserializing is not validating: the core accepts only the validated types
//! ([`ValidScenario`], and `request::ValidRequest` around it), which can be made only here.

use std::ops::Deref;

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::scenario::Scenario;

/// What is wrong with a field, for programs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Code {
    /// The body is not JSON at all.
    InvalidJson,
    /// The value has the wrong JSON type (e.g. a string where a number belongs, or `null`).
    WrongType,
    /// The key is not a field of this object.
    UnknownField,
    /// The string is not one of the allowed names (a preset, an option).
    UnknownValue,
    /// A required field is missing.
    Required,
    /// A number is not finite.
    NotFinite,
    /// A number lies outside its range (see `limit`).
    OutOfRange,
    /// The value contradicts another field (named in `reason`).
    Inconsistent,
    /// The request would exceed a documented cap of the service (steps, series, cases).
    TooLarge,
}

/// An inclusive or exclusive numeric range.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Bound {
    pub minimum: f64,
    pub maximum: f64,
    /// Whether `minimum` itself is excluded.
    #[serde(default)]
    pub exclusive_minimum: bool,
    /// Whether `maximum` itself is excluded.
    #[serde(default)]
    pub exclusive_maximum: bool,
}

impl Bound {
    /// `minimum ≤ v ≤ maximum`.
    pub const fn closed(minimum: f64, maximum: f64) -> Bound {
        Bound {
            minimum,
            maximum,
            exclusive_minimum: false,
            exclusive_maximum: false,
        }
    }

    /// `0 < v ≤ maximum`.
    pub const fn positive(maximum: f64) -> Bound {
        Bound {
            minimum: 0.0,
            maximum,
            exclusive_minimum: true,
            exclusive_maximum: false,
        }
    }

    /// `0 ≤ v ≤ maximum`.
    pub const fn up_to(maximum: f64) -> Bound {
        Bound::closed(0.0, maximum)
    }

    pub fn contains(&self, v: f64) -> bool {
        let above = if self.exclusive_minimum {
            v > self.minimum
        } else {
            v >= self.minimum
        };
        let below = if self.exclusive_maximum {
            v < self.maximum
        } else {
            v <= self.maximum
        };
        above && below
    }

    fn describe(&self) -> String {
        let lo = if self.exclusive_minimum {
            "greater than"
        } else {
            "at least"
        };
        let hi = if self.exclusive_maximum {
            "less than"
        } else {
            "at most"
        };
        format!("{lo} {} and {hi} {}", self.minimum, self.maximum)
    }
}

/// A field that failed validation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema, thiserror::Error)]
#[error("{pointer}: {reason}")]
pub struct FieldError {
    /// JSON pointer (RFC 6901) of the field in the document that was sent, e.g.
    /// `/scenario/robot/mass_kg`; `""` is the whole document.
    pub pointer: String,
    pub code: Code,
    /// A sentence for people.
    pub reason: String,
    /// The range the value must lie in, for `out_of_range`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limit: Option<Bound>,
}

impl FieldError {
    pub fn new(pointer: impl Into<String>, code: Code, reason: impl Into<String>) -> Self {
        FieldError {
            pointer: pointer.into(),
            code,
            reason: reason.into(),
            limit: None,
        }
    }

    /// The same error under a parent pointer (e.g. `/cases/3`).
    pub fn under(mut self, prefix: &str) -> Self {
        self.pointer = format!("{prefix}{}", self.pointer);
        self
    }
}

/// Why an input was rejected: every offending field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema, thiserror::Error)]
#[error("invalid input: {}", .errors.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("; "))]
pub struct ValidationErrors {
    pub errors: Vec<FieldError>,
}

impl From<FieldError> for ValidationErrors {
    fn from(e: FieldError) -> Self {
        ValidationErrors { errors: vec![e] }
    }
}

impl ValidationErrors {
    /// Every error under a parent pointer.
    pub fn under(self, prefix: &str) -> Self {
        ValidationErrors {
            errors: self.errors.into_iter().map(|e| e.under(prefix)).collect(),
        }
    }
}

/// Turns a deserialization error into a field error with the JSON pointer of the offending
/// value. serde reports one error at a time; the path comes from `serde_path_to_error`.
pub fn from_serde(e: serde_path_to_error::Error<serde_json::Error>) -> FieldError {
    use serde_path_to_error::Segment;
    let mut pointer = String::new();
    for segment in e.path().iter() {
        match segment {
            Segment::Seq { index } => pointer.push_str(&format!("/{index}")),
            Segment::Map { key } => {
                pointer.push('/');
                pointer.push_str(&key.replace('~', "~0").replace('/', "~1"));
            }
            Segment::Enum { variant } => {
                pointer.push('/');
                pointer.push_str(variant);
            }
            Segment::Unknown => pointer.push_str("/?"),
        }
    }
    let inner = e.into_inner();
    let message = inner.to_string();
    // serde's messages end with " at line L column C"; the pointer says where.
    let message = match message.rfind(" at line ") {
        Some(i) => message[..i].to_owned(),
        None => message,
    };
    let code = if inner.is_syntax() || inner.is_eof() {
        Code::InvalidJson
    } else if message.starts_with("unknown field") {
        Code::UnknownField
    } else if message.starts_with("unknown variant") {
        Code::UnknownValue
    } else if message.starts_with("missing field") {
        Code::Required
    } else {
        Code::WrongType
    };
    // A missing field is reported at its parent: name the field itself.
    if let Some(field) = message
        .strip_prefix("missing field `")
        .and_then(|r| r.strip_suffix('`'))
    {
        pointer = format!("{pointer}/{field}");
        return FieldError::new(pointer, code, "is required");
    }
    // serde_path_to_error's path already ends with an unknown key.
    let reason = match message.strip_prefix("unknown field `") {
        Some(rest) => match rest.split_once('`') {
            Some((_, expected)) => format!(
                "unknown field{}",
                expected.replacen(", expected", "; expected", 1)
            ),
            None => message.clone(),
        },
        None => message.clone(),
    };
    FieldError::new(pointer, code, reason)
}

/// Parses a JSON value as `T`, naming the offending field on failure.
pub fn parse<T: serde::de::DeserializeOwned>(value: &serde_json::Value) -> Result<T, FieldError> {
    serde_path_to_error::deserialize(value).map_err(from_serde)
}

/// Parses JSON text as `T`, naming the offending field on failure.
pub fn parse_str<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, FieldError> {
    let mut de = serde_json::Deserializer::from_str(text);
    let value: T = serde_path_to_error::deserialize(&mut de).map_err(from_serde)?;
    de.end()
        .map_err(|e| FieldError::new("", Code::InvalidJson, format!("trailing characters: {e}")))?;
    Ok(value)
}

/// Collects field errors; in schema mode it also records every static range it checks, so that
/// the JSON Schema carries the same limits the validator applies.
#[derive(Default)]
pub struct Checker {
    pub errors: Vec<FieldError>,
    /// (pointer, range) of every `range` check made.
    pub ranges: Vec<(String, Bound)>,
}

impl Checker {
    pub fn fail(&mut self, pointer: impl Into<String>, code: Code, reason: impl Into<String>) {
        self.errors.push(FieldError::new(pointer, code, reason));
    }

    /// Checks that `v` is finite and within `bound`.
    pub fn range(&mut self, pointer: impl Into<String>, v: f64, bound: Bound) -> bool {
        let pointer = pointer.into();
        self.ranges.push((pointer.clone(), bound));
        if !v.is_finite() {
            self.fail(
                pointer,
                Code::NotFinite,
                format!("must be a finite number, got {v}"),
            );
            false
        } else if !bound.contains(v) {
            self.errors.push(FieldError {
                pointer,
                code: Code::OutOfRange,
                reason: format!("must be {}, got {v}", bound.describe()),
                limit: Some(bound),
            });
            false
        } else {
            true
        }
    }

    /// Checks each `(field, value, range)` under `prefix`.
    pub fn ranges(&mut self, prefix: &str, items: &[(&str, f64, Bound)]) {
        for &(field, v, bound) in items {
            self.range(format!("{prefix}/{field}"), v, bound);
        }
    }

    /// Checks a table's breakpoints: at least 2, finite, strictly increasing, not negative.
    pub fn breakpoints(&mut self, pointer: &str, v: &[f64]) -> bool {
        let reason = if v.len() < 2 {
            format!("needs at least 2 breakpoints, got {}", v.len())
        } else if v.len() > MAX_TABLE_POINTS {
            format!(
                "has {} breakpoints; at most {MAX_TABLE_POINTS} are allowed",
                v.len()
            )
        } else if v.iter().any(|x| !x.is_finite()) {
            "must contain finite numbers only".into()
        } else if v.windows(2).any(|w| w[1] <= w[0]) {
            "breakpoints must be strictly increasing".into()
        } else if v[0] < 0.0 {
            format!("breakpoints must not be negative, got {}", v[0])
        } else {
            return true;
        };
        let code = if v.len() > MAX_TABLE_POINTS {
            Code::TooLarge
        } else {
            Code::Inconsistent
        };
        self.fail(pointer, code, reason);
        false
    }

    /// Checks that a table column has `n` values, each within `bound`.
    pub fn column(&mut self, pointer: &str, v: &[f64], n: usize, other: &str, bound: Bound) {
        if v.len() != n {
            self.fail(
                pointer,
                Code::Inconsistent,
                format!("has {} values but {other} has {n}", v.len()),
            );
        } else if let Some((i, x)) = v.iter().enumerate().find(|(_, x)| !bound.contains(**x)) {
            self.errors.push(FieldError {
                pointer: format!("{pointer}/{i}"),
                code: if x.is_finite() {
                    Code::OutOfRange
                } else {
                    Code::NotFinite
                },
                reason: format!("must be {}, got {x}", bound.describe()),
                limit: Some(bound),
            });
        }
    }

    pub fn finish(self) -> Result<(), ValidationErrors> {
        if self.errors.is_empty() {
            Ok(())
        } else {
            Err(ValidationErrors {
                errors: self.errors,
            })
        }
    }
}

/// Most breakpoints a user table (motor map axis, battery table) may have.
pub const MAX_TABLE_POINTS: usize = 1000;

/// A scenario that passed [`Scenario::validate`]: the only scenario the core runs.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidScenario(Scenario);

impl ValidScenario {
    /// For the core's own adjustments of an already valid scenario (the calibration's set depth
    /// and gain, which it keeps within their ranges).
    pub(crate) fn adjusted(scenario: Scenario) -> Self {
        ValidScenario(scenario)
    }

    pub fn into_inner(self) -> Scenario {
        self.0
    }
}

impl Deref for ValidScenario {
    type Target = Scenario;
    fn deref(&self) -> &Scenario {
        &self.0
    }
}

impl Scenario {
    /// The validation gate: checks every field, returns all problems at once (pointers relative
    /// to the scenario, e.g. `/robot/mass_kg`).
    pub fn validate(self) -> Result<ValidScenario, ValidationErrors> {
        let mut c = Checker::default();
        self.check(&mut c);
        c.finish()?;
        Ok(ValidScenario(self))
    }
}
