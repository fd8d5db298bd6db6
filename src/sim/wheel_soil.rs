//! Rigid wheel on deformable soil: the Wong–Reece / Bekker contact model of MODEL §4,
//! the low-speed post-processing rules of §4.10 and the slip ratio of §5.
//!
//! All quantities are per tire; the caller doubles them per axle (MODEL §4.11).

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

const DEG: f64 = PI / 180.0;

/// The soil a tire presses into. For the rear tire `cohesion_pa`, `unit_weight_n_m3` and
/// `shear_modulus_m` are the rut averages of MODEL §6.3; the others are always virgin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactSoil {
    pub cohesion_pa: f64,
    pub cohesive_modulus: f64,
    pub frictional_modulus: f64,
    pub friction_angle_rad: f64,
    pub shear_modulus_m: f64,
    pub unit_weight_n_m3: f64,
}

/// Soil-independent tire constants (MODEL §1.4, the paper's Table 5 and `params2`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TireConstants {
    pub c0: f64,
    pub c1: f64,
    pub n0: f64,
    pub n1: f64,
    /// Exit (rear) contact angle ϑ_b [rad], −1° in the reference.
    pub exit_angle_rad: f64,
    /// Upper clamp of the ϑ_m coefficient (0.9).
    pub theta_m_max: f64,
    /// Slip/skid blend width s_tol (0.1).
    pub slip_tolerance: f64,
    /// Blend exponent p (3).
    pub blend_exponent: f64,
    /// Trapezoid points per degree of contact arc (2).
    pub points_per_degree: f64,
}

/// How the contact-stress integrals of MODEL §4.8 are evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Quadrature {
    /// The reference rule: trapezoid over ⌈2·(ϑ_e[°] + 1)⌉ equally spaced points.
    Trapezoid,
    /// Gauss–Legendre, 8 nodes on each side of ϑ_m (the kink of the stress profile).
    #[default]
    GaussLegendre,
}

/// Stress resultants of one tire (MODEL §4.8–4.9).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactForces {
    /// Reaction torque T [N·m], positive when it opposes forward rotation.
    pub torque_nm: f64,
    pub f_sigma_z: f64,
    pub f_sigma_x: f64,
    pub f_tau_z: f64,
    pub f_tau_x: f64,
    /// Application angles ψ_σ, ψ_τ [rad].
    pub psi_sigma: f64,
    pub psi_tau: f64,
}

/// Contact angles and stress-profile shape at one (sinkage, slip) state.
#[derive(Debug, Clone, Copy)]
struct Profile {
    entry_angle: f64,
    exit_angle: f64,
    theta_m: f64,
    /// Blend weight C_0 of the slip/skid versions (1 = pure slip).
    c_blend: f64,
    n: f64,
    stiffness: f64,
    abs_slip: f64,
    slip: f64,
    k_v: f64,
    sin_e: f64,
    cos_e: f64,
    sin_m: f64,
    tan_phi: f64,
}

/// Entry angle ϑ_e for a sinkage coordinate `h` < 0 (MODEL §4.2).
pub fn entry_angle(h: f64, radius: f64) -> f64 {
    (((radius + h.max(-radius)) / radius).acos()).min(89.0 * DEG)
}

/// Angle of maximum normal stress ϑ_m and the blend weight C_0 (MODEL §4.3).
fn theta_m(slip: f64, entry_angle: f64, phi: f64, k: &TireConstants) -> (f64, f64) {
    let abs_s = slip.abs();
    let beta1 = 1.0 / (1.0 + abs_s);
    let beta0 = (PI / 4.0 - phi / 2.0).tan();
    let slip_value = (k.c0 + k.c1 * abs_s).min(k.theta_m_max) * entry_angle;
    let a = beta0 / (1.0 + beta1);
    let skid_value = (2.0
        * (-a + (a * a + (1.0 - beta1) / (1.0 + beta1)).sqrt()).atan())
    .min(k.theta_m_max * entry_angle);
    let c_blend = (slip / k.slip_tolerance + 1.0).powf(k.blend_exponent);
    let theta = if slip < -k.slip_tolerance {
        skid_value
    } else if slip <= 0.0 {
        (1.0 - c_blend) * skid_value + c_blend * slip_value
    } else {
        slip_value
    };
    (theta, c_blend)
}

impl Profile {
    fn new(h: f64, slip: f64, radius: f64, width: f64, soil: &ContactSoil, k: &TireConstants) -> Self {
        let entry_angle = entry_angle(h, radius);
        let exit_angle = k.exit_angle_rad;
        let phi = soil.friction_angle_rad;
        let (theta_m, c_blend) = theta_m(slip, entry_angle, phi, k);
        let abs_slip = slip.abs();
        // MODEL §4.5: arc length of the contact, sinkage exponent, stiffness prefactor.
        let contact_length = (entry_angle - exit_angle) * radius;
        let b = width.min(contact_length);
        let n = k.n0 + k.n1 * abs_slip;
        let stiffness = (soil.cohesion_pa * soil.cohesive_modulus
            + b * soil.unit_weight_n_m3 * soil.frictional_modulus)
            * (radius / b).powf(n);
        let (sin_e, cos_e) = entry_angle.sin_cos();
        let sin_m = theta_m.sin();
        // MODEL §4.7: K_v of the skid shear displacement.
        let beta1 = 1.0 / (1.0 + abs_slip);
        let k_v = beta1 * ((1.0 + abs_slip) * (sin_e - sin_m) / (entry_angle - theta_m) - 1.0);
        Profile {
            entry_angle,
            exit_angle,
            theta_m,
            c_blend,
            n,
            stiffness,
            abs_slip,
            slip,
            k_v,
            sin_e,
            cos_e,
            sin_m,
            tan_phi: phi.tan(),
        }
    }

    /// Normal stress σ(ϑ) (MODEL §4.6); `cos_t` = cos ϑ.
    #[inline]
    fn normal_stress(&self, theta: f64, cos_t: f64) -> f64 {
        let base = if theta >= self.theta_m {
            cos_t - self.cos_e
        } else {
            let mapped = self.entry_angle
                - (theta - self.exit_angle) / (self.theta_m - self.exit_angle)
                    * (self.entry_angle - self.theta_m);
            mapped.cos() - self.cos_e
        };
        // Round-off can leave `base` a hair below zero at ϑ_e; the stress there is zero.
        if base <= 0.0 { 0.0 } else { self.stiffness * base.powf(self.n) }
    }

    /// Shear displacement j(ϑ) (MODEL §4.7); `sin_t` = sin ϑ.
    #[inline]
    fn shear_displacement(&self, theta: f64, sin_t: f64, radius: f64, k: &TireConstants) -> f64 {
        let slip_j = || radius * ((self.entry_angle - theta) - (1.0 - self.slip) * (self.sin_e - sin_t));
        let skid_j = || {
            let f = 1.0 + self.abs_slip;
            if theta >= self.theta_m {
                radius
                    * ((self.entry_angle - theta) * (1.0 + self.k_v * f)
                        - f * (self.sin_e - sin_t))
            } else {
                radius * ((self.theta_m - theta) - f * (self.sin_m - sin_t))
            }
        };
        if self.slip > 0.0 {
            slip_j()
        } else if self.slip >= -k.slip_tolerance {
            (1.0 - self.c_blend) * skid_j() + self.c_blend * slip_j()
        } else {
            skid_j()
        }
    }

    /// Integrands at ϑ: (σ, τ) (MODEL §4.6–4.8).
    #[inline]
    fn stresses(&self, theta: f64, sin_t: f64, cos_t: f64, radius: f64, soil: &ContactSoil, k: &TireConstants) -> (f64, f64) {
        let sigma = self.normal_stress(theta, cos_t);
        let tau_max = soil.cohesion_pa + sigma * self.tan_phi;
        let j = self.shear_displacement(theta, sin_t, radius, k);
        let tau = (tau_max * (1.0 - (-j / soil.shear_modulus_m).exp()))
            .clamp(-tau_max.abs(), tau_max.abs());
        (sigma, tau)
    }
}

/// Running sums of the five integrals of MODEL §4.8 (without the w·R factors).
#[derive(Default)]
struct Sums {
    sigma_cos: f64,
    sigma_sin: f64,
    tau_sin: f64,
    tau_cos: f64,
    tau: f64,
}

impl Sums {
    #[inline]
    fn add(&mut self, weight: f64, sigma: f64, tau: f64, sin_t: f64, cos_t: f64) {
        self.sigma_cos += weight * sigma * cos_t;
        self.sigma_sin += weight * sigma * sin_t;
        self.tau_sin += weight * tau * sin_t;
        self.tau_cos += weight * tau * cos_t;
        self.tau += weight * tau;
    }
}

/// Gauss–Legendre nodes and weights on [−1, 1], 8 points.
const GL8: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (-0.525_532_409_916_329_0, 0.313_706_645_877_887_3),
    (-0.183_434_642_495_649_8, 0.362_683_783_378_362_0),
    (0.183_434_642_495_649_8, 0.362_683_783_378_362_0),
    (0.525_532_409_916_329_0, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
];

/// Stress resultants of one tire at sinkage coordinate `h` (negative = in the soil) and slip
/// `slip` (MODEL §4.1–4.9, without the post-processing rules of §4.10).
/// `speed` is the robot CoG speed, used only for the low-speed scaling of the angles (§4.9).
pub fn contact_forces(
    h: f64,
    slip: f64,
    speed: f64,
    radius: f64,
    width: f64,
    soil: &ContactSoil,
    k: &TireConstants,
    quadrature: Quadrature,
) -> ContactForces {
    // MODEL §4.1: no contact.
    if h >= 0.0 {
        return ContactForces::default();
    }
    let p = Profile::new(h, slip, radius, width, soil, k);
    let mut sums = Sums::default();
    match quadrature {
        Quadrature::Trapezoid => {
            // MODEL §4.4: N points from ϑ_b to ϑ_e inclusive, trapezoid weights.
            let n_points = (k.points_per_degree * (p.entry_angle - p.exit_angle) / DEG).ceil() as usize;
            let n_points = n_points.max(2);
            let step = (p.entry_angle - p.exit_angle) / (n_points - 1) as f64;
            for i in 0..n_points {
                // MATLAB linspace: the last point is exactly ϑ_e.
                let theta = if i + 1 == n_points { p.entry_angle } else { p.exit_angle + step * i as f64 };
                let (sin_t, cos_t) = theta.sin_cos();
                let (sigma, tau) = p.stresses(theta, sin_t, cos_t, radius, soil, k);
                let weight = if i == 0 || i + 1 == n_points { 0.5 * step } else { step };
                sums.add(weight, sigma, tau, sin_t, cos_t);
            }
        }
        Quadrature::GaussLegendre => {
            for (lo, hi) in [(p.exit_angle, p.theta_m), (p.theta_m, p.entry_angle)] {
                let half = 0.5 * (hi - lo);
                let mid = 0.5 * (hi + lo);
                for (x, w) in GL8 {
                    let theta = mid + half * x;
                    let (sin_t, cos_t) = theta.sin_cos();
                    let (sigma, tau) = p.stresses(theta, sin_t, cos_t, radius, soil, k);
                    sums.add(w * half, sigma, tau, sin_t, cos_t);
                }
            }
        }
    }
    let wr = width * radius;
    let f_sigma_z = wr * sums.sigma_cos;
    let f_sigma_x = -wr * sums.sigma_sin;
    let f_tau_z = wr * sums.tau_sin;
    let f_tau_x = wr * sums.tau_cos;
    let torque_nm = wr * radius * sums.tau;
    // MODEL §4.9: single-argument arctan, clamped to the contact arc (NaN → ϑ_e).
    let clamp_angle = |a: f64| if a.is_nan() { p.entry_angle } else { a.max(p.exit_angle).min(p.entry_angle) };
    let mut psi_sigma = clamp_angle((-f_sigma_x / f_sigma_z).atan());
    let mut psi_tau = clamp_angle((f_tau_z / f_tau_x).atan());
    let slow = 0.3 / 3.6;
    if speed < slow {
        let scale = speed.max(0.0) / slow;
        psi_sigma *= scale;
        psi_tau *= scale;
    }
    ContactForces { torque_nm, f_sigma_z, f_sigma_x, f_tau_z, f_tau_x, psi_sigma, psi_tau }
}

/// Which of the three tire instances a force belongs to (MODEL §4.12).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TireInstance {
    Front,
    Rear,
    Harrow,
}

/// The post-processing rules R1–R5 of MODEL §4.10, applied in order.
/// `speed` = robot CoG speed, `spin` = the wheel's relative spin, `low_speed_factor` = whether
/// rule R4 applies to this instance (front: drive ≠ FWD, rear: drive = FWD, harrow: always).
pub fn apply_low_speed_rules(f: &mut ContactForces, instance: TireInstance, speed: f64, spin: f64, low_speed_factor: bool) {
    // R1
    if spin <= 0.0 && speed <= 0.0 {
        f.f_sigma_x = 0.0;
        f.f_tau_x = 0.0;
    }
    // R2
    if spin <= 0.0 {
        f.f_sigma_x = f.f_sigma_x.min(0.0);
        if instance != TireInstance::Rear {
            f.f_tau_x = f.f_tau_x.min(0.0);
        }
    }
    // R3: restoring push when rolling backwards.
    if speed < 0.0 {
        let coefficient = if instance == TireInstance::Harrow { 200.0 } else { 500.0 };
        f.f_tau_x = f.f_tau_x.max(coefficient * speed.abs());
    }
    // R4
    if low_speed_factor {
        let factor = (20.0 * speed).tanh().abs();
        f.f_sigma_x *= factor;
        f.f_tau_x *= factor;
    }
    // R5: rear wheel at standstill.
    if instance == TireInstance::Rear && (0.0..0.1 / 3.6).contains(&speed) && spin <= 0.0 {
        f.f_tau_x = -10.0 * (50.0 * speed).tanh();
        f.f_sigma_x = 0.0;
    }
}

/// Lower speed of the low-speed slip blend (MODEL §5): 0.1 km/h.
pub const SLIP_BLEND_LOWER_M_S: f64 = 0.1 / 3.6;

/// Slip ratio (MODEL §5). `radius` of the wheel, `cog_speed` = robot CoG x-speed (selects the
/// blend), `wheel_speed` = bottom-point x-speed v_w, `abs_spin` = absolute wheel angular speed,
/// `upper_blend_speed` = v_u. Below v_u the value is partly a velocity difference [m/s].
pub fn slip_ratio(radius: f64, cog_speed: f64, wheel_speed: f64, abs_spin: f64, upper_blend_speed: f64) -> f64 {
    let v_hat = cog_speed.max(0.0);
    let v_l = SLIP_BLEND_LOWER_M_S;
    let delta = abs_spin * radius - wheel_speed;
    let s = if v_hat > upper_blend_speed {
        delta / wheel_speed
    } else if v_hat < v_l {
        delta
    } else {
        let span = upper_blend_speed - v_l;
        (upper_blend_speed - v_hat) / span * delta + (v_hat - v_l) / span * (delta / wheel_speed)
    };
    s.max(-1.0)
}
