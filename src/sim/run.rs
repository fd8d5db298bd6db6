//! Running a scenario: the step loop with stop conditions, progress and cancellation, and the
//! metrics of MODEL §11.

use super::control::CycleReference;
use super::energy::{EnergyWindow, kwh_per_ha};
use super::engine::{self, Discrete, State, StepError, ix};
use super::model::Model;
use super::outcome::{ConstantSpeed, FailureReason, Outcome, Series};
use super::terrain::Terrain;
use super::validate::{ValidScenario, ValidationErrors};

pub use super::request::MODEL_VERSION;

/// How often the observer hears from a run, in steps.
const PROGRESS_EVERY: u64 = 1000;
/// Success threshold on the target speed (MODEL §11.3).
const TARGET_FRACTION: f64 = 0.98;
/// A run that never leaves the low-speed slip blend of MODEL §5 (below ≈ 2 km/h the "slip" the
/// traction control sees is a velocity difference, and a spinning wheel holds the robot at a
/// crawl) "did not move"; for targets below 4 km/h the bound is half the target.
fn did_not_move_speed(m: &Model) -> f64 {
    m.slip_blend_robot.min(0.5 * m.cycle.speed)
}

/// A progress report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    pub simulated_s: f64,
    /// Nominal simulated duration of the whole run.
    pub expected_s: f64,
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

/// Running means over the constant-speed section.
#[derive(Default, Clone)]
struct Averages {
    n: f64,
    sum: ConstantSpeed,
    /// Steps with traction control cutting a driven axle, and with a driven axle at full throttle.
    traction_limited: f64,
    saturated: f64,
}

impl Averages {
    fn add(&mut self, m: &Model, y: &State, d: &Discrete) {
        let s = &mut self.sum;
        let cmd = &d.held.commands;
        let (front, rear) = engine::axle_states(m, y, cmd);
        let last = m.row_count - 1;
        let tine_x: f64 = d.tine_fx[..m.row_count].iter().sum();
        let tine_z: f64 = d.tine_fz[..m.row_count].iter().sum();
        s.speed_kmh += 3.6 * y[ix::VX];
        s.slip_front += d.slip_front;
        s.slip_rear += d.slip_rear;
        s.draft_force_n += d.hook_x;
        s.tine_force_x_n -= tine_x;
        s.tine_force_z_n -= tine_z;
        s.tine_depth_front_m -= d.tine_tip_z[0];
        s.tine_depth_back_m -= d.tine_tip_z[last];
        s.rear_tire_bottom_z_m += d.rear_bottom_z;
        s.harrow_tire_bottom_z_m += d.harrow_bottom_z;
        s.front_axle_force_x_n += d.front.longitudinal();
        s.rear_axle_force_x_n += d.rear.longitudinal();
        s.motor_power_front_kw += front.motor_power_w / 1000.0;
        s.motor_power_rear_kw += rear.motor_power_w / 1000.0;
        s.motor_torque_front_nm += front.motor_torque_nm;
        s.motor_torque_rear_nm += rear.motor_torque_nm;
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

    fn mean(&self) -> Option<ConstantSpeed> {
        if self.n == 0.0 {
            return None;
        }
        let s = &self.sum;
        let n = self.n;
        let front = s.tine_depth_front_m / n;
        let back = s.tine_depth_back_m / n;
        Some(ConstantSpeed {
            speed_kmh: s.speed_kmh / n,
            slip_front: s.slip_front / n,
            slip_rear: s.slip_rear / n,
            draft_force_n: s.draft_force_n / n,
            tine_force_x_n: s.tine_force_x_n / n,
            tine_force_z_n: s.tine_force_z_n / n,
            tine_depth_front_m: front,
            tine_depth_back_m: back,
            tine_depth_m: 0.5 * (front + back),
            rear_tire_bottom_z_m: s.rear_tire_bottom_z_m / n,
            harrow_tire_bottom_z_m: s.harrow_tire_bottom_z_m / n,
            front_axle_force_x_n: s.front_axle_force_x_n / n,
            rear_axle_force_x_n: s.rear_axle_force_x_n / n,
            motor_power_front_kw: s.motor_power_front_kw / n,
            motor_power_rear_kw: s.motor_power_rear_kw / n,
            motor_torque_front_nm: s.motor_torque_front_nm / n,
            motor_torque_rear_nm: s.motor_torque_rear_nm / n,
        })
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
#[derive(Debug, Clone, PartialEq)]
pub struct Probe {
    pub time_to_target_s: Option<f64>,
    pub constant_speed: Option<ConstantSpeed>,
    /// Why the target was not reached, when that is decided (None if it was, or if the run was
    /// stopped before it could be decided).
    pub failure_reason: Option<FailureReason>,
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
    series: Option<Series>,
}

/// Runs a prepared model (MODEL §2.5–2.7) and evaluates it (§11).
pub fn run_model(m: &Model, observer: &mut dyn Observer) -> Result<Outcome, SimError> {
    let trace = run_loop(m, EarlyStop::default(), observer)?;
    Ok(evaluate(m, trace))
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
    let constant_speed = trace.averages.mean();
    let failure_reason = if decided { classify(m, &trace).0 } else { None };
    Probe {
        time_to_target_s,
        constant_speed,
        failure_reason,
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
    series: Option<Series>,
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
}

impl Runner {
    fn new(m: &Model) -> Self {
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
                let mut s = Series {
                    interval_s: every as f64 * m.h,
                    ..Default::default()
                };
                s.reserve((m.nominal_time_s / m.h) as usize / every as usize + 2);
                s
            }),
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
        }
    }

    /// Runs steps until a stop condition holds, or until step `pause_at` is about to be taken
    /// (then `Ok(None)`).
    fn run(
        &mut self,
        m: &Model,
        stop: EarlyStop,
        pause_at: Option<u64>,
        observer: &mut dyn Observer,
    ) -> Result<Option<End>, SimError> {
        let h = m.h;
        let v_max = m.cycle.speed;
        let steps_per_second = (1.0 / h).round().max(1.0) as u64;
        loop {
            if pause_at == Some(self.k) {
                return Ok(None);
            }
            let k = self.k;
            let t = k as f64 * h;
            let y = self.y;
            let d = match engine::discrete_step(m, t, &y, &mut self.terrain, &mut self.cycle) {
                Ok(d) => d,
                Err(StepError::OffGrid(e)) => return Ok(Some(End::OffGrid(e.to_string()))),
                Err(StepError::Singular) => return Ok(Some(End::NonFinite)),
            };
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
                        self.averages.add(m, &y, &d);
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
            if (stop.at_target && self.time_to_target.is_some())
                || (stop.at_deceleration && self.cycle.main.triggered())
                || stop
                    .after_constant_s
                    .is_some_and(|s| self.averages.n * h >= s)
                || self.out_of_reach
            {
                return Ok(Some(End::Early));
            }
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
            if k.is_multiple_of(PROGRESS_EVERY)
                && observer.progress(Progress {
                    simulated_s: t,
                    expected_s: m.nominal_time_s,
                }) == Flow::Cancel
            {
                return Err(SimError::Cancelled);
            }

            let next = engine::ode3(m, t, &y, &d.held);
            if next.iter().any(|v| !v.is_finite()) {
                return Ok(Some(End::NonFinite));
            }
            self.y = next;
            self.k += 1;
        }
    }

    fn trace(self, m: &Model, end: End) -> Trace {
        Trace {
            end,
            y: self.y,
            t_last: self.k as f64 * m.h,
            main_start: self.cycle.main_start(&m.cycle),
            baseline: self.baseline,
            distance: self.distance,
            averages: self.averages,
            time_to_target: self.time_to_target,
            peak_speed: self.peak_speed,
            series: self.series,
        }
    }
}

fn run_loop(m: &Model, stop: EarlyStop, observer: &mut dyn Observer) -> Result<Trace, SimError> {
    let mut r = Runner::new(m);
    let end = r
        .run(m, stop, None, observer)?
        .expect("runs until a stop condition");
    Ok(r.trace(m, end))
}

/// A run paused at the end of the settling phase (MODEL §2.6), to be resumed any number of
/// times. While the reference speed is zero the controller commands nothing as long as the robot
/// does not creep forward; then the settled state does not depend on the P gain, and one
/// settling serves every gain of a search.
#[derive(Clone)]
pub struct Settled {
    runner: Runner,
    /// The gain the settling ran with, if it acted (otherwise any gain may resume it).
    gain: Option<f64>,
}

impl Settled {
    /// Settles `m` (the first `cycle.settle_time_s` of the run).
    pub fn new(m: &Model, observer: &mut dyn Observer) -> Result<Option<Settled>, SimError> {
        let mut r = Runner::new(m);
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

    fn resume(
        &self,
        m: &Model,
        stop: EarlyStop,
        observer: &mut dyn Observer,
    ) -> Result<Trace, SimError> {
        let mut r = self.runner.clone();
        let end = r
            .run(m, stop, None, observer)?
            .expect("runs until a stop condition");
        Ok(r.trace(m, end))
    }
}

/// [`run_model`] from a settled state (identical numbers when `settled.fits(m)`).
pub fn run_settled(
    m: &Model,
    settled: &Settled,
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
    let trace = settled.resume(m, stop, observer)?;
    Ok(probe_of(m, stop, trace))
}

/// The outcome of a complete run (MODEL §11).
fn evaluate(m: &Model, trace: Trace) -> Outcome {
    let (reason, detail) = classify(m, &trace);
    let Trace {
        end,
        y,
        t_last,
        main_start,
        baseline,
        distance,
        averages,
        time_to_target,
        peak_speed,
        series,
    } = trace;
    let mut outcome = Outcome {
        success: false,
        failure_reason: None,
        failure_detail: None,
        wh_per_km: None,
        kwh_per_ha: None,
        ha_per_charge: None,
        time_to_target_s: time_to_target,
        cycle_duration_s: None,
        main_cycle_energy_wh: None,
        main_cycle_distance_m: None,
        regenerated_wh: 0.0,
        losses_wh_per_km: None,
        mechanical_energy_change_wh: None,
        energy_balance_residual: None,
        peak_speed_kmh: peak_speed.map(|v| 3.6 * v),
        constant_speed: averages.mean(),
        simulated_time_s: t_last,
        p_gain: m.p_gain,
        model_version: MODEL_VERSION.to_owned(),
        series,
    };
    let finite = !matches!(end, End::NonFinite);
    if let (Some((start, mech_start)), true, true) = (&baseline, finite, distance > 0.0) {
        let w = EnergyWindow::between(start, &y, *mech_start, engine::mechanical_energy(m, &y));
        let wh_per_km = 1000.0 * w.battery_wh / distance;
        let per_ha = kwh_per_ha(wh_per_km, m.working_width);
        outcome.wh_per_km = Some(wh_per_km);
        outcome.kwh_per_ha = Some(per_ha);
        outcome.ha_per_charge = Some(m.battery.energy_wh() / 1000.0 / per_ha);
        outcome.main_cycle_energy_wh = Some(w.battery_wh);
        outcome.main_cycle_distance_m = Some(distance);
        outcome.regenerated_wh = w.regenerated_wh;
        outcome.losses_wh_per_km = Some(w.losses_per_km(distance));
        outcome.mechanical_energy_change_wh = Some(w.mechanical_change_wh);
        outcome.energy_balance_residual = Some(w.residual());
        outcome.cycle_duration_s = main_start.map(|t_mc| t_last - t_mc);
    }
    outcome.success = reason.is_none();
    outcome.failure_reason = reason;
    outcome.failure_detail = detail;
    outcome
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
fn classify(m: &Model, trace: &Trace) -> (Option<FailureReason>, Option<String>) {
    let v_max = m.cycle.speed;
    let target = 3.6 * v_max;
    match &trace.end {
        End::Completed | End::Early if trace.time_to_target.is_some() => (None, None),
        End::Completed | End::Early if trace.peak_speed.unwrap_or(0.0) < did_not_move_speed(m) => (
            Some(FailureReason::DidNotMove),
            Some(format!(
                "the robot never got faster than {:.2} km/h",
                3.6 * trace.peak_speed.unwrap_or(0.0)
            )),
        ),
        End::Completed | End::Early => {
            let peak = 3.6 * trace.peak_speed.unwrap_or(0.0);
            let n = trace.averages.n.max(1.0);
            let detail = |what: &str| {
                Some(format!(
                    "reached at most {peak:.2} km/h of the {target:.2} km/h target: {what}"
                ))
            };
            if trace.averages.traction_limited >= trace.averages.saturated
                && trace.averages.traction_limited > 0.05 * n
            {
                (
                    Some(FailureReason::TractionLimited),
                    detail("traction control was cutting the drive torque"),
                )
            } else if trace.averages.saturated > 0.05 * n {
                (
                    Some(FailureReason::TorqueLimited),
                    detail("the motors were at their torque or power limit"),
                )
            } else {
                (
                    Some(FailureReason::GainTooLow),
                    detail(&format!(
                        "the P gain of {} leaves too large a speed error",
                        m.p_gain
                    )),
                )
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
                (
                    Some(FailureReason::DidNotMove),
                    Some(format!(
                        "the robot did not get going ({why}; {:.2} m of the main cycle, at most {:.2} km/h)",
                        moved.max(0.0),
                        3.6 * trace.peak_speed.unwrap_or(0.0)
                    )),
                )
            } else {
                (
                    Some(FailureReason::TimeLimit),
                    Some(format!(
                        "covered {moved:.1} of {} m before the time limit of {:.0} s",
                        m.cycle.distance_m, m.time_limit_s
                    )),
                )
            }
        }
        End::NonFinite => (
            Some(FailureReason::NonFiniteState),
            Some(format!(
                "the state became non-finite at t = {:.3} s",
                trace.t_last
            )),
        ),
        End::OffGrid(e) => (Some(FailureReason::LeftGroundGrid), Some(e.clone())),
    }
}
