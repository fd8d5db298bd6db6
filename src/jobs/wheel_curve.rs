//! The `wheel-curve` process: the single-wheel test rig of `tilth wheel` — the sinkage that
//! carries a vertical load, and the longitudinal force and torque, over a range of slip
//! (`wheel_soil::sinkage_at_load`).

use serde::Deserialize;
use serde_json::{Value, json};

use super::adapter;
use super::process::{
    InputError, JobContext, JobFailure, JobOutput, Prepared, Process, ProcessDescription,
    request_key,
};
use crate::sim::scenario::Soil;
use crate::sim::wheel_soil::{self, Quadrature, Rule};
use crate::sim::{self, presets, spec};

pub const ID: &str = "wheel-curve";
/// More points than this is not a curve but a load test.
const MAX_POINTS: f64 = 2001.0;

pub struct WheelCurve;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Inputs {
    soil: Value,
    #[serde(default = "radius")]
    radius_m: f64,
    #[serde(default = "width")]
    width_m: f64,
    #[serde(default = "load")]
    load_n: f64,
    #[serde(default)]
    slip: SlipRange,
    #[serde(default = "trapezoid")]
    quadrature: Quadrature,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
struct SlipRange {
    from: f64,
    to: f64,
    step: f64,
}

impl Default for SlipRange {
    fn default() -> Self {
        SlipRange {
            from: -0.3,
            to: 0.5,
            step: 0.05,
        }
    }
}

fn radius() -> f64 {
    0.3175
}
fn width() -> f64 {
    0.2032
}
fn load() -> f64 {
    1500.0
}
fn trapezoid() -> Quadrature {
    Quadrature::Trapezoid
}

/// A soil preset's name, or an object with an optional `preset` and the fields it overrides.
fn soil(v: &Value) -> Result<Soil, InputError> {
    let known = presets::SOILS.join(", ");
    let (name, overrides) = match v {
        Value::String(s) => (Some(s.clone()), json!({})),
        Value::Object(o) => {
            let mut o = o.clone();
            let name = match o.remove("preset") {
                None => None,
                Some(Value::String(s)) => Some(s),
                Some(_) => {
                    return Err(InputError::new(
                        "/inputs/soil/preset",
                        "invalid_type",
                        "must be a string",
                    ));
                }
            };
            (name, Value::Object(o))
        }
        _ => {
            return Err(InputError::new(
                "/inputs/soil",
                "invalid_type",
                format!("must be a soil preset's name ({known}) or an object"),
            ));
        }
    };
    let mut base = match &name {
        Some(n) => match presets::soil(n) {
            Some(s) => json!(s),
            None => {
                let pointer = if v.is_object() {
                    "/inputs/soil/preset"
                } else {
                    "/inputs/soil"
                };
                return Err(InputError::new(
                    pointer,
                    "unknown_preset",
                    format!("unknown preset \"{n}\"; known: {known}"),
                ));
            }
        },
        None => json!({}),
    };
    spec::merge(&mut base, &overrides);
    serde_path_to_error::deserialize(base).map_err(|e| {
        let path = e.path().to_string();
        adapter::serde_error("/inputs/soil", &path, &e.into_inner().to_string())
    })
}

fn slips(r: SlipRange) -> Vec<f64> {
    let n = ((r.to - r.from) / r.step + 1e-9).floor() as usize;
    (0..=n).map(|i| r.from + r.step * i as f64).collect()
}

impl Process for WheelCurve {
    fn id(&self) -> &'static str {
        ID
    }

    fn description(&self) -> ProcessDescription {
        let num = |d: f64| json!({"type": "number", "exclusiveMinimum": 0, "default": d});
        ProcessDescription {
            title: "Single-wheel curve",
            description: "A rigid wheel pressed into the soil with a fixed vertical load: sinkage, longitudinal force, torque and vertical force against slip (the test rig of `tilth wheel`).",
            version: sim::MODEL_VERSION.to_owned(),
            sync: true,
            inputs: json!({
                "soil": {"title": "Soil", "description": "A soil preset's name or an object with an optional `preset` and the fields it overrides.", "schema": {"oneOf": [{"type": "string", "enum": presets::SOILS}, {"type": "object"}]}, "minOccurs": 1, "maxOccurs": 1},
                "radius_m": {"title": "Wheel radius [m]", "schema": num(radius()), "minOccurs": 0, "maxOccurs": 1},
                "width_m": {"title": "Wheel width [m]", "schema": num(width()), "minOccurs": 0, "maxOccurs": 1},
                "load_n": {"title": "Vertical load [N]", "schema": num(load()), "minOccurs": 0, "maxOccurs": 1},
                "slip": {"title": "Slip range", "description": "Inclusive, from FROM to TO in steps of STEP (at most 2001 points).", "schema": {"type": "object", "properties": {"from": {"type": "number", "minimum": -1}, "to": {"type": "number"}, "step": {"type": "number", "exclusiveMinimum": 0}}, "required": ["from", "to", "step"], "additionalProperties": false, "default": {"from": -0.3, "to": 0.5, "step": 0.05}}, "minOccurs": 0, "maxOccurs": 1},
                "quadrature": {"title": "Contact quadrature", "schema": {"type": "string", "enum": ["trapezoid", "gauss_legendre"], "default": "trapezoid"}, "minOccurs": 0, "maxOccurs": 1}
            }),
            outputs: json!({
                "points": {"title": "Curve", "description": "One point per slip: slip, sinkage_m, force_x_n, torque_nm, force_z_n (null where the wheel cannot carry the load).", "schema": {"type": "array", "items": {"type": "object"}}}
            }),
        }
    }

    fn prepare(&self, inputs: &Value) -> Result<Prepared, Vec<InputError>> {
        let parsed: Inputs = serde_path_to_error::deserialize(inputs.clone()).map_err(|e| {
            let path = e.path().to_string();
            vec![adapter::serde_error(
                "/inputs",
                &path,
                &e.into_inner().to_string(),
            )]
        })?;
        let mut errors = Vec::new();
        let soil = soil(&parsed.soil).map_err(|e| errors.push(e)).ok();
        for (name, v) in [
            ("radius_m", parsed.radius_m),
            ("width_m", parsed.width_m),
            ("load_n", parsed.load_n),
        ] {
            if !(v.is_finite() && v > 0.0) {
                let mut e = InputError::new(
                    format!("/inputs/{name}"),
                    "out_of_range",
                    format!("must be greater than 0, got {v}"),
                );
                e.limit = Some(json!({"exclusiveMinimum": 0}));
                errors.push(e);
            }
        }
        let s = parsed.slip;
        if !(s.from.is_finite() && s.to.is_finite() && s.step > 0.0 && s.from <= s.to) {
            errors.push(InputError::new(
                "/inputs/slip",
                "invalid_value",
                "needs finite from <= to and step > 0",
            ));
        } else if s.from < -1.0 {
            let mut e = InputError::new("/inputs/slip/from", "out_of_range", "slip is at least -1");
            e.limit = Some(json!({"minimum": -1}));
            errors.push(e);
        } else if (s.to - s.from) / s.step + 1.0 > MAX_POINTS {
            let mut e = InputError::new(
                "/inputs/slip/step",
                "too_many_points",
                format!("gives more than {MAX_POINTS} points"),
            );
            e.limit = Some(json!({"maxPoints": MAX_POINTS}));
            errors.push(e);
        }
        if !errors.is_empty() {
            return Err(errors);
        }
        let normalized = json!({
            "soil": soil.expect("no errors"),
            "radius_m": parsed.radius_m,
            "width_m": parsed.width_m,
            "load_n": parsed.load_n,
            "slips": slips(s),
            "quadrature": parsed.quadrature,
        });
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
        let bad = |e: serde_json::Error| JobFailure::Failed {
            code: "bad_normalized_request".into(),
            detail: e.to_string(),
        };
        let soil: Soil = serde_json::from_value(normalized["soil"].clone()).map_err(bad)?;
        let quadrature: Quadrature =
            serde_json::from_value(normalized["quadrature"].clone()).map_err(bad)?;
        let slips: Vec<f64> = serde_json::from_value(normalized["slips"].clone()).map_err(bad)?;
        let num = |k: &str| normalized[k].as_f64().unwrap_or(f64::NAN);
        let (radius, width, load) = (num("radius_m"), num("width_m"), num("load_n"));
        let rule = Rule::new(quadrature, 2.0);
        let contact = sim::model::contact_soil(&soil);
        let constants = sim::model::tire_constants(&soil);
        let mut points = Vec::with_capacity(slips.len());
        for (i, &s) in slips.iter().enumerate() {
            if ctx.cancelled() {
                return Err(JobFailure::Cancelled);
            }
            ctx.progress(i as f64 / slips.len() as f64, "computing the curve");
            points.push(
                match wheel_soil::sinkage_at_load(
                    load, s, radius, width, &contact, &constants, &rule,
                ) {
                    Some(p) => json!({
                        "slip": s,
                        "sinkage_m": -p.sinkage_m,
                        "force_x_n": p.forces.f_sigma_x + p.forces.f_tau_x,
                        "torque_nm": p.forces.torque_nm,
                        "force_z_n": p.forces.f_sigma_z + p.forces.f_tau_z,
                    }),
                    None => {
                        json!({"slip": s, "sinkage_m": null, "force_x_n": null, "torque_nm": null, "force_z_n": null})
                    }
                },
            );
        }
        Ok(JobOutput {
            results: json!({"points": points}),
            series: None,
            simulated_s: 0.0,
        })
    }
}
