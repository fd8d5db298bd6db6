//! The study's two calibrations (MODEL §11.3, §12 A3 and D24/A4): the set tine depth that gives
//! a requested *actual* average depth, and the lowest P gain with which a run succeeds.
//!
//! Both are searches over short runs: a depth probe stops after a stretch of constant speed, a
//! gain probe as soon as the target is reached, when the deceleration begins, or once the target
//! is out of reach (see [`EarlyStop`]). One [`Model`] is prepared and re-used for every probe.

use serde::{Deserialize, Serialize};

use super::model::Model;
use super::outcome::{ChannelSet, FailureReason, Outcome};
use super::request::{DepthChoice, GainChoice, ValidRequest};
use super::run::{self, EarlyStop, Flow, Observer, Probe, Progress, Settled, SimError, Stage};

/// The gain ladder of the upward search (MODEL §11.3), the last one being the highest gain tried.
pub const GAIN_LADDER: [f64; 9] = [1.0, 2.0, 3.0, 5.0, 7.0, 10.0, 15.0, 20.0, 30.0];
/// Where the gain search starts on the ladder: the lowest succeeding gain of most of the paper's
/// cases lies between 3 and 7.
const DEFAULT_START_GAIN: f64 = 7.0;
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
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Effort {
    /// Runs (probes, settlings and full runs), the reported run included.
    pub runs: u32,
    /// Simulated time of all of them [s].
    pub simulated_s: f64,
}

impl Effort {
    fn add(&mut self, simulated_s: f64) {
        self.runs += 1;
        self.simulated_s += simulated_s;
    }
}

/// Result of the depth calibration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct DepthCalibration {
    /// The actual average tine depth asked for [m].
    pub target_depth_m: f64,
    /// The set depth (at nominal height) found for it [m].
    pub set_depth_m: f64,
    /// Actual depth of the depth probe, mean over the rows over the constant-speed stretch [m];
    /// `null` when the probe had no constant-speed section (the robot never got going: the
    /// first guess is kept).
    pub probed_depth_m: Option<f64>,
    /// Whether the full run's actual depth is within [`DEPTH_TOLERANCE_M`] of the target.
    pub converged: bool,
}

/// Result of the gain search.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct GainSearch {
    /// The lowest succeeding gain, or the highest gain tried when none succeeds; dimensionless.
    pub p_gain: f64,
    /// Whether some gain of the ladder succeeds.
    pub succeeded: bool,
    /// Why the run fails at every gain.
    pub failure_reason: Option<FailureReason>,
}

/// What a calibration found and cost, and the set depth and gain the final run used.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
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
/// that follows checks it. Also tells whether the robot got going in the probe.
fn calibrate_depth(
    m: &mut Model,
    target_m: f64,
    first_guess: f64,
    effort: &mut Effort,
    observer: &mut Tracker,
) -> Result<(DepthCalibration, bool), SimError> {
    let stop = EarlyStop {
        after_constant_s: Some(DEPTH_WINDOW_S),
        ..Default::default()
    };
    m.set_tine_depth(first_guess);
    observer.begin_probe();
    let p = run::probe_model(m, stop, observer)?;
    effort.add(p.simulated_time_s);
    let probed = p.constant_speed.map(|c| c.tine_depth_m);
    // No constant-speed section (the robot never got going): keep the first guess.
    let set = match probed {
        Some(d) => first_guess + (target_m - d) / DEPTH_SLOPE,
        None => first_guess,
    };
    let calibration = DepthCalibration {
        target_depth_m: target_m,
        set_depth_m: set,
        probed_depth_m: probed,
        converged: false,
    };
    Ok((calibration, p.got_going))
}

/// A gain probe: does the run reach 98 % of the target before the deceleration? Resumes the
/// settled state when it holds for any gain, and then returns the run paused where the probe
/// stopped (where it reached the target, or where failure was decided), for the full run at
/// this gain to resume.
fn gain_probe(
    m: &mut Model,
    p_gain: f64,
    settled: Option<&Settled>,
    channels: &ChannelSet,
    effort: &mut Effort,
    observer: &mut Tracker,
) -> Result<(Probe, Option<Settled>), SimError> {
    m.p_gain = p_gain;
    observer.begin_probe();
    let stop = EarlyStop {
        at_target: true,
        at_deceleration: true,
        when_out_of_reach: true,
        ..Default::default()
    };
    let p = match settled.filter(|s| s.fits(m)) {
        Some(s) => {
            let (p, paused) = run::probe_settled_paused(m, s, stop, observer)?;
            effort.add(p.simulated_time_s - s.simulated_s(m));
            (p, paused)
        }
        // The settling depended on its gain (the robot crept while settling): from the start.
        None => {
            let (p, paused) = run::probe_model_paused(m, channels, stop, observer)?;
            effort.add(p.simulated_time_s);
            (p, paused)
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
///
/// Also returns the run of the probe at the gain found, paused where the probe stopped, when
/// there is one: when some gain succeeds, that of the last succeeding probe (the gain found is
/// always the last to succeed); when none does, that of the probe at the top of the ladder,
/// the gain then reported.
fn search_gain(
    m: &mut Model,
    start: f64,
    settled: Option<&Settled>,
    channels: &ChannelSet,
    effort: &mut Effort,
    observer: &mut Tracker,
) -> Result<(GainSearch, Option<Settled>), SimError> {
    let (mut last_success, mut last_probe) = (None, None);
    let search = search_gain_with(
        m,
        start,
        &mut |m: &mut Model, g: f64, effort: &mut Effort| {
            let (p, paused) = gain_probe(m, g, settled, channels, effort, observer)?;
            let ok = p.time_to_target_s.is_some();
            if ok {
                last_success = paused;
            } else if g == GAIN_LADDER[GAIN_LADDER.len() - 1] {
                // Of the failed probes only that at the top of the ladder, the gain a failed
                // search reports, can be resumed: the others are dropped at once.
                last_probe = paused;
            }
            Ok((ok, p.failure_reason))
        },
        effort,
    )?;
    // The caller resumes the paused run only at the gain it was probed with (`Settled::fits`).
    let paused = if search.succeeded {
        last_success
    } else {
        last_probe
    };
    Ok((search, paused))
}

/// A gain probe's answer: whether the target was reached, and why not.
type Verdict = Result<(bool, Option<FailureReason>), SimError>;

/// The search of [`search_gain`], with `reached` running the probes.
fn search_gain_with(
    m: &mut Model,
    start: f64,
    reached: &mut dyn FnMut(&mut Model, f64, &mut Effort) -> Verdict,
    effort: &mut Effort,
) -> Result<GainSearch, SimError> {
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
/// searched again (at most twice). Every gain probe resumes one settled state per depth when
/// the settling did not depend on the gain (see [`Settled`]), and the full run resumes the
/// probe of its gain.
pub fn calibrate(
    request: &ValidRequest,
    observer: &mut dyn Observer,
) -> Result<(Calibration, Outcome), SimError> {
    let mut m = Model::new(request.scenario());
    m.record_series(request.output().series_interval_s);
    calibrate_model(
        m,
        request.depth(),
        request.gain(),
        request.channels(),
        observer,
    )
}

/// [`calibrate`] of a prepared model, recording `channels` of the final run's series.
pub fn calibrate_model(
    mut m: Model,
    depth: DepthChoice,
    gain: GainChoice,
    channels: &ChannelSet,
    observer: &mut dyn Observer,
) -> Result<(Calibration, Outcome), SimError> {
    let observer = &mut Tracker::new(observer, depth, gain);
    let mut effort = Effort::default();
    let mut depth_result = None;
    let mut gain_result: Option<GainSearch> = None;
    if let GainChoice::Fixed(g) = gain {
        m.p_gain = g;
    }
    // Where the gain search starts. A robot that only crawled in the depth probe (at nearly
    // the same depth) most likely does at every gain: the search then starts at the top of the
    // ladder, whose probe the full run goes on from.
    let mut start = DEFAULT_START_GAIN;
    if let DepthChoice::Target(t) = depth {
        let (d, got_going) =
            calibrate_depth(&mut m, t, t - FIRST_DEPTH_OFFSET_M, &mut effort, observer)?;
        m.set_tine_depth(d.set_depth_m);
        depth_result = Some(d);
        if !got_going {
            start = GAIN_LADDER[GAIN_LADDER.len() - 1];
        }
    }
    let mut outcome;
    let mut round = 0;
    loop {
        round += 1;
        let last_round = !matches!(depth, DepthChoice::Target(_)) || round == MAX_ROUNDS;
        // Without a calibration the settling is the start of the one full run.
        let probing = matches!(depth, DepthChoice::Target(_)) || gain == GainChoice::AUTO;
        if probing {
            observer.begin_probe();
        } else {
            observer.begin_full_run(round, true);
        }
        // The search's first probe is at `start`: settled at that gain, it resumes the settled
        // state even when the robot creeps forward (and the controller acts) while settling.
        let start = gain_result.map_or(start, |g| g.p_gain);
        if gain == GainChoice::AUTO {
            m.p_gain = start;
        }
        let settled = Settled::new(&m, channels, observer)?;
        if let Some(s) = &settled {
            effort.add(s.simulated_s(&m));
        }
        let mut paused = None;
        if gain == GainChoice::AUTO {
            let (g, p) = search_gain(
                &mut m,
                start,
                settled.as_ref(),
                channels,
                &mut effort,
                observer,
            )?;
            m.p_gain = g.p_gain;
            gain_result = Some(g);
            paused = p;
        }
        if probing {
            observer.begin_full_run(round, last_round);
        }
        // The full run goes on from the probe of its gain if there is one, else from the
        // settling; it takes that state over, and the other is dropped (a new round settles
        // again).
        let resumed = [paused, settled].into_iter().flatten().find(|s| s.fits(&m));
        let resumed_s = resumed.as_ref().map_or(0.0, |s| s.simulated_s(&m));
        let o = match resumed {
            Some(s) => run::run_settled(&m, s, observer)?,
            None => run::run_model_recording(&m, channels, observer)?,
        };
        effort.add(o.simulated_time_s - resumed_s);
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
    observer.finish();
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

/// Turns the progress of each run of a calibration into the progress of the whole request:
/// every run gets a slot of the fraction still to go, sized by its weight against the weight
/// expected to remain, so the fraction only grows and reaches 1 at the end of the final run.
struct Tracker<'a> {
    inner: &'a mut dyn Observer,
    stage: Stage,
    /// Probes begun so far and their upper bound.
    probes: u32,
    probes_at_most: u32,
    /// Weight of the runs expected to remain, this one included.
    remaining: f64,
    /// The slot of the current run: [base, base + share].
    base: f64,
    share: f64,
    /// The last fraction reported.
    last: f64,
    /// Whether no run of the request can follow the current one.
    last_run: bool,
    /// The last report passed on.
    previous: Option<Progress>,
}

/// Weight of a probe and of a full run in the fraction (a full run simulates about three times
/// as long as a probe).
const PROBE_WEIGHT: f64 = 1.0;
const FULL_RUN_WEIGHT: f64 = 3.0;
/// Probes a typical calibration needs: one depth probe, one settling, five gain probes.
const TYPICAL_DEPTH_PROBES: f64 = 1.0;
const TYPICAL_GAIN_PROBES: f64 = 6.0;

impl<'a> Tracker<'a> {
    fn new(inner: &'a mut dyn Observer, depth: DepthChoice, gain: GainChoice) -> Self {
        let depth_search = matches!(depth, DepthChoice::Target(_));
        let auto = gain == GainChoice::AUTO;
        // Upper bound: a depth probe, then per round a settling and the gain probes (a ladder
        // walk and three bisections at most).
        let gain_probes_at_most = if auto {
            GAIN_LADDER.len() as u32 + 4
        } else {
            0
        };
        let rounds = if depth_search { MAX_ROUNDS } else { 1 };
        let probes_at_most = u32::from(depth_search)
            + rounds * (u32::from(depth_search || auto) + gain_probes_at_most);
        let typical = f64::from(u8::from(depth_search)) * TYPICAL_DEPTH_PROBES
            + if auto { TYPICAL_GAIN_PROBES } else { 0.0 };
        Tracker {
            inner,
            stage: Stage::FullRun { round: 1, of: 1 },
            probes: 0,
            probes_at_most,
            remaining: typical * PROBE_WEIGHT + FULL_RUN_WEIGHT,
            base: 0.0,
            share: 0.0,
            last: 0.0,
            last_run: false,
            previous: None,
        }
    }

    /// Starts the next slot, of weight `w`.
    fn begin(&mut self, w: f64) {
        self.base = self.last;
        let rest = 1.0 - self.base;
        // Never expect less than this run and, unless it is the last, a little more.
        let reserve = if self.last_run { 0.0 } else { PROBE_WEIGHT };
        self.remaining = self.remaining.max(w + reserve);
        self.share = rest * w / self.remaining;
        self.remaining -= w;
    }

    fn begin_probe(&mut self) {
        self.probes += 1;
        self.probes_at_most = self.probes_at_most.max(self.probes);
        self.stage = Stage::CalibrationProbe {
            n: self.probes,
            of: self.probes_at_most,
        };
        self.last_run = false;
        self.begin(PROBE_WEIGHT);
    }

    fn begin_full_run(&mut self, round: u32, last: bool) {
        let of = if last { round } else { MAX_ROUNDS };
        self.stage = Stage::FullRun { round, of };
        self.last_run = last;
        self.remaining = FULL_RUN_WEIGHT;
        self.begin(FULL_RUN_WEIGHT);
    }

    /// The request is done: report 1 if the last run did not end on it.
    fn finish(&mut self) {
        if let (true, Some(p)) = (self.last < 1.0, self.previous) {
            // The request is over: a cancellation now has nothing left to stop.
            let _ = self.inner.progress(Progress { fraction: 1.0, ..p });
            self.last = 1.0;
        }
    }
}

impl Observer for Tracker<'_> {
    fn progress(&mut self, p: Progress) -> Flow {
        let end_of_request = self.last_run && p.fraction >= 1.0;
        let fraction = if end_of_request {
            1.0
        } else {
            // Below the slot's end, so that a slot never overflows into the next.
            (self.base + self.share * p.fraction.min(1.0))
                .max(self.last)
                .min(1.0)
        };
        self.last = fraction;
        let p = Progress {
            stage: self.stage,
            fraction,
            ..p
        };
        self.previous = Some(p);
        self.inner.progress(p)
    }
}
