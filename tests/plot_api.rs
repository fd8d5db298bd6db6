//! The plots over HTTP, against a real server on an ephemeral port with a real SQLite file:
//! every plot a job's `statusInfo` links to is served as SVG that parses and holds the job's
//! series (one polyline per line with one point per stored sample); a comparison overlays one
//! line per job, labelled; a running study's matrix is drawn from its finished cases; every
//! mistake is a problem naming the parameter. Also: the dashboard is served at `/`.

mod common;

use std::time::Duration;

use common::svg::{Svg, read};
use common::{TestServer, assert_problem, short_inputs};
use serde_json::{Value, json};
use tilth::plots::MAX_LINE_POINTS;

const WAIT: Duration = Duration::from_secs(120);

async fn svg(s: &TestServer, path: &str) -> Svg {
    let (status, ct, body) = s.get_path(path).await;
    assert_eq!(status, 200, "{path}: {body}");
    assert_eq!(ct, "image/svg+xml", "{path}");
    read(&body)
}

fn plot_links(info: &Value) -> Vec<String> {
    info["links"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|l| l["rel"] == "plot")
        .map(|l| {
            assert_eq!(l["type"], "image/svg+xml", "{l}");
            l["href"].as_str().unwrap().to_owned()
        })
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_linked_plot_of_a_simulation_is_svg_holding_its_series() {
    let s = common::start().await;
    let id = s.submit("simulate", short_inputs(6.0, 10.0)).await;
    let info = s.wait(&id, WAIT).await;
    assert_eq!(info["status"], "successful", "{info}");
    let (_, series) = s.get(&format!("/jobs/{id}/series")).await;
    let rows = series["rows"].as_u64().unwrap() as usize;
    assert!(rows > 10, "{rows} rows");

    let links = plot_links(&info);
    let names: Vec<&str> = links
        .iter()
        .map(|h| h.rsplit('/').next().unwrap().trim_end_matches(".svg"))
        .collect();
    assert_eq!(
        names,
        [
            "speed",
            "slip",
            "longitudinal_force",
            "sinkage",
            "motor_power",
            "battery",
            "draft",
            "tines",
            "losses"
        ]
    );
    // Lines per plot: speed (reference, robot), three axles, two motors (AWD), SOC + power,
    // hook draft, each of the paper harrow's tine rows twice (force, depth).
    let tine_rows = series["columns"]
        .as_object()
        .unwrap()
        .keys()
        .filter(|k| k.starts_with("tine_row_") && k.ends_with("_depth_m"))
        .count();
    assert!(tine_rows >= 1);
    let lines = [2, 3, 3, 3, 2, 2, 1, 2 * tine_rows];
    for (href, want) in links.iter().zip(lines) {
        let plot = svg(&s, href).await;
        assert_eq!(plot.polylines.len(), want, "{href}");
        for (_, n) in &plot.polylines {
            assert_eq!(*n, rows.min(MAX_LINE_POINTS), "{href}: a point per sample");
        }
    }
    let speed = svg(&s, &links[0]).await;
    assert!(speed.has_text("speed [km/h]") && speed.has_text("time [s]"));
    assert!(speed.has_text("robot") && speed.has_text("reference"));
    let losses = svg(&s, &links[8]).await;
    assert!(losses.has_text("robot tires"), "{:?}", losses.texts);

    // A study's plot of a simulation, an unknown plot, a path without .svg: 404 problems.
    for (path, needle) in [
        ("success_matrix.svg", "drawn from a study job"),
        ("nope.svg", "known plots: speed"),
        ("speed", "served as SVG"),
    ] {
        let (status, ct, body) = s.get_path(&format!("/api/v1/jobs/{id}/plots/{path}")).await;
        assert_eq!(status, 404, "{path}: {body}");
        assert_eq!(ct, "application/problem+json");
        assert!(body.contains(needle), "{path}: {body}");
    }
    let (status, _, _) = s.get_path("/api/v1/jobs/no-such-job/plots/speed.svg").await;
    assert_eq!(status, 404);

    // The catalog lists the plots and the channels.
    let (status, catalog) = s.get("/plots").await;
    assert_eq!(status, 200);
    assert!(catalog["plots"].as_array().unwrap().len() >= 12);
    assert!(
        catalog["channels"]
            .as_array()
            .unwrap()
            .iter()
            .any(|c| c["name"] == "speed_kmh")
    );
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_comparison_overlays_a_channel_of_each_job_and_names_its_mistakes() {
    let s = common::start().await;
    let a = s.submit("simulate", short_inputs(4.0, 10.0)).await;
    let b = s.submit("simulate", short_inputs(7.0, 10.0)).await;
    let wheel = s
        .submit("wheel-curve", json!({"soil": "clayey_loam"}))
        .await;
    for id in [&a, &b, &wheel] {
        assert_eq!(s.wait(id, WAIT).await["status"], "successful");
    }
    let plot = svg(
        &s,
        &format!("/api/v1/plots/compare.svg?jobs={a},{b}&channel=speed_kmh"),
    )
    .await;
    assert_eq!(plot.polylines.len(), 2);
    assert_ne!(plot.polylines[0].0, plot.polylines[1].0, "a colour per job");
    assert!(
        plot.has_text(&format!("{}: AWD, 4 km/h", &a[..8])),
        "{:?}",
        plot.texts
    );
    assert!(plot.has_text(&format!("{}: AWD, 7 km/h", &b[..8])));
    assert!(plot.has_text("speed_kmh [km/h]"), "{:?}", plot.texts);

    let mistakes = [
        ("channel=speed_kmh".to_owned(), "/query/jobs", "required"),
        (format!("jobs={a}"), "/query/channel", "required"),
        (
            format!("jobs={a}&channel=speed"),
            "/query/channel",
            "unknown_value",
        ),
        (
            format!("jobs={a},{wheel}&channel=speed_kmh"),
            "/query/jobs/1",
            "unknown_value",
        ),
        (
            format!("jobs={}&channel=speed_kmh", vec![a.as_str(); 13].join(",")),
            "/query/jobs",
            "too_large",
        ),
    ];
    for (q, pointer, code) in mistakes {
        let (status, body) = s.get(&format!("/plots/compare.svg?{q}")).await;
        let want = if code == "too_large" { 422 } else { 400 };
        assert_problem(status, &body, want, pointer, code);
    }
    // A job that does not exist is not found, and the parameter that named it is pointed at.
    let (status, body) = s
        .get(&format!(
            "/plots/compare.svg?jobs={a},nope&channel=speed_kmh"
        ))
        .await;
    assert_problem(status, &body, 404, "/query/jobs/1", "unknown_value");

    // The wheel rig: its own plot, and several rigs compared (curves per soil).
    let sandy = s.submit("wheel-curve", json!({"soil": "sandy_loam"})).await;
    assert_eq!(s.wait(&sandy, WAIT).await["status"], "successful");
    let one = svg(&s, &format!("/api/v1/jobs/{wheel}/plots/wheel_curve.svg")).await;
    assert_eq!(one.polylines.len(), 3, "force, torque, sinkage");
    let two = svg(
        &s,
        &format!("/api/v1/plots/compare.svg?jobs={wheel},{sandy}"),
    )
    .await;
    assert_eq!(two.polylines.len(), 6);
    assert!(two.has_text_containing("clayey loam") && two.has_text_containing("sandy loam"));
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_running_study_draws_its_finished_cases_and_a_finished_one_all() {
    // One worker: the quick case finishes while the long one runs.
    let s = common::start_with(tilth::jobs::Config {
        workers: 1,
        ..tilth::jobs::Config::default()
    })
    .await;
    let mut long = short_inputs(4.0, 3000.0);
    long["output"] = json!({"series_interval_s": null});
    let study = s
        .submit("study", json!({"cases": [short_inputs(6.0, 10.0), long]}))
        .await;
    let matrix = format!("/api/v1/jobs/{study}/plots/success_matrix.svg");
    let start = std::time::Instant::now();
    let partial = loop {
        let (status, info) = s.get(&format!("/jobs/{study}")).await;
        assert_eq!(status, 200);
        assert_ne!(info["status"], "successful", "the long case ended too soon");
        assert!(
            plot_links(&info)
                .iter()
                .any(|h| h.ends_with("success_matrix.svg"))
        );
        let (status, _, body) = s.get_path(&matrix).await;
        if status == 200 && body.contains("1 of 1 cases successful") {
            break read(&body);
        }
        assert!(start.elapsed() < WAIT, "{status}: {body}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    };
    assert!(partial.has_text("AWD on sandy loam"), "{:?}", partial.texts);
    let r = s
        .http
        .get(format!("{}{matrix}", s.root))
        .send()
        .await
        .unwrap();
    assert_eq!(
        r.headers()["cache-control"],
        "no-store",
        "a running study's plot must not be cached"
    );
    let (status, _) = s.delete(&format!("/jobs/{study}")).await;
    assert_eq!(status, 200);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_finished_study_draws_its_matrix_and_box_plots() {
    let s = common::start().await;
    let study = s
        .submit(
            "study",
            json!({"grid": {"robots": ["awd", "fwd1"], "soils": ["sandy_loam"],
                            "set_depths_m": [0.05], "speeds_kmh": [4, 6],
                            "overrides": {"cycle": {"distance_m": 10}}, "p_gain": 10}}),
        )
        .await;
    let info = s.wait(&study, WAIT).await;
    assert_eq!(info["status"], "successful", "{info}");
    let (_, results) = s.get(&format!("/jobs/{study}/results")).await;
    let successes = results["report"]["successes"].as_u64().unwrap();
    let links = plot_links(&info);
    assert_eq!(links.len(), 2, "{links:?}");
    let matrix = svg(&s, &links[0]).await;
    assert!(
        matrix.has_text_containing(&format!("{successes} of 4 cases successful")),
        "{:?}",
        matrix.texts
    );
    assert!(matrix.has_text("AWD on sandy loam") && matrix.has_text("FWD1 on sandy loam"));
    let boxes = svg(&s, &links[1]).await;
    assert!(boxes.has_text_containing("Wh/km"), "{:?}", boxes.texts);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_dashboard_is_served_at_the_root_under_its_policy() {
    let s = common::start().await;
    let r = s.http.get(format!("{}/", s.root)).send().await.unwrap();
    assert_eq!(r.status(), 200);
    let csp = r.headers()["content-security-policy"]
        .to_str()
        .unwrap()
        .to_owned();
    assert_eq!(csp, tilth::dashboard::CONTENT_SECURITY_POLICY);
    assert!(r.text().await.unwrap().contains("<script type=\"module\""));
    let (status, ct, body) = s.get_path("/app.js").await;
    assert_eq!(
        (status, ct.as_str()),
        (200, "text/javascript; charset=utf-8")
    );
    assert!(body.contains("import"));
    let (status, ct, body) = s.get_path("/nothing.js").await;
    assert_eq!(status, 404, "{body}");
    assert_eq!(ct, "application/problem+json");
    s.stop().await;
}
