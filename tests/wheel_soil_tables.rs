//! MODEL §4.13: the wheel–soil reference tables, to 0.1 %.

use std::f64::consts::PI;
use tilth::sim::wheel_soil::{ContactSoil, Rule, TireConstants, contact_forces, sinkage_at_load};

fn sandy() -> ContactSoil {
    ContactSoil::new(3300.0, 24.45, 96.34, 33.7 * PI / 180.0, 0.0076, 15196.0)
}
fn clayey() -> ContactSoil {
    ContactSoil::new(6100.0, 4.43, 87.60, 26.6 * PI / 180.0, 0.0037, 16324.0)
}
fn constants() -> TireConstants {
    TireConstants {
        c0: 0.4,
        c1: 0.2,
        n0: 0.8,
        n1: 0.6,
        exit_angle_rad: -PI / 180.0,
        theta_m_max: 0.9,
        slip_tolerance: 0.1,
        blend_exponent: 3.0,
    }
}

/// Checks rows of (soil, slip, [T, Fσz, Fσx, Fτz, Fτx, ψσ, ψτ]) at h = −0.03 m, v = 2 m/s, to 0.1 %.
fn check_table(rows: &[(&str, f64, [f64; 7])], radius: f64, width: f64) {
    for (soil, s, expected) in rows {
        let soil_p = if *soil == "sandy" { sandy() } else { clayey() };
        let f = contact_forces(
            -0.03,
            *s,
            2.0,
            radius,
            width,
            &soil_p,
            &constants(),
            &Rule::Trapezoid {
                points_per_degree: 2.0,
            },
        );
        let got = [
            f.torque_nm,
            f.f_sigma_z,
            f.f_sigma_x,
            f.f_tau_z,
            f.f_tau_x,
            f.psi_sigma,
            f.psi_tau,
        ];
        for (g, e) in got.iter().zip(expected) {
            assert!(
                (g - e).abs() / e.abs() < 1e-3,
                "{soil} s={s}: got {g} expected {e}"
            );
        }
    }
}

#[test]
fn robot_tire_table() {
    #[rustfmt::skip]
    let rows: &[(&str, f64, [f64; 7])] = &[
        ("sandy", -0.50, [-46.077, 112.162, -31.615, -29.530, -141.211, 0.27474, 0.20615]),
        ("sandy", -0.20, [-77.364, 752.989, -170.848, -26.973, -241.990, 0.22312, 0.11100]),
        ("sandy", -0.10, [-16.048, 1193.782, -235.261, 8.539, -52.375, 0.19458, -0.01745]),
        ("sandy", -0.05, [16.104, 1409.874, -259.928, 18.938, 47.998, 0.18232, 0.37581]),
        ("sandy", 0.00, [115.237, 1280.487, -261.646, 65.060, 355.366, 0.20156, 0.18107]),
        ("sandy", 0.05, [169.265, 1185.871, -243.395, 93.806, 522.306, 0.20243, 0.17770]),
        ("sandy", 0.10, [192.285, 1097.686, -226.368, 108.420, 593.005, 0.20337, 0.18083]),
        ("sandy", 0.20, [198.009, 937.791, -195.428, 116.347, 609.762, 0.20545, 0.18854]),
        ("sandy", 0.50, [147.071, 570.983, -123.603, 93.514, 451.420, 0.21318, 0.20427]),
        ("clayey", -0.50, [-62.577, 89.698, -25.283, -38.228, -192.031, 0.27474, 0.19651]),
        ("clayey", -0.20, [-67.409, 664.269, -145.647, -18.559, -211.763, 0.21584, 0.08742]),
        ("clayey", -0.10, [-14.927, 988.527, -190.700, 16.293, -50.080, 0.19057, -0.01745]),
        ("clayey", -0.05, [23.238, 1143.105, -208.538, 27.715, 69.212, 0.18045, 0.38088]),
        ("clayey", 0.00, [134.823, 1024.022, -209.242, 76.955, 415.406, 0.20156, 0.18317]),
        ("clayey", 0.05, [170.287, 948.356, -194.646, 97.763, 524.529, 0.20243, 0.18427]),
        ("clayey", 0.10, [176.805, 877.834, -181.030, 104.176, 544.055, 0.20337, 0.18919]),
        ("clayey", 0.20, [168.552, 749.963, -156.287, 103.054, 517.835, 0.20545, 0.19644]),
        ("clayey", 0.50, [128.139, 456.623, -98.847, 82.324, 392.687, 0.21318, 0.20665]),
    ];
    check_table(rows, 0.3175, 0.2032);
}

/// MODEL §4.13, constant vertical load 1500 N per tire: sinkage and net F_x.
#[test]
fn constant_load_table() {
    let rows: &[(f64, f64, f64, f64, f64)] = &[
        (-0.30, -0.05648, -990.76, -0.05813, -797.95),
        (-0.10, -0.03495, -345.99, -0.03906, -297.37),
        (0.00, -0.03260, 127.35, -0.03745, 317.97),
        (0.10, -0.03531, 457.35, -0.04068, 478.41),
        (0.20, -0.03885, 553.49, -0.04477, 492.93),
        (0.30, -0.04297, 576.75, -0.04934, 486.37),
        (0.50, -0.05267, 558.29, -0.05984, 456.57),
    ];
    let rule = Rule::Trapezoid {
        points_per_degree: 2.0,
    };
    for &(s, h_sandy, fx_sandy, h_clayey, fx_clayey) in rows {
        for (soil, h_want, fx_want) in [
            (sandy(), h_sandy, fx_sandy),
            (clayey(), h_clayey, fx_clayey),
        ] {
            let p = sinkage_at_load(1500.0, s, 0.3175, 0.2032, &soil, &constants(), &rule)
                .expect("carries 1500 N");
            let fz = p.forces.f_sigma_z + p.forces.f_tau_z;
            assert!((fz - 1500.0).abs() < 1e-6, "load {fz}");
            let fx = p.forces.f_sigma_x + p.forces.f_tau_x;
            // h is given to 5 decimals (±5e-6 m); F_x to 0.1 %.
            assert!(
                (p.sinkage_m - h_want).abs() <= 6e-6,
                "s={s}: h {} vs {h_want}",
                p.sinkage_m
            );
            assert!(
                (fx - fx_want).abs() / fx_want.abs() < 1e-3,
                "s={s}: Fx {fx} vs {fx_want}"
            );
        }
    }
}

/// MODEL §4.13, harrow tire (R = 0.2921 m, w = 0.1778 m) at h = −0.03 m, to 0.1 %.
#[test]
fn harrow_tire_table() {
    #[rustfmt::skip]
    let rows: &[(&str, f64, [f64; 7])] = &[
        ("sandy", -0.10, [-8.054, 1018.195, -208.169, 9.416, -29.451, 0.20167, -0.01745]),
        ("sandy", 0.00, [92.082, 1074.330, -229.623, 59.042, 308.051, 0.21057, 0.18937]),
        ("sandy", 0.10, [148.167, 923.250, -199.154, 94.836, 495.726, 0.21245, 0.18902]),
        ("clayey", -0.10, [-6.949, 835.355, -167.336, 16.618, -26.841, 0.19770, -0.01745]),
        ("clayey", 0.00, [106.234, 853.236, -182.367, 68.913, 355.046, 0.21057, 0.19171]),
        ("clayey", 0.10, [135.949, 733.247, -158.169, 90.861, 453.756, 0.21245, 0.19763]),
    ];
    check_table(rows, 0.2921, 0.1778);
}

/// The Gauss–Legendre rule agrees with a converged (2000 points per degree) trapezoid to
/// 0.1 % of the vertical load over the driving range, and is at least as close as the
/// reference rule there.
#[test]
fn gauss_rule_matches_a_converged_integral() {
    let fine = Rule::Trapezoid {
        points_per_degree: 2000.0,
    };
    let reference = Rule::Trapezoid {
        points_per_degree: 2.0,
    };
    let gauss = Rule::gauss(tilth::sim::wheel_soil::GAUSS_NODES);
    for soil in [sandy(), clayey()] {
        for h in [-0.015, -0.03, -0.05, -0.08] {
            for s in [-0.1, -0.05, 0.0, 0.05, 0.1, 0.2, 0.4] {
                let e = contact_forces(h, s, 2.0, 0.3175, 0.2032, &soil, &constants(), &fine);
                let load = e.f_sigma_z + e.f_tau_z;
                let err = |r: &Rule| {
                    let f = contact_forces(h, s, 2.0, 0.3175, 0.2032, &soil, &constants(), r);
                    let dz = (f.f_sigma_z + f.f_tau_z - load).abs();
                    let dx = (f.f_sigma_x + f.f_tau_x - e.f_sigma_x - e.f_tau_x).abs();
                    let dt = (f.torque_nm - e.torque_nm).abs() / 0.3175;
                    dz.max(dx).max(dt) / load
                };
                assert!(err(&gauss) < 1e-3, "h={h} s={s}: {}", err(&gauss));
                assert!(err(&gauss) <= err(&reference).max(2e-4), "h={h} s={s}");
            }
        }
    }
}
