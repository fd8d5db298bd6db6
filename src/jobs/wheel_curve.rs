//! The `wheel-curve` process: the single-wheel test rig of `tilth wheel` (`sim::rig`) — the
//! sinkage that carries a vertical load, and the forces and torque there, over a slip range.
//! The inputs are the fields of a `WheelCurveRequest`; the output `curve` is its `WheelCurve`.

use serde_json::{Value, json};

use super::process::{
    JobContext, JobFailure, JobOutput, Prepared, Process, ProcessDescription, inputs_of,
    request_key,
};
use crate::sim::request::MODEL_VERSION;
use crate::sim::rig::{self, ValidWheelCurve, WheelCurveRequest};
use crate::sim::schema;
use crate::sim::validate::{self, FieldError};

pub const ID: &str = "wheel-curve";

pub struct WheelCurve;

fn validate(inputs: &Value) -> Result<(WheelCurveRequest, ValidWheelCurve), Vec<FieldError>> {
    let request: WheelCurveRequest =
        validate::parse(inputs).map_err(|e| vec![e.under("/inputs")])?;
    let valid = request.validate().map_err(|e| e.under("/inputs").errors)?;
    Ok((request, valid))
}

impl Process for WheelCurve {
    fn id(&self) -> &'static str {
        ID
    }

    fn description(&self) -> ProcessDescription {
        ProcessDescription {
            title: "Single-wheel curve",
            description: "A rigid wheel pressed into the soil with a fixed vertical load: sinkage, longitudinal force, torque and vertical force against slip (the test rig of `tilth wheel`). The inputs are the fields of a WheelCurveRequest.",
            version: MODEL_VERSION.to_owned(),
            sync: true,
            inputs: inputs_of("WheelCurveRequest"),
            outputs: json!({
                "curve": {"title": "Wheel curve", "description": "one point per slip", "schema": schema::json_schema("WheelCurve")}
            }),
        }
    }

    fn prepare(&self, inputs: &Value) -> Result<Prepared, Vec<FieldError>> {
        let (request, _) = validate(inputs)?;
        // The request with every default written out.
        let normalized = serde_json::to_value(&request).expect("a request serializes");
        Ok(Prepared {
            key: request_key(ID, &normalized),
            normalized,
        })
    }

    fn execute(
        &self,
        normalized: &Value,
        ctx: &mut dyn JobContext,
    ) -> Result<JobOutput, JobFailure> {
        let (_, valid) = validate(normalized).map_err(|e| JobFailure::Failed {
            code: "invalid_scenario".into(),
            detail: validate::ValidationErrors { errors: e }.to_string(),
        })?;
        ctx.progress(0.0, "sweeping the slip range");
        let curve = rig::execute(&valid);
        Ok(JobOutput {
            results: json!({ "curve": curve }),
            series: None,
            simulated_s: 0.0,
        })
    }
}
