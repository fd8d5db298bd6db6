//! The paper's study and its published figures (`paper_results.toml` beside this file, from
//! VALIDATION.md), and the side-by-side comparison of a study's results with them.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::report::{self, Factor, depth_of, factor_trend, find, wh_per_km};
use super::{CaseResult, Grid, StudySpec};
use crate::sim::request::GainChoice;

const PAPER_RESULTS: &str = include_str!("paper_results.toml");

#[derive(Debug, Clone, Deserialize)]
pub struct PaperResults {
    pub source: String,
    pub tolerance: Tolerance,
    pub grid: PaperGrid,
    pub failures: Vec<FailureBlock>,
    pub known_differences: Vec<KnownDifference>,
    pub accepted_differences: Vec<AcceptedDifference>,
    pub depth_trends: Vec<DepthTrend>,
    pub speed_trends: Vec<SpeedTrend>,
    pub case_trends: Vec<CaseTrend>,
    pub soil_trend: Percent,
    pub statistics: Vec<Statistic>,
    pub case_comparisons: Vec<CaseComparison>,
    pub regeneration: Regeneration,
    pub light_workload: LightWorkload,
    pub lowest: Lowest,
    pub light_case: LightCase,
}

#[derive(Debug, Clone, Deserialize)]
pub struct Tolerance {
    pub trend_percentage_points: f64,
    pub absolute_wh_per_km_percent: f64,
}

#[derive(Debug, Clone, Deserialize)]
pub struct PaperGrid {
    pub robots: Vec<String>,
    pub soils: Vec<String>,
    pub target_depths_m: Vec<f64>,
    pub speeds_kmh: Vec<f64>,
}

#[derive(Debug, Clone, Deserialize)]
pub struct FailureBlock {
    pub robot: String,
    pub soil: String,
    pub depths_m: Vec<f64>,
    pub speeds_kmh: Vec<f64>,
}

#[derive(Debug, Clone, Deserialize)]
pub struct KnownDifference {
    pub robot: String,
    pub soil: String,
    pub depth_m: f64,
    pub speed_kmh: f64,
    pub why: String,
}

/// A published figure tilth is known not to reproduce within the tolerance, with the reason and
/// the bound tilth's value must stay within: a drift beyond it, or a sign flip, is a miss.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct AcceptedDifference {
    /// The comparison row's statement.
    pub statement: String,
    pub why: String,
    /// Bounds on tilth's value of the row (`tilth_value`), in the row's unit.
    #[serde(default)]
    pub tilth_min: Option<f64>,
    #[serde(default)]
    pub tilth_max: Option<f64>,
    /// For a qualitative row: the exact answer accepted.
    #[serde(default)]
    pub tilth: Option<String>,
}

impl AcceptedDifference {
    fn admits(&self, row: &ComparisonRow) -> bool {
        let numeric = self.tilth_min.is_some() || self.tilth_max.is_some();
        let in_bounds = row.tilth_value.is_some_and(|v| {
            self.tilth_min.is_none_or(|lo| v >= lo) && self.tilth_max.is_none_or(|hi| v <= hi)
        });
        (!numeric || in_bounds)
            && self.tilth.as_ref().is_none_or(|t| *t == row.tilth)
            && (numeric || self.tilth.is_some())
    }
}

#[derive(Debug, Clone, Deserialize)]
pub struct DepthTrend {
    pub soil: String,
    pub from_m: f64,
    pub to_m: f64,
    pub percent: f64,
}

#[derive(Debug, Clone, Deserialize)]
pub struct SpeedTrend {
    pub soil: String,
    pub from_kmh: f64,
    pub to_kmh: f64,
    pub percent: f64,
}

#[derive(Debug, Clone, Deserialize)]
pub struct CaseTrend {
    pub robot: String,
    pub soil: String,
    pub depth_m: f64,
    pub from_kmh: f64,
    pub to_kmh: f64,
    pub percent: f64,
}

#[derive(Debug, Clone, Deserialize)]
pub struct Percent {
    pub percent: f64,
}

#[derive(Debug, Clone, Deserialize)]
pub struct Statistic {
    pub robot: String,
    pub soil: String,
    pub stat: String,
    pub wh_per_km: f64,
}

#[derive(Debug, Clone, Deserialize)]
pub struct CaseComparison {
    pub soil: String,
    pub depth_m: f64,
    pub speed_kmh: f64,
    pub robot: String,
    pub versus: String,
    pub percent: f64,
}

#[derive(Debug, Clone, Deserialize)]
pub struct Regeneration {
    pub only_soil: String,
    pub only_depth_m: f64,
    pub max_wh: f64,
    pub max_robot: String,
    pub max_speed_kmh: f64,
}

#[derive(Debug, Clone, Deserialize)]
pub struct LightWorkload {
    pub depth_m: f64,
    pub max_rwd_advantage_percent: f64,
}

#[derive(Debug, Clone, Deserialize)]
pub struct Lowest {
    pub depth_m: f64,
    pub speeds_kmh: Vec<f64>,
}

#[derive(Debug, Clone, Deserialize)]
pub struct LightCase {
    pub soil: String,
    pub depth_m: f64,
    pub speed_kmh: f64,
    pub lowest: String,
    pub rwd1_vs_awd_robot_tire_losses_percent: f64,
    pub fwd1_vs_fwd2_robot_tire_losses_percent: f64,
    pub fwd1_vs_rwd1_cycle_duration_s: f64,
    pub fwd1_vs_rwd1_auxiliary_percent: f64,
    pub fwd1_vs_rwd1_driven_axle_force_percent: f64,
    pub fwd1_vs_rwd1_motor_power_percent: f64,
    pub robot_tire_share_percent: BTreeMap<String, f64>,
}

/// The published figures, parsed from the file committed with the code.
pub fn published() -> PaperResults {
    toml::from_str(PAPER_RESULTS).expect("src/study/paper_results.toml is valid")
}

/// The paper's 120-case study.
pub fn study() -> StudySpec {
    StudySpec::Paper(super::PaperStudy::default())
}

/// The paper's study as a grid, with `overrides` merged into every case.
pub fn grid(overrides: &crate::sim::spec::ScenarioSpec) -> Grid {
    let g = published().grid;
    fn parse<T: std::str::FromStr>(names: &[String]) -> Vec<T> {
        names
            .iter()
            .map(|n| n.parse().ok().expect("the paper's presets exist"))
            .collect()
    }
    Grid {
        robots: parse(&g.robots),
        soils: parse(&g.soils),
        target_depths_m: g.target_depths_m,
        set_depths_m: Vec::new(),
        speeds_kmh: g.speeds_kmh,
        overrides: overrides.clone(),
        p_gain: GainChoice::AUTO,
    }
}

/// Whether the paper reports this cell as a success.
pub fn published_success(
    p: &PaperResults,
    robot: &str,
    soil: &str,
    depth: f64,
    speed: f64,
) -> bool {
    let near = |a: f64, b: f64| (a - b).abs() < 1e-6;
    !p.failures.iter().any(|f| {
        f.robot == robot
            && f.soil == soil
            && f.depths_m.iter().any(|&d| near(d, depth))
            && f.speeds_kmh.iter().any(|&v| near(v, speed))
    })
}

/// A cell whose success flag differs from the paper's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct CellDifference {
    pub robot: String,
    pub soil: String,
    pub depth_m: f64,
    pub speed_kmh: f64,
    pub published_success: bool,
    pub tilth_success: bool,
    /// Set when VALIDATION.md names this cell as a known, explained difference.
    pub known: Option<String>,
}

/// The cells of a study whose success differs from the paper's matrix.
pub fn matrix_differences(p: &PaperResults, results: &[CaseResult]) -> Vec<CellDifference> {
    results
        .iter()
        .filter_map(|c| {
            let depth = depth_of(c);
            let published = published_success(p, &c.robot, &c.soil, depth, c.target_speed_kmh);
            (published != c.outcome.success).then(|| CellDifference {
                robot: c.robot.clone(),
                soil: c.soil.clone(),
                depth_m: depth,
                speed_kmh: c.target_speed_kmh,
                published_success: published,
                tilth_success: c.outcome.success,
                known: p
                    .known_differences
                    .iter()
                    .find(|k| {
                        k.robot == c.robot
                            && k.soil == c.soil
                            && (k.depth_m - depth).abs() < 1e-6
                            && (k.speed_kmh - c.target_speed_kmh).abs() < 1e-6
                    })
                    .map(|k| k.why.clone()),
            })
        })
        .collect()
}

/// How a published figure compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Within VALIDATION.md's tolerance.
    WithinTolerance,
    /// Outside the tolerance, but a known difference within its accepted bound.
    AcceptedDifference,
    /// Outside the tolerance and not an accepted difference (or beyond its bound): a defect.
    Miss,
}

/// One published figure beside tilth's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct ComparisonRow {
    pub statement: String,
    pub published: String,
    pub tilth: String,
    /// tilth's number, when the row has one: a change [%], a consumption [Wh/km], a duration
    /// difference [s], an energy [Wh] or a count of cases.
    pub tilth_value: Option<f64>,
    /// tilth − published, in the unit of `difference_unit`.
    pub difference: Option<f64>,
    pub difference_unit: String,
    /// Within VALIDATION.md's tolerance (trends: ±3 percentage points and the right sign;
    /// absolute Wh/km: ±8 %; qualitative statements: holds).
    pub within_tolerance: bool,
    /// The accepted difference of this row, if the file lists one.
    pub accepted: Option<AcceptedDifference>,
    pub verdict: Verdict,
}

fn pct(a: f64, b: f64) -> f64 {
    100.0 * (b - a) / a
}

fn trend_row(statement: String, published: f64, tilth: Option<f64>, tol: f64) -> ComparisonRow {
    let difference = tilth.map(|t| t - published);
    ComparisonRow {
        statement,
        published: format!("{published:+.1} %"),
        tilth: tilth.map_or("–".into(), |t| format!("{t:+.1} %")),
        tilth_value: tilth,
        accepted: None,
        verdict: Verdict::Miss,
        difference,
        difference_unit: "percentage points".into(),
        // VALIDATION.md: within the tolerance and with the right sign.
        within_tolerance: tilth
            .is_some_and(|t| (t - published).abs() <= tol && t.signum() == published.signum()),
    }
}

fn absolute_row(
    statement: String,
    published: f64,
    tilth: Option<f64>,
    tol_percent: f64,
) -> ComparisonRow {
    let difference = tilth.map(|t| pct(published, t));
    ComparisonRow {
        statement,
        published: format!("{published:.0} Wh/km"),
        tilth: tilth.map_or("–".into(), |t| format!("{t:.0} Wh/km")),
        tilth_value: tilth,
        accepted: None,
        verdict: Verdict::Miss,
        difference,
        difference_unit: "%".into(),
        within_tolerance: difference.is_some_and(|d| d.abs() <= tol_percent),
    }
}

fn claim_row(statement: String, published: &str, tilth: String, holds: bool) -> ComparisonRow {
    ComparisonRow {
        statement,
        published: published.into(),
        tilth,
        tilth_value: None,
        accepted: None,
        verdict: Verdict::Miss,
        difference: None,
        difference_unit: String::new(),
        within_tolerance: holds,
    }
}

/// A text with the robots' preset names (`rwd1`) written as the study writes them (`RWD1`).
fn robot_labels(text: &str) -> String {
    let mut out = text.to_owned();
    for &r in crate::sim::presets::RobotPreset::ALL {
        out = out.replace(r.name(), &r.label());
    }
    out
}

/// Every figure of VALIDATION.md beside tilth's value, with its verdict.
pub fn compare(p: &PaperResults, results: &[CaseResult]) -> Vec<ComparisonRow> {
    let mut rows = figures(p, results);
    for row in &mut rows {
        row.statement = robot_labels(&row.statement);
        row.tilth = robot_labels(&row.tilth);
        row.accepted = p
            .accepted_differences
            .iter()
            .find(|a| a.statement == row.statement)
            .cloned();
        row.verdict = if row.within_tolerance {
            Verdict::WithinTolerance
        } else if row.accepted.as_ref().is_some_and(|a| a.admits(row)) {
            Verdict::AcceptedDifference
        } else {
            Verdict::Miss
        };
    }
    rows
}

fn figures(p: &PaperResults, results: &[CaseResult]) -> Vec<ComparisonRow> {
    let tt = p.tolerance.trend_percentage_points;
    let ta = p.tolerance.absolute_wh_per_km_percent;
    let soil_word = |s: &str| s.trim_end_matches("_loam").to_owned();
    let mut rows = Vec::new();

    let diffs = matrix_differences(p, results);
    let unexplained = diffs.iter().filter(|d| d.known.is_none()).count();
    rows.push(claim_row(
        "success matrix (Fig. 11), cells as published".into(),
        &format!("{} of {}", results.len(), results.len()),
        format!(
            "{} of {} ({} known difference(s))",
            results.len() - diffs.len(),
            results.len(),
            diffs.len() - unexplained
        ),
        unexplained == 0,
    ));
    for t in &p.depth_trends {
        let x = factor_trend(results, Factor::DepthM, Some(&t.soil), t.from_m, t.to_m);
        rows.push(trend_row(
            format!(
                "depth {:.0} → {:.0} cm, {}",
                100.0 * t.from_m,
                100.0 * t.to_m,
                soil_word(&t.soil)
            ),
            t.percent,
            x.change_percent,
            tt,
        ));
    }
    for t in &p.speed_trends {
        let x = factor_trend(
            results,
            Factor::SpeedKmh,
            Some(&t.soil),
            t.from_kmh,
            t.to_kmh,
        );
        rows.push(trend_row(
            format!(
                "speed {} → {} km/h, {}",
                t.from_kmh,
                t.to_kmh,
                soil_word(&t.soil)
            ),
            t.percent,
            x.change_percent,
            tt,
        ));
    }
    for t in &p.case_trends {
        let change = match (
            wh_per_km(results, &t.robot, &t.soil, t.depth_m, t.from_kmh),
            wh_per_km(results, &t.robot, &t.soil, t.depth_m, t.to_kmh),
        ) {
            (Some(a), Some(b)) => Some(pct(a, b)),
            _ => None,
        };
        rows.push(trend_row(
            format!(
                "{}, {}, {:.0} cm: {} → {} km/h",
                t.robot,
                soil_word(&t.soil),
                100.0 * t.depth_m,
                t.from_kmh,
                t.to_kmh
            ),
            t.percent,
            change,
            tt,
        ));
    }
    let soils = &p.grid.soils;
    if soils.len() == 2 {
        let (x, _) = report::soil_trend(results, &soils[0], &soils[1]);
        rows.push(trend_row(
            format!(
                "{} vs {}, overall average",
                soil_word(&soils[1]),
                soil_word(&soils[0])
            ),
            p.soil_trend.percent,
            x,
            tt,
        ));
    }
    let stats = report::statistics(results);
    for s in &p.statistics {
        let v = stats
            .iter()
            .find(|b| b.robot == s.robot && b.soil == s.soil)
            .map(|b| match s.stat.as_str() {
                "min" => b.min_wh_per_km,
                "max" => b.max_wh_per_km,
                _ => b.mean_wh_per_km,
            });
        rows.push(absolute_row(
            format!("{} Wh/km, {}, {}", s.stat, s.robot, soil_word(&s.soil)),
            s.wh_per_km,
            v,
            ta,
        ));
    }
    for c in &p.case_comparisons {
        let change = match (
            wh_per_km(results, &c.versus, &c.soil, c.depth_m, c.speed_kmh),
            wh_per_km(results, &c.robot, &c.soil, c.depth_m, c.speed_kmh),
        ) {
            (Some(a), Some(b)) => Some(pct(a, b)),
            _ => None,
        };
        rows.push(trend_row(
            format!(
                "{} vs {}, {}, {:.0} cm, {} km/h",
                c.robot,
                c.versus,
                soil_word(&c.soil),
                100.0 * c.depth_m,
                c.speed_kmh
            ),
            c.percent,
            change,
            tt,
        ));
    }

    // Lowest variation: AWD on both soils.
    for soil in soils {
        let spread: Vec<(String, f64)> = stats
            .iter()
            .filter(|b| &b.soil == soil && b.cases >= 6)
            .map(|b| (b.robot.clone(), b.max_wh_per_km - b.min_wh_per_km))
            .collect();
        if let Some((lowest, _)) = spread.iter().min_by(|a, b| a.1.total_cmp(&b.1)) {
            rows.push(claim_row(
                format!("lowest Wh/km spread (box plot), {}", soil_word(soil)),
                "awd",
                lowest.clone(),
                lowest == "awd",
            ));
        }
    }
    let spread = |robot: &str, soil: &str| {
        stats
            .iter()
            .find(|b| b.robot == robot && b.soil == soil)
            .map(|b| b.max_wh_per_km - b.min_wh_per_km)
    };
    if let (Some(a), Some(b)) = (spread("rwd2", "sandy_loam"), spread("rwd1", "sandy_loam")) {
        rows.push(claim_row(
            "RWD2 varies less than RWD1 on sandy loam".into(),
            "yes",
            format!("spread {a:.0} vs {b:.0} Wh/km"),
            a < b,
        ));
    }

    // Regenerative braking (of the successful cases: a failed one has no energy metrics).
    let regenerated = |c: &CaseResult| {
        c.outcome
            .main_cycle
            .map_or(0.0, |m| m.regenerated_energy_wh)
    };
    let regen: Vec<&CaseResult> = results.iter().filter(|c| regenerated(c) > 1e-4).collect();
    let only_there = regen.iter().all(|c| {
        c.soil == p.regeneration.only_soil
            && (depth_of(c) - p.regeneration.only_depth_m).abs() < 1e-6
    });
    let mut row = claim_row(
        format!(
            "regenerative braking only on {} at {:.0} cm",
            soil_word(&p.regeneration.only_soil),
            100.0 * p.regeneration.only_depth_m
        ),
        "yes",
        format!("{} case(s) regenerate", regen.len()),
        only_there,
    );
    row.tilth_value = Some(regen.len() as f64);
    rows.push(row);
    let max_regen = results
        .iter()
        .max_by(|a, b| regenerated(a).total_cmp(&regenerated(b)));
    if let Some(c) = max_regen {
        let mut row = claim_row(
            "largest regenerated energy".into(),
            &format!(
                "{:.3} Wh ({}, {} km/h)",
                p.regeneration.max_wh, p.regeneration.max_robot, p.regeneration.max_speed_kmh
            ),
            format!(
                "{:.3} Wh ({}, {}, {:.0} cm, {} km/h)",
                regenerated(c),
                c.robot,
                soil_word(&c.soil),
                100.0 * depth_of(c),
                c.target_speed_kmh
            ),
            c.robot == p.regeneration.max_robot,
        );
        row.tilth_value = Some(regenerated(c));
        rows.push(row);
    }

    // Light workloads: RWD up to 3.5 % below AWD.
    let mut best: Option<f64> = None;
    for c in results.iter().filter(|c| {
        c.robot.starts_with("rwd") && (depth_of(c) - p.light_workload.depth_m).abs() < 1e-6
    }) {
        if let (Some(r), Some(a)) = (
            c.outcome.energy_consumption_wh_per_km(),
            wh_per_km(results, "awd", &c.soil, depth_of(c), c.target_speed_kmh),
        ) {
            let advantage = -pct(a, r);
            best = Some(best.map_or(advantage, |b: f64| b.max(advantage)));
        }
    }
    rows.push(trend_row(
        format!(
            "light workloads ({:.0} cm): largest RWD saving against AWD",
            100.0 * p.light_workload.depth_m
        ),
        p.light_workload.max_rwd_advantage_percent,
        best,
        tt,
    ));

    // Lowest Wh/km of each robot at 5 cm and 6 or 8 km/h.
    for robot in &p.grid.robots {
        let lowest = results
            .iter()
            .filter_map(|c| Some((c, c.outcome.energy_consumption_wh_per_km()?)))
            .filter(|(c, _)| &c.robot == robot)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(c, _)| c);
        if let Some(c) = lowest {
            let holds = (depth_of(c) - p.lowest.depth_m).abs() < 1e-6
                && p.lowest
                    .speeds_kmh
                    .iter()
                    .any(|&v| (v - c.target_speed_kmh).abs() < 1e-6);
            rows.push(claim_row(
                format!("lowest Wh/km of {robot}"),
                "5 cm, 6 or 8 km/h",
                format!(
                    "{:.0} cm, {} km/h, {}",
                    100.0 * depth_of(c),
                    c.target_speed_kmh,
                    soil_word(&c.soil)
                ),
                holds,
            ));
        }
    }

    rows.extend(light_case_rows(p, results));
    rows
}

/// A.5: the light workload (sandy loam, 5 cm, 4 km/h) in detail.
fn light_case_rows(p: &PaperResults, results: &[CaseResult]) -> Vec<ComparisonRow> {
    let l = &p.light_case;
    let tt = p.tolerance.trend_percentage_points;
    let case = |robot: &str| {
        find(results, robot, &l.soil, l.depth_m, l.speed_kmh).filter(|c| c.outcome.success)
    };
    let label = format!(
        "{}, {:.0} cm, {} km/h",
        l.soil.trim_end_matches("_loam"),
        100.0 * l.depth_m,
        l.speed_kmh
    );
    let mut rows = Vec::new();
    let lowest = p
        .grid
        .robots
        .iter()
        .filter_map(|r| {
            case(r)
                .and_then(|c| c.outcome.energy_consumption_wh_per_km())
                .map(|w| (r.clone(), w))
        })
        .min_by(|a, b| a.1.total_cmp(&b.1));
    if let Some((robot, _)) = lowest {
        rows.push(claim_row(
            format!("lowest consumption, {label}"),
            &l.lowest,
            robot.clone(),
            robot == l.lowest,
        ));
    }
    let cycle = |robot: &str| case(robot).and_then(|c| c.outcome.main_cycle);
    let tires = |robot: &str| cycle(robot).map(|x| x.losses_per_km.robot_tires_wh_per_km);
    let change = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) => Some(pct(a, b)),
        _ => None,
    };
    rows.push(trend_row(
        format!("RWD1 vs AWD robot-tire losses, {label}"),
        l.rwd1_vs_awd_robot_tire_losses_percent,
        change(tires("awd"), tires("rwd1")),
        tt,
    ));
    rows.push(trend_row(
        format!("FWD1 vs FWD2 robot-tire losses, {label}"),
        l.fwd1_vs_fwd2_robot_tire_losses_percent,
        change(tires("fwd2"), tires("fwd1")),
        tt,
    ));
    let duration = |robot: &str| cycle(robot).map(|c| c.duration_s);
    let dd = match (duration("rwd1"), duration("fwd1")) {
        (Some(a), Some(b)) => Some(b - a),
        _ => None,
    };
    rows.push(ComparisonRow {
        statement: format!("FWD1 vs RWD1 cycle duration, {label}"),
        published: format!("{:+.1} s", l.fwd1_vs_rwd1_cycle_duration_s),
        tilth: dd.map_or("–".into(), |d| format!("{d:+.1} s")),
        tilth_value: dd,
        accepted: None,
        verdict: Verdict::Miss,
        difference: dd.map(|d| d - l.fwd1_vs_rwd1_cycle_duration_s),
        difference_unit: "s".into(),
        within_tolerance: dd
            .is_some_and(|d| d > 0.0 && (d - l.fwd1_vs_rwd1_cycle_duration_s).abs() <= 2.0),
    });
    let aux = |robot: &str| cycle(robot).map(|c| c.losses.auxiliary_wh);
    rows.push(trend_row(
        format!("FWD1 vs RWD1 auxiliary energy, {label}"),
        l.fwd1_vs_rwd1_auxiliary_percent,
        change(aux("rwd1"), aux("fwd1")),
        tt,
    ));
    let driven_force = |robot: &str, front: bool| {
        case(robot)
            .and_then(|c| c.outcome.constant_speed.as_ref())
            .map(|k| {
                if front {
                    k.front_axle_longitudinal_force_n
                } else {
                    k.rear_axle_longitudinal_force_n
                }
            })
    };
    rows.push(trend_row(
        format!("FWD1 front vs RWD1 rear axle force at constant speed, {label}"),
        l.fwd1_vs_rwd1_driven_axle_force_percent,
        change(driven_force("rwd1", false), driven_force("fwd1", true)),
        2.0 * tt,
    ));
    let power = |robot: &str, front: bool| {
        case(robot)
            .and_then(|c| c.outcome.constant_speed.as_ref())
            .map(|k| {
                if front {
                    k.front_motor_power_w
                } else {
                    k.rear_motor_power_w
                }
            })
    };
    rows.push(trend_row(
        format!("FWD1 vs RWD1 motor power at constant speed, {label}"),
        l.fwd1_vs_rwd1_motor_power_percent,
        change(power("rwd1", false), power("fwd1", true)),
        tt,
    ));
    for (robot, share) in &l.robot_tire_share_percent {
        let tilth = cycle(robot).map(|c| 100.0 * c.losses.robot_tires_wh / c.losses.total_wh());
        let mut row = trend_row(
            format!("{robot} robot-tire share of all losses, {label}"),
            *share,
            tilth,
            tt,
        );
        row.published = format!("{share:.1} %");
        row.tilth = tilth.map_or("–".into(), |t| format!("{t:.1} %"));
        rows.push(row);
    }
    rows
}

pub fn comparison_markdown(rows: &[ComparisonRow]) -> String {
    let mut s = String::from(
        "\n| statement | published | tilth | difference | within tolerance |\n|---|---|---|---|---|\n",
    );
    for r in rows {
        let diff = r.difference.map_or(String::new(), |d| {
            format!(
                "{d:+.1} {}",
                if r.difference_unit == "percentage points" {
                    "pp"
                } else {
                    &r.difference_unit
                }
            )
        });
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} |\n",
            r.statement,
            r.published,
            r.tilth,
            diff,
            match r.verdict {
                Verdict::WithinTolerance => "yes",
                Verdict::AcceptedDifference => "accepted difference",
                Verdict::Miss => "**no**",
            }
        ));
    }
    s
}
