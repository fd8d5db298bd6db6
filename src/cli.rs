//! The `tilth` command line.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Args, Parser, Subcommand};
use serde_json::{Value, json};

use crate::sim::patch::Nullable;
use crate::sim::presets::{RobotPreset, SoilPreset};
use crate::sim::request::{self, GainChoice, SimulateRequest};
use crate::sim::scenario::{BatteryTable, EfficiencyMap, TorqueCurve};
use crate::sim::spec::{PartSpec, ScenarioSpec, patch_mut};
use crate::sim::wheel_soil::Quadrature;
use crate::sim::{self, Outcome, presets};

/// Parses a flag value as a JSON enum name (presets, options), listing the names on failure.
fn parse_name<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, String> {
    serde_json::from_value(Value::String(text.to_owned())).map_err(|e| {
        let e = e.to_string();
        e.split_once(", expected ").map_or(e.clone(), |(_, known)| {
            format!("unknown name \"{text}\"; expected {known}")
        })
    })
}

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
    /// Plan a whole field: energy, charges, hours and robots, and where each robot charges.
    Field(Box<FieldArgs>),
}

#[derive(Args)]
struct StudyArgs {
    /// The paper's study: 5 robots × 2 soils × 5/10/15 cm × 4/6/8/10 km/h, each case calibrated
    /// to its actual depth with its own lowest succeeding gain.
    #[arg(long, conflicts_with = "spec")]
    paper: bool,
    /// A study file (JSON), exactly one of: {"grid": {"robots", "soils", "target_depths_m" or
    /// "set_depths_m", "speeds_kmh", "overrides", "p_gain"}}, {"cases": [request, …]} or
    /// {"paper": {"overrides"}}.
    #[arg(long)]
    spec: Option<PathBuf>,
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
#[command(allow_negative_numbers = true)]
struct RunArgs {
    /// Request file (JSON): {"scenario", "target_depth_m", "p_gain", "output"}, as
    /// `--print-request` prints it and the API's `simulate` process takes it; the flags below
    /// override it.
    #[arg(long, conflicts_with = "scenario")]
    request: Option<PathBuf>,
    /// Scenario file (JSON): a scenario spec of presets and patches; the flags below override it.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Robot preset: rwd1, rwd2, fwd1, fwd2, awd.
    #[arg(long, value_parser = parse_name::<RobotPreset>)]
    robot: Option<RobotPreset>,
    /// Soil preset: sandy_loam, clayey_loam.
    #[arg(long, value_parser = parse_name::<SoilPreset>)]
    soil: Option<SoilPreset>,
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
    /// which the robot reaches the target speed. Default: the request's `p_gain`, else the
    /// scenario's `controller.p_gain` if it sets one, else `auto`.
    #[arg(long, value_parser = clap::builder::ValueParser::new(|s: &str| s.parse::<GainChoice>()))]
    p_gain: Option<GainChoice>,
    /// Main-cycle distance [m].
    #[arg(long)]
    distance_m: Option<f64>,
    /// Contact quadrature: trapezoid (reference) or gauss_legendre.
    #[arg(long, value_parser = parse_name::<Quadrature>)]
    quadrature: Option<Quadrature>,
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
    /// Print the normalized request (every preset resolved, every default written out) and
    /// exit; `tilth run --request` on it reproduces the run bit for bit.
    #[arg(long)]
    print_request: bool,
    /// Print one JSON object instead of the summary.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct WheelArgs {
    #[arg(long, default_value = "sandy_loam", value_parser = parse_name::<SoilPreset>)]
    soil: SoilPreset,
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
    #[arg(long, default_value = "trapezoid", value_parser = parse_name::<Quadrature>)]
    quadrature: Quadrature,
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
        Command::Run(a) => run(*a),
        Command::Wheel(a) => wheel(a),
        Command::Presets(a) => list_presets(a),
        Command::Study(a) => study(a),
        Command::Field(a) => field(*a),
    };
    match result {
        Ok(code) => code,
        Err(Failure(msg, code)) => {
            eprintln!("tilth: {msg}");
            ExitCode::from(code)
        }
    }
}

/// Reads a JSON file as `T`; errors name the file and the field.
fn read_typed<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, Failure> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Failure(format!("{}: {e}", path.display()), 2))?;
    crate::sim::validate::parse_str(&text)
        .map_err(|e| Failure(format!("{}: {e}", path.display()), 2))
}

fn invalid(e: impl std::fmt::Display) -> Failure {
    Failure(e.to_string(), 2)
}

/// The request the flags describe: `--request`, or `--scenario` with the default options, with
/// the flags applied over it.
fn run_request(a: &RunArgs) -> Result<SimulateRequest, Failure> {
    let mut req = match (&a.request, &a.scenario) {
        (Some(p), _) => read_typed::<SimulateRequest>(p)?,
        (None, Some(p)) => SimulateRequest::new(read_typed::<ScenarioSpec>(p)?),
        (None, None) => SimulateRequest::new(ScenarioSpec::default()),
    };
    let spec = &mut req.scenario;
    if let Some(r) = a.robot {
        patch_mut(&mut spec.robot).preset = Some(r);
    }
    if let Some(s) = a.soil {
        patch_mut(&mut spec.soil).preset = Some(s);
    }
    if a.set_depth_m.is_some() {
        patch_mut(&mut spec.implement).set_depth_m = a.set_depth_m;
    }
    if a.speed_kmh.is_some() || a.distance_m.is_some() {
        let cycle = patch_mut(&mut spec.cycle);
        cycle.speed_kmh = a.speed_kmh.or(cycle.speed_kmh);
        cycle.distance_m = a.distance_m.or(cycle.distance_m);
    }
    if a.quadrature.is_some() || a.time_step_s.is_some() {
        let numerics = spec.numerics.get_or_insert_with(Default::default);
        numerics.quadrature = a.quadrature.or(numerics.quadrature);
        numerics.time_step_s = a.time_step_s.or(numerics.time_step_s);
    }
    if a.motor_efficiency.is_some() || a.motor_torque_curve.is_some() {
        // The tables describe one AWD motor; the library scales them to the robot's layout.
        let drive = spec.resolve().map_err(invalid)?.scenario.robot.drive;
        let motor = patch_mut(&mut spec.robot)
            .motor
            .get_or_insert_with(Default::default);
        if let Some(p) = &a.motor_efficiency {
            motor.efficiency_map = Nullable::Set(read_typed::<EfficiencyMap>(p)?.for_layout(drive));
        }
        if let Some(p) = &a.motor_torque_curve {
            motor.torque_curve = Nullable::Set(read_typed::<TorqueCurve>(p)?.for_layout(drive));
        }
    }
    if let Some(p) = &a.battery {
        let table: BatteryTable = read_typed(p)?;
        let battery = patch_mut(&mut spec.robot)
            .battery
            .get_or_insert_with(Default::default);
        if let Some(cap) = table.capacity_ah {
            battery.capacity_ah = Some(cap);
        }
        battery.table = Nullable::Set(table);
    }
    if a.tine_depth_m.is_some() {
        req.target_depth_m = a.tine_depth_m;
    }
    if a.p_gain.is_some() {
        req.p_gain = a.p_gain;
    }
    if a.series_interval_s.is_some() {
        req.output.series_interval_s = a.series_interval_s;
    } else if a.series.is_none() && a.request.is_none() {
        // Without a file to write it to, a bare scenario records no series.
        req.output.series_interval_s = None;
    }
    Ok(req)
}

/// Exit code of a run that completed but whose robot could not do the job.
pub const EXIT_INFEASIBLE: u8 = 3;

fn run(a: RunArgs) -> Result<ExitCode, Failure> {
    let request = run_request(&a)?;
    let valid = request.validate().map_err(invalid)?;
    if a.print_request {
        println!("{}", serde_json::to_string_pretty(valid.normalized())?);
        return Ok(ExitCode::SUCCESS);
    }
    if valid.output().series_interval_s.is_some() && a.series.is_none() && !a.json {
        eprintln!("tilth: note: the series is recorded but not written; give --series FILE");
    }
    // Fail before the work if the series cannot be written.
    let series_file = match &a.series {
        Some(path) => Some(
            std::fs::File::create(path)
                .map_err(|e| Failure(format!("{}: {e}", path.display()), 2))?,
        ),
        None => None,
    };
    let started = Instant::now();
    let result =
        request::execute(&valid, &mut sim::Unobserved).map_err(|e| Failure(e.to_string(), 1))?;
    let wall = started.elapsed().as_secs_f64();
    let outcome = &result.outcome;
    if let (Some(file), Some(series)) = (series_file, &outcome.series) {
        write_series_csv(file, series).map_err(|e| Failure(format!("series: {e}"), 1))?;
    }
    if a.json {
        /// Run metadata, apart from the byte-stable result.
        #[derive(serde::Serialize)]
        struct RunInfo {
            wall_time_s: f64,
        }
        #[derive(serde::Serialize)]
        struct Printed<'a> {
            result: &'a request::SimulationResult,
            run: RunInfo,
        }
        let mut result = result.clone();
        result.outcome.series = None;
        let printed = Printed {
            result: &result,
            run: RunInfo { wall_time_s: wall },
        };
        println!("{}", serde_json::to_string_pretty(&printed)?);
    } else {
        print_summary(valid.scenario(), outcome, wall);
        let e = result.calibration.effort;
        if e.runs > 1 {
            println!(
                "calibration   {} runs, {:.1} simulated s in all",
                e.runs, e.simulated_s
            );
        }
    }
    Ok(if outcome.success {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_INFEASIBLE)
    })
}

/// The series as CSV: a header of `name [unit]` per column, then one row per sample.
fn write_series_csv(file: std::fs::File, s: &sim::outcome::Series) -> std::io::Result<()> {
    use std::io::Write;
    let mut w = std::io::BufWriter::new(file);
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

/// Parses FROM:TO:STEP.
fn parse_range(text: &str) -> Result<(f64, f64, f64), Failure> {
    let bad = || Failure(format!("--slip: expected FROM:TO:STEP, got \"{text}\""), 2);
    let parts: Vec<f64> = text
        .split(':')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| bad())?;
    match parts[..] {
        [from, to, step] => Ok((from, to, step)),
        _ => Err(bad()),
    }
}

fn wheel(a: WheelArgs) -> Result<ExitCode, Failure> {
    use crate::sim::rig::{self, WheelCurveRequest};
    let (slip_from, slip_to, slip_step) = parse_range(&a.slip)?;
    let request = WheelCurveRequest {
        soil: PartSpec::Preset(a.soil),
        radius_m: a.radius_m,
        width_m: a.width_m,
        load_n: a.load_n,
        slip_from,
        slip_to,
        slip_step,
        quadrature: a.quadrature,
    };
    let curve = rig::execute(&request.validate().map_err(invalid)?);
    if a.json {
        println!("{}", serde_json::to_string_pretty(&curve)?);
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
    let f = |v: Option<f64>, d: usize| v.map_or_else(|| "sinks".to_owned(), |v| format!("{v:.d$}"));
    for p in &curve.points {
        println!(
            "{:>8.3} {:>12} {:>12} {:>12}",
            p.slip,
            f(p.sinkage_m, 5),
            f(p.longitudinal_force_n, 2),
            f(p.torque_nm, 2)
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn list_presets(a: PresetsArgs) -> Result<ExitCode, Failure> {
    let catalog = presets::catalog();
    if a.json {
        println!("{}", serde_json::to_string_pretty(&catalog)?);
        return Ok(ExitCode::SUCCESS);
    }
    println!("robots (\"robot\": NAME)");
    for (n, r) in &catalog.robots {
        println!(
            "  {n:<6} {}, {} kg, {:.0} % of the weight on the front axle, motor {} N·m / {} W{}",
            r.drive,
            r.mass_kg,
            100.0 * r.front_weight_fraction,
            r.motor.max_torque_nm,
            r.motor.max_power_w,
            if r.drive == sim::scenario::Drive::Awd {
                " per axle"
            } else {
                ""
            }
        );
    }
    println!("soils (\"soil\": NAME), each with its own traction-control slip limits");
    for (n, s) in &catalog.soils {
        println!(
            "  {n:<12} c = {} Pa, φ = {}°, k_c = {}, k_φ = {}, k = {} m, γ = {} N/m³",
            s.cohesion_pa,
            s.friction_angle_deg,
            s.cohesive_modulus_k_c,
            s.frictional_modulus_k_phi,
            s.shear_deformation_modulus_m,
            s.unit_weight_n_per_m3
        );
    }
    for (n, i) in &catalog.implements {
        let tines: u32 = i.tine_rows.iter().map(|r| r.tines).sum();
        println!(
            "implement (default) {n}: {} kg, {} rows, {tines} tines, set depth {} m, {} m wide",
            i.mass_kg,
            i.tine_rows.len(),
            i.set_depth_m,
            i.working_width_m
        );
    }
    for (n, c) in &catalog.cycles {
        println!(
            "cycle (default) {n}: {} km/h over {} m, after a {} km/h pre-cycle of {} m",
            c.speed_kmh, c.distance_m, c.pre_cycle.speed_kmh, c.pre_cycle.distance_m
        );
    }
    let names: Vec<&str> = catalog.scenarios.keys().map(String::as_str).collect();
    println!("scenarios (\"preset\": NAME): {}", names.join(", "));
    println!("`tilth presets --json` prints every field.");
    Ok(ExitCode::SUCCESS)
}

fn study(a: StudyArgs) -> Result<ExitCode, Failure> {
    use std::io::IsTerminal;
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

    use crate::study::{self, paper, report::StudyReport};
    let spec = match (&a.spec, a.paper) {
        (Some(path), false) => read_typed::<study::StudySpec>(path)?,
        (None, true) => paper::study(),
        _ => return Err(Failure("give --paper or --spec FILE".into(), 2)),
    };
    if a.threads == Some(0) {
        return Err(Failure("--threads: must be at least 1".into(), 2));
    }
    let cases = study::expand(&spec).map_err(invalid)?;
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
    let report = StudyReport::assemble(
        &results,
        matches!(spec, study::StudySpec::Paper(_)) || a.compare,
    );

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

/// The flags of `tilth field`.
#[derive(Args)]
#[command(allow_negative_numbers = true)]
struct FieldArgs {
    /// Field plan request (JSON, `field::FieldPlanRequest`); the flags below override it.
    #[arg(long)]
    request: Option<PathBuf>,
    /// The field: a GeoJSON Polygon, MultiPolygon, Feature or FeatureCollection.
    #[arg(long)]
    boundary: Option<PathBuf>,
    /// Coordinates of the boundary and depot: wgs84 (lon, lat; default) or local_m.
    #[arg(long)]
    crs: Option<String>,
    /// Robot preset: rwd1, rwd2, fwd1, fwd2, awd.
    #[arg(long)]
    robot: Option<String>,
    /// Soil preset: sandy_loam, clayey_loam.
    #[arg(long)]
    soil: Option<String>,
    /// Actual average tine depth to work at [m].
    #[arg(long)]
    tine_depth_m: Option<f64>,
    /// Working speed [km/h] or `auto`.
    #[arg(long)]
    speed_kmh: Option<String>,
    /// What `--speed-kmh auto` minimises: energy, time or robots.
    #[arg(long)]
    objective: Option<String>,
    #[arg(long)]
    headland_passes: Option<u32>,
    /// Swath bearing [deg clockwise from north] or `auto`.
    #[arg(long)]
    swath_angle_deg: Option<String>,
    #[arg(long)]
    turning_radius_m: Option<f64>,
    /// Depot as `X,Y` (in the boundary's coordinates).
    #[arg(long)]
    depot: Option<String>,
    #[arg(long)]
    reserve_state_of_charge: Option<f64>,
    #[arg(long, conflicts_with = "swap_time_min")]
    charger_power_kw: Option<f64>,
    #[arg(long)]
    swap_time_min: Option<f64>,
    /// Number of robots.
    #[arg(long, conflicts_with = "deadline_days")]
    robots: Option<u32>,
    /// Finish within this many days (with `--working-hours-per-day`): the smallest fleet.
    #[arg(long, requires = "working_hours_per_day")]
    deadline_days: Option<f64>,
    #[arg(long)]
    working_hours_per_day: Option<f64>,
    /// Print the whole plan as JSON.
    #[arg(long)]
    json: bool,
    /// Write the plan's GeoJSON FeatureCollection to this file.
    #[arg(long)]
    geojson: Option<PathBuf>,
}

/// `tilth field`: the request from the file and flags, the plan through the core, the summary.
fn field(a: FieldArgs) -> Result<ExitCode, Failure> {
    use crate::field::{self, FieldPlanRequest, request::boundary_from_geojson};
    let FieldArgs {
        request,
        boundary,
        crs,
        robot,
        soil,
        tine_depth_m,
        speed_kmh,
        objective,
        headland_passes,
        swath_angle_deg,
        turning_radius_m,
        depot,
        reserve_state_of_charge,
        charger_power_kw,
        swap_time_min,
        robots,
        deadline_days,
        working_hours_per_day,
        json,
        geojson,
    } = a;
    let read = |p: &Path| -> Result<Value, Failure> {
        let text =
            std::fs::read_to_string(p).map_err(|e| Failure(format!("{}: {e}", p.display()), 2))?;
        serde_json::from_str(&text).map_err(|e| Failure(format!("{}: {e}", p.display()), 2))
    };
    let mut r = match &request {
        Some(p) => read(p)?,
        None => json!({}),
    };
    if let Some(p) = &boundary {
        let b = boundary_from_geojson(&read(p)?)
            .map_err(|e| Failure(format!("{}: {e}", p.display()), 2))?;
        r["boundary"] = serde_json::to_value(b)?;
    }
    let number_or_word = |t: &str| t.parse::<f64>().map_or(json!(t), |v| json!(v));
    let mut set = |key: &str, v: Option<Value>| {
        if let Some(v) = v {
            r[key] = v;
        }
    };
    set("crs", crs.map(|c| json!(c)));
    set("target_depth_m", tine_depth_m.map(|v| json!(v)));
    set("speed_kmh", speed_kmh.as_deref().map(number_or_word));
    set("headland_passes", headland_passes.map(|v| json!(v)));
    set(
        "swath_angle_deg",
        swath_angle_deg.as_deref().map(number_or_word),
    );
    set("turning_radius_m", turning_radius_m.map(|v| json!(v)));
    set(
        "reserve_state_of_charge",
        reserve_state_of_charge.map(|v| json!(v)),
    );
    set("robots", robots.map(|v| json!(v)));
    if let Some(d) = &depot {
        let xy: Vec<f64> = d
            .split(',')
            .map(|t| t.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| Failure(format!("--depot: expected X,Y, got \"{d}\""), 2))?;
        r["depot"] = json!({"type": "Point", "coordinates": xy});
    }
    if let Some(kw) = charger_power_kw {
        r["charging"] = json!({"charger_power_kw": kw});
    }
    if let Some(min) = swap_time_min {
        r["charging"] = json!({"swap_time_min": min});
    }
    if let (Some(days), Some(hours)) = (deadline_days, working_hours_per_day) {
        r["deadline"] = json!({"days": days, "working_hours_per_day": hours});
    }
    if let Some(o) = objective {
        r["speed_search"]["objective"] = json!(o);
    }
    if r.get("scenario").is_none() {
        r["scenario"] = json!({});
    }
    if let Some(robot) = robot {
        r["scenario"]["robot"] = json!(robot);
    }
    if let Some(soil) = soil {
        r["scenario"]["soil"] = json!(soil);
    }
    let valid = FieldPlanRequest::from_json(&r)
        .and_then(|q| q.validate())
        .map_err(invalid)?;
    let started = Instant::now();
    let plan = match field::plan(&valid, &mut field::Execute, &mut |_| sim::Flow::Continue) {
        Ok(p) => p,
        Err(e @ field::PlanError::Infeasible(_)) => {
            eprintln!("tilth: {e}");
            return Ok(ExitCode::from(3));
        }
        Err(e) => return Err(Failure(e.to_string(), 1)),
    };
    if let Some(p) = &geojson {
        std::fs::write(p, serde_json::to_string_pretty(&plan.geojson)?)
            .map_err(|e| Failure(format!("{}: {e}", p.display()), 1))?;
    }
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(
                &json!({"plan": plan, "run": {"wall_time_s": started.elapsed().as_secs_f64()}})
            )?
        );
    } else {
        print!("{}", plan.summary.to_text());
        for line in &plan.approximations {
            println!("approximation: {line}");
        }
    }
    Ok(ExitCode::SUCCESS)
}
