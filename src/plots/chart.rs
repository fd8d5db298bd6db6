//! The drawing machinery every plot shares: the palette, line figures of stacked panels, bar
//! charts and the notice for a plot that cannot be drawn.

use plotters::coord::Shift;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::PlotError;

/// The colours of every plot, in the order series take them (Okabe–Ito, readable with the
/// common colour-vision deficiencies).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),   // blue
    RGBColor(213, 94, 0),    // vermillion
    RGBColor(0, 158, 115),   // bluish green
    RGBColor(204, 121, 167), // reddish purple
    RGBColor(230, 159, 0),   // orange
    RGBColor(86, 180, 233),  // sky blue
    RGBColor(120, 94, 40),   // brown
    RGBColor(190, 170, 0),   // dark yellow
];
/// The grid: lines at the labelled values, and the lighter lines between them.
pub const GRID: RGBColor = RGBColor(220, 220, 220);
pub const LIGHT_GRID: RGBColor = RGBColor(246, 246, 246);
/// The colour of a reference line (the cycle's speed reference).
pub const REFERENCE: RGBColor = RGBColor(110, 110, 110);
/// Text and axes.
pub const INK: RGBColor = RGBColor(30, 30, 30);
/// The font family of every text (the viewer's sans-serif; nothing is embedded).
pub const FONT: &str = "sans-serif";

/// The colour of the `i`-th series.
pub fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// At most this many points are drawn per line; a longer series is thinned by keeping the
/// lowest and highest value of each of `MAX_LINE_POINTS / 2` equal buckets (so peaks survive).
pub const MAX_LINE_POINTS: usize = 2000;

/// Width of every plot [px].
pub const WIDTH: u32 = 800;

/// One series of a line panel. A non-finite `y` breaks the line (a gap).
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    /// Drawn thin and grey (a reference, not data).
    pub reference: bool,
}

/// One panel: the y axis and its lines; the x axis is the figure's.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// The y axis description with its unit, e.g. `speed [km/h]`.
    pub y_label: String,
    pub lines: Vec<Line>,
}

/// Panels stacked over one shared x axis description.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub title: String,
    /// The x axis description with its unit, e.g. `time [s]`.
    pub x_label: String,
    pub panels: Vec<Panel>,
}

pub fn draw_error<E: std::fmt::Debug>(e: E) -> PlotError {
    PlotError::Draw(format!("{e:?}"))
}

/// Renders `draw` on a fresh SVG canvas of `size` and returns the document.
pub fn render(
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<SVGBackend, Shift>) -> Result<(), PlotError>,
) -> Result<String, PlotError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        draw(&root)?;
        root.present().map_err(draw_error)?;
    }
    Ok(svg)
}

/// The lowest and highest finite value, padded by 5 % (by 1, or 10 % of the value, when they
/// are equal); `None` without a finite value.
pub fn padded_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return None;
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        (0.1 * lo.abs())
            .max(1e-9)
            .max(if lo == 0.0 { 1.0 } else { 0.0 })
    };
    Some((lo - pad, hi + pad))
}

/// The points of a series, thinned to at most [`MAX_LINE_POINTS`] (see there).
pub fn thin(points: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    if points.len() <= MAX_LINE_POINTS {
        return points;
    }
    let buckets = MAX_LINE_POINTS / 2;
    let size = points.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(MAX_LINE_POINTS);
    for chunk in points.chunks(size) {
        let by_y = |a: &&(f64, f64), b: &&(f64, f64)| a.1.total_cmp(&b.1);
        let lo = chunk.iter().enumerate().min_by(|a, b| by_y(&a.1, &b.1));
        let hi = chunk.iter().enumerate().max_by(|a, b| by_y(&a.1, &b.1));
        let (Some((i, &p)), Some((j, &q))) = (lo, hi) else {
            continue;
        };
        match i.cmp(&j) {
            std::cmp::Ordering::Less => out.extend([p, q]),
            std::cmp::Ordering::Greater => out.extend([q, p]),
            std::cmp::Ordering::Equal => out.push(p),
        }
    }
    out
}

/// The runs of consecutive finite points of a line (its drawn segments).
pub fn segments(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    points
        .split(|p| !(p.0.is_finite() && p.1.is_finite()))
        .filter(|s| !s.is_empty())
        .map(<[_]>::to_vec)
        .collect()
}

/// Draws a figure of stacked line panels, `panel_height` px each.
pub fn line_figure(figure: &Figure, panel_height: u32) -> Result<String, PlotError> {
    let n = figure.panels.len().max(1) as u32;
    let height = 40 + n * panel_height;
    render((WIDTH, height), |root| {
        let body = root
            .titled(&figure.title, (FONT, 22).into_font().color(&INK))
            .map_err(draw_error)?;
        let areas = body.split_evenly((figure.panels.len().max(1), 1));
        for (panel, area) in figure.panels.iter().zip(&areas) {
            draw_panel(area, &figure.x_label, panel)?;
        }
        Ok(())
    })
}

fn draw_panel(
    area: &DrawingArea<SVGBackend, Shift>,
    x_label: &str,
    panel: &Panel,
) -> Result<(), PlotError> {
    let all = || panel.lines.iter().flat_map(|l| l.points.iter());
    let x = padded_range(all().map(|p| p.0)).unwrap_or((0.0, 1.0));
    // The x axis spans the data exactly; only the y axis is padded.
    let x = all()
        .map(|p| p.0)
        .filter(|v| v.is_finite())
        .fold(None, |acc: Option<(f64, f64)>, v| {
            Some(acc.map_or((v, v), |(lo, hi)| (lo.min(v), hi.max(v))))
        })
        .filter(|(lo, hi)| hi > lo)
        .unwrap_or(x);
    let y = padded_range(all().map(|p| p.1)).unwrap_or((0.0, 1.0));
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(72)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(draw_error)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(&panel.y_label)
        .axis_desc_style((FONT, 15).into_font().color(&INK))
        .label_style((FONT, 13).into_font().color(&INK))
        .light_line_style(LIGHT_GRID)
        .bold_line_style(GRID)
        .draw()
        .map_err(draw_error)?;
    let mut data_index = 0;
    for line in &panel.lines {
        let (c, width) = if line.reference {
            (REFERENCE, 1)
        } else {
            data_index += 1;
            (color(data_index - 1), 2)
        };
        for (k, segment) in segments(&line.points).into_iter().enumerate() {
            let drawn = chart
                .draw_series(LineSeries::new(segment, c.stroke_width(width)))
                .map_err(draw_error)?;
            if k == 0 {
                drawn.label(line.label.clone()).legend(move |(x, y)| {
                    Rectangle::new([(x, y - 3), (x + 18, y + 3)], c.filled())
                });
            }
        }
    }
    if !panel.lines.is_empty() {
        legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    }
    Ok(())
}

/// The legend of a chart's labelled series, in the style of every plot.
pub fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<(), PlotError> {
    chart
        .configure_series_labels()
        .position(position)
        .label_font((FONT, 13).into_font().color(&INK))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .draw()
        .map_err(draw_error)
}

/// One bar of a bar chart, with the text written above it.
#[derive(Debug, Clone, PartialEq)]
pub struct Bar {
    pub label: String,
    pub value: f64,
    pub text: String,
}

/// A vertical bar chart: one category per bar, in the palette's order.
pub fn bar_chart(title: &str, y_label: &str, bars: &[Bar]) -> Result<String, PlotError> {
    let n = bars.len().max(1);
    let top = bars.iter().map(|b| b.value).fold(0.0_f64, f64::max);
    let bottom = bars.iter().map(|b| b.value).fold(0.0_f64, f64::min);
    let top = if top > bottom { top } else { bottom + 1.0 };
    let span = top - bottom;
    render((WIDTH, 460), |root| {
        let body = root
            .titled(title, (FONT, 22).into_font().color(&INK))
            .map_err(draw_error)?;
        let mut chart = ChartBuilder::on(&body)
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(72)
            .build_cartesian_2d(
                category_axis(n),
                (bottom - 0.02 * span)..(top + 0.12 * span),
            )
            .map_err(draw_error)?;
        let labels: Vec<String> = bars.iter().map(|b| b.label.clone()).collect();
        let name = |x: &f64| category_label(&labels, *x);
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_label_formatter(&name)
            .y_desc(y_label)
            .axis_desc_style((FONT, 15).into_font().color(&INK))
            .label_style((FONT, 13).into_font().color(&INK))
            .light_line_style(LIGHT_GRID)
            .bold_line_style(GRID)
            .draw()
            .map_err(draw_error)?;
        chart
            .draw_series(bars.iter().enumerate().map(|(i, b)| {
                let x = i as f64;
                Rectangle::new([(x + 0.15, 0.0), (x + 0.85, b.value)], color(i).filled())
            }))
            .map_err(draw_error)?;
        let text = (FONT, 13)
            .into_font()
            .color(&INK)
            .pos(Pos::new(HPos::Center, VPos::Bottom));
        chart
            .draw_series(bars.iter().enumerate().map(|(i, b)| {
                Text::new(
                    b.text.clone(),
                    (i as f64 + 0.5, b.value.max(0.0) + 0.01 * span),
                    text.clone(),
                )
            }))
            .map_err(draw_error)?;
        Ok(())
    })
}

/// An axis of `n` categories over `0..n`, with its key points (and so its labels) at the
/// categories' centres `i + 0.5`.
#[derive(Clone)]
pub struct Categories {
    n: usize,
    inner: RangedCoordf64,
}

impl Ranged for Categories {
    type ValueType = f64;
    type FormatOption = DefaultFormatting;

    fn range(&self) -> std::ops::Range<f64> {
        0.0..self.n as f64
    }

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            (0..self.n).map(|i| i as f64 + 0.5).collect()
        }
    }
}

/// The axis of `n` categories (see [`Categories`]).
pub fn category_axis(n: usize) -> Categories {
    let n = n.max(1);
    Categories {
        n,
        inner: RangedCoordf64::from(0.0..n as f64),
    }
}

/// The category label at the centre `x` of a [`category_axis`].
pub fn category_label(labels: &[String], x: f64) -> String {
    labels
        .get(x.floor().max(0.0) as usize)
        .cloned()
        .unwrap_or_default()
}

/// A small SVG with a title and a sentence: what a plot that cannot be drawn shows instead.
pub fn notice(title: &str, text: &str) -> String {
    let drawn = render((WIDTH, 140), |root| {
        let title_style = (FONT, 20).into_font().color(&INK);
        root.draw(&Text::new(title.to_owned(), (20, 30), title_style))
            .map_err(draw_error)?;
        let style = (FONT, 15).into_font().color(&INK);
        for (i, line) in wrap(text, 90).iter().enumerate() {
            root.draw(&Text::new(
                line.clone(),
                (20, 70 + 22 * i as i32),
                style.clone(),
            ))
            .map_err(draw_error)?;
        }
        Ok(())
    });
    // Drawing text on a fresh canvas does not fail; should it, say so in plain SVG.
    drawn.unwrap_or_else(|e| {
        format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{WIDTH}\" height=\"140\"><text x=\"20\" y=\"30\">{}</text></svg>",
            escape(&e.to_string())
        )
    })
}

/// Words of `text` in lines of at most `width` characters.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in text.split_whitespace() {
        match lines.last_mut() {
            Some(l) if l.chars().count() + 1 + word.chars().count() <= width => {
                l.push(' ');
                l.push_str(word);
            }
            _ => lines.push(word.to_owned()),
        }
    }
    lines
}

/// `text` with the XML special characters escaped.
pub fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_series_is_thinned_keeping_its_peaks() {
        let points: Vec<(f64, f64)> = (0..10_000)
            .map(|i| (i as f64, if i == 7777 { 50.0 } else { (i % 7) as f64 }))
            .collect();
        let thinned = thin(points);
        assert!(thinned.len() <= MAX_LINE_POINTS, "{}", thinned.len());
        assert!(thinned.len() >= MAX_LINE_POINTS / 2);
        assert!(thinned.contains(&(7777.0, 50.0)), "the peak survives");
        assert!(
            thinned.windows(2).all(|w| w[0].0 < w[1].0),
            "x stays ordered"
        );
    }

    #[test]
    fn gaps_split_a_line_and_ranges_ignore_them() {
        let p = [(0.0, 1.0), (1.0, f64::NAN), (2.0, 3.0), (3.0, 4.0)];
        assert_eq!(
            segments(&p).iter().map(Vec::len).collect::<Vec<_>>(),
            [1, 2]
        );
        let (lo, hi) = padded_range(p.iter().map(|p| p.1)).unwrap();
        assert!((lo - 0.85).abs() < 1e-12 && (hi - 4.15).abs() < 1e-12);
        assert_eq!(padded_range([f64::NAN].into_iter()), None);
        assert_eq!(padded_range([0.0].into_iter()), Some((-1.0, 1.0)));
    }
}
