//! Steps per second and real-time factor (simulated seconds per wall second, one thread) of the
//! paper's heaviest case (AWD, clayey loam, 15 cm actual depth = set depth 0.114 m, 10 km/h) and
//! its lightest (RWD1, sandy loam, 5 cm actual depth = set depth 0.0216 m, 4 km/h), with both
//! contact rules. `cargo bench --bench realtime [-- heavy|light [gauss_legendre|trapezoid]]`
//! runs only the cases named (for a profiler).

use std::time::Instant;

use serde_json::json;
use tilth::sim::Unobserved;
use tilth::sim::request::{self, SimulateRequest};

struct Case {
    name: &'static str,
    robot: &'static str,
    soil: &'static str,
    set_depth_m: f64,
    speed_kmh: f64,
}

const CASES: [Case; 2] = [
    Case {
        name: "heavy",
        robot: "awd",
        soil: "clayey_loam",
        set_depth_m: 0.114,
        speed_kmh: 10.0,
    },
    Case {
        name: "light",
        robot: "rwd1",
        soil: "sandy_loam",
        set_depth_m: 0.0216,
        speed_kmh: 4.0,
    },
];

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    let only_case = args.first().cloned();
    let only_rule = args.get(1).cloned();
    let repeats = if only_case.is_some() { 1 } else { 5 };
    println!("best of {repeats} runs, one thread");
    println!(
        "{:<6} {:<30} {:<16} {:<8} {:>11} {:>8} {:>11} {:>7} {:>9}",
        "case", "", "quadrature", "series", "simulated s", "wall s", "steps/s", "RTF", "µs/step"
    );
    for case in &CASES {
        if only_case.as_ref().is_some_and(|c| c != case.name) {
            continue;
        }
        for quadrature in ["gauss_legendre", "trapezoid"] {
            if only_rule.as_ref().is_some_and(|r| r != quadrature) {
                continue;
            }
            for series in [false, true] {
                if only_case.is_some() && series {
                    continue;
                }
                let r = SimulateRequest::from_json(&json!({
                    "scenario": {
                        "robot": case.robot, "soil": case.soil,
                        "implement": {"set_depth_m": case.set_depth_m},
                        "cycle": {"speed_kmh": case.speed_kmh},
                        "numerics": {"quadrature": quadrature},
                    },
                    "p_gain": 10,
                    "output": {"series_interval_s": if series { json!(0.05) } else { json!(null) }},
                }))
                .and_then(|r| r.validate())
                .unwrap();
                let mut best = f64::INFINITY;
                let mut simulated = 0.0;
                for _ in 0..repeats {
                    let t = Instant::now();
                    let o = request::execute(&r, &mut Unobserved).unwrap().outcome;
                    best = best.min(t.elapsed().as_secs_f64());
                    simulated = o.simulated_time_s;
                }
                let steps = simulated / r.scenario().numerics.time_step_s;
                println!(
                    "{:<6} {:<30} {:<16} {:<8} {:>11.2} {:>8.4} {:>11.0} {:>7.0} {:>9.3}",
                    case.name,
                    format!(
                        "{} {} {} m {} km/h",
                        case.robot, case.soil, case.set_depth_m, case.speed_kmh
                    ),
                    quadrature,
                    if series { "0.05 s" } else { "off" },
                    simulated,
                    best,
                    steps / best,
                    simulated / best,
                    best / steps * 1e6
                );
            }
        }
    }
}
