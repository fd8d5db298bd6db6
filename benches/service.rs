//! Figures of the job service (`cargo bench --bench service`): the release server binary on
//! loopback with a SQLite file in a temporary directory. Prints, asserts nothing about timing.
//!
//! - jobs accepted per second, new and deduplicated (8 concurrent submitters);
//! - `GET /jobs/{id}` p50/p99 with 50 concurrent clients while both cores simulate;
//! - jobs per minute end to end for a subset of the paper's cases (every robot on clayey
//!   loam at 10 cm and 4, 6, 8, 10 km/h: 20 calibrated cases, as one study);
//! - peak RSS of the server with 1000 queued jobs;
//! - bytes stored per job.
//!
//! Every loop is bounded in count and time; all traffic stays on 127.0.0.1.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::time::{Duration, Instant};

use serde_json::{Value, json};

const SUBMISSIONS: usize = 300;
const CLIENTS: usize = 50;
const GETS_PER_CLIENT: usize = 40;
const QUEUED: usize = 1000;

struct Server {
    child: Child,
    base: String,
}

impl Server {
    fn start(db: &Path, extra: &[&str]) -> Server {
        let mut child = Command::new(env!("CARGO_BIN_EXE_tilth"))
            .args(["serve", "--addr", "127.0.0.1:0"])
            .arg("--db")
            .arg(db)
            .args(extra)
            .stderr(Stdio::piped())
            .stdout(Stdio::null())
            .spawn()
            .expect("the tilth binary starts");
        let stderr = child.stderr.take().unwrap();
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                if let Some(rest) = line.split("http://").nth(1) {
                    let _ = tx.send(rest.split('/').next().unwrap().to_owned());
                }
            }
        });
        let addr = rx
            .recv_timeout(Duration::from_secs(30))
            .expect("the server starts");
        Server {
            child,
            base: format!("http://{addr}/api/v1"),
        }
    }

    /// `VmHWM` (peak) or `VmRSS` (now) of the server process.
    fn rss_kib(&self, field: &str) -> u64 {
        let status = std::fs::read_to_string(format!("/proc/{}/status", self.child.id()))
            .unwrap_or_default();
        status
            .lines()
            .find(|l| l.starts_with(field))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|v| v.parse().ok())
            .unwrap_or(0)
    }

    fn stop(mut self) {
        let _ = Command::new("kill")
            .args(["-TERM", &self.child.id().to_string()])
            .status();
        let deadline = Instant::now() + Duration::from_secs(10);
        while self.child.try_wait().ok().flatten().is_none() && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

/// A panicking bench must not leave its server running.
impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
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

async fn submit(
    http: &reqwest::Client,
    base: &str,
    process: &str,
    inputs: &Value,
) -> (u16, String) {
    let r = http
        .post(format!("{base}/processes/{process}/execution"))
        .header("content-type", "application/json")
        .header("prefer", "respond-async")
        .body(json!({ "inputs": inputs }).to_string())
        .send()
        .await
        .unwrap();
    let status = r.status().as_u16();
    let v: Value = serde_json::from_str(&r.text().await.unwrap()).unwrap_or(Value::Null);
    (status, v["jobID"].as_str().unwrap_or("").to_owned())
}

async fn status(http: &reqwest::Client, base: &str, id: &str) -> Value {
    let r = http.get(format!("{base}/jobs/{id}")).send().await.unwrap();
    serde_json::from_str(&r.text().await.unwrap()).unwrap()
}

async fn wait_all(http: &reqwest::Client, base: &str, ids: &[String], limit: Duration) {
    let start = Instant::now();
    for id in ids {
        loop {
            let s = status(http, base, id).await;
            if ["successful", "failed", "dismissed"].contains(&s["status"].as_str().unwrap_or("")) {
                break;
            }
            assert!(
                start.elapsed() < limit,
                "jobs did not finish within {limit:?}"
            );
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }
}

/// Submits every request with `clients` concurrent submitters; returns (seconds, ids).
async fn submit_all(
    http: &reqwest::Client,
    base: &str,
    requests: Arc<Vec<Value>>,
    clients: usize,
) -> (f64, Vec<String>) {
    let start = Instant::now();
    let mut tasks = Vec::new();
    for c in 0..clients {
        let (http, base, requests) = (http.clone(), base.to_owned(), requests.clone());
        tasks.push(tokio::spawn(async move {
            let mut ids = Vec::new();
            for i in (c..requests.len()).step_by(clients) {
                let (s, id) = submit(&http, &base, "simulate", &requests[i]).await;
                assert!(s == 201 || s == 200, "{s}");
                ids.push(id);
            }
            ids
        }));
    }
    let mut ids = Vec::new();
    for t in tasks {
        ids.extend(t.await.unwrap());
    }
    (start.elapsed().as_secs_f64(), ids)
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

async fn metric(http: &reqwest::Client, base: &str, name: &str) -> f64 {
    let root = base.trim_end_matches("/api/v1");
    let text = http
        .get(format!("{root}/metrics"))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    text.lines()
        .find(|l| l.starts_with(name) && l[name.len()..].starts_with(' '))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(f64::NAN)
}

async fn bench() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("bench.db");
    let http = reqwest::Client::new();
    let server = Server::start(&db, &[]);
    let base = server.base.clone();
    println!(
        "tilth job service on {base} ({} cores)",
        tilth::jobs::default_workers()
    );

    // 1. Acceptance: new requests, then the same again (answered by their jobs).
    let requests: Arc<Vec<Value>> = Arc::new(
        (0..SUBMISSIONS)
            .map(|i| inputs(8.0, 3.0 + i as f64 * 0.01))
            .collect(),
    );
    let (t_new, ids) = submit_all(&http, &base, requests.clone(), 8).await;
    let (t_dup, dup_ids) = submit_all(&http, &base, requests.clone(), 8).await;
    assert_eq!(ids.len(), dup_ids.len());
    println!(
        "accepted, new:          {:>8.0} jobs/s ({SUBMISSIONS} submissions, 8 clients, while the workers run them)",
        SUBMISSIONS as f64 / t_new
    );
    println!(
        "accepted, deduplicated: {:>8.0} jobs/s ({SUBMISSIONS} submissions of the same requests)",
        SUBMISSIONS as f64 / t_dup
    );
    wait_all(&http, &base, &ids, Duration::from_secs(300)).await;

    // 2. Status latency under load: two long runs (5 km at 4 km/h, about 8 s each) keep both
    // cores simulating.
    let long: Vec<String> = {
        let mut v = Vec::new();
        for d in [5000.0, 4999.0] {
            let (s, id) = submit(&http, &base, "simulate", &inputs(4.0, d)).await;
            assert_eq!(s, 201);
            v.push(id);
        }
        v
    };
    let start = Instant::now();
    loop {
        let mut running = 0;
        for id in &long {
            if status(&http, &base, id).await["status"] == "running" {
                running += 1;
            }
        }
        if running == long.len() {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "the long runs did not start"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let ids = Arc::new(ids);
    let mut tasks = Vec::new();
    for c in 0..CLIENTS {
        let (http, base, ids) = (http.clone(), base.clone(), ids.clone());
        tasks.push(tokio::spawn(async move {
            let mut lat = Vec::with_capacity(GETS_PER_CLIENT);
            for i in 0..GETS_PER_CLIENT {
                let id = &ids[(c * GETS_PER_CLIENT + i) % ids.len()];
                let t = Instant::now();
                let r = http.get(format!("{base}/jobs/{id}")).send().await.unwrap();
                assert_eq!(r.status().as_u16(), 200);
                let _ = r.bytes().await.unwrap();
                lat.push(t.elapsed().as_secs_f64() * 1e3);
            }
            lat
        }));
    }
    let mut lat = Vec::new();
    for t in tasks {
        lat.extend(t.await.unwrap());
    }
    lat.sort_by(f64::total_cmp);
    let still_running = {
        let mut n = 0;
        for id in &long {
            if status(&http, &base, id).await["status"] == "running" {
                n += 1;
            }
        }
        n
    };
    println!(
        "GET /jobs/{{id}}:         p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms ({} requests, {CLIENTS} clients, {still_running} of 2 long runs still simulating at the end)",
        percentile(&lat, 0.5),
        percentile(&lat, 0.99),
        lat[lat.len() - 1],
        lat.len()
    );
    for id in &long {
        let _ = http.delete(format!("{base}/jobs/{id}")).send().await;
    }

    // 3. End to end: a subset of the paper's study, calibrated as the paper's.
    let sim_before = metric(&http, &base, "tilth_simulated_seconds_total").await;
    let wall_before = metric(&http, &base, "tilth_job_wall_seconds_sum").await;
    let study = json!({"grid": {
        "robots": ["rwd1", "rwd2", "fwd1", "fwd2", "awd"], "soils": ["clayey_loam"],
        "target_depths_m": [0.10], "speeds_kmh": [4, 6, 8, 10], "p_gain": "auto",
        "overrides": {"controller": {"awd_rear_bias": 1.4}}
    }});
    let t = Instant::now();
    let (s, study_id) = {
        let r = http
            .post(format!("{base}/processes/study/execution"))
            .header("content-type", "application/json")
            .header("prefer", "respond-async")
            .body(json!({ "inputs": study }).to_string())
            .send()
            .await
            .unwrap();
        let s = r.status().as_u16();
        let v: Value = serde_json::from_str(&r.text().await.unwrap()).unwrap();
        (s, v["jobID"].as_str().unwrap().to_owned())
    };
    assert_eq!(s, 201);
    wait_all(
        &http,
        &base,
        std::slice::from_ref(&study_id),
        Duration::from_secs(600),
    )
    .await;
    let e2e = t.elapsed().as_secs_f64();
    let sim = metric(&http, &base, "tilth_simulated_seconds_total").await - sim_before;
    let wall = metric(&http, &base, "tilth_job_wall_seconds_sum").await - wall_before;
    println!(
        "paper subset end to end: {:.1} jobs/min (20 calibrated cases, every robot on clayey loam at 10 cm, 4–10 km/h, in {e2e:.1} s; {:.0} simulated s per job-wall s)",
        20.0 / (e2e / 60.0),
        sim / wall
    );

    // 4. Bytes stored per job.
    let store = tilth::store::sqlite::SqliteStore::open(&db).await.unwrap();
    use tilth::store::Store;
    let series_job = submit(&http, &base, "simulate", &inputs(4.0, 100.0))
        .await
        .1;
    wait_all(
        &http,
        &base,
        std::slice::from_ref(&series_job),
        Duration::from_secs(60),
    )
    .await;
    let with_series = store.stored_bytes(&series_job).await.unwrap();
    let (_, results) = {
        let r = http
            .get(format!("{base}/jobs/{study_id}/results"))
            .send()
            .await
            .unwrap();
        (
            0,
            serde_json::from_str::<Value>(&r.text().await.unwrap()).unwrap(),
        )
    };
    let mut case_bytes = Vec::new();
    for c in results["cases"].as_array().unwrap() {
        let id = c["job"].as_str().unwrap().rsplit('/').next().unwrap();
        case_bytes.push(store.stored_bytes(id).await.unwrap());
    }
    let study_bytes = store.stored_bytes(&study_id).await.unwrap();
    println!(
        "stored per job:         {with_series} bytes with the default 0.05 s series (100 m at 4 km/h, every column); {} bytes per study case (no series); {study_bytes} bytes for the 20-case study's report",
        case_bytes.iter().sum::<i64>() / case_bytes.len().max(1) as i64
    );
    server.stop();

    // 5. Peak RSS with 1000 queued jobs behind two long runs: the runs' own memory (a 5 km
    // ground grid each) measured first, then the queue's on top.
    let db2 = dir.path().join("rss.db");
    let server = Server::start(&db2, &["--workers", "2"]);
    let base = server.base.clone();
    let idle = server.rss_kib("VmHWM:");
    let mut long = Vec::new();
    for d in [5000.0, 4999.0] {
        let (s, id) = submit(&http, &base, "simulate", &inputs(4.0, d)).await;
        assert_eq!(s, 201);
        long.push(id);
    }
    tokio::time::sleep(Duration::from_secs(1)).await;
    let running = server.rss_kib("VmRSS:");
    let queued: Arc<Vec<Value>> = Arc::new(
        (0..QUEUED)
            .map(|i| inputs(8.0, 10.0 + i as f64 * 0.01))
            .collect(),
    );
    let (t_q, _) = submit_all(&http, &base, queued, 8).await;
    let depth = metric(&http, &base, "tilth_queue_depth").await;
    let mib = |k: u64| k as f64 / 1024.0;
    println!(
        "peak RSS:               {:.1} MiB with {depth} queued jobs behind two running 5 km runs (at start {:.1} MiB; the two runs alone {:.1} MiB; {QUEUED} queued in {t_q:.1} s)",
        mib(server.rss_kib("VmHWM:")),
        mib(idle),
        mib(running)
    );
    server.stop();
}

fn main() {
    // `cargo bench` passes --bench; `cargo test --benches` too: run only for a bench.
    if !std::env::args().any(|a| a == "--bench") {
        println!("service bench: run it with `cargo bench --bench service`");
        return;
    }
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap()
        .block_on(bench());
}
