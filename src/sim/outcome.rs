//! What a run returns (MODEL §11): the verdict first, then the main cycle's energy metrics (of a
//! successful run only), the constant-speed averages and the time series.
//!
//! # Names, units and signs
//!
//! Every dimensional field ends in its unit (`_n`, `_m`, `_w`, `_wh`, `_wh_per_km`, `_kmh`, `_s`,
//! `_nm`, `_rad`, `_a`); a field without a unit suffix is dimensionless and says so. A location
//! comes first, the quantity second: `front_axle_slip`, `rear_motor_power_w`,
//! `tine_row_2_draft_force_n`. The axles are `front_axle`, `rear_axle` (the robot's) and
//! `harrow_axle` (both harrow tires together); tine rows are numbered from 1 at the front.
//!
//! Signs: a *draft* force (`*_draft_force_n`) is positive when it resists the robot's travel.
//! Every other force, velocity and position is in the world frame of MODEL §1: x positive in the
//! direction of travel, z positive up. So a `*_longitudinal_force_n` is positive when it pushes the
//! robot forward, and a `*_vertical_force_n` is positive when it pushes up. Pitch is positive
//! nose-down (MODEL §1). A depth or a sinkage is positive below the surface it is measured from.
//! A motor torque or power is positive when the motor drives, negative when it regenerates.
//!
//! No output holds a NaN or an infinity: a value that does not exist is `null` (`None`) or left
//! out, with the rule stated on the field.

use serde::{Deserialize, Serialize};

use super::model::MAX_TINE_ROWS;

/// Why a run did not succeed (MODEL §11.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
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

/// Why a run failed: the reason as a code and a sentence for people.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Failure {
    pub reason: FailureReason,
    /// A sentence for people: what the robot did (e.g. the highest speed it reached).
    pub detail: String,
}

macro_rules! losses {
    ($( $(#[$doc:meta])* $name:ident, $wh:ident, $per_km:ident; )*) => {
        /// Energy losses over the main cycle [Wh] (MODEL §11.4).
        #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, utoipa::ToSchema)]
        pub struct Losses {
            $( $(#[$doc])* pub $wh: f64, )*
        }

        /// Energy losses over the main cycle per km travelled [Wh/km] (MODEL §11.4): [`Losses`]
        /// divided by the main-cycle distance.
        #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, utoipa::ToSchema)]
        pub struct LossesPerKm {
            $( $(#[$doc])* pub $per_km: f64, )*
        }

        impl Losses {
            /// Sum of all losses [Wh].
            pub fn total_wh(&self) -> f64 {
                0.0 $( + self.$wh )*
            }

            /// The losses per km for a travelled `distance_m`.
            pub fn per_km(&self, distance_m: f64) -> LossesPerKm {
                LossesPerKm { $( $per_km: 1000.0 * self.$wh / distance_m, )* }
            }

            /// (name, value [Wh]) of every loss, in field order.
            pub fn items(&self) -> [(&'static str, f64); 8] {
                [$( (stringify!($name), self.$wh) ),*]
            }
        }

        impl LossesPerKm {
            /// Sum of all losses [Wh/km].
            pub fn total_wh_per_km(&self) -> f64 {
                0.0 $( + self.$per_km )*
            }

            /// (name, value [Wh/km]) of every loss, in field order.
            pub fn items(&self) -> [(&'static str, f64); 8] {
                [$( (stringify!($name), self.$per_km) ),*]
            }
        }
    };
}

losses! {
    /// Slip, sinkage and damping losses of the robot tires.
    robot_tires, robot_tires_wh, robot_tires_wh_per_km;
    /// Slip, sinkage and damping losses of the harrow tires.
    harrow_tires, harrow_tires_wh, harrow_tires_wh_per_km;
    /// Work of the tines' horizontal draft.
    tines, tines_wh, tines_wh_per_km;
    /// Motor and inverter losses.
    motor, motor_wh, motor_wh_per_km;
    /// Final-drive losses.
    drivetrain, drivetrain_wh, drivetrain_wh_per_km;
    /// Friction brakes.
    brakes, brakes_wh, brakes_wh_per_km;
    /// Battery internal resistance.
    battery, battery_wh, battery_wh_per_km;
    /// Auxiliary consumers (200 W, MODEL §10.5).
    auxiliary, auxiliary_wh, auxiliary_wh_per_km;
}

/// The energy metrics of the main cycle (MODEL §11.2, §11.4), from its start (index i_mc) to the
/// end of the run. Reported only for a successful run: what a job costs means nothing when the
/// robot did not do the job.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct MainCycle {
    /// Battery energy per km travelled, E_b / d [Wh/km].
    pub energy_consumption_wh_per_km: f64,
    /// Battery energy per worked hectare [kWh/ha]: Wh/km ÷ (working width [m] × 100).
    pub energy_consumption_kwh_per_ha: f64,
    /// Worked area per battery charge [ha]: pack capacity × nominal voltage, no reserve.
    pub area_per_charge_ha: f64,
    /// Battery energy E_b drawn over the main cycle [Wh] (regeneration subtracted).
    pub battery_energy_wh: f64,
    /// Distance d travelled over the main cycle [m].
    pub distance_m: f64,
    /// From the start of the main cycle to the end of the run, incl. the end delay [s].
    pub duration_s: f64,
    /// Energy the motors returned to the battery [Wh].
    pub regenerated_energy_wh: f64,
    /// Change of kinetic and potential energy ΔE_mech [Wh].
    pub mechanical_energy_change_wh: f64,
    /// (E_b − Σ losses − ΔE_mech) / E_b, dimensionless (MODEL §11.4): how well the energy books
    /// close (round-off: below 1e-6).
    pub energy_balance_residual: f64,
    /// The loss breakdown [Wh].
    pub losses: Losses,
    /// The loss breakdown per km [Wh/km].
    pub losses_per_km: LossesPerKm,
}

/// Averages of one tine row over the constant-speed section.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, utoipa::ToSchema)]
pub struct TineRowAverages {
    /// Tine-tip depth below the original ground [m] (positive = in the soil).
    pub depth_m: f64,
    /// Row-total horizontal tine force [N] (positive = resisting travel).
    pub draft_force_n: f64,
    /// Row-total vertical tine force on the harrow [N] (positive = up; the soil's suction on the
    /// tines is negative).
    pub vertical_force_n: f64,
}

/// Averages over the constant-speed section (from when the reference first reaches the target
/// speed to the start of the deceleration, MODEL §11.2). Reported for a failed run too, when it
/// had a constant-speed section: they describe what the robot did.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, utoipa::ToSchema)]
pub struct ConstantSpeed {
    /// Robot speed v_x [km/h].
    pub speed_kmh: f64,
    /// Longitudinal slip of the front and rear robot wheels, dimensionless (MODEL §5: positive
    /// when driving, negative when braking or towed).
    pub front_axle_slip: f64,
    pub rear_axle_slip: f64,
    /// Horizontal hook force the harrow exerts on the robot [N] (positive = resisting travel).
    pub hook_draft_force_n: f64,
    /// Horizontal force of all tine rows [N] (positive = resisting travel).
    pub tine_draft_force_n: f64,
    /// Vertical force of all tine rows on the harrow [N] (positive = up).
    pub tine_vertical_force_n: f64,
    /// Tine-tip depth below the original ground, mean over the rows [m] (what the study's depths
    /// are, MODEL §12 D24).
    pub tine_depth_m: f64,
    /// Each tine row, front first.
    pub tine_rows: Vec<TineRowAverages>,
    /// Height of the rear wheels' lowest point above the original ground [m] (negative = below).
    pub rear_axle_wheel_bottom_height_m: f64,
    /// Height of the harrow wheels' lowest point above the original ground [m] (negative = below).
    pub harrow_axle_wheel_bottom_height_m: f64,
    /// Longitudinal tire force per axle, both tires [N] (positive = pushing forward).
    pub front_axle_longitudinal_force_n: f64,
    pub rear_axle_longitudinal_force_n: f64,
    /// Mechanical motor power per axle [W] (positive = driving; zero on an undriven axle).
    pub front_motor_power_w: f64,
    pub rear_motor_power_w: f64,
    /// Motor torque per axle [N·m] (positive = driving; zero on an undriven axle).
    pub front_motor_torque_nm: f64,
    pub rear_motor_torque_nm: f64,
}

impl ConstantSpeed {
    /// Whether every number is finite.
    pub fn is_finite(&self) -> bool {
        let r = &self.tine_rows;
        [
            self.speed_kmh,
            self.front_axle_slip,
            self.rear_axle_slip,
            self.hook_draft_force_n,
            self.tine_draft_force_n,
            self.tine_vertical_force_n,
            self.tine_depth_m,
            self.rear_axle_wheel_bottom_height_m,
            self.harrow_axle_wheel_bottom_height_m,
            self.front_axle_longitudinal_force_n,
            self.rear_axle_longitudinal_force_n,
            self.front_motor_power_w,
            self.rear_motor_power_w,
            self.front_motor_torque_nm,
            self.rear_motor_torque_nm,
        ]
        .iter()
        .chain(
            r.iter()
                .flat_map(|t| [&t.depth_m, &t.draft_force_n, &t.vertical_force_n]),
        )
        .all(|v| v.is_finite())
    }
}

/// One channel of the time series, as the API documents it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, utoipa::ToSchema)]
pub struct ChannelInfo {
    /// The channel's name: its CSV column header and its name in `channels=a,b`. For the
    /// per-row channels, `{row}` stands for the row number (1 = front row).
    pub name: &'static str,
    /// SI-style unit; "1" for a dimensionless channel.
    pub unit: &'static str,
    pub description: &'static str,
    /// Whether there is one channel per tine row (`tine_row_1_…`, `tine_row_2_…`, …).
    pub per_tine_row: bool,
}

const fn ch(name: &'static str, unit: &'static str, description: &'static str) -> ChannelInfo {
    ChannelInfo {
        name,
        unit,
        description,
        per_tine_row: false,
    }
}

const fn row_ch(name: &'static str, unit: &'static str, description: &'static str) -> ChannelInfo {
    ChannelInfo {
        name,
        unit,
        description,
        per_tine_row: true,
    }
}

/// The channels of the time series, in column order (the per-row channels last, row by row).
pub const CHANNELS: &[ChannelInfo] = &[
    ch("time_s", "s", "simulated time t from the start of the run"),
    ch(
        "reference_speed_kmh",
        "km/h",
        "speed reference v_ref of the cycle",
    ),
    ch("speed_kmh", "km/h", "robot speed v_x"),
    ch(
        "position_m",
        "m",
        "robot centre-of-gravity position x (world frame)",
    ),
    ch(
        "main_cycle_distance_m",
        "m",
        "distance travelled since the start of the main cycle",
    ),
    ch(
        "front_axle_slip",
        "1",
        "longitudinal slip of the front wheels (positive = driving)",
    ),
    ch(
        "rear_axle_slip",
        "1",
        "longitudinal slip of the rear wheels (positive = driving)",
    ),
    ch(
        "harrow_axle_slip",
        "1",
        "longitudinal slip of the harrow wheels (towed: negative)",
    ),
    ch(
        "front_axle_longitudinal_force_n",
        "N",
        "longitudinal tire force of the front axle, both tires (positive = forward)",
    ),
    ch(
        "rear_axle_longitudinal_force_n",
        "N",
        "longitudinal tire force of the rear axle, both tires (positive = forward)",
    ),
    ch(
        "harrow_axle_longitudinal_force_n",
        "N",
        "longitudinal tire force of the harrow axle, both tires (positive = forward)",
    ),
    ch(
        "front_axle_vertical_force_n",
        "N",
        "damped vertical tire force of the front axle, both tires (positive = up)",
    ),
    ch(
        "rear_axle_vertical_force_n",
        "N",
        "damped vertical tire force of the rear axle, both tires (positive = up)",
    ),
    ch(
        "harrow_axle_vertical_force_n",
        "N",
        "damped vertical tire force of the harrow axle, both tires (positive = up)",
    ),
    ch(
        "front_axle_sinkage_m",
        "m",
        "depth of the front wheels' lowest point below the virgin surface",
    ),
    ch(
        "rear_axle_sinkage_m",
        "m",
        "depth of the rear wheels' lowest point below the surface they run on (the front rut)",
    ),
    ch(
        "harrow_axle_sinkage_m",
        "m",
        "depth of the harrow wheels' lowest point below the original ground",
    ),
    ch(
        "hook_draft_force_n",
        "N",
        "horizontal hook force of the harrow on the robot (positive = resisting travel)",
    ),
    ch(
        "hook_vertical_force_n",
        "N",
        "vertical hook force of the harrow on the robot (positive = up)",
    ),
    ch(
        "robot_pitch_rad",
        "rad",
        "robot pitch θ (positive = nose down)",
    ),
    ch(
        "harrow_pitch_rad",
        "rad",
        "harrow pitch θ_t (positive = front end down)",
    ),
    ch(
        "front_motor_torque_nm",
        "N·m",
        "front motor torque (positive = driving)",
    ),
    ch(
        "rear_motor_torque_nm",
        "N·m",
        "rear motor torque (positive = driving)",
    ),
    ch(
        "front_motor_power_w",
        "W",
        "front motor mechanical power (positive = driving)",
    ),
    ch(
        "rear_motor_power_w",
        "W",
        "rear motor mechanical power (positive = driving)",
    ),
    ch(
        "battery_power_w",
        "W",
        "battery terminal power P_bo (positive = discharging)",
    ),
    ch(
        "battery_current_a",
        "A",
        "battery current I (positive = discharging)",
    ),
    ch(
        "state_of_charge",
        "1",
        "battery state of charge, 0–1 (1 − q_d)",
    ),
    ch("front_throttle", "1", "front throttle command, 0–1"),
    ch("rear_throttle", "1", "rear throttle command, 0–1"),
    ch("front_brake", "1", "front brake command, 0–1"),
    ch("rear_brake", "1", "rear brake command, 0–1"),
    row_ch(
        "tine_row_{row}_depth_m",
        "m",
        "tine-tip depth of the row below the original ground (positive = in the soil)",
    ),
    row_ch(
        "tine_row_{row}_draft_force_n",
        "N",
        "horizontal force of the row's tines (positive = resisting travel)",
    ),
    row_ch(
        "tine_row_{row}_vertical_force_n",
        "N",
        "vertical force of the row's tines on the harrow (positive = up)",
    ),
];

/// Number of channels without the per-row ones.
pub const BASE_CHANNELS: usize = 32;
/// Channels per tine row.
pub const ROW_CHANNELS: usize = 3;
/// All channels of a harrow with the most rows.
pub const MAX_CHANNELS: usize = BASE_CHANNELS + ROW_CHANNELS * MAX_TINE_ROWS;

/// One sample of every channel a run can record, in the order of [`channel_names`] for
/// [`MAX_TINE_ROWS`] rows (rows the harrow does not have are zero and never recorded).
pub type Sample = [f64; MAX_CHANNELS];

/// The concrete channel names of a harrow with `rows` tine rows, in column order.
pub fn channel_names(rows: usize) -> Vec<String> {
    let mut out: Vec<String> = CHANNELS
        .iter()
        .filter(|c| !c.per_tine_row)
        .map(|c| c.name.to_owned())
        .collect();
    for row in 1..=rows {
        for c in CHANNELS.iter().filter(|c| c.per_tine_row) {
            out.push(c.name.replace("{row}", &row.to_string()));
        }
    }
    out
}

/// The documentation entry of a concrete channel name (`tine_row_2_depth_m` → the
/// `tine_row_{row}_depth_m` entry).
pub fn channel_info(name: &str) -> Option<&'static ChannelInfo> {
    let (index, _) = channel_index(name, MAX_TINE_ROWS)?;
    if index < BASE_CHANNELS {
        CHANNELS.get(index)
    } else {
        CHANNELS.get(BASE_CHANNELS + (index - BASE_CHANNELS) % ROW_CHANNELS)
    }
}

/// Index of a concrete channel name in a [`Sample`] for a harrow of `rows` rows, and its row.
fn channel_index(name: &str, rows: usize) -> Option<(usize, Option<usize>)> {
    if let Some(i) = CHANNELS[..BASE_CHANNELS]
        .iter()
        .position(|c| c.name == name)
    {
        return Some((i, None));
    }
    let rest = name.strip_prefix("tine_row_")?;
    let (number, quantity) = rest.split_once('_')?;
    let row: usize = number.parse().ok()?;
    if !(1..=rows).contains(&row) || number.starts_with('0') {
        return None;
    }
    let j = CHANNELS[BASE_CHANNELS..]
        .iter()
        .position(|c| c.name.strip_prefix("tine_row_{row}_") == Some(quantity))?;
    Some((BASE_CHANNELS + ROW_CHANNELS * (row - 1) + j, Some(row)))
}

/// A channel name that a run cannot record.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown series channel \"{name}\"{}", if *.rows > 0 { format!(" (the harrow has {} tine row(s); see the channel list)", .rows) } else { String::new() })]
pub struct UnknownChannel {
    pub name: String,
    /// The harrow's number of tine rows the name was checked against.
    pub rows: usize,
}

/// Which channels a run records: all of them, or a selection (`time_s` is always recorded,
/// first).
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(transparent)]
pub struct ChannelSet {
    /// `None`: every channel; else the selected names, in the order given.
    names: Option<Vec<String>>,
}

impl ChannelSet {
    /// Every channel.
    pub fn all() -> Self {
        ChannelSet { names: None }
    }

    /// A selection, checked against the channels of a harrow with `rows` tine rows (1–8).
    /// Duplicates are dropped; `time_s` is added first if missing.
    pub fn parse<S: AsRef<str>>(names: &[S], rows: usize) -> Result<Self, UnknownChannel> {
        let mut out = vec!["time_s".to_owned()];
        for n in names {
            let n = n.as_ref().trim();
            if channel_index(n, rows).is_none() {
                return Err(UnknownChannel {
                    name: n.to_owned(),
                    rows,
                });
            }
            if !out.iter().any(|o| o == n) {
                out.push(n.to_owned());
            }
        }
        Ok(ChannelSet { names: Some(out) })
    }

    /// The selected channel names for a harrow of `rows` rows, with their [`Sample`] indices.
    /// Names of rows the harrow does not have are dropped.
    pub fn resolve(&self, rows: usize) -> (Vec<String>, Vec<usize>) {
        let names = match &self.names {
            None => channel_names(rows),
            Some(n) => n
                .iter()
                .filter(|n| channel_index(n, rows).is_some())
                .cloned()
                .collect(),
        };
        let idx = names
            .iter()
            .map(|n| channel_index(n, rows).expect("checked").0)
            .collect();
        (names, idx)
    }
}

/// One recorded channel.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Column {
    /// The channel name (see [`CHANNELS`]).
    pub name: String,
    /// Its unit ("1" = dimensionless).
    pub unit: String,
    /// One value per sample.
    pub values: Vec<f64>,
}

/// A time series: one column per recorded channel, sampled every `interval_s`. A sample with a
/// non-finite value is left out entirely (`time_s` tells which instants are present); that
/// happens only in the last step of a `non_finite_state` failure.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Series {
    /// Sampling interval [s].
    pub interval_s: f64,
    /// The recorded channels, `time_s` first.
    pub columns: Vec<Column>,
}

/// Records a [`Series`] from [`Sample`]s.
#[derive(Debug, Clone, PartialEq)]
pub struct Recorder {
    pub series: Series,
    /// Index of each column in a [`Sample`].
    sample_index: Vec<usize>,
}

impl Recorder {
    /// An empty series recording `channels` for a harrow of `rows` rows.
    pub fn new(interval_s: f64, channels: &ChannelSet, rows: usize, capacity: usize) -> Self {
        let (names, sample_index) = channels.resolve(rows);
        let columns = names
            .into_iter()
            .map(|name| Column {
                unit: channel_info(&name).map_or("", |c| c.unit).to_owned(),
                name,
                values: Vec::with_capacity(capacity),
            })
            .collect();
        Recorder {
            series: Series {
                interval_s,
                columns,
            },
            sample_index,
        }
    }

    /// Appends the selected channels of `sample`, unless one of them is not finite.
    pub fn push(&mut self, sample: &Sample) {
        if self.sample_index.iter().all(|&i| sample[i].is_finite()) {
            for (c, &i) in self.series.columns.iter_mut().zip(&self.sample_index) {
                c.values.push(sample[i]);
            }
        }
    }
}

impl Series {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, |c| c.values.len())
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The column of a channel.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns
            .iter()
            .find(|c| c.name == name)
            .map(|c| c.values.as_slice())
    }

    /// CSV header: `name [unit]` per column.
    pub fn csv_header(&self) -> Vec<String> {
        self.columns
            .iter()
            .map(|c| format!("{} [{}]", c.name, c.unit))
            .collect()
    }

    /// Row `i` in column order.
    pub fn row(&self, i: usize) -> Vec<f64> {
        self.columns.iter().map(|c| c.values[i]).collect()
    }
}

/// The result of one run. The verdict comes first; the energy metrics (`main_cycle`) exist only
/// for a successful run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Outcome {
    /// MODEL §11.3: reached 98 % of the target speed between the start of the main cycle and its
    /// deceleration, and completed the cycle with every value finite.
    pub success: bool,
    /// Why the run failed; `null` for a successful run.
    pub failure: Option<Failure>,
    /// Proportional gain of the speed controller the run used, dimensionless.
    pub p_gain: f64,
    /// Energy metrics of the main cycle: present exactly when `success` is true.
    pub main_cycle: Option<MainCycle>,
    /// From the start of the main cycle to first reaching 98 % of the target speed [s]; `null`
    /// when the run never reached it.
    pub time_to_target_s: Option<f64>,
    /// Highest robot speed between the start of the main cycle and its deceleration [km/h];
    /// `null` when the main cycle did not start.
    pub peak_speed_kmh: Option<f64>,
    /// Averages over the constant-speed section; `null` when the run had none (or it was not
    /// finite).
    pub constant_speed: Option<ConstantSpeed>,
    /// Simulated time of the run [s].
    pub simulated_time_s: f64,
    /// The recorded time series, when one was asked for.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub series: Option<Series>,
}

impl Outcome {
    /// The failure reason, if the run failed.
    pub fn failure_reason(&self) -> Option<FailureReason> {
        self.failure.as_ref().map(|f| f.reason)
    }

    /// Energy consumption [Wh/km] of a successful run.
    pub fn energy_consumption_wh_per_km(&self) -> Option<f64> {
        self.main_cycle.map(|c| c.energy_consumption_wh_per_km)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_channel_table_and_the_sample_agree() {
        assert_eq!(
            CHANNELS.iter().filter(|c| !c.per_tine_row).count(),
            BASE_CHANNELS
        );
        assert_eq!(
            CHANNELS.iter().filter(|c| c.per_tine_row).count(),
            ROW_CHANNELS
        );
        let names = channel_names(MAX_TINE_ROWS);
        assert_eq!(names.len(), MAX_CHANNELS);
        for (i, n) in names.iter().enumerate() {
            assert_eq!(channel_index(n, MAX_TINE_ROWS).map(|x| x.0), Some(i), "{n}");
            assert!(channel_info(n).is_some(), "{n}");
        }
        assert_eq!(channel_names(2)[BASE_CHANNELS + 3], "tine_row_2_depth_m");
    }

    #[test]
    fn a_selection_names_its_unknown_channel() {
        let s = ChannelSet::parse(&["speed_kmh", "tine_row_2_draft_force_n"], 2).unwrap();
        let (names, idx) = s.resolve(2);
        assert_eq!(names, ["time_s", "speed_kmh", "tine_row_2_draft_force_n"]);
        assert_eq!(idx, [0, 2, BASE_CHANNELS + ROW_CHANNELS + 1]);
        for bad in [
            "speed",
            "tine_row_3_depth_m",
            "tine_row_0_depth_m",
            "tine_row_01_depth_m",
        ] {
            let e = ChannelSet::parse(&[bad], 2).unwrap_err();
            assert_eq!(e.name, bad);
        }
    }

    #[test]
    fn a_non_finite_sample_is_left_out() {
        let mut r = Recorder::new(0.1, &ChannelSet::all(), 1, 2);
        let mut x = [1.0; MAX_CHANNELS];
        r.push(&x);
        x[26] = f64::NAN;
        r.push(&x);
        let s = r.series;
        assert_eq!(s.len(), 1);
        assert_eq!(s.columns.len(), BASE_CHANNELS + ROW_CHANNELS);
        assert_eq!(s.columns[26].name, "battery_current_a");
    }
}
