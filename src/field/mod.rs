//! Whole-field jobs: how many kWh, charges, hours and robots a field takes, and where each
//! robot stops to charge.
//!
//! Pure (no I/O, no async): [`FieldPlanRequest::validate`] is the gate to a
//! [`ValidFieldPlan`]; [`plan`] takes it with a [`Simulator`] (the core directly through
//! [`Execute`], or a job service's cache of `simulate` jobs) and a [`PlanObserver`], and
//! returns a [`FieldPlan`]: a summary and a GeoJSON `FeatureCollection`.
//!
//! The pieces: `geometry` (projection, headlands, swaths), `route` (swath order, turns),
//! `energy` (what a metre costs, from simulations), `plan` (battery, charging, fleet).
//!
//! # What is approximated
//! See [`APPROXIMATIONS`]; the same sentences are in every plan's output.

pub mod energy;
pub mod geometry;
pub mod plan;
pub mod request;
pub mod route;

use geo::MultiPolygon;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

pub use energy::{Execute, Memoized, ModeCost, Simulator};
pub use request::{FieldPlanRequest, ValidFieldPlan};

use crate::sim::request::{SimulateRequest, SimulationResult};
use crate::sim::{Flow, SimError};
use plan::{Battery, Costs, Leg, LegKind};
use request::{NumberOrAuto, Objective};
use route::{Link, Work, WorkKind};

/// What the plan approximates, as it says in its output.
pub const APPROXIMATIONS: &[&str] = &[
    "A metre of work, turn or trip costs the constant-speed energy of a simulated cycle; each leg adds one stop and restart, both from a pair of 20 m and 60 m cycles (energy and time linear in distance).",
    "The implement is raised for turns and trips (the core's implement mode \"raised\"): no tine forces, the harrow rolling on its wheels.",
    "A turn is simulated as straight travel of the same length at the turning speed: the 2-D model has no lateral dynamics; turn lengths are Dubins-style (U-turn or Ω-turn plus the stagger of the row ends).",
    "Depot trips and transfers to the headland passes are straight lines over the field (obstacles are not avoided).",
    "The state of charge falls by the battery energy over the pack energy (capacity × nominal voltage); charging puts that energy back at the charger power, with no losses or taper.",
    "The working hours of a deadline count everything a robot does, charging included; no charging outside those hours is credited.",
];

/// Progress of a plan.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PlanProgress {
    /// Simulations done, of at most `simulations_of`.
    pub simulations_done: u32,
    pub simulations_of: u32,
}

/// Hears of progress and may cancel the plan.
pub trait PlanObserver {
    fn progress(&mut self, p: PlanProgress) -> Flow;
}

impl<F: FnMut(PlanProgress) -> Flow> PlanObserver for F {
    fn progress(&mut self, p: PlanProgress) -> Flow {
        self(p)
    }
}

/// Why a plan was not made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    #[error("the {mode} simulation: {source}")]
    Simulation {
        mode: &'static str,
        #[source]
        source: SimError,
    },
    /// No working speed is feasible, or the route cannot be done.
    #[error("{0}")]
    Infeasible(String),
    #[error("the plan was cancelled")]
    Cancelled,
}

/// One point of the speed trade-off.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SpeedPoint {
    pub speed_kmh: f64,
    /// Whether the robot can work at this speed (its simulation succeeded) and the route fits.
    pub feasible: bool,
    /// Why not, when infeasible.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    pub total_energy_kwh: Option<f64>,
    pub finish_h: Option<f64>,
    pub robots: Option<u32>,
}

/// Energy by category [kWh].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ToSchema)]
pub struct EnergyBreakdown {
    /// Working passes at speed (swaths and headland passes), without their ends.
    pub working_kwh: f64,
    /// The stop and restart at the ends of the working passes.
    pub swath_ends_kwh: f64,
    /// Headland turns.
    pub turning_kwh: f64,
    /// Depot trips and transfers.
    pub transport_kwh: f64,
    /// The sum of the four.
    pub total_kwh: f64,
}

/// Hours by category, summed over the robots [h].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ToSchema)]
pub struct HoursBreakdown {
    /// Working passes, their ends included.
    pub working_h: f64,
    pub turning_h: f64,
    pub transport_h: f64,
    pub charging_h: f64,
    /// The sum of the four (robot-hours).
    pub total_h: f64,
}

/// The plan's figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Summary {
    pub field_area_ha: f64,
    /// Area inside the headlands.
    pub workable_area_ha: f64,
    /// Area the implement passes over (swaths and headland passes × working width).
    pub worked_area_ha: f64,
    /// Worked minus field area (positive: worked twice somewhere).
    pub overlap_ha: f64,
    pub working_width_m: f64,
    pub working_speed_kmh: f64,
    /// Bearing of the swaths, degrees clockwise from north.
    pub swath_angle_deg: f64,
    pub swaths: u32,
    pub headland_passes: u32,
    pub turns: u32,
    pub charges: u32,
    pub robots: u32,
    pub working_distance_km: f64,
    pub turning_distance_km: f64,
    pub transport_distance_km: f64,
    pub energy: EnergyBreakdown,
    pub hours: HoursBreakdown,
    /// Total energy over the field area.
    pub energy_kwh_per_ha: f64,
    /// Field area worked per pack energy between full and the reserve, at this plan's kWh/ha.
    pub area_per_charge_ha: f64,
    /// Pack energy (capacity × nominal voltage).
    pub pack_energy_kwh: f64,
    /// Until the last robot is back at the depot.
    pub finish_h: f64,
    /// Field area over the finishing time, the fleet together.
    pub effective_field_capacity_ha_per_h: f64,
    /// Working hours over all robot-hours.
    pub field_efficiency: f64,
    /// With a deadline: whether the fleet meets it (`false`: not even `max_robots` do).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub deadline_met: Option<bool>,
}

/// A GeoJSON geometry of the output.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(tag = "type")]
pub enum OutGeometry {
    LineString { coordinates: Vec<[f64; 2]> },
    Point { coordinates: [f64; 2] },
}

/// The properties every feature carries.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct FeatureProperties {
    pub kind: LegKind,
    /// Robot number, from 0.
    pub robot: u32,
    /// Position in the robot's timeline, from 0.
    pub order: u32,
    pub length_m: f64,
    /// Battery energy drawn [Wh]; for a `charge`, the energy put back.
    pub energy_wh: f64,
    /// From the robot's start [h].
    pub start_h: f64,
    pub end_h: f64,
    pub state_of_charge_start: f64,
    pub state_of_charge_end: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Feature {
    /// Always `Feature`.
    #[serde(rename = "type")]
    pub kind: String,
    pub geometry: OutGeometry,
    pub properties: FeatureProperties,
}

/// A GeoJSON `FeatureCollection`: every leg of every robot (swaths, headland passes, turns,
/// transfers and depot trips as `LineString`s, charges as `Point`s), in WGS 84 when the
/// request was.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct FeatureCollection {
    /// Always `FeatureCollection`.
    #[serde(rename = "type")]
    pub kind: String,
    pub features: Vec<Feature>,
}

/// The plan of a whole field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct FieldPlan {
    pub summary: Summary,
    /// The measured costs of the chosen speed.
    pub costs: Costs,
    /// With `speed_kmh: "auto"`: every speed tried, in order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub speed_tradeoff: Vec<SpeedPoint>,
    pub approximations: Vec<String>,
    pub geojson: FeatureCollection,
}

/// The geometry of a plan, independent of the speed.
struct Layout {
    inner: MultiPolygon<f64>,
    headlands: Vec<Vec<(f64, f64)>>,
}

/// Makes the plan: simulates the modes (through `sim`), lays out the swaths, routes, splits
/// the route among the robots and runs their timelines.
pub fn plan(
    valid: &ValidFieldPlan,
    sim: &mut dyn Simulator,
    observer: &mut dyn PlanObserver,
) -> Result<FieldPlan, PlanError> {
    let r = &valid.request;
    let w = valid.working_width_m;
    let inset = r.headland_passes as f64 * w;
    let layout = Layout {
        inner: geometry::inset(&valid.field, inset),
        headlands: geometry::headland_rings(&valid.field, r.headland_passes, w)
            .into_iter()
            .map(|l| l.coords().map(|c| (c.x, c.y)).collect())
            .collect(),
    };
    let total_sims = 4 + 2 * valid.speeds_kmh.len() as u32;
    let mut done = 0u32;
    let mut tick = |observer: &mut dyn PlanObserver, n: u32| -> Result<(), PlanError> {
        done += n;
        match observer.progress(PlanProgress {
            simulations_done: done,
            simulations_of: total_sims,
        }) {
            Flow::Continue => Ok(()),
            Flow::Cancel => Err(PlanError::Cancelled),
        }
    };
    let measure = |sim: &mut dyn Simulator, mode: &'static str, req| {
        energy::measure(sim, &req).map_err(|e| match e {
            energy::CostError::Simulation(SimError::Cancelled) => PlanError::Cancelled,
            energy::CostError::Simulation(source) => PlanError::Simulation { mode, source },
            energy::CostError::Failed(why) => {
                PlanError::Infeasible(format!("the {mode} simulation failed: {why}"))
            }
        })
    };
    let mut longs = long_requests(valid).into_iter();
    let mut next_long = || longs.next().expect("a long request per mode");
    let turning = measure(sim, "turning", next_long())?;
    tick(observer, 2)?;
    let transport = measure(sim, "transport", next_long())?;
    tick(observer, 2)?;
    let mut best: Option<(f64, FieldPlan)> = None;
    let mut curve = Vec::new();
    for &speed in &valid.speeds_kmh {
        let working = measure(sim, "working", next_long());
        tick(observer, 2)?;
        let attempt = working.and_then(|working| {
            let costs = Costs {
                working,
                turning: turning.clone(),
                transport: transport.clone(),
            };
            plan_at(valid, &layout, costs)
        });
        match attempt {
            Ok(p) => {
                let s = &p.summary;
                curve.push(SpeedPoint {
                    speed_kmh: speed,
                    feasible: true,
                    reason: None,
                    total_energy_kwh: Some(s.energy.total_kwh),
                    finish_h: Some(s.finish_h),
                    robots: Some(s.robots),
                });
                let score = match r.speed_search.objective {
                    _ if valid.speeds_kmh.len() == 1 => 0.0,
                    Objective::Energy => s.energy.total_kwh,
                    Objective::Time => s.finish_h,
                    Objective::Robots => {
                        let missed = if s.deadline_met == Some(true) {
                            0.0
                        } else {
                            1e6
                        };
                        missed + s.robots as f64 * 1e3 + s.finish_h.min(999.0)
                    }
                };
                if best.as_ref().is_none_or(|b| score < b.0) {
                    best = Some((score, p));
                }
            }
            Err(PlanError::Infeasible(why)) => curve.push(SpeedPoint {
                speed_kmh: speed,
                feasible: false,
                reason: Some(why),
                total_energy_kwh: None,
                finish_h: None,
                robots: None,
            }),
            Err(e) => return Err(e),
        }
    }
    match best {
        Some((_, mut p)) => {
            if matches!(r.speed_kmh, NumberOrAuto::Auto(_)) {
                p.speed_tradeoff = curve;
            }
            Ok(p)
        }
        None => Err(PlanError::Infeasible(
            curve
                .iter()
                .map(|c| {
                    format!(
                        "{} km/h: {}",
                        c.speed_kmh,
                        c.reason.as_deref().unwrap_or("infeasible")
                    )
                })
                .collect::<Vec<_>>()
                .join("; "),
        )),
    }
}

/// The calibrated (long) simulation of every mode, in the order [`plan`] measures them:
/// turning, transport, then working at each speed of [`ValidFieldPlan::speeds_kmh`]. Each
/// mode's short cycle depends on what its long one's calibration found
/// ([`energy::short_request`]).
pub fn long_requests(valid: &ValidFieldPlan) -> Vec<SimulateRequest> {
    let r = &valid.request;
    let mut out = vec![
        energy::transport_request(&r.scenario, r.turning_speed_kmh),
        energy::transport_request(&r.scenario, r.transport_speed_kmh),
    ];
    out.extend(
        valid
            .speeds_kmh
            .iter()
            .map(|&v| energy::working_request(&r.scenario, r.target_depth_m, v)),
    );
    out
}

/// The simulations [`plan`] needs that `known` cannot answer yet, given those it can: the long
/// cycle of every mode it has no result for, and the short cycle of every mode whose long one
/// succeeded (a failed long cycle needs nothing more; the plan reports it). Empty: [`plan`]
/// with a simulator that answers as `known` does runs no new simulation. A job service
/// submits these and asks again once they are done (at most twice per plan).
pub fn simulations_needed(
    valid: &ValidFieldPlan,
    known: &mut dyn FnMut(&SimulateRequest) -> Option<SimulationResult>,
) -> Vec<SimulateRequest> {
    let mut needed = Vec::new();
    for long in long_requests(valid) {
        match known(&long) {
            None => needed.push(long),
            Some(a) if a.outcome.main_cycle.is_some() => {
                let short = energy::short_request(&long, &a);
                if known(&short).is_none() {
                    needed.push(short);
                }
            }
            Some(_) => {}
        }
    }
    needed
}

/// The swath bearing: the request's, or the candidate with the least estimated working time
/// (passes at speed, their ends, and a U-turn between rows).
fn choose_bearing(valid: &ValidFieldPlan, layout: &Layout, costs: &Costs) -> f64 {
    let r = &valid.request;
    if let NumberOrAuto::Value(b) = r.swath_angle_deg {
        return b;
    }
    let w = valid.working_width_m;
    let turn = costs.turning.time_s(route::u_turn_m(
        w.max(2.0 * r.turning_radius_m),
        r.turning_radius_m,
    ));
    let mut best = (f64::INFINITY, 0.0);
    for b in geometry::candidate_bearings(&valid.field) {
        let (count, length) = geometry::swath_count_and_length(&layout.inner, b, w);
        let t =
            costs.working.time_s_per_m * length + count as f64 * (costs.working.stop_time_s + turn);
        if t < best.0 - 1e-9 {
            best = (t, b);
        }
    }
    best.1
}

/// The plan at one working speed.
fn plan_at(valid: &ValidFieldPlan, layout: &Layout, costs: Costs) -> Result<FieldPlan, PlanError> {
    let r = &valid.request;
    let w = valid.working_width_m;
    let bearing = choose_bearing(valid, layout, &costs);
    let swaths = geometry::swaths(&layout.inner, bearing, w);
    let (work, links) = route::route(&swaths, &layout.headlands, r.turning_radius_m);
    let battery = Battery {
        pack_wh: costs.working.pack_energy_wh,
        start_soc: r.start_state_of_charge,
        reserve_soc: r.reserve_state_of_charge,
        recharge: valid.recharge,
    };
    let infeasible = |e: plan::RouteError| PlanError::Infeasible(e.to_string());
    let (robots, legs, deadline_met) = plan::fleet_size(valid.fleet, |n| {
        plan::fleet_timelines(&work, &links, valid.depot, &costs, &battery, n)
    })
    .map_err(infeasible)?;
    let summary = summarize(
        valid,
        layout,
        &costs,
        &work,
        &links,
        &legs,
        bearing,
        robots,
        deadline_met,
    );
    Ok(FieldPlan {
        summary,
        geojson: features(valid, &legs),
        costs,
        speed_tradeoff: Vec::new(),
        approximations: APPROXIMATIONS.iter().map(|s| s.to_string()).collect(),
    })
}

#[allow(clippy::too_many_arguments)]
fn summarize(
    valid: &ValidFieldPlan,
    layout: &Layout,
    costs: &Costs,
    work: &[Work],
    _links: &[Link],
    legs: &[Leg],
    bearing: f64,
    robots: u32,
    deadline_met: Option<bool>,
) -> Summary {
    let w = valid.working_width_m;
    let field_area_ha = geometry::area_m2(&valid.field) / 1e4;
    let worked_m: f64 = work.iter().map(|x| x.length_m).sum();
    let mut e = EnergyBreakdown::default();
    let mut h = HoursBreakdown::default();
    let (mut turns, mut charges) = (0u32, 0u32);
    let (mut turn_m, mut transport_m) = (0.0, 0.0);
    for l in legs {
        let kwh = l.energy_wh / 1000.0;
        let hours = (l.end_s - l.start_s) / 3600.0;
        match l.kind {
            LegKind::Swath | LegKind::Headland => {
                e.swath_ends_kwh += l.stop_energy_wh / 1000.0;
                e.working_kwh += kwh - l.stop_energy_wh / 1000.0;
                h.working_h += hours;
            }
            LegKind::Turn => {
                turns += 1;
                turn_m += l.length_m;
                e.turning_kwh += kwh;
                h.turning_h += hours;
            }
            LegKind::Transfer | LegKind::DepotTrip => {
                transport_m += l.length_m;
                e.transport_kwh += kwh;
                h.transport_h += hours;
            }
            LegKind::Charge => {
                charges += 1;
                h.charging_h += hours;
            }
        }
    }
    e.total_kwh = e.working_kwh + e.swath_ends_kwh + e.turning_kwh + e.transport_kwh;
    h.total_h = h.working_h + h.turning_h + h.transport_h + h.charging_h;
    let finish_h = plan::makespan_s(legs) / 3600.0;
    let pack_kwh = costs.working.pack_energy_wh / 1000.0;
    let kwh_per_ha = e.total_kwh / field_area_ha;
    let worked_area_ha = worked_m * w / 1e4;
    Summary {
        field_area_ha,
        workable_area_ha: geometry::area_m2(&layout.inner) / 1e4,
        worked_area_ha,
        overlap_ha: worked_area_ha - field_area_ha,
        working_width_m: w,
        working_speed_kmh: costs.working.speed_kmh,
        swath_angle_deg: bearing,
        swaths: work.iter().filter(|x| x.kind == WorkKind::Swath).count() as u32,
        headland_passes: valid.request.headland_passes,
        turns,
        charges,
        robots,
        working_distance_km: worked_m / 1000.0,
        turning_distance_km: turn_m / 1000.0,
        transport_distance_km: transport_m / 1000.0,
        energy: e,
        hours: h,
        energy_kwh_per_ha: kwh_per_ha,
        area_per_charge_ha: pack_kwh * (1.0 - valid.request.reserve_state_of_charge) / kwh_per_ha,
        pack_energy_kwh: pack_kwh,
        finish_h,
        effective_field_capacity_ha_per_h: field_area_ha / finish_h,
        field_efficiency: h.working_h / h.total_h,
        deadline_met,
    }
}

/// The legs as GeoJSON features, in WGS 84 when the request was.
fn features(valid: &ValidFieldPlan, legs: &[Leg]) -> FeatureCollection {
    let out = |p: (f64, f64)| -> [f64; 2] {
        match &valid.frame {
            Some(f) => {
                let (lon, lat) = f.to_wgs84(p.0, p.1);
                [lon, lat]
            }
            None => [p.0, p.1],
        }
    };
    let features = legs
        .iter()
        .map(|l| Feature {
            kind: "Feature".into(),
            geometry: if l.kind == LegKind::Charge {
                OutGeometry::Point {
                    coordinates: out(l.path[0]),
                }
            } else {
                OutGeometry::LineString {
                    coordinates: l.path.iter().map(|&p| out(p)).collect(),
                }
            },
            properties: FeatureProperties {
                kind: l.kind,
                robot: l.robot,
                order: l.order,
                length_m: l.length_m,
                energy_wh: l.energy_wh,
                start_h: l.start_s / 3600.0,
                end_h: l.end_s / 3600.0,
                state_of_charge_start: l.soc_start,
                state_of_charge_end: l.soc_end,
            },
        })
        .collect();
    FeatureCollection {
        kind: "FeatureCollection".into(),
        features,
    }
}

impl Summary {
    /// The summary as lines for people.
    pub fn to_text(&self) -> String {
        let e = &self.energy;
        let h = &self.hours;
        let mut s = String::new();
        let mut line = |t: String| {
            s.push_str(&t);
            s.push('\n');
        };
        line(format!(
            "field {:.2} ha ({:.2} ha inside {} headland passes), worked {:.2} ha (overlap {:+.3} ha)",
            self.field_area_ha,
            self.workable_area_ha,
            self.headland_passes,
            self.worked_area_ha,
            self.overlap_ha
        ));
        line(format!(
            "{} swaths at {:.1}° of {:.2} m at {} km/h, {} turns, {} robot(s), {} charge(s)",
            self.swaths,
            self.swath_angle_deg,
            self.working_width_m,
            self.working_speed_kmh,
            self.turns,
            self.robots,
            self.charges
        ));
        line(format!(
            "distance km: working {:.2}, turning {:.2}, transport {:.2}",
            self.working_distance_km, self.turning_distance_km, self.transport_distance_km
        ));
        line(format!(
            "energy kWh: working {:.2}, swath ends {:.2}, turning {:.2}, transport {:.2}, total {:.2} ({:.2} kWh/ha)",
            e.working_kwh,
            e.swath_ends_kwh,
            e.turning_kwh,
            e.transport_kwh,
            e.total_kwh,
            self.energy_kwh_per_ha
        ));
        line(format!(
            "hours: working {:.2}, turning {:.2}, transport {:.2}, charging {:.2}, total {:.2} robot-h",
            h.working_h, h.turning_h, h.transport_h, h.charging_h, h.total_h
        ));
        line(format!(
            "finish {:.2} h; {:.2} ha per charge (pack {:.2} kWh); field capacity {:.3} ha/h; field efficiency {:.1} %",
            self.finish_h,
            self.area_per_charge_ha,
            self.pack_energy_kwh,
            self.effective_field_capacity_ha_per_h,
            100.0 * self.field_efficiency
        ));
        match self.deadline_met {
            Some(true) => line(format!("deadline met with {} robot(s)", self.robots)),
            Some(false) => line(format!(
                "deadline NOT met even with {} robots (the most tried)",
                self.robots
            )),
            None => {}
        }
        s
    }
}
