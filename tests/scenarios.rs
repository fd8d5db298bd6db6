//! The input contract: presets and patches, the merge rules, the validation gate, requests,
//! normalization and hashing.

use serde_json::{Value, json};
use tilth::sim::presets::{self, RobotPreset, ScenarioPreset, SoilPreset};
use tilth::sim::request::{GainChoice, SimulateRequest};
use tilth::sim::scenario::{Drive, Scenario};
use tilth::sim::spec::{ScenarioSpec, resolve};
use tilth::sim::validate::{Code, FieldError, ValidationErrors};

fn errors(spec: Value) -> Vec<FieldError> {
    resolve(&spec).expect_err("must be rejected").errors
}

fn pointers(spec: Value) -> Vec<String> {
    errors(spec).into_iter().map(|e| e.pointer).collect()
}

fn request_errors(request: Value) -> ValidationErrors {
    SimulateRequest::from_json(&request)
        .and_then(|r| r.validate())
        .expect_err("must be rejected")
}

#[test]
fn preset_names_are_their_json_names() {
    for &p in RobotPreset::ALL {
        assert_eq!(serde_json::to_value(p).unwrap(), p.name());
    }
    for &p in SoilPreset::ALL {
        assert_eq!(serde_json::to_value(p).unwrap(), p.name());
    }
    for &p in ScenarioPreset::ALL {
        assert_eq!(serde_json::to_value(p).unwrap(), p.name());
    }
    for &p in presets::ImplementPreset::ALL {
        assert_eq!(serde_json::to_value(p).unwrap(), p.name());
    }
    for &p in presets::CyclePreset::ALL {
        assert_eq!(serde_json::to_value(p).unwrap(), p.name());
    }
}

#[test]
fn the_issue_example_is_a_complete_scenario() {
    let s = resolve(&json!({"robot": "rwd2", "soil": "clayey_loam", "implement": {"set_depth_m": 0.074}, "cycle": {"speed_kmh": 8}})).unwrap();
    assert_eq!(s.robot.drive, Drive::Rwd);
    assert_eq!(s.robot.front_weight_fraction, 0.3);
    assert_eq!(s.soil.cohesion_pa, 6100.0);
    assert_eq!(s.implement.set_depth_m, 0.074);
    assert_eq!(s.implement.tine_rows.len(), 2);
    assert_eq!(s.cycle.speed_kmh, 8.0);
    // RWD2 on clayey loam: 0.11 − 0.02 (MODEL §1.5).
    assert_eq!(
        (s.controller.slip_limit_front, s.controller.slip_limit_rear),
        (0.09, 0.09)
    );
    assert_eq!(s.controller.p_gain, presets::DEFAULT_P_GAIN);
}

#[test]
fn a_patch_overrides_its_preset_field_by_field() {
    let s = resolve(&json!({"robot": {"preset": "rwd2", "mass_kg": 505, "motor": {"max_power_w": 10000}}, "soil": "sandy_loam"})).unwrap();
    assert_eq!(s.robot.mass_kg, 505.0);
    assert_eq!(s.robot.motor.max_power_w, 10000.0);
    assert_eq!(
        s.robot.motor.max_torque_nm, 160.0,
        "untouched fields keep the preset"
    );
    assert_eq!(
        (s.controller.slip_limit_front, s.controller.slip_limit_rear),
        (0.22, 0.22)
    );
}

#[test]
fn the_script_default_reproduces_the_swapped_pairing() {
    let s = resolve(&json!({"preset": "script_default"})).unwrap();
    assert_eq!(s.soil.cohesion_pa, 6100.0, "clayey-loam soil parameters");
    assert_eq!(
        s.controller.slip_limit_rear, 0.22,
        "with the sandy-branch limits (MODEL §12 D1)"
    );
    assert_eq!(s.controller.p_gain, 1.0);
    // A patch without its own preset patches the scenario preset's part...
    let s = resolve(&json!({"preset": "script_default", "robot": {"mass_kg": 500}})).unwrap();
    assert_eq!(
        (s.robot.mass_kg, s.robot.front_weight_fraction),
        (500.0, 0.3)
    );
    // ...and a patch naming a preset starts afresh from it.
    let s =
        resolve(&json!({"preset": "script_default", "robot": {"preset": "rwd1", "mass_kg": 500}}))
            .unwrap();
    assert_eq!(s.robot.front_weight_fraction, 0.4);
    // The scenario preset's gain is the request's default gain choice.
    let r = SimulateRequest::from_json(&json!({"scenario": {"preset": "script_default"}}))
        .unwrap()
        .validate()
        .unwrap();
    assert_eq!(r.gain(), GainChoice::Fixed(1.0));
    let r =
        SimulateRequest::from_json(&json!({"scenario": {"robot": "rwd1", "soil": "sandy_loam"}}))
            .unwrap()
            .validate()
            .unwrap();
    assert_eq!(r.gain(), GainChoice::AUTO);
}

#[test]
fn null_removes_an_optional_value_and_is_an_error_elsewhere() {
    let map = json!({"speed_rad_s": [0, 400], "torque_nm": [0, 200], "efficiency": [[0.9, 0.9], [0.9, 0.9]]});
    let with_map =
        json!({"robot": {"preset": "awd", "motor": {"efficiency_map": map}}, "soil": "sandy_loam"});
    assert!(
        resolve(&with_map)
            .unwrap()
            .robot
            .motor
            .efficiency_map
            .is_some()
    );
    let spec: ScenarioSpec = serde_json::from_value(with_map).unwrap();
    let mut cleared = serde_json::to_value(&spec).unwrap();
    cleared["robot"]["motor"]["efficiency_map"] = Value::Null;
    // null after a layer that set the map removes it again.
    let spec2: ScenarioSpec = serde_json::from_value(cleared).unwrap();
    assert!(
        spec2
            .resolve()
            .unwrap()
            .scenario
            .robot
            .motor
            .efficiency_map
            .is_none()
    );

    let e = errors(json!({"robot": {"preset": "awd", "mass_kg": null}, "soil": "sandy_loam"}));
    assert_eq!(e[0].pointer, "/robot/mass_kg");
    assert_eq!(e[0].code, Code::WrongType);
    let e = errors(json!({"robot": null, "soil": "sandy_loam"}));
    assert_eq!(e[0].pointer, "/robot");
}

#[test]
fn errors_name_the_field_the_code_and_the_limit() {
    let base = || json!({"robot": "rwd2", "soil": "clayey_loam"});
    let mut negative_mass = base();
    negative_mass["robot"] = json!({"preset": "rwd2", "mass_kg": -5});
    let e = errors(negative_mass);
    assert_eq!(e.len(), 1);
    assert_eq!(e[0].pointer, "/robot/mass_kg");
    assert_eq!(e[0].code, Code::OutOfRange);
    let limit = e[0].limit.expect("a range error carries its limit");
    assert_eq!((limit.minimum, limit.exclusive_minimum), (0.0, true));

    let mut fraction = base();
    fraction["robot"] = json!({"preset": "awd", "front_weight_fraction": 1.2});
    let e = errors(fraction);
    assert_eq!(e[0].pointer, "/robot/front_weight_fraction");
    assert!(e[0].reason.contains("less than 1"), "{}", e[0].reason);

    let mut unknown = base();
    unknown["robot"] = json!({"preset": "rwd2", "mass_lb": 1000});
    let e = errors(unknown);
    assert_eq!(e[0].pointer, "/robot/mass_lb");
    assert_eq!(e[0].code, Code::UnknownField);

    let mut top = base();
    top["weather"] = json!("rain");
    assert_eq!(pointers(top), ["/weather"]);

    let mut zero_step = base();
    zero_step["numerics"] = json!({"time_step_s": 0});
    assert_eq!(pointers(zero_step), ["/numerics/time_step_s"]);

    let mut wrong_type = base();
    wrong_type["cycle"] = json!({"speed_kmh": "fast"});
    let e = errors(wrong_type);
    assert_eq!(
        (e[0].pointer.as_str(), e[0].code),
        ("/cycle/speed_kmh", Code::WrongType)
    );

    let e = errors(json!({"soil": "sandy_loam"}));
    assert_eq!(
        (e[0].pointer.as_str(), e[0].code),
        ("/robot", Code::Required)
    );
    let e = errors(json!({"robot": "rwd9", "soil": "sandy_loam"}));
    assert_eq!(
        (e[0].pointer.as_str(), e[0].code),
        ("/robot", Code::UnknownValue)
    );
    assert!(
        e[0].reason.contains("rwd1"),
        "lists the presets: {}",
        e[0].reason
    );
    assert_eq!(
        pointers(json!({"robot": {"preset": "rwd9"}, "soil": "sandy_loam"})),
        ["/robot/preset"]
    );
    // A custom robot has no tabulated traction control: the limits must be given.
    let custom = json!({"robot": serde_json::to_value(presets::robot(RobotPreset::Awd)).unwrap(), "soil": "sandy_loam"});
    let e = errors(custom);
    assert_eq!(e[0].pointer, "/controller/slip_limit_front");
    assert!(e[0].reason.contains("preset robot"), "{}", e[0].reason);
}

#[test]
fn every_problem_is_reported_at_once() {
    let e = errors(json!({
        "robot": {"preset": "rwd2", "mass_kg": -1, "wheelbase_m": 0},
        "soil": {"preset": "sandy_loam", "friction_angle_deg": 95},
        "cycle": {"speed_kmh": 40},
    }));
    let p: Vec<&str> = e.iter().map(|e| e.pointer.as_str()).collect();
    for want in [
        "/robot/mass_kg",
        "/robot/wheelbase_m",
        "/soil/friction_angle_deg",
        "/cycle/speed_kmh",
    ] {
        assert!(p.contains(&want), "{want} missing from {p:?}");
    }
}

#[test]
fn non_finite_numbers_are_rejected_by_validation() {
    let mut s = resolve(&json!({"robot": "awd", "soil": "sandy_loam"}))
        .unwrap()
        .into_inner();
    s.implement.set_depth_m = f64::NAN;
    s.robot.wheel_radius_m = f64::INFINITY;
    let e = s.validate().unwrap_err().errors;
    let names: Vec<&str> = e.iter().map(|e| e.pointer.as_str()).collect();
    assert!(
        names.contains(&"/implement/set_depth_m") && names.contains(&"/robot/wheel_radius_m"),
        "{names:?}"
    );
    assert!(e.iter().all(|e| e.code == Code::NotFinite));
}

#[test]
fn user_tables_are_checked() {
    let spec = json!({"robot": {"preset": "awd", "motor": {"efficiency_map": {"speed_rad_s": [0, 100, 50], "torque_nm": [0, 80], "efficiency": [[0.9, 0.9], [0.9, 1.5]]}}}, "soil": "sandy_loam"});
    let p = pointers(spec);
    for want in [
        "/robot/motor/efficiency_map/speed_rad_s",
        "/robot/motor/efficiency_map/efficiency",
        "/robot/motor/efficiency_map/efficiency/1/1",
    ] {
        assert!(p.contains(&want.to_owned()), "{want} missing from {p:?}");
    }
}

#[test]
fn physically_meaningless_inputs_are_rejected() {
    let base = json!({"robot": "rwd2", "soil": "clayey_loam"});
    // Tines above the ground.
    let mut above = base.clone();
    above["implement"] = json!({"set_depth_m": -0.1});
    assert_eq!(pointers(above), ["/implement/set_depth_m"]);
    // Tines buried beyond their length.
    let mut buried = base.clone();
    buried["implement"] = json!({"set_depth_m": 0.3});
    let e = errors(buried);
    assert_eq!(
        (e[0].pointer.as_str(), e[0].code),
        ("/implement/set_depth_m", Code::Inconsistent)
    );
    // A slip limit beyond the slip range [−1, 1].
    let mut slip = base.clone();
    slip["controller"] = json!({"slip_limit_rear": 1.5, "skid_limit": -1.2});
    assert_eq!(
        pointers(slip),
        ["/controller/slip_limit_rear", "/controller/skid_limit"]
    );
    // An actual depth the tines cannot reach.
    let e = request_errors(json!({"scenario": base, "target_depth_m": 0.4}));
    assert_eq!(e.errors[0].pointer, "/target_depth_m");
    assert_eq!(e.errors[0].code, Code::Inconsistent);
    let e = request_errors(json!({"scenario": base, "target_depth_m": -0.05}));
    assert_eq!(e.errors[0].code, Code::OutOfRange);
    // A raised implement works no depth.
    let mut raised = base.clone();
    raised["implement"]["mode"] = json!("raised");
    let e = request_errors(json!({"scenario": raised, "target_depth_m": 0.1}));
    assert_eq!(
        (e.errors[0].pointer.as_str(), e.errors[0].code),
        ("/target_depth_m", Code::Inconsistent)
    );
    assert!(
        e.errors[0].reason.contains("raised"),
        "{}",
        e.errors[0].reason
    );
    raised["implement"]["mode"] = json!("lifted");
    let e = request_errors(json!({"scenario": raised}));
    assert_eq!(e.errors[0].pointer, "/scenario/implement/mode");
    // A gain the controller cannot use.
    let e = request_errors(json!({"scenario": base, "p_gain": -1}));
    assert_eq!(e.errors[0].pointer, "/p_gain");
    let e = request_errors(json!({"scenario": base, "p_gain": "fast"}));
    assert_eq!(
        (e.errors[0].pointer.as_str(), e.errors[0].code),
        ("/p_gain", Code::WrongType)
    );
}

/// The issue's runaway: 0.1 km/h over 5000 m with a 10 µs step and a series at every step
/// would take 7e10 steps; both caps say so, with the field to change.
#[test]
fn the_step_and_series_caps_bound_a_request() {
    let e = request_errors(json!({
        "scenario": {"robot": "awd", "soil": "sandy_loam",
                     "cycle": {"speed_kmh": 0.1, "distance_m": 5000},
                     "numerics": {"time_step_s": 1e-5}},
        "output": {"series_interval_s": 1e-5},
    }));
    let codes: Vec<(&str, Code)> = e
        .errors
        .iter()
        .map(|e| (e.pointer.as_str(), e.code))
        .collect();
    assert_eq!(
        codes,
        [
            ("/scenario/numerics/time_step_s", Code::TooLarge),
            ("/output/series_interval_s", Code::TooLarge)
        ]
    );
    // A fine ground grid over a long cycle.
    let e = errors(
        json!({"robot": "awd", "soil": "sandy_loam", "cycle": {"distance_m": 5000}, "numerics": {"ground_resolution_m": 0.001}}),
    );
    assert_eq!(
        (e[0].pointer.as_str(), e[0].code),
        ("/numerics/ground_resolution_m", Code::TooLarge)
    );
    // Unknown and repeated channels.
    let e = request_errors(
        json!({"scenario": {"robot": "awd", "soil": "sandy_loam"}, "output": {"channels": ["speed_kmh", "warp", "speed_kmh"]}}),
    );
    let p: Vec<&str> = e.errors.iter().map(|e| e.pointer.as_str()).collect();
    assert_eq!(p, ["/output/channels/1", "/output/channels/2"]);
}

/// An implement of three rows validates, runs, and counts its rows; nine rows are too many.
#[test]
fn a_multi_row_implement() {
    let rows = |n: usize| -> Value {
        (0..n)
            .map(|i| json!({"tines": 4, "behind_hitch_m": 1.0 + 0.4 * i as f64}))
            .collect()
    };
    let s = resolve(
        &json!({"robot": "awd", "soil": "sandy_loam", "implement": {"tine_rows": rows(3)}}),
    )
    .unwrap();
    assert_eq!(s.implement.tine_rows.len(), 3);
    let e =
        errors(json!({"robot": "awd", "soil": "sandy_loam", "implement": {"tine_rows": rows(9)}}));
    assert_eq!(e[0].pointer, "/implement/tine_rows");
    let e = errors(
        json!({"robot": "awd", "soil": "sandy_loam", "implement": {"tine_rows": [{"tines": 0, "behind_hitch_m": 1.0}]}}),
    );
    assert_eq!(e[0].pointer, "/implement/tine_rows/0/tines");
}

/// Every preset, and the scenario every preset pair resolves to, survives JSON bit for bit.
#[test]
fn presets_and_scenarios_round_trip_bit_exactly() {
    let catalog = presets::catalog();
    let text = serde_json::to_string(&catalog).unwrap();
    let back: presets::Catalog = serde_json::from_str(&text).unwrap();
    assert_eq!(back, catalog);
    for &r in RobotPreset::ALL {
        for &s in SoilPreset::ALL {
            let scenario = resolve(&json!({"robot": r, "soil": s}))
                .unwrap()
                .into_inner();
            let text = serde_json::to_string(&scenario).unwrap();
            let back: Scenario = serde_json::from_str(&text).unwrap();
            assert_eq!(back, scenario, "{r} on {s}");
            assert_eq!(serde_json::to_string(&back).unwrap(), text);
        }
    }
    for &p in ScenarioPreset::ALL {
        let spec = presets::scenario(p);
        let back: ScenarioSpec =
            serde_json::from_str(&serde_json::to_string(&spec).unwrap()).unwrap();
        assert_eq!(back, spec);
    }
}

/// The normalized request gives every field explicitly: validating it again yields the same
/// scenario, the same normalized form and the same hash; a different request hashes differently.
#[test]
fn normalization_is_a_fixed_point_and_the_hash_is_the_contents() {
    let r = SimulateRequest::from_json(&json!({
        "scenario": {"preset": "script_default", "robot": {"mass_kg": 500.1}},
        "target_depth_m": 0.1,
    }))
    .unwrap()
    .validate()
    .unwrap();
    let again = r.normalized().validate().unwrap();
    assert_eq!(again.scenario(), r.scenario());
    assert_eq!(again.normalized(), r.normalized());
    assert_eq!(again.hash(), r.hash());
    assert!(r.hash().starts_with("sha256:") && r.hash().len() == 7 + 64);
    // Through JSON text too (float_roundtrip keeps every bit).
    let text = serde_json::to_string(r.normalized()).unwrap();
    let parsed: SimulateRequest = serde_json::from_str(&text).unwrap();
    assert_eq!(parsed.validate().unwrap().hash(), r.hash());
    // 0.1 + 0.2 is not 0.3: a one-ulp change is a different request.
    let other = SimulateRequest::from_json(&json!({
        "scenario": {"preset": "script_default", "robot": {"mass_kg": 500.1 + 1e-13}},
        "target_depth_m": 0.1,
    }))
    .unwrap()
    .validate()
    .unwrap();
    assert_ne!(other.hash(), r.hash());
}
