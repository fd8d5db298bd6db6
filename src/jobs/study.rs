//! The `study` process: a `StudySpec` — its variants are the process's inputs, exactly one of
//! `grid`, `cases` or `paper` — expanded by the library (`study::expand`) into one `simulate`
//! job per case (deduplicated like any other, so a resumed study creates only its missing
//! cases), combined into the library's `StudyReport`, every matrix cell linking to its job.

use serde_json::{Value, json};

use super::process::{
    JobContext, JobFailure, JobOutput, Prepared, Process, ProcessDescription, SubRequest,
    request_key,
};
use super::{API_ROOT, simulate};
use crate::sim::Outcome;
use crate::sim::request::{MODEL_VERSION, SimulationResult};
use crate::sim::schema;
use crate::sim::validate::FieldError;
use crate::study::report::{self, StudyReport};
use crate::study::{self, CaseResult, StudySpec};

pub const ID: &str = "study";

pub struct Study;

impl Process for Study {
    fn id(&self) -> &'static str {
        ID
    }

    fn description(&self) -> ProcessDescription {
        let input = |root: &str, title: &str, description: &str| json!({"title": title, "description": description, "schema": schema::json_schema(root), "minOccurs": 0, "maxOccurs": 1});
        ProcessDescription {
            title: "Study",
            description: "Many calibrated cases, each run as its own simulate job, combined into success matrices, energy statistics, trends and ranges. Give exactly one of the inputs grid, cases and paper (a StudySpec). Asynchronous only.",
            version: MODEL_VERSION.to_owned(),
            sync: false,
            inputs: json!({
                "grid": input("Grid", "Grid", "robots × soils × depths × speeds, with overrides for every case"),
                "cases": input("CaseList", "Cases", "an explicit list of simulation requests"),
                "paper": input("PaperStudy", "The paper's study", "the published study's 120 cases (overrides vary it), compared with the published figures"),
            }),
            outputs: json!({
                "report": {"title": "Study report", "schema": schema::json_schema("StudyReport")},
                "cases": {"title": "Case results", "description": "every case's result with the job that answers it (`job`)", "schema": {"type": "array", "items": schema::json_schema("CaseResult")}},
                "cell_jobs": {"title": "Jobs of the matrix cells", "description": "per matrix (robot, soil): jobs[row][column], the href of the job of each cell", "schema": {"type": "array"}}
            }),
        }
    }

    fn prepare(&self, inputs: &Value) -> Result<Prepared, Vec<FieldError>> {
        let spec = StudySpec::from_json(inputs).map_err(|e| e.under("/inputs").errors)?;
        let cases = study::expand(&spec).map_err(|e| e.under("/inputs").errors)?;
        let cases: Vec<Value> = cases
            .iter()
            .map(|c| {
                json!({
                    "robot": c.robot,
                    "soil": c.soil,
                    "target_depth_m": c.target_depth_m,
                    "request": c.request.normalized(),
                })
            })
            .collect();
        let normalized = json!({
            "with_paper": matches!(spec, StudySpec::Paper(_)),
            "cases": cases,
        });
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
        let cases = normalized["cases"].as_array().cloned().unwrap_or_default();
        Some(
            cases
                .into_iter()
                .map(|c| SubRequest {
                    process: simulate::ID,
                    inputs: c["request"].clone(),
                })
                .collect(),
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
        let results = cases
            .iter()
            .zip(parts)
            .enumerate()
            .map(|(i, (c, (_, doc)))| case_result(i, c, doc).map_err(bad))
            .collect::<Result<Vec<_>, _>>()?;
        let with_paper = normalized["with_paper"].as_bool().unwrap_or(false);
        let report = StudyReport::assemble(&results, with_paper);
        let href = |id: &str| format!("{API_ROOT}/jobs/{id}");
        // The job of every cell, in the matrices' shape.
        let cell_jobs: Vec<Value> = report
            .matrices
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
                                            && (c.target_speed_kmh - v).abs() < 1e-9
                                    })
                                    .map(|i| href(&parts[i].0))
                            })
                            .collect()
                    })
                    .collect();
                json!({"robot": m.robot, "soil": m.soil, "jobs": rows})
            })
            .collect();
        let cases: Vec<Value> = results
            .iter()
            .zip(parts)
            .map(|(c, (id, _))| {
                let mut v = json!(c);
                v["job"] = json!(href(id));
                v
            })
            .collect();
        Ok(json!({"report": report, "cases": cases, "cell_jobs": cell_jobs}))
    }
}

/// The result of case `i` of a study's normalized `cases`, from its `simulate` job's results
/// document (the series left out).
pub fn case_result(i: usize, case: &Value, doc: &Value) -> Result<CaseResult, String> {
    let r: SimulationResult =
        serde_json::from_value(doc["result"].clone()).map_err(|e| format!("case {i}: {e}"))?;
    Ok(CaseResult {
        case_index: i,
        robot: case["robot"].as_str().unwrap_or("custom").to_owned(),
        soil: case["soil"].as_str().unwrap_or("custom").to_owned(),
        target_depth_m: case["target_depth_m"].as_f64(),
        target_speed_kmh: case["request"]["scenario"]["cycle"]["speed_kmh"]
            .as_f64()
            .unwrap_or(f64::NAN),
        set_depth_m: r.calibration.set_depth_m,
        depth_calibration: r.calibration.depth,
        gain_search: r.calibration.gain,
        effort: r.calibration.effort,
        wall_time_s: doc["run"]["wall_time_s"].as_f64().unwrap_or(0.0),
        outcome: Outcome {
            series: None,
            ..r.outcome
        },
    })
}
