//! The scenario: everything a run needs, in SI units with unit-suffixed names.
//!
//! These types are the public contract of tilth (the CLI and the API accept and return them as
//! they are). A scenario is usually written as presets plus overrides, see [`crate::sim::spec`];
//! [`Scenario::validate`] checks every field and returns errors that name it.

use serde::{Deserialize, Serialize};

use super::wheel_soil::Quadrature;

/// One complete, explicit scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub robot: Robot,
    pub soil: Soil,
    pub implement: Implement,
    pub cycle: Cycle,
    pub controller: Controller,
    pub numerics: Numerics,
    pub options: ModelOptions,
}

/// Which axles are driven.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Drive {
    /// Rear-wheel drive: one motor on the rear axle.
    #[serde(rename = "RWD")]
    Rwd,
    /// Front-wheel drive: one motor on the front axle.
    #[serde(rename = "FWD")]
    Fwd,
    /// All-wheel drive: one motor per axle.
    #[serde(rename = "AWD")]
    Awd,
}

impl std::fmt::Display for Drive {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Drive::Rwd => "RWD",
            Drive::Fwd => "FWD",
            Drive::Awd => "AWD",
        })
    }
}

impl Drive {
    pub fn drives_front(self) -> bool {
        matches!(self, Drive::Fwd | Drive::Awd)
    }
    pub fn drives_rear(self) -> bool {
        matches!(self, Drive::Rwd | Drive::Awd)
    }
}

/// The robot (MODEL §1.2–1.3, §1.6). Two identical wheels per axle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Robot {
    pub drive: Drive,
    pub mass_kg: f64,
    /// Static share of the robot weight on the front axle (the reference's `weight_bias`).
    pub front_weight_fraction: f64,
    pub wheelbase_m: f64,
    /// CoG height above the ground at nominal ride height.
    pub cog_height_m: f64,
    pub pitch_inertia_kg_m2: f64,
    pub wheel_radius_m: f64,
    pub wheel_width_m: f64,
    /// Rotating inertia of the front axle (both wheels, and the drive if driven).
    pub front_axle_inertia_kg_m2: f64,
    pub rear_axle_inertia_kg_m2: f64,
    /// Share of the braking force on the front axle (`brake_bias`).
    pub front_brake_fraction: f64,
    /// Maximum total braking force as a multiple of the robot weight (F_b,max = this · m·g).
    pub brake_force_per_weight: f64,
    /// Vertical damping, applied once per axle (MODEL §7.3, §12 D11).
    pub axle_damping_n_s_per_m: f64,
    pub hitch: Hitch,
    /// One motor; AWD has one such motor on each axle.
    pub motor: Motor,
    pub final_drive: FinalDrive,
    pub battery: Battery,
    pub auxiliary_power_w: f64,
}

/// Position of the hitch pin on the robot body at zero pitch (MODEL §1.6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hitch {
    pub behind_rear_axle_m: f64,
    pub below_cog_m: f64,
}

/// An electric motor with its inverter (MODEL §10.3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Motor {
    pub max_torque_nm: f64,
    pub max_power_kw: f64,
    pub max_speed_rad_s: f64,
    /// Measured maximum-torque curve; when absent, constant torque up to the base speed and
    /// constant power above it, from the three ratings.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torque_curve: Option<TorqueCurve>,
    /// Measured efficiency map; when absent, tilth's permanent-magnet motor + inverter loss
    /// model sized from the ratings (`sim::motor_loss`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub efficiency_map: Option<EfficiencyMap>,
}

/// Maximum motor torque against motor speed (the shape of `motor_torque_curve_*.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorqueCurve {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    pub speed_rad_s: Vec<f64>,
    pub max_torque_nm: Vec<f64>,
}

/// Motor + inverter efficiency, rows = speed, columns = torque (the shape of
/// `motor_efficiency_*.json`). Used for motoring and generating alike.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EfficiencyMap {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    pub speed_rad_s: Vec<f64>,
    pub torque_nm: Vec<f64>,
    pub efficiency: Vec<Vec<f64>>,
}

/// Fixed-ratio final drive between motor and axle (MODEL §10.4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FinalDrive {
    pub ratio: f64,
    pub efficiency: f64,
}

/// The traction battery (MODEL §10.5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Battery {
    pub capacity_ah: f64,
    /// Cells in series of tilth's NMC pack model (used when `table` is absent).
    pub cells_in_series: u32,
    pub initial_soc: f64,
    /// Measured open-circuit voltage and resistance tables; when absent, tilth's NMC pack model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table: Option<BatteryTable>,
}

/// Open-circuit voltage and internal resistance against state of discharge (the shape of
/// `battery_*.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BatteryTable {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// If given, must equal `battery.capacity_ah`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub capacity_ah: Option<f64>,
    /// Nominal voltage for the pack energy (hectares per charge); default: the mean open-circuit
    /// voltage over the table.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nominal_voltage_v: Option<f64>,
    /// Informational only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy_wh: Option<f64>,
    pub state_of_discharge: Vec<f64>,
    pub open_circuit_voltage_v: Vec<f64>,
    pub resistance_discharge_ohm: Vec<f64>,
    pub resistance_charge_ohm: Vec<f64>,
}

/// Soil parameters (MODEL §1.4, the paper's Tables 4 and 5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Soil {
    pub cohesion_pa: f64,
    /// Bekker–Reece cohesive modulus k_c (dimensionless).
    pub cohesive_modulus: f64,
    /// Bekker–Reece frictional modulus k_φ (dimensionless).
    pub frictional_modulus: f64,
    pub friction_angle_deg: f64,
    /// Shear deformation modulus k (Janosi–Hanamoto).
    pub shear_modulus_m: f64,
    /// Unit weight γ_s; the tine model uses the density γ_s/g.
    pub unit_weight_n_m3: f64,
    /// Soil–tine friction coefficient μ.
    pub tine_friction: f64,
    pub contact: ContactConstants,
    pub multipass: Multipass,
}

/// Tire–soil constants (Table 5 and the reference's `params2`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactConstants {
    pub c0: f64,
    pub c1: f64,
    pub n0: f64,
    pub n1: f64,
    pub exit_angle_deg: f64,
    pub theta_m_max_factor: f64,
    /// Width s_tol of the slip/skid blend.
    pub skid_blend_width: f64,
    pub skid_blend_exponent: f64,
}

/// Multipass constants k1, k2, k3 (MODEL §6.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Multipass {
    pub k1: f64,
    pub k2: f64,
    pub k3: f64,
}

/// The towed tine harrow (MODEL §1.3, §1.6, §8). Positions are measured from the hitch pin in
/// the harrow frame at zero harrow pitch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Implement {
    pub mass_kg: f64,
    /// Pitch inertia about the harrow CoG.
    pub pitch_inertia_kg_m2: f64,
    pub cog_behind_hitch_m: f64,
    pub cog_below_hitch_m: f64,
    /// Worked width, for kWh/ha.
    pub working_width_m: f64,
    pub wheel_radius_m: f64,
    pub wheel_width_m: f64,
    /// Axle inertia of both harrow wheels.
    pub wheel_inertia_kg_m2: f64,
    pub wheel_behind_hitch_m: f64,
    /// Vertical damping of both harrow wheels together (MODEL §8.2).
    pub wheel_damping_n_s_per_m: f64,
    pub tine_rows: Vec<TineRow>,
    /// Tines of each row that run in a wheel rut (MODEL §6.5).
    pub rut_tines_per_row: u32,
    pub tine_length_m: f64,
    pub tine_width_m: f64,
    pub tine_angle_deg: f64,
    /// Set depth of the tine tips below the ground when robot and harrow stand at nominal height.
    pub set_depth_m: f64,
    pub tine_vertical_damping_n_s_per_m: f64,
}

/// One row of tines.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TineRow {
    pub tines: u32,
    /// Horizontal distance from the hitch pin back to the tine tops.
    pub behind_hitch_m: f64,
}

/// The operation cycle (MODEL §2.6, §9.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cycle {
    /// Target (cruise) speed of the main cycle.
    pub speed_kmh: f64,
    /// Main-cycle distance after which the deceleration starts.
    pub distance_m: f64,
    pub acceleration_m_s2: f64,
    pub deceleration_m_s2: f64,
    /// Standstill at the start while robot and harrow sink to equilibrium.
    pub settle_time_s: f64,
    pub pre_cycle: PreCycle,
    /// Standstill between the end of the pre-cycle and the main cycle.
    pub main_cycle_delay_s: f64,
    /// Standstill after the main cycle, counted in its energy and duration.
    pub end_delay_s: f64,
    /// The run is stopped at this multiple of the nominal cycle time.
    pub time_limit_factor: f64,
}

/// The short pre-cycle that brings the rear wheels into the front ruts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PreCycle {
    pub speed_kmh: f64,
    pub distance_m: f64,
    pub acceleration_m_s2: f64,
    pub deceleration_m_s2: f64,
}

/// Speed controller, traction control and AWD split (MODEL §9.2–9.4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Controller {
    /// Proportional gain, control units (−1…1) per m/s of speed error.
    pub p_gain: f64,
    /// Traction-control slip limit of the front axle.
    pub slip_limit_front: f64,
    pub slip_limit_rear: f64,
    /// Skid limit of the braking branch (negative).
    pub skid_limit: f64,
    /// AWD rear-bias factor X_p of the torque split (1.5 in the reference script, 1.4 in the paper).
    pub awd_rear_bias: f64,
}

/// Numerical settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Numerics {
    /// Fixed integration step.
    pub time_step_s: f64,
    pub quadrature: Quadrature,
    /// Points per degree of contact arc of the trapezoid rule.
    pub trapezoid_points_per_degree: f64,
    pub ground_resolution_m: f64,
    /// Interval of the recorded time series; `null` records none.
    pub series_interval_s: Option<f64>,
    /// A run whose robot has not advanced 1 cm for this long while the reference speed is positive
    /// is stopped as stalled (a shortcut to the time limit of MODEL §2.7).
    pub stall_timeout_s: f64,
}

/// Model fidelity switches (MODEL §12). The defaults reproduce the reference model, except the
/// monotone traction-control factor (§9.3).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelOptions {
    pub tine_angle: TineAngle,
    pub second_pass: SecondPass,
    pub traction_control_factor: TractionControlFactor,
    pub pitch_moment_arms: PitchMomentArms,
}

/// MODEL §2.4 item 2 / §7.2: the robot's pitch acceleration within a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PitchMomentArms {
    /// Held at its t_k value like every other force (the simplification MODEL §2.4 allows). The
    /// hitch system of §8.3 is solved with this same value, so energy is conserved to round-off.
    Held,
    /// Moment arms follow the CoG through the step, as Simulink computes. The hitch system then
    /// sees a different pitch acceleration than the robot integrates, which leaks about
    /// 0.12 % of the battery energy per ms of time step.
    Continuous,
}

/// D5: the effective tine angle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TineAngle {
    /// arcsin of the tine slope, as the reference computes (27.8° for a 25° tine).
    Reference,
    /// The geometric angle δ₀ + θ_t.
    Corrected,
}

/// D7: where the second soil pass (the tine grid) is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SecondPass {
    /// At the front wheel's exit point, as the reference is wired.
    FrontWheel,
    /// At the rear wheel's exit point and height.
    RearWheel,
}

/// D8: the traction-control reduction factor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TractionControlFactor {
    /// clamp((2 s_lim − |s|)/s_lim, 0, 1)²: falls to 0 at twice the limit and stays there.
    Monotone,
    /// clamp(((2 s_lim − |s|)/s_lim)², 0, 1): re-opens above twice the limit.
    Reference,
}

/// A field that failed validation, with the reason.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, thiserror::Error)]
#[error("{field}: {reason}")]
pub struct FieldError {
    /// Dotted path of the field, e.g. `robot.mass_kg`.
    pub field: String,
    pub reason: String,
}

impl FieldError {
    pub fn new(field: impl Into<String>, reason: impl Into<String>) -> Self {
        FieldError {
            field: field.into(),
            reason: reason.into(),
        }
    }
}

/// Why a scenario was rejected: one entry per offending field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid scenario: {}", .errors.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("; "))]
pub struct ScenarioError {
    pub errors: Vec<FieldError>,
}

impl From<FieldError> for ScenarioError {
    fn from(e: FieldError) -> Self {
        ScenarioError { errors: vec![e] }
    }
}

/// Collects field errors.
#[derive(Default)]
struct Checker {
    errors: Vec<FieldError>,
}

impl Checker {
    fn fail(&mut self, field: &str, reason: String) {
        self.errors.push(FieldError::new(field, reason));
    }
    fn finite(&mut self, field: &str, v: f64) -> bool {
        if v.is_finite() {
            true
        } else {
            self.fail(field, format!("must be a finite number, got {v}"));
            false
        }
    }
    fn positive(&mut self, field: &str, v: f64) {
        if self.finite(field, v) && v <= 0.0 {
            self.fail(field, format!("must be greater than 0, got {v}"));
        }
    }
    fn non_negative(&mut self, field: &str, v: f64) {
        if self.finite(field, v) && v < 0.0 {
            self.fail(field, format!("must not be negative, got {v}"));
        }
    }
    fn within(&mut self, field: &str, v: f64, lo: f64, hi: f64) {
        if self.finite(field, v) && !(lo..=hi).contains(&v) {
            self.fail(field, format!("must be between {lo} and {hi}, got {v}"));
        }
    }
    fn breakpoints(&mut self, field: &str, v: &[f64]) {
        if v.len() < 2 {
            self.fail(
                field,
                format!("needs at least 2 breakpoints, got {}", v.len()),
            );
        } else if v.iter().any(|x| !x.is_finite()) {
            self.fail(field, "must contain finite numbers only".into());
        } else if v.windows(2).any(|w| w[1] <= w[0]) {
            self.fail(field, "breakpoints must be strictly increasing".into());
        } else if v[0] < 0.0 {
            self.fail(
                field,
                format!("breakpoints must not be negative, got {}", v[0]),
            );
        }
    }
    fn same_len(&mut self, field: &str, v: &[f64], n: usize, other: &str) {
        if v.len() != n {
            self.fail(field, format!("has {} values but {other} has {n}", v.len()));
        } else if v.iter().any(|x| !x.is_finite()) {
            self.fail(field, "must contain finite numbers only".into());
        }
    }
}

impl Scenario {
    /// Checks every field; returns all problems at once.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let mut c = Checker::default();
        self.robot.check(&mut c);
        self.soil.check(&mut c);
        self.implement.check(&mut c);
        self.cycle.check(&mut c);
        self.controller.check(&mut c);
        self.numerics.check(&mut c);
        if c.errors.is_empty() {
            Ok(())
        } else {
            Err(ScenarioError { errors: c.errors })
        }
    }
}

impl Robot {
    fn check(&self, c: &mut Checker) {
        c.positive("robot.mass_kg", self.mass_kg);
        c.within(
            "robot.front_weight_fraction",
            self.front_weight_fraction,
            0.0,
            1.0,
        );
        c.positive("robot.wheelbase_m", self.wheelbase_m);
        c.positive("robot.cog_height_m", self.cog_height_m);
        c.positive("robot.pitch_inertia_kg_m2", self.pitch_inertia_kg_m2);
        c.positive("robot.wheel_radius_m", self.wheel_radius_m);
        c.positive("robot.wheel_width_m", self.wheel_width_m);
        c.positive(
            "robot.front_axle_inertia_kg_m2",
            self.front_axle_inertia_kg_m2,
        );
        c.positive(
            "robot.rear_axle_inertia_kg_m2",
            self.rear_axle_inertia_kg_m2,
        );
        c.within(
            "robot.front_brake_fraction",
            self.front_brake_fraction,
            0.0,
            1.0,
        );
        c.non_negative("robot.brake_force_per_weight", self.brake_force_per_weight);
        c.non_negative("robot.axle_damping_n_s_per_m", self.axle_damping_n_s_per_m);
        c.non_negative(
            "robot.hitch.behind_rear_axle_m",
            self.hitch.behind_rear_axle_m,
        );
        c.finite("robot.hitch.below_cog_m", self.hitch.below_cog_m);
        if self.cog_height_m.is_finite() && self.hitch.below_cog_m >= self.cog_height_m {
            c.fail(
                "robot.hitch.below_cog_m",
                format!(
                    "puts the hitch at or below the ground (CoG height {} m)",
                    self.cog_height_m
                ),
            );
        }
        if self.wheel_radius_m.is_finite()
            && self.cog_height_m.is_finite()
            && self.wheel_radius_m >= self.cog_height_m + 1.0
        {
            c.fail(
                "robot.wheel_radius_m",
                "is implausibly large against robot.cog_height_m".into(),
            );
        }
        self.motor.check(c);
        c.positive("robot.final_drive.ratio", self.final_drive.ratio);
        if c.finite("robot.final_drive.efficiency", self.final_drive.efficiency)
            && !(self.final_drive.efficiency > 0.0 && self.final_drive.efficiency <= 1.0)
        {
            c.fail(
                "robot.final_drive.efficiency",
                format!("must be in (0, 1], got {}", self.final_drive.efficiency),
            );
        }
        self.battery.check(c);
        c.non_negative("robot.auxiliary_power_w", self.auxiliary_power_w);
    }
}

impl Motor {
    fn check(&self, c: &mut Checker) {
        c.positive("robot.motor.max_torque_nm", self.max_torque_nm);
        c.positive("robot.motor.max_power_kw", self.max_power_kw);
        c.positive("robot.motor.max_speed_rad_s", self.max_speed_rad_s);
        if self.max_torque_nm > 0.0
            && self.max_speed_rad_s > 0.0
            && self.max_power_kw * 1000.0 / self.max_torque_nm > self.max_speed_rad_s
        {
            c.fail(
                "robot.motor.max_power_kw",
                "base speed (power/torque) exceeds robot.motor.max_speed_rad_s".into(),
            );
        }
        if let Some(t) = &self.torque_curve {
            c.breakpoints("robot.motor.torque_curve.speed_rad_s", &t.speed_rad_s);
            c.same_len(
                "robot.motor.torque_curve.max_torque_nm",
                &t.max_torque_nm,
                t.speed_rad_s.len(),
                "speed_rad_s",
            );
            if t.max_torque_nm.iter().any(|&x| x < 0.0) {
                c.fail(
                    "robot.motor.torque_curve.max_torque_nm",
                    "must not be negative".into(),
                );
            }
        }
        if let Some(m) = &self.efficiency_map {
            c.breakpoints("robot.motor.efficiency_map.speed_rad_s", &m.speed_rad_s);
            c.breakpoints("robot.motor.efficiency_map.torque_nm", &m.torque_nm);
            if m.efficiency.len() != m.speed_rad_s.len() {
                c.fail(
                    "robot.motor.efficiency_map.efficiency",
                    format!(
                        "has {} rows but speed_rad_s has {}",
                        m.efficiency.len(),
                        m.speed_rad_s.len()
                    ),
                );
            }
            for (i, row) in m.efficiency.iter().enumerate() {
                let field = format!("robot.motor.efficiency_map.efficiency[{i}]");
                if row.len() != m.torque_nm.len() {
                    c.fail(
                        &field,
                        format!(
                            "has {} values but torque_nm has {}",
                            row.len(),
                            m.torque_nm.len()
                        ),
                    );
                } else if row.iter().any(|&e| !(e.is_finite() && e > 0.0 && e <= 1.0)) {
                    c.fail(&field, "efficiencies must be in (0, 1]".into());
                }
            }
        }
    }
}

impl Battery {
    fn check(&self, c: &mut Checker) {
        c.positive("robot.battery.capacity_ah", self.capacity_ah);
        if self.cells_in_series == 0 {
            c.fail("robot.battery.cells_in_series", "must be at least 1".into());
        }
        c.within("robot.battery.initial_soc", self.initial_soc, 0.0, 1.0);
        if let Some(t) = &self.table {
            let sod = &t.state_of_discharge;
            c.breakpoints("robot.battery.table.state_of_discharge", sod);
            if sod.first().is_some_and(|&x| x > 0.0) || sod.last().is_some_and(|&x| x < 1.0) {
                c.fail(
                    "robot.battery.table.state_of_discharge",
                    "must cover 0 to 1".into(),
                );
            }
            c.same_len(
                "robot.battery.table.open_circuit_voltage_v",
                &t.open_circuit_voltage_v,
                sod.len(),
                "state_of_discharge",
            );
            c.same_len(
                "robot.battery.table.resistance_discharge_ohm",
                &t.resistance_discharge_ohm,
                sod.len(),
                "state_of_discharge",
            );
            c.same_len(
                "robot.battery.table.resistance_charge_ohm",
                &t.resistance_charge_ohm,
                sod.len(),
                "state_of_discharge",
            );
            if t.open_circuit_voltage_v.iter().any(|&v| v <= 0.0) {
                c.fail(
                    "robot.battery.table.open_circuit_voltage_v",
                    "must be positive".into(),
                );
            }
            for (name, r) in [
                ("resistance_discharge_ohm", &t.resistance_discharge_ohm),
                ("resistance_charge_ohm", &t.resistance_charge_ohm),
            ] {
                if r.iter().any(|&v| v <= 0.0) {
                    c.fail(
                        &format!("robot.battery.table.{name}"),
                        "must be positive".into(),
                    );
                }
            }
            if let Some(cap) = t.capacity_ah
                && cap != self.capacity_ah
            {
                c.fail(
                    "robot.battery.table.capacity_ah",
                    format!(
                        "is {cap} but robot.battery.capacity_ah is {}",
                        self.capacity_ah
                    ),
                );
            }
            if let Some(v) = t.nominal_voltage_v {
                c.positive("robot.battery.table.nominal_voltage_v", v);
            }
        }
    }
}

impl Soil {
    fn check(&self, c: &mut Checker) {
        c.non_negative("soil.cohesion_pa", self.cohesion_pa);
        c.non_negative("soil.cohesive_modulus", self.cohesive_modulus);
        c.non_negative("soil.frictional_modulus", self.frictional_modulus);
        if c.finite("soil.friction_angle_deg", self.friction_angle_deg)
            && !(self.friction_angle_deg > 0.0 && self.friction_angle_deg < 89.0)
        {
            c.fail(
                "soil.friction_angle_deg",
                format!(
                    "must be between 0 and 89 degrees, got {}",
                    self.friction_angle_deg
                ),
            );
        }
        c.positive("soil.shear_modulus_m", self.shear_modulus_m);
        c.positive("soil.unit_weight_n_m3", self.unit_weight_n_m3);
        c.non_negative("soil.tine_friction", self.tine_friction);
        if self.cohesion_pa * self.cohesive_modulus
            + self.unit_weight_n_m3 * self.frictional_modulus
            <= 0.0
        {
            c.fail(
                "soil.frictional_modulus",
                "soil has no bearing stiffness (both moduli are zero)".into(),
            );
        }
        let k = &self.contact;
        c.non_negative("soil.contact.c0", k.c0);
        c.non_negative("soil.contact.c1", k.c1);
        c.positive("soil.contact.n0", k.n0);
        c.non_negative("soil.contact.n1", k.n1);
        c.within("soil.contact.exit_angle_deg", k.exit_angle_deg, -30.0, 0.0);
        c.within(
            "soil.contact.theta_m_max_factor",
            k.theta_m_max_factor,
            0.0,
            0.99,
        );
        c.positive("soil.contact.skid_blend_width", k.skid_blend_width);
        c.positive("soil.contact.skid_blend_exponent", k.skid_blend_exponent);
        c.positive("soil.multipass.k1", self.multipass.k1);
        c.within("soil.multipass.k2", self.multipass.k2, 0.0, 0.5);
        c.within("soil.multipass.k3", self.multipass.k3, 0.0, 0.2);
    }
}

impl Implement {
    fn check(&self, c: &mut Checker) {
        c.positive("implement.mass_kg", self.mass_kg);
        c.positive("implement.pitch_inertia_kg_m2", self.pitch_inertia_kg_m2);
        c.positive("implement.cog_behind_hitch_m", self.cog_behind_hitch_m);
        c.finite("implement.cog_below_hitch_m", self.cog_below_hitch_m);
        c.positive("implement.working_width_m", self.working_width_m);
        c.positive("implement.wheel_radius_m", self.wheel_radius_m);
        c.positive("implement.wheel_width_m", self.wheel_width_m);
        c.positive("implement.wheel_inertia_kg_m2", self.wheel_inertia_kg_m2);
        c.positive("implement.wheel_behind_hitch_m", self.wheel_behind_hitch_m);
        c.non_negative(
            "implement.wheel_damping_n_s_per_m",
            self.wheel_damping_n_s_per_m,
        );
        if self.tine_rows.is_empty() || self.tine_rows.len() > 8 {
            c.fail(
                "implement.tine_rows",
                format!("must have 1 to 8 rows, got {}", self.tine_rows.len()),
            );
        }
        for (i, row) in self.tine_rows.iter().enumerate() {
            if row.tines == 0 {
                c.fail(
                    &format!("implement.tine_rows[{i}].tines"),
                    "must be at least 1".into(),
                );
            } else if self.rut_tines_per_row > row.tines {
                c.fail(
                    "implement.rut_tines_per_row",
                    format!("exceeds the {} tines of row {i}", row.tines),
                );
            }
            c.positive(
                &format!("implement.tine_rows[{i}].behind_hitch_m"),
                row.behind_hitch_m,
            );
        }
        c.positive("implement.tine_length_m", self.tine_length_m);
        c.positive("implement.tine_width_m", self.tine_width_m);
        if c.finite("implement.tine_angle_deg", self.tine_angle_deg)
            && !(self.tine_angle_deg > 0.0 && self.tine_angle_deg < 40.0)
        {
            // The reference angle is arcsin(tan δ₀), defined only below 45°; keep a margin for pitch.
            c.fail(
                "implement.tine_angle_deg",
                format!(
                    "must be between 0 and 40 degrees, got {}",
                    self.tine_angle_deg
                ),
            );
        }
        c.within("implement.set_depth_m", self.set_depth_m, -0.2, 0.5);
        c.non_negative(
            "implement.tine_vertical_damping_n_s_per_m",
            self.tine_vertical_damping_n_s_per_m,
        );
    }
}

impl Cycle {
    fn check(&self, c: &mut Checker) {
        c.within("cycle.speed_kmh", self.speed_kmh, 0.1, 25.0);
        c.within("cycle.distance_m", self.distance_m, 1.0, 5000.0);
        c.positive("cycle.acceleration_m_s2", self.acceleration_m_s2);
        c.positive("cycle.deceleration_m_s2", self.deceleration_m_s2);
        c.within("cycle.settle_time_s", self.settle_time_s, 0.0, 600.0);
        c.within(
            "cycle.pre_cycle.speed_kmh",
            self.pre_cycle.speed_kmh,
            0.1,
            25.0,
        );
        c.positive(
            "cycle.pre_cycle.acceleration_m_s2",
            self.pre_cycle.acceleration_m_s2,
        );
        c.positive(
            "cycle.pre_cycle.deceleration_m_s2",
            self.pre_cycle.deceleration_m_s2,
        );
        let v = self.pre_cycle.speed_kmh / 3.6;
        let min_distance = 0.5 * v * v / self.pre_cycle.acceleration_m_s2
            + 0.5 * v * v / self.pre_cycle.deceleration_m_s2;
        if c.finite("cycle.pre_cycle.distance_m", self.pre_cycle.distance_m)
            && !(self.pre_cycle.distance_m >= min_distance && self.pre_cycle.distance_m <= 100.0)
        {
            c.fail("cycle.pre_cycle.distance_m", format!("must be between {min_distance:.3} m (to reach the pre-cycle speed and stop) and 100 m, got {}", self.pre_cycle.distance_m));
        }
        c.within(
            "cycle.main_cycle_delay_s",
            self.main_cycle_delay_s,
            0.0,
            600.0,
        );
        c.within("cycle.end_delay_s", self.end_delay_s, 0.0, 600.0);
        c.within(
            "cycle.time_limit_factor",
            self.time_limit_factor,
            1.0,
            100.0,
        );
    }
}

impl Controller {
    fn check(&self, c: &mut Checker) {
        c.within("controller.p_gain", self.p_gain, 1e-3, 1000.0);
        c.within(
            "controller.slip_limit_front",
            self.slip_limit_front,
            1e-3,
            5.0,
        );
        c.within(
            "controller.slip_limit_rear",
            self.slip_limit_rear,
            1e-3,
            5.0,
        );
        c.within("controller.skid_limit", self.skid_limit, -1.0, -1e-3);
        c.within("controller.awd_rear_bias", self.awd_rear_bias, 1.0, 2.0);
    }
}

impl Numerics {
    fn check(&self, c: &mut Checker) {
        c.within("numerics.time_step_s", self.time_step_s, 1e-5, 0.01);
        if self.time_step_s == 0.0 {
            // within() already names the range; repeat the plain reason for the common mistake.
            c.fail("numerics.time_step_s", "must not be zero".into());
        }
        c.within(
            "numerics.trapezoid_points_per_degree",
            self.trapezoid_points_per_degree,
            0.25,
            50.0,
        );
        c.within("numerics.stall_timeout_s", self.stall_timeout_s, 1.0, 1e5);
        c.within(
            "numerics.ground_resolution_m",
            self.ground_resolution_m,
            1e-3,
            0.1,
        );
        if let Some(dt) = self.series_interval_s
            && c.finite("numerics.series_interval_s", dt)
            && !(dt >= self.time_step_s && dt <= 60.0)
        {
            c.fail(
                "numerics.series_interval_s",
                format!(
                    "must be between the time step ({} s) and 60 s, got {dt}",
                    self.time_step_s
                ),
            );
        }
    }
}
