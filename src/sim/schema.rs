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
    super::request::SimulationResult,
    ScenarioSpec,
    super::scenario::Scenario,
    super::rig::WheelCurveRequest,
    super::rig::WheelCurve,
    super::presets::Catalog,
    super::run::Progress,
    crate::study::StudySpec,
    crate::study::CaseResult,
    crate::study::report::StudyReport,
    crate::field::FieldPlanRequest,
    crate::field::FieldPlan,
    ValidationErrors,
    FieldError
)))]
struct Contract;

/// The committed schema files: (file name under `openapi/schemas/`, root component).
pub const FILES: [(&str, &str); 11] = [
    ("simulate-request.json", "SimulateRequest"),
    ("simulation-result.json", "SimulationResult"),
    ("scenario.json", "Scenario"),
    ("study-spec.json", "StudySpec"),
    ("study-report.json", "StudyReport"),
    ("wheel-curve-request.json", "WheelCurveRequest"),
    ("wheel-curve.json", "WheelCurve"),
    ("field-plan-request.json", "FieldPlanRequest"),
    ("field-plan.json", "FieldPlan"),
    ("presets.json", "Catalog"),
    ("validation-errors.json", "ValidationErrors"),
];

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
    json_schema_of(components(), root)
}

/// [`json_schema`] from components already built.
pub fn json_schema_of(components: Value, root: &str) -> Value {
    let mut defs = reachable(&components, root);
    rewrite_refs(&mut defs);
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": format!("https://tilth.example/schemas/{root}.json"),
        "$ref": format!("#/$defs/{root}"),
        "$defs": defs,
    })
}

/// The components `root` refers to, directly or not, itself included.
fn reachable(components: &Value, root: &str) -> Value {
    let mut seen = serde_json::Map::new();
    let mut todo = vec![root.to_owned()];
    while let Some(name) = todo.pop() {
        if seen.contains_key(&name) {
            continue;
        }
        let schema = components[&name].clone();
        collect_refs(&schema, &mut todo);
        seen.insert(name, schema);
    }
    Value::Object(seen)
}

fn collect_refs(v: &Value, out: &mut Vec<String>) {
    match v {
        Value::Object(map) => {
            if let Some(name) = referenced(v) {
                out.push(name);
            }
            map.values().for_each(|x| collect_refs(x, out));
        }
        Value::Array(items) => items.iter().for_each(|x| collect_refs(x, out)),
        _ => {}
    }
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
            for object in objects_of(schemas, &owner) {
                if let Some(field) = object.get_mut("properties").and_then(|p| p.get_mut(*seg)) {
                    write_bound(field, bound);
                }
            }
            return;
        }
        schema = schema["properties"][*seg].clone();
    }
}

/// The object schemas that hold the fields of part `owner`: the part itself, its patch, and the
/// patch inlined in a `PartSpec_*_{owner}Patch` (a preset name or a patch).
fn objects_of<'a>(schemas: &'a mut Value, owner: &str) -> Vec<&'a mut Value> {
    let patch = format!("{owner}Patch");
    let part_spec = format!("_{patch}");
    let mut out = Vec::new();
    for (name, schema) in schemas.as_object_mut().expect("components are an object") {
        if *name == owner || *name == patch {
            out.push(schema);
        } else if name.starts_with("PartSpec_") && name.ends_with(&part_spec) {
            if let Some(variants) = schema.get_mut("oneOf").and_then(Value::as_array_mut) {
                out.extend(
                    variants
                        .iter_mut()
                        .filter(|v| v.get("properties").is_some()),
                );
            }
        }
    }
    out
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
