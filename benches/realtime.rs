//! Real-time factor (simulated seconds per wall second, one thread) of the heaviest paper case:
//! AWD on clayey loam, set depth 0.114 m, 10 km/h. `cargo bench --bench realtime`.

use std::time::Instant;

use serde_json::json;
use tilth::sim::Unobserved;
use tilth::sim::request::{self, SimulateRequest};

fn main() {
    let repeats = 5;
    println!("AWD, clayey loam, set depth 0.114 m, 10 km/h; best of {repeats} runs, one thread");
    println!(
        "{:<16} {:<8} {:>12} {:>10} {:>10} {:>12}",
        "quadrature", "series", "simulated s", "wall s", "RTF", "µs per step"
    );
    for quadrature in ["trapezoid", "gauss_legendre"] {
        for series in [false, true] {
            let r = SimulateRequest::from_json(&json!({
                "scenario": {
                    "robot": "awd", "soil": "clayey_loam",
                    "implement": {"set_depth_m": 0.114}, "cycle": {"speed_kmh": 10},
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
                "{:<16} {:<8} {:>12.2} {:>10.4} {:>10.0} {:>12.3}",
                quadrature,
                if series { "0.05 s" } else { "off" },
                simulated,
                best,
                simulated / best,
                best / steps * 1e6
            );
        }
    }
}
