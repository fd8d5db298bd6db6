//! tilth's own regression pin of the paper's 120-case study (ignored by `cargo test`):
//! every case's success flag, Wh/km within 0.01 %, calibrated gain within 10 % and actual tine
//! depth within 2 mm against `tests/data/paper_wh_per_km.json`, which tilth itself wrote.
//!
//! Check: `cargo test --test pinned_study -- --ignored`
//! Rewrite the pin after a deliberate model change (and bump MODEL_VERSION):
//! `TILTH_WRITE_PIN=1 cargo test --test pinned_study -- --ignored`

use std::sync::atomic::AtomicBool;

use serde::{Deserialize, Serialize};
use tilth::study::{self, paper};

const PIN: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/paper_wh_per_km.json"
);
const WH_PER_KM_RELATIVE: f64 = 1e-4;
const GAIN_RELATIVE: f64 = 0.1;
const DEPTH_M: f64 = 0.002;

#[derive(Debug, Serialize, Deserialize)]
struct Pinned {
    robot: String,
    soil: String,
    target_depth_m: f64,
    speed_kmh: f64,
    success: bool,
    wh_per_km: Option<f64>,
    p_gain: f64,
    /// Actual average tine depth over the constant-speed section.
    tine_depth_m: Option<f64>,
}

fn run_paper_study() -> Vec<Pinned> {
    let cases = study::expand(&paper::study()).expect("the paper study is valid");
    let results = study::run(&cases, &|_, _| {}, &AtomicBool::new(false))
        .expect("runs")
        .results;
    results
        .into_iter()
        .map(|r| Pinned {
            target_depth_m: r.target_depth_m.expect("the paper's cases are calibrated"),
            speed_kmh: r.target_speed_kmh,
            success: r.outcome.success,
            wh_per_km: r.outcome.energy_consumption_wh_per_km(),
            p_gain: r.outcome.p_gain,
            tine_depth_m: r.outcome.constant_speed.as_ref().map(|c| c.tine_depth_m),
            robot: r.robot,
            soil: r.soil,
        })
        .collect()
}

#[test]
#[ignore = "runs the whole 120-case study; cargo test --test pinned_study -- --ignored"]
fn paper_study_matches_the_pin() {
    let got = run_paper_study();
    if std::env::var_os("TILTH_WRITE_PIN").is_some() {
        let text = serde_json::to_string_pretty(&got).expect("serialises");
        std::fs::write(PIN, text + "\n").expect("the pin can be written");
        return;
    }
    let pinned: Vec<Pinned> =
        serde_json::from_str(&std::fs::read_to_string(PIN).expect("the pin exists"))
            .expect("the pin parses");
    assert_eq!(got.len(), pinned.len());
    let mut worst: f64 = 0.0;
    for (g, p) in got.iter().zip(&pinned) {
        let name = format!(
            "{} {} {} m {} km/h",
            p.robot, p.soil, p.target_depth_m, p.speed_kmh
        );
        assert_eq!(
            (&g.robot, &g.soil, g.target_depth_m, g.speed_kmh),
            (&p.robot, &p.soil, p.target_depth_m, p.speed_kmh),
            "case order"
        );
        assert_eq!(g.success, p.success, "{name}: success");
        match (g.wh_per_km, p.wh_per_km) {
            (Some(a), Some(b)) => {
                let relative = (a / b - 1.0).abs();
                worst = worst.max(relative);
                assert!(relative <= WH_PER_KM_RELATIVE, "{name}: {a} Wh/km vs {b}");
            }
            (a, b) => assert_eq!(a.is_some(), b.is_some(), "{name}: Wh/km {a:?} vs {b:?}"),
        }
        assert!(
            (g.p_gain / p.p_gain - 1.0).abs() <= GAIN_RELATIVE,
            "{name}: gain {} vs {}",
            g.p_gain,
            p.p_gain
        );
        if let (Some(a), Some(b)) = (g.tine_depth_m, p.tine_depth_m) {
            assert!((a - b).abs() <= DEPTH_M, "{name}: depth {a} vs {b}");
        }
    }
    println!("worst Wh/km difference {:.2e}", worst);
}
