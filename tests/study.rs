//! The paper's study (VALIDATION.md): the success-matrix cells that decide it, calibration, and
//! (ignored by default, run by .ci/run) the whole 120-case study against every published figure.

use std::sync::atomic::AtomicBool;

use serde_json::json;
use tilth::sim::calibrate::DEPTH_TOLERANCE_M;
use tilth::sim::request::{self, SimulateRequest};
use tilth::sim::{FailureReason, Unobserved};
use tilth::study::{self, CaseList, StudySpec, paper, report};

fn case(robot: &str, soil: &str, depth: f64, speed: f64) -> SimulateRequest {
    SimulateRequest::from_json(&json!({
        "scenario": {"robot": robot, "soil": soil, "cycle": {"speed_kmh": speed}},
        "target_depth_m": depth,
        "p_gain": "auto",
        "output": {"series_interval_s": null},
    }))
    .unwrap()
}

fn run(cases: Vec<SimulateRequest>) -> Vec<study::CaseResult> {
    let cases = study::expand(&StudySpec::Cases(CaseList { cases })).unwrap();
    study::run(&cases, None, &|_| {}, &AtomicBool::new(false)).unwrap()
}

/// The failing FWD and RWD1 cells of Fig. 11 and their succeeding neighbours.
#[test]
fn deciding_cells_of_the_success_matrix() {
    let cells = [
        ("fwd1", "sandy_loam", 0.05, 4.0),
        ("fwd1", "sandy_loam", 0.05, 10.0),
        ("fwd1", "sandy_loam", 0.10, 4.0),
        ("fwd1", "sandy_loam", 0.10, 10.0),
        ("fwd2", "sandy_loam", 0.10, 6.0),
        ("fwd2", "sandy_loam", 0.15, 6.0),
        ("fwd1", "clayey_loam", 0.05, 8.0),
        ("fwd2", "clayey_loam", 0.05, 10.0),
        ("fwd2", "clayey_loam", 0.10, 10.0),
        ("rwd1", "clayey_loam", 0.10, 10.0),
        ("rwd1", "clayey_loam", 0.15, 6.0),
        ("rwd1", "clayey_loam", 0.15, 10.0),
    ];
    let results = run(cells.iter().map(|&(r, s, d, v)| case(r, s, d, v)).collect());
    let published = paper::published();
    for c in &results {
        let want = paper::published_success(
            &published,
            &c.robot,
            &c.soil,
            c.target_depth_m.unwrap(),
            c.speed_kmh,
        );
        assert_eq!(
            c.outcome.success, want,
            "{} {} {:?} {} km/h: {:?}",
            c.robot, c.soil, c.target_depth_m, c.speed_kmh, c.outcome.failure_detail
        );
        if c.outcome.success {
            let depth = c.outcome.constant_speed.unwrap().tine_depth_m;
            assert!(
                (depth - c.target_depth_m.unwrap()).abs() <= DEPTH_TOLERANCE_M,
                "{} {}: depth {depth}",
                c.robot,
                c.soil
            );
        }
    }
    // FWD1 on clayey loam "is unable to move at all".
    let fwd1 = report::find(&results, "fwd1", "clayey_loam", 0.05, 8.0).unwrap();
    assert_eq!(fwd1.outcome.failure_reason, Some(FailureReason::DidNotMove));
    assert!(paper::matrix_differences(&published, &results).is_empty());
}

/// The calibrated actual depth is within 2 mm of the target on each soil, and the gain found is
/// the lowest that succeeds: 10 % below it the run fails.
#[test]
fn calibration_hits_the_depth_and_finds_the_lowest_gain() {
    for (robot, soil, depth, speed) in [
        ("awd", "sandy_loam", 0.10, 8.0),
        ("rwd2", "clayey_loam", 0.05, 6.0),
    ] {
        let r = case(robot, soil, depth, speed).validate().unwrap();
        let c = request::execute(&r, &mut Unobserved).unwrap();
        assert!(c.outcome.success, "{robot} {soil}");
        let actual = c.outcome.constant_speed.unwrap().tine_depth_m;
        assert!(
            (actual - depth).abs() <= DEPTH_TOLERANCE_M,
            "{robot} on {soil}: {actual} for {depth}"
        );
        assert_eq!(c.outcome.p_gain, c.calibration.p_gain);
        // 10 % lower gain, same set depth: no longer reaches the target.
        let mut fixed = case(robot, soil, depth, speed);
        fixed.target_depth_m = None;
        fixed.p_gain = Some(request::GainChoice::Fixed(c.outcome.p_gain / 1.1));
        fixed.scenario.implement = Some(tilth::sim::spec::PartSpec::Patch(
            tilth::sim::scenario::ImplementPatch {
                set_depth_m: Some(c.calibration.set_depth_m),
                ..Default::default()
            },
        ));
        let lower = request::execute(&fixed.validate().unwrap(), &mut Unobserved).unwrap();
        assert!(
            !lower.outcome.success,
            "{robot} on {soil}: gain {} is not the lowest",
            c.outcome.p_gain
        );
        // The calibration ran short probes: well under ten full cycles of simulated time.
        assert!(
            c.calibration.effort.simulated_s < 10.0 * c.outcome.simulated_time_s,
            "{:?}",
            c.calibration.effort
        );
    }
}

/// Published statements tilth is known not to reproduce, with the reason (see the note of the
/// study issue): any other miss is a defect.
const KNOWN_MISSES: [(&str, &str); 9] = [
    (
        "speed 4 → 10 km/h, sandy",
        "within 3 pp but of the wrong sign (−1.3 against +1.0 %): tilth's own motor map is more efficient at 10 than at 4 km/h than the study's (MODEL §12 D16); the public generic map gives −0.1 %",
    ),
    (
        "speed 4 → 10 km/h, clayey",
        "as on sandy loam (−0.6 against +0.9 %); the public generic map gives +0.4 %",
    ),
    (
        "RWD1, sandy, 15 cm: 4 → 10 km/h",
        "at 4 km/h the lowest succeeding gain leaves RWD1's rear axle on its high-slip branch (0.17 against 0.06 at 6 km/h)",
    ),
    (
        "depth 5 → 15 cm, sandy",
        "RWD1's 15 cm cases sit at the rear axle's traction limit, where the slip is bistable (≈ 0.06 or 0.14–0.17); which branch a case lands on moves this average by about 2 pp around the 3 pp tolerance",
    ),
    (
        "lowest Wh/km spread (box plot), sandy",
        "FWD2's 15 cm cases fail, so its box spans fewer cases; among robots with all 12 cells AWD varies least",
    ),
    (
        "regenerative braking only on sandy at 5 cm",
        "tilth's P controller brakes a little in the deceleration of most light cases",
    ),
    (
        "largest regenerated energy",
        "FWD1 (0.070 Wh) ahead of AWD (0.055 Wh), both on sandy loam at 5 cm and 10 km/h",
    ),
    (
        "lowest Wh/km of RWD2",
        "at 5 cm the 8 and 10 km/h cases differ by less than 0.5 %; tilth's motor map (MODEL §12 D16) favours 10 km/h",
    ),
    ("lowest Wh/km of AWD", "as for RWD2"),
];

#[test]
#[ignore = "the whole 120-case study: about 90 s on two cores; .ci/run runs it"]
fn full_paper_study() {
    let cases = study::expand(&paper::study()).unwrap();
    assert_eq!(cases.len(), 120);
    let results = study::run(&cases, None, &|_| {}, &AtomicBool::new(false)).unwrap();
    let published = paper::published();
    let differences = paper::matrix_differences(&published, &results);
    let unexplained: Vec<_> = differences.iter().filter(|d| d.known.is_none()).collect();
    assert!(
        unexplained.is_empty(),
        "cells differing from Fig. 11: {unexplained:?}"
    );
    assert!(differences.len() <= 1);
    for row in paper::compare(&published, &results) {
        let known = KNOWN_MISSES.iter().any(|(s, _)| *s == row.statement);
        assert!(
            row.within_tolerance || known,
            "published figure missed: {row:?}"
        );
    }
    for r in &results {
        if r.outcome.success {
            let d = r.outcome.constant_speed.unwrap().tine_depth_m;
            assert!(
                (d - r.target_depth_m.unwrap()).abs() <= DEPTH_TOLERANCE_M,
                "{} {} {:?} {}: depth {d}",
                r.robot,
                r.soil,
                r.target_depth_m,
                r.speed_kmh
            );
        }
    }
}
