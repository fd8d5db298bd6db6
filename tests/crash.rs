//! The server binary as a process: killed with SIGKILL while jobs run, restarted on the same
//! database, every job finishes exactly once; SIGTERM hands running jobs back and exits
//! within 5 s.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use serde_json::{Value, json};

struct Proc {
    child: Child,
    base: String,
    log: mpsc::Receiver<String>,
}

/// A failing test must not leave its server running.
impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Starts `tilth serve` on an ephemeral port; the address comes from its log line.
fn serve(db: &Path) -> Proc {
    let mut child = Command::new(env!("CARGO_BIN_EXE_tilth"))
        .args([
            "serve",
            "--addr",
            "127.0.0.1:0",
            "--lease-s",
            "1",
            "--workers",
            "2",
        ])
        .arg("--db")
        .arg(db)
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let (tx, rx) = mpsc::channel();
    let stderr = child.stderr.take().unwrap();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        let line = rx
            .recv_timeout(deadline.saturating_duration_since(Instant::now()))
            .expect("the server starts");
        if let Some(rest) = line.split("http://").nth(1) {
            let addr = rest.split('/').next().unwrap();
            return Proc {
                child,
                base: format!("http://{addr}/api/v1"),
                log: rx,
            };
        }
    }
}

async fn get(http: &reqwest::Client, url: &str) -> (u16, Value) {
    let r = http.get(url).send().await.unwrap();
    let s = r.status().as_u16();
    (
        s,
        serde_json::from_str(&r.text().await.unwrap()).unwrap_or(Value::Null),
    )
}

async fn submit(http: &reqwest::Client, base: &str, process: &str, inputs: Value) -> String {
    let r = http
        .post(format!("{base}/processes/{process}/execution"))
        .header("prefer", "respond-async")
        .json_body(&json!({ "inputs": inputs }))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status().as_u16(), 201);
    let v: Value = serde_json::from_str(&r.text().await.unwrap()).unwrap();
    v["jobID"].as_str().unwrap().to_owned()
}

trait JsonBody {
    fn json_body(self, v: &Value) -> Self;
}

impl JsonBody for reqwest::RequestBuilder {
    fn json_body(self, v: &Value) -> Self {
        self.header("content-type", "application/json")
            .body(v.to_string())
    }
}

fn inputs(speed: f64, distance: f64) -> Value {
    // Long runs record no series (a 0.05 s series of a run this long exceeds the sample cap).
    let series = if distance > 1000.0 {
        json!(null)
    } else {
        json!(0.05)
    };
    json!({
        "scenario": {"robot": "awd", "soil": "sandy_loam", "implement": {"set_depth_m": 0.05},
                     "cycle": {"speed_kmh": speed, "distance_m": distance}},
        "p_gain": 10,
        "output": {"series_interval_s": series}
    })
}

/// `PRAGMA integrity_check` of the database file, opened beside (or after) the server.
async fn integrity(db: &Path) -> String {
    use sqlx::ConnectOptions;
    let mut c = sqlx::sqlite::SqliteConnectOptions::new()
        .filename(db)
        .connect()
        .await
        .unwrap();
    sqlx::query_scalar::<_, String>("PRAGMA integrity_check")
        .fetch_one(&mut c)
        .await
        .unwrap()
}

async fn all_jobs(http: &reqwest::Client, base: &str) -> Vec<Value> {
    let (_, list) = get(http, &format!("{base}/jobs?limit=1000")).await;
    list["jobs"].as_array().unwrap().clone()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn killed_mid_run_and_restarted_every_job_finishes_once() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("tilth.db");
    let http = reqwest::Client::new();
    let mut p = serve(&db);
    let mut ids = Vec::new();
    // Six runs of a few hundred milliseconds each, and a small study of four cases.
    for i in 0..6 {
        ids.push(submit(&http, &p.base, "simulate", inputs(6.0, 400.0 + i as f64)).await);
    }
    let study = submit(
        &http,
        &p.base,
        "study",
        json!({"grid": {"robots": ["awd", "fwd2"], "soils": ["sandy_loam"], "set_depths_m": [0.05],
                         "speeds_kmh": [6, 8], "overrides": {"cycle": {"distance_m": 150}}, "p_gain": 10}}),
    )
    .await;
    // Kill it while jobs run.
    let start = Instant::now();
    loop {
        let jobs = all_jobs(&http, &p.base).await;
        let running = jobs
            .iter()
            .filter(|j| j["status"] == "running" && j["processID"] == "simulate")
            .count();
        if running >= 1 && jobs.iter().any(|j| j["status"] == "successful") {
            break;
        }
        assert!(start.elapsed() < Duration::from_secs(60), "nothing ran");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    p.child.kill().unwrap();
    p.child.wait().unwrap();
    // Killed with results being written (jobs were finishing): the file is whole.
    assert_eq!(integrity(&db).await, "ok");
    let before: Vec<Value> = {
        let p2 = serve(&db);
        let jobs = all_jobs(&http, &p2.base).await;
        p = p2;
        jobs
    };
    assert!(
        before
            .iter()
            .any(|j| j["status"] == "running" || j["status"] == "accepted"),
        "the kill left work to do"
    );
    // Everything finishes on the restarted server.
    let start = Instant::now();
    loop {
        let jobs = all_jobs(&http, &p.base).await;
        if jobs.iter().all(|j| j["status"] == "successful") {
            break;
        }
        assert!(jobs.iter().all(|j| j["status"] != "failed"), "{jobs:?}");
        assert!(start.elapsed() < Duration::from_secs(120), "{jobs:?}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let jobs = all_jobs(&http, &p.base).await;
    // Exactly once: six runs plus four study cases, no duplicate.
    let sims: Vec<&Value> = jobs
        .iter()
        .filter(|j| j["processID"] == "simulate")
        .collect();
    assert_eq!(sims.len(), 10, "{jobs:?}");
    for id in &ids {
        let (status, r) = get(&http, &format!("{}/jobs/{id}/results", p.base)).await;
        assert_eq!(status, 200);
        assert!(r["result"]["outcome"]["success"].is_boolean());
    }
    let (status, r) = get(&http, &format!("{}/jobs/{study}/results", p.base)).await;
    assert_eq!(status, 200, "{r}");
    assert_eq!(r["report"]["cases"], 4);
    drop(p);
    // Killed twice now: the file is whole.
    assert_eq!(integrity(&db).await, "ok");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigterm_hands_running_jobs_back_and_exits_within_5_s() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("tilth.db");
    let http = reqwest::Client::new();
    let mut p = serve(&db);
    let long = submit(&http, &p.base, "simulate", inputs(4.0, 3000.0)).await;
    let start = Instant::now();
    loop {
        let (_, info) = get(&http, &format!("{}/jobs/{long}", p.base)).await;
        if info["status"] == "running" {
            break;
        }
        assert!(start.elapsed() < Duration::from_secs(30));
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let signalled = Instant::now();
    let ok = Command::new("kill")
        .args(["-TERM", &p.child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok);
    loop {
        if let Some(status) = p.child.try_wait().unwrap() {
            assert!(status.success(), "{status}");
            break;
        }
        assert!(
            signalled.elapsed() < Duration::from_secs(5),
            "still running after 5 s"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let took = signalled.elapsed();
    eprintln!("SIGTERM to exit: {took:?}");
    // New requests are refused once it stops (the port is closed).
    assert!(http.get(format!("{}/jobs", p.base)).send().await.is_err());
    let p2 = serve(&db);
    let (_, info) = get(&http, &format!("{}/jobs/{long}", p2.base)).await;
    assert!(
        info["status"] == "accepted" || info["status"] == "running",
        "{info}"
    );
    let log: Vec<String> = p.log.try_iter().collect();
    assert!(
        log.iter().any(|l| l.contains("handing running jobs back")),
        "{log:?}"
    );
    let r = http
        .delete(format!("{}/jobs/{long}", p2.base))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status().as_u16(), 200);
    drop(p2);
}
