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
    /// tan φ and β₀ = tan(45° − φ/2), derived once from the friction angle.
    tan_phi: f64,
    beta0: f64,
}

impl ContactSoil {
    pub fn new(
        cohesion_pa: f64,
        cohesive_modulus: f64,
        frictional_modulus: f64,
        friction_angle_rad: f64,
        shear_modulus_m: f64,
        unit_weight_n_m3: f64,
    ) -> Self {
        ContactSoil {
            cohesion_pa,
            cohesive_modulus,
            frictional_modulus,
            friction_angle_rad,
            shear_modulus_m,
            unit_weight_n_m3,
            tan_phi: friction_angle_rad.tan(),
            beta0: (PI / 4.0 - friction_angle_rad / 2.0).tan(),
        }
    }

    /// The same soil with the cohesion, unit weight and shear modulus a rut has (MODEL §6.3).
    pub fn with_rut(&self, cohesion_pa: f64, unit_weight_n_m3: f64, shear_modulus_m: f64) -> Self {
        ContactSoil {
            cohesion_pa,
            unit_weight_n_m3,
            shear_modulus_m,
            ..*self
        }
    }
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
}

/// How the contact-stress integrals of MODEL §4.8 are evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Quadrature {
    /// The reference rule: trapezoid over ⌈2·(ϑ_e[°] + 1)⌉ equally spaced points.
    Trapezoid,
    /// Gauss–Legendre on each side of ϑ_m (the kink of the stress profile), with the endpoint
    /// singularities removed by a square-root substitution.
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
fn theta_m(slip: f64, entry_angle: f64, beta0: f64, k: &TireConstants) -> (f64, f64) {
    let abs_s = slip.abs();
    let beta1 = 1.0 / (1.0 + abs_s);
    let slip_value = (k.c0 + k.c1 * abs_s).min(k.theta_m_max) * entry_angle;
    if slip > 0.0 {
        return (slip_value, 1.0);
    }
    let a = beta0 / (1.0 + beta1);
    let skid_value = (2.0 * (-a + (a * a + (1.0 - beta1) / (1.0 + beta1)).sqrt()).atan())
        .min(k.theta_m_max * entry_angle);
    let base = slip / k.slip_tolerance + 1.0;
    let c_blend = if k.blend_exponent == 3.0 {
        base * base * base
    } else {
        base.powf(k.blend_exponent)
    };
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
    fn new(
        h: f64,
        slip: f64,
        radius: f64,
        width: f64,
        soil: &ContactSoil,
        k: &TireConstants,
    ) -> Self {
        let entry_angle = entry_angle(h, radius);
        let exit_angle = k.exit_angle_rad;
        let (theta_m, c_blend) = theta_m(slip, entry_angle, soil.beta0, k);
        let abs_slip = slip.abs();
        // MODEL §4.5: arc length of the contact, sinkage exponent, stiffness prefactor.
        let contact_length = (entry_angle - exit_angle) * radius;
        let b = width.min(contact_length);
        let n = k.n0 + k.n1 * abs_slip;
        let stiffness = (soil.cohesion_pa * soil.cohesive_modulus
            + b * soil.unit_weight_n_m3 * soil.frictional_modulus)
            * (n * (radius / b).ln()).exp();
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
            tan_phi: soil.tan_phi,
        }
    }

    /// Normal stress σ = K·base^n for base = cos(ϑ or its rear-region image) − cos ϑ_e (MODEL §4.6).
    #[inline]
    fn stress_from_base(&self, base: f64) -> f64 {
        // Round-off can leave `base` a hair below zero at ϑ_e; the stress there is zero.
        if base <= 0.0 {
            0.0
        } else {
            self.stiffness * (self.n * base.ln()).exp()
        }
    }

    /// Normal stress σ(ϑ) (MODEL §4.6); `cos_t` = cos ϑ.
    #[inline]
    fn normal_stress(&self, theta: f64, cos_t: f64) -> f64 {
        let base = if theta >= self.theta_m {
            cos_t - self.cos_e
        } else {
            // The rear region maps [ϑ_b, ϑ_m] linearly onto [ϑ_e, ϑ_m].
            let image = self.entry_angle
                - (theta - self.exit_angle) / (self.theta_m - self.exit_angle)
                    * (self.entry_angle - self.theta_m);
            image.cos() - self.cos_e
        };
        self.stress_from_base(base)
    }

    /// Shear displacement j(ϑ) (MODEL §4.7); `sin_t` = sin ϑ.
    #[inline]
    fn shear_displacement(&self, theta: f64, sin_t: f64, radius: f64, k: &TireConstants) -> f64 {
        let slip_j =
            || radius * ((self.entry_angle - theta) - (1.0 - self.slip) * (self.sin_e - sin_t));
        let skid_j = || {
            let f = 1.0 + self.abs_slip;
            if theta >= self.theta_m {
                radius
                    * ((self.entry_angle - theta) * (1.0 + self.k_v * f) - f * (self.sin_e - sin_t))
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

    /// Shear stress τ(ϑ) for normal stress σ (MODEL §4.8).
    #[inline]
    fn shear_stress(
        &self,
        theta: f64,
        sin_t: f64,
        sigma: f64,
        radius: f64,
        soil: &ContactSoil,
        k: &TireConstants,
    ) -> f64 {
        let tau_max = soil.cohesion_pa + sigma * self.tan_phi;
        let j = self.shear_displacement(theta, sin_t, radius, k);
        (tau_max * (1.0 - (-j / soil.shear_modulus_m).exp())).clamp(-tau_max.abs(), tau_max.abs())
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

/// Gauss–Legendre nodes and weights on [−1, 1] for `n` points (Newton iteration on the
/// Legendre polynomial; Golub–Welsch gives the same to round-off).
pub fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let mut rule = Vec::with_capacity(n);
    for i in 0..n {
        // Initial guess (Tricomi), then Newton on P_n.
        let mut x = -(PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 0.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 0 { 1.0 } else { p1 };
            let pn1 = if n == 1 { 1.0 } else { p0 };
            dp = n as f64 * (x * pn - pn1) / (x * x - 1.0);
            let dx = pn / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        rule.push((x, 2.0 / ((1.0 - x * x) * dp * dp)));
    }
    rule
}

/// Nodes per side of ϑ_m of the Gauss–Legendre rule.
pub const GAUSS_NODES: usize = 6;

/// A prepared quadrature rule for the contact integrals.
#[derive(Debug, Clone, PartialEq)]
pub enum Rule {
    /// Trapezoid over ⌈points_per_degree·(ϑ_e − ϑ_b)[°]⌉ points (MODEL §4.4).
    Trapezoid { points_per_degree: f64 },
    /// Gauss–Legendre on each side of ϑ_m in the variable u with ϑ = ϑ_end ∓ Δ·u², which
    /// removes the (cos ϑ − cos ϑ_e)^n endpoint singularity of both stress branches.
    Gauss { nodes: Vec<(f64, f64)> },
}

impl Rule {
    pub fn new(q: Quadrature, points_per_degree: f64) -> Rule {
        match q {
            Quadrature::Trapezoid => Rule::Trapezoid { points_per_degree },
            Quadrature::GaussLegendre => Rule::gauss(GAUSS_NODES),
        }
    }
    pub fn gauss(n: usize) -> Rule {
        // Map [−1, 1] to u ∈ [0, 1].
        Rule::Gauss {
            nodes: gauss_legendre(n)
                .into_iter()
                .map(|(x, w)| (0.5 * (x + 1.0), 0.5 * w))
                .collect(),
        }
    }
}

/// Stress resultants of one tire at sinkage coordinate `h` (negative = in the soil) and slip
/// `slip` (MODEL §4.1–4.9, without the post-processing rules of §4.10).
/// `speed` is the robot CoG speed, used only for the low-speed scaling of the angles (§4.9).
#[allow(clippy::too_many_arguments)]
pub fn contact_forces(
    h: f64,
    slip: f64,
    speed: f64,
    radius: f64,
    width: f64,
    soil: &ContactSoil,
    k: &TireConstants,
    rule: &Rule,
) -> ContactForces {
    // MODEL §4.1: no contact.
    if h >= 0.0 {
        return ContactForces::default();
    }
    let p = Profile::new(h, slip, radius, width, soil, k);
    let mut sums = Sums::default();
    match rule {
        Rule::Trapezoid { points_per_degree } => {
            // MODEL §4.4: N points from ϑ_b to ϑ_e inclusive, trapezoid weights (§4.8).
            let n_points =
                ((points_per_degree * (p.entry_angle - p.exit_angle) / DEG).ceil() as usize).max(2);
            let step = (p.entry_angle - p.exit_angle) / (n_points - 1) as f64;
            for i in 0..n_points {
                // MATLAB linspace: the last point is exactly ϑ_e.
                let theta = if i + 1 == n_points {
                    p.entry_angle
                } else {
                    p.exit_angle + step * i as f64
                };
                let weight = if i == 0 || i + 1 == n_points {
                    0.5 * step
                } else {
                    step
                };
                let (sin_t, cos_t) = theta.sin_cos();
                let sigma = p.normal_stress(theta, cos_t);
                let tau = p.shear_stress(theta, sin_t, sigma, radius, soil, k);
                sums.add(weight, sigma, tau, sin_t, cos_t);
            }
        }
        Rule::Gauss { nodes } => {
            let front = p.entry_angle - p.theta_m;
            let rear = p.theta_m - p.exit_angle;
            for &(u, w) in nodes {
                let u2 = u * u;
                // Front side ϑ = ϑ_e − front·u² and rear side ϑ = ϑ_b + rear·u² (dϑ = 2·side·u du).
                // The rear region's image angle is then the front node itself, so both share σ.
                let theta_f = p.entry_angle - front * u2;
                let theta_r = p.exit_angle + rear * u2;
                let (sin_f, cos_f) = theta_f.sin_cos();
                let (sin_r, cos_r) = theta_r.sin_cos();
                let sigma = p.stress_from_base(cos_f - p.cos_e);
                let tau_f = p.shear_stress(theta_f, sin_f, sigma, radius, soil, k);
                let tau_r = p.shear_stress(theta_r, sin_r, sigma, radius, soil, k);
                sums.add(w * 2.0 * front * u, sigma, tau_f, sin_f, cos_f);
                sums.add(w * 2.0 * rear * u, sigma, tau_r, sin_r, cos_r);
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
    let clamp_angle = |a: f64| {
        if a.is_nan() {
            p.entry_angle
        } else {
            a.max(p.exit_angle).min(p.entry_angle)
        }
    };
    let mut psi_sigma = clamp_angle((-f_sigma_x / f_sigma_z).atan());
    let mut psi_tau = clamp_angle((f_tau_z / f_tau_x).atan());
    let slow = 0.3 / 3.6;
    if speed < slow {
        let scale = speed.max(0.0) / slow;
        psi_sigma *= scale;
        psi_tau *= scale;
    }
    ContactForces {
        torque_nm,
        f_sigma_z,
        f_sigma_x,
        f_tau_z,
        f_tau_x,
        psi_sigma,
        psi_tau,
    }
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
pub fn apply_low_speed_rules(
    f: &mut ContactForces,
    instance: TireInstance,
    speed: f64,
    spin: f64,
    low_speed_factor: bool,
) {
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
        let coefficient = if instance == TireInstance::Harrow {
            200.0
        } else {
            500.0
        };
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
pub fn slip_ratio(
    radius: f64,
    cog_speed: f64,
    wheel_speed: f64,
    abs_spin: f64,
    upper_blend_speed: f64,
) -> f64 {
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

/// A wheel pressed into the soil with a fixed vertical load, as on a single-wheel test rig.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigPoint {
    pub slip: f64,
    /// Sinkage coordinate h (negative = below the surface).
    pub sinkage_m: f64,
    pub forces: ContactForces,
}

/// Finds the sinkage at which F_σz + F_τz equals `load_n` at slip `slip` (bisection on h over
/// the lower half of the wheel), at a rig speed of 2 m/s and without the low-speed rules.
/// `None` if even the deepest contact cannot carry the load.
pub fn sinkage_at_load(
    load_n: f64,
    slip: f64,
    radius: f64,
    width: f64,
    soil: &ContactSoil,
    k: &TireConstants,
    rule: &Rule,
) -> Option<RigPoint> {
    let rig_speed = 2.0;
    let vertical = |h: f64| {
        let f = contact_forces(h, slip, rig_speed, radius, width, soil, k, rule);
        f.f_sigma_z + f.f_tau_z
    };
    let (mut shallow, mut deep) = (0.0, -0.999 * radius);
    if vertical(deep) < load_n {
        return None;
    }
    for _ in 0..200 {
        let mid = 0.5 * (shallow + deep);
        if vertical(mid) < load_n {
            shallow = mid
        } else {
            deep = mid
        }
        if (shallow - deep).abs() < 1e-12 {
            break;
        }
    }
    let h = 0.5 * (shallow + deep);
    Some(RigPoint {
        slip,
        sinkage_m: h,
        forces: contact_forces(h, slip, rig_speed, radius, width, soil, k, rule),
    })
}
