//! Built-in presets: the five robots and two soils of the study, the paper harrow and cycle
//! (MODEL §1). tilth's own motor and battery models stand behind the robots' drives; no
//! reference data table is embedded. Preset names are snake_case, like every identifier of the
//! API.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::scenario::*;
use super::spec::{PartSpec, ScenarioSpec};
use super::wheel_soil::Quadrature;

/// Declares a preset-name enum with its list and names.
macro_rules! presets {
    ($(#[$meta:meta])* $name:ident { $( $(#[$vmeta:meta])* $variant:ident = $text:literal, )* }) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize, ToSchema)]
        #[serde(rename_all = "snake_case")]
        pub enum $name {
            $( $(#[$vmeta])* $variant, )*
        }

        impl $name {
            pub const ALL: &'static [$name] = &[$($name::$variant),*];

            /// The name as written in JSON.
            pub fn name(self) -> &'static str {
                match self { $( $name::$variant => $text, )* }
            }
        }

        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }

        impl std::str::FromStr for $name {
            type Err = String;
            fn from_str(s: &str) -> Result<Self, String> {
                $name::ALL.iter().copied().find(|p| p.name() == s).ok_or_else(|| {
                    format!(
                        "unknown preset \"{s}\"; known: {}",
                        $name::ALL.iter().map(|p| p.name()).collect::<Vec<_>>().join(", ")
                    )
                })
            }
        }
    };
}

presets! {
    /// The study's robots (MODEL §1.2–1.3): drive layout and static weight distribution.
    RobotPreset {
        /// Rear-wheel drive, 40 % of the weight on the front axle.
        Rwd1 = "rwd1",
        /// Rear-wheel drive, 30 % on the front axle.
        Rwd2 = "rwd2",
        /// Front-wheel drive, 60 % on the front axle.
        Fwd1 = "fwd1",
        /// Front-wheel drive, 70 % on the front axle.
        Fwd2 = "fwd2",
        /// All-wheel drive, 50 % on the front axle, one motor per axle.
        Awd = "awd",
    }
}

presets! {
    /// The study's soils (MODEL §1.4, the paper's Table 4).
    SoilPreset {
        SandyLoam = "sandy_loam",
        ClayeyLoam = "clayey_loam",
    }
}

presets! {
    /// Implements.
    ImplementPreset {
        /// The study's two-row, ten-tine harrow.
        PaperHarrow = "paper_harrow",
    }
}

presets! {
    /// Operation cycles.
    CyclePreset {
        /// The study's cycle: 100 m at 8 km/h after a 3 m pre-cycle.
        Paper = "paper",
    }
}

presets! {
    /// Whole-scenario presets.
    ScenarioPreset {
        /// The public run script as shipped (MODEL §13 item 10, §12 D1).
        ScriptDefault = "script_default",
    }
}

/// The scenario's P gain when the request gives none and no calibration chooses one: where the
/// gain search of `calibrate` starts.
pub const DEFAULT_P_GAIN: f64 = 10.0;

impl RobotPreset {
    /// The study's label (RWD1, …).
    pub fn label(self) -> String {
        self.name().to_uppercase()
    }
}

/// The study's robots (MODEL §1.2–1.3).
pub fn robot(preset: RobotPreset) -> Robot {
    let (drive, front_weight_fraction, front_inertia, rear_inertia, mass_kg) = match preset {
        RobotPreset::Rwd1 => (Drive::Rwd, 0.4, 6.0, 15.0, 490.0),
        RobotPreset::Rwd2 => (Drive::Rwd, 0.3, 6.0, 15.0, 490.0),
        RobotPreset::Fwd1 => (Drive::Fwd, 0.6, 15.0, 6.0, 490.0),
        RobotPreset::Fwd2 => (Drive::Fwd, 0.7, 15.0, 6.0, 490.0),
        RobotPreset::Awd => (Drive::Awd, 0.5, 15.0, 15.0, 520.0),
    };
    let front_brake_fraction = match drive {
        Drive::Rwd => 0.0,
        Drive::Fwd => 1.0,
        Drive::Awd => 0.5,
    };
    // MODEL §10.1: one 160 N·m / 12 kW motor for a single driven axle, two 80 N·m / 6 kW
    // motors for AWD; 3000 rpm maximum speed.
    let (max_torque_nm, max_power_w) = if drive == Drive::Awd {
        (80.0, 6000.0)
    } else {
        (160.0, 12000.0)
    };
    Robot {
        drive,
        mass_kg,
        front_weight_fraction,
        wheelbase_m: 1.29,
        cog_height_m: 0.6,
        pitch_inertia_kg_m2: 150.0,
        wheel_radius_m: 0.635 / 2.0,
        wheel_width_m: 0.2032,
        front_axle_inertia_kg_m2: front_inertia,
        rear_axle_inertia_kg_m2: rear_inertia,
        front_brake_fraction,
        brake_force_per_weight: 1.0,
        axle_damping_n_s_per_m: 5000.0,
        hitch: Hitch {
            behind_rear_axle_m: 0.4,
            below_cog_m: 0.3,
        },
        motor: Motor {
            max_torque_nm,
            max_power_w,
            max_speed_rad_s: 100.0 * std::f64::consts::PI,
            torque_curve: None,
            efficiency_map: None,
        },
        final_drive: FinalDrive {
            ratio: 17.9542,
            efficiency: 0.98,
        },
        battery: Battery {
            capacity_ah: 360.0,
            cells_in_series: 13,
            initial_state_of_charge: 0.8,
            table: None,
        },
        auxiliary_power_w: 200.0,
    }
}

/// The study's soils (MODEL §1.4, the paper's Tables 4 and 5), selected by name (§12 D1).
pub fn soil(preset: SoilPreset) -> Soil {
    let (
        cohesion_pa,
        cohesive_modulus_k_c,
        frictional_modulus_k_phi,
        friction_angle_deg,
        shear_deformation_modulus_m,
        unit_weight_n_per_m3,
    ) = match preset {
        SoilPreset::SandyLoam => (3300.0, 24.45, 96.34, 33.7, 0.0076, 15196.0),
        SoilPreset::ClayeyLoam => (6100.0, 4.43, 87.60, 26.6, 0.0037, 16324.0),
    };
    Soil {
        cohesion_pa,
        cohesive_modulus_k_c,
        frictional_modulus_k_phi,
        friction_angle_deg,
        shear_deformation_modulus_m,
        unit_weight_n_per_m3,
        tine_friction_coefficient: 0.35,
        contact: ContactConstants {
            max_stress_angle_c0: 0.4,
            max_stress_angle_c1: 0.2,
            max_stress_angle_cap: 0.9,
            sinkage_exponent_n0: 0.8,
            sinkage_exponent_n1: 0.6,
            exit_angle_deg: -1.0,
            skid_blend_width: 0.1,
            skid_blend_exponent: 3.0,
        },
        multipass: Multipass {
            slip_scale_k1: 0.1178,
            compaction_k2: 0.1672,
            pass_increment_k3: 0.0348,
        },
    }
}

/// Traction-control slip limits (front, rear) of a robot on a soil: the tabulated optimum
/// minus 0.02 (MODEL §1.5), each soil paired with its own limits (§12 D1).
pub fn slip_limits(robot: RobotPreset, soil: SoilPreset) -> (f64, f64) {
    let (sandy_limits, clayey_limits) = match robot {
        RobotPreset::Rwd1 => ((0.24, 0.24), (0.10, 0.10)),
        RobotPreset::Rwd2 => ((0.22, 0.22), (0.09, 0.09)),
        RobotPreset::Fwd1 => ((0.28, 0.28), (0.15, 0.15)),
        RobotPreset::Fwd2 => ((0.26, 0.26), (0.13, 0.13)),
        RobotPreset::Awd => ((0.31, 0.25), (0.18, 0.12)),
    };
    match soil {
        SoilPreset::SandyLoam => sandy_limits,
        SoilPreset::ClayeyLoam => clayey_limits,
    }
}

/// The study's two-row tine harrow (MODEL §1.3, §1.6) at the script's set depth.
pub fn implement(preset: ImplementPreset) -> Implement {
    let ImplementPreset::PaperHarrow = preset;
    Implement {
        mass_kg: 200.0,
        pitch_inertia_kg_m2: 20.0,
        cog_behind_hitch_m: 1.3,
        cog_below_hitch_m: 0.08,
        working_width_m: 1.3,
        wheel_radius_m: 0.5842 / 2.0,
        wheel_width_m: 0.1778,
        wheel_inertia_kg_m2: 1.0,
        wheel_behind_hitch_m: 1.5,
        wheel_damping_n_s_per_m: 5000.0,
        tine_rows: vec![
            TineRow {
                tines: 5,
                behind_hitch_m: 1.2,
            },
            TineRow {
                tines: 5,
                behind_hitch_m: 2.0,
            },
        ],
        rut_tines_per_row: 1,
        tine_length_m: 0.25,
        tine_width_m: 0.02,
        tine_angle_deg: 25.0,
        set_depth_m: 0.074,
        tine_vertical_damping_n_s_per_m: 0.0,
        mode: ImplementMode::Working,
    }
}

/// The study's cycle (MODEL §1.1, §2.6, §9.1) at 8 km/h.
pub fn cycle(preset: CyclePreset) -> Cycle {
    let CyclePreset::Paper = preset;
    Cycle {
        speed_kmh: 8.0,
        distance_m: 100.0,
        acceleration_m_s2: 0.1 * 9.81,
        deceleration_m_s2: 0.15 * 9.81,
        settle_time_s: 5.0,
        pre_cycle: PreCycle {
            speed_kmh: 5.0,
            distance_m: 3.0,
            acceleration_m_s2: 0.1 * 9.81,
            deceleration_m_s2: 0.15 * 9.81,
        },
        main_cycle_delay_s: 5.0,
        end_delay_s: 4.0,
        time_limit_factor: 4.0,
    }
}

pub fn numerics() -> Numerics {
    Numerics {
        time_step_s: 1e-3,
        quadrature: Quadrature::default(),
        trapezoid_points_per_degree: 2.0,
        ground_resolution_m: 0.01,
        stall_timeout_s: 30.0,
    }
}

pub fn options() -> ModelOptions {
    ModelOptions {
        tine_angle: TineAngle::Reference,
        second_pass: SecondPass::FrontWheel,
        traction_control_factor: TractionControlFactor::Monotone,
        pitch_moment_arms: PitchMomentArms::Held,
    }
}

/// Controller defaults; the slip limits are known only for a preset robot on a preset soil.
pub fn controller(limits: Option<(f64, f64)>) -> ControllerPatch {
    ControllerPatch {
        p_gain: Some(DEFAULT_P_GAIN),
        skid_limit: Some(-0.2),
        awd_rear_bias: Some(1.5),
        slip_limit_front: limits.map(|l| l.0),
        slip_limit_rear: limits.map(|l| l.1),
    }
}

/// A whole-scenario preset: the spec a user's parts are merged over.
pub fn scenario(preset: ScenarioPreset) -> ScenarioSpec {
    match preset {
        // MODEL §13 item 10: the public run script as shipped — robot 2 on clayey-loam soil
        // with the sandy-branch traction-control limits (D1), X_p 1.5, P 1, set depth 0.074 m,
        // 8 km/h.
        ScenarioPreset::ScriptDefault => ScenarioSpec {
            robot: Some(PartSpec::Preset(RobotPreset::Rwd2)),
            soil: Some(PartSpec::Preset(SoilPreset::ClayeyLoam)),
            implement: Some(PartSpec::Patch(ImplementPatch {
                set_depth_m: Some(0.074),
                ..Default::default()
            })),
            cycle: Some(PartSpec::Patch(CyclePatch {
                speed_kmh: Some(8.0),
                ..Default::default()
            })),
            controller: Some(ControllerPatch {
                p_gain: Some(1.0),
                slip_limit_front: Some(0.22),
                slip_limit_rear: Some(0.22),
                awd_rear_bias: Some(1.5),
                skid_limit: None,
            }),
            ..Default::default()
        },
    }
}

/// Traction-control slip limits of a preset robot on a preset soil.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SlipLimits {
    pub slip_limit_front: f64,
    pub slip_limit_rear: f64,
}

/// Every preset with its full values (`tilth presets --json`, the API's `GET /presets`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Catalog {
    pub robots: BTreeMap<String, Robot>,
    pub soils: BTreeMap<String, Soil>,
    pub implements: BTreeMap<String, Implement>,
    pub cycles: BTreeMap<String, Cycle>,
    /// `traction_control_limits[robot][soil]`.
    pub traction_control_limits: BTreeMap<String, BTreeMap<String, SlipLimits>>,
    /// Whole-scenario presets, as the specs they stand for.
    pub scenarios: BTreeMap<String, ScenarioSpec>,
    /// The controller's defaults besides the slip limits.
    pub controller: ControllerPatch,
    pub numerics: Numerics,
    pub options: ModelOptions,
}

/// The whole catalog of presets.
pub fn catalog() -> Catalog {
    fn all<N: Copy + std::fmt::Display, T>(names: &[N], f: fn(N) -> T) -> BTreeMap<String, T> {
        names.iter().map(|&n| (n.to_string(), f(n))).collect()
    }
    let limits = RobotPreset::ALL
        .iter()
        .map(|&r| {
            let per_soil = SoilPreset::ALL
                .iter()
                .map(|&s| {
                    let (front, rear) = slip_limits(r, s);
                    (
                        s.to_string(),
                        SlipLimits {
                            slip_limit_front: front,
                            slip_limit_rear: rear,
                        },
                    )
                })
                .collect();
            (r.to_string(), per_soil)
        })
        .collect();
    Catalog {
        robots: all(RobotPreset::ALL, robot),
        soils: all(SoilPreset::ALL, soil),
        implements: all(ImplementPreset::ALL, implement),
        cycles: all(CyclePreset::ALL, cycle),
        traction_control_limits: limits,
        scenarios: all(ScenarioPreset::ALL, scenario),
        controller: controller(None),
        numerics: numerics(),
        options: options(),
    }
}
