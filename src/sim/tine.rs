//! Söhne's tine model (MODEL §8.5) and the row totals of §8.6.

/// Soil and tool constants of one tine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TineSoil {
    /// Cohesion c_* [Pa] (virgin, or the two-pass rut value).
    pub cohesion_pa: f64,
    /// Density ρ_t = γ_s/g [kg/m³] (always virgin).
    pub density_kg_m3: f64,
    pub friction_angle_rad: f64,
    /// Soil–tine friction μ.
    pub tine_friction: f64,
}

/// Horizontal and vertical force magnitudes on one tine [N] (positive = resisting forward
/// motion, and pulling the tine down).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TineForce {
    pub x: f64,
    pub z: f64,
}

/// Söhne's draft force of one tine at working `depth` [m], tine speed `speed` [m/s] and effective
/// tine angle `angle` [rad] (MODEL §8.5). Zero when the tine is out of the soil.
pub fn draft_force(
    depth: f64,
    speed: f64,
    angle: f64,
    width: f64,
    length: f64,
    soil: &TineSoil,
    g: f64,
) -> TineForce {
    if depth < 0.0 {
        return TineForce::default();
    }
    let phi = soil.friction_angle_rad;
    let delta = angle;
    // Shear angle β = (90° − φ)/2.
    let beta = (std::f64::consts::FRAC_PI_2 - phi) / 2.0;
    let (sin_b, cos_b) = beta.sin_cos();
    let (sin_d, cos_d) = delta.sin_cos();
    let sin_db = sin_d * cos_b + cos_d * sin_b;
    let cos_db = cos_d * cos_b - sin_d * sin_b;
    // tan φ = cot 2β.
    let tan_phi = (cos_b * cos_b - sin_b * sin_b) / (2.0 * sin_b * cos_b);
    let mu = soil.tine_friction;
    let effective_depth = depth * sin_db / sin_b;
    let l1 = depth * cos_db / sin_b;
    let l2 = effective_depth * sin_d / cos_d;
    let soil_mass = soil.density_kg_m3 * effective_depth * width * (length + (l1 + l2) / 2.0);
    let cohesion_force = soil.cohesion_pa * width * depth / sin_b;
    let acceleration_force = soil.density_kg_m3 * width * depth * speed * speed * sin_d / sin_db;
    let tool_ratio = (cos_d - mu * sin_d) / (sin_d + mu * cos_d);
    let shear_term = sin_b + tan_phi * cos_b;
    let z = (cos_b - tan_phi * sin_b) / shear_term + tool_ratio;
    let x = soil_mass * g / z + (acceleration_force + cohesion_force) / (z * shear_term);
    TineForce {
        x,
        z: x * tool_ratio,
    }
}
