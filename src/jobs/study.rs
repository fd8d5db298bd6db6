//! The `study` process: a grid or a list of cases, each one `simulate` job (deduplicated like
//! any other), combined into the study's success matrices, statistics, trends and ranges
//! (`tilth::study::report`), every matrix cell linking to the job that answers it.
//!
//! TEMPORARY ADAPTER over today's `study::StudySpec` (untagged grid / case list, or the string
//! `"paper"`) until the tagged study specs of the contract land on main.

use serde_json::{Value, json};

use super::adapter;
use super::process::{
    InputError, JobContext, JobFailure, JobOutput, Prepared, Process, ProcessDescription,
    SubRequest, request_key,
};
use super::{API_ROOT, simulate};
use crate::sim::calibrate::Effort;
use crate::sim::{self, Outcome};
use crate::study::{self, CaseResult, StudySpec, paper, report};

pub const ID: &str = "study";

pub struct Study;

impl Process for Study {
    fn id(&self) -> &'static str {
        ID
    }

    fn description(&self) -> ProcessDescription {
        ProcessDescription {
            title: "Study",
            description: "Many calibrated cases (a grid of robots × soils × depths × speeds, a list of cases, or \"paper\": the published study's 120 cases), each run as its own simulate job, combined into success matrices, Wh/km statistics, trends and ranges. Asynchronous only.",
            version: sim::MODEL_VERSION.to_owned(),
            sync: false,
            inputs: json!({
                "study": {
                    "title": "Study",
                    "description": "\"paper\"; a grid {robots, soils, target_depths_m | set_depths_m, speeds_kmh, overrides, p_gain}; or {cases: [{scenario, target_depth_m, p_gain}]}.",
                    "schema": {"oneOf": [
                        {"type": "string", "enum": ["paper"]},
                        {"type": "object", "required": ["robots", "soils", "speeds_kmh"], "additionalProperties": false, "properties": {
                            "robots": {"type": "array", "items": {"type": "string"}, "minItems": 1},
                            "soils": {"type": "array", "items": {"type": "string"}, "minItems": 1},
                            "target_depths_m": {"type": "array", "items": {"type": "number", "minimum": 0, "maximum": 0.4}},
                            "set_depths_m": {"type": "array", "items": {"type": "number"}},
                            "speeds_kmh": {"type": "array", "items": {"type": "number", "exclusiveMinimum": 0}, "minItems": 1},
                            "overrides": simulate::scenario_schema(),
                            "p_gain": simulate::gain_schema()
                        }},
                        {"type": "object", "required": ["cases"], "additionalProperties": false, "properties": {
                            "cases": {"type": "array", "minItems": 1, "items": {"type": "object", "required": ["scenario"], "additionalProperties": false, "properties": {
                                "scenario": simulate::scenario_schema(),
                                "target_depth_m": {"type": "number", "minimum": 0, "maximum": 0.4},
                                "p_gain": simulate::gain_schema()
                            }}}
                        }}
                    ]},
                    "minOccurs": 1, "maxOccurs": 1
                }
            }),
            outputs: json!({
                "report": {"title": "Study report", "description": "cases (each with its job), matrices and cell_jobs (the job of every matrix cell), statistics, trends, soil_trends, ranges.", "schema": {"type": "object"}}
            }),
        }
    }

    fn prepare(&self, inputs: &Value) -> Result<Prepared, Vec<InputError>> {
        let Value::Object(map) = inputs else {
            return Err(vec![InputError::new(
                "/inputs",
                "invalid_type",
                "must be an object",
            )]);
        };
        let mut errors: Vec<InputError> = map
            .keys()
            .filter(|k| *k != "study")
            .map(|k| {
                InputError::new(
                    format!("/inputs/{k}"),
                    "unknown_field",
                    "unknown input; expected study",
                )
            })
            .collect();
        let spec = match map.get("study") {
            None => {
                errors.push(InputError::new("/inputs/study", "required", "is required"));
                None
            }
            Some(Value::String(s)) if s == "paper" => Some(paper::study()),
            Some(v @ Value::Object(_)) => match serde_json::from_value::<StudySpec>(v.clone()) {
                Ok(s) => Some(s),
                Err(e) => {
                    errors.push(InputError::new(
                        "/inputs/study",
                        "invalid_value",
                        format!("not a study (a grid or a case list): {e}"),
                    ));
                    None
                }
            },
            Some(_) => {
                errors.push(InputError::new(
                    "/inputs/study",
                    "invalid_type",
                    "must be \"paper\", a grid or a case list",
                ));
                None
            }
        };
        if !errors.is_empty() {
            return Err(errors);
        }
        let cases = study::expand(&spec.expect("no errors")).map_err(|e| {
            e.errors
                .iter()
                .map(|f| adapter::input_error("/inputs/study", f))
                .collect::<Vec<_>>()
        })?;
        let cases: Vec<Value> = cases
            .iter()
            .map(|c| {
                let mut scenario = c.scenario.clone();
                if let sim::calibrate::GainChoice::Fixed(g) = c.p_gain {
                    scenario.controller.p_gain = g;
                }
                json!({
                    "robot": c.robot,
                    "soil": c.soil,
                    "target_depth_m": c.target_depth_m,
                    "inputs": simulate::inputs_for(&scenario, c.target_depth_m, c.p_gain),
                })
            })
            .collect();
        let normalized = json!({ "cases": cases });
        Ok(Prepared {
            key: request_key(ID, &normalized),
            normalized,
        })
    }

    fn execute(&self, _: &Value, _: &mut dyn JobContext) -> Result<JobOutput, JobFailure> {
        Err(JobFailure::Failed {
            code: "composite".into(),
            detail: "a study runs as its cases' jobs".into(),
        })
    }

    fn fan_out(&self, normalized: &Value) -> Option<Vec<SubRequest>> {
        Some(
            normalized["cases"]
                .as_array()
                .map(|a| {
                    a.iter()
                        .map(|c| SubRequest {
                            process: simulate::ID,
                            inputs: c["inputs"].clone(),
                        })
                        .collect()
                })
                .unwrap_or_default(),
        )
    }

    fn combine(&self, normalized: &Value, parts: &[(String, Value)]) -> Result<Value, JobFailure> {
        let bad = |what: String| JobFailure::Failed {
            code: "bad_case_results".into(),
            detail: what,
        };
        let cases = normalized["cases"].as_array().cloned().unwrap_or_default();
        if cases.len() != parts.len() {
            return Err(bad(format!(
                "{} cases but {} results",
                cases.len(),
                parts.len()
            )));
        }
        let mut results = Vec::with_capacity(cases.len());
        for (i, (c, (_, r))) in cases.iter().zip(parts).enumerate() {
            let outcome: Outcome = serde_json::from_value(r["outcome"].clone())
                .map_err(|e| bad(format!("case {i}: {e}")))?;
            let calibration: Effort = serde_json::from_value(r["calibration"]["effort"].clone())
                .map_err(|e| bad(format!("case {i}: {e}")))?;
            results.push(CaseResult {
                robot: c["robot"].as_str().unwrap_or("custom").to_owned(),
                soil: c["soil"].as_str().unwrap_or("custom").to_owned(),
                target_depth_m: c["target_depth_m"].as_f64(),
                speed_kmh: c["inputs"]["scenario"]["cycle"]["speed_kmh"]
                    .as_f64()
                    .unwrap_or(f64::NAN),
                set_depth_m: r["set_depth_m"].as_f64().unwrap_or(f64::NAN),
                calibration,
                wall_time_s: r["wall_time_s"].as_f64().unwrap_or(0.0),
                outcome,
            });
        }
        let href = |id: &str| format!("{API_ROOT}/jobs/{id}");
        let matrices = report::matrices(&results);
        // The job of every cell, in the matrices' shape.
        let cell_jobs: Vec<Value> = matrices
            .iter()
            .map(|m| {
                let rows: Vec<Vec<Option<String>>> = m
                    .depths_m
                    .iter()
                    .map(|&d| {
                        m.speeds_kmh
                            .iter()
                            .map(|&v| {
                                results
                                    .iter()
                                    .position(|c| {
                                        c.robot == m.robot
                                            && c.soil == m.soil
                                            && (report::depth_of(c) - d).abs() < 1e-9
                                            && (c.speed_kmh - v).abs() < 1e-9
                                    })
                                    .map(|i| href(&parts[i].0))
                            })
                            .collect()
                    })
                    .collect();
                json!({"robot": m.robot, "soil": m.soil, "jobs": rows})
            })
            .collect();
        let case_list: Vec<Value> = results
            .iter()
            .zip(parts)
            .map(|(c, (id, _))| {
                let mut v = json!(c);
                v["job"] = json!(href(id));
                v
            })
            .collect();
        let simulated: f64 = results.iter().map(|c| c.calibration.simulated_s).sum();
        Ok(json!({"report": {
            "cases": case_list,
            "matrices": matrices,
            "cell_jobs": cell_jobs,
            "statistics": report::statistics(&results),
            "trends": report::trends(&results),
            "soil_trends": report::soil_trends(&results),
            "ranges": report::ranges(&results),
            "simulated_s": simulated,
            "model_version": sim::MODEL_VERSION,
        }}))
    }
}
