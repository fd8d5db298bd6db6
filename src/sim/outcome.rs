//! What a run returns (MODEL §11): success, energy metrics, the loss breakdown, constant-speed
//! averages and the time series.

use serde::{Deserialize, Serialize};

/// Why a run did not succeed (MODEL §11.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureReason {
    /// The robot never got going: it did not finish the cycle and travelled less than 1 m of it
    /// or never exceeded 10 % of the target speed.
    DidNotMove,
    /// It completed the cycle below 98 % of the target speed while traction control was cutting
    /// the driven axles' torque.
    TractionLimited,
    /// It completed the cycle below 98 % of the target speed with the motors at their torque or
    /// power limit.
    TorqueLimited,
    /// It completed the cycle below 98 % of the target speed with neither limit active: the
    /// proportional gain leaves too large a speed error.
    GainTooLow,
    /// It moved but did not finish the cycle within the time limit (MODEL §2.7).
    TimeLimit,
    /// The state became non-finite (e.g. a run-away wheel, MODEL §12 D8).
    NonFiniteState,
    /// A wheel or tine left the ground grid.
    LeftGroundGrid,
}

/// Energy losses over the main cycle, per km travelled (MODEL §11.4).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Losses {
    /// Slip, sinkage and damping losses of the robot tires.
    pub robot_tires: f64,
    pub harrow_tires: f64,
    /// Work of the tines' horizontal draft.
    pub tines: f64,
    /// Motor and inverter losses.
    pub motor: f64,
    /// Final-drive losses.
    pub drivetrain: f64,
    /// Friction brakes.
    pub brakes: f64,
    /// Battery internal resistance.
    pub battery: f64,
    pub auxiliary: f64,
}

/// Averages over the constant-speed section (from when the reference first reaches the target
/// speed to the start of the deceleration, MODEL §11.2).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ConstantSpeed {
    pub speed_kmh: f64,
    pub slip_front: f64,
    pub slip_rear: f64,
    /// Hook force pulling the robot back (positive = the harrow resists).
    pub draft_force_n: f64,
    /// Total horizontal tine force (positive = resisting forward motion).
    pub tine_force_x_n: f64,
    /// Total vertical tine force (positive = pulling the harrow down).
    pub tine_force_z_n: f64,
    /// Tine-tip depth below the original ground, front and back row, and their mean.
    pub tine_depth_front_m: f64,
    pub tine_depth_back_m: f64,
    pub tine_depth_m: f64,
    /// Absolute height of the rear-wheel and harrow-wheel bottom points (negative = below ground).
    pub rear_tire_bottom_z_m: f64,
    pub harrow_tire_bottom_z_m: f64,
    /// Longitudinal tire force per axle (positive = forward).
    pub front_axle_force_x_n: f64,
    pub rear_axle_force_x_n: f64,
    /// Mechanical motor power and torque per axle (zero on an undriven axle).
    pub motor_power_front_kw: f64,
    pub motor_power_rear_kw: f64,
    pub motor_torque_front_nm: f64,
    pub motor_torque_rear_nm: f64,
}

macro_rules! series {
    ($( $(#[$doc:meta])* $name:ident ),* $(,)?) => {
        /// A time series: one column per signal, sampled every `interval_s`.
        #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
        pub struct Series {
            pub interval_s: f64,
            $( $(#[$doc])* pub $name: Vec<f64>, )*
        }

        /// One sample of every series column.
        #[derive(Debug, Clone, Copy, PartialEq, Default)]
        pub struct Sample {
            $( pub $name: f64, )*
        }

        impl Series {
            /// Column names, in CSV order.
            pub const COLUMNS: &'static [&'static str] = &[$(stringify!($name)),*];

            pub fn push(&mut self, s: &Sample) {
                $( self.$name.push(s.$name); )*
            }

            pub fn len(&self) -> usize {
                self.time_s.len()
            }

            pub fn is_empty(&self) -> bool {
                self.time_s.is_empty()
            }

            /// Row `i` in column order.
            pub fn row(&self, i: usize) -> Vec<f64> {
                vec![$( self.$name[i] ),*]
            }

            pub fn reserve(&mut self, n: usize) {
                $( self.$name.reserve(n); )*
            }
        }
    };
}

series! {
    time_s,
    reference_speed_kmh,
    speed_kmh,
    /// Robot CoG x position.
    position_m,
    /// Main-cycle distance.
    distance_m,
    slip_front,
    slip_rear,
    slip_harrow,
    /// Longitudinal tire force per axle (both tires).
    force_x_front_n,
    force_x_rear_n,
    force_x_harrow_n,
    /// Damped vertical tire force per axle.
    force_z_front_n,
    force_z_rear_n,
    force_z_harrow_n,
    /// Depth of the wheel bottom below the surface it runs on (the rear wheel: below the front rut).
    sinkage_front_m,
    sinkage_rear_m,
    sinkage_harrow_m,
    /// Hook force on the robot (MODEL's F_hook: negative x = pulled back).
    hook_force_x_n,
    hook_force_z_n,
    /// Row-total tine forces on the harrow (negative x = rearward).
    tine_force_x_front_n,
    tine_force_x_back_n,
    tine_force_z_front_n,
    tine_force_z_back_n,
    /// Tine-tip height (negative = below the original ground).
    tine_tip_z_front_m,
    tine_tip_z_back_m,
    pitch_rad,
    harrow_pitch_rad,
    motor_torque_front_nm,
    motor_torque_rear_nm,
    motor_power_front_w,
    motor_power_rear_w,
    battery_power_w,
    battery_current_a,
    soc,
    throttle_front,
    throttle_rear,
    brake_front,
    brake_rear,
}

/// The result of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// MODEL §11.3: reached 98 % of the target speed between the start of the main cycle and its
    /// deceleration, and completed the cycle with every value finite.
    pub success: bool,
    pub failure_reason: Option<FailureReason>,
    /// A sentence for people, when the run failed.
    pub failure_detail: Option<String>,
    /// Battery energy per km over the main cycle (MODEL §11.2); null without a main cycle.
    pub wh_per_km: Option<f64>,
    pub kwh_per_ha: Option<f64>,
    /// Worked area per battery charge (pack capacity × nominal voltage, no reserve).
    pub ha_per_charge: Option<f64>,
    /// From the start of the main cycle to first reaching 98 % of the target speed.
    pub time_to_target_s: Option<f64>,
    /// From the start of the main cycle to the end of the run (incl. the end delay).
    pub cycle_duration_s: Option<f64>,
    pub main_cycle_energy_wh: Option<f64>,
    pub main_cycle_distance_m: Option<f64>,
    /// Energy the motors returned to the battery over the main cycle.
    pub regenerated_wh: f64,
    pub losses_wh_per_km: Option<Losses>,
    /// Change of kinetic and potential energy over the main cycle [Wh].
    pub mechanical_energy_change_wh: Option<f64>,
    /// (battery energy − losses − mechanical energy change) / battery energy (MODEL §11.4).
    pub energy_balance_residual: Option<f64>,
    /// Highest robot speed between the start of the main cycle and its deceleration.
    pub peak_speed_kmh: Option<f64>,
    pub constant_speed: Option<ConstantSpeed>,
    pub simulated_time_s: f64,
    pub p_gain: f64,
    pub model_version: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub series: Option<Series>,
}
