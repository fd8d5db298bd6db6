//! The model version pins the numbers: a change that alters any result must bump
//! `request::MODEL_VERSION` (results are cached per version), and this test fails until the
//! version and the pinned numbers below are updated together.

use serde_json::json;
use tilth::sim::request::{self, MODEL_VERSION, SimulateRequest};
use tilth::sim::{Outcome, Unobserved};

/// The model version the numbers below belong to.
const PINNED_VERSION: &str = "2026.12.6";

/// (case, Wh/km or, for a failure, its simulated time [s], mean tine depth [m]).
const PINNED: [(&str, f64, f64); 3] = [
    (
        "rwd2 clayey 0.074 m 8 km/h",
        634.7181902664705,
        0.10997687977437015,
    ),
    (
        "awd sandy 0.114 m 10 km/h trapezoid",
        644.9746895763661,
        0.145565785466359,
    ),
    ("fwd1 clayey 0.074 m 8 km/h", 80.37, 0.1086778489657122),
];

fn run(robot: &str, soil: &str, depth: f64, speed: f64, quadrature: &str) -> Outcome {
    let r = SimulateRequest::from_json(&json!({
        "scenario": {"robot": robot, "soil": soil, "implement": {"set_depth_m": depth},
                     "cycle": {"speed_kmh": speed, "distance_m": 25},
                     "numerics": {"quadrature": quadrature}},
        "p_gain": 10,
        "output": {"series_interval_s": null},
    }))
    .and_then(|r| r.validate())
    .unwrap();
    request::execute(&r, &mut Unobserved).unwrap().outcome
}

fn figures(o: &Outcome) -> (f64, f64) {
    let first = match &o.main_cycle {
        Some(c) => c.energy_consumption_wh_per_km,
        None => o.simulated_time_s,
    };
    (
        first,
        o.constant_speed.as_ref().map_or(0.0, |c| c.tine_depth_m),
    )
}

#[test]
fn results_change_only_with_the_model_version() {
    let now = [
        figures(&run("rwd2", "clayey_loam", 0.074, 8.0, "gauss_legendre")),
        figures(&run("awd", "sandy_loam", 0.114, 10.0, "trapezoid")),
        figures(&run("fwd1", "clayey_loam", 0.074, 8.0, "gauss_legendre")),
    ];
    let table: Vec<String> = PINNED
        .iter()
        .zip(&now)
        .map(|((name, _, _), (a, b))| format!("    (\"{name}\", {a:?}, {b:?}),"))
        .collect();
    let table = table.join("\n");
    assert_eq!(
        MODEL_VERSION, PINNED_VERSION,
        "the model version changed: pin its numbers,\nconst PINNED_VERSION: &str = \"{MODEL_VERSION}\";\n{table}"
    );
    for ((name, a, b), (x, y)) in PINNED.iter().zip(&now) {
        let close = |p: f64, q: f64| (p - q).abs() <= 1e-9 * p.abs().max(1e-12);
        assert!(
            close(*a, *x) && close(*b, *y),
            "{name}: results changed under model version {MODEL_VERSION} (pinned {a}, {b}; now {x}, {y}): bump request::MODEL_VERSION, then pin:\n{table}"
        );
    }
}
