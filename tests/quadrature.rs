//! The default contact quadrature (Gauss–Legendre in panels, MODEL §4.8) against a converged
//! trapezoid (500 points per degree) over the whole slip range −1…1, at several sinkages, on both
//! soils, for the robot and the harrow tire.
//!
//! Tolerances: each force resultant (F_σz, F_σx, F_τz, F_τx, hence F_x and F_z) and the torque
//! divided by R within 0.1 % of the contact-force scale |(F_x, F_z)| of the converged integral;
//! the application angles ψ_σ, ψ_τ within 5e-4 rad. (Measured worst: 0.02 % and 1.1e-4 rad.)

use std::f64::consts::PI;
use tilth::sim::wheel_soil::{
    ContactForces, ContactSoil, Quadrature, Rule, TireConstants, contact_forces,
};

const FORCE_TOLERANCE: f64 = 1e-3;
const ANGLE_TOLERANCE_RAD: f64 = 5e-4;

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

/// Slips −1, −0.99, …, 1 and the blend limits approached from both sides.
fn slips() -> Vec<f64> {
    let mut s: Vec<f64> = (0..=200).map(|i| -1.0 + 0.01 * i as f64).collect();
    s.extend([-0.1001, -0.0999, -1e-4, 1e-4]);
    s
}

/// Worst force error (relative to the force scale) and worst angle error of `rule` against
/// `exact` at one point.
fn errors(f: &ContactForces, e: &ContactForces, radius: f64) -> (f64, f64) {
    let scale = (e.f_sigma_x + e.f_tau_x).hypot(e.f_sigma_z + e.f_tau_z);
    let force = [
        f.f_sigma_z - e.f_sigma_z,
        f.f_sigma_x - e.f_sigma_x,
        f.f_tau_z - e.f_tau_z,
        f.f_tau_x - e.f_tau_x,
        (f.torque_nm - e.torque_nm) / radius,
    ]
    .iter()
    .fold(0.0f64, |a, d| a.max(d.abs()))
        / scale;
    let mut angle = (f.psi_sigma - e.psi_sigma).abs();
    // ψ_τ = arctan(F_τz/F_τx) jumps between the clamps ϑ_e and ϑ_b where F_τx changes sign; it
    // is compared only where F_τx is not within 1 % of the force scale of zero.
    if e.f_tau_x.abs() > 0.01 * scale {
        angle = angle.max((f.psi_tau - e.psi_tau).abs());
    }
    (force, angle)
}

#[test]
fn gauss_legendre_matches_a_converged_trapezoid_over_all_slips() {
    let exact = Rule::Trapezoid {
        points_per_degree: 500.0,
    };
    let rule = Rule::new(Quadrature::GaussLegendre, 2.0);
    let tires = [("robot", 0.3175, 0.2032), ("harrow", 0.2921, 0.1778)];
    let (mut worst_force, mut worst_angle) = (0.0f64, 0.0f64);
    for (soil_name, soil) in [("sandy", sandy()), ("clayey", clayey())] {
        for (tire, radius, width) in tires {
            for h in [-0.005, -0.015, -0.03, -0.05, -0.08] {
                for s in slips() {
                    let at =
                        |r: &Rule| contact_forces(h, s, 2.0, radius, width, &soil, &constants(), r);
                    let (force, angle) = errors(&at(&rule), &at(&exact), radius);
                    assert!(
                        force < FORCE_TOLERANCE && angle < ANGLE_TOLERANCE_RAD,
                        "{soil_name} {tire} h={h} s={s}: force {:.4} %, angle {angle:.2e} rad",
                        100.0 * force
                    );
                    worst_force = worst_force.max(force);
                    worst_angle = worst_angle.max(angle);
                }
            }
        }
    }
    println!(
        "worst: force {:.4} % of scale, angle {worst_angle:.2e} rad",
        100.0 * worst_force
    );
}
