//! TEMPORARY ADAPTER until the typed request contract (`SimulateRequest`, its validation gate
//! and JSON Schema) lands on main: turns today's library errors ([`FieldError`]: a dotted field
//! path and a sentence) into the service's [`InputError`] (JSON pointer, code, reason, limit).
//! The codes and limits are read off the sentences the library writes; the contract replaces
//! all of this with the library's own codes.

use serde_json::{Value, json};

use super::process::InputError;
use crate::sim::scenario::FieldError;

/// `robot.tine_rows[0].tines` → `/robot/tine_rows/0/tines`, under `base`.
pub fn pointer(base: &str, dotted: &str) -> String {
    let mut out = base.to_owned();
    if dotted.is_empty() || dotted == "$" || dotted == "." {
        return out;
    }
    for part in dotted.split('.') {
        let mut rest = part;
        // `name[0][1]`
        let name_end = rest.find('[').unwrap_or(rest.len());
        let (name, mut indices) = rest.split_at(name_end);
        if !name.is_empty() {
            out.push('/');
            out.push_str(&name.replace('~', "~0").replace('/', "~1"));
        }
        while let Some(stripped) = indices.strip_prefix('[') {
            let close = stripped.find(']').unwrap_or(stripped.len());
            out.push('/');
            out.push_str(&stripped[..close]);
            indices = stripped.get(close + 1..).unwrap_or("");
        }
        rest = indices;
        let _ = rest;
    }
    out
}

fn number_after<'a>(text: &'a str, prefix: &str) -> Option<(f64, &'a str)> {
    let rest = text.strip_prefix(prefix)?;
    let end = rest
        .find(|c: char| !(c.is_ascii_digit() || "+-.eE".contains(c)))
        .unwrap_or(rest.len());
    Some((rest[..end].parse().ok()?, &rest[end..]))
}

/// The code and limit a library sentence stands for.
pub fn classify(reason: &str) -> (&'static str, Option<Value>) {
    if let Some((lo, rest)) = number_after(reason, "must be between ")
        && let Some((hi, _)) = number_after(rest, " and ")
    {
        return ("out_of_range", Some(json!({"minimum": lo, "maximum": hi})));
    }
    if let Some((lo, _)) = number_after(reason, "must be greater than ") {
        return ("out_of_range", Some(json!({"exclusiveMinimum": lo})));
    }
    if reason.starts_with("must not be negative") {
        return ("out_of_range", Some(json!({"minimum": 0})));
    }
    if reason.starts_with("must be in (0, 1]") {
        return (
            "out_of_range",
            Some(json!({"exclusiveMinimum": 0, "maximum": 1})),
        );
    }
    let code = if reason.starts_with("unknown field") {
        "unknown_field"
    } else if reason.contains("unknown preset") || reason.contains("unknown scenario preset") {
        "unknown_preset"
    } else if reason.starts_with("is required") || reason.starts_with("missing field") {
        "required"
    } else if reason.starts_with("must be a finite number") {
        "not_finite"
    } else if reason.starts_with("invalid type") || reason.starts_with("must be a") {
        "invalid_type"
    } else if reason.starts_with("unknown variant") {
        "invalid_value"
    } else if reason.starts_with("not valid JSON") {
        "malformed_json"
    } else {
        "invalid"
    };
    (code, None)
}

pub fn input_error(base: &str, e: &FieldError) -> InputError {
    let (code, limit) = classify(&e.reason);
    InputError {
        pointer: pointer(base, &e.field),
        code: code.to_owned(),
        reason: e.reason.clone(),
        limit,
    }
}

/// A serde error at a path (from `serde_path_to_error`) as an input error.
pub fn serde_error(base: &str, path: &str, reason: &str) -> InputError {
    input_error(base, &FieldError::new(path, reason))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pointers_and_codes() {
        assert_eq!(
            pointer("/inputs/scenario", "implement.tine_rows[0].tines"),
            "/inputs/scenario/implement/tine_rows/0/tines"
        );
        assert_eq!(pointer("/inputs", "$"), "/inputs");
        assert_eq!(
            classify("must be between 0 and 0.4 m, got 3"),
            (
                "out_of_range",
                Some(json!({"minimum": 0.0, "maximum": 0.4}))
            )
        );
        assert_eq!(classify("must be greater than 0, got -1").0, "out_of_range");
        assert_eq!(
            classify("unknown preset \"X\"; known: A").0,
            "unknown_preset"
        );
    }
}
