//! The HTTP face of the job service (`tilth serve`): OGC API – Processes – Part 1 under
//! `/api/v1`, tilth's additions (series, presets), operations endpoints (`/healthz`,
//! `/readyz`, `/metrics`) and the OpenAPI document with an offline Swagger UI at `/docs`.

pub mod error;
pub mod handlers;
pub mod plots;
pub mod security;

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use axum::Router;
use axum::response::IntoResponse;
use axum::routing::get;
use tokio::net::TcpListener;
use tokio::sync::oneshot;
use utoipa::OpenApi;
use utoipa_swagger_ui::SwaggerUi;

use crate::jobs::{self, Service};
use crate::store::sqlite::SqliteStore;

/// Largest request body accepted (a scenario with measured maps fits many times); a larger
/// one is answered `413` naming this limit (`GET /api/v1/limits` lists it).
pub const BODY_LIMIT: usize = 8 << 20;

#[derive(Clone)]
pub struct AppState {
    pub service: Arc<Service>,
    pub security: Arc<security::SecurityConfig>,
}

#[derive(OpenApi)]
#[openapi(
    info(
        title = "tilth job service",
        description = "Simulations of battery-electric agricultural robots pulling a tine harrow over deformable soil, as OGC API – Processes – Part 1 jobs. Every error is application/problem+json with the offending fields in `errors`.",
        license(name = "MIT")
    ),
    paths(
        handlers::landing,
        handlers::conformance,
        handlers::processes,
        handlers::process,
        handlers::execute,
        handlers::jobs,
        handlers::job,
        handlers::results,
        handlers::dismiss,
        handlers::series,
        handlers::presets,
        plots::catalog,
        plots::job_plot,
        plots::compare,
        handlers::dashboard,
        security::limits_handler,
        handlers::healthz,
        handlers::readyz,
        handlers::metrics,
    ),
    components(schemas(
        crate::sim::request::SimulateRequest,
        crate::sim::request::SimulationResult,
        crate::sim::rig::WheelCurveRequest,
        crate::sim::rig::WheelCurve,
        crate::study::StudySpec,
        crate::study::CaseResult,
        crate::study::report::StudyReport,
        crate::sim::validate::ValidationErrors,
        security::Limits,
        crate::plots::PlotCatalog,
    )),
    tags(
        (name = "OGC API – Processes", description = "OGC API – Processes – Part 1: Core"),
        (name = "tilth", description = "tilth's additions"),
        (name = "operations", description = "health and metrics")
    )
)]
pub struct ApiDoc;

/// The OpenAPI document as committed in `openapi/openapi.json`.
pub fn openapi_json() -> String {
    let doc = serde_json::to_value(ApiDoc::openapi()).expect("the OpenAPI document serializes");
    serde_json::to_string_pretty(&openapi_30(doc)).expect("JSON serializes") + "\n"
}

/// utoipa writes OpenAPI 3.1; OGC's `oas30` class (and older clients) want 3.0. The document
/// uses little of 3.1: nullable types (`type: [T, "null"]`, or `oneOf` with a null member) and the
/// license `identifier`. This rewrites those as 3.0 has them.
fn openapi_30(mut doc: serde_json::Value) -> serde_json::Value {
    use serde_json::Value;
    fn walk(v: &mut Value) {
        match v {
            Value::Object(m) => {
                if let Some(Value::Array(types)) = m.get("type").cloned() {
                    let rest: Vec<Value> = types.into_iter().filter(|t| t != "null").collect();
                    if rest.len() == 1 {
                        m.insert("type".into(), rest[0].clone());
                        m.insert("nullable".into(), Value::Bool(true));
                    }
                }
                for key in ["oneOf", "anyOf"] {
                    if let Some(Value::Array(members)) = m.get(key).cloned() {
                        let is_null =
                            |x: &Value| x.get("type").and_then(Value::as_str) == Some("null");
                        if members.iter().any(is_null) {
                            let rest: Vec<Value> =
                                members.into_iter().filter(|x| !is_null(x)).collect();
                            m.remove(key);
                            if rest.len() == 1 {
                                m.insert("allOf".into(), Value::Array(rest));
                            } else {
                                m.insert(key.into(), Value::Array(rest));
                            }
                            m.insert("nullable".into(), Value::Bool(true));
                        }
                    }
                }
                m.values_mut().for_each(walk);
            }
            Value::Array(a) => a.iter_mut().for_each(walk),
            _ => {}
        }
    }
    walk(&mut doc);
    doc["openapi"] = "3.0.3".into();
    if let Some(l) = doc
        .pointer_mut("/info/license")
        .and_then(Value::as_object_mut)
    {
        l.remove("identifier");
    }
    doc
}

/// The application: routes, their error fallbacks and the documentation, with the default
/// [`security::SecurityConfig`] but unguarded (see [`security::protect`]).
pub fn router(service: Arc<Service>) -> Router {
    router_with(service, Arc::new(security::SecurityConfig::default()))
}

/// [`router`] with the security configuration that `GET /limits` reports.
pub fn router_with(service: Arc<Service>, security: Arc<security::SecurityConfig>) -> Router {
    let state = AppState { service, security };
    let doc: serde_json::Value =
        serde_json::from_str(&openapi_json()).expect("the OpenAPI document is JSON");
    let api = Router::new()
        .route("/", get(handlers::landing))
        .route("/conformance", get(handlers::conformance))
        .route("/processes", get(handlers::processes))
        .route("/processes/{id}", get(handlers::process))
        .route(
            "/processes/{id}/execution",
            axum::routing::post(handlers::execute),
        )
        .route("/jobs", get(handlers::jobs))
        .route("/jobs/{id}", get(handlers::job).delete(handlers::dismiss))
        .route("/jobs/{id}/results", get(handlers::results))
        .route("/jobs/{id}/series", get(handlers::series))
        .route("/jobs/{id}/plots/{file}", get(plots::job_plot))
        .route("/plots", get(plots::catalog))
        .route("/plots/compare.svg", get(plots::compare))
        .route("/presets", get(handlers::presets))
        .route("/limits", get(security::limits_handler))
        .route(
            "/openapi.json",
            get(move || {
                let doc = doc.clone();
                async move { axum::Json(doc) }
            }),
        );
    Router::new()
        .nest(jobs::API_ROOT, api)
        .route(&format!("{}/", jobs::API_ROOT), get(handlers::landing))
        .route("/", get(handlers::dashboard))
        .route("/{file}", get(handlers::dashboard_file))
        .route("/healthz", get(handlers::healthz))
        .route("/readyz", get(handlers::readyz))
        .route("/metrics", get(handlers::metrics))
        // The UI reads the same document from /api/v1/openapi.json.
        .merge(
            SwaggerUi::new("/docs").config(utoipa_swagger_ui::Config::from(format!(
                "{}/openapi.json",
                jobs::API_ROOT
            ))),
        )
        .fallback(handlers::fallback)
        .method_not_allowed_fallback(handlers::method_not_allowed)
        .layer(axum::extract::DefaultBodyLimit::max(BODY_LIMIT))
        .layer(axum::middleware::from_fn(problem_instance))
        .with_state(state)
}

/// Gives every problem document without an `instance` the request's path: the extractors and
/// fallbacks that reject a request do not know it.
async fn problem_instance(
    req: axum::extract::Request,
    next: axum::middleware::Next,
) -> axum::response::Response {
    let path = req.uri().path().to_owned();
    let res = next.run(req).await;
    let is_problem = res
        .headers()
        .get(axum::http::header::CONTENT_TYPE)
        .is_some_and(|v| v.as_bytes().starts_with(b"application/problem+json"));
    if !is_problem {
        return res;
    }
    let (mut parts, body) = res.into_parts();
    let Ok(bytes) = axum::body::to_bytes(body, BODY_LIMIT).await else {
        return axum::http::StatusCode::INTERNAL_SERVER_ERROR.into_response();
    };
    let mut doc: serde_json::Value = serde_json::from_slice(&bytes).unwrap_or_default();
    if let Some(m) = doc.as_object_mut()
        && !m.contains_key("instance")
    {
        m.insert("instance".into(), path.into());
    }
    let body = doc.to_string();
    parts.headers.remove(axum::http::header::CONTENT_LENGTH);
    axum::response::Response::from_parts(parts, axum::body::Body::from(body))
}

/// How `tilth serve` runs.
#[derive(Debug, Clone)]
pub struct ServeOptions {
    pub addr: String,
    pub db: PathBuf,
    pub jobs: jobs::Config,
    pub security: security::SecurityConfig,
}

/// A running server.
pub struct Server {
    pub addr: SocketAddr,
    pub service: Arc<Service>,
    stop: Option<oneshot::Sender<()>>,
    task: tokio::task::JoinHandle<std::io::Result<()>>,
}

impl Server {
    /// Opens the store, starts the job service and listens.
    pub async fn start(opts: ServeOptions) -> Result<Server, String> {
        let store = SqliteStore::open(&opts.db)
            .await
            .map_err(|e| format!("{}: {e}", opts.db.display()))?;
        let service = Service::start(Arc::new(store), opts.jobs.clone())
            .await
            .map_err(|e| e.to_string())?;
        let listener = TcpListener::bind(&opts.addr)
            .await
            .map_err(|e| format!("{}: {e}", opts.addr))?;
        let addr = listener.local_addr().map_err(|e| e.to_string())?;
        let (stop, stopped) = oneshot::channel::<()>();
        let guard = Arc::new(security::Guard::new(opts.security.clone()));
        let app = security::protect(
            router_with(service.clone(), Arc::new(opts.security.clone())),
            guard,
        )?;
        // The client's address identifies it to the rate limit and the per-client queue when
        // no API key does.
        let app = app.into_make_service_with_connect_info::<SocketAddr>();
        let task = tokio::spawn(async move {
            axum::serve(listener, app)
                .with_graceful_shutdown(async move {
                    let _ = stopped.await;
                })
                .await
        });
        Ok(Server {
            addr,
            service,
            stop: Some(stop),
            task,
        })
    }

    /// Stops accepting, hands running jobs back to the queue and lets in-flight requests
    /// finish: within `budget` in all.
    pub async fn stop(mut self, budget: Duration) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        let jobs_budget = budget.mul_f64(0.7);
        self.service.shutdown(jobs_budget).await;
        if tokio::time::timeout(budget - jobs_budget, &mut self.task)
            .await
            .is_err()
        {
            tracing::warn!("stop: requests still in flight; leaving them");
            self.task.abort();
        }
    }
}

/// Resolves on SIGTERM or SIGINT.
pub async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => {}
        _ = term => {}
    }
}

/// `tilth serve`: runs until SIGTERM/SIGINT, then exits within 5 s.
pub fn serve(opts: ServeOptions) -> Result<(), String> {
    let _ = tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_target(false)
        .try_init();
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|e| e.to_string())?;
    runtime.block_on(async move {
        let server = Server::start(opts).await?;
        tracing::info!(
            "tilth serve: http://{}/api/v1 (docs at /docs), {} workers",
            server.addr,
            server.service.config().workers
        );
        shutdown_signal().await;
        tracing::info!("stopping: handing running jobs back to the queue");
        server.stop(Duration::from_millis(4500)).await;
        Ok::<(), String>(())
    })?;
    // Simulation threads still finishing a step must not hold the exit.
    runtime.shutdown_timeout(Duration::from_millis(200));
    Ok(())
}
