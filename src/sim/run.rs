//! Running a scenario: the step loop with stop conditions, progress and cancellation, and the
//! metrics of MODEL §11.

use serde::{Deserialize, Serialize};

use super::control::CycleReference;
use super::energy::{EnergyWindow, kwh_per_ha};
use super::engine::{self, Discrete, StageHints, State, StepError, ix};
use super::model::{MAX_TINE_ROWS, Model};
use super::outcome::{
    ChannelSet, ConstantSpeed, Failure, FailureReason, MainCycle, Outcome, Recorder,
    TineRowAverages,
};
use super::powertrain::AxleState;
use super::terrain::Terrain;
use super::validate::{ValidScenario, ValidationErrors};

pub use super::request::MODEL_VERSION;

/// How often the observer hears from a run, in simulated seconds (and at each phase change).
pub const PROGRESS_INTERVAL_S: f64 = 0.25;
/// Success threshold on the target speed (MODEL §11.3).
const TARGET_FRACTION: f64 = 0.98;
/// A run that never leaves the low-speed slip blend of MODEL §5 (below ≈ 2 km/h the "slip" the
/// traction control sees is a velocity difference, and a spinning wheel holds the robot at a
/// crawl) "did not move"; for targets below 4 km/h the bound is half the target.
fn did_not_move_speed(m: &Model) -> f64 {
    m.slip_blend_robot.min(0.5 * m.cycle.speed)
}

/// The phase of the operation cycle a run is in (MODEL §2.6).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize, utoipa::ToSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// Robot and harrow settle onto the soil at standstill.
    Settling,
    /// The pre-cycle: the robot pulls the tines into the soil.
    PreCycle,
    /// The main cycle: acceleration, constant speed, deceleration, end delay.
    MainCycle,
}

/// Which run of a request a progress report is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Stage {
    /// A short calibration probe (a depth probe, a gain probe, or the settling they share):
    /// probe `n` of at most `of` (an upper bound; most calibrations need far fewer).
    CalibrationProbe { n: u32, of: u32 },
    /// A full run of the cycle. A calibration checks its depth with a full run and may correct
    /// it and run again: `round` of at most `of`; the last full run is the one reported.
    FullRun { round: u32, of: u32 },
}

/// A progress report.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Progress {
    pub stage: Stage,
    pub phase: Phase,
    /// Simulated time of the current run [s].
    pub simulated_s: f64,
    /// Nominal simulated duration of a complete run [s].
    pub expected_s: f64,
    /// Fraction of the whole request done, 0–1; it never decreases within a request and is 1
    /// at the end of the last run.
    pub fraction: f64,
}

/// What the caller wants after a progress report.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    Continue,
    Cancel,
}

/// Receives progress and may cancel the run.
pub trait Observer {
    fn progress(&mut self, p: Progress) -> Flow;
}

/// An observer that never cancels.
pub struct Unobserved;

impl Observer for Unobserved {
    fn progress(&mut self, _: Progress) -> Flow {
        Flow::Continue
    }
}

impl<F: FnMut(Progress) -> Flow> Observer for F {
    fn progress(&mut self, p: Progress) -> Flow {
        self(p)
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error(transparent)]
    Invalid(#[from] ValidationErrors),
    #[error("the run was cancelled")]
    Cancelled,
}

/// Running sums over the constant-speed section.
#[derive(Default, Clone)]
struct Averages {
    n: f64,
    sum: ConstantSpeed,
    rows: [TineRowAverages; MAX_TINE_ROWS],
    /// Steps with traction control cutting a driven axle, and with a driven axle at full throttle.
    traction_limited: f64,
    saturated: f64,
}

impl Averages {
    /// Adds the step at `y`, with its discrete part `d` and its axle states `axles`.
    fn add(&mut self, m: &Model, y: &State, d: &Discrete, axles: &(AxleState, AxleState)) {
        let s = &mut self.sum;
        let cmd = &d.held.commands;
        let (front, rear) = axles;
        for (i, r) in self.rows[..m.row_count].iter_mut().enumerate() {
            r.depth_m -= d.tine_tip_z[i];
            r.draft_force_n -= d.tine_fx[i];
            r.vertical_force_n += d.tine_fz[i];
        }
        s.speed_kmh += 3.6 * y[ix::VX];
        s.front_axle_slip += d.slip_front;
        s.rear_axle_slip += d.slip_rear;
        s.hook_draft_force_n += d.hook_x;
        s.rear_axle_wheel_bottom_height_m += d.rear_bottom_z;
        s.harrow_axle_wheel_bottom_height_m += d.harrow_bottom_z;
        s.front_axle_longitudinal_force_n += d.front.longitudinal();
        s.rear_axle_longitudinal_force_n += d.rear.longitudinal();
        s.front_motor_power_w += front.motor_power_w;
        s.rear_motor_power_w += rear.motor_power_w;
        s.front_motor_torque_nm += front.motor_torque_nm;
        s.rear_motor_torque_nm += rear.motor_torque_nm;
        self.n += 1.0;
        if cmd.limited_front || cmd.limited_rear {
            self.traction_limited += 1.0;
        }
        let full = |driven: bool, throttle: f64| driven && throttle >= 0.999;
        if full(m.drive.drives_front(), cmd.throttle_front)
            || full(m.drive.drives_rear(), cmd.throttle_rear)
        {
            self.saturated += 1.0;
        }
    }

    /// The means; `None` without a constant-speed section or when a mean is not finite.
    fn mean(&self, m: &Model) -> Option<ConstantSpeed> {
        if self.n == 0.0 {
            return None;
        }
        let s = &self.sum;
        let n = self.n;
        let rows: Vec<TineRowAverages> = self.rows[..m.row_count]
            .iter()
            .map(|r| TineRowAverages {
                depth_m: r.depth_m / n,
                draft_force_n: r.draft_force_n / n,
                vertical_force_n: r.vertical_force_n / n,
            })
            .collect();
        let c = ConstantSpeed {
            speed_kmh: s.speed_kmh / n,
            front_axle_slip: s.front_axle_slip / n,
            rear_axle_slip: s.rear_axle_slip / n,
            hook_draft_force_n: s.hook_draft_force_n / n,
            tine_draft_force_n: rows.iter().map(|r| r.draft_force_n).sum(),
            tine_vertical_force_n: rows.iter().map(|r| r.vertical_force_n).sum(),
            // The mean over the rows: for the paper's two rows, (front + back) / 2.
            tine_depth_m: rows.iter().map(|r| r.depth_m).sum::<f64>() / rows.len() as f64,
            tine_rows: rows,
            rear_axle_wheel_bottom_height_m: s.rear_axle_wheel_bottom_height_m / n,
            harrow_axle_wheel_bottom_height_m: s.harrow_axle_wheel_bottom_height_m / n,
            front_axle_longitudinal_force_n: s.front_axle_longitudinal_force_n / n,
            rear_axle_longitudinal_force_n: s.rear_axle_longitudinal_force_n / n,
            front_motor_power_w: s.front_motor_power_w / n,
            rear_motor_power_w: s.rear_motor_power_w / n,
            front_motor_torque_nm: s.front_motor_torque_nm / n,
            rear_motor_torque_nm: s.rear_motor_torque_nm / n,
        };
        c.is_finite().then_some(c)
    }
}

/// How the loop ended.
#[derive(Debug, Clone, PartialEq)]
enum End {
    Completed,
    /// Stopped by an [`EarlyStop`] condition.
    Early,
    TimeLimit,
    Stalled,
    NonFinite,
    OffGrid(String),
}

/// Runs a validated scenario as it is (its set depth and gain), recording no time series.
pub fn simulate(
    scenario: &ValidScenario,
    observer: &mut dyn Observer,
) -> Result<Outcome, SimError> {
    let model = Model::new(scenario);
    run_model(&model, observer)
}

/// [`simulate`], recording only `channels` of the series.
pub fn simulate_recording(
    scenario: &ValidScenario,
    channels: &ChannelSet,
    observer: &mut dyn Observer,
) -> Result<Outcome, SimError> {
    let model = Model::new(scenario);
    run_model_recording(&model, channels, observer)
}

/// When a search run may stop before the cycle is over.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EarlyStop {
    /// Once the robot first reaches 98 % of the target speed in the main cycle.
    pub at_target: bool,
    /// When the main-cycle deceleration begins: success (MODEL §11.3) is decided by then.
    pub at_deceleration: bool,
    /// After this many seconds of the constant-speed section (enough to average the tine depth).
    pub after_constant_s: Option<f64>,
    /// When the target can no longer be reached: in the constant-speed section, the speed
    /// extrapolated linearly from its rise over the last 5 s (1-s means) to the end of the
    /// distance stays below 98 % of the target. A plateau below the target is thus cut after
    /// about 6 s instead of running the remaining distance.
    pub when_out_of_reach: bool,
}

/// What a search run tells: whether and when the target was reached, and the constant-speed
/// averages up to the stop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Probe {
    pub time_to_target_s: Option<f64>,
    pub constant_speed: Option<ConstantSpeed>,
    /// Why the target was not reached, when that is decided (None if it was, or if the run was
    /// stopped before it could be decided).
    pub failure_reason: Option<FailureReason>,
    /// Whether the robot got faster than a crawl in the main cycle (the speed below which a
    /// failed run counts as not having moved, MODEL §11.3).
    pub got_going: bool,
    pub simulated_time_s: f64,
}

/// Everything the loop records for the metrics.
struct Trace {
    end: End,
    y: State,
    t_last: f64,
    main_start: Option<f64>,
    baseline: Option<(State, f64)>,
    distance: f64,
    averages: Averages,
    time_to_target: Option<f64>,
    peak_speed: Option<f64>,
    series: Option<Recorder>,
}

/// Runs a prepared model (MODEL §2.5–2.7) and evaluates it (§11).
pub fn run_model(m: &Model, observer: &mut dyn Observer) -> Result<Outcome, SimError> {
    run_model_recording(m, &ChannelSet::all(), observer)
}

/// [`run_model`], recording only `channels` of the series (when the model records one).
pub fn run_model_recording(
    m: &Model,
    channels: &ChannelSet,
    observer: &mut dyn Observer,
) -> Result<Outcome, SimError> {
    let mut r = Runner::new(m, channels);
    let end = r
        .run(m, EarlyStop::default(), None, observer)?
        .expect("runs until a stop condition");
    Ok(evaluate(m, r.trace(m, end)))
}

/// A search run: stops early as `stop` says and reports the target and the averages.
pub fn probe_model(
    m: &Model,
    stop: EarlyStop,
    observer: &mut dyn Observer,
) -> Result<Probe, SimError> {
    let trace = run_loop(m, stop, observer)?;
    Ok(probe_of(m, stop, trace))
}

fn probe_of(m: &Model, stop: EarlyStop, trace: Trace) -> Probe {
    let decided =
        !(trace.end == End::Early && trace.time_to_target.is_none() && !stop.at_deceleration);
    let simulated_time_s = trace.t_last;
    let time_to_target_s = trace.time_to_target;
    let constant_speed = trace.averages.mean(m);
    let failure_reason = if decided {
        classify(m, &trace).map(|f| f.0)
    } else {
        None
    };
    Probe {
        time_to_target_s,
        constant_speed,
        failure_reason,
        got_going: trace.peak_speed.unwrap_or(0.0) >= did_not_move_speed(m),
        simulated_time_s,
    }
}

/// The loop's whole state, so that a run can be paused at the end of the settling phase and
/// resumed from a copy (see [`Settled`]).
#[derive(Clone)]
struct Runner {
    k: u64,
    y: State,
    terrain: Terrain,
    cycle: CycleReference,
    series: Option<Recorder>,
    /// The phase of the last progress report.
    reported_phase: Option<Phase>,
    // Main-cycle bookkeeping (MODEL §11.2, 1-based MATLAB indices i ↔ 0-based steps k = i − 1).
    /// 0-based step of i_mc.
    main_index: Option<u64>,
    /// State at i_mc − 1 and its mechanical energy.
    baseline: Option<(State, f64)>,
    /// Trapezoid of v_x from i_mc on.
    distance: f64,
    previous_speed: Option<f64>,
    constant_started: bool,
    averages: Averages,
    time_to_target: Option<f64>,
    peak_speed: Option<f64>,
    /// Out-of-reach detection: 1-s means of the speed in the constant-speed section.
    second_sum: f64,
    second_means: SecondMeans,
    out_of_reach: bool,
    /// Stall detection: last position that counted as progress, and when.
    progress_x: f64,
    progress_t: f64,
    /// Whether every command so far was zero, so that the P gain has not acted yet.
    gain_free: bool,
    /// Table segments of the last derivative stage (they only speed up the look-ups).
    hints: StageHints,
    /// An [`EarlyStop`] condition held at the last step: the run stops before the next one. The
    /// step is completed first, so that the run can also be resumed from there as if it had
    /// never stopped (see [`Paused`]).
    stop_before_next: bool,
}

impl Runner {
    fn new(m: &Model, channels: &ChannelSet) -> Self {
        let y = engine::initial_state(m);
        let second_pass_x = if m.second_pass_rear {
            m.rear_wheel.x
        } else {
            m.front_wheel.x
        };
        Runner {
            k: 0,
            y,
            terrain: Terrain::new(
                m.grid_points,
                m.grid_resolution,
                m.virgin,
                m.multipass,
                m.initial_exit_index(m.front_wheel.x),
                m.initial_exit_index(second_pass_x),
            ),
            cycle: CycleReference::default(),
            series: m.series_every.map(|every| {
                let capacity = (m.nominal_time_s / m.h) as usize / every as usize + 2;
                Recorder::new(every as f64 * m.h, channels, m.row_count, capacity)
            }),
            reported_phase: None,
            main_index: None,
            baseline: None,
            distance: 0.0,
            previous_speed: None,
            constant_started: false,
            averages: Averages::default(),
            time_to_target: None,
            peak_speed: None,
            second_sum: 0.0,
            second_means: SecondMeans::default(),
            out_of_reach: false,
            progress_x: y[ix::X],
            progress_t: 0.0,
            gain_free: true,
            hints: StageHints::default(),
            stop_before_next: false,
        }
    }

    /// The cycle phase at time `t`.
    fn phase(&self, m: &Model, t: f64) -> Phase {
        if t < m.cycle.settle_s {
            Phase::Settling
        } else if self
            .cycle
            .main_start(&m.cycle)
            .is_some_and(|t_mc| t >= t_mc)
        {
            Phase::MainCycle
        } else {
            Phase::PreCycle
        }
    }

    /// Reports progress at time `t`; `done` at the end of the run.
    fn report(
        &mut self,
        m: &Model,
        t: f64,
        phase: Phase,
        done: bool,
        observer: &mut dyn Observer,
    ) -> Flow {
        self.reported_phase = Some(phase);
        let fraction = if done {
            1.0
        } else {
            (t / m.nominal_time_s).clamp(0.0, 1.0)
        };
        observer.progress(Progress {
            stage: Stage::FullRun { round: 1, of: 1 },
            phase,
            simulated_s: t,
            expected_s: m.nominal_time_s,
            fraction,
        })
    }

    /// Runs steps until a stop condition holds, or until step `pause_at` is about to be taken
    /// (then `Ok(None)`). A run that stops reports `fraction` 1 last (a cancellation then is
    /// too late to matter).
    fn run(
        &mut self,
        m: &Model,
        stop: EarlyStop,
        pause_at: Option<u64>,
        observer: &mut dyn Observer,
    ) -> Result<Option<End>, SimError> {
        let end = self.steps(m, stop, pause_at, observer)?;
        if end.is_some() {
            let t = self.k as f64 * m.h;
            let phase = self.phase(m, t);
            self.report(m, t, phase, true, observer);
        }
        Ok(end)
    }

    fn steps(
        &mut self,
        m: &Model,
        stop: EarlyStop,
        pause_at: Option<u64>,
        observer: &mut dyn Observer,
    ) -> Result<Option<End>, SimError> {
        let h = m.h;
        let v_max = m.cycle.speed;
        let steps_per_second = (1.0 / h).round().max(1.0) as u64;
        let steps_per_report = (PROGRESS_INTERVAL_S / h).round().max(1.0) as u64;
        loop {
            if pause_at == Some(self.k) {
                return Ok(None);
            }
            if self.stop_before_next {
                return Ok(Some(End::Early));
            }
            let k = self.k;
            let t = k as f64 * h;
            let y = self.y;
            // Borrowed where it lies: moving it out of the `Result` would copy it.
            let step = engine::discrete_step(m, t, &y, &mut self.terrain, &mut self.cycle);
            let d = match &step {
                Ok(d) => d,
                Err(StepError::OffGrid(e)) => return Ok(Some(End::OffGrid(e.to_string()))),
                Err(StepError::Singular) => return Ok(Some(End::NonFinite)),
            };
            // The continuous part of the step (pure: the stop conditions below may still end the
            // run before it is used); its first stage's axle states serve the averages.
            let (next, axles) = engine::ode3_and_axles(m, t, &y, &d.held, &mut self.hints);
            let c = &d.held.commands;
            self.gain_free &= c.throttle_front == 0.0
                && c.throttle_rear == 0.0
                && c.brake_front == 0.0
                && c.brake_rear == 0.0;

            // The main cycle: its start index is known once the pre-cycle has ended.
            if self.main_index.is_none()
                && let Some(t_mc) = self.cycle.main_start(&m.cycle)
            {
                self.main_index = Some(((t_mc / h).round() as u64).saturating_sub(1).max(k));
            }
            if let (Some(i_mc), None) = (self.main_index, &self.baseline)
                && k + 1 >= i_mc
            {
                self.baseline = Some((y, engine::mechanical_energy(m, &y)));
            }
            if let Some(i_mc) = self.main_index {
                if k >= i_mc {
                    if let Some(prev) = self.previous_speed {
                        self.distance += 0.5 * (prev + y[ix::VX]) * h;
                    }
                    self.previous_speed = Some(y[ix::VX]);
                    self.constant_started |= d.reference >= v_max;
                    if self.constant_started && !self.cycle.main.triggered() {
                        self.averages.add(m, &y, &d, &axles);
                        if stop.when_out_of_reach && self.time_to_target.is_none() {
                            self.second_sum += y[ix::VX];
                            if (self.averages.n as u64).is_multiple_of(steps_per_second) {
                                self.second_means
                                    .push(self.second_sum / steps_per_second as f64);
                                self.second_sum = 0.0;
                                self.out_of_reach =
                                    self.second_means.beyond_reach(m, y[ix::MAIN_DISTANCE]);
                            }
                        }
                    }
                }
                let t_mc = self.cycle.main_start(&m.cycle).unwrap_or(t);
                if t >= t_mc && !self.cycle.main.triggered() {
                    let v = y[ix::VX];
                    self.peak_speed = Some(self.peak_speed.map_or(v, |p: f64| p.max(v)));
                    if self.time_to_target.is_none() && v >= TARGET_FRACTION * v_max {
                        self.time_to_target = Some(t - t_mc);
                    }
                }
            }
            if let Some(s) = self.series.as_mut()
                && k.is_multiple_of(m.series_every.unwrap_or(1))
            {
                s.push(&engine::sample(m, t, &y, &d));
            }

            // Stop conditions (MODEL §2.7).
            if self
                .cycle
                .main
                .end_s
                .is_some_and(|end| t >= end + m.end_delay_s)
            {
                return Ok(Some(End::Completed));
            }
            if t >= m.time_limit_s {
                return Ok(Some(End::TimeLimit));
            }
            self.stop_before_next = (stop.at_target && self.time_to_target.is_some())
                || (stop.at_deceleration && self.cycle.main.triggered())
                || stop
                    .after_constant_s
                    .is_some_and(|s| self.averages.n * h >= s)
                || self.out_of_reach;
            // A robot that stays at a crawl long into the main cycle is not going.
            if self
                .cycle
                .main_start(&m.cycle)
                .is_some_and(|t_mc| t - t_mc > m.stall_timeout_s)
                && self.peak_speed.unwrap_or(0.0) < did_not_move_speed(m)
            {
                return Ok(Some(End::Stalled));
            }
            if d.reference <= 0.0 || y[ix::X] > self.progress_x + 0.01 {
                self.progress_x = y[ix::X];
                self.progress_t = t;
            } else if t - self.progress_t > m.stall_timeout_s {
                return Ok(Some(End::Stalled));
            }
            let phase = self.phase(m, t);
            if (k.is_multiple_of(steps_per_report) || self.reported_phase != Some(phase))
                && self.report(m, t, phase, false, observer) == Flow::Cancel
            {
                return Err(SimError::Cancelled);
            }

            if next.iter().any(|v| !v.is_finite()) {
                return Ok(Some(End::NonFinite));
            }
            self.y = next;
            self.k += 1;
        }
    }

    /// [`Runner::trace`] without the series, leaving the runner as it is.
    fn trace_without_series(&self, m: &Model, end: End) -> Trace {
        Trace {
            end,
            y: self.y,
            t_last: self.k as f64 * m.h,
            main_start: self.cycle.main_start(&m.cycle),
            baseline: self.baseline,
            distance: self.distance,
            averages: self.averages.clone(),
            time_to_target: self.time_to_target,
            peak_speed: self.peak_speed,
            series: None,
        }
    }

    fn trace(mut self, m: &Model, end: End) -> Trace {
        let series = self.series.take();
        Trace {
            series,
            ..self.trace_without_series(m, end)
        }
    }
}

fn run_loop(m: &Model, stop: EarlyStop, observer: &mut dyn Observer) -> Result<Trace, SimError> {
    let mut r = Runner::new(m, &ChannelSet::all());
    let end = r
        .run(m, stop, None, observer)?
        .expect("runs until a stop condition");
    Ok(r.trace(m, end))
}

/// A run paused at the end of the settling phase (MODEL §2.6), or (from
/// [`probe_settled_paused`] and [`probe_model_paused`]) where a probe stopped, to be resumed
/// (clone it to resume it more than once). While the reference speed is zero the controller
/// commands nothing as long as the robot does not creep forward; then the settled state does
/// not depend on the P gain, and one settling serves every gain of a search.
#[derive(Clone)]
pub struct Settled {
    runner: Runner,
    /// The gain the settling ran with, if it acted (otherwise any gain may resume it).
    gain: Option<f64>,
}

impl Settled {
    /// Settles `m` (the first `cycle.settle_time_s` of the run), recording `channels` of the
    /// series for the runs that resume it.
    pub fn new(
        m: &Model,
        channels: &ChannelSet,
        observer: &mut dyn Observer,
    ) -> Result<Option<Settled>, SimError> {
        let mut r = Runner::new(m, channels);
        let pause = (m.cycle.settle_s / m.h).round() as u64;
        match r.run(m, EarlyStop::default(), Some(pause), observer)? {
            Some(_) => Ok(None),
            None => {
                let gain = (!r.gain_free).then_some(m.p_gain);
                Ok(Some(Settled { runner: r, gain }))
            }
        }
    }

    /// Simulated time the settling covered.
    pub fn simulated_s(&self, m: &Model) -> f64 {
        self.runner.k as f64 * m.h
    }

    /// Whether this settled state is the one a fresh run of `m` would reach (same model but for
    /// the gain; the caller keeps everything else equal).
    pub fn fits(&self, m: &Model) -> bool {
        self.gain.is_none_or(|g| g == m.p_gain)
    }

    /// Runs on from the settled state, which the run takes over.
    fn resume(
        self,
        m: &Model,
        stop: EarlyStop,
        observer: &mut dyn Observer,
    ) -> Result<Trace, SimError> {
        let mut r = self.runner;
        let end = r
            .run(m, stop, None, observer)?
            .expect("runs until a stop condition");
        Ok(r.trace(m, end))
    }
}

/// [`run_model`] from a settled state (identical numbers when `settled.fits(m)`), which the run
/// takes over (clone it to resume it again).
pub fn run_settled(
    m: &Model,
    settled: Settled,
    observer: &mut dyn Observer,
) -> Result<Outcome, SimError> {
    assert!(
        settled.fits(m),
        "a settled state is resumed with the gain it settled with"
    );
    Ok(evaluate(
        m,
        settled.resume(m, EarlyStop::default(), observer)?,
    ))
}

/// [`probe_settled`], also returning the run paused where the probe stopped when one of the
/// conditions of `stop` stopped it (not the end of the run itself): a full run at the same gain
/// resumes that (with identical numbers, see [`run_settled`]) instead of simulating the stretch
/// again.
pub fn probe_settled_paused(
    m: &Model,
    settled: &Settled,
    stop: EarlyStop,
    observer: &mut dyn Observer,
) -> Result<(Probe, Option<Settled>), SimError> {
    assert!(
        settled.fits(m),
        "a settled state is resumed with the gain it settled with"
    );
    probe_paused(m, settled.runner.clone(), stop, observer)
}

/// [`probe_model`], recording `channels` of the series, also returning the run paused where the
/// probe stopped, as [`probe_settled_paused`] does.
pub fn probe_model_paused(
    m: &Model,
    channels: &ChannelSet,
    stop: EarlyStop,
    observer: &mut dyn Observer,
) -> Result<(Probe, Option<Settled>), SimError> {
    probe_paused(m, Runner::new(m, channels), stop, observer)
}

/// The probe of [`probe_settled_paused`] and [`probe_model_paused`] from the runner `r`.
fn probe_paused(
    m: &Model,
    mut r: Runner,
    stop: EarlyStop,
    observer: &mut dyn Observer,
) -> Result<(Probe, Option<Settled>), SimError> {
    let end = r
        .run(m, stop, None, observer)?
        .expect("runs until a stop condition");
    let stopped_early = end == End::Early;
    let probe = probe_of(m, stop, r.trace_without_series(m, end));
    let paused = stopped_early.then(|| {
        // What only the early stop set: a full run goes on from here.
        r.stop_before_next = false;
        r.out_of_reach = false;
        Settled {
            runner: r,
            gain: Some(m.p_gain),
        }
    });
    Ok((probe, paused))
}

/// [`probe_model`] from a settled state.
pub fn probe_settled(
    m: &Model,
    settled: &Settled,
    stop: EarlyStop,
    observer: &mut dyn Observer,
) -> Result<Probe, SimError> {
    assert!(
        settled.fits(m),
        "a settled state is resumed with the gain it settled with"
    );
    let trace = settled.clone().resume(m, stop, observer)?;
    Ok(probe_of(m, stop, trace))
}

/// The outcome of a complete run (MODEL §11). The main-cycle energy metrics are given for a
/// successful run only (and only when they are finite).
fn evaluate(m: &Model, trace: Trace) -> Outcome {
    let failure = classify(m, &trace).map(|(reason, detail)| Failure { reason, detail });
    let constant_speed = trace.averages.mean(m);
    let Trace {
        end,
        y,
        t_last,
        main_start,
        baseline,
        distance,
        time_to_target,
        peak_speed,
        series,
        ..
    } = trace;
    let main_cycle = match (&baseline, main_start) {
        (Some((start, mech_start)), Some(t_mc))
            if failure.is_none() && end != End::NonFinite && distance > 0.0 =>
        {
            let w = EnergyWindow::between(start, &y, *mech_start, engine::mechanical_energy(m, &y));
            let wh_per_km = 1000.0 * w.battery_wh / distance;
            let per_ha = kwh_per_ha(wh_per_km, m.working_width);
            let c = MainCycle {
                energy_consumption_wh_per_km: wh_per_km,
                energy_consumption_kwh_per_ha: per_ha,
                area_per_charge_ha: m.battery.energy_wh() / 1000.0 / per_ha,
                battery_energy_wh: w.battery_wh,
                distance_m: distance,
                duration_s: t_last - t_mc,
                regenerated_energy_wh: w.regenerated_wh,
                mechanical_energy_change_wh: w.mechanical_change_wh,
                energy_balance_residual: w.residual(),
                losses: w.losses,
                losses_per_km: w.losses.per_km(distance),
            };
            let numbers = [
                c.energy_consumption_wh_per_km,
                c.energy_consumption_kwh_per_ha,
                c.area_per_charge_ha,
                c.battery_energy_wh,
                c.duration_s,
                c.regenerated_energy_wh,
                c.mechanical_energy_change_wh,
                c.energy_balance_residual,
                c.losses.total_wh(),
            ];
            numbers.iter().all(|v| v.is_finite()).then_some(c)
        }
        _ => None,
    };
    // A successful run without finite energy metrics would be a defect: say so rather than
    // report a success without them.
    let failure = match (failure, main_cycle) {
        (None, None) => Some(Failure {
            reason: FailureReason::NonFiniteState,
            detail: "the main-cycle energy metrics are not finite".to_owned(),
        }),
        (f, _) => f,
    };
    Outcome {
        success: failure.is_none(),
        failure,
        p_gain: m.p_gain,
        main_cycle,
        time_to_target_s: time_to_target,
        peak_speed_kmh: peak_speed.map(|v| 3.6 * v),
        constant_speed,
        simulated_time_s: t_last,
        series: series.map(|r| r.series),
    }
}

/// The last six 1-s mean speeds of the constant-speed section.
#[derive(Default, Clone)]
struct SecondMeans {
    ring: [f64; 6],
    count: usize,
}

impl SecondMeans {
    fn push(&mut self, v: f64) {
        self.ring[self.count % 6] = v;
        self.count += 1;
    }

    /// Whether the speed, extrapolated linearly from its rise over the last 5 s to the end of
    /// the distance, stays below the success threshold.
    fn beyond_reach(&self, m: &Model, main_distance: f64) -> bool {
        if self.count < 6 {
            return false;
        }
        let now = self.ring[(self.count - 1) % 6];
        let before = self.ring[self.count % 6];
        let rise_per_s = ((now - before) / 5.0).max(0.0);
        let remaining_s = (m.cycle.distance_m - main_distance).max(0.0) / now.max(0.01);
        now + rise_per_s * remaining_s < TARGET_FRACTION * m.cycle.speed
    }
}

/// Success or the failure reason of a run (MODEL §11.3).
fn classify(m: &Model, trace: &Trace) -> Option<(FailureReason, String)> {
    let v_max = m.cycle.speed;
    let target = 3.6 * v_max;
    match &trace.end {
        End::Completed | End::Early if trace.time_to_target.is_some() => None,
        End::Completed | End::Early if trace.peak_speed.unwrap_or(0.0) < did_not_move_speed(m) => {
            Some((
                FailureReason::DidNotMove,
                format!(
                    "the robot never got faster than {:.2} km/h",
                    3.6 * trace.peak_speed.unwrap_or(0.0)
                ),
            ))
        }
        End::Completed | End::Early => {
            let peak = 3.6 * trace.peak_speed.unwrap_or(0.0);
            let n = trace.averages.n.max(1.0);
            let detail = |what: &str| {
                format!("reached at most {peak:.2} km/h of the {target:.2} km/h target: {what}")
            };
            if trace.averages.traction_limited >= trace.averages.saturated
                && trace.averages.traction_limited > 0.05 * n
            {
                Some((
                    FailureReason::TractionLimited,
                    detail("traction control was cutting the drive torque"),
                ))
            } else if trace.averages.saturated > 0.05 * n {
                Some((
                    FailureReason::TorqueLimited,
                    detail("the motors were at their torque or power limit"),
                ))
            } else {
                Some((
                    FailureReason::GainTooLow,
                    detail(&format!(
                        "the P gain of {} leaves too large a speed error",
                        m.p_gain
                    )),
                ))
            }
        }
        End::TimeLimit | End::Stalled => {
            let moved = trace.y[ix::MAIN_DISTANCE];
            // Creeping at a few per cent of the target (a wheel spinning in its own hole) counts as
            // not moving, as the study reports it.
            if moved < 1.0 || trace.peak_speed.unwrap_or(0.0) < did_not_move_speed(m) {
                let why = if trace.end == End::Stalled {
                    format!("no progress for {} s", m.stall_timeout_s)
                } else {
                    "ran out of time".to_owned()
                };
                Some((
                    FailureReason::DidNotMove,
                    format!(
                        "the robot did not get going ({why}; {:.2} m of the main cycle, at most {:.2} km/h)",
                        moved.max(0.0),
                        3.6 * trace.peak_speed.unwrap_or(0.0)
                    ),
                ))
            } else {
                Some((
                    FailureReason::TimeLimit,
                    format!(
                        "covered {moved:.1} of {} m before the time limit of {:.0} s",
                        m.cycle.distance_m, m.time_limit_s
                    ),
                ))
            }
        }
        End::NonFinite => Some((
            FailureReason::NonFiniteState,
            format!("the state became non-finite at t = {:.3} s", trace.t_last),
        )),
        End::OffGrid(e) => Some((FailureReason::LeftGroundGrid, e.clone())),
    }
}
