//! Planning time of whole-field plans. `cargo bench --bench field`.
//!
//! 1. A 50 ha field (an L of 1000 m × 600 m less a 400 m × 250 m corner, so rows come in
//!    pieces), 3 robots, AWD on clayey loam at 10 cm and 8 km/h, swath angle `auto`: without a
//!    cache (the six simulations run) and with a warm memoizing simulator (geometry, route and
//!    timelines only).
//! 2. 100 rectangular fields of 1 to 100 ha (aspect ratios 1:1 to 1:4), 1 robot, with the warm
//!    cache, angle `auto` and fixed.

use std::time::Instant;

use serde_json::{Value, json};
use tilth::field::{self, Execute, FieldPlanRequest, Memoized};
use tilth::sim::Flow;

fn request(ring: Value, robots: u32, angle: Value) -> FieldPlanRequest {
    FieldPlanRequest::from_json(&json!({
        "boundary": {"type": "Polygon", "coordinates": [ring]},
        "crs": "local_m",
        "scenario": {"robot": "awd", "soil": "clayey_loam"},
        "target_depth_m": 0.1,
        "speed_kmh": 8,
        "swath_angle_deg": angle,
        "robots": robots,
    }))
    .unwrap()
}

fn rect(w: f64, h: f64) -> Value {
    json!([[0, 0], [w, 0], [w, h], [0, h], [0, 0]])
}

fn main() {
    let l_field = json!([
        [0, 0],
        [1000, 0],
        [1000, 350],
        [600, 350],
        [600, 600],
        [0, 600],
        [0, 0]
    ]);
    let r = request(l_field, 3, json!("auto"));
    let v = r.validate().unwrap();
    let mut memo = Memoized::new(Execute);
    let t = Instant::now();
    let p = field::plan(&v, &mut memo, &mut |_| Flow::Continue).unwrap();
    let cold = t.elapsed().as_secs_f64();
    let s = &p.summary;
    println!(
        "50 ha L field ({:.1} ha), 3 robots: {} swaths, {} turns, {} charges, {:.1} kWh, finish {:.1} h",
        s.field_area_ha, s.swaths, s.turns, s.charges, s.energy.total_kwh, s.finish_h
    );
    println!("  without cache (6 simulations): {cold:.3} s");
    let repeats = 3;
    let mut best = f64::INFINITY;
    for _ in 0..repeats {
        let t = Instant::now();
        field::plan(&v, &mut memo, &mut |_| Flow::Continue).unwrap();
        best = best.min(t.elapsed().as_secs_f64());
    }
    println!(
        "  with a warm memoizing simulator: {best:.3} s (best of {repeats}; {} hits, {} misses)",
        memo.hits, memo.misses
    );
    for (label, angle) in [("angle auto", json!("auto")), ("angle 0°", json!(0))] {
        let t = Instant::now();
        let mut area = 0.0;
        let mut slowest = (0.0, 0.0);
        for i in 0..100 {
            let ha = 1.0 + 99.0 * i as f64 / 99.0;
            let aspect = 1.0 + 3.0 * ((i * 37) % 100) as f64 / 99.0;
            let w = (ha * 1e4 / aspect).sqrt();
            let r = request(rect(w, w * aspect), 1, angle.clone());
            let v = r.validate().unwrap();
            let t1 = Instant::now();
            let p = field::plan(&v, &mut memo, &mut |_| Flow::Continue).unwrap();
            let dt = t1.elapsed().as_secs_f64();
            if dt > slowest.0 {
                slowest = (dt, ha);
            }
            area += p.summary.field_area_ha;
        }
        let all = t.elapsed().as_secs_f64();
        println!(
            "100 fields of 1–100 ha ({area:.0} ha), {label}, warm cache: {all:.2} s in all, {:.3} s per field, slowest {:.3} s ({:.0} ha)",
            all / 100.0,
            slowest.0,
            slowest.1
        );
    }
}
