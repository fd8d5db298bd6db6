//! The `simulate` process: one scenario, calibrated as asked, run in full.
//!
//! TEMPORARY ADAPTER over today's library (`spec::resolve` + `calibrate::calibrate`) until the
//! typed `SimulateRequest` contract lands on main; its inputs mirror `tilth run`:
//! `scenario` (presets + overrides), `target_depth_m` (`--tine-depth-m`), `p_gain`
//! (`"auto"` or a number; default the scenario's `controller.p_gain` if it sets one, else
//! `"auto"`), `series_interval_s` (default the scenario's, 0.05 s; `null` records none) and
//! `channels` (the series columns to keep; default all).

use std::time::Instant;

use serde_json::{Map, Value, json};

use super::adapter;
use super::process::{
    InputError, JobContext, JobFailure, JobOutput, Prepared, Process, ProcessDescription,
    request_key,
};
use super::series::Columns;
use crate::sim::calibrate::{self, DepthChoice, GainChoice};
use crate::sim::outcome::Series;
use crate::sim::{self, Flow, Outcome, Progress, Scenario, SimError, presets, spec};

pub const ID: &str = "simulate";
const INPUTS: [&str; 5] = [
    "scenario",
    "target_depth_m",
    "p_gain",
    "series_interval_s",
    "channels",
];

pub struct Simulate;

/// A request after validation.
struct Request {
    scenario: Scenario,
    target_depth_m: Option<f64>,
    gain: GainChoice,
    channels: Option<Vec<String>>,
}

fn gain_value(g: GainChoice) -> Value {
    match g {
        GainChoice::Fixed(g) => json!(g),
        GainChoice::Auto(_) => json!("auto"),
    }
}

fn parse(inputs: &Value) -> Result<Request, Vec<InputError>> {
    let mut errors = Vec::new();
    let Value::Object(map) = inputs else {
        return Err(vec![InputError::new(
            "/inputs",
            "invalid_type",
            "must be an object",
        )]);
    };
    for k in map.keys() {
        if !INPUTS.contains(&k.as_str()) {
            errors.push(InputError::new(
                format!("/inputs/{k}"),
                "unknown_field",
                format!("unknown input; expected one of {}", INPUTS.join(", ")),
            ));
        }
    }
    let mut spec = match map.get("scenario") {
        Some(v @ Value::Object(_)) => v.clone(),
        Some(_) => {
            errors.push(InputError::new(
                "/inputs/scenario",
                "invalid_type",
                "must be a scenario object",
            ));
            json!({})
        }
        None => {
            errors.push(InputError::new(
                "/inputs/scenario",
                "required",
                "is required: a scenario object such as {\"robot\": \"AWD\", \"soil\": \"sandy-loam\"}",
            ));
            json!({})
        }
    };
    match map.get("series_interval_s") {
        None => {}
        Some(Value::Null) => {
            spec::merge(&mut spec, &json!({"numerics": {"series_interval_s": null}}))
        }
        Some(Value::Number(n)) if n.as_f64().is_some_and(|x| x > 0.0 && x.is_finite()) => {
            spec::merge(&mut spec, &json!({"numerics": {"series_interval_s": n}}))
        }
        Some(_) => {
            let mut e = InputError::new(
                "/inputs/series_interval_s",
                "out_of_range",
                "must be a positive number of seconds or null",
            );
            e.limit = Some(json!({"exclusiveMinimum": 0}));
            errors.push(e);
        }
    }
    let gain = match map.get("p_gain") {
        None if spec.pointer("/controller/p_gain").is_some() => None,
        None => Some(GainChoice::AUTO),
        Some(Value::String(s)) if s == "auto" => Some(GainChoice::AUTO),
        Some(Value::Number(n)) if n.as_f64().is_some_and(|g| g > 0.0 && g.is_finite()) => {
            Some(GainChoice::Fixed(n.as_f64().expect("checked")))
        }
        Some(_) => {
            let mut e = InputError::new(
                "/inputs/p_gain",
                "invalid_value",
                "must be \"auto\" or a positive number",
            );
            e.limit = Some(json!({"exclusiveMinimum": 0}));
            errors.push(e);
            Some(GainChoice::AUTO)
        }
    };
    let target_depth_m = match map.get("target_depth_m") {
        None | Some(Value::Null) => None,
        Some(Value::Number(n)) if n.as_f64().is_some_and(|t| (0.0..=0.4).contains(&t)) => {
            n.as_f64()
        }
        Some(v) => {
            let mut e = InputError::new(
                "/inputs/target_depth_m",
                "out_of_range",
                format!("must be a depth between 0 and 0.4 m, got {v}"),
            );
            e.limit = Some(json!({"minimum": 0, "maximum": 0.4}));
            errors.push(e);
            None
        }
    };
    let channels = match map.get("channels") {
        None | Some(Value::Null) => None,
        Some(Value::Array(a)) => {
            let mut keep = Vec::new();
            for (i, c) in a.iter().enumerate() {
                match c.as_str() {
                    Some(name) if Series::COLUMNS.contains(&name) => keep.push(name.to_owned()),
                    _ => errors.push(InputError::new(
                        format!("/inputs/channels/{i}"),
                        "invalid_value",
                        format!("unknown channel {c}; known: {}", Series::COLUMNS.join(", ")),
                    )),
                }
            }
            // In the library's column order, once each: the same choice gives the same key.
            let mut ordered: Vec<String> = Series::COLUMNS
                .iter()
                .filter(|c| keep.iter().any(|k| k == *c))
                .map(|c| (*c).to_owned())
                .collect();
            ordered.dedup();
            Some(ordered)
        }
        Some(_) => {
            errors.push(InputError::new(
                "/inputs/channels",
                "invalid_type",
                "must be a list of series column names",
            ));
            None
        }
    };
    let scenario = match spec::resolve(&spec) {
        Ok(s) => Some(s),
        Err(e) => {
            errors.extend(
                e.errors
                    .iter()
                    .map(|f| adapter::input_error("/inputs/scenario", f)),
            );
            None
        }
    };
    if !errors.is_empty() {
        return Err(errors);
    }
    let mut scenario = scenario.expect("no errors");
    // As `tilth run`: without a gain, a scenario that sets one fixes it.
    let gain = gain.unwrap_or(GainChoice::Fixed(scenario.controller.p_gain));
    if let GainChoice::Fixed(g) = gain {
        scenario.controller.p_gain = g;
    }
    if let Err(e) = scenario.validate() {
        return Err(e
            .errors
            .iter()
            .map(|f| adapter::input_error("/inputs/scenario", f))
            .collect());
    }
    let channels = channels.filter(|_| scenario.numerics.series_interval_s.is_some());
    Ok(Request {
        scenario,
        target_depth_m,
        gain,
        channels,
    })
}

fn from_normalized(v: &Value) -> Result<Request, JobFailure> {
    let bad = |what: &str| JobFailure::Failed {
        code: "bad_normalized_request".into(),
        detail: format!("stored request: {what}"),
    };
    let scenario: Scenario = serde_json::from_value(v["scenario"].clone())
        .map_err(|e| bad(&format!("scenario: {e}")))?;
    let gain = match &v["p_gain"] {
        Value::String(s) if s == "auto" => GainChoice::AUTO,
        x => GainChoice::Fixed(x.as_f64().ok_or_else(|| bad("p_gain"))?),
    };
    let channels = match &v["channels"] {
        Value::Array(a) => Some(
            a.iter()
                .filter_map(|c| c.as_str().map(str::to_owned))
                .collect(),
        ),
        _ => None,
    };
    Ok(Request {
        scenario,
        target_depth_m: v["target_depth_m"].as_f64(),
        gain,
        channels,
    })
}

/// The simulate results document for a calibrated run.
pub fn results_document(c: &calibrate::Calibrated, wall_time_s: f64) -> Value {
    json!({
        "outcome": Outcome { series: None, ..c.outcome.clone() },
        "set_depth_m": c.scenario.implement.set_depth_m,
        "calibration": {"depth": c.depth, "gain": c.gain, "effort": c.effort},
        "wall_time_s": wall_time_s,
    })
}

fn part_schema(names: &[&str]) -> Value {
    json!({"oneOf": [
        {"type": "string", "enum": names, "description": "a preset's name"},
        {"type": "object", "description": "a preset (`preset`) and the fields it overrides, or every field", "properties": {"preset": {"type": "string", "enum": names}}}
    ]})
}

/// JSON Schema of a scenario spec (the adapter's; the contract's generated schema replaces it).
pub fn scenario_schema() -> Value {
    json!({
        "type": "object",
        "additionalProperties": false,
        "description": "A scenario: each part a preset's name or an object with an optional `preset` and the fields it overrides (GET /api/v1/presets lists every field). Field names carry their unit.",
        "properties": {
            "preset": {"type": "string", "enum": presets::SCENARIOS},
            "robot": part_schema(&presets::ROBOTS),
            "soil": part_schema(&presets::SOILS),
            "implement": part_schema(&presets::IMPLEMENTS),
            "cycle": part_schema(&presets::CYCLES),
            "controller": {"type": "object", "properties": {"p_gain": {"type": "number", "exclusiveMinimum": 0}, "awd_rear_bias": {"type": "number"}, "slip_limit_front": {"type": "number"}, "slip_limit_rear": {"type": "number"}, "skid_limit": {"type": "number"}}, "additionalProperties": false},
            "numerics": {"type": "object", "properties": {"time_step_s": {"type": "number", "exclusiveMinimum": 0}, "quadrature": {"type": "string", "enum": ["gauss_legendre", "trapezoid"]}, "series_interval_s": {"type": ["number", "null"], "exclusiveMinimum": 0}}},
            "options": {"type": "object", "properties": {
                "tine_angle": {"type": "string", "enum": ["reference", "corrected"]},
                "second_pass": {"type": "string", "enum": ["front_wheel", "rear_wheel"]},
                "traction_control_factor": {"type": "string", "enum": ["monotone", "reference"]},
                "pitch_moment_arms": {"type": "string", "enum": ["held", "continuous"]}
            }, "additionalProperties": false}
        },
        "required": ["robot", "soil"]
    })
}

pub fn gain_schema() -> Value {
    json!({"oneOf": [{"type": "string", "enum": ["auto"]}, {"type": "number", "exclusiveMinimum": 0}]})
}

impl Process for Simulate {
    fn id(&self) -> &'static str {
        ID
    }

    fn description(&self) -> ProcessDescription {
        ProcessDescription {
            title: "Simulate one scenario",
            description: "Runs a robot pulling the tine harrow through the operation cycle: calibrates the set depth for a target actual depth and the lowest succeeding P gain when asked, then reports success, Wh/km, kWh/ha, hectares per charge, the loss breakdown and the time series.",
            version: sim::MODEL_VERSION.to_owned(),
            sync: true,
            inputs: json!({
                "scenario": {"title": "Scenario", "description": "Presets and overrides; see GET /api/v1/presets.", "schema": scenario_schema(), "minOccurs": 1, "maxOccurs": 1},
                "target_depth_m": {"title": "Target actual tine depth [m]", "description": "Calibrate the set depth so that the actual average depth over the constant-speed section is this (within 2 mm). Absent: the scenario's set depth as it is.", "schema": {"type": "number", "minimum": 0, "maximum": 0.4}, "minOccurs": 0, "maxOccurs": 1},
                "p_gain": {"title": "P gain", "description": "\"auto\": the lowest gain with which the robot reaches the target speed; a number fixes it. Default: the scenario's controller.p_gain if it sets one, else \"auto\".", "schema": gain_schema(), "minOccurs": 0, "maxOccurs": 1},
                "series_interval_s": {"title": "Series interval [s]", "description": "Interval of the recorded time series (default 0.05 s); null records none.", "schema": {"type": ["number", "null"], "exclusiveMinimum": 0}, "minOccurs": 0, "maxOccurs": 1},
                "channels": {"title": "Series channels", "description": "Series columns to store (default all); time_s is always stored.", "schema": {"type": "array", "items": {"type": "string", "enum": Series::COLUMNS}}, "minOccurs": 0, "maxOccurs": 1}
            }),
            outputs: json!({
                "outcome": {"title": "Outcome", "description": "What `tilth run --json` reports: success, failure_reason, wh_per_km, kwh_per_ha, ha_per_charge, losses_wh_per_km, constant_speed, …", "schema": {"type": "object"}},
                "set_depth_m": {"title": "Set depth as run [m]", "schema": {"type": "number"}},
                "calibration": {"title": "Calibration", "description": "What the depth calibration and the gain search found, and what they cost.", "schema": {"type": "object"}},
                "wall_time_s": {"title": "Wall time [s]", "schema": {"type": "number"}}
            }),
        }
    }

    fn prepare(&self, inputs: &Value) -> Result<Prepared, Vec<InputError>> {
        let r = parse(inputs)?;
        let normalized = json!({
            "scenario": r.scenario,
            "target_depth_m": r.target_depth_m,
            "p_gain": gain_value(r.gain),
            "channels": r.channels,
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
        let r = from_normalized(normalized)?;
        let depth = r
            .target_depth_m
            .map_or(DepthChoice::Set, DepthChoice::Target);
        let calibrating = r.target_depth_m.is_some() || r.gain == GainChoice::AUTO;
        // A calibrated case costs about 2.5 plain runs of simulated time (README).
        let budget = if calibrating { 2.5 } else { 1.0 };
        let (mut done_s, mut last_s, mut runs) = (0.0, 0.0, 1);
        let mut observer = |p: Progress| {
            if p.simulated_s < last_s {
                // A new probe or run began.
                done_s += last_s;
                runs += 1;
            }
            last_s = p.simulated_s;
            let fraction = ((done_s + p.simulated_s) / (budget * p.expected_s)).min(0.99);
            let phase = if calibrating {
                format!("calibrating: run {runs}")
            } else {
                "simulating".to_owned()
            };
            ctx.progress(fraction, &phase);
            if ctx.cancelled() {
                Flow::Cancel
            } else {
                Flow::Continue
            }
        };
        let started = Instant::now();
        let c = calibrate::calibrate(&r.scenario, depth, r.gain, &mut observer).map_err(
            |e| match e {
                SimError::Cancelled => JobFailure::Cancelled,
                SimError::Invalid(e) => JobFailure::Failed {
                    code: "invalid_scenario".into(),
                    detail: e.to_string(),
                },
            },
        )?;
        let wall = started.elapsed().as_secs_f64();
        let series = c
            .outcome
            .series
            .as_ref()
            .map(|s| Columns::from_series(s, r.channels.as_deref()));
        Ok(JobOutput {
            results: results_document(&c, wall),
            series,
            simulated_s: c.effort.simulated_s,
        })
    }
}

/// Simulate inputs for one resolved scenario (used by the study's cases).
pub fn inputs_for(scenario: &Scenario, target_depth_m: Option<f64>, gain: GainChoice) -> Value {
    let mut m = Map::new();
    m.insert("scenario".into(), json!(scenario));
    if let Some(t) = target_depth_m {
        m.insert("target_depth_m".into(), json!(t));
    }
    m.insert("p_gain".into(), gain_value(gain));
    m.insert("series_interval_s".into(), Value::Null);
    Value::Object(m)
}
