//! The paper's study (VALIDATION.md): the success-matrix cells that decide it, calibration, and
//! (ignored by default, run by .ci/run) the whole 120-case study against every published figure.

use std::sync::atomic::AtomicBool;

use serde_json::json;
use tilth::sim::calibrate::{DEPTH_TOLERANCE_M, GAIN_LADDER};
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
    let cases = study::expand(&StudySpec::Cases(CaseList(cases))).unwrap();
    let run = study::run(&cases, &|_, _| {}, &AtomicBool::new(false)).unwrap();
    assert!(!run.cancelled);
    run.results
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
            c.target_speed_kmh,
        );
        assert_eq!(
            c.outcome.success, want,
            "{} {} {:?} {} km/h: {:?}",
            c.robot, c.soil, c.target_depth_m, c.target_speed_kmh, c.outcome.failure
        );
        assert_eq!(c.outcome.main_cycle.is_some(), c.outcome.success);
        if c.outcome.success {
            let depth = c.outcome.constant_speed.as_ref().unwrap().tine_depth_m;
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
    assert_eq!(
        fwd1.outcome.failure_reason(),
        Some(FailureReason::DidNotMove)
    );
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
        let actual = c.outcome.constant_speed.as_ref().unwrap().tine_depth_m;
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

/// A robot that only crawls (FWD1 on clayey loam "is unable to move at all") fails at every
/// gain: the search probes the top of the ladder alone, and the full run goes on from where
/// that probe stopped, with the numbers of a fresh run at that gain and set depth.
#[test]
fn a_robot_that_does_not_get_going_is_probed_once_at_the_top_of_the_ladder() {
    let r = case("fwd1", "clayey_loam", 0.05, 8.0).validate().unwrap();
    let c = request::execute(&r, &mut Unobserved).unwrap();
    let top = GAIN_LADDER[GAIN_LADDER.len() - 1];
    assert_eq!(c.outcome.failure_reason(), Some(FailureReason::DidNotMove));
    let search = c.calibration.gain.unwrap();
    assert!(!search.succeeded);
    assert_eq!((search.p_gain, c.outcome.p_gain), (top, top));
    // The depth probe, the settling, one gain probe and the full run.
    assert_eq!(c.calibration.effort.runs, 4, "{:?}", c.calibration.effort);
    // The full run re-simulates neither the probe's stretch nor the settling: all four runs
    // together cover less than twice the full run (a gain probe before the full run from the
    // settling made it about 2.3 times).
    assert!(
        c.calibration.effort.simulated_s < 2.0 * c.outcome.simulated_time_s,
        "{:?} for a run of {} s",
        c.calibration.effort,
        c.outcome.simulated_time_s
    );
    let mut fixed = case("fwd1", "clayey_loam", 0.05, 8.0);
    fixed.target_depth_m = None;
    fixed.p_gain = Some(request::GainChoice::Fixed(top));
    fixed.scenario.implement = Some(tilth::sim::spec::PartSpec::Patch(
        tilth::sim::scenario::ImplementPatch {
            set_depth_m: Some(c.calibration.set_depth_m),
            ..Default::default()
        },
    ));
    // The fresh run's model is built from the set depth rather than moved to it: the same to
    // round-off.
    let fresh = request::execute(&fixed.validate().unwrap(), &mut Unobserved).unwrap();
    assert_eq!(fresh.outcome.simulated_time_s, c.outcome.simulated_time_s);
    assert_eq!(fresh.outcome.failure_reason(), c.outcome.failure_reason());
    let near = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
    let (a, b) = (
        fresh.outcome.peak_speed_kmh.unwrap(),
        c.outcome.peak_speed_kmh.unwrap(),
    );
    assert!(near(a, b), "peak speed {a} against {b} km/h");
    let (a, b) = (
        fresh.outcome.constant_speed.unwrap(),
        c.outcome.constant_speed.unwrap(),
    );
    assert!(near(a.speed_kmh, b.speed_kmh) && near(a.tine_depth_m, b.tine_depth_m));
    assert!(near(a.hook_draft_force_n, b.hook_draft_force_n));
}

#[test]
#[ignore = "the whole 120-case study: about 90 s on two cores; .ci/run runs it"]
fn full_paper_study() {
    let cases = study::expand(&paper::study()).unwrap();
    assert_eq!(cases.len(), 120);
    let results = study::run(&cases, &|_, _| {}, &AtomicBool::new(false))
        .unwrap()
        .results;
    let published = paper::published();
    let differences = paper::matrix_differences(&published, &results);
    let unexplained: Vec<_> = differences.iter().filter(|d| d.known.is_none()).collect();
    assert!(
        unexplained.is_empty(),
        "cells differing from Fig. 11: {unexplained:?}"
    );
    assert!(differences.len() <= 1);
    // Every figure within the tolerance, or an accepted difference within its bound
    // (src/study/paper_results.toml).
    let rows = paper::compare(&published, &results);
    let misses: Vec<_> = rows
        .iter()
        .filter(|r| r.verdict == paper::Verdict::Miss)
        .collect();
    assert!(misses.is_empty(), "published figures missed: {misses:#?}");
    for a in &published.accepted_differences {
        assert!(
            rows.iter().any(|r| r.statement == a.statement),
            "an accepted difference names no comparison row: {}",
            a.statement
        );
    }
    for r in &results {
        if r.outcome.success {
            let d = r.outcome.constant_speed.as_ref().unwrap().tine_depth_m;
            assert!(
                (d - r.target_depth_m.unwrap()).abs() <= DEPTH_TOLERANCE_M,
                "{} {} {:?} {}: depth {d}",
                r.robot,
                r.soil,
                r.target_depth_m,
                r.target_speed_kmh
            );
        }
    }
}
