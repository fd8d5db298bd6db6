//! Shared helpers of the service tests: a real server on an ephemeral loopback port with a
//! real SQLite file in a temporary directory.
#![allow(dead_code)]

pub mod svg;

use std::time::{Duration, Instant};

use serde_json::{Value, json};
use tilth::api::{ServeOptions, Server};

pub struct TestServer {
    pub server: Option<Server>,
    pub base: String,
    pub root: String,
    pub http: reqwest::Client,
    pub dir: tempfile::TempDir,
}

pub async fn start() -> TestServer {
    start_with(tilth::jobs::Config::default()).await
}

pub async fn start_with(jobs: tilth::jobs::Config) -> TestServer {
    start_secured(jobs, tilth::api::security::SecurityConfig::default()).await
}

pub async fn start_secured(
    jobs: tilth::jobs::Config,
    security: tilth::api::security::SecurityConfig,
) -> TestServer {
    let dir = tempfile::tempdir().unwrap();
    let server = Server::start(ServeOptions {
        addr: "127.0.0.1:0".into(),
        db: dir.path().join("tilth.db"),
        jobs,
        security,
    })
    .await
    .unwrap();
    let root = format!("http://{}", server.addr);
    TestServer {
        base: format!("{root}/api/v1"),
        root,
        server: Some(server),
        http: reqwest::Client::new(),
        dir,
    }
}

impl TestServer {
    pub async fn stop(mut self) {
        if let Some(s) = self.server.take() {
            s.stop(Duration::from_secs(3)).await;
        }
    }

    pub async fn get(&self, path: &str) -> (u16, Value) {
        let r = self
            .http
            .get(format!("{}{path}", self.base))
            .send()
            .await
            .unwrap();
        let status = r.status().as_u16();
        let text = r.text().await.unwrap();
        (
            status,
            serde_json::from_str(&text).unwrap_or(Value::String(text)),
        )
    }

    pub async fn get_text(&self, path: &str) -> (u16, String, String) {
        self.get_path(&format!("/api/v1{path}")).await
    }

    /// GET of a path from the server's root (`/`, `/api/v1/…` as links carry them): status,
    /// content type and body.
    pub async fn get_path(&self, path: &str) -> (u16, String, String) {
        let r = self
            .http
            .get(format!("{}{path}", self.root))
            .send()
            .await
            .unwrap();
        let status = r.status().as_u16();
        let ct = r
            .headers()
            .get("content-type")
            .map(|v| v.to_str().unwrap().to_owned())
            .unwrap_or_default();
        (status, ct, r.text().await.unwrap())
    }

    /// POSTs a body to a path; returns status, headers and the JSON body.
    pub async fn post_raw(
        &self,
        path: &str,
        body: &str,
        prefer: Option<&str>,
    ) -> (u16, reqwest::header::HeaderMap, Value) {
        let mut req = self
            .http
            .post(format!("{}{path}", self.base))
            .header("content-type", "application/json")
            .body(body.to_owned());
        if let Some(p) = prefer {
            req = req.header("prefer", p);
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

    pub async fn execute(
        &self,
        process: &str,
        body: &Value,
        prefer: Option<&str>,
    ) -> (u16, reqwest::header::HeaderMap, Value) {
        self.post_raw(
            &format!("/processes/{process}/execution"),
            &body.to_string(),
            prefer,
        )
        .await
    }

    /// Submits asynchronously; returns the job id.
    pub async fn submit(&self, process: &str, inputs: Value) -> String {
        let (status, headers, body) = self
            .execute(process, &json!({ "inputs": inputs }), Some("respond-async"))
            .await;
        assert!(status == 201 || status == 200, "{status}: {body}");
        let location = headers["location"].to_str().unwrap();
        assert_eq!(
            location,
            format!("/api/v1/jobs/{}", body["jobID"].as_str().unwrap())
        );
        body["jobID"].as_str().unwrap().to_owned()
    }

    /// Polls a job until it has ended.
    pub async fn wait(&self, id: &str, timeout: Duration) -> Value {
        let start = Instant::now();
        loop {
            let (status, info) = self.get(&format!("/jobs/{id}")).await;
            assert_eq!(status, 200, "{info}");
            if ["successful", "failed", "dismissed"].contains(&info["status"].as_str().unwrap()) {
                return info;
            }
            assert!(start.elapsed() < timeout, "job {id} still {info}");
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }

    pub async fn delete(&self, path: &str) -> (u16, Value) {
        let r = self
            .http
            .delete(format!("{}{path}", self.base))
            .send()
            .await
            .unwrap();
        let status = r.status().as_u16();
        (
            status,
            serde_json::from_str(&r.text().await.unwrap()).unwrap(),
        )
    }
}

/// A short, fixed-gain, set-depth scenario (a fraction of a second of wall time).
pub fn short_inputs(speed_kmh: f64, distance_m: f64) -> Value {
    json!({
        "scenario": {"robot": "awd", "soil": "sandy_loam", "implement": {"set_depth_m": 0.05},
                     "cycle": {"speed_kmh": speed_kmh, "distance_m": distance_m}},
        "p_gain": 10
    })
}

/// A long run (`distance_m` at 4 km/h: 3 km is about 45 simulated minutes), without a series.
pub fn long_inputs(distance_m: f64) -> Value {
    let mut v = short_inputs(4.0, distance_m);
    v["output"] = json!({"series_interval_s": null});
    v
}

/// `tilth` with arguments; stdout as JSON.
pub fn tilth_json(args: &[&str]) -> Value {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_tilth"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Asserts a problem+json answer naming `pointer` with `code`.
pub fn assert_problem(status: u16, body: &Value, want_status: u16, pointer: &str, code: &str) {
    assert_eq!(status, want_status, "{body}");
    for k in ["type", "title", "status", "detail", "instance"] {
        assert!(body.get(k).is_some(), "problem without {k}: {body}");
    }
    let errors = body["errors"]
        .as_array()
        .unwrap_or_else(|| panic!("no errors: {body}"));
    assert!(
        errors
            .iter()
            .any(|e| e["pointer"] == pointer && e["code"] == code),
        "no {code} at {pointer}: {body}"
    );
}
