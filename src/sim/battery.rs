//! Resistive battery: open-circuit voltage and internal resistance against state of discharge
//! (MODEL §10.5).

use super::table::Table1;

#[derive(Debug, Clone)]
pub struct BatteryModel {
    pub open_circuit_voltage: Table1,
    pub resistance_discharge: Table1,
    pub resistance_charge: Table1,
    pub capacity_ah: f64,
    /// For the pack energy (hectares per charge).
    pub nominal_voltage_v: f64,
}

/// The table segments the last look-ups used, to try first at a nearby state of discharge.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BatteryHint {
    open_circuit_voltage: usize,
    discharge: usize,
    charge: usize,
}

/// Battery quantities at one instant.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BatteryState {
    pub open_circuit_voltage_v: f64,
    pub resistance_ohm: f64,
    pub current_a: f64,
}

impl BatteryModel {
    /// Current drawn for terminal power `power_w` at state of discharge `sod` (MODEL §10.5, P-5).
    /// NaN when the pack cannot deliver that power.
    #[inline]
    pub fn state(&self, sod: f64, power_w: f64) -> BatteryState {
        self.state_from(sod, power_w, &mut BatteryHint::default())
    }

    /// `state`, with the table look-ups starting from `hint` (the same values).
    #[inline]
    pub fn state_from(&self, sod: f64, power_w: f64, hint: &mut BatteryHint) -> BatteryState {
        let u = self
            .open_circuit_voltage
            .eval_from(sod, &mut hint.open_circuit_voltage);
        let r = if power_w >= 0.0 {
            self.resistance_discharge
                .eval_from(sod, &mut hint.discharge)
        } else {
            self.resistance_charge.eval_from(sod, &mut hint.charge)
        };
        let current_a = (u - (u * u - 4.0 * r * power_w).sqrt()) / (2.0 * r);
        BatteryState {
            open_circuit_voltage_v: u,
            resistance_ohm: r,
            current_a,
        }
    }

    /// Pack energy at the nominal voltage [Wh].
    pub fn energy_wh(&self) -> f64 {
        self.capacity_ah * self.nominal_voltage_v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn current_satisfies_the_power_balance() {
        let flat = |v: f64| Table1::new(vec![0.0, 1.0], vec![v, v]);
        let b = BatteryModel {
            open_circuit_voltage: flat(50.0),
            resistance_discharge: flat(0.004),
            resistance_charge: flat(0.002),
            capacity_ah: 100.0,
            nominal_voltage_v: 48.0,
        };
        for p in [-3000.0, 0.0, 250.0, 8000.0] {
            let s = b.state(0.3, p);
            // U·I − r·I² = P
            let r = if p >= 0.0 { 0.004 } else { 0.002 };
            assert!(
                (50.0 * s.current_a - r * s.current_a.powi(2) - p).abs() < 1e-9,
                "power {p}"
            );
        }
        assert!(b.state(0.3, 1e6).current_a.is_nan());
        assert_eq!(b.energy_wh(), 4800.0);
    }
}
