//! What protects the service from its clients: API keys, a token-bucket rate limit per client,
//! request timeouts, CORS, security headers, and the `GET /api/v1/limits` document that lists
//! every limit a client can run into.
//!
//! The layers, outermost first: security headers → CORS → timeout → guard (keys, then the rate
//! limit) → the routes. So every answer carries the headers, a browser sees the CORS headers on
//! a 401 or a 429 too, and a timed-out request is a problem document like any other error.

use std::collections::HashMap;
use std::net::SocketAddr;
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use axum::Json;
use axum::extract::{ConnectInfo, Request, State};
use axum::http::{HeaderName, HeaderValue, Method, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use axum::{Router, middleware};
use serde::Serialize;
use sha2::{Digest, Sha256};
use subtle::ConstantTimeEq;

use super::AppState;
use super::error::ApiError;

const TILTH: &str = "https://tilth.dev/problems/";

/// The Content-Security-Policy of every answer (the dashboard's included): scripts and styles
/// from this origin only, never inline.
pub const CSP: &str = "default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' data:; object-src 'none'; frame-ancestors 'none'";

/// How `tilth serve` guards itself. `Debug` never shows the keys.
#[derive(Clone)]
pub struct SecurityConfig {
    /// API keys; empty: no keys, every request is anonymous and identified by its IP address.
    pub api_keys: Vec<String>,
    /// With keys: reads (GET, HEAD) need a key too.
    pub auth_reads: bool,
    /// Requests per second one client may make on average; 0 switches the limit off.
    pub rate_per_s: f64,
    /// Requests one client may make at once after a quiet spell (the bucket's size).
    pub rate_burst: u32,
    /// Longest a request may take; then it is answered `503`.
    pub request_timeout: Duration,
    /// Origins a browser may call the API from (exact `scheme://host[:port]`); empty: none.
    pub cors_origins: Vec<String>,
}

impl Default for SecurityConfig {
    fn default() -> Self {
        SecurityConfig {
            api_keys: Vec::new(),
            auth_reads: false,
            rate_per_s: 100.0,
            rate_burst: 200,
            request_timeout: Duration::from_secs(120),
            cors_origins: Vec::new(),
        }
    }
}

impl std::fmt::Debug for SecurityConfig {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SecurityConfig")
            .field("api_keys", &format_args!("{} keys", self.api_keys.len()))
            .field("auth_reads", &self.auth_reads)
            .field("rate_per_s", &self.rate_per_s)
            .field("rate_burst", &self.rate_burst)
            .field("request_timeout", &self.request_timeout)
            .field("cors_origins", &self.cors_origins)
            .finish()
    }
}

/// Shortest key accepted: a key is a secret, not a password to remember.
pub const MIN_KEY_LEN: usize = 16;

/// The keys of `TILTH_API_KEYS` (comma-separated) and of a keys file (one per line; blank lines
/// and lines starting with `#` are skipped). Every key is checked: at least [`MIN_KEY_LEN`]
/// characters, printable ASCII without spaces or commas (what a Bearer token may hold). The
/// error names the key's position, never the key.
pub fn load_keys(list: Option<&str>, file: Option<&Path>) -> Result<Vec<String>, String> {
    let mut keys: Vec<(String, String)> = Vec::new();
    if let Some(list) = list {
        for (i, k) in list.split(',').enumerate() {
            if !k.trim().is_empty() {
                keys.push((
                    format!("TILTH_API_KEYS entry {}", i + 1),
                    k.trim().to_owned(),
                ));
            }
        }
    }
    if let Some(path) = file {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        for (i, line) in text.lines().enumerate() {
            let k = line.trim();
            if !k.is_empty() && !k.starts_with('#') {
                keys.push((format!("{} line {}", path.display(), i + 1), k.to_owned()));
            }
        }
    }
    for (where_, k) in &keys {
        if k.len() < MIN_KEY_LEN {
            return Err(format!(
                "{where_}: an API key needs at least {MIN_KEY_LEN} characters"
            ));
        }
        if !k.bytes().all(|b| b.is_ascii_graphic() && b != b',') {
            return Err(format!(
                "{where_}: an API key is printable ASCII without spaces or commas"
            ));
        }
    }
    Ok(keys.into_iter().map(|(_, k)| k).collect())
}

/// Who made a request: `key:<fingerprint>` (the first 12 hex digits of the key's SHA-256,
/// safe to log and to store) or `ip:<address>` when no key identifies it. Handlers read it
/// from the request's extensions to charge submissions to their client.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Client(pub String);

/// A client's token bucket: `tokens` left at `at`.
struct Bucket {
    tokens: f64,
    at: Instant,
}

/// Buckets beyond which full ones are forgotten (a full bucket is what a new one would be).
const MAX_BUCKETS: usize = 10_000;

/// The guard's state: key digests and the clients' buckets.
pub struct Guard {
    config: SecurityConfig,
    /// SHA-256 of each key with its fingerprint. Comparing fixed-length digests in constant
    /// time leaks neither a key's length nor how much of it a guess got right.
    digests: Vec<([u8; 32], String)>,
    /// A std Mutex: held for one map lookup and a little arithmetic, never across an await.
    buckets: Mutex<HashMap<String, Bucket>>,
}

impl Guard {
    pub fn new(config: SecurityConfig) -> Guard {
        let digests = config
            .api_keys
            .iter()
            .map(|k| {
                let d: [u8; 32] = Sha256::digest(k.as_bytes()).into();
                (d, format!("key:{}", &hex::encode(d)[..12]))
            })
            .collect();
        Guard {
            config,
            digests,
            buckets: Mutex::new(HashMap::new()),
        }
    }

    pub fn config(&self) -> &SecurityConfig {
        &self.config
    }

    /// The fingerprint of the key presented, if it is one of ours. Every digest is compared
    /// (no early exit), each in constant time.
    fn check(&self, presented: &str) -> Option<String> {
        let d: [u8; 32] = Sha256::digest(presented.as_bytes()).into();
        let mut found = None;
        for (digest, fingerprint) in &self.digests {
            if bool::from(digest.ct_eq(&d)) {
                found = Some(fingerprint.clone());
            }
        }
        found
    }

    /// Takes a token from the client's bucket; `Err(seconds)` until one is there again.
    fn take(&self, client: &str) -> Result<(), u64> {
        let rate = self.config.rate_per_s;
        if rate <= 0.0 {
            return Ok(());
        }
        let burst = f64::from(self.config.rate_burst.max(1));
        let now = Instant::now();
        let mut buckets = self.buckets.lock().unwrap_or_else(|e| e.into_inner());
        if buckets.len() >= MAX_BUCKETS && !buckets.contains_key(client) {
            buckets.retain(|_, b| b.tokens + now.duration_since(b.at).as_secs_f64() * rate < burst);
        }
        let b = buckets.entry(client.to_owned()).or_insert(Bucket {
            tokens: burst,
            at: now,
        });
        b.tokens = (b.tokens + now.duration_since(b.at).as_secs_f64() * rate).min(burst);
        b.at = now;
        if b.tokens >= 1.0 {
            b.tokens -= 1.0;
            Ok(())
        } else {
            Err(((1.0 - b.tokens) / rate).ceil().max(1.0) as u64)
        }
    }
}

/// Paths open to everyone, always: the orchestrator's probes.
fn is_probe(path: &str) -> bool {
    path == "/healthz" || path == "/readyz"
}

fn bearer(headers: &axum::http::HeaderMap) -> Option<&str> {
    let v = headers.get(header::AUTHORIZATION)?.to_str().ok()?;
    let (scheme, token) = v.split_once(' ')?;
    scheme
        .eq_ignore_ascii_case("bearer")
        .then_some(token.trim())
}

fn unauthorized(path: &str, presented: bool) -> Response {
    let detail = if presented {
        "the API key is not valid"
    } else {
        "this request needs an API key: send Authorization: Bearer <key>"
    };
    let mut r = ApiError::new(
        StatusCode::UNAUTHORIZED,
        &format!("{TILTH}unauthorized"),
        "Unauthorized",
        detail,
    )
    .at(path)
    .into_response();
    r.headers_mut().insert(
        header::WWW_AUTHENTICATE,
        HeaderValue::from_static("Bearer realm=\"tilth\""),
    );
    r
}

/// Keys, then the rate limit; records the [`Client`] for the handlers.
async fn guard(State(g): State<Arc<Guard>>, mut req: Request, next: Next) -> Response {
    let path = req.uri().path().to_owned();
    if is_probe(&path) {
        return next.run(req).await;
    }
    let ip = req
        .extensions()
        .get::<ConnectInfo<SocketAddr>>()
        .map_or_else(|| "unknown".to_owned(), |c| c.0.ip().to_string());
    let reads = matches!(*req.method(), Method::GET | Method::HEAD | Method::OPTIONS);
    let client = if g.digests.is_empty() {
        format!("ip:{ip}")
    } else {
        match bearer(req.headers()) {
            Some(k) => match g.check(k) {
                Some(fingerprint) => fingerprint,
                // A wrong key is refused even where none is needed: its owner should know.
                None => return unauthorized(&path, true),
            },
            None if !reads || g.config.auth_reads => return unauthorized(&path, false),
            None => format!("ip:{ip}"),
        }
    };
    if let Err(retry_after_s) = g.take(&client) {
        let mut e = ApiError::new(
            StatusCode::TOO_MANY_REQUESTS,
            &format!("{TILTH}rate-limited"),
            "Too many requests",
            format!(
                "at most {} requests per second on average (bursts of {}) per client; retry in {retry_after_s} s",
                g.config.rate_per_s, g.config.rate_burst
            ),
        )
        .at(path);
        e.retry_after_s = Some(retry_after_s);
        return e.into_response();
    }
    req.extensions_mut().insert(Client(client));
    next.run(req).await
}

/// Answers a request that takes longer than the limit with a problem document. The handler's
/// future is dropped; a job it submitted goes on and an equal submission finds it.
async fn timeout(State(limit): State<Duration>, req: Request, next: Next) -> Response {
    let path = req.uri().path().to_owned();
    match tokio::time::timeout(limit, next.run(req)).await {
        Ok(r) => r,
        Err(_) => {
            tracing::warn!("{path}: no answer within {limit:?}");
            let mut e = ApiError::new(
                StatusCode::SERVICE_UNAVAILABLE,
                &format!("{TILTH}request-timeout"),
                "The request took too long",
                format!(
                    "no answer within the request timeout of {} s (request_timeout_s); a submitted job goes on: submit with Prefer: respond-async and poll it",
                    limit.as_secs_f64()
                ),
            )
            .at(path);
            e.retry_after_s = Some(5);
            e.into_response()
        }
    }
}

/// Security headers on every answer that does not set its own.
async fn headers(req: Request, next: Next) -> Response {
    let mut r = next.run(req).await;
    let h = r.headers_mut();
    for (name, value) in [
        (header::CONTENT_SECURITY_POLICY, CSP),
        (header::X_CONTENT_TYPE_OPTIONS, "nosniff"),
        (header::REFERRER_POLICY, "no-referrer"),
        (header::X_FRAME_OPTIONS, "DENY"),
    ] {
        if !h.contains_key(&name) {
            h.insert(name, HeaderValue::from_static(value));
        }
    }
    r
}

/// CORS for the configured origins; `None` without any (browsers then refuse cross-origin
/// calls, which is the default we want).
fn cors(origins: &[String]) -> Result<Option<tower_http::cors::CorsLayer>, String> {
    use tower_http::cors::{AllowOrigin, CorsLayer};
    if origins.is_empty() {
        return Ok(None);
    }
    let values = origins
        .iter()
        .map(|o| HeaderValue::from_str(o).map_err(|e| format!("CORS origin {o:?}: {e}")))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Some(
        CorsLayer::new()
            .allow_origin(AllowOrigin::list(values))
            .allow_methods([Method::GET, Method::POST, Method::DELETE])
            .allow_headers([
                header::AUTHORIZATION,
                header::CONTENT_TYPE,
                HeaderName::from_static("prefer"),
            ])
            .expose_headers([
                header::LOCATION,
                header::RETRY_AFTER,
                header::WWW_AUTHENTICATE,
                HeaderName::from_static("preference-applied"),
            ])
            .max_age(Duration::from_secs(600)),
    ))
}

/// Wraps the application in the guard, the timeout, CORS and the security headers.
pub fn protect(app: Router, guard: Arc<Guard>) -> Result<Router, String> {
    let cors = cors(&guard.config.cors_origins)?;
    let limit = guard.config.request_timeout;
    let mut app = app
        .layer(middleware::from_fn_with_state(guard, self::guard))
        .layer(middleware::from_fn_with_state(limit, timeout));
    if let Some(c) = cors {
        app = app.layer(c);
    }
    Ok(app.layer(middleware::from_fn(headers)))
}

/// One limit: its name, value and unit.
#[derive(Debug, Clone, Serialize, utoipa::ToSchema)]
pub struct Limit {
    /// snake_case, with its unit as every tilth name has (`body_limit_bytes`).
    pub name: String,
    pub value: f64,
    pub unit: String,
    pub description: String,
}

/// Every limit of this server.
#[derive(Debug, Clone, Serialize, utoipa::ToSchema)]
pub struct Limits {
    pub limits: Vec<Limit>,
}

/// The limits as this server is configured.
pub fn limits(service: &crate::jobs::Config, security: &SecurityConfig) -> Limits {
    use crate::sim::scenario::caps;
    let l = |name: &str, value: f64, unit: &str, description: &str| Limit {
        name: name.to_owned(),
        value,
        unit: unit.to_owned(),
        description: description.to_owned(),
    };
    Limits {
        limits: vec![
            l(
                "body_limit_bytes",
                super::BODY_LIMIT as f64,
                "bytes",
                "largest request body; larger is 413",
            ),
            l(
                "request_timeout_s",
                security.request_timeout.as_secs_f64(),
                "s",
                "longest a request may take; longer is 503",
            ),
            l(
                "rate_limit_per_s",
                security.rate_per_s,
                "requests/s",
                "average requests per second per client (API key, or IP address without keys); 0 is no limit; more is 429 with Retry-After",
            ),
            l(
                "rate_burst",
                f64::from(security.rate_burst),
                "requests",
                "requests a client may make at once after a quiet spell",
            ),
            l(
                "queue_capacity",
                service.queue_capacity as f64,
                "jobs",
                "jobs waiting in the queue, all clients together; more is 503 with Retry-After",
            ),
            l(
                "queue_per_client",
                service.queue_per_client as f64,
                "jobs",
                "jobs one client may have waiting; more is 429 with Retry-After",
            ),
            l(
                "max_integration_steps",
                caps::MAX_STEPS,
                "steps",
                "a run's time limit over its time step; more is 422",
            ),
            l(
                "max_ground_cells",
                caps::MAX_GROUND_CELLS,
                "cells",
                "cells of a run's ground grid; more is 422",
            ),
            l(
                "max_series_samples",
                caps::MAX_SERIES_SAMPLES,
                "samples",
                "samples of a recorded series (time limit over series interval); more is 422",
            ),
            l(
                "max_table_points",
                crate::sim::validate::MAX_TABLE_POINTS as f64,
                "breakpoints",
                "breakpoints of one table (efficiency map, torque curve, battery table); more is 422",
            ),
            l(
                "max_tine_rows",
                crate::sim::model::MAX_TINE_ROWS as f64,
                "rows",
                "tine rows of a harrow",
            ),
            l(
                "max_study_cases",
                crate::study::MAX_CASES as f64,
                "cases",
                "cases of one study; more is 422",
            ),
            l(
                "max_wheel_curve_points",
                crate::sim::rig::MAX_POINTS as f64,
                "points",
                "points of one wheel curve; more is 422",
            ),
            l(
                "max_job_list_page",
                super::handlers::MAX_LIMIT as f64,
                "jobs",
                "jobs on one page of GET /jobs (the limit parameter)",
            ),
        ],
    }
}

/// Every limit a client can run into, with its value and unit as this server is configured.
#[utoipa::path(get, path = "/api/v1/limits", tag = "tilth",
    responses((status = 200, description = "The limits", body = Limits)))]
pub async fn limits_handler(State(state): State<AppState>) -> Json<Limits> {
    Json(limits(state.service.config(), &state.security))
}
