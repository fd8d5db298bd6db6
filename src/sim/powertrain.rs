//! Motor, final drive and friction brakes of one axle (MODEL §10.3–10.4).

use super::table::{Table1, Table2};

/// One motor with its inverter: maximum-torque curve and efficiency map.
#[derive(Debug, Clone)]
pub struct MotorModel {
    pub torque_curve: Table1,
    pub efficiency: Table2,
}

/// The drive of one axle.
#[derive(Debug, Clone)]
pub struct AxleDrive {
    /// `None` on an undriven axle (RWD front, FWD rear).
    pub motor: Option<MotorModel>,
    pub ratio: f64,
    pub gear_efficiency: f64,
    /// β_a·F_b,max·R: the friction-brake torque at full brake signal [N·m].
    pub max_brake_torque_nm: f64,
}

/// Torques and powers of one axle at one instant.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AxleState {
    pub motor_speed_rad_s: f64,
    pub motor_torque_nm: f64,
    /// Mechanical motor power P_m.
    pub motor_power_w: f64,
    /// Battery-side motor power P_e.
    pub electrical_power_w: f64,
    /// Final-drive output torque T_gb (wheel side).
    pub gear_torque_nm: f64,
    /// Friction-brake torque T_b (≤ 0).
    pub brake_torque_nm: f64,
    /// T_gb + T_b, driving the wheel spin.
    pub axle_torque_nm: f64,
}

/// The motor-map segments an axle's last look-ups used, to try first at a nearby speed.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MotorHint {
    torque_curve: usize,
    efficiency: (usize, usize),
}

impl AxleDrive {
    /// Axle torques at relative wheel spin `spin` for the held commands: `throttle` ∈ [0, 1] and
    /// `brake` ∈ [−1, 0] (MODEL §10.3–10.4).
    #[inline]
    pub fn state(&self, spin: f64, throttle: f64, brake: f64) -> AxleState {
        self.state_from(spin, throttle, brake, &mut MotorHint::default())
    }

    /// `state`, with the table look-ups starting from `hint` (the same values).
    #[inline]
    pub fn state_from(
        &self,
        spin: f64,
        throttle: f64,
        brake: f64,
        hint: &mut MotorHint,
    ) -> AxleState {
        let brake_demand = brake * self.max_brake_torque_nm;
        let mut s = AxleState::default();
        if let Some(motor) = &self.motor {
            let speed = self.ratio * spin;
            let max_torque = motor
                .torque_curve
                .eval_from(speed.abs(), &mut hint.torque_curve);
            // Regenerative share of the brake demand, limited to the motor's maximum torque.
            let regen = if brake_demand == 0.0 {
                0.0
            } else {
                (brake_demand / (self.gear_efficiency * self.ratio * max_torque)).clamp(-1.0, 0.0)
            };
            let torque = max_torque * (throttle + regen);
            let power = speed * torque;
            // Guard the efficiency against extrapolation far beyond the map (MODEL §10.2). At
            // zero torque (no throttle and no regeneration) every power below is zero whatever
            // η is: the map is not needed.
            let eta = if torque == 0.0 {
                1.0
            } else {
                motor
                    .efficiency
                    .eval_from(speed.abs(), torque.abs(), &mut hint.efficiency)
                    .clamp(0.01, 1.0)
            };
            let (electrical, gear) = if power >= 0.0 {
                (power / eta, self.gear_efficiency * self.ratio * torque)
            } else {
                (power * eta, self.ratio * torque / self.gear_efficiency)
            };
            s.motor_speed_rad_s = speed;
            s.motor_torque_nm = torque;
            s.motor_power_w = power;
            s.electrical_power_w = electrical;
            s.gear_torque_nm = gear;
        }
        // Friction brake tops up what regeneration does not deliver.
        s.brake_torque_nm = (brake_demand - s.gear_torque_nm.min(0.0)).min(0.0);
        s.axle_torque_nm = s.gear_torque_nm + s.brake_torque_nm;
        s
    }
}
