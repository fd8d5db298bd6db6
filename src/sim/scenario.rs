//! The scenario: everything a run needs, in SI units with unit-suffixed names.
//!
//! These types are the public contract of tilth: the CLI and the API accept and return them as
//! they are, and their JSON Schema is generated from them (`sim::schema`). Users usually write a
//! [`crate::sim::spec::ScenarioSpec`] (presets plus patches); resolving it gives a `Scenario`,
//! and [`Scenario::validate`] (in `sim::validate`) is the only way to the [`ValidScenario`] the
//! core runs.
//!
//! Sign convention of every input: x points forward along the travel direction, z points up;
//! positions on a body are measured in that body's frame at zero pitch.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::model::{GRID_MARGIN_M, MAX_TINE_ROWS, START_X_M};
use super::patch::part;
use super::presets::{CyclePreset, ImplementPreset, RobotPreset, SoilPreset};
use super::validate::{Bound, Checker, Code, ValidScenario};
use super::wheel_soil::Quadrature;

/// Caps that keep one request from exhausting the service.
pub mod caps {
    /// Most integration steps one run may take (time limit / time step): about 20–40 s of
    /// compute on one core.
    pub const MAX_STEPS: f64 = 20_000_000.0;
    /// Most cells of the 1-D ground grid (cycle length / ground resolution).
    pub const MAX_GROUND_CELLS: f64 = 1_000_000.0;
    /// Most samples of a recorded time series (time limit / series interval).
    pub const MAX_SERIES_SAMPLES: f64 = 200_000.0;
}

/// One complete, explicit scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Drive {
    /// Rear-wheel drive: one motor on the rear axle.
    Rwd,
    /// Front-wheel drive: one motor on the front axle.
    Fwd,
    /// All-wheel drive: one motor per axle.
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
    /// Motors of this layout. A measured table of one AWD motor (the shape of the public
    /// reference tables) describes half the drive of a single-motor layout, whose one motor has
    /// twice the torque (MODEL §10.1).
    pub fn awd_table_torque_scale(self) -> f64 {
        if self == Drive::Awd { 1.0 } else { 2.0 }
    }
}

part! {
    /// The robot (MODEL §1.2–1.3, §1.6). Two identical wheels per axle.
    pub struct Robot / RobotPatch {
        preset: RobotPreset;
        values {
            drive: Drive,
            mass_kg: f64,
            /// Static share of the robot weight on the front axle (the reference's `weight_bias`), 0–1.
            front_weight_fraction: f64,
            wheelbase_m: f64,
            /// CoG height above the ground at nominal ride height.
            cog_height_m: f64,
            pitch_inertia_kg_m2: f64,
            wheel_radius_m: f64,
            wheel_width_m: f64,
            /// Rotating inertia of the front axle (both wheels, and the drive if driven).
            front_axle_inertia_kg_m2: f64,
            rear_axle_inertia_kg_m2: f64,
            /// Share of the braking force on the front axle (`brake_bias`), 0–1.
            front_brake_fraction: f64,
            /// Maximum total braking force as a multiple of the robot weight (F_b,max = this · m·g).
            brake_force_per_weight: f64,
            /// Vertical damping, applied once per axle (MODEL §7.3, §12 D11).
            axle_damping_n_s_per_m: f64,
            /// Constant electrical load of the robot's auxiliaries (computer, sensors).
            auxiliary_power_w: f64,
        }
        nested {
            hitch: Hitch => HitchPatch,
            /// One motor; AWD has one such motor on each axle.
            motor: Motor => MotorPatch,
            final_drive: FinalDrive => FinalDrivePatch,
            battery: Battery => BatteryPatch,
        }
        optional {}
    }
}

part! {
    /// Position of the hitch pin on the robot body at zero pitch (MODEL §1.6).
    pub struct Hitch / HitchPatch {
        values {
            /// Horizontal distance behind the rear axle.
            behind_rear_axle_m: f64,
            /// Vertical distance below the robot's CoG.
            below_cog_m: f64,
        }
        nested {}
        optional {}
    }
}

part! {
    /// An electric motor with its inverter (MODEL §10.3).
    pub struct Motor / MotorPatch {
        values {
            max_torque_nm: f64,
            max_power_w: f64,
            max_speed_rad_s: f64,
        }
        nested {}
        optional {
            /// Measured maximum-torque curve; when absent, constant torque up to the base speed
            /// and constant power above it, from the three ratings.
            torque_curve: TorqueCurve,
            /// Measured efficiency map; when absent, tilth's permanent-magnet motor + inverter
            /// loss model sized from the ratings (`sim::motor_loss`).
            efficiency_map: EfficiencyMap,
        }
    }
}

/// Maximum motor torque against motor speed (the shape of `motor_torque_curve_*.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TorqueCurve {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    pub speed_rad_s: Vec<f64>,
    pub max_torque_nm: Vec<f64>,
}

/// Motor + inverter efficiency, rows = speed, columns = torque (the shape of
/// `motor_efficiency_*.json`). Used for motoring and generating alike.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct EfficiencyMap {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    pub speed_rad_s: Vec<f64>,
    pub torque_nm: Vec<f64>,
    /// `efficiency[i][j]` at `speed_rad_s[i]` and `torque_nm[j]`, each in (0, 1].
    pub efficiency: Vec<Vec<f64>>,
}

impl TorqueCurve {
    /// The curve of one AWD motor scaled to the motor of `drive` (MODEL §10.1).
    pub fn for_layout(mut self, drive: Drive) -> Self {
        let k = drive.awd_table_torque_scale();
        self.max_torque_nm.iter_mut().for_each(|t| *t *= k);
        self
    }
}

impl EfficiencyMap {
    /// The map of one AWD motor stretched to the motor of `drive` (MODEL §10.1).
    pub fn for_layout(mut self, drive: Drive) -> Self {
        let k = drive.awd_table_torque_scale();
        self.torque_nm.iter_mut().for_each(|t| *t *= k);
        self
    }
}

part! {
    /// Fixed-ratio final drive between motor and axle (MODEL §10.4).
    pub struct FinalDrive / FinalDrivePatch {
        values {
            /// Motor speed / axle speed.
            ratio: f64,
            /// Mechanical efficiency, (0, 1].
            efficiency: f64,
        }
        nested {}
        optional {}
    }
}

part! {
    /// The traction battery (MODEL §10.5).
    pub struct Battery / BatteryPatch {
        values {
            capacity_ah: f64,
            /// Cells in series of tilth's NMC pack model (used when `table` is absent).
            cells_in_series: u32,
            /// State of charge at the start of the run, 0–1.
            initial_state_of_charge: f64,
        }
        nested {}
        optional {
            /// Measured open-circuit voltage and resistance tables; when absent, tilth's NMC
            /// pack model.
            table: BatteryTable,
        }
    }
}

/// Open-circuit voltage and internal resistance against state of discharge (the shape of
/// `battery_*.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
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
    /// Breakpoints, 0 (full) to 1 (empty).
    pub state_of_discharge: Vec<f64>,
    pub open_circuit_voltage_v: Vec<f64>,
    pub resistance_discharge_ohm: Vec<f64>,
    pub resistance_charge_ohm: Vec<f64>,
}

part! {
    /// Soil parameters (MODEL §1.4, the paper's Tables 4 and 5).
    pub struct Soil / SoilPatch {
        preset: SoilPreset;
        values {
            /// Cohesion c.
            cohesion_pa: f64,
            /// Cohesive modulus k_c of Reece's pressure–sinkage law (dimensionless).
            cohesive_modulus_k_c: f64,
            /// Frictional modulus k_φ of Reece's pressure–sinkage law (dimensionless).
            frictional_modulus_k_phi: f64,
            /// Internal friction angle φ.
            friction_angle_deg: f64,
            /// Shear deformation modulus k of Janosi–Hanamoto.
            shear_deformation_modulus_m: f64,
            /// Unit weight γ_s; the tine model uses the density γ_s/g.
            unit_weight_n_per_m3: f64,
            /// Soil–tine friction coefficient μ (dimensionless).
            tine_friction_coefficient: f64,
        }
        nested {
            contact: ContactConstants => ContactConstantsPatch,
            multipass: Multipass => MultipassPatch,
        }
        optional {}
    }
}

part! {
    /// Tire–soil constants (MODEL §4.5–4.6, the paper's Table 5), all dimensionless but the angle.
    pub struct ContactConstants / ContactConstantsPatch {
        values {
            /// c₀ of the maximum-stress angle θ_m = (c₀ + c₁|s|)·θ_e.
            max_stress_angle_c0: f64,
            /// c₁ of the maximum-stress angle θ_m = (c₀ + c₁|s|)·θ_e.
            max_stress_angle_c1: f64,
            /// Cap on the coefficient c₀ + c₁|s| (0.9 in the reference).
            max_stress_angle_cap: f64,
            /// n₀ of the sinkage exponent n = n₀ + n₁|s|.
            sinkage_exponent_n0: f64,
            /// n₁ of the sinkage exponent n = n₀ + n₁|s|.
            sinkage_exponent_n1: f64,
            /// Exit angle θ_r of the contact.
            exit_angle_deg: f64,
            /// Width s_tol (in slip) of the slip/skid blend.
            skid_blend_width: f64,
            skid_blend_exponent: f64,
        }
        nested {}
        optional {}
    }
}

part! {
    /// Multipass constants (MODEL §6.2): the rut's compaction factor Φ = (1 − e^(−|s|/k₁))·k₂
    /// plus k₃ per pass.
    pub struct Multipass / MultipassPatch {
        values {
            /// k₁: slip scale of the compaction factor (dimensionless).
            slip_scale_k1: f64,
            /// k₂: compaction at large slip (dimensionless).
            compaction_k2: f64,
            /// k₃: compaction added per pass (dimensionless).
            pass_increment_k3: f64,
        }
        nested {}
        optional {}
    }
}

part! {
    /// The towed tine harrow (MODEL §1.3, §1.6, §8). Positions are measured from the hitch pin
    /// in the harrow frame at zero harrow pitch.
    pub struct Implement / ImplementPatch {
        preset: ImplementPreset;
        values {
            mass_kg: f64,
            /// Pitch inertia about the harrow CoG.
            pitch_inertia_kg_m2: f64,
            cog_behind_hitch_m: f64,
            cog_below_hitch_m: f64,
            /// Worked width, for kWh/ha.
            working_width_m: f64,
            wheel_radius_m: f64,
            wheel_width_m: f64,
            /// Axle inertia of both harrow wheels.
            wheel_inertia_kg_m2: f64,
            wheel_behind_hitch_m: f64,
            /// Vertical damping of both harrow wheels together (MODEL §8.2).
            wheel_damping_n_s_per_m: f64,
            /// The tine rows, front to back (1 to 8).
            tine_rows: Vec<TineRow>,
            /// Tines of each row that run in a wheel rut (MODEL §6.5).
            rut_tines_per_row: u32,
            tine_length_m: f64,
            tine_width_m: f64,
            /// Rake angle δ₀ of the tines from the vertical.
            tine_angle_deg: f64,
            /// Depth of the tine tips below the ground when robot and harrow stand at nominal
            /// height (the robot's and harrow's sinkage add to it in the field).
            set_depth_m: f64,
            tine_vertical_damping_n_s_per_m: f64,
            /// `working` (the tines in the soil at `set_depth_m`) or `raised` (transport: the
            /// tines lifted out of the soil, no tine forces, the harrow rolling on its wheels).
            mode: ImplementMode,
        }
        nested {}
        optional {}
    }
}

/// Whether the implement works the soil or is carried in transport.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum ImplementMode {
    /// The tines in the soil (MODEL §8.5–8.6).
    Working,
    /// The tines lifted clear of the soil: no tine forces and a tine depth of 0; the harrow
    /// still rolls on its wheels and carries its own weight (turns, depot trips).
    Raised,
}

/// One row of tines.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TineRow {
    pub tines: u32,
    /// Horizontal distance from the hitch pin back to the tine tops.
    pub behind_hitch_m: f64,
}

part! {
    /// The operation cycle (MODEL §2.6, §9.1).
    pub struct Cycle / CyclePatch {
        preset: CyclePreset;
        values {
            /// Target (cruise) speed of the main cycle.
            speed_kmh: f64,
            /// Main-cycle distance after which the deceleration starts.
            distance_m: f64,
            acceleration_m_s2: f64,
            deceleration_m_s2: f64,
            /// Standstill at the start while robot and harrow sink to equilibrium.
            settle_time_s: f64,
            /// Standstill between the end of the pre-cycle and the main cycle.
            main_cycle_delay_s: f64,
            /// Standstill after the main cycle, counted in its energy and duration.
            end_delay_s: f64,
            /// The run is stopped at this multiple of the nominal cycle time (dimensionless).
            time_limit_factor: f64,
        }
        nested {
            /// The short pre-cycle that brings the rear wheels into the front ruts.
            pre_cycle: PreCycle => PreCyclePatch,
        }
        optional {}
    }
}

part! {
    /// The short pre-cycle that brings the rear wheels into the front ruts.
    pub struct PreCycle / PreCyclePatch {
        values {
            speed_kmh: f64,
            distance_m: f64,
            acceleration_m_s2: f64,
            deceleration_m_s2: f64,
        }
        nested {}
        optional {}
    }
}

part! {
    /// Speed controller, traction control and AWD split (MODEL §9.2–9.4).
    pub struct Controller / ControllerPatch {
        values {
            /// Proportional gain: control units (−1…1) per m/s of speed error, i.e. s/m. The
            /// request's `p_gain` chooses it (a number, or "auto" for the lowest that succeeds).
            p_gain: f64,
            /// Traction-control slip limit of the front axle (dimensionless slip).
            slip_limit_front: f64,
            /// Traction-control slip limit of the rear axle (dimensionless slip).
            slip_limit_rear: f64,
            /// Skid limit of the braking branch (negative slip).
            skid_limit: f64,
            /// AWD rear-bias factor X_p of the torque split (1.5 in the reference script, 1.4 in
            /// the paper).
            awd_rear_bias: f64,
        }
        nested {}
        optional {}
    }
}

part! {
    /// Numerical settings.
    pub struct Numerics / NumericsPatch {
        values {
            /// Fixed integration step.
            time_step_s: f64,
            /// Contact quadrature rule.
            quadrature: Quadrature,
            /// Points per degree of contact arc of the trapezoid rule.
            trapezoid_points_per_degree: f64,
            /// Cell size of the 1-D ground grid.
            ground_resolution_m: f64,
            /// A run whose robot has not advanced 1 cm for this long while the reference speed is
            /// positive is stopped as stalled (a shortcut to the time limit of MODEL §2.7).
            stall_timeout_s: f64,
        }
        nested {}
        optional {}
    }
}

part! {
    /// Model fidelity switches (MODEL §12). The defaults reproduce the reference model, except
    /// the monotone traction-control factor (§9.3).
    pub struct ModelOptions / ModelOptionsPatch {
        values {
            tine_angle: TineAngle,
            second_pass: SecondPass,
            traction_control_factor: TractionControlFactor,
            pitch_moment_arms: PitchMomentArms,
        }
        nested {}
        optional {}
    }
}

/// MODEL §2.4 item 2 / §7.2: the robot's pitch acceleration within a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum TineAngle {
    /// arcsin of the tine slope, as the reference computes (27.8° for a 25° tine).
    Reference,
    /// The geometric angle δ₀ + θ_t.
    Corrected,
}

/// D7: where the second soil pass (the tine grid) is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum SecondPass {
    /// At the front wheel's exit point, as the reference is wired.
    FrontWheel,
    /// At the rear wheel's exit point and height.
    RearWheel,
}

/// D8: the traction-control reduction factor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum TractionControlFactor {
    /// clamp((2 s_lim − |s|)/s_lim, 0, 1)²: falls to 0 at twice the limit and stays there.
    Monotone,
    /// clamp(((2 s_lim − |s|)/s_lim)², 0, 1): re-opens above twice the limit.
    Reference,
}

/// Ranges of the scenario's numbers (the JSON Schema carries the same ones, see `sim::schema`).
const FRACTION_OPEN: Bound = Bound {
    minimum: 0.0,
    maximum: 1.0,
    exclusive_minimum: true,
    exclusive_maximum: true,
};
const FRACTION: Bound = Bound::closed(0.0, 1.0);
const EFFICIENCY: Bound = Bound {
    minimum: 0.0,
    maximum: 1.0,
    exclusive_minimum: true,
    exclusive_maximum: false,
};
/// Positive, finite and no larger than any table of a real machine needs.
const TABLE_VALUE: Bound = Bound::positive(1e6);

impl Cycle {
    /// Nominal duration of the whole run: settling, pre-cycle, delays and the main cycle at the
    /// reference profile (MODEL §2.6).
    pub fn nominal_time_s(&self) -> f64 {
        let pre = &self.pre_cycle;
        let pre_speed = pre.speed_kmh / 3.6;
        let pre_accel_time = pre_speed / pre.acceleration_m_s2;
        let pre_decel_time = pre_speed / pre.deceleration_m_s2;
        let pre_accel_dist = 0.5 * pre.acceleration_m_s2 * pre_accel_time.powi(2);
        let pre_decel_dist = 0.5 * pre.deceleration_m_s2 * pre_decel_time.powi(2);
        let pre_cruise_time = (pre.distance_m - pre_accel_dist - pre_decel_dist) / pre_speed;
        let speed = self.speed_kmh / 3.6;
        let accel_time = speed / self.acceleration_m_s2;
        let decel_time = speed / self.deceleration_m_s2;
        let accel_dist = 0.5 * self.acceleration_m_s2 * accel_time.powi(2);
        self.settle_time_s
            + pre_accel_time
            + pre_cruise_time
            + pre_decel_time
            + self.main_cycle_delay_s
            + accel_time
            + (self.distance_m - accel_dist).max(0.0) / speed
            + decel_time
            + self.end_delay_s
    }

    /// The longest the run may take (MODEL §2.7).
    pub fn time_limit_s(&self) -> f64 {
        self.time_limit_factor * self.nominal_time_s()
    }

    /// Length of ground the run may cover: start offset, pre-cycle, main cycle and its
    /// deceleration, and a margin (MODEL §6.1).
    pub fn ground_length_m(&self) -> f64 {
        let speed = self.speed_kmh / 3.6;
        let decel_time = speed / self.deceleration_m_s2;
        let decel_dist = 0.5 * self.deceleration_m_s2 * decel_time.powi(2);
        START_X_M + self.pre_cycle.distance_m + self.distance_m + decel_dist + GRID_MARGIN_M
    }
}

impl Scenario {
    pub(crate) fn check(&self, c: &mut Checker) {
        let before = c.errors.len();
        self.robot.check(c, "/robot");
        self.soil.check(c, "/soil");
        self.implement.check(c, "/implement");
        self.cycle.check(c, "/cycle");
        self.controller.check(c, "/controller");
        self.numerics.check(c, "/numerics");
        if c.errors.len() > before {
            return;
        }
        // Caps: only meaningful once every part is valid.
        let steps = self.cycle.time_limit_s() / self.numerics.time_step_s;
        if steps > caps::MAX_STEPS {
            c.fail(
                "/numerics/time_step_s",
                Code::TooLarge,
                format!(
                    "the run could take {steps:.0} steps (a time limit of {:.0} s from the cycle's distance_m, speed_kmh, acceleration_m_s2, delays and time_limit_factor, over a time_step_s of {} s); at most {:.0} are allowed: use a larger step, a shorter cycle or a higher speed",
                    self.cycle.time_limit_s(),
                    self.numerics.time_step_s,
                    caps::MAX_STEPS
                ),
            );
        }
        let cells = self.cycle.ground_length_m() / self.numerics.ground_resolution_m;
        if cells > caps::MAX_GROUND_CELLS {
            c.fail(
                "/numerics/ground_resolution_m",
                Code::TooLarge,
                format!(
                    "the ground grid would have {cells:.0} cells ({:.0} m of ground from the cycle's distance_m, pre_cycle distance_m and speed_kmh, at a ground_resolution_m of {} m); at most {:.0} are allowed",
                    self.cycle.ground_length_m(),
                    self.numerics.ground_resolution_m,
                    caps::MAX_GROUND_CELLS
                ),
            );
        }
    }
}

impl Robot {
    pub(crate) fn check(&self, c: &mut Checker, p: &str) {
        c.ranges(
            &p,
            &[
                ("mass_kg", self.mass_kg, Bound::positive(20_000.0)),
                (
                    "front_weight_fraction",
                    self.front_weight_fraction,
                    FRACTION_OPEN,
                ),
                ("wheelbase_m", self.wheelbase_m, Bound::positive(10.0)),
            ],
        );
        let cog = c.range(
            format!("{p}/cog_height_m"),
            self.cog_height_m,
            Bound::positive(5.0),
        );
        c.range(
            format!("{p}/pitch_inertia_kg_m2"),
            self.pitch_inertia_kg_m2,
            Bound::positive(1e5),
        );
        let radius = c.range(
            format!("{p}/wheel_radius_m"),
            self.wheel_radius_m,
            Bound::positive(2.0),
        );
        c.ranges(
            &p,
            &[
                ("wheel_width_m", self.wheel_width_m, Bound::positive(2.0)),
                (
                    "front_axle_inertia_kg_m2",
                    self.front_axle_inertia_kg_m2,
                    Bound::positive(1e3),
                ),
                (
                    "rear_axle_inertia_kg_m2",
                    self.rear_axle_inertia_kg_m2,
                    Bound::positive(1e3),
                ),
                ("front_brake_fraction", self.front_brake_fraction, FRACTION),
                (
                    "brake_force_per_weight",
                    self.brake_force_per_weight,
                    Bound::up_to(5.0),
                ),
                (
                    "axle_damping_n_s_per_m",
                    self.axle_damping_n_s_per_m,
                    Bound::up_to(1e6),
                ),
                (
                    "auxiliary_power_w",
                    self.auxiliary_power_w,
                    Bound::up_to(1e5),
                ),
            ],
        );
        c.range(
            format!("{p}/hitch/behind_rear_axle_m"),
            self.hitch.behind_rear_axle_m,
            Bound::up_to(5.0),
        );
        let below = c.range(
            format!("{p}/hitch/below_cog_m"),
            self.hitch.below_cog_m,
            Bound::closed(-5.0, 5.0),
        );
        if cog && below && self.hitch.below_cog_m >= self.cog_height_m {
            c.fail(
                format!("{p}/hitch/below_cog_m"),
                Code::Inconsistent,
                format!(
                    "puts the hitch at or below the ground ({p}/cog_height_m is {} m)",
                    self.cog_height_m
                ),
            );
        }
        if cog && radius && self.wheel_radius_m >= self.cog_height_m + 1.0 {
            c.fail(
                format!("{p}/wheel_radius_m"),
                Code::Inconsistent,
                format!("is implausibly large against {p}/cog_height_m"),
            );
        }
        self.motor.check(c, &format!("{p}/motor"));
        c.range(
            format!("{p}/final_drive/ratio"),
            self.final_drive.ratio,
            Bound::positive(1000.0),
        );
        c.range(
            format!("{p}/final_drive/efficiency"),
            self.final_drive.efficiency,
            EFFICIENCY,
        );
        self.battery.check(c, &format!("{p}/battery"));
    }
}

impl Motor {
    pub(crate) fn check(&self, c: &mut Checker, p: &str) {
        let torque = c.range(
            format!("{p}/max_torque_nm"),
            self.max_torque_nm,
            Bound::positive(1e4),
        );
        let power = c.range(
            format!("{p}/max_power_w"),
            self.max_power_w,
            Bound::positive(1e6),
        );
        let speed = c.range(
            format!("{p}/max_speed_rad_s"),
            self.max_speed_rad_s,
            Bound::positive(5000.0),
        );
        if torque && power && speed && self.max_power_w / self.max_torque_nm > self.max_speed_rad_s
        {
            c.fail(
                format!("{p}/max_power_w"),
                Code::Inconsistent,
                format!(
                    "gives a base speed (max_power_w / max_torque_nm) above {p}/max_speed_rad_s"
                ),
            );
        }
        if let Some(t) = &self.torque_curve {
            let q = format!("{p}/torque_curve");
            c.breakpoints(&format!("{q}/speed_rad_s"), &t.speed_rad_s);
            c.column(
                &format!("{q}/max_torque_nm"),
                &t.max_torque_nm,
                t.speed_rad_s.len(),
                "speed_rad_s",
                Bound::up_to(1e5),
            );
        }
        if let Some(m) = &self.efficiency_map {
            let q = format!("{p}/efficiency_map");
            c.breakpoints(&format!("{q}/speed_rad_s"), &m.speed_rad_s);
            c.breakpoints(&format!("{q}/torque_nm"), &m.torque_nm);
            if m.efficiency.len() != m.speed_rad_s.len() {
                c.fail(
                    format!("{q}/efficiency"),
                    Code::Inconsistent,
                    format!(
                        "has {} rows but speed_rad_s has {}",
                        m.efficiency.len(),
                        m.speed_rad_s.len()
                    ),
                );
            }
            for (i, row) in m.efficiency.iter().enumerate() {
                c.column(
                    &format!("{q}/efficiency/{i}"),
                    row,
                    m.torque_nm.len(),
                    "torque_nm",
                    EFFICIENCY,
                );
            }
        }
    }
}

impl Battery {
    pub(crate) fn check(&self, c: &mut Checker, p: &str) {
        c.ranges(
            &p,
            &[
                ("capacity_ah", self.capacity_ah, Bound::positive(1e5)),
                (
                    "cells_in_series",
                    self.cells_in_series as f64,
                    Bound::closed(1.0, 1000.0),
                ),
                (
                    "initial_state_of_charge",
                    self.initial_state_of_charge,
                    EFFICIENCY,
                ),
            ],
        );
        let Some(t) = &self.table else { return };
        let q = format!("{p}/table");
        let sod = &t.state_of_discharge;
        if c.breakpoints(&format!("{q}/state_of_discharge"), sod)
            && (sod[0] > 0.0 || sod[sod.len() - 1] < 1.0)
        {
            c.fail(
                format!("{q}/state_of_discharge"),
                Code::Inconsistent,
                "must cover 0 to 1",
            );
        }
        for (name, column) in [
            ("open_circuit_voltage_v", &t.open_circuit_voltage_v),
            ("resistance_discharge_ohm", &t.resistance_discharge_ohm),
            ("resistance_charge_ohm", &t.resistance_charge_ohm),
        ] {
            c.column(
                &format!("{q}/{name}"),
                column,
                sod.len(),
                "state_of_discharge",
                TABLE_VALUE,
            );
        }
        if let Some(cap) = t.capacity_ah
            && cap != self.capacity_ah
        {
            c.fail(
                format!("{q}/capacity_ah"),
                Code::Inconsistent,
                format!("is {cap} but {p}/capacity_ah is {}", self.capacity_ah),
            );
        }
        if let Some(v) = t.nominal_voltage_v {
            c.range(format!("{q}/nominal_voltage_v"), v, Bound::positive(1e4));
        }
        if let Some(v) = t.energy_wh {
            c.range(format!("{q}/energy_wh"), v, Bound::up_to(1e9));
        }
    }
}

impl Soil {
    pub(crate) fn check(&self, c: &mut Checker, p: &str) {
        c.ranges(
            &p,
            &[
                ("cohesion_pa", self.cohesion_pa, Bound::up_to(1e6)),
                (
                    "cohesive_modulus_k_c",
                    self.cohesive_modulus_k_c,
                    Bound::up_to(1e4),
                ),
                (
                    "frictional_modulus_k_phi",
                    self.frictional_modulus_k_phi,
                    Bound::up_to(1e5),
                ),
                (
                    "friction_angle_deg",
                    self.friction_angle_deg,
                    Bound {
                        minimum: 0.0,
                        maximum: 89.0,
                        exclusive_minimum: true,
                        exclusive_maximum: true,
                    },
                ),
                (
                    "shear_deformation_modulus_m",
                    self.shear_deformation_modulus_m,
                    Bound::positive(1.0),
                ),
                (
                    "unit_weight_n_per_m3",
                    self.unit_weight_n_per_m3,
                    Bound::positive(1e5),
                ),
                (
                    "tine_friction_coefficient",
                    self.tine_friction_coefficient,
                    Bound::up_to(5.0),
                ),
            ],
        );
        if self.cohesion_pa * self.cohesive_modulus_k_c
            + self.unit_weight_n_per_m3 * self.frictional_modulus_k_phi
            <= 0.0
        {
            c.fail(
                format!("{p}/frictional_modulus_k_phi"),
                Code::Inconsistent,
                "the soil has no bearing stiffness: cohesion_pa × cohesive_modulus_k_c + unit_weight_n_per_m3 × frictional_modulus_k_phi is zero",
            );
        }
        let k = &self.contact;
        let q = format!("{p}/contact");
        c.ranges(
            &q,
            &[
                (
                    "max_stress_angle_c0",
                    k.max_stress_angle_c0,
                    Bound::up_to(5.0),
                ),
                (
                    "max_stress_angle_c1",
                    k.max_stress_angle_c1,
                    Bound::up_to(5.0),
                ),
                (
                    "max_stress_angle_cap",
                    k.max_stress_angle_cap,
                    Bound::closed(0.0, 0.99),
                ),
                (
                    "sinkage_exponent_n0",
                    k.sinkage_exponent_n0,
                    Bound::positive(5.0),
                ),
                (
                    "sinkage_exponent_n1",
                    k.sinkage_exponent_n1,
                    Bound::up_to(5.0),
                ),
                (
                    "exit_angle_deg",
                    k.exit_angle_deg,
                    Bound::closed(-30.0, 0.0),
                ),
                ("skid_blend_width", k.skid_blend_width, Bound::positive(1.0)),
                (
                    "skid_blend_exponent",
                    k.skid_blend_exponent,
                    Bound::positive(20.0),
                ),
            ],
        );
        let m = &self.multipass;
        let q = format!("{p}/multipass");
        c.ranges(
            &q,
            &[
                ("slip_scale_k1", m.slip_scale_k1, Bound::positive(10.0)),
                ("compaction_k2", m.compaction_k2, Bound::closed(0.0, 0.5)),
                (
                    "pass_increment_k3",
                    m.pass_increment_k3,
                    Bound::closed(0.0, 0.2),
                ),
            ],
        );
    }
}

impl Implement {
    pub(crate) fn check(&self, c: &mut Checker, p: &str) {
        c.ranges(
            &p,
            &[
                ("mass_kg", self.mass_kg, Bound::positive(1e4)),
                (
                    "pitch_inertia_kg_m2",
                    self.pitch_inertia_kg_m2,
                    Bound::positive(1e5),
                ),
                (
                    "cog_behind_hitch_m",
                    self.cog_behind_hitch_m,
                    Bound::positive(20.0),
                ),
                (
                    "cog_below_hitch_m",
                    self.cog_below_hitch_m,
                    Bound::closed(-5.0, 5.0),
                ),
                (
                    "working_width_m",
                    self.working_width_m,
                    Bound::positive(50.0),
                ),
                ("wheel_radius_m", self.wheel_radius_m, Bound::positive(2.0)),
                ("wheel_width_m", self.wheel_width_m, Bound::positive(2.0)),
                (
                    "wheel_inertia_kg_m2",
                    self.wheel_inertia_kg_m2,
                    Bound::positive(1e3),
                ),
                (
                    "wheel_behind_hitch_m",
                    self.wheel_behind_hitch_m,
                    Bound::positive(20.0),
                ),
                (
                    "wheel_damping_n_s_per_m",
                    self.wheel_damping_n_s_per_m,
                    Bound::up_to(1e6),
                ),
            ],
        );
        if self.tine_rows.is_empty() || self.tine_rows.len() > MAX_TINE_ROWS {
            c.fail(
                format!("{p}/tine_rows"),
                Code::OutOfRange,
                format!(
                    "must have 1 to {MAX_TINE_ROWS} rows, got {}",
                    self.tine_rows.len()
                ),
            );
        }
        let rut = c.range(
            format!("{p}/rut_tines_per_row"),
            self.rut_tines_per_row as f64,
            Bound::up_to(100.0),
        );
        for (i, row) in self.tine_rows.iter().take(MAX_TINE_ROWS).enumerate() {
            let tines = c.range(
                format!("{p}/tine_rows/{i}/tines"),
                row.tines as f64,
                Bound::closed(1.0, 100.0),
            );
            if tines && rut && self.rut_tines_per_row > row.tines {
                c.fail(
                    format!("{p}/rut_tines_per_row"),
                    Code::Inconsistent,
                    format!("exceeds the {} tines of {p}/tine_rows/{i}", row.tines),
                );
            }
            c.range(
                format!("{p}/tine_rows/{i}/behind_hitch_m"),
                row.behind_hitch_m,
                Bound::positive(20.0),
            );
        }
        let length = c.range(
            format!("{p}/tine_length_m"),
            self.tine_length_m,
            Bound::positive(2.0),
        );
        c.range(
            format!("{p}/tine_width_m"),
            self.tine_width_m,
            Bound::positive(0.5),
        );
        // The reference angle is arcsin(tan δ₀), defined only below 45°; keep a margin for pitch.
        c.range(
            format!("{p}/tine_angle_deg"),
            self.tine_angle_deg,
            Bound {
                minimum: 0.0,
                maximum: 40.0,
                exclusive_minimum: true,
                exclusive_maximum: true,
            },
        );
        // Tines above the ground do no work: a set depth is at least 0 and at most the tines'
        // length (the sinkage of robot and harrow adds to it in the field).
        let depth = c.range(
            format!("{p}/set_depth_m"),
            self.set_depth_m,
            Bound::up_to(2.0),
        );
        if depth && length && self.set_depth_m > self.tine_length_m {
            c.fail(
                format!("{p}/set_depth_m"),
                Code::Inconsistent,
                format!(
                    "buries the tines: it exceeds {p}/tine_length_m ({} m)",
                    self.tine_length_m
                ),
            );
        }
        c.range(
            format!("{p}/tine_vertical_damping_n_s_per_m"),
            self.tine_vertical_damping_n_s_per_m,
            Bound::up_to(1e6),
        );
    }
}

impl Cycle {
    pub(crate) fn check(&self, c: &mut Checker, p: &str) {
        c.ranges(
            &p,
            &[
                ("speed_kmh", self.speed_kmh, Bound::closed(0.1, 25.0)),
                ("distance_m", self.distance_m, Bound::closed(1.0, 5000.0)),
                ("acceleration_m_s2", self.acceleration_m_s2, ACCELERATION),
                ("deceleration_m_s2", self.deceleration_m_s2, ACCELERATION),
                ("settle_time_s", self.settle_time_s, Bound::up_to(600.0)),
            ],
        );
        let pre = &self.pre_cycle;
        let q = format!("{p}/pre_cycle");
        let ok = [
            c.range(
                format!("{q}/speed_kmh"),
                pre.speed_kmh,
                Bound::closed(0.1, 25.0),
            ),
            c.range(
                format!("{q}/acceleration_m_s2"),
                pre.acceleration_m_s2,
                ACCELERATION,
            ),
            c.range(
                format!("{q}/deceleration_m_s2"),
                pre.deceleration_m_s2,
                ACCELERATION,
            ),
            c.range(
                format!("{q}/distance_m"),
                pre.distance_m,
                Bound::positive(100.0),
            ),
        ];
        if ok.iter().all(|&b| b) {
            let v = pre.speed_kmh / 3.6;
            let min_distance =
                0.5 * v * v / pre.acceleration_m_s2 + 0.5 * v * v / pre.deceleration_m_s2;
            if pre.distance_m < min_distance {
                c.fail(
                    format!("{q}/distance_m"),
                    Code::Inconsistent,
                    format!(
                        "must be at least {min_distance:.3} m to reach the pre-cycle's speed_kmh at its acceleration_m_s2 and stop at its deceleration_m_s2, got {}",
                        pre.distance_m
                    ),
                );
            }
        }
        c.ranges(
            &p,
            &[
                (
                    "main_cycle_delay_s",
                    self.main_cycle_delay_s,
                    Bound::up_to(600.0),
                ),
                ("end_delay_s", self.end_delay_s, Bound::up_to(600.0)),
                (
                    "time_limit_factor",
                    self.time_limit_factor,
                    Bound::closed(1.0, 100.0),
                ),
            ],
        );
    }
}

impl Controller {
    pub(crate) fn check(&self, c: &mut Checker, p: &str) {
        c.ranges(
            &p,
            &[
                ("p_gain", self.p_gain, P_GAIN),
                ("slip_limit_front", self.slip_limit_front, SLIP_LIMIT),
                ("slip_limit_rear", self.slip_limit_rear, SLIP_LIMIT),
                ("skid_limit", self.skid_limit, Bound::closed(-1.0, -1e-3)),
                ("awd_rear_bias", self.awd_rear_bias, Bound::closed(1.0, 2.0)),
            ],
        );
    }
}

/// Range of a cycle's acceleration or deceleration (0.001 g to 1 g).
const ACCELERATION: Bound = Bound::closed(0.01, 10.0);

/// Range of a proportional gain.
pub const P_GAIN: Bound = Bound::closed(1e-3, 1000.0);
/// Slip lies in [−1, 1]; a traction-control limit is a positive slip.
const SLIP_LIMIT: Bound = Bound::closed(1e-3, 1.0);

impl Numerics {
    pub(crate) fn check(&self, c: &mut Checker, p: &str) {
        c.ranges(
            &p,
            &[
                ("time_step_s", self.time_step_s, Bound::closed(1e-5, 0.01)),
                (
                    "trapezoid_points_per_degree",
                    self.trapezoid_points_per_degree,
                    Bound::closed(0.25, 50.0),
                ),
                (
                    "ground_resolution_m",
                    self.ground_resolution_m,
                    Bound::closed(1e-3, 0.1),
                ),
                (
                    "stall_timeout_s",
                    self.stall_timeout_s,
                    Bound::closed(1.0, 1e5),
                ),
            ],
        );
    }
}

impl ValidScenario {
    /// Number of integration steps the run may take at most.
    pub fn max_steps(&self) -> f64 {
        self.cycle.time_limit_s() / self.numerics.time_step_s
    }
}
