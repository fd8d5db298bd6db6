//! A validated scenario prepared for stepping: SI constants, geometry offsets, lookup tables.

use std::f64::consts::PI;

use super::battery::BatteryModel;
use super::control::{CycleConstants, TractionControl};
use super::kinematics::Vec2;
use super::motor_loss::{self, MotorRating};
use super::nmc_pack;
use super::powertrain::{AxleDrive, MotorModel};
use super::scenario::{Drive, ImplementMode, Motor, PitchMomentArms, SecondPass, Soil, TineAngle};
use super::table::{Table1, Table2};
use super::terrain::{Cell, MultipassConstants};
use super::tine::{TineShear, TineSoil};
use super::validate::ValidScenario;
use super::wheel_soil::{ContactSoil, Rule, TireConstants};

/// Gravity [m/s²] (MODEL §1.3).
pub const G: f64 = 9.81;
/// Most tine rows a scenario may have (kept small so the step loop needs no allocation).
pub const MAX_TINE_ROWS: usize = 8;
/// Spawn position of the robot CoG [m] (MODEL §2.1, `s_init`).
pub const START_X_M: f64 = 3.0;
/// The robot spawns this far below nominal height (MODEL §2.6).
pub const SPAWN_DEPTH_M: f64 = 0.001;
/// Upper speeds of the low-speed slip blend per wheel radius (MODEL §1.3: `slip_ub` = 1.75 R,
/// `slip_ub_har` = 1.90 R_h).
const SLIP_BLEND_PER_RADIUS_ROBOT: f64 = 1.75;
const SLIP_BLEND_PER_RADIUS_HARROW: f64 = 1.90;
/// Extra ground beyond the end of the cycle (MODEL §2.6: `cycle_dist` = 3 + 100 + decel + 10).
pub const GRID_MARGIN_M: f64 = 10.0;

/// One tine row in the harrow frame, relative to the hitch pin.
#[derive(Debug, Clone, Copy)]
pub struct TineRowGeometry {
    pub top: Vec2,
    pub tip: Vec2,
    pub tines: f64,
    pub rut_tines: f64,
}

#[derive(Debug, Clone)]
pub struct Model {
    pub drive: Drive,
    // Robot.
    pub mass: f64,
    pub pitch_inertia: f64,
    pub radius: f64,
    pub width: f64,
    pub front_inertia: f64,
    pub rear_inertia: f64,
    pub axle_damping: f64,
    /// Body-frame offsets from the CoG at zero pitch (MODEL §1.6).
    pub front_wheel: Vec2,
    pub rear_wheel: Vec2,
    pub hook: Vec2,
    pub front_drive: AxleDrive,
    pub rear_drive: AxleDrive,
    pub battery: BatteryModel,
    pub initial_sod: f64,
    pub auxiliary_w: f64,
    pub cog_height: f64,
    // Harrow, offsets from the hitch pin in the harrow frame.
    pub harrow_mass: f64,
    pub harrow_inertia: f64,
    pub harrow_cog: Vec2,
    pub harrow_wheel: Vec2,
    pub harrow_radius: f64,
    pub harrow_width: f64,
    pub harrow_wheel_inertia: f64,
    pub harrow_damping: f64,
    pub rows: [TineRowGeometry; MAX_TINE_ROWS],
    pub row_count: usize,
    pub tine_width: f64,
    pub tine_length: f64,
    pub tine_damping: f64,
    /// The implement in transport: no tine forces.
    pub tines_raised: bool,
    pub working_width: f64,
    // Soil.
    pub soil: ContactSoil,
    pub tire: TireConstants,
    pub tine_soil: TineSoil,
    /// The shear terms of `tine_soil` (MODEL §8.5), fixed for the run.
    pub tine_shear: TineShear,
    pub virgin: Cell,
    pub multipass: MultipassConstants,
    pub slip_blend_robot: f64,
    pub slip_blend_harrow: f64,
    // Cycle and control.
    pub cycle: CycleConstants,
    pub end_delay_s: f64,
    /// `simu_max_time` (MODEL §2.6).
    pub time_limit_s: f64,
    /// Nominal duration of the whole run, for progress reports.
    pub nominal_time_s: f64,
    pub p_gain: f64,
    /// Set tine depth the rows were placed at.
    pub set_depth_m: f64,
    pub traction: TractionControl,
    // Numerics and options.
    pub h: f64,
    pub rule: Rule,
    pub grid_points: usize,
    pub grid_resolution: f64,
    pub series_every: Option<u64>,
    pub stall_timeout_s: f64,
    pub reference_tine_angle: bool,
    pub second_pass_rear: bool,
    pub continuous_pitch_arms: bool,
}

fn motor_model(m: &Motor) -> MotorModel {
    let rating = MotorRating {
        max_torque_nm: m.max_torque_nm,
        max_power_w: m.max_power_w,
        max_speed_rad_s: m.max_speed_rad_s,
    };
    let torque_curve = match &m.torque_curve {
        Some(t) => Table1::new(t.speed_rad_s.clone(), t.max_torque_nm.clone()),
        None => {
            let (w, t) = motor_loss::torque_curve(&rating);
            Table1::new(w, t)
        }
    };
    let efficiency = match &m.efficiency_map {
        Some(e) => Table2::new(e.speed_rad_s.clone(), e.torque_nm.clone(), &e.efficiency),
        None => {
            let (w, t, e) = motor_loss::efficiency_map(&rating);
            Table2::new(w, t, &e)
        }
    };
    MotorModel {
        torque_curve,
        efficiency,
    }
}

/// The wheel–soil view of a scenario soil (virgin).
pub fn contact_soil(soil: &Soil) -> ContactSoil {
    ContactSoil::new(
        soil.cohesion_pa,
        soil.cohesive_modulus_k_c,
        soil.frictional_modulus_k_phi,
        soil.friction_angle_deg.to_radians(),
        soil.shear_deformation_modulus_m,
        soil.unit_weight_n_per_m3,
    )
}

/// The tire constants of a scenario soil (MODEL §1.4).
pub fn tire_constants(soil: &Soil) -> TireConstants {
    let k = &soil.contact;
    TireConstants {
        c0: k.max_stress_angle_c0,
        c1: k.max_stress_angle_c1,
        n0: k.sinkage_exponent_n0,
        n1: k.sinkage_exponent_n1,
        exit_angle_rad: k.exit_angle_deg.to_radians(),
        theta_m_max: k.max_stress_angle_cap,
        slip_tolerance: k.skid_blend_width,
        blend_exponent: k.skid_blend_exponent,
    }
}

impl Model {
    /// Prepares a validated scenario; it records no time series until [`Model::record_series`].
    pub fn new(s: &ValidScenario) -> Model {
        let r = &s.robot;
        let imp = &s.implement;
        let soil = &s.soil;
        let deg = PI / 180.0;

        // MODEL §1.6: body-frame offsets.
        let l_f = (1.0 - r.front_weight_fraction) * r.wheelbase_m;
        let wheel_z = r.wheel_radius_m - r.cog_height_m;
        let front_wheel = Vec2::new(l_f, wheel_z);
        let rear_wheel = Vec2::new(l_f - r.wheelbase_m, wheel_z);
        let hook = Vec2::new(
            l_f - r.wheelbase_m - r.hitch.behind_rear_axle_m,
            -r.hitch.below_cog_m,
        );
        let hook_height = r.cog_height_m - r.hitch.below_cog_m;

        let motor = motor_model(&r.motor);
        let max_brake = r.brake_force_per_weight * r.mass_kg * G * r.wheel_radius_m;
        let axle = |driven: bool, brake_share: f64| AxleDrive {
            motor: driven.then(|| motor.clone()),
            ratio: r.final_drive.ratio,
            gear_efficiency: r.final_drive.efficiency,
            max_brake_torque_nm: brake_share * max_brake,
        };
        let front_drive = axle(r.drive.drives_front(), r.front_brake_fraction);
        let rear_drive = axle(r.drive.drives_rear(), 1.0 - r.front_brake_fraction);

        let battery = match &r.battery.table {
            Some(t) => {
                let mean_ocv = t.open_circuit_voltage_v.iter().sum::<f64>()
                    / t.open_circuit_voltage_v.len() as f64;
                BatteryModel {
                    open_circuit_voltage: Table1::new(
                        t.state_of_discharge.clone(),
                        t.open_circuit_voltage_v.clone(),
                    ),
                    resistance_discharge: Table1::new(
                        t.state_of_discharge.clone(),
                        t.resistance_discharge_ohm.clone(),
                    ),
                    resistance_charge: Table1::new(
                        t.state_of_discharge.clone(),
                        t.resistance_charge_ohm.clone(),
                    ),
                    capacity_ah: r.battery.capacity_ah,
                    nominal_voltage_v: t.nominal_voltage_v.unwrap_or(mean_ocv),
                }
            }
            None => {
                let p = nmc_pack::nmc_pack(r.battery.cells_in_series, r.battery.capacity_ah);
                BatteryModel {
                    open_circuit_voltage: Table1::new(
                        p.state_of_discharge.clone(),
                        p.open_circuit_voltage_v,
                    ),
                    resistance_discharge: Table1::new(
                        p.state_of_discharge.clone(),
                        p.resistance_discharge_ohm,
                    ),
                    resistance_charge: Table1::new(p.state_of_discharge, p.resistance_charge_ohm),
                    capacity_ah: p.capacity_ah,
                    nominal_voltage_v: p.nominal_voltage_v,
                }
            }
        };

        // Harrow geometry relative to the hitch pin (MODEL §1.6): wheel bottom and tine tips
        // at the ground / set depth when the hitch stands at nominal height.
        let angle = imp.tine_angle_deg * deg;
        let tip_z = -hook_height - imp.set_depth_m;
        let mut rows = [TineRowGeometry {
            top: Vec2::default(),
            tip: Vec2::default(),
            tines: 0.0,
            rut_tines: 0.0,
        }; MAX_TINE_ROWS];
        for (slot, row) in rows.iter_mut().zip(&imp.tine_rows) {
            *slot = TineRowGeometry {
                top: Vec2::new(-row.behind_hitch_m, tip_z + imp.tine_length_m * angle.sin()),
                tip: Vec2::new(-row.behind_hitch_m + imp.tine_length_m * angle.cos(), tip_z),
                tines: row.tines as f64,
                rut_tines: imp.rut_tines_per_row as f64,
            };
        }

        let contact_soil = contact_soil(soil);
        let tire = tire_constants(soil);

        // MODEL §2.6: derived cycle constants.
        let c = &s.cycle;
        let pre = &c.pre_cycle;
        let pre_speed = pre.speed_kmh / 3.6;
        let pre_decel_time = pre_speed / pre.deceleration_m_s2;
        let pre_decel_dist = 0.5 * pre.deceleration_m_s2 * pre_decel_time.powi(2);
        let speed = c.speed_kmh / 3.6;
        let cycle_total_time = c.nominal_time_s();
        let cycle_dist = c.ground_length_m();
        let grid_points = (cycle_dist / s.numerics.ground_resolution_m).floor() as usize + 1;

        let h = s.numerics.time_step_s;
        let tine_soil = TineSoil {
            cohesion_pa: soil.cohesion_pa,
            density_kg_m3: soil.unit_weight_n_per_m3 / G,
            friction_angle_rad: soil.friction_angle_deg * deg,
            tine_friction: soil.tine_friction_coefficient,
        };
        Model {
            drive: r.drive,
            mass: r.mass_kg,
            pitch_inertia: r.pitch_inertia_kg_m2,
            radius: r.wheel_radius_m,
            width: r.wheel_width_m,
            front_inertia: r.front_axle_inertia_kg_m2,
            rear_inertia: r.rear_axle_inertia_kg_m2,
            axle_damping: r.axle_damping_n_s_per_m,
            front_wheel,
            rear_wheel,
            hook,
            front_drive,
            rear_drive,
            battery,
            initial_sod: 1.0 - r.battery.initial_state_of_charge,
            auxiliary_w: r.auxiliary_power_w,
            cog_height: r.cog_height_m,
            harrow_mass: imp.mass_kg,
            harrow_inertia: imp.pitch_inertia_kg_m2,
            harrow_cog: Vec2::new(-imp.cog_behind_hitch_m, -imp.cog_below_hitch_m),
            harrow_wheel: Vec2::new(-imp.wheel_behind_hitch_m, imp.wheel_radius_m - hook_height),
            harrow_radius: imp.wheel_radius_m,
            harrow_width: imp.wheel_width_m,
            harrow_wheel_inertia: imp.wheel_inertia_kg_m2,
            harrow_damping: imp.wheel_damping_n_s_per_m,
            rows,
            row_count: imp.tine_rows.len(),
            tine_width: imp.tine_width_m,
            tine_length: imp.tine_length_m,
            tine_damping: imp.tine_vertical_damping_n_s_per_m,
            tines_raised: imp.mode == ImplementMode::Raised,
            working_width: imp.working_width_m,
            soil: contact_soil,
            tire,
            tine_soil,
            tine_shear: TineShear::new(&tine_soil),
            virgin: Cell {
                height_m: 0.0,
                unit_weight_n_m3: soil.unit_weight_n_per_m3,
                cohesion_pa: soil.cohesion_pa,
                shear_modulus_m: soil.shear_deformation_modulus_m,
            },
            multipass: MultipassConstants {
                k1: soil.multipass.slip_scale_k1,
                k2: soil.multipass.compaction_k2,
                k3: soil.multipass.pass_increment_k3,
            },
            slip_blend_robot: SLIP_BLEND_PER_RADIUS_ROBOT * r.wheel_radius_m,
            slip_blend_harrow: SLIP_BLEND_PER_RADIUS_HARROW * imp.wheel_radius_m,
            cycle: CycleConstants {
                settle_s: c.settle_time_s,
                pre_speed,
                pre_acceleration: pre.acceleration_m_s2,
                pre_deceleration: pre.deceleration_m_s2,
                pre_trigger_m: pre.distance_m - pre_decel_dist,
                main_delay_s: c.main_cycle_delay_s,
                speed,
                acceleration: c.acceleration_m_s2,
                deceleration: c.deceleration_m_s2,
                distance_m: c.distance_m,
            },
            end_delay_s: c.end_delay_s,
            time_limit_s: c.time_limit_factor * cycle_total_time,
            nominal_time_s: cycle_total_time,
            p_gain: s.controller.p_gain,
            set_depth_m: imp.set_depth_m,
            traction: TractionControl {
                slip_limit_front: s.controller.slip_limit_front,
                slip_limit_rear: s.controller.slip_limit_rear,
                skid_limit: s.controller.skid_limit,
                factor: s.options.traction_control_factor,
                awd_rear_bias: s.controller.awd_rear_bias,
            },
            h,
            rule: Rule::new(
                s.numerics.quadrature,
                s.numerics.trapezoid_points_per_degree,
            ),
            grid_points,
            grid_resolution: s.numerics.ground_resolution_m,
            series_every: None,
            stall_timeout_s: s.numerics.stall_timeout_s,
            reference_tine_angle: s.options.tine_angle == TineAngle::Reference,
            second_pass_rear: s.options.second_pass == SecondPass::RearWheel,
            continuous_pitch_arms: s.options.pitch_moment_arms == PitchMomentArms::Continuous,
        }
    }

    /// Records the time series every `interval_s` (rounded to whole steps).
    pub fn record_series(&mut self, interval_s: Option<f64>) {
        self.series_every = interval_s.map(|dt| ((dt / self.h).round() as u64).max(1));
    }

    /// Moves every tine row to a new set depth (the calibration's knob, MODEL §12 D24).
    pub fn set_tine_depth(&mut self, depth_m: f64) {
        let shift = self.set_depth_m - depth_m;
        for row in &mut self.rows[..self.row_count] {
            row.tip.z += shift;
            row.top.z += shift;
        }
        self.set_depth_m = depth_m;
    }

    /// Grid index written last before the run starts (`index_init`, MODEL §6.1), 0-based, for a
    /// wheel at body offset `wheel_x` from the CoG.
    pub fn initial_exit_index(&self, wheel_x: f64) -> usize {
        ((START_X_M + wheel_x + self.radius * self.tire.exit_angle_rad.sin())
            / self.grid_resolution)
            .round() as usize
    }
}
