//! The plots of a field plan (from its [`FieldPlan`]): the map of every robot's legs in local
//! metres, coloured by state of charge, and the speed trade-off (energy and finishing time
//! against the working speed).

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::field::plan::LegKind;
use crate::field::{FieldPlan, OutGeometry, ValidFieldPlan};

use super::chart::{self, FONT, GRID, INK, LIGHT_GRID, WIDTH, draw_error, render};
use super::{PlotError, PlotName, PlotSource};

/// A field-plan plot by name.
pub fn field_plot(
    name: PlotName,
    valid: &ValidFieldPlan,
    plan: &FieldPlan,
) -> Result<String, PlotError> {
    match name {
        PlotName::FieldMap => field_map(valid, plan),
        PlotName::SpeedTradeoff => speed_tradeoff(plan),
        other => Err(PlotError::WrongSource {
            plot: other,
            wanted: other.source().word(),
            actual: PlotSource::FieldPlan.word(),
        }),
    }
}

/// Stops of the state-of-charge scale, low to high (viridis from 0 to 0.85, so that the top
/// stays visible on white: ordered in lightness, readable with the common colour-vision
/// deficiencies).
const SCALE: [(u8, u8, u8); 5] = [
    (68, 1, 84),
    (65, 68, 135),
    (42, 120, 142),
    (34, 168, 132),
    (122, 209, 81),
];

/// The colour of `t` in [0, 1] on [`SCALE`].
fn scale_color(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (SCALE.len() - 1) as f64;
    let i = (x.floor() as usize).min(SCALE.len() - 2);
    let f = x - i as f64;
    let (a, b) = (SCALE[i], SCALE[i + 1]);
    let mix = |p: u8, q: u8| (p as f64 + f * (q as f64 - p as f64)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The field's outline.
const BOUNDARY: RGBColor = RGBColor(30, 30, 30);
const FIELD_FILL: RGBColor = RGBColor(247, 244, 236);
const HOLE_FILL: RGBColor = RGBColor(205, 205, 205);
/// The depot and the charge marks.
const DEPOT: RGBColor = RGBColor(213, 94, 0);

/// The crosses of infeasible speeds.
const INFEASIBLE: RGBColor = RGBColor(150, 55, 0);

/// Width of the colour scale beside the map [px].
const SCALE_AREA: u32 = 110;
/// Height of the legend below the map [px].
const LEGEND_AREA: u32 = 64;

/// One leg as the map draws it: its points in local metres and its mean state of charge.
struct MapLeg {
    kind: LegKind,
    points: Vec<(f64, f64)>,
    soc: f64,
}

/// The map of a plan: the field boundary and its holes, every robot's swaths, headland passes,
/// turns, transfers and depot trips in local metres (equal aspect), each coloured by the
/// robot's mean state of charge on it (the scale beside the map); the depot, and a mark where
/// each robot left its work to charge.
pub fn field_map(valid: &ValidFieldPlan, plan: &FieldPlan) -> Result<String, PlotError> {
    let local = |c: [f64; 2]| match valid.frame() {
        Some(f) => f.to_local(c[0], c[1]),
        None => (c[0], c[1]),
    };
    let features = &plan.geojson.features;
    let legs: Vec<MapLeg> = features
        .iter()
        .filter_map(|f| match &f.geometry {
            OutGeometry::LineString { coordinates } => Some(MapLeg {
                kind: f.properties.kind,
                points: coordinates.iter().map(|&c| local(c)).collect(),
                soc: 0.5 * (f.properties.state_of_charge_start + f.properties.state_of_charge_end),
            }),
            OutGeometry::Point { .. } => None,
        })
        .collect();
    // Where each charge's depot trip began: the robot's previous leg.
    let left_to_charge: Vec<(f64, f64)> = features
        .iter()
        .filter(|f| f.properties.kind == LegKind::Charge && f.properties.order > 0)
        .filter_map(|c| {
            features.iter().find(|f| {
                f.properties.robot == c.properties.robot
                    && f.properties.order + 1 == c.properties.order
            })
        })
        .filter_map(|f| match &f.geometry {
            OutGeometry::LineString { coordinates } => coordinates.first().map(|&c| local(c)),
            OutGeometry::Point { coordinates } => Some(local(*coordinates)),
        })
        .collect();
    let rings: Vec<(bool, Vec<(f64, f64)>)> = valid
        .field()
        .0
        .iter()
        .flat_map(|p| {
            std::iter::once((false, p.exterior()))
                .chain(p.interiors().iter().map(|r| (true, r)))
                .map(|(hole, r)| (hole, r.coords().map(|c| (c.x, c.y)).collect()))
        })
        .collect();
    let depot = valid.depot();
    let all_points = || {
        rings
            .iter()
            .flat_map(|r| r.1.iter())
            .chain(legs.iter().flat_map(|l| l.points.iter()))
            .chain(std::iter::once(&depot))
    };
    let bounds = |f: fn(&(f64, f64)) -> f64| {
        all_points()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            })
    };
    let (x0, x1) = bounds(|p| p.0);
    let (y0, y1) = bounds(|p| p.1);
    if !(x1 > x0 && y1 > y0) {
        return Err(PlotError::NoData(
            "the field has no extent to map".to_owned(),
        ));
    }
    let (soc_lo, soc_hi) = legs
        .iter()
        .map(|l| l.soc)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    let (soc_lo, soc_hi) = if soc_hi - soc_lo > 1e-6 {
        (soc_lo, soc_hi)
    } else if soc_lo.is_finite() {
        ((soc_lo - 0.05).max(0.0), (soc_lo + 0.05).min(1.0))
    } else {
        (0.0, 1.0)
    };
    let t_of = |soc: f64| (soc - soc_lo) / (soc_hi - soc_lo);
    // The map's height follows the field's shape (within limits); the ranges are then widened
    // so that a metre is as long across as up.
    let map_w = (WIDTH - SCALE_AREA) as f64;
    let height =
        (map_w * (y1 - y0) / (x1 - x0)).clamp(320.0, 900.0).round() as u32 + 60 + LEGEND_AREA;
    let s = &plan.summary;
    let title = format!(
        "Field plan: {:.2} ha, {} robot(s), {} charge(s), {:.1} kWh, finish {:.2} h",
        s.field_area_ha, s.robots, s.charges, s.energy.total_kwh, s.finish_h
    );
    render((WIDTH, height), |root| {
        let body = root
            .titled(&title, (FONT, 20).into_font().color(&INK))
            .map_err(draw_error)?;
        let (_, body_h) = body.dim_in_pixel();
        let (upper, legend_area) = body.split_vertically(body_h.saturating_sub(LEGEND_AREA));
        let (map_area, scale_area) = upper.split_horizontally(WIDTH - SCALE_AREA);
        let build = |xr: (f64, f64), yr: (f64, f64)| {
            ChartBuilder::on(&map_area)
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(60)
                .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
                .map_err(draw_error)
        };
        let pad = 0.03 * (x1 - x0).max(y1 - y0);
        let (xr, yr) = ((x0 - pad, x1 + pad), (y0 - pad, y1 + pad));
        let (pw, ph) = build(xr, yr)?.plotting_area().dim_in_pixel();
        let (xr, yr) = equal_aspect(xr, yr, (pw.max(1) as f64, ph.max(1) as f64));
        let mut chart = build(xr, yr)?;
        chart
            .configure_mesh()
            .x_desc("x east [m]")
            .y_desc("y north [m]")
            .axis_desc_style((FONT, 14).into_font().color(&INK))
            .label_style((FONT, 12).into_font().color(&INK))
            .light_line_style(LIGHT_GRID)
            .bold_line_style(GRID)
            .draw()
            .map_err(draw_error)?;
        for (hole, ring) in &rings {
            let fill = if *hole { HOLE_FILL } else { FIELD_FILL };
            chart
                .draw_series(std::iter::once(Polygon::new(ring.clone(), fill.filled())))
                .map_err(draw_error)?;
        }
        for (_, ring) in &rings {
            chart
                .draw_series(LineSeries::new(ring.clone(), BOUNDARY.stroke_width(2)))
                .map_err(draw_error)?;
        }
        for leg in &legs {
            let width = match leg.kind {
                LegKind::Swath | LegKind::Headland => 2,
                _ => 1,
            };
            let c = scale_color(t_of(leg.soc));
            chart
                .draw_series(LineSeries::new(leg.points.clone(), c.stroke_width(width)))
                .map_err(draw_error)?;
        }
        chart
            .draw_series(
                left_to_charge
                    .iter()
                    .map(|&p| Cross::new(p, 6, DEPOT.stroke_width(2))),
            )
            .map_err(draw_error)?;
        chart
            .draw_series(std::iter::once(TriangleMarker::new(
                depot,
                9,
                DEPOT.filled(),
            )))
            .map_err(draw_error)?;
        draw_map_legend(&legend_area, left_to_charge.len(), s.charges)?;
        draw_scale(&scale_area, soc_lo, soc_hi)
    })
}

/// The map's legend, in two columns below it: what the lines and marks are.
fn draw_map_legend(
    area: &DrawingArea<SVGBackend, Shift>,
    left: usize,
    charges: u32,
) -> Result<(), PlotError> {
    let text = (FONT, 13)
        .into_font()
        .color(&INK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    let mid = scale_color(0.5);
    let rows: [(i32, i32, String); 5] = [
        (80, 14, "field boundary and holes".to_owned()),
        (80, 34, "swath, headland pass (thick)".to_owned()),
        (80, 54, "turn, transfer, depot trip (thin)".to_owned()),
        (440, 14, format!("left for the depot to charge ({left})")),
        (440, 34, format!("depot ({charges} charge(s))")),
    ];
    let sample = |x: i32, y: i32, width: u32, c: RGBColor| {
        PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(width))
    };
    area.draw(&sample(48, 14, 2, BOUNDARY))
        .map_err(draw_error)?;
    area.draw(&sample(48, 34, 3, mid)).map_err(draw_error)?;
    area.draw(&sample(48, 54, 1, mid)).map_err(draw_error)?;
    area.draw(&Cross::new((420, 14), 5, DEPOT.stroke_width(2)))
        .map_err(draw_error)?;
    area.draw(&TriangleMarker::new((420, 34), 6, DEPOT.filled()))
        .map_err(draw_error)?;
    for (x, y, label) in rows {
        area.draw(&Text::new(label, (x, y), text.clone()))
            .map_err(draw_error)?;
    }
    Ok(())
}

/// Ranges that contain `xr` and `yr` and have the same metres per pixel across and up on a
/// plotting area of `px` pixels.
fn equal_aspect(xr: (f64, f64), yr: (f64, f64), px: (f64, f64)) -> ((f64, f64), (f64, f64)) {
    let per_px = ((xr.1 - xr.0) / px.0).max((yr.1 - yr.0) / px.1);
    let widen = |r: (f64, f64), n: f64| {
        let c = 0.5 * (r.0 + r.1);
        (c - 0.5 * per_px * n, c + 0.5 * per_px * n)
    };
    (widen(xr, px.0), widen(yr, px.1))
}

/// Steps of the colour scale.
const SCALE_STEPS: usize = 40;

/// The state-of-charge scale: a vertical bar from `lo` (bottom) to `hi` (top), with its values.
fn draw_scale(area: &DrawingArea<SVGBackend, Shift>, lo: f64, hi: f64) -> Result<(), PlotError> {
    let (_, h) = area.dim_in_pixel();
    let (top, bottom) = (70_i32, (h as i32 - 70).max(130));
    let (left, right) = (14_i32, 34_i32);
    let title = (FONT, 13).into_font().color(&INK);
    area.draw(&Text::new("state of", (left - 4, top - 38), title.clone()))
        .map_err(draw_error)?;
    area.draw(&Text::new("charge [–]", (left - 4, top - 22), title))
        .map_err(draw_error)?;
    let span = (bottom - top) as f64;
    for i in 0..SCALE_STEPS {
        let t0 = i as f64 / SCALE_STEPS as f64;
        let t1 = (i + 1) as f64 / SCALE_STEPS as f64;
        let y0 = bottom - (t0 * span).round() as i32;
        let y1 = bottom - (t1 * span).round() as i32;
        area.draw(&Rectangle::new(
            [(left, y1), (right, y0)],
            scale_color(0.5 * (t0 + t1)).filled(),
        ))
        .map_err(draw_error)?;
    }
    area.draw(&Rectangle::new(
        [(left, top), (right, bottom)],
        INK.stroke_width(1),
    ))
    .map_err(draw_error)?;
    let label = (FONT, 12)
        .into_font()
        .color(&INK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    for k in 0..=4 {
        let t = k as f64 / 4.0;
        let y = bottom - (t * span).round() as i32;
        area.draw(&PathElement::new(
            vec![(right, y), (right + 4, y)],
            INK.stroke_width(1),
        ))
        .map_err(draw_error)?;
        area.draw(&Text::new(
            format!("{:.2}", lo + t * (hi - lo)),
            (right + 7, y),
            label.clone(),
        ))
        .map_err(draw_error)?;
    }
    Ok(())
}

/// The speed trade-off of a plan with `speed_kmh: "auto"`: total energy [kWh] and finishing
/// time [h] against the working speed, one point per speed tried; a speed the robot cannot
/// work at (or whose route does not fit a charge) is a cross on the speed axis, the chosen
/// speed a larger marker.
pub fn speed_tradeoff(plan: &FieldPlan) -> Result<String, PlotError> {
    let points = &plan.speed_tradeoff;
    if points.is_empty() {
        return Err(PlotError::NoData(
            "the plan was asked for one working speed (speed_kmh a number): there is no trade-off; ask with speed_kmh \"auto\"".to_owned(),
        ));
    }
    let chosen = plan.summary.working_speed_kmh;
    let (v0, v1) = points
        .iter()
        .map(|p| p.speed_kmh)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    let pad = if v1 > v0 { 0.05 * (v1 - v0) } else { 0.5 };
    let speeds = (v0 - pad, v1 + pad);
    let infeasible = points.iter().filter(|p| !p.feasible).count();
    let title = if infeasible == 0 {
        format!(
            "Speed trade-off: {} speeds, chosen {chosen} km/h",
            points.len()
        )
    } else {
        format!(
            "Speed trade-off: {} speeds ({infeasible} infeasible, ✗), chosen {chosen} km/h",
            points.len()
        )
    };
    type Value = fn(&crate::field::SpeedPoint) -> Option<f64>;
    let panels: [(&str, Value, usize); 2] = [
        ("total energy [kWh]", |p| p.total_energy_kwh, 0),
        ("finish [h]", |p| p.finish_h, 1),
    ];
    render((WIDTH, 40 + 2 * 280), |root| {
        let body = root
            .titled(&title, (FONT, 20).into_font().color(&INK))
            .map_err(draw_error)?;
        let areas = body.split_evenly((2, 1));
        for ((y_label, value, colour), area) in panels.iter().zip(&areas) {
            let c = chart::color(*colour);
            let y = chart::padded_range(points.iter().filter_map(value)).unwrap_or((0.0, 1.0));
            let mut ch = ChartBuilder::on(area)
                .margin(12)
                .x_label_area_size(44)
                .y_label_area_size(72)
                .build_cartesian_2d(speeds.0..speeds.1, y.0..y.1)
                .map_err(draw_error)?;
            ch.configure_mesh()
                .x_desc("working speed [km/h]")
                .y_desc(*y_label)
                .axis_desc_style((FONT, 15).into_font().color(&INK))
                .label_style((FONT, 13).into_font().color(&INK))
                .light_line_style(LIGHT_GRID)
                .bold_line_style(GRID)
                .draw()
                .map_err(draw_error)?;
            let line: Vec<(f64, f64)> = points
                .iter()
                .map(|p| (p.speed_kmh, value(p).unwrap_or(f64::NAN)))
                .collect();
            for (k, segment) in chart::segments(&line).into_iter().enumerate() {
                let drawn = ch
                    .draw_series(LineSeries::new(segment.clone(), c.stroke_width(2)))
                    .map_err(draw_error)?;
                if k == 0 {
                    drawn.label("feasible").legend(move |(x, y)| {
                        Rectangle::new([(x, y - 3), (x + 18, y + 3)], c.filled())
                    });
                }
                ch.draw_series(segment.iter().map(|&p| Circle::new(p, 4, c.filled())))
                    .map_err(draw_error)?;
            }
            if let Some(p) = points
                .iter()
                .find(|p| p.feasible && p.speed_kmh == chosen)
                .and_then(|p| value(p).map(|v| (p.speed_kmh, v)))
            {
                ch.draw_series(std::iter::once(Circle::new(p, 8, INK.stroke_width(2))))
                    .map_err(draw_error)?
                    .label(format!("chosen ({chosen} km/h)"))
                    .legend(|(x, y)| Circle::new((x + 9, y), 5, INK.stroke_width(2)));
            }
            let bottom = y.0 + 0.06 * (y.1 - y.0);
            let crosses: Vec<(f64, f64)> = points
                .iter()
                .filter(|p| !p.feasible)
                .map(|p| (p.speed_kmh, bottom))
                .collect();
            if !crosses.is_empty() {
                let bad = INFEASIBLE;
                ch.draw_series(
                    crosses
                        .iter()
                        .map(|&p| Cross::new(p, 7, bad.stroke_width(3))),
                )
                .map_err(draw_error)?
                .label("infeasible")
                .legend(move |(x, y)| Cross::new((x + 9, y), 5, bad.stroke_width(2)));
            }
            chart::legend(&mut ch, SeriesLabelPosition::UpperRight)?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::{FieldPlanRequest, SpeedPoint};
    use crate::sim::calibrate::{Calibration, Effort};
    use crate::sim::outcome::{Losses, MainCycle};
    use crate::sim::request::{Provenance, SimulateRequest, SimulationResult};
    use crate::sim::spec::PartSpec;
    use crate::sim::{Flow, Outcome, SimError};
    use serde_json::json;

    /// Attribute `name` of every element called `tag`.
    fn elements<'a>(doc: &'a roxmltree::Document, tag: &str) -> Vec<roxmltree::Node<'a, 'a>> {
        doc.descendants()
            .filter(|n| n.tag_name().name() == tag)
            .collect()
    }

    fn texts(doc: &roxmltree::Document) -> String {
        elements(doc, "text")
            .iter()
            .filter_map(|n| n.text())
            .collect::<Vec<_>>()
            .join(" | ")
    }

    /// A simulator of fixed costs: `wh_per_km` working, a third of it raised, energy and
    /// time proportional to the distance; a 3 kWh pack (so that the robots charge).
    fn stub(r: &SimulateRequest) -> Result<SimulationResult, SimError> {
        let Some(PartSpec::Patch(cycle)) = &r.scenario.cycle else {
            panic!("the planner patches the cycle")
        };
        let (speed, distance) = (cycle.speed_kmh.unwrap(), cycle.distance_m.unwrap());
        let raised = matches!(&r.scenario.implement,
            Some(PartSpec::Patch(p)) if p.set_depth_m == Some(0.0));
        let wh_per_km = if raised { 150.0 } else { 450.0 };
        let kwh_per_ha = wh_per_km / 130.0;
        let main = MainCycle {
            energy_consumption_wh_per_km: wh_per_km,
            energy_consumption_kwh_per_ha: kwh_per_ha,
            area_per_charge_ha: 3.0 / kwh_per_ha,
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
                request_hash: format!("stub:{speed}:{distance}:{raised}"),
            },
            calibration: Calibration {
                set_depth_m: if raised { 0.0 } else { 0.08 },
                p_gain: 5.0,
                depth: None,
                gain: None,
                effort: Effort {
                    runs: 1,
                    simulated_s: 1.0,
                },
            },
            outcome: Outcome {
                success: true,
                failure: None,
                p_gain: 5.0,
                main_cycle: Some(main),
                time_to_target_s: None,
                peak_speed_kmh: None,
                constant_speed: None,
                simulated_time_s: 1.0,
                series: None,
            },
        })
    }

    /// A plan of stub costs: a 60 m × 80 m field with a hole, two robots, a small pack so that
    /// they charge.
    fn plan() -> (ValidFieldPlan, FieldPlan) {
        let request = json!({
            "boundary": {"type": "Polygon", "coordinates": [
                [[0, 0], [60, 0], [60, 80], [0, 80], [0, 0]],
                [[25, 30], [35, 30], [35, 45], [25, 45], [25, 30]]]},
            "crs": "local_m",
            "scenario": {"robot": "awd", "soil": "clayey_loam"},
            "target_depth_m": 0.1, "speed_kmh": 8, "headland_passes": 1, "robots": 2,
            "start_state_of_charge": 0.4,
            "charging": {"swap_time_min": 5}
        });
        let valid = FieldPlanRequest::from_json(&request)
            .unwrap()
            .validate()
            .unwrap();
        let plan = crate::field::plan(&valid, &mut stub, &mut |_| Flow::Continue).unwrap();
        (valid, plan)
    }

    #[test]
    fn the_map_draws_every_leg_the_boundary_holes_depot_and_scale() {
        let (valid, plan) = plan();
        assert!(plan.summary.charges >= 1, "{:?}", plan.summary);
        assert_eq!(plan.summary.robots, 2);
        let svg = field_map(&valid, &plan).unwrap();
        let doc = roxmltree::Document::parse(&svg).unwrap();
        let lines = plan
            .geojson
            .features
            .iter()
            .filter(|f| matches!(f.geometry, OutGeometry::LineString { .. }))
            .count();
        let polylines = elements(&doc, "polyline").len();
        // One per leg, one per ring (outside and hole), and the legend's samples.
        assert!(
            polylines >= lines + 2,
            "{polylines} polylines for {lines} legs"
        );
        let t = texts(&doc);
        for want in [
            "state of",
            "charge [–]",
            "x east [m]",
            "y north [m]",
            "field boundary and holes",
            "left for the depot to charge",
            "depot (",
        ] {
            assert!(t.contains(want), "no {want:?} in {t}");
        }
        // The colour scale's steps, and two fills for the field and its hole.
        let rects = elements(&doc, "rect").len();
        assert!(rects >= SCALE_STEPS, "{rects} rects");
        assert!(elements(&doc, "polygon").len() >= 3, "field, hole, depot");
    }

    #[test]
    fn the_map_has_equal_aspect() {
        let ((x0, x1), (y0, y1)) = equal_aspect((0.0, 100.0), (0.0, 10.0), (500.0, 400.0));
        assert!(((x1 - x0) / 500.0 - (y1 - y0) / 400.0).abs() < 1e-12);
        assert!(x0 <= 0.0 && x1 >= 100.0 && y0 <= 0.0 && y1 >= 10.0);
        assert_eq!((x0, x1), (0.0, 100.0), "the wider extent fills its axis");
    }

    #[test]
    fn the_scale_runs_low_to_high() {
        assert_eq!(scale_color(0.0), RGBColor(68, 1, 84));
        assert_eq!(scale_color(1.0), RGBColor(122, 209, 81));
        assert_eq!(scale_color(0.5), RGBColor(42, 120, 142));
        assert_eq!(scale_color(0.125), RGBColor(67, 35, 110));
        assert_eq!(scale_color(f64::NAN), scale_color(0.0));
    }

    #[test]
    fn the_trade_off_marks_infeasible_speeds_and_the_chosen_one() {
        let (_, mut plan) = plan();
        let point = |v: f64, kwh: Option<f64>| SpeedPoint {
            speed_kmh: v,
            feasible: kwh.is_some(),
            reason: kwh.is_none().then(|| "stalled".to_owned()),
            total_energy_kwh: kwh,
            finish_h: kwh.map(|k| 10.0 / v + k / 100.0),
            robots: kwh.map(|_| 2),
        };
        plan.summary.working_speed_kmh = 6.0;
        plan.speed_tradeoff = vec![
            point(4.0, Some(3.0)),
            point(6.0, Some(2.5)),
            point(8.0, Some(2.7)),
            point(10.0, None),
        ];
        let svg = speed_tradeoff(&plan).unwrap();
        let doc = roxmltree::Document::parse(&svg).unwrap();
        let t = texts(&doc);
        for want in [
            "total energy [kWh]",
            "finish [h]",
            "working speed [km/h]",
            "infeasible",
            "chosen (6 km/h)",
            "1 infeasible",
        ] {
            assert!(t.contains(want), "no {want:?} in {t}");
        }
        // Three feasible points per panel, each a circle, plus the chosen ring and the legend's.
        assert!(elements(&doc, "circle").len() >= 2 * (3 + 1), "{svg}");

        plan.speed_tradeoff.clear();
        let e = speed_tradeoff(&plan).unwrap_err();
        assert!(e.to_string().contains("\"auto\""), "{e}");
        assert!(e.is_client_error());
    }
}
