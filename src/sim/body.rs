//! Rigid-body dynamics of robot and harrow: vertical damping (MODEL §7.3, §8.2), force
//! application points (§4.9), moments (§7.2, §8.2) and the hitch as the coupled 6×6 linear
//! system of §8.3.

use super::kinematics::Vec2;
use super::wheel_soil::ContactForces;

/// Axle-total tire forces after damping, with their application points.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AxleForces {
    pub sigma_x: f64,
    pub tau_x: f64,
    /// Damped vertical components.
    pub sigma_z: f64,
    pub tau_z: f64,
    pub sigma_point: Vec2,
    pub tau_point: Vec2,
}

impl AxleForces {
    pub fn longitudinal(&self) -> f64 {
        self.sigma_x + self.tau_x
    }
    pub fn vertical(&self) -> f64 {
        self.sigma_z + self.tau_z
    }
    /// Moment about the point `c` (+y, nose down positive; MODEL §0.1).
    pub fn moment_about(&self, c: Vec2) -> f64 {
        self.sigma_z * (c.x - self.sigma_point.x)
            + self.tau_z * (c.x - self.tau_point.x)
            + self.sigma_x * (self.sigma_point.z - c.z)
            + self.tau_x * (self.tau_point.z - c.z)
    }
}

/// Where a stress resultant acts on a wheel with bottom point `bottom`, for the application
/// angle's `(sin ψ, cos ψ)` (MODEL §4.9).
#[inline]
pub fn application_point(bottom: Vec2, radius: f64, (s, c): (f64, f64)) -> Vec2 {
    Vec2::new(bottom.x + radius * s, bottom.z + radius - radius * c)
}

/// Robot axle: per-tire forces doubled, damping `damping` [N] split over σ and τ in proportion to
/// their absolute shares (MODEL §4.11, §7.3).
pub fn robot_axle(tire: &ContactForces, bottom: Vec2, radius: f64, damping: f64) -> AxleForces {
    let (sz, tz) = (2.0 * tire.f_sigma_z, 2.0 * tire.f_tau_z);
    let total = sz + tz;
    let share = |f: f64| if total == 0.0 { 0.0 } else { (f / total).abs() };
    AxleForces {
        sigma_x: 2.0 * tire.f_sigma_x,
        tau_x: 2.0 * tire.f_tau_x,
        sigma_z: sz - damping * share(sz),
        tau_z: tz - damping * share(tz),
        sigma_point: application_point(bottom, radius, tire.psi_sigma_sin_cos),
        tau_point: application_point(bottom, radius, tire.psi_tau_sin_cos),
    }
}

/// Harrow axle: both tires, the whole damping on the normal-stress component (MODEL §8.2).
pub fn harrow_axle(tire: &ContactForces, bottom: Vec2, radius: f64, damping: f64) -> AxleForces {
    AxleForces {
        sigma_x: 2.0 * tire.f_sigma_x,
        tau_x: 2.0 * tire.f_tau_x,
        sigma_z: 2.0 * tire.f_sigma_z - damping,
        tau_z: 2.0 * tire.f_tau_z,
        sigma_point: application_point(bottom, radius, tire.psi_sigma_sin_cos),
        tau_point: application_point(bottom, radius, tire.psi_tau_sin_cos),
    }
}

/// Inputs of the hitch system (MODEL §8.3).
#[derive(Debug, Clone, Copy, Default)]
pub struct HitchSystem {
    pub robot_mass: f64,
    pub robot_pitch_inertia: f64,
    pub harrow_mass: f64,
    pub harrow_pitch_inertia: f64,
    pub g: f64,
    /// r = K − c: robot CoG to hook point.
    pub r: Vec2,
    /// q = K − T: harrow CoG to hook point.
    pub q: Vec2,
    pub omega: f64,
    pub omega_harrow: f64,
    /// Sum of the robot's longitudinal tire forces F_X.
    pub robot_fx: f64,
    /// Sum of the robot's damped vertical tire forces F_Z.
    pub robot_fz: f64,
    /// Robot tire moment about the CoG M_0.
    pub robot_moment: f64,
    /// Harrow forces without the hook: F^har_X, F^har_Z, and the moment about its CoG M_h.
    pub harrow_fx: f64,
    pub harrow_fz: f64,
    pub harrow_moment: f64,
}

/// Accelerations and the hook force on the harrow at one step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HitchSolution {
    pub a_x: f64,
    pub a_z: f64,
    pub alpha: f64,
    pub alpha_harrow: f64,
    /// Force of the hook on the harrow (the robot feels −H).
    pub hook_x: f64,
    pub hook_z: f64,
}

impl HitchSystem {
    /// Solves the six linear equations of MODEL §8.3 for [a_x, a_z, α, α_t, H_x, H_z].
    /// `None` if the system is singular (non-physical inputs).
    ///
    /// The three robot equations give a_x, a_z and α in terms of the hook force:
    /// m·a_x + H_x = F_X, m·a_z + H_z = F_Z − m·g, I_y·α + r_z·H_x − r_x·H_z = M_0; put into the
    /// three harrow equations they leave a 3×3 system in H_x, H_z and α_t.
    pub fn solve(&self) -> Option<HitchSolution> {
        let (m, iy, mt, it) = (
            self.robot_mass,
            self.robot_pitch_inertia,
            self.harrow_mass,
            self.harrow_pitch_inertia,
        );
        let (r, q) = (self.r, self.q);
        let (w2, wt2) = (
            self.omega * self.omega,
            self.omega_harrow * self.omega_harrow,
        );
        // Right-hand sides of the six equations (robot x, z, pitch; harrow x, z, pitch).
        let b = [
            self.robot_fx,
            self.robot_fz - m * self.g,
            self.robot_moment,
            mt * (-w2 * r.x + wt2 * q.x) - self.harrow_fx,
            mt * self.g + mt * (-w2 * r.z + wt2 * q.z) - self.harrow_fz,
            self.harrow_moment,
        ];
        // Harrow x: −m_t·a_x − m_t·r_z·α + m_t·q_z·α_t + H_x = b₃; harrow z:
        // −m_t·a_z + m_t·r_x·α − m_t·q_x·α_t + H_z = b₄; harrow pitch: I_t·α_t − q_z·H_x + q_x·H_z = b₅.
        let (mu, c) = (mt / m, mt / iy);
        #[rustfmt::skip]
        let a = [
            [1.0 + mu + c * r.z * r.z, -c * r.x * r.z,            mt * q.z],
            [-c * r.x * r.z,            1.0 + mu + c * r.x * r.x, -mt * q.x],
            [-q.z,                      q.x,                      it],
        ];
        let rhs = [
            b[3] + mu * b[0] + c * r.z * b[2],
            b[4] + mu * b[1] - c * r.x * b[2],
            b[5],
        ];
        let [hook_x, hook_z, alpha_harrow] = solve3(a, rhs)?;
        Some(HitchSolution {
            a_x: (b[0] - hook_x) / m,
            a_z: (b[1] - hook_z) / m,
            alpha: (b[2] - r.z * hook_x + r.x * hook_z) / iy,
            alpha_harrow,
            hook_x,
            hook_z,
        })
    }
}

/// The 3×3 system A·x = b by Cramer's rule (the matrix of MODEL §8.3 is well conditioned: its
/// diagonal dominates); `None` where det A is zero.
fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    // det of the matrix with columns (c0, c1, c2).
    let det = |c0: [f64; 3], c1: [f64; 3], c2: [f64; 3]| {
        c0[0] * (c1[1] * c2[2] - c1[2] * c2[1]) - c1[0] * (c0[1] * c2[2] - c0[2] * c2[1])
            + c2[0] * (c0[1] * c1[2] - c0[2] * c1[1])
    };
    let column = |k: usize| [a[0][k], a[1][k], a[2][k]];
    let (c0, c1, c2) = (column(0), column(1), column(2));
    let d = det(c0, c1, c2);
    if d == 0.0 {
        return None;
    }
    let inv = 1.0 / d;
    Some([
        det(b, c1, c2) * inv,
        det(c0, b, c2) * inv,
        det(c0, c1, b) * inv,
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn system() -> HitchSystem {
        HitchSystem {
            robot_mass: 500.0,
            robot_pitch_inertia: 150.0,
            harrow_mass: 200.0,
            harrow_pitch_inertia: 20.0,
            g: 9.81,
            ..Default::default()
        }
    }

    /// Hook at the robot CoG, harrow hanging straight below it, robot tires carrying robot and
    /// harrow: nothing moves and the hook carries exactly the harrow weight.
    #[test]
    fn hanging_harrow_weight_goes_through_the_hook() {
        let s = HitchSystem {
            q: Vec2::new(0.0, 0.5),
            robot_fz: 700.0 * 9.81,
            ..system()
        };
        let x = s.solve().unwrap();
        assert!((x.hook_z - 200.0 * 9.81).abs() < 1e-6);
        for v in [x.a_x, x.a_z, x.alpha, x.alpha_harrow, x.hook_x] {
            assert!(v.abs() < 1e-9, "{x:?}");
        }
    }

    /// Harrow carried by its own wheels at its CoG, hook in line with both CoGs: a pull F
    /// accelerates both bodies at F/(m + m_t) and the hook transmits m_t·a.
    #[test]
    fn pulling_force_accelerates_both_bodies_together() {
        let s = HitchSystem {
            r: Vec2::new(-1.0, 0.0),
            q: Vec2::new(1.3, 0.0),
            robot_fx: 700.0,
            robot_fz: 500.0 * 9.81,
            harrow_fz: 200.0 * 9.81,
            ..system()
        };
        let x = s.solve().unwrap();
        assert!((x.a_x - 1.0).abs() < 1e-9);
        assert!((x.hook_x - 200.0).abs() < 1e-9);
        assert!(x.hook_z.abs() < 1e-9 && x.alpha.abs() < 1e-12 && x.alpha_harrow.abs() < 1e-12);
    }

    #[test]
    fn a_singular_system_has_no_solution() {
        // Massless harrow without inertia hanging straight below the hook: α_t is undetermined.
        let s = HitchSystem {
            harrow_mass: 0.0,
            harrow_pitch_inertia: 0.0,
            q: Vec2::new(0.0, 0.0),
            ..system()
        };
        assert_eq!(s.solve(), None);
    }

    /// The solution satisfies Newton–Euler for both bodies written from the kinematics of
    /// MODEL §3.2 and §3.5 (an independent form of the same equations).
    #[test]
    fn solution_satisfies_newton_euler_of_both_bodies() {
        let s = HitchSystem {
            r: Vec2::new(-1.045, -0.3),
            q: Vec2::new(1.31, 0.07),
            omega: 0.3,
            omega_harrow: -0.7,
            robot_fx: 812.0,
            robot_fz: 6100.0,
            robot_moment: -140.0,
            harrow_fx: -650.0,
            harrow_fz: 1500.0,
            harrow_moment: 95.0,
            ..system()
        };
        let x = s.solve().unwrap();
        let (r, q) = (s.r, s.q);
        // Hook acceleration (§3.2) and harrow-CoG acceleration (§3.5).
        let akx = x.a_x + x.alpha * r.z - s.omega.powi(2) * r.x;
        let akz = x.a_z - x.alpha * r.x - s.omega.powi(2) * r.z;
        let atx = akx - x.alpha_harrow * q.z + s.omega_harrow.powi(2) * q.x;
        let atz = akz + x.alpha_harrow * q.x + s.omega_harrow.powi(2) * q.z;
        let checks = [
            500.0 * x.a_x - (s.robot_fx - x.hook_x),
            500.0 * x.a_z - (s.robot_fz - x.hook_z - 500.0 * 9.81),
            150.0 * x.alpha - (s.robot_moment + (-x.hook_x) * r.z - (-x.hook_z) * r.x),
            200.0 * atx - (s.harrow_fx + x.hook_x),
            200.0 * atz - (s.harrow_fz + x.hook_z - 200.0 * 9.81),
            20.0 * x.alpha_harrow - (s.harrow_moment + x.hook_x * q.z - x.hook_z * q.x),
        ];
        for (i, c) in checks.iter().enumerate() {
            assert!(c.abs() < 1e-8, "equation {i}: residual {c}");
        }
    }
}
