//! One request for one simulation, the same everywhere: a `tilth run --request` file, a study
//! case, the inputs of the API's `simulate` process.
//!
//! A [`SimulateRequest`] is what a client writes; [`SimulateRequest::validate`] is the gate to a
//! [`ValidRequest`], the only thing [`execute`] runs. A valid request carries its *normalized*
//! form (every preset resolved, every default written out: running it again gives the same
//! numbers bit for bit) and the hash of that form, the key results are cached under.

use serde::de::{self, Deserializer, Visitor};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use utoipa::ToSchema;

use super::calibrate::{self, Calibration};
use super::outcome::{ChannelSet, Outcome};
use super::patch::present;
use super::run::{Observer, SimError};
use super::scenario::{ImplementMode, P_GAIN, caps};
use super::spec::ScenarioSpec;
use super::validate::{Bound, Checker, Code, FieldError, ValidScenario, ValidationErrors};

/// Version of the model's numbers: bump it whenever a change alters any result (the golden test
/// `tests/golden.rs` fails until you do). Results are cached per model version.
pub const MODEL_VERSION: &str = "2026.12.6";
/// Version of the JSON contract (request and result shapes).
pub const SCHEMA_VERSION: &str = "1.0.0";
/// The default interval of the recorded time series.
pub const DEFAULT_SERIES_INTERVAL_S: f64 = 0.05;

/// How the P gain of a run is chosen: `"auto"` (the lowest gain, up to 30, with which the run
/// reaches the target speed, MODEL §11.3) or a number (s/m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
#[serde(untagged)]
pub enum GainChoice {
    /// The lowest gain with which the run succeeds (written `"auto"`).
    Auto(AutoMarker),
    Fixed(f64),
}

/// The literal `"auto"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum AutoMarker {
    Auto,
}

impl GainChoice {
    pub const AUTO: GainChoice = GainChoice::Auto(AutoMarker::Auto);
}

impl<'de> Deserialize<'de> for GainChoice {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct GainVisitor;
        impl Visitor<'_> for GainVisitor {
            type Value = GainChoice;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("\"auto\" or a number")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<GainChoice, E> {
                if v == "auto" {
                    Ok(GainChoice::AUTO)
                } else {
                    Err(E::invalid_value(de::Unexpected::Str(v), &self))
                }
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<GainChoice, E> {
                Ok(GainChoice::Fixed(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<GainChoice, E> {
                Ok(GainChoice::Fixed(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<GainChoice, E> {
                Ok(GainChoice::Fixed(v as f64))
            }
        }
        d.deserialize_any(GainVisitor)
    }
}

impl std::str::FromStr for GainChoice {
    type Err = String;
    fn from_str(text: &str) -> Result<Self, String> {
        if text == "auto" {
            return Ok(GainChoice::AUTO);
        }
        text.parse::<f64>()
            .map(GainChoice::Fixed)
            .map_err(|_| format!("expected a number or \"auto\", got \"{text}\""))
    }
}

/// How the tine depth of a run is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DepthChoice {
    /// Use the scenario's set depth as it is.
    Set,
    /// Find the set depth whose actual average depth over the constant-speed section is this.
    Target(f64),
}

/// What the run records besides the outcome.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct OutputOptions {
    /// Interval of the recorded time series; `null` records none. Default 0.05 s.
    #[serde(default = "default_series_interval")]
    pub series_interval_s: Option<f64>,
    /// The series channels to record (names as listed by the outcome's series); absent: all.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "present"
    )]
    pub channels: Option<Vec<String>>,
}

fn default_series_interval() -> Option<f64> {
    Some(DEFAULT_SERIES_INTERVAL_S)
}

impl Default for OutputOptions {
    fn default() -> Self {
        OutputOptions {
            series_interval_s: default_series_interval(),
            channels: None,
        }
    }
}

/// One simulation, as a client writes it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SimulateRequest {
    pub scenario: ScenarioSpec,
    /// The actual average tine depth over the constant-speed section to reach (as the study
    /// reports depths): tilth finds the set depth that gives it within 2 mm. Absent: the
    /// scenario's `implement.set_depth_m` is used as it is.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "present"
    )]
    #[schema(value_type = f64)]
    pub target_depth_m: Option<f64>,
    /// `"auto"` or a number. Absent: the scenario's `controller.p_gain` when the spec (or its
    /// scenario preset) sets one, else `"auto"`.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "present"
    )]
    #[schema(value_type = GainChoice)]
    pub p_gain: Option<GainChoice>,
    #[serde(default)]
    pub output: OutputOptions,
}

/// A request that passed [`SimulateRequest::validate`].
#[derive(Debug, Clone, PartialEq)]
pub struct ValidRequest {
    scenario: ValidScenario,
    depth: DepthChoice,
    gain: GainChoice,
    output: OutputOptions,
    channels: ChannelSet,
    normalized: SimulateRequest,
    hash: String,
    robot: Option<super::presets::RobotPreset>,
    soil: Option<super::presets::SoilPreset>,
}

/// Range of a target actual depth (also bounded by the tines' length).
pub(crate) const TARGET_DEPTH: Bound = Bound::positive(2.0);
/// Range of a series interval (also bounded below by the time step).
pub(crate) const SERIES_INTERVAL: Bound = Bound::closed(1e-5, 60.0);

impl SimulateRequest {
    /// A request for the scenario `spec` with the defaults: set depth, gain as the spec says,
    /// the default series.
    pub fn new(scenario: ScenarioSpec) -> Self {
        SimulateRequest {
            scenario,
            target_depth_m: None,
            p_gain: None,
            output: OutputOptions::default(),
        }
    }

    /// Parses a JSON value, naming the offending field on failure.
    pub fn from_json(value: &serde_json::Value) -> Result<Self, ValidationErrors> {
        Ok(super::validate::parse(value)?)
    }

    /// The validation gate: resolves the scenario and checks every field of the request; all
    /// errors at once, with pointers into the request (`/scenario/robot/mass_kg`).
    pub fn validate(&self) -> Result<ValidRequest, ValidationErrors> {
        let resolved = self.scenario.resolve().map_err(|e| e.under("/scenario"))?;
        let mut scenario = resolved.scenario;
        let mut c = Checker::default();
        let gain = match self.p_gain {
            Some(g) => g,
            None if resolved.p_gain_given => GainChoice::Fixed(scenario.controller.p_gain),
            None => GainChoice::AUTO,
        };
        if let GainChoice::Fixed(g) = gain
            && c.range("/p_gain", g, P_GAIN)
        {
            scenario.controller.p_gain = g;
        }
        let mut scenario_checks = Checker::default();
        scenario.check(&mut scenario_checks);
        c.errors.extend(
            scenario_checks
                .errors
                .into_iter()
                .map(|e| e.under("/scenario")),
        );
        let depth = match self.target_depth_m {
            None => DepthChoice::Set,
            Some(_) if scenario.implement.mode == ImplementMode::Raised => {
                c.fail(
                    "/target_depth_m",
                    Code::Inconsistent,
                    "a raised implement (/scenario/implement/mode \"raised\") works no depth: remove target_depth_m or set the mode to \"working\"",
                );
                DepthChoice::Set
            }
            Some(t) => {
                if c.range("/target_depth_m", t, TARGET_DEPTH)
                    && t > scenario.implement.tine_length_m
                {
                    c.fail(
                        "/target_depth_m",
                        Code::Inconsistent,
                        format!(
                            "is deeper than the tines reach (/scenario/implement/tine_length_m is {} m)",
                            scenario.implement.tine_length_m
                        ),
                    );
                }
                DepthChoice::Target(t)
            }
        };
        if let Some(dt) = self.output.series_interval_s
            && c.range("/output/series_interval_s", dt, SERIES_INTERVAL)
        {
            let step = scenario.numerics.time_step_s;
            let samples = scenario.cycle.time_limit_s() / dt;
            if dt < step {
                c.fail(
                    "/output/series_interval_s",
                    Code::Inconsistent,
                    format!(
                        "is shorter than the time step /scenario/numerics/time_step_s ({step} s)"
                    ),
                );
            } else if samples > caps::MAX_SERIES_SAMPLES {
                c.fail(
                    "/output/series_interval_s",
                    Code::TooLarge,
                    format!(
                        "would record up to {samples:.0} samples (a time limit of {:.0} s from the cycle's distance_m, speed_kmh, delays and time_limit_factor); at most {:.0} are allowed",
                        scenario.cycle.time_limit_s(),
                        caps::MAX_SERIES_SAMPLES
                    ),
                );
            }
        }
        let channels = channel_set(
            &self.output.channels,
            scenario.implement.tine_rows.len(),
            &mut c,
        );
        c.finish()?;
        let scenario = ValidScenario::adjusted(scenario);
        let normalized = SimulateRequest {
            scenario: ScenarioSpec::explicit(&scenario),
            target_depth_m: self.target_depth_m,
            p_gain: Some(gain),
            output: self.output.clone(),
        };
        let hash = hash_of(&normalized);
        Ok(ValidRequest {
            scenario,
            depth,
            gain,
            output: self.output.clone(),
            channels,
            normalized,
            hash,
            robot: resolved.robot,
            soil: resolved.soil,
        })
    }
}

/// The channel selection, checked against the harrow's rows (all channels when absent).
fn channel_set(channels: &Option<Vec<String>>, rows: usize, c: &mut Checker) -> ChannelSet {
    let Some(names) = channels else {
        return ChannelSet::all();
    };
    if names.is_empty() {
        c.fail(
            "/output/channels",
            Code::OutOfRange,
            "lists no channel: name at least one, or leave the field out to record all",
        );
    }
    for (i, name) in names.iter().enumerate() {
        if let Err(e) = ChannelSet::parse(std::slice::from_ref(name), rows) {
            c.fail(
                format!("/output/channels/{i}"),
                Code::UnknownValue,
                e.to_string(),
            );
        } else if names[..i].contains(name) {
            c.fail(
                format!("/output/channels/{i}"),
                Code::Inconsistent,
                format!("\"{name}\" is listed twice"),
            );
        }
    }
    ChannelSet::parse(names, rows).unwrap_or_default()
}

/// `sha256:` and the hex digest of the request's canonical JSON (struct fields in declaration
/// order, floats in their shortest round-trip form).
fn hash_of(normalized: &SimulateRequest) -> String {
    let bytes = serde_json::to_vec(normalized).expect("a request serializes");
    format!("sha256:{}", hex::encode(Sha256::digest(&bytes)))
}

impl ValidRequest {
    pub fn scenario(&self) -> &ValidScenario {
        &self.scenario
    }
    pub fn depth(&self) -> DepthChoice {
        self.depth
    }
    pub fn gain(&self) -> GainChoice {
        self.gain
    }
    pub fn output(&self) -> &OutputOptions {
        &self.output
    }
    /// The series channels to record.
    pub fn channels(&self) -> &ChannelSet {
        &self.channels
    }
    /// The request with every preset resolved and every default written out.
    pub fn normalized(&self) -> &SimulateRequest {
        &self.normalized
    }
    /// Content hash of the normalized request.
    pub fn hash(&self) -> &str {
        &self.hash
    }
    /// The robot's preset, if the request named one.
    pub fn robot_preset(&self) -> Option<super::presets::RobotPreset> {
        self.robot
    }
    pub fn soil_preset(&self) -> Option<super::presets::SoilPreset> {
        self.soil
    }
}

/// Which model and contract produced a result, and for which request.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Provenance {
    pub model_version: String,
    pub schema_version: String,
    /// Hash of the normalized request (see [`ValidRequest::hash`]).
    pub request_hash: String,
}

impl Provenance {
    pub fn of(request: &ValidRequest) -> Self {
        Provenance {
            model_version: MODEL_VERSION.to_owned(),
            schema_version: SCHEMA_VERSION.to_owned(),
            request_hash: request.hash.clone(),
        }
    }
}

/// The result of one request: byte-stable for the same request and model version (wall time
/// lives in the caller's run metadata, not here).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct SimulationResult {
    pub provenance: Provenance,
    /// What the depth calibration and the gain search found, and what they cost.
    pub calibration: Calibration,
    pub outcome: Outcome,
}

/// Runs a valid request: calibrates depth and gain as it asks, then the full run.
pub fn execute(
    request: &ValidRequest,
    observer: &mut dyn Observer,
) -> Result<SimulationResult, SimError> {
    let (calibration, outcome) = calibrate::calibrate(request, observer)?;
    Ok(SimulationResult {
        provenance: Provenance::of(request),
        calibration,
        outcome,
    })
}

impl From<FieldError> for SimError {
    fn from(e: FieldError) -> Self {
        SimError::Invalid(e.into())
    }
}
