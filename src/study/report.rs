//! What a set of case results shows together: success matrices, Wh/km statistics, trends and
//! ranges, assembled with the paper comparison into one [`StudyReport`].

use serde::{Deserialize, Serialize};

use super::CaseResult;
use super::paper::{self, CellDifference, ComparisonRow};
use crate::sim::FailureReason;

/// Energy consumption [Wh/km] of a successful case.
fn consumption(c: &CaseResult) -> Option<f64> {
    c.outcome.energy_consumption_wh_per_km()
}

/// One cell of a success matrix.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Cell {
    pub success: bool,
    /// Why the case failed; `null` for a success.
    pub failure_reason: Option<FailureReason>,
    /// Energy consumption [Wh/km] of a successful case; `null` for a failed one.
    pub energy_consumption_wh_per_km: Option<f64>,
    /// The gain the case ran with (its lowest succeeding gain when searched), dimensionless.
    pub p_gain: f64,
}

/// Success matrix of one robot on one soil: rows = depths, columns = speeds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Matrix {
    pub robot: String,
    pub soil: String,
    /// Row labels: target depths (else set depths) [m].
    pub depths_m: Vec<f64>,
    /// Column labels: target speeds [km/h].
    pub speeds_kmh: Vec<f64>,
    /// `cells[row][column]`; `None` where the study has no such case.
    pub cells: Vec<Vec<Option<Cell>>>,
}

/// Box-plot statistics of the energy consumption [Wh/km] over the successful cases of one robot
/// on one soil. Quartiles by linear interpolation between order statistics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct BoxStats {
    pub robot: String,
    pub soil: String,
    /// Successful cases the statistics are over.
    pub cases: usize,
    pub min_wh_per_km: f64,
    pub q1_wh_per_km: f64,
    pub median_wh_per_km: f64,
    pub q3_wh_per_km: f64,
    pub mean_wh_per_km: f64,
    pub max_wh_per_km: f64,
}

/// A factor of a study grid, named with the unit of its values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Factor {
    /// Tine depth [m].
    DepthM,
    /// Target speed [km/h].
    SpeedKmh,
}

/// An average change of Wh/km between two values of one factor, over the pairs of cases that
/// differ only in that factor and both succeed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Trend {
    pub factor: Factor,
    /// Soil the average is over (`None`: both soils).
    pub soil: Option<String>,
    /// The factor's values, in its unit ([m] for depth, [km/h] for speed).
    pub from: f64,
    pub to: f64,
    /// Mean of 100·(to − from)/from over the pairs [%]; `null` without a pair.
    pub change_percent: Option<f64>,
    pub pairs: usize,
}

/// The average change of Wh/km from one soil to another, over the robot/depth/speed pairs that
/// succeed on both.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct SoilTrend {
    pub from: String,
    pub to: String,
    /// [%]; `null` without a pair.
    pub change_percent: Option<f64>,
    pub pairs: usize,
}

/// Each soil against the first one.
pub fn soil_trends(results: &[CaseResult]) -> Vec<SoilTrend> {
    let soils = unique_names(results.iter().map(|c| c.soil.as_str()));
    soils
        .iter()
        .skip(1)
        .map(|to| {
            let (change_percent, pairs) = soil_trend(results, &soils[0], to);
            SoilTrend {
                from: soils[0].clone(),
                to: to.clone(),
                change_percent,
                pairs,
            }
        })
        .collect()
}

/// kWh/ha and hectares-per-charge ranges over the successful cases of a soil.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Range {
    pub soil: String,
    pub energy_consumption_min_kwh_per_ha: f64,
    pub energy_consumption_max_kwh_per_ha: f64,
    pub area_per_charge_min_ha: f64,
    pub area_per_charge_max_ha: f64,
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
    find(results, robot, soil, depth, speed).and_then(consumption)
}

pub fn find<'a>(
    results: &'a [CaseResult],
    robot: &str,
    soil: &str,
    depth: f64,
    speed: f64,
) -> Option<&'a CaseResult> {
    results.iter().find(|c| {
        c.robot == robot
            && c.soil == soil
            && same(depth_of(c), depth)
            && same(c.target_speed_kmh, speed)
    })
}

pub fn matrices(results: &[CaseResult]) -> Vec<Matrix> {
    let depths = unique_sorted(results.iter().map(depth_of).collect());
    let speeds = unique_sorted(results.iter().map(|c| c.target_speed_kmh).collect());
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
                                failure_reason: c.outcome.failure_reason(),
                                energy_consumption_wh_per_km: consumption(c),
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
                .filter(|c| c.robot == robot && c.soil == soil)
                .filter_map(consumption)
                .collect();
            if v.is_empty() {
                continue;
            }
            v.sort_by(f64::total_cmp);
            out.push(BoxStats {
                robot: robot.clone(),
                soil: soil.clone(),
                cases: v.len(),
                min_wh_per_km: v[0],
                q1_wh_per_km: quantile(&v, 0.25),
                median_wh_per_km: quantile(&v, 0.5),
                q3_wh_per_km: quantile(&v, 0.75),
                mean_wh_per_km: v.iter().sum::<f64>() / v.len() as f64,
                max_wh_per_km: v[v.len() - 1],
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

/// Average change of Wh/km from `from` to `to` of one factor on a soil.
pub fn factor_trend(
    results: &[CaseResult],
    factor: Factor,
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
    let speeds = unique_sorted(results.iter().map(|c| c.target_speed_kmh).collect());
    let mut pairs = Vec::new();
    for r in &robots {
        for s in &soils {
            match factor {
                Factor::DepthM => {
                    for &v in &speeds {
                        pairs.push((
                            wh_per_km(results, r, s, from, v),
                            wh_per_km(results, r, s, to, v),
                        ));
                    }
                }
                Factor::SpeedKmh => {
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
    let (change_percent, n) = mean_change(pairs.into_iter());
    Trend {
        factor,
        soil: soil.map(str::to_owned),
        from,
        to,
        change_percent,
        pairs: n,
    }
}

/// Average change from one soil to another over all robot/depth/speed pairs.
pub fn soil_trend(results: &[CaseResult], from: &str, to: &str) -> (Option<f64>, usize) {
    let pairs = results.iter().filter(|c| c.soil == from).map(|c| {
        (
            consumption(c),
            wh_per_km(results, &c.robot, to, depth_of(c), c.target_speed_kmh),
        )
    });
    mean_change(pairs)
}

/// The depth trends from the shallowest depth, the speed trends from the slowest speed, per soil.
pub fn trends(results: &[CaseResult]) -> Vec<Trend> {
    let depths = unique_sorted(results.iter().map(depth_of).collect());
    let speeds = unique_sorted(results.iter().map(|c| c.target_speed_kmh).collect());
    let soils = unique_names(results.iter().map(|c| c.soil.as_str()));
    let mut out = Vec::new();
    for s in &soils {
        for &d in depths.iter().skip(1) {
            out.push(factor_trend(results, Factor::DepthM, Some(s), depths[0], d));
        }
        for &v in speeds.iter().skip(1) {
            out.push(factor_trend(
                results,
                Factor::SpeedKmh,
                Some(s),
                speeds[0],
                v,
            ));
        }
    }
    out
}

pub fn ranges(results: &[CaseResult]) -> Vec<Range> {
    let mut out = Vec::new();
    for soil in unique_names(results.iter().map(|c| c.soil.as_str())) {
        let cycles: Vec<_> = results
            .iter()
            .filter(|c| c.soil == soil)
            .filter_map(|c| c.outcome.main_cycle)
            .collect();
        let per_ha: Vec<f64> = cycles
            .iter()
            .map(|c| c.energy_consumption_kwh_per_ha)
            .collect();
        let per_charge: Vec<f64> = cycles.iter().map(|c| c.area_per_charge_ha).collect();
        if per_ha.is_empty() {
            continue;
        }
        let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
        let max = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        out.push(Range {
            soil,
            energy_consumption_min_kwh_per_ha: min(&per_ha),
            energy_consumption_max_kwh_per_ha: max(&per_ha),
            area_per_charge_min_ha: min(&per_charge),
            area_per_charge_max_ha: max(&per_charge),
        });
    }
    out
}

/// A failure reason as one or two words, for a matrix cell (`None`: an unnamed failure).
pub fn reason_word(r: Option<FailureReason>) -> &'static str {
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
                    Some(Cell {
                        energy_consumption_wh_per_km: Some(w),
                        ..
                    }) => s.push_str(&format!(" {w:.0} |")),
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
            b.robot,
            b.soil,
            b.cases,
            b.min_wh_per_km,
            b.q1_wh_per_km,
            b.median_wh_per_km,
            b.q3_wh_per_km,
            b.mean_wh_per_km,
            b.max_wh_per_km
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
            if x.factor == Factor::DepthM {
                format!("{:.0} cm", 100.0 * v)
            } else {
                format!("{v} km/h")
            }
        };
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} |\n",
            match x.factor {
                Factor::DepthM => "depth",
                Factor::SpeedKmh => "speed",
            },
            x.soil.as_deref().unwrap_or("both"),
            unit(x.from),
            unit(x.to),
            x.change_percent
                .map_or("–".to_owned(), |p| format!("{p:+.1} %")),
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
            x.change_percent
                .map_or("–".to_owned(), |p| format!("{p:+.1} %")),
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
            x.soil,
            x.energy_consumption_min_kwh_per_ha,
            x.energy_consumption_max_kwh_per_ha,
            x.area_per_charge_min_ha,
            x.area_per_charge_max_ha
        ));
    }
    s
}

/// A study's findings, assembled from its case results: what `tilth study` prints and what
/// the job service serves for a study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct StudyReport {
    /// Cases the report is over.
    pub cases: usize,
    /// Successful cases.
    pub successes: usize,
    /// Simulated time of all cases, calibration included [s].
    pub simulated_s: f64,
    pub matrices: Vec<Matrix>,
    pub statistics: Vec<BoxStats>,
    pub trends: Vec<Trend>,
    pub soil_trends: Vec<SoilTrend>,
    pub ranges: Vec<Range>,
    /// The comparison with the paper's published figures, when asked for.
    pub paper: Option<PaperComparison>,
}

/// A study beside the paper's published figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct PaperComparison {
    pub source: String,
    pub rows: Vec<ComparisonRow>,
    /// The cells whose success differs from the paper's matrix.
    pub matrix_differences: Vec<CellDifference>,
}

impl StudyReport {
    /// Everything the results show together; `with_paper` adds the comparison with the
    /// paper's published figures.
    pub fn assemble(results: &[CaseResult], with_paper: bool) -> Self {
        let paper = with_paper.then(|| {
            let p = paper::published();
            PaperComparison {
                rows: paper::compare(&p, results),
                matrix_differences: paper::matrix_differences(&p, results),
                source: p.source,
            }
        });
        StudyReport {
            cases: results.len(),
            successes: results.iter().filter(|c| c.outcome.success).count(),
            simulated_s: results.iter().map(|c| c.effort.simulated_s).sum(),
            matrices: matrices(results),
            statistics: statistics(results),
            trends: trends(results),
            soil_trends: soil_trends(results),
            ranges: ranges(results),
            paper,
        }
    }

    /// The report as Markdown sections (no title).
    pub fn to_markdown(&self) -> String {
        let mut md = String::new();
        md.push_str(&format!(
            "\n{} cases, {} successful; {:.0} simulated s in all (calibration included).\n",
            self.cases, self.successes, self.simulated_s
        ));
        md.push_str("\n## Success matrices\n");
        md.push_str(&matrices_markdown(&self.matrices));
        md.push_str("\n## Wh/km over the successful cases\n");
        md.push_str(&statistics_markdown(&self.statistics));
        md.push_str("\n## Trends\n");
        md.push_str(&trends_markdown(&self.trends));
        md.push_str(&soil_trends_markdown(&self.soil_trends));
        md.push_str("\n## kWh/ha and hectares per charge\n");
        md.push_str(&ranges_markdown(&self.ranges));
        if let Some(p) = &self.paper {
            md.push_str(&format!(
                "\n## Comparison with the paper\n\nSource: {}.\n",
                p.source
            ));
            md.push_str(&paper::comparison_markdown(&p.rows));
            md.push_str("\nCells whose success differs from the paper's matrix:\n\n");
            if p.matrix_differences.is_empty() {
                md.push_str("none\n");
            }
            let word = |ok: bool| if ok { "success" } else { "failure" };
            for c in &p.matrix_differences {
                md.push_str(&format!(
                    "- {} on {}, {:.0} cm, {} km/h: paper {}, tilth {}{}\n",
                    c.robot,
                    c.soil,
                    100.0 * c.depth_m,
                    c.speed_kmh,
                    word(c.published_success),
                    word(c.tilth_success),
                    c.known
                        .as_ref()
                        .map_or(String::new(), |k| format!(" — known difference: {k}"))
                ));
            }
        }
        md
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::Outcome;
    use crate::sim::calibrate::Effort;
    use crate::sim::outcome::{Failure, MainCycle};

    fn case(robot: &str, soil: &str, depth: f64, speed: f64, wh: Option<f64>) -> CaseResult {
        let main_cycle = wh.map(|w| MainCycle {
            energy_consumption_wh_per_km: w,
            energy_consumption_kwh_per_ha: w / 130.0,
            area_per_charge_ha: 17.3 / (w / 130.0),
            battery_energy_wh: w / 10.0,
            distance_m: 100.0,
            duration_s: 60.0,
            regenerated_energy_wh: 0.0,
            mechanical_energy_change_wh: 0.0,
            energy_balance_residual: 0.0,
            losses: Default::default(),
            losses_per_km: Default::default(),
        });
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
            outcome: Outcome {
                success: wh.is_some(),
                failure: wh.is_none().then(|| Failure {
                    reason: FailureReason::TractionLimited,
                    detail: String::new(),
                }),
                p_gain: 5.0,
                main_cycle,
                time_to_target_s: None,
                peak_speed_kmh: None,
                constant_speed: None,
                simulated_time_s: 0.0,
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
        let t = factor_trend(&r, Factor::DepthM, Some("s"), 0.05, 0.10);
        assert_eq!(t.pairs, 2);
        assert!((t.change_percent.unwrap() - 15.0).abs() < 1e-12);
        let v = factor_trend(&r, Factor::SpeedKmh, Some("s"), 4.0, 8.0);
        // A at 5 cm: −20 %, A at 10 cm: −26.67 %; B has no 8 km/h case.
        assert_eq!(v.pairs, 2);
        assert!((v.change_percent.unwrap() - (-20.0 - 80.0 / 3.0) / 2.0).abs() < 1e-9);
        let m = matrices(&r);
        let b = m.iter().find(|m| m.robot == "B").unwrap();
        assert!(!b.cells[1][0].as_ref().unwrap().success);
        assert_eq!(
            b.cells[1][0].as_ref().unwrap().energy_consumption_wh_per_km,
            None,
            "failed cells carry no Wh/km"
        );
        assert!(b.cells[0][1].is_none(), "B has no 8 km/h case");
        let st = statistics(&r);
        let a = st.iter().find(|s| s.robot == "A").unwrap();
        assert_eq!(
            (a.cases, a.min_wh_per_km, a.max_wh_per_km, a.mean_wh_per_km),
            (4, 400.0, 600.0, 485.0)
        );
    }
}
