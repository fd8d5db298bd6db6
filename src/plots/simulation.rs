//! The plots of one simulation (from its [`Outcome`] and [`Series`]) and the comparison of a
//! channel over several simulations.

use crate::sim::Outcome;
use crate::sim::outcome::{Series, channel_info};

use super::chart::{self, Bar, Figure, Line, Panel};
use super::{PlotError, PlotName, PlotSource};

/// The x axis of every time plot.
const TIME: &str = "time [s]";

/// One line of a panel: a channel, its legend text, and whether it is a reference.
struct ChannelLine {
    channel: String,
    label: String,
    reference: bool,
}

fn data(channel: &str, label: &str) -> ChannelLine {
    ChannelLine {
        channel: channel.to_owned(),
        label: label.to_owned(),
        reference: false,
    }
}

/// A panel: its y axis, the factor from the channel's unit to the axis' unit, its lines.
struct PanelSpec {
    y_label: &'static str,
    scale: f64,
    lines: Vec<ChannelLine>,
}

fn panel(y_label: &'static str, scale: f64, lines: Vec<ChannelLine>) -> PanelSpec {
    PanelSpec {
        y_label,
        scale,
        lines,
    }
}

/// The three axles' channels of one quantity (`slip`, `longitudinal_force_n`, `sinkage_m`).
fn axles(quantity: &str) -> Vec<ChannelLine> {
    [
        ("front", "front axle"),
        ("rear", "rear axle"),
        ("harrow", "harrow axle"),
    ]
    .iter()
    .map(|(axle, label)| data(&format!("{axle}_axle_{quantity}"), label))
    .collect()
}

/// Tine rows the series has a channel for (`tine_row_{n}_{quantity}`), front row first.
fn tine_rows(series: &Series, quantity: &str) -> Vec<ChannelLine> {
    (1..=crate::sim::model::MAX_TINE_ROWS)
        .map(|n| data(&format!("tine_row_{n}_{quantity}"), &format!("row {n}")))
        .filter(|l| series.column(&l.channel).is_some())
        .collect()
}

/// What a time plot of a simulation shows.
fn panels(name: PlotName, series: &Series) -> Vec<PanelSpec> {
    match name {
        PlotName::Speed => vec![panel(
            "speed [km/h]",
            1.0,
            vec![
                ChannelLine {
                    reference: true,
                    ..data("reference_speed_kmh", "reference")
                },
                data("speed_kmh", "robot"),
            ],
        )],
        PlotName::Slip => vec![panel("slip [–]", 1.0, axles("slip"))],
        PlotName::LongitudinalForce => vec![panel(
            "longitudinal force [N]",
            1.0,
            axles("longitudinal_force_n"),
        )],
        PlotName::Sinkage => vec![panel("sinkage [cm]", 100.0, axles("sinkage_m"))],
        PlotName::MotorPower => vec![panel(
            "motor power [kW]",
            1e-3,
            vec![
                data("front_motor_power_w", "front motor"),
                data("rear_motor_power_w", "rear motor"),
            ],
        )],
        PlotName::Battery => vec![
            panel(
                "state of charge [%]",
                100.0,
                vec![data("state_of_charge", "state of charge")],
            ),
            panel(
                "battery power [kW]",
                1e-3,
                vec![data("battery_power_w", "terminal power")],
            ),
        ],
        PlotName::Draft => vec![panel(
            "hook draft force [N]",
            1.0,
            vec![data("hook_draft_force_n", "hook draft")],
        )],
        PlotName::Tines => vec![
            panel(
                "tine draft force [N]",
                1.0,
                tine_rows(series, "draft_force_n"),
            ),
            panel("tine depth [cm]", 100.0, tine_rows(series, "depth_m")),
        ],
        _ => Vec::new(),
    }
}

/// The points (time, scale × value) of a channel, thinned for drawing.
fn points(time: &[f64], values: &[f64], scale: f64) -> Vec<(f64, f64)> {
    chart::thin(
        time.iter()
            .zip(values)
            .map(|(&t, &v)| (t, scale * v))
            .collect(),
    )
}

/// The series of an outcome, or why there is none to plot. `label` names the simulation in
/// messages.
fn series_of<'a>(outcome: &'a Outcome, label: &str) -> Result<&'a Series, PlotError> {
    match &outcome.series {
        Some(s) if !s.is_empty() && s.column("time_s").is_some() => Ok(s),
        _ => Err(PlotError::NoSeries {
            label: label.to_owned(),
        }),
    }
}

/// A time plot or the loss chart of one simulation.
pub fn simulation_plot(name: PlotName, outcome: &Outcome) -> Result<String, PlotError> {
    if name.source() != PlotSource::Simulation {
        return Err(PlotError::WrongSource {
            plot: name,
            wanted: name.source().word(),
            actual: PlotSource::Simulation.word(),
        });
    }
    if name == PlotName::Losses {
        return losses(outcome);
    }
    let label = "the simulation";
    let series = series_of(outcome, label)?;
    let time = series.column("time_s").unwrap_or_default();
    let specs = panels(name, series);
    let wanted: Vec<String> = specs
        .iter()
        .flat_map(|p| p.lines.iter().map(|l| l.channel.clone()))
        .collect();
    let panels: Vec<Panel> = specs
        .into_iter()
        .map(|p| Panel {
            y_label: p.y_label.to_owned(),
            lines: p
                .lines
                .iter()
                .filter_map(|l| {
                    let values = series.column(&l.channel)?;
                    Some(Line {
                        label: l.label.clone(),
                        points: points(time, values, p.scale),
                        reference: l.reference,
                    })
                })
                .collect(),
        })
        .filter(|p| !p.lines.is_empty())
        .collect();
    if panels.is_empty() {
        return Err(PlotError::MissingChannels {
            label: label.to_owned(),
            channels: if wanted.is_empty() {
                "tine_row_1_…".to_owned()
            } else {
                wanted.join(", ")
            },
        });
    }
    let figure = Figure {
        title: name.title().to_owned(),
        x_label: TIME.to_owned(),
        panels,
    };
    chart::line_figure(&figure, 380)
}

/// The main cycle's losses per km as a bar chart (the study's Fig. 13); a failed run has none.
pub fn losses(outcome: &Outcome) -> Result<String, PlotError> {
    let Some(cycle) = &outcome.main_cycle else {
        let why = outcome.failure.as_ref().map_or_else(
            || "the run did not succeed".to_owned(),
            |f| format!("the run failed ({}: {})", reason_text(f.reason), f.detail),
        );
        return Err(PlotError::NoData(format!(
            "{why}; a run that did not do the job has no loss breakdown"
        )));
    };
    let bars: Vec<Bar> = cycle
        .losses_per_km
        .items()
        .iter()
        .map(|&(name, value)| Bar {
            label: name.replace('_', " "),
            value,
            text: format!("{value:.1}"),
        })
        .collect();
    let title = format!(
        "Energy losses per km: {:.1} of {:.1} Wh/km drawn from the battery",
        cycle.losses_per_km.total_wh_per_km(),
        cycle.energy_consumption_wh_per_km
    );
    chart::bar_chart(&title, "loss [Wh/km]", &bars)
}

/// A failure reason in words.
fn reason_text(reason: crate::sim::FailureReason) -> String {
    crate::study::report::reason_word(Some(reason)).to_owned()
}

/// One channel of several simulations on one plot against time, each line labelled (the
/// study's Figs. 14, 17, 19). `runs` are (label, outcome) pairs, e.g. (job id, its outcome).
pub fn compare(runs: &[(&str, &Outcome)], channel: &str) -> Result<String, PlotError> {
    let info =
        channel_info(channel).ok_or_else(|| PlotError::UnknownChannel(channel.to_owned()))?;
    if runs.is_empty() {
        return Err(PlotError::NothingToCompare);
    }
    let mut lines = Vec::new();
    for (label, outcome) in runs {
        let quoted = format!("\"{label}\"");
        let series = series_of(outcome, &quoted)?;
        let values = series
            .column(channel)
            .ok_or_else(|| PlotError::MissingChannels {
                label: quoted.clone(),
                channels: channel.to_owned(),
            })?;
        let time = series.column("time_s").unwrap_or_default();
        lines.push(Line {
            label: (*label).to_owned(),
            points: points(time, values, 1.0),
            reference: false,
        });
    }
    let unit = if info.unit == "1" { "–" } else { info.unit };
    let figure = Figure {
        title: format!("{channel}: {}", info.description),
        x_label: TIME.to_owned(),
        panels: vec![Panel {
            y_label: format!("{channel} [{unit}]"),
            lines,
        }],
    };
    chart::line_figure(&figure, 420)
}
