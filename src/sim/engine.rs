//! The time loop (MODEL §2): every major step computes the held (discrete) quantities once from
//! the state at t_k (§2.4–2.5), then integrates the continuous states with ode3 (§2.3).

use super::battery::BatteryHint;
use super::body::{self, AxleForces, HitchSystem};
use super::control::{Commands, CycleReference, control_value};
use super::kinematics::{Rotation, TineRowPose, Vec2, point_velocity, wheel_point};
use super::model::{G, MAX_TINE_ROWS, Model, SPAWN_DEPTH_M, START_X_M, TineRowGeometry};
use super::outcome::Sample;
use super::powertrain::{AxleState, MotorHint};
use super::scenario::Drive;
use super::terrain::{ExitPoint, OffGrid, Terrain};
use super::tine::{TineAngles, TineForce, TineShear, TineSoil, draft_force_with};
use super::wheel_soil::{
    Angles, ContactForces, TireInstance, apply_low_speed_rules, contact_forces_with, slip_ratio,
};

/// Indices of the continuous state vector (MODEL §2.1) and of the energy integrals of §11.4.
pub mod ix {
    pub const X: usize = 0;
    pub const Z: usize = 1;
    pub const VX: usize = 2;
    pub const VZ: usize = 3;
    pub const PITCH: usize = 4;
    pub const OMEGA: usize = 5;
    pub const SPIN_FRONT: usize = 6;
    pub const SPIN_REAR: usize = 7;
    pub const SPIN_HARROW: usize = 8;
    pub const HARROW_PITCH: usize = 9;
    pub const HARROW_OMEGA: usize = 10;
    pub const SOD: usize = 11;
    /// Battery energy drawn E_b [J].
    pub const BATTERY_ENERGY: usize = 12;
    pub const BATTERY_LOSS: usize = 13;
    pub const PRE_DISTANCE: usize = 14;
    pub const MAIN_DISTANCE: usize = 15;
    pub const AUXILIARY: usize = 16;
    pub const MOTOR_LOSS: usize = 17;
    pub const GEAR_LOSS: usize = 18;
    pub const BRAKE_LOSS: usize = 19;
    /// ∫ Σ 2T·ω_w: power the robot axles put into the contacts.
    pub const AXLE_INPUT: usize = 20;
    /// ∫ (F_X v_x + F_Z v_z + M_0 ω): power the robot tire forces deliver to the body.
    pub const BODY_POWER: usize = 21;
    pub const HARROW_TIRE_LOSS: usize = 22;
    pub const TINE_WORK: usize = 23;
    pub const REGENERATED: usize = 24;
    pub const LEN: usize = 25;
}

pub type State = [f64; ix::LEN];

/// Initial state at spawn (MODEL §2.1, §2.6).
pub fn initial_state(m: &Model) -> State {
    let mut y = [0.0; ix::LEN];
    y[ix::X] = START_X_M;
    y[ix::Z] = m.cog_height - SPAWN_DEPTH_M;
    y[ix::SOD] = m.initial_sod;
    y
}

/// Quantities held constant over one step (MODEL §2.4).
#[derive(Debug, Clone, Copy, Default)]
pub struct Held {
    pub a_x: f64,
    pub a_z: f64,
    pub alpha: f64,
    pub alpha_harrow: f64,
    /// Σ vertical and Σ longitudinal forces on the robot incl. the hook, and the CoG position at
    /// t_k, for the in-step pitch acceleration of MODEL §7.2.
    pub sum_fz: f64,
    pub sum_fx: f64,
    pub x_k: f64,
    pub z_k: f64,
    /// Per-tire reaction torques T.
    pub torque_front: f64,
    pub torque_rear: f64,
    pub torque_harrow: f64,
    pub commands: Commands,
    pub main_start: Option<f64>,
    // For the energy integrals.
    pub robot_fx: f64,
    pub robot_fz: f64,
    pub robot_moment: f64,
    /// Hook point relative to the robot CoG, harrow CoG relative to the hook.
    pub hook_offset: Vec2,
    pub harrow_cog_offset: Vec2,
    /// Harrow-tire and tine forces on the harrow (totals, and moments about its CoG).
    pub harrow_tire_fx: f64,
    pub harrow_tire_fz: f64,
    pub harrow_tire_moment: f64,
    pub tine_fx: f64,
    pub tine_fz: f64,
    pub tine_moment: f64,
}

/// Everything the discrete part of one step computes, for the outputs.
#[derive(Debug, Clone, Copy, Default)]
pub struct Discrete {
    pub held: Held,
    pub reference: f64,
    pub slip_front: f64,
    pub slip_rear: f64,
    pub slip_harrow: f64,
    pub front: AxleForces,
    pub rear: AxleForces,
    pub harrow: AxleForces,
    pub front_bottom_z: f64,
    pub rear_bottom_z: f64,
    pub rear_rut_z: f64,
    pub harrow_bottom_z: f64,
    pub hook_x: f64,
    pub hook_z: f64,
    pub tine_fx: [f64; MAX_TINE_ROWS],
    pub tine_fz: [f64; MAX_TINE_ROWS],
    pub tine_tip_z: [f64; MAX_TINE_ROWS],
}

/// Why a step could not be computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepError {
    OffGrid(OffGrid),
    Singular,
}

impl From<OffGrid> for StepError {
    fn from(e: OffGrid) -> Self {
        StepError::OffGrid(e)
    }
}

/// Per-tire forces of one instance with its rules applied (MODEL §4, §4.10).
#[allow(clippy::too_many_arguments)]
fn tire(
    m: &Model,
    instance: TireInstance,
    h: f64,
    slip: f64,
    speed: f64,
    spin: f64,
    radius: f64,
    width: f64,
    soil: &super::wheel_soil::ContactSoil,
) -> ContactForces {
    // The dynamics use only the sines and cosines of the application angles (MODEL §4.9).
    let mut f = contact_forces_with(
        h,
        slip,
        speed,
        radius,
        width,
        soil,
        &m.tire,
        &m.rule,
        Angles::SinCosOnly,
    );
    let low_speed_factor = match instance {
        TireInstance::Front => m.drive != Drive::Fwd,
        TireInstance::Rear => m.drive == Drive::Fwd,
        TireInstance::Harrow => true,
    };
    apply_low_speed_rules(&mut f, instance, speed, spin, low_speed_factor);
    f
}

/// Row-total Söhne forces: the normal tines in virgin soil below z = 0, the rut tines in the
/// two-pass rut soil (MODEL §6.5, §8.6). Magnitudes.
#[allow(clippy::too_many_arguments)]
fn row_force(
    m: &Model,
    shear: &TineShear,
    row: &TineRowGeometry,
    depth: f64,
    rut_depth: f64,
    rut_cohesion: f64,
    speed: f64,
    angle_sin_cos: (f64, f64),
) -> TineForce {
    let (tines, rut_tines) = (row.tines, row.rut_tines);
    let g = G;
    let angles = TineAngles::with_shear_sin_cos(angle_sin_cos, shear, m.tine_soil.tine_friction);
    let normal = draft_force_with(
        &angles,
        depth,
        speed,
        m.tine_width,
        m.tine_length,
        &m.tine_soil,
        g,
    );
    let rut_soil = TineSoil {
        cohesion_pa: rut_cohesion,
        ..m.tine_soil
    };
    let rut = draft_force_with(
        &angles,
        rut_depth,
        speed,
        m.tine_width,
        m.tine_length,
        &rut_soil,
        g,
    );
    TineForce {
        x: (tines - rut_tines) * normal.x + rut_tines * rut.x,
        z: (tines - rut_tines) * normal.z + rut_tines * rut.z,
    }
}

/// The discrete part of a step at time `t` (MODEL §2.5 steps 1–10). Updates the ground grids and
/// the cycle charts.
pub fn discrete_step(
    m: &Model,
    t: f64,
    y: &State,
    terrain: &mut Terrain,
    cycle: &mut CycleReference,
) -> Result<Discrete, StepError> {
    let c = Vec2::new(y[ix::X], y[ix::Z]);
    let v = Vec2::new(y[ix::VX], y[ix::VZ]);
    let (omega, omega_t) = (y[ix::OMEGA], y[ix::HARROW_OMEGA]);
    let (spin_f, spin_r, spin_h) = (y[ix::SPIN_FRONT], y[ix::SPIN_REAR], y[ix::SPIN_HARROW]);
    let speed = v.x;

    // 1. Kinematics (MODEL §3).
    let rot = Rotation::new(y[ix::PITCH]);
    let front = wheel_point(c + rot.apply(m.front_wheel), m.radius, c, v, omega);
    let rear = wheel_point(c + rot.apply(m.rear_wheel), m.radius, c, v, omega);
    let hook_offset = rot.apply(m.hook);
    let k = c + hook_offset;
    let v_k = point_velocity(v, omega, hook_offset);
    let rot_t = Rotation::new(y[ix::HARROW_PITCH]);
    let harrow_cog = k + rot_t.apply(m.harrow_cog);
    let harrow_wheel = wheel_point(
        k + rot_t.apply(m.harrow_wheel),
        m.harrow_radius,
        k,
        v_k,
        omega_t,
    );
    let mut rows = [TineRowPose::default(); MAX_TINE_ROWS];
    for (pose, g) in rows.iter_mut().zip(&m.rows[..m.row_count]) {
        let tip = k + rot_t.apply(g.tip);
        let top = k + rot_t.apply(g.top);
        let tip_velocity = point_velocity(v_k, omega_t, tip - k);
        *pose = super::kinematics::tine_row_pose(tip, top, tip_velocity, m.reference_tine_angle);
    }

    // 2. Slip ratios (MODEL §5): absolute wheel speed = spin + body pitch rate.
    let slip_front = slip_ratio(
        m.radius,
        speed,
        front.velocity.x,
        spin_f + omega,
        m.slip_blend_robot,
    );
    let slip_rear = slip_ratio(
        m.radius,
        speed,
        rear.velocity.x,
        spin_r + omega,
        m.slip_blend_robot,
    );
    let slip_harrow = slip_ratio(
        m.harrow_radius,
        speed,
        harrow_wheel.velocity.x,
        spin_h + omega_t,
        m.slip_blend_harrow,
    );

    // 3. Ground reads (MODEL §6.3): rut height and rut soil under the rear wheel.
    let rut = terrain
        .rear
        .mean_round(rear.bottom.x - m.radius, rear.bottom.x + m.radius)?;
    let rear_soil = m
        .soil
        .with_rut(rut.cohesion_pa, rut.unit_weight_n_m3, rut.shear_modulus_m);

    // 4.–5. Tire forces, damping and application points (MODEL §4, §7.3, §8.2).
    let tf = tire(
        m,
        TireInstance::Front,
        front.bottom.z,
        slip_front,
        speed,
        spin_f,
        m.radius,
        m.width,
        &m.soil,
    );
    let tr = tire(
        m,
        TireInstance::Rear,
        rear.bottom.z - rut.height_m,
        slip_rear,
        speed,
        spin_r,
        m.radius,
        m.width,
        &rear_soil,
    );
    let th = tire(
        m,
        TireInstance::Harrow,
        harrow_wheel.bottom.z,
        slip_harrow,
        speed,
        spin_h,
        m.harrow_radius,
        m.harrow_width,
        &m.soil,
    );
    let damping = |bottom_z: f64, vz: f64, gain: f64| if bottom_z > 0.0 { 0.0 } else { gain * vz };
    let fa = body::robot_axle(
        &tf,
        front.bottom,
        m.radius,
        damping(front.bottom.z, front.velocity.z, m.axle_damping),
    );
    let ra = body::robot_axle(
        &tr,
        rear.bottom,
        m.radius,
        damping(rear.bottom.z, rear.velocity.z, m.axle_damping),
    );
    let harrow_damping = damping(
        harrow_wheel.bottom.z,
        harrow_wheel.velocity.z,
        m.harrow_damping,
    );
    let ha = body::harrow_axle(&th, harrow_wheel.bottom, m.harrow_radius, harrow_damping);

    // 6. Tines (MODEL §6.4 step 3, §8.5–8.6), forces on the harrow.
    let mut tine_fx = [0.0; MAX_TINE_ROWS];
    let mut tine_fz = [0.0; MAX_TINE_ROWS];
    let mut tine_tip_z = [0.0; MAX_TINE_ROWS];
    let (mut rows_fx, mut rows_fz, mut rows_moment) = (0.0, 0.0, 0.0);
    let shear = &m.tine_shear;
    // A raised implement's tines are out of the soil: no forces, depth 0.
    let working_rows = if m.tines_raised { 0 } else { m.row_count };
    for i in 0..working_rows {
        let p = &rows[i];
        let g = &m.rows[i];
        let ground = terrain.tine.mean_at_tip(p.tip.x)?;
        let vt = p.tip_velocity.x;
        let (mut fx, mut fz) = (0.0, 0.0);
        if vt > 0.0 {
            let f = row_force(
                m,
                shear,
                g,
                -p.tip.z,
                -(p.tip.z - ground.height_m),
                ground.cohesion_pa,
                vt,
                p.angle_sin_cos,
            );
            let gate = super::fastmath::tanh(10.0 * vt);
            fx = -gate * f.x;
            fz = -gate * f.z;
        }
        if p.tip.z <= 0.0 {
            fz -= m.tine_damping * p.tip_velocity.z;
        }
        rows_fx += fx;
        rows_fz += fz;
        rows_moment +=
            fx * (p.force_point.z - harrow_cog.z) + fz * (harrow_cog.x - p.force_point.x);
        tine_fx[i] = fx;
        tine_fz[i] = fz;
        tine_tip_z[i] = p.tip.z;
    }
    let harrow_tire_moment = ha.moment_about(harrow_cog);

    // 7. Driver (MODEL §9).
    let reference = cycle.reference(&m.cycle, t, y[ix::PRE_DISTANCE], y[ix::MAIN_DISTANCE]);
    let u = control_value(m.p_gain, reference, speed);
    let commands = m
        .traction
        .commands(m.drive, u, slip_front, slip_rear, reference);

    // 8. The hitch: the coupled linear system (MODEL §8.3).
    let robot_fx = fa.longitudinal() + ra.longitudinal();
    let robot_fz = fa.vertical() + ra.vertical();
    let robot_moment = fa.moment_about(c) + ra.moment_about(c);
    let sol = HitchSystem {
        robot_mass: m.mass,
        robot_pitch_inertia: m.pitch_inertia,
        harrow_mass: m.harrow_mass,
        harrow_pitch_inertia: m.harrow_inertia,
        g: G,
        r: hook_offset,
        q: k - harrow_cog,
        omega,
        omega_harrow: omega_t,
        robot_fx,
        robot_fz,
        robot_moment,
        harrow_fx: ha.longitudinal() + rows_fx,
        harrow_fz: ha.vertical() + rows_fz,
        harrow_moment: harrow_tire_moment + rows_moment,
    }
    .solve()
    .ok_or(StepError::Singular)?;

    // 9. Ground updates (MODEL §6.2, §6.4): visible to the readers from the next step.
    let (sin_b, cos_b) = super::fastmath::sin_cos(m.tire.exit_angle_rad);
    let exit = |bottom: Vec2| ExitPoint {
        x_m: bottom.x + m.radius * sin_b,
        z_m: bottom.z + m.radius * (1.0 - cos_b),
    };
    let front_exit = exit(front.bottom);
    let second_exit = if m.second_pass_rear {
        exit(rear.bottom)
    } else {
        front_exit
    };
    terrain.update(front_exit, slip_front, second_exit, slip_rear)?;

    let held = Held {
        a_x: sol.a_x,
        a_z: sol.a_z,
        alpha: sol.alpha,
        alpha_harrow: sol.alpha_harrow,
        sum_fz: robot_fz - sol.hook_z,
        sum_fx: robot_fx - sol.hook_x,
        x_k: c.x,
        z_k: c.z,
        torque_front: tf.torque_nm,
        torque_rear: tr.torque_nm,
        torque_harrow: th.torque_nm,
        commands,
        main_start: cycle.main_start(&m.cycle),
        robot_fx,
        robot_fz,
        robot_moment,
        hook_offset,
        harrow_cog_offset: (harrow_cog - k),
        harrow_tire_fx: ha.longitudinal(),
        harrow_tire_fz: ha.vertical(),
        harrow_tire_moment,
        tine_fx: rows_fx,
        tine_fz: rows_fz,
        tine_moment: rows_moment,
    };
    Ok(Discrete {
        held,
        reference,
        slip_front,
        slip_rear,
        slip_harrow,
        front: fa,
        rear: ra,
        harrow: ha,
        front_bottom_z: front.bottom.z,
        rear_bottom_z: rear.bottom.z,
        rear_rut_z: rut.height_m,
        harrow_bottom_z: harrow_wheel.bottom.z,
        hook_x: sol.hook_x,
        hook_z: sol.hook_z,
        tine_fx,
        tine_fz,
        tine_tip_z,
    })
}

/// Motor, final drive and brakes of both axles at the (clamped, ≥ 0) wheel spins of `y` for the
/// held commands (MODEL §10.3–10.4).
#[inline]
pub fn axle_states(m: &Model, y: &State, cmd: &Commands) -> (AxleState, AxleState) {
    axle_states_from(m, y, cmd, &mut StageHints::default())
}

/// `axle_states`, with the table look-ups starting from `hints` (the same values).
#[inline]
pub fn axle_states_from(
    m: &Model,
    y: &State,
    cmd: &Commands,
    hints: &mut StageHints,
) -> (AxleState, AxleState) {
    let front = m.front_drive.state_from(
        y[ix::SPIN_FRONT].max(0.0),
        cmd.throttle_front,
        cmd.brake_front,
        &mut hints.front,
    );
    let rear = m.rear_drive.state_from(
        y[ix::SPIN_REAR].max(0.0),
        cmd.throttle_rear,
        cmd.brake_rear,
        &mut hints.rear,
    );
    (front, rear)
}

/// Spin derivative of a saturating (≥ 0) integrator (MODEL §2.3, §7.4).
#[inline]
fn spin_rate(spin: f64, torque: f64, inertia: f64) -> f64 {
    let d = torque / inertia;
    if spin <= 0.0 && d < 0.0 { 0.0 } else { d }
}

/// Table segments the previous stage's look-ups used (motor maps, battery tables): the three
/// stages of a step evaluate them at nearly the same speeds.
#[derive(Debug, Clone, Copy, Default)]
pub struct StageHints {
    front: MotorHint,
    rear: MotorHint,
    battery: BatteryHint,
}

/// Continuous derivatives at a stage (MODEL §2.4): held forces, continuous motor torque, battery,
/// distances and energy integrals.
pub fn derivatives(m: &Model, t: f64, y: &State, held: &Held) -> State {
    derivatives_from(m, t, y, held, &mut StageHints::default())
}

/// `derivatives`, with the table look-ups starting from `hints` (the same values).
pub fn derivatives_from(
    m: &Model,
    t: f64,
    y: &State,
    held: &Held,
    hints: &mut StageHints,
) -> State {
    derivatives_and_axles(m, t, y, held, hints).0
}

/// `derivatives_from`, with the axle states (`axle_states` at `y`) it found on the way.
#[inline]
fn derivatives_and_axles(
    m: &Model,
    t: f64,
    y: &State,
    held: &Held,
    hints: &mut StageHints,
) -> (State, (AxleState, AxleState)) {
    let mut d = [0.0; ix::LEN];
    let (vx, vz, omega, omega_t) = (y[ix::VX], y[ix::VZ], y[ix::OMEGA], y[ix::HARROW_OMEGA]);
    d[ix::X] = vx;
    d[ix::Z] = vz;
    d[ix::VX] = held.a_x;
    d[ix::VZ] = held.a_z;
    d[ix::PITCH] = omega;
    // MODEL §7.2: moment arms follow the continuous CoG position, forces are held.
    d[ix::OMEGA] = held.alpha
        + if m.continuous_pitch_arms {
            ((y[ix::X] - held.x_k) * held.sum_fz - (y[ix::Z] - held.z_k) * held.sum_fx)
                / m.pitch_inertia
        } else {
            0.0
        };
    d[ix::HARROW_PITCH] = omega_t;
    d[ix::HARROW_OMEGA] = held.alpha_harrow;

    // Stage values of saturating integrators are clamped at 0.
    let spin_f = y[ix::SPIN_FRONT].max(0.0);
    let spin_r = y[ix::SPIN_REAR].max(0.0);
    let spin_h = y[ix::SPIN_HARROW].max(0.0);
    let cmd = &held.commands;
    let front = m.front_drive.state_from(
        spin_f,
        cmd.throttle_front,
        cmd.brake_front,
        &mut hints.front,
    );
    let rear = m
        .rear_drive
        .state_from(spin_r, cmd.throttle_rear, cmd.brake_rear, &mut hints.rear);
    d[ix::SPIN_FRONT] = spin_rate(
        spin_f,
        front.axle_torque_nm - 2.0 * held.torque_front,
        m.front_inertia,
    );
    d[ix::SPIN_REAR] = spin_rate(
        spin_r,
        rear.axle_torque_nm - 2.0 * held.torque_rear,
        m.rear_inertia,
    );
    d[ix::SPIN_HARROW] = spin_rate(spin_h, -2.0 * held.torque_harrow, m.harrow_wheel_inertia);

    // MODEL §10.5: battery.
    let power = m.auxiliary_w + front.electrical_power_w + rear.electrical_power_w;
    let b = m.battery.state_from(y[ix::SOD], power, &mut hints.battery);
    d[ix::SOD] = b.current_a / (3600.0 * m.battery.capacity_ah);
    d[ix::BATTERY_ENERGY] = b.open_circuit_voltage_v * b.current_a;
    d[ix::BATTERY_LOSS] = b.resistance_ohm * b.current_a * b.current_a;

    // MODEL §9.1: distances.
    d[ix::PRE_DISTANCE] = vx;
    d[ix::MAIN_DISTANCE] = if held.main_start.is_some_and(|s| t > s) {
        vx
    } else {
        0.0
    };

    // MODEL §11.4: energy integrals.
    d[ix::AUXILIARY] = m.auxiliary_w;
    d[ix::MOTOR_LOSS] = (front.electrical_power_w - front.motor_power_w)
        + (rear.electrical_power_w - rear.motor_power_w);
    d[ix::GEAR_LOSS] = (front.motor_power_w - front.gear_torque_nm * spin_f)
        + (rear.motor_power_w - rear.gear_torque_nm * spin_r);
    d[ix::BRAKE_LOSS] = -(front.brake_torque_nm * spin_f + rear.brake_torque_nm * spin_r);
    d[ix::AXLE_INPUT] = 2.0 * (held.torque_front * spin_f + held.torque_rear * spin_r);
    d[ix::BODY_POWER] = held.robot_fx * vx + held.robot_fz * vz + held.robot_moment * omega;
    // Harrow tires and tines as the robot tires: power into the contacts minus the power their
    // forces and moments deliver to the harrow body (moving with its CoG velocity v_T).
    let v_k = point_velocity(Vec2::new(vx, vz), omega, held.hook_offset);
    let v_t = point_velocity(v_k, omega_t, held.harrow_cog_offset);
    let harrow_tire_power = held.harrow_tire_fx * v_t.x
        + held.harrow_tire_fz * v_t.z
        + held.harrow_tire_moment * omega_t;
    d[ix::HARROW_TIRE_LOSS] = 2.0 * held.torque_harrow * spin_h - harrow_tire_power;
    d[ix::TINE_WORK] = -(held.tine_fx * v_t.x + held.tine_fz * v_t.z + held.tine_moment * omega_t);
    d[ix::REGENERATED] = (-front.electrical_power_w).max(0.0) + (-rear.electrical_power_w).max(0.0);
    (d, (front, rear))
}

const SPINS: [usize; 3] = [ix::SPIN_FRONT, ix::SPIN_REAR, ix::SPIN_HARROW];

/// y + dt·k, built in place (a copy of `y` first would be a call to memcpy).
#[inline]
fn stage(y: &State, k: &State, dt: f64) -> State {
    std::array::from_fn(|i| y[i] + dt * k[i])
}

/// One ode3 (Bogacki–Shampine) step with the held quantities (MODEL §2.3).
pub fn ode3(m: &Model, t: f64, y: &State, held: &Held) -> State {
    ode3_from(m, t, y, held, &mut StageHints::default())
}

/// `ode3`, with the table look-ups starting from `hints` and leaving the segments of the last
/// stage there: the next step's stages, at nearly the same speeds, mostly find them again.
pub fn ode3_from(m: &Model, t: f64, y: &State, held: &Held, hints: &mut StageHints) -> State {
    ode3_and_axles(m, t, y, held, hints).0
}

/// `ode3_from`, with the axle states at `y` (those of `axle_states`, found by the first stage):
/// the run's averages need them too.
pub fn ode3_and_axles(
    m: &Model,
    t: f64,
    y: &State,
    held: &Held,
    hints: &mut StageHints,
) -> (State, (AxleState, AxleState)) {
    let h = m.h;
    let (k1, axles) = derivatives_and_axles(m, t, y, held, hints);
    let k2 = derivatives_from(m, t + 0.5 * h, &stage(y, &k1, 0.5 * h), held, hints);
    let k3 = derivatives_from(m, t + 0.75 * h, &stage(y, &k2, 0.75 * h), held, hints);
    let mut out: State = std::array::from_fn(|i| {
        y[i] + h * (2.0 / 9.0 * k1[i] + 1.0 / 3.0 * k2[i] + 4.0 / 9.0 * k3[i])
    });
    for i in SPINS {
        out[i] = out[i].max(0.0);
    }
    (out, axles)
}

/// Kinetic and potential energy of robot, wheels and harrow [J].
pub fn mechanical_energy(m: &Model, y: &State) -> f64 {
    let v = Vec2::new(y[ix::VX], y[ix::VZ]);
    let omega = y[ix::OMEGA];
    let omega_t = y[ix::HARROW_OMEGA];
    let robot = 0.5 * m.mass * (v.x * v.x + v.z * v.z)
        + 0.5 * m.pitch_inertia * omega * omega
        + m.mass * G * y[ix::Z];
    let wheels = 0.5
        * (m.front_inertia * y[ix::SPIN_FRONT].powi(2)
            + m.rear_inertia * y[ix::SPIN_REAR].powi(2)
            + m.harrow_wheel_inertia * y[ix::SPIN_HARROW].powi(2));
    let hook_offset = Rotation::new(y[ix::PITCH]).apply(m.hook);
    let v_k = point_velocity(v, omega, hook_offset);
    let cog_offset = Rotation::new(y[ix::HARROW_PITCH]).apply(m.harrow_cog);
    let v_t = point_velocity(v_k, omega_t, cog_offset);
    let cog_z = y[ix::Z] + hook_offset.z + cog_offset.z;
    let harrow = 0.5 * m.harrow_mass * (v_t.x * v_t.x + v_t.z * v_t.z)
        + 0.5 * m.harrow_inertia * omega_t * omega_t
        + m.harrow_mass * G * cog_z;
    robot + wheels + harrow
}

/// The series sample of one step.
pub fn sample(m: &Model, t: f64, y: &State, d: &Discrete) -> Sample {
    use super::outcome::{BASE_CHANNELS, MAX_CHANNELS, ROW_CHANNELS};
    let cmd = &d.held.commands;
    let (front, rear) = axle_states(m, y, cmd);
    let power = m.auxiliary_w + front.electrical_power_w + rear.electrical_power_w;
    let b = m.battery.state(y[ix::SOD], power);
    // In the order of `outcome::CHANNELS`.
    let base: [f64; BASE_CHANNELS] = [
        t,
        3.6 * d.reference,
        3.6 * y[ix::VX],
        y[ix::X],
        y[ix::MAIN_DISTANCE],
        d.slip_front,
        d.slip_rear,
        d.slip_harrow,
        d.front.longitudinal(),
        d.rear.longitudinal(),
        d.harrow.longitudinal(),
        d.front.vertical(),
        d.rear.vertical(),
        d.harrow.vertical(),
        -d.front_bottom_z,
        -(d.rear_bottom_z - d.rear_rut_z),
        -d.harrow_bottom_z,
        // MODEL's F_hook on the robot is (−hook_x, −hook_z): the draft resists, the load presses.
        d.hook_x,
        -d.hook_z,
        y[ix::PITCH],
        y[ix::HARROW_PITCH],
        front.motor_torque_nm,
        rear.motor_torque_nm,
        front.motor_power_w,
        rear.motor_power_w,
        power,
        b.current_a,
        1.0 - y[ix::SOD],
        cmd.throttle_front,
        cmd.throttle_rear,
        cmd.brake_front,
        cmd.brake_rear,
    ];
    let mut s = [0.0; MAX_CHANNELS];
    s[..BASE_CHANNELS].copy_from_slice(&base);
    for row in 0..m.row_count {
        let at = BASE_CHANNELS + ROW_CHANNELS * row;
        s[at] = -d.tine_tip_z[row];
        s[at + 1] = -d.tine_fx[row];
        s[at + 2] = d.tine_fz[row];
    }
    s
}
