//! The `field-plan` process on a real server (port 0, a real SQLite file): its simulations are
//! `simulate` jobs (deduplicated: a second plan with the same robot, soil and speeds runs none),
//! its plan is bit for bit what `field::plan` with the core gives, its errors name the field,
//! and an accepted plan finishes after a restart on the same database.

mod common;

use std::time::{Duration, Instant};

use serde_json::{Value, json};
use tilth::api::{ServeOptions, Server};
use tilth::field::{self, Execute, FieldPlan, FieldPlanRequest};
use tilth::sim::Flow;

use common::TestServer;

/// A 40 m × 60 m field in local metres, one headland pass, starting low so that it charges once
/// (by swap: short); six short simulations.
fn rectangle(width_m: f64) -> Value {
    json!({
        "boundary": {"type": "Polygon",
                     "coordinates": [[[0, 0], [width_m, 0], [width_m, 60], [0, 60], [0, 0]]]},
        "crs": "local_m",
        "scenario": {"robot": "awd", "soil": "clayey_loam"},
        "target_depth_m": 0.1,
        "speed_kmh": 8,
        "headland_passes": 1,
        "start_state_of_charge": 0.25,
        "charging": {"swap_time_min": 5}
    })
}

fn direct_plan(inputs: &Value) -> FieldPlan {
    let valid = FieldPlanRequest::from_json(inputs)
        .unwrap()
        .validate()
        .unwrap();
    field::plan(&valid, &mut Execute, &mut |_| Flow::Continue).unwrap()
}

/// Every simulate job of the server (newest first).
async fn simulate_jobs(s: &TestServer) -> Vec<Value> {
    let (status, list) = s.get("/jobs?process=simulate&limit=1000").await;
    assert_eq!(status, 200, "{list}");
    list["jobs"].as_array().unwrap().clone()
}

async fn results(s: &TestServer, id: &str) -> Value {
    let (status, doc) = s.get(&format!("/jobs/{id}/results")).await;
    assert_eq!(status, 200, "{doc}");
    doc
}

/// The hrefs of a job's status links.
async fn info_links(s: &TestServer, id: &str) -> Vec<String> {
    let (_, info) = s.get(&format!("/jobs/{id}")).await;
    info["links"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l["href"].as_str().unwrap().to_owned())
        .collect()
}

/// A job's plot as text, with the status it must answer (SVG when 200).
async fn plot(s: &TestServer, id: &str, name: &str, want: u16) -> String {
    let (status, ct, body) = s.get_text(&format!("/jobs/{id}/plots/{name}.svg")).await;
    assert_eq!(status, want, "{body}");
    if want == 200 {
        assert_eq!(ct, "image/svg+xml");
    }
    body
}

fn count(doc: &roxmltree::Document, tag: &str) -> usize {
    doc.descendants()
        .filter(|n| n.tag_name().name() == tag)
        .count()
}

fn texts(doc: &roxmltree::Document) -> String {
    doc.descendants()
        .filter(|n| n.tag_name().name() == "text")
        .filter_map(|n| n.text())
        .collect::<Vec<_>>()
        .join(" | ")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_field_plan_job_is_the_planners_plan_and_a_second_runs_no_simulation() {
    let s = common::start().await;
    let (status, d) = s.get("/processes/field-plan").await;
    assert_eq!(status, 200, "{d}");
    let options = &d["jobControlOptions"];
    assert!(
        options
            .as_array()
            .unwrap()
            .contains(&json!("async-execute"))
            && !options.as_array().unwrap().contains(&json!("sync-execute")),
        "{options}"
    );
    assert!(d["inputs"]["boundary"]["schema"].is_object());
    assert!(d["outputs"]["summary"]["schema"].is_object());

    let inputs = rectangle(40.0);
    let id = s.submit("field-plan", inputs.clone()).await;
    let info = s.wait(&id, Duration::from_secs(300)).await;
    assert_eq!(info["status"], "successful", "{info}");
    let doc = results(&s, &id).await;
    let got: FieldPlan = serde_json::from_value(doc.clone()).unwrap();
    let want = direct_plan(&inputs);
    // Bit-identical: the same simulations, through the store and back.
    assert_eq!(got, want);
    assert!(got.summary.charges >= 1, "{:?}", got.summary);

    // Six simulations (3 modes × long and short), each a simulate job linked from the result.
    let sims = simulate_jobs(&s).await;
    assert_eq!(sims.len(), 6, "{sims:?}");
    assert!(sims.iter().all(|j| j["status"] == "successful"));
    let linked = doc["simulations"].as_array().unwrap();
    assert_eq!(linked.len(), 6, "{doc}");
    for j in &sims {
        let href = format!("/api/v1/jobs/{}", j["jobID"].as_str().unwrap());
        assert!(
            linked.iter().any(|l| l["job"] == href),
            "{href} not in {linked:?}"
        );
    }
    let hashes: Vec<&Value> = linked.iter().map(|l| &l["request_hash"]).collect();
    for h in &want.costs.working.request_hashes {
        assert!(hashes.contains(&&json!(h)), "{h} not linked");
    }

    // The same request answers with the same job.
    let (status, _, again) = s
        .execute(
            "field-plan",
            &json!({"inputs": inputs}),
            Some("respond-async"),
        )
        .await;
    assert_eq!(status, 200, "{again}");
    assert_eq!(again["jobID"], json!(id));

    // The map is linked from the status and drawn; a plan at one speed has no trade-off.
    let links = info_links(&s, &id).await;
    assert!(
        links.contains(&format!("/api/v1/jobs/{id}/plots/field_map.svg")),
        "{links:?}"
    );
    assert!(
        !links.iter().any(|l| l.contains("speed_tradeoff")),
        "{links:?}"
    );
    let svg = plot(&s, &id, "field_map", 200).await;
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let legs = got
        .geojson
        .features
        .iter()
        .filter(|f| f.properties.kind != tilth::field::plan::LegKind::Charge)
        .count();
    assert!(
        count(&doc, "polyline") > legs,
        "a polyline per leg and the boundary"
    );
    let t = texts(&doc);
    for want in [
        "state of",
        "x east [m]",
        "depot (",
        "left for the depot to charge",
    ] {
        assert!(t.contains(want), "no {want:?} in {t}");
    }
    let notice = plot(&s, &id, "speed_tradeoff", 404).await;
    let notice: Value = serde_json::from_str(&notice).unwrap();
    assert_eq!(notice["type"], "https://tilth.dev/problems/nothing-to-plot");
    assert!(
        notice["detail"].as_str().unwrap().contains("\"auto\""),
        "{notice}"
    );

    // Another field, same robot, soil and speed (asked as "auto" over one speed): a new plan,
    // no new simulation.
    let mut wider = rectangle(50.0);
    wider["speed_kmh"] = json!("auto");
    wider["speed_search"] = json!({"min_kmh": 8, "max_kmh": 8, "step_kmh": 1});
    let started = Instant::now();
    let id2 = s.submit("field-plan", wider.clone()).await;
    let info = s.wait(&id2, Duration::from_secs(60)).await;
    let cached_s = started.elapsed().as_secs_f64();
    assert_eq!(info["status"], "successful", "{info}");
    assert_ne!(id2, id);
    assert_eq!(simulate_jobs(&s).await.len(), 6, "no new simulate job");
    let got2: FieldPlan = serde_json::from_value(results(&s, &id2).await).unwrap();
    assert_eq!(got2, direct_plan(&wider));
    assert!(got2.summary.field_area_ha > got.summary.field_area_ha);
    assert_eq!(got2.speed_tradeoff.len(), 1);
    let links = info_links(&s, &id2).await;
    assert!(
        links.contains(&format!("/api/v1/jobs/{id2}/plots/speed_tradeoff.svg")),
        "{links:?}"
    );
    let svg = plot(&s, &id2, "speed_tradeoff", 200).await;
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let t = texts(&doc);
    for want in [
        "total energy [kWh]",
        "finish [h]",
        "working speed [km/h]",
        "chosen (8 km/h)",
    ] {
        assert!(t.contains(want), "no {want:?} in {t}");
    }
    assert!(count(&doc, "circle") >= 2, "a point per panel");
    println!("a fully cached field-plan job: {cached_s:.3} s from submission to success");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn field_plan_errors_name_the_field_under_inputs() {
    let s = common::start().await;
    let mut inputs = rectangle(40.0);
    // A bow tie: the ring crosses itself.
    inputs["boundary"]["coordinates"] = json!([[[0, 0], [40, 60], [40, 0], [0, 60], [0, 0]]]);
    inputs["reserve_state_of_charge"] = json!(2);
    let (status, _, body) = s
        .execute(
            "field-plan",
            &json!({"inputs": inputs}),
            Some("respond-async"),
        )
        .await;
    assert_eq!(status, 400, "{body}");
    let pointers: Vec<&str> = body["errors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["pointer"].as_str().unwrap())
        .collect();
    assert!(
        pointers
            .iter()
            .any(|p| p.starts_with("/inputs/boundary/coordinates/0")),
        "{body}"
    );
    assert!(
        pointers.contains(&"/inputs/reserve_state_of_charge"),
        "{body}"
    );
    assert!(simulate_jobs(&s).await.is_empty(), "nothing was submitted");
    // An unknown field is named too.
    let mut inputs = rectangle(40.0);
    inputs["robots_count"] = json!(2);
    let (status, _, body) = s
        .execute(
            "field-plan",
            &json!({"inputs": inputs}),
            Some("respond-async"),
        )
        .await;
    common::assert_problem(status, &body, 400, "/inputs/robots_count", "unknown_field");
    s.stop().await;
}

/// The server stopped and started again on the same database file.
async fn restart(mut s: TestServer) -> TestServer {
    if let Some(server) = s.server.take() {
        server.stop(Duration::from_secs(3)).await;
    }
    let server = Server::start(ServeOptions {
        addr: "127.0.0.1:0".into(),
        db: s.dir.path().join("tilth.db"),
        jobs: tilth::jobs::Config::default(),
        security: tilth::api::security::SecurityConfig::default(),
    })
    .await
    .unwrap();
    s.root = format!("http://{}", server.addr);
    s.base = format!("{}/api/v1", s.root);
    s.server = Some(server);
    s
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_accepted_field_plan_finishes_after_a_restart() {
    let s = common::start().await;
    let inputs = rectangle(40.0);
    let id = s.submit("field-plan", inputs.clone()).await;
    // Wait until its first round is under way, then stop the server mid-plan.
    let start = Instant::now();
    while simulate_jobs(&s).await.is_empty() {
        assert!(start.elapsed() < Duration::from_secs(30), "no simulate job");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let (_, info) = s.get(&format!("/jobs/{id}")).await;
    assert!(
        ["accepted", "running"].contains(&info["status"].as_str().unwrap()),
        "{info}"
    );
    let s = restart(s).await;
    let info = s.wait(&id, Duration::from_secs(300)).await;
    assert_eq!(info["status"], "successful", "{info}");
    let got: FieldPlan = serde_json::from_value(results(&s, &id).await).unwrap();
    assert_eq!(got, direct_plan(&inputs));
    // Each simulation ran once: the resumed plan found the jobs it had.
    let sims = simulate_jobs(&s).await;
    let mut keys: Vec<String> = Vec::new();
    for j in &sims {
        let doc = results(&s, j["jobID"].as_str().unwrap()).await;
        keys.push(
            doc["result"]["provenance"]["request_hash"]
                .as_str()
                .unwrap()
                .to_owned(),
        );
    }
    keys.sort();
    keys.dedup();
    assert_eq!(keys.len(), 6, "{sims:?}");
    assert_eq!(sims.len(), 6, "no simulation ran twice: {sims:?}");
    s.stop().await;
}
