//! The `tilth` binary as a user runs it.

use std::process::Command;

use serde_json::Value;

fn tilth(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_tilth"))
        .args(args)
        .output()
        .expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn run_json_has_the_documented_fields() {
    let (code, out, err) = tilth(&[
        "run",
        "--robot",
        "awd",
        "--soil",
        "sandy_loam",
        "--set-depth-m",
        "0.03",
        "--speed-kmh",
        "6",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let top: Value = serde_json::from_str(&out).unwrap();
    assert!(top["run"]["wall_time_s"].is_number(), "run metadata apart");
    let provenance = &top["result"]["provenance"];
    assert_eq!(provenance["model_version"], tilth::sim::MODEL_VERSION);
    assert!(
        provenance["request_hash"]
            .as_str()
            .unwrap()
            .starts_with("sha256:")
    );
    assert!(
        top["result"]["calibration"]["gain"]["succeeded"]
            .as_bool()
            .unwrap()
    );
    let v = &top["result"]["outcome"];
    assert!(
        out.find("\"success\"") < out.find("\"main_cycle\""),
        "the verdict leads"
    );
    for key in [
        "success",
        "failure",
        "p_gain",
        "main_cycle",
        "time_to_target_s",
        "peak_speed_kmh",
        "constant_speed",
        "simulated_time_s",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    for key in [
        "energy_consumption_wh_per_km",
        "energy_consumption_kwh_per_ha",
        "area_per_charge_ha",
        "duration_s",
        "regenerated_energy_wh",
        "energy_balance_residual",
    ] {
        assert!(v["main_cycle"][key].is_number(), "missing main_cycle.{key}");
    }
    for key in [
        "robot_tires",
        "harrow_tires",
        "tines",
        "motor",
        "drivetrain",
        "brakes",
        "battery",
        "auxiliary",
    ] {
        assert!(
            v["main_cycle"]["losses_per_km"][format!("{key}_wh_per_km")].is_number(),
            "missing losses_per_km.{key}"
        );
        assert!(
            v["main_cycle"]["losses"][format!("{key}_wh")].is_number(),
            "missing losses.{key}"
        );
    }
    for key in [
        "speed_kmh",
        "front_axle_slip",
        "rear_axle_slip",
        "hook_draft_force_n",
        "tine_draft_force_n",
        "tine_vertical_force_n",
        "tine_depth_m",
        "rear_axle_wheel_bottom_height_m",
        "harrow_axle_wheel_bottom_height_m",
        "front_motor_power_w",
        "rear_motor_power_w",
    ] {
        assert!(
            v["constant_speed"][key].is_number(),
            "missing constant_speed.{key}"
        );
    }
    assert_eq!(v["success"], true);
    assert_eq!(
        v["constant_speed"]["tine_rows"].as_array().unwrap().len(),
        2
    );
    // kWh/ha = (Wh/km)/130 for the 1.3 m harrow (MODEL §11.2).
    let (whkm, kwhha) = (
        v["main_cycle"]["energy_consumption_wh_per_km"]
            .as_f64()
            .unwrap(),
        v["main_cycle"]["energy_consumption_kwh_per_ha"]
            .as_f64()
            .unwrap(),
    );
    assert!((whkm / 130.0 - kwhha).abs() < 1e-9);
}

#[test]
fn bad_input_is_named_and_exits_2() {
    let (code, _, err) = tilth(&[
        "run",
        "--robot",
        "awd",
        "--soil",
        "sandy_loam",
        "--speed-kmh",
        "NaN",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("/scenario/cycle/speed_kmh"), "{err}");
    let (code, _, err) = tilth(&["run", "--robot", "awd", "--soil", "peat"]);
    assert_eq!(code, 2);
    assert!(err.contains("soil") && err.contains("peat"), "{err}");
    let (code, _, err) = tilth(&["wheel", "--slip", "0.5:0.1:0.1"]);
    assert_eq!(code, 2);
    assert!(err.contains("/slip_to"), "{err}");
    let (code, _, err) = tilth(&["wheel", "--slip", "0.5:0.1"]);
    assert_eq!(code, 2);
    assert!(err.contains("--slip"), "{err}");
}

#[test]
fn series_csv_has_a_header_and_rows_every_interval() {
    let dir = std::env::temp_dir().join(format!("tilth-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("series.csv");
    let p = path.to_str().unwrap();
    let (code, _, err) = tilth(&[
        "run",
        "--robot",
        "rwd2",
        "--soil",
        "sandy_loam",
        "--speed-kmh",
        "8",
        "--distance-m",
        "20",
        "--series",
        p,
        "--series-interval-s",
        "0.1",
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "time_s [s]");
    for col in [
        "speed_kmh [km/h]",
        "reference_speed_kmh [km/h]",
        "rear_axle_slip [1]",
        "front_axle_sinkage_m [m]",
        "hook_draft_force_n [N]",
        "rear_motor_power_w [W]",
        "battery_current_a [A]",
        "state_of_charge [1]",
        "rear_throttle [1]",
        "front_brake [1]",
        "tine_row_1_depth_m [m]",
        "tine_row_2_draft_force_n [N]",
    ] {
        assert!(header.contains(&col), "missing column {col}");
    }
    let times: Vec<f64> = lines
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(times.len() > 100);
    assert!((times[1] - times[0] - 0.1).abs() < 1e-9);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn wheel_rig_reproduces_the_constant_load_table() {
    let (code, out, err) = tilth(&[
        "wheel",
        "--soil",
        "clayey_loam",
        "--load-n",
        "1500",
        "--slip",
        "0.2:0.2:0.1",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    let p = &v["points"][0];
    // MODEL §4.13: h = −0.04477 m, F_x = 492.93 N at s = 0.2.
    assert!((p["sinkage_m"].as_f64().unwrap() - 0.04477).abs() < 1e-5);
    assert!((p["longitudinal_force_n"].as_f64().unwrap() - 492.93).abs() < 0.5);
}

/// The public reference tables plug in as user tables (comparison only; they are not in the repo).
#[test]
fn reference_tables_plug_in_and_give_similar_energy() {
    let reference = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/reference");
    if !reference.exists() {
        eprintln!("../shared/reference is not beside the checkout; skipping");
        return;
    }
    let f = |n: &str| reference.join(n).to_str().unwrap().to_owned();
    let base = [
        "run",
        "--robot",
        "rwd2",
        "--soil",
        "sandy_loam",
        "--set-depth-m",
        "0.074",
        "--speed-kmh",
        "8",
        "--json",
    ];
    let (code, own, err) = tilth(&base);
    assert_eq!(code, 0, "{err}");
    let mut args: Vec<String> = base.iter().map(|s| s.to_string()).collect();
    for (flag, file) in [
        ("--motor-efficiency", "motor_efficiency_generic_awd.json"),
        ("--motor-torque-curve", "motor_torque_curve_awd.json"),
        ("--battery", "battery_nmc_pack.json"),
    ] {
        args.push(flag.into());
        args.push(f(file));
    }
    let argv: Vec<&str> = args.iter().map(String::as_str).collect();
    let (code, theirs, err) = tilth(&argv);
    assert_eq!(code, 0, "{err}");
    let own: Value = serde_json::from_str::<Value>(&own).unwrap()["result"]["outcome"].clone();
    let theirs: Value =
        serde_json::from_str::<Value>(&theirs).unwrap()["result"]["outcome"].clone();
    let (a, b) = (
        own["main_cycle"]["energy_consumption_wh_per_km"]
            .as_f64()
            .unwrap(),
        theirs["main_cycle"]["energy_consumption_wh_per_km"]
            .as_f64()
            .unwrap(),
    );
    assert!(theirs["success"].as_bool().unwrap());
    // Different maps, same robot: within 5 %; and not identical (the tables were used).
    assert!(
        (a - b).abs() / b < 0.05 && a != b,
        "own {a} vs reference tables {b}"
    );
}

#[test]
fn a_gain_in_the_scenario_file_is_used_unless_the_flag_asks_for_auto() {
    let dir = std::env::temp_dir().join(format!("tilth-gain-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("s.json");
    std::fs::write(&path, r#"{"robot": "rwd2", "soil": "sandy_loam", "cycle": {"speed_kmh": 6, "distance_m": 30}, "controller": {"p_gain": 4}}"#).unwrap();
    let p = path.to_str().unwrap();
    let (code, out, err) = tilth(&["run", "--scenario", p, "--json"]);
    // At gain 4 this robot falls short of the target: a valid run with a failed verdict.
    assert_eq!(code, 3, "{err}");
    let v = serde_json::from_str::<Value>(&out).unwrap()["result"].clone();
    assert_eq!(v["outcome"]["p_gain"], 4.0);
    assert_eq!(v["outcome"]["failure"]["reason"], "gain_too_low");
    assert!(v["calibration"]["gain"].is_null());
    let (code, out, err) = tilth(&["run", "--scenario", p, "--p-gain", "auto", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v = serde_json::from_str::<Value>(&out).unwrap()["result"].clone();
    assert!(v["calibration"]["gain"]["succeeded"].as_bool().unwrap());
    assert_eq!(v["outcome"]["p_gain"], v["calibration"]["gain"]["p_gain"]);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn study_grid_reports_matrices_statistics_and_cases() {
    let dir = std::env::temp_dir().join(format!("tilth-study-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let grid = dir.join("grid.json");
    std::fs::write(
        &grid,
        r#"{"grid": {"robots": ["rwd2", "fwd1"], "soils": ["clayey_loam"], "set_depths_m": [0.03], "speeds_kmh": [8],
            "overrides": {"cycle": {"distance_m": 30}}, "p_gain": 10}}"#,
    )
    .unwrap();
    let out_md = dir.join("report.md");
    let (code, out, err) = tilth(&[
        "study",
        "--spec",
        grid.to_str().unwrap(),
        "--json",
        "--out",
        out_md.to_str().unwrap(),
        "--threads",
        "2",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    let cases = v["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    for key in [
        "case_index",
        "robot",
        "soil",
        "target_depth_m",
        "target_speed_kmh",
        "set_depth_m",
        "effort",
        "outcome",
    ] {
        assert!(cases[0].get(key).is_some(), "case lacks {key}");
    }
    let rwd2 = cases.iter().find(|c| c["robot"] == "rwd2").unwrap();
    let fwd1 = cases.iter().find(|c| c["robot"] == "fwd1").unwrap();
    assert_eq!(
        (
            rwd2["outcome"]["success"].as_bool(),
            fwd1["outcome"]["failure"]["reason"].as_str()
        ),
        (Some(true), Some("did_not_move"))
    );
    assert!(fwd1["outcome"]["main_cycle"].is_null());
    assert!(rwd2["outcome"]["main_cycle"]["energy_consumption_wh_per_km"].is_number());
    assert_eq!(v["report"]["matrices"].as_array().unwrap().len(), 2);
    assert_eq!(v["report"]["statistics"][0]["cases"], 1);
    assert!(v["wall_time_s"].as_f64().unwrap() > 0.0);
    let md = std::fs::read_to_string(&out_md).unwrap();
    assert!(
        md.contains("**fwd1 on clayey_loam**") && md.contains("✗ no move"),
        "{md}"
    );
    // A bad grid names the case and the field.
    std::fs::write(
        &grid,
        r#"{"grid": {"robots": ["rwd2"], "soils": ["peat"], "set_depths_m": [0.03], "speeds_kmh": [8]}}"#,
    )
    .unwrap();
    let (code, _, err) = tilth(&["study", "--spec", grid.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        err.contains("/grid/soils/0") && err.contains("peat"),
        "{err}"
    );
    // An override that fails fails once, under its own field.
    std::fs::write(
        &grid,
        r#"{"grid": {"robots": ["rwd2", "awd"], "soils": ["sandy_loam"], "set_depths_m": [0.03], "speeds_kmh": [8, 60],
            "overrides": {"robot": {"mass_kg": -1}}}}"#,
    )
    .unwrap();
    let (code, _, err) = tilth(&["study", "--spec", grid.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        err.contains("/grid/speeds_kmh/1")
            && err.matches("/grid/overrides/robot/mass_kg").count() == 1,
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// `--print-request` prints the normalized request; running it reproduces the run bit for bit.
#[test]
fn a_printed_request_reproduces_the_run() {
    let dir = std::env::temp_dir().join(format!("tilth-request-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let flags = [
        "run",
        "--robot",
        "rwd2",
        "--soil",
        "clayey_loam",
        "--tine-depth-m",
        "0.08",
        "--speed-kmh",
        "8",
        "--distance-m",
        "25",
    ];
    let (code, printed, err) = tilth(&[&flags[..], &["--print-request"]].concat());
    assert_eq!(code, 0, "{err}");
    let path = dir.join("request.json");
    std::fs::write(&path, &printed).unwrap();
    let (code, a, err) = tilth(&[&flags[..], &["--json"]].concat());
    assert_eq!(code, 0, "{err}");
    let (code, b, err) = tilth(&["run", "--request", path.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let (a, b): (Value, Value) = (
        serde_json::from_str(&a).unwrap(),
        serde_json::from_str(&b).unwrap(),
    );
    assert_eq!(a["result"], b["result"]);
    // The request names its gain choice explicitly: "auto" here.
    let r: Value = serde_json::from_str(&printed).unwrap();
    assert_eq!(r["p_gain"], "auto");
    assert_eq!(r["target_depth_m"], 0.08);
    std::fs::remove_dir_all(&dir).ok();
}

/// Exit codes: 0 done, 2 invalid input, 3 a valid scenario the robot cannot do.
#[test]
fn an_infeasible_scenario_exits_3() {
    let (code, out, _) = tilth(&[
        "run",
        "--robot",
        "fwd1",
        "--soil",
        "clayey_loam",
        "--set-depth-m",
        "0.074",
        "--p-gain",
        "10",
        "--distance-m",
        "20",
        "--json",
    ]);
    assert_eq!(code, 3);
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["result"]["outcome"]["failure"]["reason"], "did_not_move");
    let (code, _, err) = tilth(&[
        "run",
        "--robot",
        "fwd1",
        "--soil",
        "clayey_loam",
        "--tine-depth-m",
        "0.3",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("/target_depth_m"), "{err}");
}
