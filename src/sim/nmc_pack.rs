//! NMC/graphite lithium-ion battery pack: open-circuit voltage and internal DC
//! resistance versus state of discharge (SOD: 0 = full, 1 = empty).
//!
//! Pack = `cells_in_series` parallel groups in series; each group is as many
//! pouch cells in parallel as needed to reach the requested capacity. Voltages
//! add in series, resistances add in series and divide in parallel.

#[derive(Debug, Clone, PartialEq)]
pub struct PackTables {
    pub state_of_discharge: Vec<f64>,
    pub open_circuit_voltage_v: Vec<f64>,
    pub resistance_discharge_ohm: Vec<f64>,
    pub resistance_charge_ohm: Vec<f64>,
    pub capacity_ah: f64,
    pub nominal_voltage_v: f64,
}

// ---- Cell open-circuit voltage ------------------------------------------------
//
// Per-cell OCV as a function of state of charge s = 1 − SOD, a Nernst-like
// empirical form (in the spirit of the Shepherd / combined battery models):
//
//   V(s) = E0 + K·s + N·ln((s + ε) / (1 − s + ε)) − D·exp(−s/τ)
//
// * E0 + K·s         : the sloping NMC plateau (NMC has no flat plateau like
//                      LFP; the OCV falls steadily by ≈ 0.5 V over the range);
// * N·ln(..)         : Nernst-type activity term, steepens both ends of the
//                      curve (ε keeps it finite at s = 0 and s = 1);
// * −D·exp(−s/τ)     : the sharp "knee" near empty where the cathode becomes
//                      fully lithiated.
//
// With the constants below: V(full) ≈ 4.18 V, V(50 %) ≈ 3.75 V, V(empty) ≈ 3.11 V.

/// Plateau offset [V].
const OCV_E0_V: f64 = 3.497;
/// Plateau slope [V per unit state of charge].
const OCV_SLOPE_V: f64 = 0.5;
/// Nernst-like term amplitude [V].
const OCV_NERNST_V: f64 = 0.06;
/// Nernst term regularisation (dimensionless).
const OCV_NERNST_EPS: f64 = 0.05;
/// Empty-end knee depth [V].
const OCV_KNEE_V: f64 = 0.2;
/// Empty-end knee width (state of charge).
const OCV_KNEE_TAU: f64 = 0.04;

// ---- Cell resistance ----------------------------------------------------------

/// Area-specific DC resistance expressed per capacity: a 100 Ah NMC pouch cell
/// has ≈ 1.0 mΩ (10 s pulse, 25 °C, mid SOD), and the resistance of a cell
/// scales inversely with its capacity (electrode area), so
/// R_cell = SPECIFIC / capacity_cell. Units: Ω·Ah.
const SPECIFIC_RESISTANCE_OHM_AH: f64 = 1.0e-3 * 100.0;

/// Nominal capacity of one pouch cell [Ah]; used to size the parallel groups.
/// (The pack resistance does not depend on it: n_p cells of C/n_p each give
/// SPECIFIC/C per group either way.)
const POUCH_CELL_NOMINAL_AH: f64 = 60.0;

/// Resistance rise near full (SOD → 0): charge-transfer resistance grows at
/// high delithiation of the cathode. Amplitude and width in SOD.
const R_FULL_RISE: f64 = 0.12;
const R_FULL_WIDTH: f64 = 0.15;

/// Resistance rise near empty (SOD → 1): solid-state diffusion limitation in
/// the nearly fully lithiated NMC; modelled as RISE·SOD⁴ (+50 % at empty).
const R_EMPTY_RISE: f64 = 0.5;

/// Charge resistance relative to discharge: 5 % higher across the range
/// (slower lithium intercalation into graphite), rising by a further 10 % near
/// full where charge acceptance is poorest. A modelling choice, not measured.
const R_CHARGE_BASE_FACTOR: f64 = 1.05;
const R_CHARGE_FULL_RISE: f64 = 0.10;
const R_CHARGE_FULL_WIDTH: f64 = 0.1;

/// Number of SOD breakpoints (0, 0.1, ..., 1).
const TABLE_POINTS: usize = 11;

/// Per-cell OCV [V] at a state of discharge in [0, 1].
fn cell_ocv_v(sod: f64) -> f64 {
    let s = 1.0 - sod;
    OCV_E0_V
        + OCV_SLOPE_V * s
        + OCV_NERNST_V * ((s + OCV_NERNST_EPS) / (1.0 - s + OCV_NERNST_EPS)).ln()
        - OCV_KNEE_V * (-s / OCV_KNEE_TAU).exp()
}

/// Capacity-weighted mean cell OCV [V] = ∫₀¹ V(s) ds, in closed form:
/// the Nernst term is antisymmetric about s = ½ and integrates to zero, so
/// mean = E0 + K/2 − D·τ·(1 − e^(−1/τ)).
fn cell_mean_ocv_v() -> f64 {
    OCV_E0_V + 0.5 * OCV_SLOPE_V - OCV_KNEE_V * OCV_KNEE_TAU * (1.0 - (-1.0 / OCV_KNEE_TAU).exp())
}

/// Discharge-resistance shape factor (≈ 1 at mid SOD, U-shaped).
fn discharge_resistance_factor(sod: f64) -> f64 {
    1.0 + R_FULL_RISE * (-sod / R_FULL_WIDTH).exp() + R_EMPTY_RISE * sod.powi(4)
}

/// Charge / discharge resistance ratio.
fn charge_resistance_ratio(sod: f64) -> f64 {
    R_CHARGE_BASE_FACTOR + R_CHARGE_FULL_RISE * (-sod / R_CHARGE_FULL_WIDTH).exp()
}

/// Pack of `cells_in_series` NMC pouch cells (parallel groups sized to reach capacity_ah).
///
/// * OCV_pack = cells_in_series × V_cell(SOD);
/// * R_pack   = cells_in_series × R_group, R_group = R_cell / n_parallel,
///   R_cell = (1.0 mΩ·100 Ah / cell capacity) × U-shaped SOD factor;
/// * nominal voltage = capacity-weighted mean OCV (∫ OCV dSOD), not 3.7 V × n.
///
/// Panics if `cells_in_series` is 0 or `capacity_ah` is not positive.
pub fn nmc_pack(cells_in_series: u32, capacity_ah: f64) -> PackTables {
    assert!(cells_in_series > 0, "cells_in_series must be > 0");
    assert!(
        capacity_ah > 0.0 && capacity_ah.is_finite(),
        "capacity_ah must be > 0"
    );
    let n_series = cells_in_series as f64;
    let n_parallel = (capacity_ah / POUCH_CELL_NOMINAL_AH).ceil().max(1.0);
    let cell_capacity_ah = capacity_ah / n_parallel;
    let cell_resistance_ohm = SPECIFIC_RESISTANCE_OHM_AH / cell_capacity_ah;
    let pack_base_resistance_ohm = n_series * cell_resistance_ohm / n_parallel;

    let sod: Vec<f64> = (0..TABLE_POINTS)
        .map(|k| k as f64 / (TABLE_POINTS - 1) as f64)
        .collect();
    let ocv = sod.iter().map(|&x| n_series * cell_ocv_v(x)).collect();
    let r_dis: Vec<f64> = sod
        .iter()
        .map(|&x| pack_base_resistance_ohm * discharge_resistance_factor(x))
        .collect();
    let r_ch = sod
        .iter()
        .zip(&r_dis)
        .map(|(&x, &r)| r * charge_resistance_ratio(x))
        .collect();

    PackTables {
        state_of_discharge: sod,
        open_circuit_voltage_v: ocv,
        resistance_discharge_ohm: r_dis,
        resistance_charge_ohm: r_ch,
        capacity_ah,
        nominal_voltage_v: n_series * cell_mean_ocv_v(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_have_eleven_points() {
        let p = nmc_pack(13, 360.0);
        assert_eq!(p.state_of_discharge.len(), 11);
        assert_eq!(p.open_circuit_voltage_v.len(), 11);
        assert_eq!(p.resistance_discharge_ohm.len(), 11);
        assert_eq!(p.resistance_charge_ohm.len(), 11);
        assert_eq!(p.state_of_discharge[0], 0.0);
        assert_eq!(p.state_of_discharge[10], 1.0);
        assert!((p.state_of_discharge[3] - 0.3).abs() < 1e-12);
        assert_eq!(p.capacity_ah, 360.0);
    }

    #[test]
    fn nominal_voltage_48v_class() {
        let p = nmc_pack(13, 360.0);
        assert!(
            p.nominal_voltage_v > 46.0 && p.nominal_voltage_v < 50.0,
            "{}",
            p.nominal_voltage_v
        );
        // Hand: 13·(3.497 + 0.25 − 0.2·0.04·(1 − e^−25)) = 13·3.739 = 48.607 V.
        assert!(
            (p.nominal_voltage_v - 48.607).abs() < 1e-6,
            "{}",
            p.nominal_voltage_v
        );
    }

    #[test]
    fn closed_form_mean_matches_numeric_integral() {
        let n = 100_000;
        let sum: f64 = (0..n)
            .map(|k| cell_ocv_v((k as f64 + 0.5) / n as f64))
            .sum();
        assert!((sum / n as f64 - cell_mean_ocv_v()).abs() < 1e-6);
    }

    #[test]
    fn ocv_monotone_and_full_voltage() {
        let p = nmc_pack(13, 360.0);
        let v = &p.open_circuit_voltage_v;
        assert!(v.windows(2).all(|w| w[1] <= w[0]), "{v:?}");
        assert!(v[0] > 53.0 && v[0] < 55.5, "full {}", v[0]);
        // Empty: 3.0–3.3 V per cell.
        assert!(v[10] > 13.0 * 3.0 && v[10] < 13.0 * 3.3, "empty {}", v[10]);
    }

    #[test]
    fn resistance_range_and_hand_value() {
        let p = nmc_pack(13, 360.0);
        for &r in p
            .resistance_discharge_ohm
            .iter()
            .chain(&p.resistance_charge_ohm)
        {
            assert!(r > 2e-3 && r < 6e-3, "{r}");
        }
        // Hand, SOD 0.5: 13 · 0.1 Ω·Ah / 360 Ah = 3.61111 mΩ;
        // factor 1 + 0.12·e^(−3.3333) + 0.5·0.5⁴ = 1 + 0.0042809 + 0.03125 = 1.0355309
        // ⇒ 3.73942 mΩ.
        assert!(
            (p.resistance_discharge_ohm[5] - 3.73942e-3).abs() < 1e-8,
            "{}",
            p.resistance_discharge_ohm[5]
        );
        // U shape: higher at both ends than in the middle, highest at empty.
        let r = &p.resistance_discharge_ohm;
        assert!(r[0] > r[5] && r[10] > r[5] && r[10] > r[0]);
        // Charge resistance differs (higher) from discharge.
        assert!(p.resistance_charge_ohm.iter().zip(r).all(|(c, d)| c > d));
    }

    #[test]
    fn resistance_halves_when_capacity_doubles() {
        // 360 Ah: 6 × 60 Ah cells per group; 720 Ah: 12 × 60 Ah. Cell R is
        // the same (0.1/60 Ω), twice as many in parallel ⇒ half the resistance.
        let a = nmc_pack(13, 360.0);
        let b = nmc_pack(13, 720.0);
        for k in 0..11 {
            let ratio = b.resistance_discharge_ohm[k] / a.resistance_discharge_ohm[k];
            assert!((ratio - 0.5).abs() < 1e-12, "{ratio}");
            let ratio = b.resistance_charge_ohm[k] / a.resistance_charge_ohm[k];
            assert!((ratio - 0.5).abs() < 1e-12, "{ratio}");
        }
        // OCV does not depend on capacity.
        assert_eq!(a.open_circuit_voltage_v, b.open_circuit_voltage_v);
    }
}
