//! Soak (ignored: `cargo test --test soak -- --ignored --nocapture`): the server
//! binary on loopback takes `TILTH_SOAK_N` (default 2000) submissions, 16 at a time, of 100
//! distinct short simulations, so most submissions are cache hits of an earlier equal request.
//! Every submission must be accepted, every distinct request must have exactly one job, and
//! every job must succeed: lost, duplicated and failed jobs are counted and must all be 0. It
//! prints the server's resident memory (VmRSS) at start and end, and the wall time.

use std::collections::{HashMap, HashSet};
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::time::{Duration, Instant};

use serde_json::{Value, json};

fn rss_kb(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap_or(0)
}

fn inputs(i: usize) -> Value {
    json!({
        "scenario": {"robot": "awd", "soil": "sandy_loam", "implement": {"set_depth_m": 0.05},
                     "cycle": {"speed_kmh": 6.0, "distance_m": 20.0 + i as f64}},
        "p_gain": 10,
        "output": {"series_interval_s": null}
    })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "a soak: thousands of submissions; run it on purpose"]
async fn soak_loses_duplicates_and_fails_nothing() {
    let n: usize = std::env::var("TILTH_SOAK_N")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2000);
    let distinct = 100;
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_tilth"))
        .args(["serve", "--addr", "127.0.0.1:0", "--workers", "2"])
        .args(["--rate-limit-per-s", "0", "--queue-per-client", "100000"])
        .arg("--db")
        .arg(dir.path().join("tilth.db"))
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    let base = loop {
        let line = rx
            .recv_timeout(Duration::from_secs(20))
            .expect("the server starts");
        if let Some(rest) = line.split("http://").nth(1) {
            break format!("http://{}/api/v1", rest.split('/').next().unwrap());
        }
    };
    let pid = child.id();
    let rss_start = rss_kb(pid);
    let http = reqwest::Client::new();
    let started = Instant::now();

    // Submissions, 16 in flight: (request index, job id) of each, or its failure.
    let sem = Arc::new(tokio::sync::Semaphore::new(16));
    let mut tasks = tokio::task::JoinSet::new();
    for k in 0..n {
        let permit = sem.clone().acquire_owned().await.unwrap();
        let http = http.clone();
        let url = format!("{base}/processes/simulate/execution");
        tasks.spawn(async move {
            let i = (k * 7919) % distinct;
            let r = http
                .post(url)
                .header("content-type", "application/json")
                .header("prefer", "respond-async")
                .body(json!({"inputs": inputs(i)}).to_string())
                .send()
                .await;
            drop(permit);
            let r = r.map_err(|e| e.to_string())?;
            let status = r.status().as_u16();
            let body: Value = serde_json::from_str(&r.text().await.map_err(|e| e.to_string())?)
                .map_err(|e| e.to_string())?;
            if status != 200 && status != 201 {
                return Err(format!("{status}: {body}"));
            }
            Ok::<_, String>((i, body["jobID"].as_str().unwrap_or_default().to_owned()))
        });
    }
    let mut refused = Vec::new();
    let mut jobs_of: HashMap<usize, HashSet<String>> = HashMap::new();
    while let Some(r) = tasks.join_next().await {
        match r.unwrap() {
            Ok((i, id)) => {
                jobs_of.entry(i).or_default().insert(id);
            }
            Err(e) => refused.push(e),
        }
    }
    let submitted_s = started.elapsed().as_secs_f64();
    // Each distinct request has one job; more is a duplicate.
    let duplicated: usize = jobs_of.values().map(|s| s.len() - 1).sum();
    let ids: HashSet<String> = jobs_of.values().flatten().cloned().collect();

    // Wait for every job to end.
    let deadline = Instant::now() + Duration::from_secs(600);
    let (mut lost, mut failed, mut succeeded);
    loop {
        (lost, failed, succeeded) = (0, 0, 0);
        let mut pending = 0;
        for id in &ids {
            let r = http.get(format!("{base}/jobs/{id}")).send().await.unwrap();
            if r.status().as_u16() == 404 {
                lost += 1;
                continue;
            }
            let info: Value = serde_json::from_str(&r.text().await.unwrap()).unwrap();
            match info["status"].as_str().unwrap() {
                "successful" => succeeded += 1,
                "failed" | "dismissed" => failed += 1,
                _ => pending += 1,
            }
        }
        if pending == 0 || Instant::now() > deadline {
            break;
        }
        tokio::time::sleep(Duration::from_millis(500)).await;
    }
    let (_, list) = {
        let r = http
            .get(format!("{base}/jobs?limit=1000"))
            .send()
            .await
            .unwrap();
        (
            (),
            serde_json::from_str::<Value>(&r.text().await.unwrap()).unwrap(),
        )
    };
    let stored = list["jobs"].as_array().unwrap().len();
    let rss_end = rss_kb(pid);
    let wall = started.elapsed().as_secs_f64();
    println!(
        "soak: {n} submissions of {distinct} distinct requests in {submitted_s:.1} s ({:.0}/s); \
         {} jobs, {succeeded} successful, {failed} failed, {lost} lost, {duplicated} duplicated, \
         {} refused; {stored} jobs stored; all done in {wall:.1} s; server VmRSS {} kB at start, {} kB at end",
        n as f64 / submitted_s,
        ids.len(),
        refused.len(),
        rss_start,
        rss_end
    );
    let _ = child.kill();
    let _ = child.wait();
    assert!(refused.is_empty(), "{:?}", &refused[..refused.len().min(5)]);
    assert_eq!((lost, failed, duplicated), (0, 0, 0));
    assert_eq!(succeeded, distinct);
    assert_eq!(stored, distinct);
}
