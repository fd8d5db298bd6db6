//! The `simulate` process: one [`SimulateRequest`] — its fields are the process's inputs
//! (`scenario`, `target_depth_m`, `p_gain`, `output`) — validated by the library's gate and run
//! by `request::execute`. The results are what `tilth run --json` prints: `result` (the
//! byte-stable `SimulationResult` without its series) and `run` (the wall time).

use std::time::Instant;

use serde_json::{Value, json};

use super::process::{
    JobContext, JobFailure, JobOutput, Prepared, Process, ProcessDescription, inputs_of,
};
use super::series::Columns;
use crate::sim::request::{self, MODEL_VERSION, SimulateRequest, ValidRequest};
use crate::sim::run::{Progress, Stage};
use crate::sim::validate::{FieldError, ValidationErrors};
use crate::sim::{Flow, SimError, schema};

pub const ID: &str = "simulate";

pub struct Simulate;

/// Parses and validates the `inputs` of an execute request (pointers under `/inputs`).
pub fn validate(inputs: &Value) -> Result<ValidRequest, Vec<FieldError>> {
    let request = SimulateRequest::from_json(inputs).map_err(|e| e.under("/inputs").errors)?;
    request
        .validate()
        .map_err(|e: ValidationErrors| e.under("/inputs").errors)
}

/// The deduplication key: the request's content hash under this model version.
pub fn key_of(v: &ValidRequest) -> String {
    format!("{ID}:{MODEL_VERSION}:{}", v.hash())
}

/// A phase for people: "calibration probe 3 (of at most 14), main cycle".
fn phase(p: &Progress) -> String {
    let phase = serde_json::to_value(p.phase)
        .ok()
        .and_then(|v| v.as_str().map(|s| s.replace('_', " ")))
        .unwrap_or_default();
    match p.stage {
        Stage::CalibrationProbe { n, of } => {
            format!("calibration probe {n} (of at most {of}), {phase}")
        }
        Stage::FullRun { round, of } if of > 1 => {
            format!("full run {round} (of at most {of}), {phase}")
        }
        Stage::FullRun { .. } => format!("full run, {phase}"),
    }
}

impl Process for Simulate {
    fn id(&self) -> &'static str {
        ID
    }

    fn description(&self) -> ProcessDescription {
        ProcessDescription {
            title: "Simulate one scenario",
            description: "Runs a robot pulling the tine harrow through the operation cycle: calibrates the set depth for a target actual depth and the lowest succeeding P gain when asked, then reports the verdict, the main cycle's energy (Wh/km, kWh/ha, hectares per charge, losses) and the time series. The inputs are the fields of a SimulateRequest.",
            version: MODEL_VERSION.to_owned(),
            sync: true,
            inputs: inputs_of("SimulateRequest"),
            outputs: json!({
                "result": {"title": "Simulation result", "description": "provenance, calibration and outcome, byte-stable for the same request and model version (the series is served by /jobs/{id}/series)", "schema": schema::json_schema("SimulationResult")},
                "run": {"title": "Run metadata", "description": "wall_time_s", "schema": {"type": "object", "properties": {"wall_time_s": {"type": "number"}}}}
            }),
        }
    }

    fn prepare(&self, inputs: &Value) -> Result<Prepared, Vec<FieldError>> {
        let v = validate(inputs)?;
        Ok(Prepared {
            normalized: serde_json::to_value(v.normalized()).expect("a request serializes"),
            key: key_of(&v),
        })
    }

    fn execute(
        &self,
        normalized: &Value,
        ctx: &mut dyn JobContext,
    ) -> Result<JobOutput, JobFailure> {
        // The normalized request validates to itself (same hash): the gate stays the only way in.
        let v = validate(normalized).map_err(|e| JobFailure::Failed {
            code: "invalid_scenario".into(),
            detail: ValidationErrors { errors: e }.to_string(),
        })?;
        let mut observer = |p: Progress| {
            ctx.progress(p.fraction, &phase(&p));
            if ctx.cancelled() {
                Flow::Cancel
            } else {
                Flow::Continue
            }
        };
        let started = Instant::now();
        let mut result = request::execute(&v, &mut observer).map_err(|e| match e {
            SimError::Cancelled => JobFailure::Cancelled,
            SimError::Invalid(e) => JobFailure::Failed {
                code: "invalid_scenario".into(),
                detail: e.to_string(),
            },
        })?;
        let wall = started.elapsed().as_secs_f64();
        let series = result
            .outcome
            .series
            .take()
            .map(|s| Columns::from_series(&s));
        Ok(JobOutput {
            simulated_s: result.calibration.effort.simulated_s,
            results: json!({"result": result, "run": {"wall_time_s": wall}}),
            series,
        })
    }
}
