//! The output contract: outcomes serialize to JSON and back bit-exactly with no non-finite
//! number, the verdict decides which metrics exist, series channels can be selected, progress
//! only moves forward, and a cancelled study keeps what it finished.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use serde_json::{Value, json};
use tilth::sim::model::Model;
use tilth::sim::outcome::{ChannelSet, channel_info};
use tilth::sim::request::{self, SimulateRequest, SimulationResult};
use tilth::sim::run::{Phase, Stage, simulate_recording};
use tilth::sim::validate::ValidScenario;
use tilth::sim::{FailureReason, Flow, Outcome, Progress, Unobserved, simulate, spec};
use tilth::study::{self, CaseList, StudySpec};

/// Overlays `over` onto `base`, object by object.
fn merge(base: &mut Value, over: &Value) {
    match (base, over) {
        (Value::Object(b), Value::Object(o)) => {
            for (k, v) in o {
                match b.get_mut(k) {
                    Some(slot) if slot.is_object() && v.is_object() => merge(slot, v),
                    _ => {
                        b.insert(k.clone(), v.clone());
                    }
                }
            }
        }
        (b, o) => *b = o.clone(),
    }
}

fn short_spec(robot: &str, soil: &str, depth: f64, speed: f64, extra: Value) -> Value {
    let mut v = json!({
        "robot": robot,
        "soil": soil,
        "implement": {"set_depth_m": depth},
        "cycle": {"speed_kmh": speed, "distance_m": 20},
        "controller": {"p_gain": 10},
    });
    merge(&mut v, &extra);
    v
}

fn short(robot: &str, soil: &str, depth: f64, speed: f64, extra: Value) -> ValidScenario {
    spec::resolve(&short_spec(robot, soil, depth, speed, extra)).unwrap()
}

/// Runs a request whose scenario is `scenario`, recording the series as `output` says.
fn execute(
    scenario: Value,
    extra: Value,
    observer: &mut dyn tilth::sim::Observer,
) -> SimulationResult {
    let mut r = json!({"scenario": scenario});
    merge(&mut r, &extra);
    let r = SimulateRequest::from_json(&r).unwrap().validate().unwrap();
    request::execute(&r, observer).unwrap()
}

/// JSON pointers of every `null` in `v`.
fn nulls(v: &Value, at: String, out: &mut Vec<String>) {
    match v {
        Value::Null => out.push(at),
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                nulls(x, format!("{at}/{i}"), out);
            }
        }
        Value::Object(o) => {
            for (k, x) in o {
                nulls(x, format!("{at}/{k}"), out);
            }
        }
        _ => {}
    }
}

/// Serializes, re-parses and compares bit for bit; returns the `null`s of the JSON. serde_json
/// writes a NaN or an infinity as `null`, so a non-finite number shows up either as a
/// re-parse that differs (NaN ≠ NaN) or as a `null` where none is allowed.
fn round_trip(o: &Outcome) -> Vec<String> {
    let text = serde_json::to_string(o).unwrap();
    assert!(text.starts_with(r#"{"success":"#), "the verdict leads");
    let back: Outcome = serde_json::from_str(&text).unwrap();
    assert_eq!(&back, o, "the outcome re-parses to the same values");
    assert_eq!(serde_json::to_string(&back).unwrap(), text);
    let v: Value = serde_json::from_str(&text).unwrap();
    let mut out = Vec::new();
    nulls(&v, String::new(), &mut out);
    out
}

#[test]
fn outcomes_round_trip_bit_exactly_without_non_finite_numbers() {
    // A success, with its series.
    let s = short("rwd2", "sandy_loam", 0.074, 8.0, json!({}));
    let ok = execute(
        short_spec("rwd2", "sandy_loam", 0.074, 8.0, json!({})),
        json!({"output": {"series_interval_s": 0.05}}),
        &mut Unobserved,
    )
    .outcome;
    assert!(ok.success, "{:?}", ok.failure);
    assert!(ok.series.as_ref().is_some_and(|s| s.len() > 100));
    assert_eq!(round_trip(&ok), ["/failure"]);
    let c = ok.main_cycle.unwrap();
    // kWh/ha = (Wh/km)/130 for the 1.3 m harrow (MODEL §11.2); hectares per charge × kWh/ha is
    // the pack energy, 360 Ah × its nominal voltage (a 13-cell NMC pack: 46–50 V).
    assert!(
        (c.energy_consumption_wh_per_km / 130.0 - c.energy_consumption_kwh_per_ha).abs() < 1e-12
    );
    let pack_kwh = c.area_per_charge_ha * c.energy_consumption_kwh_per_ha;
    let pack = Model::new(&s).battery;
    assert!(
        (pack_kwh - 0.36 * pack.nominal_voltage_v).abs() < 1e-9,
        "{pack_kwh}"
    );
    assert!((0.36 * 46.0..0.36 * 50.0).contains(&pack_kwh));

    // FWD1 on clayey loam does not move: the verdict, no energy metrics.
    let stuck = simulate(
        &short("fwd1", "clayey_loam", 0.074, 10.0, json!({})),
        &mut Unobserved,
    )
    .unwrap();
    assert_eq!(stuck.failure_reason(), Some(FailureReason::DidNotMove));
    assert!(stuck.main_cycle.is_none());
    let n = round_trip(&stuck);
    assert!(n.contains(&"/main_cycle".to_owned()), "{n:?}");
    assert!(n.contains(&"/time_to_target_s".to_owned()), "{n:?}");

    // A gain far too low: the robot crawls below the target.
    let slow = simulate(
        &short(
            "awd",
            "sandy_loam",
            0.03,
            8.0,
            json!({"controller": {"p_gain": 0.3}}),
        ),
        &mut Unobserved,
    )
    .unwrap();
    assert_eq!(slow.failure_reason(), Some(FailureReason::GainTooLow));
    assert!(slow.main_cycle.is_none());
    assert!(slow.constant_speed.is_some() && slow.peak_speed_kmh.is_some());
    assert_eq!(round_trip(&slow), ["/main_cycle", "/time_to_target_s"]);

    // FWD1 deep in sandy loam creeps a few metres and stalls.
    let deep = simulate(
        &short("fwd1", "sandy_loam", 0.114, 10.0, json!({})),
        &mut Unobserved,
    )
    .unwrap();
    assert_eq!(deep.failure_reason(), Some(FailureReason::DidNotMove));
    round_trip(&deep);

    // Calibration results serialize too (the depth probe of a robot that never reaches the
    // main cycle has no depth: null, not NaN).
    let c = execute(
        short_spec("awd", "sandy_loam", 0.074, 8.0, json!({})),
        json!({"target_depth_m": 0.10, "p_gain": 0.05, "output": {"series_interval_s": null}}),
        &mut Unobserved,
    );
    let d = c.calibration.depth.unwrap();
    assert_eq!(d.probed_depth_m, None);
    let text = serde_json::to_string(&c).unwrap();
    let back: SimulationResult = serde_json::from_str(&text).unwrap();
    assert_eq!(back, c);
}

#[test]
fn a_failed_run_shows_its_verdict_and_no_energy_metrics_on_the_command_line() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_tilth"))
        .args([
            "run",
            "--robot",
            "fwd1",
            "--soil",
            "clayey_loam",
            "--set-depth-m",
            "0.074",
            "--speed-kmh",
            "10",
            "--distance-m",
            "20",
            "--p-gain",
            "10",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(3), "an infeasible scenario exits 3");
    let text = String::from_utf8_lossy(&out.stdout);
    let first = text.lines().next().unwrap();
    assert!(
        first.starts_with("FAILED") && first.contains("did_not_move"),
        "{text}"
    );
    for word in ["Wh/km", "kWh/ha", "per charge"] {
        assert!(!text.contains(word), "a failed run prints {word}: {text}");
    }
}

#[test]
fn a_series_records_the_selected_channels_only() {
    let s = short("rwd2", "sandy_loam", 0.074, 8.0, json!({}));
    let all = execute(
        short_spec("rwd2", "sandy_loam", 0.074, 8.0, json!({})),
        json!({"output": {"series_interval_s": 0.1}}),
        &mut Unobserved,
    )
    .outcome;
    let pick = ChannelSet::parse(&["speed_kmh", "tine_row_2_draft_force_n"], 2).unwrap();
    let some = execute(
        short_spec("rwd2", "sandy_loam", 0.074, 8.0, json!({})),
        json!({"output": {"series_interval_s": 0.1, "channels": ["speed_kmh", "tine_row_2_draft_force_n"]}}),
        &mut Unobserved,
    )
    .outcome;
    // The library call records the same selection.
    let mut m = Model::new(&s);
    m.record_series(Some(0.1));
    let direct = tilth::sim::run::run_model_recording(&m, &pick, &mut Unobserved).unwrap();
    assert_eq!(direct.series, some.series);
    let _ = simulate_recording;
    let (a, b) = (all.series.clone().unwrap(), some.series.clone().unwrap());
    let names: Vec<&str> = b.columns.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["time_s", "speed_kmh", "tine_row_2_draft_force_n"]);
    for n in names {
        assert_eq!(a.column(n), b.column(n), "{n}");
    }
    // Recording fewer channels changes nothing else.
    assert_eq!(
        Outcome {
            series: None,
            ..all.clone()
        },
        Outcome {
            series: None,
            ..some
        }
    );
    // Every column has a documented unit; the header carries it.
    for c in &a.columns {
        assert_eq!(channel_info(&c.name).unwrap().unit, c.unit);
    }
    assert_eq!(a.csv_header()[0], "time_s [s]");
    // Signs as documented: at cruise the hook and the tines resist, the tines are in the soil.
    let i = a.len() * 2 / 3;
    let at = |n: &str| a.column(n).unwrap()[i];
    assert!(at("hook_draft_force_n") > 0.0);
    assert!(at("tine_row_1_draft_force_n") > 0.0 && at("tine_row_1_depth_m") > 0.0);
    assert!(
        at("rear_axle_longitudinal_force_n") > 0.0,
        "the driven axle pushes"
    );
    assert!(at("rear_motor_power_w") > 0.0 && at("battery_current_a") > 0.0);
    // At rest at the end of the settling, the channels balance the weights as the sign
    // convention says: the vertical forces (up) carry robot and harrow; the harrow hangs on
    // its wheels, its tines and the hook, so the hook presses the robot down by the rest.
    let settle = s.cycle.settle_time_s;
    let j = a
        .column("time_s")
        .unwrap()
        .iter()
        .rposition(|&t| t < settle - 0.05)
        .unwrap();
    let at = |n: &str| a.column(n).unwrap()[j];
    let g = 9.81;
    let tines = at("tine_row_1_vertical_force_n") + at("tine_row_2_vertical_force_n");
    let up = at("front_axle_vertical_force_n")
        + at("rear_axle_vertical_force_n")
        + at("harrow_axle_vertical_force_n")
        + tines;
    let weight = (s.robot.mass_kg + s.implement.mass_kg) * g;
    assert!((up - weight).abs() < 2e-3 * weight, "{up} vs {weight}");
    let hook = -(s.implement.mass_kg * g - at("harrow_axle_vertical_force_n") - tines);
    assert!(at("hook_vertical_force_n") < 0.0);
    assert!(
        (at("hook_vertical_force_n") - hook).abs() < 1e-2 * hook.abs(),
        "{} vs {hook}",
        at("hook_vertical_force_n")
    );
    assert!(at("speed_kmh").abs() < 0.01 && at("hook_draft_force_n").abs() < 5.0);
    // An unknown name is named.
    let e = ChannelSet::parse(&["tine_row_3_depth_m"], 2).unwrap_err();
    assert!(e.to_string().contains("tine_row_3_depth_m"), "{e}");
}

#[test]
fn tine_outputs_are_per_row() {
    let rows = json!([
        {"tines": 5, "behind_hitch_m": 1.2},
        {"tines": 5, "behind_hitch_m": 2.0},
        {"tines": 5, "behind_hitch_m": 2.3},
    ]);
    let o = execute(
        short_spec(
            "awd",
            "sandy_loam",
            0.074,
            8.0,
            json!({"implement": {"tine_rows": rows}}),
        ),
        json!({"output": {"series_interval_s": 0.5}}),
        &mut Unobserved,
    )
    .outcome;
    assert!(o.success, "{:?}", o.failure);
    let c = o.constant_speed.unwrap();
    assert_eq!(c.tine_rows.len(), 3);
    let mean = c.tine_rows.iter().map(|r| r.depth_m).sum::<f64>() / 3.0;
    assert!((c.tine_depth_m - mean).abs() < 1e-15);
    assert!(
        c.tine_rows
            .iter()
            .all(|r| r.draft_force_n > 0.0 && r.depth_m > 0.0)
    );
    let series = o.series.unwrap();
    assert!(series.column("tine_row_3_vertical_force_n").is_some());
    assert!(series.column("tine_row_4_depth_m").is_none());
}

#[test]
fn progress_of_a_calibrated_run_only_moves_forward() {
    let mut reports: Vec<Progress> = Vec::new();
    let mut observer = |p: Progress| {
        reports.push(p);
        Flow::Continue
    };
    let c = execute(
        json!({"robot": "rwd2", "soil": "clayey_loam", "cycle": {"speed_kmh": 6, "distance_m": 30}}),
        json!({"target_depth_m": 0.05, "p_gain": "auto", "output": {"series_interval_s": null}}),
        &mut observer,
    );
    assert!(c.outcome.success);
    assert!(reports.len() > 100);
    let mut last = 0.0;
    for p in &reports {
        assert!((0.0..=1.0).contains(&p.fraction), "{p:?}");
        assert!(p.fraction >= last, "went back from {last}: {p:?}");
        last = p.fraction;
    }
    assert_eq!(last, 1.0);
    // Probes first (numbered from 1 within their bound), then the full run(s).
    let first_full = reports
        .iter()
        .position(|p| matches!(p.stage, Stage::FullRun { .. }))
        .unwrap();
    assert!(first_full > 0);
    let mut probe = 0;
    for p in &reports[..first_full] {
        let Stage::CalibrationProbe { n, of } = p.stage else {
            panic!("{p:?}")
        };
        assert!(n == probe || n == probe + 1, "{p:?}");
        assert!(n <= of);
        probe = n;
    }
    assert!(
        probe >= 3,
        "a depth probe, a settling and gain probes: {probe}"
    );
    // The probes take a share of the bar, the final run the rest: neither is squeezed.
    let at_full = reports[first_full].fraction;
    let stages: Vec<(Stage, f64)> = reports
        .windows(2)
        .filter(|w| w[0].stage != w[1].stage)
        .map(|w| (w[1].stage, w[1].fraction))
        .collect();
    assert!((0.2..0.9).contains(&at_full), "{at_full}: {stages:?}");
    // Within a run: the phases in cycle order, a report at least every 0.25 simulated s.
    let mut phases_seen = Vec::new();
    for w in reports.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        if a.stage == b.stage && b.simulated_s >= a.simulated_s {
            assert!(b.phase >= a.phase, "{a:?} then {b:?}");
            assert!(
                b.simulated_s - a.simulated_s <= 0.25 + 1e-9,
                "{a:?} then {b:?}"
            );
        }
        if phases_seen.last() != Some(&b.phase) {
            phases_seen.push(b.phase);
        }
    }
    let last_run: Vec<Phase> = reports[first_full..].iter().map(|p| p.phase).collect();
    assert!(last_run.contains(&Phase::MainCycle));
    assert_eq!(reports[0].phase, Phase::Settling);
    assert!(phases_seen.contains(&Phase::PreCycle));
}

#[test]
fn a_plain_run_reports_phases_in_order_and_ends_at_one() {
    let mut reports: Vec<Progress> = Vec::new();
    simulate(
        &short("awd", "sandy_loam", 0.05, 8.0, json!({})),
        &mut |p: Progress| {
            reports.push(p);
            Flow::Continue
        },
    )
    .unwrap();
    let phases: Vec<Phase> = reports.iter().map(|p| p.phase).collect();
    let mut distinct = phases.clone();
    distinct.dedup();
    assert_eq!(
        distinct,
        [Phase::Settling, Phase::PreCycle, Phase::MainCycle]
    );
    assert!(reports.windows(2).all(|w| w[1].fraction >= w[0].fraction));
    assert_eq!(reports.last().unwrap().fraction, 1.0);
}

fn cheap_cases(n: usize) -> Vec<study::Case> {
    let cases = (0..n)
        .map(|i| {
            SimulateRequest::from_json(&json!({
                "scenario": {"robot": "rwd2", "soil": "sandy_loam",
                    "implement": {"set_depth_m": 0.03 + 0.01 * i as f64},
                    "cycle": {"speed_kmh": 8, "distance_m": 10}},
                "p_gain": 10,
                "output": {"series_interval_s": null},
            }))
            .unwrap()
        })
        .collect();
    study::expand(&StudySpec::Cases(CaseList(cases))).unwrap()
}

#[test]
fn a_cancelled_study_keeps_the_cases_it_finished() {
    let cases = cheap_cases(3);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let cancel = AtomicBool::new(false);
    let heard = Mutex::new(Vec::new());
    let on_result = |i: usize, r: &study::CaseResult| {
        heard.lock().unwrap().push(i);
        assert_eq!(r.case_index, i);
        cancel.store(true, Ordering::Relaxed);
    };
    let run = pool
        .install(|| study::run(&cases, &on_result, &cancel))
        .unwrap();
    assert!(run.cancelled);
    assert_eq!(run.results.len(), 1);
    assert_eq!(*heard.lock().unwrap(), [run.results[0].case_index]);
    // The finished case is the same as when run alone.
    let i = run.results[0].case_index;
    let alone = study::run_case(i, &cases[i], &AtomicBool::new(false)).unwrap();
    assert_eq!(alone.outcome, run.results[0].outcome);

    // Not cancelled: all cases, in case order, each streamed once.
    let heard = Mutex::new(Vec::new());
    let all = pool
        .install(|| {
            study::run(
                &cases,
                &|i, _| heard.lock().unwrap().push(i),
                &AtomicBool::new(false),
            )
        })
        .unwrap();
    assert!(!all.cancelled);
    let order: Vec<usize> = all.results.iter().map(|r| r.case_index).collect();
    assert_eq!(order, [0, 1, 2]);
    let mut h = heard.into_inner().unwrap();
    h.sort();
    assert_eq!(h, [0, 1, 2]);
}

#[test]
fn a_study_report_that_cannot_be_written_fails_before_the_study() {
    let dir = std::env::temp_dir().join(format!("tilth-outputs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let grid = dir.join("grid.json");
    std::fs::write(
        &grid,
        r#"{"grid": {"robots": ["rwd2"], "soils": ["sandy_loam"], "set_depths_m": [0.03], "speeds_kmh": [8], "p_gain": 10}}"#,
    )
    .unwrap();
    let started = std::time::Instant::now();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_tilth"))
        .args([
            "study",
            "--spec",
            grid.to_str().unwrap(),
            "--out",
            dir.join("no-such-dir/report.md").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no-such-dir"), "{err}");
    assert!(!err.contains("cases"), "the study started: {err}");
    assert!(started.elapsed().as_secs_f64() < 5.0);
    std::fs::remove_dir_all(&dir).ok();
}
