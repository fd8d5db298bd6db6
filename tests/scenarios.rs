//! Scenario resolution and validation: presets, overrides, and errors that name the field.

use serde_json::json;
use tilth::sim::scenario::Drive;
use tilth::sim::spec::resolve;

fn fields(spec: serde_json::Value) -> Vec<String> {
    resolve(&spec)
        .expect_err("must be rejected")
        .errors
        .into_iter()
        .map(|e| e.field)
        .collect()
}

#[test]
fn the_issue_example_is_a_complete_scenario() {
    let s = resolve(&json!({"robot": "RWD2", "soil": "clayey-loam", "implement": {"set_depth_m": 0.074}, "cycle": {"speed_kmh": 8}})).unwrap();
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
    assert_eq!(s.controller.p_gain, 10.0);
}

#[test]
fn a_part_object_overrides_its_preset_field_by_field() {
    let s = resolve(&json!({"robot": {"preset": "RWD2", "mass_kg": 505, "motor": {"max_power_kw": 10}}, "soil": "sandy-loam"})).unwrap();
    assert_eq!(s.robot.mass_kg, 505.0);
    assert_eq!(s.robot.motor.max_power_kw, 10.0);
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
    let s = resolve(&json!({"preset": "script-default"})).unwrap();
    assert_eq!(s.soil.cohesion_pa, 6100.0, "clayey-loam soil parameters");
    assert_eq!(
        s.controller.slip_limit_rear, 0.22,
        "with the sandy-branch limits (MODEL §12 D1)"
    );
    assert_eq!(s.controller.p_gain, 1.0);
    // Overriding one field of a part the scenario preset names keeps that part's preset.
    let s = resolve(&json!({"preset": "script-default", "robot": {"mass_kg": 500}})).unwrap();
    assert_eq!(
        (s.robot.mass_kg, s.robot.front_weight_fraction),
        (500.0, 0.3)
    );
}

#[test]
fn errors_name_the_field_and_the_reason() {
    let base = || json!({"robot": "RWD2", "soil": "clayey-loam"});
    let mut negative_mass = base();
    negative_mass["robot"] = json!({"preset": "RWD2", "mass_kg": -5});
    assert_eq!(fields(negative_mass), ["robot.mass_kg"]);

    let mut fraction = base();
    fraction["robot"] = json!({"preset": "AWD", "front_weight_fraction": 1.2});
    let err = resolve(&fraction).unwrap_err();
    assert_eq!(err.errors[0].field, "robot.front_weight_fraction");
    assert!(
        err.errors[0].reason.contains("between 0 and 1"),
        "{}",
        err.errors[0].reason
    );

    let mut unknown = base();
    unknown["robot"] = json!({"preset": "RWD2", "mass_lb": 1000});
    let err = resolve(&unknown).unwrap_err();
    assert_eq!(err.errors[0].field, "robot.mass_lb");
    assert!(
        err.errors[0].reason.starts_with("unknown field"),
        "{}",
        err.errors[0].reason
    );

    let mut top = base();
    top["weather"] = json!("rain");
    assert_eq!(fields(top), ["weather"]);

    let mut zero_step = base();
    zero_step["numerics"] = json!({"time_step_s": 0});
    assert!(
        fields(zero_step)
            .iter()
            .all(|f| f == "numerics.time_step_s")
    );

    let mut wrong_type = base();
    wrong_type["cycle"] = json!({"speed_kmh": "fast"});
    assert_eq!(fields(wrong_type), ["cycle.speed_kmh"]);

    assert_eq!(fields(json!({"soil": "sandy-loam"})), ["robot"]);
    assert_eq!(
        fields(json!({"robot": "RWD9", "soil": "sandy-loam"})),
        ["robot"]
    );
    assert_eq!(
        fields(json!({"robot": {"preset": "RWD9"}, "soil": "sandy-loam"})),
        ["robot.preset"]
    );
    // A custom robot has no traction-control preset: the limits must be given.
    let custom = json!({"robot": serde_json::to_value(tilth::sim::presets::robot("AWD")).unwrap(), "soil": "sandy-loam"});
    let err = resolve(&custom).unwrap_err();
    assert_eq!(err.errors[0].field, "controller.slip_limit_front");
}

#[test]
fn non_finite_numbers_are_rejected_by_validation() {
    let mut s = resolve(&json!({"robot": "AWD", "soil": "sandy-loam"})).unwrap();
    s.implement.set_depth_m = f64::NAN;
    s.robot.wheel_radius_m = f64::INFINITY;
    let err = s.validate().unwrap_err();
    let names: Vec<&str> = err.errors.iter().map(|e| e.field.as_str()).collect();
    assert!(
        names.contains(&"implement.set_depth_m") && names.contains(&"robot.wheel_radius_m"),
        "{names:?}"
    );
    assert!(err.errors.iter().all(|e| e.reason.contains("finite")));
}

#[test]
fn user_tables_are_checked() {
    let spec = json!({"robot": {"preset": "AWD", "motor": {"efficiency_map": {"speed_rad_s": [0, 100, 50], "torque_nm": [0, 80], "efficiency": [[0.9, 0.9], [0.9, 1.5]]}}}, "soil": "sandy-loam"});
    let f = fields(spec);
    assert!(
        f.contains(&"robot.motor.efficiency_map.speed_rad_s".to_owned()),
        "{f:?}"
    );
    assert!(
        f.contains(&"robot.motor.efficiency_map.efficiency".to_owned()),
        "{f:?}"
    );
    assert!(
        f.contains(&"robot.motor.efficiency_map.efficiency[1]".to_owned()),
        "{f:?}"
    );
}
