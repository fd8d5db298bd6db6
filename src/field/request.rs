//! The whole-field request ([`FieldPlanRequest`]) and its validation gate, the only way to the
//! [`ValidFieldPlan`] that [`super::plan`] takes.
//!
//! Errors are the simulator's [`FieldError`]s: a JSON pointer into the request, a [`Code`], a
//! reason and, for a number out of its range, the range.

use geo::{Area, BoundingRect, MultiPolygon, Polygon, Validation};
use serde::de::{self, Deserializer, Visitor};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::geometry::{self, LocalFrame};
use crate::sim::request::{AutoMarker, SimulateRequest};
use crate::sim::spec::ScenarioSpec;
use crate::sim::validate::{Bound, Checker, Code, FieldError, ValidationErrors};

/// Caps that keep one field plan from exhausting the service.
pub mod caps {
    /// Largest field [ha] (10 km²).
    pub const MAX_FIELD_AREA_HA: f64 = 1000.0;
    /// Largest extent of the field's bounding box in either direction [m]; it also bounds the
    /// error of the local projection (see `geometry::LocalFrame`).
    pub const MAX_EXTENT_M: f64 = 10_000.0;
    /// Most boundary vertices, all rings together.
    pub const MAX_VERTICES: usize = 50_000;
    /// Most swath rows (the field's extent across the swaths divided by the working width).
    pub const MAX_ROWS: f64 = 20_000.0;
    /// Most candidate speeds of a speed search.
    pub const MAX_SPEED_CANDIDATES: usize = 25;
    /// Most robots of a fleet.
    pub const MAX_ROBOTS: u32 = 100;
}

/// A number, or the literal `"auto"`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
#[serde(untagged)]
pub enum NumberOrAuto {
    /// Written `"auto"`.
    Auto(AutoMarker),
    Value(f64),
}

impl NumberOrAuto {
    pub const AUTO: NumberOrAuto = NumberOrAuto::Auto(AutoMarker::Auto);

    /// The number, `None` for `"auto"`.
    pub fn value(self) -> Option<f64> {
        match self {
            NumberOrAuto::Value(v) => Some(v),
            NumberOrAuto::Auto(_) => None,
        }
    }
}

impl<'de> Deserialize<'de> for NumberOrAuto {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = NumberOrAuto;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("\"auto\" or a number")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<NumberOrAuto, E> {
                if v == "auto" {
                    Ok(NumberOrAuto::AUTO)
                } else {
                    Err(E::invalid_value(de::Unexpected::Str(v), &self))
                }
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<NumberOrAuto, E> {
                Ok(NumberOrAuto::Value(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<NumberOrAuto, E> {
                Ok(NumberOrAuto::Value(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<NumberOrAuto, E> {
                Ok(NumberOrAuto::Value(v as f64))
            }
        }
        d.deserialize_any(V)
    }
}

impl std::str::FromStr for NumberOrAuto {
    type Err = String;
    fn from_str(text: &str) -> Result<Self, String> {
        if text == "auto" {
            return Ok(NumberOrAuto::AUTO);
        }
        text.parse::<f64>()
            .map(NumberOrAuto::Value)
            .map_err(|_| format!("expected a number or \"auto\", got \"{text}\""))
    }
}

/// The coordinate reference of the boundary and the depot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Crs {
    /// WGS 84 longitude, latitude in degrees (GeoJSON's own, RFC 7946). The output is in WGS 84
    /// too.
    #[default]
    Wgs84,
    /// Local metres: x east, y north.
    LocalM,
}

/// A GeoJSON `Polygon` or `MultiPolygon`: rings of positions `[x, y]` (a third number, an
/// altitude, is allowed and ignored); the first ring of a polygon is its boundary, the others
/// are holes (obstacles).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(tag = "type", deny_unknown_fields)]
pub enum Boundary {
    Polygon {
        coordinates: Vec<Vec<Vec<f64>>>,
    },
    MultiPolygon {
        coordinates: Vec<Vec<Vec<Vec<f64>>>>,
    },
}

/// A GeoJSON `Point`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(tag = "type", deny_unknown_fields)]
pub enum DepotPoint {
    Point { coordinates: Vec<f64> },
}

/// What an automatic speed choice minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Objective {
    /// Total battery energy of the field.
    #[default]
    Energy,
    /// The time until the last robot is back at the depot.
    Time,
    /// The fewest robots that meet the deadline (then the shortest time); needs `deadline`.
    Robots,
}

/// The speeds a `"auto"` speed tries: `min_kmh`, `min_kmh + step_kmh`, … up to `max_kmh`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SpeedSearch {
    #[serde(default = "default_min_speed")]
    pub min_kmh: f64,
    #[serde(default = "default_max_speed")]
    pub max_kmh: f64,
    #[serde(default = "default_speed_step")]
    pub step_kmh: f64,
    #[serde(default)]
    pub objective: Objective,
}

fn default_min_speed() -> f64 {
    4.0
}
fn default_max_speed() -> f64 {
    10.0
}
fn default_speed_step() -> f64 {
    2.0
}

impl Default for SpeedSearch {
    fn default() -> Self {
        SpeedSearch {
            min_kmh: default_min_speed(),
            max_kmh: default_max_speed(),
            step_kmh: default_speed_step(),
            objective: Objective::Energy,
        }
    }
}

/// How a robot is recharged at the depot: give exactly one of the two.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Charging {
    /// Charger power at the pack [kW]: the charging time is the energy put back divided by it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub charger_power_kw: Option<f64>,
    /// A battery swap instead, taking this long [min] whatever the state of charge.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub swap_time_min: Option<f64>,
}

impl Default for Charging {
    fn default() -> Self {
        Charging {
            charger_power_kw: Some(3.0),
            swap_time_min: None,
        }
    }
}

/// Finish by a deadline: the smallest fleet that does.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Deadline {
    /// Days available.
    pub days: f64,
    /// Hours a robot may run per day (work, turns, trips and charging all count).
    pub working_hours_per_day: f64,
    /// The largest fleet to try (default 20).
    #[serde(default = "default_max_robots")]
    pub max_robots: u32,
}

fn default_max_robots() -> u32 {
    20
}

/// A whole-field job: the field, the robot and soil, and how it is worked.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FieldPlanRequest {
    /// The field: a GeoJSON `Polygon` or `MultiPolygon`, holes for obstacles.
    pub boundary: Boundary,
    /// `wgs84` (default: longitude, latitude) or `local_m`.
    #[serde(default)]
    pub crs: Crs,
    /// Robot, soil, implement (and any other part) as in a simulate request. The implement's
    /// `working_width_m` is the swath width.
    pub scenario: ScenarioSpec,
    /// The actual average tine depth to work at [m] (calibrated as `simulate` does).
    pub target_depth_m: f64,
    /// Working speed [km/h], or `"auto"` (see `speed_search`).
    pub speed_kmh: NumberOrAuto,
    /// The speeds `"auto"` tries and what it minimises.
    #[serde(default)]
    pub speed_search: SpeedSearch,
    /// Passes around the boundary (and around each hole) worked as headland (default 2).
    #[serde(default = "default_headland_passes")]
    pub headland_passes: u32,
    /// Direction of the swaths, a bearing in degrees clockwise from north (y) in [0, 180), or
    /// `"auto"` (default): the direction that minimises the estimated working time.
    #[serde(default = "auto")]
    pub swath_angle_deg: NumberOrAuto,
    /// Smallest turning radius of robot and harrow [m] (default 2).
    #[serde(default = "default_turning_radius")]
    pub turning_radius_m: f64,
    /// Speed on headland turns, implement raised [km/h] (default 4).
    #[serde(default = "default_turning_speed")]
    pub turning_speed_kmh: f64,
    /// Speed of depot trips and transfers, implement raised [km/h] (default 6).
    #[serde(default = "default_transport_speed")]
    pub transport_speed_kmh: f64,
    /// The depot (charger); default: the boundary vertex nearest the field's centroid.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub depot: Option<DepotPoint>,
    /// State of charge each robot starts with (default 1).
    #[serde(default = "one")]
    pub start_state_of_charge: f64,
    /// State of charge a robot never goes below: it leaves for the depot before (default 0.2).
    #[serde(default = "default_reserve")]
    pub reserve_state_of_charge: f64,
    /// Recharging at the depot, to full (default a 3 kW charger).
    #[serde(default)]
    pub charging: Charging,
    /// Number of robots (default 1); give this or `deadline`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robots: Option<u32>,
    /// Finish by a deadline with the smallest fleet; give this or `robots`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub deadline: Option<Deadline>,
}

fn default_headland_passes() -> u32 {
    2
}
fn auto() -> NumberOrAuto {
    NumberOrAuto::AUTO
}
fn default_turning_radius() -> f64 {
    2.0
}
fn default_turning_speed() -> f64 {
    4.0
}
fn default_transport_speed() -> f64 {
    6.0
}
fn one() -> f64 {
    1.0
}
fn default_reserve() -> f64 {
    0.2
}

const SPEED: Bound = Bound::closed(0.5, 25.0);
const ANGLE: Bound = Bound {
    minimum: 0.0,
    maximum: 180.0,
    exclusive_minimum: false,
    exclusive_maximum: true,
};

/// How the fleet is sized.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fleet {
    Fixed(u32),
    Deadline(Deadline),
}

/// How a robot is recharged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Recharge {
    /// Charger power at the pack [W].
    Charger { power_w: f64 },
    /// Swap time [s].
    Swap { time_s: f64 },
}

/// A request that passed [`FieldPlanRequest::validate`]: the field in local metres, the
/// simulation template and every choice made explicit.
#[derive(Debug, Clone)]
pub struct ValidFieldPlan {
    pub(crate) request: FieldPlanRequest,
    /// The field in the local metric frame.
    pub(crate) field: MultiPolygon<f64>,
    /// The projection (`None` for a `local_m` request).
    pub(crate) frame: Option<LocalFrame>,
    /// The depot in the local frame.
    pub(crate) depot: (f64, f64),
    /// Working width [m], from the scenario's implement.
    pub(crate) working_width_m: f64,
    /// The working speeds to try (one unless the speed is `"auto"`).
    pub(crate) speeds_kmh: Vec<f64>,
    pub(crate) fleet: Fleet,
    pub(crate) recharge: Recharge,
}

impl ValidFieldPlan {
    /// The request as it was validated.
    pub fn request(&self) -> &FieldPlanRequest {
        &self.request
    }
    /// The field in the local metric frame [m].
    pub fn field(&self) -> &MultiPolygon<f64> {
        &self.field
    }
    /// The projection of a `wgs84` request.
    pub fn frame(&self) -> Option<&LocalFrame> {
        self.frame.as_ref()
    }
    /// The depot in the local frame [m].
    pub fn depot(&self) -> (f64, f64) {
        self.depot
    }
    pub fn working_width_m(&self) -> f64 {
        self.working_width_m
    }
    /// The working speeds the plan tries [km/h].
    pub fn speeds_kmh(&self) -> &[f64] {
        &self.speeds_kmh
    }
}

impl FieldPlanRequest {
    /// Parses a JSON value, naming the offending field on failure.
    pub fn from_json(value: &serde_json::Value) -> Result<Self, ValidationErrors> {
        Ok(crate::sim::validate::parse(value)?)
    }

    /// The simulate request of a working pass at `speed_kmh` (a template: `energy` sets the
    /// cycle distance).
    pub fn working_request(&self, speed_kmh: f64) -> SimulateRequest {
        super::energy::working_request(&self.scenario, self.target_depth_m, speed_kmh)
    }

    /// The validation gate: every problem at once, each naming its field.
    pub fn validate(&self) -> Result<ValidFieldPlan, ValidationErrors> {
        let mut c = Checker::default();
        // The simulation itself: the same pointers (`/scenario/…`, `/target_depth_m`).
        let first_speed = match self.speed_kmh {
            NumberOrAuto::Value(v) => v,
            NumberOrAuto::Auto(_) => self.speed_search.min_kmh,
        };
        let mut width = None;
        match self
            .working_request(first_speed.clamp(0.5, 25.0))
            .validate()
        {
            Ok(v) => width = Some(v.scenario().implement.working_width_m),
            Err(e) => c.errors.extend(
                e.errors
                    .into_iter()
                    .filter(|f| !f.pointer.starts_with("/scenario/cycle/speed_kmh")),
            ),
        }
        let speeds = self.speeds(&mut c);
        let passes_ok = c.range(
            "/headland_passes",
            self.headland_passes as f64,
            Bound::up_to(20.0),
        );
        if let NumberOrAuto::Value(a) = self.swath_angle_deg {
            c.range("/swath_angle_deg", a, ANGLE);
        }
        c.range(
            "/turning_radius_m",
            self.turning_radius_m,
            Bound::positive(50.0),
        );
        c.range("/turning_speed_kmh", self.turning_speed_kmh, SPEED);
        c.range("/transport_speed_kmh", self.transport_speed_kmh, SPEED);
        let reserve_ok = c.range(
            "/reserve_state_of_charge",
            self.reserve_state_of_charge,
            Bound::closed(0.0, 0.9),
        );
        let start_ok = c.range(
            "/start_state_of_charge",
            self.start_state_of_charge,
            Bound::closed(0.0, 1.0),
        );
        if reserve_ok && start_ok && self.start_state_of_charge < self.reserve_state_of_charge {
            c.fail(
                "/start_state_of_charge",
                Code::Inconsistent,
                format!(
                    "is below /reserve_state_of_charge ({})",
                    self.reserve_state_of_charge
                ),
            );
        }
        let recharge = self.recharge(&mut c);
        let fleet = self.fleet(&mut c);
        let shape = geometry::check_boundary(&self.boundary, self.crs, &mut c);
        let depot_local = shape
            .as_ref()
            .and_then(|(field, frame)| self.depot_point(field, frame.as_ref(), &mut c));
        if let (Some((field, _)), Some(w)) = (&shape, width) {
            field_size(field, w, &mut c);
            if passes_ok
                && c.errors.is_empty()
                && geometry::inner_area(field, self.headland_passes as f64 * w) <= 0.0
            {
                c.fail(
                    "/headland_passes",
                    Code::Inconsistent,
                    format!(
                        "leaves no field inside the headlands: {} passes of {w} m (the implement's working_width_m) are wider than the field allows",
                        self.headland_passes
                    ),
                );
            }
        }
        c.finish()?;
        let (field, frame) = shape.expect("checked");
        Ok(ValidFieldPlan {
            request: self.clone(),
            field,
            frame,
            depot: depot_local.expect("checked"),
            working_width_m: width.expect("checked"),
            speeds_kmh: speeds,
            fleet: fleet.expect("checked"),
            recharge: recharge.expect("checked"),
        })
    }

    fn speeds(&self, c: &mut Checker) -> Vec<f64> {
        match self.speed_kmh {
            NumberOrAuto::Value(v) => {
                c.range("/speed_kmh", v, SPEED);
                vec![v]
            }
            NumberOrAuto::Auto(_) => {
                let s = &self.speed_search;
                let ok = [
                    c.range("/speed_search/min_kmh", s.min_kmh, SPEED),
                    c.range("/speed_search/max_kmh", s.max_kmh, SPEED),
                    c.range("/speed_search/step_kmh", s.step_kmh, Bound::positive(25.0)),
                ];
                if !ok.iter().all(|&b| b) {
                    return Vec::new();
                }
                if s.max_kmh < s.min_kmh {
                    c.fail(
                        "/speed_search/max_kmh",
                        Code::Inconsistent,
                        format!("is below /speed_search/min_kmh ({})", s.min_kmh),
                    );
                    return Vec::new();
                }
                let n = ((s.max_kmh - s.min_kmh) / s.step_kmh + 1e-9).floor() as usize + 1;
                if n > caps::MAX_SPEED_CANDIDATES {
                    c.fail(
                        "/speed_search/step_kmh",
                        Code::TooLarge,
                        format!(
                            "gives {n} candidate speeds; at most {} are allowed",
                            caps::MAX_SPEED_CANDIDATES
                        ),
                    );
                    return Vec::new();
                }
                if s.objective == Objective::Robots && self.deadline.is_none() {
                    c.fail(
                        "/speed_search/objective",
                        Code::Inconsistent,
                        "\"robots\" needs /deadline: the fewest robots that finish by it",
                    );
                }
                (0..n).map(|i| s.min_kmh + i as f64 * s.step_kmh).collect()
            }
        }
    }

    fn recharge(&self, c: &mut Checker) -> Option<Recharge> {
        match (self.charging.charger_power_kw, self.charging.swap_time_min) {
            (Some(p), None) => c
                .range("/charging/charger_power_kw", p, Bound::positive(1000.0))
                .then_some(Recharge::Charger {
                    power_w: p * 1000.0,
                }),
            (None, Some(t)) => c
                .range("/charging/swap_time_min", t, Bound::up_to(1440.0))
                .then_some(Recharge::Swap { time_s: t * 60.0 }),
            _ => {
                c.fail(
                    "/charging",
                    Code::Inconsistent,
                    "give exactly one of charger_power_kw and swap_time_min",
                );
                None
            }
        }
    }

    fn fleet(&self, c: &mut Checker) -> Option<Fleet> {
        let max = caps::MAX_ROBOTS as f64;
        match (self.robots, self.deadline) {
            (Some(_), Some(_)) => {
                c.fail(
                    "/deadline",
                    Code::Inconsistent,
                    "give either /robots or /deadline, not both",
                );
                None
            }
            (None, Some(d)) => {
                let ok = [
                    c.range("/deadline/days", d.days, Bound::positive(365.0)),
                    c.range(
                        "/deadline/working_hours_per_day",
                        d.working_hours_per_day,
                        Bound::positive(24.0),
                    ),
                    c.range(
                        "/deadline/max_robots",
                        d.max_robots as f64,
                        Bound::closed(1.0, max),
                    ),
                ];
                ok.iter().all(|&b| b).then_some(Fleet::Deadline(d))
            }
            (n, None) => {
                let n = n.unwrap_or(1);
                c.range("/robots", n as f64, Bound::closed(1.0, max))
                    .then_some(Fleet::Fixed(n))
            }
        }
    }

    fn depot_point(
        &self,
        field: &MultiPolygon<f64>,
        frame: Option<&LocalFrame>,
        c: &mut Checker,
    ) -> Option<(f64, f64)> {
        let Some(DepotPoint::Point { coordinates }) = &self.depot else {
            return Some(geometry::default_depot(field));
        };
        let p = geometry::position(coordinates, "/depot/coordinates", self.crs, c)?;
        Some(match frame {
            Some(f) => f.to_local(p.0, p.1),
            None => p,
        })
    }
}

/// The documented caps on the field's size.
fn field_size(field: &MultiPolygon<f64>, width_m: f64, c: &mut Checker) {
    let area_ha = field.unsigned_area() / 1e4;
    if area_ha > caps::MAX_FIELD_AREA_HA {
        c.fail(
            "/boundary",
            Code::TooLarge,
            format!(
                "encloses {area_ha:.1} ha; at most {} ha are allowed",
                caps::MAX_FIELD_AREA_HA
            ),
        );
        return;
    }
    if let Some(r) = field.bounding_rect() {
        let extent = r.width().max(r.height());
        if extent > caps::MAX_EXTENT_M {
            c.fail(
                "/boundary",
                Code::TooLarge,
                format!(
                    "extends {extent:.0} m; at most {} m are allowed",
                    caps::MAX_EXTENT_M
                ),
            );
        } else if std::f64::consts::SQRT_2 * extent / width_m > caps::MAX_ROWS {
            c.fail(
                "/boundary",
                Code::TooLarge,
                format!(
                    "would need up to {:.0} swath rows of {width_m} m; at most {} are allowed",
                    std::f64::consts::SQRT_2 * extent / width_m,
                    caps::MAX_ROWS
                ),
            );
        }
    }
}

/// The polygon's validity problems as field errors under `pointer` (the polygon's
/// `coordinates`): ring `0` is the boundary, `1…` the holes.
pub(crate) fn polygon_errors(polygon: &Polygon<f64>, pointer: &str, c: &mut Checker) {
    use geo::algorithm::validation::{InvalidPolygon, RingRole};
    let ring = |r: &RingRole| match r {
        RingRole::Exterior => format!("{pointer}/0"),
        RingRole::Interior(i) => format!("{pointer}/{}", i + 1),
    };
    for e in polygon.validation_errors() {
        let (at, code) = match &e {
            InvalidPolygon::TooFewPointsInRing(r) => (ring(r), Code::OutOfRange),
            InvalidPolygon::NonFiniteCoord(r, _) => (ring(r), Code::NotFinite),
            InvalidPolygon::SelfIntersection(r) => (ring(r), Code::Inconsistent),
            InvalidPolygon::InteriorRingNotContainedInExteriorRing(r) => {
                (ring(r), Code::Inconsistent)
            }
            InvalidPolygon::IntersectingRingsOnALine(_, r)
            | InvalidPolygon::IntersectingRingsOnAnArea(_, r)
            | InvalidPolygon::InteriorNotSimplyConnected(_, r) => (ring(r), Code::Inconsistent),
        };
        let reason = match &e {
            InvalidPolygon::SelfIntersection(_) => {
                "is self-intersecting: its edges cross (list the vertices in order around the field)".to_owned()
            }
            other => format!("is invalid: {other}"),
        };
        if !c.errors.iter().any(|f| f.pointer == at) {
            c.errors.push(FieldError::new(at, code, reason));
        }
    }
}

/// The boundary of a GeoJSON document: a `Polygon` or `MultiPolygon` geometry, a `Feature`
/// with one, or a `FeatureCollection` whose polygon features together make the field.
pub fn boundary_from_geojson(doc: &serde_json::Value) -> Result<Boundary, FieldError> {
    let kind = doc.get("type").and_then(|t| t.as_str()).unwrap_or("");
    match kind {
        "Polygon" | "MultiPolygon" => crate::sim::validate::parse(doc),
        "Feature" => boundary_from_geojson(doc.get("geometry").unwrap_or(&serde_json::Value::Null))
            .map_err(|e| e.under("/geometry")),
        "FeatureCollection" => {
            let mut polygons = Vec::new();
            let features = doc
                .get("features")
                .and_then(|f| f.as_array())
                .cloned()
                .unwrap_or_default();
            for (i, f) in features.iter().enumerate() {
                match boundary_from_geojson(f).map_err(|e| e.under(&format!("/features/{i}")))? {
                    Boundary::Polygon { coordinates } => polygons.push(coordinates),
                    Boundary::MultiPolygon { coordinates } => polygons.extend(coordinates),
                }
            }
            match polygons.len() {
                0 => Err(FieldError::new(
                    "/features",
                    Code::Required,
                    "has no Polygon or MultiPolygon feature",
                )),
                1 => Ok(Boundary::Polygon {
                    coordinates: polygons.pop().expect("one"),
                }),
                _ => Ok(Boundary::MultiPolygon {
                    coordinates: polygons,
                }),
            }
        }
        other => Err(FieldError::new(
            "/type",
            Code::UnknownValue,
            format!("is \"{other}\"; expected Polygon, MultiPolygon, Feature or FeatureCollection"),
        )),
    }
}
