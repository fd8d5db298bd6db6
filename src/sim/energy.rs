//! Energy accounting over the main cycle (MODEL §11.2, §11.4).

use super::engine::{State, ix};
use super::outcome::Losses;

/// Joules to watt-hours.
pub const J_PER_WH: f64 = 3600.0;

/// Energy flows between two states [Wh].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnergyWindow {
    pub battery_wh: f64,
    pub losses: Losses,
    pub regenerated_wh: f64,
    pub mechanical_change_wh: f64,
}

impl EnergyWindow {
    /// Flows from `start` to `end`; `mechanical_*` are the mechanical energies at both ends [J].
    pub fn between(start: &State, end: &State, mechanical_start: f64, mechanical_end: f64) -> Self {
        let delta = |i: usize| (end[i] - start[i]) / J_PER_WH;
        let losses = Losses {
            // Power into the contacts minus the power the tire forces deliver to the body.
            robot_tires_wh: delta(ix::AXLE_INPUT) - delta(ix::BODY_POWER),
            harrow_tires_wh: delta(ix::HARROW_TIRE_LOSS),
            tines_wh: delta(ix::TINE_WORK),
            motor_wh: delta(ix::MOTOR_LOSS),
            drivetrain_wh: delta(ix::GEAR_LOSS),
            brakes_wh: delta(ix::BRAKE_LOSS),
            battery_wh: delta(ix::BATTERY_LOSS),
            auxiliary_wh: delta(ix::AUXILIARY),
        };
        EnergyWindow {
            battery_wh: delta(ix::BATTERY_ENERGY),
            losses,
            regenerated_wh: delta(ix::REGENERATED),
            mechanical_change_wh: (mechanical_end - mechanical_start) / J_PER_WH,
        }
    }

    /// (battery − Σ losses − ΔE_mech) / battery, dimensionless (MODEL §11.4).
    pub fn residual(&self) -> f64 {
        (self.battery_wh - self.losses.total_wh() - self.mechanical_change_wh) / self.battery_wh
    }
}

/// kWh per hectare from Wh per km for an implement of working width `width_m` (MODEL §11.2):
/// 1 km of travel covers width·1000 m² = width/10 ha.
pub fn kwh_per_ha(wh_per_km: f64, width_m: f64) -> f64 {
    wh_per_km / (1000.0 * width_m / 10.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_harrow_area_factor_is_130() {
        // MODEL §11.2: kWh/ha = (Wh/km)/130 for 1.3 m.
        assert!((kwh_per_ha(650.0, 1.3) - 5.0).abs() < 1e-12);
    }
}
