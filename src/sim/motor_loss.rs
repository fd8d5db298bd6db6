//! Permanent-magnet synchronous motor + inverter loss model.
//!
//! The model is the usual textbook loss breakdown of a PMSM drive
//! (e.g. Hendershot & Miller, "Design of Brushless Permanent-Magnet Machines";
//! Pyrhönen et al., "Design of Rotating Electrical Machines"):
//!
//! * copper loss        P_cu  = R·I²  ∝ current², with current ∝ torque below
//!   the base speed and an extra d-axis (field-weakening) current above it;
//! * iron loss          P_fe  = (k_h·ω + k_e·ω²)·φ²  (Steinmetz: hysteresis ∝
//!   frequency, eddy current ∝ frequency², both ∝ flux density²), with the flux
//!   reduced in field weakening;
//! * mechanical loss    P_m   = b·ω + c·ω³  (bearing friction: constant torque,
//!   windage: torque ∝ ω²);
//! * inverter loss      P_inv = (k_cond + k_sw)·I + P_standby  (IGBT/diode
//!   conduction ∝ current through a near-constant forward drop; switching
//!   energy per pulse ∝ current·V_dc at a fixed switching frequency and fixed
//!   bus voltage, so it is also ∝ current; plus control-board/gate-driver
//!   standby power).
//!
//! Every coefficient is sized from the rating only, as a fraction of the rated
//! power at a reference operating point (see the constants below). Current is
//! handled in per-unit of the current needed for maximum torque
//! (i = 1 at max torque below base speed), so no motor constant is needed.
//! The efficiency is the battery-side drive efficiency P_mech / (P_mech + P_loss),
//! used for both motoring and generating.

/// Rating of one motor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorRating {
    pub max_torque_nm: f64,
    pub max_power_w: f64,
    pub max_speed_rad_s: f64,
}

/// Copper loss at maximum torque (i = 1 p.u.), as a fraction of rated power.
/// 3 % is typical of a compact, liquid- or air-cooled traction PMSM at its peak rating.
const COPPER_LOSS_AT_MAX_TORQUE_FRAC: f64 = 0.03;

/// Field-weakening d-axis current in p.u. of max-torque current, reached
/// asymptotically at very high speed: i_d = K·(1 − ω_base/ω) above base speed.
/// (The demagnetising current needed to hold the back-EMF at the bus limit grows
/// with speed and saturates near the characteristic current; 0.3 p.u. is a modest
/// surface/interior-magnet value.)
const FIELD_WEAKENING_D_CURRENT_PU: f64 = 0.3;

/// Iron loss at base speed with full magnet flux, as a fraction of rated power. Core losses of
/// laminated silicon-steel PM machines of a few kW are typically 0.5–1.5 % of the rating at the
/// base speed; 0.8 % keeps the light-load efficiency (where a field robot cruises, 5–20 % torque)
/// near 90 %, as measured maps of such drives show.
const IRON_LOSS_AT_BASE_FRAC: f64 = 0.008;

/// Share of the base-speed iron loss that is hysteresis (the rest is eddy current).
/// At low electrical frequency (a few hundred Hz) hysteresis dominates in
/// laminated silicon steel.
const HYSTERESIS_SHARE_AT_BASE: f64 = 0.6;

/// Bearing-friction loss at maximum speed, fraction of rated power.
const FRICTION_LOSS_AT_MAX_SPEED_FRAC: f64 = 0.003;

/// Windage loss at maximum speed, fraction of rated power.
const WINDAGE_LOSS_AT_MAX_SPEED_FRAC: f64 = 0.003;

/// Inverter conduction loss at max-torque current, fraction of rated power
/// (≈ 1–1.5 V forward drop on a 48 V class bus carrying peak current).
const INVERTER_CONDUCTION_AT_MAX_CURRENT_FRAC: f64 = 0.012;

/// Inverter switching loss at max-torque current and nominal bus voltage,
/// fraction of rated power (V_dc is fixed, so it is folded into this constant).
const INVERTER_SWITCHING_AT_MAX_CURRENT_FRAC: f64 = 0.008;

/// Constant standby power of the inverter (control board, gate drivers,
/// current sensors) [W]. Absolute, so larger drives are very slightly better.
const INVERTER_STANDBY_W: f64 = 15.0;

/// Efficiency clamp applied to the map.
const EFFICIENCY_MIN: f64 = 0.3;
const EFFICIENCY_MAX: f64 = 0.99;

/// Base (corner) speed: the speed where the constant-torque limit meets the
/// constant-power limit, capped at the maximum speed.
fn base_speed_rad_s(r: &MotorRating) -> f64 {
    (r.max_power_w / r.max_torque_nm).min(r.max_speed_rad_s)
}

/// Maximum torque available at a speed: min(T_max, P_max/ω).
fn max_torque_at(r: &MotorRating, speed_rad_s: f64) -> f64 {
    if speed_rad_s <= 0.0 {
        r.max_torque_nm
    } else {
        r.max_torque_nm.min(r.max_power_w / speed_rad_s)
    }
}

/// Max-torque envelope: constant torque up to the base speed (max_power / max_torque), then constant power up to max speed.
/// Returns (speed_rad_s breakpoints, max_torque_nm) with 0 and max_speed included, about 40 points, denser near the base speed corner (include the exact base speed point).
///
/// Spacing: 13 points from 0 to base speed with ω = ω_b·(1 − (1 − k/12)²)
/// (clustered towards the corner) and 27 more points from the corner to max
/// speed with ω = ω_b + (ω_max − ω_b)·(k/27)² (clustered just above the corner),
/// 40 points in all. If the base speed is at or above max speed (no
/// field-weakening range) 40 evenly spaced constant-torque points are returned.
pub fn torque_curve(r: &MotorRating) -> (Vec<f64>, Vec<f64>) {
    let wb = base_speed_rad_s(r);
    let wmax = r.max_speed_rad_s;
    let mut speeds = Vec::with_capacity(40);
    if wb >= wmax {
        for k in 0..40 {
            speeds.push(wmax * k as f64 / 39.0);
        }
    } else {
        let n_below = 12;
        for k in 0..=n_below {
            let x = 1.0 - k as f64 / n_below as f64;
            speeds.push(wb * (1.0 - x * x));
        }
        let n_above = 27;
        for k in 1..=n_above {
            let x = k as f64 / n_above as f64;
            speeds.push(wb + (wmax - wb) * x * x);
        }
    }
    // Make the end points exact (no round-off).
    speeds[0] = 0.0;
    let last = speeds.len() - 1;
    speeds[last] = wmax;
    let torques = speeds.iter().map(|&w| max_torque_at(r, w)).collect();
    (speeds, torques)
}

/// Breakpoints of the map as fractions of the maximum torque and speed: dense at light load,
/// where a field robot's motor spends most of its time (5–20 % torque at cruise), so that linear
/// interpolation between the breakpoints follows the loss model closely there.
const MAP_FRACTIONS: [f64; 15] = [
    0.0, 0.025, 0.05, 0.075, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0,
];

/// Motor+inverter efficiency map (battery-side efficiency, the same for motoring and generating).
/// Returns (speed_rad_s breakpoints 0..=max_speed, torque_nm breakpoints 0..=max_torque,
/// efficiency[i_speed][j_torque]) on the breakpoints of [`MAP_FRACTIONS`].
///
/// Conventions for grid points where the efficiency is not defined by the model:
/// * zero mechanical power (speed 0 or torque 0): evaluated at half the first non-zero
///   breakpoint, so that interpolating next to the axes gives the light-load value;
/// * outside the max-torque envelope (torque above P_max/ω): evaluated at the
///   envelope torque at that speed, because the motor cannot run there and an
///   over-envelope extrapolation of the loss model would be meaningless.
///
/// The result is clamped to [0.3, 0.99].
pub fn efficiency_map(r: &MotorRating) -> (Vec<f64>, Vec<f64>, Vec<Vec<f64>>) {
    let speeds: Vec<f64> = MAP_FRACTIONS
        .iter()
        .map(|f| f * r.max_speed_rad_s)
        .collect();
    let torques: Vec<f64> = MAP_FRACTIONS.iter().map(|f| f * r.max_torque_nm).collect();
    let (w_min, t_min) = (0.5 * speeds[1], 0.5 * torques[1]);
    let mut eff = Vec::with_capacity(speeds.len());
    for &w_grid in &speeds {
        let w = w_grid.max(w_min);
        let mut row = Vec::with_capacity(torques.len());
        for &t_grid in &torques {
            let t = t_grid.max(t_min).min(max_torque_at(r, w));
            let p_mech = w * t;
            let p_loss = loss_power_w(r, w, t);
            row.push((p_mech / (p_mech + p_loss)).clamp(EFFICIENCY_MIN, EFFICIENCY_MAX));
        }
        eff.push(row);
    }
    (speeds, torques, eff)
}

/// Per-unit stator current magnitude (1.0 = current for max torque below base
/// speed): q-axis part ∝ torque, d-axis part from field weakening.
fn current_pu(r: &MotorRating, speed_rad_s: f64, torque_nm: f64) -> f64 {
    let iq = torque_nm / r.max_torque_nm;
    let id = field_weakening_d_current_pu(r, speed_rad_s);
    (iq * iq + id * id).sqrt()
}

/// i_d = K·(1 − ω_b/ω) above base speed, 0 below.
fn field_weakening_d_current_pu(r: &MotorRating, speed_rad_s: f64) -> f64 {
    let wb = base_speed_rad_s(r);
    if speed_rad_s <= wb {
        0.0
    } else {
        FIELD_WEAKENING_D_CURRENT_PU * (1.0 - wb / speed_rad_s)
    }
}

/// Relative flux² (φ²): 1 below base speed; ω_b/ω above it. Full field weakening
/// at constant voltage would give φ ∝ 1/ω (φ² ∝ 1/ω²); the magnet flux is only
/// partly cancelled by the d-axis current, so the milder φ² ∝ ω_b/ω is used.
fn flux_squared_pu(r: &MotorRating, speed_rad_s: f64) -> f64 {
    let wb = base_speed_rad_s(r);
    if speed_rad_s <= wb {
        1.0
    } else {
        wb / speed_rad_s
    }
}

/// Copper loss [W]: P_cu = P_cu,max · i², i in p.u. of max-torque current.
fn copper_loss_w(r: &MotorRating, speed_rad_s: f64, torque_nm: f64) -> f64 {
    let i = current_pu(r, speed_rad_s, torque_nm);
    COPPER_LOSS_AT_MAX_TORQUE_FRAC * r.max_power_w * i * i
}

/// Iron loss [W]: (k_h·ω + k_e·ω²)·φ², with k_h, k_e chosen so that at base
/// speed (φ = 1) the sum is IRON_LOSS_AT_BASE_FRAC of rated power, split by
/// HYSTERESIS_SHARE_AT_BASE.
fn iron_loss_w(r: &MotorRating, speed_rad_s: f64) -> f64 {
    let wb = base_speed_rad_s(r);
    let p_base = IRON_LOSS_AT_BASE_FRAC * r.max_power_w;
    let k_h = HYSTERESIS_SHARE_AT_BASE * p_base / wb;
    let k_e = (1.0 - HYSTERESIS_SHARE_AT_BASE) * p_base / (wb * wb);
    (k_h * speed_rad_s + k_e * speed_rad_s * speed_rad_s) * flux_squared_pu(r, speed_rad_s)
}

/// Mechanical loss [W]: b·ω + c·ω³, sized at max speed.
fn mechanical_loss_w(r: &MotorRating, speed_rad_s: f64) -> f64 {
    let x = speed_rad_s / r.max_speed_rad_s;
    r.max_power_w
        * (FRICTION_LOSS_AT_MAX_SPEED_FRAC * x + WINDAGE_LOSS_AT_MAX_SPEED_FRAC * x * x * x)
}

/// Inverter loss [W]: (conduction + switching) ∝ current, plus standby.
fn inverter_loss_w(r: &MotorRating, speed_rad_s: f64, torque_nm: f64) -> f64 {
    let i = current_pu(r, speed_rad_s, torque_nm);
    (INVERTER_CONDUCTION_AT_MAX_CURRENT_FRAC + INVERTER_SWITCHING_AT_MAX_CURRENT_FRAC)
        * r.max_power_w
        * i
        + INVERTER_STANDBY_W
}

/// Total loss power [W] at (speed, torque) for the model (speed >= 0, torque >= 0 magnitude).
/// Negative inputs are treated by magnitude. The operating point is not clipped
/// to the envelope.
pub fn loss_power_w(r: &MotorRating, speed_rad_s: f64, torque_nm: f64) -> f64 {
    let w = speed_rad_s.abs();
    let t = torque_nm.abs();
    copper_loss_w(r, w, t) + iron_loss_w(r, w) + mechanical_loss_w(r, w) + inverter_loss_w(r, w, t)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: MotorRating = MotorRating {
        max_torque_nm: 80.0,
        max_power_w: 6000.0,
        max_speed_rad_s: 314.159,
    };
    const BIG: MotorRating = MotorRating {
        max_torque_nm: 160.0,
        max_power_w: 12000.0,
        max_speed_rad_s: 314.159,
    };

    fn peak(map: &[Vec<f64>]) -> f64 {
        map.iter().flatten().cloned().fold(0.0, f64::max)
    }

    #[test]
    fn envelope_constant_torque_then_constant_power() {
        let (w, t) = torque_curve(&SMALL);
        assert!(w.len() >= 35 && w.len() <= 45, "{} points", w.len());
        assert_eq!(w.len(), t.len());
        assert_eq!(w[0], 0.0);
        assert_eq!(*w.last().unwrap(), 314.159);
        assert!(w.windows(2).all(|p| p[1] > p[0]), "speeds must increase");
        // Base speed 6000/80 = 75 rad/s must be a breakpoint.
        assert!(w.iter().any(|&x| (x - 75.0).abs() < 1e-9));
        for (&wi, &ti) in w.iter().zip(&t) {
            if wi <= 75.0 {
                assert!((ti - 80.0).abs() < 1e-9, "T({wi}) = {ti}");
            } else {
                assert!((ti - 6000.0 / wi).abs() < 1e-9, "T({wi}) = {ti}");
            }
        }
        // 6000 / 314.159 = 19.0986 N·m at max speed.
        assert!((t.last().unwrap() - 19.0986).abs() < 1e-3);
        // Denser near the corner: step just below/above 75 smaller than first step.
        let i_b = w.iter().position(|&x| (x - 75.0).abs() < 1e-9).unwrap();
        assert!(w[i_b] - w[i_b - 1] < w[1] - w[0]);
        assert!(w[i_b + 1] - w[i_b] < w[w.len() - 1] - w[w.len() - 2]);
    }

    #[test]
    fn map_shape_and_bounds() {
        for r in [SMALL, BIG] {
            let (w, t, e) = efficiency_map(&r);
            let n = MAP_FRACTIONS.len();
            assert_eq!((w.len(), t.len(), e.len()), (n, n, n));
            assert!((w[n - 1] - r.max_speed_rad_s).abs() < 1e-9);
            assert!((t[n - 1] - r.max_torque_nm).abs() < 1e-9);
            for row in &e {
                assert_eq!(row.len(), n);
                for &x in row {
                    assert!((0.3..=0.99).contains(&x), "eff {x}");
                }
            }
        }
    }

    #[test]
    fn peak_efficiency_realistic() {
        let (_, _, e) = efficiency_map(&SMALL);
        let p = peak(&e);
        assert!(p > 0.92 && p < 0.97, "peak {p}");
    }

    #[test]
    fn low_speed_worse_than_mid_speed() {
        let (_, _, e) = efficiency_map(&SMALL);
        let at = |f: f64| MAP_FRACTIONS.iter().position(|&x| x == f).unwrap();
        // 50 % speed vs 10 % speed, both at 50 % torque.
        assert!(e[at(0.5)][at(0.5)] > e[at(0.1)][at(0.5)]);
    }

    #[test]
    fn low_torque_worse_than_half_torque() {
        // At 94.25 rad/s (30 %), 4 N·m (5 %) vs 40 N·m (50 %) — both inside the envelope.
        let w = 0.3 * 314.159;
        let eff = |t: f64| w * t / (w * t + loss_power_w(&SMALL, w, t));
        assert!(eff(4.0) < eff(40.0), "{} vs {}", eff(4.0), eff(40.0));
    }

    #[test]
    fn loss_equals_hand_computed_components() {
        // 80 N·m / 6 kW / 314.159 rad/s at ω = 150 rad/s, T = 30 N·m.
        // Base speed 75 rad/s, so ω/ω_b = 2.
        // i_q = 30/80 = 0.375; i_d = 0.3·(1 − 75/150) = 0.15;
        // i² = 0.140625 + 0.0225 = 0.163125; i = 0.403887...
        // copper   = 0.03·6000·0.163125                 = 29.3625 W
        // iron     : k_h = 0.6·48/75 = 0.384, k_e = 0.4·48/5625 = 0.00341333
        //            (0.384·150 + 0.00341333·22500)·(75/150) = (57.6 + 76.8)·0.5 = 67.2 W
        // mech     = 6000·(0.003·0.477465 + 0.003·0.477465³)
        //          = 8.59437 + 1.95927                  = 10.55364 W
        // inverter = 0.02·6000·0.403887 + 15            = 63.46646 W
        // total                                          = 170.58260 W
        let expected = 29.3625 + 67.2 + 10.55364 + 63.46646;
        let got = loss_power_w(&SMALL, 150.0, 30.0);
        assert!((got - expected).abs() < 1e-3, "{got} vs {expected}");
    }

    #[test]
    fn doubling_rating_keeps_peak_efficiency() {
        let (_, _, a) = efficiency_map(&SMALL);
        let (_, _, b) = efficiency_map(&BIG);
        let (pa, pb) = (peak(&a), peak(&b));
        assert!((pa - pb).abs() < 0.01, "{pa} vs {pb}");
        assert!(pb > 0.92 && pb < 0.97, "big peak {pb}");
    }

    #[test]
    fn zero_power_points_are_finite() {
        let (_, _, e) = efficiency_map(&SMALL);
        // Standstill row and zero-torque column are low but valid.
        assert!(e[0].iter().all(|&x| (0.3..0.9).contains(&x)));
        assert!(e.iter().all(|row| (0.3..0.9).contains(&row[0])));
    }
}
