use std::f64::consts::PI;
use tilth::sim::wheel_soil::*;
fn main() {
    let soils = [ContactSoil::new(3300.0, 24.45, 96.34, 33.7 * PI / 180.0, 0.0076, 15196.0),
        ContactSoil::new(6100.0, 4.43, 87.60, 26.6 * PI / 180.0, 0.0037, 16324.0)];
    let k = TireConstants { c0: 0.4, c1: 0.2, n0: 0.8, n1: 0.6, exit_angle_rad: -PI / 180.0, theta_m_max: 0.9, slip_tolerance: 0.1, blend_exponent: 3.0 };
    let exact = Rule::Trapezoid { points_per_degree: 2000.0 };
    let mut rules: Vec<(String, Rule)> = vec![("trap2".into(), Rule::Trapezoid { points_per_degree: 2.0 })];
    for n in [3, 4, 5, 6, 8, 12] { rules.push((format!("gl{n}"), Rule::gauss(n))); }
    for (name, rule) in &rules {
        let mut worst: f64 = 0.0;
        for soil in &soils { for h in [-0.005, -0.02, -0.04, -0.07] { for s in [-0.5, -0.2, -0.1, -0.05, 0.0, 0.05, 0.1, 0.3, 0.6] {
            let e = contact_forces(h, s, 2.0, 0.3175, 0.2032, soil, &k, &exact);
            let g = contact_forces(h, s, 2.0, 0.3175, 0.2032, soil, &k, rule);
            let fz = e.f_sigma_z + e.f_tau_z; let scale = fz.abs();
            for (a, b) in [(g.f_sigma_z + g.f_tau_z, fz), (g.f_sigma_x + g.f_tau_x, e.f_sigma_x + e.f_tau_x), (g.torque_nm / 0.3175, e.torque_nm / 0.3175)] {
                let err = (a - b).abs() / scale;
                if s < -0.1 || h > -0.01 { continue; }
                worst = worst.max(err);
            }
        }}}
        println!("{name}: worst error relative to vertical load {worst:.2e}");
    }
}
