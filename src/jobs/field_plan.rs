//! The `field-plan` process: a [`FieldPlanRequest`] — its fields are the process's inputs, the
//! same JSON as a `tilth field --request` file — validated by the library's gate and planned by
//! the pure `field::plan`, whose simulations are `simulate` jobs like any other: deduplicated by
//! their request hash (a second plan with the same robot, soil and speeds runs none), stored, and
//! surviving restarts.
//!
//! A plan's simulations are not all known up front: each mode's short cycle uses the set depth
//! and gain its long cycle's calibration found. So the job runs in rounds ([`Process::next`]):
//! given the results of its simulate jobs so far, `field::simulations_needed` names the missing
//! ones (every long cycle first, then the short cycles); when none is missing, the planner runs
//! with a simulator that answers from those results only. Should the planner still ask for one
//! that is not there, that simulator stops it (as a cancellation) and the request becomes one
//! more round.

use std::collections::HashMap;

use serde_json::{Value, json};

use super::process::{
    JobContext, JobFailure, JobOutput, Next, Prepared, Process, ProcessDescription, SubRequest,
    inputs_of, request_key,
};
use super::{API_ROOT, simulate};
use crate::field::{self, FieldPlanRequest, PlanError, ValidFieldPlan};
use crate::sim::request::{MODEL_VERSION, SimulateRequest, SimulationResult};
use crate::sim::validate::{FieldError, ValidationErrors};
use crate::sim::{Flow, SimError, schema};

pub const ID: &str = "field-plan";

pub struct FieldPlanProcess;

/// Parses and validates the `inputs` of an execute request (pointers under `/inputs`).
pub fn validate(inputs: &Value) -> Result<(FieldPlanRequest, ValidFieldPlan), Vec<FieldError>> {
    let request = FieldPlanRequest::from_json(inputs).map_err(|e| e.under("/inputs").errors)?;
    let valid = request
        .validate()
        .map_err(|e: ValidationErrors| e.under("/inputs").errors)?;
    Ok((request, valid))
}

/// The simulate results of a field-plan job's sub-jobs, by request hash.
fn results_by_hash(
    parts: &[(String, Value)],
) -> Result<HashMap<String, SimulationResult>, JobFailure> {
    let mut out = HashMap::new();
    for (id, doc) in parts {
        let r: SimulationResult =
            serde_json::from_value(doc["result"].clone()).map_err(|e| JobFailure::Failed {
                code: "bad_case_results".into(),
                detail: format!("simulate job {id}: {e}"),
            })?;
        out.insert(r.provenance.request_hash.clone(), r);
    }
    Ok(out)
}

/// The request's hash under the simulate gate (`None`: invalid, which the planner's requests
/// never are).
fn hash_of(r: &SimulateRequest) -> Option<String> {
    r.validate().ok().map(|v| v.hash().to_owned())
}

fn sub_requests(requests: Vec<SimulateRequest>) -> Vec<SubRequest> {
    requests
        .into_iter()
        .map(|r| SubRequest {
            process: simulate::ID,
            inputs: serde_json::to_value(r).expect("a request serializes"),
        })
        .collect()
}

impl Process for FieldPlanProcess {
    fn id(&self) -> &'static str {
        ID
    }

    fn description(&self) -> ProcessDescription {
        let plan = schema::json_schema("FieldPlan");
        let part = |name: &str| {
            let mut s = plan["$defs"]["FieldPlan"]["properties"][name].clone();
            if let Some(m) = s.as_object_mut() {
                m.insert("$defs".into(), plan["$defs"].clone());
            }
            s
        };
        ProcessDescription {
            title: "Plan a whole field",
            description: "How many kWh, charges, hours and robots a field takes, and where each robot stops to charge: swaths, headland turns and depot trips routed over the field, costed from simulations of the robot pulling the harrow (each a simulate job, deduplicated like any other). The inputs are the fields of a FieldPlanRequest (the same JSON as `tilth field --request`). Asynchronous only.",
            version: MODEL_VERSION.to_owned(),
            sync: false,
            inputs: inputs_of("FieldPlanRequest"),
            outputs: json!({
                "summary": {"title": "Summary", "description": "areas, counts, distances, energy and hours by category, kWh/ha, area per charge, finishing time", "schema": part("summary")},
                "costs": {"title": "Measured costs", "description": "per mode (working, turning, transport): Wh/m, s/m, the stop and restart, set depth, gain and the request hashes of its two simulations", "schema": part("costs")},
                "speed_tradeoff": {"title": "Speed trade-off", "description": "with speed_kmh \"auto\": every speed tried (empty otherwise)", "schema": part("speed_tradeoff")},
                "approximations": {"title": "Approximations", "schema": part("approximations")},
                "geojson": {"title": "Legs", "description": "a GeoJSON FeatureCollection of every leg of every robot", "schema": part("geojson")},
                "simulations": {"title": "Simulate jobs", "description": "the simulate job (href) of every request hash the plan used", "schema": {"type": "array", "items": {"type": "object", "properties": {"job": {"type": "string"}, "request_hash": {"type": "string"}}}}}
            }),
        }
    }

    fn prepare(&self, inputs: &Value) -> Result<Prepared, Vec<FieldError>> {
        let (request, _) = validate(inputs)?;
        // The request with every default written out (presets stay names: the simulate jobs
        // resolve them, under the model version the key includes).
        let normalized = serde_json::to_value(&request).expect("a request serializes");
        Ok(Prepared {
            key: request_key(ID, &normalized),
            normalized,
        })
    }

    fn execute(&self, _: &Value, _: &mut dyn JobContext) -> Result<JobOutput, JobFailure> {
        Err(JobFailure::Failed {
            code: "composite".into(),
            detail: "a field plan runs as its simulate jobs".into(),
        })
    }

    /// Composite; every sub-request comes from [`Process::next`].
    fn fan_out(&self, _: &Value) -> Option<Vec<SubRequest>> {
        Some(Vec::new())
    }

    fn next(&self, normalized: &Value, parts: &[(String, Value)]) -> Result<Next, JobFailure> {
        let (_, valid) = validate(normalized).map_err(|e| JobFailure::Failed {
            code: "invalid_scenario".into(),
            detail: ValidationErrors { errors: e }.to_string(),
        })?;
        let results = results_by_hash(parts)?;
        let needed = field::simulations_needed(&valid, &mut |r| {
            hash_of(r).and_then(|h| results.get(&h).cloned())
        });
        if !needed.is_empty() {
            return Ok(Next::More(sub_requests(needed)));
        }
        let mut missing = Vec::new();
        let mut answer = |r: &SimulateRequest| -> Result<SimulationResult, SimError> {
            let v = r.validate()?;
            match results.get(v.hash()) {
                Some(hit) => Ok(hit.clone()),
                None => {
                    missing.push(r.clone());
                    Err(SimError::Cancelled)
                }
            }
        };
        let planned = field::plan(&valid, &mut answer, &mut |_| Flow::Continue);
        if !missing.is_empty() {
            return Ok(Next::More(sub_requests(missing)));
        }
        let plan = planned.map_err(|e| match e {
            PlanError::Infeasible(why) => JobFailure::Failed {
                code: "infeasible".into(),
                detail: format!("no feasible plan: {why}"),
            },
            other => JobFailure::Failed {
                code: "plan_failed".into(),
                detail: other.to_string(),
            },
        })?;
        let mut doc = serde_json::to_value(&plan).expect("a plan serializes");
        doc["speed_tradeoff"] = json!(plan.speed_tradeoff);
        let mut seen = Vec::new();
        let simulations: Vec<Value> = parts
            .iter()
            .filter(|(id, _)| {
                let new = !seen.contains(id);
                seen.push(id.clone());
                new
            })
            .map(|(id, d)| {
                json!({
                    "job": format!("{API_ROOT}/jobs/{id}"),
                    "request_hash": d["result"]["provenance"]["request_hash"],
                })
            })
            .collect();
        doc["simulations"] = json!(simulations);
        Ok(Next::Done(doc))
    }

    fn expected_parts(&self, normalized: &Value) -> Option<usize> {
        validate(normalized)
            .ok()
            .map(|(_, v)| 4 + 2 * v.speeds_kmh().len())
    }

    fn progress_message(&self, done: usize, known: usize) -> String {
        format!("{done} of {known} simulations done")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request() -> Value {
        json!({
            "boundary": {"type": "Polygon", "coordinates": [[[0, 0], [40, 0], [40, 60], [0, 60], [0, 0]]]},
            "crs": "local_m",
            "scenario": {"robot": "awd", "soil": "clayey_loam"},
            "target_depth_m": 0.1,
            "speed_kmh": 8,
            "headland_passes": 1
        })
    }

    #[test]
    fn the_normalized_request_prepares_to_itself() {
        let p = FieldPlanProcess.prepare(&request()).unwrap();
        let again = FieldPlanProcess.prepare(&p.normalized).unwrap();
        assert_eq!(again, p);
        assert_eq!(p.normalized["headland_passes"], 1);
        assert_eq!(
            p.normalized["turning_radius_m"], 2.0,
            "defaults written out"
        );
    }

    #[test]
    fn errors_name_the_field_under_inputs() {
        let mut r = request();
        r["boundary"]["coordinates"] = json!([[[0, 0], [40, 0], [0, 0]]]);
        r["target_depth_m"] = json!(-1);
        let errors = FieldPlanProcess.prepare(&r).unwrap_err();
        let pointers: Vec<&str> = errors.iter().map(|e| e.pointer.as_str()).collect();
        assert!(
            pointers.iter().any(|p| p.starts_with("/inputs/boundary/")),
            "{pointers:?}"
        );
        assert!(pointers.contains(&"/inputs/target_depth_m"), "{pointers:?}");
    }

    #[test]
    fn the_first_round_asks_for_every_long_cycle() {
        let p = FieldPlanProcess.prepare(&request()).unwrap();
        let Next::More(subs) = FieldPlanProcess.next(&p.normalized, &[]).unwrap() else {
            panic!("a plan without results needs simulations");
        };
        // turning, transport, working at one speed.
        assert_eq!(subs.len(), 3);
        assert!(subs.iter().all(|s| s.process == simulate::ID));
        assert_eq!(
            subs[2].inputs["scenario"]["cycle"]["distance_m"],
            field::energy::LONG_M
        );
        assert_eq!(FieldPlanProcess.expected_parts(&p.normalized), Some(6));
    }
}
