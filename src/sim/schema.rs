//! The JSON Schema of the contract, generated from the Rust types (utoipa's `ToSchema`), with
//! the numeric ranges the validator applies: `sim::validate::Checker` records every range it
//! checks, and [`components`] writes them into the schema, so the two cannot drift apart.
//!
//! `openapi/schemas/*.json` hold the committed copies; `tests/schema.rs` fails when they differ
//! from what the code generates.

use serde_json::{Value, json};
use utoipa::OpenApi;

use super::presets;
use super::request::{SERIES_INTERVAL, SimulateRequest, TARGET_DEPTH};
use super::scenario::P_GAIN;
use super::spec::ScenarioSpec;
use super::validate::{Bound, Checker, FieldError, ValidationErrors};

#[derive(OpenApi)]
#[openapi(components(schemas(
    SimulateRequest,
    ScenarioSpec,
    super::scenario::Scenario,
    ValidationErrors,
    FieldError
)))]
struct Contract;

/// Every schema of the contract by name (OpenAPI `components/schemas`), ranges included.
pub fn components() -> Value {
    let doc = serde_json::to_value(Contract::openapi()).expect("the OpenAPI document serializes");
    let mut schemas = doc["components"]["schemas"].clone();
    // The scenario's ranges, as the validator checks them on a complete scenario.
    let scenario = ScenarioSpec {
        robot: Some(super::spec::PartSpec::Preset(presets::RobotPreset::Rwd1)),
        soil: Some(super::spec::PartSpec::Preset(
            presets::SoilPreset::SandyLoam,
        )),
        ..Default::default()
    }
    .resolve()
    .expect("a preset scenario resolves")
    .scenario;
    let mut c = Checker::default();
    scenario.check(&mut c);
    for (pointer, bound) in &c.ranges {
        set_range(&mut schemas, "Scenario", pointer, *bound);
    }
    set_range(
        &mut schemas,
        "SimulateRequest",
        "/target_depth_m",
        TARGET_DEPTH,
    );
    set_range(
        &mut schemas,
        "OutputOptions",
        "/series_interval_s",
        SERIES_INTERVAL,
    );
    if let Some(variants) = schemas["GainChoice"]["oneOf"].as_array_mut() {
        for v in variants.iter_mut().filter(|v| v["type"] == "number") {
            write_bound(v, P_GAIN);
        }
    }
    schemas
}

/// A standalone JSON Schema (draft 2020-12) of the named component, with its dependencies in
/// `$defs`.
pub fn json_schema(root: &str) -> Value {
    let mut defs = components();
    rewrite_refs(&mut defs);
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": format!("https://tilth.example/schemas/{root}.json"),
        "$ref": format!("#/$defs/{root}"),
        "$defs": defs,
    })
}

fn rewrite_refs(v: &mut Value) {
    match v {
        Value::Object(map) => {
            if let Some(Value::String(r)) = map.get_mut("$ref") {
                *r = r.replace("#/components/schemas/", "#/$defs/");
            }
            map.values_mut().for_each(rewrite_refs);
        }
        Value::Array(items) => items.iter_mut().for_each(rewrite_refs),
        _ => {}
    }
}

/// The component a schema refers to, if it is a `$ref`.
fn referenced(schema: &Value) -> Option<String> {
    schema["$ref"]
        .as_str()
        .and_then(|r| r.strip_prefix("#/components/schemas/"))
        .map(str::to_owned)
}

/// Follows `pointer` from component `root` and writes `bound` into the number it ends at, both
/// in the part's schema and in its patch's (`Robot` and `RobotPatch`).
fn set_range(schemas: &mut Value, root: &str, pointer: &str, bound: Bound) {
    let segments: Vec<&str> = pointer.trim_start_matches('/').split('/').collect();
    let mut owner = root.to_owned();
    let mut schema = schemas[root].clone();
    for (i, seg) in segments.iter().enumerate() {
        if let Some(name) = referenced(&schema) {
            owner = name;
            schema = schemas[&owner].clone();
        }
        if seg.parse::<usize>().is_ok() {
            schema = schema["items"].clone();
            continue;
        }
        if i + 1 == segments.len() {
            for name in [owner.clone(), format!("{owner}Patch")] {
                if let Some(field) = schemas
                    .get_mut(&name)
                    .and_then(|s| s.get_mut("properties"))
                    .and_then(|p| p.get_mut(*seg))
                {
                    write_bound(field, bound);
                }
            }
            return;
        }
        schema = schema["properties"][*seg].clone();
    }
}

fn write_bound(field: &mut Value, b: Bound) {
    let field = field
        .as_object_mut()
        .expect("a property schema is an object");
    if b.exclusive_minimum {
        field.insert("exclusiveMinimum".into(), json!(b.minimum));
    } else {
        field.insert("minimum".into(), json!(b.minimum));
    }
    if b.exclusive_maximum {
        field.insert("exclusiveMaximum".into(), json!(b.maximum));
    } else {
        field.insert("maximum".into(), json!(b.maximum));
    }
}
