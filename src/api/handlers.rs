//! The HTTP handlers: thin — parse, call the job service, shape the answer. The domain rules
//! (validation, deduplication, queueing) live in `crate::jobs`.

use std::collections::HashMap;

use axum::Json;
use axum::extract::{Path, RawQuery, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value, json};

use super::AppState;
use super::error::{ApiError, AppJson, Problem};
use crate::jobs::series::Columns;
use crate::jobs::status::{Link, StatusInfo, status_info};
use crate::jobs::{API_ROOT, SubmitError, Subscriber, WaitError};
use crate::sim::validate::{Bound, Code, FieldError};
use crate::store::{JobRow, ListFilter, Status};

const CONF: &str = "http://www.opengis.net/spec/ogcapi-processes-1/1.0/conf/";
/// The conformance classes implemented and tested (tests/service.rs, tests/owslib.rs).
pub const CONFORMANCE: [&str; 7] = [
    "core",
    "ogc-process-description",
    "json",
    "oas30",
    "job-list",
    "dismiss",
    "callback",
];
/// Largest page of `GET /jobs`.
pub const MAX_LIMIT: i64 = 1000;
const DEFAULT_LIMIT: i64 = 50;

/// The landing page.
#[derive(Serialize, utoipa::ToSchema)]
pub struct Landing {
    pub title: String,
    pub description: String,
    pub links: Vec<Link>,
}

#[derive(Serialize, utoipa::ToSchema)]
pub struct Conformance {
    #[serde(rename = "conformsTo")]
    pub conforms_to: Vec<String>,
}

/// A process in the list (OGC `processSummary`).
#[derive(Serialize, utoipa::ToSchema)]
pub struct ProcessSummary {
    pub id: String,
    pub title: String,
    pub description: String,
    pub version: String,
    #[serde(rename = "jobControlOptions")]
    pub job_control_options: Vec<String>,
    #[serde(rename = "outputTransmission")]
    pub output_transmission: Vec<String>,
    pub links: Vec<Link>,
}

#[derive(Serialize, utoipa::ToSchema)]
pub struct ProcessList {
    pub processes: Vec<ProcessSummary>,
    pub links: Vec<Link>,
}

/// A process with its inputs and outputs, each with a JSON Schema (OGC `process`).
#[derive(Serialize, utoipa::ToSchema)]
pub struct ProcessDoc {
    #[serde(flatten)]
    pub summary: ProcessSummary,
    #[schema(value_type = Object)]
    pub inputs: Value,
    #[schema(value_type = Object)]
    pub outputs: Value,
}

#[derive(Serialize, utoipa::ToSchema)]
pub struct JobList {
    pub jobs: Vec<StatusInfo>,
    pub links: Vec<Link>,
}

/// How the results are returned (`document` only; `raw` is accepted and answered as a document).
#[derive(Debug, Clone, Copy, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum ResponseMode {
    Document,
    Raw,
}

/// The body of an execute request.
#[derive(Debug, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Execute {
    /// Input id → value; see the process description.
    #[serde(default)]
    #[schema(value_type = Object)]
    pub inputs: Map<String, Value>,
    /// Output id → options; the synchronous answer holds only the outputs named here.
    #[serde(default)]
    #[schema(value_type = Option<Object>)]
    pub outputs: Option<Map<String, Value>>,
    #[serde(default)]
    pub response: Option<ResponseMode>,
    #[serde(default)]
    pub subscriber: Option<Subscriber>,
}

fn link(href: impl Into<String>, rel: &str, title: &str) -> Link {
    Link::new(href, rel, "application/json", title)
}

pub(super) fn job_href(id: &str) -> String {
    format!("{API_ROOT}/jobs/{id}")
}

/// Parses a query string; repeated keys keep the last value.
pub(super) fn query(raw: &Option<String>) -> HashMap<String, String> {
    raw.as_deref()
        .map(|q| form_urlencoded::parse(q.as_bytes()).into_owned().collect())
        .unwrap_or_default()
}

fn bool_param(q: &HashMap<String, String>, name: &str) -> Result<bool, ApiError> {
    match q.get(name).map(String::as_str) {
        None | Some("false") => Ok(false),
        Some("true") | Some("") => Ok(true),
        Some(v) => Err(ApiError::input(
            &format!("/query/{name}"),
            Code::UnknownValue,
            format!("must be true or false, got \"{v}\""),
        )),
    }
}

fn int_param(
    q: &HashMap<String, String>,
    name: &str,
    min: i64,
    max: i64,
) -> Result<Option<i64>, ApiError> {
    let Some(v) = q.get(name) else {
        return Ok(None);
    };
    match v.parse::<i64>() {
        Ok(n) if (min..=max).contains(&n) => Ok(Some(n)),
        _ => {
            let mut e = FieldError::new(
                format!("/query/{name}"),
                Code::OutOfRange,
                format!("must be an integer from {min} to {max}, got \"{v}\""),
            );
            e.limit = Some(Bound::closed(min as f64, max as f64));
            Err(ApiError::invalid(vec![e]))
        }
    }
}

pub(super) async fn job_or_404(state: &AppState, id: &str) -> Result<JobRow, ApiError> {
    state
        .service
        .store()
        .get(id)
        .await?
        .ok_or_else(|| ApiError::no_such_job(id).at(job_href(id)))
}

fn info(row: &JobRow) -> StatusInfo {
    let mut info = status_info(row, crate::jobs::has_series(row));
    info.links.extend(super::plots::plot_links(row));
    info
}

/// The landing page: what this API is and where its parts are.
#[utoipa::path(get, path = "/api/v1", tag = "OGC API – Processes",
    responses((status = 200, description = "Landing page", body = Landing)))]
pub async fn landing() -> Json<Landing> {
    Json(Landing {
        title: "tilth job service".into(),
        description: "Simulations of battery-electric agricultural robots pulling a tine harrow over deformable soil, as OGC API – Processes jobs.".into(),
        links: vec![
            link(API_ROOT, "self", "this document"),
            Link::new(format!("{API_ROOT}/openapi.json"), "service-desc", "application/vnd.oai.openapi+json;version=3.0", "the API definition"),
            Link::new("/docs/", "service-doc", "text/html", "the API documentation (Swagger UI)"),
            link(format!("{API_ROOT}/conformance"), "http://www.opengis.net/def/rel/ogc/1.0/conformance", "conformance classes"),
            link(format!("{API_ROOT}/processes"), "http://www.opengis.net/def/rel/ogc/1.0/processes", "processes"),
            link(format!("{API_ROOT}/jobs"), "http://www.opengis.net/def/rel/ogc/1.0/job-list", "jobs"),
            link(format!("{API_ROOT}/presets"), "presets", "every preset with its values"),
        ],
    })
}

/// The conformance classes this server implements.
#[utoipa::path(get, path = "/api/v1/conformance", tag = "OGC API – Processes",
    responses((status = 200, description = "Conformance classes", body = Conformance)))]
pub async fn conformance() -> Json<Conformance> {
    Json(Conformance {
        conforms_to: CONFORMANCE.iter().map(|c| format!("{CONF}{c}")).collect(),
    })
}

fn summary(id: &str, d: &crate::jobs::process::ProcessDescription) -> ProcessSummary {
    let mut control = vec!["async-execute".to_owned(), "dismiss".to_owned()];
    if d.sync {
        control.insert(0, "sync-execute".to_owned());
    }
    ProcessSummary {
        id: id.to_owned(),
        title: d.title.to_owned(),
        description: d.description.to_owned(),
        version: d.version.clone(),
        job_control_options: control,
        output_transmission: vec!["value".into()],
        links: vec![
            link(
                format!("{API_ROOT}/processes/{id}"),
                "self",
                "process description",
            ),
            link(
                format!("{API_ROOT}/processes/{id}/execution"),
                "http://www.opengis.net/def/rel/ogc/1.0/execute",
                "execute",
            ),
        ],
    }
}

/// The processes.
#[utoipa::path(get, path = "/api/v1/processes", tag = "OGC API – Processes",
    responses((status = 200, description = "Process list", body = ProcessList)))]
pub async fn processes(State(state): State<AppState>) -> Json<ProcessList> {
    Json(ProcessList {
        processes: state
            .service
            .processes()
            .iter()
            .filter_map(|p| {
                let d = state.service.description(p.id())?;
                Some(summary(p.id(), d))
            })
            .collect(),
        links: vec![link(
            format!("{API_ROOT}/processes"),
            "self",
            "this document",
        )],
    })
}

/// One process with the JSON Schema of every input and output.
#[utoipa::path(get, path = "/api/v1/processes/{id}", tag = "OGC API – Processes",
    params(("id" = String, Path, description = "simulate, study, wheel-curve or field-plan")),
    responses(
        (status = 200, description = "Process description", body = ProcessDoc),
        (status = 404, description = "No such process", body = Problem, content_type = "application/problem+json")))]
pub async fn process(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<ProcessDoc>, ApiError> {
    let d = state
        .service
        .description(&id)
        .ok_or_else(|| ApiError::no_such_process(&id))?;
    Ok(Json(ProcessDoc {
        summary: summary(&id, d),
        inputs: d.inputs.clone(),
        outputs: d.outputs.clone(),
    }))
}

/// What the client prefers (RFC 7240).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Prefer {
    Async,
    Sync,
    None,
}

fn prefer(headers: &HeaderMap) -> Prefer {
    let mut p = Prefer::None;
    for v in headers.get_all("prefer") {
        for token in v.to_str().unwrap_or("").split(',') {
            match token.split(';').next().unwrap_or("").trim() {
                "respond-async" => p = Prefer::Async,
                "respond-sync" if p == Prefer::None => p = Prefer::Sync,
                _ => {}
            }
        }
    }
    p
}

fn with_headers(mut r: Response, location: &str, applied: Option<&'static str>) -> Response {
    if let Ok(v) = HeaderValue::from_str(location) {
        r.headers_mut().insert(header::LOCATION, v);
    }
    if let Some(a) = applied {
        r.headers_mut()
            .insert("preference-applied", HeaderValue::from_static(a));
    }
    r
}

/// Executes a process: asynchronously (`Prefer: respond-async`: 201 and the job's status) or
/// synchronously (200 and the results, still recorded as a job). A request equal to an
/// earlier one under the same model version answers with that job (200) unless `force=true`.
#[utoipa::path(post, path = "/api/v1/processes/{id}/execution", tag = "OGC API – Processes",
    params(
        ("id" = String, Path, description = "simulate, study, wheel-curve or field-plan"),
        ("force" = Option<bool>, Query, description = "run again even if an equal request has a job"),
        ("Prefer" = Option<String>, Header, description = "respond-async or respond-sync")),
    request_body = Execute,
    responses(
        (status = 200, description = "Synchronous results, or the existing job of an equal request", body = Object),
        (status = 201, description = "Job created (asynchronous)", body = StatusInfo,
            headers(("Location" = String, description = "the job"), ("Preference-Applied" = String))),
        (status = 400, description = "Invalid request", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "No API key, or a wrong one (when keys are configured)", body = Problem, content_type = "application/problem+json",
            headers(("WWW-Authenticate" = String))),
        (status = 404, description = "No such process", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "The body exceeds body_limit_bytes", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "The body is not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "The request exceeds a cap (GET /api/v1/limits)", body = Problem, content_type = "application/problem+json"),
        (status = 429, description = "This client has too many queued jobs, or too many requests", body = Problem, content_type = "application/problem+json",
            headers(("Retry-After" = u64))),
        (status = 503, description = "Queue full or shutting down", body = Problem, content_type = "application/problem+json",
            headers(("Retry-After" = u64)))))]
pub async fn execute(
    State(state): State<AppState>,
    Path(id): Path<String>,
    RawQuery(raw): RawQuery,
    headers: HeaderMap,
    client: Option<axum::Extension<super::security::Client>>,
    AppJson(body): AppJson<Execute>,
) -> Result<Response, ApiError> {
    let q = query(&raw);
    let force = bool_param(&q, "force")?;
    let p = state
        .service
        .process(&id)
        .ok_or_else(|| ApiError::no_such_process(&id))?;
    let sync_allowed = state.service.description(p.id()).is_some_and(|d| d.sync);
    let preference = prefer(&headers);
    // An async-only process answers every request asynchronously (a preference is no mandate).
    let run_async = preference == Prefer::Async || !sync_allowed;
    let inputs = Value::Object(body.inputs);
    let submission = state
        .service
        .submit_as(
            client.as_ref().map(|c| c.0.0.as_str()),
            &id,
            &inputs,
            body.subscriber,
            force,
        )
        .await
        .map_err(|e| match e {
            SubmitError::NoSuchProcess(p) => ApiError::no_such_process(&p),
            SubmitError::ClientQueueFull {
                limit,
                retry_after_s,
            } => ApiError::client_queue_full(limit, retry_after_s),
            SubmitError::Invalid(errors) => ApiError::invalid(errors),
            SubmitError::QueueFull { retry_after_s } => {
                ApiError::unavailable("the job queue is full; retry later", retry_after_s)
            }
            SubmitError::ShuttingDown => ApiError::unavailable("the server is shutting down", 5),
            SubmitError::Store(e) => ApiError::from(e),
        })?;
    let location = job_href(&submission.job.id);
    if run_async {
        let status = if submission.created {
            StatusCode::CREATED
        } else {
            StatusCode::OK
        };
        let body = info(&submission.job);
        let applied = (preference == Prefer::Async).then_some("respond-async");
        return Ok(with_headers(
            (status, Json(body)).into_response(),
            &location,
            applied,
        ));
    }
    let row = state
        .service
        .wait(&submission.job.id)
        .await
        .map_err(|e| match e {
            WaitError::ShuttingDown => ApiError::unavailable(
                "the server is shutting down; the job stays queued, poll its Location",
                5,
            )
            .at(location.clone()),
            WaitError::Gone => ApiError::no_such_job(&submission.job.id),
            WaitError::Store(e) => ApiError::from(e),
        })?;
    let applied = (preference == Prefer::Sync).then_some("respond-sync");
    // A failed job answers with its failure; the job's Location comes along either way.
    let mut document = match results_of(&state, &row).await {
        Ok(d) => d,
        Err(e) => return Ok(with_headers(e.into_response(), &location, applied)),
    };
    if let (Some(wanted), Value::Object(doc)) = (&body.outputs, &mut document)
        && !wanted.is_empty()
    {
        doc.retain(|k, _| wanted.contains_key(k));
    }
    Ok(with_headers(
        (StatusCode::OK, Json(document)).into_response(),
        &location,
        applied,
    ))
}

/// The results document of a finished job, or the problem its results answer with.
pub(super) async fn results_of(state: &AppState, row: &JobRow) -> Result<Value, ApiError> {
    match row.status {
        Status::Accepted | Status::Running => {
            Err(ApiError::not_ready(&row.id, row.status.as_str()).at(job_href(&row.id)))
        }
        Status::Dismissed => Err(ApiError::new(
            StatusCode::GONE,
            "https://tilth.dev/problems/dismissed",
            "The job was dismissed",
            format!("job {} was dismissed and its results deleted", row.id),
        )
        .at(job_href(&row.id))),
        Status::Failed | Status::Successful => {
            let stored = state
                .service
                .store()
                .result(&row.id)
                .await?
                .ok_or_else(|| {
                    ApiError::internal(format!("job {} has no stored result", row.id))
                })?;
            if stored.failed {
                Err(ApiError::stored(stored.document))
            } else {
                Ok(stored.document)
            }
        }
    }
}

/// The jobs, newest first.
#[utoipa::path(get, path = "/api/v1/jobs", tag = "OGC API – Processes",
    params(
        ("process" = Option<String>, Query, description = "only jobs of this process"),
        ("status" = Option<String>, Query, pattern = r"^(,*(accepted|running|successful|failed|dismissed)(,+(accepted|running|successful|failed|dismissed))*)?,*$", description = "only jobs in these states (comma-separated)"),
        ("limit" = Option<i64>, Query, minimum = 1, maximum = 1000, description = "page size, 1–1000 (default 50)"),
        ("before" = Option<i64>, Query, minimum = 0, description = "cursor: the `next` link carries it")),
    responses(
        (status = 200, description = "Job list", body = JobList),
        (status = 400, description = "Invalid parameter", body = Problem, content_type = "application/problem+json")))]
pub async fn jobs(
    State(state): State<AppState>,
    RawQuery(raw): RawQuery,
) -> Result<Json<JobList>, ApiError> {
    let q = query(&raw);
    let limit = int_param(&q, "limit", 1, MAX_LIMIT)?.unwrap_or(DEFAULT_LIMIT);
    let before = int_param(&q, "before", 0, i64::MAX)?;
    let mut statuses = Vec::new();
    if let Some(s) = q.get("status") {
        for part in s.split(',').filter(|p| !p.is_empty()) {
            statuses.push(Status::parse(part).ok_or_else(|| {
                ApiError::input(
                    "/query/status",
                    Code::UnknownValue,
                    format!(
                        "unknown status \"{part}\"; known: accepted, running, successful, failed, dismissed"
                    ),
                )
            })?);
        }
    }
    let process = q.get("process").cloned();
    let filter = ListFilter {
        process_id: process.clone(),
        statuses,
        // One more than asked tells whether there is a next page.
        limit: limit + 1,
        before_seq: before,
    };
    let mut rows = state.service.store().list(&filter).await?;
    let more = rows.len() as i64 > limit;
    rows.truncate(limit as usize);
    let mut jobs = Vec::with_capacity(rows.len());
    for r in &rows {
        jobs.push(info(r));
    }
    let mut params: Vec<(String, String)> = Vec::new();
    if let Some(p) = &process {
        params.push(("process".into(), p.clone()));
    }
    if let Some(s) = q.get("status") {
        params.push(("status".into(), s.clone()));
    }
    params.push(("limit".into(), limit.to_string()));
    let href = |extra: Option<(String, String)>| {
        let mut s = form_urlencoded::Serializer::new(String::new());
        for (k, v) in params.iter().chain(extra.iter()) {
            s.append_pair(k, v);
        }
        format!("{API_ROOT}/jobs?{}", s.finish())
    };
    let mut links = vec![link(
        href(before.map(|b| ("before".into(), b.to_string()))),
        "self",
        "this page",
    )];
    if more && let Some(last) = rows.last() {
        links.push(link(
            href(Some(("before".into(), last.seq.to_string()))),
            "next",
            "the next page",
        ));
    }
    Ok(Json(JobList { jobs, links }))
}

/// A job's status.
#[utoipa::path(get, path = "/api/v1/jobs/{id}", tag = "OGC API – Processes",
    params(("id" = String, Path, description = "job id")),
    responses(
        (status = 200, description = "Job status", body = StatusInfo),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json")))]
pub async fn job(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<StatusInfo>, ApiError> {
    let row = job_or_404(&state, &id).await?;
    Ok(Json(info(&row)))
}

/// A job's results: 404 `result-not-ready` until it is done; a failed job answers its failure.
#[utoipa::path(get, path = "/api/v1/jobs/{id}/results", tag = "OGC API – Processes",
    params(("id" = String, Path, description = "job id")),
    responses(
        (status = 200, description = "Results document: output id → value", body = Object),
        (status = 404, description = "No such job, or not ready", body = Problem, content_type = "application/problem+json"),
        (status = 410, description = "Dismissed", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "The job failed", body = Problem, content_type = "application/problem+json")))]
pub async fn results(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<Value>, ApiError> {
    let row = job_or_404(&state, &id).await?;
    Ok(Json(results_of(&state, &row).await?))
}

/// Dismisses a job: a running one stops, a finished one's results and series are deleted.
#[utoipa::path(delete, path = "/api/v1/jobs/{id}", tag = "OGC API – Processes",
    params(("id" = String, Path, description = "job id")),
    responses(
        (status = 200, description = "The job, dismissed", body = StatusInfo),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json")))]
pub async fn dismiss(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<StatusInfo>, ApiError> {
    let row = state
        .service
        .dismiss(&id)
        .await?
        .ok_or_else(|| ApiError::no_such_job(&id).at(job_href(&id)))?;
    Ok(Json(status_info(&row, false)))
}

/// A simulate job's time series: columnar JSON, or CSV with a header row naming units.
#[utoipa::path(get, path = "/api/v1/jobs/{id}/series", tag = "tilth",
    params(
        ("id" = String, Path, description = "job id"),
        ("channels" = Option<String>, Query, description = "comma-separated column names (default: all stored); time_s always comes"),
        ("every" = Option<i64>, Query, minimum = 1, maximum = 1000000, description = "every N-th sample (default 1)"),
        ("format" = Option<String>, Query, pattern = "^(json|csv)$", description = "json (default) or csv")),
    responses(
        (status = 200, description = "The series", content((Object = "application/json"), (String = "text/csv"))),
        (status = 400, description = "Invalid parameter", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such job, not ready, or no series", body = Problem, content_type = "application/problem+json")))]
pub async fn series(
    State(state): State<AppState>,
    Path(id): Path<String>,
    RawQuery(raw): RawQuery,
) -> Result<Response, ApiError> {
    let q = query(&raw);
    let every = int_param(&q, "every", 1, 1_000_000)?.unwrap_or(1) as usize;
    let csv = match q.get("format").map(String::as_str) {
        None | Some("json") => false,
        Some("csv") => true,
        Some(f) => {
            return Err(ApiError::input(
                "/query/format",
                Code::UnknownValue,
                format!("must be json or csv, got \"{f}\""),
            ));
        }
    };
    let channels: Option<Vec<String>> = q.get("channels").map(|c| {
        c.split(',')
            .filter(|s| !s.is_empty())
            .map(str::to_owned)
            .collect()
    });
    let row = job_or_404(&state, &id).await?;
    if row.status != Status::Successful {
        results_of(&state, &row).await?;
    }
    let blob = state.service.store().series(&id).await?.ok_or_else(|| {
        ApiError::not_found(format!("job {id} recorded no time series")).at(job_href(&id))
    })?;
    // Decoding and rendering a few hundred kilobytes: off the async threads.
    let rendered = tokio::task::spawn_blocking(move || -> Result<(bool, String), String> {
        let cols = Columns::decode(&blob)?.select(channels.as_deref(), every)?;
        Ok(if csv {
            (true, cols.to_csv())
        } else {
            (false, cols.to_json().to_string())
        })
    })
    .await
    .map_err(ApiError::internal)?;
    match rendered {
        Ok((true, text)) => Ok((
            [(
                header::CONTENT_TYPE,
                "text/csv; charset=utf-8; header=present",
            )],
            text,
        )
            .into_response()),
        Ok((false, text)) => {
            Ok(([(header::CONTENT_TYPE, "application/json")], text).into_response())
        }
        Err(e) if e.starts_with("unknown channel") => {
            Err(ApiError::input("/query/channels", Code::UnknownValue, e))
        }
        Err(e) => Err(ApiError::internal(e)),
    }
}

/// Every preset with its full values (what `tilth presets --json` prints).
#[utoipa::path(get, path = "/api/v1/presets", tag = "tilth",
    responses((status = 200, description = "Robots, soils, implements, cycles, limits, scenarios, defaults", body = crate::sim::presets::Catalog)))]
pub async fn presets() -> Json<crate::sim::presets::Catalog> {
    Json(crate::sim::presets::catalog())
}

/// Liveness: the process answers.
#[utoipa::path(get, path = "/healthz", tag = "operations",
    responses((status = 200, description = "Alive", body = Object)))]
pub async fn healthz() -> Json<Value> {
    Json(json!({"status": "ok"}))
}

/// Readiness: the store answers and the server is not shutting down.
#[utoipa::path(get, path = "/readyz", tag = "operations",
    responses(
        (status = 200, description = "Ready", body = Object),
        (status = 503, description = "Not ready", body = Problem, content_type = "application/problem+json")))]
pub async fn readyz(State(state): State<AppState>) -> Result<Json<Value>, ApiError> {
    let depth = state
        .service
        .store()
        .queue_depth()
        .await
        .map_err(|e| ApiError::unavailable(format!("the store does not answer: {e}"), 5))?;
    Ok(Json(json!({"status": "ready", "queue_depth": depth})))
}

/// Prometheus metrics: jobs by status, queue depth, job wall time, simulated seconds per
/// second, cache hits.
#[utoipa::path(get, path = "/metrics", tag = "operations",
    responses((status = 200, description = "Prometheus text format", body = String, content_type = "text/plain")))]
pub async fn metrics(State(state): State<AppState>) -> Result<Response, ApiError> {
    let store = state.service.store();
    let counts = store.counts().await?;
    let depth = store.queue_depth().await?;
    let text = state
        .service
        .metrics
        .render(&counts, depth, state.service.running_count());
    Ok((
        [(
            header::CONTENT_TYPE,
            "text/plain; version=0.0.4; charset=utf-8",
        )],
        text,
    )
        .into_response())
}

/// The results dashboard (`static/`, built into the binary).
#[utoipa::path(get, path = "/", tag = "tilth",
    responses((status = 200, description = "The dashboard's page", content_type = "text/html", body = String)))]
pub async fn dashboard() -> Response {
    dashboard_response("/").unwrap_or_else(|e| e.into_response())
}

/// The dashboard's other files (`/app.js`, `/style.css`, …).
pub async fn dashboard_file(Path(file): Path<String>) -> Response {
    dashboard_response(&file).unwrap_or_else(|e| e.into_response())
}

fn dashboard_response(path: &str) -> Result<Response, ApiError> {
    let (content_type, body) = crate::dashboard::file(path).ok_or_else(|| {
        ApiError::not_found(format!(
            "there is nothing at /{}; the dashboard is at / and the API at {API_ROOT}",
            path.trim_start_matches('/')
        ))
    })?;
    Ok((
        [
            (header::CONTENT_TYPE, content_type),
            (
                header::CONTENT_SECURITY_POLICY,
                crate::dashboard::CONTENT_SECURITY_POLICY,
            ),
            // The files change with the binary: revalidate on every load.
            (header::CACHE_CONTROL, "no-cache"),
        ],
        body,
    )
        .into_response())
}

/// Unknown paths.
pub async fn fallback(uri: axum::http::Uri) -> ApiError {
    ApiError::not_found(format!(
        "there is nothing at {}; see {API_ROOT}",
        uri.path()
    ))
}

/// A known path with the wrong method.
pub async fn method_not_allowed(method: axum::http::Method, uri: axum::http::Uri) -> ApiError {
    ApiError::new(
        StatusCode::METHOD_NOT_ALLOWED,
        "https://tilth.dev/problems/method-not-allowed",
        "Method not allowed",
        format!("{method} is not allowed on {}", uri.path()),
    )
}
