//! The plots of a study (from its [`StudyReport`]): the success matrices as a heatmap (the
//! study's Fig. 11) and box plots of Wh/km per robot and soil (Fig. 12).

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::study::report::{Matrix, StudyReport, reason_word};

use super::chart::{self, FONT, INK, category_axis, category_label, color, draw_error, render};
use super::{PlotError, PlotName, PlotSource};

/// A study plot by name.
pub fn study_plot(name: PlotName, report: &StudyReport) -> Result<String, PlotError> {
    match name {
        PlotName::SuccessMatrix => success_matrix(report),
        PlotName::BoxPlot => box_plot(report),
        other => Err(PlotError::WrongSource {
            plot: other,
            wanted: other.source().word(),
            actual: PlotSource::Study.word(),
        }),
    }
}

/// Names in first-seen order.
fn unique<'a>(names: impl Iterator<Item = &'a str>) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for n in names {
        if !out.iter().any(|o| o == n) {
            out.push(n.to_owned());
        }
    }
    out
}

/// A robot's name as the study writes it (`rwd1` → `RWD1`).
fn robot_label(robot: &str) -> String {
    robot.to_uppercase()
}

/// A soil's name in words (`sandy_loam` → `sandy loam`).
fn soil_label(soil: &str) -> String {
    soil.replace('_', " ")
}

/// A number with at most one decimal, without a trailing `.0` (`5`, `7.4`).
fn short(v: f64) -> String {
    format!("{}", (10.0 * v).round() / 10.0)
}

/// Fill of a successful cell: light to dark blue from the lowest to the highest Wh/km.
fn scale_color(t: f64) -> RGBColor {
    let (a, b) = ((222.0, 235.0, 247.0), (8.0, 69.0, 148.0));
    let t = t.clamp(0.0, 1.0);
    let mix = |x: f64, y: f64| (x + t * (y - x)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}
const FAILED_FILL: RGBColor = RGBColor(252, 224, 204);
const FAILED_TEXT: RGBColor = RGBColor(150, 55, 0);
const MISSING_FILL: RGBColor = RGBColor(240, 240, 240);

/// Size of one matrix panel [px].
const PANEL: (u32, u32) = (400, 260);

/// The success matrices: one panel per robot (rows) and soil (columns); in each, rows are
/// depths (shallowest on top), columns target speeds, and a cell holds the case's Wh/km, or
/// `✗` and the failure reason; a depth/speed the study did not run is a blank grey cell.
pub fn success_matrix(report: &StudyReport) -> Result<String, PlotError> {
    if report.matrices.is_empty() {
        return Err(PlotError::NoData(
            "the study has no finished case yet: its success matrix is empty".to_owned(),
        ));
    }
    let robots = unique(report.matrices.iter().map(|m| m.robot.as_str()));
    let soils = unique(report.matrices.iter().map(|m| m.soil.as_str()));
    let wh: Vec<f64> = report
        .matrices
        .iter()
        .flat_map(|m| m.cells.iter().flatten().flatten())
        .filter_map(|c| c.energy_consumption_wh_per_km)
        .collect();
    let lo = wh.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = wh.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let width = (PANEL.0 * soils.len() as u32).max(chart::WIDTH);
    let height = 50 + PANEL.1 * robots.len() as u32 + 60;
    let title = format!(
        "Success matrix: Wh/km per case, ✗ = failed (reason); {} of {} cases successful",
        report.successes, report.cases
    );
    render((width, height), |root| {
        let body = root
            .titled(&title, (FONT, 20).into_font().color(&INK))
            .map_err(draw_error)?;
        let (grid, key) = body.split_vertically(PANEL.1 * robots.len() as u32);
        let panels = grid.split_evenly((robots.len(), soils.len()));
        for m in &report.matrices {
            let r = robots.iter().position(|x| *x == m.robot).unwrap_or(0);
            let s = soils.iter().position(|x| *x == m.soil).unwrap_or(0);
            if let Some(area) = panels.get(r * soils.len() + s) {
                matrix_panel(area, m, (lo, hi))?;
            }
        }
        colour_key(&key, (lo, hi))
    })
}

fn matrix_panel(
    area: &DrawingArea<SVGBackend, Shift>,
    m: &Matrix,
    (lo, hi): (f64, f64),
) -> Result<(), PlotError> {
    let (cols, rows) = (m.speeds_kmh.len(), m.depths_m.len());
    let speeds: Vec<String> = m.speeds_kmh.iter().map(|&v| short(v)).collect();
    // Row 0 (the shallowest depth) is drawn on top: y = rows − 1 − row.
    let depths: Vec<String> = m.depths_m.iter().rev().map(|&d| short(100.0 * d)).collect();
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .caption(
            format!("{} on {}", robot_label(&m.robot), soil_label(&m.soil)),
            (FONT, 16).into_font().color(&INK),
        )
        .x_label_area_size(40)
        .y_label_area_size(52)
        .build_cartesian_2d(category_axis(cols), category_axis(rows))
        .map_err(draw_error)?;
    let x_name = |x: &f64| category_label(&speeds, *x);
    let y_name = |y: &f64| category_label(&depths, *y);
    chart
        .configure_mesh()
        .disable_mesh()
        .x_label_formatter(&x_name)
        .y_label_formatter(&y_name)
        .x_desc("target speed [km/h]")
        .y_desc("tine depth [cm]")
        .axis_desc_style((FONT, 13).into_font().color(&INK))
        .label_style((FONT, 12).into_font().color(&INK))
        .draw()
        .map_err(draw_error)?;
    let centre = (FONT, 13)
        .into_font()
        .color(&INK)
        .pos(Pos::new(HPos::Center, VPos::Center));
    for (row, cells) in m.cells.iter().enumerate() {
        let y = (rows - 1 - row) as f64;
        for (col, cell) in cells.iter().enumerate() {
            let x = col as f64;
            let (fill, text) = match cell {
                None => (MISSING_FILL, None),
                Some(c) => match c.energy_consumption_wh_per_km {
                    Some(w) => {
                        let t = if hi > lo { (w - lo) / (hi - lo) } else { 0.5 };
                        let ink = if t > 0.55 { WHITE } else { INK };
                        (scale_color(t), Some((format!("{w:.0}"), ink)))
                    }
                    None => (
                        FAILED_FILL,
                        Some((format!("✗ {}", reason_word(c.failure_reason)), FAILED_TEXT)),
                    ),
                },
            };
            chart
                .draw_series([
                    Rectangle::new([(x, y), (x + 1.0, y + 1.0)], fill.filled()),
                    Rectangle::new([(x, y), (x + 1.0, y + 1.0)], WHITE.stroke_width(2)),
                ])
                .map_err(draw_error)?;
            if let Some((text, ink)) = text {
                chart
                    .draw_series([Text::new(
                        text,
                        (x + 0.5, y + 0.5),
                        centre.clone().color(&ink),
                    )])
                    .map_err(draw_error)?;
            }
        }
    }
    Ok(())
}

/// The key under the matrices: the colour scale with its ends, and the failure swatch.
fn colour_key(
    area: &DrawingArea<SVGBackend, Shift>,
    (lo, hi): (f64, f64),
) -> Result<(), PlotError> {
    let text = (FONT, 13)
        .into_font()
        .color(&INK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    let (x0, y0) = (60, 24);
    if lo <= hi {
        area.draw(&Text::new(format!("{lo:.0} Wh/km"), (x0, y0), text.clone()))
            .map_err(draw_error)?;
        for i in 0..10 {
            let x = x0 + 90 + 18 * i;
            area.draw(&Rectangle::new(
                [(x, y0 - 8), (x + 18, y0 + 8)],
                scale_color(i as f64 / 9.0).filled(),
            ))
            .map_err(draw_error)?;
        }
        area.draw(&Text::new(
            format!("{hi:.0} Wh/km"),
            (x0 + 280, y0),
            text.clone(),
        ))
        .map_err(draw_error)?;
    } else {
        area.draw(&Text::new(
            "no successful case".to_owned(),
            (x0, y0),
            text.clone(),
        ))
        .map_err(draw_error)?;
    }
    let x = x0 + 400;
    area.draw(&Rectangle::new(
        [(x, y0 - 8), (x + 18, y0 + 8)],
        FAILED_FILL.filled(),
    ))
    .map_err(draw_error)?;
    area.draw(&Text::new(
        "✗ failed, with the reason".to_owned(),
        (x + 26, y0),
        text,
    ))
    .map_err(draw_error)?;
    Ok(())
}

/// Box plots of Wh/km over the successful cases, one box per robot and soil: the box spans the
/// quartiles, the bar inside it is the median, the whiskers reach the lowest and highest case,
/// the dot is the mean. Robots along the x axis, soils side by side in the palette's colours.
pub fn box_plot(report: &StudyReport) -> Result<String, PlotError> {
    let st = &report.statistics;
    if st.is_empty() {
        return Err(PlotError::NoData(
            "the study has no successful case: there is no Wh/km to show".to_owned(),
        ));
    }
    let robots = unique(st.iter().map(|b| b.robot.as_str()));
    let soils = unique(st.iter().map(|b| b.soil.as_str()));
    let labels: Vec<String> = robots.iter().map(|r| robot_label(r)).collect();
    let (y0, y1) = chart::padded_range(st.iter().flat_map(|b| [b.min_wh_per_km, b.max_wh_per_km]))
        .unwrap_or((0.0, 1.0));
    // Room above the highest whisker for the legend.
    let y1 = y1 + 0.2 * (y1 - y0);
    let width = 0.7 / soils.len() as f64;
    render((chart::WIDTH, 480), |root| {
        let body = root
            .titled(
                "Energy consumption per robot and soil (successful cases)",
                (FONT, 20).into_font().color(&INK),
            )
            .map_err(draw_error)?;
        let mut chart = ChartBuilder::on(&body)
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(72)
            .build_cartesian_2d(category_axis(robots.len()), y0..y1)
            .map_err(draw_error)?;
        let name = |x: &f64| category_label(&labels, *x);
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_label_formatter(&name)
            .x_desc("robot")
            .y_desc("energy consumption [Wh/km]")
            .axis_desc_style((FONT, 15).into_font().color(&INK))
            .label_style((FONT, 13).into_font().color(&INK))
            .light_line_style(chart::LIGHT_GRID)
            .bold_line_style(chart::GRID)
            .draw()
            .map_err(draw_error)?;
        for (j, soil) in soils.iter().enumerate() {
            let c = color(j);
            let mut elements: Vec<DynElement<SVGBackend, (f64, f64)>> = Vec::new();
            for b in st.iter().filter(|b| &b.soil == soil) {
                let i = robots.iter().position(|r| *r == b.robot).unwrap_or(0);
                let left = i as f64 + 0.15 + width * j as f64 + 0.1 * width;
                let right = left + 0.8 * width;
                let mid = 0.5 * (left + right);
                elements.push(
                    Rectangle::new(
                        [(left, b.q1_wh_per_km), (right, b.q3_wh_per_km)],
                        c.mix(0.3).filled(),
                    )
                    .into_dyn(),
                );
                elements.push(
                    Rectangle::new(
                        [(left, b.q1_wh_per_km), (right, b.q3_wh_per_km)],
                        c.stroke_width(2),
                    )
                    .into_dyn(),
                );
                for path in [
                    vec![(left, b.median_wh_per_km), (right, b.median_wh_per_km)],
                    vec![(mid, b.min_wh_per_km), (mid, b.q1_wh_per_km)],
                    vec![(mid, b.q3_wh_per_km), (mid, b.max_wh_per_km)],
                ] {
                    elements.push(PathElement::new(path, c.stroke_width(2)).into_dyn());
                }
                elements.push(Circle::new((mid, b.mean_wh_per_km), 4, c.filled()).into_dyn());
            }
            chart
                .draw_series(elements)
                .map_err(draw_error)?
                .label(soil_label(soil))
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 18, y + 5)], c.filled()));
        }
        chart::legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        Ok(())
    })
}
