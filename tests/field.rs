//! Whole-field plans: geometry, route, battery arithmetic and fleet against hand derivations.
//!
//! Most tests use [`Stub`], a simulator that returns a fixed Wh/km per mode and no stop
//! energy, where the test is about geometry or arithmetic; `real_simulations_*` runs the core.

use geo::{Contains, Intersects, LineString, Polygon};
use serde_json::{Value, json};
use tilth::field::geometry::LocalFrame;
use tilth::field::plan::LegKind;
use tilth::field::{self, FieldPlan, FieldPlanRequest, Memoized, Simulator};
use tilth::sim::SimError;
use tilth::sim::calibrate::{Calibration, Effort};
use tilth::sim::outcome::{Failure, FailureReason, Losses, MainCycle};
use tilth::sim::request::{Provenance, SimulateRequest, SimulationResult};
use tilth::sim::scenario::ImplementMode;
use tilth::sim::spec::PartSpec;
use tilth::sim::validate::Code;
use tilth::sim::{Flow, Outcome};

/// A simulator that costs `working_wh_per_km` when the tines work (the request has a target
/// depth, or a set depth above 0) and `raised_wh_per_km` otherwise; stop energy and stop time
/// zero (energy and time exactly proportional to the cycle distance); it fails above
/// `max_speed_kmh`. The pack energy it reports is `pack_wh`.
#[derive(Clone)]
struct Stub {
    working_wh_per_km: f64,
    raised_wh_per_km: f64,
    pack_wh: f64,
    max_speed_kmh: f64,
    /// Working Wh/km grows by this per km/h above 0.
    per_kmh: f64,
    calls: u32,
}

impl Stub {
    fn new(working: f64, raised: f64, pack_wh: f64) -> Self {
        Stub {
            working_wh_per_km: working,
            raised_wh_per_km: raised,
            pack_wh,
            max_speed_kmh: 100.0,
            per_kmh: 0.0,
            calls: 0,
        }
    }
}

impl Simulator for Stub {
    fn simulate(&mut self, r: &SimulateRequest) -> Result<SimulationResult, SimError> {
        self.calls += 1;
        let Some(PartSpec::Patch(cycle)) = &r.scenario.cycle else {
            panic!("the planner patches the cycle")
        };
        let (speed, distance) = (cycle.speed_kmh.unwrap(), cycle.distance_m.unwrap());
        let raised = match &r.scenario.implement {
            Some(PartSpec::Patch(p)) => p.mode == Some(ImplementMode::Raised),
            _ => false,
        };
        let working = !raised;
        let wh_per_km = if working {
            self.working_wh_per_km + self.per_kmh * speed
        } else {
            self.raised_wh_per_km
        };
        let kwh_per_ha = wh_per_km / (1.3 * 100.0);
        let ok = speed <= self.max_speed_kmh;
        let main = MainCycle {
            energy_consumption_wh_per_km: wh_per_km,
            energy_consumption_kwh_per_ha: kwh_per_ha,
            area_per_charge_ha: if kwh_per_ha > 0.0 {
                self.pack_wh / 1000.0 / kwh_per_ha
            } else {
                0.0
            },
            battery_energy_wh: wh_per_km * distance / 1000.0,
            distance_m: distance,
            duration_s: distance / (speed / 3.6),
            regenerated_energy_wh: 0.0,
            mechanical_energy_change_wh: 0.0,
            energy_balance_residual: 0.0,
            losses: Losses::default(),
            losses_per_km: Losses::default().per_km(1.0),
        };
        Ok(SimulationResult {
            provenance: Provenance {
                model_version: "stub".into(),
                schema_version: "stub".into(),
                request_hash: format!("stub:{speed}:{distance}:{working}"),
            },
            calibration: Calibration {
                set_depth_m: if working { 0.08 } else { 0.0 },
                p_gain: 5.0,
                depth: None,
                gain: None,
                effort: Effort {
                    runs: 1,
                    simulated_s: 1.0,
                },
            },
            outcome: Outcome {
                success: ok,
                failure: (!ok).then(|| Failure {
                    reason: FailureReason::TorqueLimited,
                    detail: "stub: too fast".into(),
                }),
                p_gain: 5.0,
                main_cycle: ok.then_some(main),
                time_to_target_s: None,
                peak_speed_kmh: None,
                constant_speed: None,
                simulated_time_s: 1.0,
                series: None,
            },
        })
    }
}

fn rect(x0: f64, y0: f64, w: f64, h: f64) -> Value {
    json!([
        [x0, y0],
        [x0 + w, y0],
        [x0 + w, y0 + h],
        [x0, y0 + h],
        [x0, y0]
    ])
}

/// A request over a local-metre polygon, 2 headland passes, swaths north–south.
fn request(rings: Value, extra: Value) -> FieldPlanRequest {
    let mut r = json!({
        "boundary": {"type": "Polygon", "coordinates": rings},
        "crs": "local_m",
        "scenario": {"robot": "awd", "soil": "clayey_loam"},
        "target_depth_m": 0.1,
        "speed_kmh": 8,
        "swath_angle_deg": 0,
        "turning_radius_m": 2.0,
        "depot": {"type": "Point", "coordinates": [0, 0]},
    });
    for (k, v) in extra.as_object().unwrap() {
        r[k] = v.clone();
    }
    FieldPlanRequest::from_json(&r).unwrap()
}

fn plan_with(r: &FieldPlanRequest, sim: &mut dyn Simulator) -> FieldPlan {
    let v = r.validate().unwrap();
    field::plan(&v, sim, &mut |_| Flow::Continue).unwrap()
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

/// 100 m (x) × 200 m (y), 2 headland passes of 1.3 m: the inside is 94.8 m × 194.8 m, so
/// ⌈94.8 / 1.3⌉ = 73 rows of 194.8 m, 72 turns between them; the headland centre lines are
/// rectangles 98.7 × 198.7 (594.8 m) and 96.1 × 196.1 (584.4 m). Working distance
/// 73 × 194.8 + 594.8 + 584.4 = 15 399.6 m, worked area × 1.3 m = 2.001 948 ha.
#[test]
fn rectangle_swaths_turns_and_distances_by_hand() {
    let r = request(json!([rect(0.0, 0.0, 100.0, 200.0)]), json!({}));
    let p = plan_with(&r, &mut Stub::new(400.0, 100.0, 1e9));
    let s = &p.summary;
    assert_eq!(s.swaths, 73);
    assert_eq!(s.turns, 72);
    assert_eq!(s.charges, 0);
    assert!(close(s.field_area_ha, 2.0, 1e-9));
    assert!(close(s.workable_area_ha, 94.8 * 194.8 / 1e4, 1e-6));
    let swaths: Vec<_> = p
        .geojson
        .features
        .iter()
        .filter(|f| f.properties.kind == LegKind::Swath)
        .collect();
    assert_eq!(swaths.len(), 73);
    for f in &swaths {
        assert!(
            close(f.properties.length_m, 194.8, 1e-4),
            "{}",
            f.properties.length_m
        );
    }
    let headlands: Vec<f64> = p
        .geojson
        .features
        .iter()
        .filter(|f| f.properties.kind == LegKind::Headland)
        .map(|f| f.properties.length_m)
        .collect();
    assert_eq!(headlands.len(), 2);
    assert!(
        close(headlands[0], 594.8, 1e-3) && close(headlands[1], 584.4, 1e-3),
        "{headlands:?}"
    );
    assert!(close(s.working_distance_km, 15.3996, 1e-5));
    assert!(close(s.worked_area_ha, 2.001948, 1e-6));
    assert!(close(s.overlap_ha, 0.001948, 1e-6));
    // 400 Wh/km working, no stop energy: 15.3996 km × 0.4 kWh/km.
    assert!(close(s.energy.working_kwh, 6.15984, 1e-6));
    assert_eq!(s.energy.swath_ends_kwh, 0.0);
    // Working time at 8 km/h: 15.3996 km / 8 km/h.
    assert!(close(s.hours.working_h, 15.3996 / 8.0, 1e-6));
    // Turns skip rows: 2r = 4 m > 1.3 m, so no turn joins neighbouring rows, and each is at
    // least the U-turn πr.
    let turns: Vec<_> = p
        .geojson
        .features
        .iter()
        .filter(|f| f.properties.kind == LegKind::Turn)
        .collect();
    assert_eq!(turns.len(), 72);
    assert!(
        turns
            .iter()
            .all(|t| t.properties.length_m >= std::f64::consts::PI * 2.0 - 1e-9)
    );
    assert!(close(
        s.turning_distance_km * 1000.0,
        turns.iter().map(|t| t.properties.length_m).sum(),
        1e-6
    ));
}

#[test]
fn total_energy_is_the_sum_of_its_parts_and_of_the_legs() {
    let r = request(json!([rect(0.0, 0.0, 100.0, 200.0)]), json!({"robots": 2}));
    // A real-looking stop energy: shift the stub's costs with a simulator that adds 5 Wh per
    // cycle (the intercept) to every result.
    let mut inner = Stub::new(400.0, 150.0, 20_000.0);
    let mut sim = |q: &SimulateRequest| {
        let mut res = inner.simulate(q)?;
        if let Some(m) = res.outcome.main_cycle.as_mut() {
            m.battery_energy_wh += 5.0;
            m.duration_s += 3.0;
        }
        Ok(res)
    };
    let p = plan_with(&r, &mut sim);
    let s = &p.summary;
    let e = &s.energy;
    assert!(close(
        e.total_kwh,
        e.working_kwh + e.swath_ends_kwh + e.turning_kwh + e.transport_kwh,
        1e-9
    ));
    let legs: f64 = p
        .geojson
        .features
        .iter()
        .filter(|f| f.properties.kind != LegKind::Charge)
        .map(|f| f.properties.energy_wh)
        .sum();
    assert!(close(e.total_kwh, legs / 1000.0, 1e-9));
    // The stop energy recovered from the fit: 5 Wh per working pass (73 swaths + 2 headland).
    assert!(close(p.costs.working.stop_energy_wh, 5.0, 1e-9));
    assert!(close(e.swath_ends_kwh, 75.0 * 5.0 / 1000.0, 1e-9));
    let h = &s.hours;
    assert!(close(
        h.total_h,
        h.working_h + h.turning_h + h.transport_h + h.charging_h,
        1e-9
    ));
    assert!(close(s.energy_kwh_per_ha, e.total_kwh / 2.0, 1e-9));
}

/// Raised travel costs nothing here, so only the passes draw: a swath 194.8 m × 0.4 Wh/m =
/// 77.92 Wh. Pack 1250 Wh, reserve 0.2: 1000 Wh per charge, ⌊1000 / 77.92⌋ = 12 swaths. The
/// 73 swaths need ⌈73 / 12⌉ − 1 = 6 charges; after the 6th the last swath and the two
/// headland passes (237.92 + 233.76 Wh) need 549.6 Wh and fit. Each charge puts back the
/// 12 swaths' 935.04 Wh, at 1 kW in 0.93504 h.
#[test]
fn charges_follow_the_battery_arithmetic() {
    let r = request(
        json!([rect(0.0, 0.0, 100.0, 200.0)]),
        json!({"reserve_state_of_charge": 0.2, "charging": {"charger_power_kw": 1.0}}),
    );
    let p = plan_with(&r, &mut Stub::new(400.0, 0.0, 1250.0));
    let s = &p.summary;
    assert_eq!(s.charges, 6);
    assert!(close(s.pack_energy_kwh, 1.25, 1e-9));
    assert!(close(s.hours.charging_h, 6.0 * 0.93504, 1e-6));
    let charges: Vec<_> = p
        .geojson
        .features
        .iter()
        .filter(|f| f.properties.kind == LegKind::Charge)
        .collect();
    for c in &charges {
        assert!(close(c.properties.energy_wh, 935.04, 1e-6));
        assert!(close(
            c.properties.state_of_charge_start,
            1.0 - 935.04 / 1250.0,
            1e-9
        ));
        assert_eq!(c.properties.state_of_charge_end, 1.0);
        assert!(matches!(c.geometry, field::OutGeometry::Point { .. }));
    }
    // Never below the reserve.
    assert!(
        p.geojson
            .features
            .iter()
            .all(|f| f.properties.state_of_charge_end >= 0.2 - 1e-12)
    );
    // Each charge is reached by a depot trip and followed by one; no turn in between.
    let robot0: Vec<_> = p.geojson.features.iter().collect();
    for (i, f) in robot0.iter().enumerate() {
        if f.properties.kind == LegKind::Charge {
            assert_eq!(robot0[i - 1].properties.kind, LegKind::DepotTrip);
            assert_eq!(robot0[i + 1].properties.kind, LegKind::DepotTrip);
        }
    }
    // 6 charges replace 6 turns.
    assert_eq!(s.turns, 72 - 6);
}

fn check_inside(p: &FieldPlan, field: &Polygon<f64>, holes: &[Polygon<f64>]) -> f64 {
    let mut length = 0.0;
    for f in &p.geojson.features {
        if f.properties.kind != LegKind::Swath {
            continue;
        }
        let field::OutGeometry::LineString { coordinates } = &f.geometry else {
            panic!("a swath is a line")
        };
        let line = LineString::from(coordinates.iter().map(|c| (c[0], c[1])).collect::<Vec<_>>());
        assert!(
            field.contains(&line),
            "swath {coordinates:?} leaves the field"
        );
        for h in holes {
            assert!(
                !h.intersects(&line),
                "swath {coordinates:?} crosses the hole"
            );
        }
        length += f.properties.length_m;
    }
    length
}

#[test]
fn l_shaped_field_swaths_inside_and_coverage_within_one_percent() {
    let ring = json!([
        [0, 0],
        [120, 0],
        [120, 40],
        [40, 40],
        [40, 150],
        [0, 150],
        [0, 0]
    ]);
    for angle in [json!(0), json!(90), json!(30), json!("auto")] {
        let r = request(json!([ring.clone()]), json!({"swath_angle_deg": angle}));
        let p = plan_with(&r, &mut Stub::new(400.0, 100.0, 1e9));
        let field = Polygon::new(
            LineString::from(vec![
                (0., 0.),
                (120., 0.),
                (120., 40.),
                (40., 40.),
                (40., 150.),
                (0., 150.),
                (0., 0.),
            ]),
            vec![],
        );
        let length = check_inside(&p, &field, &[]);
        let covered = length * 1.3 / 1e4;
        let workable = p.summary.workable_area_ha;
        assert!(
            (covered - workable).abs() < 0.01 * workable,
            "{angle}: {covered} vs {workable}"
        );
    }
    // At 0° and 90° every row crosses one arm only; at 150° (towards the north-west) rows
    // from the east arm cross the notch into the north arm and come in two pieces.
    let r = request(json!([ring]), json!({"swath_angle_deg": 150}));
    let v = r.validate().unwrap();
    let inner = field::geometry::inset(v.field(), 2.6);
    let s = field::geometry::swaths(&inner, 150.0, 1.3);
    let rows = s.iter().map(|x| x.row).max().unwrap() + 1;
    assert!(s.len() > rows, "some rows come in two pieces");
}

#[test]
fn field_with_a_hole_no_swath_crosses_it() {
    let rings = json!([rect(0.0, 0.0, 100.0, 100.0), rect(40.0, 40.0, 20.0, 20.0)]);
    let r = request(rings, json!({}));
    let p = plan_with(&r, &mut Stub::new(400.0, 100.0, 1e9));
    let hole = Polygon::new(
        LineString::from(vec![
            (40., 40.),
            (60., 40.),
            (60., 60.),
            (40., 60.),
            (40., 40.),
        ]),
        vec![],
    );
    let field = Polygon::new(
        LineString::from(vec![
            (0., 0.),
            (100., 0.),
            (100., 100.),
            (0., 100.),
            (0., 0.),
        ]),
        vec![hole.exterior().clone()],
    );
    let length = check_inside(&p, &field, &[hole]);
    let workable = p.summary.workable_area_ha;
    let covered = length * 1.3 / 1e4;
    assert!(
        (covered - workable).abs() < 0.01 * workable,
        "{covered} vs {workable}"
    );
    // The hole has its own headland passes (two rings around it besides the two outside).
    let headlands = p
        .geojson
        .features
        .iter()
        .filter(|f| f.properties.kind == LegKind::Headland)
        .count();
    assert_eq!(headlands, 4);
    // Rows through the hole are in two pieces.
    assert!(p.summary.swaths > 73);
}

fn errors_of(boundary: Value, extra: Value) -> Vec<(String, Code)> {
    let r = request(boundary, extra);
    r.validate()
        .unwrap_err()
        .errors
        .into_iter()
        .map(|e| (e.pointer, e.code))
        .collect()
}

#[test]
fn degenerate_boundaries_are_errors_naming_the_field() {
    // A bow tie: its edges cross.
    let e = errors_of(
        json!([[[0, 0], [100, 100], [100, 0], [0, 100], [0, 0]]]),
        json!({}),
    );
    assert_eq!(
        e,
        vec![("/boundary/coordinates/0".into(), Code::Inconsistent)]
    );
    // Two distinct points.
    let e = errors_of(json!([[[0, 0], [100, 0], [0, 0]]]), json!({}));
    assert_eq!(
        e,
        vec![("/boundary/coordinates/0".into(), Code::OutOfRange)]
    );
    // Collinear: no area.
    let e = errors_of(json!([[[0, 0], [50, 0], [100, 0], [0, 0]]]), json!({}));
    assert_eq!(e.len(), 1);
    assert_eq!(e[0].0, "/boundary/coordinates/0");
    // 5 m wide, 2 passes of 1.3 m on each side: nothing left inside.
    let e = errors_of(json!([rect(0.0, 0.0, 5.0, 200.0)]), json!({}));
    assert_eq!(e, vec![("/headland_passes".into(), Code::Inconsistent)]);
    // 4 km × 4 km = 1600 ha > 1000 ha.
    let e = errors_of(json!([rect(0.0, 0.0, 4000.0, 4000.0)]), json!({}));
    assert_eq!(e, vec![("/boundary".into(), Code::TooLarge)]);
    // A bad position and a bad option, both at once.
    let e = errors_of(
        json!([[[0, 0], [100, 0], [100], [0, 0]]]),
        json!({"reserve_state_of_charge": 1.5}),
    );
    assert!(
        e.contains(&("/boundary/coordinates/0/2".into(), Code::WrongType)),
        "{e:?}"
    );
    assert!(
        e.contains(&("/reserve_state_of_charge".into(), Code::OutOfRange)),
        "{e:?}"
    );
    // Unknown fields are refused.
    let mut v =
        serde_json::to_value(request(json!([rect(0.0, 0.0, 50.0, 50.0)]), json!({}))).unwrap();
    v["colour"] = json!("red");
    let e = FieldPlanRequest::from_json(&v).unwrap_err();
    assert_eq!(e.errors[0].code, Code::UnknownField);
    // A speed the robot is asked for out of range names the field.
    let e = errors_of(
        json!([rect(0.0, 0.0, 50.0, 50.0)]),
        json!({"speed_kmh": 40}),
    );
    assert_eq!(e, vec![("/speed_kmh".into(), Code::OutOfRange)]);
}

#[test]
fn geojson_parses_and_every_feature_has_the_documented_properties() {
    let r = request(json!([rect(0.0, 0.0, 60.0, 80.0)]), json!({"robots": 2}));
    let p = plan_with(&r, &mut Stub::new(400.0, 100.0, 3000.0));
    let text = serde_json::to_string(&p.geojson).unwrap();
    let fc: geojson::FeatureCollection = text.parse().unwrap();
    assert!(!fc.features.is_empty());
    for f in &fc.features {
        let props = f.properties.as_ref().unwrap();
        for key in [
            "kind",
            "robot",
            "order",
            "length_m",
            "energy_wh",
            "start_h",
            "end_h",
            "state_of_charge_start",
            "state_of_charge_end",
        ] {
            assert!(props.contains_key(key), "{key} missing");
        }
        let kind = props["kind"].as_str().unwrap();
        let geometry = f.geometry.as_ref().unwrap();
        match kind {
            "charge" => assert!(matches!(
                geometry.value,
                geojson::GeometryValue::Point { .. }
            )),
            _ => assert!(matches!(
                geometry.value,
                geojson::GeometryValue::LineString { .. }
            )),
        }
    }
    // Two robots, each timeline starting and ending at the depot, orders 0, 1, 2, …
    for robot in 0..2u32 {
        let legs: Vec<_> = p
            .geojson
            .features
            .iter()
            .filter(|f| f.properties.robot == robot)
            .collect();
        assert!(
            legs.iter()
                .enumerate()
                .all(|(i, f)| f.properties.order == i as u32)
        );
        assert_eq!(legs[0].properties.kind, LegKind::DepotTrip);
        assert_eq!(legs.last().unwrap().properties.kind, LegKind::DepotTrip);
        assert_eq!(legs[0].properties.start_h, 0.0);
    }
}

#[test]
fn projection_round_trips_within_a_millimetre() {
    // One degree of longitude on the equator is a·π/180 = 111 319.4908 m.
    let f = LocalFrame::new(0.0, 0.0);
    let (x, y) = f.to_local(1.0, 0.0);
    assert!(close(x, 111_319.490_8, 1e-3) && y == 0.0);
    for (lon0, lat0) in [(24.9, 60.2), (-93.6, 42.0), (150.0, -33.9)] {
        let f = LocalFrame::new(lon0, lat0);
        for (dx, dy) in [(3000.0, -2000.0), (-4999.0, 4999.0), (0.1, 0.2)] {
            let (lon, lat) = f.to_wgs84(dx, dy);
            let (x, y) = f.to_local(lon, lat);
            assert!((x - dx).hypot(y - dy) < 1e-3, "{lon0},{lat0}: {x},{y}");
        }
    }
}

#[test]
fn wgs84_field_is_planned_in_metres_and_answered_in_degrees() {
    // The 100 m × 200 m rectangle laid out at 60° N with the same projection.
    let f = LocalFrame::new(25.0, 60.0);
    let corners = [
        (-50.0, -100.0),
        (50.0, -100.0),
        (50.0, 100.0),
        (-50.0, 100.0),
        (-50.0, -100.0),
    ];
    let ring: Vec<Value> = corners
        .iter()
        .map(|&(x, y)| {
            let (lon, lat) = f.to_wgs84(x, y);
            json!([lon, lat])
        })
        .collect();
    let mut r = request(json!([ring]), json!({}));
    r.crs = field::request::Crs::Wgs84;
    r.depot = None;
    let p = plan_with(&r, &mut Stub::new(400.0, 100.0, 1e9));
    assert!(
        close(p.summary.field_area_ha, 2.0, 1e-6),
        "{}",
        p.summary.field_area_ha
    );
    assert_eq!(p.summary.swaths, 73);
    for feat in &p.geojson.features {
        if let field::OutGeometry::LineString { coordinates } = &feat.geometry {
            assert!(
                coordinates
                    .iter()
                    .all(|c| (24.99..25.01).contains(&c[0]) && (59.99..60.01).contains(&c[1]))
            );
        }
    }
}

#[test]
fn deadline_finds_the_smallest_fleet() {
    let r = request(json!([rect(0.0, 0.0, 100.0, 200.0)]), json!({}));
    let one = plan_with(&r, &mut Stub::new(400.0, 100.0, 20_000.0));
    let hours = one.summary.finish_h;
    // A deadline of 40 % of one robot's time needs at least 3 robots.
    let r = request(
        json!([rect(0.0, 0.0, 100.0, 200.0)]),
        json!({"deadline": {"days": 1, "working_hours_per_day": 0.4 * hours}}),
    );
    let p = plan_with(&r, &mut Stub::new(400.0, 100.0, 20_000.0));
    let n = p.summary.robots;
    assert!(n >= 3, "{n}");
    assert_eq!(p.summary.deadline_met, Some(true));
    assert!(p.summary.finish_h <= 0.4 * hours);
    let fewer = request(
        json!([rect(0.0, 0.0, 100.0, 200.0)]),
        json!({"robots": n - 1}),
    );
    let q = plan_with(&fewer, &mut Stub::new(400.0, 100.0, 20_000.0));
    assert!(q.summary.finish_h > 0.4 * hours);
    // Impossible: a clear answer, the largest fleet tried.
    let r = request(
        json!([rect(0.0, 0.0, 100.0, 200.0)]),
        json!({"deadline": {"days": 1, "working_hours_per_day": 0.01, "max_robots": 4}}),
    );
    let p = plan_with(&r, &mut Stub::new(400.0, 100.0, 20_000.0));
    assert_eq!((p.summary.robots, p.summary.deadline_met), (4, Some(false)));
}

#[test]
fn auto_speed_reports_the_tradeoff_and_picks_the_best_feasible() {
    let r = request(
        json!([rect(0.0, 0.0, 60.0, 80.0)]),
        json!({"speed_kmh": "auto", "speed_search": {"min_kmh": 4, "max_kmh": 12, "step_kmh": 2, "objective": "time"}}),
    );
    let mut stub = Stub::new(300.0, 100.0, 1e9);
    stub.per_kmh = 20.0;
    stub.max_speed_kmh = 9.0;
    let p = plan_with(&r, &mut stub);
    let speeds: Vec<(f64, bool)> = p
        .speed_tradeoff
        .iter()
        .map(|c| (c.speed_kmh, c.feasible))
        .collect();
    assert_eq!(
        speeds,
        vec![
            (4.0, true),
            (6.0, true),
            (8.0, true),
            (10.0, false),
            (12.0, false)
        ]
    );
    // Fastest feasible is quickest; energy rises with speed in this stub.
    assert_eq!(p.summary.working_speed_kmh, 8.0);
    let e: Vec<f64> = p
        .speed_tradeoff
        .iter()
        .filter_map(|c| c.total_energy_kwh)
        .collect();
    assert!(e[0] < e[1] && e[1] < e[2]);
    let r = request(
        json!([rect(0.0, 0.0, 60.0, 80.0)]),
        json!({"speed_kmh": "auto", "speed_search": {"min_kmh": 4, "max_kmh": 12, "step_kmh": 2, "objective": "energy"}}),
    );
    let p = plan_with(&r, &mut stub);
    assert_eq!(p.summary.working_speed_kmh, 4.0);
}

#[test]
fn auto_angle_prefers_long_swaths() {
    // A 40 m × 300 m strip: swaths along its length (0°) have far fewer ends than across.
    let r = request(
        json!([rect(0.0, 0.0, 40.0, 300.0)]),
        json!({"swath_angle_deg": "auto"}),
    );
    let p = plan_with(&r, &mut Stub::new(400.0, 100.0, 1e9));
    assert_eq!(p.summary.swath_angle_deg, 0.0);
    let r = request(
        json!([rect(0.0, 0.0, 300.0, 40.0)]),
        json!({"swath_angle_deg": "auto"}),
    );
    let p = plan_with(&r, &mut Stub::new(400.0, 100.0, 1e9));
    assert_eq!(p.summary.swath_angle_deg, 90.0);
}

/// Through the core: a small field, every mode simulated (calibrated working cycles, raised
/// implement for turns and trips), and the memo answering a second plan.
#[test]
fn real_simulations_cost_a_small_field() {
    let r = request(
        json!([rect(0.0, 0.0, 20.0, 30.0)]),
        json!({"headland_passes": 1}),
    );
    let mut sim = Memoized::new(field::Execute);
    let p = plan_with(&r, &mut sim);
    assert_eq!(sim.misses, 6);
    let c = &p.costs;
    // Working costs more per metre than raised travel; a stop and restart costs energy.
    assert!(
        c.working.energy_wh_per_m > 1.1 * c.transport.energy_wh_per_m,
        "{c:?}"
    );
    assert!(c.turning.energy_wh_per_m > 0.0 && c.transport.energy_wh_per_m > 0.0);
    // Raised: the set depth is 0 (and unused).
    assert_eq!(c.turning.set_depth_m, 0.0);
    assert!(c.working.set_depth_m > 0.0);
    // s per m ≈ 1 / speed.
    assert!(
        close(c.working.time_s_per_m, 3.6 / 8.0, 0.02),
        "{}",
        c.working.time_s_per_m
    );
    // Pack: 13 cells × nominal voltage × 360 Ah, about 17.5 kWh.
    assert!(
        close(p.summary.pack_energy_kwh, 17.5, 0.3),
        "{}",
        p.summary.pack_energy_kwh
    );
    let e = &p.summary.energy;
    assert!(close(
        e.total_kwh,
        e.working_kwh + e.swath_ends_kwh + e.turning_kwh + e.transport_kwh,
        1e-9
    ));
    let again = plan_with(&r, &mut sim);
    assert_eq!((sim.misses, sim.hits), (6, 6));
    assert_eq!(again, p);
}

/// The fast estimate `"auto"` uses counts the same pieces and length as the clipped swaths.
#[test]
fn angle_estimate_agrees_with_the_clipped_swaths() {
    let rings = json!([
        [
            [0, 0],
            [120, 0],
            [120, 40],
            [40, 40],
            [40, 150],
            [0, 150],
            [0, 0]
        ],
        [[10, 10], [25, 10], [25, 25], [10, 25], [10, 10]]
    ]);
    let v = request(rings, json!({})).validate().unwrap();
    let inner = field::geometry::inset(v.field(), 2.6);
    for bearing in [0.0, 17.0, 45.0, 90.0, 150.0] {
        let s = field::geometry::swaths(&inner, bearing, 1.3);
        let (n, l) = field::geometry::swath_count_and_length(&inner, bearing, 1.3);
        let clipped: f64 = s.iter().map(|x| x.length_m()).sum();
        assert_eq!(n, s.len(), "{bearing}°");
        assert!(
            close(l, clipped, 1e-3 * clipped),
            "{bearing}°: {l} vs {clipped}"
        );
    }
}

#[test]
fn an_observer_can_cancel_a_plan() {
    let v = request(json!([rect(0.0, 0.0, 60.0, 80.0)]), json!({}))
        .validate()
        .unwrap();
    let mut stub = Stub::new(400.0, 100.0, 1e9);
    let mut seen = Vec::new();
    let r = field::plan(&v, &mut stub, &mut |p: field::PlanProgress| {
        seen.push((p.simulations_done, p.simulations_of));
        Flow::Cancel
    });
    assert_eq!(r.unwrap_err(), field::PlanError::Cancelled);
    // Cancelled after the first pair (turning) of the 6 simulations.
    assert_eq!(seen, vec![(2, 6)]);
    assert_eq!(stub.calls, 2);
}

#[test]
fn the_command_line_plans_a_request_file_and_names_bad_fields() {
    let dir = std::env::temp_dir().join(format!("tilth-field-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = serde_json::to_value(request(
        json!([rect(0.0, 0.0, 20.0, 30.0)]),
        json!({"headland_passes": 1}),
    ))
    .unwrap();
    let path = dir.join("plan.json");
    std::fs::write(&path, good.to_string()).unwrap();
    let geojson = dir.join("plan.geojson");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_tilth"))
        .args(["field", "--request"])
        .arg(&path)
        .args(["--robots", "2", "--geojson"])
        .arg(&geojson)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("2 robot(s)"), "{text}");
    let fc: geojson::FeatureCollection =
        std::fs::read_to_string(&geojson).unwrap().parse().unwrap();
    assert!(!fc.features.is_empty());
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_tilth"))
        .args(["field", "--request"])
        .arg(&path)
        .args(["--headland-passes", "30"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/headland_passes"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_request_and_plan_have_json_schemas() {
    use utoipa::PartialSchema;
    let request = serde_json::to_value(FieldPlanRequest::schema()).unwrap();
    let plan = serde_json::to_value(FieldPlan::schema()).unwrap();
    for key in [
        "boundary",
        "scenario",
        "target_depth_m",
        "speed_kmh",
        "deadline",
        "charging",
    ] {
        assert!(request["properties"].get(key).is_some(), "{key}");
    }
    for key in ["summary", "costs", "geojson", "approximations"] {
        assert!(plan["properties"].get(key).is_some(), "{key}");
    }
}

/// The documented accuracy: within the 10 km extent cap, below 60° of latitude, a projected
/// length is within 0.1 % of the geodesic one (WGS 84, geographiclib through `geo`).
#[test]
fn projected_lengths_are_within_a_tenth_of_a_percent_of_geodesics() {
    use geo::{Distance, Geodesic, Point};
    for lat0 in [0.0, 30.0, 45.0, 60.0] {
        let f = LocalFrame::new(10.0, lat0);
        let corners = [
            (-5000.0, -5000.0),
            (5000.0, 5000.0),
            (-5000.0, 5000.0),
            (5000.0, -5000.0),
        ];
        for (a, b) in [
            (corners[0], corners[1]),
            (corners[2], corners[3]),
            (corners[0], corners[3]),
        ] {
            let (pa, pb) = (f.to_wgs84(a.0, a.1), f.to_wgs84(b.0, b.1));
            let geodesic = Geodesic.distance(Point::new(pa.0, pa.1), Point::new(pb.0, pb.1));
            let local = (a.0 - b.0).hypot(a.1 - b.1);
            assert!(
                (local - geodesic).abs() < 1e-3 * geodesic,
                "{lat0}°: {local} vs {geodesic}"
            );
        }
    }
}
