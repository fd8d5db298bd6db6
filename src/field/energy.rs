//! What a metre costs: working passes, turns and trips, each from simulations of the core.
//!
//! A mode (working, turning, transport) is measured by two cycles of the same scenario that
//! differ only in their main-cycle distance, `SHORT_M` and `LONG_M`. Each cycle starts from
//! standstill, accelerates, runs at speed and brakes to standstill (no end delay), so its
//! battery energy is `E(d) = E_stop + e · d` and its duration `T(d) = T_stop + d / v`: the
//! slope `e` [Wh/m] is the constant-speed cost and the intercept `E_stop` the cost of one
//! stop and restart (the acceleration and deceleration less the same distance at speed),
//! `T_stop` its time. A leg of length `L` is then costed `E_stop + e·L` and `T_stop + L/v`.
//!
//! Transport (turns, depot trips, transfers) has the implement **raised**: the core's implement
//! mode `raised` (no tine forces, the harrow rolling on its wheels and carrying its own
//! weight). A turn is simulated as straight travel of the same length at the turning speed:
//! the 2-D model has no lateral dynamics (no cornering resistance, no steering losses).

use std::collections::HashMap;

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::sim::request::{self, GainChoice, OutputOptions, SimulateRequest, SimulationResult};
use crate::sim::scenario::{CyclePatch, ImplementMode, ImplementPatch};
use crate::sim::spec::{PartSpec, ScenarioSpec};
use crate::sim::{SimError, Unobserved};

/// Main-cycle distance of the short cycle of each pair [m].
pub const SHORT_M: f64 = 20.0;
/// Main-cycle distance of the long cycle of each pair [m].
pub const LONG_M: f64 = 60.0;

/// Runs simulations for the planner. The CLI uses [`Execute`] (the core directly); a job
/// service can route the requests through its cache of `simulate` jobs.
pub trait Simulator {
    fn simulate(&mut self, request: &SimulateRequest) -> Result<SimulationResult, SimError>;
}

impl<F: FnMut(&SimulateRequest) -> Result<SimulationResult, SimError>> Simulator for F {
    fn simulate(&mut self, request: &SimulateRequest) -> Result<SimulationResult, SimError> {
        self(request)
    }
}

/// Validates and runs each request with [`request::execute`].
pub struct Execute;

impl Simulator for Execute {
    fn simulate(&mut self, r: &SimulateRequest) -> Result<SimulationResult, SimError> {
        let valid = r.validate()?;
        request::execute(&valid, &mut Unobserved)
    }
}

/// Remembers the result of every request it has run (keyed by the request's JSON), so that
/// plans of the same robot, soil and speeds simulate once.
pub struct Memoized<S> {
    pub inner: S,
    cache: HashMap<String, SimulationResult>,
    /// Requests answered from the cache, and run.
    pub hits: u32,
    pub misses: u32,
}

impl<S: Simulator> Memoized<S> {
    pub fn new(inner: S) -> Self {
        Memoized {
            inner,
            cache: HashMap::new(),
            hits: 0,
            misses: 0,
        }
    }
}

impl<S: Simulator> Simulator for Memoized<S> {
    fn simulate(&mut self, r: &SimulateRequest) -> Result<SimulationResult, SimError> {
        let key = serde_json::to_string(r).expect("a request serializes");
        if let Some(hit) = self.cache.get(&key) {
            self.hits += 1;
            return Ok(hit.clone());
        }
        self.misses += 1;
        let result = self.inner.simulate(r)?;
        self.cache.insert(key, result.clone());
        Ok(result)
    }
}

/// The cost of travelling in one mode, from two simulated cycles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ModeCost {
    /// Target speed of the cycles [km/h].
    pub speed_kmh: f64,
    /// Constant-speed battery energy per metre [Wh/m].
    pub energy_wh_per_m: f64,
    /// Battery energy of one stop and restart beyond the same distance at speed [Wh].
    pub stop_energy_wh: f64,
    /// Time per metre [s/m].
    pub time_s_per_m: f64,
    /// Time of one stop and restart beyond the same distance at speed [s].
    pub stop_time_s: f64,
    /// Set depth and gain the cycles ran with.
    pub set_depth_m: f64,
    pub p_gain: f64,
    /// `request_hash` of the two simulations (short, long).
    pub request_hashes: Vec<String>,
    /// Pack energy, capacity × nominal voltage [Wh] (the core reports `area_per_charge_ha` =
    /// pack energy / kWh per ha).
    pub pack_energy_wh: f64,
}

impl ModeCost {
    /// Energy [Wh] of one leg of `length_m` (one start, one stop).
    pub fn energy_wh(&self, length_m: f64) -> f64 {
        self.stop_energy_wh + self.energy_wh_per_m * length_m
    }
    /// Time [s] of one leg of `length_m`.
    pub fn time_s(&self, length_m: f64) -> f64 {
        self.stop_time_s + self.time_s_per_m * length_m
    }
}

/// Why a mode could not be costed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CostError {
    #[error(transparent)]
    Simulation(#[from] SimError),
    /// The robot cannot do it (the simulation's verdict).
    #[error("{0}")]
    Failed(String),
}

/// The implement patch of a spec (a preset name becomes a patch starting from it).
fn implement_patch(spec: &ScenarioSpec) -> ImplementPatch {
    match &spec.implement {
        Some(PartSpec::Patch(p)) => p.clone(),
        Some(PartSpec::Preset(n)) => ImplementPatch {
            preset: Some(*n),
            ..Default::default()
        },
        None => ImplementPatch::default(),
    }
}

fn cycle_patch(spec: &ScenarioSpec) -> CyclePatch {
    match &spec.cycle {
        Some(PartSpec::Patch(p)) => p.clone(),
        Some(PartSpec::Preset(n)) => CyclePatch {
            preset: Some(*n),
            ..Default::default()
        },
        None => CyclePatch::default(),
    }
}

/// `spec` with the cycle at `speed_kmh` over `distance_m`, without an end delay.
fn with_cycle(spec: &ScenarioSpec, speed_kmh: f64, distance_m: f64) -> ScenarioSpec {
    let mut spec = spec.clone();
    let mut cycle = cycle_patch(&spec);
    cycle.speed_kmh = Some(speed_kmh);
    cycle.distance_m = Some(distance_m);
    cycle.end_delay_s = Some(0.0);
    spec.cycle = Some(PartSpec::Patch(cycle));
    spec
}

fn no_series() -> OutputOptions {
    OutputOptions {
        series_interval_s: None,
        channels: None,
    }
}

/// The calibrated working request (the long cycle): target depth, `p_gain: "auto"`.
pub fn working_request(
    spec: &ScenarioSpec,
    target_depth_m: f64,
    speed_kmh: f64,
) -> SimulateRequest {
    SimulateRequest {
        scenario: with_cycle(spec, speed_kmh, LONG_M),
        target_depth_m: Some(target_depth_m),
        p_gain: Some(GainChoice::AUTO),
        output: no_series(),
    }
}

/// The raised-implement request (the long cycle), `p_gain: "auto"`.
pub fn transport_request(spec: &ScenarioSpec, speed_kmh: f64) -> SimulateRequest {
    let mut s = with_cycle(spec, speed_kmh, LONG_M);
    let mut implement = implement_patch(&s);
    implement.mode = Some(ImplementMode::Raised);
    // Unused with the tines raised; 0 so that the plan's costs say no depth.
    implement.set_depth_m = Some(0.0);
    s.implement = Some(PartSpec::Patch(implement));
    SimulateRequest {
        scenario: s,
        target_depth_m: None,
        p_gain: Some(GainChoice::AUTO),
        output: no_series(),
    }
}

/// The short cycle of a mode: `long`'s scenario over [`SHORT_M`] with the set depth and gain
/// that `long`'s calibration found (`long_result`), neither calibrated again.
pub fn short_request(long: &SimulateRequest, long_result: &SimulationResult) -> SimulateRequest {
    let speed_kmh = cycle_patch(&long.scenario)
        .speed_kmh
        .expect("the planner sets the speed");
    let mut short = long.clone();
    short.scenario = with_cycle(&long.scenario, speed_kmh, SHORT_M);
    let mut implement = implement_patch(&short.scenario);
    implement.set_depth_m = Some(long_result.calibration.set_depth_m);
    short.scenario.implement = Some(PartSpec::Patch(implement));
    short.target_depth_m = None;
    short.p_gain = Some(GainChoice::Fixed(long_result.calibration.p_gain));
    short
}

/// Measures a mode: the long cycle as `long` asks (calibrating depth and gain), then the short
/// one with the set depth and gain it found.
pub fn measure(sim: &mut dyn Simulator, long: &SimulateRequest) -> Result<ModeCost, CostError> {
    let speed_kmh = cycle_patch(&long.scenario)
        .speed_kmh
        .expect("the planner sets the speed");
    let a = sim.simulate(long)?;
    let main_long = a.outcome.main_cycle.ok_or_else(|| {
        CostError::Failed(
            a.outcome
                .failure
                .as_ref()
                .map(|f| format!("{:?}: {}", f.reason, f.detail))
                .unwrap_or_else(|| "the run did not succeed".into()),
        )
    })?;
    let b = sim.simulate(&short_request(long, &a))?;
    let main_short = b.outcome.main_cycle.ok_or_else(|| {
        CostError::Failed(format!(
            "the {SHORT_M} m cycle failed where the {LONG_M} m one succeeded: {}",
            b.outcome
                .failure
                .as_ref()
                .map(|f| f.detail.clone())
                .unwrap_or_default()
        ))
    })?;
    let dd = main_long.distance_m - main_short.distance_m;
    let e = (main_long.battery_energy_wh - main_short.battery_energy_wh) / dd;
    let k = (main_long.duration_s - main_short.duration_s) / dd;
    Ok(ModeCost {
        speed_kmh,
        energy_wh_per_m: e,
        stop_energy_wh: main_short.battery_energy_wh - e * main_short.distance_m,
        time_s_per_m: k,
        stop_time_s: main_short.duration_s - k * main_short.distance_m,
        set_depth_m: a.calibration.set_depth_m,
        p_gain: a.calibration.p_gain,
        request_hashes: vec![b.provenance.request_hash, a.provenance.request_hash],
        pack_energy_wh: main_long.area_per_charge_ha
            * main_long.energy_consumption_kwh_per_ha
            * 1000.0,
    })
}
