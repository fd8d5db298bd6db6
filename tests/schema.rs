//! The JSON Schema of the contract: generated from the Rust types, committed under
//! `openapi/schemas/`, carrying the validator's own ranges. `TILTH_UPDATE_SCHEMAS=1 cargo test
//! --test schema` rewrites the files after an intended change.

use std::path::Path;

use serde_json::Value;
use tilth::sim::schema::{self, FILES};

#[test]
fn committed_schemas_match_the_code() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("openapi/schemas");
    let components = schema::components();
    let update = std::env::var("TILTH_UPDATE_SCHEMAS").is_ok_and(|v| v == "1");
    let mut stale = Vec::new();
    for (file, root) in FILES {
        let generated = schema::json_schema_of(components.clone(), root);
        let text = serde_json::to_string_pretty(&generated).unwrap() + "\n";
        let path = dir.join(file);
        if update {
            std::fs::create_dir_all(&dir).unwrap();
            std::fs::write(&path, &text).unwrap();
        } else if std::fs::read_to_string(&path).ok().as_deref() != Some(text.as_str()) {
            stale.push(file);
        }
    }
    assert!(
        stale.is_empty(),
        "openapi/schemas/{stale:?} differ from the code: run TILTH_UPDATE_SCHEMAS=1 cargo test --test schema and commit"
    );
}

/// The ranges in the schema are the validator's: a value just outside one is rejected with that
/// same limit.
#[test]
fn schema_ranges_are_the_validators() {
    let c = schema::components();
    let patch = c["PartSpec_RobotPreset_RobotPatch"]["oneOf"]
        .as_array()
        .unwrap()
        .iter()
        .find(|v| v["type"] == "object")
        .unwrap();
    let mass = &patch["properties"]["mass_kg"];
    assert_eq!(mass["exclusiveMinimum"], 0.0);
    assert_eq!(mass["maximum"], 20000.0);
    assert_eq!(c["Robot"]["properties"]["mass_kg"], *mass);
    let below_cog = &c["HitchPatch"]["properties"]["below_cog_m"];
    assert_eq!(
        (below_cog["minimum"].as_f64(), below_cog["maximum"].as_f64()),
        (Some(-5.0), Some(5.0))
    );
    let tines = &c["TineRow"]["properties"]["tines"];
    assert_eq!(tines["minimum"], 1.0);
    assert_eq!(
        c["SimulateRequest"]["properties"]["target_depth_m"]["exclusiveMinimum"],
        0.0
    );
    let gain = c["GainChoice"]["oneOf"]
        .as_array()
        .unwrap()
        .iter()
        .find(|v| v["type"] == "number")
        .unwrap();
    assert_eq!(gain["minimum"], 0.001);
    // The same limit comes back in the error of a value beyond it.
    let e = tilth::sim::spec::resolve(
        &serde_json::json!({"robot": {"preset": "awd", "mass_kg": 20000.5}, "soil": "sandy_loam"}),
    )
    .unwrap_err();
    let limit = e.errors[0].limit.unwrap();
    assert_eq!(Value::from(limit.maximum), mass["maximum"]);
    // Unknown fields are rejected by the schema as by the parser.
    assert_eq!(patch["additionalProperties"], false);
    // Preset names as the parser takes them.
    assert_eq!(c["RobotPreset"]["enum"][0], "rwd1");
    // Every number of every part carries a range.
    for part in [
        "Robot",
        "Soil",
        "ContactConstants",
        "Multipass",
        "Implement",
        "Cycle",
        "PreCycle",
        "Controller",
        "Numerics",
        "Motor",
        "Battery",
        "FinalDrive",
        "Hitch",
    ] {
        for (name, p) in c[part]["properties"].as_object().unwrap() {
            if p["type"] == "number" || p["type"] == "integer" {
                assert!(
                    p.get("minimum").or(p.get("exclusiveMinimum")).is_some()
                        && p.get("maximum").or(p.get("exclusiveMaximum")).is_some(),
                    "{part}.{name} has no range: {p}"
                );
            }
        }
    }
}
