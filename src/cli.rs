//! The `tilth` command line.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Args, Parser, Subcommand};
use serde_json::{Value, json};

use crate::sim::calibrate::{self, DepthChoice, GainChoice};
use crate::sim::{self, Outcome, presets, spec};

#[derive(Parser)]
#[command(
    name = "tilth",
    version,
    about = "Energy use of battery-electric field robots pulling a tine harrow over deformable soil"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate one scenario and print its energy use and whether the robot did the job.
    Run(Box<RunArgs>),
    /// Single-wheel test rig: sinkage, force and torque against slip at a fixed vertical load.
    Wheel(WheelArgs),
    /// List the built-in presets (robots, soils, implements, cycles, whole scenarios).
    Presets(PresetsArgs),
    /// Run a study: the paper's 120 calibrated cases, or a grid of your own.
    Study(StudyArgs),
}

#[derive(Args)]
struct StudyArgs {
    /// The paper's study: 5 robots × 2 soils × 5/10/15 cm × 4/6/8/10 km/h, each case calibrated
    /// to its actual depth with its own lowest succeeding gain.
    #[arg(long, conflicts_with = "grid")]
    paper: bool,
    /// A study file (JSON): a grid {"robots", "soils", "target_depths_m" or "set_depths_m",
    /// "speeds_kmh", "overrides", "p_gain"} or {"cases": [{"scenario", "target_depth_m", "p_gain"}]}.
    #[arg(long)]
    grid: Option<PathBuf>,
    /// Compare a grid study with the paper's published figures too (for variants of the
    /// paper's study: other options, gains, maps).
    #[arg(long)]
    compare: bool,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Print one JSON object instead of the report.
    #[arg(long)]
    json: bool,
    /// Also write the report as Markdown to this file.
    #[arg(long)]
    out: Option<PathBuf>,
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
    /// Set tine depth [m]: the tip depth when robot and harrow stand at nominal height.
    #[arg(long, conflicts_with = "tine_depth_m")]
    set_depth_m: Option<f64>,
    /// Actual average tine depth [m] over the constant-speed section, as the study reports
    /// depths; tilth finds the set depth that gives it (within 2 mm).
    #[arg(long)]
    tine_depth_m: Option<f64>,
    /// Target (cruise) speed [km/h].
    #[arg(long)]
    speed_kmh: Option<f64>,
    /// Proportional gain of the speed controller, or `auto`: the lowest gain (up to 30) with
    /// which the robot reaches the target speed. Default: the scenario file's
    /// `controller.p_gain` if it sets one, else `auto`.
    #[arg(long, value_parser = parse_gain)]
    p_gain: Option<GainChoice>,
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
    #[arg(long, default_value = "-0.3:0.5:0.05", allow_hyphen_values = true)]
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

fn parse_gain(text: &str) -> Result<GainChoice, String> {
    if text == "auto" {
        return Ok(GainChoice::AUTO);
    }
    match text.parse::<f64>() {
        Ok(g) if g.is_finite() && g > 0.0 => Ok(GainChoice::Fixed(g)),
        _ => Err(format!(
            "expected a positive number or \"auto\", got \"{text}\""
        )),
    }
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
        Command::Run(a) => run(*a),
        Command::Wheel(a) => wheel(a),
        Command::Presets(a) => list_presets(a),
        Command::Study(a) => study(a),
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
    let text = std::fs::read_to_string(path)
        .map_err(|e| Failure(format!("{}: {e}", path.display()), 2))?;
    serde_json::from_str(&text)
        .map_err(|e| Failure(format!("{}: not valid JSON: {e}", path.display()), 2))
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
    Ok(if scenario.robot.drive == sim::scenario::Drive::Awd {
        1.0
    } else {
        2.0
    })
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
        ("numerics.time_step_s", a.time_step_s),
        ("numerics.series_interval_s", a.series_interval_s),
    ];
    for (path, v) in numbers {
        if let Some(v) = v {
            // JSON has no NaN or infinity: pass those as strings so validation names the field.
            let v = serde_json::Number::from_f64(v)
                .map(Value::Number)
                .unwrap_or_else(|| json!(v.to_string()));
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
    let mut scenario = spec::resolve(&spec).map_err(|e| Failure(e.to_string(), 2))?;
    if a.print_scenario {
        println!("{}", serde_json::to_string_pretty(&scenario)?);
        return Ok(ExitCode::SUCCESS);
    }
    let gain = match a.p_gain {
        Some(g) => g,
        None if spec.pointer("/controller/p_gain").is_some() => {
            GainChoice::Fixed(scenario.controller.p_gain)
        }
        None => GainChoice::AUTO,
    };
    if let GainChoice::Fixed(g) = gain {
        scenario.controller.p_gain = g;
    }
    if let Some(t) = a.tine_depth_m
        && !(t.is_finite() && (0.0..=0.4).contains(&t))
    {
        return Err(Failure(
            format!("--tine-depth-m: must be between 0 and 0.4 m, got {t}"),
            2,
        ));
    }
    scenario.validate().map_err(|e| Failure(e.to_string(), 2))?;
    let depth = a.tine_depth_m.map_or(DepthChoice::Set, DepthChoice::Target);
    let started = Instant::now();
    let calibrated = calibrate::calibrate(&scenario, depth, gain, &mut sim::Unobserved)
        .map_err(|e| Failure(e.to_string(), 1))?;
    let wall = started.elapsed().as_secs_f64();
    let scenario = calibrated.scenario;
    let outcome = calibrated.outcome;
    if let (Some(path), Some(series)) = (&a.series, &outcome.series) {
        write_series_csv(path, series)
            .map_err(|e| Failure(format!("{}: {e}", path.display()), 1))?;
    }
    if a.json {
        let mut v = report(&outcome, wall);
        v["set_depth_m"] = json!(scenario.implement.set_depth_m);
        v["calibration"] = json!({"depth": calibrated.depth, "gain": calibrated.gain, "effort": calibrated.effort});
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        print_summary(&scenario, &outcome, wall);
        let e = calibrated.effort;
        if e.runs > 1 {
            println!(
                "calibration   {} runs, {:.1} simulated s in all",
                e.runs, e.simulated_s
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// The JSON report: the outcome without its series, plus the wall time.
fn report(outcome: &Outcome, wall_time_s: f64) -> Value {
    let mut v = serde_json::to_value(Outcome {
        series: None,
        ..outcome.clone()
    })
    .expect("outcome serializes");
    v["wall_time_s"] = json!(wall_time_s);
    v
}

/// The series as CSV: a header of `name [unit]` per column, then one row per sample.
fn write_series_csv(path: &Path, s: &sim::outcome::Series) -> std::io::Result<()> {
    use std::io::Write;
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(w, "{}", s.csv_header().join(","))?;
    for i in 0..s.len() {
        let row: Vec<String> = s.row(i).iter().map(|v| format!("{v}")).collect();
        writeln!(w, "{}", row.join(","))?;
    }
    w.flush()
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "—".to_owned(), |v| format!("{v:.digits$}"))
}

/// The summary: the verdict first; the energy metrics only for a successful run.
fn print_summary(s: &sim::Scenario, o: &Outcome, wall: f64) {
    match &o.failure {
        None => println!(
            "SUCCESS       98 % of the target speed {} s into the main cycle",
            opt(o.time_to_target_s, 2)
        ),
        Some(f) => println!(
            "FAILED        {} — {}",
            serde_json::to_string(&f.reason)
                .unwrap_or_default()
                .trim_matches('"'),
            f.detail
        ),
    }
    println!(
        "scenario      {} on soil c={} Pa φ={}°, set depth {:.3} m, {} km/h, P gain {}",
        s.robot.drive,
        s.soil.cohesion_pa,
        s.soil.friction_angle_deg,
        s.implement.set_depth_m,
        s.cycle.speed_kmh,
        o.p_gain
    );
    if let Some(c) = &o.main_cycle {
        println!(
            "energy        {:.1} Wh/km, {:.3} kWh/ha, {:.2} ha per charge",
            c.energy_consumption_wh_per_km, c.energy_consumption_kwh_per_ha, c.area_per_charge_ha
        );
        println!(
            "main cycle    {:.2} s, {:.2} m, {:.2} Wh, regenerated {:.4} Wh",
            c.duration_s, c.distance_m, c.battery_energy_wh, c.regenerated_energy_wh
        );
        let losses: Vec<String> = c
            .losses_per_km
            .items()
            .iter()
            .map(|(name, v)| format!("{} {v:.2}", name.replace('_', " ")))
            .collect();
        println!("losses Wh/km  {}", losses.join(", "));
        println!(
            "balance       residual {:.2e} of the battery energy",
            c.energy_balance_residual
        );
    } else if let Some(v) = o.peak_speed_kmh {
        println!("main cycle    at most {v:.2} km/h");
    }
    if let Some(c) = &o.constant_speed {
        let rows: Vec<String> = c
            .tine_rows
            .iter()
            .map(|r| format!("{:.1}", 100.0 * r.depth_m))
            .collect();
        println!(
            "cruise        {:.2} km/h, slip front {:.3} rear {:.3}, hook draft {:.0} N, tine depth {:.1} cm (rows {})",
            c.speed_kmh,
            c.front_axle_slip,
            c.rear_axle_slip,
            c.hook_draft_force_n,
            100.0 * c.tine_depth_m,
            rows.join(", ")
        );
        println!(
            "motors        front {:.0} W / {:.1} N·m, rear {:.0} W / {:.1} N·m",
            c.front_motor_power_w,
            c.front_motor_torque_nm,
            c.rear_motor_power_w,
            c.rear_motor_torque_nm
        );
    }
    println!(
        "simulated     {:.2} s in {:.3} s wall (real-time factor {:.0})",
        o.simulated_time_s,
        wall,
        o.simulated_time_s / wall
    );
}

/// Parses FROM:TO:STEP into the inclusive list of values.
fn parse_range(text: &str) -> Result<Vec<f64>, Failure> {
    let bad = || {
        Failure(
            format!("--slip: expected FROM:TO:STEP with STEP > 0 and FROM <= TO, got \"{text}\""),
            2,
        )
    };
    let parts: Vec<f64> = text
        .split(':')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| bad())?;
    let [from, to, step] = parts[..] else {
        return Err(bad());
    };
    if !(step > 0.0 && from <= to && from.is_finite() && to.is_finite())
        || (to - from) / step > 10_000.0
    {
        return Err(bad());
    }
    let n = ((to - from) / step + 1e-9).floor() as usize;
    Ok((0..=n).map(|i| from + step * i as f64).collect())
}

fn wheel(a: WheelArgs) -> Result<ExitCode, Failure> {
    let soil = presets::soil(&a.soil).ok_or_else(|| {
        Failure(
            format!(
                "--soil: unknown preset \"{}\"; known: {}",
                a.soil,
                presets::SOILS.join(", ")
            ),
            2,
        )
    })?;
    for (flag, v) in [
        ("--radius-m", a.radius_m),
        ("--width-m", a.width_m),
        ("--load-n", a.load_n),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(Failure(
                format!("{flag}: must be a positive number, got {v}"),
                2,
            ));
        }
    }
    let quadrature: sim::wheel_soil::Quadrature = serde_json::from_value(json!(a.quadrature))
        .map_err(|_| {
            Failure(
                format!(
                    "--quadrature: expected trapezoid or gauss_legendre, got \"{}\"",
                    a.quadrature
                ),
                2,
            )
        })?;
    let rule = sim::wheel_soil::Rule::new(quadrature, 2.0);
    let model_soil = sim::model::contact_soil(&soil);
    let constants = sim::model::tire_constants(&soil);
    let points: Vec<Value> = parse_range(&a.slip)?
        .into_iter()
        .map(|s| match sim::wheel_soil::sinkage_at_load(a.load_n, s, a.radius_m, a.width_m, &model_soil, &constants, &rule) {
            Some(p) => json!({
                "slip": s,
                "sinkage_m": -p.sinkage_m,
                "force_x_n": p.forces.f_sigma_x + p.forces.f_tau_x,
                "torque_nm": p.forces.torque_nm,
                "force_z_n": p.forces.f_sigma_z + p.forces.f_tau_z,
            }),
            None => json!({"slip": s, "sinkage_m": null, "force_x_n": null, "torque_nm": null, "force_z_n": null}),
        })
        .collect();
    if a.json {
        let out = json!({"soil": a.soil, "radius_m": a.radius_m, "width_m": a.width_m, "load_n": a.load_n, "points": points});
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(ExitCode::SUCCESS);
    }
    println!(
        "single wheel R = {} m, b = {} m, load {} N on {}",
        a.radius_m, a.width_m, a.load_n, a.soil
    );
    println!(
        "{:>8} {:>12} {:>12} {:>12}",
        "slip", "sinkage [m]", "F_x [N]", "torque [N·m]"
    );
    for p in &points {
        let f = |k: &str, d: usize| {
            p[k].as_f64()
                .map_or_else(|| "sinks".to_owned(), |v| format!("{v:.d$}"))
        };
        println!(
            "{:>8} {:>12} {:>12} {:>12}",
            f("slip", 3),
            f("sinkage_m", 5),
            f("force_x_n", 2),
            f("torque_nm", 2)
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn list_presets(a: PresetsArgs) -> Result<ExitCode, Failure> {
    let map = |names: &[&str], f: &dyn Fn(&str) -> Value| -> serde_json::Map<String, Value> {
        names.iter().map(|n| (n.to_string(), f(n))).collect()
    };
    let limits = map(&presets::ROBOTS, &|r| {
        Value::Object(map(&presets::SOILS, &|s| {
            let (front, rear) = presets::slip_limits(r, s).expect("every preset pair has limits");
            json!({"slip_limit_front": front, "slip_limit_rear": rear})
        }))
    });
    let all = json!({
        "robots": map(&presets::ROBOTS, &|n| serde_json::to_value(presets::robot(n)).expect("serializes")),
        "soils": map(&presets::SOILS, &|n| serde_json::to_value(presets::soil(n)).expect("serializes")),
        "implements": map(&presets::IMPLEMENTS, &|n| serde_json::to_value(presets::implement(n)).expect("serializes")),
        "cycles": map(&presets::CYCLES, &|n| serde_json::to_value(presets::cycle(n)).expect("serializes")),
        "traction_control_limits": limits,
        "scenarios": map(&presets::SCENARIOS, &|n| presets::scenario(n).expect("listed")),
        "numerics": serde_json::to_value(presets::numerics()).expect("serializes"),
        "options": serde_json::to_value(presets::options()).expect("serializes"),
    });
    if a.json {
        println!("{}", serde_json::to_string_pretty(&all)?);
        return Ok(ExitCode::SUCCESS);
    }
    println!("robots (\"robot\": NAME)");
    for n in presets::ROBOTS {
        let r = presets::robot(n).expect("listed");
        println!(
            "  {n:<6} {}, {} kg, {:.0} % of the weight on the front axle, motor {} N·m / {} kW{}",
            r.drive,
            r.mass_kg,
            100.0 * r.front_weight_fraction,
            r.motor.max_torque_nm,
            r.motor.max_power_kw,
            if r.drive == sim::scenario::Drive::Awd {
                " per axle"
            } else {
                ""
            }
        );
    }
    println!("soils (\"soil\": NAME), each with its own traction-control slip limits");
    for n in presets::SOILS {
        let s = presets::soil(n).expect("listed");
        println!(
            "  {n:<12} c = {} Pa, φ = {}°, k_c = {}, k_φ = {}, k = {} m, γ = {} N/m³",
            s.cohesion_pa,
            s.friction_angle_deg,
            s.cohesive_modulus,
            s.frictional_modulus,
            s.shear_modulus_m,
            s.unit_weight_n_m3
        );
    }
    for n in presets::IMPLEMENTS {
        let i = presets::implement(n).expect("listed");
        let tines: u32 = i.tine_rows.iter().map(|r| r.tines).sum();
        println!(
            "implement (default) {n}: {} kg, {} rows, {tines} tines, set depth {} m, {} m wide",
            i.mass_kg,
            i.tine_rows.len(),
            i.set_depth_m,
            i.working_width_m
        );
    }
    for n in presets::CYCLES {
        let c = presets::cycle(n).expect("listed");
        println!(
            "cycle (default) {n}: {} km/h over {} m, after a {} km/h pre-cycle of {} m",
            c.speed_kmh, c.distance_m, c.pre_cycle.speed_kmh, c.pre_cycle.distance_m
        );
    }
    println!(
        "scenarios (\"preset\": NAME): {}",
        presets::SCENARIOS.join(", ")
    );
    println!("`tilth presets --json` prints every field.");
    Ok(ExitCode::SUCCESS)
}

fn study(a: StudyArgs) -> Result<ExitCode, Failure> {
    use std::io::IsTerminal;
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

    use crate::study::{self, paper, report::StudyReport};
    let spec = match (&a.grid, a.paper) {
        (Some(path), false) => serde_json::from_value::<study::StudySpec>(read_json(path)?)
            .map_err(|e| {
                Failure(
                    format!(
                        "{}: not a study (a grid or a case list): {e}",
                        path.display()
                    ),
                    2,
                )
            })?,
        (None, true) => paper::study(),
        _ => return Err(Failure("give --paper or --grid FILE".into(), 2)),
    };
    if a.threads == Some(0) {
        return Err(Failure("--threads: must be at least 1".into(), 2));
    }
    let cases = study::expand(&spec).map_err(|e| Failure(e.to_string(), 2))?;
    // A report that cannot be written fails now, not after the study.
    let mut out_file = match &a.out {
        Some(path) => Some(
            std::fs::File::create(path)
                .map_err(|e| Failure(format!("{}: {e}", path.display()), 2))?,
        ),
        None => None,
    };
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = a.threads {
        builder = builder.num_threads(n);
    }
    let pool = builder
        .build()
        .map_err(|e| Failure(format!("--threads: {e}"), 1))?;

    let total = cases.len();
    let bar = std::io::stderr().is_terminal().then(|| {
        let bar = indicatif::ProgressBar::new(total as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} cases, {elapsed} elapsed, about {eta} left",
            )
            .expect("a valid template"),
        );
        bar
    });
    let done = AtomicUsize::new(0);
    let started = Instant::now();
    let on_result = |_: usize, c: &study::CaseResult| {
        let n = done.fetch_add(1, Ordering::Relaxed) + 1;
        match &bar {
            Some(bar) => bar.inc(1),
            None => eprintln!(
                "{n}/{total} cases ({:.0} s): {} {} {} km/h {}",
                started.elapsed().as_secs_f64(),
                c.robot,
                c.soil,
                c.target_speed_kmh,
                if c.outcome.success {
                    "success"
                } else {
                    "failed"
                }
            ),
        }
    };
    let cancel = AtomicBool::new(false);
    let run = pool
        .install(|| study::run(&cases, &on_result, &cancel))
        .map_err(|e| Failure(e.to_string(), 1))?;
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    let wall = started.elapsed().as_secs_f64();
    let results = run.results;
    let report = StudyReport::assemble(&results, a.paper || a.compare);

    let mut md = String::from("# tilth study\n");
    md.push_str(&format!(
        "\n{} cases in {wall:.1} s wall on {} thread(s), {:.0} simulated s per wall s.\n",
        results.len(),
        pool.current_num_threads(),
        report.simulated_s / wall
    ));
    md.push_str(&report.to_markdown());
    if let (Some(file), Some(path)) = (out_file.as_mut(), &a.out) {
        use std::io::Write;
        file.write_all(md.as_bytes())
            .map_err(|e| Failure(format!("{}: {e}", path.display()), 1))?;
    }
    if a.json {
        let out = json!({
            "cases": results,
            "report": report,
            "wall_time_s": wall,
            "model_version": sim::MODEL_VERSION,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        print!("{md}");
    }
    Ok(ExitCode::SUCCESS)
}
