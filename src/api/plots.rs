//! Plots as SVG (`crate::plots` draws them): a job's plots, several jobs compared, and the
//! catalog of both. Thin: read the job's stored result (and series) back, hand it to the
//! library, shape the answer.

use axum::extract::{Path, RawQuery, State};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};

use super::AppState;
use super::error::{ApiError, Problem};
use super::handlers::{job_href, job_or_404, query, results_of};
use crate::jobs::has_series;
use crate::jobs::series::Columns;
use crate::jobs::status::Link;
use crate::jobs::{field_plan, simulate, study, wheel_curve};
use crate::plots::{self, PlotCatalog, PlotError, PlotName, PlotSource, Subject};
use crate::sim::request::SimulationResult;
use crate::sim::validate::{Bound, Code, FieldError};
use crate::store::{JobRow, Status};

/// The relation of a job to one of its plots.
pub const REL_PLOT: &str = "plot";

/// Most jobs one comparison overlays.
pub const MAX_COMPARE: usize = 12;

/// Every plot by name with the kind of job it is drawn from, and the channels a comparison
/// can overlay.
#[utoipa::path(get, path = "/api/v1/plots", tag = "tilth",
    responses((status = 200, description = "The plots and the series channels", body = PlotCatalog)))]
pub async fn catalog() -> axum::Json<PlotCatalog> {
    axum::Json(plots::catalog())
}

/// One plot of a job as SVG. A study's plots are drawn from its finished cases while it runs.
#[utoipa::path(get, path = "/api/v1/jobs/{id}/plots/{name}.svg", tag = "tilth",
    params(
        ("id" = String, Path, description = "job id"),
        ("name" = String, Path, description = "a plot name of `GET /api/v1/plots` for this kind of job (speed, slip, …, success_matrix, box_plot, wheel_curve, field_map, speed_tradeoff)")),
    responses(
        (status = 200, description = "The plot", content_type = "image/svg+xml", body = String),
        (status = 404, description = "No such job or plot, the job is not finished, or it recorded nothing this plot draws", body = Problem, content_type = "application/problem+json"),
        (status = 410, description = "The job was dismissed", body = Problem, content_type = "application/problem+json")))]
pub async fn job_plot(
    State(state): State<AppState>,
    Path((id, file)): Path<(String, String)>,
) -> Result<Response, ApiError> {
    let href = format!("{}/plots/{file}", job_href(&id));
    let name = file
        .strip_suffix(".svg")
        .ok_or_else(|| ApiError::not_found("plots are served as SVG: …/plots/{name}.svg").at(&href))
        .and_then(|n| PlotName::parse(n).map_err(|e| plot_error(e, &href)))?;
    let row = job_or_404(&state, &id).await?;
    let live = row.process_id == study::ID && !row.status.is_terminal();
    let subject = if live {
        Subject::Study(Box::new(study_so_far(&state, &row).await?))
    } else {
        subject(&state, &row).await?
    };
    let svg = tokio::task::spawn_blocking(move || plots::draw(name, &subject))
        .await
        .map_err(ApiError::internal)?
        .map_err(|e| plot_error(e, &href))?;
    Ok(svg_response(svg, live))
}

/// One channel of several simulate jobs on one plot (the study's Figs. 14, 17, 19), or the
/// curves of several wheel-curve jobs (Fig. 5).
#[utoipa::path(get, path = "/api/v1/plots/compare.svg", tag = "tilth",
    params(
        ("jobs" = String, Query, pattern = "^[^,]+(,[^,]+){0,11}$", description = "comma-separated ids of 1 to 12 finished jobs, all simulate or all wheel-curve"),
        ("channel" = Option<String>, Query, description = "for simulate jobs (required): a series channel of `GET /api/v1/plots`, e.g. speed_m_s")),
    responses(
        (status = 200, description = "The comparison", content_type = "image/svg+xml", body = String),
        (status = 400, description = "Invalid parameter (the pointer names it: /query/jobs/1, /query/channel)", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "A job named does not exist, is not finished or has nothing to draw (the pointer names it)", body = Problem, content_type = "application/problem+json"),
        (status = 410, description = "A job named was dismissed", body = Problem, content_type = "application/problem+json")))]
pub async fn compare(
    State(state): State<AppState>,
    RawQuery(raw): RawQuery,
) -> Result<Response, ApiError> {
    let q = query(&raw);
    let ids: Vec<String> = q
        .get("jobs")
        .map(|j| {
            j.split(',')
                .filter(|s| !s.is_empty())
                .map(str::to_owned)
                .collect()
        })
        .unwrap_or_default();
    if ids.is_empty() {
        return Err(ApiError::input(
            "/query/jobs",
            Code::Required,
            "name the jobs to compare: jobs=ID,ID,…",
        ));
    }
    if ids.len() > MAX_COMPARE {
        let mut e = FieldError::new(
            "/query/jobs",
            Code::TooLarge,
            format!(
                "at most {MAX_COMPARE} jobs in one comparison, got {}",
                ids.len()
            ),
        );
        e.limit = Some(Bound::closed(1.0, MAX_COMPARE as f64));
        return Err(ApiError::invalid(vec![e]));
    }
    let mut labelled: Vec<(String, Subject)> = Vec::with_capacity(ids.len());
    for (i, id) in ids.iter().enumerate() {
        let at = format!("/query/jobs/{i}");
        let row = state
            .service
            .store()
            .get(id)
            .await?
            .ok_or_else(|| naming(ApiError::no_such_job(id), &at))?;
        if row.process_id != simulate::ID && row.process_id != wheel_curve::ID {
            return Err(ApiError::input(
                &at,
                Code::UnknownValue,
                format!(
                    "job {id} is a {} job; only simulate and wheel-curve jobs can be compared",
                    row.process_id
                ),
            ));
        }
        let subject = subject(&state, &row).await.map_err(|e| naming(e, &at))?;
        labelled.push((label(&row), subject));
    }
    let kinds = labelled.iter().map(|(_, s)| s.source()).collect::<Vec<_>>();
    if let Some(i) = kinds.iter().position(|k| *k != kinds[0]) {
        return Err(ApiError::input(
            &format!("/query/jobs/{i}"),
            Code::UnknownValue,
            format!(
                "job {} is a {} job but job {} is a {} job: compare jobs of one kind",
                ids[i],
                kinds[i].word(),
                ids[0],
                kinds[0].word()
            ),
        ));
    }
    let channel = q.get("channel").cloned();
    let is_simulation = matches!(labelled[0].1, Subject::Simulation(_));
    let channel = match (is_simulation, channel) {
        (true, None) => {
            return Err(ApiError::input(
                "/query/channel",
                Code::Required,
                "name the series channel to overlay (GET /api/v1/plots lists them)",
            ));
        }
        (true, Some(c)) if crate::sim::outcome::channel_info(&c).is_none() => {
            return Err(ApiError::input(
                "/query/channel",
                Code::UnknownValue,
                format!(
                    "{}; GET /api/v1/plots lists the channels (speed_kmh, state_of_charge, …)",
                    PlotError::UnknownChannel(c)
                ),
            ));
        }
        (_, c) => c.unwrap_or_default(),
    };
    let href = format!("{}/plots/compare.svg", crate::jobs::API_ROOT);
    let svg = tokio::task::spawn_blocking(move || {
        let mut outcomes = Vec::new();
        let mut curves = Vec::new();
        for (label, s) in &labelled {
            match s {
                Subject::Simulation(o) => outcomes.push((label.as_str(), o.as_ref())),
                Subject::WheelCurve(_, c) => curves.push((label.as_str(), c.as_ref())),
                Subject::Study(_) | Subject::FieldPlan(..) => {}
            }
        }
        if curves.is_empty() {
            plots::compare(&outcomes, &channel)
        } else {
            plots::wheel_curves(&curves)
        }
    })
    .await
    .map_err(ApiError::internal)?
    .map_err(|e| plot_error(e, &href))?;
    Ok(svg_response(svg, false))
}

/// Links to a job's plots (`rel` `plot`): a finished job's, and a running study's (drawn from
/// its finished cases).
pub fn plot_links(row: &JobRow) -> Vec<Link> {
    let source = match row.process_id.as_str() {
        simulate::ID => PlotSource::Simulation,
        study::ID => PlotSource::Study,
        wheel_curve::ID => PlotSource::WheelCurve,
        field_plan::ID => PlotSource::FieldPlan,
        _ => return Vec::new(),
    };
    let drawable = match row.status {
        Status::Successful => true,
        Status::Accepted | Status::Running => source == PlotSource::Study,
        _ => false,
    };
    if !drawable {
        return Vec::new();
    }
    PlotName::of(source)
        .into_iter()
        .filter(|p| source != PlotSource::Simulation || has_series(row) || *p == PlotName::Losses)
        // A plan at one speed has no trade-off.
        .filter(|p| *p != PlotName::SpeedTradeoff || row.inputs["speed_kmh"] == "auto")
        .map(|p| {
            Link::new(
                format!("{}/plots/{}.svg", job_href(&row.id), p.name()),
                REL_PLOT,
                "image/svg+xml",
                p.title(),
            )
        })
        .collect()
}

/// A problem about a job a comparison names, with the parameter that named it (its status
/// kept: `404` for no such job or one not finished, `410` for a dismissed one).
fn naming(mut e: ApiError, pointer: &str) -> ApiError {
    if e.raw.is_none() && e.problem.errors.is_empty() {
        e.problem.errors = vec![FieldError::new(
            pointer,
            Code::UnknownValue,
            e.problem.detail.clone(),
        )];
        e.problem.detail = format!("{pointer}: {}", e.problem.detail);
    }
    e
}

/// What a finished job's plots are drawn from; a job that is not finished, failed or was
/// dismissed is answered as its results are.
async fn subject(state: &AppState, row: &JobRow) -> Result<Subject, ApiError> {
    let doc = results_of(state, row).await?;
    let corrupt = |e: String| ApiError::internal(format!("job {}: stored result: {e}", row.id));
    match row.process_id.as_str() {
        simulate::ID => {
            let mut result: SimulationResult = serde_json::from_value(doc["result"].clone())
                .map_err(|e| corrupt(e.to_string()))?;
            if let Some(blob) = state.service.store().series(&row.id).await? {
                let cols = tokio::task::spawn_blocking(move || Columns::decode(&blob))
                    .await
                    .map_err(ApiError::internal)?
                    .map_err(corrupt)?;
                result.outcome.series = Some(plots::series_from_columns(
                    cols.interval_s,
                    &cols.names,
                    &cols.data,
                ));
            }
            Ok(Subject::Simulation(Box::new(result.outcome)))
        }
        study::ID => Ok(Subject::Study(Box::new(
            serde_json::from_value(doc["report"].clone()).map_err(|e| corrupt(e.to_string()))?,
        ))),
        wheel_curve::ID => Ok(Subject::WheelCurve(
            label(row),
            Box::new(
                serde_json::from_value(doc["curve"].clone()).map_err(|e| corrupt(e.to_string()))?,
            ),
        )),
        field_plan::ID => {
            let plan: crate::field::FieldPlan =
                serde_json::from_value(doc).map_err(|e| corrupt(e.to_string()))?;
            // The stored request passes the gate again (the field in local metres).
            let inputs = row.inputs.clone();
            let (_, valid) = tokio::task::spawn_blocking(move || field_plan::validate(&inputs))
                .await
                .map_err(ApiError::internal)?
                .map_err(|e| corrupt(format!("{e:?}")))?;
            Ok(Subject::FieldPlan(Box::new(valid), Box::new(plan)))
        }
        other => Err(ApiError::not_found(format!(
            "{other} jobs have no plots (GET /api/v1/plots lists the plots of each kind of job)"
        ))
        .at(job_href(&row.id))),
    }
}

/// The report of a running study's finished cases (without the paper comparison, which needs
/// every case).
async fn study_so_far(
    state: &AppState,
    row: &JobRow,
) -> Result<crate::study::report::StudyReport, ApiError> {
    let cases = row.inputs["cases"].as_array().cloned().unwrap_or_default();
    let mut results = Vec::new();
    for (idx, child) in state.service.store().links(&row.id).await? {
        let Some(case) = cases.get(idx as usize) else {
            continue;
        };
        if child.status != Status::Successful {
            continue;
        }
        let Some(stored) = state.service.store().result(&child.id).await? else {
            continue;
        };
        let r = study::case_result(idx as usize, case, &stored.document)
            .map_err(|e| ApiError::internal(format!("job {}: {e}", child.id)))?;
        results.push(r);
    }
    results.sort_by_key(|r| r.case_index);
    Ok(tokio::task::spawn_blocking(move || {
        crate::study::report::StudyReport::assemble(&results, false)
    })
    .await
    .map_err(ApiError::internal)?)
}

/// A job's line label in a comparison: its id's first 8 characters and what it ran.
fn label(row: &JobRow) -> String {
    let short: String = row.id.chars().take(8).collect();
    let i = &row.inputs;
    if row.process_id == wheel_curve::ID {
        let soil = i["soil"]
            .as_str()
            .or(i["soil"]["preset"].as_str())
            .map_or("custom soil".to_owned(), |s| s.replace('_', " "));
        return match i["load_n"].as_f64() {
            Some(load) => format!("{short}: {soil}, {load} N"),
            None => format!("{short}: {soil}"),
        };
    }
    let s = &i["scenario"];
    match (
        s["robot"]["drive"].as_str(),
        s["cycle"]["speed_kmh"].as_f64(),
    ) {
        (Some(drive), Some(v)) => format!("{short}: {}, {v} km/h", drive.to_uppercase()),
        _ => short,
    }
}

/// A plot error as a problem: 404 (the plot does not exist for this job, or it has nothing to
/// draw) or 500 (drawing failed).
fn plot_error(e: PlotError, href: &str) -> ApiError {
    let err = match &e {
        PlotError::Draw(_) => return ApiError::internal(e),
        PlotError::UnknownChannel(_) => {
            return ApiError::input("/query/channel", Code::UnknownValue, e.to_string());
        }
        PlotError::UnknownPlot { .. } | PlotError::WrongSource { .. } => ApiError::new(
            StatusCode::NOT_FOUND,
            "https://tilth.dev/problems/no-such-plot",
            "No such plot",
            e.to_string(),
        ),
        _ => ApiError::new(
            StatusCode::NOT_FOUND,
            "https://tilth.dev/problems/nothing-to-plot",
            "Nothing to plot",
            e.to_string(),
        ),
    };
    err.at(href)
}

fn svg_response(svg: String, live: bool) -> Response {
    // A running study's plot changes as cases finish; a finished job's never does.
    let cache = if live {
        "no-store"
    } else {
        "private, max-age=3600"
    };
    (
        [
            (header::CONTENT_TYPE, "image/svg+xml"),
            (header::CACHE_CONTROL, cache),
        ],
        svg,
    )
        .into_response()
}
