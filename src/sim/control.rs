//! Driver: the reference-speed cycle, the proportional speed controller, traction control and
//! the AWD torque split (MODEL §9).

use super::scenario::{Drive, TractionControlFactor};

/// The deceleration chart of MODEL §9.1: holds the cruise speed until a trigger distance, then
/// ramps down in time; remembers when the ramp began and when it reached zero.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DecelerationChart {
    triggered: bool,
    /// Time the deceleration began (`t_db`).
    pub begin_s: Option<f64>,
    /// First time the clamped target was exactly zero (`end`; 9999 in the reference until then).
    pub end_s: Option<f64>,
}

impl DecelerationChart {
    /// Target speed at time `t` for travelled `distance` (MODEL §9.1 steps 1–4).
    pub fn target(
        &mut self,
        t: f64,
        trigger_m: f64,
        deceleration: f64,
        cruise: f64,
        distance: f64,
    ) -> f64 {
        let v = if distance >= trigger_m {
            if !self.triggered {
                self.triggered = true;
                self.begin_s = Some(t);
            }
            cruise - deceleration * (t - self.begin_s.unwrap_or(t))
        } else {
            cruise
        };
        let v = v.clamp(0.0, cruise);
        if self.triggered && v == 0.0 && self.end_s.is_none() {
            self.end_s = Some(t);
        }
        v
    }

    pub fn triggered(&self) -> bool {
        self.triggered
    }
}

/// Constants of the operation cycle, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleConstants {
    pub settle_s: f64,
    pub pre_speed: f64,
    pub pre_acceleration: f64,
    pub pre_deceleration: f64,
    /// Pre-cycle distance at which its deceleration begins (`pre_decel_begin_dist`).
    pub pre_trigger_m: f64,
    pub main_delay_s: f64,
    pub speed: f64,
    pub acceleration: f64,
    pub deceleration: f64,
    pub distance_m: f64,
}

/// The reference speed generator with its two charts (MODEL §9.1).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CycleReference {
    pub pre: DecelerationChart,
    pub main: DecelerationChart,
}

impl CycleReference {
    /// Reference speed at step time `t` for the pre-cycle and main-cycle distances.
    pub fn reference(
        &mut self,
        c: &CycleConstants,
        t: f64,
        pre_distance: f64,
        main_distance: f64,
    ) -> f64 {
        let pre_ramp = if t >= c.settle_s {
            (c.pre_acceleration * (t - c.settle_s)).clamp(0.0, c.pre_speed)
        } else {
            0.0
        };
        let pre_chart = self.pre.target(
            t,
            c.pre_trigger_m,
            c.pre_deceleration,
            c.pre_speed,
            pre_distance,
        );
        let pre = if pre_distance >= c.pre_trigger_m {
            pre_chart
        } else {
            pre_ramp
        };
        let Some(main_start) = self.main_start(c) else {
            return pre;
        };
        let tau = t - main_start;
        let main_chart = self
            .main
            .target(t, c.distance_m, c.deceleration, c.speed, main_distance);
        if tau < 0.0 {
            pre
        } else if main_distance >= c.distance_m {
            main_chart
        } else {
            (c.acceleration * tau).clamp(0.0, c.speed)
        }
    }

    /// Start of the main cycle t_mc = t_pe + delay, once the pre-cycle has ended.
    pub fn main_start(&self, c: &CycleConstants) -> Option<f64> {
        self.pre.end_s.map(|t_pe| t_pe + c.main_delay_s)
    }
}

/// Proportional speed controller, output in [−1, 1] (MODEL §9.2).
pub fn control_value(p_gain: f64, reference: f64, speed: f64) -> f64 {
    (p_gain * (reference - speed)).clamp(-1.0, 1.0)
}

/// Traction-control settings (MODEL §1.5, §9.3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TractionControl {
    pub slip_limit_front: f64,
    pub slip_limit_rear: f64,
    pub skid_limit: f64,
    pub factor: TractionControlFactor,
    pub awd_rear_bias: f64,
}

/// Per-axle commands held over one step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Commands {
    pub throttle_front: f64,
    pub throttle_rear: f64,
    /// Brake signals in [−1, 0].
    pub brake_front: f64,
    pub brake_rear: f64,
    /// Whether traction control cut a positive command on that axle this step.
    pub limited_front: bool,
    pub limited_rear: bool,
}

/// Reduction factor at slip magnitude `slip` for a limit `limit` > 0 (MODEL §9.3, §12 D8).
fn reduction(slip: f64, limit: f64, kind: TractionControlFactor) -> f64 {
    let r = (2.0 * limit - slip.abs()) / limit;
    match kind {
        TractionControlFactor::Monotone => r.clamp(0.0, 1.0).powi(2),
        TractionControlFactor::Reference => (r * r).clamp(0.0, 1.0),
    }
}

/// AWD split of a control value (MODEL §9.4): (rear, front).
pub fn awd_split(u: f64, rear_bias: f64) -> (f64, f64) {
    if u >= 0.0 {
        let rear = u * (rear_bias - u * (rear_bias - 1.0));
        (rear, 2.0 * u - rear)
    } else {
        (u, u)
    }
}

impl TractionControl {
    /// Throttle and brake commands from the control value and the axle slips (MODEL §9.3–9.4).
    pub fn commands(
        &self,
        drive: Drive,
        u: f64,
        slip_front: f64,
        slip_rear: f64,
        reference: f64,
    ) -> Commands {
        let u = u.clamp(-1.0, 1.0);
        let (rear, front) = if drive == Drive::Awd {
            awd_split(u, self.awd_rear_bias)
        } else {
            (u, u)
        };
        let limit = |c: f64, slip: f64, slip_limit: f64| -> (f64, bool) {
            let c = c.min(1.0);
            if slip > slip_limit && c > 0.0 {
                let f = reduction(slip, slip_limit, self.factor);
                (c * f, f < 1.0)
            } else if slip < self.skid_limit && c <= 0.0 {
                (
                    c * reduction(slip, self.skid_limit.abs(), self.factor),
                    false,
                )
            } else {
                (c, false)
            }
        };
        let (mut front, limited_front) = limit(front, slip_front, self.slip_limit_front);
        let (mut rear, limited_rear) = limit(rear, slip_rear, self.slip_limit_rear);
        match drive {
            Drive::Rwd => front = front.min(0.0),
            Drive::Fwd => rear = rear.min(0.0),
            Drive::Awd => {}
        }
        let gate = |c: f64| if reference > 0.0 { c.max(0.0) } else { 0.0 };
        Commands {
            throttle_front: gate(front),
            throttle_rear: gate(rear),
            brake_front: front.min(0.0),
            brake_rear: rear.min(0.0),
            limited_front: limited_front && drive.drives_front(),
            limited_rear: limited_rear && drive.drives_rear(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn awd_split_matches_model_examples() {
        // MODEL §9.4 with X_p = 1.5: u = 0.1 → 0.145/0.055; 0.5 → 0.625/0.375; 1 → 1/1.
        for (u, r, f) in [(0.1, 0.145, 0.055), (0.5, 0.625, 0.375), (1.0, 1.0, 1.0)] {
            let (rear, front) = awd_split(u, 1.5);
            assert!(
                (rear - r).abs() < 1e-12 && (front - f).abs() < 1e-12,
                "u = {u}"
            );
        }
        assert_eq!(awd_split(0.0, 1.5), (0.0, 0.0));
    }

    #[test]
    fn monotone_and_reference_factors_differ_only_above_twice_the_limit() {
        let lim = 0.2;
        for s in [0.2, 0.25, 0.3, 0.39] {
            assert_eq!(
                reduction(s, lim, TractionControlFactor::Monotone),
                reduction(s, lim, TractionControlFactor::Reference)
            );
        }
        // At 1.5 s_lim: ((2 − 1.5))² = 0.25.
        assert!((reduction(0.3, lim, TractionControlFactor::Monotone) - 0.25).abs() < 1e-12);
        // Above 3 s_lim the reference factor re-opens to 1, the monotone one stays 0.
        assert_eq!(reduction(0.7, lim, TractionControlFactor::Reference), 1.0);
        assert_eq!(reduction(0.7, lim, TractionControlFactor::Monotone), 0.0);
    }

    #[test]
    fn chart_ramps_down_from_the_trigger_and_records_the_end() {
        let mut c = DecelerationChart::default();
        assert_eq!(c.target(1.0, 10.0, 2.0, 4.0, 5.0), 4.0);
        assert_eq!(c.target(2.0, 10.0, 2.0, 4.0, 10.0), 4.0);
        assert_eq!(c.begin_s, Some(2.0));
        assert_eq!(c.target(3.0, 10.0, 2.0, 4.0, 11.0), 2.0);
        assert_eq!(c.end_s, None);
        assert_eq!(c.target(4.0, 10.0, 2.0, 4.0, 11.5), 0.0);
        assert_eq!(c.end_s, Some(4.0));
        assert_eq!(c.target(5.0, 10.0, 2.0, 4.0, 11.5), 0.0);
        assert_eq!(c.end_s, Some(4.0));
    }

    #[test]
    fn rwd_front_axle_only_brakes() {
        let tc = TractionControl {
            slip_limit_front: 0.2,
            slip_limit_rear: 0.2,
            skid_limit: -0.2,
            factor: TractionControlFactor::Monotone,
            awd_rear_bias: 1.5,
        };
        let c = tc.commands(Drive::Rwd, 0.5, 0.0, 0.3, 1.0);
        assert_eq!(c.throttle_front, 0.0);
        assert!((c.throttle_rear - 0.5 * 0.25).abs() < 1e-12);
        assert!(c.limited_rear);
        let b = tc.commands(Drive::Rwd, -0.4, 0.0, 0.0, 0.0);
        assert_eq!(
            (b.brake_front, b.brake_rear, b.throttle_rear),
            (-0.4, -0.4, 0.0)
        );
    }
}
