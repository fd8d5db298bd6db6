//! The `tilth` command line.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Args, Parser, Subcommand};
use serde_json::{json, Value};

use crate::sim::{self, presets, spec, Outcome};

#[derive(Parser)]
#[command(name = "tilth", version, about = "Energy use of battery-electric field robots pulling a tine harrow over deformable soil")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate one scenario and print its energy use and whether the robot did the job.
    Run(RunArgs),
    /// Single-wheel test rig: sinkage, force and torque against slip at a fixed vertical load.
    Wheel(WheelArgs),
    /// List the built-in presets (robots, soils, implements, cycles, whole scenarios).
    Presets(PresetsArgs),
}

#[derive(Args)]
struct RunArgs {
    /// Scenario file (JSON); the flags below override it.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Robot preset: RWD1, RWD2, FWD1, FWD2, AWD.
    #[arg(long)]
    robot: Option<String>,
    /// Soil preset: sandy-loam, clayey-loam.
    #[arg(long)]
    soil: Option<String>,
    /// Set tine depth [m] (tip depth at nominal height).
    #[arg(long)]
    set_depth_m: Option<f64>,
    /// Target (cruise) speed [km/h].
    #[arg(long)]
    speed_kmh: Option<f64>,
    /// Proportional gain of the speed controller.
    #[arg(long)]
    p_gain: Option<f64>,
    /// Main-cycle distance [m].
    #[arg(long)]
    distance_m: Option<f64>,
    /// Contact quadrature: trapezoid (reference) or gauss_legendre.
    #[arg(long)]
    quadrature: Option<String>,
    /// Integration step [s].
    #[arg(long)]
    time_step_s: Option<f64>,
    /// Motor efficiency map (JSON, the shape of reference/motor_efficiency_*.json) of ONE AWD
    /// motor; stretched ×2 in torque for the single-motor layouts (MODEL §10.1).
    #[arg(long)]
    motor_efficiency: Option<PathBuf>,
    /// Maximum-torque curve (JSON) of ONE AWD motor; ×2 torque for the single-motor layouts.
    #[arg(long)]
    motor_torque_curve: Option<PathBuf>,
    /// Battery tables (JSON, the shape of reference/battery_*.json).
    #[arg(long)]
    battery: Option<PathBuf>,
    /// Write the time series as CSV to this file.
    #[arg(long)]
    series: Option<PathBuf>,
    /// Time-series interval [s].
    #[arg(long)]
    series_interval_s: Option<f64>,
    /// Print the resolved scenario as JSON and exit.
    #[arg(long)]
    print_scenario: bool,
    /// Print one JSON object instead of the summary.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct WheelArgs {
    #[arg(long, default_value = "sandy-loam")]
    soil: String,
    #[arg(long, default_value_t = 0.3175)]
    radius_m: f64,
    #[arg(long, default_value_t = 0.2032)]
    width_m: f64,
    /// Vertical load per wheel [N].
    #[arg(long, default_value_t = 1500.0)]
    load_n: f64,
    /// Slip range FROM:TO:STEP.
    #[arg(long, default_value = "-0.3:0.5:0.05")]
    slip: String,
    /// Contact quadrature: trapezoid or gauss_legendre.
    #[arg(long, default_value = "trapezoid")]
    quadrature: String,
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct PresetsArgs {
    /// Print the full preset contents as JSON.
    #[arg(long)]
    json: bool,
}

/// A CLI failure: message and exit code 2 for bad input, 1 otherwise.
struct Failure(String, u8);

impl<E: std::fmt::Display> From<E> for Failure {
    fn from(e: E) -> Self {
        Failure(e.to_string(), 2)
    }
}

pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(a) => run(a),
        Command::Wheel(a) => wheel(a),
        Command::Presets(a) => list_presets(a),
    };
    match result {
        Ok(code) => code,
        Err(Failure(msg, code)) => {
            eprintln!("tilth: {msg}");
            ExitCode::from(code)
        }
    }
}

fn read_json(path: &Path) -> Result<Value, Failure> {
    let text = std::fs::read_to_string(path).map_err(|e| Failure(format!("{}: {e}", path.display()), 2))?;
    serde_json::from_str(&text).map_err(|e| Failure(format!("{}: not valid JSON: {e}", path.display()), 2))
}

/// Sets `value` at a dotted `path` of the spec, creating objects on the way. A part given as a
/// preset name becomes `{"preset": name}` first.
fn set(spec: &mut Value, path: &str, value: Value) {
    let mut node = spec;
    let parts: Vec<&str> = path.split('.').collect();
    for (i, key) in parts.iter().enumerate() {
        if let Value::String(name) = node {
            *node = json!({ "preset": name.clone() });
        }
        if !node.is_object() {
            *node = json!({});
        }
        let obj = node.as_object_mut().expect("object");
        if i + 1 == parts.len() {
            obj.insert((*key).to_owned(), value);
            return;
        }
        node = obj.entry(*key).or_insert_with(|| json!({}));
    }
}

/// Scales a motor table of one AWD motor for the robot's layout: ×2 torque for one motor
/// driving a single axle (MODEL §10.1).
fn torque_scale(spec: &Value) -> Result<f64, Failure> {
    let scenario = spec::resolve(spec).map_err(|e| Failure(e.to_string(), 2))?;
    Ok(if scenario.robot.drive == sim::scenario::Drive::Awd { 1.0 } else { 2.0 })
}

fn run_spec(a: &RunArgs) -> Result<Value, Failure> {
    let mut spec = match &a.scenario {
        Some(p) => read_json(p)?,
        None => json!({}),
    };
    if let Some(r) = &a.robot {
        match spec.get("robot") {
            Some(Value::Object(_)) => set(&mut spec, "robot.preset", json!(r)),
            _ => set(&mut spec, "robot", json!(r)),
        }
    }
    if let Some(s) = &a.soil {
        match spec.get("soil") {
            Some(Value::Object(_)) => set(&mut spec, "soil.preset", json!(s)),
            _ => set(&mut spec, "soil", json!(s)),
        }
    }
    let numbers = [
        ("implement.set_depth_m", a.set_depth_m),
        ("cycle.speed_kmh", a.speed_kmh),
        ("cycle.distance_m", a.distance_m),
        ("controller.p_gain", a.p_gain),
        ("numerics.time_step_s", a.time_step_s),
        ("numerics.series_interval_s", a.series_interval_s),
    ];
    for (path, v) in numbers {
        if let Some(v) = v {
            // JSON has no NaN or infinity: pass those as strings so validation names the field.
            let v = serde_json::Number::from_f64(v).map(Value::Number).unwrap_or_else(|| json!(v.to_string()));
            set(&mut spec, path, v);
        }
    }
    if let Some(q) = &a.quadrature {
        set(&mut spec, "numerics.quadrature", json!(q));
    }
    if a.motor_efficiency.is_some() || a.motor_torque_curve.is_some() {
        let scale = torque_scale(&spec)?;
        if let Some(p) = &a.motor_efficiency {
            let mut map = read_json(p)?;
            if let Some(t) = map.get_mut("torque_nm").and_then(Value::as_array_mut) {
                for x in t.iter_mut() {
                    *x = json!(x.as_f64().unwrap_or(f64::NAN) * scale);
                }
            }
            set(&mut spec, "robot.motor.efficiency_map", map);
        }
        if let Some(p) = &a.motor_torque_curve {
            let mut curve = read_json(p)?;
            if let Some(t) = curve.get_mut("max_torque_nm").and_then(Value::as_array_mut) {
                for x in t.iter_mut() {
                    *x = json!(x.as_f64().unwrap_or(f64::NAN) * scale);
                }
            }
            set(&mut spec, "robot.motor.torque_curve", curve);
        }
    }
    if let Some(p) = &a.battery {
        let table = read_json(p)?;
        if let Some(cap) = table.get("capacity_ah") {
            set(&mut spec, "robot.battery.capacity_ah", cap.clone());
        }
        set(&mut spec, "robot.battery.table", table);
    }
    if a.series.is_none() && a.series_interval_s.is_none() {
        set(&mut spec, "numerics.series_interval_s", Value::Null);
    }
    Ok(spec)
}

fn run(a: RunArgs) -> Result<ExitCode, Failure> {
    let spec = run_spec(&a)?;
    let scenario = spec::resolve(&spec).map_err(|e| Failure(e.to_string(), 2))?;
    if a.print_scenario {
        println!("{}", serde_json::to_string_pretty(&scenario)?);
        return Ok(ExitCode::SUCCESS);
    }
    let started = Instant::now();
    let outcome = sim::simulate(&scenario, &mut sim::Unobserved).map_err(|e| Failure(e.to_string(), 1))?;
    let wall = started.elapsed().as_secs_f64();
    if let (Some(path), Some(series)) = (&a.series, &outcome.series) {
        write_series_csv(path, series).map_err(|e| Failure(format!("{}: {e}", path.display()), 1))?;
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report(&outcome, wall))?);
    } else {
        print_summary(&scenario, &outcome, wall);
    }
    Ok(ExitCode::SUCCESS)
}

/// The JSON report: the outcome without its series, plus the wall time.
fn report(outcome: &Outcome, wall_time_s: f64) -> Value {
    let mut v = serde_json::to_value(Outcome { series: None, ..outcome.clone() }).expect("outcome serializes");
    v["wall_time_s"] = json!(wall_time_s);
    v
}

fn write_series_csv(path: &Path, s: &sim::outcome::Series) -> std::io::Result<()> {
    use std::io::Write;
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(w, "{}", sim::outcome::Series::COLUMNS.join(","))?;
    for i in 0..s.len() {
        let row: Vec<String> = s.row(i).iter().map(|v| format!("{v}")).collect();
        writeln!(w, "{}", row.join(","))?;
    }
    w.flush()
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "—".to_owned(), |v| format!("{v:.digits$}"))
}

fn print_summary(s: &sim::Scenario, o: &Outcome, wall: f64) {
    println!(
        "{:?} on soil c={} Pa φ={}°, set depth {:.3} m, {} km/h, P gain {}",
        s.robot.drive, s.soil.cohesion_pa, s.soil.friction_angle_deg, s.implement.set_depth_m, s.cycle.speed_kmh, o.p_gain
    );
    match o.failure_reason {
        None => println!("result        success (98 % of the target after {} s)", opt(o.time_to_target_s, 2)),
        Some(r) => println!("result        FAILED: {} — {}", serde_json::to_string(&r).unwrap_or_default().trim_matches('"'), o.failure_detail.as_deref().unwrap_or("")),
    }
    println!("energy        {} Wh/km, {} kWh/ha, {} ha per charge", opt(o.wh_per_km, 1), opt(o.kwh_per_ha, 3), opt(o.ha_per_charge, 2));
    println!("main cycle    {} s, {} m, {} Wh, regenerated {:.4} Wh", opt(o.cycle_duration_s, 2), opt(o.main_cycle_distance_m, 2), opt(o.main_cycle_energy_wh, 2), o.regenerated_wh);
    if let Some(l) = &o.losses_wh_per_km {
        println!(
            "losses Wh/km  robot tires {:.1}, harrow tires {:.1}, tines {:.1}, motor {:.1}, drivetrain {:.1}, brakes {:.2}, battery {:.2}, auxiliary {:.1}",
            l.robot_tires, l.harrow_tires, l.tines, l.motor, l.drivetrain, l.brakes, l.battery, l.auxiliary
        );
        println!("balance       residual {:.2e} of the battery energy", o.energy_balance_residual.unwrap_or(f64::NAN));
    }
    if let Some(c) = &o.constant_speed {
        println!(
            "cruise        {:.2} km/h, slip front {:.3} rear {:.3}, draft {:.0} N, tine depth {:.1} cm (front {:.1}, back {:.1})",
            c.speed_kmh, c.slip_front, c.slip_rear, c.draft_force_n, 100.0 * c.tine_depth_m, 100.0 * c.tine_depth_front_m, 100.0 * c.tine_depth_back_m
        );
        println!("motors        front {:.2} kW / {:.1} N·m, rear {:.2} kW / {:.1} N·m", c.motor_power_front_kw, c.motor_torque_front_nm, c.motor_power_rear_kw, c.motor_torque_rear_nm);
    }
    println!("simulated     {:.2} s in {:.3} s wall (real-time factor {:.0})", o.simulated_time_s, wall, o.simulated_time_s / wall);
}

fn wheel(_a: WheelArgs) -> Result<ExitCode, Failure> {
    Err(Failure("not yet".into(), 1))
}

fn list_presets(a: PresetsArgs) -> Result<ExitCode, Failure> {
    if a.json {
        let robots: serde_json::Map<String, Value> = presets::ROBOTS.iter().map(|n| (n.to_string(), serde_json::to_value(presets::robot(n)).unwrap())).collect();
        let soils: serde_json::Map<String, Value> = presets::SOILS.iter().map(|n| (n.to_string(), serde_json::to_value(presets::soil(n)).unwrap())).collect();
        println!("{}", serde_json::to_string_pretty(&json!({"robots": robots, "soils": soils}))?);
        return Ok(ExitCode::SUCCESS);
    }
    println!("robots: {}", presets::ROBOTS.join(", "));
    println!("soils: {}", presets::SOILS.join(", "));
    Ok(ExitCode::SUCCESS)
}
