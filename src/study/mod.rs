//! Studies: many calibrated cases run in parallel, and what they show together — the success
//! matrices, Wh/km statistics, trends and, for the paper's study, the comparison with its
//! published figures.
//!
//! This layer sits on the pure core (`sim`): it adds parallelism (on the caller's rayon pool),
//! a result stream and cancellation across cases; no I/O.

pub mod paper;
pub mod report;

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::sim::calibrate::{self, DepthCalibration, DepthChoice, Effort, GainChoice, GainSearch};
use crate::sim::scenario::{FieldError, Scenario, ScenarioError};
use crate::sim::{Flow, Outcome, Progress, SimError, spec};

/// A study as a user writes it: a grid, or an explicit list of cases.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum StudySpec {
    Grid(Grid),
    Cases(CaseList),
}

/// Robots × soils × target depths × speeds, with overrides applied to every case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    pub robots: Vec<String>,
    pub soils: Vec<String>,
    /// Actual average tine depths to calibrate for; `set_depths_m` uses set depths instead.
    #[serde(default)]
    pub target_depths_m: Vec<f64>,
    #[serde(default)]
    pub set_depths_m: Vec<f64>,
    pub speeds_kmh: Vec<f64>,
    /// A scenario spec merged into every case (e.g. `{"controller": {"awd_rear_bias": 1.4}}`).
    #[serde(default)]
    pub overrides: Option<Value>,
    /// `"auto"` (default) or a fixed gain.
    #[serde(default = "auto")]
    pub p_gain: GainChoice,
}

fn auto() -> GainChoice {
    GainChoice::AUTO
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseList {
    pub cases: Vec<CaseInput>,
}

/// One explicit case: a scenario spec and, optionally, the actual depth to calibrate for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseInput {
    pub scenario: Value,
    #[serde(default)]
    pub target_depth_m: Option<f64>,
    #[serde(default = "auto")]
    pub p_gain: GainChoice,
}

/// A resolved, validated case ready to run.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// The robot's and soil's preset names ("custom" for a robot or soil given in full).
    pub robot: String,
    pub soil: String,
    pub target_depth_m: Option<f64>,
    pub scenario: Scenario,
    pub p_gain: GainChoice,
}

/// The result of one case: its labels, what the calibration found, and the outcome (without
/// its series).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseResult {
    /// Position of the case in the study's list of cases (0-based).
    pub case_index: usize,
    /// The robot's and soil's preset names ("custom" for one given in full).
    pub robot: String,
    pub soil: String,
    /// The actual average tine depth the case was calibrated for [m]; `null`: the set depth was
    /// used as given.
    pub target_depth_m: Option<f64>,
    /// Target (cruise) speed of the cycle [km/h].
    pub target_speed_kmh: f64,
    /// The set tine depth the case ran with [m].
    pub set_depth_m: f64,
    /// The depth calibration, when the case asked for a target depth.
    pub depth_calibration: Option<DepthCalibration>,
    /// The gain search, when the case asked for `"auto"`.
    pub gain_search: Option<GainSearch>,
    /// Runs and simulated time of the case, calibration included.
    pub effort: Effort,
    /// Wall-clock time of the case [s] (the only number that is not reproducible).
    pub wall_time_s: f64,
    pub outcome: Outcome,
}

/// What a study run returns: the finished cases, in case order, and whether it was cancelled
/// (then only the cases finished by then are there).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyRun {
    pub results: Vec<CaseResult>,
    pub cancelled: bool,
}

/// Why a study did not produce results.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StudyError {
    #[error(transparent)]
    Invalid(#[from] ScenarioError),
}

fn part_name(spec: &Value, part: &str) -> String {
    match spec.get(part) {
        Some(Value::String(s)) => s.clone(),
        Some(Value::Object(o)) => o
            .get("preset")
            .and_then(Value::as_str)
            .unwrap_or("custom")
            .to_owned(),
        _ => "custom".to_owned(),
    }
}

fn prefixed(e: ScenarioError, prefix: &str) -> ScenarioError {
    ScenarioError {
        errors: e
            .errors
            .into_iter()
            .map(|f| FieldError::new(format!("{prefix}.{}", f.field), f.reason))
            .collect(),
    }
}

/// Expands and validates a study spec into its cases; every error names the case.
pub fn expand(study: &StudySpec) -> Result<Vec<Case>, ScenarioError> {
    let mut cases = Vec::new();
    let mut errors = Vec::new();
    match study {
        StudySpec::Grid(g) => {
            let depths: Vec<(Option<f64>, Option<f64>)> = match (
                g.target_depths_m.is_empty(),
                g.set_depths_m.is_empty(),
            ) {
                (false, true) => g.target_depths_m.iter().map(|&d| (Some(d), None)).collect(),
                (true, false) => g.set_depths_m.iter().map(|&d| (None, Some(d))).collect(),
                _ => return Err(FieldError::new(
                    "target_depths_m",
                    "give exactly one of target_depths_m and set_depths_m, with at least one depth",
                )
                .into()),
            };
            for (field, n) in [
                ("robots", g.robots.len()),
                ("soils", g.soils.len()),
                ("speeds_kmh", g.speeds_kmh.len()),
            ] {
                if n == 0 {
                    errors.push(FieldError::new(field, "must list at least one value"));
                }
            }
            for (i, (target, _)) in depths.iter().enumerate() {
                if let Some(t) = target
                    && !(t.is_finite() && (0.0..=0.4).contains(t))
                {
                    errors.push(FieldError::new(
                        format!("target_depths_m[{i}]"),
                        format!("must be between 0 and 0.4 m, got {t}"),
                    ));
                }
            }
            if !errors.is_empty() {
                return Err(ScenarioError { errors });
            }
            for robot in &g.robots {
                for soil in &g.soils {
                    for (target, set) in &depths {
                        for speed in &g.speeds_kmh {
                            let mut v = g
                                .overrides
                                .clone()
                                .unwrap_or_else(|| Value::Object(Default::default()));
                            if !v.is_object() {
                                return Err(FieldError::new(
                                    "overrides",
                                    "must be a scenario object",
                                )
                                .into());
                            }
                            let mut own = serde_json::json!({"robot": robot, "soil": soil, "cycle": {"speed_kmh": speed}, "numerics": {"series_interval_s": null}});
                            if let Some(set) = set {
                                own["implement"] = serde_json::json!({"set_depth_m": set});
                            }
                            // A fixed gain is validated with the rest of the case.
                            if let GainChoice::Fixed(g) = g.p_gain {
                                own["controller"] = serde_json::json!({"p_gain": g});
                            }
                            spec::merge(&mut v, &own);
                            let label = format!(
                                "case {robot}/{soil}/{}/{speed} km/h",
                                target.or(*set).unwrap_or(f64::NAN)
                            );
                            match spec::resolve(&v) {
                                Ok(scenario) => cases.push(Case {
                                    robot: robot.clone(),
                                    soil: soil.clone(),
                                    target_depth_m: *target,
                                    scenario,
                                    p_gain: g.p_gain,
                                }),
                                Err(e) => errors.extend(prefixed(e, &label).errors),
                            }
                        }
                    }
                }
            }
        }
        StudySpec::Cases(list) => {
            for (i, c) in list.cases.iter().enumerate() {
                let mut v = c.scenario.clone();
                if let (GainChoice::Fixed(g), true) = (c.p_gain, v.is_object()) {
                    spec::merge(&mut v, &serde_json::json!({"controller": {"p_gain": g}}));
                }
                match spec::resolve(&v) {
                    Ok(scenario) => cases.push(Case {
                        robot: part_name(&c.scenario, "robot"),
                        soil: part_name(&c.scenario, "soil"),
                        target_depth_m: c.target_depth_m,
                        scenario,
                        p_gain: c.p_gain,
                    }),
                    Err(e) => errors.extend(prefixed(e, &format!("cases[{i}].scenario")).errors),
                }
            }
        }
    }
    if errors.is_empty() {
        Ok(cases)
    } else {
        Err(ScenarioError { errors })
    }
}

/// Runs one case, the `index`th of its study: calibrate as asked, then the full run.
pub fn run_case(index: usize, case: &Case, cancel: &AtomicBool) -> Result<CaseResult, SimError> {
    let started = std::time::Instant::now();
    let mut observer = |_: Progress| {
        if cancel.load(Ordering::Relaxed) {
            Flow::Cancel
        } else {
            Flow::Continue
        }
    };
    let depth = case
        .target_depth_m
        .map_or(DepthChoice::Set, DepthChoice::Target);
    let mut scenario = case.scenario.clone();
    if let GainChoice::Fixed(g) = case.p_gain {
        scenario.controller.p_gain = g;
    }
    let c = calibrate::calibrate(&scenario, depth, case.p_gain, &mut observer)?;
    Ok(CaseResult {
        case_index: index,
        robot: case.robot.clone(),
        soil: case.soil.clone(),
        target_depth_m: case.target_depth_m,
        target_speed_kmh: c.scenario.cycle.speed_kmh,
        set_depth_m: c.scenario.implement.set_depth_m,
        depth_calibration: c.depth,
        gain_search: c.gain,
        effort: c.effort,
        wall_time_s: started.elapsed().as_secs_f64(),
        outcome: Outcome {
            series: None,
            ..c.outcome
        },
    })
}

/// Runs the cases on the current rayon pool (the caller's: run this inside `pool.install` to
/// choose the threads), slowest first for a short tail. `on_result` hears of each case as it
/// finishes, with its index in `cases`. Setting `cancel` stops every running case and starts
/// no new one; the cases finished by then are returned, with `cancelled` set.
pub fn run(
    cases: &[Case],
    on_result: &(dyn Fn(usize, &CaseResult) + Sync),
    cancel: &AtomicBool,
) -> Result<StudyRun, StudyError> {
    // Low target speeds mean long cycles: start those first.
    let mut order: Vec<usize> = (0..cases.len()).collect();
    order.sort_by(|&a, &b| {
        cases[a]
            .scenario
            .cycle
            .speed_kmh
            .total_cmp(&cases[b].scenario.cycle.speed_kmh)
    });
    let invalid: Mutex<Option<ScenarioError>> = Mutex::new(None);
    let finished: Vec<CaseResult> = order
        .par_iter()
        .filter_map(|&i| {
            if cancel.load(Ordering::Relaxed) {
                return None;
            }
            match run_case(i, &cases[i], cancel) {
                Ok(r) => {
                    on_result(i, &r);
                    Some(r)
                }
                Err(SimError::Cancelled) => None,
                Err(SimError::Invalid(e)) => {
                    invalid.lock().expect("not poisoned").get_or_insert(e);
                    None
                }
            }
        })
        .collect();
    if let Some(e) = invalid.into_inner().expect("not poisoned") {
        return Err(StudyError::Invalid(e));
    }
    let mut results = finished;
    results.sort_by_key(|r| r.case_index);
    let cancelled = results.len() < cases.len();
    Ok(StudyRun { results, cancelled })
}
