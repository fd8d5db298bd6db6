//! The job service over HTTP: a real server on an ephemeral port, a real SQLite file.

mod common;

use std::time::{Duration, Instant};

use common::*;
use serde_json::{Value, json};

const T: Duration = Duration::from_secs(60);

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn results_equal_tilth_run_json_bit_for_bit() {
    let s = start().await;
    // A plain run, and a calibrated one (target depth, automatic gain).
    let plain = short_inputs(8.0, 5.0);
    let calibrated = json!({
        "scenario": {"robot": "rwd2", "soil": "clayey_loam", "cycle": {"speed_kmh": 6, "distance_m": 12}},
        "target_depth_m": 0.05, "p_gain": "auto"
    });
    for inputs in [plain, calibrated] {
        let id = s.submit("simulate", inputs.clone()).await;
        let info = s.wait(&id, T).await;
        assert_eq!(info["status"], "successful", "{info}");
        assert_eq!(info["progress"], 100);
        let rels: Vec<&str> = info["links"]
            .as_array()
            .unwrap()
            .iter()
            .map(|l| l["rel"].as_str().unwrap())
            .collect();
        assert!(
            rels.contains(&"http://www.opengis.net/def/rel/ogc/1.0/results"),
            "{rels:?}"
        );
        assert!(rels.contains(&"series"), "{rels:?}");
        for k in ["created", "started", "updated", "finished"] {
            assert!(info[k].as_str().unwrap().ends_with('Z'), "{info}");
        }
        // The same request through `tilth run --request FILE --json`.
        let file = s.dir.path().join(format!("{id}.json"));
        std::fs::write(&file, inputs.to_string()).unwrap();
        let cli = tilth_json(&["run", "--request", file.to_str().unwrap(), "--json"]);
        let (status, results) = s.get(&format!("/jobs/{id}/results")).await;
        assert_eq!(status, 200, "{results}");
        // serde_json compares numbers exactly: bit for bit.
        assert_eq!(results["result"], cli["result"]);
        assert!(
            results["result"]["provenance"]["request_hash"]
                .as_str()
                .unwrap()
                .starts_with("sha256:")
        );
        assert!(results["run"]["wall_time_s"].is_number());
    }
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn series_as_columnar_json_and_csv() {
    let s = start().await;
    let id = s.submit("simulate", short_inputs(8.0, 5.0)).await;
    s.wait(&id, T).await;
    let (status, all) = s.get(&format!("/jobs/{id}/series")).await;
    assert_eq!(status, 200, "{all}");
    let rows = all["rows"].as_u64().unwrap() as usize;
    assert!(rows > 100, "{rows}");
    assert_eq!(all["interval_s"], 0.05);
    let cols = all["columns"].as_object().unwrap();
    assert_eq!(cols.len(), tilth::sim::outcome::channel_names(2).len());
    assert_eq!(all["units"]["speed_kmh"], "km/h");
    let (status, some) = s
        .get(&format!(
            "/jobs/{id}/series?channels=speed_kmh,state_of_charge&every=10"
        ))
        .await;
    assert_eq!(status, 200);
    let names: Vec<&String> = some["columns"].as_object().unwrap().keys().collect();
    assert_eq!(names.len(), 3, "{names:?}");
    assert_eq!(some["rows"].as_u64().unwrap() as usize, rows.div_ceil(10));
    assert_eq!(some["interval_s"], 0.5);
    // Every 10th sample of the full series.
    assert_eq!(
        some["columns"]["speed_kmh"][3],
        all["columns"]["speed_kmh"][30]
    );
    let (status, ct, csv) = s
        .get_text(&format!(
            "/jobs/{id}/series?channels=speed_kmh,rear_motor_torque_nm&format=csv"
        ))
        .await;
    assert_eq!(status, 200);
    assert!(ct.starts_with("text/csv"), "{ct}");
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "time_s [s],speed_kmh [km/h],rear_motor_torque_nm [N·m]"
    );
    assert_eq!(lines.count(), rows);
    // Bad parameters.
    let (status, p) = s.get(&format!("/jobs/{id}/series?channels=nope")).await;
    assert_problem(status, &p, 400, "/query/channels", "unknown_value");
    let (status, p) = s.get(&format!("/jobs/{id}/series?every=0")).await;
    assert_problem(status, &p, 400, "/query/every", "out_of_range");
    let (status, p) = s.get(&format!("/jobs/{id}/series?format=xml")).await;
    assert_problem(status, &p, 400, "/query/format", "unknown_value");
    // A request that keeps some channels stores only those.
    let mut inputs = short_inputs(8.0, 5.0);
    inputs["output"] = json!({"channels": ["state_of_charge"]});
    let id2 = s.submit("simulate", inputs).await;
    s.wait(&id2, T).await;
    let (_, few) = s.get(&format!("/jobs/{id2}/series")).await;
    let names: Vec<&String> = few["columns"].as_object().unwrap().keys().collect();
    assert_eq!(names, ["state_of_charge", "time_s"]);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_equal_request_answers_with_its_job_unless_forced() {
    let s = start().await;
    let inputs = short_inputs(8.0, 5.0);
    let first = s.submit("simulate", inputs.clone()).await;
    // The same request written differently (a preset spelled out as an object, defaults
    // given explicitly) normalizes to the same key.
    let mut same = inputs.clone();
    same["scenario"]["robot"] = json!({"preset": "awd"});
    same["output"] = json!({"series_interval_s": 0.05});
    let body = json!({"inputs": same});
    let (status, headers, info) = s.execute("simulate", &body, Some("respond-async")).await;
    assert_eq!(status, 200, "{info}");
    assert_eq!(info["jobID"], first.as_str());
    assert_eq!(
        headers["location"],
        format!("/api/v1/jobs/{first}").as_str()
    );
    s.wait(&first, T).await;
    // Synchronous too: the stored results, no rerun.
    let (status, headers, results) = s.execute("simulate", &body, Some("respond-sync")).await;
    assert_eq!(status, 200);
    assert_eq!(
        headers["location"],
        format!("/api/v1/jobs/{first}").as_str()
    );
    assert!(results["result"]["outcome"]["success"].is_boolean());
    // force=true runs it again.
    let (status, _, forced) = s
        .post_raw(
            "/processes/simulate/execution?force=true",
            &body.to_string(),
            Some("respond-async"),
        )
        .await;
    assert_eq!(status, 201);
    assert_ne!(forced["jobID"], first.as_str());
    let (_, list) = s.get("/jobs?process=simulate").await;
    assert_eq!(list["jobs"].as_array().unwrap().len(), 2);
    let metrics = s
        .http
        .get(format!("{}/metrics", s.root))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    assert!(metrics.contains("tilth_cache_hits_total 2"), "{metrics}");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn dismiss_stops_a_running_job_and_deletes_a_finished_ones_data() {
    let s = start().await;
    // A long run: 3 km at 4 km/h, about 45 simulated minutes.
    let long = s.submit("simulate", long_inputs(3000.0)).await;
    let start = Instant::now();
    loop {
        let (_, info) = s.get(&format!("/jobs/{long}")).await;
        if info["status"] == "running" && info["progress"].as_i64().unwrap() >= 1 {
            break;
        }
        assert!(start.elapsed() < T);
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let (status, r) = s.get(&format!("/jobs/{long}/results")).await;
    assert_eq!(status, 404);
    assert_eq!(
        r["type"],
        "http://www.opengis.net/def/exceptions/ogcapi-processes-1/1.0/result-not-ready"
    );
    let (status, info) = s.delete(&format!("/jobs/{long}")).await;
    assert_eq!(status, 200);
    assert_eq!(info["status"], "dismissed");
    let dismissed_at = Instant::now();
    // The simulation thread lets go within 0.2 s.
    loop {
        let m = s
            .http
            .get(format!("{}/metrics", s.root))
            .send()
            .await
            .unwrap()
            .text()
            .await
            .unwrap();
        if m.contains("tilth_jobs_running 0") {
            break;
        }
        assert!(
            dismissed_at.elapsed() < Duration::from_millis(200),
            "still running"
        );
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    // A finished job: results and series go.
    let done = s.submit("simulate", short_inputs(8.0, 5.0)).await;
    s.wait(&done, T).await;
    assert_eq!(s.get(&format!("/jobs/{done}/series")).await.0, 200);
    let (status, _) = s.delete(&format!("/jobs/{done}")).await;
    assert_eq!(status, 200);
    let (status, info) = s.get(&format!("/jobs/{done}")).await;
    assert_eq!((status, info["status"].as_str()), (200, Some("dismissed")));
    assert_eq!(s.get(&format!("/jobs/{done}/results")).await.0, 410);
    assert_eq!(s.get(&format!("/jobs/{done}/series")).await.0, 410);
    // A dismissed request runs again when resubmitted.
    let again = s.submit("simulate", short_inputs(8.0, 5.0)).await;
    assert_ne!(again, done);
    let (status, p) = s.delete("/jobs/no-such-job").await;
    assert_eq!(status, 404);
    assert_eq!(
        p["type"],
        "http://www.opengis.net/def/exceptions/ogcapi-processes-1/1.0/no-such-job"
    );
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn job_list_pages_and_filters() {
    let s = start().await;
    let mut ids = Vec::new();
    for i in 0..5 {
        ids.push(
            s.submit("simulate", short_inputs(8.0, 3.0 + i as f64))
                .await,
        );
    }
    ids.push(
        s.submit("wheel-curve", json!({"soil": "clayey_loam"}))
            .await,
    );
    for id in &ids {
        s.wait(id, T).await;
    }
    let mut seen = Vec::new();
    let mut next = "/jobs?process=simulate&limit=2".to_owned();
    loop {
        let (status, page) = s.get(&next).await;
        assert_eq!(status, 200, "{page}");
        let jobs = page["jobs"].as_array().unwrap();
        assert!(jobs.len() <= 2);
        seen.extend(jobs.iter().map(|j| j["jobID"].as_str().unwrap().to_owned()));
        let Some(n) = page["links"]
            .as_array()
            .unwrap()
            .iter()
            .find(|l| l["rel"] == "next")
        else {
            break;
        };
        next = n["href"]
            .as_str()
            .unwrap()
            .trim_start_matches("/api/v1")
            .to_owned();
    }
    // Newest first, each once, only simulate.
    let mut want: Vec<String> = ids[..5].to_vec();
    want.reverse();
    assert_eq!(seen, want);
    let (_, page) = s.get("/jobs?status=successful&process=wheel-curve").await;
    assert_eq!(page["jobs"].as_array().unwrap().len(), 1);
    let (_, page) = s.get("/jobs?status=failed,dismissed").await;
    assert!(page["jobs"].as_array().unwrap().is_empty());
    let (status, p) = s.get("/jobs?status=done").await;
    assert_problem(status, &p, 400, "/query/status", "unknown_value");
    let (status, p) = s.get("/jobs?limit=0").await;
    assert_problem(status, &p, 400, "/query/limit", "out_of_range");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn presets_are_those_of_the_command_line() {
    let s = start().await;
    let (status, presets) = s.get("/presets").await;
    assert_eq!(status, 200);
    assert_eq!(presets, tilth_json(&["presets", "--json"]));
    assert!(presets["robots"]["awd"]["mass_kg"].is_number());
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn wheel_curve_matches_tilth_wheel() {
    let s = start().await;
    let body = json!({"inputs": {"soil": "sandy_loam", "load_n": 1200, "slip_from": -0.2, "slip_to": 0.4, "slip_step": 0.1}});
    // No preference: synchronous, still recorded as a job.
    let (status, headers, results) = s.execute("wheel-curve", &body, None).await;
    assert_eq!(status, 200, "{results}");
    assert!(headers.get("preference-applied").is_none());
    let cli = tilth_json(&[
        "wheel",
        "--soil",
        "sandy_loam",
        "--load-n",
        "1200",
        "--slip=-0.2:0.4:0.1",
        "--json",
    ]);
    assert_eq!(results["curve"], cli);
    let job = headers["location"]
        .to_str()
        .unwrap()
        .trim_start_matches("/api/v1")
        .to_owned();
    let (status, info) = s.get(&job).await;
    assert_eq!((status, info["status"].as_str()), (200, Some("successful")));
    let (status, _, _) = s.execute("wheel-curve", &body, Some("respond-sync")).await;
    assert_eq!(status, 200);
    let (status, p) = s.get(&format!("{job}/series")).await;
    assert_eq!(status, 404, "{p}");
    let bad = json!({"inputs": {"soil": "sandy_loam", "slip_step": 0}});
    let (status, _, p) = s.execute("wheel-curve", &bad, None).await;
    assert_problem(status, &p, 400, "/inputs/slip_step", "out_of_range");
    let bad = json!({"inputs": {"soil": {"preset": "sandy_loam", "cohesion": 1}}});
    let (status, _, p) = s.execute("wheel-curve", &bad, None).await;
    assert_problem(status, &p, 400, "/inputs/soil/cohesion", "unknown_field");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn subscriber_hears_of_progress_and_success() {
    use axum::routing::post;
    let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel::<(String, Value)>();
    let app = axum::Router::new().route(
        "/hook/{which}",
        post(
            move |axum::extract::Path(which): axum::extract::Path<String>,
                  axum::Json(v): axum::Json<Value>| {
                let tx = tx.clone();
                async move {
                    let _ = tx.send((which, v));
                    "ok"
                }
            },
        ),
    );
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let hook = format!("http://{}/hook", listener.local_addr().unwrap());
    tokio::spawn(async move { axum::serve(listener, app).await });
    let s = start().await;
    let body = json!({
        "inputs": short_inputs(8.0, 5.0),
        "subscriber": {"successUri": format!("{hook}/success"), "inProgressUri": format!("{hook}/progress"), "failedUri": format!("{hook}/failed")},
        "response": "document"
    });
    let (status, _, info) = s.execute("simulate", &body, Some("respond-async")).await;
    assert_eq!(status, 201);
    let id = info["jobID"].as_str().unwrap().to_owned();
    let mut heard = Vec::new();
    while heard.iter().all(|(w, _): &(String, Value)| w != "success") {
        let got = tokio::time::timeout(T, rx.recv())
            .await
            .expect("a callback")
            .unwrap();
        heard.push(got);
    }
    assert_eq!(heard[0].0, "progress");
    assert_eq!(heard[0].1["status"], "running");
    let (_, success) = heard.last().unwrap();
    assert_eq!(success["jobID"], id.as_str());
    assert_eq!(success["status"], "successful");
    assert!(
        success["links"]
            .as_array()
            .unwrap()
            .iter()
            .any(|l| l["rel"] == "http://www.opengis.net/def/rel/ogc/1.0/results")
    );
    let bad = json!({"inputs": short_inputs(8.0, 6.0), "subscriber": {"successUri": "ftp://x"}});
    let (status, _, p) = s.execute("simulate", &bad, Some("respond-async")).await;
    assert_problem(status, &p, 400, "/subscriber/successUri", "unknown_value");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_input_is_a_problem_naming_the_field_never_a_500() {
    let s = start().await;
    let exec = "/processes/simulate/execution";
    let cases: Vec<(&str, u16, &str, &str)> = vec![
        (
            r#"{"inputs": {"scenario": "#,
            400,
            "/inputs/scenario",
            "invalid_json",
        ),
        (r#"{"inputs": {}} trailing"#, 400, "", "invalid_json"),
        (r#"{"inputs": []}"#, 400, "/inputs", "wrong_type"),
        (
            r#"{"inputs": {}, "extra": 1}"#,
            400,
            "/extra",
            "unknown_field",
        ),
        (
            r#"{"inputs": {}, "response": "stream"}"#,
            400,
            "/response",
            "unknown_value",
        ),
        (
            r#"{"inputs": {}, "subscriber": {"successUri": 3}}"#,
            400,
            "/subscriber/successUri",
            "wrong_type",
        ),
        (r#"{"inputs": {}}"#, 400, "/inputs/scenario", "required"),
        (
            r#"{"inputs": {"scenario": {"robot": "awd", "soil": "sandy_loam"}, "speed": 3}}"#,
            400,
            "/inputs/speed",
            "unknown_field",
        ),
        (
            r#"{"inputs": {"scenario": {"robot": "awd", "soil": "sandy_loam", "cycle": {"speed_kmh": "fast"}}}}"#,
            400,
            "/inputs/scenario/cycle/speed_kmh",
            "wrong_type",
        ),
        (
            r#"{"inputs": {"scenario": {"robot": {"preset": "awd", "mass_kg": -5}, "soil": "sandy_loam"}}}"#,
            400,
            "/inputs/scenario/robot/mass_kg",
            "out_of_range",
        ),
        (
            r#"{"inputs": {"scenario": {"robot": "awd", "soil": "sandy_loam", "robot_x": 1}}}"#,
            400,
            "/inputs/scenario/robot_x",
            "unknown_field",
        ),
        (
            r#"{"inputs": {"scenario": {"robot": "awd", "soil": "sandy_loam", "cycle": {"speed": 3}}}}"#,
            400,
            "/inputs/scenario/cycle/speed",
            "unknown_field",
        ),
        (
            r#"{"inputs": {"scenario": {"robot": "tank", "soil": "sandy_loam"}}}"#,
            400,
            "/inputs/scenario/robot",
            "unknown_value",
        ),
        (
            r#"{"inputs": {"scenario": {"robot": "awd", "soil": "sandy_loam"}, "target_depth_m": 3}}"#,
            400,
            "/inputs/target_depth_m",
            "out_of_range",
        ),
        (
            r#"{"inputs": {"scenario": {"robot": "awd", "soil": "sandy_loam"}, "p_gain": -1}}"#,
            400,
            "/inputs/p_gain",
            "out_of_range",
        ),
        (
            r#"{"inputs": {"scenario": {"robot": "awd", "soil": "sandy_loam"}, "output": {"channels": ["nope"]}}}"#,
            400,
            "/inputs/output/channels/0",
            "unknown_value",
        ),
    ];
    for (body, want, pointer, code) in cases {
        let (status, headers, p) = s.post_raw(exec, body, Some("respond-async")).await;
        assert_eq!(
            headers["content-type"], "application/problem+json",
            "{body}"
        );
        assert_problem(status, &p, want, pointer, code);
        let limit = &p["errors"][0]["limit"];
        if code == "out_of_range" {
            assert!(limit.is_object(), "{p}");
        }
    }
    // Not JSON at all.
    let r = s
        .http
        .post(format!("{}{exec}", s.base))
        .header("content-type", "text/plain")
        .body("x")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status().as_u16(), 415);
    assert_eq!(r.headers()["content-type"], "application/problem+json");
    // Unknown process and job, unknown path, wrong method.
    let (status, _, p) = s.execute("nope", &json!({"inputs": {}}), None).await;
    assert_eq!(status, 404);
    assert_eq!(
        p["type"],
        "http://www.opengis.net/def/exceptions/ogcapi-processes-1/1.0/no-such-process"
    );
    let (status, p) = s.get("/processes/nope").await;
    assert_eq!(
        (status, p["instance"].as_str()),
        (404, Some("/api/v1/processes/nope"))
    );
    assert_eq!(s.get("/jobs/nope").await.0, 404);
    assert_eq!(s.get("/jobs/nope/results").await.0, 404);
    let (status, p) = s.get("/nothing/here").await;
    assert_eq!((status, p["status"].as_u64()), (404, Some(404)));
    let r = s.http.put(format!("{}/jobs", s.base)).send().await.unwrap();
    assert_eq!(r.status().as_u16(), 405);
    assert_eq!(r.headers()["content-type"], "application/problem+json");
    // A study with a bad case names it.
    let (status, _, p) = s
        .execute("study", &json!({"inputs": {"grid": {"robots": ["awd"], "soils": ["sandy_loam"], "set_depths_m": [0.05], "speeds_kmh": [6, 99]}}}), None)
        .await;
    assert_eq!(status, 400, "{p}");
    assert!(
        p["errors"][0]["pointer"]
            .as_str()
            .unwrap()
            .starts_with("/inputs/grid/speeds_kmh/1"),
        "{p}"
    );
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_study_runs_its_cases_as_jobs_and_links_every_cell() {
    let s = start().await;
    let study = json!({"grid": {
        "robots": ["awd", "rwd2"], "soils": ["sandy_loam"], "set_depths_m": [0.05],
        "speeds_kmh": [6, 8], "overrides": {"cycle": {"distance_m": 5}}, "p_gain": 10
    }});
    // A study is asynchronous only: even a sync preference gets a job.
    let (status, headers, info) = s
        .execute("study", &json!({"inputs": study}), Some("respond-sync"))
        .await;
    assert_eq!(status, 201, "{info}");
    assert!(headers.get("preference-applied").is_none());
    let id = info["jobID"].as_str().unwrap().to_owned();
    let info = s.wait(&id, T).await;
    assert_eq!(info["status"], "successful", "{info}");
    let (_, results) = s.get(&format!("/jobs/{id}/results")).await;
    let report = &results["report"];
    assert_eq!(report["cases"], 4);
    assert_eq!(results["cases"].as_array().unwrap().len(), 4);
    assert_eq!(report["matrices"].as_array().unwrap().len(), 2);
    for m in results["cell_jobs"].as_array().unwrap() {
        for href in m["jobs"][0].as_array().unwrap() {
            let (status, case) = s
                .get(href.as_str().unwrap().trim_start_matches("/api/v1"))
                .await;
            assert_eq!(
                (status, case["processID"].as_str()),
                (200, Some("simulate"))
            );
            assert_eq!(case["status"], "successful");
        }
    }
    let case = &results["cases"][0];
    let (_, case_results) = s
        .get(&format!(
            "{}/results",
            case["job"].as_str().unwrap().trim_start_matches("/api/v1")
        ))
        .await;
    assert_eq!(case_results["result"]["outcome"], case["outcome"]);
    // The same case submitted on its own is answered by the study's job.
    let mut alone = json!({"scenario": {"robot": "awd", "soil": "sandy_loam", "implement": {"set_depth_m": 0.05},
                     "cycle": {"speed_kmh": 6, "distance_m": 5}}, "p_gain": 10, "output": {"series_interval_s": null}});
    let (status, _, info) = s
        .execute("simulate", &json!({"inputs": alone}), Some("respond-async"))
        .await;
    assert_eq!(status, 200, "{info}");
    let href = format!("/api/v1/jobs/{}", info["jobID"].as_str().unwrap());
    assert!(
        results["cases"]
            .as_array()
            .unwrap()
            .iter()
            .any(|c| c["job"] == href.as_str())
    );
    alone["p_gain"] = json!(11);
    assert_eq!(
        s.execute("simulate", &json!({"inputs": alone}), Some("respond-async"))
            .await
            .0,
        201
    );
    let (_, list) = s.get("/jobs?process=simulate").await;
    assert_eq!(list["jobs"].as_array().unwrap().len(), 5);
    // The same study again: the same job.
    let (status, _, again) = s
        .execute("study", &json!({"inputs": study}), Some("respond-async"))
        .await;
    assert_eq!((status, again["jobID"].as_str()), (200, Some(id.as_str())));
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn landing_conformance_processes_and_openapi() {
    let s = start().await;
    let (status, landing) = s.get("").await;
    assert_eq!(status, 200);
    let rels: Vec<&str> = landing["links"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l["rel"].as_str().unwrap())
        .collect();
    for r in [
        "self",
        "service-desc",
        "service-doc",
        "http://www.opengis.net/def/rel/ogc/1.0/conformance",
        "http://www.opengis.net/def/rel/ogc/1.0/processes",
        "http://www.opengis.net/def/rel/ogc/1.0/job-list",
    ] {
        assert!(rels.contains(&r), "{r}");
    }
    let (_, c) = s.get("/conformance").await;
    assert_eq!(c["conformsTo"].as_array().unwrap().len(), 7);
    let (_, list) = s.get("/processes").await;
    let ids: Vec<&str> = list["processes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["id"].as_str().unwrap())
        .collect();
    assert_eq!(ids, ["simulate", "study", "wheel-curve", "field-plan"]);
    let (_, study) = s.get("/processes/study").await;
    assert_eq!(
        study["jobControlOptions"],
        json!(["async-execute", "dismiss"])
    );
    let (_, sim) = s.get("/processes/simulate").await;
    assert_eq!(
        sim["jobControlOptions"],
        json!(["sync-execute", "async-execute", "dismiss"])
    );
    assert!(
        sim["inputs"]["scenario"]["schema"]["$defs"]["ScenarioSpec"].is_object(),
        "{}",
        sim["inputs"]["scenario"]
    );
    assert_eq!(sim["inputs"]["scenario"]["minOccurs"], 1);
    assert_eq!(sim["inputs"]["p_gain"]["minOccurs"], 0);
    assert_eq!(sim["version"], tilth::sim::request::MODEL_VERSION);
    let (status, doc) = s.get("/openapi.json").await;
    assert_eq!(status, 200);
    assert_eq!(doc["openapi"], "3.0.3");
    let r = s
        .http
        .get(format!("{}/docs/", s.root))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status().as_u16(), 200);
    assert!(
        r.text().await.unwrap().contains("swagger"),
        "offline Swagger UI"
    );
    for p in ["/healthz", "/readyz"] {
        assert_eq!(
            s.http
                .get(format!("{}{p}", s.root))
                .send()
                .await
                .unwrap()
                .status()
                .as_u16(),
            200
        );
    }
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_queue_answers_503_with_retry_after() {
    let s = start_with(tilth::jobs::Config {
        workers: 1,
        queue_capacity: 1,
        ..Default::default()
    })
    .await;
    let running = s.submit("simulate", long_inputs(3000.0)).await;
    // Wait for the worker to take it, so that the queue holds only what follows.
    loop {
        let (_, info) = s.get(&format!("/jobs/{running}")).await;
        if info["status"] == "running" {
            break;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let queued = s.submit("simulate", long_inputs(2999.0)).await;
    let (status, headers, p) = s
        .execute(
            "simulate",
            &json!({"inputs": long_inputs(2998.0)}),
            Some("respond-async"),
        )
        .await;
    assert_eq!(status, 503, "{p}");
    assert!(
        headers["retry-after"]
            .to_str()
            .unwrap()
            .parse::<u64>()
            .unwrap()
            >= 1
    );
    assert_eq!(headers["content-type"], "application/problem+json");
    for id in [running, queued] {
        s.delete(&format!("/jobs/{id}")).await;
    }
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_default_series_is_stored_in_under_300_kb() {
    let s = start().await;
    // The paper's slowest case, 100 m at 4 km/h (about 110 simulated seconds), with the default
    // 0.05 s series of every column.
    let id = s.submit("simulate", short_inputs(4.0, 100.0)).await;
    s.wait(&id, T).await;
    let (_, series) = s.get(&format!("/jobs/{id}/series")).await;
    let rows = series["rows"].as_u64().unwrap();
    let store = s.server.as_ref().unwrap().service.store().clone();
    let bytes = store.stored_bytes(&id).await.unwrap();
    let blob = store.series(&id).await.unwrap().unwrap();
    eprintln!(
        "stored per job: {bytes} bytes in all, series {} bytes for {rows} rows × {} columns ({:.1} bytes per value)",
        blob.data.len(),
        blob.columns.len(),
        blob.data.len() as f64 / (rows as f64 * blob.columns.len() as f64)
    );
    assert!(rows > 2000, "{rows}");
    assert!(bytes < 300_000, "{bytes} bytes");
    s.stop().await;
}

/// The paper's whole study through the service equals `tilth study --paper --json`: every
/// case (but its wall time) and the report. About two minutes on two cores: ignored by
/// `cargo test`, run by `.ci/run`.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore]
async fn the_papers_study_through_the_service_equals_tilth_study() {
    let s = start().await;
    let (status, _, info) = s
        .execute(
            "study",
            &json!({"inputs": {"paper": {}}}),
            Some("respond-async"),
        )
        .await;
    assert_eq!(status, 201, "{info}");
    let id = info["jobID"].as_str().unwrap().to_owned();
    let info = s.wait(&id, Duration::from_secs(900)).await;
    assert_eq!(info["status"], "successful", "{info}");
    let (_, service) = s.get(&format!("/jobs/{id}/results")).await;
    let cli = tilth_json(&["study", "--paper", "--json"]);
    assert_eq!(service["report"], cli["report"]);
    let strip = |c: &Value| {
        let mut c = c.clone();
        let m = c.as_object_mut().unwrap();
        m.remove("wall_time_s");
        m.remove("job");
        c
    };
    let cases = |v: &Value| {
        v["cases"]
            .as_array()
            .unwrap()
            .iter()
            .map(strip)
            .collect::<Vec<_>>()
    };
    assert_eq!(cases(&service), cases(&cli));
    s.stop().await;
}
