//! The study's two calibrations (MODEL §11.3, §12 A3 and D24/A4): the set tine depth that gives
//! a requested *actual* average depth, and the lowest P gain with which a run succeeds.
//!
//! Both are searches over short runs: a depth probe stops after a stretch of constant speed, a
//! gain probe as soon as the target is reached, when the deceleration begins, or once the target
//! is out of reach (see [`EarlyStop`]). One [`Model`] is prepared and re-used for every probe.

use serde::{Deserialize, Serialize};

use super::model::Model;
use super::outcome::{FailureReason, Outcome};
use super::request::{DepthChoice, GainChoice, ValidRequest};
use super::run::{self, EarlyStop, Observer, Probe, Settled, SimError};

/// The gain ladder of the upward search (MODEL §11.3), the last one being the highest gain tried.
pub const GAIN_LADDER: [f64; 9] = [1.0, 2.0, 3.0, 5.0, 7.0, 10.0, 15.0, 20.0, 30.0];
/// Where the gain search starts on the ladder.
const DEFAULT_START_GAIN: f64 = 10.0;
/// The bisection stops when the highest failing and the lowest succeeding gain are within 10 %.
const GAIN_RESOLUTION: f64 = 1.1;
/// The calibrated actual depth must lie this close to the target.
pub const DEPTH_TOLERANCE_M: f64 = 0.002;
/// A full run whose depth is this much inside the tolerance is accepted.
const DEPTH_AIM_M: f64 = 0.0005;
/// Rounds of (depth correction, gain search, full run).
const MAX_ROUNDS: u32 = 3;
/// d(actual depth)/d(set depth): slightly above 1, as the deeper tines pull the harrow down
/// (measured on the paper's cases: 1.02–1.04).
const DEPTH_SLOPE: f64 = 1.03;
/// Constant-speed stretch averaged by a depth probe.
const DEPTH_WINDOW_S: f64 = 8.0;
/// Typical sinkage of robot and harrow at the tines: first guess of actual − set depth.
const FIRST_DEPTH_OFFSET_M: f64 = 0.032;

/// Runs and simulated time a calibration spent.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Effort {
    pub runs: u32,
    pub simulated_s: f64,
}

impl Effort {
    fn add(&mut self, simulated_s: f64) {
        self.runs += 1;
        self.simulated_s += simulated_s;
    }
}

/// Result of the depth calibration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DepthCalibration {
    pub target_depth_m: f64,
    pub set_depth_m: f64,
    /// Actual depth of the depth probe (mean of the two rows over the constant-speed stretch).
    pub probed_depth_m: f64,
    /// Whether the full run's actual depth is within [`DEPTH_TOLERANCE_M`] of the target.
    pub converged: bool,
}

/// Result of the gain search.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GainSearch {
    /// The lowest succeeding gain, or the highest gain tried when none succeeds.
    pub p_gain: f64,
    pub succeeded: bool,
    /// Why the run fails at every gain.
    pub failure_reason: Option<FailureReason>,
}

/// What a calibration found and cost, and the set depth and gain the final run used.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    /// Set depth of the final run (the request's, or the calibrated one).
    pub set_depth_m: f64,
    /// P gain of the final run (the request's, or the one the search found).
    pub p_gain: f64,
    /// The depth calibration, when the request asked for a target depth.
    pub depth: Option<DepthCalibration>,
    /// The gain search, when the request asked for `"auto"`.
    pub gain: Option<GainSearch>,
    /// Runs and simulated time in all, the final run included.
    pub effort: Effort,
}

/// One depth probe at `first_guess` and one corrected step: actual depth grows with set depth
/// at a slope of about [`DEPTH_SLOPE`], so the step lands close to the target; the full run
/// that follows checks it.
fn calibrate_depth(
    m: &mut Model,
    target_m: f64,
    first_guess: f64,
    effort: &mut Effort,
    observer: &mut dyn Observer,
) -> Result<DepthCalibration, SimError> {
    let stop = EarlyStop {
        after_constant_s: Some(DEPTH_WINDOW_S),
        ..Default::default()
    };
    m.set_tine_depth(first_guess);
    let p = run::probe_model(m, stop, observer)?;
    effort.add(p.simulated_time_s);
    let probed = p.constant_speed.map_or(f64::NAN, |c| c.tine_depth_m);
    // No constant-speed section (the robot never got going): keep the first guess.
    let set = if probed.is_finite() {
        first_guess + (target_m - probed) / DEPTH_SLOPE
    } else {
        first_guess
    };
    Ok(DepthCalibration {
        target_depth_m: target_m,
        set_depth_m: set,
        probed_depth_m: probed,
        converged: false,
    })
}

/// A gain probe: does the run reach 98 % of the target before the deceleration? Resumes the
/// settled state when it holds for any gain.
fn gain_probe(
    m: &mut Model,
    p_gain: f64,
    settled: Option<&Settled>,
    effort: &mut Effort,
    observer: &mut dyn Observer,
) -> Result<Probe, SimError> {
    m.p_gain = p_gain;
    let stop = EarlyStop {
        at_target: true,
        at_deceleration: true,
        when_out_of_reach: true,
        ..Default::default()
    };
    let p = match settled.filter(|s| s.fits(m)) {
        Some(s) => {
            let p = run::probe_settled(m, s, stop, observer)?;
            effort.add(p.simulated_time_s - m.cycle.settle_s);
            p
        }
        None => {
            let p = run::probe_model(m, stop, observer)?;
            effort.add(p.simulated_time_s);
            p
        }
    };
    Ok(p)
}

/// The lowest gain of the ladder that succeeds, refined by bisection to 10 % (MODEL §11.3).
///
/// The study searched upwards from a low gain. Success grows with the gain (a larger gain only
/// shrinks the steady-state speed error), so the same lowest gain is found faster by starting
/// at `start`, walking the ladder down while the runs succeed or up while they fail, and then
/// bisecting between the highest failing and the lowest succeeding gain.
fn search_gain(
    m: &mut Model,
    start: f64,
    settled: Option<&Settled>,
    effort: &mut Effort,
    observer: &mut dyn Observer,
) -> Result<GainSearch, SimError> {
    let mut reached = |m: &mut Model,
                       g: f64,
                       effort: &mut Effort|
     -> Result<(bool, Option<FailureReason>), SimError> {
        let p = gain_probe(m, g, settled, effort, observer)?;
        Ok((p.time_to_target_s.is_some(), p.failure_reason))
    };
    let start_index = GAIN_LADDER
        .iter()
        .position(|&g| g >= start)
        .unwrap_or(GAIN_LADDER.len() - 1);
    let (ok, reason) = reached(m, GAIN_LADDER[start_index], effort)?;
    // Bracket (highest failing, lowest succeeding) on the ladder.
    let (mut lo, mut hi) = if ok {
        let mut hi = start_index;
        while hi > 0 && reached(m, GAIN_LADDER[hi - 1], effort)?.0 {
            hi -= 1;
        }
        if hi == 0 {
            return Ok(GainSearch {
                p_gain: GAIN_LADDER[0],
                succeeded: true,
                failure_reason: None,
            });
        }
        (GAIN_LADDER[hi - 1], GAIN_LADDER[hi])
    } else {
        let mut last_reason = reason;
        let mut found = None;
        // A robot that cannot get going at one gain does not at a higher one either.
        if reason != Some(FailureReason::DidNotMove) {
            for (i, &g) in GAIN_LADDER.iter().enumerate().skip(start_index + 1) {
                let (ok, reason) = reached(m, g, effort)?;
                if ok {
                    found = Some(i);
                    break;
                }
                last_reason = reason;
            }
        }
        match found {
            Some(i) => (GAIN_LADDER[i - 1], GAIN_LADDER[i]),
            None => {
                return Ok(GainSearch {
                    p_gain: GAIN_LADDER[GAIN_LADDER.len() - 1],
                    succeeded: false,
                    failure_reason: last_reason,
                });
            }
        }
    };
    while hi / lo > GAIN_RESOLUTION {
        let mid = (lo * hi).sqrt();
        if reached(m, mid, effort)?.0 {
            hi = mid
        } else {
            lo = mid
        }
    }
    Ok(GainSearch {
        p_gain: hi,
        succeeded: true,
        failure_reason: None,
    })
}

/// Calibrates depth and/or gain as asked, then runs the scenario in full.
///
/// With both calibrations: one depth probe at the scenario's gain gives the offset between set
/// and actual depth (a near-unit slope, so one corrected step lands within a millimetre or
/// so); the gain is searched at that depth; the full run's actual depth is the check, and if
/// the gain moved it out of the tolerance the depth is corrected from that run and the gain
/// searched again (at most twice). Every gain probe and the full run resume one settled state
/// per depth (see [`Settled`]).
pub fn calibrate(
    request: &ValidRequest,
    observer: &mut dyn Observer,
) -> Result<(Calibration, Outcome), SimError> {
    let (depth, gain) = (request.depth(), request.gain());
    let mut m = Model::new(request.scenario());
    m.record_series(request.output().series_interval_s);
    let mut effort = Effort::default();
    let mut depth_result = None;
    let mut gain_result: Option<GainSearch> = None;
    if let GainChoice::Fixed(g) = gain {
        m.p_gain = g;
    }
    if let DepthChoice::Target(t) = depth {
        let d = calibrate_depth(&mut m, t, t - FIRST_DEPTH_OFFSET_M, &mut effort, observer)?;
        m.set_tine_depth(d.set_depth_m);
        depth_result = Some(d);
    }
    let mut outcome;
    let mut round = 0;
    loop {
        round += 1;
        let settled = Settled::new(&m, observer)?;
        if let Some(s) = &settled {
            effort.add(s.simulated_s(&m));
        }
        if gain == GainChoice::AUTO {
            let start = gain_result.map_or(DEFAULT_START_GAIN, |g| g.p_gain);
            let g = search_gain(&mut m, start, settled.as_ref(), &mut effort, observer)?;
            m.p_gain = g.p_gain;
            gain_result = Some(g);
        }
        let o = match settled.as_ref().filter(|s| s.fits(&m)) {
            Some(s) => run::run_settled(&m, s, observer)?,
            None => run::run_model(&m, observer)?,
        };
        effort.add(
            o.simulated_time_s
                - settled
                    .as_ref()
                    .filter(|s| s.fits(&m))
                    .map_or(0.0, |s| s.simulated_s(&m)),
        );
        let correction = match (depth, &o.constant_speed) {
            (DepthChoice::Target(t), Some(c)) if o.success => Some(t - c.tine_depth_m),
            _ => None,
        };
        outcome = o;
        match correction {
            Some(error) if error.abs() > DEPTH_TOLERANCE_M - DEPTH_AIM_M && round < MAX_ROUNDS => {
                let set = m.set_depth_m + error / DEPTH_SLOPE;
                m.set_tine_depth(set);
                if let Some(d) = depth_result.as_mut() {
                    d.set_depth_m = set;
                }
            }
            _ => break,
        }
    }
    if let (Some(d), Some(c)) = (depth_result.as_mut(), &outcome.constant_speed) {
        d.converged = (d.target_depth_m - c.tine_depth_m).abs() <= DEPTH_TOLERANCE_M;
    }
    Ok((
        Calibration {
            set_depth_m: m.set_depth_m,
            p_gain: m.p_gain,
            depth: depth_result,
            gain: gain_result,
            effort,
        },
        outcome,
    ))
}
