//! Studies: many calibrated cases run in parallel, and what they show together — the success
//! matrices, Wh/km statistics, trends and, for the paper's study, the comparison with its
//! published figures.
//!
//! This layer sits on the pure core (`sim`): it adds parallelism (on the caller's rayon pool),
//! a result stream and cancellation across cases; no I/O.

pub mod paper;
pub mod report;

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use serde::{Deserialize, Serialize};

use crate::sim::calibrate::{DepthCalibration, Effort, GainSearch};
use crate::sim::presets::{RobotPreset, SoilPreset};
use crate::sim::request::{self, GainChoice, SimulateRequest, ValidRequest};
use crate::sim::spec::{PartSpec, ScenarioSpec, patch_mut};
use crate::sim::validate::{Bound, Checker, Code, FieldError, ValidationErrors};
use crate::sim::{Flow, Outcome, Progress, SimError};

/// Most cases one study may have.
pub const MAX_CASES: usize = 1000;

/// A study as a user writes it: exactly one of `grid`, `cases` or `paper`, e.g.
/// `{"grid": {"robots": ["rwd2"], …}}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum StudySpec {
    /// Robots × soils × depths × speeds.
    Grid(Grid),
    /// An explicit list of simulation requests.
    Cases(CaseList),
    /// The paper's 120 cases: 5 robots × 2 soils × 5/10/15 cm actual depth × 4/6/8/10 km/h,
    /// each calibrated to its depth with its lowest succeeding gain; compared with the
    /// published figures.
    Paper(PaperStudy),
}

/// The paper's study; `overrides` vary it (options, maps, gains) for a comparison.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PaperStudy {
    /// A scenario spec merged into every case, as in a grid.
    #[serde(default)]
    pub overrides: ScenarioSpec,
}

/// Robots × soils × depths × speeds, with overrides applied to every case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    pub robots: Vec<RobotPreset>,
    pub soils: Vec<SoilPreset>,
    /// Actual average tine depths to calibrate for; give this or `set_depths_m`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub target_depths_m: Vec<f64>,
    /// Set depths, used as they are.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub set_depths_m: Vec<f64>,
    pub speeds_kmh: Vec<f64>,
    /// A scenario spec merged into every case (e.g. `{"controller": {"awd_rear_bias": 1.4}}`);
    /// its `robot` and `soil` may patch the grid's presets but not name others.
    #[serde(default)]
    pub overrides: ScenarioSpec,
    /// `"auto"` (default) or a fixed gain for every case.
    #[serde(default = "auto")]
    pub p_gain: GainChoice,
}

fn auto() -> GainChoice {
    GainChoice::AUTO
}

/// An explicit list of cases: `{"cases": [request, …]}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(transparent)]
pub struct CaseList(pub Vec<SimulateRequest>);

/// A validated case ready to run.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// The robot's and soil's preset names (`custom` for a robot or soil given in full).
    pub robot: String,
    pub soil: String,
    pub target_depth_m: Option<f64>,
    pub request: ValidRequest,
}

/// The result of one case: its labels, what the calibration found, and the outcome (without
/// its series).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct StudyRun {
    pub results: Vec<CaseResult>,
    pub cancelled: bool,
}

/// Why a study did not produce results.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StudyError {
    #[error(transparent)]
    Invalid(#[from] ValidationErrors),
}

impl StudySpec {
    /// Parses a JSON value, naming the offending field on failure.
    pub fn from_json(value: &serde_json::Value) -> Result<Self, ValidationErrors> {
        Ok(crate::sim::validate::parse(value)?)
    }

    /// The simulation requests of the study, unvalidated, with the pointer of the field each
    /// comes from, and the errors of the study's own fields (a grid's axes).
    pub fn requests(&self) -> (Vec<(String, SimulateRequest)>, Vec<FieldError>) {
        match self {
            StudySpec::Grid(g) => g.requests("/grid"),
            StudySpec::Paper(p) => paper::grid(&p.overrides).requests("/paper"),
            StudySpec::Cases(list) => (
                list.0
                    .iter()
                    .enumerate()
                    .map(|(i, c)| (format!("/cases/{i}"), c.clone()))
                    .collect(),
                Vec::new(),
            ),
        }
    }
}

/// A grid's speed or depth: the ranges of the scenario's own fields.
const GRID_SPEED: Bound = Bound::closed(0.1, 25.0);
const GRID_DEPTH: Bound = Bound::up_to(2.0);

impl Grid {
    /// The cases of the grid's valid values, and the errors of the invalid ones.
    fn requests(&self, at: &str) -> (Vec<(String, SimulateRequest)>, Vec<FieldError>) {
        let mut c = Checker::default();
        for (field, n) in [
            ("robots", self.robots.len()),
            ("soils", self.soils.len()),
            ("speeds_kmh", self.speeds_kmh.len()),
        ] {
            if n == 0 {
                c.fail(
                    format!("{at}/{field}"),
                    Code::Required,
                    "must list at least one value",
                );
            }
        }
        let depths: Vec<(Option<f64>, Option<f64>)> = match (
            self.target_depths_m.is_empty(),
            self.set_depths_m.is_empty(),
        ) {
            (false, true) => self
                .target_depths_m
                .iter()
                .map(|&d| (Some(d), None))
                .collect(),
            (true, false) => self.set_depths_m.iter().map(|&d| (None, Some(d))).collect(),
            _ => {
                c.fail(
                    format!("{at}/target_depths_m"),
                    Code::Inconsistent,
                    "give exactly one of target_depths_m and set_depths_m, with at least one depth",
                );
                Vec::new()
            }
        };
        // Only the valid values of an axis make cases, so that the overrides are checked too.
        let speeds: Vec<f64> = (self.speeds_kmh.iter().enumerate())
            .filter(|&(i, &v)| c.range(format!("{at}/speeds_kmh/{i}"), v, GRID_SPEED))
            .map(|(_, &v)| v)
            .collect();
        let name = if self.target_depths_m.is_empty() {
            "set_depths_m"
        } else {
            "target_depths_m"
        };
        let depths: Vec<(Option<f64>, Option<f64>)> = (depths.into_iter().enumerate())
            .filter(|&(i, (t, s))| {
                c.range(
                    format!("{at}/{name}/{i}"),
                    t.or(s).unwrap_or(0.0),
                    GRID_DEPTH,
                )
            })
            .map(|(_, d)| d)
            .collect();
        if matches!(self.overrides.robot, Some(PartSpec::Preset(_)))
            || matches!(&self.overrides.robot, Some(PartSpec::Patch(p)) if p.preset.is_some())
        {
            c.fail(
                format!("{at}/overrides/robot"),
                Code::Inconsistent,
                "must not name a preset: the grid's robots do",
            );
        }
        if matches!(self.overrides.soil, Some(PartSpec::Preset(_)))
            || matches!(&self.overrides.soil, Some(PartSpec::Patch(p)) if p.preset.is_some())
        {
            c.fail(
                format!("{at}/overrides/soil"),
                Code::Inconsistent,
                "must not name a preset: the grid's soils do",
            );
        }
        let total = self.robots.len() * self.soils.len() * depths.len() * speeds.len();
        if total > MAX_CASES {
            c.fail(
                at,
                Code::TooLarge,
                format!("has {total} cases; at most {MAX_CASES} are allowed"),
            );
            return (Vec::new(), c.errors);
        }
        let mut out = Vec::with_capacity(total);
        for &robot in &self.robots {
            for &soil in &self.soils {
                for &(target, set) in &depths {
                    for &speed in &speeds {
                        out.push((
                            format!("{at}/overrides"),
                            self.case(robot, soil, target, set, speed),
                        ));
                    }
                }
            }
        }
        (out, c.errors)
    }

    /// One case of the grid: the overrides with the grid's robot, soil, depth and speed.
    fn case(
        &self,
        robot: RobotPreset,
        soil: SoilPreset,
        target: Option<f64>,
        set: Option<f64>,
        speed: f64,
    ) -> SimulateRequest {
        let mut spec = self.overrides.clone();
        patch_mut(&mut spec.robot).preset = Some(robot);
        patch_mut(&mut spec.soil).preset = Some(soil);
        patch_mut(&mut spec.cycle).speed_kmh = Some(speed);
        if let Some(set) = set {
            patch_mut(&mut spec.implement).set_depth_m = Some(set);
        }
        SimulateRequest {
            scenario: spec,
            target_depth_m: target,
            p_gain: Some(self.p_gain),
            output: request::OutputOptions {
                series_interval_s: None,
                channels: None,
            },
        }
    }
}

/// Expands and validates a study into its cases; every error names the field it comes from
/// (`/cases/3/scenario/robot/mass_kg`, `/grid/speeds_kmh/2`, `/grid/overrides/…`).
pub fn expand(study: &StudySpec) -> Result<Vec<Case>, ValidationErrors> {
    let (requests, mut errors) = study.requests();
    if requests.len() > MAX_CASES {
        return Err(FieldError::new(
            "/cases",
            Code::TooLarge,
            format!(
                "has {} cases; at most {MAX_CASES} are allowed",
                requests.len()
            ),
        )
        .into());
    }
    let mut cases = Vec::with_capacity(requests.len());
    for (at, r) in requests {
        match r.validate() {
            Ok(v) => cases.push(Case {
                robot: v
                    .robot_preset()
                    .map_or("custom".to_owned(), |p| p.name().to_owned()),
                soil: v
                    .soil_preset()
                    .map_or("custom".to_owned(), |p| p.name().to_owned()),
                target_depth_m: r.target_depth_m,
                request: v,
            }),
            Err(e) => {
                for f in e.errors {
                    // A grid's overrides fail the same way in every case: report them once,
                    // under the override's own field.
                    let f = if at.ends_with("/overrides") {
                        let pointer = f
                            .pointer
                            .strip_prefix("/scenario")
                            .unwrap_or(&f.pointer)
                            .to_owned();
                        FieldError {
                            pointer: format!("{at}{pointer}"),
                            ..f
                        }
                    } else {
                        f.under(&at)
                    };
                    if !errors.contains(&f) {
                        errors.push(f);
                    }
                }
            }
        }
    }
    if errors.is_empty() {
        Ok(cases)
    } else {
        Err(ValidationErrors { errors })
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
    let r = request::execute(&case.request, &mut observer)?;
    Ok(CaseResult {
        case_index: index,
        robot: case.robot.clone(),
        soil: case.soil.clone(),
        target_depth_m: case.target_depth_m,
        target_speed_kmh: case.request.scenario().cycle.speed_kmh,
        set_depth_m: r.calibration.set_depth_m,
        depth_calibration: r.calibration.depth,
        gain_search: r.calibration.gain,
        effort: r.calibration.effort,
        wall_time_s: started.elapsed().as_secs_f64(),
        outcome: Outcome {
            series: None,
            ..r.outcome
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
            .request
            .scenario()
            .cycle
            .speed_kmh
            .total_cmp(&cases[b].request.scenario().cycle.speed_kmh)
    });
    // Results and the first invalid case arrive from every thread in any order: mutexes, each
    // held only for one push.
    let invalid: Mutex<Option<ValidationErrors>> = Mutex::new(None);
    let finished: Mutex<Vec<CaseResult>> = Mutex::new(Vec::with_capacity(cases.len()));
    // A queue: each thread of the pool takes the next case in `order` as soon as it is free,
    // so the slowest cases go first and the last ones to finish are short (rayon's halving of
    // the list left one thread with a long tail). The counter is the queue's only state.
    let next = AtomicUsize::new(0);
    let worker = || {
        loop {
            let k = next.fetch_add(1, Ordering::Relaxed);
            if k >= order.len() || cancel.load(Ordering::Relaxed) {
                return;
            }
            let i = order[k];
            match run_case(i, &cases[i], cancel) {
                Ok(r) => {
                    on_result(i, &r);
                    finished.lock().expect("not poisoned").push(r);
                }
                Err(SimError::Cancelled) => {}
                Err(SimError::Invalid(e)) => {
                    invalid.lock().expect("not poisoned").get_or_insert(e);
                }
            }
        }
    };
    rayon::scope(|s| {
        for _ in 0..rayon::current_num_threads() {
            s.spawn(|_| worker());
        }
    });
    let finished = finished.into_inner().expect("not poisoned");
    if let Some(e) = invalid.into_inner().expect("not poisoned") {
        return Err(StudyError::Invalid(e));
    }
    let mut results = finished;
    results.sort_by_key(|r| r.case_index);
    let cancelled = results.len() < cases.len();
    Ok(StudyRun { results, cancelled })
}
