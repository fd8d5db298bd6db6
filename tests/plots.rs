//! The SVG plots: every document parses as XML and holds what it claims — one polyline per
//! series with one point per sample, the legend's labels, axis labels with units; the success
//! matrix has one cell per case with its Wh/km or its failure; what cannot be drawn is an error
//! that says why, never a panic.

mod common;

use common::svg::read;
use serde_json::json;
use tilth::plots::{self, MAX_LINE_POINTS, PALETTE, PlotError, PlotName, PlotSource};
use tilth::sim::calibrate::Effort;
use tilth::sim::outcome::{
    Column, Failure, Losses, LossesPerKm, MainCycle, Series, channel_info, channel_names,
};
use tilth::sim::request::{self, SimulateRequest};
use tilth::sim::rig::{self, WheelCurveRequest};
use tilth::sim::{FailureReason, Outcome, Unobserved};
use tilth::study::CaseResult;
use tilth::study::report::StudyReport;

fn hex(i: usize) -> String {
    let c = PALETTE[i];
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}

/// A series of every channel of a two-row harrow, `n` samples 0.05 s apart.
fn series(n: usize) -> Series {
    let columns = channel_names(2)
        .into_iter()
        .enumerate()
        .map(|(k, name)| Column {
            unit: channel_info(&name).unwrap().unit.to_owned(),
            values: (0..n)
                .map(|i| {
                    if name == "time_s" {
                        0.05 * i as f64
                    } else {
                        (k as f64 + 1.0) * (0.01 * i as f64).sin()
                    }
                })
                .collect(),
            name,
        })
        .collect();
    Series {
        interval_s: 0.05,
        columns,
    }
}

fn main_cycle(wh_per_km: f64) -> MainCycle {
    let losses_per_km = LossesPerKm {
        robot_tires_wh_per_km: 201.5,
        harrow_tires_wh_per_km: 40.25,
        tines_wh_per_km: 150.0,
        motor_wh_per_km: 60.0,
        drivetrain_wh_per_km: 20.0,
        brakes_wh_per_km: 0.0,
        battery_wh_per_km: 5.5,
        auxiliary_wh_per_km: 33.3,
    };
    MainCycle {
        energy_consumption_wh_per_km: wh_per_km,
        energy_consumption_kwh_per_ha: wh_per_km / 130.0,
        area_per_charge_ha: 17.3 / (wh_per_km / 130.0),
        battery_energy_wh: wh_per_km / 10.0,
        distance_m: 100.0,
        duration_s: 60.0,
        regenerated_energy_wh: 0.0,
        mechanical_energy_change_wh: 0.0,
        energy_balance_residual: 0.0,
        losses: Losses::default(),
        losses_per_km,
    }
}

fn outcome(wh_per_km: Option<f64>, series: Option<Series>) -> Outcome {
    Outcome {
        success: wh_per_km.is_some(),
        failure: wh_per_km.is_none().then(|| Failure {
            reason: FailureReason::TractionLimited,
            detail: "reached 3.1 km/h of 8 km/h".into(),
        }),
        p_gain: 10.0,
        main_cycle: wh_per_km.map(main_cycle),
        time_to_target_s: wh_per_km.map(|_| 4.0),
        peak_speed_kmh: Some(8.0),
        constant_speed: None,
        simulated_time_s: 60.0,
        series,
    }
}

#[test]
fn every_plot_name_parses_and_an_unknown_one_lists_the_known() {
    for p in PlotName::ALL {
        assert_eq!(PlotName::parse(p.name()), Ok(*p));
    }
    let e = PlotName::parse("spede").unwrap_err();
    let text = e.to_string();
    assert!(text.contains("\"spede\""), "{text}");
    for p in PlotName::ALL {
        assert!(text.contains(p.name()), "{text} lists {p}");
    }
    assert!(e.is_client_error());
    assert_eq!(
        PlotName::of(PlotSource::Study),
        [PlotName::SuccessMatrix, PlotName::BoxPlot]
    );
    assert_eq!(PlotName::of(PlotSource::Simulation).len(), 9);
}

#[test]
fn each_time_plot_has_a_polyline_per_series_with_every_sample_and_labelled_axes() {
    let o = outcome(Some(600.0), Some(series(101)));
    // plot, its series (legend texts), its axis labels.
    let cases: &[(PlotName, &[&str], &[&str])] = &[
        (PlotName::Speed, &["reference", "robot"], &["speed [km/h]"]),
        (
            PlotName::Slip,
            &["front axle", "rear axle", "harrow axle"],
            &["slip [–]"],
        ),
        (
            PlotName::LongitudinalForce,
            &["front axle", "rear axle", "harrow axle"],
            &["longitudinal force [N]"],
        ),
        (
            PlotName::Sinkage,
            &["front axle", "rear axle", "harrow axle"],
            &["sinkage [cm]"],
        ),
        (
            PlotName::MotorPower,
            &["front motor", "rear motor"],
            &["motor power [kW]"],
        ),
        (
            PlotName::Battery,
            &["state of charge", "terminal power"],
            &["state of charge [%]", "battery power [kW]"],
        ),
        (PlotName::Draft, &["hook draft"], &["hook draft force [N]"]),
        (
            PlotName::Tines,
            &["row 1", "row 2"],
            &["tine draft force [N]", "tine depth [cm]"],
        ),
    ];
    for (name, legend, axes) in cases {
        let svg = plots::simulation_plot(*name, &o).unwrap();
        let s = read(&svg);
        let panels = axes.len();
        // One line per legend entry, the tine rows once in each of the two panels.
        let lines = legend.len() * if *name == PlotName::Tines { 2 } else { 1 };
        assert_eq!(s.polylines.len(), lines, "{name}: {:?}", s.polylines);
        assert!(
            s.polylines.iter().all(|(_, n)| *n == 101),
            "{name}: every sample is a point: {:?}",
            s.polylines
        );
        s.assert_texts(legend);
        s.assert_texts(axes);
        assert_eq!(
            s.count_text("time [s]"),
            panels,
            "{name}: every panel's x axis"
        );
        assert!(s.has_text(name.title()), "{name} has its title");
    }
    // The data series take the palette in order; the reference is not data.
    let s = read(&plots::simulation_plot(PlotName::Slip, &o).unwrap());
    let strokes: Vec<&str> = s.polylines.iter().map(|p| p.0.as_str()).collect();
    assert_eq!(strokes, [hex(0), hex(1), hex(2)]);
    let s = read(&plots::simulation_plot(PlotName::Speed, &o).unwrap());
    assert_eq!(
        s.polylines[1].0,
        hex(0),
        "the robot's speed is the first data colour"
    );
    assert_ne!(s.polylines[0].0, hex(0));
}

#[test]
fn a_long_series_is_thinned_and_a_partial_one_draws_what_it_has() {
    let o = outcome(Some(600.0), Some(series(12_000)));
    let s = read(&plots::simulation_plot(PlotName::Speed, &o).unwrap());
    assert_eq!(s.polylines.len(), 2);
    for (_, n) in &s.polylines {
        assert!((MAX_LINE_POINTS / 2..=MAX_LINE_POINTS).contains(n), "{n}");
    }
    // Only time and speed recorded: the speed plot has the robot's line, the slip plot none.
    let mut partial = series(50);
    partial
        .columns
        .retain(|c| c.name == "time_s" || c.name == "speed_kmh");
    let o = outcome(Some(600.0), Some(partial));
    let s = read(&plots::simulation_plot(PlotName::Speed, &o).unwrap());
    assert_eq!(s.polylines.len(), 1);
    assert!(s.has_text("robot") && !s.has_text("reference"));
    let e = plots::simulation_plot(PlotName::Slip, &o).unwrap_err();
    assert!(matches!(e, PlotError::MissingChannels { .. }), "{e}");
    assert!(e.to_string().contains("front_axle_slip"), "{e}");
    assert!(matches!(
        plots::simulation_plot(PlotName::Tines, &o),
        Err(PlotError::MissingChannels { .. })
    ));
}

#[test]
fn the_loss_chart_has_a_bar_per_loss_with_its_value() {
    let o = outcome(Some(600.0), None);
    let svg = plots::simulation_plot(PlotName::Losses, &o).unwrap();
    let s = read(&svg);
    s.assert_texts(&[
        "robot tires",
        "harrow tires",
        "tines",
        "motor",
        "drivetrain",
        "brakes",
        "battery",
        "auxiliary",
        "loss [Wh/km]",
        "201.5",
        "40.2",
        "150.0",
        "0.0",
        "33.3",
    ]);
    // Total 510.55 of 600 Wh/km.
    s.assert_texts(&["Energy losses per km: 510.6 of 600.0 Wh/km drawn from the battery"]);
    for i in 0..8 {
        assert!(
            s.rect_fills.contains(&hex(i)),
            "bar {i} in palette colour {}",
            hex(i)
        );
    }
}

#[test]
fn what_cannot_be_drawn_says_why() {
    let failed = outcome(None, Some(series(20)));
    let e = plots::simulation_plot(PlotName::Losses, &failed).unwrap_err();
    assert!(matches!(e, PlotError::NoData(_)));
    let text = e.to_string();
    assert!(
        text.contains("traction") && text.contains("no loss breakdown"),
        "{text}"
    );
    // A failed run's series still plots.
    assert!(plots::simulation_plot(PlotName::Speed, &failed).is_ok());
    let bare = outcome(Some(600.0), None);
    let e = plots::simulation_plot(PlotName::Speed, &bare).unwrap_err();
    assert!(matches!(e, PlotError::NoSeries { .. }), "{e}");
    assert!(e.to_string().contains("no time series"), "{e}");
    let empty = outcome(Some(600.0), Some(series(0)));
    assert!(matches!(
        plots::simulation_plot(PlotName::Draft, &empty),
        Err(PlotError::NoSeries { .. })
    ));
    let e = plots::simulation_plot(PlotName::SuccessMatrix, &bare).unwrap_err();
    assert_eq!(
        e.to_string(),
        "the plot \"success_matrix\" is drawn from a study job; this job is a simulation"
    );
    // The notice is a readable SVG holding the message.
    let notice = plots::notice_svg("Speed", &PlotError::NothingToCompare);
    let s = read(&notice);
    s.assert_texts(&["Speed", "a comparison needs at least one simulation"]);
    let long = PlotError::NoData("word ".repeat(60).trim().to_owned());
    let s = read(&plots::notice_svg("x", &long));
    assert!(s.texts.len() >= 4, "a long message wraps: {:?}", s.texts);
}

#[test]
fn a_comparison_overlays_one_channel_with_each_simulation_labelled() {
    let a = outcome(Some(600.0), Some(series(40)));
    let b = outcome(None, Some(series(60)));
    let svg = plots::compare(&[("job-a", &a), ("job-b", &b)], "speed_kmh").unwrap();
    let s = read(&svg);
    let counts: Vec<usize> = s.polylines.iter().map(|p| p.1).collect();
    assert_eq!(counts, [40, 60]);
    assert_eq!(s.polylines[0].0, hex(0));
    assert_eq!(s.polylines[1].0, hex(1));
    s.assert_texts(&["job-a", "job-b", "speed_kmh [km/h]", "time [s]"]);
    let s = read(&plots::compare(&[("a", &a)], "tine_row_2_depth_m").unwrap());
    s.assert_texts(&["tine_row_2_depth_m [m]"]);
    let s = read(&plots::compare(&[("a", &a)], "state_of_charge").unwrap());
    s.assert_texts(&["state_of_charge [–]"]);

    assert_eq!(
        plots::compare(&[("a", &a)], "speed").unwrap_err(),
        PlotError::UnknownChannel("speed".into())
    );
    assert_eq!(
        plots::compare(&[], "speed_kmh").unwrap_err(),
        PlotError::NothingToCompare
    );
    let bare = outcome(Some(1.0), None);
    let e = plots::compare(&[("a", &a), ("job-c", &bare)], "speed_kmh").unwrap_err();
    assert!(
        e.to_string()
            .starts_with("\"job-c\" recorded no time series"),
        "{e}"
    );
    let mut partial = series(10);
    partial.columns.retain(|c| c.name != "rear_axle_slip");
    let p = outcome(Some(1.0), Some(partial));
    let e = plots::compare(&[("job-d", &p)], "rear_axle_slip").unwrap_err();
    assert!(
        e.to_string().contains("\"job-d\"") && e.to_string().contains("rear_axle_slip"),
        "{e}"
    );
}

fn case(robot: &str, soil: &str, depth: f64, speed: f64, wh: Option<f64>) -> CaseResult {
    CaseResult {
        case_index: 0,
        robot: robot.into(),
        soil: soil.into(),
        target_depth_m: Some(depth),
        target_speed_kmh: speed,
        set_depth_m: depth - 0.03,
        depth_calibration: None,
        gain_search: None,
        effort: Effort::default(),
        wall_time_s: 0.0,
        outcome: outcome(wh, None),
    }
}

/// Two robots × two soils × two depths × two speeds, one case failed and one not run.
fn study_cases() -> Vec<CaseResult> {
    let mut out = Vec::new();
    let mut wh = 501.0;
    for robot in ["rwd1", "fwd1"] {
        for soil in ["sandy_loam", "clayey_loam"] {
            for depth in [0.05, 0.15] {
                for speed in [4.0, 10.0] {
                    if (robot, soil, depth, speed) == ("fwd1", "clayey_loam", 0.05, 10.0) {
                        continue; // not run
                    }
                    let failed = (robot, soil, depth) == ("fwd1", "sandy_loam", 0.15);
                    out.push(case(robot, soil, depth, speed, (!failed).then_some(wh)));
                    wh += 7.0;
                }
            }
        }
    }
    out
}

#[test]
fn the_success_matrix_has_one_cell_per_case_with_its_wh_per_km_or_its_failure() {
    let cases = study_cases();
    let report = StudyReport::assemble(&cases, false);
    let svg = plots::study_plot(PlotName::SuccessMatrix, &report).unwrap();
    let s = read(&svg);
    let mut successes = 0;
    for c in &cases {
        if let Some(w) = c.outcome.energy_consumption_wh_per_km() {
            let t = format!("{w:.0}");
            assert_eq!(s.count_text(&t), 1, "the cell of {w} Wh/km, once");
            successes += 1;
        }
    }
    assert_eq!(successes, 13);
    assert_eq!(s.count_text("✗ traction"), 2, "the two failed cells");
    let failed_fill = "#FCE0CC";
    assert_eq!(
        s.rect_fills.iter().filter(|f| *f == failed_fill).count(),
        2 + 1,
        "two failed cells and the key's swatch"
    );
    assert_eq!(
        s.rect_fills.iter().filter(|f| *f == "#F0F0F0").count(),
        1,
        "one depth/speed not run"
    );
    s.assert_texts(&[
        "RWD1 on sandy loam",
        "RWD1 on clayey loam",
        "FWD1 on sandy loam",
        "FWD1 on clayey loam",
        "target speed [km/h]",
        "tine depth [cm]",
        "4",
        "10",
        "5",
        "15",
        "501 Wh/km",
        "✗ failed, with the reason",
    ]);
    assert_eq!(s.count_text("target speed [km/h]"), 4, "one panel each");
    assert!(
        s.texts
            .iter()
            .any(|t| t.contains("13 of 15 cases successful")),
        "{:?}",
        s.texts
    );
    // No case finished yet: an error, not an empty picture.
    let empty = StudyReport::assemble(&[], false);
    assert!(matches!(
        plots::study_plot(PlotName::SuccessMatrix, &empty),
        Err(PlotError::NoData(_))
    ));
    assert!(matches!(
        plots::study_plot(PlotName::BoxPlot, &empty),
        Err(PlotError::NoData(_))
    ));
    assert!(matches!(
        plots::study_plot(PlotName::Speed, &report),
        Err(PlotError::WrongSource { .. })
    ));
}

#[test]
fn the_box_plot_has_a_box_per_robot_and_soil() {
    let cases = study_cases();
    let report = StudyReport::assemble(&cases, false);
    let s = read(&plots::study_plot(PlotName::BoxPlot, &report).unwrap());
    // FWD1 on sandy loam has successes only at 5 cm; every robot/soil has some.
    assert_eq!(report.statistics.len(), 4);
    assert_eq!(s.circles, 4, "one mean marker per box");
    // Box, median and two whiskers per box, in the soil's colour.
    let per_soil = |i: usize| s.polylines.iter().filter(|p| p.0 == hex(i)).count();
    assert_eq!((per_soil(0), per_soil(1)), (6, 6));
    s.assert_texts(&[
        "RWD1",
        "FWD1",
        "sandy loam",
        "clayey loam",
        "energy consumption [Wh/km]",
        "robot",
    ]);
}

#[test]
fn wheel_curves_draw_force_torque_and_sinkage_against_slip_per_soil() {
    let curve = |soil: &str| {
        let r: WheelCurveRequest = serde_json::from_value(json!({"soil": soil})).unwrap();
        rig::execute(&r.validate().unwrap())
    };
    let (sandy, clayey) = (curve("sandy_loam"), curve("clayey_loam"));
    assert_eq!(sandy.points.len(), 17, "−0.3 to 0.5 by 0.05");
    let carried = |c: &rig::WheelCurve| c.points.iter().filter(|p| p.sinkage_m.is_some()).count();
    let svg = plots::wheel_curves(&[("sandy loam", &sandy), ("clayey loam", &clayey)]).unwrap();
    let s = read(&svg);
    let points_in = |i: usize| -> usize {
        s.polylines
            .iter()
            .filter(|p| p.0 == hex(i))
            .map(|p| p.1)
            .sum()
    };
    assert_eq!(points_in(0), 3 * carried(&sandy));
    assert_eq!(points_in(1), 3 * carried(&clayey));
    assert!(carried(&sandy) > 10 && carried(&clayey) > 10);
    s.assert_texts(&[
        "sandy loam",
        "clayey loam",
        "longitudinal force [N]",
        "torque [N·m]",
        "sinkage [cm]",
    ]);
    assert_eq!(s.count_text("slip [–]"), 3);
    // A slip where the wheel sinks is a gap: the line splits there.
    let mut gappy = sandy.clone();
    gappy.points[8].sinkage_m = None;
    gappy.points[8].longitudinal_force_n = None;
    gappy.points[8].torque_nm = None;
    let s = read(&plots::wheel_curves(&[("gap", &gappy)]).unwrap());
    assert_eq!(s.polylines.len(), 6, "two segments in each of three panels");
    assert_eq!(
        plots::wheel_curves(&[]).unwrap_err(),
        PlotError::NothingToCompare
    );
}

#[test]
fn a_real_short_run_draws_every_simulation_plot() {
    let r = json!({
        "scenario": {"robot": "rwd2", "soil": "sandy_loam", "implement": {"set_depth_m": 0.074},
                     "cycle": {"speed_kmh": 8, "distance_m": 20}},
        "p_gain": 10,
    });
    let r = SimulateRequest::from_json(&r).unwrap().validate().unwrap();
    let result = request::execute(&r, &mut Unobserved).unwrap();
    let o = &result.outcome;
    assert!(o.success, "{:?}", o.failure);
    let samples = o.series.as_ref().unwrap().len();
    for name in PlotName::of(PlotSource::Simulation) {
        let svg = plots::simulation_plot(name, o).unwrap_or_else(|e| panic!("{name}: {e}"));
        let s = read(&svg);
        if name == PlotName::Losses {
            assert!(s.has_text("robot tires"));
        } else {
            assert!(!s.polylines.is_empty(), "{name}");
            assert!(
                s.polylines
                    .iter()
                    .all(|(_, n)| *n == samples.min(MAX_LINE_POINTS)),
                "{name}: {samples} samples"
            );
        }
    }
}

#[test]
fn the_catalog_lists_every_plot_and_channel_and_a_stored_series_plots_again() {
    let c = plots::catalog();
    assert_eq!(c.plots.len(), PlotName::ALL.len());
    let v = serde_json::to_value(&c).unwrap();
    assert_eq!(
        v["plots"][0],
        json!({"name": "speed", "title": "Speed", "source": "simulation"})
    );
    assert_eq!(v["plots"][9]["source"], json!("study"));
    assert!(
        v["channels"]
            .as_array()
            .unwrap()
            .iter()
            .any(|ch| ch["name"] == "speed_kmh")
    );
    // Columns as a store keeps them come back as a series with units, and plot.
    let s = series(30);
    let names: Vec<String> = s.columns.iter().map(|c| c.name.clone()).collect();
    let data: Vec<Vec<f64>> = s.columns.iter().map(|c| c.values.clone()).collect();
    let back = plots::series_from_columns(0.05, &names, &data);
    assert_eq!(back, s);
    let o = outcome(Some(600.0), Some(back));
    let svg = read(&plots::simulation_plot(PlotName::Draft, &o).unwrap());
    assert_eq!(svg.polylines.len(), 1);
}
