//! The service's guards against a real server on an ephemeral loopback port with a real SQLite
//! file: API keys, the body limit, the caps (422), the per-client queue, the rate limit, the
//! request timeout, `/limits`, the security headers and CORS.

mod common;

use std::time::Duration;

use common::{long_inputs, short_inputs, start_secured};
use reqwest::header::HeaderMap;
use serde_json::{Value, json};
use tilth::api::security::SecurityConfig;

const KEY_A: &str = "key-a-0123456789abcdef";
const KEY_B: &str = "key-b-fedcba9876543210";

fn keyed(auth_reads: bool) -> SecurityConfig {
    SecurityConfig {
        api_keys: vec![KEY_A.into(), KEY_B.into()],
        auth_reads,
        rate_per_s: 0.0,
        ..Default::default()
    }
}

/// Sends a request with an optional bearer key; status, headers and JSON (or text) body.
async fn send(
    http: &reqwest::Client,
    method: reqwest::Method,
    url: &str,
    key: Option<&str>,
    body: Option<&Value>,
) -> (u16, HeaderMap, Value) {
    let mut req = http.request(method, url);
    if let Some(k) = key {
        req = req.header("authorization", format!("Bearer {k}"));
    }
    if let Some(b) = body {
        req = req
            .header("content-type", "application/json")
            .header("prefer", "respond-async")
            .body(b.to_string());
    }
    let r = req.send().await.unwrap();
    let status = r.status().as_u16();
    let headers = r.headers().clone();
    let text = r.text().await.unwrap();
    (
        status,
        headers,
        serde_json::from_str(&text).unwrap_or(Value::String(text)),
    )
}

fn assert_401(status: u16, headers: &HeaderMap, body: &Value) {
    assert_eq!(status, 401, "{body}");
    assert!(
        headers["www-authenticate"]
            .to_str()
            .unwrap()
            .starts_with("Bearer"),
        "{headers:?}"
    );
    assert_eq!(headers["content-type"], "application/problem+json");
    assert_eq!(body["status"], 401, "{body}");
    assert!(body["instance"].is_string(), "{body}");
}

fn retry_after(headers: &HeaderMap) -> u64 {
    headers["retry-after"].to_str().unwrap().parse().unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn keys_guard_changes_and_reads_stay_open() {
    let s = start_secured(tilth::jobs::Config::default(), keyed(false)).await;
    let http = &s.http;
    let exec = format!("{}/processes/simulate/execution", s.base);
    let body = json!({"inputs": short_inputs(6.0, 30.0)});
    let post = reqwest::Method::POST;

    let (st, h, b) = send(http, post.clone(), &exec, None, Some(&body)).await;
    assert_401(st, &h, &b);
    assert!(b["detail"].as_str().unwrap().contains("Bearer"), "{b}");
    let (st, h, b) = send(
        http,
        post.clone(),
        &exec,
        Some("not-a-key-0123456789"),
        Some(&body),
    )
    .await;
    assert_401(st, &h, &b);
    // The key is never echoed.
    assert!(!b.to_string().contains("not-a-key"), "{b}");
    // A scheme other than Bearer is no key.
    let r = http
        .post(&exec)
        .header("authorization", format!("Basic {KEY_A}"))
        .header("content-type", "application/json")
        .body(body.to_string())
        .send()
        .await
        .unwrap();
    assert_eq!(r.status().as_u16(), 401);

    let (st, _, job) = send(http, post.clone(), &exec, Some(KEY_A), Some(&body)).await;
    assert_eq!(st, 201, "{job}");
    let id = job["jobID"].as_str().unwrap().to_owned();

    // Reads are open without a key.
    for path in ["/jobs", &format!("/jobs/{id}"), "/processes", "/limits"] {
        let (st, _, b) = send(
            http,
            reqwest::Method::GET,
            &format!("{}{path}", s.base),
            None,
            None,
        )
        .await;
        assert_eq!(st, 200, "{path}: {b}");
    }
    // A wrong key on a read is refused: its owner should hear of it.
    let (st, h, b) = send(
        http,
        reqwest::Method::GET,
        &format!("{}/jobs", s.base),
        Some("wrong-key-0123456789"),
        None,
    )
    .await;
    assert_401(st, &h, &b);

    // DELETE is a change.
    let job_url = format!("{}/jobs/{id}", s.base);
    let (st, h, b) = send(http, reqwest::Method::DELETE, &job_url, None, None).await;
    assert_401(st, &h, &b);
    let (st, _, b) = send(http, reqwest::Method::DELETE, &job_url, Some(KEY_B), None).await;
    assert_eq!(st, 200, "{b}");
    assert_eq!(b["status"], "dismissed");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn auth_reads_closes_reads_but_not_the_probes() {
    let s = start_secured(tilth::jobs::Config::default(), keyed(true)).await;
    let http = &s.http;
    let get = reqwest::Method::GET;
    let (st, h, b) = send(http, get.clone(), &format!("{}/jobs", s.base), None, None).await;
    assert_401(st, &h, &b);
    let (st, _, b) = send(
        http,
        get.clone(),
        &format!("{}/jobs", s.base),
        Some(KEY_A),
        None,
    )
    .await;
    assert_eq!(st, 200, "{b}");
    for probe in ["/healthz", "/readyz"] {
        let (st, _, b) = send(http, get.clone(), &format!("{}{probe}", s.root), None, None).await;
        assert_eq!(st, 200, "{probe}: {b}");
    }
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_body_over_the_limit_is_413_naming_it() {
    let s = start_secured(tilth::jobs::Config::default(), SecurityConfig::default()).await;
    let limit = tilth::api::BODY_LIMIT;
    // Valid JSON, one byte too many: a long string in an ignored position.
    let pad = limit - r#"{"inputs": {"x": ""}}"#.len() + 1;
    let body = format!(r#"{{"inputs": {{"x": "{}"}}}}"#, "a".repeat(pad));
    assert_eq!(body.len(), limit + 1);
    let (st, h, b) = s
        .post_raw(
            "/processes/simulate/execution",
            &body,
            Some("respond-async"),
        )
        .await;
    assert_eq!(st, 413, "{b}");
    assert_eq!(h["content-type"], "application/problem+json");
    assert!(
        b["detail"].as_str().unwrap().contains(&limit.to_string()),
        "{b}"
    );
    assert_eq!(b["errors"][0]["code"], "too_large", "{b}");
    assert_eq!(b["errors"][0]["limit"]["maximum"], limit as f64, "{b}");
    // At the limit it is read (and then refused for what it says, not for its size).
    let pad = limit - r#"{"inputs": {"x": ""}}"#.len();
    let body = format!(r#"{{"inputs": {{"x": "{}"}}}}"#, "a".repeat(pad));
    let (st, _, b) = s
        .post_raw(
            "/processes/simulate/execution",
            &body,
            Some("respond-async"),
        )
        .await;
    assert_eq!(st, 400, "{b}");
    s.stop().await;
}

/// Every error is `too_large` at a pointer below `/inputs`, with a reason naming the cap.
fn assert_422(status: u16, body: &Value, pointer: &str) {
    assert_eq!(status, 422, "{body}");
    assert_eq!(body["type"], "https://tilth.dev/problems/limit-exceeded");
    let errors = body["errors"].as_array().unwrap();
    assert!(errors.iter().all(|e| e["code"] == "too_large"), "{body}");
    assert!(
        errors
            .iter()
            .any(|e| e["pointer"] == pointer && e["reason"].as_str().unwrap().contains("at most")),
        "no cap at {pointer}: {body}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_caps_are_422_with_the_field_pointer() {
    let s = start_secured(tilth::jobs::Config::default(), SecurityConfig::default()).await;
    // Series samples: a long run sampled finely.
    let mut inputs = short_inputs(4.0, 4000.0);
    inputs["output"] = json!({"series_interval_s": 0.01});
    let (st, _, b) = s
        .execute(
            "simulate",
            &json!({ "inputs": inputs }),
            Some("respond-async"),
        )
        .await;
    assert_422(st, &b, "/inputs/output/series_interval_s");
    // A study of more than MAX_CASES cases.
    let speeds: Vec<f64> = (0..300).map(|i| 4.0 + i as f64 * 0.01).collect();
    let (st, _, b) = s
        .execute(
            "study",
            &json!({"inputs": {"grid": {"robots": ["awd", "fwd2"], "soils": ["sandy_loam", "clayey_loam"],
                     "set_depths_m": [0.05], "speeds_kmh": speeds}}}),
            Some("respond-async"),
        )
        .await;
    assert_eq!(st, 422, "{b}");
    assert!(
        b["detail"].as_str().unwrap().contains("at most 1000"),
        "{b}"
    );
    // A wheel curve of more than MAX_POINTS points.
    let (st, _, b) = s
        .execute(
            "wheel-curve",
            &json!({"inputs": {"soil": "sandy_loam", "load_n": 1500, "slip_from": 0, "slip_to": 0.9, "slip_step": 0.00001}}),
            None,
        )
        .await;
    assert_eq!(st, 422, "{b}");
    assert!(
        b["errors"][0]["pointer"]
            .as_str()
            .unwrap()
            .starts_with("/inputs"),
        "{b}"
    );
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_client_with_too_many_queued_jobs_gets_429() {
    let jobs = tilth::jobs::Config {
        workers: 1,
        queue_per_client: 2,
        ..Default::default()
    };
    let s = start_secured(jobs, keyed(false)).await;
    let http = &s.http;
    let exec = format!("{}/processes/simulate/execution", s.base);
    let post = reqwest::Method::POST;
    let submit = |distance: f64, key: &'static str| {
        let body = json!({"inputs": long_inputs(distance)});
        let exec = exec.clone();
        let post = post.clone();
        async move { send(http, post, &exec, Some(key), Some(&body)).await }
    };
    // One runs (the only worker), two wait: A's limit.
    let (st, _, first) = submit(3000.0, KEY_A).await;
    assert_eq!(st, 201, "{first}");
    let first = first["jobID"].as_str().unwrap().to_owned();
    loop {
        let (_, info) = s.get(&format!("/jobs/{first}")).await;
        if info["status"] == "running" {
            break;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let mut ids = vec![first];
    for d in [2999.0, 2998.0] {
        let (st, _, b) = submit(d, KEY_A).await;
        assert_eq!(st, 201, "{b}");
        ids.push(b["jobID"].as_str().unwrap().to_owned());
    }
    let (st, h, b) = submit(2997.0, KEY_A).await;
    assert_eq!(st, 429, "{b}");
    assert!(retry_after(&h) >= 1);
    assert_eq!(h["content-type"], "application/problem+json");
    assert!(
        b["detail"].as_str().unwrap().contains("queue_per_client"),
        "{b}"
    );
    // Another key has its own allowance.
    let (st, _, b) = submit(2996.0, KEY_B).await;
    assert_eq!(st, 201, "{b}");
    ids.push(b["jobID"].as_str().unwrap().to_owned());
    for id in ids {
        send(
            http,
            reqwest::Method::DELETE,
            &format!("{}/jobs/{id}", s.base),
            Some(KEY_A),
            None,
        )
        .await;
    }
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_rate_limit_answers_429_with_retry_after() {
    let security = SecurityConfig {
        rate_per_s: 0.5,
        rate_burst: 3,
        ..Default::default()
    };
    let s = start_secured(tilth::jobs::Config::default(), security).await;
    for _ in 0..3 {
        let (st, b) = s.get("/processes").await;
        assert_eq!(st, 200, "{b}");
    }
    let (st, h, b) = send(
        &s.http,
        reqwest::Method::GET,
        &format!("{}/processes", s.base),
        None,
        None,
    )
    .await;
    assert_eq!(st, 429, "{b}");
    assert_eq!(h["content-type"], "application/problem+json");
    // One token every 2 s.
    let r = retry_after(&h);
    assert!((1..=2).contains(&r), "{r}");
    // The probes are never limited.
    let (st, _, _) = send(
        &s.http,
        reqwest::Method::GET,
        &format!("{}/healthz", s.root),
        None,
        None,
    )
    .await;
    assert_eq!(st, 200);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_request_past_the_timeout_is_a_problem_document() {
    let security = SecurityConfig {
        request_timeout: Duration::from_secs(1),
        ..Default::default()
    };
    let s = start_secured(tilth::jobs::Config::default(), security).await;
    // A synchronous run of many simulated minutes: seconds of wall time.
    let (st, h, b) = s
        .execute(
            "simulate",
            &json!({"inputs": long_inputs(3000.0)}),
            Some("respond-sync"),
        )
        .await;
    assert_eq!(st, 503, "{b}");
    assert_eq!(h["content-type"], "application/problem+json");
    assert_eq!(
        b["type"], "https://tilth.dev/problems/request-timeout",
        "{b}"
    );
    assert!(
        b["detail"].as_str().unwrap().contains("request_timeout_s"),
        "{b}"
    );
    // The job goes on; dismiss it.
    let (_, list) = s.get("/jobs").await;
    let id = list["jobs"][0]["jobID"].as_str().unwrap().to_owned();
    s.delete(&format!("/jobs/{id}")).await;
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn limits_lists_every_cap_with_value_and_unit() {
    let jobs = tilth::jobs::Config {
        queue_capacity: 77,
        queue_per_client: 7,
        ..Default::default()
    };
    let s = start_secured(jobs, SecurityConfig::default()).await;
    let (st, b) = s.get("/limits").await;
    assert_eq!(st, 200, "{b}");
    let limits = b["limits"].as_array().unwrap();
    let value = |name: &str| -> f64 {
        let l = limits
            .iter()
            .find(|l| l["name"] == name)
            .unwrap_or_else(|| panic!("{name} missing: {b}"));
        assert!(l["unit"].as_str().is_some_and(|u| !u.is_empty()), "{l}");
        assert!(l["description"].is_string(), "{l}");
        l["value"].as_f64().unwrap()
    };
    use tilth::sim::scenario::caps;
    assert_eq!(value("body_limit_bytes"), tilth::api::BODY_LIMIT as f64);
    assert_eq!(value("max_integration_steps"), caps::MAX_STEPS);
    assert_eq!(value("max_ground_cells"), caps::MAX_GROUND_CELLS);
    assert_eq!(value("max_series_samples"), caps::MAX_SERIES_SAMPLES);
    assert_eq!(value("max_study_cases"), tilth::study::MAX_CASES as f64);
    assert_eq!(
        value("max_wheel_curve_points"),
        tilth::sim::rig::MAX_POINTS as f64
    );
    assert_eq!(
        value("max_table_points"),
        tilth::sim::validate::MAX_TABLE_POINTS as f64
    );
    assert_eq!(value("queue_capacity"), 77.0);
    assert_eq!(value("queue_per_client"), 7.0);
    assert_eq!(value("rate_limit_per_s"), 100.0);
    assert_eq!(value("rate_burst"), 200.0);
    assert_eq!(value("request_timeout_s"), 120.0);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_answer_carries_the_security_headers() {
    let s = start_secured(tilth::jobs::Config::default(), SecurityConfig::default()).await;
    for url in [
        format!("{}/healthz", s.root),
        format!("{}/docs/", s.root),
        s.base.clone(),
        format!("{}/no/such/thing", s.base),
        format!("{}/jobs?limit=0", s.base),
    ] {
        let (_, h, _) = send(&s.http, reqwest::Method::GET, &url, None, None).await;
        assert_eq!(
            h["content-security-policy"],
            tilth::api::security::CSP,
            "{url}"
        );
        assert_eq!(h["x-content-type-options"], "nosniff", "{url}");
        assert_eq!(h["referrer-policy"], "no-referrer", "{url}");
        assert_eq!(h["x-frame-options"], "DENY", "{url}");
        // Without configured origins there is no CORS at all.
        assert!(h.get("access-control-allow-origin").is_none(), "{url}");
    }
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cors_preflight_is_allowed_for_a_configured_origin_only() {
    let security = SecurityConfig {
        cors_origins: vec!["http://dashboard.example".into()],
        ..keyed(false)
    };
    let s = start_secured(tilth::jobs::Config::default(), security).await;
    let exec = format!("{}/processes/simulate/execution", s.base);
    let preflight = |origin: &'static str| {
        s.http
            .request(reqwest::Method::OPTIONS, &exec)
            .header("origin", origin)
            .header("access-control-request-method", "POST")
            .header(
                "access-control-request-headers",
                "authorization, content-type, prefer",
            )
            .send()
    };
    let r = preflight("http://dashboard.example").await.unwrap();
    assert!(r.status().is_success(), "{}", r.status());
    let h = r.headers();
    assert_eq!(h["access-control-allow-origin"], "http://dashboard.example");
    let methods = h["access-control-allow-methods"]
        .to_str()
        .unwrap()
        .to_ascii_uppercase();
    assert!(methods.contains("POST"), "{methods}");
    let allowed = h["access-control-allow-headers"]
        .to_str()
        .unwrap()
        .to_ascii_lowercase();
    assert!(
        allowed.contains("authorization") && allowed.contains("prefer"),
        "{allowed}"
    );

    let r = preflight("http://evil.example").await.unwrap();
    assert!(
        r.headers().get("access-control-allow-origin").is_none(),
        "{:?}",
        r.headers()
    );

    // A simple request from the origin sees the header too, and the Location it may read.
    let r = s
        .http
        .get(format!("{}/processes", s.base))
        .header("origin", "http://dashboard.example")
        .send()
        .await
        .unwrap();
    assert_eq!(
        r.headers()["access-control-allow-origin"],
        "http://dashboard.example"
    );
    s.stop().await;
}
