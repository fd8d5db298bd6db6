//! MODEL §4.13: the wheel–soil reference tables, to 0.1 %.

use std::f64::consts::PI;
use tilth::sim::wheel_soil::{contact_forces, ContactSoil, Quadrature, TireConstants};

fn sandy() -> ContactSoil {
    ContactSoil { cohesion_pa: 3300.0, cohesive_modulus: 24.45, frictional_modulus: 96.34, friction_angle_rad: 33.7 * PI / 180.0, shear_modulus_m: 0.0076, unit_weight_n_m3: 15196.0 }
}
fn clayey() -> ContactSoil {
    ContactSoil { cohesion_pa: 6100.0, cohesive_modulus: 4.43, frictional_modulus: 87.60, friction_angle_rad: 26.6 * PI / 180.0, shear_modulus_m: 0.0037, unit_weight_n_m3: 16324.0 }
}
fn constants() -> TireConstants {
    TireConstants { c0: 0.4, c1: 0.2, n0: 0.8, n1: 0.6, exit_angle_rad: -PI / 180.0, theta_m_max: 0.9, slip_tolerance: 0.1, blend_exponent: 3.0, points_per_degree: 2.0 }
}

#[test]
fn robot_tire_table() {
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
    let mut worst = 0.0f64;
    for (soil, s, expected) in rows {
        let soil_p = if *soil == "sandy" { sandy() } else { clayey() };
        let f = contact_forces(-0.03, *s, 2.0, 0.3175, 0.2032, &soil_p, &constants(), Quadrature::Trapezoid);
        let got = [f.torque_nm, f.f_sigma_z, f.f_sigma_x, f.f_tau_z, f.f_tau_x, f.psi_sigma, f.psi_tau];
        for (g, e) in got.iter().zip(expected) {
            let rel = (g - e).abs() / e.abs();
            worst = worst.max(rel);
            println!("{soil} s={s}: got {g:.5} expected {e}  rel {rel:.2e}");
        }
    }
    assert!(worst < 1e-3, "worst relative error {worst}");
}
