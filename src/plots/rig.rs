//! The wheel rig's curves: longitudinal force, torque and sinkage against slip, one line per
//! curve (the study's Fig. 5).

use crate::sim::rig::{WheelCurve, WheelPoint};

use super::PlotError;
use super::chart::{self, Figure, Line, Panel};

/// Longitudinal force, torque and sinkage against slip for one or more curves, each given with
/// its label (e.g. the soil). A slip where the wheel cannot carry its load is a gap in the line.
pub fn wheel_curves(curves: &[(&str, &WheelCurve)]) -> Result<String, PlotError> {
    if curves.is_empty() {
        return Err(PlotError::NothingToCompare);
    }
    if curves
        .iter()
        .all(|(_, c)| c.points.iter().all(|p| p.sinkage_m.is_none()))
    {
        return Err(PlotError::NoData(
            "at no slip of the sweep can the wheel carry its load: there is no curve to draw"
                .to_owned(),
        ));
    }
    let quantity = |y_label: &str, scale: f64, value: fn(&WheelPoint) -> Option<f64>| Panel {
        y_label: y_label.to_owned(),
        lines: curves
            .iter()
            .map(|(label, c)| Line {
                label: (*label).to_owned(),
                points: c
                    .points
                    .iter()
                    .map(|p| (p.slip, value(p).map_or(f64::NAN, |v| scale * v)))
                    .collect(),
                reference: false,
            })
            .collect(),
    };
    let first = curves[0].1;
    let figure = Figure {
        title: format!(
            "Wheel rig: r = {} m, b = {} m, load {} N",
            first.radius_m, first.width_m, first.load_n
        ),
        x_label: "slip [–]".to_owned(),
        panels: vec![
            quantity("longitudinal force [N]", 1.0, |p| p.longitudinal_force_n),
            quantity("torque [N·m]", 1.0, |p| p.torque_nm),
            quantity("sinkage [cm]", 100.0, |p| p.sinkage_m),
        ],
    };
    chart::line_figure(&figure, 300)
}
