//! Jobs that fail: their results answer with the failure's own status and problem document,
//! synchronously and asynchronously; a panicking simulation fails its job, not the server.

use std::sync::Arc;
use std::time::Duration;

use serde_json::{Value, json};
use tilth::jobs::process::{
    JobContext, JobFailure, JobOutput, Prepared, Process, ProcessDescription, request_key,
};
use tilth::jobs::{Config, Service};
use tilth::store::sqlite::SqliteStore;

struct Failing {
    panics: bool,
}

impl Process for Failing {
    fn id(&self) -> &'static str {
        if self.panics { "panics" } else { "fails" }
    }
    fn description(&self) -> ProcessDescription {
        ProcessDescription {
            title: "fails",
            description: "always fails",
            version: "1".into(),
            sync: true,
            inputs: json!({}),
            outputs: json!({}),
        }
    }
    fn prepare(&self, inputs: &Value) -> Result<Prepared, Vec<tilth::sim::validate::FieldError>> {
        Ok(Prepared {
            key: request_key(self.id(), inputs),
            normalized: inputs.clone(),
        })
    }
    fn execute(&self, _: &Value, _: &mut dyn JobContext) -> Result<JobOutput, JobFailure> {
        if self.panics {
            panic!("a bug in the model");
        }
        Err(JobFailure::Failed {
            code: "invalid_scenario".into(),
            detail: "the robot has no wheels".into(),
        })
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_failed_job_answers_with_its_failure() {
    let dir = tempfile::tempdir().unwrap();
    let store = SqliteStore::open(&dir.path().join("t.db")).await.unwrap();
    let processes: Vec<Arc<dyn Process>> = vec![
        Arc::new(Failing { panics: false }),
        Arc::new(Failing { panics: true }),
    ];
    let service = Service::start_with(Arc::new(store), Config::default(), processes)
        .await
        .unwrap();
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let base = format!("http://{}/api/v1", listener.local_addr().unwrap());
    tokio::spawn(axum::serve(listener, tilth::api::router(service.clone())).into_future());
    let http = reqwest::Client::new();
    let post = |process: &str, prefer: &str, n: i64| {
        http.post(format!("{base}/processes/{process}/execution"))
            .header("content-type", "application/json")
            .header("prefer", prefer.to_owned())
            .body(json!({"inputs": {"n": n}}).to_string())
            .send()
    };
    // Synchronously: the failure's status and problem.
    let r = post("fails", "respond-sync", 1).await.unwrap();
    assert_eq!(r.status().as_u16(), 422);
    assert_eq!(r.headers()["content-type"], "application/problem+json");
    let job = r.headers()["location"].to_str().unwrap().to_owned();
    let p: Value = serde_json::from_str(&r.text().await.unwrap()).unwrap();
    assert_eq!(p["detail"], "the robot has no wheels");
    assert_eq!(p["instance"], job.as_str());
    // Asynchronously: failed, and its results are the same problem.
    let root = base.trim_end_matches("/api/v1");
    let info: Value = serde_json::from_str(
        &http
            .get(format!("{root}{job}"))
            .send()
            .await
            .unwrap()
            .text()
            .await
            .unwrap(),
    )
    .unwrap();
    assert_eq!(info["status"], "failed");
    assert!(info["message"].as_str().unwrap().contains("no wheels"));
    let r = http
        .get(format!("{root}{job}/results"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status().as_u16(), 422);
    // A failed request runs again when resubmitted (only live and successful jobs are reused).
    let r = post("fails", "respond-async", 1).await.unwrap();
    assert_eq!(r.status().as_u16(), 201);
    // A panic fails the job with a 500 problem; the server goes on.
    let r = post("panics", "respond-async", 2).await.unwrap();
    let job = r.headers()["location"].to_str().unwrap().to_owned();
    let mut info = Value::Null;
    for _ in 0..200 {
        info = serde_json::from_str(
            &http
                .get(format!("{root}{job}"))
                .send()
                .await
                .unwrap()
                .text()
                .await
                .unwrap(),
        )
        .unwrap();
        if info["status"] == "failed" {
            break;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    assert_eq!(info["status"], "failed", "{info}");
    let r = http
        .get(format!("{root}{job}/results"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status().as_u16(), 500);
    let p: Value = serde_json::from_str(&r.text().await.unwrap()).unwrap();
    assert!(
        p["detail"].as_str().unwrap().contains("a bug in the model"),
        "{p}"
    );
    assert_eq!(
        http.get(format!("{root}/healthz"))
            .send()
            .await
            .unwrap()
            .status()
            .as_u16(),
        200
    );
    service.shutdown(Duration::from_secs(1)).await;
}
