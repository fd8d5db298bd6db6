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
    /// Run the job service (OGC API – Processes) on a SQLite database.
    Serve(ServeArgs),
    /// Print the job service's OpenAPI document (as committed in openapi/openapi.json).
    Openapi,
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
        Command::Serve(a) => serve(a),
        Command::Openapi => {
            print!("{}", crate::api::openapi_json());
            Ok(ExitCode::SUCCESS)
        }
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
        "{} on soil c={} Pa φ={}°, set depth {:.3} m, {} km/h, P gain {}",
        s.robot.drive,
        s.soil.cohesion_pa,
        s.soil.friction_angle_deg,
        s.implement.set_depth_m,
        s.cycle.speed_kmh,
        o.p_gain
    );
    match o.failure_reason {
        None => println!(
            "result        success (98 % of the target after {} s)",
            opt(o.time_to_target_s, 2)
        ),
        Some(r) => println!(
            "result        FAILED: {} — {}",
            serde_json::to_string(&r)
                .unwrap_or_default()
                .trim_matches('"'),
            o.failure_detail.as_deref().unwrap_or("")
        ),
    }
    println!(
        "energy        {} Wh/km, {} kWh/ha, {} ha per charge",
        opt(o.wh_per_km, 1),
        opt(o.kwh_per_ha, 3),
        opt(o.ha_per_charge, 2)
    );
    println!(
        "main cycle    {} s, {} m, {} Wh, regenerated {:.4} Wh",
        opt(o.cycle_duration_s, 2),
        opt(o.main_cycle_distance_m, 2),
        opt(o.main_cycle_energy_wh, 2),
        o.regenerated_wh
    );
    if let Some(l) = &o.losses_wh_per_km {
        println!(
            "losses Wh/km  robot tires {:.1}, harrow tires {:.1}, tines {:.1}, motor {:.1}, drivetrain {:.1}, brakes {:.2}, battery {:.2}, auxiliary {:.1}",
            l.robot_tires,
            l.harrow_tires,
            l.tines,
            l.motor,
            l.drivetrain,
            l.brakes,
            l.battery,
            l.auxiliary
        );
        println!(
            "balance       residual {:.2e} of the battery energy",
            o.energy_balance_residual.unwrap_or(f64::NAN)
        );
    }
    if let Some(c) = &o.constant_speed {
        println!(
            "cruise        {:.2} km/h, slip front {:.3} rear {:.3}, draft {:.0} N, tine depth {:.1} cm (front {:.1}, back {:.1})",
            c.speed_kmh,
            c.slip_front,
            c.slip_rear,
            c.draft_force_n,
            100.0 * c.tine_depth_m,
            100.0 * c.tine_depth_front_m,
            100.0 * c.tine_depth_back_m
        );
        println!(
            "motors        front {:.2} kW / {:.1} N·m, rear {:.2} kW / {:.1} N·m",
            c.motor_power_front_kw,
            c.motor_torque_front_nm,
            c.motor_power_rear_kw,
            c.motor_torque_rear_nm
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
    let all = presets::catalog();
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
    use crate::study::{self, paper, report};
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
    let cancel = std::sync::atomic::AtomicBool::new(false);
    let started = Instant::now();
    let progress = |p: study::StudyProgress| {
        eprint!(
            "\r{}/{} cases ({:.0} s)",
            p.done,
            p.total,
            started.elapsed().as_secs_f64()
        )
    };
    let results =
        study::run(&cases, a.threads, &progress, &cancel).map_err(|e| Failure(e.to_string(), 1))?;
    let wall = started.elapsed().as_secs_f64();
    eprintln!();
    let simulated: f64 = results.iter().map(|c| c.calibration.simulated_s).sum();
    let matrices = report::matrices(&results);
    let statistics = report::statistics(&results);
    let trends = report::trends(&results);
    let soil_trends = report::soil_trends(&results);
    let ranges = report::ranges(&results);
    let published = (a.paper || a.compare).then(paper::published);
    let comparison = published.as_ref().map(|p| paper::compare(p, &results));
    let differences = published
        .as_ref()
        .map(|p| paper::matrix_differences(p, &results));

    let mut md = String::from("# tilth study\n");
    md.push_str(&format!(
        "\n{} cases in {wall:.1} s wall on {} thread(s); {simulated:.0} simulated s in all (calibration included), {:.0} simulated s per wall s.\n",
        results.len(),
        a.threads.unwrap_or_else(rayon::current_num_threads),
        simulated / wall
    ));
    md.push_str("\n## Success matrices\n");
    md.push_str(&report::matrices_markdown(&matrices));
    md.push_str("\n## Wh/km over the successful cases\n");
    md.push_str(&report::statistics_markdown(&statistics));
    md.push_str("\n## Trends\n");
    md.push_str(&report::trends_markdown(&trends));
    md.push_str(&report::soil_trends_markdown(&soil_trends));
    md.push_str("\n## kWh/ha and hectares per charge\n");
    md.push_str(&report::ranges_markdown(&ranges));
    if let (Some(p), Some(rows)) = (&published, &comparison) {
        md.push_str(&format!(
            "\n## Comparison with the paper\n\nSource: {}.\n",
            p.source
        ));
        md.push_str(&paper::comparison_markdown(rows));
        if let Some(d) = &differences {
            md.push_str("\nCells whose success differs from the paper's matrix:\n\n");
            if d.is_empty() {
                md.push_str("none\n");
            }
            for c in d {
                md.push_str(&format!(
                    "- {} on {}, {:.0} cm, {} km/h: paper {}, tilth {}{}\n",
                    c.robot,
                    c.soil,
                    100.0 * c.depth_m,
                    c.speed_kmh,
                    if c.published_success {
                        "success"
                    } else {
                        "failure"
                    },
                    if c.tilth_success {
                        "success"
                    } else {
                        "failure"
                    },
                    c.known
                        .as_ref()
                        .map_or(String::new(), |k| format!(" — known difference: {k}"))
                ));
            }
        }
    }
    if let Some(path) = &a.out {
        std::fs::write(path, &md).map_err(|e| Failure(format!("{}: {e}", path.display()), 1))?;
    }
    if a.json {
        let out = json!({
            "cases": results,
            "matrices": matrices,
            "statistics": statistics,
            "trends": trends,
            "soil_trends": soil_trends,
            "ranges": ranges,
            "comparison": comparison,
            "matrix_differences": differences,
            "simulated_s": simulated,
            "wall_time_s": wall,
            "model_version": sim::MODEL_VERSION,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        print!("{md}");
    }
    Ok(ExitCode::SUCCESS)
}

#[derive(Args)]
struct ServeArgs {
    /// Address to listen on.
    #[arg(long, env = "TILTH_ADDR", default_value = "127.0.0.1:8080")]
    addr: String,
    /// SQLite database file (created if missing).
    #[arg(long, env = "TILTH_DB", default_value = "tilth.db")]
    db: PathBuf,
    /// Simulations running at once (default: the cores).
    #[arg(long, env = "TILTH_WORKERS")]
    workers: Option<usize>,
    /// Queued jobs beyond which submissions get 503 with Retry-After.
    #[arg(long, env = "TILTH_QUEUE_CAPACITY", default_value_t = 10_000)]
    queue_capacity: i64,
    /// Seconds a claimed job is held without a heartbeat before it returns to the queue.
    #[arg(long, env = "TILTH_LEASE_S", default_value_t = 5.0)]
    lease_s: f64,
}

fn serve(a: ServeArgs) -> Result<ExitCode, Failure> {
    if a.workers == Some(0) || a.queue_capacity < 1 || !(a.lease_s >= 1.0) {
        return Err(Failure(
            "--workers and --queue-capacity must be at least 1, --lease-s at least 1 s".into(),
            2,
        ));
    }
    let jobs = crate::jobs::Config {
        workers: a.workers.unwrap_or_else(crate::jobs::default_workers),
        queue_capacity: a.queue_capacity,
        lease: std::time::Duration::from_secs_f64(a.lease_s),
        ..Default::default()
    };
    crate::api::serve(crate::api::ServeOptions {
        addr: a.addr,
        db: a.db,
        jobs,
    })
    .map_err(|e| Failure(e, 1))?;
    Ok(ExitCode::SUCCESS)
}
