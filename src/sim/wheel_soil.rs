//! Rigid wheel on deformable soil: the Wong–Reece / Bekker contact model of MODEL §4,
//! the low-speed post-processing rules of §4.10 and the slip ratio of §5.
//!
//! All quantities are per tire; the caller doubles them per axle (MODEL §4.11).

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use super::fastmath;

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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Quadrature {
    /// The reference rule: trapezoid over ⌈2·(ϑ_e[°] + 1)⌉ equally spaced points.
    Trapezoid,
    /// Gauss–Legendre on each side of ϑ_m (the kink of the stress profile), split again where τ
    /// meets its clamp, with the endpoint singularities removed by a square-root substitution.
    #[default]
    GaussLegendre,
}

/// Stress resultants of one tire (MODEL §4.8–4.9).
#[derive(Debug, Clone, Copy, PartialEq)]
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
    /// (sin ψ_σ, cos ψ_σ) and (sin ψ_τ, cos ψ_τ), for the application points.
    pub psi_sigma_sin_cos: (f64, f64),
    pub psi_tau_sin_cos: (f64, f64),
}

impl Default for ContactForces {
    /// No contact: zero forces, ψ = 0.
    fn default() -> Self {
        ContactForces {
            torque_nm: 0.0,
            f_sigma_z: 0.0,
            f_sigma_x: 0.0,
            f_tau_z: 0.0,
            f_tau_x: 0.0,
            psi_sigma: 0.0,
            psi_tau: 0.0,
            psi_sigma_sin_cos: (0.0, 1.0),
            psi_tau_sin_cos: (0.0, 1.0),
        }
    }
}

/// Contact angles and stress-profile shape at one (sinkage, slip) state.
#[derive(Debug, Clone, Copy)]
struct Profile {
    entry_angle: f64,
    exit_angle: f64,
    theta_m: f64,
    n: f64,
    /// The stiffness prefactor K = (c·k_c + b·γ_s·k_φ)·(R/b)^n as its two factors, so that
    /// σ = (c·k_c + b·γ_s·k_φ)·(R·base/b)^n takes one power per node and none per profile.
    modulus: f64,
    radius_over_b: f64,
    /// Shear displacement j on the front (ϑ ≥ ϑ_m) and rear (ϑ < ϑ_m) side of ϑ_m.
    shear_front: ShearForm,
    shear_rear: ShearForm,
    sin_e: f64,
    cos_e: f64,
    sin_m: f64,
    tan_phi: f64,
}

/// The shear displacement of MODEL §4.7 on one side of ϑ_m: every version and blend of j there
/// is j(ϑ) = p + q·ϑ + w·sin ϑ (R folded into the coefficients).
#[derive(Debug, Clone, Copy)]
struct ShearForm {
    p: f64,
    q: f64,
    w: f64,
}

impl ShearForm {
    #[inline(always)]
    fn at(&self, theta: f64, sin_t: f64) -> f64 {
        self.p + self.q * theta + self.w * sin_t
    }

    /// (1 − c)·self + c·other.
    #[inline(always)]
    fn blend(&self, other: &ShearForm, c: f64) -> ShearForm {
        ShearForm {
            p: (1.0 - c) * self.p + c * other.p,
            q: (1.0 - c) * self.q + c * other.q,
            w: (1.0 - c) * self.w + c * other.w,
        }
    }

    /// The angles in the open interval (lo, hi) where j crosses `level`, ascending; `lo` and
    /// `hi` are (ϑ, sin ϑ). At most two: w > 0, so j is concave wherever sin ϑ > 0 (the 1° below
    /// ϑ = 0, where it is not, is too short to hold two).
    #[inline(always)]
    fn crossings(&self, level: f64, lo: (f64, f64), hi: (f64, f64)) -> ([f64; 2], usize) {
        let g = |theta: f64, sin_t: f64| self.at(theta, sin_t) - level;
        let (g_lo, g_hi) = (g(lo.0, lo.1), g(hi.0, hi.1));
        if (g_lo < 0.0) != (g_hi < 0.0) {
            return ([self.crossing(level, (lo.0, g_lo), (hi.0, g_hi)), 0.0], 1);
        }
        if g_lo >= 0.0 {
            return ([0.0; 2], 0);
        }
        // Both ends below the level: j rises above it only around its maximum, cos ϑ* = −q/w.
        let c = -self.q / self.w;
        if c.abs() < 1.0 {
            let top = fastmath::acos(c);
            let g_top = g(top, (1.0 - c * c).sqrt());
            if lo.0 < top && top < hi.0 && g_top > 0.0 {
                return (
                    [
                        self.crossing(level, (lo.0, g_lo), (top, g_top)),
                        self.crossing(level, (top, g_top), (hi.0, g_hi)),
                    ],
                    2,
                );
            }
        }
        ([0.0; 2], 0)
    }

    /// The crossing of `level` between a and b, given as (ϑ, j(ϑ) − level) with opposite signs:
    /// Newton from the secant point, kept inside the bracket by bisection.
    #[inline(always)]
    fn crossing(&self, level: f64, a: (f64, f64), b: (f64, f64)) -> f64 {
        let a_below = a.1 < 0.0;
        let mut theta = a.0 - a.1 * (b.0 - a.0) / (b.1 - a.1);
        let (mut a, mut b) = (a.0, b.0);
        for _ in 0..50 {
            let (sin_t, cos_t) = fastmath::sin_cos(theta);
            let value = self.at(theta, sin_t) - level;
            if (value < 0.0) == a_below {
                a = theta;
            } else {
                b = theta;
            }
            let mut next = theta - value / (self.q + self.w * cos_t);
            if !(next > a && next < b) {
                next = 0.5 * (a + b);
            }
            // Newton converges quadratically: after a step of 1e-9 the error is ~1e-17.
            let done = (next - theta).abs() < 1e-9;
            theta = next;
            if done {
                break;
            }
        }
        theta
    }
}

/// Entry angle ϑ_e for a sinkage coordinate `h` < 0 (MODEL §4.2).
#[inline(always)]
pub fn entry_angle(h: f64, radius: f64) -> f64 {
    fastmath::acos((radius + h.max(-radius)) / radius).min(89.0 * DEG)
}

/// Angle of maximum normal stress ϑ_m and the blend weight C_0 (MODEL §4.3).
#[inline(always)]
fn theta_m(slip: f64, entry_angle: f64, beta0: f64, k: &TireConstants) -> (f64, f64) {
    let abs_s = slip.abs();
    let beta1 = 1.0 / (1.0 + abs_s);
    let slip_value = (k.c0 + k.c1 * abs_s).min(k.theta_m_max) * entry_angle;
    if slip > 0.0 {
        return (slip_value, 1.0);
    }
    let a = beta0 / (1.0 + beta1);
    let skid_value = (2.0 * fastmath::atan(-a + (a * a + (1.0 - beta1) / (1.0 + beta1)).sqrt()))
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
    #[inline(always)]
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
        let modulus = soil.cohesion_pa * soil.cohesive_modulus
            + b * soil.unit_weight_n_m3 * soil.frictional_modulus;
        let radius_over_b = radius / b;
        let (sin_e, cos_e) = fastmath::sin_cos(entry_angle);
        let sin_m = fastmath::sin_cos(theta_m).0;
        // MODEL §4.7: the slip version j⁺ = R·[(ϑ_e − ϑ) − (1 − s)(sin ϑ_e − sin ϑ)] on both sides.
        let slip_form = ShearForm {
            p: radius * (entry_angle - (1.0 - slip) * sin_e),
            q: -radius,
            w: radius * (1.0 - slip),
        };
        // The skid version j⁻ with K_v = β₁·[(1 + |s|)(sin ϑ_e − sin ϑ_m)/(ϑ_e − ϑ_m) − 1].
        let f = 1.0 + abs_slip;
        let beta1 = 1.0 / f;
        let k_v = beta1 * (f * (sin_e - sin_m) / (entry_angle - theta_m) - 1.0);
        let a = 1.0 + k_v * f;
        let skid_front = ShearForm {
            p: radius * (entry_angle * a - f * sin_e),
            q: -radius * a,
            w: radius * f,
        };
        let skid_rear = ShearForm {
            p: radius * (theta_m - f * sin_m),
            q: -radius,
            w: radius * f,
        };
        // Selection and blend by C_0 (MODEL §4.7).
        let (shear_front, shear_rear) = if slip > 0.0 {
            (slip_form, slip_form)
        } else if slip >= -k.slip_tolerance {
            (
                skid_front.blend(&slip_form, c_blend),
                skid_rear.blend(&slip_form, c_blend),
            )
        } else {
            (skid_front, skid_rear)
        };
        Profile {
            entry_angle,
            exit_angle,
            theta_m,
            n,
            modulus,
            radius_over_b,
            shear_front,
            shear_rear,
            sin_e,
            cos_e,
            sin_m,
            tan_phi: soil.tan_phi,
        }
    }

    /// The application angle ψ = arctan(`ratio`) of MODEL §4.9 with its sine and cosine (see
    /// [`contact_kernel`]). A method, not a closure, so that it is compiled into each copy of
    /// the contact.
    #[inline(always)]
    fn application_angle(&self, ratio: f64, speed: f64, angles: Angles) -> (f64, (f64, f64)) {
        let p = self;
        let slow = 0.3 / 3.6;
        if speed < slow {
            let angle = fastmath::atan(ratio);
            let clamped = if angle.is_nan() {
                p.entry_angle
            } else {
                angle.max(p.exit_angle).min(p.entry_angle)
            };
            let psi = clamped * speed.max(0.0) / slow;
            return (psi, psi.sin_cos());
        }
        if ratio.is_nan() || ratio * p.cos_e >= p.sin_e {
            return (p.entry_angle, (p.sin_e, p.cos_e));
        }
        // Below ϑ_b only if r < tan ϑ_b, which needs no look when ϑ_b ≤ 0 ≤ r.
        if ratio < 0.0 || p.exit_angle > 0.0 {
            let (sin_b, cos_b) = fastmath::sin_cos(p.exit_angle);
            if ratio * cos_b <= sin_b {
                return (p.exit_angle, (sin_b, cos_b));
            }
        }
        let cos = 1.0 / (1.0 + ratio * ratio).sqrt();
        let psi = match angles {
            Angles::Full => fastmath::atan(ratio).max(p.exit_angle).min(p.entry_angle),
            Angles::SinCosOnly => f64::NAN,
        };
        (psi, (ratio * cos, cos))
    }

    /// Normal stresses σ = K·base^n for base = cos(ϑ or its rear-region image) − cos ϑ_e
    /// (MODEL §4.5–4.6), a block at a time.
    #[inline(always)]
    fn stresses<const FUSED: bool, const N: usize>(&self, base: &[f64; N]) -> [f64; N] {
        // Round-off can leave `base` a hair below zero at ϑ_e; the stress there is zero (and
        // the logarithm is taken of 1 instead).
        let mut power = [0.0; N];
        for i in 0..N {
            power[i] = if base[i] <= 0.0 {
                1.0
            } else {
                self.radius_over_b * base[i]
            };
        }
        fastmath::ln_each::<FUSED, N>(&mut power);
        for v in power.iter_mut() {
            *v *= self.n;
        }
        fastmath::exp_each::<FUSED, N>(&mut power);
        let mut sigma = [0.0; N];
        for i in 0..N {
            sigma[i] = if base[i] <= 0.0 {
                0.0
            } else {
                self.modulus * power[i]
            };
        }
        sigma
    }

    /// Shear displacement j(ϑ) (MODEL §4.7); `sin_t` = sin ϑ.
    #[inline(always)]
    fn shear_displacement(&self, theta: f64, sin_t: f64) -> f64 {
        if theta >= self.theta_m {
            self.shear_front.at(theta, sin_t)
        } else {
            self.shear_rear.at(theta, sin_t)
        }
    }

    /// The rear-region image of ϑ < ϑ_m on the front side (MODEL §4.6).
    #[inline(always)]
    fn image(&self, theta: f64) -> f64 {
        self.entry_angle
            - (theta - self.exit_angle) / (self.theta_m - self.exit_angle)
                * (self.entry_angle - self.theta_m)
    }

    /// Gauss–Legendre over the front-side panel [lower, upper] ⊆ [ϑ_m, ϑ_e] and over its rear
    /// image (the rear nodes are the images of the front ones, so both share σ). `singular`: the
    /// panel ends at ϑ_e and uses ϑ = upper − Δ·u² (dϑ = 2Δ·u du), which removes the
    /// (cos ϑ − cos ϑ_e)^n endpoint singularity of both stress branches. `M` lanes per block
    /// laid out as `layout` says, `S` lanes of σ.
    #[inline(always)]
    #[allow(clippy::needless_range_loop, clippy::too_many_arguments)] // parallel arrays by index
    fn panel<const FUSED: bool, const M: usize, const S: usize>(
        &self,
        blocks: &[NodeBlock<M>],
        layout: &Layout<M, S>,
        lower: f64,
        upper: f64,
        singular: bool,
        sums: &mut LaneSums<M>,
        soil: &ContactSoil,
    ) {
        let width = upper - lower;
        // Rear width per front width: the rear region maps linearly onto the front one
        // (MODEL §4.6), ϑ_rear = ϑ_b + (ϑ_e − ϑ_front)·ratio.
        let ratio = (self.theta_m - self.exit_angle) / (self.entry_angle - self.theta_m);
        let inv_k = 1.0 / soil.shear_modulus_m;
        let level = -soil.shear_modulus_m * std::f64::consts::LN_2;
        // ϑ = start + step·g and weight = scale·h on each side, with g, h of the block's lanes:
        // (u, w) in ϑ itself, (u², 2u·w) in the singular panel.
        let (front_start, front_step) = if singular {
            (upper, -width)
        } else {
            (lower, width)
        };
        let rear_start = self.exit_angle + (self.entry_angle - front_start) * ratio;
        let rear_step = -front_step * ratio;
        let rear_scale = width * ratio;
        for block in blocks {
            let (g, h) = (&block.g, &block.h);
            let mut n = Nodes::<M>::new();
            for k in 0..M {
                (n.theta[k], n.weight[k]) = if layout.rear[k] {
                    (rear_start + rear_step * g[k], rear_scale * h[k])
                } else {
                    (front_start + front_step * g[k], width * h[k])
                };
            }
            fastmath::sin_cos_each::<FUSED, M>(&n.theta, &mut n.sin, &mut n.cos);
            // σ from the front nodes' cosines; each rear node takes its front node's σ.
            let mut base = [0.0; S];
            for i in 0..S {
                base[i] = n.cos[layout.front_of_sigma[i]] - self.cos_e;
            }
            let sigma_front = self.stresses::<FUSED, S>(&base);
            // e^(−j/k) on each side. No kink lies inside the panel, so where j is below the
            // clamp level at one node of a side, τ = −τ_max at all of them (MODEL §4.8): 4 (any
            // value above 2) gives exactly that τ, and stands in for the exponential, which
            // may be out of range there.
            let r = layout.first_rear;
            let clamped_front = self.shear_front.at(n.theta[0], n.sin[0]) < level;
            let clamped_rear = self.shear_rear.at(n.theta[r], n.sin[r]) < level;
            let mut decay = [0.0; M];
            for k in 0..M {
                let shear = if layout.rear[k] {
                    &self.shear_rear
                } else {
                    &self.shear_front
                };
                decay[k] = -shear.at(n.theta[k], n.sin[k]) * inv_k;
            }
            if !(clamped_front && clamped_rear) {
                fastmath::exp_each::<FUSED, M>(&mut decay);
            }
            for k in 0..M {
                let clamped = if layout.rear[k] {
                    clamped_rear
                } else {
                    clamped_front
                };
                if clamped {
                    decay[k] = 4.0;
                }
            }
            // MODEL §4.8: τ = clamp(τ_max·(1 − e^(−j/k)), −|τ_max|, |τ_max|), τ_max = c + σ·tan φ,
            // summed lane by lane.
            for k in 0..M {
                let sigma = sigma_front[layout.sigma_of[k]];
                let tau_max = soil.cohesion_pa + sigma * self.tan_phi;
                let tau = clamp_abs(tau_max * (1.0 - decay[k]), tau_max.abs());
                let (weight, sin_t, cos_t) = (n.weight[k], n.sin[k], n.cos[k]);
                sums.sigma_cos[k] += weight * sigma * cos_t;
                sums.sigma_sin[k] += weight * sigma * sin_t;
                sums.tau_sin[k] += weight * tau * sin_t;
                sums.tau_cos[k] += weight * tau * cos_t;
                sums.tau[k] += weight * tau;
            }
        }
    }

    /// Adds one node to the five integrals of MODEL §4.8, with the shear stress
    /// τ = clamp(τ_max·(1 − e^(−j/k)), −|τ_max|, |τ_max|) and τ_max = c + σ·tan φ.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn add_node(
        &self,
        sums: &mut Sums,
        soil: &ContactSoil,
        weight: f64,
        sigma: f64,
        decay: f64,
        sin_t: f64,
        cos_t: f64,
    ) {
        let tau_max = soil.cohesion_pa + sigma * self.tan_phi;
        let tau = (tau_max * (1.0 - decay)).clamp(-tau_max.abs(), tau_max.abs());
        sums.add(weight, sigma, tau, sin_t, cos_t);
    }

    /// Adds the nodes of `block` to the five integrals of MODEL §4.8, with the shear stress
    /// τ = clamp(τ_max·(1 − e^(−j/k)), −|τ_max|, |τ_max|) and τ_max = c + σ·tan φ.
    #[allow(clippy::needless_range_loop)] // parallel arrays read clearest by index
    #[inline(always)]
    fn accumulate(&self, block: &Block, sums: &mut Sums, soil: &ContactSoil) {
        for i in 0..block.len {
            self.add_node(
                sums,
                soil,
                block.weight[i],
                block.sigma[i],
                block.decay[i],
                block.sin[i],
                block.cos[i],
            );
        }
    }
}

/// Trapezoid points are evaluated in blocks of up to this many: each transcendental function
/// then runs over a whole block back to back, and the arithmetic in plain loops, which is faster
/// than one node at a time.
const BLOCK: usize = 12;

/// How the lanes of a block of Gauss nodes are laid out: which lanes hold rear-region images
/// (the others front nodes), which front lane each of the `S` lanes of σ is computed from, and
/// which σ lane each lane uses (a rear image shares its front node's σ). Lane 0 is a front lane.
struct Layout<const M: usize, const S: usize> {
    rear: [bool; M],
    front_of_sigma: [usize; S],
    sigma_of: [usize; M],
    /// The first rear lane.
    first_rear: usize,
}

/// Four nodes a side, in two vector registers of four (AVX2): the front nodes, then their
/// images. Each side is written and read back in whole registers (a read across two writes
/// stalls the processor).
const FOUR: Layout<8, 4> = Layout {
    rear: [false, false, false, false, true, true, true, true],
    front_of_sigma: [0, 1, 2, 3],
    sigma_of: [0, 1, 2, 3, 0, 1, 2, 3],
    first_rear: 4,
};

/// Six nodes a side, in three registers: front nodes 0–3, their images, then front nodes 4–5
/// and their images in the third. σ takes two registers, the second holding nodes 4–5 twice.
const SIX: Layout<12, 8> = Layout {
    rear: [
        false, false, false, false, true, true, true, true, false, false, true, true,
    ],
    front_of_sigma: [0, 1, 2, 3, 8, 9, 8, 9],
    sigma_of: [0, 1, 2, 3, 0, 1, 2, 3, 4, 5, 6, 7],
    first_rear: 4,
};

/// Nodes per side in a block of the panel at ϑ_e and of the other panels.
const SINGULAR_NODES: usize = 6;
const INNER_NODES: usize = 4;

/// x clamped to [−limit, limit] (`limit` ≥ 0), as `f64::clamp` but without its check of the
/// bounds, which keeps a loop of these in vector instructions.
#[inline(always)]
fn clamp_abs(x: f64, limit: f64) -> f64 {
    if x < -limit {
        -limit
    } else if x > limit {
        limit
    } else {
        x
    }
}

/// The nodes of one block of a Gauss panel, laid out as its [`Layout`] says: angle ϑ, weight,
/// sin ϑ and cos ϑ.
struct Nodes<const M: usize> {
    theta: [f64; M],
    weight: [f64; M],
    sin: [f64; M],
    cos: [f64; M],
}

impl<const M: usize> Nodes<M> {
    #[inline(always)]
    fn new() -> Self {
        Nodes {
            theta: [0.0; M],
            weight: [0.0; M],
            sin: [0.0; M],
            cos: [0.0; M],
        }
    }
}

/// The five integrals of MODEL §4.8 (without the w·R factors) as one running sum per lane of
/// [`Nodes`], which keeps their additions independent of each other (and in vector registers);
/// [`LaneSums::add_to`] adds the lanes up.
struct LaneSums<const M: usize> {
    sigma_cos: [f64; M],
    sigma_sin: [f64; M],
    tau_sin: [f64; M],
    tau_cos: [f64; M],
    tau: [f64; M],
}

impl<const M: usize> LaneSums<M> {
    #[inline(always)]
    fn new() -> Self {
        LaneSums {
            sigma_cos: [0.0; M],
            sigma_sin: [0.0; M],
            tau_sin: [0.0; M],
            tau_cos: [0.0; M],
            tau: [0.0; M],
        }
    }

    /// The lanes added up, onto `sums`.
    #[inline(always)]
    fn add_to(&self, sums: &mut Sums) {
        let add = |lanes: &[f64; M]| -> f64 { lanes.iter().sum() };
        sums.sigma_cos += add(&self.sigma_cos);
        sums.sigma_sin += add(&self.sigma_sin);
        sums.tau_sin += add(&self.tau_sin);
        sums.tau_cos += add(&self.tau_cos);
        sums.tau += add(&self.tau);
    }
}

/// One block of quadrature nodes: angle ϑ, sin ϑ, cos ϑ, normal stress σ, e^(−j/k) and weight.
struct Block {
    len: usize,
    theta: [f64; BLOCK],
    sin: [f64; BLOCK],
    cos: [f64; BLOCK],
    sigma: [f64; BLOCK],
    decay: [f64; BLOCK],
    weight: [f64; BLOCK],
}

impl Block {
    fn new(len: usize) -> Self {
        debug_assert!(len <= BLOCK);
        Block {
            len,
            theta: [0.0; BLOCK],
            sin: [0.0; BLOCK],
            cos: [0.0; BLOCK],
            sigma: [0.0; BLOCK],
            decay: [0.0; BLOCK],
            weight: [0.0; BLOCK],
        }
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
    #[inline(always)]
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

/// Nodes per side of ϑ_m of the Gauss–Legendre rule in the panel at ϑ_e (and its rear image at
/// ϑ_b), which is the whole side where τ never meets its clamp.
pub const GAUSS_NODES: usize = 6;
/// Nodes per side in each further panel (between clamp kinks, or between a kink and ϑ_m): the
/// integrand is smooth there and the panels are short.
pub const GAUSS_INNER_NODES: usize = 4;

/// A prepared quadrature rule for the contact integrals.
#[derive(Debug, Clone, PartialEq)]
pub enum Rule {
    /// Trapezoid over ⌈points_per_degree·(ϑ_e − ϑ_b)[°]⌉ points (MODEL §4.4).
    Trapezoid { points_per_degree: f64 },
    /// Gauss–Legendre on each side of ϑ_m, in panels split where τ meets its clamp: `nodes`
    /// (on u ∈ [0, 1]) in the panel at ϑ_e, in the variable u with ϑ = ϑ_e − Δ·u², which removes
    /// the (cos ϑ − cos ϑ_e)^n endpoint singularity of both stress branches; `inner` in the
    /// other panels, in ϑ itself. Each rear panel is the image of a front one (MODEL §4.6).
    Gauss {
        nodes: Vec<NodeBlock<12>>,
        inner: Vec<NodeBlock<8>>,
    },
}

/// One block of Gauss nodes laid out in `M` lanes as a [`Layout`] says, each lane holding its
/// node's g and h: ϑ = start + step·g with weight scale·h in its panel (g = u and h = w in ϑ
/// itself, g = u² and h = 2u·w in the singular panel). Lanes past the rule's last node hold
/// g = 0 and h = 0 (harmless to every function of the integrand, and adding nothing).
#[derive(Debug, Clone, PartialEq)]
pub struct NodeBlock<const M: usize> {
    g: [f64; M],
    h: [f64; M],
}

impl<const M: usize> NodeBlock<M> {
    /// The nodes (g, h) in blocks of `per_block` a side, laid out as `layout` says.
    fn blocks<const S: usize>(
        nodes: &[(f64, f64)],
        per_block: usize,
        layout: &Layout<M, S>,
    ) -> Vec<NodeBlock<M>> {
        // The k-th front lane holds node k; a rear lane, the node of its σ's front lane.
        let fronts: Vec<usize> = (0..M).filter(|&k| !layout.rear[k]).collect();
        nodes
            .chunks(per_block)
            .map(|chunk| {
                let mut block = NodeBlock {
                    g: [0.0; M],
                    h: [0.0; M],
                };
                for k in 0..M {
                    let front = if layout.rear[k] {
                        layout.front_of_sigma[layout.sigma_of[k]]
                    } else {
                        k
                    };
                    let node = fronts.iter().position(|&f| f == front).unwrap();
                    if let Some(&(g, h)) = chunk.get(node) {
                        (block.g[k], block.h[k]) = (g, h);
                    }
                }
                block
            })
            .collect()
    }
}

impl Rule {
    pub fn new(q: Quadrature, points_per_degree: f64) -> Rule {
        match q {
            Quadrature::Trapezoid => Rule::Trapezoid { points_per_degree },
            Quadrature::GaussLegendre => Rule::gauss_panels(GAUSS_NODES, GAUSS_INNER_NODES),
        }
    }
    /// `n` nodes in every panel.
    pub fn gauss(n: usize) -> Rule {
        Rule::gauss_panels(n, n)
    }
    /// `n` nodes in the panel at ϑ_e, `inner` in the others.
    pub fn gauss_panels(n: usize, inner: usize) -> Rule {
        // Map [−1, 1] to u ∈ [0, 1].
        let unit = |n| -> Vec<(f64, f64)> {
            gauss_legendre(n)
                .into_iter()
                .map(|(x, w)| (0.5 * (x + 1.0), 0.5 * w))
                .collect()
        };
        let singular: Vec<(f64, f64)> = unit(n)
            .into_iter()
            .map(|(u, w)| (u * u, 2.0 * u * w))
            .collect();
        Rule::Gauss {
            nodes: NodeBlock::blocks(&singular, SINGULAR_NODES, &SIX),
            inner: NodeBlock::blocks(&unit(inner), INNER_NODES, &FOUR),
        }
    }
}

/// sin and cos of equally spaced angles ϑ_0 + i·Δ, advanced with the angle-addition formulas
/// (the trapezoid points of MODEL §4.4 and the rear-region images of §4.6) instead of a
/// sin/cos call per point. The round-off grows slowly with the number of steps: about 1e-15
/// over the ~100 points of the reference rule, 6e-12 over 180 000 (2000 per degree, 90°).
struct Rotor {
    sin: f64,
    cos: f64,
    step_sin: f64,
    step_cos: f64,
}

impl Rotor {
    #[inline(always)]
    fn new(sin: f64, cos: f64, step: f64) -> Self {
        let (step_sin, step_cos) = step.sin_cos();
        Rotor {
            sin,
            cos,
            step_sin,
            step_cos,
        }
    }

    #[inline(always)]
    fn advance(&mut self) {
        let (s, c) = (self.sin, self.cos);
        self.sin = s * self.step_cos + c * self.step_sin;
        self.cos = c * self.step_cos - s * self.step_sin;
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
    contact_forces_with(h, slip, speed, radius, width, soil, k, rule, Angles::Full)
}

/// What [`contact_forces_with`] returns of the application angles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Angles {
    /// ψ_σ, ψ_τ and their sines and cosines.
    Full,
    /// The sines and cosines (all the dynamics use); ψ_σ and ψ_τ are NaN where they lie
    /// strictly inside the contact arc at normal speed, which saves an arctan each.
    SinCosOnly,
}

/// [`contact_forces`] with the choice of [`Angles`].
///
/// On an x86-64 processor with AVX2 and FMA (nearly every one since 2013) the contact runs in a
/// copy of the code compiled for them, which evaluates four quadrature nodes per instruction
/// instead of two and its polynomials with fused multiply–adds; elsewhere in the copy compiled
/// for the baseline, with a separate multiply and add (a fused one would have to be emulated,
/// four times slower). The two differ in round-off only, and a processor always takes the same
/// copy, so a run gives the same numbers every time on it.
#[allow(clippy::too_many_arguments)]
pub fn contact_forces_with(
    h: f64,
    slip: f64,
    speed: f64,
    radius: f64,
    width: f64,
    soil: &ContactSoil,
    k: &TireConstants,
    rule: &Rule,
    angles: Angles,
) -> ContactForces {
    let q = Query {
        h,
        slip,
        speed,
        radius,
        width,
        soil,
        k,
        rule,
        angles,
    };
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the processor has AVX2 and FMA, as just checked.
        return unsafe { contact_forces_avx2(&q) };
    }
    contact_forces_baseline(&q)
}

/// The arguments of [`contact_forces_with`].
struct Query<'a> {
    h: f64,
    slip: f64,
    speed: f64,
    radius: f64,
    width: f64,
    soil: &'a ContactSoil,
    k: &'a TireConstants,
    rule: &'a Rule,
    angles: Angles,
}

/// The contact compiled for AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn contact_forces_avx2(q: &Query) -> ContactForces {
    contact_kernel::<true>(q)
}

/// The contact compiled for the baseline instruction set, without fused multiply–adds.
fn contact_forces_baseline(q: &Query) -> ContactForces {
    contact_kernel::<false>(q)
}

/// The body of [`contact_forces_with`]: it and everything it calls are inlined into each copy,
/// so that each is compiled whole for its instruction set; `FUSED`: the polynomials use fused
/// multiply–adds.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn contact_kernel<const FUSED: bool>(q: &Query) -> ContactForces {
    let &Query {
        h,
        slip,
        speed,
        radius,
        width,
        soil,
        k,
        rule,
        angles,
    } = q;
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
            let (sin_b, cos_b) = fastmath::sin_cos(p.exit_angle);
            let mut point = Rotor::new(sin_b, cos_b, step);
            // MODEL §4.6: the rear region maps [ϑ_b, ϑ_m] linearly onto [ϑ_e, ϑ_m], so the
            // images of the equally spaced points are equally spaced too, from ϑ_e downwards.
            let image_step = -step * (p.entry_angle - p.theta_m) / (p.theta_m - p.exit_angle);
            let mut image = Rotor::new(p.sin_e, p.cos_e, image_step);
            for start in (0..n_points).step_by(BLOCK) {
                let mut b = Block::new(BLOCK.min(n_points - start));
                let mut base = [0.0; BLOCK];
                for i in 0..b.len {
                    let index = start + i;
                    let last = index + 1 == n_points;
                    // MATLAB linspace: the last point is exactly ϑ_e.
                    (b.theta[i], b.sin[i], b.cos[i]) = if last {
                        (p.entry_angle, p.sin_e, p.cos_e)
                    } else {
                        (p.exit_angle + step * index as f64, point.sin, point.cos)
                    };
                    b.weight[i] = if index == 0 || last { 0.5 * step } else { step };
                    // MODEL §4.6: cos ϑ in the front region, the cosine of the image in the rear.
                    base[i] = if b.theta[i] >= p.theta_m {
                        b.cos[i] - p.cos_e
                    } else {
                        image.cos - p.cos_e
                    };
                    point.advance();
                    image.advance();
                }
                let inv_k = 1.0 / soil.shear_modulus_m;
                b.sigma = p.stresses::<FUSED, BLOCK>(&base);
                for i in 0..b.len {
                    b.decay[i] = -p.shear_displacement(b.theta[i], b.sin[i]) * inv_k;
                }
                fastmath::exp_each::<FUSED, BLOCK>(&mut b.decay);
                p.accumulate(&b, &mut sums, soil);
            }
        }
        Rule::Gauss { nodes, inner } => {
            // MODEL §4.8: τ has a kink where τ_max·(1 − e^(−j/k)) meets the clamp −τ_max, at
            // j = −k·ln 2. j⁺ ≥ 0 for s > 0, so only skid and the blend have such kinks; the
            // rule splits there, each rear kink at its image on the front side (MODEL §4.6).
            let mut cuts = [0.0; 4];
            let mut n_cuts = 0;
            if slip <= 0.0 {
                let level = -soil.shear_modulus_m * std::f64::consts::LN_2;
                let (front, n_front) =
                    p.shear_front
                        .crossings(level, (p.theta_m, p.sin_m), (p.entry_angle, p.sin_e));
                let (rear, n_rear) = p.shear_rear.crossings(
                    level,
                    (p.exit_angle, fastmath::sin_cos(p.exit_angle).0),
                    (p.theta_m, p.sin_m),
                );
                for &theta in &front[..n_front] {
                    cuts[n_cuts] = theta;
                    n_cuts += 1;
                }
                for &theta in &rear[..n_rear] {
                    cuts[n_cuts] = p.image(theta);
                    n_cuts += 1;
                }
                cuts[..n_cuts].sort_by(f64::total_cmp);
            }
            // Panels on the front side from ϑ_e down to ϑ_m; the one at ϑ_e uses the u²
            // substitution.
            let mut singular_sums = LaneSums::<12>::new();
            let mut inner_sums = LaneSums::<8>::new();
            let mut upper = p.entry_angle;
            for i in (0..=n_cuts).rev() {
                let lower = if i == 0 { p.theta_m } else { cuts[i - 1] };
                if upper > lower {
                    if i == n_cuts {
                        p.panel::<FUSED, 12, 8>(
                            nodes,
                            &SIX,
                            lower,
                            upper,
                            true,
                            &mut singular_sums,
                            soil,
                        );
                    } else {
                        p.panel::<FUSED, 8, 4>(
                            inner,
                            &FOUR,
                            lower,
                            upper,
                            false,
                            &mut inner_sums,
                            soil,
                        );
                    }
                }
                upper = lower;
            }
            singular_sums.add_to(&mut sums);
            inner_sums.add_to(&mut sums);
        }
    }
    let wr = width * radius;
    let f_sigma_z = wr * sums.sigma_cos;
    let f_sigma_x = -wr * sums.sigma_sin;
    let f_tau_z = wr * sums.tau_sin;
    let f_tau_x = wr * sums.tau_cos;
    let torque_nm = wr * radius * sums.tau;
    // MODEL §4.9: single-argument arctan of a force ratio, clamped to the contact arc (NaN →
    // ϑ_e), scaled down at low speed. arctan is monotone, so the clamps act where the ratio r
    // lies beyond tan ϑ_b or tan ϑ_e; between them, and where the scaling does not act, sin ψ
    // and cos ψ follow from r itself, r/√(1 + r²) and 1/√(1 + r²), and ψ = arctan r is computed
    // only if `angles` asks for it.
    let (psi_sigma, psi_sigma_sin_cos) = p.application_angle(-f_sigma_x / f_sigma_z, speed, angles);
    let (psi_tau, psi_tau_sin_cos) = p.application_angle(f_tau_z / f_tau_x, speed, angles);
    ContactForces {
        torque_nm,
        f_sigma_z,
        f_sigma_x,
        f_tau_z,
        f_tau_x,
        psi_sigma,
        psi_tau,
        psi_sigma_sin_cos,
        psi_tau_sin_cos,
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
        let factor = fastmath::tanh(20.0 * speed).abs();
        f.f_sigma_x *= factor;
        f.f_tau_x *= factor;
    }
    // R5: rear wheel at standstill.
    if instance == TireInstance::Rear && (0.0..0.1 / 3.6).contains(&speed) && spin <= 0.0 {
        f.f_tau_x = -10.0 * fastmath::tanh(50.0 * speed);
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

#[cfg(test)]
mod tests {
    use super::*;

    fn clayey() -> (ContactSoil, TireConstants) {
        let soil = ContactSoil::new(6100.0, 4.43, 87.60, 26.6 * DEG, 0.0037, 16324.0);
        let k = TireConstants {
            c0: 0.4,
            c1: 0.2,
            n0: 0.8,
            n1: 0.6,
            exit_angle_rad: -DEG,
            theta_m_max: 0.9,
            slip_tolerance: 0.1,
            blend_exponent: 3.0,
        };
        (soil, k)
    }

    /// The copy of the contact compiled for AVX2 and FMA and the baseline copy agree to
    /// round-off (on a processor without AVX2 and FMA both calls run the baseline copy), over
    /// slip and skid, the blend, several sinkages and both rules.
    #[test]
    fn both_compiled_copies_of_the_contact_agree_to_round_off() {
        let (soil, k) = clayey();
        let rut = soil.with_rut(4000.0, 17000.0, 0.003);
        let rules = [
            Rule::new(Quadrature::GaussLegendre, 2.0),
            Rule::new(Quadrature::Trapezoid, 2.0),
        ];
        let mut worst: f64 = 0.0;
        for rule in &rules {
            for soil in [soil, rut] {
                for h in [-0.002, -0.02, -0.06, -0.15] {
                    for i in 0..=80 {
                        let s = -1.0 + 0.025 * i as f64;
                        for speed in [0.05, 2.0] {
                            let (r, w) = (0.3175, 0.2032);
                            let q = Query {
                                h,
                                slip: s,
                                speed,
                                radius: r,
                                width: w,
                                soil: &soil,
                                k: &k,
                                rule,
                                angles: Angles::Full,
                            };
                            let a =
                                contact_forces_with(h, s, speed, r, w, &soil, &k, rule, q.angles);
                            let b = contact_forces_baseline(&q);
                            // Forces relative to the contact's force scale, angles in radians.
                            let scale = (b.f_sigma_x + b.f_tau_x).hypot(b.f_sigma_z + b.f_tau_z);
                            let forces = [
                                (a.f_sigma_z, b.f_sigma_z),
                                (a.f_sigma_x, b.f_sigma_x),
                                (a.f_tau_z, b.f_tau_z),
                                (a.f_tau_x, b.f_tau_x),
                                (a.torque_nm / r, b.torque_nm / r),
                            ];
                            for (x, y) in forces {
                                worst = worst.max((x - y).abs() / scale);
                            }
                            for (x, y) in [(a.psi_sigma, b.psi_sigma), (a.psi_tau, b.psi_tau)] {
                                worst = worst.max((x - y).abs());
                            }
                        }
                    }
                }
            }
        }
        assert!(worst < 1e-12, "worst difference {worst:e}");
    }

    #[test]
    fn sines_and_cosines_alone_are_those_of_the_full_angles() {
        let (soil, k) = clayey();
        let rule = Rule::new(Quadrature::GaussLegendre, 2.0);
        for h in [-0.001, -0.03, -0.3] {
            for s in [-0.5, -0.1, -0.05, 0.0, 0.1, 0.6] {
                for speed in [0.02, 2.0] {
                    let at = |angles| {
                        contact_forces_with(h, s, speed, 0.3175, 0.2032, &soil, &k, &rule, angles)
                    };
                    let (full, short) = (at(Angles::Full), at(Angles::SinCosOnly));
                    assert_eq!(
                        (full.psi_sigma_sin_cos, full.psi_tau_sin_cos, full.f_tau_x),
                        (
                            short.psi_sigma_sin_cos,
                            short.psi_tau_sin_cos,
                            short.f_tau_x
                        )
                    );
                    for (a, b) in [
                        (full.psi_sigma, short.psi_sigma),
                        (full.psi_tau, short.psi_tau),
                    ] {
                        assert!(b.is_nan() || a == b, "h={h} s={s} v={speed}: {a} {b}");
                    }
                }
            }
        }
    }

    #[test]
    fn shear_crossings_are_where_j_meets_the_level() {
        // j = −0.1 − 0.8ϑ + sin ϑ: below the level at both ends of [0, 1.4], above it around
        // its maximum at cos ϑ = 0.8.
        let form = ShearForm {
            p: -0.1,
            q: -0.8,
            w: 1.0,
        };
        let (lo, hi) = (0.0f64, 1.4f64);
        let level = -0.1 + 0.02;
        let (x, n) = form.crossings(level, (lo, lo.sin()), (hi, hi.sin()));
        assert_eq!(n, 2);
        assert!(lo < x[0] && x[0] < x[1] && x[1] < hi);
        for t in &x[..n] {
            assert!((form.at(*t, t.sin()) - level).abs() < 1e-14, "{t}");
        }
        let (x, n) = form.crossings(level, (0.5, 0.5f64.sin()), (hi, hi.sin()));
        assert_eq!(n, 1);
        assert!((form.at(x[0], x[0].sin()) - level).abs() < 1e-14);
        assert_eq!(form.crossings(0.5, (lo, lo.sin()), (hi, hi.sin())).1, 0);
    }

    #[test]
    fn rotor_follows_the_equally_spaced_angles() {
        // 2000 points per degree over the largest contact arc, 90°.
        let (start, step) = (-DEG, DEG / 2000.0);
        let mut r = Rotor::new(start.sin(), start.cos(), step);
        let mut worst: f64 = 0.0;
        for i in 0..180_000 {
            let (s, c) = (start + step * i as f64).sin_cos();
            worst = worst.max((r.sin - s).abs()).max((r.cos - c).abs());
            r.advance();
        }
        assert!(worst < 1e-11, "{worst:e}");
    }

    #[test]
    fn application_angle_sines_and_cosines_belong_to_the_angles() {
        let (soil, k) = clayey();
        for rule in [
            Rule::new(Quadrature::Trapezoid, 2.0),
            Rule::new(Quadrature::GaussLegendre, 2.0),
        ] {
            for h in [0.01, -0.001, -0.03, -0.3] {
                for s in [-0.5, -0.05, 0.0, 0.1, 0.6] {
                    for speed in [-0.1, 0.02, 2.0] {
                        let f = contact_forces(h, s, speed, 0.3175, 0.2032, &soil, &k, &rule);
                        for (psi, (sin, cos)) in [
                            (f.psi_sigma, f.psi_sigma_sin_cos),
                            (f.psi_tau, f.psi_tau_sin_cos),
                        ] {
                            let (want_sin, want_cos) = psi.sin_cos();
                            assert!(
                                (sin - want_sin).abs() < 1e-15 && (cos - want_cos).abs() < 1e-15,
                                "h={h} s={s} v={speed}: ψ={psi} ({sin}, {cos})"
                            );
                        }
                    }
                }
            }
        }
    }
}
