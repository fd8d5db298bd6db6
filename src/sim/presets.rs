//! Built-in presets: the five robots and two soils of the study, the paper harrow and cycle
//! (MODEL §1). tilth's own motor and battery models stand behind the robots' drives; no
//! reference data table is embedded.

use super::scenario::*;
use super::wheel_soil::Quadrature;

pub const ROBOTS: [&str; 5] = ["RWD1", "RWD2", "FWD1", "FWD2", "AWD"];
pub const SOILS: [&str; 2] = ["sandy-loam", "clayey-loam"];
pub const IMPLEMENTS: [&str; 1] = ["paper-harrow"];
pub const CYCLES: [&str; 1] = ["paper"];
/// Whole-scenario presets.
pub const SCENARIOS: [&str; 1] = ["script-default"];

/// The scenario's P gain when none is given: what a plain `simulate` uses, and where the gain
/// search of `calibrate` starts (the CLI and studies search by default).
pub const DEFAULT_P_GAIN: f64 = 10.0;

/// The study's robots (MODEL §1.2–1.3).
pub fn robot(name: &str) -> Option<Robot> {
    let (drive, front_weight_fraction, front_inertia, rear_inertia, mass_kg) = match name {
        "RWD1" => (Drive::Rwd, 0.4, 6.0, 15.0, 490.0),
        "RWD2" => (Drive::Rwd, 0.3, 6.0, 15.0, 490.0),
        "FWD1" => (Drive::Fwd, 0.6, 15.0, 6.0, 490.0),
        "FWD2" => (Drive::Fwd, 0.7, 15.0, 6.0, 490.0),
        "AWD" => (Drive::Awd, 0.5, 15.0, 15.0, 520.0),
        _ => return None,
    };
    let front_brake_fraction = match drive {
        Drive::Rwd => 0.0,
        Drive::Fwd => 1.0,
        Drive::Awd => 0.5,
    };
    // MODEL §10.1: one 160 N·m / 12 kW motor for a single driven axle, two 80 N·m / 6 kW
    // motors for AWD; 3000 rpm maximum speed.
    let (max_torque_nm, max_power_kw) = if drive == Drive::Awd {
        (80.0, 6.0)
    } else {
        (160.0, 12.0)
    };
    Some(Robot {
        drive,
        mass_kg,
        front_weight_fraction,
        wheelbase_m: 1.29,
        cog_height_m: 0.6,
        pitch_inertia_kg_m2: 150.0,
        wheel_radius_m: 0.635 / 2.0,
        wheel_width_m: 0.2032,
        front_axle_inertia_kg_m2: front_inertia,
        rear_axle_inertia_kg_m2: rear_inertia,
        front_brake_fraction,
        brake_force_per_weight: 1.0,
        axle_damping_n_s_per_m: 5000.0,
        hitch: Hitch {
            behind_rear_axle_m: 0.4,
            below_cog_m: 0.3,
        },
        motor: Motor {
            max_torque_nm,
            max_power_kw,
            max_speed_rad_s: 100.0 * std::f64::consts::PI,
            torque_curve: None,
            efficiency_map: None,
        },
        final_drive: FinalDrive {
            ratio: 17.9542,
            efficiency: 0.98,
        },
        battery: Battery {
            capacity_ah: 360.0,
            cells_in_series: 13,
            initial_soc: 0.8,
            table: None,
        },
        auxiliary_power_w: 200.0,
    })
}

/// The study's soils (MODEL §1.4, the paper's Tables 4 and 5), selected by name (§12 D1).
pub fn soil(name: &str) -> Option<Soil> {
    let (
        cohesion_pa,
        cohesive_modulus,
        frictional_modulus,
        friction_angle_deg,
        shear_modulus_m,
        unit_weight_n_m3,
    ) = match name {
        "sandy-loam" => (3300.0, 24.45, 96.34, 33.7, 0.0076, 15196.0),
        "clayey-loam" => (6100.0, 4.43, 87.60, 26.6, 0.0037, 16324.0),
        _ => return None,
    };
    Some(Soil {
        cohesion_pa,
        cohesive_modulus,
        frictional_modulus,
        friction_angle_deg,
        shear_modulus_m,
        unit_weight_n_m3,
        tine_friction: 0.35,
        contact: ContactConstants {
            c0: 0.4,
            c1: 0.2,
            n0: 0.8,
            n1: 0.6,
            exit_angle_deg: -1.0,
            theta_m_max_factor: 0.9,
            skid_blend_width: 0.1,
            skid_blend_exponent: 3.0,
        },
        multipass: Multipass {
            k1: 0.1178,
            k2: 0.1672,
            k3: 0.0348,
        },
    })
}

/// Traction-control slip limits (front, rear) of a robot on a soil: the tabulated optimum
/// minus 0.02 (MODEL §1.5), each soil paired with its own limits (§12 D1).
pub fn slip_limits(robot: &str, soil: &str) -> Option<(f64, f64)> {
    let sandy = match soil {
        "sandy-loam" => true,
        "clayey-loam" => false,
        _ => return None,
    };
    let (sandy_limits, clayey_limits) = match robot {
        "RWD1" => ((0.24, 0.24), (0.10, 0.10)),
        "RWD2" => ((0.22, 0.22), (0.09, 0.09)),
        "FWD1" => ((0.28, 0.28), (0.15, 0.15)),
        "FWD2" => ((0.26, 0.26), (0.13, 0.13)),
        "AWD" => ((0.31, 0.25), (0.18, 0.12)),
        _ => return None,
    };
    Some(if sandy { sandy_limits } else { clayey_limits })
}

/// The study's two-row tine harrow (MODEL §1.3, §1.6) at the script's set depth.
pub fn implement(name: &str) -> Option<Implement> {
    if name != "paper-harrow" {
        return None;
    }
    Some(Implement {
        mass_kg: 200.0,
        pitch_inertia_kg_m2: 20.0,
        cog_behind_hitch_m: 1.3,
        cog_below_hitch_m: 0.08,
        working_width_m: 1.3,
        wheel_radius_m: 0.5842 / 2.0,
        wheel_width_m: 0.1778,
        wheel_inertia_kg_m2: 1.0,
        wheel_behind_hitch_m: 1.5,
        wheel_damping_n_s_per_m: 5000.0,
        tine_rows: vec![
            TineRow {
                tines: 5,
                behind_hitch_m: 1.2,
            },
            TineRow {
                tines: 5,
                behind_hitch_m: 2.0,
            },
        ],
        rut_tines_per_row: 1,
        tine_length_m: 0.25,
        tine_width_m: 0.02,
        tine_angle_deg: 25.0,
        set_depth_m: 0.074,
        tine_vertical_damping_n_s_per_m: 0.0,
    })
}

/// The study's cycle (MODEL §1.1, §2.6, §9.1) at 8 km/h.
pub fn cycle(name: &str) -> Option<Cycle> {
    if name != "paper" {
        return None;
    }
    Some(Cycle {
        speed_kmh: 8.0,
        distance_m: 100.0,
        acceleration_m_s2: 0.1 * 9.81,
        deceleration_m_s2: 0.15 * 9.81,
        settle_time_s: 5.0,
        pre_cycle: PreCycle {
            speed_kmh: 5.0,
            distance_m: 3.0,
            acceleration_m_s2: 0.1 * 9.81,
            deceleration_m_s2: 0.15 * 9.81,
        },
        main_cycle_delay_s: 5.0,
        end_delay_s: 4.0,
        time_limit_factor: 4.0,
    })
}

pub fn numerics() -> Numerics {
    Numerics {
        time_step_s: 1e-3,
        quadrature: Quadrature::default(),
        trapezoid_points_per_degree: 2.0,
        ground_resolution_m: 0.01,
        series_interval_s: Some(0.05),
        stall_timeout_s: 30.0,
    }
}

pub fn options() -> ModelOptions {
    ModelOptions {
        tine_angle: TineAngle::Reference,
        second_pass: SecondPass::FrontWheel,
        traction_control_factor: TractionControlFactor::Monotone,
        pitch_moment_arms: PitchMomentArms::Held,
    }
}

/// Controller defaults; the slip limits are known only for a preset robot on a preset soil.
pub fn controller(limits: Option<(f64, f64)>) -> serde_json::Value {
    let mut v = serde_json::json!({
        "p_gain": DEFAULT_P_GAIN,
        "skid_limit": -0.2,
        "awd_rear_bias": 1.5,
    });
    if let Some((front, rear)) = limits {
        v["slip_limit_front"] = front.into();
        v["slip_limit_rear"] = rear.into();
    }
    v
}

/// A whole-scenario preset, as the JSON a user would write.
pub fn scenario(name: &str) -> Option<serde_json::Value> {
    match name {
        // MODEL §13 item 10: the public run script as shipped — robot 2 on clayey-loam soil
        // with the sandy-branch traction-control limits (D1), X_p 1.5, P 1, set depth 0.074 m,
        // 8 km/h.
        "script-default" => Some(serde_json::json!({
            "robot": "RWD2",
            "soil": "clayey-loam",
            "implement": {"set_depth_m": 0.074},
            "cycle": {"speed_kmh": 8.0},
            "controller": {"p_gain": 1.0, "slip_limit_front": 0.22, "slip_limit_rear": 0.22, "awd_rear_bias": 1.5},
        })),
        _ => None,
    }
}

/// Every preset with its full values, as `tilth presets --json` prints and `GET /api/v1/presets`
/// answers.
pub fn catalog() -> serde_json::Value {
    use serde_json::{Map, Value, json};
    let map = |names: &[&str], f: &dyn Fn(&str) -> Value| -> Map<String, Value> {
        names.iter().map(|n| (n.to_string(), f(n))).collect()
    };
    let to = |v: Option<Value>| v.expect("listed presets exist");
    let limits = map(&ROBOTS, &|r| {
        Value::Object(map(&SOILS, &|s| {
            let (front, rear) = slip_limits(r, s).expect("every preset pair has limits");
            json!({"slip_limit_front": front, "slip_limit_rear": rear})
        }))
    });
    json!({
        "robots": map(&ROBOTS, &|n| to(robot(n).map(|x| json!(x)))),
        "soils": map(&SOILS, &|n| to(soil(n).map(|x| json!(x)))),
        "implements": map(&IMPLEMENTS, &|n| to(implement(n).map(|x| json!(x)))),
        "cycles": map(&CYCLES, &|n| to(cycle(n).map(|x| json!(x)))),
        "traction_control_limits": limits,
        "scenarios": map(&SCENARIOS, &|n| to(scenario(n))),
        "numerics": json!(numerics()),
        "options": json!(options()),
    })
}
