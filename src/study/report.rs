//! What a set of case results shows together: success matrices, Wh/km statistics, trends and
//! ranges.

use serde::{Deserialize, Serialize};

use super::CaseResult;
use crate::sim::FailureReason;

/// One cell of a success matrix.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    pub success: bool,
    pub wh_per_km: Option<f64>,
    pub failure_reason: Option<FailureReason>,
    pub p_gain: f64,
}

/// Success matrix of one robot on one soil: rows = depths, columns = speeds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Matrix {
    pub robot: String,
    pub soil: String,
    pub depths_m: Vec<f64>,
    pub speeds_kmh: Vec<f64>,
    /// `cells[row][column]`; `None` where the study has no such case.
    pub cells: Vec<Vec<Option<Cell>>>,
}

/// Box-plot statistics of Wh/km over the successful cases of one robot on one soil.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoxStats {
    pub robot: String,
    pub soil: String,
    pub cases: usize,
    pub min: f64,
    /// Quartiles by linear interpolation between order statistics.
    pub q1: f64,
    pub median: f64,
    pub q3: f64,
    pub mean: f64,
    pub max: f64,
}

/// An average change of Wh/km between two values of one factor, over the pairs of cases that
/// differ only in that factor and both succeed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trend {
    pub factor: String,
    /// Soil the average is over (`None`: both soils).
    pub soil: Option<String>,
    pub from: f64,
    pub to: f64,
    pub percent: Option<f64>,
    pub pairs: usize,
}

/// The average change of Wh/km from one soil to another, over the robot/depth/speed pairs that
/// succeed on both.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SoilTrend {
    pub from: String,
    pub to: String,
    pub percent: Option<f64>,
    pub pairs: usize,
}

/// Each soil against the first one.
pub fn soil_trends(results: &[CaseResult]) -> Vec<SoilTrend> {
    let soils = unique_names(results.iter().map(|c| c.soil.as_str()));
    soils
        .iter()
        .skip(1)
        .map(|to| {
            let (percent, pairs) = soil_trend(results, &soils[0], to);
            SoilTrend {
                from: soils[0].clone(),
                to: to.clone(),
                percent,
                pairs,
            }
        })
        .collect()
}

/// kWh/ha and hectares-per-charge ranges over the successful cases of a soil.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Range {
    pub soil: String,
    pub kwh_per_ha_min: f64,
    pub kwh_per_ha_max: f64,
    pub ha_per_charge_min: f64,
    pub ha_per_charge_max: f64,
}

/// The depth a case stands for in the matrices: its target depth, else its set depth.
pub fn depth_of(c: &CaseResult) -> f64 {
    c.target_depth_m.unwrap_or(c.set_depth_m)
}

fn unique_sorted(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    v
}

fn unique_names<'a>(names: impl Iterator<Item = &'a str>) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for n in names {
        if !out.iter().any(|o| o == n) {
            out.push(n.to_owned());
        }
    }
    out
}

fn same(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

/// Successful Wh/km of the case with these labels, if any.
pub fn wh_per_km(
    results: &[CaseResult],
    robot: &str,
    soil: &str,
    depth: f64,
    speed: f64,
) -> Option<f64> {
    find(results, robot, soil, depth, speed)
        .filter(|c| c.outcome.success)
        .and_then(|c| c.outcome.wh_per_km)
}

pub fn find<'a>(
    results: &'a [CaseResult],
    robot: &str,
    soil: &str,
    depth: f64,
    speed: f64,
) -> Option<&'a CaseResult> {
    results.iter().find(|c| {
        c.robot == robot && c.soil == soil && same(depth_of(c), depth) && same(c.speed_kmh, speed)
    })
}

pub fn matrices(results: &[CaseResult]) -> Vec<Matrix> {
    let depths = unique_sorted(results.iter().map(depth_of).collect());
    let speeds = unique_sorted(results.iter().map(|c| c.speed_kmh).collect());
    let mut out = Vec::new();
    for robot in unique_names(results.iter().map(|c| c.robot.as_str())) {
        for soil in unique_names(results.iter().map(|c| c.soil.as_str())) {
            let cells: Vec<Vec<Option<Cell>>> = depths
                .iter()
                .map(|&d| {
                    speeds
                        .iter()
                        .map(|&v| {
                            find(results, &robot, &soil, d, v).map(|c| Cell {
                                success: c.outcome.success,
                                wh_per_km: c.outcome.wh_per_km.filter(|_| c.outcome.success),
                                failure_reason: c.outcome.failure_reason,
                                p_gain: c.outcome.p_gain,
                            })
                        })
                        .collect()
                })
                .collect();
            if cells.iter().flatten().any(Option::is_some) {
                out.push(Matrix {
                    robot: robot.clone(),
                    soil: soil.clone(),
                    depths_m: depths.clone(),
                    speeds_kmh: speeds.clone(),
                    cells,
                });
            }
        }
    }
    out
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    let pos = q * (sorted.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    sorted[lo] + (pos - lo as f64) * (sorted[hi] - sorted[lo])
}

pub fn statistics(results: &[CaseResult]) -> Vec<BoxStats> {
    let mut out = Vec::new();
    for robot in unique_names(results.iter().map(|c| c.robot.as_str())) {
        for soil in unique_names(results.iter().map(|c| c.soil.as_str())) {
            let mut v: Vec<f64> = results
                .iter()
                .filter(|c| c.robot == robot && c.soil == soil && c.outcome.success)
                .filter_map(|c| c.outcome.wh_per_km)
                .collect();
            if v.is_empty() {
                continue;
            }
            v.sort_by(f64::total_cmp);
            out.push(BoxStats {
                robot: robot.clone(),
                soil: soil.clone(),
                cases: v.len(),
                min: v[0],
                q1: quantile(&v, 0.25),
                median: quantile(&v, 0.5),
                q3: quantile(&v, 0.75),
                mean: v.iter().sum::<f64>() / v.len() as f64,
                max: v[v.len() - 1],
            });
        }
    }
    out
}

/// Mean percentage change over pairs (from, to) that both exist.
fn mean_change(pairs: impl Iterator<Item = (Option<f64>, Option<f64>)>) -> (Option<f64>, usize) {
    let changes: Vec<f64> = pairs
        .filter_map(|(a, b)| Some(100.0 * (b? - a?) / a?))
        .collect();
    let n = changes.len();
    ((n > 0).then(|| changes.iter().sum::<f64>() / n as f64), n)
}

/// Average change of Wh/km from `from` to `to` of one factor ("depth" or "speed") on a soil.
pub fn factor_trend(
    results: &[CaseResult],
    factor: &str,
    soil: Option<&str>,
    from: f64,
    to: f64,
) -> Trend {
    let robots = unique_names(results.iter().map(|c| c.robot.as_str()));
    let soils: Vec<String> = match soil {
        Some(s) => vec![s.to_owned()],
        None => unique_names(results.iter().map(|c| c.soil.as_str())),
    };
    let depths = unique_sorted(results.iter().map(depth_of).collect());
    let speeds = unique_sorted(results.iter().map(|c| c.speed_kmh).collect());
    let mut pairs = Vec::new();
    for r in &robots {
        for s in &soils {
            match factor {
                "depth" => {
                    for &v in &speeds {
                        pairs.push((
                            wh_per_km(results, r, s, from, v),
                            wh_per_km(results, r, s, to, v),
                        ));
                    }
                }
                _ => {
                    for &d in &depths {
                        pairs.push((
                            wh_per_km(results, r, s, d, from),
                            wh_per_km(results, r, s, d, to),
                        ));
                    }
                }
            }
        }
    }
    let (percent, n) = mean_change(pairs.into_iter());
    Trend {
        factor: factor.to_owned(),
        soil: soil.map(str::to_owned),
        from,
        to,
        percent,
        pairs: n,
    }
}

/// Average change from one soil to another over all robot/depth/speed pairs.
pub fn soil_trend(results: &[CaseResult], from: &str, to: &str) -> (Option<f64>, usize) {
    let pairs = results.iter().filter(|c| c.soil == from).map(|c| {
        (
            c.outcome.wh_per_km.filter(|_| c.outcome.success),
            wh_per_km(results, &c.robot, to, depth_of(c), c.speed_kmh),
        )
    });
    mean_change(pairs)
}

/// The depth trends from the shallowest depth, the speed trends from the slowest speed, per soil.
pub fn trends(results: &[CaseResult]) -> Vec<Trend> {
    let depths = unique_sorted(results.iter().map(depth_of).collect());
    let speeds = unique_sorted(results.iter().map(|c| c.speed_kmh).collect());
    let soils = unique_names(results.iter().map(|c| c.soil.as_str()));
    let mut out = Vec::new();
    for s in &soils {
        for &d in depths.iter().skip(1) {
            out.push(factor_trend(results, "depth", Some(s), depths[0], d));
        }
        for &v in speeds.iter().skip(1) {
            out.push(factor_trend(results, "speed", Some(s), speeds[0], v));
        }
    }
    out
}

pub fn ranges(results: &[CaseResult]) -> Vec<Range> {
    let mut out = Vec::new();
    for soil in unique_names(results.iter().map(|c| c.soil.as_str())) {
        let ok: Vec<&CaseResult> = results
            .iter()
            .filter(|c| c.soil == soil && c.outcome.success)
            .collect();
        let values = |f: &dyn Fn(&CaseResult) -> Option<f64>| -> Vec<f64> {
            ok.iter().filter_map(|c| f(c)).collect()
        };
        let per_ha = values(&|c| c.outcome.kwh_per_ha);
        let per_charge = values(&|c| c.outcome.ha_per_charge);
        if per_ha.is_empty() {
            continue;
        }
        let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
        let max = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        out.push(Range {
            soil,
            kwh_per_ha_min: min(&per_ha),
            kwh_per_ha_max: max(&per_ha),
            ha_per_charge_min: min(&per_charge),
            ha_per_charge_max: max(&per_charge),
        });
    }
    out
}

fn reason_word(r: Option<FailureReason>) -> &'static str {
    match r {
        Some(FailureReason::DidNotMove) => "no move",
        Some(FailureReason::TractionLimited) => "traction",
        Some(FailureReason::TorqueLimited) => "torque",
        Some(FailureReason::GainTooLow) => "gain",
        Some(FailureReason::TimeLimit) => "time",
        Some(FailureReason::NonFiniteState) => "non-finite",
        Some(FailureReason::LeftGroundGrid) => "off grid",
        None => "fail",
    }
}

/// The matrices as Markdown tables (cells: Wh/km, or ✗ and the failure reason).
pub fn matrices_markdown(ms: &[Matrix]) -> String {
    let mut s = String::new();
    for m in ms {
        s.push_str(&format!(
            "\n**{} on {}** (Wh/km; rows: depth, columns: target speed)\n\n| depth |",
            m.robot, m.soil
        ));
        for v in &m.speeds_kmh {
            s.push_str(&format!(" {v} km/h |"));
        }
        s.push_str("\n|---|");
        s.push_str(&"---|".repeat(m.speeds_kmh.len()));
        s.push('\n');
        for (d, row) in m.depths_m.iter().zip(&m.cells) {
            s.push_str(&format!("| {:.0} cm |", 100.0 * d));
            for cell in row {
                match cell {
                    Some(c) if c.success => {
                        s.push_str(&format!(" {:.0} |", c.wh_per_km.unwrap_or(f64::NAN)))
                    }
                    Some(c) => s.push_str(&format!(" ✗ {} |", reason_word(c.failure_reason))),
                    None => s.push_str(" – |"),
                }
            }
            s.push('\n');
        }
    }
    s
}

pub fn statistics_markdown(st: &[BoxStats]) -> String {
    let mut s = String::from(
        "\n| robot | soil | cases | min | q1 | median | q3 | mean | max |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    for b in st {
        s.push_str(&format!(
            "| {} | {} | {} | {:.0} | {:.0} | {:.0} | {:.0} | {:.0} | {:.0} |\n",
            b.robot, b.soil, b.cases, b.min, b.q1, b.median, b.q3, b.mean, b.max
        ));
    }
    s
}

pub fn trends_markdown(t: &[Trend]) -> String {
    let mut s = String::from(
        "\n| factor | soil | from | to | average change | pairs |\n|---|---|---|---|---|---|\n",
    );
    for x in t {
        let unit = |v: f64| {
            if x.factor == "depth" {
                format!("{:.0} cm", 100.0 * v)
            } else {
                format!("{v} km/h")
            }
        };
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} |\n",
            x.factor,
            x.soil.as_deref().unwrap_or("both"),
            unit(x.from),
            unit(x.to),
            x.percent.map_or("–".to_owned(), |p| format!("{p:+.1} %")),
            x.pairs
        ));
    }
    s
}

pub fn soil_trends_markdown(t: &[SoilTrend]) -> String {
    let mut s = String::new();
    for x in t {
        s.push_str(&format!(
            "\n{} against {}: {} average change over {} pairs.\n",
            x.to,
            x.from,
            x.percent.map_or("–".to_owned(), |p| format!("{p:+.1} %")),
            x.pairs
        ));
    }
    s
}

pub fn ranges_markdown(r: &[Range]) -> String {
    let mut s = String::from("\n| soil | kWh/ha | ha per charge |\n|---|---|---|\n");
    for x in r {
        s.push_str(&format!(
            "| {} | {:.2} – {:.2} | {:.2} – {:.2} |\n",
            x.soil, x.kwh_per_ha_min, x.kwh_per_ha_max, x.ha_per_charge_min, x.ha_per_charge_max
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::Outcome;
    use crate::sim::calibrate::Effort;

    fn case(robot: &str, soil: &str, depth: f64, speed: f64, wh: Option<f64>) -> CaseResult {
        CaseResult {
            robot: robot.into(),
            soil: soil.into(),
            target_depth_m: Some(depth),
            speed_kmh: speed,
            set_depth_m: depth - 0.03,
            calibration: Effort::default(),
            wall_time_s: 0.0,
            outcome: Outcome {
                success: wh.is_some(),
                failure_reason: wh.is_none().then_some(FailureReason::TractionLimited),
                failure_detail: None,
                wh_per_km: wh.or(Some(9999.0)),
                kwh_per_ha: wh.map(|w| w / 130.0),
                ha_per_charge: wh.map(|w| 17.3 / (w / 130.0)),
                time_to_target_s: None,
                cycle_duration_s: None,
                main_cycle_energy_wh: None,
                main_cycle_distance_m: None,
                regenerated_wh: 0.0,
                losses_wh_per_km: None,
                mechanical_energy_change_wh: None,
                energy_balance_residual: None,
                peak_speed_kmh: None,
                constant_speed: None,
                simulated_time_s: 0.0,
                p_gain: 5.0,
                model_version: String::new(),
                series: None,
            },
        }
    }

    #[test]
    fn quartiles_interpolate_between_order_statistics() {
        // 1, 2, 3, 4: q1 at position 0.75 → 1.75, median 2.5, q3 3.25.
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(
            (quantile(&v, 0.25), quantile(&v, 0.5), quantile(&v, 0.75)),
            (1.75, 2.5, 3.25)
        );
    }

    #[test]
    fn trends_average_the_pairs_that_both_succeed() {
        let r = vec![
            case("A", "s", 0.05, 4.0, Some(500.0)),
            case("A", "s", 0.10, 4.0, Some(600.0)), // +20 %
            case("A", "s", 0.05, 8.0, Some(400.0)),
            case("A", "s", 0.10, 8.0, Some(440.0)), // +10 %
            case("B", "s", 0.05, 4.0, Some(500.0)),
            case("B", "s", 0.10, 4.0, None), // failed: not a pair
        ];
        let t = factor_trend(&r, "depth", Some("s"), 0.05, 0.10);
        assert_eq!(t.pairs, 2);
        assert!((t.percent.unwrap() - 15.0).abs() < 1e-12);
        let v = factor_trend(&r, "speed", Some("s"), 4.0, 8.0);
        // A at 5 cm: −20 %, A at 10 cm: −26.67 %; B has no 8 km/h case.
        assert_eq!(v.pairs, 2);
        assert!((v.percent.unwrap() - (-20.0 - 80.0 / 3.0) / 2.0).abs() < 1e-9);
        let m = matrices(&r);
        let b = m.iter().find(|m| m.robot == "B").unwrap();
        assert!(!b.cells[1][0].as_ref().unwrap().success);
        assert_eq!(
            b.cells[1][0].as_ref().unwrap().wh_per_km,
            None,
            "failed cells carry no Wh/km"
        );
        assert!(b.cells[0][1].is_none(), "B has no 8 km/h case");
        let st = statistics(&r);
        let a = st.iter().find(|s| s.robot == "A").unwrap();
        assert_eq!((a.cases, a.min, a.max, a.mean), (4, 400.0, 600.0, 485.0));
    }
}
